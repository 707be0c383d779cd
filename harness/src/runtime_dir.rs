//! A runtime directory for the graphics stack. The Vulkan loader's window-system probes
//! (Mesa's, through libwayland) print "error: XDG_RUNTIME_DIR is invalid or not set in the
//! environment." on every adapter they open when the variable is unset, as it is on a
//! terminal-less machine; those lines are no errors of the harness. The binary gives the
//! process a private one before any adapter opens.

use std::path::PathBuf;

/// Points `XDG_RUNTIME_DIR` at a private directory of this user's (made with mode 0700 under
/// the temporary directory) when it is unset or not a directory; leaves a valid one alone.
/// Call it first thing in `main`, while the process has one thread: it sets an environment
/// variable.
pub fn ensure() {
    let valid = std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| PathBuf::from(d).is_dir());
    if valid {
        return;
    }
    let dir = std::env::temp_dir().join(format!("harness-runtime-{}", user_id()));
    if make_private(&dir).is_ok() {
        // SAFETY: called at the start of `main`, before any other thread exists, so no other
        // thread reads or writes the environment meanwhile.
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
    }
}

/// Returns this process's user id as the name of its directory (the process id elsewhere).
fn user_id() -> u32 {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let Ok(meta) = std::fs::metadata("/proc/self") {
            return meta.uid();
        }
    }
    std::process::id()
}

/// Makes `dir` (if missing) readable by its owner alone.
fn make_private(dir: &std::path::Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o700))?;
    }
    Ok(())
}
