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

/// Normalises a direction, or reports one too short or too long to normalise in f64.
pub fn unit(
    v: DVec3,
    at: Option<At>,
    keyword: Span,
    property: &'static str,
    report: &mut impl Sink,
) -> Option<DVec3> {
    let length = v.length();
    let unit = v / length;
    if length.is_normal() && unit.is_finite() && unit != DVec3::ZERO {
        return Some(unit);
    }
    report.problem(CheckError::CannotNormalise {
        property,
        length,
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
        (Some(offset), _, _, _) => offset / b.normal.length(),
        (None, Some(point), _, _) => normal.dot(point),
        (None, None, _, _) => 0.0,
    };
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
