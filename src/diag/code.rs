//! The stable code of every diagnostic, printed as `rayq::stage::name`.

use std::fmt;

macro_rules! codes {
    ($( $(#[$doc:meta])* $variant:ident = $text:literal, )*) => {
        /// The stable code of a diagnostic, printed as `rayq::stage::name`.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Code { $( $(#[$doc])* $variant, )* }

        impl Code {
            /// Every code, in documentation order.
            pub const ALL: &'static [Code] = &[$(Code::$variant,)*];

            /// The code as printed, e.g. `rayq::check::unknown_property`.
            pub fn as_str(self) -> &'static str {
                match self { $(Code::$variant => $text,)* }
            }
        }
    };
}

codes! {
    // Reading the file.
    /// The file is larger than the front end accepts.
    FileTooLarge = "rayq::io::file_too_large",
    /// The objects the scene generates do not fit in the memory the process may use.
    OutOfMemory = "rayq::io::out_of_memory",
    // Lexing.
    /// `/*` with no `*/`.
    UnterminatedComment = "rayq::parse::unterminated_comment",
    /// `1e`, `3px`, `1.2.3`, or a literal too large for f64.
    BadNumber = "rayq::parse::bad_number",
    /// A character that no token starts with.
    StrayCharacter = "rayq::parse::stray_character",
    /// `#` not followed by six hex digits.
    BadHexColor = "rayq::parse::bad_hex_color",
    /// Bytes that are not UTF-8.
    InvalidUtf8 = "rayq::parse::invalid_utf8",
    // Parsing.
    /// A token the grammar does not allow here.
    UnexpectedToken = "rayq::parse::unexpected_token",
    /// The file ends in the middle of something.
    UnexpectedEof = "rayq::parse::unexpected_eof",
    /// A `{` whose `}` is missing.
    UnclosedBlock = "rayq::parse::unclosed_block",
    /// A `}` with no `{`.
    UnmatchedBrace = "rayq::parse::unmatched_brace",
    /// Expressions or loops nested beyond the documented limit.
    NestedTooDeeply = "rayq::parse::nested_too_deeply",
    /// A keyword where a name is bound (`let sphere = 1;`).
    ReservedWord = "rayq::parse::reserved_word",
    /// An `if` expression without `else`.
    MissingElse = "rayq::parse::missing_else",
    // Checking.
    /// A property the block does not have.
    UnknownProperty = "rayq::check::unknown_property",
    /// `light` followed by something other than `point`, `spot` or `directional`.
    UnknownLightKind = "rayq::check::unknown_light_kind",
    /// A material name that no `material` block declares.
    UnknownMaterial = "rayq::check::unknown_material",
    /// A name that no `let` or `for` binds.
    UnknownVariable = "rayq::check::unknown_variable",
    /// A call to a function that does not exist.
    UnknownFunction = "rayq::check::unknown_function",
    /// A function called with the wrong number of arguments.
    WrongArgumentCount = "rayq::check::wrong_argument_count",
    /// The same property twice in one block.
    DuplicateProperty = "rayq::check::duplicate_property",
    /// Two materials with one name.
    DuplicateMaterial = "rayq::check::duplicate_material",
    /// Two `let`s of one name in one scope.
    DuplicateVariable = "rayq::check::duplicate_variable",
    /// A second `render` or `camera` block.
    DuplicateBlock = "rayq::check::duplicate_block",
    /// `render`, `camera` or `material` inside a `for` loop.
    MisplacedItem = "rayq::check::misplaced_item",
    /// A required property is missing.
    MissingProperty = "rayq::check::missing_property",
    /// Two properties that exclude each other (`offset` and `point`).
    ConflictingProperties = "rayq::check::conflicting_properties",
    /// A value of the wrong type.
    TypeMismatch = "rayq::check::type_mismatch",
    /// A parenthesised list that is neither one value nor a 3-vector.
    BadVector = "rayq::check::bad_vector",
    /// Division by zero.
    DivisionByZero = "rayq::check::division_by_zero",
    /// A result that is infinite or not a number.
    NonFinite = "rayq::check::non_finite",
    /// A value outside the range its property allows.
    OutOfRange = "rayq::check::out_of_range",
    /// A value that must be a whole number.
    NotInteger = "rayq::check::not_integer",
    /// `[]`: a list needs an element to have a type.
    EmptyList = "rayq::check::empty_list",
    /// A list with elements of different types.
    MixedList = "rayq::check::mixed_list",
    /// An index past either end of a list.
    IndexOutOfRange = "rayq::check::index_out_of_range",
    /// Materials that derive from each other in a circle.
    CyclicMaterial = "rayq::check::cyclic_material",
    /// A camera that cannot form an image.
    DegenerateCamera = "rayq::check::degenerate_camera",
    /// Loops that would generate more objects or iterations than the limit.
    TooManyObjects = "rayq::check::too_many_objects",
    /// Checking that would evaluate more items and expressions than the step limit.
    TooManySteps = "rayq::check::too_many_steps",
    /// More lights than the light limit.
    TooManyLights = "rayq::check::too_many_lights",
    /// More distinct materials written in place than the limit.
    TooManyMaterials = "rayq::check::too_many_materials",
    /// More planes than the plane limit.
    TooManyPlanes = "rayq::check::too_many_planes",
    // NFF input (`rayq render scene.nff`, `rayq import`).
    /// An NFF primitive rayq does not model: cones and cylinders (`c`), patches (`pp`).
    NffUnsupported = "rayq::nff::unsupported",
    /// An NFF file that does not follow NFF.TXT: a bad number, a missing value, an unknown
    /// primitive.
    NffMalformed = "rayq::nff::malformed",
    // Warnings.
    /// An NFF polygon drawn as the infinite plane through it.
    NffPolygonAsPlane = "rayq::nff::polygon_as_plane",
    /// A material no object uses.
    UnusedMaterial = "rayq::check::unused_material",
    /// A `let` whose value is never used.
    UnusedVariable = "rayq::check::unused_variable",
    /// A scene with no lights.
    NoLights = "rayq::check::no_lights",
    /// A scene with no camera block.
    NoCamera = "rayq::check::no_camera",
    /// Objects that repeat the one before them exactly.
    DuplicateObjects = "rayq::check::duplicate_object",
    /// A material whose reflectivity and transparency add up to more than 1.
    EnergyGain = "rayq::check::energy_gain",
    /// A light inside an opaque sphere.
    LightInsideObject = "rayq::check::light_inside_object",
    /// The eye inside an opaque sphere.
    EyeInsideObject = "rayq::check::eye_inside_object",
    /// A `for` range that runs zero times.
    EmptyRange = "rayq::check::empty_range",
}

impl fmt::Display for Code {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}
