//! Environment cube maps captured from a point in the scene: six 90-degree scene passes,
//! one per face, in the cube-face convention of [`crate::shadow`] (so a face image is
//! what a cube lookup reads, texel for texel; front faces wind clockwise in these
//! passes). On Vulkan the faces are layers of one graph image that later passes sample
//! ([`CubeCapture::add_passes`]); on the reference they become a
//! [`SkyCube`] ([`CubeCapture::render_soft`]).

use crate::phong::{
    self, Effects, FrameData, PhongInputs, PhongPass, PhongReads, ScenePassTarget, View,
};
use crate::shadow::{cube_face_matrix, FACE_NAMES};
use crate::sky::twin::SkyCube;
use anyhow::Result;
use engine::commands::RenderCommands;
use engine::descriptors::Sampler;
use engine::executor::Graph;
use engine::glam::{Mat4, Vec3};
use engine::graph::ImageDesc;
use engine::graph::{BufferHandle, ImageHandle};
use engine::renderer::Pass;
use engine::scene::{Filter, SamplerDesc, Wrap};
use engine::{vk, Context};

/// How a captured cube is read back by the Phong pass's `FX_ENV`: NEAREST, clamped,
/// level 0 only. That texel choice is what the reference reproduces exactly
/// (`reference::texture::cube_texel_nearest_lavapipe`); filtering would not be.
pub const ENV_SAMPLER: SamplerDesc = SamplerDesc {
    mag: Filter::Nearest,
    min: Filter::Nearest,
    mipmap: None,
    wrap_u: Wrap::ClampToEdge,
    wrap_v: Wrap::ClampToEdge,
};

/// [`ENV_SAMPLER`] on the device.
pub fn env_sampler(ctx: &Context) -> Result<Sampler> {
    Ok(engine::scene::gpu::create_sampler(ctx, &ENV_SAMPLER)?)
}

/// The Phong pipelines a capture draws its faces with: single-sample, `effects`, and
/// clockwise front faces, since the face projections mirror the image.
pub fn phong_pass(ctx: &Context, format: vk::Format, effects: Effects) -> Result<PhongPass> {
    PhongPass::with_effects(ctx, format, &[1], effects, vk::FrontFace::CLOCKWISE)
}

/// Where and how a cube map is captured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CubeCapture {
    /// Face size in texels.
    pub size: u32,
    /// Where the faces are seen from (a reflector's centre).
    pub centre: Vec3,
    /// Near plane of the faces' projections (default 0.05).
    pub near: f32,
    /// Far plane (default 60).
    pub far: f32,
    /// Colour format of the cube image (default [`phong::COLOR_FORMAT`]).
    pub format: vk::Format,
    /// What each face is cleared to first (default transparent black).
    pub clear: [f32; 4],
}

impl CubeCapture {
    /// `size`² faces seen from `centre`, with the defaults above.
    pub fn new(size: u32, centre: Vec3) -> CubeCapture {
        CubeCapture {
            size,
            centre,
            near: 0.05,
            far: 60.0,
            format: phong::COLOR_FORMAT,
            clear: [0.0; 4],
        }
    }

    /// The camera of face `face` (0..6: +X, -X, +Y, -Y, +Z, -Z).
    pub fn face_view(&self, face: usize) -> View {
        View {
            view: Mat4::IDENTITY,
            proj: cube_face_matrix(face, self.centre, self.near, self.far),
            eye: self.centre,
        }
    }

    /// Adds the capture to `graph`: a cube image `environment map` and, per face, a
    /// frame block pass `env <face> block` holding `frame(face view)` and a scene pass
    /// `env <face>` into that layer. The face's pass declares what `declare(pass, face
    /// block)` declares (usually [`PhongPass::declare`]) and records what `draw(face)`
    /// returns with those tokens. Returns the cube image's last version, for the passes
    /// that sample it.
    pub fn add_passes<'a, R: 'a, D>(
        &self,
        graph: &mut Graph<'a>,
        frame: impl Fn(&View) -> Result<FrameData>,
        declare: impl Fn(&mut Pass<'_, 'a>, BufferHandle) -> Result<R>,
        draw: impl Fn(usize) -> D,
    ) -> Result<ImageHandle>
    where
        D: FnOnce(&mut RenderCommands<'_>, R) -> engine::Result<()> + 'a,
    {
        let mut cube =
            graph.create_image("environment map", ImageDesc::cube(self.format, self.size));
        for (face, name) in FACE_NAMES.iter().enumerate() {
            let block = phong::add_frame_block_pass(
                graph,
                &format!("env {name} block"),
                frame(&self.face_view(face))?,
            )?;
            let at = ScenePassTarget {
                image: cube,
                layer: Some(face as u32),
                format: self.format,
                extent: vk::Extent2D {
                    width: self.size,
                    height: self.size,
                },
                samples: 1,
                depth_format: phong::DEPTH_FORMAT,
            };
            cube = phong::add_scene_pass_at(
                graph,
                &format!("env {name}"),
                at,
                self.clear,
                |pass| declare(pass, block),
                draw(face),
            )?;
        }
        Ok(cube)
    }

    /// The capture on the reference: `face(face, name, view)` draws one face (clockwise
    /// front faces, into a `size`² single-sample target cleared to `clear`) and returns
    /// its resolved RGBA8 bytes; the six become one [`SkyCube`].
    pub fn render_soft(
        &self,
        mut face: impl FnMut(usize, &str, &View) -> Result<Vec<u8>>,
    ) -> Result<SkyCube> {
        let mut faces: [Vec<u8>; 6] = Default::default();
        for (f, name) in FACE_NAMES.iter().enumerate() {
            faces[f] = face(f, name, &self.face_view(f))?;
        }
        Ok(SkyCube {
            size: self.size,
            faces,
        })
    }
}

/// Captures `capture` on Vulkan in one call: six face passes drawing `drawn` of `scene`
/// (lit, no effects) with `phong` (from [`phong_pass`] with no effects). Returns the cube
/// image for [`crate::lit::LitParams::env`].
pub fn add_environment<'a>(
    graph: &mut Graph<'a>,
    scene: &'a crate::VkLitScene,
    phong: &'a PhongPass,
    capture: &CubeCapture,
    drawn: &'a [engine::scene::DrawItem],
) -> Result<ImageHandle> {
    let lit = &scene.lit;
    capture.add_passes(
        graph,
        |view| phong::frame_data(view, lit.ambient, &lit.lights),
        |pass, block| phong.declare(pass, &PhongInputs::new(block)),
        |_| {
            move |cmd: &mut RenderCommands<'_>, reads: PhongReads<'a>| {
                phong::record_scene(cmd, phong, &scene.gpu, &lit.scene, &reads, drawn, 1)
            }
        },
    )
}

/// The twin of [`add_environment`] on the reference rasteriser; `pass` is told each face's
/// name and runs its draw (for per-pass timings; `|_, f| f()` runs it as is).
pub fn environment_soft(
    scene: &crate::SoftLitScene,
    capture: &CubeCapture,
    drawn: &[engine::scene::DrawItem],
    mut pass: impl FnMut(&str, &mut dyn FnMut() -> Result<Vec<u8>>) -> Result<Vec<u8>>,
) -> Result<SkyCube> {
    capture.render_soft(|_, name, view| {
        let params = crate::lit::SoftLitParams {
            clear: capture.clear,
            front: reference::FrontFace::Clockwise,
            drawn: Some(drawn),
            ..crate::lit::SoftLitParams::new(capture.size, capture.size, 1, *view)
        };
        let none = crate::lit::SoftShadows::default();
        pass(&format!("env {name}"), &mut || {
            let t = crate::lit::draw_lit_soft(scene, &params, none)?;
            Ok(t.resolve().into_iter().flatten().collect())
        })
    })
}
