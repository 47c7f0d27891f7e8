//! Mutation test of the glTF loader: many deterministic mutants (bytes flipped,
//! truncated, spliced, JSON numbers replaced by edge values) of the three CesiumMan
//! containers and of small hand-written documents. Every load must return (Ok or a
//! typed error) without panicking, holding at most [`load_bound`] bytes at once
//! (counted by `allocation_counter`, per thread; times are printed, never asserted).
//!
//! `catch_unwind` is used here, in the test only, to count panics.

#[path = "data/gltf/doc_builder.rs"]
mod doc_builder;

use doc_builder::{data_uri, png_2x2, Doc, QUAD};
use engine::scene;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn cesium_dir() -> PathBuf {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/fixtures/gltf/CesiumMan"
    ))
    .to_path_buf()
}

/// Wraps a JSON text and a binary chunk into a GLB container.
fn glb(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let mut j = json.to_vec();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while b.len() % 4 != 0 {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + if b.is_empty() { 0 } else { 8 + b.len() };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(&0x4E4F_534Au32.to_le_bytes());
    out.extend_from_slice(&j);
    if !b.is_empty() {
        out.extend_from_slice(&(b.len() as u32).to_le_bytes());
        out.extend_from_slice(&0x004E_4942u32.to_le_bytes());
        out.extend_from_slice(&b);
    }
    out
}

/// Splits a (well-formed) GLB into its JSON and BIN chunks.
fn unglb(bytes: &[u8]) -> (Vec<u8>, Vec<u8>) {
    let u = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    let jl = u(12);
    let json = bytes[20..20 + jl].to_vec();
    let bin = if bytes.len() > 28 + jl {
        bytes[28 + jl..28 + jl + u(20 + jl)].to_vec()
    } else {
        vec![]
    };
    (json, bin)
}

/// A small document using most of what the loader reads.
fn rich_doc(with_image: bool) -> (Doc, serde_json::Value) {
    let mut d = Doc::new();
    let pos = d.floats("VEC3", &QUAD);
    let nrm = d.floats("VEC3", &[0.0, 0.0, 1.0].repeat(4));
    let uv = d.u8s("VEC2", &[0, 0, 255, 0, 255, 255, 0, 255], true);
    let col = d.u16s("VEC4", &[65535, 0, 0, 65535].repeat(4), true);
    let tan = d.floats("VEC4", &[1.0, 0.0, 0.0, 1.0].repeat(4));
    let idx = d.u16s("SCALAR", &[0, 1, 2, 0, 2, 3], false);
    let idx8 = d.u8s("SCALAR", &[0, 1, 2, 3], false);
    let sparse_idx = d.view(&[1, 0, 0, 0]);
    let sparse_val = d.view(
        &[0.5f32, 0.5, 0.5]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect::<Vec<_>>(),
    );
    d.accessors.push(json!({
        "bufferView": 0, "componentType": 5126, "type": "VEC3", "count": 4,
        "sparse": {"count": 1, "indices": {"bufferView": sparse_idx, "componentType": 5121},
                   "values": {"bufferView": sparse_val}}
    }));
    let sparse = d.accessors.len() - 1;
    let mut doc = json!({
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [
            {"children": [1, 2], "rotation": [0.0, 0.0, 0.6, 0.8]},
            {"mesh": 0, "translation": [1.0, 2.0, 3.0], "camera": 0},
            {"mesh": 1, "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1],
             "extensions": {"KHR_lights_punctual": {"light": 1}}}
        ],
        "meshes": [
            {"primitives": [
                {"attributes": {"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv, "COLOR_0": col},
                 "indices": idx, "material": 0},
                {"attributes": {"POSITION": pos, "TEXCOORD_0": uv, "TANGENT": tan, "NORMAL": nrm},
                 "indices": idx8, "mode": 5, "material": 1}
            ]},
            {"primitives": [{"attributes": {"POSITION": sparse, "TEXCOORD_0": uv}, "mode": 6}]}
        ],
        "materials": [
            {"pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.5, 0.5, 1.0],
              "baseColorTexture": {"index": 0}}, "normalTexture": {"index": 0, "scale": 0.5},
             "alphaMode": "MASK", "alphaCutoff": 0.25, "doubleSided": true},
            {"emissiveFactor": [1.0, 1.0, 0.0], "alphaMode": "BLEND"}
        ],
        "samplers": [{"magFilter": 9728, "minFilter": 9987, "wrapS": 33071, "wrapT": 33648}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.9, "znear": 0.1, "zfar": 100.0}}],
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "point"}, {"type": "spot", "spot": {"outerConeAngle": 0.6}}
        ]}}
    });
    if with_image {
        doc["textures"] = json!([{"source": 0, "sampler": 0}]);
        doc["images"] = json!([{"uri": data_uri("image/png", &png_2x2())}]);
    }
    (d, doc)
}

/// A mutation input: its bytes and where its external files are.
struct Input {
    name: &'static str,
    bytes: Vec<u8>,
    base: Option<PathBuf>,
    /// GLB: mutate the JSON chunk and rewrap sometimes.
    glb: bool,
    iterations: usize,
}

const EDGE_NUMBERS: [&str; 16] = [
    "0",
    "1",
    "2",
    "3",
    "7",
    "-1",
    "255",
    "65535",
    "65536",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "1e30",
    "0.5",
    "100000000",
    "4000000000",
];

/// Replaces a random run of digits in `text` with an edge value.
fn replace_number(rng: &mut ChaCha8Rng, text: &mut Vec<u8>) {
    if text.is_empty() {
        return;
    }
    for _ in 0..16 {
        let at = rng.gen_range(0..text.len());
        if text[at].is_ascii_digit() {
            let mut s = at;
            while s > 0 && text[s - 1].is_ascii_digit() {
                s -= 1;
            }
            let mut e = at;
            while e < text.len() && (text[e].is_ascii_digit() || text[e] == b'.') {
                e += 1;
            }
            let v = EDGE_NUMBERS[rng.gen_range(0..EDGE_NUMBERS.len())];
            text.splice(s..e, v.bytes());
            return;
        }
    }
}

/// One random mutation of `bytes`, with `pool` as the source of splices.
fn mutate(rng: &mut ChaCha8Rng, bytes: &mut Vec<u8>, pool: &[&[u8]]) {
    let len = bytes.len().max(1);
    match rng.gen_range(0..6) {
        0 => {
            // Flip a few bits.
            for _ in 0..rng.gen_range(1..=4) {
                if !bytes.is_empty() {
                    let at = rng.gen_range(0..bytes.len());
                    bytes[at] ^= 1 << rng.gen_range(0..8);
                }
            }
        }
        1 => {
            // Random bytes.
            for _ in 0..rng.gen_range(1..=8) {
                if !bytes.is_empty() {
                    let at = rng.gen_range(0..bytes.len());
                    bytes[at] = rng.gen();
                }
            }
        }
        2 => {
            let cut = rng.gen_range(0..len);
            bytes.truncate(cut);
        }
        3 | 4 => {
            // Splice: a range of one input copied over (or into) a position of this one.
            let src = pool[rng.gen_range(0..pool.len())];
            if src.is_empty() {
                return;
            }
            let s = rng.gen_range(0..src.len());
            let n = rng.gen_range(1..=(src.len() - s).min(256));
            let at = rng.gen_range(0..len).min(bytes.len());
            if rng.gen_bool(0.5) {
                let end = (at + n).min(bytes.len());
                bytes.splice(at..end, src[s..s + n].iter().copied());
            } else {
                bytes.splice(at..at, src[s..s + n].iter().copied());
            }
        }
        _ => replace_number(rng, bytes),
    }
}

#[derive(Default)]
struct Tally {
    inputs: usize,
    panics: usize,
    errors: usize,
    ok: usize,
    max: Duration,
    /// The most bytes one load held allocated at once, and which mutant it was.
    max_bytes: u64,
    max_input: String,
    kinds: std::collections::BTreeMap<String, usize>,
}

/// The most bytes one load of a mutant may hold allocated at once: 16 MiB. Measured:
/// 8,474,135 bytes, for a mutant of CesiumMan-embedded.gltf: its 1024 x 1024 JPEG
/// decodes to 3 MiB of RGB, held beside its 4 MiB RGBA8 copy, plus the mesh. The count is the same on
/// every run (fixed seeds, counted per thread), unlike a time. A loader that expanded one
/// accessor past its limits (2^20 vertices take about 100 MB) would exceed it.
fn load_bound() -> u64 {
    16 << 20
}

fn run_input(input: &Input, index: usize, pool: &[&[u8]]) -> Tally {
    let mut rng = ChaCha8Rng::seed_from_u64(0x6C7F_0000 + index as u64);
    let mut t = Tally::default();
    let (json, bin) = if input.glb {
        unglb(&input.bytes)
    } else {
        (Vec::new(), Vec::new())
    };
    for i in 0..input.iterations {
        let structured = rng.gen_bool(0.5);
        let bytes = if structured {
            // Edge values for JSON numbers (for GLB in the JSON chunk, rewrapped), so that
            // the mutant parses and reaches the loader's checks.
            let mut j = if input.glb {
                json.clone()
            } else {
                input.bytes.clone()
            };
            for _ in 0..rng.gen_range(1..=2) {
                replace_number(&mut rng, &mut j);
            }
            if input.glb {
                glb(&j, &bin)
            } else {
                j
            }
        } else {
            let mut b = input.bytes.clone();
            for _ in 0..rng.gen_range(1..=3) {
                mutate(&mut rng, &mut b, pool);
            }
            b
        };
        let start = Instant::now();
        let mut result = None;
        let held = allocation_counter::measure(|| {
            result = Some(std::panic::catch_unwind(|| {
                scene::load_slice(&bytes, input.base.as_deref(), input.name)
            }));
        });
        let result = result.expect("measured");
        let took = start.elapsed();
        t.inputs += 1;
        if took > t.max {
            t.max = took;
        }
        if held.bytes_max > t.max_bytes {
            t.max_bytes = held.bytes_max;
            t.max_input = format!("{} #{i} ({} bytes)", input.name, bytes.len());
        }
        match result {
            Err(_) => {
                t.panics += 1;
                let dump = std::env::temp_dir().join(format!("gltf-mutant-{}-{i}", input.name));
                let _ = std::fs::write(&dump, &bytes);
                eprintln!(
                    "PANIC on {} iteration {i}: input saved to {}",
                    input.name,
                    dump.display()
                );
            }
            Ok(Err(e)) => {
                t.errors += 1;
                let kind = format!("{:?}", e.kind);
                let kind = kind.split([' ', '{', '(']).next().unwrap_or("").to_string();
                *t.kinds.entry(kind).or_default() += 1;
            }
            Ok(Ok(_)) => t.ok += 1,
        }
    }
    t
}

#[test]
fn ten_thousand_mutants_neither_panic_nor_hang() {
    let dir = cesium_dir();
    assert!(dir.exists(), "fixture {} missing", dir.display());
    let (d, doc) = rich_doc(true);
    let rich = d.finish(doc).into_bytes();
    // The same document as GLB: the image in a buffer view.
    let (mut d2, mut doc2) = rich_doc(false);
    let png_view = d2.view(&png_2x2());
    doc2["textures"] = json!([{"source": 0, "sampler": 0}]);
    doc2["images"] = json!([{"bufferView": png_view, "mimeType": "image/png"}]);
    let mut v: serde_json::Value = serde_json::from_str(&d2.finish(doc2)).unwrap();
    v["buffers"] = json!([{"byteLength": d2.bin.len()}]);
    let rich_glb = glb(v.to_string().as_bytes(), &d2.bin);
    let flat = {
        let mut d = Doc::new();
        let pos = d.floats("VEC3", &QUAD);
        let idx = d.u32s("SCALAR", &[0, 1, 2, 2, 3, 0]);
        d.finish(
            json!({"meshes": [{"primitives": [{"attributes": {"POSITION": pos}, "indices": idx}]}],
                        "nodes": [{"mesh": 0, "skin": 0}, {"children": [0]}],
                        "skins": [{"joints": [1]}], "animations": []}),
        )
        .into_bytes()
    };
    let tiny =
        br#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":7}}]}]}"#
            .to_vec();
    let read = |p: &str| std::fs::read(dir.join(p)).unwrap();
    let inputs = [
        Input {
            name: "CesiumMan.gltf",
            bytes: read("glTF/CesiumMan.gltf"),
            base: Some(dir.join("glTF")),
            glb: false,
            iterations: 2000,
        },
        Input {
            name: "CesiumMan-embedded.gltf",
            bytes: read("glTF-Embedded/CesiumMan.gltf"),
            base: None,
            glb: false,
            iterations: 900,
        },
        Input {
            name: "CesiumMan.glb",
            bytes: read("glTF-Binary/CesiumMan.glb"),
            base: None,
            glb: true,
            iterations: 1500,
        },
        Input {
            name: "rich.gltf",
            bytes: rich,
            base: None,
            glb: false,
            iterations: 6000,
        },
        Input {
            name: "rich.glb",
            bytes: rich_glb,
            base: None,
            glb: true,
            iterations: 5000,
        },
        Input {
            name: "flat.gltf",
            bytes: flat,
            base: None,
            glb: false,
            iterations: 2000,
        },
        Input {
            name: "tiny.gltf",
            bytes: tiny,
            base: None,
            glb: false,
            iterations: 900,
        },
    ];
    // Every seed parses before mutation (the tiny one is the out-of-range reference).
    for input in &inputs {
        let r = scene::load_slice(&input.bytes, input.base.as_deref(), input.name);
        assert_eq!(
            r.is_ok(),
            input.name != "tiny.gltf",
            "{}: {r:?}",
            input.name
        );
    }
    let pool: Vec<&[u8]> = inputs.iter().map(|i| i.bytes.as_slice()).collect();
    let started = Instant::now();
    // Two workers (the CI machine has two cores); each input's mutants are fixed by its
    // own seed, so the counts do not depend on the scheduling.
    let tallies: Vec<Tally> = std::thread::scope(|s| {
        let (a, b): (Vec<_>, Vec<_>) = inputs.iter().enumerate().partition(|(i, _)| i % 2 == 0);
        let pool = &pool;
        let ha = s.spawn(move || {
            a.into_iter()
                .map(|(i, inp)| run_input(inp, i, pool))
                .collect::<Vec<_>>()
        });
        let hb = s.spawn(move || {
            b.into_iter()
                .map(|(i, inp)| run_input(inp, i, pool))
                .collect::<Vec<_>>()
        });
        let mut all = ha.join().unwrap();
        all.extend(hb.join().unwrap());
        all
    });
    let total = started.elapsed();
    let mut sum = Tally::default();
    for t in &tallies {
        eprintln!(
            "  {}: {} inputs, {} panics, {} errors, {} ok, max load {} ms",
            t.max_input.split(' ').next().unwrap_or(""),
            t.inputs,
            t.panics,
            t.errors,
            t.ok,
            t.max.as_millis()
        );
        for (k, n) in &t.kinds {
            *sum.kinds.entry(k.clone()).or_default() += n;
        }
        sum.inputs += t.inputs;
        sum.panics += t.panics;
        sum.errors += t.errors;
        sum.ok += t.ok;
        sum.max = sum.max.max(t.max);
        if t.max_bytes > sum.max_bytes {
            sum.max_bytes = t.max_bytes;
            sum.max_input = t.max_input.clone();
        }
    }
    println!(
        "mutation: {} inputs, {} panics, {} errors, {} ok, most memory held by one load {} bytes \
         ({}), slowest load {} ms, total {:.1} s",
        sum.inputs,
        sum.panics,
        sum.errors,
        sum.ok,
        sum.max_bytes,
        sum.max_input,
        sum.max.as_millis(),
        total.as_secs_f64()
    );
    eprintln!("errors by kind: {:?}", sum.kinds);
    assert!(sum.inputs >= 10_000);
    assert_eq!(sum.panics, 0);
    // Counted work, not time: no mutant of these small files makes the loader hold more
    // than its limits allow a small file (see `load_bound`).
    assert!(
        sum.max_bytes <= load_bound(),
        "most memory held {} bytes ({}), bound {}",
        sum.max_bytes,
        sum.max_input,
        load_bound()
    );
    assert!(sum.ok > 0 && sum.errors > 0);
}
