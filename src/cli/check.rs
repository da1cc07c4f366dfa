//! `rayq check FILE...`: print every problem in each scene; exit 1 if any has errors.

use std::fmt::Write as _;

use super::{CheckArgs, Dump, EXIT_OK, EXIT_SCENE_ERRORS, EXIT_USAGE, Format, Io};
use crate::diag::{more_line, render_all_human, render_json};
use crate::scene::Scene;

pub(super) fn run(args: &CheckArgs, io: &mut Io<'_>) -> u8 {
    let options = args.front.options();
    let mut status = EXIT_OK;
    for path in &args.files {
        let source = match super::read_source(path, io) {
            Ok(source) => source,
            Err(message) => {
                super::io_error(io, &message);
                status = status.max(EXIT_USAGE);
                continue;
            }
        };
        if args.dump == Some(Dump::Ast) {
            let (items, _) = crate::syntax::parse(source.text());
            let _ = writeln!(io.stdout, "{items:#?}");
        }
        let compiled = crate::compile(&source, &options);
        let diags = &compiled.diagnostics;
        match args.format {
            Format::Human => {
                let _ = write!(io.stderr, "{}", render_all_human(diags, &source, io.style));
                let _ = writeln!(io.stderr, "{}", summary(source.name(), diags));
            }
            Format::Json => {
                for diag in diags.iter() {
                    let _ = writeln!(io.stdout, "{}", render_json(diag, &source));
                }
                let (errors, warnings) = diags.dropped();
                if errors + warnings > 0 {
                    let _ = writeln!(io.stderr, "{}", more_line(errors, warnings));
                }
            }
        }
        if let (Some(Dump::Scene), Some(scene)) = (args.dump, &compiled.scene) {
            let _ = write!(io.stdout, "{}", dump_scene(scene));
        }
        if diags.has_errors() {
            status = status.max(EXIT_SCENE_ERRORS);
        }
    }
    status
}

/// "model1.scene: ok", "broken.scene: 2 errors, 1 warning".
fn summary(name: &str, diags: &crate::diag::Diagnostics) -> String {
    let (e, w) = (diags.error_count(), diags.warning_count());
    let count = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    match (e, w) {
        (0, 0) => format!("{name}: ok"),
        (0, w) => format!("{name}: ok, {}", count(w, "warning")),
        (e, 0) => format!("{name}: {}", count(e, "error")),
        (e, w) => format!("{name}: {}, {}", count(e, "error"), count(w, "warning")),
    }
}

/// The lowered scene, one line per object, for `--dump scene`.
pub fn dump_scene(scene: &Scene) -> String {
    let mut out = String::new();
    let s = &scene.settings;
    let _ = writeln!(
        out,
        "render {}x{} samples {} max_depth {} cutoff {} epsilon {:?} background {:?} ambient {:?} lighting {} shadows {} reflections {} refractions {}",
        s.width,
        s.height,
        s.samples,
        s.max_depth,
        s.cutoff,
        s.epsilon,
        s.background.to_array(),
        s.ambient.to_array(),
        s.lighting,
        s.shadows,
        s.reflections,
        s.refractions
    );
    let c = &scene.camera;
    let _ = writeln!(
        out,
        "camera eye {:?} look_at {:?} up {:?} fov {}",
        c.eye.to_array(),
        c.look_at.to_array(),
        c.up.to_array(),
        c.fov
    );
    for (i, m) in scene.materials.iter().enumerate() {
        let _ = writeln!(
            out,
            "material #{i} ambient {:?} diffuse {:?} specular {:?} emission {:?} shininess {} reflectivity {} transparency {} ior {}",
            m.ambient.to_array(),
            m.diffuse.to_array(),
            m.specular.to_array(),
            m.emission.to_array(),
            m.shininess,
            m.reflectivity,
            m.transparency,
            m.ior
        );
    }
    for l in &scene.lights {
        let _ = writeln!(
            out,
            "light {:?} ambient {:?} diffuse {:?} specular {:?}",
            l.kind,
            l.ambient.to_array(),
            l.diffuse.to_array(),
            l.specular.to_array()
        );
    }
    for p in &scene.planes {
        let _ = writeln!(
            out,
            "plane normal {:?} offset {} material #{}",
            p.normal.to_array(),
            p.offset,
            p.material
        );
    }
    for sp in &scene.spheres {
        let _ = writeln!(
            out,
            "sphere center {:?} radius {} material #{}",
            sp.center.to_array(),
            sp.radius,
            sp.material
        );
    }
    out
}
