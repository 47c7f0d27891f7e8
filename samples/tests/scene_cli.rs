//! The scene samples' command lines: CesiumMan in all three glTF containers (validated,
//! identical images, the model covering a plausible area), bad models and bad options as
//! exit status 2 with the loader's message, the software backend's bench lines, and each
//! scene sample in a window under the validation layer.

#![forbid(unsafe_code)]

mod common;

use std::process::Command;

const VIEWER: &str = env!("CARGO_BIN_EXE_gltf_viewer");
const CLEAN: &str = "validation: 0 errors, 0 warnings";
const FIXTURES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../shared/fixtures/gltf/CesiumMan"
);

fn rgba(path: &std::path::Path) -> image::RgbaImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba8()
}

#[test]
fn cesium_man_in_every_container_validates_and_draws_the_same_image() {
    let dir = common::out_dir("scene_cli_cesium");
    let mut images = Vec::new();
    for container in [
        "glTF/CesiumMan.gltf",
        "glTF-Embedded/CesiumMan.gltf",
        "glTF-Binary/CesiumMan.glb",
    ] {
        let model = format!("{FIXTURES}/{container}");
        let out = dir.join(format!("{}.png", container.replace('/', "_")));
        let (code, stdout, stderr) = common::run(
            VIEWER,
            &[
                "--validation",
                "--device",
                "llvmpipe",
                "--model",
                &model,
                "--width",
                "320",
                "--height",
                "240",
                "--out",
                out.to_str().unwrap(),
            ],
        );
        assert_eq!(code, 0, "{container}: {stdout}{stderr}");
        assert_eq!(stdout.lines().last(), Some(CLEAN), "{container}: {stdout}");
        assert!(
            stderr.contains("skinning ignored: skinned meshes are drawn in bind pose"),
            "{stderr}"
        );
        images.push((container, rgba(&out)));
    }
    let (_, first) = &images[0];
    for (name, img) in &images[1..] {
        assert!(
            img.as_raw() == first.as_raw(),
            "{name} differs from {}",
            images[0].0
        );
    }
    // The model, not just the clear colour: pixels that differ from the corner's, and
    // the box around them.
    let bg = *first.get_pixel(0, 0);
    let mut count = 0u32;
    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
    for (x, y, p) in first.enumerate_pixels() {
        if *p != bg {
            count += 1;
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
        }
    }
    let share = count as f64 / (320.0 * 240.0);
    println!(
        "CesiumMan covers {count} pixels ({:.1}%), box {x0},{y0}..{x1},{y1}",
        share * 100.0
    );
    assert!(
        share > 0.04,
        "model covers only {:.2}% of the image",
        share * 100.0
    );
    assert!(
        x1 - x0 > 80 && y1 - y0 > 80,
        "model box {x0},{y0}..{x1},{y1}"
    );
    // Framed: the box is inside the image with a margin.
    assert!(
        x0 > 0 && y0 > 0 && x1 < 319 && y1 < 239,
        "model box touches the edge: {x0},{y0}..{x1},{y1}"
    );
}

#[test]
fn bad_models_are_input_errors_naming_the_file_and_the_gltf_path() {
    let dir = common::out_dir("scene_cli_bad");
    let bad = dir.join("bad.gltf");
    std::fs::write(
        &bad,
        r#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":7}}]}]}"#,
    )
    .unwrap();
    let truncated = dir.join("truncated.glb");
    let glb = std::fs::read(format!("{FIXTURES}/glTF-Binary/CesiumMan.glb")).unwrap();
    std::fs::write(&truncated, &glb[..glb.len() / 2]).unwrap();
    let cases = [
        (dir.join("missing.gltf"), "missing.gltf"),
        (
            bad.clone(),
            "bad.gltf: meshes[0].primitives[0].attributes.POSITION",
        ),
        (truncated.clone(), "truncated.glb"),
    ];
    for (model, want) in cases {
        let out = dir.join("out.png");
        let _ = std::fs::remove_file(&out);
        let (code, stdout, stderr) = common::run(
            VIEWER,
            &[
                "--model",
                model.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
        );
        assert_eq!(code, 2, "{}: {stdout}{stderr}", model.display());
        assert!(stderr.contains(want), "{}: {stderr}", model.display());
        assert!(stderr.starts_with("error: "), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!out.exists(), "an output file was written for a bad model");
    }
    let (code, _, stderr) = common::run(
        VIEWER,
        &[
            "--model",
            &format!("{FIXTURES}/glTF-Binary/CesiumMan.glb"),
            "--msaa",
            "3",
        ],
    );
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("1 or 4"), "{stderr}");
}

#[test]
fn the_software_backend_benches_per_pass() {
    let dir = common::out_dir("scene_cli_bench");
    let out = dir.join("nm.png");
    let (code, stdout, stderr) = common::run(
        env!("CARGO_BIN_EXE_normal_mapping"),
        &[
            "--backend",
            "soft",
            "--bench",
            "3",
            "--width",
            "160",
            "--height",
            "90",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    let line = |p: &str| {
        stdout
            .lines()
            .find(|l| l.starts_with(p))
            .unwrap_or_else(|| panic!("no '{p}' line: {stdout}"))
            .to_owned()
    };
    assert!(line("bench: 3 frames").contains("software backend"));
    assert!(line("cpu frame ms: mean").contains("p95"));
    let passes = line("cpu pass ms (mean/median): ");
    assert!(
        passes.contains("phong ") && passes.contains("resolve "),
        "{passes}"
    );
    assert!(line("gpu frame ms:").contains("n/a"));
}

/// Runs `bin` with `args` on a display (`xvfb-run -a` when `DISPLAY` is unset).
fn on_display(bin: &str, args: &[&str]) -> (i32, String, String) {
    let mut cmd = if std::env::var_os("DISPLAY").is_some() {
        Command::new(bin)
    } else {
        let mut c = Command::new("xvfb-run");
        c.args(["-a", bin]);
        c
    };
    cmd.args(args).env("XDG_RUNTIME_DIR", "/tmp");
    let out = cmd
        .output()
        .expect("run a sample (xvfb-run comes with the Debian package xvfb)");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn every_scene_sample_runs_in_a_window() {
    let model = format!("{FIXTURES}/glTF-Binary/CesiumMan.glb");
    let runs: [(&str, Vec<&str>); 4] = [
        (VIEWER, vec!["--model", &model]),
        (env!("CARGO_BIN_EXE_normal_mapping"), vec![]),
        (env!("CARGO_BIN_EXE_msaa"), vec![]),
        (env!("CARGO_BIN_EXE_render_to_texture"), vec![]),
    ];
    for (bin, extra) in runs {
        let mut args = vec!["--window", "--frames", "5", "--validation"];
        args.extend(extra);
        let (code, stdout, stderr) = on_display(bin, &args);
        assert_eq!(code, 0, "{bin}: {stdout}{stderr}");
        assert_eq!(stdout.lines().last(), Some(CLEAN), "{bin}: {stdout}");
        assert!(
            stdout.contains("window: 5 frames presented"),
            "{bin}: {stdout}"
        );
    }
}

/// The two-panel figures label each half: `msaa` "1x" and "4x MSAA", `lightmap` "baked"
/// and "dynamic". At 320x180 (scale-1 text, 8 pixels a letter) each label is a black box
/// 4 + 8n wide and 12 high, 4 pixels in from its half's top left corner, holding white
/// text. Against `--no-labels`, exactly the boxes' pixels change.
#[test]
fn the_two_panel_figures_label_each_half() {
    let dir = common::out_dir("figure_labels");
    for (bin, labels, extra) in [
        (env!("CARGO_BIN_EXE_msaa"), ["1x", "4x MSAA"], &[][..]),
        (
            env!("CARGO_BIN_EXE_lightmap"),
            ["baked", "dynamic"],
            &["--no-cache"][..],
        ),
    ] {
        let name = std::path::Path::new(bin)
            .file_name()
            .unwrap()
            .to_str()
            .unwrap();
        let render = |tag: &str, more: &[&str]| {
            let path = dir.join(format!("{name}_{tag}.png"));
            let mut args = vec![
                "--out",
                path.to_str().unwrap(),
                "--width",
                "320",
                "--height",
                "180",
                "--backend",
                "soft",
            ];
            args.extend_from_slice(extra);
            args.extend_from_slice(more);
            let (code, stdout, stderr) = common::run(bin, &args);
            assert_eq!(code, 0, "{name}: {stdout}{stderr}");
            rgba(&path)
        };
        let labelled = render("labelled", &[]);
        let plain = render("plain", &["--no-labels"]);
        let boxes: Vec<(u32, u32, u32, u32)> = labels
            .iter()
            .enumerate()
            .map(|(i, l)| (i as u32 * 160 + 4, 4, 4 + 8 * l.len() as u32, 12))
            .collect();
        let inside = |x: u32, y: u32| {
            boxes
                .iter()
                .position(|&(bx, by, bw, bh)| x >= bx && x < bx + bw && y >= by && y < by + bh)
        };
        let mut white = [0usize; 2];
        for (x, y, p) in labelled.enumerate_pixels() {
            match inside(x, y) {
                Some(i) => {
                    assert!(
                        p.0 == [0, 0, 0, 255] || p.0 == [255, 255, 255, 255],
                        "{name}: ({x}, {y}) in label {i} is {:?}",
                        p.0
                    );
                    white[i] += usize::from(p.0[0] == 255);
                }
                None => assert_eq!(
                    p,
                    plain.get_pixel(x, y),
                    "{name}: ({x}, {y}) outside the labels"
                ),
            }
        }
        println!("{name}: label text pixels {white:?}");
        assert!(white.iter().all(|&n| n > 20), "{name}: {white:?}");
    }
}
