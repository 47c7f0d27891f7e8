//! Skipped checks are counted, not hidden: cargo shows a test that returns early as `ok`,
//! so every skip also goes to the file named by [`SKIP_LOG_ENV`], which
//! `scripts/test.sh` counts and prints in its summary.

use std::io::Write as _;

/// Environment variable naming the file that skipped checks are appended to.
pub const SKIP_LOG_ENV: &str = "ENGINE_SKIP_LOG";

/// Records that `check` was skipped because of `reason`: one line on stderr and, when
/// [`SKIP_LOG_ENV`] is set, one line appended to that file.
pub fn skip(check: &str, reason: &str) {
    let line = format!("SKIPPED: {check}: {reason}");
    eprintln!("{line}");
    if let Some(path) = std::env::var_os(SKIP_LOG_ENV) {
        let written = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .and_then(|mut f| writeln!(f, "{line}"));
        // A skip that cannot be recorded must not pass silently.
        if let Err(e) = written {
            panic!("{check}: skipped, and {}: {e}", path.to_string_lossy());
        }
    }
}
