//! `--window` on a (virtual) X display: 300 presented frames with the validation layer,
//! a resize in mid-run that recreates the swapchain, a simulated minimise (zero extent)
//! that neither crashes nor spins the CPU, and a clear error without a display.
//!
//! And what the window showed, read back from the X server (`xwd`) on a private Xvfb
//! display each: a scene sample's window holds exactly its headless PNG, and a real
//! minimise through a window manager (jwm, driven by `xdotool`) pauses rendering, and
//! the restored window is drawn again.
//!
//! `scripts/test.sh` runs the tests under `xvfb-run -a`; run alone, each command is
//! wrapped in `xvfb-run -a` when `DISPLAY` is unset (setup.sh installs xvfb). The
//! capture tests start their own Xvfb; without a tool they need they record a skip.

#![forbid(unsafe_code)]

mod common;

use samples::x11::{missing_tools, VirtualDisplay};
use std::io::{BufRead, BufReader, Read as _, Write as _};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

const TRIANGLE: &str = env!("CARGO_BIN_EXE_triangle");
const SHADOW_MAPPING: &str = env!("CARGO_BIN_EXE_shadow_mapping");
const SHOWCASE: &str = env!("CARGO_BIN_EXE_showcase");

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
        .find(|l| l.starts_with("window: ") && l.contains(" frames presented, "))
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
fn a_simulated_zero_extent_minimise_neither_crashes_nor_spins() {
    let (code, stdout, stderr) = on_display(&[
        "--window",
        "--frames",
        "60",
        "--validation",
        "--simulate-minimise-at",
        "30",
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert_eq!(stdout.lines().last(), Some(CLEAN), "{stdout}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("simulated minimise (zero extent) for "))
        .unwrap_or_else(|| panic!("{stdout}"));
    // "simulated minimise (zero extent) for T ms: cpu C ms": asleep, not polling.
    let w: Vec<&str> = line.split_whitespace().collect();
    let (wall, cpu): (u64, u64) = (w[5].parse().unwrap(), w[8].parse().unwrap());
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

// ---------------------------------------------------------------------------------------
// What the window showed.

/// Whether every tool of `tools` is there; if not, records `check` as skipped.
fn tools_or_skip(check: &str, tools: &[&str]) -> bool {
    let missing = missing_tools(tools);
    if !missing.is_empty() {
        common::skip(
            check,
            &format!(
                "{} not found (scripts/setup.sh installs the packages)",
                missing.join(", ")
            ),
        );
    }
    missing.is_empty()
}

/// A sample running in a window on a private display, driven through `--hold-at`.
struct Running {
    child: Child,
    stdin: Option<ChildStdin>,
    lines: mpsc::Receiver<String>,
    stdout: Vec<String>,
}

impl Running {
    fn start(display: &VirtualDisplay, bin: &str, args: &[&str]) -> Self {
        let mut child = display
            .command(bin)
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start the sample");
        let stdout = child.stdout.take().expect("stdout");
        let (send, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if send.send(line).is_err() {
                    break;
                }
            }
        });
        Self {
            stdin: child.stdin.take(),
            child,
            lines,
            stdout: Vec::new(),
        }
    }

    /// The next line of standard output that starts with `prefix` (within 120 s).
    fn wait_for(&mut self, prefix: &str) -> String {
        loop {
            match self.lines.recv_timeout(Duration::from_secs(120)) {
                Ok(line) => {
                    self.stdout.push(line.clone());
                    if line.starts_with(prefix) {
                        return line;
                    }
                }
                Err(e) => {
                    let _ = self.child.kill();
                    let mut stderr = String::new();
                    if let Some(mut err) = self.child.stderr.take() {
                        let _ = err.read_to_string(&mut stderr);
                    }
                    panic!(
                        "no line starting with {prefix:?} ({e}); stdout:\n{}\nstderr:\n{stderr}",
                        self.stdout.join("\n")
                    );
                }
            }
        }
    }

    /// Releases the current hold.
    fn go_on(&mut self) {
        let stdin = self.stdin.as_mut().expect("stdin");
        writeln!(stdin).expect("write to the sample");
    }

    /// CPU time the sample has used (user + system, ms), from `/proc/PID/stat`.
    fn cpu_ms(&self) -> u64 {
        let stat = std::fs::read_to_string(format!("/proc/{}/stat", self.child.id())).unwrap();
        let f: Vec<&str> = stat
            .rsplit_once(')')
            .unwrap()
            .1
            .split_whitespace()
            .collect();
        // utime and stime, in clock ticks of 10 ms (Linux's USER_HZ).
        (f[11].parse::<u64>().unwrap() + f[12].parse::<u64>().unwrap()) * 10
    }

    /// Closes standard input and waits: (status, all of stdout, stderr).
    fn finish(mut self) -> (i32, String, String) {
        drop(self.stdin.take());
        let mut stderr = String::new();
        if let Some(mut err) = self.child.stderr.take() {
            err.read_to_string(&mut stderr).unwrap();
        }
        let status = self.child.wait().unwrap();
        self.stdout.extend(self.lines.iter());
        (status.code().unwrap_or(-1), self.stdout.join("\n"), stderr)
    }
}

/// `hold: before frame N, window 0xID, WxH` -> (N, ID, W, H).
fn parse_hold(line: &str) -> (u64, u64, u32, u32) {
    let w: Vec<&str> = line.split([' ', ',']).filter(|s| !s.is_empty()).collect();
    let (size_w, size_h) = w[6].split_once('x').unwrap();
    (
        w[3].parse().unwrap(),
        u64::from_str_radix(w[5].trim_start_matches("0x"), 16).unwrap(),
        size_w.parse().unwrap(),
        size_h.parse().unwrap(),
    )
}

/// Renders `bin` headless at `width` x `height` (`--frames 2`, lavapipe) and returns its
/// RGBA pixels.
fn headless(bin: &str, name: &str, width: u32, height: u32) -> Vec<u8> {
    let path = common::out_dir("window_capture").join(format!("{name}_{width}x{height}.png"));
    let (w, h) = (width.to_string(), height.to_string());
    let (code, stdout, stderr) = common::run(
        bin,
        &[
            "--out",
            path.to_str().unwrap(),
            "--width",
            &w,
            "--height",
            &h,
            "--frames",
            "2",
            "--backend",
            "vulkan",
            "--validation",
        ],
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    let png = image::open(&path).unwrap().to_rgba8();
    assert_eq!(png.dimensions(), (width, height));
    png.into_raw()
}

/// Captures window `id` and asserts it is `w` x `h` and shows exactly `rgba` (the
/// headless frame, which the window holds in BGRA instead of RGBA). The presentation
/// engine hands frames to the X server on its own thread, so a capture that differs is
/// taken again, up to 20 times 50 ms apart; the last one must match.
fn assert_window_shows(
    display: &VirtualDisplay,
    id: u64,
    (w, h): (u32, u32),
    rgba: &[u8],
    what: &str,
) {
    let mut attempt = 0;
    let diff = loop {
        attempt += 1;
        let capture = display.capture(id).unwrap();
        assert_eq!(
            (capture.width, capture.height),
            (w, h),
            "{what}: the capture's size"
        );
        let diff = capture.diff_rgba(w, h, rgba).unwrap();
        if diff.differing == 0 || attempt == 20 {
            break diff;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    println!(
        "{what}: {w}x{h} captured (capture {attempt}), {} of {} pixels differ from the \
         headless PNG (max {})",
        diff.differing,
        w * h,
        diff.max
    );
    assert_eq!(
        diff.differing, 0,
        "{what}: first differing pixel (x, y, window, headless): {:?}",
        diff.first
    );
}

/// `shadow_mapping --window --headless-view` shows exactly the PNG `--out` writes at the
/// same size: the same passes into a B8G8R8A8_SRGB swapchain image instead of an
/// R8G8B8A8_SRGB target, read back by the X server instead of a copy.
#[test]
fn a_scene_samples_window_shows_its_headless_frame() {
    if !tools_or_skip("window capture: shadow_mapping", &["Xvfb", "xwd"]) {
        return;
    }
    let (w, h) = (320, 180);
    let png = headless(SHADOW_MAPPING, "shadow_mapping", w, h);
    let display = VirtualDisplay::start(1024, 768).unwrap();
    let mut run = Running::start(
        &display,
        SHADOW_MAPPING,
        &[
            "--window",
            "--headless-view",
            "--frames",
            "2",
            "--hold-at",
            "2",
            "--width",
            "320",
            "--height",
            "180",
            "--validation",
        ],
    );
    let (frame, id, cw, ch) = parse_hold(&run.wait_for("hold: "));
    assert_eq!((frame, cw, ch), (2, w, h));
    assert_window_shows(&display, id, (w, h), &png, "shadow_mapping window");
    run.go_on();
    let (code, stdout, stderr) = run.finish();
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert_eq!(stdout.lines().last(), Some(CLEAN), "{stdout}");
    assert_eq!(window_line(&stdout).0, 2, "{stdout}");
}

/// A real minimise: the window manager (jwm) iconifies the window on the request a
/// taskbar sends (`xdotool windowminimize`), which unmaps it; the sample notices (winit
/// reads `_NET_WM_STATE_HIDDEN`), presents nothing and sleeps; restoring it
/// (`xdotool windowactivate`) maps it again, blank, and the sample draws it again.
#[test]
fn a_real_minimise_pauses_rendering_and_the_restored_window_is_drawn_again() {
    let tools = ["Xvfb", "xwd", "xprop", "xdotool", "jwm"];
    if !tools_or_skip("window capture: real minimise", &tools) {
        return;
    }
    let (w, h) = (320, 240);
    let png = headless(TRIANGLE, "triangle", w, h);
    let mut display = VirtualDisplay::start(1024, 768).unwrap();
    display.start_window_manager().unwrap();
    let mut run = Running::start(
        &display,
        TRIANGLE,
        &[
            "--window",
            "--headless-view",
            "--validation",
            "--frames",
            "20",
            "--hold-at",
            "10",
            "--hold-at",
            "20",
            "--width",
            "320",
            "--height",
            "240",
        ],
    );
    let (frame, id, ..) = parse_hold(&run.wait_for("hold: "));
    assert_eq!(frame, 10);
    assert_window_shows(&display, id, (w, h), &png, "before the minimise");
    assert_eq!(display.wm_state(id).unwrap().as_deref(), Some("Normal"));
    let (x, y) = display.window_position(id).unwrap();

    display.minimise(id).unwrap();
    display.wait_wm_state(id, "Iconic").unwrap();
    // Unmapped: the screen where the window was shows something else now.
    let gone = display.capture_root().unwrap().crop(x, y, w, h).unwrap();
    let diff = gone.diff_rgba(w, h, &png).unwrap();
    println!(
        "minimised: the screen at the window's place differs from the triangle in {} of {} \
         pixels",
        diff.differing,
        w * h
    );
    assert!(diff.differing > (w * h / 2) as usize, "{diff:?}");
    run.go_on();
    let paused = run.wait_for("window: minimised by the window manager");
    assert!(
        paused.contains("before frame 10: rendering paused"),
        "{paused}"
    );
    let cpu0 = run.cpu_ms();
    std::thread::sleep(Duration::from_millis(500));
    let cpu = run.cpu_ms() - cpu0;
    println!("{paused}; then {cpu} ms of CPU in 500 ms");
    // Rendering at 320x240 on lavapipe keeps a core busy; asleep, next to nothing.
    assert!(
        cpu <= 100,
        "the minimised sample used {cpu} ms of CPU in 500 ms"
    );

    display.activate(id).unwrap();
    display.wait_wm_state(id, "Normal").unwrap();
    let restored = run.wait_for("window: restored after ");
    println!("{restored}");
    assert!(
        restored.ends_with("rendering resumed at frame 10"),
        "{restored}"
    );
    let (frame, ..) = parse_hold(&run.wait_for("hold: "));
    assert_eq!(frame, 20);
    // Mapped again without contents of its own: what it shows now was presented after
    // the restore.
    assert_window_shows(&display, id, (w, h), &png, "after the restore");
    run.go_on();
    let (code, stdout, stderr) = run.finish();
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert_eq!(stdout.lines().last(), Some(CLEAN), "{stdout}");
    assert_eq!(window_line(&stdout).0, 20, "{stdout}");
}

/// `showcase --window --width 960 --height 540` opens at that size on the headless view:
/// frame 1, copied from the swapchain image by the screenshot hook (the copy F12 makes),
/// is the headless PNG of that size (`--frames 2`: frames 0 and 1) exactly. Then real
/// keys (XTEST, `xdotool key`) in a hold before frame 3: P pauses, so no frame is drawn
/// after the hold; F12 draws and writes one (frame 3); P resumes, and the run ends after
/// 6 frames, clean.
#[test]
fn the_showcase_window_opens_as_asked_and_its_keys_pause_and_screenshot() {
    if !tools_or_skip("window keys: showcase", &["Xvfb", "xdotool"]) {
        return;
    }
    let (w, h) = (960, 540);
    let png = headless(SHOWCASE, "showcase", w, h);
    let dir = common::out_dir("window_screenshots");
    for f in ["showcase-frame1.png", "showcase-frame3.png"] {
        let _ = std::fs::remove_file(dir.join(f));
    }
    let display = VirtualDisplay::start(1280, 1024).unwrap();
    let mut run = Running::start(
        &display,
        SHOWCASE,
        &[
            "--window",
            "--width",
            "960",
            "--height",
            "540",
            "--frames",
            "6",
            "--hold-at",
            "3",
            "--screenshot-at",
            "1",
            "--screenshot-dir",
            dir.to_str().unwrap(),
            "--validation",
        ],
    );
    let shot = run.wait_for("screenshot: wrote ");
    assert!(shot.ends_with("showcase-frame1.png (960x540)"), "{shot}");
    let frame1 = image::open(dir.join("showcase-frame1.png"))
        .unwrap()
        .to_rgba8();
    assert_eq!(frame1.dimensions(), (w, h));
    let differing = frame1
        .as_raw()
        .chunks(4)
        .zip(png.chunks(4))
        .filter(|(a, b)| a[..3] != b[..3])
        .count();
    assert_eq!(
        differing, 0,
        "pixels of the window's frame 1 unlike the headless PNG"
    );
    let (frame, id, cw, ch) = parse_hold(&run.wait_for("hold: "));
    assert_eq!((frame, cw, ch), (3, w, h));
    display.key(id, "p").unwrap();
    assert_eq!(run.wait_for("window: paused"), "window: paused at frame 3");
    run.go_on();
    display.key(id, "F12").unwrap();
    let shot = run.wait_for("screenshot: wrote ");
    assert!(shot.ends_with("showcase-frame3.png (960x540)"), "{shot}");
    display.key(id, "p").unwrap();
    assert_eq!(
        run.wait_for("window: resumed"),
        "window: resumed at frame 4"
    );
    let (code, stdout, stderr) = run.finish();
    assert_eq!(code, 0, "{stdout}{stderr}");
    let (presented, _, extent) = window_line(&stdout);
    assert_eq!((presented, extent.as_str()), (6, "960x540"), "{stdout}");
    assert_eq!(stdout.lines().last(), Some(CLEAN), "{stdout}");
}
