//! Block checking: a block's properties against its schema (unknown, duplicate, mistyped,
//! out-of-range and missing properties), and the checks that need several properties at once
//! (a camera that cannot see, a plane given two ways, a material that gains energy).

use glam::DVec3;

use crate::check::error::{CheckError, OutOfRange, PropertyHelp};
use crate::check::eval::Evaluator;
use crate::check::report::Sink;
use crate::check::schema::{
    At, CameraBlock, DirectionalLightBlock, LIGHT_KINDS, LIGHT_SLOTS, MaterialBlock, PlaneBlock,
    PointLightBlock, Prop, Range, Schema, Slots, SpotLightBlock,
};
use crate::check::value::{Type, Value};
use crate::diag::closest;
use crate::limits::MAX_COORDINATE;
use crate::scene::{Camera, Light, LightKind, Material};
use crate::source::Span;
use crate::syntax::ast::{Block, BlockKind};

impl<'s> Evaluator<'_, 's> {
    /// Evaluates a block's properties against `schema` into slots. `None` if anything was
    /// wrong (and reported); `block_name` names the block in messages (`` `sphere` ``).
    pub fn block<const N: usize>(
        &mut self,
        block: &Block<'s>,
        schema: &Schema,
        block_name: &str,
    ) -> Option<Slots<N>> {
        debug_assert!(schema.props.len() <= N, "slots for {}", schema.keyword);
        let mut slots = Slots::default();
        let mut ok = !block.had_errors;
        for property in &block.properties {
            let name = property.name;
            let Some(slot) = schema.slot(name.name) else {
                self.error(CheckError::UnknownProperty {
                    name: name.name.to_string(),
                    span: name.span,
                    block: block_name.to_string(),
                    help: unknown_property_help(name.name, schema, block.kind),
                });
                ok = false;
                continue;
            };
            let prop = schema.props[slot];
            if let Some((_, earlier)) = slots.get(slot) {
                self.error(CheckError::DuplicateProperty {
                    name: prop.name,
                    span: name.span,
                    earlier: earlier.name,
                });
                ok = false;
                continue;
            }
            let span = property.value.span;
            let checked = self
                .eval(&property.value)
                .and_then(|value| self.typed(value, prop, span))
                .filter(|value| in_range(value, prop, span, self));
            match checked {
                Some(value) => slots.set(
                    slot,
                    value,
                    At {
                        name: name.span,
                        value: span,
                    },
                ),
                None => ok = false,
            }
        }
        if !ok {
            // Quiet about missing properties: the block's other errors may be the same
            // problem (a misspelt required property).
            return None;
        }
        let missing: Vec<&'static str> = schema
            .props
            .iter()
            .enumerate()
            .filter(|(i, p)| p.required && slots.get(*i).is_none())
            .map(|(_, p)| p.name)
            .collect();
        if !missing.is_empty() {
            self.error(CheckError::MissingProperty {
                block: block_name.to_string(),
                keyword: block.kind.keyword(),
                span: block.keyword,
                missing,
            });
            return None;
        }
        Some(slots)
    }

    /// Checks a value against the property's type.
    fn typed(&mut self, value: Value, prop: Prop, span: Span) -> Option<Value> {
        let ok = match (prop.ty, &value) {
            (Type::Number | Type::Integer, Value::Number(_)) => true,
            (Type::NumberOrAuto, Value::Number(_) | Value::Auto) => true,
            (Type::Vector, Value::Vector(_)) => true,
            (Type::Color, Value::Color(_)) => true,
            (Type::Bool, Value::Bool(_)) => true,
            (Type::Material, Value::Name(id)) => {
                self.names.use_as_material(*id, Some(span));
                true
            }
            (Type::Material, Value::Material(_)) => true,
            (_, Value::Name(id)) => {
                self.not_a_value(*id, span);
                return None;
            }
            _ => false,
        };
        if !ok {
            self.error(CheckError::WrongType {
                property: prop.name,
                expected: prop.ty,
                found: value.ty(),
                shown: value.components(),
                span,
            });
            return None;
        }
        if let (Type::Integer, Value::Number(x)) = (prop.ty, &value)
            && x.fract() != 0.0
        {
            self.error(CheckError::PropertyNotInteger {
                property: prop.name,
                found: *x,
                span,
            });
            return None;
        }
        Some(value)
    }
}

/// Checks a typed value against the property's range.
fn in_range(value: &Value, prop: Prop, span: Span, report: &mut impl Sink) -> bool {
    let problem = match (prop.range, value) {
        (_, Value::Color(c)) if c.min_element() < 0.0 => Some(OutOfRange::NegativeColor(*c)),
        (Range::Positive, &Value::Number(x)) if x <= 0.0 => Some(OutOfRange::NotPositive(x)),
        (Range::NonNegative, &Value::Number(x)) if x < 0.0 => Some(OutOfRange::Negative(x)),
        (Range::Unit, &Value::Number(x)) if !(0.0..=1.0).contains(&x) => {
            Some(OutOfRange::NotUnit(x))
        }
        (Range::NonZero, Value::Vector(v)) if *v == DVec3::ZERO => Some(OutOfRange::ZeroVector),
        (Range::Int(lo, hi), &Value::Number(x)) if x < f64::from(lo) || x > f64::from(hi) => {
            Some(OutOfRange::Int(lo, hi, x))
        }
        (Range::Fov, &Value::Number(x)) if !(x > 0.0 && x < 180.0) => Some(OutOfRange::Fov(x)),
        (Range::SpotCutoff, &Value::Number(x)) if !((0.0..=90.0).contains(&x) || x == 180.0) => {
            Some(OutOfRange::SpotCutoff(x))
        }
        (Range::Attenuation, Value::Vector(v)) if v.min_element() < 0.0 => {
            Some(OutOfRange::NegativeAttenuation)
        }
        (Range::Attenuation, Value::Vector(v)) if *v == DVec3::ZERO => {
            Some(OutOfRange::ZeroAttenuation)
        }
        (Range::Coordinate, Value::Vector(v)) if v.abs().max_element() > MAX_COORDINATE => {
            let far = if v.x.abs() > MAX_COORDINATE {
                v.x
            } else if v.y.abs() > MAX_COORDINATE {
                v.y
            } else {
                v.z
            };
            Some(OutOfRange::TooFar(far))
        }
        (Range::Coordinate, &Value::Number(x)) if x.abs() > MAX_COORDINATE => {
            Some(OutOfRange::TooFar(x))
        }
        (Range::Length, &Value::Number(x)) if x <= 0.0 => Some(OutOfRange::NotPositive(x)),
        (Range::Length, &Value::Number(x)) if x > MAX_COORDINATE => Some(OutOfRange::TooFar(x)),
        _ => None,
    };
    match problem {
        Some(problem) => {
            report.problem(CheckError::OutOfRange {
                property: prop.name,
                problem,
                span,
            });
            false
        }
        None => true,
    }
}

fn unknown_property_help(name: &str, schema: &Schema, kind: BlockKind) -> PropertyHelp {
    let colourish = matches!(name, "color" | "colour" | "rgb" | "pigment");
    if colourish && schema.slot("diffuse").is_some() {
        return PropertyHelp::Colour;
    }
    if let Some(best) = closest(name, schema.props.iter().map(|p| p.name)) {
        return PropertyHelp::DidYouMean(best);
    }
    if kind == BlockKind::Light
        && let Some((light, _)) = LIGHT_KINDS
            .iter()
            .find(|(_, other)| other.slot(name).is_some())
    {
        return PropertyHelp::OtherLight(light);
    }
    PropertyHelp::List(schema.props.iter().map(|p| p.name).collect())
}

/// The span a property is written at, or the block's keyword.
fn value_or(at: Option<At>, keyword: Span) -> Span {
    at.map_or(keyword, |a| a.value)
}

/// `|v|` as `(scale, rest)` with `|v| = scale · rest`: scaling by the largest component first
/// keeps the squares from overflowing or underflowing (the hypot approach, as in
/// Higham, *Accuracy and Stability of Numerical Algorithms*, §27.8).
fn length_parts(v: DVec3) -> (f64, f64) {
    let scale = v.abs().max_element();
    if scale == 0.0 || !scale.is_finite() {
        return (scale, 1.0);
    }
    (scale, (v / scale).length())
}

/// Normalises a direction, or reports one that has none (zero, or not finite). A vector
/// already of unit length to within rounding is kept as written, so that normalising is
/// idempotent and `--dump scene` reads back to the same bits.
pub fn unit(
    v: DVec3,
    at: Option<At>,
    keyword: Span,
    property: &'static str,
    report: &mut impl Sink,
) -> Option<DVec3> {
    let (scale, rest) = length_parts(v);
    if scale > 0.0 && scale.is_finite() {
        if (v.length_squared() - 1.0).abs() <= 16.0 * f64::EPSILON {
            return Some(v);
        }
        let unit = (v / scale) / rest;
        if unit.is_finite() {
            return Some(unit);
        }
    }
    report.problem(CheckError::CannotNormalise {
        property,
        length: scale * rest,
        span: value_or(at, keyword),
    });
    None
}

/// A camera that can form an image, or a report of why it cannot.
pub fn camera(b: &CameraBlock, keyword: Span, report: &mut impl Sink) -> Camera {
    let camera = Camera {
        eye: b.eye,
        look_at: b.look_at,
        up: b.up,
        fov: b.fov,
    };
    let forward = camera.look_at - camera.eye;
    let eye = value_or(b.at.eye, keyword);
    let look_at = value_or(b.at.look_at, keyword);
    if forward == DVec3::ZERO || !forward.length().is_normal() {
        report.problem(CheckError::EyeAtLookAt {
            look_at,
            point: camera.look_at,
            eye,
        });
        return camera;
    }
    // Parallel when the sine of the angle between them is negligible (or NaN, when `up` is too
    // short to normalise).
    let sin = forward.normalize().cross(camera.up.normalize()).length();
    if sin.is_nan() || sin < 1e-9 {
        // Suggest the axis least aligned with the view direction.
        let f = forward.normalize().abs();
        report.problem(CheckError::UpParallel {
            up: b.at.up.map(|at| (at.value, camera.up)),
            look_at,
            eye,
            suggestion: if f.y < 0.9 { "(0, 1, 0)" } else { "(0, 0, 1)" },
        });
    }
    camera
}

/// The material of a block, warning when its reflectivity and transparency add up to more
/// than 1.
pub fn material(b: &MaterialBlock, keyword: Span, report: &mut impl Sink) -> Material {
    let material = Material {
        ambient: b.ambient,
        diffuse: b.diffuse,
        specular: b.specular,
        emission: b.emission,
        shininess: b.shininess,
        reflectivity: b.reflectivity,
        transparency: b.transparency,
        ior: b.ior,
    };
    material_energy(&material, b, keyword, report);
    material
}

/// Warns when a material's reflectivity and transparency add up to more than 1, labelling
/// where `own` writes them (or its keyword, for values from the defaults or a base).
pub fn material_energy(m: &Material, own: &MaterialBlock, keyword: Span, report: &mut impl Sink) {
    let sum = m.reflectivity + m.transparency;
    if sum > 1.0 {
        report.problem(CheckError::EnergyGain {
            sum,
            reflectivity: value_or(own.at.reflectivity, keyword),
            transparency: value_or(own.at.transparency, keyword),
        });
    }
}

/// A plane's unit normal and offset, or `None` if it is given both ways or cannot be
/// normalised (reported).
pub fn plane(b: &PlaneBlock, keyword: Span, report: &mut impl Sink) -> Option<(DVec3, f64)> {
    let normal = unit(b.normal, b.at.normal, keyword, "normal", report)?;
    let offset = match (b.offset, b.point, b.at.offset, b.at.point) {
        (Some(_), Some(_), Some(offset), Some(point)) => {
            report.problem(CheckError::ConflictingOffsetAndPoint {
                point: point.name,
                offset: offset.name,
            });
            return None;
        }
        // `normal · p = offset` with the normal as written.
        (Some(offset), _, _, _) => {
            let (scale, rest) = length_parts(b.normal);
            offset / scale / rest
        }
        (None, Some(point), _, _) => normal.dot(point),
        (None, None, _, _) => 0.0,
    };
    // The plane's distance from the origin, whatever the normal's length: a coordinate.
    if offset.abs() > MAX_COORDINATE {
        report.problem(CheckError::OutOfRange {
            property: "offset",
            problem: OutOfRange::TooFar(offset),
            span: value_or(b.at.offset, keyword),
        });
        return None;
    }
    Some((normal, offset))
}

/// A light of kind `kind` from its checked slots, with its direction normalised (or reported),
/// and where its position is written.
pub fn light(
    kind: &str,
    slots: &Slots<LIGHT_SLOTS>,
    keyword: Span,
    report: &mut impl Sink,
) -> Option<(Light, Option<At>)> {
    let (mut kind, [ambient, diffuse, specular], direction, at) = match kind {
        "point" => {
            let b = PointLightBlock::read(slots)?;
            let kind = LightKind::Point {
                position: b.position,
                attenuation: b.attenuation,
            };
            (
                kind,
                [b.ambient, b.diffuse, b.specular],
                None,
                b.at.position,
            )
        }
        "spot" => {
            let b = SpotLightBlock::read(slots)?;
            let kind = LightKind::Spot {
                position: b.position,
                direction: b.direction,
                cutoff: b.cutoff,
                exponent: b.exponent,
                attenuation: b.attenuation,
            };
            let direction = Some((b.direction, b.at.direction));
            (
                kind,
                [b.ambient, b.diffuse, b.specular],
                direction,
                b.at.position,
            )
        }
        _ => {
            let b = DirectionalLightBlock::read(slots)?;
            let kind = LightKind::Directional {
                direction: b.direction,
            };
            let direction = Some((b.direction, b.at.direction));
            (kind, [b.ambient, b.diffuse, b.specular], direction, None)
        }
    };
    if let Some((raw, at)) = direction {
        let unit = unit(raw, at, keyword, "direction", report)?;
        if let LightKind::Spot { direction, .. } | LightKind::Directional { direction } = &mut kind
        {
            *direction = unit;
        }
    }
    let light = Light {
        kind,
        ambient,
        diffuse,
        specular,
    };
    Some((light, at))
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    struct Problems(Vec<CheckError>);

    impl Sink for Problems {
        fn problem(&mut self, problem: CheckError) {
            self.0.push(problem);
        }
    }

    fn normalise(v: DVec3) -> Option<DVec3> {
        unit(
            v,
            None,
            Span::default(),
            "normal",
            &mut Problems(Vec::new()),
        )
    }

    #[test]
    fn huge_and_tiny_vectors_have_directions() {
        // (3, 4, 0) / 5 = (0.6, 0.8, 0), at any scale a float can hold.
        for scale in [1e-320, 1e-300, 1.0, 1e300, f64::MAX / 4.0] {
            let u = normalise(DVec3::new(3.0, 4.0, 0.0) * scale).unwrap();
            assert!(
                (u - DVec3::new(0.6, 0.8, 0.0)).abs().max_element() < 1e-15,
                "{scale}: {u}"
            );
        }
        let mut problems = Problems(Vec::new());
        assert!(unit(DVec3::ZERO, None, Span::default(), "normal", &mut problems).is_none());
        assert!(matches!(
            problems.0[..],
            [CheckError::CannotNormalise { length: 0.0, .. }]
        ));
    }

    #[test]
    fn a_huge_normal_keeps_its_plane() {
        // `normal · p = offset` with normal (0, 1e300, 0) and offset 2e300 is y = 2.
        let text = "plane { normal: (0, 1e300, 0), offset: 2e300 }\n\
                    light point { position: (0, 5, 0) }\n\
                    camera { eye: (0, 3, -5), look_at: (0, 0, 0) }";
        let compiled = crate::compile(
            &crate::source::Source::new("t.scene", text),
            &crate::CompileOptions::default(),
        );
        let plane = &compiled.scene.expect("no errors").planes[0];
        assert_eq!((plane.normal, plane.offset), (DVec3::Y, 2.0));
    }

    proptest! {
        #[test]
        fn normalising_twice_changes_nothing(
            x in -1e6f64..1e6, y in -1e6f64..1e6, z in -1e6f64..1e6,
        ) {
            let v = DVec3::new(x, y, z);
            prop_assume!(v != DVec3::ZERO);
            let u = normalise(v).unwrap();
            prop_assert!((u.length() - 1.0).abs() < 4.0 * f64::EPSILON);
            prop_assert_eq!(normalise(u).unwrap(), u);
        }
    }
}
