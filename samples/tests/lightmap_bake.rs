//! The light-map baker (`lightmap`): baked light against the analytic direct
//! light, shadows where geometry predicts them, the disk cache (hits, key changes,
//! corrupt files) and the chart packer.
//!
//! Tolerance of the lit texels: relative difference below 1e-5 of the f32 values, and at
//! most 1 step of 255 after `to_rgba8` (the same formula in the same order gives the same
//! bits; 1 step allows a rounding boundary between two f32 results that differ in the
//! last place). The measured numbers are printed (`--nocapture`).

#![forbid(unsafe_code)]

use engine::glam::{DVec2, Mat4, Vec3};
use engine::scene::procedural::{cuboid, material, quad, SceneBuilder};
use engine::scene::{LightKind, Scene};
use lightmap::{self, mask, BakeSettings, CacheOutcome, LightMap, Unwrapped};
use std::collections::HashMap;
use std::path::PathBuf;
use techniques::phong::SceneLight;

/// A `floor` x `floor` floor at y = 0 facing +Y (item 0), then one box per
/// (centre, size) (items 1..), all white.
fn floor_with_boxes(floor: f32, boxes: &[(Vec3, Vec3)]) -> Scene {
    let mut b = SceneBuilder::new("lightmap test");
    let white = b.material(material("white", None, None, 1.0));
    b.object(
        "floor",
        quad(floor, floor, [1.0, 1.0], white),
        Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2),
    );
    for (k, &(c, s)) in boxes.iter().enumerate() {
        b.object(
            &format!("box {k}"),
            cuboid(s, [1.0, 1.0], white),
            Mat4::from_translation(c),
        );
    }
    b.scene
}

fn all_items(scene: &Scene) -> Vec<usize> {
    (0..scene.draw_items().len()).collect()
}

/// World position of every texel centre that lies on a triangle of `item`, found
/// independently of the baker: barycentric coordinates in `uv1` space.
fn texel_positions(scene: &Scene, item: usize, size: u32) -> HashMap<(u32, u32), Vec3> {
    let d = scene.draw_items()[item];
    let p = &scene.meshes[d.mesh].primitives[d.primitive];
    let mut out = HashMap::new();
    for t in 0..p.draw_count() as usize / 3 {
        let v = p.triangle(t).map(|i| p.vertices[i as usize]);
        let uv = v.map(|v| DVec2::new(v.uv1[0] as f64, v.uv1[1] as f64) * size as f64);
        let area = (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]);
        for y in 0..size {
            for x in 0..size {
                let c = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let w0 = (uv[2] - uv[1]).perp_dot(c - uv[1]) / area;
                let w1 = (uv[0] - uv[2]).perp_dot(c - uv[2]) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
                    let obj = Vec3::from(v[0].position) * w0 as f32
                        + Vec3::from(v[1].position) * w1 as f32
                        + Vec3::from(v[2].position) * w2 as f32;
                    out.entry((x, y))
                        .or_insert_with(|| d.world.transform_point3(obj));
                }
            }
        }
    }
    out
}

/// Unshadowed direct light of a point light on a +Y-facing surface at `p`, written
/// out: colour x intensity x cos / d².
fn point_light_on_floor(p: Vec3, light: Vec3, rgb: Vec3) -> Vec3 {
    let to = light - p;
    let d2 = to.length_squared();
    rgb * (to.normalize().y.max(0.0) / d2)
}

/// Whether the segment from `p` to `q` passes through the box `[lo, hi]`.
fn segment_hits_box(p: Vec3, q: Vec3, lo: Vec3, hi: Vec3) -> bool {
    let d = q - p;
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for a in 0..3 {
        if d[a].abs() < 1e-9 {
            if p[a] < lo[a] || p[a] > hi[a] {
                return false;
            }
        } else {
            let (mut u, mut v) = ((lo[a] - p[a]) / d[a], (hi[a] - p[a]) / d[a]);
            if u > v {
                std::mem::swap(&mut u, &mut v);
            }
            t0 = t0.max(u);
            t1 = t1.min(v);
        }
    }
    t0 <= t1
}

fn encoded_max_step(a: &[u8], b: &[u8]) -> u8 {
    a.iter()
        .zip(b)
        .map(|(x, y)| x.abs_diff(*y))
        .max()
        .unwrap_or(0)
}

fn temp_cache(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vkengine-lightmap-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn unoccluded_floor_matches_analytic() {
    let scene = floor_with_boxes(4.0, &[]);
    let settings = BakeSettings {
        texels_per_unit: 16.0,
        atlas_size: 128,
        ..BakeSettings::default()
    };
    let Unwrapped { scene, .. } = lightmap::unwrap(&scene, &[0], &settings).unwrap();
    let pos = Vec3::new(0.3, 2.0, -0.2);
    let rgb = Vec3::new(1.0, 0.8, 0.6) * 5.0;
    let light = SceneLight::new(
        "point",
        LightKind::Point,
        [1.0, 0.8, 0.6],
        5.0,
        Mat4::from_translation(pos),
    );
    let (map, outcome) = lightmap::bake(&scene, &[0], &[light], &settings, None).unwrap();
    assert_eq!(outcome, CacheOutcome::Baked);

    let texels = texel_positions(&scene, 0, map.size);
    // 4 units at 16 texels per unit: one 64 x 64 chart, every texel centre on the floor.
    assert_eq!(texels.len(), 64 * 64);
    let surface = map.mask.iter().filter(|&&m| m == mask::SURFACE).count();
    assert_eq!(surface, 64 * 64);

    let mut expected = LightMap {
        texels: vec![[0.0; 3]; map.texels.len()],
        ..map.clone()
    };
    let mut worst_rel = 0.0f32;
    for (&(x, y), &p) in &texels {
        assert_eq!(map.mask[(y * map.size + x) as usize], mask::SURFACE);
        let want = point_light_on_floor(p, pos, rgb);
        let got = Vec3::from(map.texel(x, y));
        let rel = ((got - want).abs() / want.max(Vec3::splat(1e-12))).max_element();
        worst_rel = worst_rel.max(rel);
        expected.texels[(y * map.size + x) as usize] = want.into();
    }
    let scale = map.max_value();
    // Compare the chart's texels only (the dilated ring is not the analytic value).
    let only_surface = |m: &LightMap| {
        let mut m = m.clone();
        for (t, &k) in m.texels.iter_mut().zip(&map.mask) {
            if k != mask::SURFACE {
                *t = [0.0; 3];
            }
        }
        m.to_rgba8(scale)
    };
    let step = encoded_max_step(&only_surface(&map), &only_surface(&expected));
    println!(
        "unoccluded floor: {} texels, max relative difference {worst_rel:e}, max RGBA8 step {step}",
        texels.len()
    );
    assert!(worst_rel < 1e-5, "relative difference {worst_rel}");
    assert!(step <= 1, "RGBA8 step {step}");
    // The padding ring is dilated: 2 texels around the 64 x 64 chart.
    let dilated = map.mask.iter().filter(|&&m| m == mask::DILATED).count();
    assert_eq!(dilated, 68 * 68 - 64 * 64);
}

#[test]
fn spot_and_range_follow_the_phong_attenuation() {
    // A spot light straight down with a range: the glTF formulas written out here.
    let scene = floor_with_boxes(4.0, &[]);
    let settings = BakeSettings {
        texels_per_unit: 16.0,
        atlas_size: 128,
        ..BakeSettings::default()
    };
    let scene = lightmap::unwrap(&scene, &[0], &settings).unwrap().scene;
    let pos = Vec3::new(0.0, 1.5, 0.0);
    let (inner, outer) = (0.4f32, 0.7f32);
    let range = 2.5f32;
    let light = SceneLight::aimed(
        "spot",
        LightKind::Spot {
            inner_cone: inner,
            outer_cone: outer,
        },
        [1.0, 1.0, 1.0],
        3.0,
        pos,
        Vec3::ZERO,
    )
    .with_range(range);
    let (map, _) = lightmap::bake(&scene, &[0], &[light], &settings, None).unwrap();
    let (mut worst, mut lit, mut dark) = (0.0f32, 0, 0);
    for (&(x, y), &p) in &texel_positions(&scene, 0, map.size) {
        let to = pos - p;
        let d2 = to.length_squared();
        let l = to.normalize();
        let r = d2 / (range * range);
        let falloff = (1.0 - r * r).clamp(0.0, 1.0);
        let cd = (-l).dot(Vec3::NEG_Y);
        let s = ((cd - outer.cos()) / (inner.cos() - outer.cos())).clamp(0.0, 1.0);
        let want = 3.0 * falloff * s * s * l.y.max(0.0) / d2;
        let got = map.texel(x, y)[0];
        worst = worst.max((got - want).abs() / want.max(1e-3));
        if want == 0.0 {
            assert!(
                got <= 1e-6,
                "texel {x},{y} outside the cone or range: {got}"
            );
            dark += 1;
        } else {
            lit += 1;
        }
    }
    println!("spot with range: {lit} lit, {dark} outside, max relative difference {worst:e}");
    assert!(lit > 500 && dark > 500, "{lit} lit, {dark} dark");
    // The cone term reassociates (x - a) * (1 / (b - a)) versus (x - a) / (b - a).
    assert!(worst < 1e-4, "relative difference {worst}");
}

#[test]
fn box_shadow_is_where_geometry_predicts() {
    let (lo, hi) = (Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 1.0, 0.5));
    let scene = floor_with_boxes(6.0, &[((lo + hi) * 0.5, hi - lo)]);
    let settings = BakeSettings {
        texels_per_unit: 16.0,
        atlas_size: 256,
        ..BakeSettings::default()
    };
    let items = all_items(&scene);
    let scene = lightmap::unwrap(&scene, &items, &settings).unwrap().scene;
    let pos = Vec3::new(1.5, 3.0, 0.5);
    let light = SceneLight::new(
        "point",
        LightKind::Point,
        [1.0; 3],
        8.0,
        Mat4::from_translation(pos),
    );
    let (map, _) = lightmap::bake(&scene, &items, &[light], &settings, None).unwrap();
    let margin = 2.0 / settings.texels_per_unit;
    let (mut shadowed, mut lit, mut skipped) = (0, 0, 0);
    let mut worst = 0.0f32;
    for (&(x, y), &p) in &texel_positions(&scene, 0, map.size) {
        let hits: Vec<bool> = (-1..=1)
            .flat_map(|i| (-1..=1).map(move |j| (i, j)))
            .map(|(i, j)| {
                let q = p + Vec3::new(i as f32 * margin, 0.0, j as f32 * margin);
                segment_hits_box(q, pos, lo, hi)
            })
            .collect();
        let got = map.texel(x, y);
        if hits.iter().all(|&h| h) {
            assert_eq!(got, [0.0; 3], "texel {x},{y} at {p} should be in shadow");
            shadowed += 1;
        } else if hits.iter().all(|&h| !h) {
            let want = point_light_on_floor(p, pos, Vec3::splat(8.0));
            assert!(got[0] > 0.0, "texel {x},{y} at {p} should be lit");
            worst = worst.max((got[0] - want.x).abs() / want.x);
            lit += 1;
        } else {
            skipped += 1;
        }
    }
    println!("box shadow: {shadowed} shadowed, {lit} lit, {skipped} near the edge skipped; lit max relative difference {worst:e}");
    assert!(shadowed > 300, "only {shadowed} texels clearly in shadow");
    assert!(lit > 5000, "only {lit} texels clearly lit");
    assert!(worst < 1e-5);
}

#[test]
fn second_bake_loads_from_cache_and_inputs_change_the_key() {
    let dir = temp_cache("hit");
    let scene = floor_with_boxes(4.0, &[(Vec3::new(0.0, 0.5, 0.0), Vec3::ONE)]);
    let items = all_items(&scene);
    let settings = BakeSettings {
        texels_per_unit: 8.0,
        atlas_size: 128,
        ..BakeSettings::default()
    };
    let scene = lightmap::unwrap(&scene, &items, &settings).unwrap().scene;
    let light = |i: f32| {
        SceneLight::new(
            "p",
            LightKind::Point,
            [1.0; 3],
            i,
            Mat4::from_translation(Vec3::new(1.0, 2.0, 1.0)),
        )
    };
    let (first, o1) = lightmap::bake(&scene, &items, &[light(4.0)], &settings, Some(&dir)).unwrap();
    assert_eq!(o1, CacheOutcome::Baked);
    assert!(lightmap::cache_path(&dir, &first.key).is_file());
    let (second, o2) =
        lightmap::bake(&scene, &items, &[light(4.0)], &settings, Some(&dir)).unwrap();
    assert_eq!(o2, CacheOutcome::Loaded);
    assert_eq!(first, second, "cached map differs from the baked one");

    // A different light, setting or transform: another key, baked anew.
    let (other, o3) = lightmap::bake(&scene, &items, &[light(5.0)], &settings, Some(&dir)).unwrap();
    assert_eq!(o3, CacheOutcome::Baked);
    assert_ne!(other.key, first.key);
    let biased = BakeSettings {
        shadow_bias: 2e-3,
        ..settings
    };
    let (b, o4) = lightmap::bake(&scene, &items, &[light(4.0)], &biased, Some(&dir)).unwrap();
    assert_eq!(o4, CacheOutcome::Baked);
    assert_ne!(b.key, first.key);
    let mut moved = scene.clone();
    let box_node = moved.nodes.iter().position(|n| n.name == "box 0").unwrap();
    moved.nodes[box_node].transform = Mat4::from_translation(Vec3::new(0.1, 0.5, 0.0));
    let (m, o5) = lightmap::bake(&moved, &items, &[light(4.0)], &settings, Some(&dir)).unwrap();
    assert_eq!(o5, CacheOutcome::Baked);
    assert_ne!(m.key, first.key);
    // The key is stable: the same inputs give the same key in a fresh bake.
    let (again, _) = lightmap::bake(&scene, &items, &[light(4.0)], &settings, None).unwrap();
    assert_eq!(again.key, first.key);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn corrupt_cache_file_is_rebaked() {
    let dir = temp_cache("corrupt");
    let scene = floor_with_boxes(2.0, &[]);
    let settings = BakeSettings {
        texels_per_unit: 8.0,
        atlas_size: 32,
        ..BakeSettings::default()
    };
    let scene = lightmap::unwrap(&scene, &[0], &settings).unwrap().scene;
    let light = SceneLight::new(
        "p",
        LightKind::Point,
        [1.0; 3],
        2.0,
        Mat4::from_translation(Vec3::new(0.0, 1.0, 0.0)),
    );
    let lights = [light];
    let (good, _) = lightmap::bake(&scene, &[0], &lights, &settings, Some(&dir)).unwrap();
    let path = lightmap::cache_path(&dir, &good.key);
    let bytes = std::fs::read(&path).unwrap();

    let mut flipped = bytes.clone();
    flipped[100] ^= 0x40;
    let damage: [(&str, Vec<u8>, &str); 4] = [
        (
            "truncated",
            bytes[..bytes.len() / 2].to_vec(),
            "bytes, expected",
        ),
        ("flipped bit", flipped, "checksum"),
        ("garbage", b"hello".to_vec(), "magic"),
        ("empty", Vec::new(), "magic"),
    ];
    for (what, content, reason) in damage {
        std::fs::write(&path, &content).unwrap();
        let (map, outcome) = lightmap::bake(&scene, &[0], &lights, &settings, Some(&dir)).unwrap();
        match &outcome {
            CacheOutcome::Rebaked(r) => assert!(r.contains(reason), "{what}: reason '{r}'"),
            o => panic!("{what}: {o:?}"),
        }
        assert_eq!(map, good, "{what}: rebaked map differs");
        // The file was replaced: the next bake loads it.
        let (_, next) = lightmap::bake(&scene, &[0], &lights, &settings, Some(&dir)).unwrap();
        assert_eq!(next, CacheOutcome::Loaded, "{what}");
    }
    // No temporary files are left behind.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A room: floor, ceiling and four walls facing inward, three boxes.
fn room() -> Scene {
    use std::f32::consts::{FRAC_PI_2, PI};
    let mut s = floor_with_boxes(
        8.0,
        &[
            (Vec3::new(-1.5, 0.5, -1.0), Vec3::ONE),
            (Vec3::new(1.5, 0.75, 1.0), Vec3::new(1.0, 1.5, 1.0)),
            (Vec3::new(0.5, 0.25, -2.5), Vec3::new(2.0, 0.5, 0.8)),
        ],
    );
    let mut b = SceneBuilder {
        scene: std::mem::take(&mut s),
    };
    let white = 0;
    let wall =
        |yaw: f32| Mat4::from_rotation_y(yaw) * Mat4::from_translation(Vec3::new(0.0, 1.5, -4.0));
    for (k, yaw) in [0.0, FRAC_PI_2, PI, -FRAC_PI_2].into_iter().enumerate() {
        b.object(
            &format!("wall {k}"),
            quad(8.0, 3.0, [1.0, 1.0], white),
            wall(yaw),
        );
    }
    b.object(
        "ceiling",
        quad(8.0, 8.0, [1.0, 1.0], white),
        Mat4::from_translation(Vec3::new(0.0, 3.0, 0.0)) * Mat4::from_rotation_x(FRAC_PI_2),
    );
    b.scene
}

#[test]
fn charts_do_not_overlap_and_uvs_lie_in_the_atlas() {
    let scene = room();
    let items = all_items(&scene);
    let settings = BakeSettings {
        texels_per_unit: 10.0,
        atlas_size: 256,
        ..BakeSettings::default()
    };
    let out = lightmap::unwrap(&scene, &items, &settings).unwrap();
    let size = settings.atlas_size;
    let pad = settings.padding as f32;
    // Floor, 4 walls, ceiling: one chart each; 3 boxes of 6 faces.
    assert_eq!(out.charts.len(), 6 + 3 * 6);
    for (i, a) in out.charts.iter().enumerate() {
        let [x, y, w, h] = a.rect;
        assert!(
            x + w <= size && y + h <= size,
            "chart {i} leaves the atlas: {:?}",
            a.rect
        );
        for (j, b) in out.charts.iter().enumerate().take(i) {
            let [u, v, bw, bh] = b.rect;
            let apart = x + w <= u || u + bw <= x || y + h <= v || v + bh <= y;
            assert!(
                apart,
                "charts {i} {:?} and {j} {:?} overlap",
                a.rect, b.rect
            );
        }
        // Its triangles' uv1 lie inside its rectangle less the padding.
        let d = out.scene.draw_items()[a.item];
        let p = &out.scene.meshes[d.mesh].primitives[d.primitive];
        for &t in &a.triangles {
            for k in p.triangle(t as usize) {
                let uv = p.vertices[k as usize].uv1;
                let (tx, ty) = (uv[0] * size as f32, uv[1] * size as f32);
                let eps = 1e-3;
                assert!(
                    tx >= x as f32 + pad - eps
                        && tx <= (x + w) as f32 - pad + eps
                        && ty >= y as f32 + pad - eps
                        && ty <= (y + h) as f32 - pad + eps,
                    "chart {i}: uv1 {uv:?} outside its content {:?}",
                    a.rect
                );
            }
        }
    }
    for d in out.scene.draw_items() {
        let p = &out.scene.meshes[d.mesh].primitives[d.primitive];
        for v in &p.vertices {
            assert!(
                v.uv1.iter().all(|c| (0.0..=1.0).contains(c)),
                "uv1 {:?}",
                v.uv1
            );
        }
    }
    // The geometry drawn is unchanged: same triangles in world space.
    let before = scene.draw_items();
    let after = out.scene.draw_items();
    assert_eq!(before.len(), after.len());
    for (a, b) in before.iter().zip(&after) {
        let (pa, pb) = (
            &scene.meshes[a.mesh].primitives[a.primitive],
            &out.scene.meshes[b.mesh].primitives[b.primitive],
        );
        assert_eq!(pa.draw_count(), pb.draw_count());
        for t in 0..pa.draw_count() as usize / 3 {
            let (ta, tb) = (pa.triangle(t), pb.triangle(t));
            for k in 0..3 {
                let (va, vb) = (pa.vertices[ta[k] as usize], pb.vertices[tb[k] as usize]);
                assert_eq!(
                    (va.position, va.normal, va.uv0),
                    (vb.position, vb.normal, vb.uv0)
                );
            }
        }
    }
    // Too small an atlas is an error that says so.
    let small = BakeSettings {
        atlas_size: 64,
        ..settings
    };
    let err = lightmap::unwrap(&scene, &items, &small)
        .unwrap_err()
        .to_string();
    assert!(err.contains("atlas_size"), "{err}");
    // Items that do not exist are named.
    let err = lightmap::unwrap(&scene, &[99], &settings)
        .unwrap_err()
        .to_string();
    assert!(err.contains("99"), "{err}");
}

#[test]
fn shared_mesh_gets_one_copy_per_static_node() {
    let mut scene = floor_with_boxes(4.0, &[(Vec3::new(-1.0, 0.5, 0.0), Vec3::ONE)]);
    // A second node drawing the box mesh.
    let mut node = engine::scene::Node::new("box again");
    node.mesh = Some(1);
    node.transform = Mat4::from_translation(Vec3::new(1.0, 0.5, 0.0));
    scene.nodes.push(node);
    scene.roots.push(scene.nodes.len() - 1);
    let items = all_items(&scene);
    let out = lightmap::unwrap(&scene, &items, &BakeSettings::default()).unwrap();
    let d = out.scene.draw_items();
    assert_ne!(d[1].mesh, d[2].mesh, "both boxes still share one mesh");
    let uv = |i: usize| out.scene.meshes[d[i].mesh].primitives[0].vertices[0].uv1;
    assert_ne!(uv(1), uv(2));
}

#[test]
fn room_bake_time() {
    let scene = room();
    let items = all_items(&scene);
    let settings = BakeSettings {
        texels_per_unit: 10.0,
        atlas_size: 256,
        ..BakeSettings::default()
    };
    let scene = lightmap::unwrap(&scene, &items, &settings).unwrap().scene;
    let lights = [
        SceneLight::new(
            "lamp",
            LightKind::Point,
            [1.0, 0.9, 0.8],
            6.0,
            Mat4::from_translation(Vec3::new(0.5, 2.6, 0.5)),
        ),
        SceneLight::aimed(
            "spot",
            LightKind::Spot {
                inner_cone: 0.3,
                outer_cone: 0.6,
            },
            [0.6, 0.7, 1.0],
            20.0,
            Vec3::new(-3.5, 2.8, 3.5),
            Vec3::new(0.0, 0.0, 0.0),
        ),
        SceneLight::aimed(
            "sun",
            LightKind::Directional,
            [0.2; 3],
            1.0,
            Vec3::new(1.0, 3.0, 2.0),
            Vec3::ZERO,
        ),
    ];
    let start = std::time::Instant::now();
    let (map, _) = lightmap::bake(&scene, &items, &lights, &settings, None).unwrap();
    let secs = start.elapsed().as_secs_f64();
    let surface = map.mask.iter().filter(|&&m| m == mask::SURFACE).count();
    let dark = map
        .texels
        .iter()
        .zip(&map.mask)
        .filter(|(t, &m)| m == mask::SURFACE && t.iter().all(|&c| c == 0.0))
        .count();
    println!(
        "room bake: {}x{} atlas, {surface} surface texels ({dark} unlit), {} lights, {:.3} s on {} threads",
        map.size,
        map.size,
        lights.len(),
        secs,
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    assert!(surface > 20_000);
    assert!(dark > 0 && dark < surface / 2);
}

#[test]
fn baked_light_equals_the_phong_twin_diffuse() {
    // The Phong fragment twin with a white, non-specular material and no ambient light
    // outputs exactly its diffuse sum: what the baker stores for unshadowed texels.
    use reference::{Fragment, Sampler, Texture2D};
    use techniques::phong::twin::{BoundTexture, MaterialBinding, VARYINGS};
    use techniques::phong::MaterialData;
    let scene = floor_with_boxes(4.0, &[]);
    let settings = BakeSettings {
        texels_per_unit: 8.0,
        atlas_size: 64,
        ..BakeSettings::default()
    };
    let scene = lightmap::unwrap(&scene, &[0], &settings).unwrap().scene;
    let lights = [
        SceneLight::new(
            "point",
            LightKind::Point,
            [1.0, 0.5, 0.25],
            4.0,
            Mat4::from_translation(Vec3::new(0.5, 1.5, 0.0)),
        )
        .with_range(3.0),
        SceneLight::aimed(
            "spot",
            LightKind::Spot {
                inner_cone: 0.2,
                outer_cone: 0.5,
            },
            [0.2, 1.0, 0.4],
            6.0,
            Vec3::new(-1.0, 2.0, 1.0),
            Vec3::new(-0.5, 0.0, 0.5),
        ),
        SceneLight::aimed(
            "sun",
            LightKind::Directional,
            [0.3; 3],
            1.0,
            Vec3::new(2.0, 3.0, 1.0),
            Vec3::ZERO,
        ),
    ];
    let (map, _) = lightmap::bake(&scene, &[0], &lights, &settings, None).unwrap();
    let view =
        techniques::phong::View::look_at(Vec3::new(0.0, 3.0, 4.0), Vec3::ZERO, 1.0, 1.0, 0.1, 20.0);
    let frame = techniques::phong::frame_data(&view, [0.0; 3], &lights).unwrap();
    let white = Texture2D::from_rgba8(1, 1, &[[255; 4]]).unwrap();
    let tex = BoundTexture {
        raw: &white,
        decoded: &white,
        srgb: false,
        sampler: Sampler::default(),
        mipmapped: false,
    };
    let material = MaterialBinding {
        data: MaterialData {
            diffuse: [1.0; 4],
            params: [0.0, 2.0, 1.0, 0.0],
            ..MaterialData::default()
        },
        base: tex,
        normal: tex,
    };
    let d = scene.draw_items()[0];
    let normal = d.world.inverse().transpose().transform_vector3(Vec3::Z);
    let mut worst = 0.0f32;
    let texels = texel_positions(&scene, 0, map.size);
    for (&(x, y), &p) in &texels {
        let mut varyings = [0.0f32; VARYINGS];
        varyings[..3].copy_from_slice(&p.to_array());
        varyings[3..6].copy_from_slice(&normal.to_array());
        varyings[14..18].copy_from_slice(&[1.0; 4]);
        let f = Fragment {
            x: 0,
            y: 0,
            frag_coord: [0.0; 4],
            varyings,
            ddx: [0.0; VARYINGS],
            ddy: [0.0; VARYINGS],
            front_facing: true,
            primitive_id: 0,
            coverage: 1,
        };
        let phong = techniques::phong::twin::fragment(
            &frame,
            &material,
            &techniques::phong::fx::Fx::NONE,
            &f,
        )
        .unwrap();
        let got = map.texel(x, y);
        for k in 0..3 {
            worst = worst.max((got[k] - phong[k]).abs() / phong[k].abs().max(1e-3));
        }
    }
    println!(
        "Phong twin: {} texels, 3 lights, max relative difference {worst:e}",
        texels.len()
    );
    // Measured: 0 (bit for bit).
    assert!(worst < 1e-6, "relative difference {worst}");
}
