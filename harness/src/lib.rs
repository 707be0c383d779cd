//! The out-of-core ray batching harness: the path tracer as jobs on SceneData blocks, its
//! outputs, and the command line.
#![warn(missing_docs)]

pub mod black;
pub mod bound;
pub mod calibrate;
pub mod cli;
pub mod cost;
pub mod error;
pub mod faults;
pub mod kernel_bench;
pub mod kernel_choice;
pub mod limits;
pub mod live;
pub mod mode;
pub mod noise;
pub mod output;
pub mod plot;
pub mod pool;
pub mod regime;
pub mod render;
pub mod reproduce;
pub mod run;
pub mod runtime_dir;
pub mod scale;
pub mod schema;
pub mod sweep;
pub mod tracer;

pub use error::HarnessError;

/// Jobs allocate and free many small buffers (ray queue segments, per-task outputs) across
/// threads; mimalloc does that faster than the system allocator. Set here, in the library,
/// so that the command line, the benches and the tests all run on it.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
