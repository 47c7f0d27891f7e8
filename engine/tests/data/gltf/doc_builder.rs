//! Builds small glTF documents for the loader tests: vertex data goes into one buffer
//! embedded as a base64 `data:` URI, with one buffer view per accessor.
#![allow(dead_code)]

use serde_json::{json, Value};

/// Standard base64 with padding.
pub fn base64(bytes: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                out.push(T[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// A `data:` URI.
pub fn data_uri(mime: &str, bytes: &[u8]) -> String {
    format!("data:{mime};base64,{}", base64(bytes))
}

/// A 2x2 RGBA8 PNG: red, green / blue, white with alpha 128.
pub fn png_2x2() -> Vec<u8> {
    let img = image::RgbaImage::from_raw(2, 2, PNG_TEXELS.to_vec()).unwrap();
    let mut out = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
        .unwrap();
    out
}

/// The texels of [`png_2x2`].
pub const PNG_TEXELS: [u8; 16] = [
    255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 128,
];

pub const BYTE: u32 = 5120;
pub const UNSIGNED_BYTE: u32 = 5121;
pub const SHORT: u32 = 5122;
pub const UNSIGNED_SHORT: u32 = 5123;
pub const UNSIGNED_INT: u32 = 5125;
pub const FLOAT: u32 = 5126;

fn components(ty: &str) -> usize {
    match ty {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" => 4,
        _ => panic!("type {ty}"),
    }
}

/// A document under construction.
#[derive(Default)]
pub struct Doc {
    /// The buffer's bytes.
    pub bin: Vec<u8>,
    /// `bufferViews`.
    pub views: Vec<Value>,
    /// `accessors`.
    pub accessors: Vec<Value>,
}

impl Doc {
    pub fn new() -> Doc {
        Doc::default()
    }

    /// Appends `bytes` (4-byte aligned) as a new buffer view; returns its index.
    pub fn view(&mut self, bytes: &[u8]) -> usize {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        self.views
            .push(json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()}));
        self.bin.extend_from_slice(bytes);
        self.views.len() - 1
    }

    /// Adds an accessor over a new view holding `bytes`; returns its index.
    pub fn accessor(&mut self, bytes: &[u8], component: u32, ty: &str, normalized: bool) -> usize {
        let size = match component {
            BYTE | UNSIGNED_BYTE => 1,
            SHORT | UNSIGNED_SHORT => 2,
            _ => 4,
        };
        let count = bytes.len() / (size * components(ty));
        let view = self.view(bytes);
        let mut a =
            json!({"bufferView": view, "componentType": component, "type": ty, "count": count});
        if normalized {
            a["normalized"] = json!(true);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    pub fn floats(&mut self, ty: &str, data: &[f32]) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.accessor(&bytes, FLOAT, ty, false)
    }

    pub fn u8s(&mut self, ty: &str, data: &[u8], normalized: bool) -> usize {
        self.accessor(data, UNSIGNED_BYTE, ty, normalized)
    }

    pub fn u16s(&mut self, ty: &str, data: &[u16], normalized: bool) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.accessor(&bytes, UNSIGNED_SHORT, ty, normalized)
    }

    pub fn u32s(&mut self, ty: &str, data: &[u32]) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.accessor(&bytes, UNSIGNED_INT, ty, false)
    }

    /// `doc` with `asset`, `buffers`, `bufferViews` and `accessors` filled in (keys
    /// already in `doc` are kept).
    pub fn finish(&self, mut doc: Value) -> String {
        let o = doc.as_object_mut().expect("an object");
        o.entry("asset").or_insert(json!({"version": "2.0"}));
        if !self.bin.is_empty() {
            o.entry("buffers").or_insert(json!([{
                "byteLength": self.bin.len(),
                "uri": data_uri("application/octet-stream", &self.bin)
            }]));
            o.entry("bufferViews").or_insert(json!(self.views));
            o.entry("accessors").or_insert(json!(self.accessors));
        }
        serde_json::to_string_pretty(&doc).unwrap()
    }
}

/// Positions of a unit quad in the XY plane: (0,0), (1,0), (1,1), (0,1).
pub const QUAD: [f32; 12] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0];
/// Its two counter-clockwise triangles.
pub const QUAD_INDICES: [u32; 6] = [0, 1, 2, 0, 2, 3];
