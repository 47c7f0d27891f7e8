//! `index.html`: a static page rendered from a [`Report`] alone, with no server, no
//! network and no external assets (the CSS is inline, the images lie beside the page).
//!
//! The page has, in order: a summary table (one row per probe, one column per device,
//! each cell the verdict, coloured, with the baseline status, linking to the probe's
//! section); per device the reported-against-measured property table; per probe a
//! section with the description and, per device, the images side by side, the image
//! statistics, the measured values, the verdict and the explanation.
//!
//! The one script on the page counts, on `load`, the images that loaded and those that
//! failed, and writes both to `document.body.dataset.imagesLoaded` / `imagesFailed`
//! and to `<p id="image-status">`: the browser test (`tests/browser.rs`) reads them from
//! the DOM a headless browser dumps.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context as _;

use crate::model::{Device, ImageRef, ModelCheck, Probe, ProbeResult, Report, Stats, Verdict};

/// Annotations of results from outside the report itself, keyed by
/// `(probe id, device id)`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Flags {
    /// The result's status against a baseline report: "new", "fixed", "regressed",
    /// "changed" or "unchanged" (shown beside the verdict; any word is shown as given).
    pub status: HashMap<(String, String), String>,
    /// A known, expected difference and its reason: such a result is shown grey, with
    /// the reason, instead of red or yellow.
    pub expected: HashMap<(String, String), String>,
}

impl Flags {
    fn key(probe: &str, device: &str) -> (String, String) {
        (probe.to_owned(), device.to_owned())
    }

    fn status_of(&self, probe: &str, device: &str) -> Option<&str> {
        self.status
            .get(&Self::key(probe, device))
            .map(String::as_str)
    }

    fn expected_of(&self, probe: &str, device: &str) -> Option<&str> {
        self.expected
            .get(&Self::key(probe, device))
            .map(String::as_str)
    }
}

/// Writes `index.html` and `report.json` (pretty-printed) into `dir`, creating it if
/// needed. The images the report names must already be in `dir`.
pub fn write(dir: &Path, report: &Report, flags: &Flags) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let html_path = dir.join("index.html");
    std::fs::write(&html_path, render(report, flags))
        .with_context(|| format!("writing {}", html_path.display()))?;
    let json_path = dir.join("report.json");
    let json = serde_json::to_string_pretty(report).context("serialising the report")?;
    std::fs::write(&json_path, json + "\n")
        .with_context(|| format!("writing {}", json_path.display()))?;
    Ok(())
}

/// Escapes text for HTML element content and quoted attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A relative file name as a URL path: unreserved characters and `/` kept, every other
/// byte percent-encoded (file names hold device ids with spaces and brackets).
fn url_path(file: &str) -> String {
    let mut out = String::with_capacity(file.len());
    for b in file.bytes() {
        if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'.' | b'_' | b'~' | b'/') {
            out.push(char::from(b));
        } else {
            let _ = write!(out, "%{b:02X}");
        }
    }
    out
}

/// The fragment id of a probe's section: `probe-<index>-<id with other characters as
/// '-'>` (the index keeps ids that differ only in punctuation apart).
fn anchor(index: usize, probe: &Probe) -> String {
    let slug: String = probe
        .id
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .collect();
    format!("probe-{index}-{slug}")
}

/// The verdict's CSS class and the detail shown as its title (tolerance, reason).
fn verdict_class(verdict: &Verdict) -> (&'static str, Option<&str>) {
    match verdict {
        Verdict::Identical => ("v-identical", None),
        Verdict::WithinTolerance(t) => ("v-tolerance", Some(t)),
        Verdict::Different => ("v-different", None),
        Verdict::Skipped(why) => ("v-skipped", Some(why)),
        Verdict::Crash(why) => ("v-crash", Some(why)),
        Verdict::Flake(why) => ("v-flake", Some(why)),
    }
}

/// Whether an expectation greys this verdict (only differences are expected).
fn is_expected_difference(verdict: &Verdict) -> bool {
    matches!(verdict, Verdict::WithinTolerance(_) | Verdict::Different)
}

const STYLE: &str = r#"
body { font-family: system-ui, sans-serif; margin: 1.5em; color: #222; }
h1, h2, h3, h4 { margin-top: 1.4em; }
table { border-collapse: collapse; margin: 0.5em 0; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
th { background: #f3f3f3; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.v-identical { background: #c8f0c8; }
.v-tolerance { background: #fbf0a8; }
.v-different { background: #f6b8b8; }
.v-crash { background: #d9534f; color: #fff; }
.v-flake { background: #f0ad4e; }
.v-skipped, .v-expected, .v-none { background: #e2e2e2; color: #555; }
td a { color: inherit; }
.status { font-size: 0.8em; padding: 0 0.3em; border-radius: 0.3em; background: #fff; border: 1px solid #999; }
.status-regressed { border-color: #c00; color: #c00; font-weight: bold; }
.status-fixed { border-color: #080; color: #080; }
.status-new { border-color: #06c; color: #06c; }
tr.group-row th { background: #ddd; }
tr.disagree td { background: #f6b8b8; }
tr.disagree td.agrees { font-weight: bold; color: #900; }
.images { display: flex; flex-wrap: wrap; gap: 0.8em; }
figure { margin: 0; }
figure img { image-rendering: pixelated; border: 1px solid #aaa; max-width: 32em; }
figcaption { font-size: 0.85em; color: #444; }
.result { border-left: 4px solid #ccc; padding-left: 0.8em; margin: 1em 0; }
.explanation { max-width: 60em; }
code { font-size: 0.95em; }
"#;

const SCRIPT: &str = r#"
window.addEventListener('load', function () {
  var imgs = document.getElementsByTagName('img');
  var loaded = 0, failed = 0;
  for (var i = 0; i < imgs.length; i++) {
    if (imgs[i].complete && imgs[i].naturalWidth > 0) { loaded++; } else { failed++; }
  }
  document.body.dataset.imagesLoaded = String(loaded);
  document.body.dataset.imagesFailed = String(failed);
  var p = document.getElementById('image-status');
  if (p) { p.textContent = 'images: ' + loaded + ' loaded, ' + failed + ' failed'; }
});
"#;

/// Renders the whole page.
pub fn render(report: &Report, flags: &Flags) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str("<title>Driver report</title>\n<style>");
    h.push_str(STYLE);
    h.push_str("</style>\n</head>\n<body>\n<h1>Driver report</h1>\n");
    let _ = writeln!(
        h,
        "<p>Format version {}. Machines: {}. {} devices, {} probes.</p>",
        report.version,
        if report.machines.is_empty() {
            "none recorded".to_owned()
        } else {
            escape(&report.machines.join(", "))
        },
        report.devices.len(),
        report.probes.len()
    );
    h.push_str("<p id=\"image-status\">images: not counted yet</p>\n");

    summary(&mut h, report, flags);
    devices(&mut h, report);
    probes(&mut h, report, flags);

    h.push_str("<script>");
    h.push_str(SCRIPT);
    h.push_str("</script>\n</body>\n</html>\n");
    h
}

fn summary(h: &mut String, report: &Report, flags: &Flags) {
    h.push_str("<h2 id=\"summary\">Summary</h2>\n<table class=\"summary\">\n<tr><th>probe</th>");
    for d in &report.devices {
        let _ = write!(
            h,
            "<th title=\"{}\">{}</th>",
            escape(&d.name),
            escape(&d.id)
        );
    }
    h.push_str("</tr>\n");
    let mut group: Option<&str> = None;
    for (i, p) in report.probes.iter().enumerate() {
        if group != Some(p.group.as_str()) {
            group = Some(&p.group);
            let _ = writeln!(
                h,
                "<tr class=\"group-row\"><th colspan=\"{}\">{}</th></tr>",
                report.devices.len() + 1,
                escape(&p.group)
            );
        }
        let a = anchor(i, p);
        let _ = write!(
            h,
            "<tr class=\"probe-row\" data-probe=\"{}\"><td><a href=\"#{a}\">{}</a></td>",
            escape(&p.id),
            escape(&p.id)
        );
        for d in &report.devices {
            match p.results.iter().find(|r| r.device == d.id) {
                None => h.push_str("<td class=\"v-none\">not run</td>"),
                Some(r) => {
                    let (class, title) = cell_class(p, r, flags);
                    let title = title
                        .map(|t| format!(" title=\"{}\"", escape(t)))
                        .unwrap_or_default();
                    let model = r.model.as_ref().map_or(String::new(), |m| {
                        if m.residual == 0 {
                            " <span class=\"model\">explained</span>".to_owned()
                        } else {
                            format!(" <span class=\"model\">{} unexplained</span>", m.residual)
                        }
                    });
                    let model = if r.validation.is_empty() {
                        model
                    } else {
                        format!(
                            "{model} <span class=\"validation\" title=\"{}\">{} validation</span>",
                            escape(&r.validation.join(" ")),
                            r.validation.len()
                        )
                    };
                    let _ = write!(
                        h,
                        "<td class=\"{class}\"{title}><a href=\"#{a}\">{}</a>{model}{}</td>",
                        r.verdict.word(),
                        status_badge(flags.status_of(&p.id, &r.device))
                    );
                }
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
}

/// The class and title of a result's verdict, an expectation taking precedence for
/// differences.
fn cell_class<'a>(
    p: &Probe,
    r: &'a ProbeResult,
    flags: &'a Flags,
) -> (&'static str, Option<&'a str>) {
    match flags.expected_of(&p.id, &r.device) {
        Some(reason) if is_expected_difference(&r.verdict) => ("v-expected", Some(reason)),
        _ => verdict_class(&r.verdict),
    }
}

fn status_badge(status: Option<&str>) -> String {
    match status {
        None => String::new(),
        Some(s) => {
            let class: String = s
                .chars()
                .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
                .collect();
            format!(
                " <span class=\"status status-{}\">{}</span>",
                class,
                escape(s)
            )
        }
    }
}

fn devices(h: &mut String, report: &Report) {
    h.push_str("<h2 id=\"devices\">Devices: reported against measured</h2>\n");
    for d in &report.devices {
        device(h, d);
    }
}

fn device(h: &mut String, d: &Device) {
    let _ = writeln!(
        h,
        "<h3>{}</h3>\n<p>{}<br>Driver: {}<br>Machine: {}{}</p>",
        escape(&d.id),
        escape(&d.name),
        escape(&d.driver),
        escape(&d.machine),
        if d.settings.is_empty() {
            String::new()
        } else {
            format!(
                "<br>Settings: <code>{}</code>",
                escape(&d.settings.join(" "))
            )
        }
    );
    if d.properties.is_empty() {
        h.push_str("<p>No properties recorded.</p>\n");
        return;
    }
    h.push_str(
        "<table class=\"properties\">\n<tr><th>property</th><th>reported</th><th>measured</th>\
         <th>agrees</th><th>note</th></tr>\n",
    );
    for prop in &d.properties {
        let (class, agrees) = match prop.agrees {
            Some(false) => (" class=\"disagree\"", "NO"),
            Some(true) => ("", "yes"),
            None => ("", ""),
        };
        let _ = writeln!(
            h,
            "<tr{class}><td><code>{}</code></td><td>{}</td><td>{}</td><td class=\"agrees\">{agrees}</td><td>{}</td></tr>",
            escape(&prop.name),
            escape(&prop.reported),
            prop.measured.as_deref().map(escape).unwrap_or_else(|| "—".to_owned()),
            escape(&prop.note)
        );
    }
    h.push_str("</table>\n");
}

fn probes(h: &mut String, report: &Report, flags: &Flags) {
    let mut group: Option<&str> = None;
    for (i, p) in report.probes.iter().enumerate() {
        if group != Some(p.group.as_str()) {
            group = Some(&p.group);
            let _ = writeln!(h, "<h2>{}</h2>", escape(&p.group));
        }
        let _ = writeln!(
            h,
            "<section class=\"probe\" id=\"{}\">\n<h3>{}</h3>\n<p>{}</p>",
            anchor(i, p),
            escape(&p.id),
            escape(&p.description)
        );
        for d in &report.devices {
            if let Some(r) = p.results.iter().find(|r| r.device == d.id) {
                result(h, p, r, flags);
            }
        }
        // Results for devices the report does not list (a hand-edited or partial merge)
        // are still shown.
        for r in &p.results {
            if !report.devices.iter().any(|d| d.id == r.device) {
                result(h, p, r, flags);
            }
        }
        h.push_str("<p><a href=\"#summary\">back to the summary</a></p>\n</section>\n");
    }
}

fn result(h: &mut String, p: &Probe, r: &ProbeResult, flags: &Flags) {
    let _ = writeln!(
        h,
        "<div class=\"result\" data-device=\"{}\">\n<h4>{}</h4>",
        escape(&r.device),
        escape(&r.device)
    );
    figures(h, &r.images);
    if let Some(s) = &r.stats {
        stats(h, s);
    }
    if !r.values.is_empty() {
        h.push_str("<table class=\"values\">\n<tr><th>value</th><th>measured</th></tr>\n");
        for (name, value) in &r.values {
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{}</td></tr>",
                escape(name),
                escape(value)
            );
        }
        h.push_str("</table>\n");
    }
    let (class, _) = cell_class(p, r, flags);
    let detail = match &r.verdict {
        Verdict::WithinTolerance(t) => format!(" (tolerance: {})", escape(t)),
        Verdict::Skipped(why) | Verdict::Crash(why) | Verdict::Flake(why) => {
            format!(": {}", escape(why))
        }
        _ => String::new(),
    };
    let expected = match flags.expected_of(&p.id, &r.device) {
        Some(reason) if is_expected_difference(&r.verdict) => {
            format!(" <em>Expected: {}</em>", escape(reason))
        }
        _ => String::new(),
    };
    let _ = writeln!(
        h,
        "<p>Verdict: <span class=\"verdict {class}\">{}</span>{detail}{}{expected}</p>",
        r.verdict.word(),
        status_badge(flags.status_of(&p.id, &r.device))
    );
    if let Some(e) = &r.explanation {
        let _ = writeln!(h, "<p class=\"explanation\">{}</p>", escape(e));
    }
    if !r.validation.is_empty() {
        let _ = writeln!(
            h,
            "<p class=\"validation\">Validation messages while this probe ran \
             (they fail it): {}</p>",
            escape(&r.validation.join(", "))
        );
    }
    if let Some(m) = &r.model {
        model_check(h, m);
    }
    h.push_str("</div>\n");
}

/// `images` as captioned figures in one row (nothing when there are none).
fn figures(h: &mut String, images: &[ImageRef]) {
    if images.is_empty() {
        return;
    }
    h.push_str("<div class=\"images\">\n");
    for img in images {
        let _ = writeln!(
            h,
            "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>",
            escape(&url_path(&img.file)),
            escape(&img.label),
            escape(&img.label)
        );
    }
    h.push_str("</div>\n");
}

/// The difference re-run on the reference with the device's measured parameters.
fn model_check(h: &mut String, m: &ModelCheck) {
    let _ = writeln!(
        h,
        "<div class=\"model-check\">\n<p><strong>Re-run with the measured parameters.</strong> \
         {}</p>",
        escape(&m.verdict())
    );
    figures(h, &m.images);
    h.push_str("</div>\n");
}

fn stats(h: &mut String, s: &Stats) {
    let share = if s.pixels == 0 {
        0.0
    } else {
        100.0 * s.differing as f64 / s.pixels as f64
    };
    let _ = writeln!(
        h,
        "<table class=\"stats\">\n<tr><th>pixels</th><th>differing</th><th>max diff</th>\
         <th>FLIP mean</th><th>FLIP p50</th><th>FLIP p95</th><th>FLIP p99</th></tr>\n\
         <tr><td class=\"num\">{}</td><td class=\"num\">{} ({share:.2}%)</td><td class=\"num\">{}</td>\
         <td class=\"num\">{:.4}</td><td class=\"num\">{:.4}</td><td class=\"num\">{:.4}</td>\
         <td class=\"num\">{:.4}</td></tr>\n</table>",
        s.pixels, s.differing, s.max_diff, s.flip_mean, s.flip_p50, s.flip_p95, s.flip_p99
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ImageRef, Property, FORMAT_VERSION};

    fn small() -> Report {
        let device = |id: &str, agrees| Device {
            id: id.to_owned(),
            name: format!("{id} device"),
            driver: "driver 1.0".to_owned(),
            machine: "host".to_owned(),
            settings: vec![],
            properties: vec![Property {
                name: "subPixelPrecisionBits".to_owned(),
                reported: "8".to_owned(),
                measured: Some("4".to_owned()),
                agrees,
                note: "from edge positions".to_owned(),
            }],
        };
        let result = |device: &str, verdict| ProbeResult {
            device: device.to_owned(),
            verdict,
            stats: Some(Stats {
                pixels: 100,
                differing: 3,
                max_diff: 2,
                ..Stats::default()
            }),
            values: vec![("x".to_owned(), "1 < 2".to_owned())],
            images: vec![ImageRef {
                label: "a".to_owned(),
                file: "dir/a b[1].png".to_owned(),
            }],
            explanation: Some("because".to_owned()),
            model: None,
            validation: Vec::new(),
        };
        Report {
            version: FORMAT_VERSION,
            machines: vec!["host".to_owned()],
            devices: vec![device("gpu", Some(false)), device("reference", Some(true))],
            probes: vec![
                Probe {
                    id: "coverage/fill-rule".to_owned(),
                    group: "Triangles and MSAA".to_owned(),
                    description: "<script>alert(1)</script> & more".to_owned(),
                    results: vec![
                        result("gpu", Verdict::Different),
                        result("reference", Verdict::Identical),
                    ],
                },
                Probe {
                    id: "depth/precision".to_owned(),
                    group: "Depth".to_owned(),
                    description: "depth".to_owned(),
                    results: vec![result("gpu", Verdict::WithinTolerance("1 ulp".to_owned()))],
                },
            ],
        }
    }

    #[test]
    fn one_probe_row_per_probe() {
        let html = render(&small(), &Flags::default());
        assert_eq!(html.matches("class=\"probe-row\"").count(), 2);
        assert!(html.contains("data-probe=\"coverage/fill-rule\""));
        assert!(html.contains("href=\"#probe-0-coverage-fill-rule\""));
        assert!(html.contains("id=\"probe-0-coverage-fill-rule\""));
        assert!(html.contains("id=\"image-status\""));
        // The probe the reference did not run shows as such.
        assert!(html.contains("<td class=\"v-none\">not run</td>"));
    }

    #[test]
    fn escapes_text() {
        let html = render(&small(), &Flags::default());
        assert!(!html.contains("<script>alert"));
        assert!(html.contains("&lt;script&gt;alert(1)&lt;/script&gt; &amp; more"));
        assert!(html.contains("1 &lt; 2"));
        assert_eq!(escape("a\"b'c"), "a&quot;b&#39;c");
        // File names are percent-encoded in src.
        assert!(html.contains("src=\"dir/a%20b%5B1%5D.png\""));
    }

    #[test]
    fn flags_disagreeing_properties() {
        let html = render(&small(), &Flags::default());
        assert_eq!(html.matches("<tr class=\"disagree\">").count(), 1);
        assert!(html.contains("<td class=\"agrees\">NO</td>"));
    }

    #[test]
    fn expected_and_status_flags() {
        let mut flags = Flags::default();
        let key = ("coverage/fill-rule".to_owned(), "gpu".to_owned());
        flags
            .expected
            .insert(key.clone(), "known <rounding>".to_owned());
        flags.status.insert(key, "regressed".to_owned());
        let html = render(&small(), &flags);
        assert!(html.contains("class=\"v-expected\" title=\"known &lt;rounding&gt;\""));
        assert!(html.contains("<span class=\"status status-regressed\">regressed</span>"));
        // Without the expectation the difference is red.
        let plain = render(&small(), &Flags::default());
        assert!(plain.contains("<td class=\"v-different\">"));
        assert!(plain.contains("class=\"v-tolerance\" title=\"1 ulp\""));
    }

    #[test]
    fn validation_messages_and_model_checks_show_beside_their_probe() {
        let mut report = small();
        let r = &mut report.probes[0].results[0];
        r.validation = vec!["VUID-vkCmdDraw-None-08606".into()];
        r.model = Some(ModelCheck {
            parameters: vec![("subPixelPrecisionBits".into(), "4".into())],
            unit: "pixels".into(),
            before: 5,
            residual: 2,
            images: Vec::new(),
        });
        let html = render(&report, &Flags::default());
        assert!(html.contains(
            "<span class=\"validation\" title=\"VUID-vkCmdDraw-None-08606\">1 validation</span>"
        ));
        assert!(html.contains(
            "Validation messages while this probe ran (they fail it): VUID-vkCmdDraw-None-08606"
        ));
        assert!(html.contains("<span class=\"model\">2 unexplained</span>"));
        assert!(html.contains(
            "partly explained: 3 of the 5 differing pixels (60.0%) vanish with \
             subPixelPrecisionBits = 4; unexplained: 2 pixels remain"
        ));
        let plain = render(&small(), &Flags::default());
        assert!(!plain.contains("class=\"validation\""));
        assert!(!plain.contains("model-check"));
    }

    #[test]
    fn writes_page_and_json() {
        let dir = std::env::temp_dir().join(format!("driver_report_html_{}", std::process::id()));
        let report = small();
        write(&dir, &report, &Flags::default()).unwrap();
        let json = std::fs::read_to_string(dir.join("report.json")).unwrap();
        let back: Report = serde_json::from_str(&json).unwrap();
        assert_eq!(back, report);
        assert!(std::fs::read_to_string(dir.join("index.html"))
            .unwrap()
            .starts_with("<!DOCTYPE html>"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
