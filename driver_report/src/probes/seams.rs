//! The cube-seam probe (`texturing/cube-seams`): LINEAR filtering of a cube map across
//! face edges and at a corner.
//!
//! A cube map of six flat colours (4x4 texels per face, one colour per face) is sampled
//! with a LINEAR sampler along eight sweeps of 128 directions that cross a face edge (or,
//! in the last sweep, run diagonally into the corner of +X, +Y and +Z) in steps of 1/32
//! texel, into an R32G32B32A32_SFLOAT target. Vulkan always filters cube maps seamlessly
//! (specification, "Cube Map Edge Handling"): a texel of the 2x2 footprint that falls off
//! the face is taken from the neighbouring face, and a texel off the face in both
//! directions (a corner) is the average of the three texels that meet there. With flat
//! faces the analytic answer is therefore a blend of the two faces' colours, 50/50
//! exactly on the edge, ramping over one texel across it, and the average of the three
//! faces' colours exactly at a corner.
//!
//! The software reference models NEAREST cube lookups only, so on the reference the
//! probe is skipped (and counted).

use super::{Finding, ProbeInfo, Target};
use crate::images::{self, Picture};
use crate::model::{ProbeResult, Verdict};
use anyhow::{anyhow, Result};
use engine::descriptors::{Binding, Sampler};
use engine::resources::Buffer;
use engine::{vk, Context};
use probekit::probe::{self as shader_probe, F32X4, H, W};
use std::path::Path;

/// Texels along a face's side.
const N: u32 = 4;

/// Rows of the probe target per sweep (the strip shows each sweep as a band).
const BAND: u32 = 8;

/// Sweep steps (one per column); column [`EDGE_COLUMN`] is exactly on the edge.
const STEPS: u32 = W;

/// The column whose direction lies exactly on the edge (or the corner).
const EDGE_COLUMN: u32 = 64;

/// Step along the cube's surface per column, in cube units (a face is 2 units wide, so
/// with [`N`] = 4 this is 1/32 texel).
const STEP: f32 = 1.0 / 64.0;

/// Identical: every channel within this of the analytic answer (plus float rounding).
const IDENTICAL_TOL: f32 = 1.0 / 255.0;
/// Within tolerance: every channel within this.
const WITHIN_TOL: f32 = 2.0 / 255.0;
/// Tolerance of the 8-bit picture comparison, in steps.
const PICTURE_TOL: u8 = 2;

/// Seamless when, one step either side of each edge, the other face's weight is at
/// least this (analytic 15/32; a clamp at the face edge gives 0).
const SEAMLESS_MIN_WEIGHT: f32 = 0.1;

/// The face colours, in Vulkan's layer order +X, -X, +Y, -Y, +Z, -Z: neighbouring faces
/// always differ, and the corner +X, +Y, +Z averages to (85, 85, 85).
const COLOURS: [[u8; 3]; 6] = [
    [255, 0, 0],
    [0, 255, 255],
    [0, 255, 0],
    [255, 0, 255],
    [0, 0, 255],
    [255, 255, 0],
];

const FACE_NAMES: [&str; 6] = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"];

/// The reason the probe does not run on the reference.
pub const REFERENCE_SKIP: &str = "the reference reproduces NEAREST cube lookups only \
    (reference::texture::cube_texel_nearest_lavapipe); LINEAR cube filtering across faces \
    is not modelled";

/// What a sweep crosses.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    /// The edge from face `a` (p < 0) to face `b` (p >= 0).
    Edge,
    /// The edge from `a` to `b` close enough to a corner that the corner texel (the
    /// average of three) is in the footprint.
    NearCorner,
    /// Diagonally from the centre of `a` into the corner of `a`, `b` and `third`, then
    /// out over `b`.
    Corner { third: usize },
}

/// One sweep: directions `dir(p)` for p from -1 to 63/64 cube units along the surface,
/// p = 0 on the edge.
struct Sweep {
    name: &'static str,
    a: usize,
    b: usize,
    kind: Kind,
    dir: fn(f32) -> [f32; 3],
}

fn sweeps() -> [Sweep; 8] {
    [
        Sweep {
            name: "+X|+Z, middle of the edge",
            a: 0,
            b: 4,
            kind: Kind::Edge,
            dir: |p| {
                if p < 0.0 {
                    [1.0, 0.0, 1.0 + p]
                } else {
                    [1.0 - p, 0.0, 1.0]
                }
            },
        },
        Sweep {
            name: "+X|+Y",
            a: 0,
            b: 2,
            kind: Kind::Edge,
            dir: |p| {
                if p < 0.0 {
                    [1.0, 1.0 + p, 0.0]
                } else {
                    [1.0 - p, 1.0, 0.0]
                }
            },
        },
        Sweep {
            name: "-X|-Y",
            a: 1,
            b: 3,
            kind: Kind::Edge,
            dir: |p| {
                if p < 0.0 {
                    [-1.0, -(1.0 + p), 0.0]
                } else {
                    [-(1.0 - p), -1.0, 0.0]
                }
            },
        },
        Sweep {
            name: "+Z|-Y",
            a: 4,
            b: 3,
            kind: Kind::Edge,
            dir: |p| {
                if p < 0.0 {
                    [0.0, -(1.0 + p), 1.0]
                } else {
                    [0.0, -1.0, 1.0 - p]
                }
            },
        },
        Sweep {
            name: "-Z|-X",
            a: 5,
            b: 1,
            kind: Kind::Edge,
            dir: |p| {
                if p < 0.0 {
                    [-(1.0 + p), 0.0, -1.0]
                } else {
                    [-1.0, 0.0, -(1.0 - p)]
                }
            },
        },
        Sweep {
            name: "+Y|-Z",
            a: 2,
            b: 5,
            kind: Kind::Edge,
            dir: |p| {
                if p < 0.0 {
                    [0.0, 1.0, -(1.0 + p)]
                } else {
                    [0.0, 1.0 - p, -1.0]
                }
            },
        },
        Sweep {
            name: "+X|+Z, a quarter texel from the +Y corner",
            a: 0,
            b: 4,
            kind: Kind::NearCorner,
            dir: |p| {
                if p < 0.0 {
                    [1.0, 0.875, 1.0 + p]
                } else {
                    [1.0 - p, 0.875, 1.0]
                }
            },
        },
        Sweep {
            name: "diagonal through the +X+Y+Z corner",
            a: 0,
            b: 2,
            kind: Kind::Corner { third: 4 },
            dir: |p| {
                if p < 0.0 {
                    [1.0, 1.0 + p, 1.0 + p]
                } else {
                    [1.0 - p, 1.0, 1.0 - p]
                }
            },
        },
    ]
}

/// The sweep parameter of column `x`, in cube units.
fn param(x: u32) -> f32 {
    (x as f32 - EDGE_COLUMN as f32) * STEP
}

/// A face colour in [0, 1].
fn colour(face: usize) -> [f32; 3] {
    COLOURS[face].map(|c| f32::from(c) / 255.0)
}

/// The six flat RGBA8 faces.
fn faces() -> [Vec<u8>; 6] {
    std::array::from_fn(|f| {
        let [r, g, b] = COLOURS[f];
        [r, g, b, 255].repeat((N * N) as usize)
    })
}

/// The direction of face coordinates (`sc`, `tc`) in [-1, 1] (beyond, off the face) on
/// `face`: the inverse of the Vulkan cube map face selection table.
fn face_dir(face: usize, sc: f32, tc: f32) -> [f32; 3] {
    match face {
        0 => [1.0, -tc, -sc],
        1 => [-1.0, -tc, sc],
        2 => [sc, 1.0, tc],
        3 => [sc, -1.0, -tc],
        4 => [sc, -tc, 1.0],
        _ => [-sc, -tc, -1.0],
    }
}

/// The face a texel centre (`i`, `j`) of `face`, possibly one texel off it, lies on.
fn face_of_texel(face: usize, i: i64, j: i64) -> usize {
    let centre = |k: i64| 2.0 * (k as f32 + 0.5) / N as f32 - 1.0;
    reference::texture::cube_face_uv(face_dir(face, centre(i), centre(j))).map_or(face, |r| r.0)
}

/// The colour of texel (`i`, `j`) of `face` under seamless edge handling: the
/// neighbouring face's texel when off the face in one direction, the average of the
/// three texels meeting there when off it in both (a corner).
fn texel(face: usize, i: i64, j: i64) -> [f32; 3] {
    let n = i64::from(N);
    let inside = |k: i64| (0..n).contains(&k);
    match (inside(i), inside(j)) {
        (true, true) => colour(face),
        (false, false) => {
            let a = colour(face_of_texel(face, i, j.clamp(0, n - 1)));
            let b = colour(face_of_texel(face, i.clamp(0, n - 1), j));
            let c = colour(face);
            std::array::from_fn(|k| (a[k] + b[k] + c[k]) / 3.0)
        }
        _ => colour(face_of_texel(face, i, j)),
    }
}

/// The analytic seamless LINEAR lookup of the flat cube map along `d`.
fn analytic(d: [f32; 3]) -> Result<[f32; 3]> {
    let (face, [s, t]) =
        reference::texture::cube_face_uv(d).ok_or_else(|| anyhow!("direction {d:?}"))?;
    let (u, v) = (s * N as f32 - 0.5, t * N as f32 - 0.5);
    let (i0, j0) = (u.floor(), v.floor());
    let (a, b) = (u - i0, v - j0);
    let (i0, j0) = (i0 as i64, j0 as i64);
    let mut out = [0.0f32; 3];
    for (di, dj, w) in [
        (0, 0, (1.0 - a) * (1.0 - b)),
        (1, 0, a * (1.0 - b)),
        (0, 1, (1.0 - a) * b),
        (1, 1, a * b),
    ] {
        let c = texel(face, i0 + di, j0 + dj);
        for k in 0..3 {
            out[k] += w * c[k];
        }
    }
    Ok(out)
}

/// The weight of face `b`'s colour in `c`, as the projection of `c` onto the line from
/// face `a`'s colour to face `b`'s.
fn weight(c: [f32; 3], a: usize, b: usize) -> f32 {
    let (ca, cb) = (colour(a), colour(b));
    let (mut num, mut den) = (0.0, 0.0);
    for k in 0..3 {
        num += (c[k] - ca[k]) * (cb[k] - ca[k]);
        den += (cb[k] - ca[k]) * (cb[k] - ca[k]);
    }
    if den > 0.0 {
        num / den
    } else {
        0.0
    }
}

/// The directions of the probe target, row-major, one vec4 per pixel.
fn directions() -> Vec<[f32; 4]> {
    let sweeps = sweeps();
    (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .map(|(x, y)| {
            let s = &sweeps[((y / BAND) as usize).min(sweeps.len() - 1)];
            let [dx, dy, dz] = (s.dir)(param(x));
            [dx, dy, dz, 0.0]
        })
        .collect()
}

/// Renders the sweeps on `ctx`: one RGBA float per pixel of the W x H target.
fn device_samples(ctx: &Context, dirs: &[[f32; 4]]) -> Result<Vec<[f32; 4]>> {
    let f = faces();
    let cube = engine::scene::gpu::upload_cube(
        ctx,
        "report seams cube",
        N,
        [&f[0], &f[1], &f[2], &f[3], &f[4], &f[5]],
        vk::Format::R8G8B8A8_UNORM,
    )?;
    let sampler = Sampler::new(
        ctx,
        "report seams",
        vk::Filter::LINEAR,
        vk::SamplerAddressMode::CLAMP_TO_EDGE,
    )?;
    let buf = Buffer::with_data(
        ctx,
        "report seams directions",
        bytemuck::cast_slice(dirs),
        vk::BufferUsageFlags::STORAGE_BUFFER,
    )?;
    let push: Vec<u8> = [W, 0, 0, 0].iter().flat_map(|v| v.to_le_bytes()).collect();
    let out = shader_probe::render(
        ctx,
        probekit::shaders::PROBE_FULLSCREEN_VERT,
        probekit::shaders::PROBE_CUBE_FRAG,
        vk::PrimitiveTopology::TRIANGLE_LIST,
        3,
        &[F32X4],
        &[Binding::Storage(&buf), Binding::sampled(&cube, &sampler)],
        &push,
    )?;
    let px = shader_probe::floats(out.first().ok_or_else(|| anyhow!("no attachment"))?);
    if px.len() != (W * H) as usize {
        return Err(anyhow!("{} pixels read back, not {}", px.len(), W * H));
    }
    Ok(px)
}

/// A strip picture: each pixel the colour of its sample, rounded to 8 bits.
fn strip(samples: &[[f32; 3]]) -> Result<Picture> {
    let rgba8 = samples
        .iter()
        .flat_map(|c| {
            let q = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
            [q(c[0]), q(c[1]), q(c[2]), 255]
        })
        .collect();
    Picture::new(W, H, rgba8)
}

/// Offsets (in texels) of the first and last samples of a sweep row in which both faces
/// contribute (weight strictly between 0 and 1, by half an 8-bit step).
fn blend_zone(row: &[[f32; 3]], a: usize, b: usize) -> Option<(f32, f32)> {
    let texels = |x: u32| param(x) * N as f32 / 2.0;
    let eps = 0.5 / 255.0;
    let inside: Vec<u32> = (0..STEPS)
        .filter(|&x| {
            let w = weight(row[x as usize], a, b);
            w > eps && w < 1.0 - eps
        })
        .collect();
    Some((texels(*inside.first()?), texels(*inside.last()?)))
}

fn rgb255(c: [f32; 3]) -> String {
    format!(
        "({:.1}, {:.1}, {:.1})/255",
        c[0] * 255.0,
        c[1] * 255.0,
        c[2] * 255.0
    )
}

fn zone_text(z: Option<(f32, f32)>) -> String {
    match z {
        Some((lo, hi)) => format!("{lo:+.3}..{hi:+.3} texel"),
        None => "none".into(),
    }
}

/// The probe on a Vulkan device: the sweeps against the analytic seamless answer.
fn probe(ctx: &Context, id: &str, dir: &Path, info: &ProbeInfo) -> Result<ProbeResult> {
    let dirs = directions();
    let expected: Vec<[f32; 3]> = dirs
        .iter()
        .map(|d| analytic([d[0], d[1], d[2]]))
        .collect::<Result<_>>()?;
    let got: Vec<[f32; 3]> = device_samples(ctx, &dirs)?
        .iter()
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let mut r = images::compare(
        dir,
        &info.id,
        id,
        &strip(&got)?,
        &strip(&expected)?,
        "analytic seamless filtering",
        PICTURE_TOL,
    )?;

    let max_err = got
        .iter()
        .zip(&expected)
        .flat_map(|(g, e)| (0..3).map(move |k| (g[k] - e[k]).abs()))
        .fold(0.0f32, f32::max);
    let mut values = vec![
        (
            "tolerance".to_owned(),
            "identical: every channel of every sample within 1/255 of the analytic \
             seamless answer; within tolerance: within 2/255"
                .to_owned(),
        ),
        (
            "largest |device - analytic|".to_owned(),
            format!("{:.3}/255", max_err * 255.0),
        ),
    ];
    let mut seamless = true;
    let mut clamped = Vec::new();
    let mut corner_ok = true;
    for (n, s) in sweeps().iter().enumerate() {
        let row = (n as u32 * BAND * W) as usize;
        let (g, e) = (
            &got[row..row + W as usize],
            &expected[row..row + W as usize],
        );
        let at = EDGE_COLUMN as usize;
        match s.kind {
            Kind::Edge | Kind::NearCorner => {
                let before = weight(g[at - 1], s.a, s.b);
                let after = 1.0 - weight(g[at + 1], s.a, s.b);
                if before < SEAMLESS_MIN_WEIGHT || after < SEAMLESS_MIN_WEIGHT {
                    seamless = false;
                    clamped.push(s.name);
                }
                values.push((
                    format!("{}: weight of {} at the edge", s.name, FACE_NAMES[s.b]),
                    format!(
                        "{:.4} (analytic {:.4}); {} weight 1/32 texel before the edge \
                         {:.4}, {} weight 1/32 texel after {:.4}; {}",
                        weight(g[at], s.a, s.b),
                        weight(e[at], s.a, s.b),
                        FACE_NAMES[s.b],
                        before,
                        FACE_NAMES[s.a],
                        after,
                        if s.kind == Kind::Edge {
                            format!(
                                "blend zone {} (analytic {})",
                                zone_text(blend_zone(g, s.a, s.b)),
                                zone_text(blend_zone(e, s.a, s.b))
                            )
                        } else {
                            format!(
                                "on the edge {} (analytic {}, with 1/8 of the corner \
                                 texel, the three faces' average)",
                                rgb255(g[at]),
                                rgb255(e[at])
                            )
                        },
                    ),
                ));
            }
            Kind::Corner { third } => {
                let avg: [f32; 3] = std::array::from_fn(|k| {
                    (colour(s.a)[k] + colour(s.b)[k] + colour(third)[k]) / 3.0
                });
                let ok = (0..3).all(|k| (g[at][k] - avg[k]).abs() <= IDENTICAL_TOL + 1e-6);
                corner_ok &= ok;
                values.push((
                    format!(
                        "corner of {}, {}, {}",
                        FACE_NAMES[s.a], FACE_NAMES[s.b], FACE_NAMES[third]
                    ),
                    format!(
                        "{} at the corner; three faces' average {}: {}",
                        rgb255(g[at]),
                        rgb255(avg),
                        if ok { "yes" } else { "no" }
                    ),
                ));
            }
        }
    }
    values.push((
        "seamless filtering".to_owned(),
        if seamless { "yes" } else { "no" }.to_owned(),
    ));
    values.push((
        "seamless means".to_owned(),
        format!(
            "one sample (1/32 texel) either side of every edge the other face's weight is \
             at least {SEAMLESS_MIN_WEIGHT} (analytic 15/32; a clamp at the face edge gives 0)"
        ),
    ));

    r.verdict = if max_err <= IDENTICAL_TOL + 1e-6 {
        Verdict::Identical
    } else if max_err <= WITHIN_TOL + 1e-6 {
        Verdict::WithinTolerance(format!(
            "every channel within 2/255 of the analytic seamless answer (largest \
             difference {:.3}/255; identical needs 1/255)",
            max_err * 255.0
        ))
    } else {
        Verdict::Different
    };
    if r.verdict == Verdict::Different {
        let mut why = format!(
            "Vulkan filters cube maps seamlessly (specification, \"Cube Map Edge \
             Handling\"): a texel of the LINEAR footprint off the face is read from the \
             neighbouring face, and a corner texel is the average of the three texels \
             meeting there. The largest difference from that answer is {:.2}/255.",
            max_err * 255.0
        );
        if !seamless {
            why.push_str(&format!(
                " Across {} the neighbouring face did not contribute next to the edge: \
                 the face was clamped, not filtered across.",
                clamped.join("; ")
            ));
        }
        if !corner_ok {
            why.push_str(
                " At the corner the result is not the three faces' average (the corner \
                 texel is not the average of the three meeting texels).",
            );
        }
        r.explanation = Some(why);
    }
    r.values = values;
    Ok(r)
}

/// Runs `texturing/cube-seams` on `target`, writing its pictures into `dir`. On the
/// reference the finding is skipped ([`REFERENCE_SKIP`]); any error on a device becomes a
/// skipped finding with the reason.
pub fn run(target: Target<'_>, dir: &Path) -> Vec<Finding> {
    let info = ProbeInfo {
        id: "texturing/cube-seams".to_owned(),
        group: "Texturing".to_owned(),
        description: format!(
            "LINEAR lookups of a cube map of six flat colours ({N}x{N} texels a face) along \
             eight sweeps of {STEPS} directions in steps of 1/32 texel (one band of rows \
             each): six across face edges, one across an edge a quarter texel from a \
             corner, one diagonally through the corner of +X, +Y and +Z, into an \
             R32G32B32A32_SFLOAT target; the answer is the specification's seamless \
             filtering (\"Cube Map Edge Handling\"): 50/50 of the two faces on the edge, a \
             one-texel ramp across it, the three faces' average at the corner"
        ),
    };
    let ctx = match target {
        Target::Vulkan { ctx, .. } => ctx,
        Target::Reference => return vec![Finding::skipped(info, &target, REFERENCE_SKIP)],
    };
    let finding = super::attributed(target, &info.id.clone(), || {
        match probe(ctx, target.id(), dir, &info) {
            Ok(mut result) => {
                result.device = target.id().to_owned();
                Finding {
                    probe: info,
                    result,
                    measured: Vec::new(),
                }
            }
            Err(e) => Finding::skipped(info, &target, format!("error: {e:#}")),
        }
    });
    vec![finding]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f32; 3], b: [f32; 3]) -> bool {
        (0..3).all(|k| (a[k] - b[k]).abs() < 1e-5)
    }

    #[test]
    fn analytic_answer_blends_edges_and_averages_corners() {
        for s in sweeps() {
            let at = analytic((s.dir)(0.0)).unwrap();
            match s.kind {
                Kind::Edge => {
                    assert!((weight(at, s.a, s.b) - 0.5).abs() < 1e-6, "{}", s.name);
                    // Far inside each face: that face's colour alone.
                    assert!(close(analytic((s.dir)(-1.0)).unwrap(), colour(s.a)));
                    assert!(close(analytic((s.dir)(0.75)).unwrap(), colour(s.b)));
                    // Half a texel (1/4 unit) either side: the ramp ends.
                    assert!(close(analytic((s.dir)(-0.25)).unwrap(), colour(s.a)));
                    assert!(close(analytic((s.dir)(0.25)).unwrap(), colour(s.b)));
                }
                Kind::NearCorner => {
                    // 3/8 of each face, 1/8 of +Y and 1/8 of the corner average.
                    let want = [106.25 / 255.0, 42.5 / 255.0, 106.25 / 255.0];
                    assert!(close(at, want), "{at:?}");
                }
                Kind::Corner { .. } => {
                    assert!(close(at, [85.0 / 255.0; 3]), "{at:?}");
                }
            }
        }
    }

    #[test]
    fn reference_is_skipped_with_the_reason() {
        let dir = std::env::temp_dir().join("driver_report_seams_reference");
        let f = run(Target::Reference, &dir);
        assert_eq!(f.len(), 1);
        assert_eq!(f[0].probe.id, "texturing/cube-seams");
        assert_eq!(f[0].result.verdict, Verdict::Skipped(REFERENCE_SKIP.into()));
    }

    #[test]
    fn lavapipe_filters_seamlessly_without_validation_messages() {
        let ctx = match engine::Context::new(&engine::ContextDesc::for_lavapipe_tests("seams")) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("seams: no lavapipe context ({e}); skipped");
                return;
            }
        };
        let dir = std::env::temp_dir().join(format!(
            "driver_report_seams_lavapipe_{}",
            std::process::id()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        let f = run(
            Target::Vulkan {
                ctx: &ctx,
                id: "llvmpipe",
            },
            &dir,
        );
        assert_eq!(f.len(), 1);
        let r = &f[0].result;
        for (k, v) in &r.values {
            println!("{k}: {v}");
        }
        println!("verdict: {:?}, stats: {:?}", r.verdict, r.stats);
        assert!(!matches!(r.verdict, Verdict::Skipped(_)), "{:?}", r.verdict);
        let seamless = r.values.iter().find(|(k, _)| k == "seamless filtering");
        assert_eq!(seamless.map(|(_, v)| v.as_str()), Some("yes"), "{r:?}");
        assert_eq!(r.images.len(), 4);
        for i in &r.images {
            assert!(dir.join(&i.file).is_file(), "{}", i.file);
        }
        let counts = ctx.validation().counts();
        assert_eq!(counts.total(), 0, "{counts}");
    }
}
