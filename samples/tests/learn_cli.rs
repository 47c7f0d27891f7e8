//! The learner samples (`lines`, `polygon_fill`, `antialiasing`) run as real binaries,
//! with the validation layer on: their traces, the driver comparisons on lavapipe (pinned
//! to what lavapipe 22.3.6 produces), the render graph's DOT output, and the
//! command-line contract.
//!
//! The driver pins were measured on [`MEASURED_ON`]: every run selects lavapipe with
//! `--device llvmpipe` (whatever other devices the machine has) and asserts that the
//! device line names that driver and Mesa version, so a different driver fails loudly
//! instead of disagreeing with the pins in confusing ways.

#![forbid(unsafe_code)]

mod common;

use common::run;
use std::path::PathBuf;
use std::process::Command;

const LINES: &str = env!("CARGO_BIN_EXE_lines");
const POLYGON: &str = env!("CARGO_BIN_EXE_polygon_fill");
const AA: &str = env!("CARGO_BIN_EXE_antialiasing");
const CLEAN: &str = "validation: 0 errors, 0 warnings";
/// The driver and Mesa version the driver pins below were measured on, as the samples'
/// device line prints them.
const MEASURED_ON: &str = "driver llvmpipe (Mesa 22.3.6 ";

/// Asserts that `device_line` names the driver the pins were measured on.
fn assert_measured_driver(device_line: &str) {
    assert!(
        device_line.starts_with("device: llvmpipe") && device_line.contains(MEASURED_ON),
        "the driver pins were measured on lavapipe, Mesa 22.3.6; this run used: {device_line}"
    );
}

/// `args` with `--device llvmpipe --validation` appended.
fn on_lavapipe<'a>(args: &[&'a str]) -> Vec<&'a str> {
    let mut all = args.to_vec();
    all.extend(["--device", "llvmpipe", "--validation"]);
    all
}

fn out_dir() -> PathBuf {
    common::out_dir("learn-cli")
}

fn out_file(name: &str) -> String {
    let p = out_dir().join(name);
    let _ = std::fs::remove_file(&p);
    p.to_str().unwrap().to_owned()
}

/// Runs with `--validation`, asserts status 0 and the clean validation line last, and
/// returns stdout.
fn run_clean(bin: &str, args: &[&str]) -> String {
    let all = on_lavapipe(args);
    let (code, stdout, stderr) = run(bin, &all);
    assert_eq!(code, 0, "{all:?}\nstdout:\n{stdout}\nstderr:\n{stderr}");
    assert_eq!(stdout.lines().last(), Some(CLEAN), "{all:?}: {stdout}");
    assert_measured_driver(stdout.lines().next().unwrap_or_default());
    stdout
}

/// Runs a `--trace` with `--validation`: stdout must be exactly the trace and the
/// validation line (the `device:` line goes to stderr); returns stdout.
fn run_trace(bin: &str, args: &[&str]) -> String {
    let all = on_lavapipe(args);
    let (code, stdout, stderr) = run(bin, &all);
    assert_eq!(code, 0, "{all:?}\nstdout:\n{stdout}\nstderr:\n{stderr}");
    assert_measured_driver(stderr.lines().next().unwrap_or_default());
    stdout
}

#[test]
fn lines_trace_is_the_hand_computed_one() {
    let stdout = run_trace(LINES, &["--from", "0,0", "--to", "5,2", "--trace"]);
    assert_eq!(
        stdout,
        format!("x y F\n0 0 -1\n1 0 3\n2 1 -3\n3 1 1\n4 2 -5\n5 2 -1\n{CLEAN}\n")
    );
}

/// The `n`-th ```text block after `marker` in the polygon_fill README.
fn readme_block(marker: &str, n: usize) -> String {
    let readme = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("polygon_fill/README.md"),
    )
    .unwrap();
    let mut block = &readme[readme.find(marker).expect("README example") + marker.len()..];
    for _ in 0..n {
        block = &block[block.find("```text\n").unwrap() + 1..];
    }
    let start = block.find("```text\n").unwrap() + "```text\n".len();
    block[start..start + block[start..].find("```").unwrap()].to_owned()
}

#[test]
fn polygon_trace_matches_the_readme() {
    let marker = "The triangle `--polygon \"0,0 4,0 2,4\"`";
    // The textbook's x at the scanline: at y = 1 the edges stand at 0.5 and 3.5.
    let textbook = readme_block(marker, 0);
    assert!(
        textbook.contains("y=1\nx inc y_out\n0.5 0.5 4\n3.5 -0.5 4\n"),
        "{textbook}"
    );
    let stdout = run_trace(POLYGON, &["--polygon", "0,0 4,0 2,4", "--trace"]);
    assert_eq!(stdout, format!("{textbook}{CLEAN}\n"));
    // At the pixel centres' row: half an increment further.
    let centres = readme_block(marker, 1);
    assert!(
        centres.contains("y=1\nx inc y_out\n0.75 0.5 4\n3.25 -0.5 4\n"),
        "{centres}"
    );
    let stdout = run_trace(
        POLYGON,
        &["--polygon", "0,0 4,0 2,4", "--trace", "--at-centres"],
    );
    assert_eq!(stdout, format!("{centres}{CLEAN}\n"));
}

#[test]
fn at_centres_needs_trace() {
    let (code, _, stderr) = run(POLYGON, &["--at-centres"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("--trace"), "{stderr}");
}

/// The driver-vs-textbook lines of `lines` for one segment.
fn line_diffs(from: &str, to: &str) -> Vec<String> {
    let png = out_file("lines-diff.png");
    let stdout = run_clean(LINES, &["--from", from, "--to", to, "--out", &png]);
    stdout
        .lines()
        .filter(|l| l.contains(" vs textbook: "))
        .map(str::to_owned)
        .collect()
}

#[test]
fn lines_driver_differences_are_pinned() {
    // Measured on lavapipe 22.3.6: the Vulkan line modes follow the diamond-exit rule and
    // drop the last pixel (the line ends exactly at its centre and exits no diamond);
    // smooth lines light every pixel with non-zero coverage.
    assert_eq!(
        line_diffs("0,0", "5,2"),
        [
            "driver bresenham vs textbook: 1 differ: only textbook (5,2)",
            "driver rectangular vs textbook: 1 differ: only textbook (5,2)",
            "driver smooth vs textbook: 8 differ: only driver (0,-1) (2,0) (0,1) (1,1) (4,1) (5,1) (3,2) (5,3)",
        ]
    );
    // A tie (the line passes through the midpoint at x = 1): the textbook picks (1,1),
    // lavapipe's rectangle (top-left rule) (1,0).
    assert_eq!(
        line_diffs("0,0", "2,1"),
        [
            "driver bresenham vs textbook: 1 differ: only textbook (2,1)",
            "driver rectangular vs textbook: 2 differ: only driver (1,0); only textbook (2,1)",
            "driver smooth vs textbook: 5 differ: only driver (0,-1) (1,0) (2,0) (0,1) (2,2)",
        ]
    );
    // A steep line drawn upwards: lavapipe's 22.3 "bresenham" parallelogram loses the
    // first pixel too.
    let steep = line_diffs("0,9", "4,0");
    assert_eq!(
        steep[..2],
        [
            "driver bresenham vs textbook: 2 differ: only textbook (4,0) (0,9)",
            "driver rectangular vs textbook: 1 differ: only textbook (4,0)",
        ]
    );
}

#[test]
fn lines_smooth_coverage_is_reported() {
    let png = out_file("lines-cov.png");
    let stdout = run_clean(LINES, &["--out", &png]);
    let smooth = stdout
        .lines()
        .find(|l| l.starts_with("driver smooth: "))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(
        smooth.starts_with("driver smooth: 14 pixels lit (alpha > 0): "),
        "{smooth}"
    );
    // The line is symmetric about its midpoint, so are the coverages.
    assert!(
        smooth.contains("(0,0)=0.498") && smooth.contains("(5,2)=0.498"),
        "{smooth}"
    );
    assert!(
        smooth.contains("(2,1)=0.816") && smooth.contains("(3,1)=0.816"),
        "{smooth}"
    );
    assert!(std::fs::metadata(&png).unwrap().len() > 0);
}

#[test]
fn polygon_driver_fill_equals_the_scanline_fill() {
    // Integer vertices: sample rows never meet a vertex or a horizontal edge, so the
    // top-left rule and the textbook's half-open spans decide every centre alike.
    for poly in [
        "2,1 14,4 9,8 15,14 3,12 6,7",
        "0,0 4,0 2,4",
        "0,0 2,2 4,0 4,4 0,4",
        "0,0 6,0 0,6",
        "0,0 10,1 0,1",
        "0,0 7,3 2,9 9,12 -3,5",
    ] {
        let png = out_file("poly.png");
        let stdout = run_clean(POLYGON, &["--polygon", poly, "--out", &png]);
        assert!(
            stdout.lines().any(|l| l == "driver vs textbook: 0 differ"),
            "{poly}: {stdout}"
        );
    }
}

#[test]
fn antialiasing_has_lavapipe_rows() {
    let png = out_file("aa.png");
    let stdout = run_clean(AA, &["--out", &png]);
    for row in [
        "lavapipe 1x ",
        "lavapipe msaa 4x ",
        "lavapipe smooth lines ",
    ] {
        let line = stdout
            .lines()
            .find(|l| l.starts_with(row))
            .unwrap_or_else(|| panic!("row {row}: {stdout}"));
        let cols: Vec<&str> = line[row.len()..].split_whitespace().collect();
        assert_eq!(cols.len(), 4, "{line}");
        let spp = if row.contains("msaa") { "4.00" } else { "1.00" };
        assert_eq!(cols[0], spp, "{line}");
    }
    // The 1-sample draw is point sampling at pixel centres, like the CPU's.
    let rms = |name: &str| -> String {
        let l = stdout.lines().find(|l| l.starts_with(name)).unwrap();
        l.split_whitespace().rev().nth(2).unwrap().to_owned()
    };
    assert_eq!(rms("lavapipe 1x "), rms("1 sample "), "{stdout}");
    // Four samples lie within 1/1600 px of a spoke edge, closer than the 1/256 px vertex
    // snap moves it: they are the only differences from the CPU's standard 4x pattern.
    assert!(
        stdout.contains(
            "lavapipe msaa 4x vs CPU msaa 4x pattern: 4 of 7200 pixels differ (4 samples)"
        ),
        "{stdout}"
    );
}

#[test]
fn every_learner_sample_writes_a_graph_dot_and_timings() {
    // Mandatory, not skipped: `scripts/setup.sh` installs graphviz.
    assert!(
        Command::new("dot").arg("-V").output().is_ok(),
        "`dot` not runnable: install the Debian package graphviz (scripts/setup.sh does)"
    );
    for (bin, name) in [
        (LINES, "lines"),
        (POLYGON, "polygon_fill"),
        (AA, "antialiasing"),
    ] {
        let dot = out_file(&format!("{name}.dot"));
        let png = out_file(&format!("{name}.png"));
        let stdout = run_clean(bin, &["--dot", &dot, "--timings", "--out", &png]);
        assert!(stdout.contains(&format!("wrote {dot}")), "{name}: {stdout}");
        assert!(stdout.contains("GPU ms"), "{name}: {stdout}");
        let text = std::fs::read_to_string(&dot).unwrap();
        assert!(text.contains("digraph"), "{name}: {text}");
        let svg = Command::new("dot").args(["-Tsvg", &dot]).output().unwrap();
        assert!(
            svg.status.success(),
            "{name}: dot rejected {dot}: {}",
            String::from_utf8_lossy(&svg.stderr)
        );
        assert!(
            String::from_utf8_lossy(&svg.stdout).contains("<svg"),
            "{name}"
        );
    }
}

#[test]
fn soft_mode_has_no_graph_and_does_not_fail() {
    for (bin, name) in [
        (LINES, "lines"),
        (POLYGON, "polygon_fill"),
        (AA, "antialiasing"),
    ] {
        let dot = out_file(&format!("{name}-soft.dot"));
        let png = out_file(&format!("{name}-soft.png"));
        let (code, stdout, stderr) = run(
            bin,
            &[
                "--backend",
                "soft",
                "--dot",
                &dot,
                "--timings",
                "--out",
                &png,
            ],
        );
        assert_eq!(code, 0, "{name}: {stdout}\n{stderr}");
        assert!(stdout.starts_with("device: CPU"), "{name}: {stdout}");
        let notes = stdout
            .lines()
            .filter(|l| l.contains("no render graph in soft mode"))
            .count();
        assert_eq!(notes, 1, "{name}: {stdout}");
        assert!(!stdout.contains("driver"), "{name}: {stdout}");
        assert!(
            !PathBuf::from(&dot).exists(),
            "{name}: no graph, no DOT file"
        );
        assert!(
            PathBuf::from(&png).exists(),
            "{name}: the picture is still written"
        );
    }
}

#[test]
fn bad_input_exits_2_without_panic() {
    for (bin, name) in [
        (LINES, "lines"),
        (POLYGON, "polygon_fill"),
        (AA, "antialiasing"),
    ] {
        let png = out_file("bad.png");
        let mut cases = vec![
            vec!["--width", "0"],
            vec!["--device", "does-not-exist"],
            vec!["--height", "-3"],
        ];
        if name != "antialiasing" {
            cases.push(vec!["--trace", "--dot", "x.dot"]);
        }
        for args in cases {
            let mut all = args.clone();
            all.extend(["--out", &png]);
            let (code, stdout, stderr) = run(bin, &all);
            assert_eq!(code, 2, "{name} {args:?}: {stdout} {stderr}");
            assert!(!stderr.contains("panicked"), "{name} {args:?}: {stderr}");
            assert!(stderr.starts_with("error:"), "{name} {args:?}: {stderr}");
        }
        assert!(
            !PathBuf::from(&png).exists(),
            "{name}: no output for bad input"
        );
    }
}
