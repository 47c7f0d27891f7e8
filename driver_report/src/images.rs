//! Image results: write a device's picture and the answer beside `index.html`, with an
//! absolute-difference image and a FLIP heat map (`nv-flip`), and the statistics and
//! verdict the report shows.

use crate::model::{ImageRef, ModelCheck, ProbeResult, Stats, Verdict};
use anyhow::{anyhow, Context as _, Result};
use std::path::Path;

/// An RGBA8 picture.
#[derive(Debug, Clone, PartialEq)]
pub struct Picture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major RGBA8.
    pub rgba8: Vec<u8>,
}

impl Picture {
    /// A picture, checked for size.
    pub fn new(width: u32, height: u32, rgba8: Vec<u8>) -> Result<Picture> {
        if rgba8.len() != (width * height * 4) as usize {
            return Err(anyhow!(
                "picture of {width}x{height} has {} bytes, not {}",
                rgba8.len(),
                width * height * 4
            ));
        }
        Ok(Picture {
            width,
            height,
            rgba8,
        })
    }

    fn save(&self, path: &Path) -> Result<()> {
        image::save_buffer(
            path,
            &self.rgba8,
            self.width,
            self.height,
            image::ColorType::Rgba8,
        )
        .with_context(|| format!("writing {}", path.display()))
    }
}

/// A file name for `probe` on `device` with `suffix`: only `[a-z0-9-]`.
pub fn file_name(probe: &str, device: &str, suffix: &str) -> String {
    let clean = |s: &str| {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() {
                    c.to_ascii_lowercase()
                } else {
                    '-'
                }
            })
            .collect::<String>()
    };
    format!("{}--{}--{}.png", clean(probe), clean(device), clean(suffix))
}

/// Compares `got` (what `device` rendered) with `answer` (labelled `answer_label`: the
/// reference, or the textbook), writes the pictures, the difference (x `gain`, so one
/// step shows) and the FLIP map into `dir`, and returns the result: identical, within
/// `tolerance` steps per channel (with the tolerance stated), or different.
pub fn compare(
    dir: &Path,
    probe: &str,
    device: &str,
    got: &Picture,
    answer: &Picture,
    answer_label: &str,
    tolerance: u8,
) -> Result<ProbeResult> {
    if (got.width, got.height) != (answer.width, answer.height) {
        return Err(anyhow!(
            "{probe}: {device}'s picture is {}x{}, the answer {}x{}",
            got.width,
            got.height,
            answer.width,
            answer.height
        ));
    }
    let (w, h) = (got.width, got.height);
    let mut diff = vec![0u8; got.rgba8.len()];
    let (mut differing, mut max_diff) = (0u64, 0u8);
    for (i, (a, b)) in got.rgba8.chunks(4).zip(answer.rgba8.chunks(4)).enumerate() {
        let d: Vec<u8> = (0..4).map(|c| a[c].abs_diff(b[c])).collect();
        let m = *d.iter().max().unwrap_or(&0);
        if m > 0 {
            differing += 1;
        }
        max_diff = max_diff.max(m);
        for c in 0..3 {
            diff[4 * i + c] = d[c].max(d[3]).saturating_mul(32);
        }
        diff[4 * i + 3] = 255;
    }
    let flip = flip_map(got, answer)?;
    let mut sorted = flip.values.clone();
    sorted.sort_by(f32::total_cmp);
    let pct = |p: f64| {
        sorted
            .get(((p * sorted.len() as f64) as usize).min(sorted.len().saturating_sub(1)))
            .copied()
            .unwrap_or(0.0)
    };
    let mean = if flip.values.is_empty() {
        0.0
    } else {
        flip.values.iter().sum::<f32>() / flip.values.len() as f32
    };
    let stats = Stats {
        pixels: u64::from(w) * u64::from(h),
        differing,
        max_diff,
        flip_mean: mean,
        flip_p50: pct(0.5),
        flip_p95: pct(0.95),
        flip_p99: pct(0.99),
    };
    let files = [
        (device.to_owned(), "device", got.clone()),
        (answer_label.to_owned(), "answer", answer.clone()),
        (
            "|difference| x 32".to_owned(),
            "diff",
            Picture::new(w, h, diff)?,
        ),
        ("FLIP".to_owned(), "flip", flip.picture),
    ];
    let mut images = Vec::new();
    for (label, suffix, pic) in files {
        let file = file_name(probe, device, suffix);
        pic.save(&dir.join(&file))?;
        images.push(ImageRef { label, file });
    }
    let verdict = if differing == 0 {
        Verdict::Identical
    } else if max_diff <= tolerance {
        Verdict::WithinTolerance(format!("at most {tolerance} step(s) per channel"))
    } else {
        Verdict::Different
    };
    Ok(ProbeResult {
        device: device.to_owned(),
        verdict,
        stats: Some(stats),
        values: Vec::new(),
        images,
        explanation: None,
        model: None,
        validation: Vec::new(),
    })
}

/// Tests a hypothesis on an image probe: `model` is the reference re-run with
/// `parameters` (what the device was measured to have). Counts the pixels where `got`
/// still differs from it, against `before` (those that differed from the plain
/// reference), and writes the re-run's picture and the residual difference.
pub fn model_check(
    dir: &Path,
    probe: &str,
    device: &str,
    got: &Picture,
    before: u64,
    model: &Picture,
    parameters: Vec<(String, String)>,
) -> Result<ModelCheck> {
    if (got.width, got.height) != (model.width, model.height) {
        return Err(anyhow!(
            "{probe}: {device}'s picture is {}x{}, the re-run reference's {}x{}",
            got.width,
            got.height,
            model.width,
            model.height
        ));
    }
    let mut diff = vec![0u8; got.rgba8.len()];
    let mut residual = 0u64;
    for (i, (a, b)) in got.rgba8.chunks(4).zip(model.rgba8.chunks(4)).enumerate() {
        let m = (0..4).map(|c| a[c].abs_diff(b[c])).max().unwrap_or(0);
        residual += u64::from(m > 0);
        diff[4 * i..4 * i + 3].fill(m.saturating_mul(32));
        diff[4 * i + 3] = 255;
    }
    let label = parameters
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ");
    let files = [
        (
            format!("reference re-run ({label})"),
            "model",
            model.clone(),
        ),
        (
            "|device - re-run| x 32".to_owned(),
            "model-diff",
            Picture::new(got.width, got.height, diff)?,
        ),
    ];
    let mut images = Vec::new();
    for (label, suffix, pic) in files {
        let file = file_name(probe, device, suffix);
        pic.save(&dir.join(&file))?;
        images.push(ImageRef { label, file });
    }
    Ok(ModelCheck {
        parameters,
        unit: "pixels".into(),
        before,
        residual,
        images,
    })
}

struct Flip {
    values: Vec<f32>,
    picture: Picture,
}

/// FLIP between two pictures (alpha ignored), with its magma heat map.
fn flip_map(a: &Picture, b: &Picture) -> Result<Flip> {
    let rgb =
        |p: &Picture| -> Vec<u8> { p.rgba8.chunks(4).flat_map(|c| [c[0], c[1], c[2]]).collect() };
    let (w, h) = (a.width, a.height);
    let ra = nv_flip::FlipImageRgb8::with_data(w, h, &rgb(a));
    let rb = nv_flip::FlipImageRgb8::with_data(w, h, &rgb(b));
    let err = nv_flip::flip(ra, rb, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let values = err.to_vec();
    let heat = err.apply_color_lut(&nv_flip::magma_lut());
    let rgba8 = heat
        .to_vec()
        .chunks(3)
        .flat_map(|c| [c[0], c[1], c[2], 255])
        .collect();
    Ok(Flip {
        values,
        picture: Picture::new(w, h, rgba8)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_differing_pixel_is_counted_and_judged() {
        let dir = std::env::temp_dir().join("driver_report_images_test");
        std::fs::create_dir_all(&dir).unwrap();
        let a = Picture::new(4, 2, vec![100; 32]).unwrap();
        let mut b = a.clone();
        b.rgba8[5] = 103;
        let same = compare(&dir, "t", "dev", &a, &a, "reference", 0).unwrap();
        assert_eq!(same.verdict, Verdict::Identical);
        let within = compare(&dir, "t", "dev", &b, &a, "reference", 3).unwrap();
        assert!(matches!(within.verdict, Verdict::WithinTolerance(_)));
        let s = within.stats.unwrap();
        assert_eq!((s.pixels, s.differing, s.max_diff), (8, 1, 3));
        let strict = compare(&dir, "t", "dev", &b, &a, "reference", 2).unwrap();
        assert_eq!(strict.verdict, Verdict::Different);
        assert_eq!(strict.images.len(), 4);
        for i in &strict.images {
            assert!(dir.join(&i.file).exists(), "{}", i.file);
        }
    }
}
