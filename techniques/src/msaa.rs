//! The multisampled target and its resolve, on both backends.
//!
//! On Vulkan, [`add_pass`] declares a pass that draws into transient `samples`x colour
//! and depth attachments and resolves the colour into a single-sample image at the end
//! of the pass (dynamic rendering's resolve attachment: no separate resolve pass, and
//! the graph aliases the transients with other passes' memory). At 1x it draws straight
//! into the target with a transient depth buffer.
//!
//! On the reference, [`soft_target`] is the same multisampled target and
//! [`resolve_srgb`] resolves it the way lavapipe resolves an `_SRGB` format: each
//! sample decoded to linear, averaged as floats, encoded back.
//!
//! Sample counts are checked here, once, with an error that names the count and what
//! each backend supports: Vulkan 1, 2, 4, 8 (what the device reports is checked by the
//! pipeline), the reference 1 and 4 (lavapipe's standard 4x pattern).

use anyhow::{anyhow, Result};
use engine::executor::Graph;
use engine::graph::{ClearValue, ImageDesc, ImageHandle, SubresourceRange};
use engine::renderer::Pass;
use engine::vk;

/// The depth format of a scene pass unless told otherwise: 32-bit float depth, the
/// format both backends store exactly (the reference writes the same floats).
pub const DEFAULT_DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// Where a scene pass draws: `image` (mip 0, and only array layer `layer` when given:
/// one cube face), `format`, `extent`, with `samples` per pixel.
#[derive(Debug, Clone, Copy)]
pub struct Target {
    /// The single-sample image drawn (or resolved) into.
    pub image: ImageHandle,
    /// One array layer (a cube face), or every layer.
    pub layer: Option<u32>,
    /// Its format.
    pub format: vk::Format,
    /// Its size.
    pub extent: vk::Extent2D,
    /// Samples per pixel (1: no resolve).
    pub samples: u32,
    /// The pass's (transient) depth buffer's format; [`DEFAULT_DEPTH_FORMAT`] unless told
    /// otherwise. The pipelines drawing in the pass must be built for it.
    pub depth_format: vk::Format,
}

impl Target {
    /// All of `image` (`format`, `extent`) with `samples` per pixel and a
    /// [`DEFAULT_DEPTH_FORMAT`] depth buffer.
    pub fn new(image: ImageHandle, format: vk::Format, extent: vk::Extent2D, samples: u32) -> Self {
        Target {
            image,
            layer: None,
            format,
            extent,
            samples,
            depth_format: DEFAULT_DEPTH_FORMAT,
        }
    }
}

/// The Vulkan sample count for `samples` per pixel (1, 2, 4 or 8).
pub fn sample_count(samples: u32) -> Result<vk::SampleCountFlags> {
    match samples {
        1 | 2 | 4 | 8 => Ok(vk::SampleCountFlags::from_raw(samples)),
        _ => Err(anyhow!(
            "{samples} samples per pixel: a scene pass takes 1, 2, 4 or 8"
        )),
    }
}

/// The reference rasteriser's sample count for `samples` per pixel (1 or 4).
pub fn soft_samples(samples: u32) -> Result<reference::Samples> {
    match samples {
        1 => Ok(reference::Samples::X1),
        4 => Ok(reference::Samples::X4),
        _ => Err(anyhow!(
            "{samples} samples per pixel: the reference rasteriser models 1 and 4 \
             (lavapipe's standard 4x pattern)"
        )),
    }
}

/// Declares the pass `name` drawing into `at` with an `at.depth_format` depth buffer,
/// both cleared (colour to `clear`, depth to 1): at 1x straight into `at.image`; above,
/// into transient multisampled attachments resolved into `at.image` when the pass ends.
/// Returns the pass (declare its reads, then `render`) and `at.image`'s new version.
pub fn add_pass<'g, 'a>(
    graph: &'g mut Graph<'a>,
    name: &str,
    at: &Target,
    clear: [f32; 4],
) -> Result<(Pass<'g, 'a>, ImageHandle)> {
    let depth_format = at.depth_format;
    let samples = at.samples;
    let count = sample_count(samples).map_err(|e| anyhow!("pass `{name}`: {e}"))?;
    if samples > 1 && at.layer.is_some() {
        return Err(anyhow!(
            "pass `{name}`: multisampled passes resolve into a whole image, not one layer"
        ));
    }
    let desc = |f| ImageDesc {
        samples: count,
        ..ImageDesc::new(f, at.extent.width, at.extent.height)
    };
    let depth = graph.create_image(&format!("{name} depth {samples}x"), desc(depth_format));
    let color = (samples > 1)
        .then(|| graph.create_image(&format!("{name} colour {samples}x"), desc(at.format)));
    let mut pass = graph.add_pass(name);
    let clear = Some(ClearValue::Color(clear));
    let out = match color {
        None => {
            let range = at
                .layer
                .map_or(SubresourceRange::mip(0), |l| SubresourceRange::single(0, l));
            pass.color_attachment_range(at.image, range, clear)?
        }
        Some(color) => {
            let c = pass.color_attachment(color, clear)?;
            pass.resolve(c, at.image)?
        }
    };
    pass.depth_attachment(depth, Some(ClearValue::depth(1.0)))?;
    Ok((pass, out))
}

/// The reference's depth format for a scene pass's `format` (D16, D24 or D32 float).
pub fn soft_depth_format(format: vk::Format) -> Result<reference::DepthFormat> {
    match format {
        vk::Format::D32_SFLOAT => Ok(reference::DepthFormat::D32Float),
        vk::Format::X8_D24_UNORM_PACK32 => Ok(reference::DepthFormat::D24Unorm),
        vk::Format::D16_UNORM => Ok(reference::DepthFormat::D16Unorm),
        _ => Err(anyhow!(
            "depth format {format:?}: the reference rasteriser models D16_UNORM, \
             X8_D24_UNORM_PACK32 and D32_SFLOAT"
        )),
    }
}

/// A reference target with the scene pass's default formats (`R8G8B8A8_SRGB` colour,
/// `D32` depth), `samples` per pixel, cleared to `clear` (linear) and depth 1.
pub fn soft_target(
    width: u32,
    height: u32,
    samples: u32,
    clear: [f32; 4],
) -> Result<reference::Target> {
    soft_target_with(width, height, samples, DEFAULT_DEPTH_FORMAT, clear)
}

/// [`soft_target`] with a `depth_format` depth buffer (see [`soft_depth_format`]).
pub fn soft_target_with(
    width: u32,
    height: u32,
    samples: u32,
    depth_format: vk::Format,
    clear: [f32; 4],
) -> Result<reference::Target> {
    let (s, d) = (soft_samples(samples)?, soft_depth_format(depth_format)?);
    let mut t = reference::Target::with_depth_format(width, height, s, d)?;
    t.clear_color(clear_bytes(clear));
    t.clear_depth(1.0);
    Ok(t)
}

/// The bytes an `R8G8B8A8_SRGB` clear to linear `c` stores.
pub fn clear_bytes(c: [f32; 4]) -> [u8; 4] {
    // lavapipe packs clear colours on the CPU (util_format), correctly rounded, not with
    // the shader's store approximation.
    let e = |x: f32| (crate::srgb::encode(x) * 255.0).round() as u8;
    [
        e(c[0]),
        e(c[1]),
        e(c[2]),
        (c[3].clamp(0.0, 1.0) * 255.0).round() as u8,
    ]
}

/// The resolved image of a reference target holding `R8G8B8A8_SRGB` samples, as
/// lavapipe resolves that format: each sample's colour decoded to linear, the four
/// averaged as floats (sum times 0.25), encoded back to sRGB; alpha (linear) as for
/// UNORM. Single-sample targets are returned as stored.
pub fn resolve_srgb(target: &reference::Target) -> Vec<u8> {
    if target.samples() == reference::Samples::X1 {
        return target.resolve().into_iter().flatten().collect();
    }
    let decode: Vec<f32> = (0..=255u8).map(crate::srgb::fetch).collect();
    let resolved = target.resolve_with(|s| {
        // Summed in sample order, as lavapipe's resolve adds them.
        let sum = |c: usize| {
            ((decode[s[0][c] as usize] + decode[s[1][c] as usize]) + decode[s[2][c] as usize])
                + decode[s[3][c] as usize]
        };
        let mut out = crate::srgb::store4([sum(0) * 0.25, sum(1) * 0.25, sum(2) * 0.25, 0.0]);
        let a = |k: usize| s[k][3] as f32 / 255.0;
        out[3] = reference::color::float_to_unorm8((((a(0) + a(1)) + a(2)) + a(3)) * 0.25);
        out
    });
    resolved.into_iter().flatten().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_counts_are_checked_per_backend() {
        assert_eq!(sample_count(4).unwrap(), vk::SampleCountFlags::TYPE_4);
        let e = sample_count(3).unwrap_err().to_string();
        assert!(e.contains("3 samples per pixel"), "{e}");
        assert_eq!(soft_samples(1).unwrap(), reference::Samples::X1);
        let e = soft_target(4, 4, 2, [0.0; 4]).unwrap_err().to_string();
        assert!(
            e.contains("2 samples per pixel") && e.contains("1 and 4"),
            "{e}"
        );
    }
}
