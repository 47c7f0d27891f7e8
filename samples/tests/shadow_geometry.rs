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
//! That scene is symmetric about x = 0, z = 0 and x = z, so a mirrored or transposed
//! shadow lookup would pass it (`the_symmetric_scene_cannot_see_a_flip`).
//!
//! `shadow_mapping --test-tilted` (`techniques::shadow::TEST_TILTED`): the same plane and
//! camera, a 0.6 x 0.4 x 0.3 box centred at (0.8, 0.8, -0.4), a spot at (-0.5, 3, 0.7)
//! aimed at (0.6, 0, -0.5), or with `--light directional` a sun shining the same way. The
//! prediction is written here, from those numbers only: a floor point is shadowed when
//! the segment to the spot (or the ray back along the sun's direction) meets the box
//! (slab test). Checked: the floor inside the spot's inner cone, off the box's top, and
//! farther than the PCF footprint from the predicted edge. The same check with the
//! prediction mirrored in x or transposed (x and z swapped) about the box's centre must
//! fail on many pixels, and does.

#![forbid(unsafe_code)]

mod common;

use engine::glam::Vec3;
use techniques::shadow::{ShadowTestScene, TEST_BOX, TEST_TILTED};

/// What shadowed floor is: the ambient 0.1 on white, sRGB 89 (measured on both backends
/// in every case).
const SHADOWED: u8 = 89;
/// The dimmest lit pixel checked inside the tilted spot's inner cone (measured, the same
/// on both backends): its edge farthest from the light, at the far +x, -z corner.
const MIN_LIT_SPOT: u8 = 160;
/// The same with a 256² map and a 5x5 kernel: 7 levels lower, acne (the far taps shadow
/// the tilted floor itself; `--bias 1.25,8` gives [`MIN_LIT_SPOT`] again).
const MIN_LIT_SPOT_COARSE: u8 = 153;
/// Under the tilted sun, the lit floor is 253 everywhere; the default bias leaves acne of
/// up to 5 levels on it, so 248 (`--bias 1.25,8` gives 253).
const MIN_LIT_SUN: u8 = 248;
const MIN_LIT_SUN_NO_ACNE: u8 = 253;

/// Half the side of the predicted shadow.
const HALF: f32 = 0.3 * 3.0 / (3.0 - 1.3);
const SIZE: u32 = 256;

fn render(backend: &str, extra: &[&str]) -> Vec<u8> {
    let bin = env!("CARGO_BIN_EXE_shadow_mapping");
    let dir = common::out_dir("shadow_geometry");
    let out = dir.join(format!("{backend}{}.png", extra.join("_")));
    let s = SIZE.to_string();
    let mut args = vec!["--width", &s, "--height", &s, "--msaa", "1"];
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
    let mut args = vec!["--test-box"];
    args.extend_from_slice(extra);
    let px = render(backend, &args);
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
    // Ambient 0.1 on white: sRGB 89. Lit: 1.0 + 0.1 below the light, 0.66 + 0.1 at the
    // corners (±1.2, ±1.2) of the checked region, sRGB 226.
    assert!(
        brightest_dark <= 89,
        "{backend}: a pixel inside the shadow is {brightest_dark}"
    );
    assert!(
        darkest_lit >= 226,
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
    let px = render("soft", &["--test-box"]);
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

// ---------------------------------------------------------------------------------------
// `--test-tilted`: no symmetry, so a mirrored or transposed shadow is seen.

/// Which light a case uses (`--light spot` or `--light directional`).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Light {
    Spot,
    Sun,
}

/// A prediction: the true one, or the true shadow mirrored in x about the box's centre,
/// or transposed (x and z swapped) about it. The wrong ones are what a lookup that
/// flips or transposes the map would give in a scene symmetric about the box's centre;
/// in the symmetric `--test-box` scene they are the true shadow itself.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Prediction {
    True,
    Mirrored,
    Transposed,
}

/// The ray caster: the scene's numbers, read from the sample's constants, and nothing of
/// the shader.
struct Geometry {
    scene: ShadowTestScene,
    light: Light,
    min: Vec3,
    max: Vec3,
    /// The map's side in texels and the PCF kernel's side (odd).
    map: f32,
    pcf: f32,
}

impl Geometry {
    fn new(scene: ShadowTestScene, light: Light, map: u32, pcf: u32) -> Geometry {
        let h = scene.box_size * 0.5;
        Geometry {
            scene,
            light,
            min: scene.box_centre - h,
            max: scene.box_centre + h,
            map: map as f32,
            pcf: pcf as f32,
        }
    }

    /// Slab test: does `origin + t · dir` meet the box for some t in (0, t_max)?
    fn hits_box(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        let (mut t0, mut t1) = (0.0f32, t_max);
        for a in 0..3 {
            let (o, d) = (origin[a], dir[a]);
            if d == 0.0 {
                if o < self.min[a] || o > self.max[a] {
                    return false;
                }
                continue;
            }
            let (ta, tb) = ((self.min[a] - o) / d, (self.max[a] - o) / d);
            t0 = t0.max(ta.min(tb));
            t1 = t1.min(ta.max(tb));
            if t0 > t1 {
                return false;
            }
        }
        true
    }

    /// Is the floor point `p` (y = 0) in the box's shadow? Spot: the segment from `p`
    /// to the light meets the box. Sun: the ray from `p` back along the light's
    /// direction does (parallel rays).
    fn shadowed(&self, p: Vec3) -> bool {
        match self.light {
            Light::Spot => self.hits_box(p, self.scene.light - p, 1.0),
            Light::Sun => self.hits_box(p, self.scene.light - self.scene.aim, f32::INFINITY),
        }
    }

    /// `which`'s answer at `p`: the true shadow at the point mirrored or transposed
    /// about the box's centre.
    fn predict(&self, which: Prediction, p: Vec3) -> bool {
        let c = self.scene.box_centre;
        let q = match which {
            Prediction::True => p,
            Prediction::Mirrored => Vec3::new(2.0 * c.x - p.x, 0.0, p.z),
            Prediction::Transposed => Vec3::new(c.x + (p.z - c.z), 0.0, c.z + (p.x - c.x)),
        };
        self.shadowed(q)
    }

    /// How far from `p` on the floor the PCF kernel reads: (kernel radius + 1 for the
    /// 2x2 LINEAR footprint) map texels, each as wide on the floor as its width across
    /// the ray divided by the cosine of the ray's incidence, plus one pixel (4 / 256)
    /// for the pixel's own extent. Spot: the map spans 2 · tan(1.1 · outer cone) at unit
    /// distance (`techniques::shadow::spot_matrix`), and a texel across the ray at distance
    /// d is at most d times its width on the axis. Sun: the map spans the diameter of
    /// the scene's bounding sphere (`directional_matrix`).
    fn band(&self, p: Vec3) -> f32 {
        let texels = (self.pcf - 1.0) / 2.0 + 1.0;
        let to_light = match self.light {
            Light::Spot => self.scene.light - p,
            Light::Sun => self.scene.light - self.scene.aim,
        };
        let cos_incidence = to_light.y / to_light.length();
        let across = match self.light {
            Light::Spot => 2.0 * (1.1 * self.scene.cones.1).tan() * to_light.length() / self.map,
            Light::Sun => {
                let lo = Vec3::new(-2.0, 0.0, -2.0).min(self.min);
                let hi = Vec3::new(2.0, 0.0, 2.0).max(self.max);
                (hi - lo).length() / self.map
            }
        };
        texels * across / cos_incidence + 4.0 / SIZE as f32
    }

    /// Is `p` checked? Not where the box's top (plus a pixel) hides the floor, and for
    /// the spot only inside its inner cone (less 0.01 rad), where the cone does not dim
    /// the light.
    fn checked(&self, p: Vec3) -> bool {
        let px = 4.0 / SIZE as f32;
        let under_box = p.x > self.min.x - px
            && p.x < self.max.x + px
            && p.z > self.min.z - px
            && p.z < self.max.z + px;
        let in_cone = match self.light {
            Light::Spot => {
                let axis = (self.scene.aim - self.scene.light).normalize();
                let ray = (p - self.scene.light).normalize();
                axis.dot(ray).clamp(-1.0, 1.0).acos() < self.scene.cones.0 - 0.01
            }
            Light::Sun => true,
        };
        !under_box && in_cone
    }

    /// `which`'s answer at `p` if it is the same everywhere within the band around `p`
    /// (`None`: an edge is nearer). The shadow is convex (a convex box seen from a point
    /// or along parallel rays, on a plane) and many bands wide, so an edge within the
    /// band crosses the circle of 1.01 times its radius over more than 0.28 rad; 64
    /// points on it, 0.1 rad apart, and 32 on the half circle, find it.
    fn clear(&self, which: Prediction, p: Vec3) -> Option<bool> {
        let r = self.band(p);
        let v = self.predict(which, p);
        let ring = |n: u32, radius: f32| {
            (0..n).all(|i| {
                let a = i as f32 * std::f32::consts::TAU / n as f32;
                self.predict(which, p + Vec3::new(a.cos(), 0.0, a.sin()) * radius) == v
            })
        };
        (ring(64, 1.01 * r) && ring(32, 0.5 * r)).then_some(v)
    }
}

/// The outcome of one prediction against one image.
#[derive(Debug, Default)]
struct Tally {
    /// Pixels checked that it predicts shadowed, and lit.
    dark: u32,
    lit: u32,
    /// The brightest of the first, the darkest of the second.
    brightest_dark: u8,
    darkest_lit: u8,
    /// Pixels it predicts shadowed that are brighter than `max_dark`, and pixels it
    /// predicts lit that are darker than `min_lit`.
    wrongly_dark: u32,
    wrongly_lit: u32,
}

impl Tally {
    fn wrong(&self) -> u32 {
        self.wrongly_dark + self.wrongly_lit
    }
}

/// Runs `which` over every pixel of `px` (SIZE², RGBA) whose centre is checked and
/// clear of the edge band, with the pinned bounds `max_dark` and `min_lit`.
fn tally(g: &Geometry, which: Prediction, px: &[u8], max_dark: u8, min_lit: u8) -> Tally {
    let world = |i: u32| -2.0 + (i as f32 + 0.5) * 4.0 / SIZE as f32;
    let mut t = Tally {
        darkest_lit: 255,
        ..Tally::default()
    };
    for y in 0..SIZE {
        for x in 0..SIZE {
            // Image right is +x, image down is +z.
            let p = Vec3::new(world(x), 0.0, world(y));
            if !g.checked(p) {
                continue;
            }
            let Some(dark) = g.clear(which, p) else {
                continue;
            };
            let v = px[((y * SIZE + x) * 4) as usize];
            if dark {
                t.dark += 1;
                t.brightest_dark = t.brightest_dark.max(v);
                t.wrongly_lit += u32::from(v > max_dark);
            } else {
                t.lit += 1;
                t.darkest_lit = t.darkest_lit.min(v);
                t.wrongly_dark += u32::from(v < min_lit);
            }
        }
    }
    t
}

/// Renders `flag`'s scene with `light`, checks the true prediction on both backends
/// (every checked pixel at most `max_dark` where shadowed, at least `min_lit` where lit,
/// at least `min_dark_pixels` shadowed pixels checked), and the mirrored and transposed
/// ones against the same bounds: each must get more pixels wrong than the true shadow
/// has shadowed pixels checked.
fn check_scene(
    flag: &str,
    scene: ShadowTestScene,
    light: Light,
    extra: &[&str],
    bounds: (u8, u8),
    min_dark_pixels: u32,
) {
    let (max_dark, min_lit) = bounds;
    let (map, pcf) = (2048, 3);
    let map = extra
        .iter()
        .position(|a| *a == "--shadow-size")
        .map_or(map, |i| extra[i + 1].parse().unwrap());
    let pcf = extra
        .iter()
        .position(|a| *a == "--pcf")
        .map_or(pcf, |i| extra[i + 1].parse().unwrap());
    let g = Geometry::new(scene, light, map, pcf);
    let name = if light == Light::Spot {
        "spot"
    } else {
        "directional"
    };
    for backend in ["vulkan", "soft"] {
        let mut args = vec![flag, "--light", name];
        args.extend_from_slice(extra);
        let px = render(backend, &args);
        let t = tally(&g, Prediction::True, &px, max_dark, min_lit);
        let m = tally(&g, Prediction::Mirrored, &px, max_dark, min_lit);
        let x = tally(&g, Prediction::Transposed, &px, max_dark, min_lit);
        println!(
            "{backend} {args:?}: {} shadowed pixels at most {}, {} lit pixels at least {}; \
             mirrored: {} wrong ({} lit, {} dark), transposed: {} wrong ({} lit, {} dark)",
            t.dark,
            t.brightest_dark,
            t.lit,
            t.darkest_lit,
            m.wrong(),
            m.wrongly_lit,
            m.wrongly_dark,
            x.wrong(),
            x.wrongly_lit,
            x.wrongly_dark
        );
        assert!(
            t.brightest_dark <= max_dark && t.darkest_lit >= min_lit && t.wrong() == 0,
            "{backend} {args:?}: {t:?}"
        );
        assert!(
            t.dark >= min_dark_pixels && t.lit > 10000,
            "{backend} {args:?}: too few pixels checked: {t:?}"
        );
        for (what, w) in [("mirrored", &m), ("transposed", &x)] {
            assert!(
                w.wrong() > t.dark,
                "{backend} {args:?}: the {what} prediction should fail: {w:?}"
            );
        }
    }
}

/// The tilted spot: a skewed hexagon of shadow towards +x, -z. Pinned: shadowed pixels
/// are exactly the ambient (89), lit ones at least the dimmest point of the inner cone.
#[test]
fn a_tilted_spot_darkens_exactly_the_ray_cast_shadow() {
    check_scene(
        "--test-tilted",
        TEST_TILTED,
        Light::Spot,
        &[],
        (SHADOWED, MIN_LIT_SPOT),
        1500,
    );
}

/// The same with a 256² map and a 5x5 kernel: a wide soft edge, still within its band.
#[test]
fn a_tilted_spot_with_a_coarse_map_keeps_its_edge_within_the_kernel() {
    check_scene(
        "--test-tilted",
        TEST_TILTED,
        Light::Spot,
        &["--shadow-size", "256", "--pcf", "5"],
        (SHADOWED, MIN_LIT_SPOT_COARSE),
        1000,
    );
}

/// The tilted sun: parallel rays, the shadow is the box projected along the light.
#[test]
fn a_tilted_sun_darkens_exactly_the_projected_shadow() {
    check_scene(
        "--test-tilted",
        TEST_TILTED,
        Light::Sun,
        &[],
        (SHADOWED, MIN_LIT_SUN),
        500,
    );
}

/// The lit bounds of the coarse spot and of the sun are lower than the light gives
/// because of acne, not of the shadow's geometry: a slope bias of 8 texels removes it
/// (and moves no edge out of its band).
#[test]
fn the_tilted_floors_acne_goes_with_a_larger_slope_bias() {
    check_scene(
        "--test-tilted",
        TEST_TILTED,
        Light::Spot,
        &["--shadow-size", "256", "--pcf", "5", "--bias", "1.25,8"],
        (SHADOWED, MIN_LIT_SPOT),
        1000,
    );
    check_scene(
        "--test-tilted",
        TEST_TILTED,
        Light::Sun,
        &["--bias", "1.25,8"],
        (SHADOWED, MIN_LIT_SUN_NO_ACNE),
        500,
    );
}

/// Why `--test-tilted` exists: in the symmetric `--test-box` scene the mirrored and
/// transposed predictions are the true one (0 pixels wrong), so a flipped lookup would
/// pass there. The ray caster's true prediction also passes there, as the square does.
#[test]
fn the_symmetric_scene_cannot_see_a_flip() {
    let g = Geometry::new(TEST_BOX, Light::Spot, 2048, 3);
    let px = render("soft", &["--test-box"]);
    // 188: the dimmest point of the inner cone (the plane's corners are outside it).
    let t = tally(&g, Prediction::True, &px, SHADOWED, 188);
    let m = tally(&g, Prediction::Mirrored, &px, SHADOWED, 188);
    let x = tally(&g, Prediction::Transposed, &px, SHADOWED, 188);
    println!("--test-box: true {t:?}, mirrored {m:?}, transposed {x:?}");
    assert!(t.wrong() == 0 && t.dark > 1000, "{t:?}");
    assert_eq!((m.wrong(), x.wrong()), (0, 0));
}

/// `shadow_omni --look-from-light F`: from the light along each axis, with that cube
/// face's own projection (90 degrees), the six occluders hidden from the camera but
/// casting. The occluder on that axis, off the axis in its own direction, shadows the
/// wall where the line from the light through its centre lands, which is the pixel its
/// centre projects to; the pixels mirrored left-right and top-bottom are lit. A mirrored
/// or rotated face (in the shadow passes or in the lookup) moves the shadow there.
#[test]
fn a_point_light_casts_a_shadow_along_each_of_the_six_axes() {
    use techniques::shadow::{cube_face_matrix, FACE_NAMES, OMNI_LIGHT, OMNI_OCCLUDERS};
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
