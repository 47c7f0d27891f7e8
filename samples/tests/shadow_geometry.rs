//! Shadows with known geometry, on both backends.
//!
//! `shadow_mapping --test-box`: a 4 x 4 white plane at y = 0, a 0.6 box centred at
//! y = 1, a spot light at (0, 3, 0) pointing straight down, seen from straight above
//! with an orthographic camera over [-2, 2]² (pixel centres map to world x, z exactly).
//! From a point light the box's silhouette is its top face (y = 1.3) projected onto the
//! plane, so the shadow is the square |x|, |z| < 0.3 · 3 / (3 - 1.3). Inside it the plane
//! gets the ambient light only; outside it (within the spot's inner cone) it is lit.
//! Pixels whose centre is within the PCF kernel's footprint (plus one pixel) of the edge
//! may be either, and so is the box's top face, which hides the middle of the shadow.

mod common;

/// Half the side of the predicted shadow.
const HALF: f32 = 0.3 * 3.0 / (3.0 - 1.3);
const SIZE: u32 = 256;

fn render(backend: &str, extra: &[&str]) -> Vec<u8> {
    let bin = env!("CARGO_BIN_EXE_shadow_mapping");
    let dir = common::out_dir("shadow_geometry");
    let out = dir.join(format!("box_{backend}_{}.png", extra.join("_")));
    let s = SIZE.to_string();
    let mut args = vec!["--test-box", "--width", &s, "--height", &s, "--msaa", "1"];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--out", out.to_str().unwrap(), "--backend", backend]);
    if backend == "vulkan" {
        args.extend_from_slice(&["--device", "llvmpipe", "--validation"]);
    }
    let (code, stdout, stderr) = common::run(bin, &args);
    assert_eq!(code, 0, "{stdout}{stderr}");
    if backend == "vulkan" {
        assert!(
            stdout
                .trim_end()
                .ends_with("validation: 0 errors, 0 warnings"),
            "{stdout}"
        );
    }
    image::open(&out).unwrap().to_rgba8().into_raw()
}

/// Counts (dark inside, lit outside, pixels checked) and asserts every pixel clear of
/// the edge band is what the geometry says.
fn check(backend: &str, extra: &[&str], band: f32) {
    let px = render(backend, extra);
    let world = |i: u32| -2.0 + (i as f32 + 0.5) * 4.0 / SIZE as f32;
    let (mut dark, mut lit, mut darkest_lit, mut brightest_dark) = (0, 0, 255u8, 0u8);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let (wx, wz) = (world(x), world(y));
            // Signed distance to the square's edge (negative inside).
            let d = wx.abs().max(wz.abs()) - HALF;
            // Lit region checked: out to 1.2 (well inside the spot's inner cone); the
            // box's own top face (|x|, |z| < 0.3, plus a pixel) hides the plane.
            let r = wx.abs().max(wz.abs());
            if d.abs() < band || r > 1.2 || r < 0.3 + 4.0 / SIZE as f32 {
                continue;
            }
            let v = px[((y * SIZE + x) * 4) as usize];
            if d < 0.0 {
                dark += 1;
                brightest_dark = brightest_dark.max(v);
            } else {
                lit += 1;
                darkest_lit = darkest_lit.min(v);
            }
        }
    }
    println!(
        "{backend} {extra:?}: {dark} shadowed pixels at most {brightest_dark}, {lit} lit pixels at least {darkest_lit} (band {band})"
    );
    // Ambient 0.1 on white: sRGB 89; lit: about 1.0 + 0.1 at the centre, 0.5 at 1.2.
    assert!(
        brightest_dark <= 92,
        "{backend}: a pixel inside the shadow is {brightest_dark}"
    );
    assert!(
        darkest_lit >= 180,
        "{backend}: a pixel outside the shadow is {darkest_lit}"
    );
    assert!(
        dark > 500 && lit > 10000,
        "{backend}: too few pixels checked"
    );
}

/// The PCF footprint on the plane: the map's texel there (the spot's frustum is
/// 2 · 0.8 · 1.1 rad wide at distance 3) times (kernel radius + 1 for the 2x2 filter),
/// plus one pixel (4 / 256) for the pixel's own extent.
fn band(size: f32, pcf: f32) -> f32 {
    let texel = 2.0 * 3.0 * (0.8f32 * 1.1).tan() / size;
    texel * ((pcf - 1.0) / 2.0 + 1.0) + 4.0 / SIZE as f32
}

#[test]
fn a_box_above_a_plane_darkens_exactly_the_predicted_square() {
    for backend in ["vulkan", "soft"] {
        check(backend, &[], band(2048.0, 3.0));
    }
}

#[test]
fn a_coarse_map_with_a_wide_kernel_keeps_the_edge_within_the_kernel() {
    // 256² map, 5x5 kernel: the soft edge is wide, but still within its footprint.
    for backend in ["vulkan", "soft"] {
        check(
            backend,
            &["--shadow-size", "256", "--pcf", "5"],
            band(256.0, 5.0),
        );
    }
}

/// The check can fail: a shadow predicted for a box twice as far from the light (a
/// smaller square) leaves shadowed pixels where it expects light.
#[test]
fn the_check_fails_for_the_wrong_prediction() {
    let px = render("soft", &[]);
    let world = |i: u32| -2.0 + (i as f32 + 0.5) * 4.0 / SIZE as f32;
    let wrong_half = 0.3 * 3.0 / (3.0 - 0.3);
    let wrongly_lit = (0..SIZE * SIZE)
        .filter(|&i| {
            let (wx, wz) = (world(i % SIZE), world(i / SIZE));
            let d = wx.abs().max(wz.abs());
            d > wrong_half + 0.05 && d < HALF - 0.05 && px[(i * 4) as usize] < 100
        })
        .count();
    assert!(wrongly_lit > 1000, "{wrongly_lit}");
}

/// `shadow_omni --look-from-light F`: from the light along each axis, with that cube
/// face's own projection (90 degrees), the six occluders hidden from the camera but
/// casting. The occluder on that axis, off the axis in its own direction, shadows the
/// wall where the line from the light through its centre lands, which is the pixel its
/// centre projects to; the pixels mirrored left-right and top-bottom are lit. A mirrored
/// or rotated face (in the shadow passes or in the lookup) moves the shadow there.
#[test]
fn a_point_light_casts_a_shadow_along_each_of_the_six_axes() {
    use samples::shadow::{cube_face_matrix, FACE_NAMES, OMNI_LIGHT, OMNI_OCCLUDERS};
    let bin = env!("CARGO_BIN_EXE_shadow_omni");
    let dir = common::out_dir("shadow_geometry");
    let size = 64u32;
    let s = size.to_string();
    let mut checked = 0;
    for backend in ["vulkan", "soft"] {
        for (face, name) in FACE_NAMES.iter().enumerate() {
            let out = dir.join(format!("omni_{backend}_{face}.png"));
            let mut args = vec![
                "--look-from-light",
                name,
                "--width",
                &s,
                "--height",
                &s,
                "--msaa",
                "1",
            ];
            args.extend_from_slice(&["--out", out.to_str().unwrap(), "--backend", backend]);
            if backend == "vulkan" {
                args.extend_from_slice(&["--device", "llvmpipe", "--validation"]);
            }
            let (code, stdout, stderr) = common::run(bin, &args);
            assert_eq!(code, 0, "{stdout}{stderr}");
            let px = image::open(&out).unwrap().to_rgba8();
            let m = cube_face_matrix(face, OMNI_LIGHT, 0.05, 20.0);
            let c = m * (OMNI_LIGHT + OMNI_OCCLUDERS[face]).extend(1.0);
            let to_px = |ndc: f32| (((ndc + 1.0) * 0.5 * size as f32) as u32).min(size - 1);
            let (x, y) = (to_px(c.x / c.w), to_px(c.y / c.w));
            let lum = |x: u32, y: u32| px.get_pixel(x, y).0[1];
            let (shadow, mx, my) = (lum(x, y), lum(size - 1 - x, y), lum(x, size - 1 - y));
            println!("{backend} face {name}: shadow pixel ({x}, {y}) = {shadow}, mirrored in x {mx}, in y {my}");
            assert!(
                shadow < 60,
                "{backend} {name}: ({x}, {y}) should be in shadow: {shadow} ({})",
                out.display()
            );
            assert!(
                mx > 90 && my > 90,
                "{backend} {name}: the mirrored pixels should be lit: {mx}, {my} ({})",
                out.display()
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 12);
}
