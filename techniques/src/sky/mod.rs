//! A procedural sky as six cube-map faces, generated at start-up (see
//! samples/skybox/README.md): for every texel of every face, the direction it stands for
//! (the inverse of the Vulkan specification's cube face selection), then a colour from
//! that direction: a gradient from the horizon up to the zenith, a sun disc with a glow,
//! and a darker ground below the horizon.
//!
//! Faces are array layers 0..5 = +X, -X, +Y, -Y, +Z, -Z, each RGBA8 with its first row
//! at t = 0, exactly what `engine::scene::gpu::upload_cube` expects. Faces authored for
//! other conventions (OpenGL-era sky boxes with a flipped t, or files that swap +-Z)
//! must be flipped or swapped when loaded, before this point, never in the shader.

use engine::glam::Vec3;

pub mod twin;

/// The direction (not normalised; its major coordinate is +-1) that face `face` of a cube
/// map shows at face coordinates (`s`, `t`) in [0, 1] (t = 0 at the face image's first
/// row). Inverts the specification's table: with sc = 2s - 1, tc = 2t - 1,
/// +X: (1, -tc, -sc); -X: (-1, -tc, sc); +Y: (sc, 1, tc); -Y: (sc, -1, -tc);
/// +Z: (sc, -tc, 1); -Z: (-sc, -tc, -1).
pub fn face_direction(face: usize, s: f32, t: f32) -> Vec3 {
    let (sc, tc) = (2.0 * s - 1.0, 2.0 * t - 1.0);
    match face {
        0 => Vec3::new(1.0, -tc, -sc),
        1 => Vec3::new(-1.0, -tc, sc),
        2 => Vec3::new(sc, 1.0, tc),
        3 => Vec3::new(sc, -1.0, -tc),
        4 => Vec3::new(sc, -tc, 1.0),
        _ => Vec3::new(-sc, -tc, -1.0),
    }
}

/// Builds six `size` x `size` RGBA8 faces from `color` (a direction, normalised, to
/// RGBA8), sampling each texel at its centre.
pub fn faces_from(size: u32, color: impl Fn(Vec3) -> [u8; 4]) -> [Vec<u8>; 6] {
    std::array::from_fn(|face| {
        let mut out = Vec::with_capacity(4 * size as usize * size as usize);
        for j in 0..size {
            for i in 0..size {
                let s = (i as f32 + 0.5) / size as f32;
                let t = (j as f32 + 0.5) / size as f32;
                out.extend_from_slice(&color(face_direction(face, s, t).normalize()));
            }
        }
        out
    })
}

/// Where the sun is: toward -Z (the default view's direction) and 10 degrees up.
pub fn sun_direction() -> Vec3 {
    let e = 10f32.to_radians();
    Vec3::new(0.25 * e.cos(), e.sin(), -e.cos()).normalize()
}

/// The sky's linear colour in direction `d` (unit length).
pub fn sky_color(d: Vec3) -> Vec3 {
    let zenith = Vec3::new(0.05, 0.16, 0.45);
    let horizon = Vec3::new(0.62, 0.72, 0.85);
    let ground_near = Vec3::new(0.20, 0.17, 0.13);
    let ground_far = Vec3::new(0.05, 0.045, 0.04);
    let y = d.y;
    let base = if y >= 0.0 {
        horizon.lerp(zenith, y.powf(0.45))
    } else {
        ground_near.lerp(ground_far, (-y).powf(0.35))
    };
    let sun = sun_direction();
    let c = d.dot(sun).clamp(-1.0, 1.0);
    let angle = c.acos();
    let disc_radius = 2.5f32.to_radians();
    if angle < disc_radius && y > -0.01 {
        return Vec3::new(1.0, 0.96, 0.85);
    }
    // A glow around the sun, stronger near the horizon.
    let glow = (-angle * 6.0).exp() * 0.6 + (-angle * 1.5).exp() * 0.15;
    let glow = if y < 0.0 { glow * 0.3 } else { glow };
    (base + Vec3::new(1.0, 0.75, 0.45) * glow).min(Vec3::ONE)
}

/// Linear to sRGB bytes, correctly rounded, alpha 255.
fn srgb8(c: Vec3) -> [u8; 4] {
    let e = |x: f32| (crate::srgb::encode(x.clamp(0.0, 1.0)) * 255.0).round() as u8;
    [e(c.x), e(c.y), e(c.z), 255]
}

/// The procedural sky's six faces (`R8G8B8A8_SRGB` bytes), `size` texels square.
pub fn sky_faces(size: u32) -> [Vec<u8>; 6] {
    faces_from(size, |d| srgb8(sky_color(d)))
}

/// The colours of [`six_colour_faces`], in face order +X, -X, +Y, -Y, +Z, -Z: red, cyan,
/// green, magenta, blue, yellow (a face and its opposite are complementary).
pub const SIX_COLOURS: [[u8; 4]; 6] = [
    [230, 30, 30, 255],
    [30, 230, 230, 255],
    [30, 230, 30, 255],
    [230, 30, 230, 255],
    [30, 30, 230, 255],
    [230, 230, 30, 255],
];

/// Six flat faces of six distinct colours ([`SIX_COLOURS`]), for orientation tests: a
/// view along an axis must see that face's colour.
pub fn six_colour_faces(size: u32) -> [Vec<u8>; 6] {
    std::array::from_fn(|f| SIX_COLOURS[f].repeat(size as usize * size as usize))
}

/// The sky pass on Vulkan: one pipeline per sample count drawing a fullscreen triangle
/// that looks the cube map up along each pixel's view direction (`techniques/shaders/skybox.*`),
/// inside a scene pass before the objects (its depth attachment, no test, no writes).
pub struct SkyPass {
    depth_format: engine::vk::Format,
    pipelines: std::collections::HashMap<u32, engine::pipeline::Pipeline>,
    cube: engine::resources::Image,
    sampler: engine::descriptors::Sampler,
}

impl SkyPass {
    /// Uploads the `size`² `faces` (sRGB) as a cube map and builds the pipelines for
    /// `format` targets with each of `samples`.
    pub fn new(
        ctx: &engine::Context,
        format: engine::vk::Format,
        samples: &[u32],
        size: u32,
        faces: &[Vec<u8>; 6],
    ) -> anyhow::Result<SkyPass> {
        let formats = (format, crate::phong::DEPTH_FORMAT);
        Self::with_formats(ctx, formats, samples, size, faces)
    }

    /// [`SkyPass::new`] for passes with `(colour, depth)` formats.
    pub fn with_formats(
        ctx: &engine::Context,
        (format, depth_format): (engine::vk::Format, engine::vk::Format),
        samples: &[u32],
        size: u32,
        faces: &[Vec<u8>; 6],
    ) -> anyhow::Result<SkyPass> {
        use engine::descriptors::Sampler;
        use engine::pipeline::{GraphicsPipelineDesc, Pipeline};
        use engine::vk;
        let faces = [0, 1, 2, 3, 4, 5].map(|i| faces[i].as_slice());
        let cube = engine::scene::gpu::upload_cube(
            ctx,
            "sky cube",
            size,
            faces,
            vk::Format::R8G8B8A8_SRGB,
        )?;
        // NEAREST: lavapipe's texel choice is reproduced exactly by the twin; cube
        // sampling clamps to the face edge whatever the address mode says.
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::NEAREST)
            .min_filter(vk::Filter::NEAREST)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .max_lod(0.0);
        let sampler = Sampler::with_info(ctx, "sky sampler", &info)?;
        let vs = crate::shaders::SKYBOX_VERT.words();
        let fs = crate::shaders::SKYBOX_FRAG.words();
        let mut pipelines = std::collections::HashMap::new();
        for &s in samples {
            let name = format!("skybox {s}x");
            // The layout (set 0: the cube; the push block) comes from the shaders.
            let mut d = GraphicsPipelineDesc::reflected(&name, &vs, Some(&fs), format);
            d.depth_format = Some(depth_format);
            d.depth = None;
            d.samples = vk::SampleCountFlags::from_raw(s);
            pipelines.insert(s, Pipeline::graphics(ctx, &d)?);
        }
        Ok(SkyPass {
            depth_format,
            pipelines,
            cube,
            sampler,
        })
    }

    /// The depth format of the passes it draws in.
    pub fn depth_format(&self) -> engine::vk::Format {
        self.depth_format
    }

    /// The sky's cube map and its NEAREST sampler, for passes that reflect the same sky
    /// (mirrors, environment reflections).
    pub fn cube(&self) -> (&engine::resources::Image, &engine::descriptors::Sampler) {
        (&self.cube, &self.sampler)
    }

    /// Records the sky (every pixel) with the pipeline for `samples`.
    pub fn record(
        &self,
        cmd: &mut engine::commands::RenderCommands<'_>,
        samples: u32,
        push: &crate::sky::twin::SkyPush,
    ) -> engine::Result<()> {
        let p = self.pipelines.get(&samples).ok_or_else(|| {
            engine::EngineError::InvalidArgument(format!("no sky pipeline for {samples} samples"))
        })?;
        cmd.bind_graphics_pipeline(p);
        // Checked against what the shaders declare (engine::binding).
        let cube = engine::binding::ShaderBind::Texture(0, &self.cube, &self.sampler);
        cmd.bind_set(p, 0, &[cube])?;
        cmd.push_constants(p, engine::vk::ShaderStageFlags::FRAGMENT, 0, push)?;
        cmd.draw(3, 1, 0, 0);
        Ok(())
    }
}

/// The sky's push constants for `view` on a `width` x `height` target: the inverse of
/// projection times the view's rotation alone (so the sky stays put however far the
/// camera moves).
pub fn sky_push(view: &crate::view::View, width: u32, height: u32) -> crate::sky::twin::SkyPush {
    use engine::glam::{Mat3, Mat4};
    let rotation = Mat4::from_mat3(Mat3::from_mat4(view.view));
    push_for(view.proj * rotation, width, height)
}

/// The sky's push constants for face `face` of a `size`² cube map captured anywhere
/// (the face's projection without its translation, `crate::shadow::cube_face_matrix`).
pub fn face_sky_push(face: usize, size: u32) -> crate::sky::twin::SkyPush {
    push_for(
        crate::shadow::cube_face_matrix(face, Vec3::ZERO, 0.05, 50.0),
        size,
        size,
    )
}

fn push_for(
    clip_from_direction: engine::glam::Mat4,
    width: u32,
    height: u32,
) -> crate::sky::twin::SkyPush {
    crate::sky::twin::SkyPush {
        inv_view_proj: clip_from_direction.inverse().to_cols_array_2d(),
        ndc_scale: [2.0 / width as f32, 2.0 / height as f32, 0.0, 0.0],
    }
}

/// The sky on the reference rasteriser: the twin of [`SkyPass::record`].
pub fn draw_sky_soft(
    target: &mut reference::Target,
    push: crate::sky::twin::SkyPush,
    cube: &crate::sky::twin::SkyCube,
) -> anyhow::Result<()> {
    let mut pipeline =
        reference::Pipeline::new(reference::Viewport::full(target.width(), target.height()));
    pipeline.samples = target.samples();
    let vertices: Vec<reference::ClipVertex<0>> = (0..3)
        .map(|i| reference::ClipVertex::new(crate::sky::twin::vertex(i), []))
        .collect();
    let shader = crate::sky::twin::SkyShader { push, sky: cube };
    reference::draw(target, &pipeline, &vertices, None, &shader)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every texel centre's direction selects that same texel under the spec's table.
    #[test]
    fn face_direction_inverts_the_face_selection() {
        let n = 16u32;
        for face in 0..6 {
            for j in 0..n {
                for i in 0..n {
                    let s = (i as f32 + 0.5) / n as f32;
                    let t = (j as f32 + 0.5) / n as f32;
                    let d = face_direction(face, s, t);
                    let (f, x, y) = reference::texture::cube_texel_nearest_lavapipe(d.into(), n);
                    assert_eq!((f, x, y), (face, i, j));
                }
            }
        }
    }
}
