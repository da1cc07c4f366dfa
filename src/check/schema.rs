//! The properties each block takes: name, type, whether required, and the allowed range.
//!
//! Defaults are not here: they live in `scene.rs` (`Default` impls), which lowering starts from,
//! so there is one place that says what an unset property means.

use crate::check::value::Type;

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
}

/// One property of a block.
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
}

const fn prop(name: &'static str, ty: Type, range: Range) -> Prop {
    Prop {
        name,
        ty,
        required: false,
        range,
    }
}

const fn required(name: &'static str, ty: Type, range: Range) -> Prop {
    Prop {
        name,
        ty,
        required: true,
        range,
    }
}

/// The largest width or height accepted. 16384² pixels of f32 RGB is already 3 GiB.
pub const MAX_DIMENSION: u32 = 16384;
/// The most samples per pixel accepted.
pub const MAX_SAMPLES: u32 = 4096;
/// The deepest `max_depth` accepted: the renderer's media stack and spill stack are sized by it.
pub const MAX_DEPTH: u32 = 64;

/// `render { }`
pub const RENDER: &[Prop] = &[
    prop("width", Type::Integer, Range::Int(1, MAX_DIMENSION)),
    prop("height", Type::Integer, Range::Int(1, MAX_DIMENSION)),
    prop("samples", Type::Integer, Range::Int(1, MAX_SAMPLES)),
    prop("max_depth", Type::Integer, Range::Int(0, MAX_DEPTH)),
    prop("cutoff", Type::Number, Range::Unit),
    prop("epsilon", Type::NumberOrAuto, Range::NonNegative),
    prop("background", Type::Color, Range::Any),
    prop("ambient", Type::Color, Range::Any),
    prop("lighting", Type::Bool, Range::Any),
    prop("shadows", Type::Bool, Range::Any),
    prop("reflections", Type::Bool, Range::Any),
    prop("refractions", Type::Bool, Range::Any),
];

/// `camera { }`
pub const CAMERA: &[Prop] = &[
    required("eye", Type::Vector, Range::Any),
    required("look_at", Type::Vector, Range::Any),
    prop("up", Type::Vector, Range::NonZero),
    prop("fov", Type::Number, Range::Fov),
];

/// `material NAME { }`
pub const MATERIAL: &[Prop] = &[
    prop("ambient", Type::Color, Range::Any),
    prop("diffuse", Type::Color, Range::Any),
    prop("specular", Type::Color, Range::Any),
    prop("emission", Type::Color, Range::Any),
    prop("shininess", Type::Number, Range::NonNegative),
    prop("reflectivity", Type::Number, Range::Unit),
    prop("transparency", Type::Number, Range::Unit),
    prop("ior", Type::Number, Range::Positive),
];

/// `light point { }`
pub const POINT_LIGHT: &[Prop] = &[
    prop("position", Type::Vector, Range::Any),
    prop("ambient", Type::Color, Range::Any),
    prop("diffuse", Type::Color, Range::Any),
    prop("specular", Type::Color, Range::Any),
    prop("attenuation", Type::Vector, Range::Attenuation),
];

/// `light spot { }`
pub const SPOT_LIGHT: &[Prop] = &[
    prop("position", Type::Vector, Range::Any),
    prop("direction", Type::Vector, Range::NonZero),
    prop("cutoff", Type::Number, Range::SpotCutoff),
    prop("exponent", Type::Number, Range::NonNegative),
    prop("ambient", Type::Color, Range::Any),
    prop("diffuse", Type::Color, Range::Any),
    prop("specular", Type::Color, Range::Any),
    prop("attenuation", Type::Vector, Range::Attenuation),
];

/// `light directional { }`
pub const DIRECTIONAL_LIGHT: &[Prop] = &[
    prop("direction", Type::Vector, Range::NonZero),
    prop("ambient", Type::Color, Range::Any),
    prop("diffuse", Type::Color, Range::Any),
    prop("specular", Type::Color, Range::Any),
];

/// `sphere { }`
pub const SPHERE: &[Prop] = &[
    required("center", Type::Vector, Range::Any),
    required("radius", Type::Number, Range::Positive),
    prop("material", Type::Material, Range::Any),
];

/// `plane { }`
pub const PLANE: &[Prop] = &[
    required("normal", Type::Vector, Range::NonZero),
    prop("offset", Type::Number, Range::Any),
    prop("point", Type::Vector, Range::Any),
    prop("material", Type::Material, Range::Any),
];

/// The light kinds and their properties.
pub const LIGHT_KINDS: &[(&str, &[Prop])] = &[
    ("point", POINT_LIGHT),
    ("spot", SPOT_LIGHT),
    ("directional", DIRECTIONAL_LIGHT),
];

/// The most properties any block has (sizes the per-block slot array).
pub const MAX_PROPS: usize = 12;

/// Index of a property in a schema (which is known to have it).
pub fn slot(schema: &[Prop], name: &str) -> usize {
    schema
        .iter()
        .position(|p| p.name == name)
        .unwrap_or(usize::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_schema_exceeds_the_slot_array() {
        for schema in [
            RENDER,
            CAMERA,
            MATERIAL,
            POINT_LIGHT,
            SPOT_LIGHT,
            DIRECTIONAL_LIGHT,
            SPHERE,
            PLANE,
        ] {
            assert!(schema.len() <= MAX_PROPS);
        }
    }
}
