//! Cube-map sampling as lavapipe does it, measured on the driver and checked against
//! `reference::texture::cube_texel_nearest_lavapipe` (face selection and NEAREST texel
//! choice, `lp_build_cube_lookup`): a cube whose every texel encodes its own face, column
//! and row is sampled along thousands of directions (random, near face edges and corners,
//! exactly on texel boundaries, ties between axes, signed zeros), and the texel lavapipe
//! returned is compared with the reference's choice. Also checks
//! `engine::scene::gpu::upload_cube` (six layers, cube view, layer order).

#![forbid(unsafe_code)]

use engine::descriptors::{Binding, Sampler};
use engine::resources::Buffer;
use engine::{vk, Context};
use integration::probe::{floats, render, F32X4, H, W};
use integration::with_lavapipe_context;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reference::texture::{cube_face_uv, cube_texel_nearest_lavapipe};

/// A cube of `size` (at most 256) whose texel (x, y) of face f is (x, y, 40 f, 255).
fn id_faces(size: u32) -> [Vec<u8>; 6] {
    std::array::from_fn(|f| {
        let mut v = Vec::new();
        for y in 0..size {
            for x in 0..size {
                v.extend_from_slice(&[x as u8, y as u8, 40 * f as u8, 255]);
            }
        }
        v
    })
}

/// `f` moved by `k` units in the last place.
fn ulps(f: f32, k: i32) -> f32 {
    if f == 0.0 {
        return f;
    }
    f32::from_bits((f.to_bits() as i64 + k as i64) as u32)
}

/// W*H directions: random, near edges and corners, on texel boundaries, special values.
fn directions(rng: &mut ChaCha8Rng, size: u32) -> Vec<[f32; 3]> {
    let n = (W * H) as usize;
    let mut d = Vec::with_capacity(n);
    let sign = |rng: &mut ChaCha8Rng, v: f32| if rng.gen::<bool>() { v } else { -v };
    // Special values: axes, signed zeros, exact ties.
    for a in 0..3 {
        for s in [1.0f32, -1.0] {
            let mut v = [0.0f32; 3];
            v[a] = s;
            d.push(v);
            v[(a + 1) % 3] = -0.0;
            d.push(v);
        }
    }
    for v in [
        [1.0, 1.0, 0.0],
        [1.0, -1.0, 0.0],
        [-1.0, 1.0, 0.0],
        [0.0, 1.0, 1.0],
        [0.0, -1.0, -1.0],
        [1.0, 0.0, 1.0],
        [-1.0, 0.0, -1.0],
        [1.0, 1.0, 1.0],
        [-1.0, -1.0, -1.0],
        [1.0, -1.0, 1.0],
        [-0.0, 0.5, -0.0],
        [0.3, -0.0, -0.3],
    ] {
        d.push(v);
    }
    while d.len() < n {
        let kind = d.len() % 4;
        let v = match kind {
            // Uniformly random directions (any length).
            0 => {
                let s = rng.gen_range(0.01f32..100.0);
                [0, 1, 2].map(|_| rng.gen_range(-1.0f32..1.0) * s)
            }
            // Near an edge: two axes within a few ulps of each other.
            1 => {
                let a = rng.gen_range(0..3);
                let b = (a + rng.gen_range(1..3)) % 3;
                let c = 3 - a - b;
                let m = rng.gen_range(0.1f32..10.0);
                let mut v = [0.0f32; 3];
                v[a] = sign(rng, m);
                let k = rng.gen_range(-3..=3);
                v[b] = sign(rng, ulps(m, k));
                let r = m * rng.gen_range(0.0f32..1.0);
                v[c] = sign(rng, r);
                v
            }
            // Near a corner: all three within a few ulps.
            2 => {
                let m = rng.gen_range(0.1f32..10.0);
                [0, 1, 2].map(|_| {
                    let k = rng.gen_range(-3..=3);
                    sign(rng, ulps(m, k))
                })
            }
            // On (or next to) a texel boundary of a random face: minor coordinate
            // (2k/size - 1) * ma, and a major coordinate that is not a power of two.
            _ => {
                let a = rng.gen_range(0..3);
                let ma = rng.gen_range(0.2f32..5.0);
                let mut v = [0.0f32; 3];
                v[a] = sign(rng, ma);
                for o in 1..3 {
                    let k = rng.gen_range(0..=size);
                    let u = (2.0 * k as f32 / size as f32 - 1.0) * ma;
                    v[(a + o) % 3] = ulps(u, rng.gen_range(-1..=1));
                }
                v
            }
        };
        d.push(v);
    }
    d.truncate(n);
    d
}

fn nearest_clamp_sampler(ctx: &Context) -> Sampler {
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(vk::Filter::NEAREST)
        .min_filter(vk::Filter::NEAREST)
        .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
        .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .max_lod(0.0);
    Sampler::with_info(ctx, "cube probe sampler", &info).unwrap()
}

/// Samples `dirs` on lavapipe; returns the (face, x, y) each read.
fn lavapipe_texels(ctx: &Context, size: u32, dirs: &[[f32; 3]]) -> Vec<(usize, u32, u32)> {
    let faces = id_faces(size);
    let cube = engine::scene::gpu::upload_cube(
        ctx,
        "id cube",
        size,
        [0, 1, 2, 3, 4, 5].map(|i| faces[i].as_slice()),
        vk::Format::R8G8B8A8_UNORM,
    )
    .unwrap();
    let sampler = nearest_clamp_sampler(ctx);
    let data: Vec<[f32; 4]> = dirs.iter().map(|d| [d[0], d[1], d[2], 0.0]).collect();
    let buf = Buffer::with_data(
        ctx,
        "cube probe dirs",
        bytemuck::cast_slice(&data),
        vk::BufferUsageFlags::STORAGE_BUFFER,
    )
    .unwrap();
    let push: [u32; 4] = [W, 0, 0, 0];
    let out = render(
        ctx,
        probekit::shaders::PROBE_FULLSCREEN_VERT,
        probekit::shaders::PROBE_CUBE_FRAG,
        vk::PrimitiveTopology::TRIANGLE_LIST,
        3,
        &[F32X4],
        &[Binding::Storage(&buf), Binding::sampled(&cube, &sampler)],
        bytemuck::bytes_of(&push),
    )
    .unwrap();
    floats(&out[0])
        .iter()
        .map(|p| {
            let b = p.map(|c| (c * 255.0).round() as u32);
            ((b[2] / 40) as usize, b[0], b[1])
        })
        .collect()
}

/// NEAREST cube sampling: lavapipe's face and texel for every direction equal
/// `cube_texel_nearest_lavapipe`'s (goal and result: 0 mismatches).
#[test]
fn nearest_cube_texels_match_reference() {
    with_lavapipe_context("cube-sampling", |ctx| {
        let mut rng = ChaCha8Rng::seed_from_u64(0xc0be);
        let mut lines = Vec::new();
        let mut total_bad = 0;
        for size in [1u32, 16, 37, 64, 256] {
            let dirs = directions(&mut rng, size);
            let got = lavapipe_texels(ctx, size, &dirs);
            let (mut bad, mut face_bad, mut spec_face_differs) = (0, 0, 0);
            for (d, g) in dirs.iter().zip(&got) {
                let want = cube_texel_nearest_lavapipe(*d, size);
                if *g != want {
                    bad += 1;
                    face_bad += (g.0 != want.0) as usize;
                    if bad <= 10 {
                        eprintln!("size {size} dir {d:?}: lavapipe {g:?}, reference {want:?}");
                    }
                }
                // How often the plain spec table (x before y on ties) picks another face.
                spec_face_differs += cube_face_uv(*d).is_some_and(|(f, _)| f != g.0) as usize;
            }
            total_bad += bad;
            lines.push(format!(
                "size {size}: {bad}/{} texels differ ({face_bad} faces); spec-order face selection differs on {spec_face_differs}",
                dirs.len()
            ));
        }
        println!("cube nearest: {}", lines.join("; "));
        assert_eq!(total_bad, 0, "{}", lines.join("; "));
    });
}
