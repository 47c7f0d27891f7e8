//! Hand-computed checks of the lavapipe rules the reference implements.

use reference::clip::{
    clip_triangle, plane_distance, to_window, viewport_scale_translate, CLIP_PLANES, MAX_POLY,
};
use reference::color::{float_to_unorm8, lerp_norm8, lerp_norm8_truncating, mul_norm8, resolve4};
use reference::fixed::{edge_span, setup_fixed, snap, Edge, FixedTriangle, SAMPLE_POSITIONS_4X};
use reference::interp::PlaneSetup;
use reference::*;
use std::sync::Mutex;

fn pipeline(w: u32, h: u32, samples: Samples) -> Pipeline {
    let mut p = Pipeline::new(Viewport::full(w, h));
    p.samples = samples;
    p.blend = BlendMode::Additive;
    p
}

/// Clip-space vertex for a window position in a `w` x `h` full viewport.
fn win(x: f32, y: f32, w: u32, h: u32) -> ClipVertex<0> {
    ClipVertex::new(
        [x / w as f32 * 2.0 - 1.0, y / h as f32 * 2.0 - 1.0, 0.5, 1.0],
        [],
    )
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
}

const ONE: fn(&Fragment<0>) -> Option<[f32; 4]> = |_| Some([1.0 / 255.0, 0.0, 0.0, 0.0]);

#[test]
fn snap_rounds_half_to_even() {
    // (x - 0.5) * 256 = k + 0.5 ties go to the even integer.
    assert_eq!(snap(0.5 + 0.5 / 256.0, false), Some(0));
    assert_eq!(snap(0.5 + 1.5 / 256.0, false), Some(2));
    assert_eq!(snap(0.5 + 2.5 / 256.0, false), Some(2));
    assert_eq!(snap(0.5 - 0.5 / 256.0, false), Some(0));
    assert_eq!(snap(0.5 - 1.5 / 256.0, false), Some(-2));
    assert_eq!(snap(10.0, false), Some(2432));
    // MSAA omits the -0.5.
    assert_eq!(snap(2.5 / 256.0, true), Some(2));
    assert_eq!(snap(3.5 / 256.0, true), Some(4));
    assert_eq!(snap(10.0, true), Some(2560));
    assert_eq!(snap(f32::NAN, false), None);
    assert_eq!(snap(f32::INFINITY, true), None);
}

#[test]
fn edge_tie_break_is_top_left() {
    // Left edge going down (dcdx < 0): inclusive, c incremented.
    let e = Edge::new((0, 0), (0, 256));
    assert_eq!((e.c, e.dcdx, e.dcdy), (1, -256, 0));
    assert!(e.inside(0, 100));
    // The same edge reversed (right edge): exclusive.
    let e = Edge::new((0, 256), (0, 0));
    assert_eq!((e.c, e.dcdx, e.dcdy), (0, 256, 0));
    assert!(!e.inside(0, 100));
    // Horizontal top edge going left (dcdx == 0, dcdy > 0): inclusive.
    let e = Edge::new((256, 0), (0, 0));
    assert_eq!((e.c, e.dcdx, e.dcdy), (1, 0, 256));
    assert!(e.inside(100, 0));
    // Horizontal bottom edge going right (dcdy < 0): exclusive.
    let e = Edge::new((0, 0), (256, 0));
    assert!(!e.inside(100, 0));
}

#[test]
fn area_sign_and_zero_area() {
    // (0,0), (0,10), (10,0) in y-down pixels is CCW on screen: positive area, no swap.
    let t = setup_fixed([(0, 0), (0, 2560), (2560, 0)]).unwrap();
    assert!(t.ccw);
    let t2 = setup_fixed([(0, 0), (2560, 0), (0, 2560)]).unwrap();
    assert!(!t2.ccw);
    assert_eq!(t2.v, [(0, 0), (0, 2560), (2560, 0)]);
    assert!(setup_fixed([(0, 0), (256, 256), (512, 512)]).is_none());
    assert!(setup_fixed([(5, 5), (5, 5), (700, 3)]).is_none());
}

#[test]
fn edge_span_matches_brute_force() {
    let mut r = Lcg(7);
    for _ in 0..20000 {
        let a = ((r.next() - 0.5) * 200_000.0) as i64;
        let d = ((r.next() - 0.5) * 3000.0) as i64 * if r.next() < 0.2 { 0 } else { 1 };
        let (lo, hi) = edge_span(a, d, -40, 40);
        for p in -40..=40i64 {
            assert_eq!(a - d * p >= 1, p >= lo && p <= hi, "a={a} d={d} p={p}");
        }
    }
}

#[test]
fn sample_positions_4x_are_standard() {
    assert_eq!(
        SAMPLE_POSITIONS_4X,
        [(96, 32), (224, 96), (32, 160), (160, 224)]
    );
    // A triangle over the top-left quarter of pixel (0,0) covers only sample 0
    // (0.375, 0.125).
    let w = 4;
    let mut t = Target::new(w, w, Samples::X4).unwrap();
    t.enable_hit_counting();
    // (Sample 0 would lie exactly on the hypotenuse of a 0.5 triangle, which is an
    // exclusive edge, so use 0.6.)
    let v = [
        win(0.0, 0.0, w, w),
        win(0.0, 0.6, w, w),
        win(0.6, 0.0, w, w),
    ];
    draw(&mut t, &pipeline(w, w, Samples::X4), &v, None, &ONE).unwrap();
    assert_eq!(t.coverage_mask(0, 0), 0b0001);
    // A triangle over the right half of the pixel covers samples 1 (0.875) and 3 (0.625).
    let mut t = Target::new(w, w, Samples::X4).unwrap();
    t.enable_hit_counting();
    let v = [
        win(0.5, 0.0, w, w),
        win(0.5, 1.0, w, w),
        win(1.0, 0.0, w, w),
    ];
    let v2 = [
        win(1.0, 0.0, w, w),
        win(0.5, 1.0, w, w),
        win(1.0, 1.0, w, w),
    ];
    let all: Vec<_> = v.iter().chain(v2.iter()).copied().collect();
    draw(&mut t, &pipeline(w, w, Samples::X4), &all, None, &ONE).unwrap();
    assert_eq!(t.coverage_mask(0, 0), 0b1010);
}

#[test]
fn pixel_centres_single_sample() {
    // A right triangle with legs of 4 px from (0,0): pixel (x,y) centre covered when
    // x + y + 1 < 4 (hypotenuse exclusive) -> (0,0),(1,0),(2,0),(0,1),(1,1),(0,2).
    let w = 8;
    let mut t = Target::new(w, w, Samples::X1).unwrap();
    t.enable_hit_counting();
    let v = [
        win(0.0, 0.0, w, w),
        win(0.0, 4.0, w, w),
        win(4.0, 0.0, w, w),
    ];
    draw(&mut t, &pipeline(w, w, Samples::X1), &v, None, &ONE).unwrap();
    let mut covered = vec![];
    for y in 0..w {
        for x in 0..w {
            if t.covered_samples(x, y) > 0 {
                covered.push((x, y));
            }
        }
    }
    assert_eq!(
        covered,
        vec![(0, 0), (1, 0), (2, 0), (0, 1), (1, 1), (0, 2)]
    );
    // Hypotenuse passing exactly through centres: x + y + 1 == 4 on pixel (1,2), (2,1),
    // (3,0), (0,3) - none covered (bottom-right edge), consistent with the list above.
}

fn check_exactly_once(t: &Target, x0: u32, y0: u32, x1: u32, y1: u32) {
    for y in y0..y1 {
        for x in x0..x1 {
            for s in 0..t.samples().count() {
                assert_eq!(t.sample_hits(x, y, s), 1, "pixel {x},{y} sample {s}");
            }
        }
    }
}

#[test]
fn shared_edge_covered_once() {
    for samples in [Samples::X1, Samples::X4] {
        let w = 16;
        let mut t = Target::new(w, w, samples).unwrap();
        t.enable_hit_counting();
        // A quad over the whole target split along its diagonal, plus a quad split on
        // the other diagonal drawn on a second target: both must cover every sample once.
        let a = win(0.0, 0.0, w, w);
        let b = win(16.0, 0.0, w, w);
        let c = win(16.0, 16.0, w, w);
        let d = win(0.0, 16.0, w, w);
        draw(
            &mut t,
            &pipeline(w, w, samples),
            &[a, b, c, a, c, d],
            None,
            &ONE,
        )
        .unwrap();
        check_exactly_once(&t, 0, 0, w, w);
        let mut t = Target::new(w, w, samples).unwrap();
        t.enable_hit_counting();
        draw(
            &mut t,
            &pipeline(w, w, samples),
            &[a, b, d, b, c, d],
            None,
            &ONE,
        )
        .unwrap();
        check_exactly_once(&t, 0, 0, w, w);
    }
}

#[test]
fn jittered_grid_covers_every_sample_once() {
    for samples in [Samples::X1, Samples::X4] {
        let (w, h) = (150u32, 130u32);
        let n = 23usize;
        let mut r = Lcg(99);
        // Grid points span beyond the target so the border is covered too; interior
        // points are jittered onto a 1/512 grid so snapping ties occur.
        let mut pts = vec![];
        for j in 0..=n {
            for i in 0..=n {
                let mut x = -10.0 + i as f32 * (w as f32 + 20.0) / n as f32;
                let mut y = -10.0 + j as f32 * (h as f32 + 20.0) / n as f32;
                if i > 0 && i < n && j > 0 && j < n {
                    x += ((r.next() - 0.5) * 1200.0).round() / 512.0;
                    y += ((r.next() - 0.5) * 1200.0).round() / 512.0;
                }
                pts.push(win(x, y, w, h));
            }
        }
        let mut idx = vec![];
        for j in 0..n as u32 {
            for i in 0..n as u32 {
                let a = j * (n as u32 + 1) + i;
                let (b, c, d) = (a + 1, a + n as u32 + 1, a + n as u32 + 2);
                if (i + j) % 2 == 0 {
                    idx.extend_from_slice(&[a, b, d, a, d, c]);
                } else {
                    idx.extend_from_slice(&[a, b, c, b, d, c]);
                }
            }
        }
        let mut t = Target::new(w, h, samples).unwrap();
        t.enable_hit_counting();
        let stats = draw(&mut t, &pipeline(w, h, samples), &pts, Some(&idx), &ONE).unwrap();
        assert!(stats.clipped > 0);
        if std::env::var("GRID_DEBUG").is_ok() {
            for tri in idx.chunks(3) {
                let v: Vec<_> = tri.iter().map(|&i| pts[i as usize]).collect();
                let mut t1 = Target::new(w, h, samples).unwrap();
                t1.enable_hit_counting();
                let st = draw(&mut t1, &pipeline(w, h, samples), &v, None, &ONE).unwrap();
                if t1.sample_hits(45, 2, 0) > 0 {
                    eprintln!(
                        "{:?} {:?} {:?}",
                        st,
                        tri,
                        v.iter().map(|v| v.position).collect::<Vec<_>>()
                    );
                }
            }
        }
        check_exactly_once(&t, 0, 0, w, h);
    }
}

#[test]
fn culling_and_winding() {
    let w = 8;
    // Screen-CCW triangle (positive Vulkan area).
    let ccw = [
        win(0.0, 0.0, w, w),
        win(0.0, 8.0, w, w),
        win(8.0, 0.0, w, w),
    ];
    let cw = [ccw[0], ccw[2], ccw[1]];
    let run = |v: &[ClipVertex<0>], cull, front| {
        let mut p = pipeline(w, w, Samples::X1);
        p.cull = cull;
        p.front_face = front;
        let mut t = Target::new(w, w, Samples::X1).unwrap();
        let seen = Mutex::new(Option::<bool>::None);
        let shader = |f: &Fragment<0>| {
            *seen.lock().unwrap() = Some(f.front_facing);
            Some([1.0; 4])
        };
        let s = draw(&mut t, &p, v, None, &shader).unwrap();
        let front_facing = *seen.lock().unwrap();
        (s.rasterized, front_facing)
    };
    use CullMode::{Back, Front, FrontAndBack};
    use FrontFace::{Clockwise, CounterClockwise};
    let none = CullMode::None;
    assert_eq!(run(&ccw, none, CounterClockwise), (1, Some(true)));
    assert_eq!(run(&cw, none, CounterClockwise), (1, Some(false)));
    assert_eq!(run(&cw, none, Clockwise), (1, Some(true)));
    assert_eq!(run(&ccw, Back, CounterClockwise).0, 1);
    assert_eq!(run(&cw, Back, CounterClockwise).0, 0);
    assert_eq!(run(&ccw, Front, CounterClockwise).0, 0);
    assert_eq!(run(&cw, Front, CounterClockwise).0, 1);
    assert_eq!(run(&ccw, Back, Clockwise).0, 0);
    assert_eq!(run(&ccw, FrontAndBack, CounterClockwise).0, 0);
}

#[test]
fn zero_area_dropped() {
    let w = 8;
    let mut t = Target::new(w, w, Samples::X1).unwrap();
    // Collinear after snapping.
    let v = [
        win(1.0, 1.0, w, w),
        win(3.0, 3.0, w, w),
        win(5.0, 5.0, w, w),
    ];
    let s = draw(&mut t, &pipeline(w, w, Samples::X1), &v, None, &ONE).unwrap();
    assert_eq!(s.rasterized, 0);
    // Distinct floats that snap to the same point.
    let v = [
        win(1.0, 1.0, w, w),
        win(1.001, 1.0, w, w),
        win(5.0, 5.0, w, w),
    ];
    let s = draw(&mut t, &pipeline(w, w, Samples::X1), &v, None, &ONE).unwrap();
    assert_eq!(s.rasterized, 0);
}

#[test]
fn near_plane_clip_polygon() {
    let vp = Viewport::full(64, 64);
    let (s, tr) = viewport_scale_translate(&vp);
    let v = [
        ClipVertex::new([-0.5, -0.5, -0.5, 1.0], [1.0]),
        ClipVertex::new([0.5, -0.5, 0.5, 1.0], [2.0]),
        ClipVertex::new([-0.5, 0.5, 0.5, 1.0], [3.0]),
    ];
    let wv = v.map(|v| to_window(&v, &s, &tr));
    assert_eq!(wv[0].clipmask, 1 << 4);
    let poly = clip_triangle(wv, 1 << 4, &vp);
    let p = poly.vertices();
    assert_eq!(p.len(), 4);
    // Walking from v0 (outside): coming in on v0->v1 at t = 0.5, then v1, v2, then going
    // out on v2->v0 at t = 0.5.
    assert_eq!(p[0].clip, [0.0, -0.5, 0.0, 1.0]);
    assert_eq!(p[0].varyings, [1.5]);
    assert!(!p[0].original);
    assert_eq!(p[1].clip, v[1].position);
    assert!(p[1].original);
    assert_eq!(p[2].clip, v[2].position);
    assert_eq!(p[3].clip, [-0.5, 0.0, 0.0, 1.0]);
    assert_eq!(p[3].varyings, [2.0]);
    // New vertices get window coordinates from x * (1/w) * scale + translate.
    assert_eq!(p[0].window, [32.0, 16.0, 0.0, 1.0]);
    assert_eq!(p[3].window, [16.0, 32.0, 0.0, 1.0]);
    let mut fan = [[0; 3]; MAX_POLY];
    assert_eq!(poly.fan(&mut fan), 2);
    assert_eq!(&fan[..2], &[[0, 1, 2], [0, 2, 3]]);
}

#[test]
fn clip_each_plane() {
    let vp = Viewport::full(64, 64);
    let (s, tr) = viewport_scale_translate(&vp);
    for (plane, pl) in CLIP_PLANES.iter().enumerate() {
        // Put v0 at distance -0.5 from the plane and v1, v2 at +0.5 by moving a base
        // point along the plane's normal direction (only the relevant coordinate).
        let base = [0.0f32, 0.0, 0.5, 1.0];
        let axis = if plane < 4 { plane / 2 } else { 2 };
        let sign = if plane < 4 {
            -pl[axis]
        } else if plane == 4 {
            -1.0
        } else {
            1.0
        };
        // Outside: coordinate pushed beyond the plane.
        let mut out = base;
        out[axis] = if plane < 4 {
            sign * 1.5
        } else if plane == 4 {
            -0.5
        } else {
            1.5
        };
        let mut a = base;
        let mut b = base;
        let other = if axis == 0 { 1 } else { 0 };
        a[other] = 0.5;
        b[other] = -0.5;
        let v = [out, a, b].map(|p| ClipVertex::new(p, []));
        let wv = v.map(|v| to_window(&v, &s, &tr));
        assert_eq!(wv[0].clipmask, 1 << plane, "plane {plane}");
        assert_eq!(wv[1].clipmask, 0);
        let poly = clip_triangle(wv, 1 << plane, &vp);
        let p = poly.vertices();
        assert_eq!(p.len(), 4, "plane {plane}");
        for q in [&p[0], &p[3]] {
            assert!(!q.original);
            assert_eq!(plane_distance(&q.clip, pl), 0.0, "plane {plane}");
        }
    }
}

#[test]
fn triangle_fully_outside_one_plane_is_dropped() {
    let w = 8;
    let mut t = Target::new(w, w, Samples::X1).unwrap();
    let v = [
        ClipVertex::new([1.5, 0.0, 0.5, 1.0], []),
        ClipVertex::new([2.0, 1.0, 0.5, 1.0], []),
        ClipVertex::new([3.0, -1.0, 0.5, 1.0], []),
    ];
    let s = draw(&mut t, &pipeline(w, w, Samples::X1), &v, None, &ONE).unwrap();
    assert_eq!((s.clipped, s.rasterized), (0, 0));
}

#[test]
fn depth_clamp_disables_near_far_clipping() {
    let w = 8;
    let v = [
        ClipVertex::new([-1.0, -1.0, -0.5, 1.0], []),
        ClipVertex::new([-1.0, 1.0, 1.5, 1.0], []),
        ClipVertex::new([1.0, -1.0, 0.5, 1.0], []),
    ];
    let mut p = pipeline(w, w, Samples::X1);
    p.depth = Some(DepthState {
        compare: CompareOp::Always,
        write: true,
    });
    let mut t = Target::new(w, w, Samples::X1).unwrap();
    assert_eq!(draw(&mut t, &p, &v, None, &ONE).unwrap().clipped, 1);
    p.depth_clamp = true;
    let mut t = Target::new(w, w, Samples::X1).unwrap();
    let s = draw(&mut t, &p, &v, None, &ONE).unwrap();
    assert_eq!((s.clipped, s.rasterized), (0, 1));
    // Depth is clamped to the viewport range.
    assert_eq!(t.sample_depth(0, 0, 0), Some(0.0));
}

#[test]
fn interpolation_exactness() {
    let w = 64;
    let vals = Mutex::new(vec![]);
    // Constant attribute with w = 1 and w = 2 stays exactly constant.
    for wc in [1.0f32, 2.0] {
        let v = [(0.0, 0.0), (0.0, 64.0), (64.0, 0.0)].map(|(x, y)| {
            ClipVertex::new(
                [(x / 32.0 - 1.0) * wc, (y / 32.0 - 1.0) * wc, 0.5 * wc, wc],
                [0.7f32],
            )
        });
        let mut t = Target::new(w, w, Samples::X1).unwrap();
        let sh = |f: &Fragment<1>| {
            vals.lock().unwrap().push(f.varyings[0]);
            Some([0.0; 4])
        };
        draw(&mut t, &pipeline(w, w, Samples::X1), &v, None, &sh).unwrap();
    }
    let vals = vals.into_inner().unwrap();
    assert!(vals.len() > 1000);
    assert!(vals.iter().all(|&a| a == 0.7), "constant attribute drifted");

    // Linear gradient a = window x / 64: value at pixel centre (px + 0.5) / 64 exactly,
    // for 1x (integer evaluation with a0 offset by -0.5) and 4x (centre at + 0.5).
    for samples in [Samples::X1, Samples::X4] {
        let got = Mutex::new(vec![]);
        let v = [(0.0f32, 0.0f32, 0.0f32), (0.0, 64.0, 0.0), (64.0, 0.0, 1.0)]
            .map(|(x, y, a)| ClipVertex::new([x / 32.0 - 1.0, y / 32.0 - 1.0, 0.5, 1.0], [a]));
        let mut t = Target::new(w, w, samples).unwrap();
        let sh = |f: &Fragment<1>| {
            got.lock().unwrap().push((f.x, f.varyings[0]));
            Some([0.0; 4])
        };
        draw(&mut t, &pipeline(w, w, samples), &v, None, &sh).unwrap();
        for (x, a) in got.into_inner().unwrap() {
            assert_eq!(a, (x as f32 + 0.5) / 64.0, "{samples:?} x={x}");
        }
    }
}

#[test]
fn plane_setup_hand_values() {
    // Window triangle (0,0), (0,64), (64,0) with a = x / 64.
    let ps = PlaneSetup::new([0.0, 0.0], [0.0, 64.0], [64.0, 0.0], false);
    let p = ps.plane(0.0, 0.0, 1.0);
    assert_eq!((p.dadx, p.dady, p.a0), (1.0 / 64.0, 0.0, 1.0 / 128.0));
    assert_eq!(p.eval(3.0, 7.0), 3.5 / 64.0);
    let ps = PlaneSetup::new([0.0, 0.0], [0.0, 64.0], [64.0, 0.0], true);
    let p = ps.plane(0.0, 0.0, 1.0);
    assert_eq!((p.dadx, p.a0), (1.0 / 64.0, 0.0));
    assert_eq!(p.eval(3.5, 7.5), 3.5 / 64.0);
}

#[test]
fn blend_arithmetic() {
    // lp_build_mul_norm is within one of round(a * b / 255); it is not exact (the rules
    // page says it is): 152 * 229 / 255 = 136.502 gives 136.
    let mut inexact = 0;
    for a in 0..=255u32 {
        for b in 0..=255u32 {
            let exact = ((a * b) as f64 / 255.0).round() as i32;
            let got = mul_norm8(a as u8, b as u8) as i32;
            assert!((got - exact).abs() <= 1, "{a} * {b}");
            inexact += (got != exact) as u32;
        }
    }
    assert!(inexact > 0);
    assert_eq!(mul_norm8(152, 229), 136);
    assert_eq!(mul_norm8(255, 255), 255);
    assert_eq!(mul_norm8(255, 77), 77);
    assert_eq!(mul_norm8(128, 128), 64);
    // Lerp: weight 255 gives the source exactly, 0 the destination.
    for d in [0u8, 17, 200, 255] {
        for s in [0u8, 99, 255] {
            assert_eq!(lerp_norm8(255, d, s), s);
            assert_eq!(lerp_norm8(0, d, s), d);
            assert_eq!(lerp_norm8_truncating(255, d, s), s);
            assert_eq!(lerp_norm8_truncating(0, d, s), d);
        }
    }
    // 128 -> 129/256: 200 + ((129 * -100 + 128) >> 8) = 200 - 50 = 150 (pmulhrsw rounds);
    // truncating: 200 + floor(-12900 / 256) = 149.
    assert_eq!(lerp_norm8(128, 200, 100), 150);
    assert_eq!(lerp_norm8_truncating(128, 200, 100), 149);
    // 200 -> 201/256: 10 + ((201 * 90 + 128) >> 8) = 10 + 71 = 81.
    assert_eq!(lerp_norm8(200, 10, 100), 81);
    assert_eq!(lerp_norm8_truncating(200, 10, 100), 80);
    assert_eq!(
        BlendMode::Alpha.apply([100, 0, 255, 128], [200, 50, 0, 255]),
        [150, 25, 128, 191]
    );
    // mul path: 100*128/255 -> 50, 200*127/255 -> 100 (exact 99.6); alpha 128 + 255*127/255.
    assert_eq!(
        BlendMode::AlphaSeparate.apply([100, 0, 255, 128], [200, 50, 0, 255]),
        [150, 25, 128, 255]
    );
    assert_eq!(
        BlendMode::Additive.apply([200, 1, 0, 255], [100, 2, 0, 1]),
        [255, 3, 0, 255]
    );
    assert_eq!(float_to_unorm8(0.5), 128); // 127.5 ties to even
    assert_eq!(float_to_unorm8(0.2), 51);
    assert_eq!(float_to_unorm8(-1.0), 0);
    assert_eq!(float_to_unorm8(f32::NAN), 0);
    assert_eq!(float_to_unorm8(2.0), 255);
}

#[test]
fn resolve_averages_decoded_samples() {
    assert_eq!(
        resolve4([[255, 0, 10, 1], [0, 0, 20, 0], [0, 0, 30, 0], [0, 0, 40, 0]]),
        [64, 0, 25, 0]
    );
    assert_eq!(resolve4([[255; 4]; 4]), [255; 4]);
    let w = 4;
    let mut t = Target::new(w, w, Samples::X4).unwrap();
    let mut p = pipeline(w, w, Samples::X4);
    p.blend = BlendMode::Off;
    // Right half of pixel (0,0): samples 1 and 3 white -> resolve 127.5 -> 128.
    let v = [
        win(0.5, 0.0, w, w),
        win(0.5, 1.0, w, w),
        win(1.0, 0.0, w, w),
    ];
    let v2 = [
        win(1.0, 0.0, w, w),
        win(0.5, 1.0, w, w),
        win(1.0, 1.0, w, w),
    ];
    let all: Vec<_> = v.iter().chain(v2.iter()).copied().collect();
    draw(&mut t, &p, &all, None, &FlatColor([1.0; 4])).unwrap();
    assert_eq!(t.resolve()[0], [128; 4]);
    assert_eq!(t.sample_color(0, 0, 1), Some([255; 4]));
    assert_eq!(t.sample_color(0, 0, 0), Some([0; 4]));
}

#[test]
fn msaa_scissor_leaks_left_and_top_by_reading() {
    let w = 128;
    let full = [
        win(-1.0, -1.0, w, w),
        win(-1.0, 300.0, w, w),
        win(300.0, -1.0, w, w),
    ];
    for samples in [Samples::X1, Samples::X4] {
        let mut p = pipeline(w, w, samples);
        p.scissor = Some(Rect {
            x: 10,
            y: 20,
            width: 30,
            height: 30,
        });
        let mut t = Target::new(w, w, samples).unwrap();
        t.enable_hit_counting();
        draw(&mut t, &p, &full, None, &ONE).unwrap();
        if samples == Samples::X4 {
            // Column 9: samples with x offset > 127/256 (1, 3) pass; row 19: y offset > 127
            // (2, 3) pass; corner (9, 19): only sample 3.
            assert_eq!(t.coverage_mask(9, 30), 0b1010);
            assert_eq!(t.coverage_mask(20, 19), 0b1100);
            assert_eq!(t.coverage_mask(9, 19), 0b1000);
        } else {
            assert_eq!(t.coverage_mask(9, 30), 0);
            assert_eq!(t.coverage_mask(20, 19), 0);
        }
        assert_eq!(t.coverage_mask(8, 30), 0);
        assert_eq!(t.coverage_mask(40, 30), 0);
        assert_eq!(t.coverage_mask(20, 50), 0);
        assert_eq!(t.covered_samples(10, 20), samples.count());
        assert_eq!(t.covered_samples(39, 49), samples.count());
        // On a tile boundary llvmpipe never bins the tile left of the scissor: no leak.
        p.scissor = Some(Rect {
            x: 64,
            y: 64,
            width: 30,
            height: 30,
        });
        let mut t = Target::new(w, w, samples).unwrap();
        t.enable_hit_counting();
        draw(&mut t, &p, &full, None, &ONE).unwrap();
        assert_eq!(t.coverage_mask(63, 70), 0);
        assert_eq!(t.coverage_mask(70, 63), 0);
    }
}

#[test]
fn depth_test_keeps_nearest() {
    let w = 8;
    let mk = |z: f32, c: f32| {
        [(-1.0, -1.0), (-1.0, 3.0), (3.0, -1.0)]
            .map(|(x, y)| ClipVertex::new([x, y, z, 1.0], [c, c, c, 1.0]))
    };
    let near = mk(0.25, 1.0);
    let far = mk(0.75, 0.0);
    for order in [[near, far], [far, near]] {
        let mut p = pipeline(w, w, Samples::X4);
        p.blend = BlendMode::Off;
        p.depth = Some(DepthState {
            compare: CompareOp::Less,
            write: true,
        });
        let mut t = Target::new(w, w, Samples::X4).unwrap();
        let all: Vec<_> = order.iter().flatten().copied().collect();
        draw(&mut t, &p, &all, None, &InterpolatedColor).unwrap();
        assert_eq!(t.sample_color(3, 3, 2), Some([255; 4]));
        assert_eq!(t.sample_depth(3, 3, 2), Some(0.25));
    }
}

#[test]
fn bad_input_is_an_error() {
    let w = 8;
    let mut t = Target::new(w, w, Samples::X1).unwrap();
    let v = [
        win(0.0, 0.0, w, w),
        win(0.0, 4.0, w, w),
        win(4.0, 0.0, w, w),
    ];
    let p = pipeline(w, w, Samples::X1);
    assert_eq!(
        draw(&mut t, &p, &v, Some(&[0, 1, 3]), &ONE),
        Err(Error::IndexOutOfRange {
            position: 2,
            index: 3,
            vertex_count: 3
        })
    );
    assert_eq!(
        draw(&mut t, &p, &v[..2], None, &ONE),
        Err(Error::IncompleteTriangle { count: 2 })
    );
    let p4 = pipeline(w, w, Samples::X4);
    assert!(matches!(
        draw(&mut t, &p4, &v, None, &ONE),
        Err(Error::SampleCountMismatch { .. })
    ));
    let mut bad = p;
    bad.viewport.width = f32::NAN;
    assert_eq!(draw(&mut t, &bad, &v, None, &ONE), Err(Error::BadViewport));
    assert!(Target::new(0, 5, Samples::X1).is_err());
    // Non-finite positions are dropped, not a panic.
    let nan = [ClipVertex::new([f32::NAN, 0.0, 0.5, 1.0], []), v[1], v[2]];
    assert_eq!(draw(&mut t, &p, &nan, None, &ONE).unwrap().rasterized, 0);
}

/// The tiled, span-based rasteriser must agree with testing every sample directly using
/// the pure functions (clip, fan, snap, edge setup), including triangles that need
/// clipping and vertices on a 1/512 grid (snapping ties).
#[test]
fn rasteriser_matches_brute_force_coverage() {
    use reference::clip::{clipmask, ClippedPolygon};
    let mut r = Lcg(2024);
    for samples in [Samples::X1, Samples::X4] {
        let (w, h) = (96u32, 80u32);
        let ms = samples == Samples::X4;
        for iter in 0..300 {
            // Mix of big (often clipped) and tiny triangles, some with perspective w.
            let big = iter % 3 == 0;
            let (cx, cy) = (r.next() * 110.0 - 7.0, r.next() * 94.0 - 7.0);
            let v: Vec<ClipVertex<0>> = (0..3)
                .map(|_| {
                    let (x, y) = if iter % 7 == 1 {
                        // Long slivers: near-horizontal / near-vertical edges with huge
                        // span quotients.
                        let k = r.next();
                        if iter % 2 == 0 {
                            (k * 96.0, cy + k * 0.01)
                        } else {
                            (cx + k * 0.01, k * 80.0)
                        }
                    } else if big {
                        (r.next() * 160.0 - 32.0, r.next() * 140.0 - 30.0)
                    } else {
                        (cx + (r.next() - 0.5) * 6.0, cy + (r.next() - 0.5) * 6.0)
                    };
                    let (x, y) = ((x * 512.0).round() / 512.0, (y * 512.0).round() / 512.0);
                    let mut c = win(x, y, w, h);
                    let ww = if iter % 5 == 0 {
                        0.5 + r.next() * 2.5
                    } else {
                        1.0
                    };
                    c.position = [
                        c.position[0] * ww,
                        c.position[1] * ww,
                        (r.next() * 1.4 - 0.2) * ww,
                        ww,
                    ];
                    c
                })
                .collect();
            let mut t = Target::new(w, h, samples).unwrap();
            t.enable_hit_counting();
            let p = pipeline(w, h, samples);
            draw(&mut t, &p, &v, None, &ONE).unwrap();

            let (s, tr) = viewport_scale_translate(&p.viewport);
            let wv: Vec<_> = v.iter().map(|v| to_window(v, &s, &tr)).collect();
            let masks: Vec<u8> = v.iter().map(|v| clipmask(&v.position)).collect();
            assert_eq!(masks, wv.iter().map(|v| v.clipmask).collect::<Vec<_>>());
            let mut pieces: Vec<FixedTriangle> = vec![];
            let mut add = |a: &WindowVertex<0>, b: &WindowVertex<0>, c: &WindowVertex<0>| {
                let f: Vec<(i32, i32)> = [a, b, c]
                    .iter()
                    .map(|v| {
                        (
                            snap(v.window[0], ms).unwrap(),
                            snap(v.window[1], ms).unwrap(),
                        )
                    })
                    .collect();
                if let Some(ft) = setup_fixed([f[0], f[1], f[2]]) {
                    pieces.push(ft);
                }
            };
            let all = masks[0] | masks[1] | masks[2];
            if masks[0] & masks[1] & masks[2] != 0 {
            } else if all == 0 {
                add(&wv[0], &wv[1], &wv[2]);
            } else {
                let poly: ClippedPolygon<0> =
                    clip_triangle([wv[0], wv[1], wv[2]], all, &p.viewport);
                let mut fan = [[0; 3]; MAX_POLY];
                let n = poly.fan(&mut fan);
                let pv = poly.vertices();
                for f in &fan[..n] {
                    add(&pv[f[0]], &pv[f[1]], &pv[f[2]]);
                }
            }
            for y in 0..h {
                for x in 0..w {
                    for sm in 0..samples.count() {
                        let want = pieces
                            .iter()
                            .filter(|f| f.covers_sample(x as i32, y as i32, sm as usize, ms))
                            .count() as u16;
                        assert_eq!(t.sample_hits(x, y, sm), want, "iter {iter} {x},{y},{sm}");
                    }
                }
            }
        }
    }
}

#[test]
fn id_colour_round_trips_and_perspective_is_correct() {
    for id in [0u32, 1, 254, 255, 256, 70000, (1 << 24) - 2] {
        assert_eq!(IdColor::decode(IdColor::encode(id)), Some(id));
    }
    assert_eq!(IdColor::decode([0, 0, 0, 0]), None);
    // Two triangles side by side: each pixel reports the triangle that covered it.
    let w = 8;
    let a = win(0.0, 0.0, w, w);
    let b = win(8.0, 0.0, w, w);
    let c = win(8.0, 8.0, w, w);
    let d = win(0.0, 8.0, w, w);
    let mut p = pipeline(w, w, Samples::X4);
    p.blend = BlendMode::Off;
    let mut t = Target::new(w, w, Samples::X4).unwrap();
    draw(&mut t, &p, &[a, b, c, a, c, d], None, &IdColor).unwrap();
    assert_eq!(IdColor::decode(t.sample_color(6, 1, 0).unwrap()), Some(0));
    assert_eq!(IdColor::decode(t.sample_color(1, 6, 3).unwrap()), Some(1));

    // Perspective: a triangle whose right vertex is twice as far (w = 2). Along the top
    // edge the attribute u (0 at left, 1 at right) is perspective-correct:
    // at screen fraction f, u = f / (2 - f) for w going 1 -> 2.
    let w = 64;
    let v = [
        ClipVertex::new([-1.0, -1.0, 0.0, 1.0], [0.0f32]),
        ClipVertex::new([2.0, -2.0, 0.0, 2.0], [1.0]),
        ClipVertex::new([-1.0, 1.0, 0.0, 1.0], [0.0]),
    ];
    let got = Mutex::new(vec![]);
    let sh = |f: &Fragment<1>| {
        if f.y == 0 {
            got.lock().unwrap().push((f.x, f.varyings[0]));
        }
        Some([0.0; 4])
    };
    let mut t = Target::new(w, w, Samples::X1).unwrap();
    draw(&mut t, &pipeline(w, w, Samples::X1), &v, None, &sh).unwrap();
    let got = got.into_inner().unwrap();
    assert!(got.len() > 50);
    for (x, u) in got {
        // Top edge is y = 0 in window space at every x; pixel centre row 0.5 is close to
        // it, so compare with the edge value with a small tolerance.
        let f = (x as f32 + 0.5) / 64.0;
        let expect = f / (2.0 - f);
        assert!((u - expect).abs() < 0.02, "x={x} u={u} expect={expect}");
    }
}

#[test]
fn clipper_interpolates_from_the_vertex_nearer_the_plane() {
    // Mesa 22.3 `do_clip_tri` (confirmed on lavapipe 22.3.6): a new vertex is interpolated
    // from whichever end of the edge is nearer the plane. Plane 0 (w - x) only.
    let vp = Viewport::full(150, 110);
    let (s, tr) = viewport_scale_translate(&vp);
    let v = [
        ClipVertex::new([0.9, 0.1, 0.5, 1.0], [1.0]), // inside, dp 0.1
        ClipVertex::new([1.8, 0.7, 0.25, 1.0], [2.0]), // outside, dp -0.8
        ClipVertex::new([-0.9, -0.35, 0.75, 1.0], [3.0]), // inside, dp 1.9
    ];
    let wv = v.map(|v| to_window(&v, &s, &tr));
    let poly = clip_triangle(wv, 1, &vp);
    let p = poly.vertices();
    assert_eq!(p.len(), 4);
    assert!(p[0].original && !p[1].original && !p[2].original && p[3].original);
    // Going out on v0 -> v1: the inside v0 is nearer (0.1 < 0.8), so the vertex is
    // v0 + t * (v1 - v0) with t = -dp_prev / (dp - dp_prev). Interpolating from the outside
    // v1 (older Mesa) gives y = 0x3e2aaab0 instead.
    let dp_prev = plane_distance(&v[0].position, &CLIP_PLANES[0]);
    let dp = plane_distance(&v[1].position, &CLIP_PLANES[0]);
    let t = -dp_prev / (dp - dp_prev);
    let from_inside: [f32; 4] =
        std::array::from_fn(|k| v[0].position[k] + t * (v[1].position[k] - v[0].position[k]));
    assert_eq!(p[1].clip, from_inside);
    assert_eq!(
        p[1].clip.map(f32::to_bits),
        [0x3f80_0000, 0x3e2a_aaac, 0x3ef1_c71c, 0x3f80_0000]
    );
    assert_eq!(p[1].varyings, [1.111_111_2]);
    // Its window position is computed without FMA: x * (1/w) * scale + translate.
    assert_eq!(
        p[1].window.map(f32::to_bits),
        [0x4316_0000, 0x4280_5556, 0x3ef1_c71c, 0x3f80_0000]
    );
    // Coming in on v1 -> v2: the outside v1 is nearer (0.8 < 1.9), so from v1.
    assert_eq!(
        p[2].clip.map(f32::to_bits),
        [0x3f80_0000, 0x3ec7_1c72, 0x3ecb_da13, 0x3f80_0000]
    );
    assert_eq!(p[2].varyings, [2.296_296_4]);
}

#[test]
fn clipper_treats_a_vertex_on_the_plane_as_inside() {
    // Mesa 22.3 decides crossings by `dp_prev >= 0` / `dp < 0` alone: an edge from an inside
    // vertex to one exactly on the plane (dp == 0) makes no new vertex (the old
    // `DIFFERENT_SIGNS` macro made a near-duplicate there, which changed the fan and the
    // depth planes: lavapipe 22.3.6 does not do that). Leaving the plane from that vertex
    // does make a vertex, interpolated from it (a tie starts from the inside vertex) with
    // t = 0, so its clip position is the on-plane vertex's exactly.
    let vp = Viewport::full(64, 64);
    let (s, tr) = viewport_scale_translate(&vp);
    let v = [
        ClipVertex::new([0.25, -0.5, 0.5, 1.0], []), // inside plane 0
        ClipVertex::new([0.75, 0.25, 0.5, 0.75], []), // x == w: on plane 0
        ClipVertex::new([1.5, 0.5, 0.5, 1.0], []),   // outside
    ];
    let wv = v.map(|v| to_window(&v, &s, &tr));
    assert_eq!(wv[1].clipmask, 0);
    assert_eq!(plane_distance(&v[1].position, &CLIP_PLANES[0]), 0.0);
    let poly = clip_triangle(wv, wv[2].clipmask, &vp);
    let p = poly.vertices();
    assert_eq!(
        p.len(),
        4,
        "v0, v1, the copy of v1 leaving the plane, the way back in"
    );
    assert_eq!(p[1].clip, v[1].position);
    assert!(p[1].original);
    assert_eq!(p[2].clip, v[1].position);
    assert!(!p[2].original);
    // Every fan triangle is emitted, including the null one (v0, v1, copy of v1): Mesa
    // 22.3's `emit_poly` has no null-triangle filter; setup drops zero snapped areas.
    let mut fan = [[0; 3]; MAX_POLY];
    assert_eq!(poly.fan(&mut fan), 2);
    assert_eq!(&fan[..2], &[[0, 1, 2], [0, 2, 3]]);
}

#[test]
fn viewport_rounds_to_whole_pixels_like_llvmpipe() {
    // `lp_setup_set_viewports`: x0 = (int)(x + 0.499), x1 = (int)(x + width - 0.501)
    // (inclusive), in f32 from the scale and translate.
    let vp = |x: f32, y: f32, width: f32, height: f32| Viewport {
        x,
        y,
        width,
        height,
        min_depth: 0.0,
        max_depth: 1.0,
    };
    assert_eq!(vp(0.0, 0.0, 150.0, 110.0).pixel_rect(), [0, 0, 149, 109]);
    // An edge at k + f rounds to k for f below about 0.501, on every side: .5 rounds down
    // (confirmed on lavapipe 22.3.6, as are 0.5005 and 0.502).
    assert_eq!(vp(10.5, 7.5, 100.0, 80.0).pixel_rect(), [10, 7, 109, 86]);
    assert_eq!(
        vp(10.5005, 7.0, 100.0, 80.5005).pixel_rect(),
        [10, 7, 109, 86]
    );
    assert_eq!(
        vp(10.502, 7.0, 100.0, 80.502).pixel_rect(),
        [11, 7, 110, 87]
    );
    assert_eq!(vp(10.25, 7.75, 99.5, 0.5).pixel_rect(), [10, 8, 109, 7]);
    // A negative height flips: the rectangle is the same.
    assert_eq!(vp(10.5, 87.5, 100.0, -80.0).pixel_rect(), [10, 7, 109, 86]);
    // (int) truncates toward zero: a viewport ending at -0.4 still reaches column 0.
    assert_eq!(vp(-10.0, 0.0, 9.6, 4.0).pixel_rect()[2], 0);
}

#[test]
fn draws_stay_inside_the_rounded_viewport() {
    // A quad filling a viewport [0.5, 8.5) x [0, 4) of a 16x4 4x target. Column 0 is kept
    // (0.5 rounds down), so its samples right of x = 0.5 are covered; column 8 is dropped
    // although the quad covers its samples left of x = 8.5.
    let (w, h) = (16, 4);
    let mut p = pipeline(w, h, Samples::X4);
    p.viewport = Viewport {
        x: 0.5,
        y: 0.0,
        width: 8.0,
        height: 4.0,
        min_depth: 0.0,
        max_depth: 1.0,
    };
    let c = |x: f32, y: f32| ClipVertex::new([x, y, 0.5, 1.0], []);
    let quad = [
        c(-1.0, -1.0),
        c(1.0, -1.0),
        c(-1.0, 1.0),
        c(1.0, -1.0),
        c(1.0, 1.0),
        c(-1.0, 1.0),
    ];
    let mut t = Target::new(w, h, Samples::X4).unwrap();
    t.enable_hit_counting();
    draw(&mut t, &p, &quad, None, &ONE).unwrap();
    for y in 0..h {
        // Samples 1 (x 0.875) and 3 (x 0.625) of column 0 are right of 0.5.
        let hits: Vec<u16> = (0..4).map(|s| t.sample_hits(0, y, s)).collect();
        assert_eq!(hits, [0, 1, 0, 1], "column 0, row {y}");
        assert_eq!(t.covered_samples(7, y), 4);
        assert_eq!(
            t.covered_samples(8, y),
            0,
            "column 8 is outside the rounded viewport"
        );
    }
}

#[test]
fn nan_depth_clamps_to_the_far_end_and_fails_less() {
    // A triangle with zero float area but a non-zero snapped area (from the `degenerate`
    // family, seed 1, 150x110, 1x: triangle 921): its depth plane is NaN (1 / 0 area).
    // llvmpipe clamps depth with min(z, 1) then max(z, 0) in x86 semantics, so NaN becomes
    // 1.0, and with LESS against a cleared 1.0 lavapipe 22.3.6 writes nothing at (93, 58).
    let (w, h) = (150, 110);
    let v = [
        ClipVertex::new([-0.213_435_71, -0.160_744_55, 0.687_766_8, 1.0], []),
        ClipVertex::new([0.948_307_9, 0.405_789_14, 0.969_994_66, 1.0], []),
        ClipVertex::new([0.367_436_17, 0.122_522_354, 0.590_846_06, 1.0], []),
    ];
    let mut p = pipeline(w, h, Samples::X1);
    p.blend = BlendMode::Off;
    p.depth = Some(DepthState {
        compare: CompareOp::Less,
        write: true,
    });
    let mut t = Target::new(w, h, Samples::X1).unwrap();
    t.enable_hit_counting();
    t.clear_depth(1.0);
    let stats = draw(&mut t, &p, &v, None, &DepthOnly).unwrap();
    assert_eq!(stats.rasterized, 1, "the snapped area is not zero");
    assert_eq!(t.sample_depth(93, 58, 0), Some(1.0));
    assert_eq!(t.sample_hits(93, 58, 0), 0);
    // With ALWAYS the sample is written, with the clamped value 1.0 (by reading
    // `lp_build_clamp`; the harness only compares LESS).
    p.depth = Some(DepthState {
        compare: CompareOp::Always,
        write: true,
    });
    let mut t = Target::new(w, h, Samples::X1).unwrap();
    t.clear_depth(0.25);
    draw(&mut t, &p, &v, None, &DepthOnly).unwrap();
    assert_eq!(t.sample_depth(93, 58, 0), Some(1.0));
}

#[test]
fn coarser_rules_snap_once_to_their_grid() {
    use reference::fixed::{snap_with, RasterRules};
    let four = RasterRules {
        subpixel_bits: 4,
        ..RasterRules::LAVAPIPE
    };
    // (x - 0.5) * 16, rounded half to even, in 1/256 units: steps of 16.
    assert_eq!(snap_with(0.5 + 1.0 / 32.0, false, &four), Some(0)); // 0.5 -> 0 (even)
    assert_eq!(snap_with(0.5 + 3.0 / 32.0, false, &four), Some(32)); // 1.5 -> 2
    assert_eq!(snap_with(0.5 + 0.07, false, &four), Some(16)); // 1.12 -> 1
    assert_eq!(snap_with(10.0, true, &four), Some(2560));
    assert_eq!(snap_with(10.03, true, &four), Some(2560)); // 160.48 -> 160
    assert_eq!(snap_with(f32::NAN, false, &four), None);
    // Eight bits is lavapipe's snap exactly.
    for v in [0.0f32, 0.3, 10.77, -5.1, 1000.001] {
        for ms in [false, true] {
            assert_eq!(
                snap_with(v, ms, &RasterRules::LAVAPIPE),
                snap(v, ms),
                "{v} {ms}"
            );
        }
    }
}

#[test]
fn coarser_snapping_moves_a_vertex_to_its_grid_and_the_coverage_with_it() {
    use reference::fixed::RasterRules;
    // A triangle (0,0), (0,8), (X,0). Pixel centres (x + 0.5, y + 0.5) inside
    // 8(x + 0.5) + X(y + 0.5) < 8X, counted by hand: 18 for X = 4.79 (rows 4, 4, 3, 3, 2,
    // 1, 1, 0) and 20 for X = 4.8125 (rows 5, 4, 3, 3, 2, 2, 1, 0); no centre lies on an
    // edge. At 4 sub-pixel bits 4.79 snaps to 4.8125 ((4.79 - 0.5) * 16 = 68.64 -> 69).
    let w = 8;
    let covered = |x: f32, rules: RasterRules| {
        let mut t = Target::new(w, w, Samples::X1).unwrap();
        t.enable_hit_counting();
        let mut p = pipeline(w, w, Samples::X1);
        p.rules = rules;
        let v = [win(0.0, 0.0, w, w), win(0.0, 8.0, w, w), win(x, 0.0, w, w)];
        draw(&mut t, &p, &v, None, &ONE).unwrap();
        (0..w * w)
            .filter(|i| t.covered_samples(i % w, i / w) > 0)
            .count()
    };
    let four = RasterRules {
        subpixel_bits: 4,
        ..RasterRules::LAVAPIPE
    };
    assert_eq!(covered(4.79, RasterRules::LAVAPIPE), 18);
    assert_eq!(covered(4.8125, RasterRules::LAVAPIPE), 20);
    assert_eq!(covered(4.79, four), 20);
    assert_eq!(covered(4.8125, four), 20);
}

#[test]
fn rules_out_of_range_are_an_error_naming_them() {
    use reference::fixed::RasterRules;
    let w = 4;
    let mut t = Target::new(w, w, Samples::X1).unwrap();
    let v = [
        win(0.0, 0.0, w, w),
        win(0.0, 4.0, w, w),
        win(4.0, 0.0, w, w),
    ];
    for rules in [
        RasterRules {
            subpixel_bits: 0,
            ..RasterRules::LAVAPIPE
        },
        RasterRules {
            subpixel_bits: 9,
            ..RasterRules::LAVAPIPE
        },
        RasterRules {
            sample_offset: (32, 0),
            ..RasterRules::LAVAPIPE
        },
    ] {
        let mut p = pipeline(w, w, Samples::X1);
        p.rules = rules;
        let e = draw(&mut t, &p, &v, None, &ONE).unwrap_err();
        assert_eq!(
            e,
            Error::BadRules {
                subpixel_bits: rules.subpixel_bits,
                sample_offset: rules.sample_offset
            }
        );
    }
    let mut p = pipeline(w, w, Samples::X1);
    p.rules.subpixel_bits = 0;
    assert_eq!(
        draw(&mut t, &p, &v, None, &ONE).unwrap_err().to_string(),
        "raster rules out of range: 0 sub-pixel bits (1..=8) and sample offset (0, 0)/256 px \
         (each 0..32)"
    );
}
