//! Recorded CPU behaviour: which CPU this is, its `rsqrtps`, and lavapipe's sRGB stores
//! on it, in the fixture format of `shared/fixtures/cpu/` (and the project's own
//! recordings in `tests/fixtures/cpu/`), so that a test on any machine can check the
//! reference against CPUs it does not run on.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};
use reference::cpu::{RecordedRsqrt, Rsqrt};

/// The host CPU, as `/proc/cpuinfo` names it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HostCpu {
    /// `vendor_id`, e.g. `AuthenticAMD`.
    pub vendor: String,
    /// `cpu family`.
    pub family: u32,
    /// `model`.
    pub model: u32,
    /// `model name`.
    pub model_name: String,
    /// Whether the host has the features the reference's fast paths and lavapipe's
    /// arithmetic depend on.
    pub avx2: bool,
    /// FMA (lavapipe's `llvm.fmuladd` is fused only with it).
    pub fma: bool,
    /// AVX-512F.
    pub avx512f: bool,
}

impl HostCpu {
    /// The CPU as the program sees it: CPUID on x86-64 (so an emulator's CPU, not the
    /// machine's, under `qemu-x86_64`), `/proc/cpuinfo` elsewhere. Unknown fields stay
    /// empty or 0.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            let id = raw_cpuid::CpuId::new();
            let vendor = id
                .get_vendor_info()
                .map(|v| v.as_str().to_owned())
                .unwrap_or_default();
            let (family, model) = id
                .get_feature_info()
                .map(|f| (f.family_id() as u32, f.model_id() as u32))
                .unwrap_or((0, 0));
            let model_name = id
                .get_processor_brand_string()
                .map(|b| b.as_str().trim().to_owned())
                .unwrap_or_default();
            let fma = id.get_feature_info().is_some_and(|f| f.has_fma());
            let ext = id.get_extended_feature_info();
            Self {
                vendor,
                family,
                model,
                model_name,
                avx2: ext.as_ref().is_some_and(|e| e.has_avx2()),
                fma,
                avx512f: ext.as_ref().is_some_and(|e| e.has_avx512f()),
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            Self::from_proc_cpuinfo()
        }
    }

    /// Reads `/proc/cpuinfo` (the first processor).
    #[cfg_attr(target_arch = "x86_64", allow(dead_code))]
    fn from_proc_cpuinfo() -> Self {
        let text = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let field = |name: &str| {
            text.lines()
                .find(|l| l.split(':').next().map(str::trim) == Some(name))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_owned())
                .unwrap_or_default()
        };
        let flags = field("flags");
        let has = |f: &str| flags.split_whitespace().any(|x| x == f);
        Self {
            vendor: field("vendor_id"),
            family: field("cpu family").parse().unwrap_or(0),
            model: field("model").parse().unwrap_or(0),
            model_name: field("model name"),
            avx2: has("avx2"),
            fma: has("fma"),
            avx512f: has("avx512f"),
        }
    }

    /// `AMD EPYC (AuthenticAMD family 25 model 17; AVX2 FMA AVX-512)`.
    pub fn describe(&self) -> String {
        let feats: Vec<&str> = [
            (self.avx2, "AVX2"),
            (self.fma, "FMA"),
            (self.avx512f, "AVX-512"),
        ]
        .iter()
        .filter(|(on, _)| *on)
        .map(|(_, n)| *n)
        .collect();
        format!(
            "{} ({} family {} model {}; {})",
            self.model_name,
            self.vendor,
            self.family,
            self.model,
            if feats.is_empty() {
                "no AVX2/FMA".to_owned()
            } else {
                feats.join(" ")
            }
        )
    }
}

/// The inputs of a recorded sRGB-store sweep: every 1024th bit pattern from 2^-24
/// (`0x33800000`) up to, not including, 1.0: 196,608 values.
pub fn srgb_sweep_inputs() -> Vec<f32> {
    (0x3380_0000u32..0x3f80_0000)
        .step_by(1024)
        .map(f32::from_bits)
        .collect()
}

/// lavapipe's recorded sRGB stores: the float a fragment shader wrote and the code stored.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SrgbStoreRecording {
    /// `(input bits, code)` in file order.
    pub stores: Vec<(u32, u8)>,
}

impl SrgbStoreRecording {
    /// Parses `#` comments then lines `input_bits code` (hex, decimal). Errors name the line.
    pub fn parse(text: &str) -> Result<Self> {
        let mut stores = Vec::new();
        for (n, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let mut cols = line.split_whitespace();
            let parsed = match (cols.next(), cols.next(), cols.next()) {
                (Some(i), Some(c), None) => {
                    u32::from_str_radix(i, 16).ok().zip(c.parse::<u8>().ok())
                }
                _ => None,
            };
            let Some(entry) = parsed else {
                bail!("line {}: expected `input_bits code`, got {line:?}", n + 1);
            };
            stores.push(entry);
        }
        if stores.is_empty() {
            bail!("no stores recorded");
        }
        Ok(Self { stores })
    }

    /// The recording in the fixture format, under a `#` line per entry of `header`.
    pub fn to_text(&self, header: &[&str]) -> String {
        let mut s: String = header.iter().map(|h| format!("# {h}\n")).collect();
        for (i, c) in &self.stores {
            s.push_str(&format!("{i:08x} {c}\n"));
        }
        s
    }

    /// How many recorded stores the closed form with `rsqrt` gets wrong, and the first
    /// few of them as `(input bits, recorded, computed)`.
    pub fn mismatches(&self, rsqrt: &dyn Rsqrt) -> (usize, Vec<(u32, u8, u8)>) {
        let mut first = Vec::new();
        let mut count = 0;
        for chunk in self.stores.chunks(4) {
            let mut x = [0.0f32; 4];
            for (i, (bits, _)) in chunk.iter().enumerate() {
                x[i] = f32::from_bits(*bits);
            }
            let got = reference::gpu_math::linear_to_srgb8_x4_with(x, rsqrt);
            for (i, (bits, code)) in chunk.iter().enumerate() {
                if got[i] != *code {
                    count += 1;
                    if first.len() < 8 {
                        first.push((*bits, *code, got[i]));
                    }
                }
            }
        }
        (count, first)
    }
}

/// One recorded CPU: a folder with `rsqrtps.txt` and `lavapipe-srgb-store.txt`.
#[derive(Debug, Clone)]
pub struct CpuRecording {
    /// The folder, e.g. `shared/fixtures/cpu/amd-zen4`.
    pub dir: PathBuf,
    /// Its `rsqrtps`.
    pub rsqrt: RecordedRsqrt,
    /// lavapipe's sRGB stores on it.
    pub srgb: SrgbStoreRecording,
}

impl CpuRecording {
    /// Loads a folder; errors name the file and line.
    pub fn load(dir: &Path) -> Result<Self> {
        let read = |name: &str| {
            let p = dir.join(name);
            std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))
        };
        let rsqrt = RecordedRsqrt::parse(&read("rsqrtps.txt")?)
            .with_context(|| format!("{}", dir.join("rsqrtps.txt").display()))?;
        let srgb = SrgbStoreRecording::parse(&read("lavapipe-srgb-store.txt")?)
            .with_context(|| format!("{}", dir.join("lavapipe-srgb-store.txt").display()))?;
        Ok(Self {
            dir: dir.to_owned(),
            rsqrt,
            srgb,
        })
    }

    /// The folder's name.
    pub fn name(&self) -> String {
        self.dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    }
}

/// The folders holding recordings: the shared fixtures beside the clone
/// (`../shared/fixtures/cpu/`) and the project's own (`tests/fixtures/cpu/`), sorted.
/// The shared folder is `None` when it is missing (the caller counts that as a skip).
pub fn recording_roots() -> (Option<PathBuf>, PathBuf) {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let shared = manifest.join("../../shared/fixtures/cpu");
    (
        shared.is_dir().then_some(shared),
        manifest.join("fixtures/cpu"),
    )
}

/// Every recording folder under `root` (folders with an `rsqrtps.txt`), sorted.
pub fn recordings_under(root: &Path) -> Result<Vec<PathBuf>> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root)
        .with_context(|| format!("reading {}", root.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("rsqrtps.txt").is_file())
        .collect();
    dirs.sort();
    Ok(dirs)
}
