//! The viewer's render settings: what the "Raytracer" panel edits, as plain data.

use crate::limits::{MAX_DEPTH, MAX_SAMPLES, MAX_VIEW_DIMENSION};
use crate::scene::{Camera, Epsilon, FIXED_EPSILON, RenderSettings, Scene};

/// How much smaller than the chosen resolution the preview renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    /// Every pixel.
    Full,
    /// Half the width and half the height.
    Half,
    /// A quarter of the width and of the height.
    Quarter,
}

impl Scale {
    /// All scales, in the order the panel lists them.
    pub const ALL: [Scale; 3] = [Scale::Full, Scale::Half, Scale::Quarter];

    /// The divisor of width and height.
    pub fn divisor(self) -> u32 {
        match self {
            Scale::Full => 1,
            Scale::Half => 2,
            Scale::Quarter => 4,
        }
    }

    /// The panel's label.
    pub fn label(self) -> &'static str {
        match self {
            Scale::Full => "1",
            Scale::Half => "½",
            Scale::Quarter => "¼",
        }
    }
}

/// Default rays per worker between preview updates: small enough that the first preview of a
/// 640×360 frame appears after a few milliseconds, large enough that publishing tiles costs
/// nothing measurable (`examples/view_timing.rs` measures both on model1).
pub const DEFAULT_RAYS_PER_UPDATE: u64 = 1 << 15;

/// What the "Raytracer" panel edits. It overrides the scene file's `render { }` block.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Chosen width in pixels (before [`Settings::scale`]).
    pub width: u32,
    /// Chosen height in pixels (before [`Settings::scale`]).
    pub height: u32,
    /// Preview scale.
    pub scale: Scale,
    /// Local lighting.
    pub lighting: bool,
    /// Shadows.
    pub shadows: bool,
    /// Reflection rays.
    pub reflections: bool,
    /// Refraction rays.
    pub refractions: bool,
    /// Whether the epsilon is derived automatically ([`Epsilon::Auto`]).
    pub epsilon_auto: bool,
    /// The fixed epsilon used when [`Settings::epsilon_auto`] is off.
    pub epsilon: f64,
    /// Ray weight cutoff.
    pub cutoff: f64,
    /// Bounces after the eye ray.
    pub max_depth: u32,
    /// Samples per pixel (with adaptive sampling, the most a pixel gets).
    pub samples: u32,
    /// Adaptive sampling threshold in [0, 1]; 0 samples every pixel alike.
    pub adaptive: f64,
    /// Rays a worker traces between preview updates.
    pub rays_per_update: u64,
}

impl Settings {
    /// The settings of a scene's `render { }` block, at a scale that keeps the preview width
    /// at most 960 pixels (so a 1080p scene opens at ½ and stays interactive).
    pub fn from_render(s: &RenderSettings) -> Self {
        let scale = if s.width <= 960 {
            Scale::Full
        } else if s.width <= 1920 {
            Scale::Half
        } else {
            Scale::Quarter
        };
        Settings {
            width: s.width,
            height: s.height,
            scale,
            lighting: s.lighting,
            shadows: s.shadows,
            reflections: s.reflections,
            refractions: s.refractions,
            epsilon_auto: matches!(s.epsilon, Epsilon::Auto),
            epsilon: match s.epsilon {
                Epsilon::Auto => FIXED_EPSILON,
                Epsilon::Fixed(e) => e,
            },
            cutoff: s.cutoff,
            max_depth: s.max_depth,
            samples: s.samples,
            adaptive: s.adaptive,
            rays_per_update: DEFAULT_RAYS_PER_UPDATE,
        }
    }

    /// The size of the image actually rendered: the chosen size divided by the scale, each
    /// side clamped to `1..=MAX_VIEW_DIMENSION`.
    pub fn render_size(&self) -> (u32, u32) {
        let d = self.scale.divisor();
        let side = |v: u32| (v.clamp(1, MAX_VIEW_DIMENSION) / d).max(1);
        (side(self.width), side(self.height))
    }

    /// The render settings these stand for, over the scene file's (background and ambient
    /// come from the file). Out-of-range values from the panel are clamped, never passed on.
    pub fn to_render(&self, file: &RenderSettings) -> RenderSettings {
        let (width, height) = self.render_size();
        let finite_non_negative = |v: f64, default: f64| {
            if v.is_finite() && v >= 0.0 {
                v
            } else {
                default
            }
        };
        RenderSettings {
            width,
            height,
            samples: self.samples.clamp(1, MAX_SAMPLES),
            adaptive: finite_non_negative(self.adaptive, 0.0).min(1.0),
            max_depth: self.max_depth.min(MAX_DEPTH),
            cutoff: finite_non_negative(self.cutoff, file.cutoff),
            epsilon: if self.epsilon_auto {
                Epsilon::Auto
            } else {
                Epsilon::Fixed(finite_non_negative(self.epsilon, 0.0))
            },
            background: file.background,
            ambient: file.ambient,
            lighting: self.lighting,
            shadows: self.shadows,
            reflections: self.reflections,
            refractions: self.refractions,
        }
    }

    /// The scene to render: `scene` with these settings and `camera`.
    pub fn apply(&self, scene: &Scene, camera: &Camera) -> Scene {
        let mut out = scene.clone();
        out.settings = self.to_render(&scene.settings);
        out.camera = camera.clone();
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_divides_the_size() {
        let mut s = Settings::from_render(&RenderSettings {
            width: 640,
            height: 360,
            ..RenderSettings::default()
        });
        assert_eq!(s.scale, Scale::Full);
        assert_eq!(s.render_size(), (640, 360));
        s.scale = Scale::Quarter;
        assert_eq!(s.render_size(), (160, 90));
        s.width = 2;
        assert_eq!(s.render_size().0, 1);
    }

    #[test]
    fn large_scenes_open_at_a_smaller_scale() {
        let s = Settings::from_render(&RenderSettings {
            width: 1920,
            height: 1080,
            ..RenderSettings::default()
        });
        assert_eq!(s.scale, Scale::Half);
        assert_eq!(s.render_size(), (960, 540));
    }

    #[test]
    fn bad_panel_values_are_clamped() {
        let file = RenderSettings::default();
        let mut s = Settings::from_render(&file);
        s.samples = 0;
        s.cutoff = f64::NAN;
        s.epsilon_auto = false;
        s.epsilon = -1.0;
        s.width = u32::MAX;
        s.adaptive = f64::INFINITY;
        let r = s.to_render(&file);
        assert_eq!(r.adaptive, 0.0);
        s.adaptive = 2.0;
        assert_eq!(s.to_render(&file).adaptive, 1.0);
        assert_eq!(r.samples, 1);
        assert_eq!(r.cutoff, file.cutoff);
        assert_eq!(r.epsilon, Epsilon::Fixed(0.0));
        assert!(r.width <= MAX_VIEW_DIMENSION);
    }
}
