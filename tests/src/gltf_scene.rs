//! Loads the triangles of a glTF 2.0 model (.gltf with external or embedded buffers, or
//! .glb) with `engine::scene::load` and frames them with an automatic camera.
//!
//! Skinned meshes are drawn in their bind pose: with every joint at its bind transform,
//! `joint global * inverse bind = identity`, so the stored positions are the bind pose,
//! and the spec says a skinned mesh node's own transform is ignored. Other meshes get
//! their node's global transform (both as `Scene::draw_items` gives them).

use crate::cases::Case;
use crate::scene::Triangle;
use anyhow::bail;
use glam::{Mat4, Vec3, Vec4};
use std::path::Path;

/// The triangles of a model in world space.
#[derive(Debug, Clone)]
pub struct Model {
    /// File name, for reports.
    pub name: String,
    /// Mesh primitives drawn.
    pub primitives: usize,
    /// World-space positions, three per triangle.
    pub positions: Vec<Vec3>,
    /// RGBA per vertex (parallel to `positions`): the vertex colour when the primitive
    /// has one, otherwise one colour per triangle.
    pub colors: Vec<[f32; 4]>,
}

/// A stable pseudo-random colour for triangle `i` (so flat colours differ between
/// neighbours and stay the same between runs).
fn triangle_color(i: usize) -> [f32; 4] {
    let mut h = (i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ 0x5851_f42d_4c95_7f2d;
    h ^= h >> 29;
    h = h.wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h ^= h >> 32;
    let c = |k: u32| 0.2 + 0.8 * (((h >> k) & 0xff) as f32 / 255.0);
    [c(0), c(8), c(16), 1.0]
}

/// Loads `path` (.gltf or .glb).
///
/// Triangles come in `Scene::draw_items` order (the hierarchy depth first, children in
/// their listed order); strips and fans are triangle lists already. A primitive counts
/// as having vertex colours unless every vertex colour is the loader's default white
/// (the engine's `Vertex` always has one).
pub fn load(path: &Path) -> anyhow::Result<Model> {
    // The error says which file, where in it and what: "CesiumMan.gltf: buffers[0].uri: ..."
    let scene = engine::scene::load(path)?;
    let mut model = Model {
        name: path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        primitives: 0,
        positions: Vec::new(),
        colors: Vec::new(),
    };
    for item in scene.draw_items() {
        let primitive = &scene.meshes[item.mesh].primitives[item.primitive];
        add_primitive(&mut model, primitive, item.world);
    }
    if model.positions.is_empty() {
        bail!("the model has no triangles");
    }
    Ok(model)
}

fn add_primitive(model: &mut Model, primitive: &engine::scene::Primitive, transform: Mat4) {
    let vertices = &primitive.vertices;
    let has_colors = vertices.iter().any(|v| v.color != [1.0; 4]);
    for t in 0..primitive.draw_count() as usize / 3 {
        let flat = triangle_color(model.positions.len() / 3);
        for i in primitive.triangle(t) {
            let v = &vertices[i as usize];
            model
                .positions
                .push(transform.transform_point3(Vec3::from(v.position)));
            model.colors.push(if has_colors { v.color } else { flat });
        }
    }
    model.primitives += 1;
}

impl Model {
    /// Axis-aligned bounds (min, max).
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.positions.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        )
    }

    /// The view-projection of the automatic camera for a `width` x `height` target: it
    /// looks along the bounding box's thinnest axis with its longest axis up, from far
    /// enough for the bounding sphere to fit a 40 degree field of view; depth 0..1 and
    /// y down, as Vulkan's clip space wants.
    pub fn camera(&self, width: u32, height: u32) -> Mat4 {
        let (lo, hi) = self.bounds();
        let centre = (lo + hi) * 0.5;
        let extent = hi - lo;
        let radius = (extent.length() * 0.5).max(1e-6);
        let axes = [Vec3::X, Vec3::Y, Vec3::Z];
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| extent[a].total_cmp(&extent[b]));
        let (view_axis, up) = (axes[order[0]], axes[order[2]]);
        let fov = 40f32.to_radians();
        let aspect = width as f32 / height.max(1) as f32;
        let fit = fov.min(2.0 * ((fov * 0.5).tan() * aspect).atan());
        let distance = radius / (fit * 0.5).sin();
        let eye = centre + view_axis * distance;
        let view = Mat4::look_at_rh(eye, centre, up);
        let near = (distance - radius * 1.5).max(distance * 0.01);
        let far = distance + radius * 1.5;
        let flip_y = Mat4::from_scale(Vec3::new(1.0, -1.0, 1.0));
        flip_y * Mat4::perspective_rh(fov, aspect, near, far) * view
    }

    /// The model as a case for a `width` x `height` target (full viewport).
    pub fn case(&self, width: u32, height: u32) -> Case {
        let vp = self.camera(width, height);
        let clip = |p: Vec3| -> [f32; 4] { (vp * Vec4::new(p.x, p.y, p.z, 1.0)).to_array() };
        let triangles = self
            .positions
            .chunks_exact(3)
            .zip(self.colors.chunks_exact(3))
            .map(|(p, c)| Triangle {
                positions: [clip(p[0]), clip(p[1]), clip(p[2])],
                colors: [c[0], c[1], c[2]],
            })
            .collect();
        Case {
            triangles,
            viewport: None,
            scissor: None,
        }
    }
}
