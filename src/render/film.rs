//! The frame buffer: order-independent fixed-point accumulation, readable while rendering.
//!
//! Each contribution is rounded to a multiple of 2^-48 and summed as a u128 per channel, which the
//! bounded ray count keeps from overflowing. Integer addition is associative, so the image is
//! bit-identical whatever order rays finish in — for any thread count and any queue capacity. 48
//! fractional bits carry radiance down to 1e-9 within 2e-6 relative, and a contribution may be up
//! to 2^32 ≈ 4.3e9 without losing its integer part, so float outputs are neither clamped nor
//! coarsely quantised at any sample count (1e9 at 4096 samples is 2^90 units). Workers accumulate a
//! tile privately and publish it into the film's atomics with relaxed stores (each tile has one
//! writer), so a viewer can read the film at any time and see whole contributions. Every pixel
//! belongs to one tile, so the film itself sums nothing: it keeps each channel's published value as
//! f32 bits, converted from the fixed-point sum by one fixed formula (half the memory of the sums).

use std::sync::atomic::{AtomicU32, Ordering};

use glam::Vec3;
use rayon::prelude::*;

use super::region::Region;
use crate::limits::{MAX_LIGHTS, MAX_SAMPLES, RAYS_PER_SAMPLE};
use crate::scene::Scene;

/// Fractional bits of the fixed-point sums: a unit of radiance is 2^48.
pub const FRACTION_BITS: u32 = 48;

/// `2^FRACTION_BITS`.
const FIXED_ONE: f64 = (1u64 << FRACTION_BITS) as f64;

/// A contribution in fixed point: `x · 2^48` rounded to the nearest integer (halves up);
/// negative, zero and NaN give 0, values from 2^80 up saturate.
///
/// Exactly, from the float's bits: `x = m · 2^(e − 150)` with the 24-bit significand `m` and
/// the biased exponent `e`, so `x · 2^48 = m · 2^(e − 102)`. Below 2^15 (every contribution of a
/// plausible scene) that is `m` shifted within a u64: left, or right with half the last place
/// added first to round. Integer steps only: a conversion through f64 and back to an integer
/// would cost Rust's saturating cast (its NaN and range tests) on top.
#[inline]
pub fn to_fixed(x: f32) -> u128 {
    let bits = x.to_bits();
    // The biased exponent, or from 256 up with the sign bit; 142 is [2^15, 2^16).
    let e = bits >> 23;
    if e < 142 {
        let m = u64::from((bits & 0x7f_ffff) | 0x80_0000);
        let fixed = if e >= 102 {
            m << (e - 102)
        } else {
            // From a shift of 25 on, `m < 2^24` is below half the last place: 0. So are zero
            // and the subnormals (e = 0), which have no leading 1 and an even smaller scale.
            let k = 102 - e;
            if k > 24 { 0 } else { (m + (1 << (k - 1))) >> k }
        };
        return u128::from(fixed);
    }
    to_fixed_large(x)
}

/// [`to_fixed`] of negative values, NaN, and from 2^15 up.
#[cold]
fn to_fixed_large(x: f32) -> u128 {
    if !(x > 0.0) {
        return 0;
    }
    let bits = x.to_bits();
    let m = u128::from((bits & 0x7f_ffff) | 0x80_0000);
    // From 2^15 up the shift is at least 15 − 23 + 48 = 40: never a right shift.
    let shift = (bits >> 23) as i32 - 127 - 23 + FRACTION_BITS as i32;
    if shift < 57 { m << shift } else { 1 << 80 }
}

/// A frame buffer for a window of the frame (often all of it) with `samples` samples per pixel.
#[derive(Debug)]
pub struct Film {
    window: Region,
    samples: u32,
    /// Per pixel of the window, row-major from its top-left, three channel values (f32 bits):
    /// the sums published so far over the sample count.
    values: Vec<AtomicU32>,
}

/// A linear RGB image in f32, unclamped.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major from the top-left, three floats per pixel.
    pub rgb: Vec<f32>,
}

impl Image {
    /// The pixel at `(x, y)`.
    pub fn pixel(&self, x: u32, y: u32) -> [f32; 3] {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// 8-bit RGB: clamped to [0, 1], scaled by 255 and rounded; no gamma (like OpenGL 2.1's
    /// fixed-function frame buffer).
    pub fn to_rgb8(&self) -> Vec<u8> {
        self.rgb.iter().map(|&v| to_u8(v)).collect()
    }
}

/// A channel's fixed-point sum as a value: times `scale` (2^-48 over the sample count). Sums
/// below 2^63 convert through i64, one instruction; u128-to-f64 is a library call.
#[inline]
fn channel(sum: u128, scale: f64) -> f32 {
    let value = if sum >> 63 == 0 {
        sum as u64 as i64 as f64
    } else {
        large_to_f64(sum)
    };
    (value * scale) as f32
}

/// `sum as f64` out of line, so that the common case is not merged into the library call.
#[cold]
#[inline(never)]
fn large_to_f64(sum: u128) -> f64 {
    sum as f64
}

/// The colour of one sample from its three fixed-point channel sums.
#[inline]
pub(crate) fn sample_value(sums: &[u128]) -> Vec3 {
    let scale = 1.0 / FIXED_ONE;
    Vec3::new(
        channel(sums[0], scale),
        channel(sums[1], scale),
        channel(sums[2], scale),
    )
}

/// One channel to 8 bits: clamp to [0, 1] (NaN to 0), scale, round half up (`+ ½` and
/// truncate: `f32::round` is a libm call on baseline x86-64).
#[inline]
pub fn to_u8(v: f32) -> u8 {
    let c = if v > 0.0 { v.min(1.0) } else { 0.0 };
    (c * 255.0 + 0.5) as u8
}

/// Not enough memory for a buffer of an image's size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutOfMemory {
    /// The bytes asked for.
    pub bytes: u64,
}

impl std::fmt::Display for OutOfMemory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "not enough memory for a buffer of {:.2} GB",
            self.bytes as f64 / 1e9
        )
    }
}

impl std::error::Error for OutOfMemory {}

/// A vector of `n` values from `each`, or [`OutOfMemory`] instead of an abort.
pub fn try_buffer<T: Send>(
    n: usize,
    fill: impl FnOnce(&mut Vec<T>),
) -> Result<Vec<T>, OutOfMemory> {
    let mut v = Vec::new();
    reserve(&mut v, n)?;
    fill(&mut v);
    Ok(v)
}

/// Empties `v` and makes room for `n` values in it, or [`OutOfMemory`].
pub(crate) fn reserve<T>(v: &mut Vec<T>, n: usize) -> Result<(), OutOfMemory> {
    v.clear();
    v.try_reserve_exact(n).map_err(|_| OutOfMemory {
        bytes: (n as u64).saturating_mul(size_of::<T>() as u64),
    })
}

impl Film {
    /// An empty (black) film.
    ///
    /// # Panics
    /// When memory for it cannot be had; [`Film::try_new`] says so instead.
    pub fn new(width: u32, height: u32, samples: u32) -> Self {
        Film::try_new(width, height, samples).expect("memory for the film")
    }

    /// An empty (black) film, or [`OutOfMemory`] if its buffer cannot be had.
    pub fn try_new(width: u32, height: u32, samples: u32) -> Result<Self, OutOfMemory> {
        Film::try_for_window(Region::frame(width, height), samples)
    }

    /// An empty film for `window` of the frame (in frame coordinates), or [`OutOfMemory`].
    pub fn try_for_window(window: Region, samples: u32) -> Result<Self, OutOfMemory> {
        let too_large = OutOfMemory {
            bytes: 12u64.saturating_mul(window.pixels()),
        };
        let n = (window.width() as usize)
            .checked_mul(window.height() as usize)
            .and_then(|p| p.checked_mul(3))
            .ok_or(too_large)?;
        let values = try_buffer(n, |v| v.extend((0..n).map(|_| AtomicU32::new(0))))?;
        Ok(Film {
            window,
            samples: samples.max(1),
            values,
        })
    }

    /// An empty film sized by the scene's settings.
    ///
    /// # Panics
    /// When memory for it cannot be had; [`Film::try_for_scene`] says so instead.
    pub fn for_scene(scene: &Scene) -> Self {
        let s = &scene.settings;
        Film::new(s.width, s.height, s.samples)
    }

    /// An empty film sized by the scene's settings, or [`OutOfMemory`].
    pub fn try_for_scene(scene: &Scene) -> Result<Self, OutOfMemory> {
        let s = &scene.settings;
        Film::try_new(s.width, s.height, s.samples)
    }

    /// Width of the window in pixels.
    pub fn width(&self) -> u32 {
        self.window.width()
    }

    /// Height of the window in pixels.
    pub fn height(&self) -> u32 {
        self.window.height()
    }

    /// The part of the frame the film holds, in frame coordinates.
    pub fn window(&self) -> Region {
        self.window
    }

    /// Samples per pixel the film divides by.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Publishes a worker's private sums for a rectangle of pixels: `sums` holds `w × h` pixels,
    /// three channels each, for the rectangle whose top-left pixel is `(x0, y0)` of the frame,
    /// which lies inside the window.
    pub(crate) fn publish(&self, x0: u32, y0: u32, w: u32, sums: &[u128]) {
        let stride = 3 * self.width() as usize;
        let scale = 1.0 / (FIXED_ONE * f64::from(self.samples));
        let (x0, y0) = (x0 - self.window.x0, y0 - self.window.y0);
        for (row, chunk) in sums.chunks_exact(3 * w as usize).enumerate() {
            let start = (y0 as usize + row) * stride + 3 * x0 as usize;
            for (dst, &v) in self.values[start..start + chunk.len()].iter().zip(chunk) {
                dst.store(channel(v, scale).to_bits(), Ordering::Relaxed);
            }
        }
    }

    /// [`Film::publish`] for pixels with sample counts of their own (adaptive sampling): each
    /// pixel's sums over its count in `counts` (one per pixel of the rectangle); a pixel with no
    /// samples yet keeps what the film shows. A pixel with the film's sample count comes out
    /// exactly as [`Film::publish`] gives it.
    pub(crate) fn publish_counted(&self, x0: u32, y0: u32, w: u32, sums: &[u128], counts: &[u32]) {
        let stride = 3 * self.width() as usize;
        let (x0, y0) = (x0 - self.window.x0, y0 - self.window.y0);
        let rows = sums
            .chunks_exact(3 * w as usize)
            .zip(counts.chunks_exact(w as usize));
        for (row, (chunk, counts)) in rows.enumerate() {
            let start = (y0 as usize + row) * stride + 3 * x0 as usize;
            let dst = self.values[start..start + chunk.len()].chunks_exact(3);
            for ((dst, sums), &count) in dst.zip(chunk.chunks_exact(3)).zip(counts) {
                if count == 0 {
                    continue;
                }
                let scale = 1.0 / (FIXED_ONE * f64::from(count));
                for (d, &v) in dst.iter().zip(sums) {
                    d.store(channel(v, scale).to_bits(), Ordering::Relaxed);
                }
            }
        }
    }

    /// The current image: linear, unclamped, each pixel's sum divided by the sample count.
    pub fn to_rgb_f32(&self) -> Vec<f32> {
        self.values
            .par_iter()
            .map(|v| f32::from_bits(v.load(Ordering::Relaxed)))
            .collect()
    }

    /// [`Film::to_rgb_f32`], or [`OutOfMemory`].
    pub fn try_to_rgb_f32(&self) -> Result<Vec<f32>, OutOfMemory> {
        let mut out = Vec::new();
        self.rgb_f32_into(&mut out)?;
        Ok(out)
    }

    /// [`Film::to_rgb8`], or [`OutOfMemory`].
    pub fn try_to_rgb8(&self) -> Result<Vec<u8>, OutOfMemory> {
        let mut out = Vec::new();
        self.rgb8_into(&mut out)?;
        Ok(out)
    }

    /// [`Film::to_rgb_f32`] into `out` (cleared first), reusing its allocation.
    pub fn rgb_f32_into(&self, out: &mut Vec<f32>) -> Result<(), OutOfMemory> {
        reserve(out, self.values.len())?;
        out.par_extend(
            self.values
                .par_iter()
                .map(|v| f32::from_bits(v.load(Ordering::Relaxed))),
        );
        Ok(())
    }

    /// [`Film::to_rgb8`] into `out` (cleared first), reusing its allocation.
    pub fn rgb8_into(&self, out: &mut Vec<u8>) -> Result<(), OutOfMemory> {
        reserve(out, self.values.len())?;
        out.par_extend(
            self.values
                .par_iter()
                .map(|v| to_u8(f32::from_bits(v.load(Ordering::Relaxed)))),
        );
        Ok(())
    }

    /// The current image as an [`Image`].
    pub fn to_image(&self) -> Image {
        Image {
            width: self.width(),
            height: self.height(),
            rgb: self.to_rgb_f32(),
        }
    }

    /// The current image in 8-bit RGB, clamped to [0, 1], no gamma: [`Film::to_image`] then
    /// [`Image::to_rgb8`] in one pass. Parallel: a memory-bound pass over the film, whose
    /// output does not depend on the split.
    pub fn to_rgb8(&self) -> Vec<u8> {
        self.values
            .par_iter()
            .map(|v| to_u8(f32::from_bits(v.load(Ordering::Relaxed))))
            .collect()
    }
}

/// The most contributions one slot of a tile's sums receives: each of a sample's object rays (at
/// most its ray budget) adds one colour (the immediate one, the background or the diffuse one)
/// and at most one light ray per light, and a slot sums at most every sample of one pixel.
const MAX_ADDS: u128 = MAX_SAMPLES as u128 * RAYS_PER_SAMPLE as u128 * (1 + MAX_LIGHTS as u128);

// Each contribution is at most 2^80 ([`to_fixed`]'s cap), so a slot's sum stays below
// `MAX_ADDS · 2^80`, about 2^119: inside a u128.
const _: () = assert!(MAX_ADDS < 1 << 48);

/// A worker's private sums for one tile.
#[derive(Debug, Default)]
pub(crate) struct TileSums {
    pub sums: Vec<u128>,
}

impl TileSums {
    /// Clears to `pixels` black pixels, reusing the allocation.
    pub fn reset(&mut self, pixels: usize) {
        self.sums.clear();
        self.sums.resize(3 * pixels, 0);
    }

    /// Adds a contribution to pixel `pixel` of the tile. The sums cannot overflow
    /// ([`MAX_ADDS`]), so they add without saturating. Inlined into the tracer's loop
    /// (`isa.rs`).
    #[inline(always)]
    pub fn add(&mut self, pixel: u32, c: Vec3) {
        let i = 3 * pixel as usize;
        if let Some(s) = self.sums.get_mut(i..i + 3) {
            s[0] += to_fixed(c.x);
            s[1] += to_fixed(c.y);
            s[2] += to_fixed(c.z);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_point_and_eight_bit() {
        assert_eq!(to_fixed(1.0), 1 << 48);
        assert_eq!(to_fixed(0.75), 3 << 46);
        assert_eq!(to_fixed(-1.0), 0);
        assert_eq!(to_fixed(0.0), 0);
        assert_eq!(to_fixed(f32::NAN), 0);
        assert_eq!(to_fixed(f32::INFINITY), 1 << 80);
        assert_eq!(to_fixed(1e30), 1 << 80);
        // 2^15 and 2^31 · (1 + 2^-23), past the i64 path: the significand shifted left by
        // 15 − 23 + 48 and by 31 − 23 + 48; from 2^32 up, the cap.
        assert_eq!(to_fixed(32768.0), 1 << 63);
        assert_eq!(to_fixed(f32::from_bits(0x4f00_0001)), 0x80_0001 << 56);
        assert_eq!(to_fixed(4_294_967_296.0), 1 << 80);
        // Just below 2^15, on the i64 path.
        assert_eq!(to_fixed(32767.998), 0xff_ffff << 39);
        // 2^-49 is half a unit: rounds up; 2^-50 rounds down; 3·2^-50 rounds to 1.
        assert_eq!(to_fixed(2f32.powi(-49)), 1);
        assert_eq!(to_fixed(2f32.powi(-50)), 0);
        assert_eq!(to_fixed(3.0 * 2f32.powi(-50)), 1);
        assert_eq!(to_fixed(f32::MIN_POSITIVE), 0);
        assert_eq!(to_u8(0.5), 128);
        assert_eq!(to_u8(2.0), 255);
        assert_eq!(to_u8(f32::NAN), 0);
    }

    /// The integer steps against the definition in f64: `x · 2^48` is exact in f64 for every
    /// f32, and so is adding ½ below 2^52, so `floor(x · 2^48 + ½)` there is the rounding half
    /// up. Every 65,521st bit pattern (all signs and exponents) and each exponent's first and
    /// last patterns.
    #[test]
    fn fixed_point_is_the_rounded_product_for_every_kind_of_float() {
        let want = |x: f32| -> u128 {
            let y = f64::from(x) * FIXED_ONE;
            if !(y > 0.0) {
                0
            } else if y < 4_503_599_627_370_496.0 {
                (y + 0.5).floor() as u128
            } else if y < 1.2089258196146292e24 {
                // From 2^52 up, y is an integer; below 2^80 it is the value itself.
                y as u128
            } else {
                1 << 80
            }
        };
        let edges = (0..512u32).flat_map(|e| [e << 23, (e << 23) | 0x7f_ffff]);
        for bits in (0..=u32::MAX).step_by(65_521).chain(edges) {
            let x = f32::from_bits(bits);
            assert_eq!(to_fixed(x), want(x), "{bits:#010x} ({x:e})");
        }
    }

    #[test]
    fn a_film_too_large_for_memory_is_an_error() {
        // 3 × 2^32 × 2^32 channel values: more than any address space holds.
        let e = Film::try_new(u32::MAX, u32::MAX, 1).unwrap_err();
        assert_eq!(e.bytes, u64::MAX);
        let e = try_buffer::<u64>(usize::MAX / 4, |_| {}).unwrap_err();
        assert_eq!(e.bytes, u64::MAX);
        assert!(Film::try_new(4, 3, 1).is_ok());
    }

    #[test]
    fn publish_and_read_back() {
        let film = Film::new(4, 3, 2);
        let mut t = TileSums::default();
        t.reset(4);
        t.add(0, Vec3::new(1.0, 0.5, 0.25));
        t.add(3, Vec3::splat(2.0));
        film.publish(1, 1, 2, &t.sums);
        let rgb = film.to_rgb_f32();
        let at = |x: usize, y: usize| &rgb[3 * (y * 4 + x)..3 * (y * 4 + x) + 3];
        assert_eq!(at(1, 1), &[0.5, 0.25, 0.125]);
        assert_eq!(at(2, 2), &[1.0, 1.0, 1.0]);
        assert_eq!(at(0, 0), &[0.0, 0.0, 0.0]);
    }

    /// A window's film takes frame coordinates and holds only its own pixels.
    #[test]
    fn a_window_is_addressed_in_frame_coordinates() {
        let window = Region {
            x0: 10,
            y0: 20,
            x1: 13,
            y1: 22,
        };
        let film = Film::try_for_window(window, 1).unwrap();
        assert_eq!((film.width(), film.height()), (3, 2));
        let mut t = TileSums::default();
        t.reset(1);
        t.add(0, Vec3::new(0.25, 0.5, 1.0));
        film.publish(12, 21, 1, &t.sums);
        let rgb = film.to_rgb_f32();
        assert_eq!(rgb.len(), 3 * 6);
        assert_eq!(&rgb[15..18], &[0.25, 0.5, 1.0]);
        assert!(rgb[..15].iter().all(|&v| v == 0.0));
    }
}
