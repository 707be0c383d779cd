//! The `harness` binary.

fn main() -> std::process::ExitCode {
    harness::runtime_dir::ensure();
    std::process::ExitCode::from(harness::cli::run(std::env::args_os()))
}
