//! Shadow passes on both backends: the lights' matrices (spot perspective, directional
//! orthographic fitted to the scene, the six 90-degree faces of a point light's cube),
//! the depth-only pass on Vulkan (`techniques/shaders/shadow.vert`, no fragment stage) and its twin
//! on the reference rasteriser, and the effects block the Phong pass reads them with.
//!
//! **Cube-face convention.** Face `f` of a cube map (`+X, -X, +Y, -Y, +Z, -Z`, Vulkan's
//! layer order) is sampled, per the specification's table (16.5.4, "Cube Map Face
//! Selection"), at `s = (sc / |ma| + 1) / 2`, `t = (tc / |ma| + 1) / 2` with row 0 of the
//! face image at `t = 0`. [`cube_face_matrix`] renders each face with exactly that basis:
//! clip x is `sc`, clip y is `tc` (Vulkan's clip y points down the image, as t does),
//! clip w is the major axis. So a face image is what the lookup reads, texel for texel,
//! with no flip anywhere; but the basis is mirrored (`s × t = -ma`), so front faces wind
//! clockwise in those passes.

use crate::phong::fx::{FxData, ShadowPush};
use crate::phong::VkScene;
use crate::view::SceneLight;
use anyhow::{anyhow, Context as _, Result};
use engine::descriptors::Sampler;
use engine::executor::Graph;
use engine::glam::{Mat4, Vec3, Vec4};
use engine::graph::{ClearValue, ImageHandle, SubresourceRange};
use engine::pipeline::{DepthState, GraphicsPipelineDesc, Pipeline};
use engine::scene::{Aabb, DrawItem, LightKind, Scene};
use engine::{vk, Context};
use reference::shadow::DepthTexture;

/// The default format of a shadow map ([`ShadowFormat::D16`]).
pub const SHADOW_FORMAT: vk::Format = vk::Format::D16_UNORM;
/// The reference rasteriser's name for [`SHADOW_FORMAT`].
pub const SOFT_SHADOW_FORMAT: reference::DepthFormat = reference::DepthFormat::D16Unorm;

/// The depth format of a shadow map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ShadowFormat {
    /// `D16_UNORM`, the default: 16-bit depth is plenty for the ranges the samples use
    /// (the depth bias covers its steps) and halves the memory of 32-bit float depth.
    #[default]
    D16 = 0,
    /// `D32_SFLOAT`: for long depth ranges; its bias unit is relative to each
    /// polygon's largest exponent.
    D32 = 1,
}

impl ShadowFormat {
    /// The Vulkan format.
    pub fn vk(self) -> vk::Format {
        match self {
            ShadowFormat::D16 => vk::Format::D16_UNORM,
            ShadowFormat::D32 => vk::Format::D32_SFLOAT,
        }
    }

    /// The reference rasteriser's format.
    pub fn soft(self) -> reference::DepthFormat {
        match self {
            ShadowFormat::D16 => reference::DepthFormat::D16Unorm,
            ShadowFormat::D32 => reference::DepthFormat::D32Float,
        }
    }
}

/// How the comparison sampler reads a 2D shadow map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ShadowFilter {
    /// One comparison per tap.
    Nearest,
    /// 2x2 comparisons per tap, bilinearly weighted (hardware PCF); the default.
    #[default]
    Linear,
}

/// A 2D shadow map (spot or directional light): what to render and how the lit pass reads
/// it. The defaults are what the samples and their gallery images use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadowParams {
    /// The light casting it (index into the scene's lights). Default 0.
    pub light: usize,
    /// Texels along its side. Default 2048.
    pub size: u32,
    /// Depth format. Default [`ShadowFormat::D16`].
    pub format: ShadowFormat,
    /// Depth bias of the pass. Default [`Bias::DEFAULT`].
    pub bias: Bias,
    /// PCF radius r: (2r+1)² taps one texel apart. Default 1 (3x3).
    pub pcf_radius: u32,
    /// The comparison sampler's filter. Default [`ShadowFilter::Linear`].
    pub filter: ShadowFilter,
}

impl Default for ShadowParams {
    fn default() -> Self {
        ShadowParams {
            light: 0,
            size: 2048,
            format: ShadowFormat::D16,
            bias: Bias::DEFAULT,
            pcf_radius: 1,
            filter: ShadowFilter::Linear,
        }
    }
}

/// A point light's cube shadow map. Sampled NEAREST (the twin models that lookup).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CubeShadowParams {
    /// The point light casting it (index into the scene's lights). Default 0.
    pub light: usize,
    /// Texels along each face's side. Default 1024.
    pub size: u32,
    /// Depth format. Default [`ShadowFormat::D16`].
    pub format: ShadowFormat,
    /// Depth bias of the six passes. Default [`Bias::DEFAULT`].
    pub bias: Bias,
    /// The faces' near plane. Default 0.05.
    pub near: f32,
    /// The faces' far plane; `None` (the default) reaches the scene's farthest corner.
    pub far: Option<f32>,
}

impl Default for CubeShadowParams {
    fn default() -> Self {
        CubeShadowParams {
            light: 0,
            size: 1024,
            format: ShadowFormat::D16,
            bias: Bias::DEFAULT,
            near: 0.05,
            far: None,
        }
    }
}

/// A 2D shadow map rendered this frame: `map` is the graph image on Vulkan
/// ([`add_spot_shadow`]) or the depth texture on the reference ([`spot_shadow_soft`]),
/// with what the lit pass needs to read it.
#[derive(Debug, Clone)]
pub struct ShadowMap<M = ImageHandle> {
    /// The map.
    pub map: M,
    /// The light it belongs to (index into the scene's lights).
    pub light: usize,
    /// Clip from world of the light's pass.
    pub clip_from_world: Mat4,
    /// Texels along its side.
    pub size: u32,
    /// PCF radius the lit pass uses.
    pub pcf_radius: u32,
    /// The comparison sampler's filter.
    pub filter: ShadowFilter,
}

impl<M> ShadowMap<M> {
    fn with_map<N>(self, map: N) -> ShadowMap<N> {
        let ShadowMap {
            light,
            clip_from_world,
            size,
            pcf_radius,
            filter,
            ..
        } = self;
        ShadowMap {
            map,
            light,
            clip_from_world,
            size,
            pcf_radius,
            filter,
        }
    }
}

/// A cube shadow map rendered this frame ([`add_point_shadow`], [`point_shadow_soft`]).
#[derive(Debug, Clone)]
pub struct CubeShadowMap<M = ImageHandle> {
    /// The map (six faces, layer order +x, -x, +y, -y, +z, -z).
    pub map: M,
    /// The light it belongs to (index into the scene's lights).
    pub light: usize,
    /// Texels along each face's side.
    pub size: u32,
    /// The faces' near plane.
    pub near: f32,
    /// The faces' far plane.
    pub far: f32,
}

impl<M> CubeShadowMap<M> {
    fn with_map<N>(self, map: N) -> CubeShadowMap<N> {
        let CubeShadowMap {
            light,
            size,
            near,
            far,
            ..
        } = self;
        CubeShadowMap {
            map,
            light,
            size,
            near,
            far,
        }
    }
}

/// Depth bias of a shadow pass (`vkCmdSetDepthBias`): `constant` in units of the
/// format's smallest step, `slope` times the polygon's largest depth slope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bias {
    /// `depthBiasConstantFactor`.
    pub constant: f32,
    /// `depthBiasSlopeFactor`.
    pub slope: f32,
}

impl Bias {
    /// No bias (shows shadow acne).
    pub const NONE: Bias = Bias {
        constant: 0.0,
        slope: 0.0,
    };
    /// The default: 1.25 steps plus 1.75 times the slope, the least that leaves the
    /// samples' floors free of acne at 3x3 PCF on a 2048² D16 map (see
    /// samples/shadow_mapping/README.md).
    pub const DEFAULT: Bias = Bias {
        constant: 1.25,
        slope: 1.75,
    };
}

impl Default for Bias {
    fn default() -> Self {
        Bias::DEFAULT
    }
}

/// Parses `--bias CONSTANT,SLOPE` (two finite numbers) for the samples' command lines.
pub fn parse_bias(s: &str) -> Result<Bias, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|c| c.trim().parse::<f32>().map_err(|e| format!("'{c}': {e}")))
        .collect::<Result<_, _>>()?;
    match v[..] {
        [constant, slope] if constant.is_finite() && slope.is_finite() => {
            Ok(Bias { constant, slope })
        }
        _ => Err(format!("'{s}' is not CONSTANT,SLOPE (two finite numbers)")),
    }
}

/// The six faces' bases `(ma, s, t)`: major axis, the direction of +s (`sc`) and of +t
/// (`tc`), from the specification's cube face table.
pub const CUBE_FACES: [(Vec3, Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::NEG_Z, Vec3::NEG_Y),
    (Vec3::NEG_X, Vec3::Z, Vec3::NEG_Y),
    (Vec3::Y, Vec3::X, Vec3::Z),
    (Vec3::NEG_Y, Vec3::X, Vec3::NEG_Z),
    (Vec3::Z, Vec3::X, Vec3::NEG_Y),
    (Vec3::NEG_Z, Vec3::NEG_X, Vec3::NEG_Y),
];

/// Where `shadow_omni`'s point light hangs (its room's floor is at y = 0).
pub const OMNI_LIGHT: Vec3 = Vec3::new(0.0, 1.5, 0.0);
/// `shadow_omni`'s six occluders, as offsets from [`OMNI_LIGHT`]: one per axis (in face
/// order), each off the axis in its own way, so that a mirrored or rotated face moves
/// its shadow somewhere else (`samples/tests/shadow_geometry.rs`).
pub const OMNI_OCCLUDERS: [Vec3; 6] = [
    Vec3::new(1.0, 0.25, -0.3),
    Vec3::new(-1.0, -0.2, -0.35),
    Vec3::new(0.3, 0.7, 0.2),
    Vec3::new(-0.35, -0.7, 0.15),
    Vec3::new(0.25, -0.3, 1.0),
    Vec3::new(-0.3, 0.3, -1.0),
];

/// A shadow test scene of `shadow_mapping` (`--test-box`, `--test-tilted`): a 4 x 4
/// white plane at y = 0 seen from straight above by an orthographic camera over
/// [-2, 2]² (pixel centres map to world x, z exactly; image right is +x, image down is
/// +z), one axis-aligned white box above it, and one light at `light` aimed at `aim`: a
/// spot with these cones, or with `--light directional` a sun shining the same way.
/// `samples/tests/shadow_geometry.rs` predicts the shadow from these numbers by ray
/// casting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadowTestScene {
    /// The light's position (the spot's apex; for the sun, where its direction starts).
    pub light: Vec3,
    /// The point on the floor the light is aimed at.
    pub aim: Vec3,
    /// The spot's inner and outer cone half-angles (radians).
    pub cones: (f32, f32),
    /// The box's centre.
    pub box_centre: Vec3,
    /// The box's size along x, y and z.
    pub box_size: Vec3,
}

impl ShadowTestScene {
    /// The scene: a 4 x 4 white plane at y = 0 (matte: shininess 1) and the white box.
    pub fn scene(&self) -> Scene {
        use engine::scene::procedural::{self as proc, SceneBuilder};
        let mut b = SceneBuilder::new("shadow test (box above a plane)");
        let white = b.material(proc::material("white", None, None, 1.0));
        b.object(
            "plane",
            proc::quad(4.0, 4.0, [1.0, 1.0], white),
            Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2),
        );
        b.object(
            "box",
            proc::cuboid(self.box_size, [1.0, 1.0], white),
            Mat4::from_translation(self.box_centre),
        );
        b.scene
    }

    /// Its light: the spot with its cones (intensity 9: 1 on the floor 3 below), or with
    /// `sun` a directional light of 1 shining the same way.
    pub fn light(&self, sun: bool) -> SceneLight {
        if sun {
            SceneLight::aimed(
                "sun",
                LightKind::Directional,
                [1.0; 3],
                1.0,
                self.light,
                self.aim,
            )
        } else {
            let (inner_cone, outer_cone) = self.cones;
            let spot = LightKind::Spot {
                inner_cone,
                outer_cone,
            };
            SceneLight::aimed("spot", spot, [1.0; 3], 9.0, self.light, self.aim)
        }
    }
}

/// `--test-box`: a 0.6 box centred 1 above the plane's centre, the spot straight above
/// it at height 3. Symmetric about x = 0, z = 0 and x = z: a mirrored or transposed
/// shadow lookup gives the same image, so it cannot see one (`--test-tilted` can).
pub const TEST_BOX: ShadowTestScene = ShadowTestScene {
    light: Vec3::new(0.0, 3.0, 0.0),
    aim: Vec3::ZERO,
    cones: (0.75, 0.8),
    box_centre: Vec3::new(0.0, 1.0, 0.0),
    box_size: Vec3::splat(0.6),
};

/// `--test-tilted`: a 0.6 x 0.4 x 0.3 (x, y, z) box off both axes, under a spot tilted
/// 28 degrees from the vertical, from the -x, +z side: the shadow is a skewed hexagon
/// towards +x, -z with no symmetry, so a mirrored or transposed lookup moves it.
pub const TEST_TILTED: ShadowTestScene = ShadowTestScene {
    light: Vec3::new(-0.5, 3.0, 0.7),
    aim: Vec3::new(0.6, 0.0, -0.5),
    cones: (0.75, 0.8),
    box_centre: Vec3::new(0.8, 0.8, -0.4),
    box_size: Vec3::new(0.6, 0.4, 0.3),
};

/// Names of the faces, in layer order.
pub const FACE_NAMES: [&str; 6] = ["+x", "-x", "+y", "-y", "+z", "-z"];

/// Depth of a cube face's projection for a point whose major-axis distance is `w`:
/// `A + B / w`, with `[A, B]` returned here (0 at `near`, 1 at `far`).
pub fn cube_depth_params(near: f32, far: f32) -> [f32; 2] {
    let a = far / (far - near);
    [a, -near * a]
}

/// Clip from world for face `face` of a cube centred at `eye` (see the module docs for
/// the convention): a 90-degree frustum along the face's major axis.
pub fn cube_face_matrix(face: usize, eye: Vec3, near: f32, far: f32) -> Mat4 {
    let (ma, s, t) = CUBE_FACES[face % 6];
    let [a, b] = cube_depth_params(near, far);
    let row = |d: Vec3| d.extend(-d.dot(eye));
    let w = row(ma);
    // Rows of the matrix; from_cols + transpose puts them in place.
    Mat4::from_cols(row(s), row(t), w * a + Vec4::new(0.0, 0.0, 0.0, b), w).transpose()
}

/// Clip from world for a spot light: a perspective frustum along the light whose field
/// of view is the outer cone plus a margin, depth from `near` to `far`.
pub fn spot_matrix(light: &SceneLight, near: f32, far: f32) -> Result<Mat4> {
    let LightKind::Spot { outer_cone, .. } = light.light.kind else {
        return Err(anyhow!("light `{}` is not a spot light", light.light.name));
    };
    let fov = (2.0 * outer_cone * 1.1).clamp(0.1, 3.0);
    let proj = crate::view::vulkan_projection(Mat4::perspective_rh(fov, 1.0, near, far));
    Ok(proj * light.world.inverse())
}

/// Clip from world for a directional light: an orthographic box along the light that
/// holds the bounding sphere of `bounds`.
pub fn directional_matrix(light: &SceneLight, bounds: &Aabb) -> Mat4 {
    let (c, r) = if bounds.is_empty() {
        (Vec3::ZERO, 1.0)
    } else {
        (
            bounds.center(),
            ((bounds.max - bounds.min).length() * 0.5).max(1e-3),
        )
    };
    let dir = light
        .world
        .transform_vector3(Vec3::NEG_Z)
        .try_normalize()
        .unwrap_or(Vec3::NEG_Y);
    let up = if dir.cross(Vec3::Y).length() < 1e-4 {
        Vec3::Z
    } else {
        Vec3::Y
    };
    let eye = c - dir * (2.0 * r);
    let view = Mat4::look_at_rh(eye, c, up);
    let proj = crate::view::vulkan_projection(Mat4::orthographic_rh(-r, r, -r, r, r, 3.0 * r));
    proj * view
}

/// The matrix of a 2D shadow map for `light`: [`spot_matrix`] for spot lights (depth
/// range from the light to the far side of `bounds`), [`directional_matrix`] for
/// directional ones; point lights need a cube.
pub fn light_matrix(light: &SceneLight, bounds: &Aabb) -> Result<Mat4> {
    match light.light.kind {
        LightKind::Directional => Ok(directional_matrix(light, bounds)),
        LightKind::Spot { .. } => {
            let pos = light.world.w_axis.truncate();
            let far = if bounds.is_empty() {
                10.0
            } else {
                (bounds.center() - pos).length() + (bounds.max - bounds.min).length() * 0.5
            };
            spot_matrix(light, (far * 0.01).max(0.02), far * 1.05)
        }
        LightKind::Point => Err(anyhow!(
            "light `{}` is a point light: its shadow map is a cube",
            light.light.name
        )),
    }
}

/// What the effects block says about the shadow maps.
#[derive(Debug, Clone, Copy, Default)]
pub struct ShadowBlock {
    /// The light (frame index) with the 2D map, its matrix, its size and the PCF radius.
    pub map_2d: Option<(usize, Mat4, u32, u32)>,
    /// The light (frame index) with the cube map, and the faces' near and far planes.
    pub cube: Option<(usize, f32, f32)>,
}

impl ShadowBlock {
    /// The effects block ([`FxData`]) with these maps and a light-map scale of 1.
    pub fn fx_data(&self) -> FxData {
        let mut d = FxData::default();
        if let Some((light, m, size, pcf)) = self.map_2d {
            d.shadow_matrix = m.to_cols_array_2d();
            d.lights[0] = light as i32;
            d.lights[2] = pcf as i32;
            d.shadow[0] = 1.0 / size as f32;
        }
        if let Some((light, near, far)) = self.cube {
            let [a, b] = cube_depth_params(near, far);
            d.lights[1] = light as i32;
            d.shadow[1] = a;
            d.shadow[2] = b;
        }
        d
    }
}

// ---------------------------------------------------------------------------------------
// Vulkan

/// The depth-only shadow pipeline: `shadow.vert`, no fragment stage, no colour
/// attachment, no culling (both faces of closed meshes write depth: the bias handles the
/// lit side), depth bias set per pass.
pub struct ShadowPipeline {
    pipeline: Pipeline,
    format: ShadowFormat,
}

impl ShadowPipeline {
    /// Builds the pipeline for [`SHADOW_FORMAT`] maps.
    pub fn new(ctx: &Context) -> Result<ShadowPipeline> {
        Self::for_format(ctx, ShadowFormat::D16)
    }

    /// Builds the pipeline for `format` maps.
    pub fn for_format(ctx: &Context, format: ShadowFormat) -> Result<ShadowPipeline> {
        let vs = crate::shaders::SHADOW_VERT.words();
        let name = format!("shadow {format:?}");
        // The layout (the push block alone) comes from the shader.
        let mut d = GraphicsPipelineDesc::reflected(&name, &vs, None, vk::Format::UNDEFINED);
        engine::scene::gpu::set_vertex_layout(&mut d);
        // Only the position is read; the other attributes stay unbound in the shader.
        d.vertex_attributes.retain(|a| a.location == 0);
        d.depth_format = Some(format.vk());
        d.depth = Some(DepthState::default());
        d.dynamic_depth_bias = true;
        d.color_write_mask = vk::ColorComponentFlags::empty();
        Ok(ShadowPipeline {
            pipeline: Pipeline::graphics(ctx, &d)?,
            format,
        })
    }

    /// The depth format it renders.
    pub fn format(&self) -> ShadowFormat {
        self.format
    }
}

/// A comparison sampler (`LESS_OR_EQUAL`: lit where the point is no farther than the
/// stored depth) for shadow maps, NEAREST or LINEAR (2x2 hardware PCF per tap), clamped
/// to the edge (the shader treats points outside the light's frustum as lit).
pub fn shadow_sampler(ctx: &Context, name: &str, linear: bool) -> Result<Sampler> {
    let filter = if linear {
        vk::Filter::LINEAR
    } else {
        vk::Filter::NEAREST
    };
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(filter)
        .min_filter(filter)
        .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
        .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .compare_enable(true)
        .compare_op(vk::CompareOp::LESS_OR_EQUAL)
        .max_lod(0.0);
    Ok(Sampler::with_info(ctx, name, &info)?)
}

/// What one shadow pass draws.
#[derive(Clone, Copy)]
pub struct ShadowDraws<'a> {
    /// The pipeline.
    pub pipeline: &'a ShadowPipeline,
    /// The scene on the device.
    pub gpu: &'a VkScene,
    /// The scene.
    pub scene: &'a Scene,
    /// The casters.
    pub items: &'a [DrawItem],
    /// The depth bias.
    pub bias: Bias,
}

/// Declares the depth-only pass `name` drawing `draws` with `clip_from_world` into
/// `map` (`layer`: one face of a cube map; `None`: a 2D map), cleared to 1 first.
/// Returns the map's new version.
pub fn add_shadow_pass<'a>(
    graph: &mut Graph<'a>,
    name: &str,
    map: ImageHandle,
    layer: Option<u32>,
    clip_from_world: Mat4,
    draws: ShadowDraws<'a>,
) -> Result<ImageHandle> {
    let range = layer.map_or(SubresourceRange::mip(0), |l| SubresourceRange::single(0, l));
    let mut pass = graph.add_pass(name);
    let out = pass.depth_attachment_range(map, range, Some(ClearValue::depth(1.0)))?;
    pass.render(move |cmd| {
        let ShadowDraws {
            pipeline,
            gpu,
            scene,
            items,
            bias,
        } = draws;
        let p = &pipeline.pipeline;
        cmd.bind_graphics_pipeline(p);
        cmd.set_depth_bias(bias.constant, 0.0, bias.slope);
        cmd.bind_vertex_buffers(0, &[((&gpu.gpu.vertices).into(), 0)])?;
        cmd.bind_index_buffer((&gpu.gpu.indices).into(), 0, vk::IndexType::UINT32)?;
        for item in items {
            let gp = gpu.gpu.primitives[item.mesh][item.primitive];
            let push = ShadowPush {
                clip_from_object: (clip_from_world * item.world).to_cols_array_2d(),
            };
            cmd.push_constants(p, vk::ShaderStageFlags::VERTEX, 0, &push)?;
            if gp.indexed {
                cmd.draw_indexed(gp.count, 1, gp.first_index, gp.first_vertex as i32, 0);
            } else {
                cmd.draw(gp.count, 1, gp.first_vertex, 0);
            }
        }
        let _ = scene;
        Ok(())
    });
    Ok(out)
}

/// Declares the six face passes of a point light's cube shadow map (`{name} +x`, ...)
/// into a new `size`² cube image and returns it.
pub fn add_cube_shadow_passes<'a>(
    graph: &mut Graph<'a>,
    name: &str,
    size: u32,
    light_pos: Vec3,
    near: f32,
    far: f32,
    draws: ShadowDraws<'a>,
) -> Result<ImageHandle> {
    let format = draws.pipeline.format.vk();
    let mut cube = graph.create_image(name, engine::graph::ImageDesc::cube(format, size));
    for (face, face_name) in FACE_NAMES.iter().enumerate() {
        let m = cube_face_matrix(face, light_pos, near, far);
        cube = add_shadow_pass(
            graph,
            &format!("{name} {face_name}"),
            cube,
            Some(face as u32),
            m,
            draws,
        )?;
    }
    Ok(cube)
}

// ---------------------------------------------------------------------------------------
// Software reference

/// Renders the shadow map of `items` with `clip_from_world` on the reference rasteriser:
/// the same vertices, matrices, depth format and bias as [`add_shadow_pass`]. Returns
/// the map as the sampler reads it.
pub fn render_shadow_soft(
    scene: &Scene,
    items: &[DrawItem],
    clip_from_world: Mat4,
    size: u32,
    bias: Bias,
) -> Result<DepthTexture> {
    render_shadow_soft_as(scene, items, clip_from_world, size, bias, ShadowFormat::D16)
}

/// [`render_shadow_soft`] into a `format` map.
pub fn render_shadow_soft_as(
    scene: &Scene,
    items: &[DrawItem],
    clip_from_world: Mat4,
    size: u32,
    bias: Bias,
    format: ShadowFormat,
) -> Result<DepthTexture> {
    use reference::{ClipVertex, CompareOp, CullMode, DepthState, Pipeline, Samples, Viewport};
    let mut target = reference::Target::with_depth_format(size, size, Samples::X1, format.soft())?;
    target.clear_depth(1.0);
    let mut p = Pipeline::new(Viewport::full(size, size));
    p.cull = CullMode::None;
    p.color_write = false;
    p.depth = Some(DepthState {
        compare: CompareOp::Less,
        write: true,
    });
    p.depth_bias = Some(reference::DepthBias {
        constant: bias.constant,
        slope: bias.slope,
        clamp: 0.0,
    });
    for item in items {
        let prim = &scene.meshes[item.mesh].primitives[item.primitive];
        let m = (clip_from_world * item.world).to_cols_array_2d();
        let vertices: Vec<ClipVertex<0>> = prim
            .vertices
            .iter()
            .map(|v| ClipVertex::new(crate::phong::fx::shadow_vertex(&m, v.position), []))
            .collect();
        reference::draw(
            &mut target,
            &p,
            &vertices,
            prim.indices.as_deref(),
            &reference::DepthOnly,
        )
        .with_context(|| {
            format!(
                "shadow pass: mesh {} primitive {}",
                item.mesh, item.primitive
            )
        })?;
    }
    let depth = |i: u32| target.sample_depth(i % size, i / size, 0).unwrap_or(1.0);
    if format == ShadowFormat::D32 {
        return Ok(DepthTexture::new(
            size,
            size,
            (0..size * size).map(depth).collect(),
        )?);
    }
    // The target hands back code / 65535; the sampler converts codes its own way
    // (`d16_to_float_lavapipe`), so recover the codes (exact: the division rounds back).
    let codes: Vec<u16> = (0..size * size)
        .map(|i| (depth(i) * 65535.0).round() as u16)
        .collect();
    Ok(DepthTexture::from_d16(size, size, &codes)?)
}

/// The six faces of a point light's cube shadow map on the reference rasteriser, as
/// [`add_cube_shadow_passes`] renders them.
pub fn render_cube_shadow_soft(
    scene: &Scene,
    items: &[DrawItem],
    size: u32,
    light_pos: Vec3,
    near: f32,
    far: f32,
    bias: Bias,
) -> Result<crate::phong::fx::DepthCube> {
    let draws = (scene, items, bias, ShadowFormat::D16);
    render_cube_shadow_soft_as(draws, size, light_pos, near, far)
}

fn render_cube_shadow_soft_as(
    (scene, items, bias, format): (&Scene, &[DrawItem], Bias, ShadowFormat),
    size: u32,
    light_pos: Vec3,
    near: f32,
    far: f32,
) -> Result<crate::phong::fx::DepthCube> {
    let mut faces: [Vec<f32>; 6] = Default::default();
    for (face, out) in faces.iter_mut().enumerate() {
        let m = cube_face_matrix(face, light_pos, near, far);
        *out = render_shadow_soft_as(scene, items, m, size, bias, format)?
            .texels()
            .to_vec();
    }
    Ok(crate::phong::fx::DepthCube { size, faces })
}

// ---------------------------------------------------------------------------------------
// One call per shadow, on both backends

/// The light `params.light` of `lit`, checked to be of the kind `want` names.
fn shadow_light<'l>(
    lit: &'l crate::lit::LitScene,
    index: usize,
    want: Option<&str>,
) -> Result<&'l SceneLight> {
    let light = lit.light(index)?;
    let kind = match light.light.kind {
        LightKind::Spot { .. } => "spot",
        LightKind::Directional => "directional",
        LightKind::Point => "point",
    };
    match want {
        Some(w) if w != kind => Err(anyhow!(
            "light {index} (`{}`) is a {kind} light, not a {w} light",
            light.light.name
        )),
        _ => Ok(light),
    }
}

fn check_size(size: u32) -> Result<()> {
    if (1..=16384).contains(&size) {
        Ok(())
    } else {
        Err(anyhow!(
            "shadow map size {size}: it takes 1 to 16384 texels a side"
        ))
    }
}

/// What a 2D shadow map of `params` is, before it is rendered.
fn plan_2d(
    lit: &crate::lit::LitScene,
    params: &ShadowParams,
    want: Option<&str>,
) -> Result<ShadowMap<()>> {
    check_size(params.size)?;
    let light = shadow_light(lit, params.light, want)?;
    Ok(ShadowMap {
        map: (),
        light: params.light,
        clip_from_world: light_matrix(light, &lit.scene.bounds())?,
        size: params.size,
        pcf_radius: params.pcf_radius,
        filter: params.filter,
    })
}

fn plan_cube(lit: &crate::lit::LitScene, params: &CubeShadowParams) -> Result<CubeShadowMap<Vec3>> {
    check_size(params.size)?;
    let light = shadow_light(lit, params.light, Some("point"))?;
    let pos = light.world.w_axis.truncate();
    let far = params.far.unwrap_or_else(|| {
        let b = lit.scene.bounds();
        if b.is_empty() {
            10.0
        } else {
            // The farthest corner of the bounds, from the light.
            (b.max - pos).abs().max((b.min - pos).abs()).length() * 1.01
        }
    });
    if !(params.near > 0.0 && far > params.near) {
        return Err(anyhow!(
            "cube shadow of light {}: near {} and far {far} must be 0 < near < far",
            params.light,
            params.near
        ));
    }
    Ok(CubeShadowMap {
        map: pos,
        light: params.light,
        size: params.size,
        near: params.near,
        far,
    })
}

fn add_shadow_2d<'a>(
    graph: &mut Graph<'a>,
    scene: &'a crate::lit::VkLitScene,
    params: &ShadowParams,
    want: Option<&str>,
) -> Result<ShadowMap> {
    let plan = plan_2d(&scene.lit, params, want)?;
    let name = format!("shadow of light {}", params.light);
    let desc = engine::graph::ImageDesc::new(params.format.vk(), params.size, params.size);
    let map = graph.create_image(&name, desc);
    let draws = ShadowDraws {
        pipeline: scene.caster(params.format),
        gpu: &scene.gpu,
        scene: &scene.lit.scene,
        items: &scene.lit.casters,
        bias: params.bias,
    };
    let map = add_shadow_pass(graph, &name, map, None, plan.clip_from_world, draws)?;
    Ok(plan.with_map(map))
}

/// Declares the shadow pass of the spot light `params.light` (an error names the light
/// when it is not a spot) and returns its map, for [`crate::lit::add_lit_pass`].
pub fn add_spot_shadow<'a>(
    graph: &mut Graph<'a>,
    scene: &'a crate::lit::VkLitScene,
    params: &ShadowParams,
) -> Result<ShadowMap> {
    add_shadow_2d(graph, scene, params, Some("spot"))
}

/// [`add_spot_shadow`] for a directional light (an orthographic map fitted to the
/// scene's bounds).
pub fn add_directional_shadow<'a>(
    graph: &mut Graph<'a>,
    scene: &'a crate::lit::VkLitScene,
    params: &ShadowParams,
) -> Result<ShadowMap> {
    add_shadow_2d(graph, scene, params, Some("directional"))
}

/// [`add_spot_shadow`] or [`add_directional_shadow`], whichever light `params.light` is.
pub fn add_light_shadow<'a>(
    graph: &mut Graph<'a>,
    scene: &'a crate::lit::VkLitScene,
    params: &ShadowParams,
) -> Result<ShadowMap> {
    add_shadow_2d(graph, scene, params, None)
}

/// Declares the six face passes of the point light `params.light`'s cube shadow map and
/// returns it, for [`crate::lit::add_lit_pass`].
pub fn add_point_shadow<'a>(
    graph: &mut Graph<'a>,
    scene: &'a crate::lit::VkLitScene,
    params: &CubeShadowParams,
) -> Result<CubeShadowMap> {
    let plan = plan_cube(&scene.lit, params)?;
    let draws = ShadowDraws {
        pipeline: scene.caster(params.format),
        gpu: &scene.gpu,
        scene: &scene.lit.scene,
        items: &scene.lit.casters,
        bias: params.bias,
    };
    let name = format!("cube shadow of light {}", params.light);
    let map = add_cube_shadow_passes(
        graph, &name, plan.size, plan.map, plan.near, plan.far, draws,
    )?;
    Ok(plan.with_map(map))
}

fn shadow_2d_soft(
    scene: &crate::lit::SoftLitScene,
    params: &ShadowParams,
    want: Option<&str>,
) -> Result<ShadowMap<DepthTexture>> {
    let plan = plan_2d(&scene.lit, params, want)?;
    let lit = &scene.lit;
    let map = render_shadow_soft_as(
        &lit.scene,
        &lit.casters,
        plan.clip_from_world,
        params.size,
        params.bias,
        params.format,
    )?;
    Ok(plan.with_map(map))
}

/// The twin of [`add_spot_shadow`]: the same map on the reference rasteriser.
pub fn spot_shadow_soft(
    scene: &crate::lit::SoftLitScene,
    params: &ShadowParams,
) -> Result<ShadowMap<DepthTexture>> {
    shadow_2d_soft(scene, params, Some("spot"))
}

/// The twin of [`add_directional_shadow`].
pub fn directional_shadow_soft(
    scene: &crate::lit::SoftLitScene,
    params: &ShadowParams,
) -> Result<ShadowMap<DepthTexture>> {
    shadow_2d_soft(scene, params, Some("directional"))
}

/// The twin of [`add_light_shadow`].
pub fn light_shadow_soft(
    scene: &crate::lit::SoftLitScene,
    params: &ShadowParams,
) -> Result<ShadowMap<DepthTexture>> {
    shadow_2d_soft(scene, params, None)
}

/// The twin of [`add_point_shadow`].
pub fn point_shadow_soft(
    scene: &crate::lit::SoftLitScene,
    params: &CubeShadowParams,
) -> Result<CubeShadowMap<crate::phong::fx::DepthCube>> {
    let plan = plan_cube(&scene.lit, params)?;
    let lit = &scene.lit;
    let draws = (&lit.scene, &lit.casters[..], params.bias, params.format);
    let map = render_cube_shadow_soft_as(draws, plan.size, plan.map, plan.near, plan.far)?;
    Ok(plan.with_map(map))
}

/// The reference's comparison sampler with `filter`: the twin of [`shadow_sampler`].
pub fn soft_compare_sampler(filter: ShadowFilter) -> reference::shadow::ShadowSampler {
    reference::shadow::ShadowSampler {
        filter: match filter {
            ShadowFilter::Nearest => reference::Filter::Nearest,
            ShadowFilter::Linear => reference::Filter::Linear,
        },
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each face's matrix sends its major axis to the centre of the face and its s and t
    /// directions to +x and +y of clip space: the convention the lookup reads.
    #[test]
    fn cube_faces_follow_the_sampling_table() {
        let eye = Vec3::new(1.0, 2.0, 3.0);
        for (face, &(ma, s, t)) in CUBE_FACES.iter().enumerate() {
            let m = cube_face_matrix(face, eye, 0.1, 10.0);
            let centre = m * (eye + ma * 2.0).extend(1.0);
            assert!(
                centre.x.abs() < 1e-6 && centre.y.abs() < 1e-6,
                "face {face}"
            );
            let p = m * (eye + ma * 2.0 + s * 1.0 + t * 0.5).extend(1.0);
            assert!((p.x / p.w - 0.5).abs() < 1e-6, "face {face}: {p}");
            assert!((p.y / p.w - 0.25).abs() < 1e-6, "face {face}: {p}");
            // The face the reference's lookup picks for that direction is this one, at
            // the same (s, t).
            let d = ma * 2.0 + s * 1.0 + t * 0.5;
            let (f, st) = reference::texture::cube_face_lavapipe(d.to_array());
            assert_eq!(f, face);
            assert!((st[0] - 0.75).abs() < 1e-6 && (st[1] - 0.625).abs() < 1e-6);
            let [a, b] = cube_depth_params(0.1, 10.0);
            assert!((p.z / p.w - (a + b / 2.0)).abs() < 1e-6);
        }
    }
}
