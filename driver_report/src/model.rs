//! The report as data: what `report.json` holds and `index.html` shows. Every number the
//! report prints is in here; the HTML is rendered from this alone, so a merged or
//! reloaded report looks the same as a fresh one.

use serde::{Deserialize, Serialize};

/// Version of the JSON layout (bumped when fields change meaning).
pub const FORMAT_VERSION: u32 = 1;

/// A whole report: the devices probed and every probe's results on each.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Report {
    /// [`FORMAT_VERSION`].
    pub version: u32,
    /// Where each device ran (host names or CI job names; merged reports have several).
    pub machines: Vec<String>,
    /// The devices, the reference last.
    pub devices: Vec<Device>,
    /// The probes, in report order.
    pub probes: Vec<Probe>,
}

impl Report {
    /// The driver and version of device `id`, if the report lists it.
    pub fn driver_of(&self, id: &str) -> Option<&str> {
        self.devices
            .iter()
            .find(|d| d.id == id)
            .map(|d| d.driver.as_str())
    }
}

/// One device: a Vulkan physical device under one setting, or the software reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Device {
    /// Unique key in the report, e.g. `llvmpipe`, `llvmpipe [LP_NATIVE_VECTOR_WIDTH=128]`,
    /// `reference`.
    pub id: String,
    /// `deviceName` (or "software reference rasteriser").
    pub name: String,
    /// Driver name and info.
    pub driver: String,
    /// The machine it ran on.
    pub machine: String,
    /// Environment settings it ran under (`NAME=value`).
    pub settings: Vec<String>,
    /// Reported properties, with what was measured where a probe measures them.
    pub properties: Vec<Property>,
}

/// A reported property and, where a probe measures it, the measured value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Property {
    /// The Vulkan name, e.g. `subPixelPrecisionBits`.
    pub name: String,
    /// What the device reports.
    pub reported: String,
    /// What rendering measured, if a probe measures it.
    pub measured: Option<String>,
    /// `Some(false)` when measured and reported disagree (flagged in the report).
    pub agrees: Option<bool>,
    /// How it was measured, or why it was not.
    pub note: String,
}

/// One probe: a small rendered experiment with a known answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Probe {
    /// Unique key, e.g. `coverage/fill-rule`.
    pub id: String,
    /// Group heading: Triangles and MSAA, Lines and points, Depth, Texturing, Shading,
    /// Techniques.
    pub group: String,
    /// What it renders and what the right answer is.
    pub description: String,
    /// One result per device it ran on.
    pub results: Vec<ProbeResult>,
}

/// A probe's outcome on one device.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct ProbeResult {
    /// [`Device::id`].
    pub device: String,
    /// The verdict against the known answer.
    pub verdict: Verdict,
    /// Image statistics against the answer, for image probes.
    pub stats: Option<Stats>,
    /// Measured values, `(name, value)` (what a table of numbers shows).
    pub values: Vec<(String, String)>,
    /// Images beside `index.html`: this device's, the answer's, the difference, the
    /// FLIP map.
    pub images: Vec<ImageRef>,
    /// Where the cause of a difference is known: one paragraph citing the specification
    /// or the driver's source.
    pub explanation: Option<String>,
    /// The difference re-run on the reference with the device's measured parameters,
    /// and what remains of it.
    #[serde(default)]
    pub model: Option<ModelCheck>,
    /// The validation messages that arrived while this probe ran on the device, each by
    /// its VUID: the probe is failed by them, whatever its verdict.
    #[serde(default)]
    pub validation: Vec<String>,
}

/// A hypothesis tested by measurement: the reference re-run with parameters this device
/// was measured to have (its sub-pixel bits, say), compared with the device again. What
/// still differs is the residual: zero means the parameters explain the whole
/// difference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct ModelCheck {
    /// The parameters of the re-run, `(name, value and where it was measured)`.
    pub parameters: Vec<(String, String)>,
    /// What is counted: "pixels", "sample positions".
    pub unit: String,
    /// How many differed from the plain reference.
    pub before: u64,
    /// How many differ from the re-run reference.
    pub residual: u64,
    /// The re-run's picture and its difference with the device's, for image probes.
    pub images: Vec<ImageRef>,
}

impl ModelCheck {
    /// The verdict in one line: "explained: 100% of the 312 differing pixels vanish with
    /// subPixelPrecisionBits = 4", or how many remain unexplained.
    pub fn verdict(&self) -> String {
        let with = self
            .parameters
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect::<Vec<_>>()
            .join(", ");
        let (n, unit) = (self.before, &self.unit);
        if self.residual == 0 {
            format!("explained: 100% of the {n} differing {unit} vanish with {with}")
        } else if self.residual < self.before {
            let gone = self.before - self.residual;
            let pct = 100.0 * gone as f64 / self.before as f64;
            format!(
                "partly explained: {gone} of the {n} differing {unit} ({pct:.1}%) vanish with \
                 {with}; unexplained: {} {unit} remain",
                self.residual
            )
        } else {
            format!(
                "unexplained: {} {unit} remain with {with} ({n} differed before)",
                self.residual
            )
        }
    }
}

/// How a result compares with the known answer.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Verdict {
    /// Bit for bit (or value for value) the answer.
    #[default]
    Identical,
    /// Differs, but within the stated tolerance.
    WithinTolerance(String),
    /// Differs beyond any tolerance.
    Different,
    /// Could not run on this device, and why.
    Skipped(String),
    /// The process running it died on every try (deqp-runner's `Crash`): the tries and
    /// how it died.
    Crash(String),
    /// It died on some tries and finished on others (deqp-runner's `Flake`): the rate,
    /// and how the finished tries compared.
    Flake(String),
}

impl Verdict {
    /// One word for tables.
    pub fn word(&self) -> &'static str {
        match self {
            Verdict::Identical => "identical",
            Verdict::WithinTolerance(_) => "within tolerance",
            Verdict::Different => "different",
            Verdict::Skipped(_) => "skipped",
            Verdict::Crash(_) => "crash",
            Verdict::Flake(_) => "flake",
        }
    }
}

/// Image statistics of a result against the answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Stats {
    /// Pixels compared.
    pub pixels: u64,
    /// Pixels with any channel different.
    pub differing: u64,
    /// Largest channel difference (8-bit steps).
    pub max_diff: u8,
    /// FLIP mean and percentiles.
    pub flip_mean: f32,
    /// FLIP median.
    pub flip_p50: f32,
    /// FLIP 95th percentile.
    pub flip_p95: f32,
    /// FLIP 99th percentile.
    pub flip_p99: f32,
}

/// An image file beside `index.html`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct ImageRef {
    /// Caption, e.g. "llvmpipe", "reference", "|difference| x 32", "FLIP".
    pub label: String,
    /// File name relative to the report directory.
    pub file: String,
}
