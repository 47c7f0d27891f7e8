//! Helpers shared by the sample command-line tests: run a real binary, scratch folders.
#![allow(dead_code)] // each test file uses a different subset

use std::path::PathBuf;
use std::process::Command;

/// A scratch folder `name` under the target's test directory.
pub fn out_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `bin` with `args` and extra environment variables; returns (status, stdout, stderr).
pub fn run_env(bin: &str, args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let mut cmd = Command::new(bin);
    cmd.args(args).env("XDG_RUNTIME_DIR", "/tmp");
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().expect("run sample");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs `bin` with `args`; returns (status, stdout, stderr).
pub fn run(bin: &str, args: &[&str]) -> (i32, String, String) {
    run_env(bin, args, &[])
}

/// Records a skipped check as `integration::skip::skip` does (this crate cannot depend on
/// `integration`, which depends on it): a line on stderr and one appended to the file
/// `ENGINE_SKIP_LOG` names, which `scripts/test.sh` counts.
pub fn skip(check: &str, reason: &str) {
    use std::io::Write as _;
    let line = format!("SKIPPED: {check}: {reason}");
    eprintln!("{line}");
    if let Some(path) = std::env::var_os("ENGINE_SKIP_LOG") {
        let written = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .and_then(|mut f| writeln!(f, "{line}"));
        if let Err(e) = written {
            panic!("{check}: skipped, and {}: {e}", path.to_string_lossy());
        }
    }
}
