//! Bit-exactness guard for reference optimisations: draws every case family through many
//! pipeline/shader variants and prints one hash per variant (colour, depth bits, hits of
//! every sample). Run before and after a change and diff the output.
//!
//! `cargo run --release -p integration --example digest > digest.txt`
//!
//! `scripts/test.sh` runs it twice, on the AVX2+FMA path and with `REFERENCE_NO_FMA=1`,
//! and fails unless both equal the committed `tests/digest-baseline.txt`. A change that
//! alters the reference's output on purpose regenerates that file in the same commit.

#![forbid(unsafe_code)]

use integration::cases;
use reference::*;

struct Fnv(u64);
impl Fnv {
    fn eat(&mut self, b: &[u8]) {
        for &x in b {
            self.0 = (self.0 ^ x as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
}

fn digest(t: &Target) -> u64 {
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    for y in 0..t.height() {
        for x in 0..t.width() {
            for s in 0..t.samples().count() {
                h.eat(&t.sample_color(x, y, s).unwrap());
                h.eat(&t.sample_depth(x, y, s).unwrap().to_bits().to_le_bytes());
                h.eat(&t.sample_hits(x, y, s).to_le_bytes());
            }
        }
    }
    h.0
}

struct Prov<'a>(&'a [[f32; 4]]);
impl FragmentShader<4> for Prov<'_> {
    const USES_VARYINGS: bool = false;
    fn shade(&self, f: &Fragment<4>) -> Option<[f32; 4]> {
        self.0.get(f.primitive_id as usize).copied()
    }
}

fn main() {
    let fams = cases::list();
    let (w, h) = (300u32, 200u32);
    for fam in fams {
        for seed in 1..=2u64 {
            let case = cases::generate(fam, seed, 1500, w, h).unwrap();
            run(fam, seed, &case, w, h);
        }
    }
    let case = cases::generate("soup", 1, 20000, 1280, 720).unwrap();
    run("soup-big", 1, &case, 1280, 720);
}

fn run(fam: &str, seed: u64, case: &cases::Case, w: u32, h: u32) {
    let mut verts = Vec::new();
    let mut flat = Vec::new();
    for t in &case.triangles {
        for v in 0..3 {
            verts.push(ClipVertex::new(t.positions[v], t.colors[v]));
        }
        flat.push(t.colors[0]);
    }
    let vp = case.viewport.map_or(Viewport::full(w, h), |v| Viewport {
        x: v.x,
        y: v.y,
        width: v.width,
        height: v.height,
        min_depth: v.min_depth,
        max_depth: v.max_depth,
    });
    let sc = case.scissor.map(|s| Rect {
        x: s.x as i32,
        y: s.y as i32,
        width: s.width,
        height: s.height,
    });
    for samples in [Samples::X1, Samples::X4] {
        for variant in 0..9 {
            let fmt = match variant {
                3 => DepthFormat::D24Unorm,
                4 => DepthFormat::D16Unorm,
                _ => DepthFormat::D32Float,
            };
            let mut p = Pipeline::new(vp);
            p.scissor = sc;
            p.samples = samples;
            p.depth = Some(DepthState {
                compare: CompareOp::Less,
                write: true,
            });
            match variant {
                1 => p.depth = None,
                2 => {
                    p.depth = Some(DepthState {
                        compare: CompareOp::GreaterOrEqual,
                        write: false,
                    });
                    p.blend = BlendMode::Alpha;
                }
                5 => {
                    p.depth_bias = Some(DepthBias {
                        constant: 3.0,
                        slope: 1.5,
                        clamp: 0.01,
                    });
                    p.cull = CullMode::Back;
                }
                6 => {
                    p.scissor = Some(Rect {
                        x: 37,
                        y: 21,
                        width: 190,
                        height: 101,
                    });
                    p.blend = BlendMode::Additive;
                    p.depth = Some(DepthState {
                        compare: CompareOp::LessOrEqual,
                        write: true,
                    });
                }
                7 => {
                    p.depth_clamp = true;
                    p.front_face = FrontFace::Clockwise;
                    p.cull = CullMode::Front;
                }
                8 => {
                    p.color_write = false;
                    p.blend = BlendMode::AlphaSeparate;
                }
                _ => {}
            }
            let mut out = Vec::new();
            for shader in 0..7 {
                let mut t = Target::with_depth_format(w, h, samples, fmt).unwrap();
                t.clear_color([3, 5, 7, 9]);
                t.clear_depth(if variant == 2 { 0.3 } else { 1.0 });
                if variant % 2 == 0 {
                    t.enable_hit_counting();
                }
                let (v, i) = (&verts, None);
                let r = match shader {
                    0 => draw(&mut t, &p, v, i, &DepthOnly),
                    1 => draw(&mut t, &p, v, i, &FlatColor([0.2, 0.4, 0.6, 0.7])),
                    2 => draw(&mut t, &p, v, i, &IdColor),
                    3 => draw(&mut t, &p, v, i, &InterpolatedColor),
                    4 => draw(&mut t, &p, v, i, &Prov(&flat)),
                    5 => draw(&mut t, &p, v, i, &|f: &Fragment<4>| {
                        Some([
                            f.frag_coord[0] / 300.0,
                            f.frag_coord[2],
                            f.frag_coord[3] * 0.5,
                            f.coverage as f32 / 15.0,
                        ])
                    }),
                    _ => draw(&mut t, &p, v, i, &|f: &Fragment<4>| {
                        if (f.x + f.y) % 3 == 0 || !f.front_facing {
                            None
                        } else {
                            Some(f.varyings)
                        }
                    }),
                };
                let stats = r.unwrap();
                out.push(format!("{:016x}/{}", digest(&t), stats.rasterized));
            }
            println!(
                "{fam} {seed} {}x v{variant}: {}",
                samples.count(),
                out.join(" ")
            );
        }
    }
}
