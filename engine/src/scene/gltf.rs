//! glTF 2.0 loading: `.gltf` (JSON with external files or base64 `data:` URIs) and
//! `.glb` (the binary container) into a [`Scene`].
//!
//! The JSON is deserialised into the `gltf` crate's schema types (`gltf::json::Root`)
//! **without** its validating wrapper (which can panic on out-of-range indices); this
//! module checks every index reference itself, reads buffers, accessors and images with
//! bounds checks, and turns every problem into a [`SceneError`] naming the file and the
//! glTF path (`meshes[0].primitives[1].attributes.POSITION`). It never panics and never
//! waits on anything but regular files.
//!
//! What the loader does with the data:
//! - every primitive is expanded to [`Vertex`]: `POSITION` (float VEC3) is required;
//!   `NORMAL` absent: flat normals, one per triangle, which needs the triangle's corners
//!   unshared, so such a primitive is un-indexed (`indices` becomes `None`); `TANGENT`
//!   absent: MikkTSpace ([`super::tangents`]) with the texture coordinate set of the
//!   material's normal map; `TEXCOORD_0/1` float or normalized u8/u16; `COLOR_0` VEC3
//!   or VEC4, float or normalized u8/u16;
//! - triangle strips and fans become triangle lists; points and lines are refused
//!   ([`SceneErrorKind::UnsupportedPrimitiveMode`]);
//! - images (PNG or JPEG) are decoded to RGBA8, one [`ImageData`] per glTF image;
//! - skins and animations are ignored (with a line in [`Scene::notes`]): skinned meshes
//!   are drawn in their bind pose; morph targets likewise.
//!
//! Limits (refused with [`SceneErrorKind::TooLarge`] before anything is allocated):
//! [`MAX_ACCESSOR_COUNT`] (and [`MAX_ZERO_ACCESSOR_COUNT`]), [`MAX_IMAGE_SIDE`],
//! [`MAX_IMAGE_BYTES`], [`MAX_BUFFER_BYTES`]; and, so that a small file cannot expand to
//! gigabytes by referring to the same data many times, [`MAX_SCENE_VERTICES`] with
//! [`SCENE_VERTICES_BASE`] and [`IMAGE_EXPANSION`]. With these a load of a hostile file of
//! a few hundred kilobytes takes well under a second (about 0.35 s at worst measured,
//! release build).

use super::{
    tangents, Aabb, AlphaMode, Camera, Filter, ImageData, Light, LightKind, Material, Mesh, Node,
    Primitive, Projection, SamplerDesc, Scene, Texture, TextureRef, Vertex, Wrap,
};
use glam::{Mat4, Quat, Vec3};
use gltf::json;
use json::accessor::{ComponentType, Type as AccessorType};
use json::validation::Checked;
use std::borrow::Cow;
use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Most elements one accessor may have (2^26).
pub const MAX_ACCESSOR_COUNT: u64 = 1 << 26;
/// Most elements of an accessor without a buffer view (all zeros, or sparse): such data
/// costs nothing in the file, so it gets a lower limit (2^20).
pub const MAX_ZERO_ACCESSOR_COUNT: u64 = 1 << 20;
/// Most texels along either side of an image.
pub const MAX_IMAGE_SIDE: u32 = 16384;
/// Most bytes of one decoded RGBA8 image (256 MiB).
pub const MAX_IMAGE_BYTES: u64 = 256 << 20;
/// Most bytes of one buffer, and of the file itself (1 GiB).
pub const MAX_BUFFER_BYTES: u64 = 1 << 30;
/// Most vertices plus indices over all primitives of a scene (2^25). Below that, a
/// scene may expand to at most [`SCENE_VERTICES_BASE`] plus one element per byte of the
/// file and its buffers, so that a small file cannot make many primitives expand one
/// large (or all-zero) accessor again and again.
pub const MAX_SCENE_VERTICES: u64 = 1 << 25;
/// See [`MAX_SCENE_VERTICES`] (2^20).
pub const SCENE_VERTICES_BASE: u64 = 1 << 20;
/// All images of a scene may decode to at most [`MAX_IMAGE_BYTES`] plus this many times
/// their encoded bytes, so that many images sharing one small, highly compressed file
/// cannot decode to gigabytes.
pub const IMAGE_EXPANSION: u64 = 64;

/// The note pushed once when any node has a skin.
pub const SKINNING_NOTE: &str = "skinning ignored: skinned meshes are drawn in bind pose";

/// Why a glTF file could not be loaded: which file, where in it, and what.
///
/// Displays as `"{file}: {gltf_path}: {kind}"`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {gltf_path}: {kind}")]
pub struct SceneError {
    /// The file name (or the name given to [`load_slice`]).
    pub file: String,
    /// JSON path of the offending value (`accessors[3]`, `buffers[0].uri`, ...), or
    /// `(document)` / `(glb header)` where there is none.
    pub gltf_path: String,
    /// What went wrong.
    pub kind: SceneErrorKind,
}

/// The kinds of [`SceneError`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneErrorKind {
    /// A file (the document, a buffer, an image) could not be read.
    #[error("cannot read {}: {message}", path.display())]
    Io {
        /// The path that was tried.
        path: PathBuf,
        /// The operating system's message (or why it was not tried).
        message: String,
    },
    /// The JSON does not parse (or does not match the glTF schema's types).
    #[error("invalid JSON at line {line}, column {column}: {message}")]
    Json {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// The binary container is truncated or malformed.
    #[error("malformed GLB at byte {offset}: {message}")]
    Glb {
        /// Byte offset in the file where the problem is.
        offset: u64,
        /// What is wrong.
        message: String,
    },
    /// An index, reference or byte range points outside what it refers to. For indices
    /// `value` must be below `limit`; for byte ends (exclusive) at most `limit`; `what`
    /// says which.
    #[error("{what} {value} is out of range ({limit_what} {limit})")]
    OutOfRange {
        /// What the value is.
        what: String,
        /// The offending value.
        value: u64,
        /// What the limit is.
        limit_what: String,
        /// The limit.
        limit: u64,
    },
    /// An index value of a primitive is not below its vertex count.
    #[error(
        "index value {index} (at position {position}) is past the vertex count {vertex_count}"
    )]
    IndexPastVertexCount {
        /// The index value.
        index: u32,
        /// Its position in the index list.
        position: usize,
        /// The primitive's vertex count.
        vertex_count: usize,
    },
    /// An image in a format other than PNG and JPEG.
    #[error("unsupported image format {format} (PNG and JPEG are supported)")]
    UnsupportedImage {
        /// MIME type or format name.
        format: String,
    },
    /// A primitive mode other than triangles, triangle strips and fans.
    #[error("unsupported primitive mode {mode} (TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN are supported)")]
    UnsupportedPrimitiveMode {
        /// The mode's name and code, e.g. `LINES (1)`.
        mode: String,
    },
    /// A count or size beyond the loader's limits.
    #[error("{what} {value} is too large (limit {limit})")]
    TooLarge {
        /// What is counted.
        what: String,
        /// The count.
        value: u64,
        /// The limit.
        limit: u64,
    },
    /// A valid glTF feature this loader does not handle (a required extension, a URI
    /// scheme).
    #[error("unsupported: {what}")]
    Unsupported {
        /// What.
        what: String,
    },
    /// Any other violation of the glTF specification.
    #[error("{message}")]
    Invalid {
        /// What is wrong.
        message: String,
    },
}

type Result<T> = std::result::Result<T, SceneError>;

/// Loads a `.gltf` or `.glb` file (told apart by the GLB magic, not the extension);
/// external buffers and images resolve against the file's directory.
pub fn load(path: &Path) -> Result<Scene> {
    let file = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string());
    let fail = |kind| SceneError {
        file: file.clone(),
        gltf_path: "(document)".into(),
        kind,
    };
    let bytes = read_regular_file(path, MAX_BUFFER_BYTES)
        .map_err(|e| fail(e.into_kind(path, "the file")))?;
    let base = path.parent().unwrap_or(Path::new(""));
    load_impl(&bytes, Some(base), &file, path.display().to_string())
}

/// Loads a glTF document or GLB container held in memory. `name` stands for the file in
/// errors and [`Scene::source`]; external buffers and images resolve against `base_dir`
/// (with `None` they are an [`SceneErrorKind::Io`] error).
pub fn load_slice(bytes: &[u8], base_dir: Option<&Path>, name: &str) -> Result<Scene> {
    load_impl(bytes, base_dir, name, name.to_string())
}

fn load_impl(bytes: &[u8], base_dir: Option<&Path>, file: &str, source: String) -> Result<Scene> {
    let err = |path: &str, kind| SceneError {
        file: file.into(),
        gltf_path: path.into(),
        kind,
    };
    let (json_bytes, bin) = if bytes.starts_with(b"glTF") {
        let (j, b) = parse_glb(bytes).map_err(|k| err("(glb header)", k))?;
        // Some exporters pad the JSON chunk with NULs instead of spaces.
        let end = j.iter().rposition(|&c| c != 0).map_or(0, |p| p + 1);
        (&j[..end], b)
    } else {
        (bytes, None)
    };
    let json_bytes = json_bytes
        .strip_prefix(b"\xEF\xBB\xBF")
        .unwrap_or(json_bytes);
    let root: json::Root = serde_json::from_slice(json_bytes).map_err(|e| {
        let full = e.to_string();
        let suffix = format!(" at line {} column {}", e.line(), e.column());
        let message = full.strip_suffix(&suffix).unwrap_or(&full).to_string();
        err(
            "(document)",
            SceneErrorKind::Json {
                line: e.line(),
                column: e.column(),
                message,
            },
        )
    })?;
    let mut loader = Loader {
        file: file.to_string(),
        root: &root,
        base_dir,
        bin,
        buffers: Vec::new(),
        notes: Vec::new(),
        input_bytes: bytes.len() as u64,
        vertex_budget: MAX_SCENE_VERTICES,
        vertex_limit: MAX_SCENE_VERTICES,
    };
    loader.run(source)
}

// ---------------------------------------------------------------------------------------
// GLB container

const GLB_JSON: u32 = 0x4E4F_534A;
const GLB_BIN: u32 = 0x004E_4942;

fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Splits a GLB file into its JSON chunk and optional BIN chunk.
fn parse_glb(bytes: &[u8]) -> std::result::Result<(&[u8], Option<&[u8]>), SceneErrorKind> {
    let glb = |offset: usize, message: String| SceneErrorKind::Glb {
        offset: offset as u64,
        message,
    };
    if bytes.len() < 12 {
        return Err(glb(
            bytes.len(),
            format!(
                "the file ends inside the 12-byte header ({} bytes)",
                bytes.len()
            ),
        ));
    }
    let version = u32_at(bytes, 4).unwrap_or(0);
    if version != 2 {
        return Err(glb(
            4,
            format!("container version {version}; only version 2 is supported"),
        ));
    }
    let length = u32_at(bytes, 8).unwrap_or(0) as usize;
    if length > bytes.len() {
        return Err(glb(
            bytes.len(),
            format!(
                "the header declares {length} bytes but the file has {} (truncated)",
                bytes.len()
            ),
        ));
    }
    if length < 20 {
        return Err(glb(
            8,
            format!("the header declares {length} bytes, too few for a JSON chunk"),
        ));
    }
    let bytes = &bytes[..length];
    let mut at = 12usize;
    let mut json: Option<&[u8]> = None;
    let mut bin: Option<&[u8]> = None;
    let mut index = 0;
    while at < length {
        if length - at < 8 {
            return Err(glb(
                at,
                format!(
                    "{} trailing bytes are too few for a chunk header (8)",
                    length - at
                ),
            ));
        }
        let chunk_len = u32_at(bytes, at).unwrap_or(0) as usize;
        let chunk_type = u32_at(bytes, at + 4).unwrap_or(0);
        let start = at + 8;
        let end = start
            .checked_add(chunk_len)
            .filter(|&e| e <= length)
            .ok_or_else(|| {
                glb(
                    at,
                    format!(
                    "chunk {index} declares {chunk_len} bytes from byte {start}, past the end of \
                     the container ({length} bytes)"
                ),
                )
            })?;
        let data = &bytes[start..end];
        match (index, chunk_type) {
            (0, GLB_JSON) => json = Some(data),
            (0, other) => {
                return Err(glb(
                    at + 4,
                    format!("the first chunk has type 0x{other:08x}, not JSON"),
                ))
            }
            (_, GLB_JSON) => return Err(glb(at + 4, "a second JSON chunk".into())),
            (1, GLB_BIN) => bin = Some(data),
            (_, GLB_BIN) => {
                return Err(glb(
                    at + 4,
                    "a BIN chunk other than the second chunk".into(),
                ))
            }
            _ => {} // unknown chunk types are skipped, as the spec says
        }
        at = end;
        index += 1;
    }
    let json = json.ok_or_else(|| glb(12, "no JSON chunk".into()))?;
    Ok((json, bin))
}

// ---------------------------------------------------------------------------------------
// Files, URIs, base64

/// A file read failure, before it knows its glTF path.
enum FileError {
    Io(std::io::Error),
    NotRegular,
    TooLarge(u64, u64),
}

impl FileError {
    fn into_kind(self, path: &Path, what: &str) -> SceneErrorKind {
        match self {
            FileError::Io(e) => SceneErrorKind::Io {
                path: path.to_path_buf(),
                message: e.to_string(),
            },
            FileError::NotRegular => SceneErrorKind::Io {
                path: path.to_path_buf(),
                message: "not a regular file".into(),
            },
            FileError::TooLarge(value, limit) => SceneErrorKind::TooLarge {
                what: format!("size in bytes of {what}"),
                value,
                limit,
            },
        }
    }
}

/// Reads at most `max` bytes of a regular file (refusing larger ones when `max` is the
/// hard limit, see [`read_prefix`]).
fn read_regular_file(path: &Path, max: u64) -> std::result::Result<Vec<u8>, FileError> {
    let meta = std::fs::metadata(path).map_err(FileError::Io)?;
    if !meta.is_file() {
        return Err(FileError::NotRegular);
    }
    if meta.len() > max {
        return Err(FileError::TooLarge(meta.len(), max));
    }
    read_prefix(path, max)
}

/// Reads the first `max` bytes of a regular file (all of it if shorter).
fn read_prefix(path: &Path, max: u64) -> std::result::Result<Vec<u8>, FileError> {
    let meta = std::fs::metadata(path).map_err(FileError::Io)?;
    if !meta.is_file() {
        return Err(FileError::NotRegular);
    }
    let file = std::fs::File::open(path).map_err(FileError::Io)?;
    let mut out = Vec::with_capacity(meta.len().min(max) as usize);
    file.take(max)
        .read_to_end(&mut out)
        .map_err(FileError::Io)?;
    Ok(out)
}

/// Decodes `%XX` escapes of a relative URI.
fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = |c: u8| (c as char).to_digit(16);
            if let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Decodes standard (or URL-safe) base64; padding optional, ASCII whitespace ignored.
fn base64_decode(text: &str) -> std::result::Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(text.len() / 4 * 3 + 3);
    let mut acc = 0u32;
    let mut bits = 0u32;
    let mut padding = false;
    for (i, c) in text.bytes().enumerate() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => {
                padding = true;
                continue;
            }
            b' ' | b'\n' | b'\r' | b'\t' => continue,
            _ => {
                return Err(format!(
                    "invalid base64 character {:?} at offset {i}",
                    c as char
                ))
            }
        };
        if padding {
            return Err(format!("base64 data after '=' padding at offset {i}"));
        }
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

/// A `data:` URI's media type and payload.
fn decode_data_uri(uri: &str) -> std::result::Result<(String, Vec<u8>), SceneErrorKind> {
    let rest = &uri["data:".len()..];
    let Some((head, payload)) = rest.split_once(',') else {
        return Err(SceneErrorKind::Invalid {
            message: "data URI without a ',' before its data".into(),
        });
    };
    let Some(mime) = head.strip_suffix(";base64") else {
        return Err(SceneErrorKind::Unsupported {
            what: format!("data URI that is not base64 encoded (media type {head:?})"),
        });
    };
    let data = base64_decode(payload).map_err(|m| SceneErrorKind::Invalid {
        message: format!("data URI: {m}"),
    })?;
    Ok((mime.to_string(), data))
}

// ---------------------------------------------------------------------------------------
// The loader

struct Loader<'a> {
    file: String,
    root: &'a json::Root,
    base_dir: Option<&'a Path>,
    bin: Option<&'a [u8]>,
    buffers: Vec<Cow<'a, [u8]>>,
    notes: Vec<String>,
    input_bytes: u64,
    /// Vertices and indices the scene may still expand to, and the limit it started at.
    vertex_budget: u64,
    vertex_limit: u64,
}

/// Where an accessor's elements are.
#[derive(Clone, Copy)]
struct Layout {
    component: ComponentType,
    ty: AccessorType,
    normalized: bool,
    count: usize,
    /// Bytes of one element (with matrix column padding).
    element: usize,
    /// Buffer view, byte offset in it and stride, or `None`: zeros.
    source: Option<(usize, usize, usize)>,
}

fn component_size(c: ComponentType) -> usize {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

fn component_name(c: ComponentType) -> &'static str {
    match c {
        ComponentType::I8 => "BYTE",
        ComponentType::U8 => "UNSIGNED_BYTE",
        ComponentType::I16 => "SHORT",
        ComponentType::U16 => "UNSIGNED_SHORT",
        ComponentType::U32 => "UNSIGNED_INT",
        ComponentType::F32 => "FLOAT",
    }
}

fn type_name(t: AccessorType) -> &'static str {
    match t {
        AccessorType::Scalar => "SCALAR",
        AccessorType::Vec2 => "VEC2",
        AccessorType::Vec3 => "VEC3",
        AccessorType::Vec4 => "VEC4",
        AccessorType::Mat2 => "MAT2",
        AccessorType::Mat3 => "MAT3",
        AccessorType::Mat4 => "MAT4",
    }
}

fn type_components(t: AccessorType) -> usize {
    match t {
        AccessorType::Scalar => 1,
        AccessorType::Vec2 => 2,
        AccessorType::Vec3 => 3,
        AccessorType::Vec4 | AccessorType::Mat2 => 4,
        AccessorType::Mat3 => 9,
        AccessorType::Mat4 => 16,
    }
}

/// Bytes of one element: matrix columns start on 4-byte boundaries.
fn element_size(c: ComponentType, t: AccessorType) -> usize {
    let cs = component_size(c);
    let column = |n: usize| (n * cs).div_ceil(4) * 4;
    match t {
        AccessorType::Mat2 => 2 * column(2),
        AccessorType::Mat3 => 3 * column(3),
        AccessorType::Mat4 => 4 * column(4),
        _ => type_components(t) * cs,
    }
}

/// Component `k` of an element (vector types only) as f32, normalized if asked.
fn component_f32(bytes: &[u8], c: ComponentType, normalized: bool, k: usize) -> f32 {
    let cs = component_size(c);
    let b = &bytes[k * cs..k * cs + cs];
    match c {
        ComponentType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        ComponentType::U8 => {
            let v = b[0] as f32;
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        ComponentType::I8 => {
            let v = b[0] as i8 as f32;
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U16 => {
            let v = u16::from_le_bytes([b[0], b[1]]) as f32;
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        ComponentType::I16 => {
            let v = i16::from_le_bytes([b[0], b[1]]) as f32;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
    }
}

fn scalar_u32(bytes: &[u8], c: ComponentType) -> u32 {
    match c {
        ComponentType::U8 | ComponentType::I8 => bytes[0] as u32,
        ComponentType::U16 | ComponentType::I16 => u16::from_le_bytes([bytes[0], bytes[1]]) as u32,
        _ => u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
    }
}

fn semantic_name(s: &Checked<json::mesh::Semantic>) -> String {
    use json::mesh::Semantic;
    match s {
        Checked::Valid(Semantic::Positions) => "POSITION".into(),
        Checked::Valid(Semantic::Normals) => "NORMAL".into(),
        Checked::Valid(Semantic::Tangents) => "TANGENT".into(),
        Checked::Valid(Semantic::Colors(n)) => format!("COLOR_{n}"),
        Checked::Valid(Semantic::TexCoords(n)) => format!("TEXCOORD_{n}"),
        Checked::Valid(Semantic::Joints(n)) => format!("JOINTS_{n}"),
        Checked::Valid(Semantic::Weights(n)) => format!("WEIGHTS_{n}"),
        #[allow(unreachable_patterns)]
        _ => "(unknown attribute)".into(),
    }
}

/// Decoded image bytes a scene may still spend.
struct ImageBudget {
    left: u64,
    spent: u64,
    limit: u64,
}

/// What a primitive reads, for reusing the expansion of identical primitives.
type PrimitiveKey = (Vec<(String, usize)>, Option<usize>, u32, u32);

impl<'a> Loader<'a> {
    fn err(&self, path: impl Into<String>, kind: SceneErrorKind) -> SceneError {
        SceneError {
            file: self.file.clone(),
            gltf_path: path.into(),
            kind,
        }
    }

    fn invalid(&self, path: impl Into<String>, message: impl Into<String>) -> SceneError {
        self.err(
            path,
            SceneErrorKind::Invalid {
                message: message.into(),
            },
        )
    }

    /// Checks an index reference: `index < count`.
    fn check_ref(
        &self,
        path: impl Into<String>,
        what: &str,
        index: usize,
        count: usize,
        array: &str,
    ) -> Result<usize> {
        if index < count {
            Ok(index)
        } else {
            Err(self.err(
                path,
                SceneErrorKind::OutOfRange {
                    what: format!("{what} index"),
                    value: index as u64,
                    limit_what: format!("number of {array}"),
                    limit: count as u64,
                },
            ))
        }
    }

    fn run(&mut self, source: String) -> Result<Scene> {
        let root = self.root;
        if !root.asset.version.starts_with("2.") {
            return Err(self.err(
                "asset.version",
                SceneErrorKind::Unsupported {
                    what: format!("glTF version {:?} (2.x is)", root.asset.version),
                },
            ));
        }
        for (i, ext) in root.extensions_required.iter().enumerate() {
            if ext != "KHR_lights_punctual" {
                return Err(self.err(
                    format!("extensionsRequired[{i}]"),
                    SceneErrorKind::Unsupported {
                        what: format!("required extension {ext}"),
                    },
                ));
            }
        }
        self.check_references()?;
        self.load_buffers()?;
        let bytes = self.input_bytes + self.buffers.iter().map(|b| b.len() as u64).sum::<u64>();
        self.vertex_limit = MAX_SCENE_VERTICES.min(SCENE_VERTICES_BASE + bytes);
        self.vertex_budget = self.vertex_limit;
        self.check_buffer_views()?;
        for i in 0..root.accessors.len() {
            self.layout(i)?;
        }
        let images = self.load_images()?;
        let textures = self.textures()?;
        let materials = self.materials()?;
        let meshes = self.meshes()?;
        let cameras = self.cameras()?;
        let lights = self.lights()?;
        let (mut nodes, roots) = self.nodes()?;
        if root.nodes.iter().any(|n| n.skin.is_some()) {
            self.notes.push(SKINNING_NOTE.into());
            self.place_skinned(&mut nodes)?;
        }
        if !root.animations.is_empty() {
            self.notes.push(format!(
                "animations ignored: {} animation(s) are not played",
                root.animations.len()
            ));
        }
        Ok(Scene {
            source,
            meshes,
            materials,
            textures,
            images,
            nodes,
            roots,
            cameras,
            lights,
            notes: std::mem::take(&mut self.notes),
        })
    }

    /// Places each skinned mesh in its bind pose: `global(first joint) x its inverse bind
    /// matrix`, which is what skinning computes for every joint when the nodes' rest
    /// pose is the bind pose (then all joints give the same matrix and the weights sum
    /// to one). Without it a skinned mesh would sit in the skin's own space (CesiumMan
    /// lies on its side, Z up).
    fn place_skinned(&self, nodes: &mut [Node]) -> Result<()> {
        let root = self.root;
        let mut parent = vec![None; nodes.len()];
        for (i, n) in nodes.iter().enumerate() {
            for &c in &n.children {
                parent[c] = Some(i);
            }
        }
        let global = |mut n: usize| {
            let mut m = Mat4::IDENTITY;
            // The hierarchy has no cycles (checked): at most one step per node.
            for _ in 0..nodes.len() {
                m = nodes[n].transform * m;
                match parent[n] {
                    Some(p) => n = p,
                    None => break,
                }
            }
            m
        };
        let mut placed = Vec::new();
        for (i, n) in root.nodes.iter().enumerate() {
            let Some(s) = n.skin.map(|s| s.value()) else {
                continue;
            };
            let skin = &root.skins[s];
            let Some(&joint) = skin.joints.first() else {
                continue;
            };
            let inverse_bind = match skin.inverse_bind_matrices {
                Some(a) => {
                    let path = format!("skins[{s}].inverseBindMatrices");
                    let m = self.read_floats::<16>(
                        a.value(),
                        &path,
                        &[AccessorType::Mat4],
                        false,
                        [0.0; 16],
                    )?;
                    match m.first() {
                        Some(m) => Mat4::from_cols_array(m),
                        None => return Err(self.invalid(path, "no matrices for the skin's joints")),
                    }
                }
                None => Mat4::IDENTITY,
            };
            placed.push((i, global(joint.value()) * inverse_bind));
        }
        for (i, m) in placed {
            nodes[i].bind_pose = Some(m);
        }
        Ok(())
    }

    /// Every index reference of the document, checked before anything reads through it.
    fn check_references(&self) -> Result<()> {
        let r = self.root;
        let (n_acc, n_views, n_buffers) =
            (r.accessors.len(), r.buffer_views.len(), r.buffers.len());
        let (n_images, n_textures, n_materials) =
            (r.images.len(), r.textures.len(), r.materials.len());
        let (n_meshes, n_nodes, n_cameras, n_skins) = (
            r.meshes.len(),
            r.nodes.len(),
            r.cameras.len(),
            r.skins.len(),
        );
        let n_lights = r
            .extensions
            .as_ref()
            .and_then(|e| e.khr_lights_punctual.as_ref())
            .map_or(0, |l| l.lights.len());
        for (i, v) in r.buffer_views.iter().enumerate() {
            self.check_ref(
                format!("bufferViews[{i}].buffer"),
                "buffer",
                v.buffer.value(),
                n_buffers,
                "buffers",
            )?;
        }
        for (i, a) in r.accessors.iter().enumerate() {
            if let Some(v) = a.buffer_view {
                self.check_ref(
                    format!("accessors[{i}].bufferView"),
                    "buffer view",
                    v.value(),
                    n_views,
                    "bufferViews",
                )?;
            }
            if let Some(s) = &a.sparse {
                self.check_ref(
                    format!("accessors[{i}].sparse.indices.bufferView"),
                    "buffer view",
                    s.indices.buffer_view.value(),
                    n_views,
                    "bufferViews",
                )?;
                self.check_ref(
                    format!("accessors[{i}].sparse.values.bufferView"),
                    "buffer view",
                    s.values.buffer_view.value(),
                    n_views,
                    "bufferViews",
                )?;
            }
        }
        for (i, im) in r.images.iter().enumerate() {
            if let Some(v) = im.buffer_view {
                self.check_ref(
                    format!("images[{i}].bufferView"),
                    "buffer view",
                    v.value(),
                    n_views,
                    "bufferViews",
                )?;
            }
        }
        for (i, t) in r.textures.iter().enumerate() {
            if let Some(s) = t.sampler {
                self.check_ref(
                    format!("textures[{i}].sampler"),
                    "sampler",
                    s.value(),
                    r.samplers.len(),
                    "samplers",
                )?;
            }
            if t.source.value() == u32::MAX as usize {
                return Err(self.invalid(
                    format!("textures[{i}].source"),
                    "the texture has no source image",
                ));
            }
            self.check_ref(
                format!("textures[{i}].source"),
                "image",
                t.source.value(),
                n_images,
                "images",
            )?;
        }
        for (i, m) in r.materials.iter().enumerate() {
            let pbr = &m.pbr_metallic_roughness;
            let refs = [
                (
                    "pbrMetallicRoughness.baseColorTexture",
                    pbr.base_color_texture.as_ref().map(|t| t.index.value()),
                ),
                (
                    "pbrMetallicRoughness.metallicRoughnessTexture",
                    pbr.metallic_roughness_texture
                        .as_ref()
                        .map(|t| t.index.value()),
                ),
                (
                    "normalTexture",
                    m.normal_texture.as_ref().map(|t| t.index.value()),
                ),
                (
                    "occlusionTexture",
                    m.occlusion_texture.as_ref().map(|t| t.index.value()),
                ),
                (
                    "emissiveTexture",
                    m.emissive_texture.as_ref().map(|t| t.index.value()),
                ),
            ];
            for (name, index) in refs {
                if let Some(t) = index {
                    self.check_ref(
                        format!("materials[{i}].{name}.index"),
                        "texture",
                        t,
                        n_textures,
                        "textures",
                    )?;
                }
            }
        }
        for (mi, mesh) in r.meshes.iter().enumerate() {
            for (pi, p) in mesh.primitives.iter().enumerate() {
                let path = format!("meshes[{mi}].primitives[{pi}]");
                for (semantic, acc) in &p.attributes {
                    self.check_ref(
                        format!("{path}.attributes.{}", semantic_name(semantic)),
                        "accessor",
                        acc.value(),
                        n_acc,
                        "accessors",
                    )?;
                }
                if let Some(acc) = p.indices {
                    self.check_ref(
                        format!("{path}.indices"),
                        "accessor",
                        acc.value(),
                        n_acc,
                        "accessors",
                    )?;
                }
                if let Some(m) = p.material {
                    self.check_ref(
                        format!("{path}.material"),
                        "material",
                        m.value(),
                        n_materials,
                        "materials",
                    )?;
                }
                for (ti, t) in p.targets.iter().flatten().enumerate() {
                    for (name, acc) in [
                        ("POSITION", t.positions),
                        ("NORMAL", t.normals),
                        ("TANGENT", t.tangents),
                    ] {
                        if let Some(acc) = acc {
                            self.check_ref(
                                format!("{path}.targets[{ti}].{name}"),
                                "accessor",
                                acc.value(),
                                n_acc,
                                "accessors",
                            )?;
                        }
                    }
                }
            }
        }
        for (i, n) in r.nodes.iter().enumerate() {
            if let Some(c) = n.camera {
                self.check_ref(
                    format!("nodes[{i}].camera"),
                    "camera",
                    c.value(),
                    n_cameras,
                    "cameras",
                )?;
            }
            if let Some(m) = n.mesh {
                self.check_ref(
                    format!("nodes[{i}].mesh"),
                    "mesh",
                    m.value(),
                    n_meshes,
                    "meshes",
                )?;
            }
            if let Some(s) = n.skin {
                self.check_ref(
                    format!("nodes[{i}].skin"),
                    "skin",
                    s.value(),
                    n_skins,
                    "skins",
                )?;
            }
            for (k, c) in n.children.iter().flatten().enumerate() {
                self.check_ref(
                    format!("nodes[{i}].children[{k}]"),
                    "node",
                    c.value(),
                    n_nodes,
                    "nodes",
                )?;
            }
            if let Some(l) = n
                .extensions
                .as_ref()
                .and_then(|e| e.khr_lights_punctual.as_ref())
            {
                self.check_ref(
                    format!("nodes[{i}].extensions.KHR_lights_punctual.light"),
                    "light",
                    l.light.value(),
                    n_lights,
                    "KHR_lights_punctual lights",
                )?;
            }
        }
        for (i, s) in r.skins.iter().enumerate() {
            if let Some(a) = s.inverse_bind_matrices {
                self.check_ref(
                    format!("skins[{i}].inverseBindMatrices"),
                    "accessor",
                    a.value(),
                    n_acc,
                    "accessors",
                )?;
            }
            if let Some(n) = s.skeleton {
                self.check_ref(
                    format!("skins[{i}].skeleton"),
                    "node",
                    n.value(),
                    n_nodes,
                    "nodes",
                )?;
            }
            for (k, j) in s.joints.iter().enumerate() {
                self.check_ref(
                    format!("skins[{i}].joints[{k}]"),
                    "node",
                    j.value(),
                    n_nodes,
                    "nodes",
                )?;
            }
        }
        for (i, a) in r.animations.iter().enumerate() {
            for (k, c) in a.channels.iter().enumerate() {
                self.check_ref(
                    format!("animations[{i}].channels[{k}].sampler"),
                    "animation sampler",
                    c.sampler.value(),
                    a.samplers.len(),
                    "samplers of the animation",
                )?;
                self.check_ref(
                    format!("animations[{i}].channels[{k}].target.node"),
                    "node",
                    c.target.node.value(),
                    n_nodes,
                    "nodes",
                )?;
            }
            for (k, s) in a.samplers.iter().enumerate() {
                self.check_ref(
                    format!("animations[{i}].samplers[{k}].input"),
                    "accessor",
                    s.input.value(),
                    n_acc,
                    "accessors",
                )?;
                self.check_ref(
                    format!("animations[{i}].samplers[{k}].output"),
                    "accessor",
                    s.output.value(),
                    n_acc,
                    "accessors",
                )?;
            }
        }
        for (i, s) in r.scenes.iter().enumerate() {
            for (k, n) in s.nodes.iter().enumerate() {
                self.check_ref(
                    format!("scenes[{i}].nodes[{k}]"),
                    "node",
                    n.value(),
                    n_nodes,
                    "nodes",
                )?;
            }
        }
        if let Some(s) = r.scene {
            self.check_ref("scene", "scene", s.value(), r.scenes.len(), "scenes")?;
        }
        Ok(())
    }

    fn load_buffers(&mut self) -> Result<()> {
        let root = self.root;
        for (i, b) in root.buffers.iter().enumerate() {
            let length = b.byte_length.0;
            if length > MAX_BUFFER_BYTES {
                return Err(self.err(
                    format!("buffers[{i}].byteLength"),
                    SceneErrorKind::TooLarge {
                        what: "buffer byteLength".into(),
                        value: length,
                        limit: MAX_BUFFER_BYTES,
                    },
                ));
            }
            let uri_path = format!("buffers[{i}].uri");
            let data: Cow<'a, [u8]> = match &b.uri {
                None => match self.bin {
                    Some(bin) if i == 0 => Cow::Borrowed(bin),
                    Some(_) => return Err(self.invalid(
                        uri_path,
                        "only the first buffer may omit its uri (to refer to the GLB BIN chunk)",
                    )),
                    None => {
                        return Err(self.invalid(
                            uri_path,
                            "the buffer has no uri and the file has no GLB BIN chunk",
                        ))
                    }
                },
                Some(uri) if uri.starts_with("data:") => {
                    let (_, data) = decode_data_uri(uri).map_err(|k| self.err(&uri_path, k))?;
                    Cow::Owned(data)
                }
                Some(uri) => Cow::Owned(self.read_external(uri, &uri_path, length, false)?),
            };
            if (data.len() as u64) < length {
                return Err(self.err(
                    format!("buffers[{i}].byteLength"),
                    SceneErrorKind::OutOfRange {
                        what: "buffer byteLength".into(),
                        value: length,
                        limit_what: "bytes of its data".into(),
                        limit: data.len() as u64,
                    },
                ));
            }
            let data = match data {
                Cow::Borrowed(d) => Cow::Borrowed(&d[..length as usize]),
                Cow::Owned(mut d) => {
                    d.truncate(length as usize);
                    Cow::Owned(d)
                }
            };
            self.buffers.push(data);
        }
        Ok(())
    }

    /// Reads an external file named by a relative URI. Buffers read only their first
    /// `max` bytes; images (`whole`) refuse files over `max`.
    fn read_external(&self, uri: &str, path: &str, max: u64, whole: bool) -> Result<Vec<u8>> {
        let scheme = uri
            .split_once(':')
            .map(|(s, _)| s)
            .filter(|s| !s.contains('/'));
        if let Some(scheme) = scheme {
            return Err(self.err(
                path,
                SceneErrorKind::Unsupported {
                    what: format!("URI scheme {scheme:?} of {uri:?}"),
                },
            ));
        }
        let rel = PathBuf::from(percent_decode(uri));
        if rel.is_absolute() || uri.starts_with('/') {
            return Err(self.invalid(path, format!("the URI {uri:?} is not a relative reference")));
        }
        let Some(base) = self.base_dir else {
            return Err(self.err(
                path,
                SceneErrorKind::Io {
                    path: rel,
                    message: "an external file, but the document was loaded from memory without a base directory"
                        .into(),
                },
            ));
        };
        let full = base.join(&rel);
        let result = if whole {
            read_regular_file(&full, max)
        } else {
            read_prefix(&full, max)
        };
        result.map_err(|e| self.err(path, e.into_kind(&full, "the file")))
    }

    fn check_buffer_views(&self) -> Result<()> {
        for (i, v) in self.root.buffer_views.iter().enumerate() {
            let len = self.buffers.get(v.buffer.value()).map_or(0, |b| b.len()) as u64;
            let offset = v.byte_offset.map_or(0, |o| o.0);
            let end = offset.saturating_add(v.byte_length.0);
            if end > len {
                return Err(self.err(
                    format!("bufferViews[{i}]"),
                    SceneErrorKind::OutOfRange {
                        what: "end of the view (byteOffset + byteLength)".into(),
                        value: end,
                        limit_what: format!("byteLength of buffers[{}]", v.buffer.value()),
                        limit: len,
                    },
                ));
            }
            if let Some(s) = v.byte_stride {
                if !(4..=252).contains(&s.0) || s.0 % 4 != 0 {
                    return Err(self.invalid(
                        format!("bufferViews[{i}].byteStride"),
                        format!("byteStride {} is not a multiple of 4 in 4..=252", s.0),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The bytes of a (checked) buffer view.
    fn view_bytes(&self, view: usize) -> &[u8] {
        let Some(v) = self.root.buffer_views.get(view) else {
            return &[];
        };
        let Some(b) = self.buffers.get(v.buffer.value()) else {
            return &[];
        };
        let offset = v.byte_offset.map_or(0, |o| o.0) as usize;
        b.get(offset..offset.saturating_add(v.byte_length.0 as usize))
            .unwrap_or(&[])
    }

    /// Checks accessor `i` against its buffer view and the limits.
    fn layout(&self, i: usize) -> Result<Layout> {
        let path = format!("accessors[{i}]");
        self.check_ref(&path, "accessor", i, self.root.accessors.len(), "accessors")?;
        let a = &self.root.accessors[i];
        let component = match a.component_type {
            Checked::Valid(c) => c.0,
            Checked::Invalid => {
                return Err(
                    self.invalid(format!("{path}.componentType"), "not a glTF component type")
                )
            }
        };
        let ty = match a.type_ {
            Checked::Valid(t) => t,
            Checked::Invalid => {
                return Err(self.invalid(format!("{path}.type"), "not a glTF accessor type"))
            }
        };
        let count = a.count.0;
        let limit = if a.buffer_view.is_some() {
            MAX_ACCESSOR_COUNT
        } else {
            MAX_ZERO_ACCESSOR_COUNT
        };
        if count > limit {
            return Err(self.err(
                &path,
                SceneErrorKind::TooLarge {
                    what: "accessor count".into(),
                    value: count,
                    limit,
                },
            ));
        }
        if count == 0 {
            return Err(self.invalid(&path, "accessor count is 0 (must be at least 1)"));
        }
        let element = element_size(component, ty);
        let source = match a.buffer_view {
            None => None,
            Some(v) => {
                let view = &self.root.buffer_views[v.value()];
                let view_len = view.byte_length.0;
                let stride = view.byte_stride.map_or(element, |s| s.0);
                if stride < element {
                    return Err(self.invalid(
                        &path,
                        format!(
                            "byteStride {stride} of bufferViews[{}] is less than the element size {element}",
                            v.value()
                        ),
                    ));
                }
                let offset = a.byte_offset.map_or(0, |o| o.0);
                // count <= 2^26 and stride <= 252: no overflow in u64.
                let end = offset.saturating_add(stride as u64 * (count - 1) + element as u64);
                if end > view_len {
                    return Err(self.err(
                        &path,
                        SceneErrorKind::OutOfRange {
                            what: "end of the accessor's data (byteOffset + stride x (count - 1) + element size)"
                                .into(),
                            value: end,
                            limit_what: format!("byteLength of bufferViews[{}]", v.value()),
                            limit: view_len,
                        },
                    ));
                }
                Some((v.value(), offset as usize, stride))
            }
        };
        if let Some(s) = &a.sparse {
            let sc = s.count.0;
            if sc == 0 || sc > count {
                return Err(self.err(
                    format!("{path}.sparse.count"),
                    SceneErrorKind::OutOfRange {
                        what: "sparse count".into(),
                        value: sc,
                        limit_what: "accessor count".into(),
                        limit: count,
                    },
                ));
            }
            let ic = match s.indices.component_type {
                Checked::Valid(c)
                    if matches!(
                        c.0,
                        ComponentType::U8 | ComponentType::U16 | ComponentType::U32
                    ) =>
                {
                    c.0
                }
                _ => {
                    return Err(self.invalid(
                        format!("{path}.sparse.indices.componentType"),
                        "sparse indices must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT",
                    ))
                }
            };
            for (name, view, offset, size) in [
                (
                    "indices",
                    s.indices.buffer_view.value(),
                    s.indices.byte_offset.0,
                    component_size(ic),
                ),
                (
                    "values",
                    s.values.buffer_view.value(),
                    s.values.byte_offset.0,
                    element,
                ),
            ] {
                let view_len = self.root.buffer_views[view].byte_length.0;
                let end = offset.saturating_add(sc * size as u64);
                if end > view_len {
                    return Err(self.err(
                        format!("{path}.sparse.{name}"),
                        SceneErrorKind::OutOfRange {
                            what: format!("end of the sparse {name} (byteOffset + count x size)"),
                            value: end,
                            limit_what: format!("byteLength of bufferViews[{view}]"),
                            limit: view_len,
                        },
                    ));
                }
            }
        }
        Ok(Layout {
            component,
            ty,
            normalized: a.normalized,
            count: count as usize,
            element,
            source,
        })
    }

    /// Reads every element of accessor `i` through `decode`, sparse substitution applied.
    fn read<T>(&self, i: usize, layout: &Layout, decode: impl Fn(&[u8]) -> T) -> Result<Vec<T>> {
        let path = format!("accessors[{i}]");
        let mut out = match layout.source {
            Some((view, offset, stride)) => {
                let bytes = self.view_bytes(view);
                let mut out = Vec::with_capacity(layout.count);
                for k in 0..layout.count {
                    let at = offset + k * stride;
                    let Some(e) = bytes.get(at..at + layout.element) else {
                        return Err(self.invalid(&path, "accessor data outside its buffer view"));
                    };
                    out.push(decode(e));
                }
                out
            }
            None => {
                let zeros = vec![0u8; layout.element];
                (0..layout.count).map(|_| decode(&zeros)).collect()
            }
        };
        if let Some(s) = self.root.accessors.get(i).and_then(|a| a.sparse.as_ref()) {
            let ic = match s.indices.component_type {
                Checked::Valid(c) => c.0,
                Checked::Invalid => ComponentType::U32,
            };
            let isize = component_size(ic);
            let ibytes = self.view_bytes(s.indices.buffer_view.value());
            let vbytes = self.view_bytes(s.values.buffer_view.value());
            let (ioff, voff) = (
                s.indices.byte_offset.0 as usize,
                s.values.byte_offset.0 as usize,
            );
            for k in 0..s.count.0 as usize {
                let (Some(ib), Some(vb)) = (
                    ibytes.get(ioff + k * isize..ioff + (k + 1) * isize),
                    vbytes.get(voff + k * layout.element..voff + (k + 1) * layout.element),
                ) else {
                    return Err(self.invalid(
                        format!("{path}.sparse"),
                        "sparse data outside its buffer view",
                    ));
                };
                let index = scalar_u32(ib, ic) as usize;
                let count = out.len();
                let Some(slot) = out.get_mut(index) else {
                    return Err(self.err(
                        format!("{path}.sparse.indices"),
                        SceneErrorKind::OutOfRange {
                            what: "sparse index".into(),
                            value: index as u64,
                            limit_what: "accessor count".into(),
                            limit: count as u64,
                        },
                    ));
                };
                *slot = decode(vb);
            }
        }
        Ok(out)
    }

    /// Reads accessor `i` as `N`-component floats. `types` lists the allowed accessor
    /// types (with fewer than `N` components the rest are `fill`); `ints` allows
    /// normalized unsigned byte/short components beside FLOAT.
    fn read_floats<const N: usize>(
        &self,
        i: usize,
        path: &str,
        types: &[AccessorType],
        ints: bool,
        fill: [f32; N],
    ) -> Result<Vec<[f32; N]>> {
        let layout = self.layout(i)?;
        let ok_component = match layout.component {
            ComponentType::F32 => true,
            ComponentType::U8 | ComponentType::U16 => ints && layout.normalized,
            _ => false,
        };
        if !types.contains(&layout.ty) || !ok_component {
            let allowed: Vec<&str> = types.iter().map(|&t| type_name(t)).collect();
            return Err(self.invalid(
                path,
                format!(
                    "accessors[{i}] is {} {}{}; expected {} of FLOAT{}",
                    type_name(layout.ty),
                    if layout.normalized { "normalized " } else { "" },
                    component_name(layout.component),
                    allowed.join(" or "),
                    if ints {
                        " or normalized UNSIGNED_BYTE / UNSIGNED_SHORT"
                    } else {
                        ""
                    },
                ),
            ));
        }
        let n = type_components(layout.ty).min(N);
        let (c, norm) = (layout.component, layout.normalized);
        self.read(i, &layout, |e| {
            let mut v = fill;
            for (k, slot) in v.iter_mut().enumerate().take(n) {
                *slot = component_f32(e, c, norm, k);
            }
            v
        })
    }

    fn read_indices(&self, i: usize, path: &str) -> Result<Vec<u32>> {
        let layout = self.layout(i)?;
        if layout.ty != AccessorType::Scalar
            || !matches!(
                layout.component,
                ComponentType::U8 | ComponentType::U16 | ComponentType::U32
            )
        {
            return Err(self.invalid(
                path,
                format!(
                    "accessors[{i}] is {} {}; indices must be SCALAR UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT",
                    type_name(layout.ty),
                    component_name(layout.component)
                ),
            ));
        }
        let c = layout.component;
        self.read(i, &layout, |e| scalar_u32(e, c))
    }

    fn load_images(&self) -> Result<Vec<ImageData>> {
        let root = self.root;
        let mut out = Vec::with_capacity(root.images.len());
        let mut budget = ImageBudget {
            left: MAX_IMAGE_BYTES,
            spent: 0,
            limit: MAX_IMAGE_BYTES,
        };
        for (i, im) in root.images.iter().enumerate() {
            let (bytes, declared, file_name): (Cow<[u8]>, Option<String>, Option<String>) =
                match (&im.uri, im.buffer_view) {
                    (Some(uri), _) if uri.starts_with("data:") => {
                        let (mime, data) = decode_data_uri(uri)
                            .map_err(|k| self.err(format!("images[{i}].uri"), k))?;
                        (Cow::Owned(data), Some(mime), None)
                    }
                    (Some(uri), _) => {
                        let data =
                            self.read_external(uri, &format!("images[{i}].uri"), 256 << 20, true)?;
                        let name = percent_decode(uri).rsplit('/').next().map(str::to_string);
                        (Cow::Owned(data), None, name)
                    }
                    (None, Some(v)) => (
                        Cow::Borrowed(self.view_bytes(v.value())),
                        im.mime_type.as_ref().map(|m| m.0.clone()),
                        None,
                    ),
                    (None, None) => {
                        return Err(self.invalid(
                            format!("images[{i}]"),
                            "the image has neither a uri nor a bufferView",
                        ))
                    }
                };
            let name = im
                .name
                .clone()
                .or(file_name)
                .unwrap_or_else(|| format!("image{i}"));
            out.push(self.decode_image(i, &bytes, declared.as_deref(), name, &mut budget)?);
        }
        Ok(out)
    }

    fn decode_image(
        &self,
        i: usize,
        bytes: &[u8],
        declared: Option<&str>,
        name: String,
        budget: &mut ImageBudget,
    ) -> Result<ImageData> {
        use image::ImageFormat;
        let path = format!("images[{i}]");
        let unsupported =
            |format: String| self.err(&path, SceneErrorKind::UnsupportedImage { format });
        let format = match image::guess_format(bytes) {
            Ok(f @ (ImageFormat::Png | ImageFormat::Jpeg)) => f,
            Ok(other) => return Err(unsupported(other.to_mime_type().to_string())),
            Err(_) => match declared {
                Some(m)
                    if !m.is_empty()
                        && m != "application/octet-stream"
                        && m != "image/png"
                        && m != "image/jpeg" =>
                {
                    return Err(unsupported(m.to_string()))
                }
                Some(m) if m == "image/png" || m == "image/jpeg" => {
                    return Err(self.invalid(
                        &path,
                        format!("the data is not a {m} image (no PNG or JPEG signature)"),
                    ))
                }
                _ => {
                    return Err(unsupported(
                        "unrecognised data (no PNG or JPEG signature)".into(),
                    ))
                }
            },
        };
        let decode_error = |e: image::ImageError| match e {
            image::ImageError::Limits(_) => self.err(
                &path,
                SceneErrorKind::TooLarge {
                    what: "decoded image bytes".into(),
                    value: u64::MAX,
                    limit: MAX_IMAGE_BYTES,
                },
            ),
            other => self.invalid(
                &path,
                format!("cannot decode the {} image: {other}", format.to_mime_type()),
            ),
        };
        let reader = || image::ImageReader::with_format(std::io::Cursor::new(bytes), format);
        let (w, h) = reader().into_dimensions().map_err(decode_error)?;
        let side = w.max(h);
        if side > MAX_IMAGE_SIDE {
            return Err(self.err(
                &path,
                SceneErrorKind::TooLarge {
                    what: format!("side of a {w} x {h} image"),
                    value: side as u64,
                    limit: MAX_IMAGE_SIDE as u64,
                },
            ));
        }
        let decoded = w as u64 * h as u64 * 4;
        if decoded > MAX_IMAGE_BYTES {
            return Err(self.err(
                &path,
                SceneErrorKind::TooLarge {
                    what: format!("decoded RGBA8 bytes of a {w} x {h} image"),
                    value: decoded,
                    limit: MAX_IMAGE_BYTES,
                },
            ));
        }
        let grant = IMAGE_EXPANSION.saturating_mul(bytes.len() as u64);
        budget.left = budget.left.saturating_add(grant);
        budget.limit = budget.limit.saturating_add(grant);
        if decoded > budget.left {
            return Err(self.err(
                &path,
                SceneErrorKind::TooLarge {
                    what: "decoded RGBA8 bytes of all images (the limit is 256 MiB plus 64 \
                           times their encoded bytes)"
                        .into(),
                    value: budget.spent + decoded,
                    limit: budget.limit,
                },
            ));
        }
        budget.left -= decoded;
        budget.spent += decoded;
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_IMAGE_SIDE);
        limits.max_image_height = Some(MAX_IMAGE_SIDE);
        // The decoder's own buffer plus the RGBA8 copy.
        limits.max_alloc = Some(2 * MAX_IMAGE_BYTES);
        let mut r = reader();
        r.limits(limits);
        let img = r.decode().map_err(decode_error)?;
        let rgba = img.to_rgba8();
        let (width, height) = rgba.dimensions();
        Ok(ImageData {
            name,
            width,
            height,
            rgba8: rgba.into_raw(),
        })
    }

    fn textures(&self) -> Result<Vec<Texture>> {
        use json::texture::{MagFilter, MinFilter, WrappingMode};
        let root = self.root;
        let mut out = Vec::with_capacity(root.textures.len());
        for t in &root.textures {
            let mut sampler = SamplerDesc::default();
            if let Some(s) = t.sampler {
                let sp = s.value();
                let s = &root.samplers[sp];
                match s.mag_filter {
                    None => {}
                    Some(Checked::Valid(MagFilter::Nearest)) => sampler.mag = Filter::Nearest,
                    Some(Checked::Valid(MagFilter::Linear)) => sampler.mag = Filter::Linear,
                    Some(Checked::Invalid) => {
                        return Err(self.invalid(
                            format!("samplers[{sp}].magFilter"),
                            "not a glTF magnification filter",
                        ))
                    }
                }
                match s.min_filter {
                    None => {}
                    Some(Checked::Valid(f)) => {
                        let (min, mip) = match f {
                            MinFilter::Nearest => (Filter::Nearest, None),
                            MinFilter::Linear => (Filter::Linear, None),
                            MinFilter::NearestMipmapNearest => {
                                (Filter::Nearest, Some(Filter::Nearest))
                            }
                            MinFilter::LinearMipmapNearest => {
                                (Filter::Linear, Some(Filter::Nearest))
                            }
                            MinFilter::NearestMipmapLinear => {
                                (Filter::Nearest, Some(Filter::Linear))
                            }
                            MinFilter::LinearMipmapLinear => (Filter::Linear, Some(Filter::Linear)),
                        };
                        sampler.min = min;
                        sampler.mipmap = mip;
                    }
                    Some(Checked::Invalid) => {
                        return Err(self.invalid(
                            format!("samplers[{sp}].minFilter"),
                            "not a glTF minification filter",
                        ))
                    }
                }
                let wrap = |w: Checked<WrappingMode>, name: &str| match w {
                    Checked::Valid(WrappingMode::Repeat) => Ok(Wrap::Repeat),
                    Checked::Valid(WrappingMode::MirroredRepeat) => Ok(Wrap::MirroredRepeat),
                    Checked::Valid(WrappingMode::ClampToEdge) => Ok(Wrap::ClampToEdge),
                    Checked::Invalid => {
                        Err(self.invalid(format!("samplers[{sp}].{name}"), "not a glTF wrap mode"))
                    }
                };
                sampler.wrap_u = wrap(s.wrap_s, "wrapS")?;
                sampler.wrap_v = wrap(s.wrap_t, "wrapT")?;
            }
            out.push(Texture {
                image: t.source.value(),
                sampler,
            });
        }
        Ok(out)
    }

    fn tex_ref(&mut self, path: String, index: usize, tex_coord: u32) -> TextureRef {
        let tex_coord = if tex_coord > 1 {
            self.notes.push(format!(
                "{path}: texCoord {tex_coord} is not supported; set 0 is used"
            ));
            0
        } else {
            tex_coord
        };
        TextureRef {
            texture: index,
            tex_coord,
        }
    }

    fn materials(&mut self) -> Result<Vec<Material>> {
        use json::material::AlphaMode as A;
        let root = self.root;
        let mut out = Vec::with_capacity(root.materials.len());
        for (i, m) in root.materials.iter().enumerate() {
            let pbr = &m.pbr_metallic_roughness;
            let alpha_mode = match m.alpha_mode {
                Checked::Valid(A::Opaque) => AlphaMode::Opaque,
                Checked::Valid(A::Mask) => AlphaMode::Mask(m.alpha_cutoff.map_or(0.5, |c| c.0)),
                Checked::Valid(A::Blend) => AlphaMode::Blend,
                Checked::Invalid => {
                    return Err(self.invalid(
                        format!("materials[{i}].alphaMode"),
                        "alphaMode must be OPAQUE, MASK or BLEND",
                    ))
                }
            };
            let base_color_texture = pbr.base_color_texture.as_ref().map(|t| {
                self.tex_ref(
                    format!("materials[{i}].pbrMetallicRoughness.baseColorTexture"),
                    t.index.value(),
                    t.tex_coord,
                )
            });
            let normal_texture = m.normal_texture.as_ref().map(|t| {
                self.tex_ref(
                    format!("materials[{i}].normalTexture"),
                    t.index.value(),
                    t.tex_coord,
                )
            });
            out.push(Material {
                name: m.name.clone().unwrap_or_else(|| format!("material{i}")),
                base_color_factor: pbr.base_color_factor.0,
                base_color_texture,
                normal_texture,
                normal_scale: m.normal_texture.as_ref().map_or(1.0, |t| t.scale),
                metallic: pbr.metallic_factor.0,
                roughness: pbr.roughness_factor.0,
                emissive: m.emissive_factor.0,
                double_sided: m.double_sided,
                alpha_mode,
                // KHR_materials_unlit is not read: glTF materials are lit.
                unlit: false,
            });
        }
        Ok(out)
    }

    fn meshes(&mut self) -> Result<Vec<Mesh>> {
        let root = self.root;
        let mut out: Vec<Mesh> = Vec::with_capacity(root.meshes.len());
        let mut done: HashMap<PrimitiveKey, (usize, usize)> = HashMap::new();
        let mut morph_note = false;
        for (mi, mesh) in root.meshes.iter().enumerate() {
            let mut primitives: Vec<Primitive> = Vec::with_capacity(mesh.primitives.len());
            for (pi, p) in mesh.primitives.iter().enumerate() {
                morph_note |= p.targets.as_ref().is_some_and(|t| !t.is_empty());
                let uv_set = p
                    .material
                    .and_then(|m| root.materials.get(m.value()))
                    .and_then(|m| m.normal_texture.as_ref())
                    .map_or(0, |t| t.tex_coord.min(1));
                let mode = match p.mode {
                    Checked::Valid(m) => m.as_gl_enum(),
                    Checked::Invalid => u32::MAX,
                };
                let key: PrimitiveKey = (
                    p.attributes
                        .iter()
                        .map(|(s, a)| (semantic_name(s), a.value()))
                        .collect(),
                    p.indices.map(|i| i.value()),
                    mode,
                    uv_set,
                );
                let material = p.material.map(|m| m.value());
                if let Some(&(m, k)) = done.get(&key) {
                    let earlier = if m == mi {
                        &primitives[k]
                    } else {
                        &out[m].primitives[k]
                    };
                    let mut copy: Primitive = earlier.clone();
                    let cost = copy.vertices.len() as u64
                        + copy.indices.as_ref().map_or(0, |i| i.len() as u64);
                    self.spend(cost, &format!("meshes[{mi}].primitives[{pi}]"))?;
                    copy.material = material;
                    primitives.push(copy);
                    continue;
                }
                let prim = self.primitive(mi, pi, p, uv_set)?;
                done.insert(key, (mi, pi));
                primitives.push(prim);
            }
            out.push(Mesh {
                name: mesh.name.clone().unwrap_or_else(|| format!("mesh{mi}")),
                primitives,
            });
        }
        if morph_note {
            self.notes
                .push("morph targets ignored: meshes are drawn with their base shape".into());
        }
        Ok(out)
    }

    fn spend(&mut self, cost: u64, path: &str) -> Result<()> {
        if cost > self.vertex_budget {
            return Err(self.err(
                path,
                SceneErrorKind::TooLarge {
                    what: "vertices and indices in the scene (at least; the limit is 2^20 \
                           plus the bytes of the file and its buffers, at most 2^25)"
                        .into(),
                    value: self.vertex_limit - self.vertex_budget + cost,
                    limit: self.vertex_limit,
                },
            ));
        }
        self.vertex_budget -= cost;
        Ok(())
    }

    fn primitive(
        &mut self,
        mi: usize,
        pi: usize,
        p: &json::mesh::Primitive,
        uv_set: u32,
    ) -> Result<Primitive> {
        use json::mesh::{Mode, Semantic};
        let path = format!("meshes[{mi}].primitives[{pi}]");
        let mode = match p.mode {
            Checked::Valid(m @ (Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan)) => m,
            Checked::Valid(m) => {
                let name = match m {
                    Mode::Points => "POINTS",
                    Mode::Lines => "LINES",
                    Mode::LineLoop => "LINE_LOOP",
                    _ => "LINE_STRIP",
                };
                return Err(self.err(
                    format!("{path}.mode"),
                    SceneErrorKind::UnsupportedPrimitiveMode {
                        mode: format!("{name} ({})", m.as_gl_enum()),
                    },
                ));
            }
            Checked::Invalid => {
                return Err(self.err(
                    format!("{path}.mode"),
                    SceneErrorKind::UnsupportedPrimitiveMode {
                        mode: "that is not a glTF mode (0..=6)".into(),
                    },
                ))
            }
        };
        let attr = |s: Semantic| p.attributes.get(&Checked::Valid(s)).map(|a| a.value());
        let attr_path = |name: &str| format!("{path}.attributes.{name}");
        let Some(pos_acc) = attr(Semantic::Positions) else {
            return Err(self.invalid(
                format!("{path}.attributes"),
                "the primitive has no POSITION attribute",
            ));
        };
        use AccessorType::{Vec2 as V2, Vec3 as V3, Vec4 as V4};
        let positions =
            self.read_floats::<3>(pos_acc, &attr_path("POSITION"), &[V3], false, [0.0; 3])?;
        let n = positions.len();
        let check_count = |name: &str, len: usize| -> Result<()> {
            if len != n {
                return Err(self.invalid(
                    attr_path(name),
                    format!("{name} has {len} elements but POSITION has {n}"),
                ));
            }
            Ok(())
        };
        let normals = match attr(Semantic::Normals) {
            Some(a) => {
                Some(self.read_floats::<3>(a, &attr_path("NORMAL"), &[V3], false, [0.0; 3])?)
            }
            None => None,
        };
        let file_tangents = match attr(Semantic::Tangents) {
            Some(a) => {
                Some(self.read_floats::<4>(a, &attr_path("TANGENT"), &[V4], false, [0.0; 4])?)
            }
            None => None,
        };
        let uv0 = match attr(Semantic::TexCoords(0)) {
            Some(a) => {
                Some(self.read_floats::<2>(a, &attr_path("TEXCOORD_0"), &[V2], true, [0.0; 2])?)
            }
            None => None,
        };
        let uv1 = match attr(Semantic::TexCoords(1)) {
            Some(a) => {
                Some(self.read_floats::<2>(a, &attr_path("TEXCOORD_1"), &[V2], true, [0.0; 2])?)
            }
            None => None,
        };
        let colors = match attr(Semantic::Colors(0)) {
            Some(a) => {
                Some(self.read_floats::<4>(a, &attr_path("COLOR_0"), &[V3, V4], true, [1.0; 4])?)
            }
            None => None,
        };
        for (name, len) in [
            ("NORMAL", normals.as_ref().map(Vec::len)),
            ("TANGENT", file_tangents.as_ref().map(Vec::len)),
            ("TEXCOORD_0", uv0.as_ref().map(Vec::len)),
            ("TEXCOORD_1", uv1.as_ref().map(Vec::len)),
            ("COLOR_0", colors.as_ref().map(Vec::len)),
        ] {
            if let Some(len) = len {
                check_count(name, len)?;
            }
        }
        let indices = match p.indices {
            Some(a) => {
                let idx_path = format!("{path}.indices");
                let idx = self.read_indices(a.value(), &idx_path)?;
                if let Some((position, &index)) =
                    idx.iter().enumerate().find(|(_, &v)| v as usize >= n)
                {
                    return Err(self.err(
                        idx_path,
                        SceneErrorKind::IndexPastVertexCount {
                            index,
                            position,
                            vertex_count: n,
                        },
                    ));
                }
                Some(idx)
            }
            None => None,
        };
        // Strips and fans become lists.
        let corners = |idx: &Option<Vec<u32>>| -> Vec<u32> {
            match idx {
                Some(i) => i.clone(),
                None => (0..n as u32).collect(),
            }
        };
        let mut indices = match mode {
            Mode::TriangleStrip => {
                let c = corners(&indices);
                let mut list = Vec::with_capacity(c.len().saturating_sub(2) * 3);
                for t in 0..c.len().saturating_sub(2) {
                    if t % 2 == 0 {
                        list.extend_from_slice(&[c[t], c[t + 1], c[t + 2]]);
                    } else {
                        list.extend_from_slice(&[c[t + 1], c[t], c[t + 2]]);
                    }
                }
                Some(list)
            }
            Mode::TriangleFan => {
                let c = corners(&indices);
                let mut list = Vec::with_capacity(c.len().saturating_sub(2) * 3);
                for t in 0..c.len().saturating_sub(2) {
                    list.extend_from_slice(&[c[0], c[t + 1], c[t + 2]]);
                }
                Some(list)
            }
            _ => indices,
        };
        let draw = indices.as_ref().map_or(n, Vec::len);
        if draw % 3 != 0 {
            self.notes.push(format!(
                "{path}: {draw} vertices drawn is not a multiple of 3; the last {} ignored",
                draw % 3
            ));
        }
        let mut vertices: Vec<Vertex> = (0..n)
            .map(|k| {
                let uv0k = uv0.as_ref().map_or([0.0; 2], |u| u[k]);
                Vertex {
                    position: positions[k],
                    normal: normals.as_ref().map_or([0.0, 0.0, 1.0], |v| v[k]),
                    tangent: file_tangents
                        .as_ref()
                        .map_or([1.0, 0.0, 0.0, 1.0], |t| t[k]),
                    uv0: uv0k,
                    uv1: uv1.as_ref().map_or(uv0k, |u| u[k]),
                    color: colors.as_ref().map_or([1.0; 4], |c| c[k]),
                }
            })
            .collect();
        if let Some(i) = &mut indices {
            i.truncate(draw - draw % 3);
        } else if draw % 3 != 0 {
            // Non-indexed: the trailing vertices are simply not drawn.
            vertices.truncate(draw - draw % 3);
        }
        if normals.is_none() {
            // Flat normals need each triangle's corners unshared: un-index.
            if let Some(idx) = indices.take() {
                self.spend(idx.len() as u64, &path)?;
                vertices = idx.iter().map(|&k| vertices[k as usize]).collect();
            } else {
                self.spend(vertices.len() as u64, &path)?;
            }
            for tri in vertices.chunks_exact_mut(3) {
                let [a, b, c] = [0, 1, 2].map(|k| Vec3::from(tri[k].position));
                let normal = (b - a).cross(c - a).normalize_or(Vec3::Z).to_array();
                for v in tri.iter_mut() {
                    v.normal = normal;
                }
            }
        } else {
            self.spend(
                vertices.len() as u64 + indices.as_ref().map_or(0, |i| i.len() as u64),
                &path,
            )?;
        }
        if file_tangents.is_none() {
            if uv0.is_some() || uv1.is_some() {
                tangents::generate(&mut vertices, indices.as_deref(), uv_set);
            } else {
                for v in &mut vertices {
                    v.tangent = tangents::perpendicular(v.normal);
                }
            }
        }
        let mut bounds = Aabb::EMPTY;
        for v in &vertices {
            bounds.grow(Vec3::from(v.position));
        }
        Ok(Primitive {
            vertices,
            indices,
            material: p.material.map(|m| m.value()),
            bounds,
        })
    }

    fn cameras(&self) -> Result<Vec<Camera>> {
        use json::camera::Type;
        let mut out = Vec::new();
        for (i, c) in self.root.cameras.iter().enumerate() {
            let projection = match (c.type_, &c.perspective, &c.orthographic) {
                (Checked::Valid(Type::Perspective), Some(p), _) => Projection::Perspective {
                    yfov: p.yfov,
                    aspect: p.aspect_ratio,
                    znear: p.znear,
                    zfar: p.zfar,
                },
                (Checked::Valid(Type::Orthographic), _, Some(o)) => Projection::Orthographic {
                    xmag: o.xmag,
                    ymag: o.ymag,
                    znear: o.znear,
                    zfar: o.zfar,
                },
                (Checked::Valid(Type::Perspective), None, _) => {
                    return Err(self.invalid(
                        format!("cameras[{i}].perspective"),
                        "a perspective camera without its perspective object",
                    ))
                }
                (Checked::Valid(Type::Orthographic), _, None) => {
                    return Err(self.invalid(
                        format!("cameras[{i}].orthographic"),
                        "an orthographic camera without its orthographic object",
                    ))
                }
                (Checked::Invalid, _, _) => {
                    return Err(self.invalid(
                        format!("cameras[{i}].type"),
                        "type must be perspective or orthographic",
                    ))
                }
            };
            out.push(Camera {
                name: c.name.clone().unwrap_or_else(|| format!("camera{i}")),
                projection,
            });
        }
        Ok(out)
    }

    fn lights(&self) -> Result<Vec<Light>> {
        use json::extensions::scene::khr_lights_punctual::Type;
        let Some(ext) = self
            .root
            .extensions
            .as_ref()
            .and_then(|e| e.khr_lights_punctual.as_ref())
        else {
            return Ok(Vec::new());
        };
        let mut out = Vec::with_capacity(ext.lights.len());
        for (i, l) in ext.lights.iter().enumerate() {
            let kind = match l.type_ {
                Checked::Valid(Type::Directional) => LightKind::Directional,
                Checked::Valid(Type::Point) => LightKind::Point,
                Checked::Valid(Type::Spot) => {
                    let (inner_cone, outer_cone) = l
                        .spot
                        .as_ref()
                        .map_or((0.0, std::f32::consts::FRAC_PI_4), |s| {
                            (s.inner_cone_angle, s.outer_cone_angle)
                        });
                    LightKind::Spot {
                        inner_cone,
                        outer_cone,
                    }
                }
                Checked::Invalid => {
                    return Err(self.invalid(
                        format!("extensions.KHR_lights_punctual.lights[{i}].type"),
                        "type must be directional, point or spot",
                    ))
                }
            };
            out.push(Light {
                name: l.name.clone().unwrap_or_else(|| format!("light{i}")),
                kind,
                color: l.color,
                intensity: l.intensity,
                range: l.range,
            });
        }
        Ok(out)
    }

    fn nodes(&mut self) -> Result<(Vec<Node>, Vec<usize>)> {
        let root = self.root;
        let count = root.nodes.len();
        let mut parent: Vec<Option<usize>> = vec![None; count];
        let mut nodes = Vec::with_capacity(count);
        for (i, n) in root.nodes.iter().enumerate() {
            let mut children = Vec::new();
            for (k, c) in n.children.iter().flatten().enumerate() {
                let c = c.value();
                let path = format!("nodes[{i}].children[{k}]");
                if c == i {
                    return Err(self.invalid(
                        path,
                        format!("nodes[{i}] lists itself as a child (a cycle)"),
                    ));
                }
                match parent[c] {
                    Some(p) if p == i => {
                        return Err(self.invalid(
                            path,
                            format!("nodes[{c}] is listed twice among the children of nodes[{i}]"),
                        ))
                    }
                    Some(p) => {
                        return Err(self.invalid(
                            path,
                            format!("nodes[{c}] is a child of both nodes[{p}] and nodes[{i}]"),
                        ))
                    }
                    None => parent[c] = Some(i),
                }
                children.push(c);
            }
            let transform = match n.matrix {
                Some(m) => Mat4::from_cols_array(&m),
                None => {
                    let t = Vec3::from(n.translation.unwrap_or([0.0; 3]));
                    let s = Vec3::from(n.scale.unwrap_or([1.0; 3]));
                    let q = n.rotation.map_or(Quat::IDENTITY, |r| {
                        let q = Quat::from_array(r.0);
                        let len = q.length();
                        if len.is_finite() && len > 1e-6 {
                            q / len
                        } else {
                            Quat::IDENTITY
                        }
                    });
                    Mat4::from_scale_rotation_translation(s, q, t)
                }
            };
            nodes.push(Node {
                name: n.name.clone().unwrap_or_else(|| format!("node{i}")),
                transform,
                children,
                mesh: n.mesh.map(|m| m.value()),
                camera: n.camera.map(|c| c.value()),
                light: n
                    .extensions
                    .as_ref()
                    .and_then(|e| e.khr_lights_punctual.as_ref())
                    .map(|l| l.light.value()),
                skinned: n.skin.is_some(),
                bind_pose: None,
            });
        }
        // With one parent each, a node is in (or under) a cycle exactly when walking
        // down from the parentless nodes never reaches it.
        let mut depth: Vec<Option<u32>> = vec![None; count];
        let mut stack: Vec<(usize, u32)> = (0..count)
            .filter(|&i| parent[i].is_none())
            .map(|i| (i, 0))
            .collect();
        let mut deepest = 0;
        while let Some((n, d)) = stack.pop() {
            depth[n] = Some(d);
            deepest = deepest.max(d);
            for &c in &nodes[n].children {
                stack.push((c, d + 1));
            }
        }
        if let Some(start) = depth.iter().position(Option::is_none) {
            // Walk up from `start` until a node repeats: that is on the cycle.
            let mut seen = vec![false; count];
            let mut at = start;
            while !seen[at] {
                seen[at] = true;
                at = parent[at].unwrap_or(at);
            }
            let mut cycle = vec![at];
            let mut k = parent[at].unwrap_or(at);
            while k != at && cycle.len() <= count {
                cycle.push(k);
                k = parent[k].unwrap_or(at);
            }
            // Parent-to-child order, starting at the lowest index.
            cycle.reverse();
            let lowest = (0..cycle.len()).min_by_key(|&k| cycle[k]).unwrap_or(0);
            cycle.rotate_left(lowest);
            let names: Vec<String> = cycle
                .iter()
                .chain(std::iter::once(&cycle[0]))
                .map(|c| format!("nodes[{c}]"))
                .collect();
            return Err(self.invalid(
                format!("nodes[{}].children", cycle[0]),
                format!("the node hierarchy has a cycle: {}", names.join(" -> ")),
            ));
        }
        if deepest > 64 {
            self.notes.push(format!(
                "node hierarchy {deepest} levels deep: nodes deeper than 64 levels are not drawn"
            ));
        }
        let scene = root.scene.map(|s| s.value()).or(if root.scenes.is_empty() {
            None
        } else {
            Some(0)
        });
        let roots: Vec<usize> = match scene {
            Some(s) => {
                let mut roots = Vec::new();
                let mut listed = vec![false; count];
                for (k, n) in root.scenes[s].nodes.iter().enumerate() {
                    let n = n.value();
                    let path = format!("scenes[{s}].nodes[{k}]");
                    if let Some(p) = parent[n] {
                        return Err(self.invalid(
                            path,
                            format!("nodes[{n}] is a scene root but also a child of nodes[{p}]"),
                        ));
                    }
                    if listed[n] {
                        return Err(self.invalid(path, format!("nodes[{n}] is listed twice")));
                    }
                    listed[n] = true;
                    roots.push(n);
                }
                roots
            }
            None => (0..count).filter(|&i| parent[i].is_none()).collect(),
        };
        Ok((nodes, roots))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_values() {
        assert_eq!(base64_decode("TWFu").unwrap(), b"Man");
        assert_eq!(base64_decode("TWE=").unwrap(), b"Ma");
        assert_eq!(base64_decode("TQ==").unwrap(), b"M");
        assert_eq!(base64_decode("TQ").unwrap(), b"M");
        assert!(base64_decode("T*==").is_err());
        assert!(base64_decode("TQ==TQ").is_err());
    }

    #[test]
    fn percent_escapes() {
        assert_eq!(percent_decode("a%20b.bin"), "a b.bin");
        assert_eq!(percent_decode("100%"), "100%");
        assert_eq!(percent_decode("x%2"), "x%2");
    }

    #[test]
    fn matrix_element_sizes() {
        assert_eq!(element_size(ComponentType::U8, AccessorType::Mat2), 8);
        assert_eq!(element_size(ComponentType::U8, AccessorType::Mat3), 12);
        assert_eq!(element_size(ComponentType::I16, AccessorType::Mat3), 24);
        assert_eq!(element_size(ComponentType::F32, AccessorType::Mat4), 64);
        assert_eq!(element_size(ComponentType::U16, AccessorType::Vec3), 6);
    }
}
