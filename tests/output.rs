//! Image files from the queue renderer: every format written and read back, float outputs'
//! range, and failed writes that leave existing files untouched.

use glam::DVec3;
use rayq::render::output::{OutputError, write_image};
use rayq::render::{Image, RenderOptions};
use rayq::scene::{Material, Sphere};

use crate::render::{quick, render_with};
use crate::scenes::{add_material, empty, model2};

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rayq-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn writes_every_format_and_reads_it_back() {
    let scene = model2(32, 24);
    let img = quick(&scene);
    let dir = temp_dir("formats");
    for ext in ["png", "ppm", "exr", "hdr"] {
        let path = dir.join(format!("out.{ext}"));
        write_image(&img, &path).unwrap();
        let back = image::open(&path).unwrap();
        assert_eq!((back.width(), back.height()), (32, 24), "{ext}");
        match ext {
            "png" | "ppm" => assert_eq!(back.to_rgb8().into_raw(), img.to_rgb8(), "{ext}"),
            "exr" => assert_eq!(back.to_rgb32f().into_raw(), img.rgb),
            _ => {
                // RGBE: 8-bit mantissas under an exponent shared by the pixel's channels.
                let back = back.to_rgb32f().into_raw();
                for (a, b) in back.chunks(3).zip(img.rgb.chunks(3)) {
                    let max = b.iter().fold(0.0f32, |m, &v| m.max(v));
                    for c in 0..3 {
                        assert!((a[c] - b[c]).abs() <= max / 128.0 + 1e-7, "{a:?} vs {b:?}");
                    }
                }
            }
        }
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn output_errors_leave_existing_files_alone() {
    let img = quick(&model2(8, 6));
    let dir = temp_dir("errors");
    assert!(matches!(
        write_image(&img, &dir.join("out.jpg")),
        Err(OutputError::UnknownExtension(_))
    ));
    // The target is a directory: the rename fails, the directory survives, no temp file is left.
    let target = dir.join("taken.png");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("keep"), b"x").unwrap();
    assert!(matches!(
        write_image(&img, &target),
        Err(OutputError::Io(_))
    ));
    assert_eq!(std::fs::read(target.join("keep")).unwrap(), b"x");
    // A mis-sized image is refused before anything is written.
    let existing = dir.join("existing.png");
    std::fs::write(&existing, b"old").unwrap();
    let bad = Image {
        width: 9,
        height: 9,
        rgb: vec![0.0; 3],
    };
    assert!(write_image(&bad, &existing).is_err());
    assert_eq!(std::fs::read(&existing).unwrap(), b"old");
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Float outputs carry radiance from 1e-9 to 1e9 within 1e-4 relative at any sample count, and
/// stay bit-identical for any thread count and queue capacity. With no light, every sample of
/// a pixel sees either the background or the sphere's emission, so the corner pixel is the
/// background and the centre pixel the emission exactly (a closed form).
#[test]
fn float_outputs_carry_1e_9_to_1e9() {
    let dir = tempfile::tempdir().unwrap();
    for value in [1e-9, 3.7e-6, 0.5, 1e3, 1e9] {
        for samples in [1, 64, 4096] {
            let mut scene = empty(6, 4);
            scene.settings.samples = samples;
            scene.settings.background = DVec3::new(value, 0.5 * value, 2.0 * value);
            let glow = add_material(
                &mut scene,
                Material {
                    ambient: DVec3::ZERO,
                    diffuse: DVec3::ZERO,
                    emission: DVec3::new(3.0 * value, value, 0.25 * value),
                    ..Material::default()
                },
            );
            scene.spheres.push(Sphere {
                center: DVec3::ZERO,
                radius: 1.0,
                material: glow,
            });
            scene.camera.eye = DVec3::new(0.0, 0.0, -3.0);
            scene.camera.look_at = DVec3::ZERO;
            let image = quick(&scene);
            let what = format!("{value:e} at {samples} samples");
            let relative = |got: f32, want: f64| (f64::from(got) - want).abs() / want;
            let corner = image.pixel(0, 0);
            let centre = image.pixel(3, 2);
            for (got, want) in corner.iter().zip([1.0, 0.5, 2.0]) {
                assert!(
                    relative(*got, want * value) <= 1e-4,
                    "{what}: corner {corner:?}"
                );
            }
            for (got, want) in centre.iter().zip([3.0, 1.0, 0.25]) {
                assert!(
                    relative(*got, want * value) <= 1e-4,
                    "{what}: centre {centre:?}"
                );
            }
            let threaded = render_with(
                &scene,
                &RenderOptions {
                    threads: Some(3),
                    queue_capacity: 7,
                    ..RenderOptions::default()
                },
            );
            let same = |a: &Image, b: &Image| {
                a.rgb
                    .iter()
                    .zip(&b.rgb)
                    .all(|(x, y)| x.to_bits() == y.to_bits())
            };
            assert!(same(&image, &threaded), "{what}: threads");
            if samples == 64 {
                // EXR keeps the floats; HDR keeps the range at the precision of RGBE's 8-bit
                // significand, which a pixel's three channels share: within 1/64 of the
                // largest (the image crate's encoder truncates, up to 1/128, and its decoder
                // adds half a step).
                let exr = dir.path().join("range.exr");
                let hdr = dir.path().join("range.hdr");
                write_image(&image, &exr).unwrap();
                write_image(&image, &hdr).unwrap();
                let back = image::open(&exr).unwrap().to_rgb32f().into_raw();
                assert!(
                    back.iter().zip(&image.rgb).all(|(a, b)| a == b),
                    "{what}: EXR"
                );
                let back = image::open(&hdr).unwrap().to_rgb32f().into_raw();
                for (a, b) in back.chunks(3).zip(image.rgb.chunks(3)) {
                    let largest = b.iter().fold(0f32, |m, &v| m.max(v));
                    for (x, y) in a.iter().zip(b) {
                        let error = (x - y).abs() / largest;
                        assert!(error <= 1.0 / 64.0, "{what}: HDR {a:?} for {b:?}");
                    }
                }
            }
        }
    }
}
