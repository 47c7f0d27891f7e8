//! `--window` on a (virtual) X display: 300 presented frames with the validation layer,
//! a resize in mid-run that recreates the swapchain, a minimised (zero-extent) spell that
//! neither crashes nor spins the CPU, and a clear error without a display.
//!
//! `scripts/test.sh` runs the tests under `xvfb-run -a`; run alone, each command is
//! wrapped in `xvfb-run -a` when `DISPLAY` is unset (setup.sh installs xvfb).

use std::process::Command;

mod common;

const TRIANGLE: &str = env!("CARGO_BIN_EXE_triangle");

/// Runs the triangle with `args` on a display; returns (status, stdout, stderr).
fn on_display(args: &[&str]) -> (i32, String, String) {
    let mut cmd = if std::env::var_os("DISPLAY").is_some() {
        Command::new(TRIANGLE)
    } else {
        let mut c = Command::new("xvfb-run");
        c.args(["-a", TRIANGLE]);
        c
    };
    cmd.args(args).env("XDG_RUNTIME_DIR", "/tmp");
    let out = cmd
        .output()
        .expect("run the triangle (xvfb-run comes with the Debian package xvfb)");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `window: N frames presented, swapchain created K times, last extent WxH`.
fn window_line(stdout: &str) -> (u64, u64, String) {
    let line = stdout
        .lines()
        .find(|l| l.starts_with("window: "))
        .unwrap_or_else(|| panic!("no window line: {stdout}"));
    let w: Vec<&str> = line.split_whitespace().collect();
    (
        w[1].parse().unwrap(),
        w[6].parse().unwrap(),
        w[w.len() - 1].to_owned(),
    )
}

const CLEAN: &str = "validation: 0 errors, 0 warnings";

#[test]
fn three_hundred_frames_in_a_window_validate_clean() {
    let (code, stdout, stderr) = on_display(&["--window", "--frames", "300", "--validation"]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert_eq!(stdout.lines().last(), Some(CLEAN), "{stdout}");
    let (frames, created, extent) = window_line(&stdout);
    assert_eq!(
        (frames, created, extent.as_str()),
        (300, 1, "1280x720"),
        "{stdout}"
    );
    assert!(
        stdout.contains("memory: objects created after frame 3: 0,"),
        "{stdout}"
    );
    let (all, after_3) = common::objects_line(&stdout);
    assert_eq!(after_3, [], "{stdout}");
    assert!(all.contains(&("swapchain".into(), 1)), "{stdout}");
    assert!(all.contains(&("surface".into(), 1)), "{stdout}");
}

#[test]
fn a_resize_in_mid_run_recreates_the_swapchain_without_validation_messages() {
    let (code, stdout, stderr) = on_display(&[
        "--window",
        "--frames",
        "200",
        "--validation",
        "--resize-at",
        "100:400x288",
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert_eq!(stdout.lines().last(), Some(CLEAN), "{stdout}");
    let (frames, created, extent) = window_line(&stdout);
    assert_eq!(frames, 200, "{stdout}");
    assert!(
        created >= 2,
        "the resize must recreate the swapchain: {stdout}"
    );
    assert_eq!(extent, "400x288", "{stdout}");
    // After frame 3, the recreations alone: one swapchain each, with a view and a
    // semaphore per image. At least the resize's falls after frame 3; the window system
    // may send an early resize too, before it (so not every recreation need count).
    let (_, after_3) = common::objects_line(&stdout);
    let kinds: Vec<&str> = after_3.iter().map(|(k, _)| k.as_str()).collect();
    assert_eq!(kinds, ["image view", "semaphore", "swapchain"], "{stdout}");
    let swapchains = after_3[2].1;
    assert!((1..created).contains(&swapchains), "{stdout}");
    assert_eq!(after_3[0].1, after_3[1].1, "{stdout}");
    assert!(after_3[0].1 >= 2 * swapchains, "{stdout}");
    let total: u64 = after_3.iter().map(|(_, n)| n).sum();
    assert!(
        stdout.contains(&format!("memory: objects created after frame 3: {total},")),
        "{stdout}"
    );
}

#[test]
fn a_minimised_window_neither_crashes_nor_spins() {
    let (code, stdout, stderr) = on_display(&[
        "--window",
        "--frames",
        "60",
        "--validation",
        "--minimise-at",
        "30",
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert_eq!(stdout.lines().last(), Some(CLEAN), "{stdout}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("minimised for "))
        .unwrap_or_else(|| panic!("{stdout}"));
    // "minimised for T ms: cpu C ms": asleep, not polling.
    let w: Vec<&str> = line.split_whitespace().collect();
    let (wall, cpu): (u64, u64) = (w[2].parse().unwrap(), w[5].parse().unwrap());
    assert!(wall >= 500, "{line}");
    assert!(
        cpu <= 50,
        "the zero-extent wait used {cpu} ms of CPU in {wall} ms: {line}"
    );
    assert_eq!(window_line(&stdout).0, 60, "{stdout}");
}

#[test]
fn window_without_a_display_exits_2_with_one_sentence() {
    let out = Command::new(TRIANGLE)
        .args(["--window"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env("XDG_RUNTIME_DIR", "/tmp")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.starts_with("error: no display"), "{stderr}");
}

#[test]
fn bad_window_options_are_usage_errors() {
    for bad in [
        &["--window", "--present-mode", "sometimes"][..],
        &["--window", "--resize-at", "10:0x5"],
    ] {
        let out = Command::new(TRIANGLE).args(bad).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{bad:?}: {stderr}");
    }
}
