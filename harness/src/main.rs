//! The `harness` binary.

fn main() -> std::process::ExitCode {
    std::process::ExitCode::from(harness::cli::run(std::env::args_os()))
}
