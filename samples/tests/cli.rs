//! The command-line contract of the samples, checked on the real binaries with the
//! validation layer on.

#![forbid(unsafe_code)]

mod common;

use common::{run, run_env};
use std::path::PathBuf;

fn out_dir() -> PathBuf {
    common::out_dir("samples-cli")
}

#[test]
fn triangle_renders_with_zero_validation_messages() {
    let png = out_dir().join("t.png");
    let _ = std::fs::remove_file(&png);
    let (code, stdout, stderr) = run(
        env!("CARGO_BIN_EXE_triangle"),
        &["--validation", "--out", png.to_str().unwrap()],
    );
    assert_eq!(code, 0, "stdout:\n{stdout}\nstderr:\n{stderr}");
    assert_eq!(
        stdout.lines().last(),
        Some("validation: 0 errors, 0 warnings"),
        "{stdout}"
    );
    assert!(
        stdout.contains("device: "),
        "the sample must print its device: {stdout}"
    );
    let img = image::open(&png).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (1280, 720));
    let clear = *img.get_pixel(0, 0);
    for (x, y) in [(0, 0), (1279, 0), (0, 719), (1279, 719)] {
        assert_eq!(*img.get_pixel(x, y), clear, "corner ({x},{y})");
    }
    // The clear colour is linear (0.02, 0.02, 0.04) stored through an sRGB target.
    assert_eq!(clear.0, [39, 39, 56, 255]);
    let centre = *img.get_pixel(640, 360);
    assert_ne!(
        centre, clear,
        "the centre pixel must be inside the triangle"
    );
    // Inside, all three vertex colours contribute.
    assert!(
        centre.0[0] > 60 && centre.0[1] > 60 && centre.0[2] > 60,
        "{centre:?}"
    );
}

#[test]
fn triangle_rejects_bad_input_with_status_2() {
    let bin = env!("CARGO_BIN_EXE_triangle");
    let png = out_dir().join("bad.png");
    for args in [
        vec!["--device", "does-not-exist"],
        vec!["--width", "0"],
        vec!["--width", "100000"],
        vec!["--height", "-3"],
        vec!["--no-such-flag"],
    ] {
        let mut all = args.clone();
        all.extend(["--out", png.to_str().unwrap()]);
        let (code, stdout, stderr) = run(bin, &all);
        assert_eq!(code, 2, "{args:?}: stdout {stdout} stderr {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert_eq!(
            stderr.trim_end().lines().count(),
            1,
            "{args:?}: one-line message, got {stderr}"
        );
        assert!(stderr.starts_with("error:"), "{args:?}: {stderr}");
    }
    assert!(!png.exists(), "no output may be written for bad input");
}

/// Runs the triangle sample with the loader pointed at a driver manifest that does not
/// exist: no Vulkan driver at all.
fn run_without_driver(args: &[&str]) -> (i32, String, String) {
    let nowhere = "/nonexistent/icd.json";
    let env = [("VK_ICD_FILENAMES", nowhere), ("VK_DRIVER_FILES", nowhere)];
    run_env(env!("CARGO_BIN_EXE_triangle"), args, &env)
}

#[test]
fn no_vulkan_driver_is_one_clear_sentence_and_status_2() {
    let png = out_dir().join("nodriver.png");
    let _ = std::fs::remove_file(&png);
    let (code, _, stderr) =
        run_without_driver(&["--backend", "vulkan", "--out", png.to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("mesa-vulkan-drivers"),
        "names what to install: {stderr}"
    );
    assert!(!png.exists());
}

#[test]
fn no_vulkan_driver_falls_back_to_the_reference_and_says_so() {
    let png = out_dir().join("fallback.png");
    let _ = std::fs::remove_file(&png);
    let (code, stdout, stderr) = run_without_driver(&["--out", png.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(
        stderr.contains("software reference rasteriser") && stderr.contains("mesa-vulkan-drivers"),
        "{stderr}"
    );
    assert!(
        stdout.starts_with("device: software reference rasteriser"),
        "{stdout}"
    );
    assert_eq!(
        image::open(&png).unwrap().to_rgba8().dimensions(),
        (1280, 720)
    );
}

#[test]
fn soft_backend_matches_lavapipe_coverage_exactly_and_colour_within_one() {
    let dir = out_dir();
    let (soft, vk) = (dir.join("soft.png"), dir.join("vk.png"));
    let bin = env!("CARGO_BIN_EXE_triangle");
    // The reference makes no Vulkan calls: --validation says so instead of printing a
    // validation line that would claim a check that did not happen.
    let (code, out, err) = run(
        bin,
        &[
            "--backend",
            "soft",
            "--validation",
            "--out",
            soft.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        out.starts_with("device: software reference rasteriser"),
        "{out}"
    );
    assert!(!out.contains("validation:"), "{out}");
    assert!(
        err.contains("--validation has no effect without Vulkan"),
        "{err}"
    );
    // The comparison is with lavapipe: select it by name and check the device line.
    let (code, out, err) = run(
        bin,
        &[
            "--backend",
            "vulkan",
            "--device",
            "llvmpipe",
            "--validation",
            "--out",
            vk.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        out.starts_with("device: llvmpipe") && out.contains("driver llvmpipe (Mesa"),
        "{out}"
    );
    assert_eq!(
        out.lines().last(),
        Some("validation: 0 errors, 0 warnings"),
        "{out}"
    );
    let (a, b) = (
        image::open(&soft).unwrap().to_rgba8(),
        image::open(&vk).unwrap().to_rgba8(),
    );
    let clear = *b.get_pixel(0, 0);
    let (mut coverage_differs, mut max_diff, mut equal) = (0, 0u8, 0usize);
    for (pa, pb) in a.pixels().zip(b.pixels()) {
        if (*pa == clear) != (*pb == clear) {
            coverage_differs += 1;
        }
        let d =
            pa.0.iter()
                .zip(pb.0.iter())
                .map(|(x, y)| x.abs_diff(*y))
                .max()
                .unwrap();
        max_diff = max_diff.max(d);
        equal += usize::from(d == 0);
    }
    println!("soft vs lavapipe: coverage differs {coverage_differs}, max diff {max_diff}, exactly equal {equal} of {}", a.len() / 4);
    assert_eq!(coverage_differs, 0, "pixels whose coverage differs");
    assert!(max_diff <= 1, "max channel difference {max_diff}");
    // Most pixels agree exactly; the rest differ by the sRGB encoder's last bit.
    assert!(
        equal * 10 >= a.len() / 4 * 9,
        "only {equal} of {} pixels exactly equal",
        a.len() / 4
    );
}

/// `memory: objects created after frame 3: K, bytes allocated after frame 3: B, resident
/// KiB after frame 100: R1, after frame N: R2` as numbers (R1 absent below 100 frames).
fn memory_line(stdout: &str) -> (u64, u64, Option<u64>, u64) {
    let line = stdout
        .lines()
        .find(|l| l.starts_with("memory: "))
        .unwrap_or_else(|| panic!("no memory line: {stdout}"));
    // Each comma-separated part ends with its value.
    let vals: Vec<Option<u64>> = line
        .split(", ")
        .map(|part| part.split_whitespace().last().and_then(|w| w.parse().ok()))
        .collect();
    assert_eq!(vals.len(), 4, "{line}");
    (
        vals[0].unwrap(),
        vals[1].unwrap(),
        vals[2],
        vals[3].unwrap(),
    )
}

#[test]
fn two_thousand_frames_create_nothing_after_the_third_and_hold_memory_steady() {
    let png = out_dir().join("frames.png");
    let _ = std::fs::remove_file(&png);
    let (code, stdout, stderr) = run(
        env!("CARGO_BIN_EXE_triangle"),
        &[
            "--frames",
            "2000",
            "--validation",
            "--out",
            png.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert_eq!(
        stdout.lines().last(),
        Some("validation: 0 errors, 0 warnings"),
        "{stdout}"
    );
    let (objects, bytes, rss_100, rss_end) = memory_line(&stdout);
    println!("objects {objects}, bytes {bytes}, resident KiB after 100: {rss_100:?}, after 2000: {rss_end}");
    assert_eq!((objects, bytes), (0, 0), "{stdout}");
    // Every kind, descriptor sets too (the triangle binds none).
    assert_eq!(common::objects_line(&stdout).1, [], "{stdout}");
    let rss_100 = rss_100.expect("resident memory after frame 100");
    assert!(
        rss_end * 100 <= rss_100 * 105,
        "resident memory grew from {rss_100} KiB (frame 100) to {rss_end} KiB (frame 2000)"
    );
    // The last frame is the same picture as a single-frame run.
    let single = out_dir().join("single.png");
    let (code, _, _) = run(
        env!("CARGO_BIN_EXE_triangle"),
        &["--out", single.to_str().unwrap()],
    );
    assert_eq!(code, 0);
    assert_eq!(
        image::open(&png).unwrap().to_rgba8(),
        image::open(&single).unwrap().to_rgba8()
    );
}

#[test]
fn bench_prints_the_documented_statistics() {
    let png = out_dir().join("bench.png");
    let (code, stdout, stderr) = run(
        env!("CARGO_BIN_EXE_triangle"),
        &[
            "--bench",
            "20",
            "--width",
            "64",
            "--height",
            "64",
            "--out",
            png.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    let start = lines
        .iter()
        .position(|l| l.starts_with("bench: "))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert_eq!(
        lines[start],
        "bench: 20 frames after 5 warm-up, 2 frames in flight"
    );
    for (line, prefix) in lines[start + 1..].iter().zip([
        "cpu frame ms: mean ",
        "cpu wait ms: mean ",
        "cpu split ms: plan ",
        "gpu frame ms: mean ",
        "gpu pass ms: triangle ",
        "fps: ",
    ]) {
        assert!(
            line.starts_with(prefix),
            "{line:?} should start with {prefix:?}"
        );
    }
    let fps: f64 = lines[start + 6][5..].parse().unwrap();
    assert!(fps > 0.0, "{stdout}");
    for bad in [
        &["--bench", "0"][..],
        &["--frames", "0"],
        &["--frames-in-flight", "9"],
        &["--frames", "3", "--bench", "3"],
    ] {
        let (code, _, stderr) = run(env!("CARGO_BIN_EXE_triangle"), bad);
        assert_eq!(code, 2, "{bad:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{bad:?}: {stderr}");
    }
}
