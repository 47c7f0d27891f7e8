//! The game example runs as the README says: `game --frames 300 --validation` in a window
//! (the test command runs under `xvfb-run` when there is no display) exits 0, presents 300
//! frames, creates no object after frame 3, and prints `validation: 0 errors, 0 warnings`
//! last.

#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// `target/<profile>/examples/game`, beside this test's `deps/` directory (`cargo test`
/// builds a package's examples with its tests).
fn example() -> PathBuf {
    let exe = std::env::current_exe().expect("the test's own path");
    let profile_dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>");
    profile_dir.join("examples").join("game")
}

#[test]
fn the_game_example_runs_300_frames_in_a_window_with_no_validation_message() {
    if std::env::var_os("DISPLAY").is_none() {
        probekit::skip::skip(
            "techniques game example",
            "no X display (run under xvfb-run)",
        )
        .unwrap();
        return;
    }
    // The README's command runs from the repository root, where the default model's
    // relative path (`../shared/fixtures/...`) points.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = Command::new(example())
        .args(["--frames", "300", "--validation"])
        .current_dir(&root)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .expect("run target/release/examples/game");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(0),
        "stdout:\n{stdout}\nstderr:\n{stderr}"
    );
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(
        lines.last().copied(),
        Some("validation: 0 errors, 0 warnings"),
        "{stdout}"
    );
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("window: 300 frames presented, swapchain created 1 times")),
        "{stdout}"
    );
    assert!(
        lines.iter().any(|l| l.starts_with(
            "memory: objects created after frame 3: 0, bytes allocated after frame 3: 0"
        )),
        "{stdout}"
    );
}
