//! The blocks of the language, each declared once: the declaration gives its schema rows (name,
//! type, whether required, allowed range, default, one line of documentation), a typed struct
//! with the defaults filled in, and the reads between them. The checker validates a block
//! against the rows and reads the struct; a misspelt property in the code is a compile error,
//! and the language server's hover reads the same rows, so they cannot drift apart.
//!
//! Defaults are not written here but taken from `scene.rs`, the one place that says what an
//! unset property means.

use std::rc::Rc;

use glam::DVec3;

use crate::check::value::{Type, Value};
use crate::limits::{MAX_DEPTH, MAX_DIMENSION, MAX_SAMPLES};
use crate::scene::{DEFAULT_CAMERA, DEFAULT_MATERIAL, DEFAULT_SETTINGS, Epsilon, Light, Material};
use crate::source::Span;

/// What values a property allows beyond its type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Range {
    /// Anything of the type.
    Any,
    /// Greater than zero.
    Positive,
    /// Zero or more.
    NonNegative,
    /// In [0, 1].
    Unit,
    /// A vector that is not zero.
    NonZero,
    /// A whole number in [lo, hi].
    Int(u32, u32),
    /// In the open interval (0, 180): a field of view.
    Fov,
    /// In [0, 90], or exactly 180: a spot cutoff (OpenGL's rule).
    SpotCutoff,
    /// Constant, linear and quadratic attenuation: none negative, not all zero.
    Attenuation,
    /// A position (or a plane's offset): every component within ±[`crate::limits::MAX_COORDINATE`].
    Coordinate,
    /// A length: greater than zero and at most [`crate::limits::MAX_COORDINATE`].
    Length,
}

impl Range {
    /// The allowed values in words, for documentation and hover ("" for any).
    pub fn describe(self) -> String {
        match self {
            Range::Any => String::new(),
            Range::Positive => "> 0".into(),
            Range::NonNegative => "≥ 0".into(),
            Range::Unit => "0 to 1".into(),
            Range::NonZero => "non-zero".into(),
            Range::Int(lo, hi) => format!("{lo} to {hi}"),
            Range::Fov => "0 < fov < 180".into(),
            Range::SpotCutoff => "0 to 90, or exactly 180".into(),
            Range::Attenuation => "each ≥ 0, not all 0".into(),
            Range::Coordinate => "within ±1e18".into(),
            Range::Length => "> 0, ≤ 1e18".into(),
        }
    }
}

/// One property of a block: a schema row.
#[derive(Clone, Copy, Debug)]
pub struct Prop {
    /// Its name.
    pub name: &'static str,
    /// Its type.
    pub ty: Type,
    /// Whether a block without it is an error.
    pub required: bool,
    /// The values allowed.
    pub range: Range,
    /// Its default, if it has one (required and some optional properties have none).
    pub default: Option<fn() -> Value>,
    /// One line of documentation.
    pub doc: &'static str,
}

/// A block's properties.
#[derive(Clone, Copy, Debug)]
pub struct Schema {
    /// The block as messages name it (`sphere`).
    pub keyword: &'static str,
    /// Its properties, in documentation order.
    pub props: &'static [Prop],
}

impl Schema {
    /// The slot of the property called `name`, if the block has one.
    pub fn slot(&self, name: &str) -> Option<usize> {
        self.props.iter().position(|p| p.name == name)
    }
}

/// The most properties any block has.
pub const MAX_PROPS: usize = 13;

/// Where a property is written: its name and its value.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct At {
    /// The property name.
    pub name: Span,
    /// The value.
    pub value: Span,
}

/// The checked values of one block, by schema slot, for a block of at most `N` properties
/// (sized per block, so that a sphere's three are not carried in a table of twelve).
#[derive(Clone, Debug)]
pub struct Slots<const N: usize> {
    values: [Option<(Value, At)>; N],
}

impl<const N: usize> Default for Slots<N> {
    fn default() -> Self {
        Slots {
            values: [const { None }; N],
        }
    }
}

impl<const N: usize> Slots<N> {
    /// The value in a slot, and where it is written.
    pub fn get(&self, slot: usize) -> Option<(&Value, At)> {
        self.values
            .get(slot)?
            .as_ref()
            .map(|(value, at)| (value, *at))
    }

    /// Fills a slot (one of the `N`: the schema has at most `N` properties).
    pub fn set(&mut self, slot: usize, value: Value, at: At) {
        if let Some(s) = self.values.get_mut(slot) {
            *s = Some((value, at));
        }
    }

    fn read<K: Kind>(&self, slot: usize) -> Option<K::Rust> {
        self.get(slot).and_then(|(v, _)| K::read(v))
    }

    fn at(&self, slot: usize) -> Option<At> {
        self.get(slot).map(|(_, at)| at)
    }
}

/// Slots for any light: the most properties a light has.
pub const LIGHT_SLOTS: usize = 8;

/// A material as a block holds it: a name, resolved when the file is done (materials may be
/// declared after their use), or one written in place.
#[derive(Clone, Debug, PartialEq)]
pub enum MaterialValue {
    /// The id of a name.
    Named(u32),
    /// A material written in place.
    Inline(Rc<Material>),
}

/// A property type: what a value of it is in Rust, and the conversions.
pub trait Kind {
    /// The Rust type of a checked value.
    type Rust;
    /// The language type.
    const TYPE: Type;
    /// The Rust value of a language value (one of [`Kind::TYPE`]).
    fn read(value: &Value) -> Option<Self::Rust>;
    /// The language value of a Rust value (for showing defaults).
    fn value(x: &Self::Rust) -> Value;
}

macro_rules! kind {
    ($(#[$doc:meta])* $name:ident: $rust:ty = $ty:expr; $pat:pat => $read:expr; $x:ident => $value:expr) => {
        $(#[$doc])*
        pub struct $name;
        impl Kind for $name {
            type Rust = $rust;
            const TYPE: Type = $ty;
            fn read(value: &Value) -> Option<$rust> {
                match value {
                    $pat => Some($read),
                    _ => None,
                }
            }
            fn value($x: &$rust) -> Value {
                $value
            }
        }
    };
}

kind!(/// A number.
    Number: f64 = Type::Number; Value::Number(x) => *x; x => Value::Number(*x));
kind!(/// A whole number (range-checked into `u32` by its [`Range::Int`]).
    Integer: u32 = Type::Integer; Value::Number(x) => *x as u32; x => Value::Number(f64::from(*x)));
kind!(/// A vector.
    Vector: DVec3 = Type::Vector; Value::Vector(v) => *v; v => Value::Vector(*v));
kind!(/// A colour.
    Color: DVec3 = Type::Color; Value::Color(c) => *c; c => Value::Color(*c));
kind!(/// A boolean.
    Bool: bool = Type::Bool; Value::Bool(b) => *b; b => Value::Bool(*b));

/// A material: a name or one written in place.
pub struct MaterialKind;

impl Kind for MaterialKind {
    type Rust = MaterialValue;
    const TYPE: Type = Type::Material;
    fn read(value: &Value) -> Option<MaterialValue> {
        match value {
            Value::Name(id) => Some(MaterialValue::Named(*id)),
            Value::Material(m) => Some(MaterialValue::Inline(m.clone())),
            _ => None,
        }
    }
    fn value(x: &MaterialValue) -> Value {
        match x {
            MaterialValue::Named(id) => Value::Name(*id),
            MaterialValue::Inline(m) => Value::Material(m.clone()),
        }
    }
}

/// A number or `auto`: an epsilon.
pub struct NumberOrAuto;

impl Kind for NumberOrAuto {
    type Rust = Epsilon;
    const TYPE: Type = Type::NumberOrAuto;
    fn read(value: &Value) -> Option<Epsilon> {
        match *value {
            Value::Number(e) => Some(Epsilon::Fixed(e)),
            Value::Auto => Some(Epsilon::Auto),
            _ => None,
        }
    }
    fn value(x: &Epsilon) -> Value {
        match x {
            Epsilon::Auto => Value::Auto,
            Epsilon::Fixed(e) => Value::Number(*e),
        }
    }
}

/// The Rust type of a property, by presence.
macro_rules! field_type {
    ($kind:ident, required) => { <$kind as Kind>::Rust };
    ($kind:ident, optional) => { Option<<$kind as Kind>::Rust> };
    ($kind:ident, default = $default:expr) => { <$kind as Kind>::Rust };
}

/// A property's value read from its slot (`?` in a `read` for a missing required one).
macro_rules! field_read {
    ($slots:ident, $slot:expr, $kind:ident, required) => {
        $slots.read::<$kind>($slot)?
    };
    ($slots:ident, $slot:expr, $kind:ident, optional) => {
        $slots.read::<$kind>($slot)
    };
    ($slots:ident, $slot:expr, $kind:ident, default = $default:expr) => {
        $slots.read::<$kind>($slot).unwrap_or($default)
    };
}

macro_rules! field_required {
    (required) => {
        true
    };
    ($($other:tt)*) => {
        false
    };
}

macro_rules! field_default {
    ($kind:ident, default = $default:expr) => {
        Some(|| <$kind as Kind>::value(&$default))
    };
    ($kind:ident, $($other:tt)*) => {
        None
    };
}

/// Declares a block: its schema constant, its typed struct (and the struct of where each
/// property is written), and the read from checked slots.
macro_rules! block {
    (
        $(#[doc = $doc:literal])*
        $schema:ident = $name:ident, $at:ident, $keyword:literal {
            $(
                #[doc = $pdoc:literal]
                $field:ident: $kind:ident [$($presence:tt)+] $range:expr;
            )*
        }
    ) => {
        $(#[doc = $doc])*
        pub const $schema: Schema = Schema {
            keyword: $keyword,
            props: &[$(Prop {
                name: stringify!($field),
                ty: <$kind as Kind>::TYPE,
                required: field_required!($($presence)+),
                range: $range,
                default: field_default!($kind, $($presence)+),
                doc: $pdoc.trim_ascii(),
            }),*],
        };

        $(#[doc = $doc])*
        #[derive(Clone, Debug, PartialEq)]
        pub struct $name {
            $(#[doc = $pdoc] pub $field: field_type!($kind, $($presence)+),)*
            /// Where each property is written, if it is.
            pub at: $at,
        }

        /// Where each property of the block is written, if it is.
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        pub struct $at {
            $(#[doc = $pdoc] pub $field: Option<At>,)*
        }

        impl $name {
            /// The block from its checked slots; `None` if a required property is missing.
            #[allow(unused_assignments)]
            pub fn read<const N: usize>(slots: &Slots<N>) -> Option<Self> {
                let mut slot = 0;
                let mut at = $at::default();
                $(
                    let $field = field_read!(slots, slot, $kind, $($presence)+);
                    at.$field = slots.at(slot);
                    slot += 1;
                )*
                Some($name { $($field,)* at })
            }
        }
    };
}

block! {
    /// `render { }`: how to render; the command line's flags override it.
    RENDER = RenderBlock, RenderAt, "render" {
        /// Image width in pixels.
        width: Integer [default = DEFAULT_SETTINGS.width] Range::Int(1, MAX_DIMENSION);
        /// Image height in pixels.
        height: Integer [default = DEFAULT_SETTINGS.height] Range::Int(1, MAX_DIMENSION);
        /// Anti-aliasing samples per pixel.
        samples: Integer [default = DEFAULT_SETTINGS.samples] Range::Int(1, MAX_SAMPLES);
        /// Adaptive supersampling: more samples only where colours differ by more than this.
        adaptive: Number [default = DEFAULT_SETTINGS.adaptive] Range::Unit;
        /// Bounces after the eye ray (eye rays have depth 0).
        max_depth: Integer [default = DEFAULT_SETTINGS.max_depth] Range::Int(0, MAX_DEPTH);
        /// A ray whose largest weight component is below this is not traced; 0 turns it off.
        cutoff: Number [default = DEFAULT_SETTINGS.cutoff] Range::Unit;
        /// Secondary-ray origin offset: `auto`, or a distance along the normal in scene units.
        epsilon: NumberOrAuto [default = DEFAULT_SETTINGS.epsilon] Range::NonNegative;
        /// Colour of rays that hit nothing.
        background: Color [default = DEFAULT_SETTINGS.background] Range::Any;
        /// Global ambient light (OpenGL's `GL_LIGHT_MODEL_AMBIENT`).
        ambient: Color [default = DEFAULT_SETTINGS.ambient] Range::Any;
        /// `false`: no light rays; each hit adds its material's diffuse colour.
        lighting: Bool [default = DEFAULT_SETTINGS.lighting] Range::Any;
        /// `false`: light rays are never blocked.
        shadows: Bool [default = DEFAULT_SETTINGS.shadows] Range::Any;
        /// Whether reflection rays are traced.
        reflections: Bool [default = DEFAULT_SETTINGS.reflections] Range::Any;
        /// Whether refraction rays are traced.
        refractions: Bool [default = DEFAULT_SETTINGS.refractions] Range::Any;
    }
}

block! {
    /// `camera { }`: a pinhole camera.
    CAMERA = CameraBlock, CameraAt, "camera" {
        /// Eye position.
        eye: Vector [required] Range::Coordinate;
        /// The point at the image centre.
        look_at: Vector [required] Range::Coordinate;
        /// Up hint; need not be unit or perpendicular to the view.
        up: Vector [default = DEFAULT_CAMERA.up] Range::NonZero;
        /// Vertical field of view in degrees.
        fov: Number [default = DEFAULT_CAMERA.fov] Range::Fov;
    }
}

block! {
    /// `material NAME { }`: an OpenGL-style Phong material with reflection and refraction.
    MATERIAL = MaterialBlock, MaterialAt, "material" {
        /// Reflects ambient light (`GL_AMBIENT`).
        ambient: Color [default = DEFAULT_MATERIAL.ambient] Range::Any;
        /// Reflects diffuse light (`GL_DIFFUSE`).
        diffuse: Color [default = DEFAULT_MATERIAL.diffuse] Range::Any;
        /// Reflects specular light (`GL_SPECULAR`).
        specular: Color [default = DEFAULT_MATERIAL.specular] Range::Any;
        /// Emitted colour (`GL_EMISSION`).
        emission: Color [default = DEFAULT_MATERIAL.emission] Range::Any;
        /// Specular exponent (`GL_SHININESS`); not capped at 128 as in OpenGL.
        shininess: Number [default = DEFAULT_MATERIAL.shininess] Range::NonNegative;
        /// Weight of the mirror ray.
        reflectivity: Number [default = DEFAULT_MATERIAL.reflectivity] Range::Unit;
        /// Weight of the refracted ray, and factor on light rays passing through; 0 is opaque.
        transparency: Number [default = DEFAULT_MATERIAL.transparency] Range::Unit;
        /// Index of refraction.
        ior: Number [default = DEFAULT_MATERIAL.ior] Range::Positive;
    }
}

block! {
    /// `light point { }`: a light radiating in all directions.
    POINT_LIGHT = PointLightBlock, PointLightAt, "light point" {
        /// Position.
        position: Vector [default = Light::POSITION] Range::Coordinate;
        /// Ambient intensity (attenuated, never shadowed).
        ambient: Color [default = Light::AMBIENT] Range::Any;
        /// Diffuse intensity.
        diffuse: Color [default = Light::DIFFUSE] Range::Any;
        /// Specular intensity.
        specular: Color [default = Light::SPECULAR] Range::Any;
        /// `(kc, kl, kq)`: intensity × 1 / (kc + kl·d + kq·d²); (1, 0, 0) is no fall-off.
        attenuation: Vector [default = Light::ATTENUATION] Range::Attenuation;
    }
}

block! {
    /// `light spot { }`: a point light limited to a cone.
    SPOT_LIGHT = SpotLightBlock, SpotLightAt, "light spot" {
        /// Position.
        position: Vector [default = Light::POSITION] Range::Coordinate;
        /// Axis of the cone; normalised.
        direction: Vector [default = Light::DIRECTION] Range::NonZero;
        /// Half-angle of the cone in degrees; 180 means no cone (OpenGL's rule).
        cutoff: Number [default = Light::CUTOFF] Range::SpotCutoff;
        /// Inside the cone the intensity is × max(cos θ, 0)^exponent, θ the angle from the axis.
        exponent: Number [default = Light::EXPONENT] Range::NonNegative;
        /// Ambient intensity (attenuated, never shadowed).
        ambient: Color [default = Light::AMBIENT] Range::Any;
        /// Diffuse intensity.
        diffuse: Color [default = Light::DIFFUSE] Range::Any;
        /// Specular intensity.
        specular: Color [default = Light::SPECULAR] Range::Any;
        /// `(kc, kl, kq)`: intensity × 1 / (kc + kl·d + kq·d²); (1, 0, 0) is no fall-off.
        attenuation: Vector [default = Light::ATTENUATION] Range::Attenuation;
    }
}

block! {
    /// `light directional { }`: a light infinitely far away.
    DIRECTIONAL_LIGHT = DirectionalLightBlock, DirectionalLightAt, "light directional" {
        /// The direction the light travels in; normalised.
        direction: Vector [default = Light::DIRECTION] Range::NonZero;
        /// Ambient intensity (never shadowed).
        ambient: Color [default = Light::AMBIENT] Range::Any;
        /// Diffuse intensity.
        diffuse: Color [default = Light::DIFFUSE] Range::Any;
        /// Specular intensity.
        specular: Color [default = Light::SPECULAR] Range::Any;
    }
}

block! {
    /// `sphere { }`
    SPHERE = SphereBlock, SphereAt, "sphere" {
        /// Centre.
        center: Vector [required] Range::Coordinate;
        /// Radius.
        radius: Number [required] Range::Length;
        /// A declared material; without it, the default material.
        material: MaterialKind [optional] Range::Any;
    }
}

block! {
    /// `plane { }`: the points `p` with `normal · p = offset`.
    PLANE = PlaneBlock, PlaneAt, "plane" {
        /// Normalised; points to the outside (a transparent plane bounds a medium behind it).
        normal: Vector [required] Range::NonZero;
        /// `normal · p = offset`, with `normal` as written; not with `point`. Default 0.
        offset: Number [optional] Range::Any;
        /// A point on the plane; not with `offset`.
        point: Vector [optional] Range::Coordinate;
        /// A declared material; without it, the default material.
        material: MaterialKind [optional] Range::Any;
    }
}

/// The light kinds and their properties.
pub const LIGHT_KINDS: &[(&str, Schema)] = &[
    ("point", POINT_LIGHT),
    ("spot", SPOT_LIGHT),
    ("directional", DIRECTIONAL_LIGHT),
];

/// Every block, for the documentation test and the language server.
pub const ALL: &[Schema] = &[
    RENDER,
    CAMERA,
    MATERIAL,
    POINT_LIGHT,
    SPOT_LIGHT,
    DIRECTIONAL_LIGHT,
    SPHERE,
    PLANE,
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_schema_exceeds_the_slot_array() {
        for schema in ALL {
            assert!(schema.props.len() <= MAX_PROPS, "{}", schema.keyword);
        }
        for (kind, schema) in LIGHT_KINDS {
            assert!(schema.props.len() <= LIGHT_SLOTS, "light {kind}");
        }
    }

    #[test]
    fn reads_fill_in_defaults_from_the_scene() {
        let material = MaterialBlock::read(&Slots::<8>::default()).expect("nothing is required");
        assert_eq!(material.ior, DEFAULT_MATERIAL.ior);
        assert_eq!(material.ambient, DEFAULT_MATERIAL.ambient);
        assert!(SphereBlock::read(&Slots::<3>::default()).is_none());
        let mut slots = Slots::<3>::default();
        let at = At::default();
        slots.set(0, Value::Vector(DVec3::ONE), at);
        slots.set(1, Value::Number(2.0), at);
        let sphere = SphereBlock::read(&slots).expect("both required properties");
        assert_eq!(
            (sphere.center, sphere.radius, sphere.material),
            (DVec3::ONE, 2.0, None)
        );
        assert_eq!(sphere.at.radius, Some(at));
        assert_eq!(sphere.at.material, None);
    }

    #[test]
    fn rows_show_their_defaults() {
        let ior = MATERIAL.props[MATERIAL.slot("ior").unwrap()];
        assert_eq!(ior.default.map(|f| f()), Some(Value::Number(1.0)));
        assert!(SPHERE.props[0].required && SPHERE.props[0].default.is_none());
        assert_eq!(RENDER.props[0].doc, "Image width in pixels.");
    }
}
