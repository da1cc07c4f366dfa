//! Every limit of the language and the renderer, defined once: the checker, the command line
//! and the viewer all read them from here, and docs/language.md lists them.

/// The largest scene file accepted, in bytes. Spans are `u32`; 1 GiB leaves headroom.
pub const MAX_SOURCE_BYTES: usize = 1 << 30;

/// The default limit on objects (spheres, planes, lights) a scene may generate; raised with
/// `--max-objects`.
pub const MAX_OBJECTS: u64 = 10_000_000;

/// The default limit on loop iterations, all loops together (so that loops generating nothing
/// are bounded too); `--max-objects` sets it with the object limit.
pub const MAX_ITERATIONS: u64 = MAX_OBJECTS;

/// The largest coordinate or length a scene may hold: the renderer's single-precision tests
/// square lengths, and the square of 1e18 still leaves f32 (up to 3.4e38) a hundredfold margin.
pub const MAX_COORDINATE: f64 = 1e18;

/// The default limit on evaluation steps (each item and each expression evaluated, loops
/// included); `--max-steps` raises it. [`MAX_ITERATIONS`] bounds how often a loop body runs but
/// not what it does each time: a 50 KB body of `let`s run ten million times would check for
/// hours. At roughly 50 ns a step this keeps checking within seconds, and it is several times
/// what ten million spheres written in a loop need.
pub const MAX_STEPS: u64 = 150_000_000;

/// Most distinct materials written in place (`{ … }` as an object's material), kept once each
/// at 128 bytes: a million is 128 MB, next to ten million spheres' 480 MB when checked;
/// `--max-materials` raises it.
pub const MAX_MATERIALS: u64 = 1_000_000;

/// Most lights in a scene (every light is shaded at every hit, so a scene with more would not
/// render in any useful time); `--max-lights` raises it.
pub const MAX_LIGHTS: u64 = 100_000;

/// Most planes in a scene: planes are unbounded, so no hierarchy culls them and every ray tests
/// every plane (a scene with more would not render in any useful time); `--max-planes` raises
/// it.
pub const MAX_PLANES: u64 = 10_000;

/// The largest image width or height. `rayq render` renders in bands, so memory does not grow
/// with the image; 32768² pixels is 1 Gi pixels, a 3 GiB PNG at the least.
pub const MAX_DIMENSION: u32 = 32768;

/// The largest preview width or height in the viewer, which holds the whole film (12 bytes a
/// pixel): 16384² is 3 GiB.
pub const MAX_VIEW_DIMENSION: u32 = 16384;

/// The most samples per pixel.
pub const MAX_SAMPLES: u32 = 4096;

/// The deepest `max_depth`: the renderer's media stack and spill stack are sized by it.
pub const MAX_DEPTH: u32 = 64;

/// Expressions nested deeper than this are replaced by an error node, so that no later pass
/// recurses without bound. Picked well above any hand-written scene.
pub const MAX_EXPR_DEPTH: u16 = 128;

/// `for` loops nested deeper than this are an error, for the same reason.
pub const MAX_LOOP_DEPTH: u16 = 32;

/// Open parentheses the parser holds in one item; past it the nested part is skipped. Above
/// [`MAX_EXPR_DEPTH`], so nothing the grammar accepts is lost.
pub const MAX_PARENS: u32 = 256;

/// Open braces the parser holds; above what [`MAX_LOOP_DEPTH`] loops need.
pub const MAX_BRACES: usize = 64;

/// `-` signs in a row the parser holds.
pub const MAX_MINUS_RUN: u32 = 256;

/// The most errors, and separately warnings, kept by default (`--max-diagnostics`).
pub const MAX_DIAGNOSTICS: usize = 50;

/// Worker threads accepted by `--threads`.
pub const MAX_THREADS: u64 = 1024;

/// The largest ray queue capacity accepted by `--queue-capacity`: 2^20 object rays and as many
/// light rays, about 130 MiB per worker.
pub const MAX_QUEUE_CAPACITY: usize = 1 << 20;

/// Most object rays (the eye ray, reflection and refraction rays) one sample may trace: the
/// per-sample ray budget (`render/budget.rs`).
pub const RAYS_PER_SAMPLE: u32 = 1024;
