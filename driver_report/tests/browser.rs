//! The report page in a real headless browser: a small report with real PNG files is
//! written with `html::write`, opened in Chromium (`--headless --dump-dom`), and the
//! dumped DOM must say that every `<img>` loaded (the page's own script counts them on
//! `load`) and hold one summary row per probe. A second variant names one file that is
//! not there and must report exactly one failed image, so the check is shown to fail.
//!
//! Without a browser (`scripts/setup.sh` installs `chromium`) each test records itself
//! with `probekit::skip` so that `scripts/test.sh` counts it, and returns.

#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use driver_report::html::{self, Flags};
use driver_report::model::{
    Device, ImageRef, ModelCheck, Probe, ProbeResult, Property, Report, Stats, Verdict,
    FORMAT_VERSION,
};
use probekit::skip::skip;

/// Longest a browser run may take before the test fails (it takes about a second).
const BROWSER_TIMEOUT: Duration = Duration::from_secs(120);

/// The first headless-capable browser on `PATH`.
fn find_browser() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .flat_map(|name| std::env::split_paths(&path).map(move |dir| dir.join(name)))
        .find(|p| p.is_file())
}

/// A fresh, empty directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "driver_report_browser_{name}_{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes a tiny real PNG (4 x 4, one colour).
fn png(dir: &Path, file: &str, rgb: [u8; 3]) {
    image::RgbImage::from_pixel(4, 4, image::Rgb(rgb))
        .save(dir.join(file))
        .unwrap();
}

/// Two probes on two devices, each result with its image and the answer's, all
/// written into `dir` except `missing` (a file the page names that is not there).
fn report(dir: &Path, missing: Option<&str>) -> Report {
    let devices = ["lavapipe", "reference"];
    let probes = ["coverage/fill-rule", "depth/precision"];
    let device = |id: &str| Device {
        id: id.to_owned(),
        name: format!("{id} <device>"),
        driver: "test driver".to_owned(),
        machine: "test host".to_owned(),
        settings: vec!["LP_NATIVE_VECTOR_WIDTH=128".to_owned()],
        properties: vec![Property {
            name: "subPixelPrecisionBits".to_owned(),
            reported: "8".to_owned(),
            measured: Some("8".to_owned()),
            agrees: Some(true),
            note: "edge positions".to_owned(),
        }],
    };
    let mut out = Report {
        version: FORMAT_VERSION,
        machines: vec!["test host".to_owned()],
        devices: devices.iter().map(|d| device(d)).collect(),
        probes: Vec::new(),
    };
    for (pi, probe) in probes.iter().enumerate() {
        let mut results = Vec::new();
        for (di, dev) in devices.iter().enumerate() {
            let stem = format!("{}_{dev}", probe.replace('/', "_"));
            // A space and brackets in one name: the page must percent-encode them.
            let mine = format!("{stem} [device].png");
            let answer = format!("{stem}_answer.png");
            let shade = (40 * (pi * 2 + di)) as u8;
            for (file, rgb) in [(&mine, [shade, 90, 200]), (&answer, [shade, 200, 90])] {
                if missing != Some(file.as_str()) {
                    png(dir, file, rgb);
                }
            }
            results.push(ProbeResult {
                device: dev.to_string(),
                verdict: if di == 0 {
                    Verdict::WithinTolerance("1 step".to_owned())
                } else {
                    Verdict::Identical
                },
                stats: Some(Stats {
                    pixels: 16,
                    differing: di as u64,
                    max_diff: 1,
                    ..Stats::default()
                }),
                values: vec![("edge".to_owned(), "0.5 < x".to_owned())],
                images: vec![
                    ImageRef {
                        label: dev.to_string(),
                        file: mine,
                    },
                    ImageRef {
                        label: "answer".to_owned(),
                        file: answer,
                    },
                ],
                explanation: None,
                // The re-run on the model, on the first device: its own picture.
                model: (di == 0).then(|| {
                    let file = format!("{stem}_model.png");
                    if missing != Some(file.as_str()) {
                        png(dir, &file, [shade, 120, 120]);
                    }
                    ModelCheck {
                        parameters: vec![("subPixelPrecisionBits".into(), "4".into())],
                        unit: "pixels".into(),
                        before: 3,
                        residual: 0,
                        images: vec![ImageRef {
                            label: "re-run".into(),
                            file,
                        }],
                    }
                }),
                validation: Vec::new(),
            });
        }
        out.probes.push(Probe {
            id: probe.to_string(),
            group: "Test".to_owned(),
            description: format!("probe {probe} & <friends>"),
            results,
        });
    }
    out
}

/// Runs the browser on `page` and returns the DOM it dumps after `load`.
fn dump_dom(browser: &Path, page: &Path, profile: &Path) -> String {
    let url = format!("file://{}", page.display());
    let mut child = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(&url)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("starting {}: {e}", browser.display()));
    // Read both pipes on threads so a chatty browser cannot block on a full pipe.
    let mut stdout = child.stdout.take().unwrap();
    let mut stderr = child.stderr.take().unwrap();
    let out = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut stdout, &mut s).map(|_| s)
    });
    let err = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut stderr, &mut s);
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > BROWSER_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "{} did not finish within {BROWSER_TIMEOUT:?}; stderr:\n{}",
                browser.display(),
                err.join().unwrap()
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let dom = out.join().unwrap().expect("browser output is not UTF-8");
    let stderr = err.join().unwrap();
    assert!(
        status.success() && dom.contains("</html>"),
        "{} {url}: {status}, no DOM; stderr:\n{stderr}",
        browser.display()
    );
    eprintln!("{} took {:?}", browser.display(), start.elapsed());
    dom
}

/// The value of `attr="..."` in the `<body ...>` start tag of `dom`.
fn body_attr(dom: &str, attr: &str) -> Option<String> {
    let start = dom.find("<body")?;
    let tag = &dom[start..start + dom[start..].find('>')?];
    let key = format!("{attr}=\"");
    let at = tag.find(&key)? + key.len();
    Some(tag[at..at + tag[at..].find('"')?].to_owned())
}

/// What the page's script found, read back from the dumped DOM.
struct Counts {
    imgs: usize,
    loaded: usize,
    failed: usize,
    probe_rows: usize,
}

/// Writes `report` into `dir`, opens it in the browser and reads the counts back.
fn open(browser: &Path, dir: &Path, report: &Report) -> Counts {
    html::write(dir, report, &Flags::default()).unwrap();
    assert!(dir.join("report.json").is_file());
    let dom = dump_dom(browser, &dir.join("index.html"), &dir.join("profile"));
    let number = |attr: &str| -> usize {
        body_attr(&dom, attr)
            .unwrap_or_else(|| panic!("<body> has no {attr}: the page's script did not run"))
            .parse()
            .unwrap()
    };
    let counts = Counts {
        imgs: dom.matches("<img ").count(),
        loaded: number("data-images-loaded"),
        failed: number("data-images-failed"),
        probe_rows: dom.matches("class=\"probe-row\"").count(),
    };
    let status = format!("images: {} loaded, {} failed", counts.loaded, counts.failed);
    assert!(
        dom.contains(&status),
        "#image-status does not say {status:?}"
    );
    counts
}

#[test]
fn every_image_loads_in_a_headless_browser() {
    let Some(browser) = find_browser() else {
        skip(
            "driver_report browser test (all images load)",
            "no chromium on PATH (scripts/setup.sh installs it)",
        )
        .unwrap();
        return;
    };
    let dir = scratch("complete");
    let report = report(&dir, None);
    let c = open(&browser, &dir, &report);
    let expected_imgs: usize = report
        .probes
        .iter()
        .flat_map(|p| &p.results)
        .map(|r| r.images.len() + r.model.as_ref().map_or(0, |m| m.images.len()))
        .sum();
    assert_eq!(c.imgs, expected_imgs, "<img> elements in the DOM");
    assert_eq!(c.loaded, c.imgs, "images loaded");
    assert_eq!(c.failed, 0, "images failed");
    assert_eq!(c.probe_rows, report.probes.len(), "summary rows");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_missing_image_is_counted_as_failed() {
    let Some(browser) = find_browser() else {
        skip(
            "driver_report browser test (a missing image fails)",
            "no chromium on PATH (scripts/setup.sh installs it)",
        )
        .unwrap();
        return;
    };
    let dir = scratch("missing");
    let report = report(&dir, Some("depth_precision_reference [device].png"));
    let c = open(&browser, &dir, &report);
    // Four probe results of two images each, and two re-runs of one.
    assert_eq!(c.imgs, 10, "<img> elements in the DOM");
    assert_eq!(c.failed, 1, "images failed");
    assert_eq!(c.loaded, c.imgs - 1, "images loaded");
    assert_eq!(c.probe_rows, report.probes.len(), "summary rows");
    std::fs::remove_dir_all(&dir).unwrap();
}
