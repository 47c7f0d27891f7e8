//! Loads the triangles of a glTF 2.0 model (.gltf with external or embedded buffers, or
//! .glb) and frames them with an automatic camera.
//!
//! Skinned meshes are drawn in their bind pose: with every joint at its bind transform,
//! `joint global * inverse bind = identity`, so the stored positions are the bind pose,
//! and the spec says a skinned mesh node's own transform is ignored. Other meshes get
//! their node's global transform.

use crate::cases::Case;
use crate::scene::Triangle;
use anyhow::{anyhow, bail, Context as _};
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

/// Decodes standard base64 (padding optional, whitespace ignored).
fn base64_decode(text: &str) -> anyhow::Result<Vec<u8>> {
    let mut out = Vec::with_capacity(text.len() * 3 / 4);
    let mut acc = 0u32;
    let mut bits = 0u32;
    for c in text.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => break,
            b' ' | b'\n' | b'\r' | b'\t' => continue,
            _ => bail!("invalid base64 character {:?} in a data URI", c as char),
        };
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Ok(out)
}

/// Decodes `%XX` escapes in a relative URI.
fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let Ok(v) = u8::from_str_radix(&uri[i + 1..i + 3], 16) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn load_buffers(
    doc: &gltf::Document,
    blob: Option<Vec<u8>>,
    base: &Path,
) -> anyhow::Result<Vec<Vec<u8>>> {
    let mut blob = blob;
    let mut buffers = Vec::new();
    for buffer in doc.buffers() {
        let mut data = match buffer.source() {
            gltf::buffer::Source::Bin => blob.take().ok_or_else(|| {
                anyhow!(
                    "buffer {} refers to a missing GLB binary chunk",
                    buffer.index()
                )
            })?,
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                let (_, payload) = uri
                    .split_once(";base64,")
                    .ok_or_else(|| anyhow!("buffer {}: data URI is not base64", buffer.index()))?;
                base64_decode(payload)?
            }
            gltf::buffer::Source::Uri(uri) => {
                let path = base.join(percent_decode(uri));
                std::fs::read(&path).with_context(|| {
                    format!("buffer {}: reading {}", buffer.index(), path.display())
                })?
            }
        };
        if data.len() < buffer.length() {
            bail!(
                "buffer {} holds {} bytes, less than its declared {}",
                buffer.index(),
                data.len(),
                buffer.length()
            );
        }
        // GLB chunks are padded to 4 bytes; the declared length is what accessors see.
        data.truncate(buffer.length());
        buffers.push(data);
    }
    Ok(buffers)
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
pub fn load(path: &Path) -> anyhow::Result<Model> {
    let bytes = std::fs::read(path).with_context(|| "cannot read the file".to_string())?;
    let gltf = gltf::Gltf::from_slice(&bytes).map_err(|e| anyhow!("not a valid glTF file: {e}"))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let gltf::Gltf { document, blob } = gltf;
    let buffers = load_buffers(&document, blob, base)?;
    let mut model = Model {
        name: path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        primitives: 0,
        positions: Vec::new(),
        colors: Vec::new(),
    };
    let roots: Vec<gltf::Node> = match document
        .default_scene()
        .or_else(|| document.scenes().next())
    {
        Some(scene) => scene.nodes().collect(),
        None => document.nodes().collect(),
    };
    let mut stack: Vec<(gltf::Node, Mat4, usize)> =
        roots.into_iter().map(|n| (n, Mat4::IDENTITY, 0)).collect();
    while let Some((node, parent, depth)) = stack.pop() {
        if depth > 256 {
            bail!("node hierarchy deeper than 256 levels (a cycle?)");
        }
        let global = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if let Some(mesh) = node.mesh() {
            let transform = if node.skin().is_some() {
                Mat4::IDENTITY
            } else {
                global
            };
            for primitive in mesh.primitives() {
                add_primitive(&mut model, &primitive, &buffers, transform)?;
            }
        }
        for child in node.children() {
            stack.push((child, global, depth + 1));
        }
    }
    if model.positions.is_empty() {
        bail!("the model has no triangles");
    }
    Ok(model)
}

fn add_primitive(
    model: &mut Model,
    primitive: &gltf::Primitive,
    buffers: &[Vec<u8>],
    transform: Mat4,
) -> anyhow::Result<()> {
    use gltf::mesh::Mode;
    let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| d.as_slice()));
    let Some(positions) = reader.read_positions() else {
        return Ok(());
    };
    let positions: Vec<Vec3> = positions
        .map(|p| transform.transform_point3(Vec3::from(p)))
        .collect();
    let colors: Option<Vec<[f32; 4]>> = reader.read_colors(0).map(|c| c.into_rgba_f32().collect());
    let indices: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..positions.len() as u32).collect(),
    };
    let triangles: Vec<[u32; 3]> = match primitive.mode() {
        Mode::Triangles => indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
        Mode::TriangleStrip => (2..indices.len())
            .map(|i| {
                if i % 2 == 0 {
                    [indices[i - 2], indices[i - 1], indices[i]]
                } else {
                    [indices[i - 1], indices[i - 2], indices[i]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..indices.len())
            .map(|i| [indices[0], indices[i - 1], indices[i]])
            .collect(),
        _ => return Ok(()), // points and lines are not part of this comparison
    };
    for tri in triangles {
        let flat = triangle_color(model.positions.len() / 3);
        for &i in &tri {
            let p = *positions
                .get(i as usize)
                .ok_or_else(|| anyhow!("index {i} out of range ({} vertices)", positions.len()))?;
            model.positions.push(p);
            model.colors.push(
                colors
                    .as_ref()
                    .and_then(|c| c.get(i as usize).copied())
                    .unwrap_or(flat),
            );
        }
    }
    model.primitives += 1;
    Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_values() {
        assert_eq!(base64_decode("TWFu").unwrap(), b"Man");
        assert_eq!(base64_decode("TWE=").unwrap(), b"Ma");
        assert_eq!(base64_decode("TQ==").unwrap(), b"M");
        assert!(base64_decode("T*==").is_err());
    }

    #[test]
    fn percent_escapes() {
        assert_eq!(percent_decode("a%20b.bin"), "a b.bin");
        assert_eq!(percent_decode("100%"), "100%");
    }
}
