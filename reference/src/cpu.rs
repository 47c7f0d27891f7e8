//! The one approximate instruction a reproduced llvmpipe path depends on, x86 `rsqrtps`,
//! as this host computes it or as another CPU was recorded computing it.
//!
//! llvmpipe's linear-to-sRGB store (`lp_build_linear_to_srgb`, Mesa's
//! `lp_bld_format_srgb.c`) is built on `lp_build_fast_rsqrt`, which emits the raw
//! `llvm.x86.sse.rsqrt.ps` (4 lanes) or `llvm.x86.avx.rsqrt.ps.256` (8 lanes). Intel
//! documents only a relative error bound (`1.5 * 2^-12`) for it, and CPU families give
//! different low bits: rsqrtps(1.0) is `0x3f7ff800` on AMD Zen 4 (recorded in
//! `shared/fixtures/cpu/amd-zen4/rsqrtps.txt`). So an exact reference must ask the host
//! CPU, at run time, rather than carry a table measured on one machine.
//!
//! - [`HostRsqrt`]: the host's own instruction ([`host_rsqrtps`], the module's only
//!   `unsafe`), 256-bit when the host has AVX (as llvmpipe at 256-bit vectors), else
//!   128-bit SSE. `None` on hosts without it (not x86-64).
//! - [`RsqrtTable`]: a recording of another CPU's `rsqrtps` (the fixture format).
//! - [`ExactRsqrt`]: a correctly rounded `1 / sqrt(x)`, which no x86 CPU computes; tests use
//!   it to show that a check which depends on the approximation can fail.
//!
//! [`RsqrtSignature`] names a CPU family's `rsqrtps` by its value at 1.0 and a hash of
//! its results over `[1, 4)`, which determine it for every positive normal input.
//! Every machine-dependent claim about lavapipe (the gallery, the sRGB store) names
//! the signature it was verified on.

use crate::Error;

/// An `rsqrtps`: four lanes in, four approximate reciprocal square roots out.
pub trait Rsqrt: Sync {
    /// `rsqrtps` of four lanes.
    fn rsqrt4(&self, x: [f32; 4]) -> [f32; 4];

    /// `rsqrtps` of one value (lane 0 of a broadcast).
    fn rsqrt(&self, x: f32) -> f32 {
        self.rsqrt4([x; 4])[0]
    }
}

/// Which encoding of the instruction the host runs: llvmpipe emits the 256-bit AVX form
/// for 8-lane vectors (`LP_NATIVE_VECTOR_WIDTH=256`, the default on AVX hosts) and the
/// 128-bit SSE form for 4-lane vectors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RsqrtWidth {
    /// `rsqrtps xmm` (`_mm_rsqrt_ps`).
    Sse128,
    /// `vrsqrtps ymm` (`_mm256_rsqrt_ps`), only where the host has AVX.
    Avx256,
}

/// `rsqrtps` of eight lanes on this CPU, in the encoding asked for, or `None` where the
/// host cannot run it (not x86-64, or `Avx256` without AVX).
#[allow(unsafe_code)]
pub fn host_rsqrtps(x: [f32; 8], width: RsqrtWidth) -> Option<[f32; 8]> {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{
            _mm256_loadu_ps, _mm256_rsqrt_ps, _mm256_storeu_ps, _mm_loadu_ps, _mm_rsqrt_ps,
            _mm_storeu_ps,
        };
        let mut out = [0.0f32; 8];
        match width {
            RsqrtWidth::Avx256 => {
                if !std::arch::is_x86_feature_detected!("avx") {
                    return None;
                }
                #[target_feature(enable = "avx")]
                unsafe fn avx(x: &[f32; 8], out: &mut [f32; 8]) {
                    _mm256_storeu_ps(
                        out.as_mut_ptr(),
                        _mm256_rsqrt_ps(_mm256_loadu_ps(x.as_ptr())),
                    );
                }
                // SAFETY: AVX was detected at run time; both pointers are to 8-float arrays.
                unsafe { avx(&x, &mut out) };
            }
            RsqrtWidth::Sse128 => {
                // SAFETY: SSE is part of the x86-64 baseline; each pointer addresses 4 floats.
                unsafe {
                    _mm_storeu_ps(out.as_mut_ptr(), _mm_rsqrt_ps(_mm_loadu_ps(x.as_ptr())));
                    _mm_storeu_ps(
                        out[4..].as_mut_ptr(),
                        _mm_rsqrt_ps(_mm_loadu_ps(x[4..].as_ptr())),
                    );
                }
            }
        }
        Some(out)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (x, width);
        None
    }
}

/// The host CPU's `rsqrtps`, in the encoding llvmpipe uses on this host.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HostRsqrt {
    width: RsqrtWidth,
}

impl HostRsqrt {
    /// The host's instruction as llvmpipe at its default vector width emits it: 256-bit
    /// with AVX, else 128-bit; `None` where the host has no `rsqrtps` (not x86-64). Then
    /// lavapipe's sRGB store takes its square-root branch
    /// ([`crate::gpu_math::linear_to_srgb8_sqrt`]).
    pub fn detect() -> Option<Self> {
        static HOST: std::sync::OnceLock<Option<HostRsqrt>> = std::sync::OnceLock::new();
        *HOST.get_or_init(|| {
            [RsqrtWidth::Avx256, RsqrtWidth::Sse128]
                .into_iter()
                .find(|&w| host_rsqrtps([1.0; 8], w).is_some())
                .map(|width| HostRsqrt { width })
        })
    }

    /// The host's instruction in a given encoding, if it can run it.
    pub fn with_width(width: RsqrtWidth) -> Option<Self> {
        host_rsqrtps([1.0; 8], width).map(|_| HostRsqrt { width })
    }

    /// The encoding this uses.
    pub fn width(&self) -> RsqrtWidth {
        self.width
    }

    /// Eight lanes at once.
    pub fn rsqrt8(&self, x: [f32; 8]) -> [f32; 8] {
        // `Self` is only built after `host_rsqrtps` ran with this width.
        host_rsqrtps(x, self.width).unwrap_or([f32::NAN; 8])
    }
}

impl Rsqrt for HostRsqrt {
    fn rsqrt4(&self, x: [f32; 4]) -> [f32; 4] {
        let r = self.rsqrt8([x[0], x[1], x[2], x[3], x[0], x[1], x[2], x[3]]);
        [r[0], r[1], r[2], r[3]]
    }
}

/// A correctly rounded `1 / sqrt(x)` in place of `rsqrtps` (no CPU's instruction): what
/// a reference that ignores the host would compute.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ExactRsqrt;

impl Rsqrt for ExactRsqrt {
    fn rsqrt4(&self, x: [f32; 4]) -> [f32; 4] {
        x.map(|v| 1.0 / v.sqrt())
    }
}

/// Mantissa bits the recorded instruction depends on (the fixture's claim, checked on
/// the live host by `rsqrt_depends_only_on_top_mantissa_bits` in the tests below).
const TABLE_BITS: u32 = 12;
const TABLE_LEN: usize = 2 << TABLE_BITS;

/// A CPU's `rsqrtps` recorded for `x` in `[1, 4)`: for each exponent (127 and 128) and
/// each value of the top 12 mantissa bits (low 11 bits zero), the result's bits. On the
/// CPUs recorded so far the instruction depends only on those bits, and
/// `rsqrt(4x) = rsqrt(x) / 2` exactly, so this gives it for every positive normal input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RsqrtTable {
    /// Result bits, indexed by `(exponent - 127) << 12 | top mantissa bits`.
    results: Vec<u32>,
}

impl RsqrtTable {
    /// Parses the fixture format: `#` comments, then lines `input_bits result_bits` in
    /// hex. Every one of the 8,192 inputs must appear once; an error names the line.
    pub fn parse(text: &str) -> Result<Self, Error> {
        let mut results = vec![None; TABLE_LEN];
        for (n, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let bad = |why: &str| Error::BadRecording {
                line: n + 1,
                why: why.to_owned(),
            };
            let mut cols = line.split_whitespace();
            let (Some(i), Some(r), None) = (cols.next(), cols.next(), cols.next()) else {
                return Err(bad("expected two hex words"));
            };
            let parse = |s: &str| u32::from_str_radix(s, 16).map_err(|_| bad("not a hex word"));
            let (input, result) = (parse(i)?, parse(r)?);
            let index = table_index(f32::from_bits(input))
                .filter(|_| input & ((1 << (23 - TABLE_BITS)) - 1) == 0)
                .ok_or_else(|| bad("input is not in [1, 4) with its low 11 mantissa bits zero"))?;
            if results[index].replace(result).is_some() {
                return Err(bad("input recorded twice"));
            }
        }
        let missing = results.iter().filter(|r| r.is_none()).count();
        if missing > 0 {
            return Err(Error::BadRecording {
                line: text.lines().count(),
                why: format!("{missing} of {TABLE_LEN} inputs missing"),
            });
        }
        Ok(Self {
            results: results.into_iter().flatten().collect(),
        })
    }

    /// Records a live instruction in the same way (the inputs [`RsqrtTable::parse`] reads).
    pub fn record(rsqrt: &dyn Rsqrt) -> Self {
        let results = (0..TABLE_LEN as u32)
            .map(|i| rsqrt.rsqrt(f32::from_bits(table_input(i))).to_bits())
            .collect();
        Self { results }
    }

    /// The table in the fixture format, under a `#` header line per entry of `header`.
    pub fn to_text(&self, header: &[&str]) -> String {
        let mut s: String = header.iter().map(|h| format!("# {h}\n")).collect();
        for (i, r) in self.results.iter().enumerate() {
            s.push_str(&format!("{:08x} {r:08x}\n", table_input(i as u32)));
        }
        s
    }
}

/// The recorded input for table index `i`.
fn table_input(i: u32) -> u32 {
    ((127 + (i >> TABLE_BITS)) << 23) | ((i & ((1 << TABLE_BITS) - 1)) << (23 - TABLE_BITS))
}

/// The table index of `x` in `[1, 4)`.
fn table_index(x: f32) -> Option<usize> {
    let bits = x.to_bits();
    let exp = bits >> 23;
    (exp == 127 || exp == 128)
        .then(|| (((exp - 127) << TABLE_BITS) | ((bits & 0x7f_ffff) >> (23 - TABLE_BITS))) as usize)
}

impl Rsqrt for RsqrtTable {
    fn rsqrt4(&self, x: [f32; 4]) -> [f32; 4] {
        x.map(|v| {
            let bits = v.to_bits();
            // Zero and denormals (which the instruction treats as zero) give infinity of
            // the input's sign; negative inputs and NaN give NaN; infinity gives zero.
            if bits & 0x7f80_0000 == 0 {
                return f32::INFINITY.copysign(v);
            }
            if v.is_nan() || v < 0.0 {
                return f32::NAN;
            }
            if v == f32::INFINITY {
                return 0.0;
            }
            let exp = (bits >> 23) as i32;
            // x = m * 4^k with m in [1, 4): rsqrt(x) = rsqrt(m) * 2^-k.
            let k = (exp - 127).div_euclid(2);
            let m = f32::from_bits((((exp - 2 * k) as u32) << 23) | (bits & 0x7f_ffff));
            let r = self.results[table_index(m).unwrap_or(0)];
            let r_exp = (r >> 23) as i32 - k;
            if r_exp <= 0 {
                return 0.0; // flushed (inputs near f32::MAX; never reached by llvmpipe's uses)
            }
            f32::from_bits(((r_exp as u32) << 23) | (r & 0x807f_ffff))
        })
    }
}

/// A recorded CPU's `rsqrtps` (the `rsqrtps.txt` of a recording): a 12-bit
/// [`RsqrtTable`], or, for an instruction that table cannot describe because it is a
/// correctly rounded `1 / sqrt(x)` (an emulator's, for instance), the one word `exact`
/// after the comments.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RecordedRsqrt {
    /// Results for the top 12 mantissa bits of `[1, 4)`.
    Table(RsqrtTable),
    /// A correctly rounded `1 / sqrt(x)` ([`ExactRsqrt`]), checked on every input of
    /// `[1, 4)` when recorded.
    Exact,
}

impl RecordedRsqrt {
    /// Parses either form; errors name the line.
    pub fn parse(text: &str) -> Result<Self, Error> {
        let mut body = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        match (body.next(), body.next()) {
            (Some((_, l)), None) if l.trim() == "exact" => Ok(Self::Exact),
            _ => RsqrtTable::parse(text).map(Self::Table),
        }
    }

    /// Records a live instruction, and checks that the recording describes it on every
    /// input of `[1, 4)` (equal [`RsqrtSignature`]s), which a 12-bit table cannot do for
    /// an instruction whose low mantissa bits matter.
    pub fn record(live: &dyn Rsqrt) -> Result<Self, Error> {
        let sig = RsqrtSignature::of(live);
        if sig == RsqrtSignature::of(&ExactRsqrt) {
            return Ok(Self::Exact);
        }
        let table = RsqrtTable::record(live);
        let table_sig = RsqrtSignature::of(&table);
        if table_sig != sig {
            return Err(Error::BadRecording {
                line: 0,
                why: format!(
                    "the instruction ({sig}) depends on more than the top 12 mantissa bits \
                     (a 12-bit table gives {table_sig}) and is not an exact 1/sqrt"
                ),
            });
        }
        Ok(Self::Table(table))
    }

    /// The recording in the fixture format, under a `#` line per entry of `header`.
    pub fn to_text(&self, header: &[&str]) -> String {
        match self {
            Self::Table(t) => {
                let mut h = header.to_vec();
                h.push(
                    "Inputs: exponent 127 and 128 (x in [1,4)), top 12 mantissa bits swept, low 11 bits zero.",
                );
                t.to_text(&h)
            }
            Self::Exact => {
                let mut s: String = header.iter().map(|h| format!("# {h}\n")).collect();
                s.push_str("# A correctly rounded 1/sqrt(x) on every input of [1, 4).\nexact\n");
                s
            }
        }
    }
}

impl Rsqrt for RecordedRsqrt {
    fn rsqrt4(&self, x: [f32; 4]) -> [f32; 4] {
        match self {
            Self::Table(t) => t.rsqrt4(x),
            Self::Exact => ExactRsqrt.rsqrt4(x),
        }
    }
}

/// A CPU family's `rsqrtps`, named by its value at 1.0 and an FNV-1a hash of its results
/// over every input in `[1, 4)` (2^24 inputs), which determine it for all normal inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RsqrtSignature {
    /// `rsqrtps(1.0)`'s bits.
    pub one: u32,
    /// FNV-1a (64-bit) of the result bits for every input in `[1, 4)`, in order.
    pub hash: u64,
}

impl RsqrtSignature {
    /// The signature of an instruction (about 2^22 calls of [`Rsqrt::rsqrt4`]).
    pub fn of(rsqrt: &dyn Rsqrt) -> Self {
        let mut hash = 0xcbf2_9ce4_8422_2325u64;
        let (lo, hi) = (1.0f32.to_bits(), 4.0f32.to_bits());
        for base in (lo..hi).step_by(4) {
            let r = rsqrt.rsqrt4([0, 1, 2, 3].map(|i| f32::from_bits(base + i)));
            for v in r {
                for b in v.to_bits().to_le_bytes() {
                    hash = (hash ^ b as u64).wrapping_mul(0x0100_0000_01b3);
                }
            }
        }
        Self {
            one: rsqrt.rsqrt(1.0).to_bits(),
            hash,
        }
    }

    /// The host's signature, computed once; `None` where the host has no `rsqrtps`.
    pub fn host() -> Option<Self> {
        static SIG: std::sync::OnceLock<Option<RsqrtSignature>> = std::sync::OnceLock::new();
        *SIG.get_or_init(|| HostRsqrt::detect().map(|h| Self::of(&h)))
    }

    /// Parses [`Display`](std::fmt::Display)'s form, `rsqrtps(1.0)=0x3f7ff800 fnv64=...`.
    pub fn parse(s: &str) -> Option<Self> {
        let mut one = None;
        let mut hash = None;
        for word in s.split_whitespace() {
            if let Some(v) = word.strip_prefix("rsqrtps(1.0)=0x") {
                one = u32::from_str_radix(v, 16).ok();
            } else if let Some(v) = word.strip_prefix("fnv64=") {
                hash = u64::from_str_radix(v, 16).ok();
            }
        }
        Some(Self {
            one: one?,
            hash: hash?,
        })
    }
}

impl std::fmt::Display for RsqrtSignature {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "rsqrtps(1.0)=0x{:08x} fnv64={:016x}",
            self.one, self.hash
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_round_trips_and_rejects_bad_recordings() {
        let exact = RsqrtTable::record(&ExactRsqrt);
        let text = exact.to_text(&["test"]);
        assert_eq!(text.lines().count(), 1 + TABLE_LEN);
        assert_eq!(RsqrtTable::parse(&text).unwrap(), exact);
        // A missing line, a duplicated one, an input outside [1, 4) and a malformed word.
        let lines: Vec<&str> = text.lines().collect();
        let missing = lines[..lines.len() - 1].join("\n");
        assert!(matches!(
            RsqrtTable::parse(&missing),
            Err(Error::BadRecording { why, .. }) if why == "1 of 8192 inputs missing"
        ));
        let dup = format!("{text}{}\n", lines[1]);
        assert!(matches!(
            RsqrtTable::parse(&dup),
            Err(Error::BadRecording { line: 8194, .. })
        ));
        for bad in [
            "40800000 3f000000",
            "3f800001 3f800000",
            "3f80000 zz",
            "1 2 3",
        ] {
            let err = RsqrtTable::parse(&format!("# h\n{bad}\n")).unwrap_err();
            assert!(
                matches!(err, Error::BadRecording { line: 2, .. }),
                "{bad}: {err}"
            );
        }
    }

    #[test]
    fn table_scales_by_powers_of_four() {
        let t = RsqrtTable::record(&ExactRsqrt);
        for (x, want) in [
            (1.0f32, 1.0f32),
            (4.0, 0.5),
            (0.25, 2.0),
            (16.0, 0.25),
            (2.0, 1.0 / 2.0f32.sqrt()),
        ] {
            assert_eq!(t.rsqrt(x), want, "{x}");
        }
        assert_eq!(t.rsqrt(0.0), f32::INFINITY);
        assert_eq!(t.rsqrt(-0.0), f32::NEG_INFINITY);
        assert_eq!(t.rsqrt(f32::INFINITY), 0.0);
        assert!(t.rsqrt(-1.0).is_nan() && t.rsqrt(f32::NAN).is_nan());
        // Between recorded inputs, the recorded value of the 12-bit bucket.
        assert_eq!(t.rsqrt(f32::from_bits(0x3f80_07ff)), 1.0);
    }

    #[test]
    fn recorded_forms_parse_and_record() {
        assert_eq!(
            RecordedRsqrt::parse("# c\nexact\n").unwrap(),
            RecordedRsqrt::Exact
        );
        assert_eq!(
            RecordedRsqrt::record(&ExactRsqrt).unwrap(),
            RecordedRsqrt::Exact
        );
        let exact_text = RecordedRsqrt::Exact.to_text(&["h"]);
        assert_eq!(
            RecordedRsqrt::parse(&exact_text).unwrap(),
            RecordedRsqrt::Exact
        );
        // A table-describable instruction (one that is constant per 12-bit bucket).
        let bucketed = RsqrtTable::record(&ExactRsqrt);
        let rec = RecordedRsqrt::record(&bucketed).unwrap();
        assert_eq!(rec, RecordedRsqrt::Table(bucketed.clone()));
        assert_eq!(RecordedRsqrt::parse(&rec.to_text(&[])).unwrap(), rec);
        // Neither: exact except one input below the 12-bit resolution.
        struct Odd;
        impl Rsqrt for Odd {
            fn rsqrt4(&self, x: [f32; 4]) -> [f32; 4] {
                x.map(|v| {
                    if v.to_bits() == 0x3f80_0001 {
                        0.5
                    } else {
                        1.0 / v.sqrt()
                    }
                })
            }
        }
        assert!(matches!(
            RecordedRsqrt::record(&Odd),
            Err(Error::BadRecording { .. })
        ));
        assert!(RecordedRsqrt::parse("exact\nexact\n").is_err());
    }

    #[test]
    fn signature_parses_what_it_prints() {
        let s = RsqrtSignature {
            one: 0x3f7f_f800,
            hash: 0x0123_4567_89ab_cdef,
        };
        assert_eq!(
            s.to_string(),
            "rsqrtps(1.0)=0x3f7ff800 fnv64=0123456789abcdef"
        );
        assert_eq!(RsqrtSignature::parse(&s.to_string()), Some(s));
        assert_eq!(RsqrtSignature::parse("rsqrtps(1.0)=0x3f7ff800"), None);
    }

    /// On this host: the 128- and 256-bit forms agree, the instruction depends only on
    /// the top 12 mantissa bits and the exponent's parity, and scaling by 4 halves it,
    /// so a 12-bit table recorded here reproduces it on every normal input.
    #[test]
    fn host_rsqrt_is_what_a_recorded_table_can_describe() {
        let Some(host) = HostRsqrt::detect() else {
            eprintln!("host has no rsqrtps: nothing to check");
            return;
        };
        let sse = HostRsqrt::with_width(RsqrtWidth::Sse128).unwrap();
        let table = RsqrtTable::record(&sse);
        let (lo, hi) = (1.0f32.to_bits(), 4.0f32.to_bits());
        let mut widths_differ = 0;
        let mut table_differs = 0;
        for base in (lo..hi).step_by(8) {
            let x: [f32; 8] = std::array::from_fn(|i| f32::from_bits(base + i as u32));
            let a = host.rsqrt8(x);
            let b = sse.rsqrt8(x);
            widths_differ += a.iter().zip(&b).filter(|(a, b)| a != b).count();
            for (i, v) in x.iter().enumerate() {
                table_differs += (table.rsqrt(*v) != b[i]) as usize;
            }
        }
        // Other binades, by powers of four either way.
        let mut scaled_differs = 0;
        for e in [-120i32, -60, -2, 2, 40, 120] {
            for i in (0..(1u32 << 24)).step_by(97) {
                let x = f32::from_bits(lo + i) * 2f32.powi(e);
                scaled_differs += (sse.rsqrt(x) != table.rsqrt(x)) as usize;
            }
        }
        assert_eq!(
            (widths_differ, table_differs, scaled_differs),
            (0, 0, 0),
            "host {:?}",
            host.width()
        );
    }
}
