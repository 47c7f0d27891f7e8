//! Scene data on the host: meshes, materials, textures, samplers, a node hierarchy,
//! cameras and lights. [`gltf`] fills it from glTF 2.0 files; code can build it directly
//! (the procedural scenes of the samples do). [`gpu`] uploads it to the device.
//!
//! Conventions: right-handed world, y up, metres; vertex data is always expanded to the
//! full [`Vertex`] (missing attributes get defaults), so one pipeline layout serves every
//! primitive.

pub mod gltf;
pub mod gpu;
pub mod procedural;
pub mod tangents;

use glam::{Mat4, Vec3};

pub use self::gltf::{load, load_slice, SceneError, SceneErrorKind};

/// One vertex as the GPU and the reference see it (72 bytes, `#[repr(C)]`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// Object-space position.
    pub position: [f32; 3],
    /// Object-space normal (unit length; generated flat when the file has none).
    pub normal: [f32; 3],
    /// Object-space tangent xyz and handedness w (+1 or -1): bitangent =
    /// w * cross(normal, tangent), as glTF and MikkTSpace define it.
    pub tangent: [f32; 4],
    /// Texture coordinate set 0.
    pub uv0: [f32; 2],
    /// Texture coordinate set 1 (copy of set 0 when absent).
    pub uv1: [f32; 2],
    /// Linear RGBA vertex colour (1,1,1,1 when absent).
    pub color: [f32; 4],
}

/// A vertex attribute of [`Vertex`], for pipeline descriptions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VertexAttribute {
    /// Shader input location.
    pub location: u32,
    /// Number of f32 components.
    pub components: u32,
    /// Byte offset in [`Vertex`].
    pub offset: u32,
}

impl Vertex {
    /// Bytes per vertex.
    pub const STRIDE: u32 = std::mem::size_of::<Vertex>() as u32;
    /// Locations 0..5: position, normal, tangent, uv0, uv1, colour.
    pub const ATTRIBUTES: [VertexAttribute; 6] = [
        VertexAttribute {
            location: 0,
            components: 3,
            offset: 0,
        },
        VertexAttribute {
            location: 1,
            components: 3,
            offset: 12,
        },
        VertexAttribute {
            location: 2,
            components: 4,
            offset: 24,
        },
        VertexAttribute {
            location: 3,
            components: 2,
            offset: 40,
        },
        VertexAttribute {
            location: 4,
            components: 2,
            offset: 48,
        },
        VertexAttribute {
            location: 5,
            components: 4,
            offset: 56,
        },
    ];
}

/// Axis-aligned bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Minimum corner.
    pub min: Vec3,
    /// Maximum corner.
    pub max: Vec3,
}

impl Aabb {
    /// Bounds that contain nothing (min > max); growing them with a point gives that point.
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    /// Whether nothing was added.
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }

    /// Grows to contain `p`.
    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    /// Bounds of the eight corners transformed by `m`.
    pub fn transformed(&self, m: Mat4) -> Aabb {
        let mut out = Aabb::EMPTY;
        if self.is_empty() {
            return out;
        }
        for i in 0..8 {
            let c = Vec3::new(
                if i & 1 == 0 { self.min.x } else { self.max.x },
                if i & 2 == 0 { self.min.y } else { self.max.y },
                if i & 4 == 0 { self.min.z } else { self.max.z },
            );
            out.grow(m.transform_point3(c));
        }
        out
    }

    /// Union of two bounds.
    pub fn union(&self, o: &Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// Centre point.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
}

/// One draw's geometry and material.
#[derive(Debug, Clone, PartialEq)]
pub struct Primitive {
    /// Expanded vertices.
    pub vertices: Vec<Vertex>,
    /// Triangle-list indices (each < `vertices.len()`), or `None` for a non-indexed draw
    /// of `vertices` in order.
    pub indices: Option<Vec<u32>>,
    /// Index into [`Scene::materials`]; `None` is the glTF default material.
    pub material: Option<usize>,
    /// Object-space bounds of the positions.
    pub bounds: Aabb,
}

impl Primitive {
    /// Number of vertices the draw reads (`indices.len()` or `vertices.len()`).
    pub fn draw_count(&self) -> u32 {
        self.indices
            .as_ref()
            .map_or(self.vertices.len(), |i| i.len()) as u32
    }

    /// Triangle corners in draw order: index triples, or 0,1,2, 3,4,5, ...
    pub fn triangle(&self, t: usize) -> [u32; 3] {
        match &self.indices {
            Some(i) => [i[3 * t], i[3 * t + 1], i[3 * t + 2]],
            None => [3 * t as u32, 3 * t as u32 + 1, 3 * t as u32 + 2],
        }
    }
}

/// A mesh: one or more primitives.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Name (from the file, or generated).
    pub name: String,
    /// Its primitives, each a draw.
    pub primitives: Vec<Primitive>,
}

/// How a material treats alpha.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum AlphaMode {
    /// Alpha ignored.
    #[default]
    Opaque,
    /// Discard below the cutoff.
    Mask(f32),
    /// Blended (drawn as opaque by the Phong pass, with a note).
    Blend,
}

/// A texture reference from a material.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TextureRef {
    /// Index into [`Scene::textures`].
    pub texture: usize,
    /// Which texture coordinate set (0 or 1).
    pub tex_coord: u32,
}

/// A glTF metallic-roughness material; [`Material::phong`] maps it onto Blinn-Phong.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Name.
    pub name: String,
    /// Linear RGBA base colour factor.
    pub base_color_factor: [f32; 4],
    /// sRGB base colour texture.
    pub base_color_texture: Option<TextureRef>,
    /// Tangent-space normal map (linear, OpenGL convention: green = +bitangent).
    pub normal_texture: Option<TextureRef>,
    /// Scale of the normal map's x and y.
    pub normal_scale: f32,
    /// Metallic factor in [0, 1].
    pub metallic: f32,
    /// Roughness factor in [0, 1].
    pub roughness: f32,
    /// Linear emissive colour (factor; emissive textures are not sampled).
    pub emissive: [f32; 3],
    /// Draw both faces.
    pub double_sided: bool,
    /// Alpha treatment.
    pub alpha_mode: AlphaMode,
    /// `KHR_materials_unlit`: the base colour is the output, no lighting (screens,
    /// baked content).
    pub unlit: bool,
}

impl Default for Material {
    /// The glTF default material: white, fully metallic = 1, roughness = 1.
    fn default() -> Self {
        Material {
            name: "default".into(),
            base_color_factor: [1.0; 4],
            base_color_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
            metallic: 1.0,
            roughness: 1.0,
            emissive: [0.0; 3],
            double_sided: false,
            alpha_mode: AlphaMode::Opaque,
            unlit: false,
        }
    }
}

/// Blinn-Phong parameters derived from a [`Material`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phong {
    /// Diffuse reflectance (multiplies the base colour texture).
    pub diffuse: [f32; 4],
    /// Specular reflectance (grey).
    pub specular: f32,
    /// Blinn-Phong exponent.
    pub shininess: f32,
    /// Emitted colour.
    pub emissive: [f32; 3],
}

impl Material {
    /// The mapping onto Blinn-Phong (written down in the README):
    /// - diffuse = base colour x (1 - 0.5 x metallic): metals keep some diffuse so a
    ///   lit metal without an environment map does not go black;
    /// - specular = 0.04 + 0.96 x metallic, scaled by (1 - roughness)^2 + 0.05;
    /// - shininess = 2 / max(roughness^4, 1e-4) - 2, clamped to [2, 512] (the usual
    ///   Beckmann-to-Blinn-Phong correspondence);
    /// - emissive = the emissive factor.
    pub fn phong(&self) -> Phong {
        let m = self.metallic.clamp(0.0, 1.0);
        let r = self.roughness.clamp(0.0, 1.0);
        let k = 1.0 - 0.5 * m;
        let b = self.base_color_factor;
        Phong {
            diffuse: [b[0] * k, b[1] * k, b[2] * k, b[3]],
            specular: (0.04 + 0.96 * m) * ((1.0 - r) * (1.0 - r) + 0.05),
            shininess: (2.0 / (r * r * r * r).max(1e-4) - 2.0).clamp(2.0, 512.0),
            emissive: self.emissive,
        }
    }
}

/// Texel filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    /// Nearest texel.
    Nearest,
    /// Linear.
    #[default]
    Linear,
}

/// Address mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Wrap {
    /// Repeat.
    #[default]
    Repeat,
    /// Mirrored repeat.
    MirroredRepeat,
    /// Clamp to edge.
    ClampToEdge,
}

/// Sampler state (glTF's, with its defaults: linear, mipmapped linear, repeat).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SamplerDesc {
    /// Magnification filter.
    pub mag: Filter,
    /// Minification filter.
    pub min: Filter,
    /// Filter between mip levels; `None`: level 0 only.
    pub mipmap: Option<Filter>,
    /// Address mode along u.
    pub wrap_u: Wrap,
    /// Address mode along v.
    pub wrap_v: Wrap,
}

impl Default for SamplerDesc {
    fn default() -> Self {
        SamplerDesc {
            mag: Filter::Linear,
            min: Filter::Linear,
            mipmap: Some(Filter::Linear),
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
        }
    }
}

/// Decoded image data, RGBA8 rows top first.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageData {
    /// Name (file name or generated).
    pub name: String,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// `width * height` RGBA8 texels.
    pub rgba8: Vec<u8>,
}

/// A texture: an image and how to sample it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Texture {
    /// Index into [`Scene::images`].
    pub image: usize,
    /// Sampler state.
    pub sampler: SamplerDesc,
}

/// A camera's projection (glTF's two kinds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// Perspective: vertical field of view in radians, aspect (None: the target's),
    /// near plane, far plane (None: infinite).
    Perspective {
        /// Vertical field of view, radians.
        yfov: f32,
        /// Width / height, or the target's when `None`.
        aspect: Option<f32>,
        /// Near plane distance.
        znear: f32,
        /// Far plane distance (`None`: infinite).
        zfar: Option<f32>,
    },
    /// Orthographic: half extents and planes.
    Orthographic {
        /// Half width.
        xmag: f32,
        /// Half height.
        ymag: f32,
        /// Near plane.
        znear: f32,
        /// Far plane.
        zfar: f32,
    },
}

/// A camera; it looks down its node's -Z with +Y up.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    /// Name.
    pub name: String,
    /// Projection.
    pub projection: Projection,
}

/// The kind of a punctual light (KHR_lights_punctual).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LightKind {
    /// Parallel rays along the node's -Z.
    Directional,
    /// A point light.
    Point,
    /// A spot light along -Z with cone angles in radians.
    Spot {
        /// Full intensity inside this angle.
        inner_cone: f32,
        /// Zero outside this angle.
        outer_cone: f32,
    },
}

/// A punctual light.
#[derive(Debug, Clone, PartialEq)]
pub struct Light {
    /// Name.
    pub name: String,
    /// Kind and cone.
    pub kind: LightKind,
    /// Linear RGB colour.
    pub color: [f32; 3],
    /// Intensity (the Phong pass multiplies colour by it).
    pub intensity: f32,
    /// Range of influence (`None`: infinite).
    pub range: Option<f32>,
}

/// A node of the hierarchy.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Name.
    pub name: String,
    /// Local transform (parent from node).
    pub transform: Mat4,
    /// Child node indices.
    pub children: Vec<usize>,
    /// Mesh drawn at this node.
    pub mesh: Option<usize>,
    /// Camera at this node.
    pub camera: Option<usize>,
    /// Light at this node.
    pub light: Option<usize>,
    /// Whether the mesh is skinned (drawn in bind pose: the node transform is ignored,
    /// as the glTF spec says for skinned meshes).
    pub skinned: bool,
    /// World transform of a skinned mesh in its bind pose (the loader's
    /// `global(first joint) x inverse bind matrix`); identity when `None`.
    pub bind_pose: Option<Mat4>,
}

impl Node {
    /// A node with an identity transform and nothing attached.
    pub fn new(name: impl Into<String>) -> Node {
        Node {
            name: name.into(),
            transform: Mat4::IDENTITY,
            children: Vec::new(),
            mesh: None,
            camera: None,
            light: None,
            skinned: false,
            bind_pose: None,
        }
    }
}

/// One primitive to draw with its world transform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrawItem {
    /// Index into [`Scene::meshes`].
    pub mesh: usize,
    /// Index into that mesh's primitives.
    pub primitive: usize,
    /// World from object.
    pub world: Mat4,
}

/// A camera or light placed in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placed {
    /// Index into [`Scene::cameras`] or [`Scene::lights`].
    pub index: usize,
    /// World from node.
    pub world: Mat4,
}

/// A whole scene.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// Where it came from (file path or a generated name), for messages.
    pub source: String,
    /// Meshes.
    pub meshes: Vec<Mesh>,
    /// Materials.
    pub materials: Vec<Material>,
    /// Textures.
    pub textures: Vec<Texture>,
    /// Decoded images.
    pub images: Vec<ImageData>,
    /// Nodes.
    pub nodes: Vec<Node>,
    /// Root nodes of the displayed scene.
    pub roots: Vec<usize>,
    /// Cameras.
    pub cameras: Vec<Camera>,
    /// Lights.
    pub lights: Vec<Light>,
    /// Things the loader ignored on purpose (e.g. "skinning ignored: drawn in bind
    /// pose"), one line each, for the user.
    pub notes: Vec<String>,
}

impl Scene {
    /// Visits the hierarchy from the roots. Children listed twice or cycles are the
    /// loader's job to reject; here a depth limit of 64 stops runaway recursion.
    fn walk(&self, mut f: impl FnMut(usize, Mat4)) {
        let mut stack: Vec<(usize, Mat4, u32)> = self
            .roots
            .iter()
            .rev()
            .map(|&r| (r, Mat4::IDENTITY, 0))
            .collect();
        while let Some((n, parent, depth)) = stack.pop() {
            let Some(node) = self.nodes.get(n) else {
                continue;
            };
            let world = parent * node.transform;
            f(n, world);
            if depth < 64 {
                for &c in node.children.iter().rev() {
                    stack.push((c, world, depth + 1));
                }
            }
        }
    }

    /// Every primitive to draw, in hierarchy order, with its world transform (skinned
    /// meshes: their [`Node::bind_pose`]).
    pub fn draw_items(&self) -> Vec<DrawItem> {
        let mut out = Vec::new();
        self.walk(|n, world| {
            let node = &self.nodes[n];
            if let Some(m) = node.mesh {
                let world = if node.skinned {
                    node.bind_pose.unwrap_or(Mat4::IDENTITY)
                } else {
                    world
                };
                if let Some(mesh) = self.meshes.get(m) {
                    for p in 0..mesh.primitives.len() {
                        out.push(DrawItem {
                            mesh: m,
                            primitive: p,
                            world,
                        });
                    }
                }
            }
        });
        out
    }

    /// Cameras placed in the world, in hierarchy order.
    pub fn placed_cameras(&self) -> Vec<Placed> {
        let mut out = Vec::new();
        self.walk(|n, world| {
            if let Some(c) = self.nodes[n].camera {
                out.push(Placed { index: c, world });
            }
        });
        out
    }

    /// Lights placed in the world, in hierarchy order.
    pub fn placed_lights(&self) -> Vec<Placed> {
        let mut out = Vec::new();
        self.walk(|n, world| {
            if let Some(l) = self.nodes[n].light {
                out.push(Placed { index: l, world });
            }
        });
        out
    }

    /// World-space bounds of everything drawn.
    pub fn bounds(&self) -> Aabb {
        self.draw_items().iter().fold(Aabb::EMPTY, |acc, d| {
            acc.union(
                &self.meshes[d.mesh].primitives[d.primitive]
                    .bounds
                    .transformed(d.world),
            )
        })
    }

    /// Number of triangles drawn.
    pub fn triangle_count(&self) -> usize {
        self.draw_items()
            .iter()
            .map(|d| self.meshes[d.mesh].primitives[d.primitive].draw_count() as usize / 3)
            .sum()
    }
}
