//! The glTF loader on CesiumMan (three containers) and on small hand-written documents.

#[path = "data/gltf/doc_builder.rs"]
mod doc_builder;

use doc_builder::{data_uri, png_2x2, Doc, PNG_TEXELS, QUAD, QUAD_INDICES};
use engine::glam::Vec3;
use engine::scene::{
    self, AlphaMode, Filter, LightKind, Projection, SamplerDesc, Scene, TextureRef, Wrap,
};
use serde_json::json;
use std::path::{Path, PathBuf};

fn cesium_dir() -> PathBuf {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/fixtures/gltf/CesiumMan"
    ))
    .to_path_buf()
}

const CONTAINERS: [&str; 3] = [
    "glTF/CesiumMan.gltf",
    "glTF-Embedded/CesiumMan.gltf",
    "glTF-Binary/CesiumMan.glb",
];

/// Loads a document held in a string (no external files).
fn load_str(text: &str) -> Scene {
    scene::load_slice(text.as_bytes(), None, "test.gltf").unwrap_or_else(|e| panic!("{e}"))
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() < 1e-5
}

fn close3(a: [f32; 3], b: [f32; 3]) -> bool {
    (0..3).all(|k| close(a[k], b[k]))
}

#[test]
fn cesium_man_loads_the_same_from_all_three_containers() {
    let dir = cesium_dir();
    assert!(
        dir.exists(),
        "fixture {} missing (shared/ beside the clone)",
        dir.display()
    );
    let scenes: Vec<Scene> = CONTAINERS
        .iter()
        .map(|f| scene::load(&dir.join(f)).unwrap_or_else(|e| panic!("{e}")))
        .collect();
    for s in &scenes {
        assert_eq!(s.triangle_count(), 4672);
        assert_eq!(s.meshes.len(), 1);
        assert_eq!(s.meshes[0].name, "Cesium_Man");
        let p = &s.meshes[0].primitives[0];
        assert_eq!(s.meshes[0].primitives.len(), 1);
        assert_eq!(p.vertices.len(), 3273);
        assert_eq!(p.indices.as_ref().map(Vec::len), Some(14016));
        assert_eq!(p.material, Some(0));
        // The skinned mesh is drawn once, in bind pose, placed by its first joint: the
        // file's Z-up-to-Y-up rotation (skin z becomes world y, skin y becomes world -z... up
        // to rounding: x -> z, y -> x, z -> y).
        let items = s.draw_items();
        assert_eq!(items.len(), 1);
        let w = items[0].world;
        let close = |a: Vec3, b: Vec3| (a - b).length() < 1e-6;
        assert!(close(w.transform_vector3(Vec3::Z), Vec3::Y), "{w:?}");
        assert!(close(w.transform_vector3(Vec3::X), Vec3::Z), "{w:?}");
        assert!(close(w.transform_point3(Vec3::ZERO), Vec3::ZERO), "{w:?}");
        assert_eq!(s.nodes[2].bind_pose, Some(w));
        assert_eq!(s.nodes.len(), 22);
        assert_eq!(s.roots, vec![0]);
        assert!(s.nodes[2].skinned);
        assert_eq!(
            s.notes
                .iter()
                .filter(|n| *n == scene::gltf::SKINNING_NOTE)
                .count(),
            1
        );
        assert_eq!(
            s.notes[0],
            "skinning ignored: skinned meshes are drawn in bind pose"
        );
        assert!(s.notes.iter().any(|n| n.starts_with("animations ignored")));
        // Material and texture.
        assert_eq!(s.materials.len(), 1);
        let m = &s.materials[0];
        assert_eq!(m.name, "Cesium_Man-effect");
        assert_eq!(
            m.base_color_texture,
            Some(TextureRef {
                texture: 0,
                tex_coord: 0
            })
        );
        assert_eq!(m.base_color_factor, [1.0; 4]);
        assert_eq!((m.metallic, m.roughness), (0.0, 1.0));
        assert_eq!(m.alpha_mode, AlphaMode::Opaque);
        assert!(!m.double_sided);
        assert_eq!(s.textures.len(), 1);
        assert_eq!(s.textures[0].image, 0);
        // magFilter LINEAR, minFilter NEAREST_MIPMAP_LINEAR, REPEAT.
        assert_eq!(
            s.textures[0].sampler,
            SamplerDesc {
                mag: Filter::Linear,
                min: Filter::Nearest,
                mipmap: Some(Filter::Linear),
                wrap_u: Wrap::Repeat,
                wrap_v: Wrap::Repeat
            }
        );
        assert_eq!((s.images[0].width, s.images[0].height), (1024, 1024));
        assert_eq!(s.images[0].rgba8.len(), 1024 * 1024 * 4);
        // Bounds: the accessor's min/max in the skin's space (z up in the file), and in
        // the world (y up, after the bind-pose placement).
        let b = p.bounds;
        assert!(
            close3(b.min.to_array(), [-0.131, -0.569_137_1, 0.0]),
            "{b:?}"
        );
        assert!(
            close3(b.max.to_array(), [0.180_954, 0.569_136_9, 1.50655]),
            "{b:?}"
        );
        let w = s.bounds();
        assert!(
            close3(w.min.to_array(), [-0.569_137_1, 0.0, -0.131]),
            "{w:?}"
        );
        assert!(
            close3(w.max.to_array(), [0.569_136_9, 1.50655, 0.180_954]),
            "{w:?}"
        );
        // The first vertex, as in the file; the tangent from MikkTSpace.
        let v = p.vertices[0];
        assert_eq!(v.position, [0.093_429_2, 0.048_714_57, 0.973_575]);
        assert_eq!(v.normal, [0.966_668_1, 0.242_750_4, 0.081_394_91]);
        assert_eq!(v.uv0, [0.273_657, 0.803_618]);
        assert_eq!(v.uv1, v.uv0);
        assert_eq!(v.color, [1.0; 4]);
        let t = Vec3::new(v.tangent[0], v.tangent[1], v.tangent[2]);
        assert!((t.length() - 1.0).abs() < 1e-5);
        assert!(t.dot(Vec3::from(v.normal)).abs() < 1e-3);
        assert_eq!(v.tangent[3], 1.0);
        for v in &p.vertices {
            assert!(v.tangent[3] == 1.0 || v.tangent[3] == -1.0);
        }
    }
    for s in &scenes[1..] {
        let (a, b) = (
            &scenes[0].meshes[0].primitives[0],
            &s.meshes[0].primitives[0],
        );
        let bits = |p: &scene::Primitive| -> Vec<u8> { bytemuck::cast_slice(&p.vertices).to_vec() };
        assert_eq!(bits(a), bits(b), "vertices differ bit for bit");
        assert_eq!(a.indices, b.indices);
        assert_eq!(
            scenes[0].images[0].rgba8, s.images[0].rgba8,
            "decoded images differ"
        );
        assert_eq!(scenes[0].nodes, s.nodes);
    }
    // Image names: the file name when external.
    assert_eq!(scenes[0].images[0].name, "CesiumMan_img0.jpg");
    // A measured checksum of the decoded JPEG (the same from all three).
    let sum: u64 = scenes[0].images[0].rgba8.iter().map(|&b| b as u64).sum();
    assert_eq!(sum, CESIUM_IMAGE_SUM);
}

/// Sum of the bytes of CesiumMan's decoded RGBA8 texture (zune-jpeg through `image`).
const CESIUM_IMAGE_SUM: u64 = 987_180_118;

/// One quad with the given index accessor and no normals/uvs.
fn quad_doc(indices: impl FnOnce(&mut Doc) -> Option<usize>) -> Scene {
    let mut d = Doc::new();
    let pos = d.floats("VEC3", &QUAD);
    let nrm = d.floats("VEC3", &[0.0, 0.0, 1.0].repeat(4));
    let idx = indices(&mut d);
    let mut prim = json!({"attributes": {"POSITION": pos, "NORMAL": nrm}});
    if let Some(i) = idx {
        prim["indices"] = json!(i);
    }
    load_str(&d.finish(json!({"meshes": [{"primitives": [prim]}], "nodes": [{"mesh": 0}]})))
}

#[test]
fn index_widths_become_u32() {
    let expect: Vec<u32> = QUAD_INDICES.to_vec();
    let u8s: Vec<u8> = QUAD_INDICES.iter().map(|&i| i as u8).collect();
    let u16s: Vec<u16> = QUAD_INDICES.iter().map(|&i| i as u16).collect();
    for s in [
        quad_doc(|d| Some(d.u8s("SCALAR", &u8s, false))),
        quad_doc(|d| Some(d.u16s("SCALAR", &u16s, false))),
        quad_doc(|d| Some(d.u32s("SCALAR", &QUAD_INDICES))),
    ] {
        let p = &s.meshes[0].primitives[0];
        assert_eq!(p.indices.as_ref(), Some(&expect));
        assert_eq!(p.draw_count(), 6);
        assert_eq!(p.triangle(1), [0, 2, 3]);
        assert_eq!(s.triangle_count(), 2);
        assert_eq!(p.bounds.min, Vec3::ZERO);
        assert_eq!(p.bounds.max, Vec3::new(1.0, 1.0, 0.0));
        assert_eq!(p.material, None);
    }
}

#[test]
fn non_indexed_draw_keeps_vertex_order() {
    let mut d = Doc::new();
    let tri = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let pos = d.floats("VEC3", &[tri, tri.map(|v| v + 2.0)].concat());
    let s = load_str(&d.finish(json!({
        "meshes": [{"primitives": [{"attributes": {"POSITION": pos}}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}]
    })));
    let p = &s.meshes[0].primitives[0];
    assert_eq!(p.indices, None);
    assert_eq!(p.vertices.len(), 6);
    assert_eq!(p.draw_count(), 6);
    assert_eq!(p.triangle(1), [3, 4, 5]);
    assert_eq!(p.vertices[4].position, [3.0, 2.0, 2.0]);
    // No NORMAL: flat normals of each triangle (both face +z).
    assert!(p.vertices.iter().all(|v| v.normal == [0.0, 0.0, 1.0]));
}

#[test]
fn missing_normals_are_flat_and_unindexed() {
    let mut d = Doc::new();
    // A quad folded along its diagonal: triangle 0 in z = 0, triangle 1 tilted.
    let pos = d.floats(
        "VEC3",
        &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0],
    );
    let idx = d.u16s("SCALAR", &[0, 1, 2, 0, 2, 3], false);
    let s = load_str(&d.finish(json!({
        "meshes": [{"primitives": [{"attributes": {"POSITION": pos}, "indices": idx}]}],
        "nodes": [{"mesh": 0}]
    })));
    let p = &s.meshes[0].primitives[0];
    assert_eq!(p.indices, None, "flat normals un-index the primitive");
    assert_eq!(p.vertices.len(), 6);
    let positions: Vec<[f32; 3]> = p.vertices.iter().map(|v| v.position).collect();
    assert_eq!(
        positions[3..],
        [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 1.0]]
    );
    for v in &p.vertices[..3] {
        assert_eq!(v.normal, [0.0, 0.0, 1.0]);
    }
    let n = Vec3::new(1.0, -1.0, 1.0).normalize().to_array();
    for v in &p.vertices[3..] {
        assert!(close3(v.normal, n), "{:?}", v.normal);
    }
}

#[test]
fn triangle_strips_and_fans_become_lists() {
    for (mode, expect) in [(5, vec![0, 1, 2, 2, 1, 3]), (6, vec![0, 1, 2, 0, 2, 3])] {
        let mut d = Doc::new();
        let pos = d.floats("VEC3", &QUAD);
        let s = load_str(&d.finish(json!({
            "meshes": [{"primitives": [{"attributes": {"POSITION": pos}, "mode": mode}]}],
            "nodes": [{"mesh": 0}]
        })));
        // No normals: un-indexed again, so compare positions.
        let p = &s.meshes[0].primitives[0];
        let got: Vec<[f32; 3]> = p.vertices.iter().map(|v| v.position).collect();
        let want: Vec<[f32; 3]> = expect
            .iter()
            .map(|&i: &usize| [QUAD[3 * i], QUAD[3 * i + 1], QUAD[3 * i + 2]])
            .collect();
        assert_eq!(got, want, "mode {mode}");
    }
}

#[test]
fn two_primitives_with_two_materials() {
    let mut d = Doc::new();
    let pos = d.floats("VEC3", &QUAD);
    let i0 = d.u8s("SCALAR", &[0, 1, 2], false);
    let i1 = d.u8s("SCALAR", &[0, 2, 3], false);
    let png = png_2x2();
    let s = load_str(&d.finish(json!({
        "meshes": [{"name": "two", "primitives": [
            {"attributes": {"POSITION": pos}, "indices": i0, "material": 1},
            {"attributes": {"POSITION": pos}, "indices": i1, "material": 0}
        ]}],
        "materials": [
            {"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.0, 0.0, 1.0],
              "metallicFactor": 0.25, "roughnessFactor": 0.75},
             "emissiveFactor": [0.5, 0.25, 0.0], "doubleSided": true,
             "alphaMode": "MASK", "alphaCutoff": 0.3},
            {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 1}},
             "normalTexture": {"index": 0, "scale": 0.5}, "alphaMode": "BLEND"}
        ],
        "textures": [{"source": 0}],
        "images": [{"uri": data_uri("image/png", &png)}],
        "nodes": [{"mesh": 0}]
    })));
    assert_eq!(s.meshes[0].name, "two");
    let prims = &s.meshes[0].primitives;
    assert_eq!(prims.len(), 2);
    assert_eq!((prims[0].material, prims[1].material), (Some(1), Some(0)));
    assert_eq!(prims[0].vertices.len(), 3, "un-indexed: flat normals");
    assert_eq!(s.triangle_count(), 2);
    assert_eq!(s.draw_items().len(), 2);
    let red = &s.materials[0];
    assert_eq!(red.name, "red");
    assert_eq!(red.base_color_factor, [1.0, 0.0, 0.0, 1.0]);
    assert_eq!((red.metallic, red.roughness), (0.25, 0.75));
    assert_eq!(red.emissive, [0.5, 0.25, 0.0]);
    assert!(red.double_sided);
    assert_eq!(red.alpha_mode, AlphaMode::Mask(0.3));
    assert_eq!(red.base_color_texture, None);
    let tex = &s.materials[1];
    assert_eq!(tex.name, "material1");
    assert_eq!(tex.base_color_factor, [1.0; 4]);
    assert_eq!((tex.metallic, tex.roughness), (1.0, 1.0));
    assert_eq!(
        tex.base_color_texture,
        Some(TextureRef {
            texture: 0,
            tex_coord: 1
        })
    );
    assert_eq!(
        tex.normal_texture,
        Some(TextureRef {
            texture: 0,
            tex_coord: 0
        })
    );
    assert_eq!(tex.normal_scale, 0.5);
    assert_eq!(tex.alpha_mode, AlphaMode::Blend);
    assert_eq!(s.textures[0].sampler, SamplerDesc::default());
    assert_eq!((s.images[0].width, s.images[0].height), (2, 2));
    assert_eq!(s.images[0].rgba8, PNG_TEXELS);
    assert_eq!(s.images[0].name, "image0");
}

#[test]
fn node_hierarchy_transforms() {
    let mut d = Doc::new();
    let pos = d.floats("VEC3", &[0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.1, 0.0]);
    let half = std::f32::consts::FRAC_1_SQRT_2;
    let s = load_str(&d.finish(json!({
        "meshes": [{"primitives": [{"attributes": {"POSITION": pos}}]}],
        "nodes": [
            // 0: rotated 90 degrees about +z (quaternion), at (0, 0, 5).
            {"name": "parent", "rotation": [0.0, 0.0, half, half], "translation": [0.0, 0.0, 5.0],
             "children": [1, 2]},
            // 1: translated along its parent's x, scaled by 2.
            {"name": "child", "translation": [1.0, 0.0, 0.0], "scale": [2.0, 2.0, 2.0], "mesh": 0},
            // 2: a column-major matrix translating by (0, 3, 0).
            {"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,3,0,1], "mesh": 0},
            // 3: not in the scene.
            {"mesh": 0}
        ],
        "scenes": [{"nodes": [3]}, {"nodes": [0]}],
        "scene": 1
    })));
    assert_eq!(s.roots, vec![0]);
    assert_eq!(s.nodes[0].name, "parent");
    assert_eq!(s.nodes[0].children, vec![1, 2]);
    assert_eq!(s.nodes[3].name, "node3");
    let items = s.draw_items();
    assert_eq!(items.len(), 2);
    let origin = |i: usize| items[i].world.transform_point3(Vec3::ZERO);
    let x_end = |i: usize| items[i].world.transform_point3(Vec3::new(0.1, 0.0, 0.0));
    // The child's x axis maps to the world's +y; it sits at parent * (1, 0, 0).
    assert!(
        close3(origin(0).to_array(), [0.0, 1.0, 5.0]),
        "{}",
        origin(0)
    );
    assert!(close3(x_end(0).to_array(), [0.0, 1.2, 5.0]), "{}", x_end(0));
    assert!(
        close3(origin(1).to_array(), [-3.0, 0.0, 5.0]),
        "{}",
        origin(1)
    );
    let b = s.bounds();
    assert!(close3(b.min.to_array(), [-3.1, 0.0, 5.0]), "{b:?}");
    assert!(close3(b.max.to_array(), [0.0, 1.2, 5.0]), "{b:?}");
}

#[test]
fn scene_roots_default_to_parentless_nodes() {
    let s = load_str(
        &Doc::new().finish(json!({"nodes": [{"children": [2]}, {}, {}, {"children": [1]}]})),
    );
    assert_eq!(s.roots, vec![0, 3]);
    let s = load_str(&Doc::new().finish(json!({"nodes": [{}, {}], "scenes": [{"nodes": [1]}]})));
    assert_eq!(s.roots, vec![1], "no `scene`: scene 0");
}

#[test]
fn sampler_codes_map_to_sampler_desc() {
    let png = png_2x2();
    let samplers = json!([
        {"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33648},
        {"magFilter": 9729, "minFilter": 9729},
        {"minFilter": 9984},
        {"minFilter": 9985, "wrapS": 33648, "wrapT": 10497},
        {"minFilter": 9986},
        {"minFilter": 9987, "wrapT": 33071},
        {}
    ]);
    let textures: Vec<_> = (0..7).map(|i| json!({"source": 0, "sampler": i})).collect();
    let mut textures = textures;
    textures.push(json!({"source": 0}));
    let s = load_str(&Doc::new().finish(json!({
        "samplers": samplers, "textures": textures,
        "images": [{"uri": data_uri("image/png", &png)}]
    })));
    use Filter::{Linear as L, Nearest as N};
    use Wrap::{ClampToEdge as C, MirroredRepeat as M, Repeat as R};
    let sd = |mag, min, mipmap, wrap_u, wrap_v| SamplerDesc {
        mag,
        min,
        mipmap,
        wrap_u,
        wrap_v,
    };
    let want = [
        sd(N, N, None, C, M),
        sd(L, L, None, R, R),
        sd(L, N, Some(N), R, R),
        sd(L, L, Some(N), M, R),
        sd(L, N, Some(L), R, R),
        sd(L, L, Some(L), R, C),
        SamplerDesc::default(),
        SamplerDesc::default(),
    ];
    let got: Vec<SamplerDesc> = s.textures.iter().map(|t| t.sampler).collect();
    assert_eq!(got, want);
    assert_eq!(s.images.len(), 1);
}

#[test]
fn vertex_colours_normalized_and_float() {
    let mut d = Doc::new();
    let pos = d.floats("VEC3", &QUAD[..9]);
    let c8 = d.u8s("VEC4", &[255, 0, 0, 255, 0, 255, 0, 51, 0, 0, 255, 0], true);
    let c16 = d.u16s("VEC3", &[65535, 0, 0, 0, 65535, 0, 0, 0, 13107], true);
    let cf = d.floats("VEC3", &[0.5, 0.25, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
    let uv8 = d.u8s("VEC2", &[0, 0, 255, 0, 255, 255], true);
    let prims: Vec<_> = [c8, c16, cf]
        .iter()
        .map(|&c| json!({"attributes": {"POSITION": pos, "COLOR_0": c, "TEXCOORD_0": uv8}}))
        .collect();
    let s = load_str(&d.finish(json!({"meshes": [{"primitives": prims}]})));
    let colors = |p: usize| -> Vec<[f32; 4]> {
        s.meshes[0].primitives[p]
            .vertices
            .iter()
            .map(|v| v.color)
            .collect()
    };
    assert_eq!(
        colors(0),
        [
            [1.0, 0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 0.2],
            [0.0, 0.0, 1.0, 0.0]
        ]
    );
    assert_eq!(
        colors(1),
        [
            [1.0, 0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 1.0],
            [0.0, 0.0, 0.2, 1.0]
        ]
    );
    assert_eq!(
        colors(2),
        [
            [0.5, 0.25, 1.0, 1.0],
            [0.0, 0.0, 0.0, 1.0],
            [1.0, 1.0, 1.0, 1.0]
        ]
    );
    let uvs: Vec<[f32; 2]> = s.meshes[0].primitives[0]
        .vertices
        .iter()
        .map(|v| v.uv0)
        .collect();
    assert_eq!(uvs, [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]);
    // No nodes, no scenes: nothing is drawn.
    assert!(s.roots.is_empty());
    assert_eq!(s.triangle_count(), 0);
}

/// A +z facing quad with the given texture coordinates (and optional file tangents).
fn tangent_quad(uv: &[f32], tangents: Option<&[f32]>) -> Vec<[f32; 4]> {
    let mut d = Doc::new();
    let pos = d.floats("VEC3", &QUAD);
    let nrm = d.floats("VEC3", &[0.0, 0.0, 1.0].repeat(4));
    let uv = d.floats("VEC2", uv);
    let idx = d.u16s("SCALAR", &[0, 1, 2, 0, 2, 3], false);
    let mut attributes = json!({"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv});
    if let Some(t) = tangents {
        attributes["TANGENT"] = json!(d.floats("VEC4", t));
    }
    let s = load_str(&d.finish(json!({
        "meshes": [{"primitives": [{"attributes": attributes, "indices": idx}]}]
    })));
    s.meshes[0].primitives[0]
        .vertices
        .iter()
        .map(|v| v.tangent)
        .collect()
}

#[test]
fn tangents_from_mikktspace_and_from_the_file() {
    let uv: Vec<f32> = QUAD.chunks(3).flat_map(|p| [p[0], p[1]]).collect();
    // uv = xy: tangent +x (along +u). glTF's bitangent points to decreasing v (the
    // image's top), here -y = -cross(n, t): handedness -1.
    for t in tangent_quad(&uv, None) {
        assert!(close3([t[0], t[1], t[2]], [1.0, 0.0, 0.0]), "{t:?}");
        assert_eq!(t[3], -1.0);
    }
    // u mirrored (u = 1 - x): the tangent follows +u, i.e. -x, and the bitangent (still
    // -y) is then +cross(n, t): handedness +1. The sign is what tells mirrored UVs.
    let mirrored: Vec<f32> = QUAD.chunks(3).flat_map(|p| [1.0 - p[0], p[1]]).collect();
    for t in tangent_quad(&mirrored, None) {
        assert!(close3([t[0], t[1], t[2]], [-1.0, 0.0, 0.0]), "{t:?}");
        assert_eq!(t[3], 1.0);
    }
    // Tangents in the file are kept as they are.
    let file = [0.0, 1.0, 0.0, -1.0].repeat(4);
    for t in tangent_quad(&uv, Some(&file)) {
        assert_eq!(t, [0.0, 1.0, 0.0, -1.0]);
    }
}

#[test]
fn camera_and_three_kinds_of_light() {
    let s = load_str(&Doc::new().finish(json!({
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"name": "sun", "type": "directional", "color": [1.0, 0.9, 0.8], "intensity": 3.0},
            {"type": "point", "range": 10.0},
            {"name": "spot", "type": "spot", "intensity": 20.0,
             "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}},
            {"type": "spot", "spot": {}}
        ]}},
        "cameras": [
            {"name": "eye", "type": "perspective",
             "perspective": {"yfov": 0.8, "znear": 0.1, "aspectRatio": 1.5}},
            {"type": "orthographic",
             "orthographic": {"xmag": 2.0, "ymag": 1.0, "znear": 0.5, "zfar": 50.0}}
        ],
        "nodes": [
            {"camera": 0, "translation": [0.0, 1.0, 4.0]},
            {"extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"extensions": {"KHR_lights_punctual": {"light": 1}}, "translation": [1.0, 2.0, 3.0]},
            {"extensions": {"KHR_lights_punctual": {"light": 2}}, "children": [4]},
            {"camera": 1, "extensions": {"KHR_lights_punctual": {"light": 3}},
             "translation": [0.0, 0.0, -1.0]}
        ],
        "scenes": [{"nodes": [0, 1, 2, 3]}]
    })));
    assert_eq!(s.cameras.len(), 2);
    assert_eq!(s.cameras[0].name, "eye");
    assert_eq!(
        s.cameras[0].projection,
        Projection::Perspective {
            yfov: 0.8,
            aspect: Some(1.5),
            znear: 0.1,
            zfar: None
        }
    );
    assert_eq!(
        s.cameras[1].projection,
        Projection::Orthographic {
            xmag: 2.0,
            ymag: 1.0,
            znear: 0.5,
            zfar: 50.0
        }
    );
    assert_eq!(s.lights.len(), 4);
    assert_eq!(s.lights[0].name, "sun");
    assert_eq!(s.lights[0].kind, LightKind::Directional);
    assert_eq!(s.lights[0].color, [1.0, 0.9, 0.8]);
    assert_eq!(s.lights[0].intensity, 3.0);
    assert_eq!(s.lights[0].range, None);
    assert_eq!(s.lights[1].kind, LightKind::Point);
    assert_eq!((s.lights[1].color, s.lights[1].intensity), ([1.0; 3], 1.0));
    assert_eq!(s.lights[1].range, Some(10.0));
    assert_eq!(
        s.lights[2].kind,
        LightKind::Spot {
            inner_cone: 0.2,
            outer_cone: 0.5
        }
    );
    assert_eq!(
        s.lights[3].kind,
        LightKind::Spot {
            inner_cone: 0.0,
            outer_cone: std::f32::consts::FRAC_PI_4
        }
    );
    let lights = s.placed_lights();
    assert_eq!(
        lights.iter().map(|l| l.index).collect::<Vec<_>>(),
        [0, 1, 2, 3]
    );
    assert_eq!(
        lights[1].world.transform_point3(Vec3::ZERO),
        Vec3::new(1.0, 2.0, 3.0)
    );
    let cams = s.placed_cameras();
    assert_eq!(cams.len(), 2);
    assert_eq!(
        cams[0].world.transform_point3(Vec3::ZERO),
        Vec3::new(0.0, 1.0, 4.0)
    );
    assert_eq!(
        cams[1].world.transform_point3(Vec3::ZERO),
        Vec3::new(0.0, 0.0, -1.0)
    );
    assert!(s.notes.is_empty(), "{:?}", s.notes);
}

#[test]
fn external_files_resolve_against_base_dir() {
    // The external CesiumMan document loaded from memory with its directory.
    let dir = cesium_dir().join("glTF");
    let bytes = std::fs::read(dir.join("CesiumMan.gltf")).unwrap();
    let s = scene::load_slice(&bytes, Some(&dir), "in-memory.gltf").unwrap();
    assert_eq!(s.source, "in-memory.gltf");
    assert_eq!(s.triangle_count(), 4672);
    let from_file = scene::load(&dir.join("CesiumMan.gltf")).unwrap();
    assert!(from_file.source.ends_with("CesiumMan.gltf"));
    assert_eq!(s.meshes, from_file.meshes);
}
