//! `driver_report` end to end on this machine (lavapipe 22, also at 128-bit vectors,
//! lavapipe 25 and SwiftShader where setup made them available, and the reference): the
//! files it writes, what report.json holds, baselines
//! (against itself: no change; one altered result: exactly one change), merging, and
//! bad input.

#![forbid(unsafe_code)]

use driver_report::model::{Report, Verdict};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_driver_report")
}

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(bin())
        .args(args)
        .env("XDG_RUNTIME_DIR", "/tmp")
        .output()
        .expect("running driver_report");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("driver_report")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The one full report the tests share (it takes a while): its directory and stdout.
fn full() -> &'static (PathBuf, String) {
    static FULL: OnceLock<(PathBuf, String)> = OnceLock::new();
    FULL.get_or_init(|| {
        let dir = scratch("full");
        let written = dir.join("written-expectations.txt");
        let (code, stdout, stderr) = run(&[
            "--out",
            dir.to_str().unwrap(),
            "--expectations",
            expectations().to_str().unwrap(),
            "--write-expectations",
            written.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{stdout}{stderr}");
        (dir, stdout)
    })
}

/// The committed expectations (`driver_report/expectations.txt`).
fn expectations() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("expectations.txt")
}

/// The kinds a `baseline` line counts (`12 unchanged, 3 known flake` -> both words).
fn baseline_kinds(after: &str) -> Vec<String> {
    after
        .split(", ")
        .map(|part| part.split_once(' ').map_or("", |(_, k)| k).to_owned())
        .collect()
}

/// The `baseline PATH: N kind, ...` line of a run's output, and the part after `: `.
fn baseline_summary(stdout: &str) -> (&str, &str) {
    let line = stdout
        .lines()
        .find(|l| l.starts_with("baseline "))
        .unwrap_or_else(|| panic!("no baseline line: {stdout}"));
    (line, line.split(": ").nth(1).unwrap_or(""))
}

fn load(path: &Path) -> Report {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The drivers setup made available, in the report's order (`engine::drivers`).
fn drivers() -> Vec<String> {
    let list = engine::drivers::Drivers::locate()
        .unwrap()
        .expect("scripts/setup.sh writes .cache/drivers/drivers.tsv");
    list.usable().map(|d| d.name.clone()).collect()
}

#[test]
fn the_report_covers_three_drivers_lavapipe_at_two_vector_widths_and_the_reference() {
    let (dir, stdout) = full();
    assert_eq!(
        stdout.trim_end().lines().last(),
        Some("validation: 0 errors, 0 warnings"),
        "{stdout}"
    );
    assert!(dir.join("index.html").exists());
    let report = load(&dir.join("report.json"));
    let ids: Vec<&str> = report.devices.iter().map(|d| d.id.as_str()).collect();
    let mut expected = Vec::new();
    for d in drivers() {
        expected.push(d.clone());
        if d == "lavapipe-22" {
            expected.push("lavapipe-22 [LP_NATIVE_VECTOR_WIDTH=128]".into());
        }
    }
    expected.push("reference".into());
    assert_eq!(ids, expected);
    for name in engine::drivers::NAMES {
        if !expected.iter().any(|e| e == name) {
            probekit::skip::skip(&format!("driver report on {name}"), "not available").unwrap();
        }
    }
    let device = |id: &str| {
        report
            .devices
            .iter()
            .position(|d| d.id == id)
            .unwrap_or_else(|| panic!("no device {id}"))
    };
    // Each machine is named by its CPU and rsqrtps signature, not its host name.
    assert!(
        report.machines[0].contains("rsqrtps(1.0)=0x"),
        "{:?}",
        report.machines
    );
    // The 128-bit run really ran at 128 bits: the driver names its width.
    let lvp128 = &report.devices[device("lavapipe-22 [LP_NATIVE_VECTOR_WIDTH=128]")];
    assert!(lvp128.name.contains("128 bits"), "{}", lvp128.name);
    // The settings probe says whether the two agree, naming the probes that differ.
    let settings = report
        .probes
        .iter()
        .find(|p| p.id == "settings/lavapipe")
        .expect("settings probe");
    let r = &settings.results[0];
    assert!(
        r.values.iter().any(|(k, _)| k == "probes that differ"),
        "{r:?}"
    );
    // Every image the report names exists beside it.
    for p in &report.probes {
        for res in &p.results {
            for img in &res.images {
                assert!(dir.join(&img.file).exists(), "{}: {}", p.id, img.file);
            }
        }
    }
    // What the report must show on lavapipe (measured by rendering).
    let measured = |device: usize, name: &str| -> String {
        report.devices[device]
            .properties
            .iter()
            .find(|p| p.name == name)
            .and_then(|p| p.measured.clone())
            .unwrap_or_else(|| panic!("{name} not measured on {}", report.devices[device].id))
    };
    let lavapipes = ["lavapipe-22", "lavapipe-25"]
        .into_iter()
        .filter(|d| ids.contains(d))
        .map(device);
    // The engine writes every binding because lavapipe 22.3.6 crashes on an unwritten
    // one; lavapipe 25.0.7 and SwiftShader draw the valid set right.
    let workaround = |d: &str| {
        report
            .probes
            .iter()
            .find(|p| p.id == "workarounds/unwritten-binding")
            .and_then(|p| p.results.iter().find(|r| r.device == d))
            .unwrap_or_else(|| panic!("no workaround probe on {d}"))
            .clone()
    };
    if ids.contains(&"lavapipe-22") {
        let r = workaround("lavapipe-22");
        assert!(matches!(r.verdict, Verdict::Crash(_)), "{r:?}");
        assert!(
            r.values
                .contains(&("tries that died".into(), "3 of 3".into())),
            "{r:?}"
        );
    }
    for d in ["lavapipe-25", "swiftshader"]
        .into_iter()
        .filter(|d| ids.contains(d))
    {
        let r = workaround(d);
        assert_eq!(r.verdict, Verdict::Identical, "{d}: {r:?}");
        assert!(
            r.values
                .contains(&("pixels right".into(), "8192 of 8192".into())),
            "{r:?}"
        );
    }
    // Both lavapipes render every pass of every technique frame exactly: each shadow
    // map and cube face, and the picture.
    for d in ["lavapipe-22", "lavapipe-25"]
        .into_iter()
        .filter(|d| ids.contains(d))
    {
        for p in report
            .probes
            .iter()
            .filter(|p| p.id.starts_with("techniques/"))
        {
            let r = p.results.iter().find(|r| r.device == d).unwrap();
            let v = |k: &str| {
                r.values
                    .iter()
                    .find(|(key, _)| key == k)
                    .map(|(_, v)| v.as_str())
            };
            assert_eq!(
                v("first diverging pass"),
                Some("none: every pass within its bound"),
                "{} on {d}: {:?}",
                p.id,
                r.values
            );
            let passes = r
                .values
                .iter()
                .filter(|(k, _)| k.starts_with("pass: "))
                .count();
            assert_eq!(passes, if p.id.ends_with("point_shadow") { 7 } else { 2 });
        }
    }
    for device in lavapipes.chain([device("reference")]) {
        assert_eq!(measured(device, "subPixelPrecisionBits"), "8");
        assert_eq!(measured(device, "standardSampleLocations"), "true");
        assert_eq!(
            measured(device, "samplePositions4x (1/16 px)"),
            "(6,2) (14,6) (2,10) (10,14)"
        );
        assert_eq!(measured(device, "depthBiasR(D16_UNORM)"), "2/(2^16-1)");
        assert_eq!(
            measured(device, "depthBiasR(X8_D24_UNORM_PACK32)"),
            "2/(2^24-1)"
        );
        assert_eq!(measured(device, "depthBiasR(D32_SFLOAT, z=0.5)"), "2^-24");
        assert_eq!(measured(device, "subTexelPrecisionBits"), "8");
        assert_eq!(measured(device, "mipmapPrecisionBits"), "8");
    }
    // lavapipe 22 reports 4 mipmap bits and measures 8: flagged.
    let reported = |device: usize, name: &str| {
        let p = report.devices[device]
            .properties
            .iter()
            .find(|p| p.name == name)
            .unwrap_or_else(|| panic!("{name} on {}", report.devices[device].id));
        (p.reported.clone(), p.agrees)
    };
    let lvp22 = device("lavapipe-22");
    assert_eq!(
        reported(lvp22, "mipmapPrecisionBits"),
        ("4".into(), Some(false))
    );
    // lavapipe 25 reports 6 and still measures 8.
    if ids.contains(&"lavapipe-25") {
        let lvp25 = device("lavapipe-25");
        assert_eq!(
            reported(lvp25, "mipmapPrecisionBits"),
            ("6".into(), Some(false))
        );
    }
    // SwiftShader's measured rules, each beside what it reports.
    if ids.contains(&"swiftshader") {
        let sw = device("swiftshader");
        assert_eq!(measured(sw, "subPixelPrecisionBits"), "4");
        assert_eq!(
            reported(sw, "subPixelPrecisionBits"),
            ("4".into(), Some(true))
        );
        // The sweep measures 0.5/16 px past the standard positions, which is what the
        // standard positions measure as under 4-bit snapping (the model check): so the
        // measured standardSampleLocations agrees with the reported one.
        assert_eq!(
            measured(sw, "samplePositions4x (1/16 px)"),
            "(6.5,2.5) (14.5,6.5) (2.5,10.5) (10.5,14.5)"
        );
        assert_eq!(
            reported(sw, "standardSampleLocations"),
            ("true".into(), Some(true))
        );
        let result = |probe: &str, device: &str| {
            report
                .probes
                .iter()
                .find(|p| p.id == probe)
                .and_then(|p| p.results.iter().find(|r| r.device == device))
                .unwrap_or_else(|| panic!("no {probe} on {device}"))
                .clone()
        };
        let positions = result("measure/sample-positions-4x", "swiftshader");
        let m = positions
            .model
            .expect("a model check of the sample positions");
        assert_eq!((m.before, m.residual), (4, 0), "{m:?}");
        // Every coverage difference on SwiftShader vanishes with its measured 4 bits.
        let mut explained = 0;
        for p in report
            .probes
            .iter()
            .filter(|p| p.id.starts_with("coverage/"))
        {
            let r = result(&p.id, "swiftshader");
            let differing = r.stats.as_ref().map_or(0, |s| s.differing);
            match &r.model {
                Some(m) => {
                    assert_eq!((m.before, m.residual), (differing, 0), "{}: {m:?}", p.id);
                    assert_eq!(
                        m.verdict(),
                        format!(
                            "explained: 100% of the {differing} differing pixels vanish \
                             with subPixelPrecisionBits = 4 (measured: \
                             measure/subpixel-bits), sample positions = the standard ones"
                        )
                    );
                    explained += 1;
                }
                None => assert_eq!(differing, 0, "{}: differs with no model check", p.id),
            }
        }
        assert!(explained >= 1, "no coverage difference on SwiftShader");
        // The first pass that differs in a technique frame: the shadow map.
        let first = |probe: &str, device: &str| {
            let r = result(probe, device);
            r.values
                .iter()
                .find(|(k, _)| k == "first diverging pass")
                .map(|(_, v)| v.clone())
                .unwrap_or_else(|| panic!("{probe} on {device}: {:?}", r.values))
        };
        assert_eq!(
            first("techniques/spot_shadow", "swiftshader"),
            "spot shadow map (2048x2048 D16)"
        );
        assert_eq!(
            first("techniques/point_shadow", "swiftshader"),
            "cube shadow face +x (512x512 D16)"
        );
        assert_eq!(measured(sw, "depthBiasR(D16_UNORM)"), "1/(2^16-1)");
        assert_eq!(measured(sw, "depthBiasR(D32_SFLOAT, z=0.5)"), "2^-24");
        assert_eq!(
            reported(sw, "subTexelPrecisionBits"),
            ("8".into(), Some(false))
        );
        assert_eq!(measured(sw, "subTexelPrecisionBits"), ">= 12");
        assert_eq!(
            reported(sw, "mipmapPrecisionBits"),
            ("6".into(), Some(false))
        );
        assert_eq!(measured(sw, "mipmapPrecisionBits"), ">= 12");
    }
    // The line modes against the textbook.
    for mode in ["bresenham", "rectangular", "smooth"] {
        let p = report
            .probes
            .iter()
            .find(|p| p.id == format!("lines/{mode}-w1"))
            .unwrap();
        let r = &p.results[0];
        assert!(
            r.values
                .iter()
                .any(|(k, _)| k == "pixels differing from the textbook"),
            "{mode}: {r:?}"
        );
    }
    // Reported properties are there for the Vulkan devices.
    let names: Vec<&str> = report.devices[lvp22]
        .properties
        .iter()
        .map(|p| p.name.as_str())
        .collect();
    for n in [
        "subPixelPrecisionBits",
        "subTexelPrecisionBits",
        "mipmapPrecisionBits",
        "standardSampleLocations",
        "lineWidthRange",
        "timestampPeriod",
    ] {
        assert!(names.contains(&n), "{n} missing: {names:?}");
    }
}

#[test]
fn a_report_against_itself_as_baseline_has_no_changes() {
    let (dir, _) = full();
    let json = dir.join("report.json");
    let out = scratch("self-baseline");
    let (code, stdout, stderr) = run(&[
        "merge",
        json.to_str().unwrap(),
        "--baseline",
        json.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let (line, after) = baseline_summary(&stdout);
    assert!(
        after.ends_with(" unchanged") && !after.contains(','),
        "{line}"
    );
}

#[test]
fn one_altered_result_is_reported_as_exactly_one_change() {
    let (dir, _) = full();
    let json = dir.join("report.json");
    let mut old = load(&json);
    // Pretend the baseline had one result different.
    let target = old
        .probes
        .iter_mut()
        .flat_map(|p| p.results.iter_mut())
        .find(|r| r.verdict == Verdict::Identical)
        .expect("an identical result");
    target.verdict = Verdict::Different;
    let out = scratch("altered");
    let altered = out.join("old.json");
    std::fs::write(&altered, serde_json::to_string(&old).unwrap()).unwrap();
    let (code, stdout, stderr) = run(&[
        "merge",
        json.to_str().unwrap(),
        "--baseline",
        altered.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let line = stdout.lines().find(|l| l.starts_with("baseline ")).unwrap();
    assert!(
        line.contains(": 1 fixed, ") && line.ends_with(" unchanged"),
        "{line}"
    );
}

#[test]
fn merging_two_machines_reports_puts_their_devices_side_by_side() {
    let (dir, _) = full();
    let json = dir.join("report.json");
    let mut other = load(&json);
    other.machines = vec!["ci-gpu".into()];
    for d in &mut other.devices {
        d.machine = "ci-gpu".into();
    }
    let out = scratch("merge");
    let b = out.join("b.json");
    std::fs::write(&b, serde_json::to_string(&other).unwrap()).unwrap();
    let (code, stdout, stderr) = run(&[
        "merge",
        json.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let merged = load(&out.join("report.json"));
    let n = load(&json).devices.len();
    assert_eq!(merged.devices.len(), 2 * n);
    let last = &merged.devices[2 * n - 1].id;
    assert!(last.ends_with("@ ci-gpu"), "{last}");
    // The second machine's images are its own files, all present.
    let files: Vec<&str> = merged
        .probes
        .iter()
        .flat_map(|p| p.results.iter())
        .flat_map(|r| r.images.iter().map(|i| i.file.as_str()))
        .collect();
    let unique: std::collections::HashSet<&str> = files.iter().copied().collect();
    assert_eq!(unique.len(), files.len(), "two results share an image file");
    for f in files {
        assert!(out.join(f).exists(), "{f}");
    }
    assert!(out.join("index.html").exists());
}

#[test]
fn bad_expectations_name_the_file_and_line() {
    let out = scratch("bad-expectations");
    let e = out.join("lvp-fails.txt");
    std::fs::write(&e, "# known\ncoverage/x,llvmpipe,*,broken,-,why\n").unwrap();
    let json = out.join("r.json");
    std::fs::write(
        &json,
        serde_json::to_string(&Report {
            version: driver_report::model::FORMAT_VERSION,
            ..Report::default()
        })
        .unwrap(),
    )
    .unwrap();
    let (code, _, stderr) = run(&[
        "merge",
        json.to_str().unwrap(),
        "--expectations",
        e.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("lvp-fails.txt:2") && stderr.contains("broken"),
        "{stderr}"
    );
    let (code, _, stderr) = run(&[
        "merge",
        "/nonexistent/report.json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(stderr.contains("/nonexistent/report.json"), "{stderr}");
}

/// The technique probes call the `techniques` library, not sample binaries: the report's
/// executable copied alone into an empty folder runs all five on both devices (lavapipe
/// and the reference), none skipped, every one identical to the reference on lavapipe
/// 22.3.6, and no skip is logged for them (`ENGINE_SKIP_LOG`).
#[test]
fn technique_probes_need_no_sample_binaries() {
    let dir = scratch("no-samples");
    let alone = dir.join("driver_report");
    std::fs::copy(bin(), &alone).unwrap();
    let log = dir.join("skips.txt");
    let out = Command::new(&alone)
        .args(["--device", "lavapipe-22", "--no-settings", "--out"])
        .arg(dir.join("report"))
        .env("XDG_RUNTIME_DIR", "/tmp")
        .env("ENGINE_SKIP_LOG", &log)
        .output()
        .expect("running the copied driver_report");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let skips = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(!skips.contains("techniques/"), "{skips}");
    let report = load(&dir.join("report/report.json"));
    let results: Vec<(&str, &Verdict)> = report
        .probes
        .iter()
        .filter(|p| p.id.starts_with("techniques/"))
        .flat_map(|p| p.results.iter().map(move |r| (p.id.as_str(), &r.verdict)))
        .collect();
    assert_eq!(results.len(), 10, "{results:?}");
    for id in [
        "spot_shadow",
        "directional_shadow",
        "point_shadow",
        "sky_and_shadow",
        "msaa_4x",
    ] {
        let id = format!("techniques/{id}");
        let of: Vec<_> = results.iter().filter(|r| r.0 == id).collect();
        assert_eq!(of.len(), 2, "{id}: {results:?}");
        assert!(
            of.iter().all(|r| *r.1 == Verdict::Identical),
            "{id}: {of:?}"
        );
    }
}

/// deqp-runner's statuses: lavapipe 22 at 128-bit vectors dies in some technique
/// pictures (docs/lavapipe-findings.md); each such result is a `Crash` or a `Flake` with
/// the count of tries that died, not an absence. results.csv has every result and
/// failures.csv those neither passing nor skipped. A second run of the report, with the
/// first's report.json and then its failures.csv as the baseline, reports no change.
#[test]
fn crashes_are_statuses_with_rates_and_a_second_run_changes_nothing() {
    let (dir, _) = full();
    let report = load(&dir.join("report.json"));
    let lvp128 = "lavapipe-22 [LP_NATIVE_VECTOR_WIDTH=128]";
    let mut unstable = 0;
    for p in report
        .probes
        .iter()
        .filter(|p| p.id.starts_with("techniques/"))
    {
        let r = p.results.iter().find(|r| r.device == lvp128).unwrap();
        match &r.verdict {
            Verdict::Crash(why) | Verdict::Flake(why) => {
                unstable += 1;
                let died = r
                    .values
                    .iter()
                    .find(|(k, _)| k == "tries that died")
                    .map(|(_, v)| v.as_str())
                    .unwrap_or_else(|| panic!("{}: no rate: {why}", p.id));
                let (k, n) = died.split_once(" of ").unwrap();
                let (k, n): (usize, usize) = (k.parse().unwrap(), n.parse().unwrap());
                // 5 tries of a technique's process, or 1 + 3 runs of a probe the
                // device's worker died in.
                assert!(n == 5 || n == 4, "{}: {died}", p.id);
                assert!(k >= 1 && (k == n) == matches!(r.verdict, Verdict::Crash(_)));
            }
            Verdict::Identical | Verdict::WithinTolerance(_) => {}
            other => panic!("{} on {lvp128}: {other:?}", p.id),
        }
    }
    // Measured: four of the five technique pictures die there most of the time.
    if unstable == 0 {
        probekit::skip::skip(
            "crash statuses",
            "lavapipe at 128-bit vectors did not crash in this run",
        )
        .unwrap();
    }
    let results = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let failures = std::fs::read_to_string(dir.join("failures.csv")).unwrap();
    let count: usize = report.probes.iter().map(|p| p.results.len()).sum();
    assert_eq!(results.lines().count(), count + 1);
    for line in failures.lines().skip(1) {
        assert!(results.contains(line), "{line}");
        let status = line.split(',').nth(2).unwrap();
        assert!(["Fail", "Crash", "Flake"].contains(&status), "{line}");
    }
    // Every crash or flake, on any device, carries its rate.
    for p in &report.probes {
        for r in &p.results {
            if matches!(r.verdict, Verdict::Crash(_) | Verdict::Flake(_)) {
                assert!(
                    r.values.iter().any(|(k, _)| k == "tries that died"),
                    "{} on {}: {:?}",
                    p.id,
                    r.device,
                    r.values
                );
            }
        }
    }
    // The second run: no change, the listed flakes aside (lavapipe at 128-bit vectors
    // dies in a random probe, so its results vary from run to run; the expectations
    // list it as a flake, as Mesa CI's lvp-flakes.txt does).
    let second = scratch("second");
    for (baseline, same) in [("report.json", "unchanged"), ("failures.csv", "known")] {
        let (code, stdout, stderr) = run(&[
            "--out",
            second.to_str().unwrap(),
            "--baseline",
            dir.join(baseline).to_str().unwrap(),
            "--expectations",
            expectations().to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{stdout}{stderr}");
        let (line, after) = baseline_summary(&stdout);
        let kinds = baseline_kinds(after);
        assert!(kinds.contains(&same.to_owned()), "{line}");
        for k in &kinds {
            assert!(k == same || k == "known flake", "{line}");
        }
    }
}

/// The committed expectations know every result of the full report on the machine they
/// were written on (elsewhere that is a counted skip); what the report writes with
/// --write-expectations knows every result of that report.
#[test]
fn the_expectations_know_every_result_and_a_written_file_round_trips() {
    let (dir, stdout) = full();
    let report = load(&dir.join("report.json"));
    let text = std::fs::read_to_string(expectations()).unwrap();
    let recorded = text
        .lines()
        .find_map(|l| l.strip_prefix("# machine: "))
        .expect("the expectations name their machine");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("expectations "))
        .unwrap_or_else(|| panic!("no expectations line: {stdout}"));
    if report.machines[0] == recorded {
        assert!(line.ends_with(": 0 unexpected"), "{line}\n{stdout}");
    } else {
        probekit::skip::skip(
            "the committed expectations",
            &format!("written on {recorded}, this is {}", report.machines[0]),
        )
        .unwrap();
    }
    let written = dir.join("written-expectations.txt");
    let out = scratch("written-expectations");
    let (code, stdout, stderr) = run(&[
        "merge",
        dir.join("report.json").to_str().unwrap(),
        "--expectations",
        written.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(
        stdout.lines().any(|l| l.ends_with(": 0 unexpected")),
        "{stdout}"
    );
    // Each entry names the driver's version and a reason.
    let text = std::fs::read_to_string(&written).unwrap();
    let entries: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert!(!entries.is_empty());
    for e in entries {
        let f: Vec<&str> = e.splitn(6, ',').collect();
        assert_eq!(f.len(), 6, "{e}");
        assert!(!f[2].is_empty() && !f[5].is_empty(), "{e}");
    }
}

/// With nothing expected, each failing result is run again 3 times and carries how many
/// reruns reproduced it; lavapipe 25's differences are deterministic: 3 of 3.
#[test]
fn unexpected_results_are_rerun_and_carry_their_rate() {
    if !drivers().iter().any(|d| d == "lavapipe-25") {
        probekit::skip::skip("reruns of unexpected results", "lavapipe-25 not available").unwrap();
        return;
    }
    let out = scratch("reruns");
    let nothing = out.join("nothing.txt");
    std::fs::write(&nothing, "# nothing expected\n").unwrap();
    let (code, stdout, stderr) = run(&[
        "--device",
        "lavapipe-25",
        "--no-settings",
        "--expectations",
        nothing.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(stderr.contains("rerunning lavapipe-25 3 times"), "{stderr}");
    let report = load(&out.join("report.json"));
    let mut rerun = 0;
    for p in &report.probes {
        for r in p.results.iter().filter(|r| r.device == "lavapipe-25") {
            let reproduced = r
                .values
                .iter()
                .find(|(k, _)| k == "runs that reproduced it")
                .map(|(_, v)| v.as_str());
            if r.verdict == Verdict::Different {
                assert_eq!(reproduced, Some("3 of 3"), "{}", p.id);
                rerun += 1;
            } else {
                assert_eq!(reproduced, None, "{}: {:?}", p.id, r.verdict);
            }
        }
    }
    assert!(rerun >= 1);
    let results = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert!(
        results
            .contains("\"shading/derivatives\",\"lavapipe-25\",Fail,\"reproduced by 3/3 reruns\""),
        "{results}"
    );
}
