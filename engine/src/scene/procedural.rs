//! Procedural content, so a scene needs no asset (the samples use it, and a game can for
//! a test level): a brick normal map from a height function, a checker colour texture, and
//! meshes (a quad, a UV sphere, a cuboid) with MikkTSpace tangents, and a [`SceneBuilder`].
//!
//! Tangent-space convention (glTF's): x along +u, y toward the image's top (decreasing
//! v, since v = 0 is the first row), z out of the surface. The pass builds the frame as
//! t, b = w * cross(n, t), n, so a map's green channel is the normal's component toward
//! the image top ("OpenGL" / "green up" maps).

use crate::scene::{
    Aabb, ImageData, Material, Mesh, Node, Primitive, SamplerDesc, Scene, Texture, TextureRef,
    Vertex,
};
use glam::{Mat4, Vec3};

/// A square normal map of `size` texels encoding the height field `h(u, v)` (u, v in
/// [0, 1)), with `strength` scaling its slopes: n = normalize(-dh/du, dh/dv, 1) x
/// strength on the slopes, encoded as 0.5 + 0.5 n.
pub fn normal_map_from_height(
    name: &str,
    size: u32,
    strength: f32,
    h: impl Fn(f32, f32) -> f32,
) -> ImageData {
    let d = 1.0 / size as f32;
    let mut rgba8 = Vec::with_capacity((size * size * 4) as usize);
    for y in 0..size {
        for x in 0..size {
            let (u, v) = ((x as f32 + 0.5) * d, (y as f32 + 0.5) * d);
            let du = (h(u + d, v) - h(u - d, v)) / (2.0 * d);
            let dv = (h(u, v + d) - h(u, v - d)) / (2.0 * d);
            // y points to the image top (decreasing v): its slope is -dh/d(-v) = dh/dv.
            let n = Vec3::new(-du * strength, dv * strength, 1.0).normalize();
            for c in [n.x, n.y, n.z] {
                rgba8.push(((c * 0.5 + 0.5) * 255.0).round() as u8);
            }
            rgba8.push(255);
        }
    }
    ImageData {
        name: name.into(),
        width: size,
        height: size,
        rgba8,
    }
}

/// Height of a brick wall: 4 courses of 2 bricks per unit, running bond, bricks 1 high
/// with bevelled edges, mortar 0.
pub fn brick_height(u: f32, v: f32) -> f32 {
    let rows = 4.0;
    let cols = 2.0;
    let row = (v * rows).floor();
    let shift = if row as i64 % 2 == 0 { 0.0 } else { 0.5 };
    let fu = (u * cols + shift).rem_euclid(1.0);
    let fv = (v * rows).rem_euclid(1.0);
    let edge =
        |f: f32, mortar: f32, bevel: f32| ((f.min(1.0 - f) - mortar) / bevel).clamp(0.0, 1.0);
    edge(fu, 0.03, 0.05).min(edge(fv, 0.06, 0.1)) * 0.02
}

/// A brick wall normal map (256x256).
pub fn brick_normal_map() -> ImageData {
    normal_map_from_height("bricks (procedural)", 256, 1.0, brick_height)
}

/// Small round bumps, 8 x 8 per unit, for curved surfaces.
pub fn bump_normal_map() -> ImageData {
    normal_map_from_height("bumps (procedural)", 128, 1.0, |u, v| {
        let fu = (u * 8.0).rem_euclid(1.0) - 0.5;
        let fv = (v * 8.0).rem_euclid(1.0) - 0.5;
        let r2 = fu * fu + fv * fv;
        (0.16 - r2).max(0.0) * 0.05
    })
}

/// A `size` x `size` checker of `cells` x `cells` squares in two sRGB colours.
pub fn checker(name: &str, size: u32, cells: u32, a: [u8; 4], b: [u8; 4]) -> ImageData {
    let mut rgba8 = Vec::with_capacity((size * size * 4) as usize);
    for y in 0..size {
        for x in 0..size {
            let odd = (x * cells / size + y * cells / size) % 2 == 1;
            rgba8.extend_from_slice(if odd { &b } else { &a });
        }
    }
    ImageData {
        name: name.into(),
        width: size,
        height: size,
        rgba8,
    }
}

fn primitive(mut vertices: Vec<Vertex>, indices: Vec<u32>, material: usize) -> Primitive {
    crate::scene::tangents::generate(&mut vertices, Some(&indices), 0);
    let mut bounds = Aabb::EMPTY;
    for v in &vertices {
        bounds.grow(Vec3::from(v.position));
    }
    Primitive {
        vertices,
        indices: Some(indices),
        material: Some(material),
        bounds,
    }
}

fn vertex(p: Vec3, n: Vec3, uv: [f32; 2]) -> Vertex {
    Vertex {
        position: p.into(),
        normal: n.into(),
        tangent: [0.0; 4],
        uv0: uv,
        uv1: uv,
        color: [1.0; 4],
    }
}

/// A `w` x `h` quad in the XY plane facing +Z, centred at the origin; uv (0,0) at the
/// top left, repeated `repeat` times.
pub fn quad(w: f32, h: f32, repeat: [f32; 2], material: usize) -> Primitive {
    let (hw, hh) = (w * 0.5, h * 0.5);
    let vs = vec![
        vertex(Vec3::new(-hw, hh, 0.0), Vec3::Z, [0.0, 0.0]),
        vertex(Vec3::new(-hw, -hh, 0.0), Vec3::Z, [0.0, repeat[1]]),
        vertex(Vec3::new(hw, -hh, 0.0), Vec3::Z, [repeat[0], repeat[1]]),
        vertex(Vec3::new(hw, hh, 0.0), Vec3::Z, [repeat[0], 0.0]),
    ];
    primitive(vs, vec![0, 1, 2, 0, 2, 3], material)
}

/// A UV sphere of `radius` with `segments` around and `segments / 2` rings; u goes once
/// around, v from the north pole (0) to the south pole (1).
pub fn sphere(radius: f32, segments: u32, repeat: [f32; 2], material: usize) -> Primitive {
    let rings = (segments / 2).max(2);
    let mut vs = Vec::new();
    for r in 0..=rings {
        let v = r as f32 / rings as f32;
        let theta = v * std::f32::consts::PI;
        for s in 0..=segments {
            let u = s as f32 / segments as f32;
            let phi = u * std::f32::consts::TAU;
            let n = Vec3::new(
                theta.sin() * phi.sin(),
                theta.cos(),
                theta.sin() * phi.cos(),
            );
            vs.push(vertex(n * radius, n, [u * repeat[0], v * repeat[1]]));
        }
    }
    let mut is = Vec::new();
    let row = segments + 1;
    for r in 0..rings {
        for s in 0..segments {
            let (a, b) = (r * row + s, (r + 1) * row + s);
            // Counter-clockwise seen from outside.
            is.extend_from_slice(&[a, b, b + 1, a, b + 1, a + 1]);
        }
    }
    primitive(vs, is, material)
}

/// A textured Phong material.
pub fn material(
    name: &str,
    base: Option<usize>,
    normal: Option<usize>,
    roughness: f32,
) -> Material {
    Material {
        name: name.into(),
        base_color_texture: base.map(|t| TextureRef {
            texture: t,
            tex_coord: 0,
        }),
        normal_texture: normal.map(|t| TextureRef {
            texture: t,
            tex_coord: 0,
        }),
        metallic: 0.0,
        roughness,
        ..Material::default()
    }
}

/// Builder for hand-made scenes: adds images, textures, meshes and nodes.
#[derive(Debug, Default)]
pub struct SceneBuilder {
    /// The scene so far.
    pub scene: Scene,
}

impl SceneBuilder {
    /// An empty scene named `source`.
    pub fn new(source: &str) -> Self {
        SceneBuilder {
            scene: Scene {
                source: source.into(),
                ..Scene::default()
            },
        }
    }

    /// Adds `image` sampled with `sampler`; returns the texture index.
    pub fn texture(&mut self, image: ImageData, sampler: SamplerDesc) -> usize {
        self.scene.images.push(image);
        self.scene.textures.push(Texture {
            image: self.scene.images.len() - 1,
            sampler,
        });
        self.scene.textures.len() - 1
    }

    /// Adds a material; returns its index.
    pub fn material(&mut self, m: Material) -> usize {
        self.scene.materials.push(m);
        self.scene.materials.len() - 1
    }

    /// Adds a root node drawing `primitive` with `transform`; returns the mesh index.
    pub fn object(&mut self, name: &str, primitive: Primitive, transform: Mat4) -> usize {
        self.scene.meshes.push(Mesh {
            name: name.into(),
            primitives: vec![primitive],
        });
        let mut node = Node::new(name);
        node.transform = transform;
        node.mesh = Some(self.scene.meshes.len() - 1);
        self.scene.nodes.push(node);
        self.scene.roots.push(self.scene.nodes.len() - 1);
        self.scene.meshes.len() - 1
    }
}

/// An axis-aligned box of full extents `size`, centred at the origin: six faces of two
/// triangles each with outward normals (24 vertices, counter-clockwise seen from
/// outside), each face's uv running over [0, 1] x `repeat` with (0, 0) at the face's top
/// left seen from outside (for the top and bottom faces, "up" is -Z and +Z).
pub fn cuboid(size: Vec3, repeat: [f32; 2], material: usize) -> Primitive {
    let h = size * 0.5;
    // (normal, right, up) per face: corners are n*h + (+-1)*right*h + (+-1)*up*h.
    let faces = [
        (Vec3::X, Vec3::NEG_Z, Vec3::Y),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::X, Vec3::NEG_Z),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
    ];
    let mut vs = Vec::with_capacity(24);
    let mut is = Vec::with_capacity(36);
    for (n, r, u) in faces {
        let base = vs.len() as u32;
        let corner = |sr: f32, su: f32| (n + r * sr + u * su) * h;
        vs.push(vertex(corner(-1.0, 1.0), n, [0.0, 0.0]));
        vs.push(vertex(corner(-1.0, -1.0), n, [0.0, repeat[1]]));
        vs.push(vertex(corner(1.0, -1.0), n, [repeat[0], repeat[1]]));
        vs.push(vertex(corner(1.0, 1.0), n, [repeat[0], 0.0]));
        is.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    primitive(vs, is, material)
}

impl SceneBuilder {
    /// Adds every drawn node of `model` (a loaded glTF scene) under a new root placed by
    /// `transform`, with its meshes, materials, textures and images (its cameras and
    /// lights are left out: the sample brings its own). Returns the new root's index.
    pub fn add_model(&mut self, model: Scene, transform: Mat4) -> usize {
        let s = &mut self.scene;
        let (images, textures, materials, meshes, nodes) = (
            s.images.len(),
            s.textures.len(),
            s.materials.len(),
            s.meshes.len(),
            s.nodes.len(),
        );
        s.images.extend(model.images);
        s.textures.extend(model.textures.into_iter().map(|mut t| {
            t.image += images;
            t
        }));
        let retex = |t: Option<TextureRef>| {
            t.map(|t| TextureRef {
                texture: t.texture + textures,
                ..t
            })
        };
        s.materials.extend(model.materials.into_iter().map(|mut m| {
            m.base_color_texture = retex(m.base_color_texture);
            m.normal_texture = retex(m.normal_texture);
            m
        }));
        s.meshes.extend(model.meshes.into_iter().map(|mut mesh| {
            for p in &mut mesh.primitives {
                p.material = p.material.map(|m| m + materials);
            }
            mesh
        }));
        s.nodes.extend(model.nodes.into_iter().map(|mut n| {
            n.children.iter_mut().for_each(|c| *c += nodes);
            n.mesh = n.mesh.map(|m| m + meshes);
            n.camera = None;
            n.light = None;
            // Skinned meshes are drawn at their absolute bind pose, outside the
            // hierarchy: it moves with the new root too.
            n.bind_pose = n.bind_pose.map(|b| transform * b);
            n
        }));
        let mut root = Node::new("model");
        root.transform = transform;
        root.children = model.roots.iter().map(|r| r + nodes).collect();
        s.nodes.push(root);
        s.roots.push(s.nodes.len() - 1);
        s.nodes.len() - 1
    }
}

/// The transform that scales `bounds` to `height` tall and stands it on the origin
/// (its lowest point at y = 0, centred in x and z).
pub fn stand_on_floor(bounds: &crate::scene::Aabb, height: f32) -> Mat4 {
    if bounds.is_empty() {
        return Mat4::IDENTITY;
    }
    let size = bounds.max - bounds.min;
    let k = height / size.y.max(size.x.max(size.z) * 0.25).max(1e-6);
    let c = bounds.center();
    Mat4::from_scale(Vec3::splat(k)) * Mat4::from_translation(Vec3::new(-c.x, -bounds.min.y, -c.z))
}
