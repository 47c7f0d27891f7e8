//! The glTF loader's errors: one test per kind of bad input, asserting the kind, the
//! file name and the exact glTF path in the message.

#[path = "data/gltf/doc_builder.rs"]
mod doc_builder;

use doc_builder::{data_uri, Doc, QUAD};
use engine::scene::{self, SceneError, SceneErrorKind};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

fn cesium_dir() -> PathBuf {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/fixtures/gltf/CesiumMan"
    ))
    .to_path_buf()
}

/// [`fails`], and the most bytes the loader held allocated at once while failing (on
/// this thread: the loader does not spawn threads).
fn fails_measured(text: &str) -> (SceneError, u64) {
    let mut e = None;
    let info = allocation_counter::measure(|| e = Some(fails(text)));
    (e.expect("measured"), info.bytes_max)
}

/// Loads `text` as "bad.gltf" and expects an error.
fn fails(text: &str) -> SceneError {
    match scene::load_slice(text.as_bytes(), None, "bad.gltf") {
        Ok(_) => panic!("loaded:\n{text}"),
        Err(e) => e,
    }
}

/// Checks the error's file, path and that Display is "file: path: ...".
fn check(e: &SceneError, file: &str, path: &str) {
    assert_eq!(e.file, file, "{e}");
    assert_eq!(e.gltf_path, path, "{e}");
    let shown = e.to_string();
    assert!(shown.starts_with(&format!("{file}: {path}: ")), "{shown}");
}

/// CesiumMan's external-file document, as JSON, with `edit` applied; loaded from memory
/// against the real directory.
fn cesium_edited(edit: impl FnOnce(&mut Value)) -> SceneError {
    let dir = cesium_dir().join("glTF");
    let mut v: Value =
        serde_json::from_slice(&std::fs::read(dir.join("CesiumMan.gltf")).unwrap()).unwrap();
    edit(&mut v);
    let text = serde_json::to_vec(&v).unwrap();
    scene::load_slice(&text, Some(&dir), "CesiumMan.gltf").expect_err("must fail")
}

fn triangle_doc(extra: impl FnOnce(&mut Doc, &mut Value)) -> String {
    let mut d = Doc::new();
    let pos = d.floats("VEC3", &QUAD[..9]);
    let mut doc = json!({
        "meshes": [{"primitives": [{"attributes": {"POSITION": pos}}]}],
        "nodes": [{"mesh": 0}]
    });
    extra(&mut d, &mut doc);
    d.finish(doc)
}

#[test]
fn missing_gltf_file() {
    let path = Path::new("/nonexistent-dir/missing.gltf");
    let e = scene::load(path).unwrap_err();
    check(&e, "missing.gltf", "(document)");
    match &e.kind {
        SceneErrorKind::Io { path: tried, .. } => assert_eq!(tried, path),
        k => panic!("{k:?}"),
    }
    assert!(
        e.to_string()
            .contains("cannot read /nonexistent-dir/missing.gltf"),
        "{e}"
    );
}

#[test]
fn missing_bin_buffer() {
    let e = cesium_edited(|v| v["buffers"][0]["uri"] = json!("missing_data.bin"));
    check(&e, "CesiumMan.gltf", "buffers[0].uri");
    match &e.kind {
        SceneErrorKind::Io { path, .. } => {
            assert_eq!(path, &cesium_dir().join("glTF").join("missing_data.bin"))
        }
        k => panic!("{k:?}"),
    }
    assert!(e.to_string().contains("missing_data.bin"), "{e}");
}

#[test]
fn missing_image_file() {
    let e = cesium_edited(|v| v["images"][0]["uri"] = json!("gone%20away.jpg"));
    check(&e, "CesiumMan.gltf", "images[0].uri");
    match &e.kind {
        SceneErrorKind::Io { path, .. } => {
            assert_eq!(path, &cesium_dir().join("glTF").join("gone away.jpg"))
        }
        k => panic!("{k:?}"),
    }
}

#[test]
fn external_file_without_base_dir() {
    let text = std::fs::read(cesium_dir().join("glTF/CesiumMan.gltf")).unwrap();
    let e = scene::load_slice(&text, None, "mem.gltf").unwrap_err();
    check(&e, "mem.gltf", "buffers[0].uri");
    assert!(matches!(e.kind, SceneErrorKind::Io { .. }), "{e}");
    assert!(e.to_string().contains("without a base directory"), "{e}");
}

#[test]
fn truncated_glb() {
    let glb = std::fs::read(cesium_dir().join("glTF-Binary/CesiumMan.glb")).unwrap();
    let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let bin_header = 20 + json_len;
    let glb_err = |bytes: &[u8]| -> (u64, String) {
        let e = scene::load_slice(bytes, None, "CesiumMan.glb").unwrap_err();
        check(&e, "CesiumMan.glb", "(glb header)");
        match e.kind {
            SceneErrorKind::Glb { offset, message } => (offset, message),
            k => panic!("{k:?}"),
        }
    };
    // Inside the header.
    for cut in [4, 7, 11] {
        let (offset, message) = glb_err(&glb[..cut]);
        assert_eq!(offset, cut as u64);
        assert!(message.contains("inside the 12-byte header"), "{message}");
    }
    // Inside the JSON chunk and inside the BIN chunk: the header's length says so.
    for cut in [
        16,
        20 + json_len / 2,
        bin_header + 4,
        bin_header + 8 + 1000,
        glb.len() - 1,
    ] {
        let (offset, message) = glb_err(&glb[..cut]);
        assert_eq!(offset, cut as u64);
        assert_eq!(
            message,
            format!(
                "the header declares {} bytes but the file has {cut} (truncated)",
                glb.len()
            )
        );
    }
    // The same cuts with the header's length patched to match: the chunks say so.
    let patched = |cut: usize| {
        let mut b = glb[..cut].to_vec();
        b[8..12].copy_from_slice(&(cut as u32).to_le_bytes());
        b
    };
    let (offset, message) = glb_err(&patched(20 + json_len / 2));
    assert_eq!(offset, 12);
    assert!(message.starts_with("chunk 0 declares"), "{message}");
    let (offset, message) = glb_err(&patched(bin_header + 8 + 1000));
    assert_eq!(offset, bin_header as u64);
    assert!(message.starts_with("chunk 1 declares"), "{message}");
    let (offset, message) = glb_err(&patched(bin_header + 3));
    assert_eq!(offset, bin_header as u64);
    assert!(message.contains("too few for a chunk header"), "{message}");
    // A wrong version.
    let mut v1 = glb.clone();
    v1[4] = 1;
    assert_eq!(glb_err(&v1).0, 4);
}

#[test]
fn invalid_json() {
    let e = fails("{ not json");
    check(&e, "bad.gltf", "(document)");
    match &e.kind {
        SceneErrorKind::Json {
            line,
            column,
            message,
        } => {
            assert_eq!((*line, *column), (1, 3));
            assert_eq!(message, "key must be a string");
        }
        k => panic!("{k:?}"),
    }
    assert_eq!(
        e.to_string(),
        "bad.gltf: (document): invalid JSON at line 1, column 3: key must be a string"
    );
    // Valid JSON that is not a glTF document.
    let e = fails("{\"meshes\": []}");
    assert!(matches!(e.kind, SceneErrorKind::Json { .. }), "{e}");
    assert!(e.to_string().contains("missing field `asset`"), "{e}");
}

#[test]
fn accessor_out_of_range_of_its_buffer_view() {
    let text = triangle_doc(|_, doc| {
        doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(0)
    });
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["accessors"][0]["count"] = json!(4);
    let e = fails(&v.to_string());
    check(&e, "bad.gltf", "accessors[0]");
    assert_eq!(
        e.kind,
        SceneErrorKind::OutOfRange {
            what: "end of the accessor's data (byteOffset + stride x (count - 1) + element size)"
                .into(),
            value: 48,
            limit_what: "byteLength of bufferViews[0]".into(),
            limit: 36,
        }
    );
    // A byte offset pushes it out too.
    v["accessors"][0]["count"] = json!(3);
    v["accessors"][0]["byteOffset"] = json!(4);
    let e = fails(&v.to_string());
    check(&e, "bad.gltf", "accessors[0]");
    assert!(
        matches!(
            e.kind,
            SceneErrorKind::OutOfRange {
                value: 40,
                limit: 36,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn buffer_view_out_of_range_of_its_buffer() {
    let mut v: Value = serde_json::from_str(&triangle_doc(|_, _| {})).unwrap();
    v["bufferViews"][0]["byteOffset"] = json!(8);
    let e = fails(&v.to_string());
    check(&e, "bad.gltf", "bufferViews[0]");
    assert_eq!(
        e.to_string(),
        "bad.gltf: bufferViews[0]: end of the view (byteOffset + byteLength) 44 is out of range \
         (byteLength of buffers[0] 36)"
    );
    // The buffer holds fewer bytes than it declares.
    v["bufferViews"][0]["byteOffset"] = json!(0);
    v["buffers"][0]["byteLength"] = json!(40);
    let e = fails(&v.to_string());
    check(&e, "bad.gltf", "buffers[0].byteLength");
    assert!(
        matches!(
            e.kind,
            SceneErrorKind::OutOfRange {
                value: 40,
                limit: 36,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn reference_index_out_of_range() {
    // This document panics inside gltf-json's validation (gltf 1.4.1).
    let e = fails(
        r#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":7}}]}]}"#,
    );
    check(
        &e,
        "bad.gltf",
        "meshes[0].primitives[0].attributes.POSITION",
    );
    assert_eq!(
        e.kind,
        SceneErrorKind::OutOfRange {
            what: "accessor index".into(),
            value: 7,
            limit_what: "number of accessors".into(),
            limit: 0
        }
    );
    assert_eq!(
        e.to_string(),
        "bad.gltf: meshes[0].primitives[0].attributes.POSITION: accessor index 7 is out of \
         range (number of accessors 0)"
    );
    // Other references.
    let cases: [(&str, Value); 6] = [
        ("nodes[0].mesh", json!({"nodes": [{"mesh": 3}]})),
        (
            "nodes[1].children[0]",
            json!({"nodes": [{}, {"children": [5]}]}),
        ),
        (
            "scenes[0].nodes[1]",
            json!({"nodes": [{}], "scenes": [{"nodes": [0, 1]}]}),
        ),
        ("textures[0].source", json!({"textures": [{"source": 2}]})),
        (
            "materials[0].normalTexture.index",
            json!({"materials": [{"normalTexture": {"index": 0}}]}),
        ),
        (
            "nodes[0].extensions.KHR_lights_punctual.light",
            json!({"nodes": [{"extensions": {"KHR_lights_punctual": {"light": 0}}}]}),
        ),
    ];
    for (path, doc) in cases {
        let e = fails(&Doc::new().finish(doc));
        check(&e, "bad.gltf", path);
        assert!(matches!(e.kind, SceneErrorKind::OutOfRange { .. }), "{e}");
    }
}

#[test]
fn index_value_past_the_vertex_count() {
    let text = triangle_doc(|d, doc| {
        let idx = d.u16s("SCALAR", &[0, 1, 2, 2, 1, 9], false);
        doc["meshes"][0]["primitives"][0]["indices"] = json!(idx);
    });
    let e = fails(&text);
    check(&e, "bad.gltf", "meshes[0].primitives[0].indices");
    assert_eq!(
        e.kind,
        SceneErrorKind::IndexPastVertexCount {
            index: 9,
            position: 5,
            vertex_count: 3
        }
    );
    assert_eq!(
        e.to_string(),
        "bad.gltf: meshes[0].primitives[0].indices: index value 9 (at position 5) is past the \
         vertex count 3"
    );
}

#[test]
fn unsupported_image_formats() {
    let gif = b"GIF89a\x01\x00\x01\x00\x00\x00\x00;".to_vec();
    let bmp = b"BM\x1e\x00\x00\x00\x00\x00\x00\x00\x1a\x00\x00\x00".to_vec();
    for (bytes, mime, format) in [
        (gif.clone(), "image/gif", "image/gif"),
        (bmp, "image/bmp", "image/bmp"),
        (gif, "application/octet-stream", "image/gif"),
    ] {
        let e = fails(&Doc::new().finish(json!({"images": [{"uri": data_uri(mime, &bytes)}]})));
        check(&e, "bad.gltf", "images[0]");
        assert_eq!(
            e.kind,
            SceneErrorKind::UnsupportedImage {
                format: format.into()
            }
        );
    }
    // KTX2 in a buffer view, named by its mimeType.
    let mut d = Doc::new();
    let view = d.view(b"\xABKTX 20\xBB\r\n\x1A\n0000");
    let e = fails(&d.finish(json!({"images": [{"bufferView": view, "mimeType": "image/ktx2"}]})));
    check(&e, "bad.gltf", "images[0]");
    assert_eq!(
        e.kind,
        SceneErrorKind::UnsupportedImage {
            format: "image/ktx2".into()
        }
    );
    assert_eq!(
        e.to_string(),
        "bad.gltf: images[0]: unsupported image format image/ktx2 (PNG and JPEG are supported)"
    );
    // A PNG signature with garbage after it: a decode error.
    let e =
        fails(&Doc::new().finish(
            json!({"images": [{"uri": data_uri("image/png", b"\x89PNG\r\n\x1a\n garbage")}]}),
        ));
    check(&e, "bad.gltf", "images[0]");
    assert!(matches!(e.kind, SceneErrorKind::Invalid { .. }), "{e}");
}

#[test]
fn unsupported_primitive_mode() {
    let text = triangle_doc(|_, doc| doc["meshes"][0]["primitives"][0]["mode"] = json!(1));
    let e = fails(&text);
    check(&e, "bad.gltf", "meshes[0].primitives[0].mode");
    assert_eq!(
        e.kind,
        SceneErrorKind::UnsupportedPrimitiveMode {
            mode: "LINES (1)".into()
        }
    );
    let text = triangle_doc(|_, doc| doc["meshes"][0]["primitives"][0]["mode"] = json!(0));
    assert_eq!(
        fails(&text).kind,
        SceneErrorKind::UnsupportedPrimitiveMode {
            mode: "POINTS (0)".into()
        }
    );
}

#[test]
fn absurd_counts() {
    let mut v: Value = serde_json::from_str(&triangle_doc(|_, _| {})).unwrap();
    v["accessors"][0]["count"] = json!(4_000_000_000u64);
    let text = v.to_string();
    // Rejected before anything is allocated for it (48 GB of positions): the loader
    // holds at most a small multiple of the document's size.
    let (e, peak) = fails_measured(&text);
    assert!(peak < 64 * 1024, "peak {peak} bytes");
    check(&e, "bad.gltf", "accessors[0]");
    assert_eq!(
        e.kind,
        SceneErrorKind::TooLarge {
            what: "accessor count".into(),
            value: 4_000_000_000,
            limit: 1 << 26
        }
    );
    // Without a buffer view (zeros) the limit is lower.
    v["accessors"][0]["count"] = json!(2_000_000);
    v["accessors"][0]
        .as_object_mut()
        .unwrap()
        .remove("bufferView");
    let e = fails(&v.to_string());
    check(&e, "bad.gltf", "accessors[0]");
    assert!(
        matches!(
            e.kind,
            SceneErrorKind::TooLarge {
                limit: 1_048_576,
                ..
            }
        ),
        "{e}"
    );
    // A buffer of 2^40 bytes.
    v["buffers"][0]["byteLength"] = json!(1u64 << 40);
    let e = fails(&v.to_string());
    check(&e, "bad.gltf", "buffers[0].byteLength");
    assert!(matches!(e.kind, SceneErrorKind::TooLarge { .. }), "{e}");
}

/// CRC-32 (IEEE) as PNG chunks use it.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

#[test]
fn absurd_image_size() {
    // A PNG whose header claims 20000 x 2 texels (CRC fixed up), and one with
    // 8192 x 16384 (within the side limit, 512 MiB decoded).
    for (w, h, what) in [
        (20000u32, 2u32, "side of a 20000 x 2 image"),
        (8192, 16384, "decoded RGBA8 bytes of a 8192 x 16384 image"),
    ] {
        let mut png = doc_builder::png_2x2();
        png[16..20].copy_from_slice(&w.to_be_bytes());
        png[20..24].copy_from_slice(&h.to_be_bytes());
        let crc = crc32(&png[12..29]);
        png[29..33].copy_from_slice(&crc.to_be_bytes());
        let text = Doc::new().finish(json!({"images": [{"uri": data_uri("image/png", &png)}]}));
        let (e, peak) = fails_measured(&text);
        // Rejected from the PNG header, before the pixels are decoded: the loader holds
        // the document and the PNG decoder's fixed buffers (measured: 152,202 bytes for
        // both sizes), not the pixels (160,000 bytes for 20000 x 2, which would take the
        // peak past this bound; 512 MiB for 8192 x 16384).
        assert!(peak < 192 * 1024, "{what}: peak {peak} bytes");
        check(&e, "bad.gltf", "images[0]");
        match e.kind {
            SceneErrorKind::TooLarge { what: got, .. } => assert_eq!(got, what),
            k => panic!("{k:?}"),
        }
    }
}

#[test]
fn hierarchy_cycles_and_two_parents() {
    let e = fails(
        &Doc::new()
            .finish(json!({"nodes": [{"children": [1]}, {"children": [2]}, {"children": [1]}]})),
    );
    check(&e, "bad.gltf", "nodes[2].children[0]");
    assert_eq!(
        e.kind,
        SceneErrorKind::Invalid {
            message: "nodes[1] is a child of both nodes[0] and nodes[2]".into()
        }
    );
    let e = fails(&Doc::new().finish(json!({"nodes": [{}, {"children": [2]}, {"children": [1]}]})));
    check(&e, "bad.gltf", "nodes[1].children");
    assert_eq!(
        e.kind,
        SceneErrorKind::Invalid {
            message: "the node hierarchy has a cycle: nodes[1] -> nodes[2] -> nodes[1]".into()
        }
    );
    let e = fails(&Doc::new().finish(json!({"nodes": [{"children": [0]}]})));
    check(&e, "bad.gltf", "nodes[0].children[0]");
    let e = fails(&Doc::new().finish(json!({"nodes": [{"children": [1, 1]}, {}]})));
    check(&e, "bad.gltf", "nodes[0].children[1]");
    let e = fails(
        &Doc::new().finish(json!({"nodes": [{"children": [1]}, {}], "scenes": [{"nodes": [1]}]})),
    );
    check(&e, "bad.gltf", "scenes[0].nodes[0]");
}

#[test]
fn other_spec_violations() {
    // No POSITION.
    let text = triangle_doc(|d, doc| {
        let n = d.floats("VEC3", &[0.0; 9]);
        doc["meshes"][0]["primitives"][0]["attributes"] = json!({"NORMAL": n});
    });
    let e = fails(&text);
    check(&e, "bad.gltf", "meshes[0].primitives[0].attributes");
    // POSITION of the wrong type.
    let text = triangle_doc(|d, doc| {
        let p = d.u16s("VEC3", &[0; 9], false);
        doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(p);
    });
    let e = fails(&text);
    check(
        &e,
        "bad.gltf",
        "meshes[0].primitives[0].attributes.POSITION",
    );
    assert_eq!(
        e.to_string(),
        "bad.gltf: meshes[0].primitives[0].attributes.POSITION: accessors[1] is VEC3 \
         UNSIGNED_SHORT; expected VEC3 of FLOAT"
    );
    // Attribute counts that differ.
    let text = triangle_doc(|d, doc| {
        let n = d.floats("VEC3", &[0.0; 6]);
        doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(n);
    });
    let e = fails(&text);
    check(&e, "bad.gltf", "meshes[0].primitives[0].attributes.NORMAL");
    // A required extension.
    let e =
        fails(&Doc::new().finish(json!({"extensionsRequired": ["KHR_draco_mesh_compression"]})));
    check(&e, "bad.gltf", "extensionsRequired[0]");
    assert_eq!(
        e.kind,
        SceneErrorKind::Unsupported {
            what: "required extension KHR_draco_mesh_compression".into()
        }
    );
    // Bad base64.
    let e = fails(&Doc::new().finish(
        json!({"buffers": [{"byteLength": 3, "uri": "data:application/octet-stream;base64,AB*D"}]}),
    ));
    check(&e, "bad.gltf", "buffers[0].uri");
    assert!(
        e.to_string()
            .contains("invalid base64 character '*' at offset 2"),
        "{e}"
    );
    // A URI scheme.
    let e = fails(
        &Doc::new()
            .finish(json!({"buffers": [{"byteLength": 3, "uri": "http://example.invalid/a.bin"}]})),
    );
    check(&e, "bad.gltf", "buffers[0].uri");
    assert!(matches!(e.kind, SceneErrorKind::Unsupported { .. }), "{e}");
    // A byte stride below the element size.
    let mut v: Value = serde_json::from_str(&triangle_doc(|_, _| {})).unwrap();
    v["bufferViews"][0]["byteStride"] = json!(8);
    let e = fails(&v.to_string());
    check(&e, "bad.gltf", "accessors[0]");
    // glTF 1.0.
    let e = fails(r#"{"asset": {"version": "1.0"}}"#);
    check(&e, "bad.gltf", "asset.version");
}

#[test]
fn small_files_cannot_amplify_without_bound() {
    // 40 primitives expanding the same 2^20 all-zero accessors.
    let n = 1 << 20;
    let prims: Vec<Value> = (0..40)
        .map(|_| json!({"attributes": {"POSITION": 0, "NORMAL": 1}}))
        .collect();
    let doc = |prims: &[Value]| {
        Doc::new().finish(json!({
            "accessors": [{"componentType": 5126, "type": "VEC3", "count": n},
                          {"componentType": 5126, "type": "VEC3", "count": n}],
            "meshes": [{"primitives": prims}]
        }))
    };
    let (e, peak) = fails_measured(&doc(&prims));
    // The second primitive is refused once its accessors are read, before it is expanded:
    // the 40-primitive file holds less than two expanded primitives (measured: 151 MB
    // against 101 MB for the first primitive alone; without the limit, 40 times that).
    let one = allocation_counter::measure(|| {
        scene::load_slice(doc(&prims[..1]).as_bytes(), None, "one.gltf").expect("one primitive");
    });
    assert!(
        peak < 2 * one.bytes_max,
        "peak {peak} bytes, one primitive {}",
        one.bytes_max
    );
    check(&e, "bad.gltf", "meshes[0].primitives[1]");
    assert!(
        matches!(
            e.kind,
            SceneErrorKind::TooLarge {
                value: 2_097_150,
                ..
            }
        ),
        "{e}"
    );
    // 200 images sharing one 16 KiB PNG that decodes to 16 MiB.
    let mut png = Vec::new();
    image::RgbaImage::new(2048, 2048)
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    let mut d = Doc::new();
    let view = d.view(&png);
    let images: Vec<Value> = (0..200)
        .map(|_| json!({"bufferView": view, "mimeType": "image/png"}))
        .collect();
    let (e, peak) = fails_measured(&d.finish(json!({"images": images})));
    // The loader stops at its budget (the error's limit): it holds at most that many
    // decoded bytes, plus what decoding one more image takes (measured: one image alone).
    let mut d1 = Doc::new();
    let view1 = d1.view(&png);
    let single = d1.finish(json!({"images": [{"bufferView": view1, "mimeType": "image/png"}]}));
    let one = allocation_counter::measure(|| {
        scene::load_slice(single.as_bytes(), None, "one.gltf").expect("one image");
    });
    let SceneErrorKind::TooLarge { limit, .. } = e.kind else {
        panic!("{e}")
    };
    assert!(
        peak <= limit + one.bytes_max,
        "peak {peak} bytes, budget {limit}, one image {}",
        one.bytes_max
    );
    assert!(e.gltf_path.starts_with("images["), "{e}");
    assert!(
        e.to_string().contains("decoded RGBA8 bytes of all images"),
        "{e}"
    );
}
