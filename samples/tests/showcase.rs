//! The showcase frame as the issue states it: `showcase --validation --dot g.dot
//! --timings --out s.png` exits 0 with the validation line last; the DOT holds the spot
//! light's shadow pass, twelve cube-face passes (six for the point light's shadow, six
//! for the mirror's environment map), the Phong pass and its resolve; `--timings` lists
//! every pass the DOT holds. And `--bench` frames create no device objects and allocate
//! no device memory after the third frame, on lavapipe.

#![forbid(unsafe_code)]

mod common;

#[test]
fn the_showcase_graph_holds_every_pass_and_validates_clean() {
    let bin = env!("CARGO_BIN_EXE_showcase");
    let dir = common::out_dir("showcase");
    let dot = dir.join("g.dot");
    let png = dir.join("s.png");
    let (code, stdout, stderr) = common::run(
        bin,
        &[
            "--device",
            "llvmpipe",
            "--validation",
            "--dot",
            dot.to_str().unwrap(),
            "--timings",
            "--out",
            png.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert_eq!(
        stdout.trim_end().lines().last(),
        Some("validation: 0 errors, 0 warnings"),
        "{stdout}"
    );
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (1280, 720));

    let text = std::fs::read_to_string(&dot).unwrap();
    // Pass nodes: `pN [shape=box, label="#N name", ...]`.
    let passes: Vec<String> = text
        .lines()
        .filter(|l| l.trim_start().starts_with('p') && l.contains("shape=box"))
        .filter_map(|l| {
            let label = l.split("label=\"").nth(1)?.split('"').next()?;
            Some(label.split_once(' ')?.1.to_owned())
        })
        .collect();
    let has = |name: &str| passes.iter().any(|p| p == name);
    assert!(has("spot shadow"), "{passes:?}");
    let faces = ["+x", "-x", "+y", "-y", "+z", "-z"];
    let cube_faces = faces
        .iter()
        .filter(|f| has(&format!("point shadow {f}")))
        .count()
        + faces.iter().filter(|f| has(&format!("env {f}"))).count();
    assert_eq!(cube_faces, 12, "{passes:?}");
    assert!(has("sky + phong") && has("security camera"), "{passes:?}");
    // The resolve: the Phong pass writes the single-sample target as a resolve
    // destination (its 4x colour resolved at the end of the pass).
    let phong = text
        .lines()
        .find(|l| l.contains("label=\"#") && l.contains("sky + phong"))
        .and_then(|l| l.split_whitespace().next())
        .unwrap()
        .to_owned();
    assert!(
        text.lines()
            .any(|l| l.trim_start().starts_with(&format!("{phong} ->"))
                && l.contains("ResolveDestination")),
        "no resolve from {phong}"
    );
    // --timings: one row per pass.
    for p in &passes {
        assert!(
            stdout.lines().any(|l| l.starts_with(p.as_str())),
            "--timings lacks `{p}`:\n{stdout}"
        );
    }
    println!(
        "{} passes, 12 cube faces, resolve from {phong}",
        passes.len()
    );
}

#[test]
fn showcase_frames_allocate_nothing_after_the_third() {
    let bin = env!("CARGO_BIN_EXE_showcase");
    let dir = common::out_dir("showcase");
    let png = dir.join("bench.png");
    let (code, stdout, stderr) = common::run(
        bin,
        &[
            "--device",
            "llvmpipe",
            "--bench",
            "10",
            "--width",
            "320",
            "--height",
            "180",
            "--out",
            png.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    let memory = stdout
        .lines()
        .find(|l| l.starts_with("memory: "))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(
        memory.starts_with(
            "memory: objects created after frame 3: 0, bytes allocated after frame 3: 0,"
        ),
        "{memory}"
    );
    // Counted by kind: after frame 3 only the frames' descriptor sets, which come from
    // the slots' recycled pools; the scene's pipelines, samplers, ... were all made first.
    let (all, after_3) = common::objects_line(&stdout);
    let kinds: Vec<&str> = after_3.iter().map(|(k, _)| k.as_str()).collect();
    assert_eq!(kinds, ["descriptor set"], "{stdout}");
    for kind in [
        "pipeline",
        "sampler",
        "shader module",
        "fence",
        "command buffer",
    ] {
        assert!(
            all.iter().any(|(k, n)| k == kind && *n > 0),
            "{kind}: {stdout}"
        );
    }
    let gpu = stdout
        .lines()
        .find(|l| l.starts_with("gpu pass ms: "))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(
        gpu.contains("spot shadow ") && gpu.contains("sky + phong "),
        "{gpu}"
    );
}
