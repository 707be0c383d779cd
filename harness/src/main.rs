//! The `harness` binary.

/// Jobs allocate and free many small buffers (ray block lists, per-task outputs) across
/// threads; mimalloc does that faster than the system allocator.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    std::process::ExitCode::from(harness::cli::run(std::env::args_os()))
}
