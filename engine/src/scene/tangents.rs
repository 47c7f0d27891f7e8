//! Tangent generation with MikkTSpace (the `bevy_mikktspace` crate, a safe port that
//! gives the reference C implementation's results), as glTF asks for when a primitive
//! with a normal map has no `TANGENT` attribute.
//!
//! Handedness follows glTF, not MikkTSpace's raw output: glTF puts uv (0, 0) at the
//! image's top left and its normal maps store +Y toward the image's top, so the
//! bitangent `w * cross(n, t)` must point to decreasing v, the opposite of MikkTSpace's
//! (which follows +v). The generated `w` is therefore negated, as three.js's glTF loader
//! does (`computeMikkTSpaceTangents(..., negateSign = true)`).
//!
//! MikkTSpace works per triangle corner. For indexed geometry the corners that share a
//! vertex share its position, normal and texture coordinate, so MikkTSpace welds them
//! and gives them one tangent; the vertex takes the tangent of its last corner. Corners
//! MikkTSpace leaves without a tangent (degenerate triangles with no usable neighbour)
//! get [`perpendicular`] of the normal.

use super::Vertex;
use bevy_mikktspace::{Geometry, TangentSpace};
use glam::Vec3;

/// A unit tangent perpendicular to `normal`, with handedness +1: x projected off the
/// normal, or z when the normal is (nearly) along x. Used where texture coordinates say
/// nothing about a direction.
pub fn perpendicular(normal: [f32; 3]) -> [f32; 4] {
    let n = Vec3::from(normal).normalize_or(Vec3::Z);
    let axis = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Z };
    let t = (axis - n * n.dot(axis)).normalize_or(Vec3::X);
    [t.x, t.y, t.z, 1.0]
}

/// MikkTSpace's view of a triangle list.
struct Mesh<'a> {
    vertices: &'a mut [Vertex],
    indices: Option<&'a [u32]>,
    uv_set: u32,
    triangles: usize,
}

impl Mesh<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        let corner = face * 3 + vert;
        match self.indices {
            Some(i) => i[corner] as usize,
            None => corner,
        }
    }
}

impl Geometry for Mesh<'_> {
    fn num_faces(&self) -> usize {
        self.triangles
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertices[self.vertex(face, vert)].position
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertices[self.vertex(face, vert)].normal
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let v = &self.vertices[self.vertex(face, vert)];
        if self.uv_set == 1 {
            v.uv1
        } else {
            v.uv0
        }
    }

    fn set_tangent(&mut self, tangent_space: Option<TangentSpace>, face: usize, vert: usize) {
        let v = self.vertex(face, vert);
        let normal = self.vertices[v].normal;
        let tangent = match tangent_space {
            Some(ts) => {
                let [x, y, z, w] = ts.tangent_encoded();
                let t = Vec3::new(x, y, z);
                if t.is_finite() && t.length_squared() > 1e-12 {
                    let t = t.normalize();
                    // MikkTSpace's bitangent follows +v; glTF's v runs down the image and
                    // its normal maps are "green up", so glTF's bitangent
                    // (w * cross(n, t)) points to decreasing v: the handedness flips.
                    [t.x, t.y, t.z, -w]
                } else {
                    perpendicular(normal)
                }
            }
            None => perpendicular(normal),
        };
        self.vertices[v].tangent = tangent;
    }
}

/// Fills `tangent` of every vertex a triangle uses with MikkTSpace's tangent, computed
/// from positions, normals and texture coordinate set `uv_set` (0 or 1; others use 0).
/// `indices` (a triangle list, each index `< vertices.len()`) or, when `None`, the
/// vertices in order make the triangles; a trailing partial triangle is ignored.
/// Vertices no triangle uses get [`perpendicular`] of their normal.
///
/// # Panics
/// If an index is out of range (the loader checks them first).
pub fn generate(vertices: &mut [Vertex], indices: Option<&[u32]>, uv_set: u32) {
    for v in vertices.iter_mut() {
        v.tangent = perpendicular(v.normal);
    }
    let triangles = indices.map_or(vertices.len(), |i| i.len()) / 3;
    if triangles == 0 {
        return;
    }
    let mut mesh = Mesh {
        vertices,
        indices,
        uv_set,
        triangles,
    };
    // The error type has no variants: generation cannot fail.
    let _ = bevy_mikktspace::generate_tangents(&mut mesh);
}
