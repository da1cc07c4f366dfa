//! Every problem the checker finds, as a value, and [`CheckError::diag`], the one place that words
//! them. Checking code only decides what is wrong and where; the sentences are all here, one arm
//! per situation, grouped by code.

use glam::DVec3;

use crate::check::value::{Type, fmt_num, fmt_vec};
use crate::diag::{Code, Diag};
use crate::source::Span;

/// What a suggestion for an unknown property says.
#[derive(Clone, Debug, PartialEq)]
pub enum PropertyHelp {
    /// The closest property of the block.
    DidYouMean(&'static str),
    /// `color` and friends in a material.
    Colour,
    /// A property of another kind of light.
    OtherLight(&'static str),
    /// The block's properties, none close.
    List(Vec<&'static str>),
}

/// What a range check found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OutOfRange {
    /// A colour with a negative component.
    NegativeColor(DVec3),
    /// Not greater than zero.
    NotPositive(f64),
    /// Below zero.
    Negative(f64),
    /// Outside [0, 1].
    NotUnit(f64),
    /// The zero vector.
    ZeroVector,
    /// A whole number outside [lo, hi].
    Int(u32, u32, f64),
    /// A field of view outside (0, 180).
    Fov(f64),
    /// A spot cutoff outside [0, 90] and not 180.
    SpotCutoff(f64),
    /// Attenuation with a negative factor.
    NegativeAttenuation,
    /// Attenuation all zero.
    ZeroAttenuation,
    /// A coordinate or length past ±[`crate::limits::MAX_COORDINATE`].
    TooFar(f64),
}

/// A builtin's argument that is outside the function's domain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Domain {
    /// `normalize((0, 0, 0))`
    NormalizeZero,
    /// `pow(-8, 0.5)`
    Pow(f64, f64),
    /// `asin(2)`, `acos(2)`
    NotUnit(&'static str, f64),
    /// `sqrt(-1)`
    SqrtNegative(f64),
    /// `ln(0)`
    LnNotPositive(f64),
}

/// One problem found by the checker.
#[derive(Clone, Debug, PartialEq)]
pub enum CheckError {
    /// `sphere { raduis: 1 }`
    UnknownProperty {
        /// The property as written.
        name: String,
        /// Where.
        span: Span,
        /// The block, as messages name it (`` `sphere` ``, ``material `glass` ``).
        block: String,
        /// What to suggest.
        help: PropertyHelp,
    },
    /// `sphere { radius: 1, radius: 2 }`
    DuplicateProperty {
        /// The property.
        name: &'static str,
        /// The second one.
        span: Span,
        /// The first one.
        earlier: Span,
    },
    /// `sphere { center: (0, 0, 0) }`
    MissingProperty {
        /// The block, as messages name it.
        block: String,
        /// The block's keyword.
        keyword: &'static str,
        /// Where the keyword is.
        span: Span,
        /// The missing properties.
        missing: Vec<&'static str>,
    },
    /// `diffuse: (1, 0, 0)`: a property given a value of another type.
    WrongType {
        /// The property.
        property: &'static str,
        /// What it takes.
        expected: Type,
        /// What it was given.
        found: Type,
        /// The value's formatted components, for the hint (`rgb(1, 0, 0)`).
        shown: Option<[f64; 3]>,
        /// The value.
        span: Span,
    },
    /// `for i in (0, 0, 0)..3`
    RangeBoundNotNumber {
        /// Which bound ("the start of a range").
        what: &'static str,
        /// What it is.
        found: Type,
        /// Where.
        span: Span,
    },
    /// `-true`
    CannotNegate {
        /// What it is.
        found: Type,
        /// The operand.
        span: Span,
    },
    /// `(1, true, 3)`
    ComponentNotNumber {
        /// What it is.
        found: Type,
        /// The component.
        span: Span,
    },
    /// `(1, 2, 3) * (1, 2, 3)`, `rgb(1) + (1, 2, 3)`
    BadOperands {
        /// The operator.
        op: &'static str,
        /// The operands' types.
        types: [Type; 2],
        /// The operator's span.
        span: Span,
        /// The operands' spans.
        operands: [Span; 2],
    },
    /// `length(2)`
    BadArguments {
        /// The function.
        function: &'static str,
        /// What it takes, in words.
        wanted: &'static str,
        /// The function name's span.
        span: Span,
        /// The arguments' types and spans.
        args: Vec<(Type, Span)>,
    },
    /// `!1`
    CannotNot {
        /// What it is.
        found: Type,
        /// The operand.
        span: Span,
    },
    /// `(1, 2, 3) < (1, 2, 3)`, `1 == true`
    BadComparison {
        /// The operator.
        op: &'static str,
        /// The operands' types.
        types: [Type; 2],
        /// The operator's span.
        span: Span,
        /// The operands' spans.
        operands: [Span; 2],
        /// Whether the left operand is itself a comparison (`a < b < c`).
        chained: bool,
    },
    /// `1 && true`
    BadLogic {
        /// The operator.
        op: &'static str,
        /// The operands' types.
        types: [Type; 2],
        /// The operator's span.
        span: Span,
        /// The operands' spans.
        operands: [Span; 2],
    },
    /// `if 1 { ... }`
    ConditionNotBool {
        /// What it is.
        found: Type,
        /// The condition.
        span: Span,
    },
    /// `if c { 1 } else { (1, 2, 3) }`
    BranchTypes {
        /// The branches' types.
        types: [Type; 2],
        /// The branches.
        spans: [Span; 2],
    },
    /// `[]`
    EmptyList {
        /// The list.
        span: Span,
    },
    /// `[1, (1, 2, 3)]`
    MixedList {
        /// The first element's type and span.
        first: (Type, Span),
        /// The first element of another type.
        other: (Type, Span),
    },
    /// `[1, 2][2]`
    IndexOutOfRange {
        /// The index.
        index: f64,
        /// The list's length.
        len: usize,
        /// The index expression.
        span: Span,
        /// The list.
        list: Span,
    },
    /// `[1, 2][0.5]`
    IndexNotInteger {
        /// The index.
        found: f64,
        /// Where.
        span: Span,
    },
    /// `5[0]`, `for x in 5 { }`
    NotAList {
        /// What it is.
        found: Type,
        /// Where.
        span: Span,
        /// What needed a list ("only a list can be indexed").
        need: &'static str,
    },
    /// Lists (with loops) passing the iteration limit.
    ListOverLimit {
        /// The list.
        span: Span,
        /// The limit.
        limit: u64,
    },
    /// `material a: b { }` and `material b: a { }`
    CyclicMaterial {
        /// The materials around the circle, from the first.
        chain: Vec<String>,
        /// The first's base.
        span: Span,
        /// The other bases of the circle.
        others: Vec<Span>,
    },
    /// `glass * 2`, `radius: glass`
    MaterialNotValue {
        /// The material.
        name: String,
        /// Where it is used.
        span: Span,
    },
    /// `radius: r` without a `let r`
    UnknownVariable {
        /// The name.
        name: String,
        /// Where it is used.
        span: Span,
        /// A variable or material close to it.
        suggestion: Option<String>,
        /// Where a variable of this name is bound elsewhere, and whether that was before this
        /// use (in a scope that has closed) rather than after it.
        elsewhere: Option<(Span, bool)>,
        /// Whether it is written where a material could stand (a `let`'s value, a list), not
        /// in arithmetic.
        could_be_material: bool,
    },
    /// `material: glas`
    UnknownMaterial {
        /// The name.
        name: String,
        /// Its first use.
        span: Span,
        /// A declared material close to it.
        suggestion: Option<String>,
    },
    /// `flor(2.5)`
    UnknownFunction {
        /// The name.
        name: String,
        /// Where.
        span: Span,
        /// A builtin close to it.
        suggestion: Option<&'static str>,
    },
    /// `light sun { }`
    UnknownLightKind {
        /// The kind as written.
        name: String,
        /// Where.
        span: Span,
        /// A kind close to it.
        suggestion: Option<&'static str>,
    },
    /// `rgb(1, 2)`
    WrongArgumentCount {
        /// The function.
        function: &'static str,
        /// The counts it takes, in words ("1 or 3 arguments").
        wanted: &'static str,
        /// How many it was given.
        found: usize,
        /// The call.
        span: Span,
    },
    /// `material m {}` twice
    DuplicateMaterial {
        /// The name.
        name: String,
        /// The second declaration.
        span: Span,
        /// The first.
        earlier: Span,
    },
    /// `let x = 1; let x = 2;`
    DuplicateVariable {
        /// The name.
        name: String,
        /// The second binding.
        span: Span,
        /// The first.
        earlier: Span,
    },
    /// Two `camera` blocks.
    DuplicateBlock {
        /// `render` or `camera`.
        keyword: &'static str,
        /// The second.
        span: Span,
        /// The first.
        earlier: Span,
    },
    /// `for i in 0..3 { material m { } }`
    MisplacedItem {
        /// `render`, `camera` or `material`.
        keyword: &'static str,
        /// The keyword.
        span: Span,
        /// Whether it is inside an `if` (else a `for` loop).
        in_if: bool,
    },
    /// `plane { normal: (0, 1, 0), offset: 1, point: (0, 1, 0) }`
    ConflictingOffsetAndPoint {
        /// The `point` name.
        point: Span,
        /// The `offset` name.
        offset: Span,
    },
    /// `(1, 2)`
    BadVector {
        /// Components found.
        count: usize,
        /// The list.
        span: Span,
    },
    /// `1 / 0`
    DivisionByZero {
        /// The divisor.
        divisor: Span,
        /// The operator.
        op: Span,
    },
    /// `sqrt(-1)`
    Domain {
        /// The problem.
        domain: Domain,
        /// The argument or call.
        span: Span,
    },
    /// `1e200 * 1e200`
    NotFinite {
        /// The value, formatted.
        shown: String,
        /// The expression.
        span: Span,
    },
    /// A property outside its range.
    OutOfRange {
        /// The property.
        property: &'static str,
        /// What is wrong.
        problem: OutOfRange,
        /// The value.
        span: Span,
    },
    /// `normal: (1e-300, 0, 0)`
    CannotNormalise {
        /// The property.
        property: &'static str,
        /// Its length.
        length: f64,
        /// The value.
        span: Span,
    },
    /// `samples: 2.5`
    PropertyNotInteger {
        /// The property.
        property: &'static str,
        /// The value.
        found: f64,
        /// Where.
        span: Span,
    },
    /// `for i in 0..1.5`
    BoundNotInteger {
        /// Which bound.
        what: &'static str,
        /// The value.
        found: f64,
        /// Where.
        span: Span,
    },
    /// `eye` = `look_at`
    EyeAtLookAt {
        /// The `look_at` value (or the keyword).
        look_at: Span,
        /// Its value.
        point: DVec3,
        /// The `eye` value (or the keyword).
        eye: Span,
    },
    /// `up` parallel to the view direction.
    UpParallel {
        /// The `up` value and its value, if written.
        up: Option<(Span, DVec3)>,
        /// The `look_at` value.
        look_at: Span,
        /// The `eye` value.
        eye: Span,
        /// An axis to suggest.
        suggestion: &'static str,
    },
    /// A loop that would pass the object or iteration limit.
    LoopOverLimit {
        /// The loop's header.
        span: Span,
        /// What it would do ("bring the scene to 20000000 objects").
        what: String,
        /// The limit.
        limit: u64,
    },
    /// The item or expression at which checking ran out of evaluation steps.
    StepsOverLimit {
        /// Where the limit was reached.
        span: Span,
        /// The limit.
        limit: u64,
    },
    /// An object outside loops that passes the object limit.
    ObjectOverLimit {
        /// The object.
        span: Span,
        /// The limit.
        limit: u64,
    },
    /// One light too many.
    LightOverLimit {
        /// The light.
        span: Span,
        /// The limit.
        limit: u64,
    },
    /// Memory for the objects could not be had.
    OutOfMemory {
        /// The object that did not fit.
        span: Span,
        /// What did not fit: "spheres", "materials written in place".
        what: &'static str,
        /// How many of those were held when it failed.
        count: u64,
        /// The bytes asked for.
        bytes: u64,
    },
    /// One distinct material written in place too many.
    MaterialOverLimit {
        /// The object whose material it is.
        span: Span,
        /// The limit.
        limit: u64,
    },
    /// More planes than the plane limit.
    PlaneOverLimit {
        /// The plane.
        span: Span,
        /// The limit.
        limit: u64,
    },
    /// A material no object uses (warning).
    UnusedMaterial {
        /// The name.
        name: String,
        /// Its declaration.
        span: Span,
    },
    /// A `let` never used (warning).
    UnusedVariable {
        /// The name.
        name: String,
        /// Its binding.
        span: Span,
    },
    /// Objects and no light (warning).
    NoLights {
        /// The first object.
        span: Span,
    },
    /// Objects and no camera (warning).
    NoCamera {
        /// The first item.
        span: Span,
    },
    /// `reflectivity + transparency > 1` (warning).
    EnergyGain {
        /// The sum.
        sum: f64,
        /// The reflectivity (or the keyword).
        reflectivity: Span,
        /// The transparency (or the keyword).
        transparency: Span,
    },
    /// Spheres or planes that repeat the one written just before them (warning).
    DuplicateObjects {
        /// `sphere` or `plane`.
        what: &'static str,
        /// The first copy.
        span: Span,
        /// How many copies.
        count: u64,
    },
    /// A light inside an opaque sphere (warning).
    LightInsideObject {
        /// The light's position.
        span: Span,
        /// The position.
        position: DVec3,
        /// The sphere.
        sphere: Span,
    },
    /// The eye inside an opaque sphere (warning).
    EyeInsideObject {
        /// The eye.
        span: Span,
        /// Its position.
        eye: DVec3,
        /// The sphere.
        sphere: Span,
    },
    /// `for i in 3..1` (warning).
    EmptyRange {
        /// The bounds.
        span: Span,
        /// Start.
        start: i64,
        /// End.
        end: i64,
    },
}

impl CheckError {
    /// The stable code.
    pub fn code(&self) -> Code {
        match self {
            CheckError::UnknownProperty { .. } => Code::UnknownProperty,
            CheckError::DuplicateProperty { .. } => Code::DuplicateProperty,
            CheckError::MissingProperty { .. } => Code::MissingProperty,
            CheckError::WrongType { .. }
            | CheckError::RangeBoundNotNumber { .. }
            | CheckError::CannotNegate { .. }
            | CheckError::ComponentNotNumber { .. }
            | CheckError::BadOperands { .. }
            | CheckError::BadArguments { .. }
            | CheckError::CannotNot { .. }
            | CheckError::BadComparison { .. }
            | CheckError::BadLogic { .. }
            | CheckError::ConditionNotBool { .. }
            | CheckError::BranchTypes { .. }
            | CheckError::NotAList { .. }
            | CheckError::MaterialNotValue { .. } => Code::TypeMismatch,
            CheckError::EmptyList { .. } => Code::EmptyList,
            CheckError::MixedList { .. } => Code::MixedList,
            CheckError::IndexOutOfRange { .. } => Code::IndexOutOfRange,
            CheckError::CyclicMaterial { .. } => Code::CyclicMaterial,
            CheckError::UnknownVariable { .. } => Code::UnknownVariable,
            CheckError::UnknownMaterial { .. } => Code::UnknownMaterial,
            CheckError::UnknownFunction { .. } => Code::UnknownFunction,
            CheckError::UnknownLightKind { .. } => Code::UnknownLightKind,
            CheckError::WrongArgumentCount { .. } => Code::WrongArgumentCount,
            CheckError::DuplicateMaterial { .. } => Code::DuplicateMaterial,
            CheckError::DuplicateVariable { .. } => Code::DuplicateVariable,
            CheckError::DuplicateBlock { .. } => Code::DuplicateBlock,
            CheckError::MisplacedItem { .. } => Code::MisplacedItem,
            CheckError::ConflictingOffsetAndPoint { .. } => Code::ConflictingProperties,
            CheckError::BadVector { .. } => Code::BadVector,
            CheckError::DivisionByZero { .. } => Code::DivisionByZero,
            CheckError::Domain { .. } | CheckError::NotFinite { .. } => Code::NonFinite,
            CheckError::OutOfRange { .. } | CheckError::CannotNormalise { .. } => Code::OutOfRange,
            CheckError::PropertyNotInteger { .. }
            | CheckError::BoundNotInteger { .. }
            | CheckError::IndexNotInteger { .. } => Code::NotInteger,
            CheckError::EyeAtLookAt { .. } | CheckError::UpParallel { .. } => {
                Code::DegenerateCamera
            }
            CheckError::LoopOverLimit { .. }
            | CheckError::ObjectOverLimit { .. }
            | CheckError::ListOverLimit { .. } => Code::TooManyObjects,
            CheckError::StepsOverLimit { .. } => Code::TooManySteps,
            CheckError::LightOverLimit { .. } => Code::TooManyLights,
            CheckError::PlaneOverLimit { .. } => Code::TooManyPlanes,
            CheckError::OutOfMemory { .. } => Code::OutOfMemory,
            CheckError::MaterialOverLimit { .. } => Code::TooManyMaterials,
            CheckError::UnusedMaterial { .. } => Code::UnusedMaterial,
            CheckError::UnusedVariable { .. } => Code::UnusedVariable,
            CheckError::NoLights { .. } => Code::NoLights,
            CheckError::NoCamera { .. } => Code::NoCamera,
            CheckError::EnergyGain { .. } => Code::EnergyGain,
            CheckError::DuplicateObjects { .. } => Code::DuplicateObjects,
            CheckError::LightInsideObject { .. } => Code::LightInsideObject,
            CheckError::EyeInsideObject { .. } => Code::EyeInsideObject,
            CheckError::EmptyRange { .. } => Code::EmptyRange,
        }
    }

    /// Where its primary label is: what a problem is told apart by, before it is worded.
    pub fn span(&self) -> Span {
        match self {
            CheckError::BranchTypes { spans, .. } => spans[1],
            CheckError::MixedList { other, .. } => other.1,
            CheckError::ConflictingOffsetAndPoint { point, .. } => *point,
            CheckError::DivisionByZero { divisor, .. } => *divisor,
            CheckError::EyeAtLookAt { look_at, .. } => *look_at,
            CheckError::UpParallel { up, look_at, .. } => up.map_or(*look_at, |(span, _)| span),
            CheckError::EnergyGain { reflectivity, .. } => *reflectivity,
            CheckError::UnknownProperty { span, .. }
            | CheckError::DuplicateProperty { span, .. }
            | CheckError::MissingProperty { span, .. }
            | CheckError::WrongType { span, .. }
            | CheckError::RangeBoundNotNumber { span, .. }
            | CheckError::CannotNegate { span, .. }
            | CheckError::ComponentNotNumber { span, .. }
            | CheckError::BadOperands { span, .. }
            | CheckError::BadArguments { span, .. }
            | CheckError::CannotNot { span, .. }
            | CheckError::BadComparison { span, .. }
            | CheckError::BadLogic { span, .. }
            | CheckError::ConditionNotBool { span, .. }
            | CheckError::EmptyList { span }
            | CheckError::IndexOutOfRange { span, .. }
            | CheckError::IndexNotInteger { span, .. }
            | CheckError::NotAList { span, .. }
            | CheckError::ListOverLimit { span, .. }
            | CheckError::CyclicMaterial { span, .. }
            | CheckError::MaterialNotValue { span, .. }
            | CheckError::UnknownVariable { span, .. }
            | CheckError::UnknownMaterial { span, .. }
            | CheckError::UnknownFunction { span, .. }
            | CheckError::UnknownLightKind { span, .. }
            | CheckError::WrongArgumentCount { span, .. }
            | CheckError::DuplicateMaterial { span, .. }
            | CheckError::DuplicateVariable { span, .. }
            | CheckError::DuplicateBlock { span, .. }
            | CheckError::MisplacedItem { span, .. }
            | CheckError::BadVector { span, .. }
            | CheckError::Domain { span, .. }
            | CheckError::NotFinite { span, .. }
            | CheckError::OutOfRange { span, .. }
            | CheckError::CannotNormalise { span, .. }
            | CheckError::PropertyNotInteger { span, .. }
            | CheckError::BoundNotInteger { span, .. }
            | CheckError::LoopOverLimit { span, .. }
            | CheckError::StepsOverLimit { span, .. }
            | CheckError::ObjectOverLimit { span, .. }
            | CheckError::LightOverLimit { span, .. }
            | CheckError::PlaneOverLimit { span, .. }
            | CheckError::OutOfMemory { span, .. }
            | CheckError::MaterialOverLimit { span, .. }
            | CheckError::UnusedMaterial { span, .. }
            | CheckError::UnusedVariable { span, .. }
            | CheckError::NoLights { span }
            | CheckError::NoCamera { span }
            | CheckError::LightInsideObject { span, .. }
            | CheckError::DuplicateObjects { span, .. }
            | CheckError::EyeInsideObject { span, .. }
            | CheckError::EmptyRange { span, .. } => *span,
        }
    }

    /// Whether it is a warning (the scene still renders).
    pub fn is_warning(&self) -> bool {
        matches!(
            self,
            CheckError::UnusedMaterial { .. }
                | CheckError::UnusedVariable { .. }
                | CheckError::NoLights { .. }
                | CheckError::NoCamera { .. }
                | CheckError::EnergyGain { .. }
                | CheckError::LightInsideObject { .. }
                | CheckError::EyeInsideObject { .. }
                | CheckError::EmptyRange { .. }
                | CheckError::DuplicateObjects { .. }
        )
    }

    /// Whether it is about a loop as a whole, so that no "(when i = 3)" note is added.
    pub fn is_about_the_loop(&self) -> bool {
        matches!(
            self,
            CheckError::MisplacedItem { .. }
                | CheckError::LoopOverLimit { .. }
                | CheckError::ObjectOverLimit { .. }
                | CheckError::LightOverLimit { .. }
                | CheckError::ListOverLimit { .. }
        )
    }

    /// Whether it depends on the values computed, not only on their types: such problems are
    /// not reported for the branch of an `if` not taken (`if i > 0 { 1 / i } else { 0 }`),
    /// which is evaluated only for its type.
    pub fn depends_on_values(&self) -> bool {
        matches!(
            self,
            CheckError::DivisionByZero { .. }
                | CheckError::Domain { .. }
                | CheckError::NotFinite { .. }
                | CheckError::OutOfRange { .. }
                | CheckError::CannotNormalise { .. }
                | CheckError::PropertyNotInteger { .. }
                | CheckError::IndexOutOfRange { .. }
                | CheckError::IndexNotInteger { .. }
                | CheckError::EnergyGain { .. }
        )
    }

    /// The diagnostic: code, message, labels and help, worded for people.
    pub fn diag(&self) -> Diag {
        let code = self.code();
        let error = |message: String| {
            if self.is_warning() {
                Diag::warning(code, message)
            } else {
                Diag::error(code, message)
            }
        };
        match self {
            CheckError::UnknownProperty {
                name,
                span,
                block,
                help,
            } => {
                let diag = error(format!("unknown property `{name}` in {block}"))
                    .with_label(*span, "not a property of this block");
                match help {
                    PropertyHelp::DidYouMean(best) => diag.with_did_you_mean(*span, Some(best), None),
                    PropertyHelp::Colour => diag.with_help(
                        "did you mean `diffuse`? (`ambient` and `specular` colour the other terms)",
                    ),
                    PropertyHelp::OtherLight(kind) => {
                        diag.with_help(format!("`{name}` is a property of `light {kind}`"))
                    }
                    PropertyHelp::List(names) => {
                        let names: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
                        diag.with_help(format!("the properties here are {}", names.join(", ")))
                    }
                }
            }
            CheckError::DuplicateProperty {
                name,
                span,
                earlier,
            } => error(format!("property `{name}` is given twice"))
                .with_label(*span, "given again here")
                .with_label(*earlier, "first given here")
                .with_help("remove one of them"),
            CheckError::MissingProperty {
                block,
                keyword,
                span,
                missing,
            } => {
                let list = missing
                    .iter()
                    .map(|m| format!("`{m}`"))
                    .collect::<Vec<_>>()
                    .join(" and ");
                let example = missing
                    .iter()
                    .map(|m| example_property(m))
                    .collect::<Vec<_>>()
                    .join(", ");
                let what = if missing.len() == 1 {
                    "required property"
                } else {
                    "required properties"
                };
                error(format!("{block} is missing {what} {list}"))
                    .with_label(*span, format!("this {keyword} needs {list}"))
                    .with_help(format!("add {example}"))
            }
            CheckError::WrongType {
                property,
                expected,
                found,
                shown,
                span,
            } => {
                let help = match (expected, found, shown) {
                    (Type::Color, Type::Vector, Some([x, y, z])) => Some(format!(
                        "write a color as `rgb({}, {}, {})`",
                        fmt_num(*x),
                        fmt_num(*y),
                        fmt_num(*z)
                    )),
                    (Type::Color, Type::Number, Some([x, _, _])) => {
                        Some(format!("write a grey as `rgb({})`", fmt_num(*x)))
                    }
                    (Type::Vector, Type::Color, _) => Some("write a vector as `(x, y, z)`".into()),
                    (Type::Vector, Type::Number, Some([x, _, _])) => {
                        Some(format!("write a vector as `({0}, {0}, {0})`", fmt_num(*x)))
                    }
                    (Type::Bool, Type::Number, _) => Some("write `true` or `false`".into()),
                    (Type::Material, _, _) => {
                        Some("write the name of a material: `material: glass`".into())
                    }
                    _ => None,
                };
                error(format!(
                    "expected {}, found {}",
                    expected.describe(),
                    found.describe()
                ))
                .with_label(*span, format!("`{property}` takes {}", expected.describe()))
                .with_help_opt(help)
            }
            CheckError::RangeBoundNotNumber { what, found, span } => {
                error(format!("expected a number, found {}", found.describe()))
                    .with_label(*span, format!("{what} must be a whole number"))
            }
            CheckError::CannotNegate { found, span } => {
                error(format!("cannot negate {}", found.describe()))
                    .with_label(*span, format!("this is {}", found.describe()))
            }
            CheckError::ComponentNotNumber { found, span } => {
                error(format!("expected a number, found {}", found.describe()))
                    .with_label(*span, "vector components are numbers")
            }
            CheckError::BadOperands {
                op,
                types: [a, b],
                span,
                operands: [sa, sb],
            } => {
                let verb = match *op {
                    "+" => "add",
                    "-" => "subtract",
                    "*" => "multiply",
                    _ => "divide",
                };
                use Type::{Color, Number, Vector};
                let help = match (*op, a, b) {
                    ("*", Vector, Vector) => Some("use `dot(a, b)` or `cross(a, b)`".to_string()),
                    (_, Vector, Color) | (_, Color, Vector) => {
                        Some("colors and vectors do not mix; write colors with `rgb(...)`".into())
                    }
                    ("+" | "-", Number, Vector | Color) | ("+" | "-", Vector | Color, Number) => {
                        Some("only values of one kind add up: write `(x, y, z)` or `rgb(v)`".into())
                    }
                    ("/", Number, _) => Some("a number can only be divided by a number".into()),
                    _ => None,
                };
                let what = if a == b {
                    format!("two {}s", a.describe().trim_start_matches("a "))
                } else {
                    format!("{} and {}", a.describe(), b.describe())
                };
                error(format!("cannot {verb} {what}"))
                    .with_label(*span, format!("`{op}` is not defined for these"))
                    .with_label(*sa, format!("this is {}", a.describe()))
                    .with_label(*sb, format!("this is {}", b.describe()))
                    .with_help_opt(help)
            }
            CheckError::BadArguments {
                function,
                wanted,
                span,
                args,
            } => {
                let found: Vec<&str> = args.iter().map(|(t, _)| t.describe()).collect();
                let mut diag = error(format!(
                    "`{function}` takes {wanted}, found {}",
                    found.join(", ")
                ))
                .with_label(*span, format!("`{function}` takes {wanted}"));
                for (ty, arg) in args {
                    diag = diag.with_label(*arg, format!("this is {}", ty.describe()));
                }
                diag
            }
            CheckError::CannotNot { found, span } => {
                error(format!("`!` takes a boolean, found {}", found.describe()))
                    .with_label(*span, format!("this is {}", found.describe()))
            }
            CheckError::BadComparison {
                op,
                types: [a, b],
                span,
                operands: [sa, sb],
                chained,
            } => {
                let what = if a == b {
                    format!("two {}", a.plural())
                } else {
                    format!("{} and {}", a.describe(), b.describe())
                };
                let help = if *chained {
                    Some("to test both, join two comparisons: `a < b && b < c`".to_string())
                } else if a == b && matches!(a, Type::Vector | Type::Color) {
                    Some(format!(
                        "{} are compared with `==` and `!=` only",
                        a.plural()
                    ))
                } else {
                    None
                };
                error(format!("cannot compare {what} with `{op}`"))
                    .with_label(*span, format!("`{op}` is not defined for these"))
                    .with_label(*sa, format!("this is {}", a.describe()))
                    .with_label(*sb, format!("this is {}", b.describe()))
                    .with_help_opt(help)
            }
            CheckError::BadLogic {
                op,
                types: [a, b],
                span,
                operands: [sa, sb],
            } => error(format!(
                "`{op}` takes two booleans, found {} and {}",
                a.describe(),
                b.describe()
            ))
            .with_label(*span, format!("`{op}` joins conditions"))
            .with_label(*sa, format!("this is {}", a.describe()))
            .with_label(*sb, format!("this is {}", b.describe()))
            .with_help("compare numbers first: `i > 0 && i < 10`"),
            CheckError::ConditionNotBool { found, span } => error(format!(
                "the condition of `if` must be a boolean, found {}",
                found.describe()
            ))
            .with_label(*span, format!("this is {}", found.describe()))
            .with_help("compare it: `if i % 2 == 0 { ... }`"),
            CheckError::BranchTypes {
                types: [a, b],
                spans: [sa, sb],
            } => error(format!(
                "the branches of `if` give {} and {}",
                a.describe(),
                b.describe()
            ))
            .with_label(*sb, format!("this is {}", b.describe()))
            .with_label(*sa, format!("this is {}", a.describe()))
            .with_help("both branches must give a value of one type"),
            CheckError::EmptyList { span } => error("a list needs at least one element".into())
                .with_label(*span, "this list is empty")
                .with_help("a list holds values of one type, and an empty one has none"),
            CheckError::MixedList {
                first: (a, sa),
                other: (b, sb),
            } => error(format!(
                "a list holds values of one type, found {} and {}",
                a.describe(),
                b.describe()
            ))
            .with_label(*sb, format!("this is {}", b.describe()))
            .with_label(*sa, format!("the first element is {}", a.describe())),
            CheckError::IndexOutOfRange {
                index,
                len,
                span,
                list,
            } => {
                let plural = if *len == 1 { "" } else { "s" };
                error(format!(
                    "index {} is out of range for a list of {len} element{plural}",
                    fmt_num(*index)
                ))
                .with_label(*span, format!("the indices are 0 to {}", len.saturating_sub(1)))
                .with_label(*list, format!("{len} element{plural}"))
            }
            CheckError::IndexNotInteger { found, span } => error(format!(
                "an index must be a whole number, found {}",
                fmt_num(*found)
            ))
            .with_label(*span, "not a whole number")
            .with_help("round it with `floor(...)` or `round(...)`"),
            CheckError::NotAList { found, span, need } => {
                error(format!("{need}, found {}", found.describe()))
                    .with_label(*span, format!("this is {}", found.describe()))
            }
            CheckError::ListOverLimit { span, limit } => error(format!(
                "this list would bring the lists and loops past {limit} elements and iterations"
            ))
            .with_label(*span, "too many")
            .with_help("make the lists or loops smaller, or raise the limit with `--max-objects`"),
            CheckError::CyclicMaterial {
                chain,
                span,
                others,
            } => {
                let mut diag = error(format!(
                    "material `{}` starts from itself: {}",
                    chain[0],
                    chain.join(": ")
                ))
                .with_label(*span, "it starts from here");
                for other in others {
                    diag = diag.with_label(*other, "which starts from here");
                }
                diag.with_help("one of these materials must start from no other, or another one")
            }
            CheckError::MaterialNotValue { name, span } => {
                error(format!("{name} is a material, not a value"))
                    .with_label(*span, "a material name cannot be used in arithmetic")
            }
            CheckError::UnknownVariable {
                name,
                span,
                suggestion,
                elsewhere,
                could_be_material,
            } => {
                let label = if *could_be_material {
                    "not a variable in scope, and no material has this name"
                } else {
                    "not defined by any `let` or `for` in scope"
                };
                let diag = error(format!("unknown variable `{name}`"));
                match *elsewhere {
                    Some((at, true)) => diag
                        .with_label(*span, "not in scope here")
                        .with_label(at, "defined here, in a loop or `if` that has ended")
                        .with_help(format!(
                            "a variable lives until the end of the block it is defined in; \
                             define `{name}` outside it to use it here"
                        )),
                    Some((at, false)) if at.start < span.start => diag
                        .with_label(*span, "used in its own definition")
                        .with_label(at, "being defined here")
                        .with_help(format!(
                            "the value of `{name}` is worked out before `{name}` exists; \
                             write it without `{name}`"
                        )),
                    Some((at, false)) => diag
                        .with_label(*span, "used before it is defined")
                        .with_label(at, "defined here")
                        .with_help(format!("move the `let` of `{name}` above its first use")),
                    None => diag
                        .with_label(*span, label)
                        .with_did_you_mean(*span, suggestion.as_deref(), None),
                }
            }
            CheckError::UnknownMaterial {
                name,
                span,
                suggestion,
            } => {
                let declare = format!("declare it: `material {name} {{ diffuse: rgb(0.8) }}`");
                error(format!("unknown material `{name}`"))
                    .with_label(*span, "no material has this name")
                    .with_did_you_mean(*span, suggestion.as_deref(), Some(declare))
            }
            CheckError::UnknownFunction {
                name,
                span,
                suggestion,
            } => {
                let see = "see docs/language.md for the builtin functions".to_string();
                error(format!("unknown function `{name}`"))
                    .with_label(*span, "no builtin has this name")
                    .with_did_you_mean(*span, *suggestion, Some(see))
            }
            CheckError::UnknownLightKind {
                name,
                span,
                suggestion,
            } => {
                let kinds = "the kinds are `point`, `spot` and `directional`".to_string();
                error(format!("unknown light kind `{name}`"))
                    .with_label(*span, "not a kind of light")
                    .with_did_you_mean(*span, *suggestion, Some(kinds))
            }
            CheckError::WrongArgumentCount {
                function,
                wanted,
                found,
                span,
            } => {
                let help = match *function {
                    "rgb" => Some("write `rgb(r, g, b)`, or `rgb(v)` for a grey".to_string()),
                    "mix" => Some("write `mix(a, b, t)`".to_string()),
                    _ => None,
                };
                let plural = if *found == 1 { "" } else { "s" };
                error(format!("`{function}` takes {wanted}, found {found}"))
                    .with_label(*span, format!("called with {found} argument{plural} here"))
                    .with_help_opt(help)
            }
            CheckError::DuplicateMaterial {
                name,
                span,
                earlier,
            } => error(format!("material `{name}` is declared twice"))
                .with_label(*span, "declared again here")
                .with_label(*earlier, "first declared here")
                .with_help("rename one of them"),
            CheckError::DuplicateVariable {
                name,
                span,
                earlier,
            } => error(format!("`{name}` is already defined in this scope"))
                .with_label(*span, "defined again here")
                .with_label(*earlier, "first defined here")
                .with_help("choose another name; inner blocks may shadow outer names"),
            CheckError::DuplicateBlock {
                keyword,
                span,
                earlier,
            } => error(format!("a scene has at most one `{keyword}` block"))
                .with_label(*span, "second one here")
                .with_label(*earlier, "first one here")
                .with_help("merge their properties into one block"),
            CheckError::MisplacedItem {
                keyword,
                span,
                in_if,
            } => {
                let (inside, out_of) = if *in_if {
                    ("an `if`", "the `if`")
                } else {
                    ("a `for` loop", "the loop")
                };
                error(format!("`{keyword}` cannot be inside {inside}"))
                    .with_label(*span, "only allowed at the top level of the file")
                    .with_help(format!("move the `{keyword}` block out of {out_of}"))
            }
            CheckError::ConflictingOffsetAndPoint { point, offset } => {
                error("a plane takes `offset` or `point`, not both".into())
                    .with_label(*point, "`point` given here")
                    .with_label(*offset, "`offset` given here")
                    .with_help("keep one: the plane is the points p with `normal · p = offset`, or the one through `point`")
            }
            CheckError::BadVector { count, span } => {
                error(format!("a vector has 3 components, found {count}"))
                    .with_label(*span, "write vectors as `(x, y, z)`")
            }
            CheckError::DivisionByZero { divisor, op } => error("division by zero".into())
                .with_label(*divisor, "this is zero")
                .with_label(*op, "divided here"),
            CheckError::Domain { domain, span } => {
                let (message, label) = match *domain {
                    Domain::NormalizeZero => (
                        "`normalize` of a zero vector has no direction".to_string(),
                        "this is (0, 0, 0)".to_string(),
                    ),
                    Domain::Pow(a, b) => (
                        "`pow` of a negative number to a fractional power is not a real number"
                            .to_string(),
                        format!("pow({}, {})", fmt_num(a), fmt_num(b)),
                    ),
                    Domain::NotUnit(function, x) => (
                        format!("`{function}` needs a value in [-1, 1], found {}", fmt_num(x)),
                        format!("this is {}", fmt_num(x)),
                    ),
                    Domain::SqrtNegative(x) => (
                        format!("`sqrt` of a negative number ({})", fmt_num(x)),
                        format!("this is {}", fmt_num(x)),
                    ),
                    Domain::LnNotPositive(x) => (
                        format!("`ln` needs a positive number, found {}", fmt_num(x)),
                        format!("this is {}", fmt_num(x)),
                    ),
                };
                error(message).with_label(*span, label)
            }
            CheckError::NotFinite { shown, span } => {
                error("result is not a finite number".into())
                    .with_label(*span, format!("this evaluates to {shown}"))
                    .with_help("every number in a scene must be finite")
            }
            CheckError::OutOfRange {
                property,
                problem,
                span,
            } => {
                let name = property;
                let (message, label, help) = match *problem {
                    OutOfRange::NegativeColor(c) => (
                        format!("`{name}` has a negative component: rgb{}", fmt_vec(c)),
                        "colors cannot be negative".to_string(),
                        None,
                    ),
                    OutOfRange::TooFar(x) => (
                        format!("`{name}` is out of range: {} is past ±1e18", fmt_num(x)),
                        "coordinates and lengths are at most 1e18".to_string(),
                        Some(
                            "rayq's single-precision tests square lengths, which past 1e18 \
                             overflow; scale the scene down",
                        ),
                    ),
                    OutOfRange::NotPositive(x) => (
                        format!("`{name}` must be positive, found {}", fmt_num(x)),
                        "must be greater than 0".to_string(),
                        None,
                    ),
                    OutOfRange::Negative(x) => (
                        format!("`{name}` cannot be negative, found {}", fmt_num(x)),
                        "must be 0 or more".to_string(),
                        None,
                    ),
                    OutOfRange::NotUnit(x) => (
                        format!("`{name}` must be between 0 and 1, found {}", fmt_num(x)),
                        "outside [0, 1]".to_string(),
                        None,
                    ),
                    OutOfRange::ZeroVector => (
                        format!("`{name}` cannot be the zero vector"),
                        "has no direction".to_string(),
                        None,
                    ),
                    OutOfRange::Int(lo, hi, x) => (
                        format!("`{name}` must be from {lo} to {hi}, found {}", fmt_num(x)),
                        if x < f64::from(lo) {
                            "too small".to_string()
                        } else {
                            "too large".to_string()
                        },
                        None,
                    ),
                    OutOfRange::Fov(x) => (
                        format!(
                            "`fov` must be between 0 and 180 degrees, found {}",
                            fmt_num(x)
                        ),
                        "outside (0, 180)".to_string(),
                        None,
                    ),
                    OutOfRange::SpotCutoff(x) => (
                        format!(
                            "spot `cutoff` must be from 0 to 90 degrees, or 180, found {}",
                            fmt_num(x)
                        ),
                        "outside [0, 90]".to_string(),
                        Some("180 means no cone (OpenGL's rule)"),
                    ),
                    OutOfRange::NegativeAttenuation => (
                        "attenuation factors cannot be negative".to_string(),
                        "(constant, linear, quadratic), each 0 or more".to_string(),
                        Some("`attenuation: (1, 0, 0)` means no fall-off"),
                    ),
                    OutOfRange::ZeroAttenuation => (
                        "attenuation cannot be all zero".to_string(),
                        "the light would be infinitely bright".to_string(),
                        Some("`attenuation: (1, 0, 0)` means no fall-off"),
                    ),
                };
                error(message)
                    .with_label(*span, label)
                    .with_help_opt(help.map(String::from))
            }
            CheckError::CannotNormalise {
                property,
                length,
                span,
            } => {
                let label = if *length == 0.0 {
                    "its length is 0".to_string()
                } else if length.is_finite() {
                    format!("its length {} is too short to divide by", fmt_num(*length))
                } else {
                    "its length overflows a 64-bit float".to_string()
                };
                error(format!("`{property}` cannot be normalised to a direction"))
                    .with_label(*span, label)
                    .with_help("give a direction with components near 1, like (0, 1, 0)")
            }
            CheckError::PropertyNotInteger {
                property,
                found,
                span,
            } => error(format!(
                "`{property}` must be a whole number, found {}",
                fmt_num(*found)
            ))
            .with_label(*span, "not a whole number")
            .with_help(format!("write `{}`", fmt_num(found.round()))),
            CheckError::BoundNotInteger { what, found, span } => error(format!(
                "{what} must be a whole number, found {}",
                fmt_num(*found)
            ))
            .with_label(*span, "not a whole number")
            .with_help("range bounds are whole numbers: round with `floor(...)` or `round(...)`"),
            CheckError::EyeAtLookAt {
                look_at,
                point,
                eye,
            } => error("the camera looks at its own position".into())
                .with_label(*look_at, format!("`look_at` is {}", fmt_vec(*point)))
                .with_label(*eye, "the same as `eye`")
                .with_help("move `look_at` to the point the camera should face"),
            CheckError::UpParallel {
                up,
                look_at,
                eye,
                suggestion,
            } => {
                let diag = error("the camera's `up` is parallel to its view direction".into());
                let diag = match up {
                    Some((span, up)) => diag
                        .with_label(*span, format!("`up` is {}", fmt_vec(*up)))
                        .with_label(*look_at, "the camera looks along `up`, towards here"),
                    None => diag
                        .with_label(
                            *look_at,
                            "the camera looks straight along the default `up` (0, 1, 0)",
                        )
                        .with_label(*eye, "from here"),
                };
                diag.with_help(format!("add `up: {suggestion}`"))
            }
            CheckError::LoopOverLimit { span, what, limit } => {
                error(format!("this loop would {what}; the limit is {limit}"))
                    .with_label(*span, "too many")
                    .with_help("make the range smaller, or raise the limit with `--max-objects`")
            }
            CheckError::StepsOverLimit { span, limit } => error(format!(
                "checking this scene takes more than {limit} evaluation steps"
            ))
            .with_label(*span, "the limit is reached here")
            .with_help("make the loops smaller or simpler, or raise the limit with `--max-steps`"),
            CheckError::ObjectOverLimit { span, limit } => {
                error(format!("the scene has more than {limit} objects"))
                    .with_label(*span, "one too many")
                    .with_help("raise the limit with `--max-objects`")
            }
            CheckError::DuplicateObjects { what, span, count } => {
                let copies = if *count == 1 {
                    format!("a {what} is an exact copy")
                } else {
                    format!("{count} {what}s are exact copies")
                };
                error(format!("{copies} of the {what} written just before"))
                    .with_label(*span, "the first copy")
                    .with_help(format!(
                        "each copy is drawn once; a loop that does not use its variable repeats \
                         the same {what}"
                    ))
            }
            CheckError::LightOverLimit { span, limit } => {
                error(format!("the scene has more than {limit} lights"))
                    .with_label(*span, "one too many")
                    .with_help(
                        "every light is shaded at every hit; merge lights, or raise the limit \
                         with `--max-lights`",
                    )
            }
            CheckError::OutOfMemory {
                span,
                what,
                count,
                bytes,
            } => error(format!(
                "not enough memory to hold more than {count} {what} (a buffer of {:.2} GB)",
                *bytes as f64 / 1e9
            ))
            .with_label(*span, "checking stopped here")
            .with_help(
                "generate fewer objects (`--max-objects` lowers the limit), or run where more \
                 memory may be used",
            ),
            CheckError::MaterialOverLimit { span, limit } => error(format!(
                "the scene has more than {limit} distinct materials written in place"
            ))
            .with_label(*span, "this object's material is one too many")
            .with_help(
                "objects that share a material can name one `material NAME { … }`; or raise the \
                 limit with `--max-materials`",
            ),
            CheckError::PlaneOverLimit { span, limit } => {
                error(format!("the scene has more than {limit} planes"))
                    .with_label(*span, "one too many")
                    .with_help(
                        "every ray tests every plane (an unbounded plane cannot be culled); use \
                         spheres, or raise the limit with `--max-planes`",
                    )
            }
            CheckError::UnusedMaterial { name, span } => {
                error(format!("material `{name}` is never used"))
                    .with_label(*span, "declared here")
                    .with_help(format!("use it with `material: {name}`, or remove it"))
            }
            CheckError::UnusedVariable { name, span } => {
                error(format!("unused variable `{name}`"))
                    .with_label(*span, "defined here but never used")
                    .with_help(format!("remove it, or name it `_{name}`"))
            }
            CheckError::NoLights { span } => error("the scene has no lights".into())
                .with_label(*span, "objects are lit only by ambient light")
                .with_help("add a light: `light point { position: (10, 10, -10) }`"),
            CheckError::NoCamera { span } => {
                let c = crate::scene::DEFAULT_CAMERA;
                let looking = if c.look_at == DVec3::ZERO {
                    "the origin".to_string()
                } else {
                    fmt_vec(c.look_at)
                };
                error("the scene has no camera".into())
                    .with_label(
                        *span,
                        format!(
                            "the default camera is used: eye {}, looking at {looking}",
                            fmt_vec(c.eye)
                        ),
                    )
                    .with_help("add one: `camera { eye: (0, 2, -8), look_at: (0, 1, 0) }`")
            }
            CheckError::EnergyGain {
                sum,
                reflectivity,
                transparency,
            } => error(format!(
                "reflectivity and transparency add up to {}",
                fmt_num((sum * 1e6).round() / 1e6)
            ))
            .with_label(*reflectivity, "reflectivity")
            .with_label(*transparency, "transparency")
            .with_help(
                "keep their sum at most 1, or the surface gives back more light than it receives",
            ),
            CheckError::LightInsideObject {
                span,
                position,
                sphere,
            } => error("this light is inside an opaque sphere".into())
                .with_label(*span, format!("at {}", fmt_vec(*position)))
                .with_label(*sphere, "inside this sphere")
                .with_help("no light from it reaches anything outside"),
            CheckError::EyeInsideObject { span, eye, sphere } => {
                error("the eye is inside an opaque sphere".into())
                    .with_label(*span, format!("the eye is at {}", fmt_vec(*eye)))
                    .with_label(*sphere, "inside this sphere")
                    .with_help("the image will show only the inside of the sphere")
            }
            CheckError::EmptyRange { span, start, end } => {
                error(format!("the range {start}..{end} is empty"))
                    .with_label(*span, "this loop runs zero times")
                    .with_help("ranges are half-open: `0..3` runs for 0, 1 and 2")
            }
        }
    }
}

/// `radius: 1`, for "add `radius: 1`".
fn example_property(name: &str) -> String {
    match name {
        "center" => "`center: (0, 0, 0)`".into(),
        "radius" => "`radius: 1`".into(),
        "normal" => "`normal: (0, 1, 0)`".into(),
        "eye" => "`eye: (0, 2, -8)`".into(),
        "look_at" => "`look_at: (0, 0, 0)`".into(),
        other => format!("`{other}: ...`"),
    }
}
