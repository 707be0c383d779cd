//! Rayon pools of a requested size, for the commands that run work on a number of threads.

use crate::error::HarnessError;

/// Runs `f` on a rayon pool of `threads` threads (all cores when `None`).
pub fn in_pool<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T, HarnessError> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(threads) = threads {
        pool = pool.num_threads(threads);
    }
    let pool = pool.build().map_err(|e| HarnessError::Argument {
        name: "threads".into(),
        message: e.to_string(),
    })?;
    Ok(pool.install(f))
}
