//! Arbitrary input never panics, and the result never depends on the thread count.

use proptest::prelude::*;
use reference::*;

fn any_coord() -> impl Strategy<Value = f32> {
    prop_oneof![
        -3.0f32..3.0,
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        Just(0.0),
        -1e30f32..1e30,
        -1e-30f32..1e-30,
    ]
}

proptest! {
    // A fixed seed: a failure on one run reproduces on every run (proptest also records
        // the failing case under proptest-regressions/, which is committed).
        #![proptest_config(ProptestConfig {
            cases: 300,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0x72656672),
            ..ProptestConfig::default()
        })]
    #[test]
    fn draw_never_panics(
        coords in proptest::collection::vec(any_coord(), 36),
        idx in proptest::collection::vec(0u32..14, 0..12),
        ms in any::<bool>(),
        cull in 0u8..4,
        clamp in any::<bool>(),
        sx in -5i32..40, sy in -5i32..40, sw in 0u32..50, sh in 0u32..50,
    ) {
        let samples = if ms { Samples::X4 } else { Samples::X1 };
        let verts: Vec<ClipVertex<1>> = coords
            .chunks(4)
            .map(|c| ClipVertex::new([c[0], c[1], c[2], c[3]], [c[0]]))
            .collect();
        let mut p = Pipeline::new(Viewport::full(70, 33));
        p.samples = samples;
        p.cull = [CullMode::None, CullMode::Front, CullMode::Back, CullMode::FrontAndBack][cull as usize];
        p.depth_clamp = clamp;
        p.scissor = Some(Rect { x: sx, y: sy, width: sw, height: sh });
        p.depth = Some(DepthState { compare: CompareOp::LessOrEqual, write: true });
        p.depth_bias = Some(DepthBias { constant: 1.0, slope: 1.0, clamp: 0.0 });
        p.blend = BlendMode::Alpha;
        let mut t = Target::new(70, 33, samples).unwrap();
        let sh = |f: &Fragment<1>| Some([f.varyings[0], 0.5, f.frag_coord[2], 0.5]);
        let _ = draw(&mut t, &p, &verts, None, &sh);
        let _ = draw(&mut t, &p, &verts, Some(&idx), &sh);
        let _ = t.resolve();
    }
}

#[test]
fn result_is_independent_of_thread_count() {
    let mut verts = vec![];
    let mut s = 1u64;
    let mut rnd = || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
        (s >> 40) as f32 / (1u64 << 24) as f32 * 2.4 - 1.2
    };
    for _ in 0..3000 {
        verts.push(ClipVertex::new(
            [rnd(), rnd(), rnd() * 0.5 + 0.5, 1.0],
            [rnd(), rnd(), rnd(), 1.0],
        ));
    }
    let render = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut p = Pipeline::new(Viewport::full(200, 150));
            p.samples = Samples::X4;
            p.blend = BlendMode::Alpha;
            let mut t = Target::new(200, 150, Samples::X4).unwrap();
            draw(&mut t, &p, &verts, None, &InterpolatedColor).unwrap();
            (t.sample_image(0), t.sample_image(3))
        })
    };
    assert_eq!(render(1), render(3));
}
