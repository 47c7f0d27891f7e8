//! The command-line contract of the samples, checked on the real binaries with the
//! validation layer on.

use std::path::PathBuf;
use std::process::Command;

fn out_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("samples-cli");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(bin: &str, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(bin)
        .args(args)
        .env("XDG_RUNTIME_DIR", "/tmp")
        .output()
        .expect("run sample");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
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

#[test]
fn no_vulkan_driver_is_one_clear_sentence_and_status_2() {
    let png = out_dir().join("nodriver.png");
    let out = Command::new(env!("CARGO_BIN_EXE_triangle"))
        .args(["--out", png.to_str().unwrap()])
        .env("XDG_RUNTIME_DIR", "/tmp")
        // Points the loader at a driver manifest that does not exist: no ICD at all.
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("mesa-vulkan-drivers"),
        "names what to install: {stderr}"
    );
    assert!(!png.exists());
}
