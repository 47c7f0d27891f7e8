//! Skipped checks are counted, not hidden: cargo shows a test that returns early as `ok`,
//! so every skip also goes to the file named by [`SKIP_LOG_ENV`], which
//! `scripts/test.sh` counts and prints in its summary.

use std::io::Write as _;
use std::path::PathBuf;

/// Environment variable naming the file that skipped checks are appended to.
pub const SKIP_LOG_ENV: &str = "ENGINE_SKIP_LOG";

/// A skip that could not be appended to the [`SKIP_LOG_ENV`] file.
#[derive(Debug, thiserror::Error)]
#[error("{check}: skipped, and {}: {source}", path.display())]
pub struct SkipLogError {
    /// The check that was skipped.
    pub check: String,
    /// The log file named by [`SKIP_LOG_ENV`].
    pub path: PathBuf,
    /// Why the line could not be written.
    #[source]
    pub source: std::io::Error,
}

/// Records that `check` was skipped because of `reason`: one line on stderr and, when
/// [`SKIP_LOG_ENV`] is set, one line appended to that file.
///
/// A skip that cannot be recorded must not pass silently: the error says which check and
/// which file, and a test fails on it (`.unwrap()`).
#[must_use = "a skip that was not logged would go uncounted"]
pub fn skip(check: &str, reason: &str) -> Result<(), SkipLogError> {
    let line = format!("SKIPPED: {check}: {reason}");
    eprintln!("{line}");
    if let Some(path) = std::env::var_os(SKIP_LOG_ENV) {
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .and_then(|mut f| writeln!(f, "{line}"))
            .map_err(|source| SkipLogError {
                check: check.to_owned(),
                path: PathBuf::from(path),
                source,
            })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    // One test for both cases: it sets the process-wide SKIP_LOG_ENV, which a second
    // test running in parallel would race with.
    #[test]
    fn a_skip_is_appended_and_an_unwritable_log_is_an_error() {
        let dir = std::env::temp_dir().join(format!("probekit-skip-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let log = dir.join("skips.log");
        std::env::set_var(SKIP_LOG_ENV, &log);
        skip("first check", "no reason").unwrap();
        skip("second check", "another").unwrap();
        assert_eq!(
            std::fs::read_to_string(&log).unwrap(),
            "SKIPPED: first check: no reason\nSKIPPED: second check: another\n"
        );
        // A directory cannot be opened for appending.
        std::env::set_var(SKIP_LOG_ENV, &dir);
        let e = skip("third check", "unlogged").unwrap_err();
        assert!(
            e.to_string()
                .starts_with(&format!("third check: skipped, and {}: ", dir.display())),
            "{e}"
        );
        std::env::remove_var(SKIP_LOG_ENV);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
