//! The showcase's techniques are where the scene puts them. The test holds its own model
//! of the courtyard (the scene's numbers from src/bin/showcase.rs: the floor, three
//! walls, the crate, the pillar, the ball, the mirror sphere, the monitor; the cameras
//! and the lights) and casts rays through it; it never calls the sample's code or
//! shaders. The sky's colour along a direction, `techniques::sky::sky_color`, is the sky
//! box's content (its faces are made from it), so the test uses it as the texture to
//! look up; every direction and every region is the test's own. Four checks, on both
//! backends (`--backend vulkan --device llvmpipe --validation`, `--backend soft`), at
//! 960 x 540 and the default 4x:
//!
//! 1. **Sky box**: every pixel whose ray (and the rays through its four corners) meets
//!    nothing shows the sky along that ray: each channel within the range of
//!    `sky_color` over directions within 0.0065 rad (a cube texel), +-2 steps.
//! 2. **Render to texture**: every pixel well inside the monitor's screen names a feed
//!    texel (the screen seen from the front, left to right and top to bottom, is the
//!    security camera's picture, 320 x 180, NEAREST); where that texel's ray, and its
//!    neighbours' one texel away, meet only sky, the pixel shows the sky along the
//!    security camera's ray (range over those rays and one cube texel, +-2 steps). The
//!    "no signal" pattern, a mirrored or an upside-down monitor fail this.
//! 3. **Reflection**: every mirror pixel (the ray meets the sphere first, n . v > 0.3)
//!    whose reflected ray, from the sphere's centre where the environment is captured,
//!    and its neighbours 0.02 rad away (an environment texel) meet only sky, holds at
//!    least 0.85 x that sky, within 0.02 in linear light (the blend is
//!    mix(phong, env, 0.85) and phong is not negative; it is not bounded above, the spot
//!    light alone exceeds 1 on the ball, so the check is one-sided). Those pixels are
//!    bluer than red by over 0.1 on average (the sky is; a plain ball under this warm
//!    light is not: -0.04 with the reflectivity set to 0). And the mirror pixels that
//!    reflect the floor's light squares are brighter than those reflecting its dark
//!    squares (linear ratio over 2): the floor's checker is in the mirror, where the
//!    reflection geometry puts it.
//! 4. **Spot shadow**: floor pixels (5 cm or more from the checker's square edges,
//!    inside the spot's inner cone, seen by the lamp) whose segment to the spot light
//!    passes through an object by 5 cm or more are darker than 0.7 x the mean of the
//!    floor pixels of the same square colour within 0.5 m that the spot sees clearly
//!    (by 5 cm or more), each of them.
//!
//! On purpose: the same checks read from the image 45 pixels lower (every region
//! moved up), the monitor mirrored and upside down, and the spot shadow predicted for a
//! spot 1.5 m to the right must each fail.

#![forbid(unsafe_code)]

mod common;

use common::Camera;

use engine::glam::Vec3;
use techniques::sky::{sky_color, sun_direction};

// The scene's numbers (src/bin/showcase.rs).
const MIRROR: Vec3 = Vec3::new(0.2, 0.75, 0.4);
const MIRROR_RADIUS: f32 = 0.55;
const REFLECTIVITY: f32 = 0.85;
const BALL: Vec3 = Vec3::new(1.6, 0.3, 1.3);
const BALL_RADIUS: f32 = 0.3;
const LAMP: Vec3 = Vec3::new(2.2, 1.9, 0.6);
const SPOT: Vec3 = Vec3::new(-1.8, 4.2, 2.6);
const SPOT_AT: Vec3 = Vec3::new(0.0, 0.0, -0.6);
const SPOT_INNER: f32 = 0.45;
const FEED: (u32, u32) = (320, 180);

/// What a ray meets first.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Hit {
    Sky,
    Floor(Vec3),
    Wall(usize),
    Crate,
    Pillar,
    Ball,
    Mirror(Vec3),
    Bezel,
    /// The monitor's screen at (s, t): from its left and top edges seen from the front.
    Screen(f32, f32),
}

impl Hit {
    /// The kind alone (two rays agree when they meet the same surface).
    fn kind(&self) -> u8 {
        match self {
            Hit::Sky => 0,
            Hit::Floor(_) => 1,
            Hit::Wall(i) => 2 + *i as u8,
            Hit::Crate => 5,
            Hit::Pillar => 6,
            Hit::Ball => 7,
            Hit::Mirror(_) => 8,
            Hit::Bezel => 9,
            Hit::Screen(..) => 10,
        }
    }
}

/// Distance along `d` (unit) from `o` to a sphere, if it is met.
fn sphere(o: Vec3, d: Vec3, c: Vec3, r: f32) -> Option<f32> {
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - r * r);
    (disc > 0.0).then(|| -b - disc.sqrt()).filter(|&k| k > 1e-4)
}

/// Distance along `d` from `o` to a box of half extents `half` centred at `c`, turned
/// `yaw` radians about +Y (slabs in the box's frame).
fn cuboid(o: Vec3, d: Vec3, c: Vec3, half: Vec3, yaw: f32) -> Option<f32> {
    let (ax, az) = (
        Vec3::new(yaw.cos(), 0.0, -yaw.sin()),
        Vec3::new(yaw.sin(), 0.0, yaw.cos()),
    );
    let to_local = |v: Vec3| Vec3::new(v.dot(ax), v.y, v.dot(az));
    let (lo, ld) = (to_local(o - c), to_local(d));
    let (mut t0, mut t1) = (f32::NEG_INFINITY, f32::INFINITY);
    for i in 0..3 {
        if ld[i].abs() < 1e-9 {
            if lo[i].abs() > half[i] {
                return None;
            }
            continue;
        }
        let (a, b) = ((-half[i] - lo[i]) / ld[i], (half[i] - lo[i]) / ld[i]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t0 <= t1 && t0 > 1e-4).then_some(t0)
}

/// Distance along `d` from `o` to the plane `axis` = `at` (0: x, 1: y, 2: z), and the
/// point there.
fn plane(o: Vec3, d: Vec3, axis: usize, at: f32) -> Option<(f32, Vec3)> {
    let k = (at - o[axis]) / d[axis];
    (k > 1e-4 && k.is_finite()).then(|| (k, o + d * k))
}

const CRATE: (Vec3, Vec3, f32) = (Vec3::new(-1.5, 0.4, 0.2), Vec3::splat(0.4), 0.5);
const PILLAR: (Vec3, Vec3) = (Vec3::new(1.4, 1.1, -1.6), Vec3::new(0.175, 1.1, 0.175));

/// The first thing the ray from `o` along `d` meets; `mirror` and `monitor` say whether
/// those are in this view (the environment capture leaves out the mirror, the security
/// camera the monitor and its bezel).
fn cast(o: Vec3, d: Vec3, mirror: bool, monitor: bool) -> Hit {
    let mut best = (f32::INFINITY, Hit::Sky);
    let mut take = |k: Option<f32>, hit: Hit| {
        if let Some(k) = k {
            if k < best.0 {
                best = (k, hit);
            }
        }
    };
    if let Some((k, p)) = plane(o, d, 1, 0.0) {
        if p.x.abs() <= 4.0 && p.z.abs() <= 4.0 {
            take(Some(k), Hit::Floor(p));
        }
    }
    // The back wall (z = -4), the left (x = -4) and the right (x = 4), 3 m high.
    for (i, (axis, at)) in [(2, -4.0), (0, -4.0), (0, 4.0)].into_iter().enumerate() {
        if let Some((k, p)) = plane(o, d, axis, at) {
            let along = if axis == 2 { p.x } else { p.z };
            if along.abs() <= 4.0 && (0.0..=3.0).contains(&p.y) {
                take(Some(k), Hit::Wall(i));
            }
        }
    }
    take(cuboid(o, d, CRATE.0, CRATE.1, CRATE.2), Hit::Crate);
    take(cuboid(o, d, PILLAR.0, PILLAR.1, 0.0), Hit::Pillar);
    take(sphere(o, d, BALL, BALL_RADIUS), Hit::Ball);
    if mirror {
        if let Some(k) = sphere(o, d, MIRROR, MIRROR_RADIUS) {
            take(Some(k), Hit::Mirror(o + d * k));
        }
    }
    if monitor {
        // Bezel 1.7 x 1.0 at x = -3.98, the screen 1.6 x 0.9 one centimetre in front,
        // both facing +X centred at (y, z) = (1.6, -1.2); seen from the front, the
        // screen's left edge is at z = -0.4 (its right towards -Z).
        if let Some((k, p)) = plane(o, d, 0, -3.97) {
            let (s, t) = ((-0.4 - p.z) / 1.6, (2.05 - p.y) / 0.9);
            if (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t) {
                take(Some(k), Hit::Screen(s, t));
            }
        }
        if let Some((k, p)) = plane(o, d, 0, -3.98) {
            if (p.z + 1.2).abs() <= 0.85 && (p.y - 1.6).abs() <= 0.5 {
                take(Some(k), Hit::Bezel);
            }
        }
    }
    best.1
}

fn srgb_decode(c: u8) -> f32 {
    let c = c as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn srgb_encode(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    255.0
        * if x <= 0.003_130_8 {
            x * 12.92
        } else {
            1.055 * x.powf(1.0 / 2.4) - 0.055
        }
}

/// Two unit vectors perpendicular to `d` and to each other.
fn tangents(d: Vec3) -> (Vec3, Vec3) {
    let a = if d.y.abs() < 0.9 { Vec3::Y } else { Vec3::X };
    let t = d.cross(a).normalize();
    (t, d.cross(t))
}

/// The directions within `step` of `d`: a 3 x 3 grid across it.
fn around(d: Vec3, step: f32) -> impl Iterator<Item = Vec3> {
    let (a, b) = tangents(d);
    (0..9).map(move |i| {
        let (u, v) = ((i % 3) as f32 - 1.0, (i / 3) as f32 - 1.0);
        (d + (a * u + b * v) * step).normalize()
    })
}

/// The sky's linear colour range (per channel min and max) over `dirs`, or `None` near
/// the sun (within 8 degrees: its disc's edge and steep glow) or the horizon (|y| under
/// 0.03, where the gradient starts vertical), which are skipped.
fn sky_range(dirs: impl Iterator<Item = Vec3>) -> Option<(Vec3, Vec3)> {
    let sun = sun_direction();
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for d in dirs {
        if d.y.abs() < 0.03 || d.dot(sun) > 8f32.to_radians().cos() {
            return None;
        }
        let c = sky_color(d);
        (lo, hi) = (lo.min(c), hi.max(c));
    }
    Some((lo, hi))
}

/// Whether sRGB pixel `p` lies within the sky range (encoded, +-2 steps).
fn in_sky_range(p: [u8; 4], (lo, hi): (Vec3, Vec3)) -> bool {
    (0..3).all(|c| {
        let v = p[c] as f32;
        v >= srgb_encode(lo[c]) - 2.0 && v <= srgb_encode(hi[c]) + 2.0
    })
}

/// The whole showcase model for one image size.
struct Courtyard {
    main: Camera,
    security: Camera,
    w: u32,
    h: u32,
}

/// Results of one reading of the image: (as predicted, wrong, skipped) per check.
#[derive(Default, Debug)]
struct Regions {
    sky: (usize, usize, usize),
    monitor: (usize, usize, usize),
    mirror_sky: (usize, usize, usize),
    /// The sum of blue minus red (linear) over the mirror's sky pixels.
    mirror_blue: f64,
    /// Linear luminance sum and count of the mirror's pixels reflecting the floor's
    /// light and dark squares.
    mirror_floor: [(f64, usize); 2],
    /// The floor pixels the shadow check classified: (point, light square, in the spot's
    /// shadow, linear luminance).
    floor: Vec<(Vec3, bool, bool, f32)>,
}

/// The spot shadow check over `floor` samples: each shadowed pixel against the mean of
/// the lit pixels of its square colour within 0.5 m (at least 10 of them). Returns
/// (shadowed pixels darker than 0.7 x that mean, not darker, without enough lit
/// neighbours, the largest ratio found).
fn shadow_check(floor: &[(Vec3, bool, bool, f32)]) -> (usize, usize, usize, f32) {
    let (mut ok, mut wrong, mut lonely, mut worst) = (0, 0, 0, 0f32);
    for &(q, light, _, l) in floor.iter().filter(|f| f.2) {
        let (sum, n) = floor
            .iter()
            .filter(|f| !f.2 && f.1 == light && f.0.distance_squared(q) < 0.25)
            .fold((0.0, 0usize), |(s, n), f| (s + f.3, n + 1));
        if n < 10 {
            lonely += 1;
            continue;
        }
        let ratio = l / (sum / n as f32);
        worst = worst.max(ratio);
        if ratio < 0.7 {
            ok += 1;
        } else {
            wrong += 1;
        }
    }
    (ok, wrong, lonely, worst)
}

impl Courtyard {
    fn new(w: u32, h: u32) -> Courtyard {
        let (yaw, pitch) = (0.35f32, 0.28f32);
        let target = Vec3::new(-0.3, 0.9, -0.6);
        let dir = Vec3::new(
            pitch.cos() * yaw.sin(),
            pitch.sin(),
            pitch.cos() * yaw.cos(),
        );
        Courtyard {
            main: Camera::look_at(target + dir * 6.0, target, 55.0, w as f32 / h as f32),
            security: Camera::look_at(
                Vec3::new(3.6, 2.8, -3.6),
                Vec3::new(-0.6, 0.5, 0.6),
                60.0,
                FEED.0 as f32 / FEED.1 as f32,
            ),
            w,
            h,
        }
    }

    /// What pixel (x, y) of the main view shows, if its centre and its four corners
    /// meet the same surface.
    fn pixel(&self, x: u32, y: u32) -> Option<(Vec3, Hit)> {
        let (w, h) = (self.w as f32, self.h as f32);
        let at = |dx: f32, dy: f32| {
            let d = self
                .main
                .ray(x as f32 + 0.5 + dx, y as f32 + 0.5 + dy, w, h);
            (d, cast(self.main.eye, d, true, true))
        };
        let centre = at(0.0, 0.0);
        [(-0.5, -0.5), (0.5, -0.5), (-0.5, 0.5), (0.5, 0.5)]
            .iter()
            .all(|&(dx, dy)| at(dx, dy).1.kind() == centre.1.kind())
            .then_some(centre)
    }

    /// The monitor's prediction for screen point (s, t): the sky range the feed shows
    /// there, if the feed's texel and its neighbours see only sky.
    fn feed_sky(&self, s: f32, t: f32) -> Option<(Vec3, Vec3)> {
        let (fw, fh) = (FEED.0 as f32, FEED.1 as f32);
        let (i, j) = ((s * fw).floor(), (t * fh).floor());
        let mut dirs = Vec::new();
        for (di, dj) in (0..9).map(|k| ((k % 3) as f32 - 1.0, (k / 3) as f32 - 1.0)) {
            let d = self.security.ray(i + di + 0.5, j + dj + 0.5, fw, fh);
            if cast(self.security.eye, d, true, false) != Hit::Sky {
                return None;
            }
            dirs.push(d);
        }
        // Around each texel's ray, a cube texel's worth too.
        sky_range(dirs.into_iter().flat_map(|d| around(d, 0.0065)))
    }

    /// Reads every region from `img`, the pixel for (x, y) taken at (x, y + `shift`);
    /// `flip` mirrors (u) and turns upside down (v) the monitor's prediction; the spot
    /// shadow is predicted for a spot at `spot`.
    fn read(&self, img: &image::RgbaImage, shift: u32, flip: (bool, bool), spot: Vec3) -> Regions {
        let mut r = Regions::default();
        let spot_dir = (SPOT_AT - SPOT).normalize();
        for y in 0..self.h {
            for x in 0..self.w {
                let Some(p) = (y + shift < self.h).then(|| img.get_pixel(x, y + shift).0) else {
                    continue;
                };
                let lin = Vec3::new(srgb_decode(p[0]), srgb_decode(p[1]), srgb_decode(p[2]));
                let Some((d, hit)) = self.pixel(x, y) else {
                    continue;
                };
                match hit {
                    Hit::Sky => match sky_range(around(d, 0.0065)) {
                        None => r.sky.2 += 1,
                        Some(range) if in_sky_range(p, range) => r.sky.0 += 1,
                        Some(_) => r.sky.1 += 1,
                    },
                    Hit::Screen(s, t) => {
                        let rim = 0.01;
                        if s < rim || s > 1.0 - rim || t < rim || t > 1.0 - rim {
                            continue;
                        }
                        let s = if flip.0 { 1.0 - s } else { s };
                        let t = if flip.1 { 1.0 - t } else { t };
                        match self.feed_sky(s, t) {
                            None => r.monitor.2 += 1,
                            Some(range) if in_sky_range(p, range) => r.monitor.0 += 1,
                            Some(_) => r.monitor.1 += 1,
                        }
                    }
                    Hit::Mirror(q) => {
                        let n = (q - MIRROR) / MIRROR_RADIUS;
                        if n.dot(-d) < 0.3 {
                            continue;
                        }
                        let refl = d - 2.0 * d.dot(n) * n;
                        let seen: Vec<Hit> = around(refl, 0.02)
                            .map(|e| cast(MIRROR, e, false, true))
                            .collect();
                        if seen.iter().all(|h| *h == Hit::Sky) {
                            let Some((lo, _)) = sky_range(around(refl, 0.02)) else {
                                r.mirror_sky.2 += 1;
                                continue;
                            };
                            let k = REFLECTIVITY;
                            let ok = (0..3).all(|c| lin[c] >= k * lo[c] - 0.02);
                            r.mirror_blue += (lin.z - lin.x) as f64;
                            if ok {
                                r.mirror_sky.0 += 1;
                            } else {
                                r.mirror_sky.1 += 1;
                            }
                        } else if let Some(light) = squares(&seen) {
                            let m = &mut r.mirror_floor[!light as usize];
                            *m = (m.0 + luma(lin) as f64, m.1 + 1);
                        }
                    }
                    Hit::Floor(q) => {
                        let Some(light) = square(q) else {
                            continue;
                        };
                        if (q - spot).normalize().angle_between(spot_dir) > SPOT_INNER - 0.03 {
                            continue;
                        }
                        if blocked(q, LAMP) != Some(false) {
                            continue;
                        }
                        let Some(shadowed) = blocked(q, spot) else {
                            continue;
                        };
                        r.floor.push((q, light, shadowed, luma(lin)));
                    }
                    _ => {}
                }
            }
        }
        r
    }
}

/// Linear luminance (Rec. 709 weights).
fn luma(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}

/// Whether floor point `q` lies on a light square of the checker (0.25 m squares, the
/// square at the floor's corner (-4, -4) light), if it is 5 cm or more from an edge.
fn square(q: Vec3) -> Option<bool> {
    let (u, v) = ((q.x + 4.0) * 4.0, (q.z + 4.0) * 4.0);
    let inside = |a: f32| (0.2..0.8).contains(&a.fract());
    (inside(u) && inside(v)).then(|| (u.floor() as i64 + v.floor() as i64) % 2 == 0)
}

/// The square colour the reflected rays in `seen` all land on, if they all meet the floor
/// on the same colour.
fn squares(seen: &[Hit]) -> Option<bool> {
    let mut colour = None;
    for h in seen {
        let Hit::Floor(q) = h else { return None };
        let c = square(*q)?;
        if colour.is_some_and(|p| p != c) {
            return None;
        }
        colour = Some(c);
    }
    colour
}

/// Whether the segment from floor point `q` to `light` passes through an object by 5 cm
/// or more (`Some(true)`), misses every object by 5 cm or more (`Some(false)`), or
/// neither.
fn blocked(q: Vec3, light: Vec3) -> Option<bool> {
    let m = 0.05;
    let d = (light - q).normalize();
    let len = (light - q).length();
    let o = q + d * 1e-3;
    let within = |k: Option<f32>| k.is_some_and(|k| k < len);
    let spheres = [(MIRROR, MIRROR_RADIUS), (BALL, BALL_RADIUS)];
    let boxes = [(CRATE.0, CRATE.1, CRATE.2), (PILLAR.0, PILLAR.1, 0.0)];
    let inner = spheres.iter().any(|&(c, r)| within(sphere(o, d, c, r - m)))
        || boxes
            .iter()
            .any(|&(c, h, y)| within(cuboid(o, d, c, h - Vec3::splat(m), y)));
    let outer = spheres.iter().any(|&(c, r)| within(sphere(o, d, c, r + m)))
        || boxes
            .iter()
            .any(|&(c, h, y)| within(cuboid(o, d, c, h + Vec3::splat(m), y)));
    if inner {
        Some(true)
    } else if !outer {
        Some(false)
    } else {
        None
    }
}

fn mean((sum, n): (f64, usize)) -> f64 {
    sum / n.max(1) as f64
}

#[test]
fn each_technique_is_where_the_scene_puts_it() {
    let bin = env!("CARGO_BIN_EXE_showcase");
    let dir = common::out_dir("showcase_regions");
    let (w, h) = (960u32, 540u32);
    let yard = Courtyard::new(w, h);
    let (ws, hs) = (w.to_string(), h.to_string());
    for backend in ["vulkan", "soft"] {
        let out = dir.join(format!("showcase_{backend}.png"));
        let mut args = vec!["--width", &ws, "--height", &hs];
        args.extend_from_slice(&["--out", out.to_str().unwrap(), "--backend", backend]);
        if backend == "vulkan" {
            args.extend_from_slice(&["--device", "llvmpipe", "--validation"]);
        }
        let (code, stdout, stderr) = common::run(bin, &args);
        assert_eq!(code, 0, "{stdout}{stderr}");
        if backend == "vulkan" {
            assert_eq!(
                stdout.trim_end().lines().last(),
                Some("validation: 0 errors, 0 warnings"),
                "{stdout}"
            );
        }
        let img = image::open(&out).unwrap().to_rgba8();
        let r = yard.read(&img, 0, (false, false), SPOT);
        let contrast = |r: &Regions| mean(r.mirror_floor[0]) / mean(r.mirror_floor[1]);
        let blue = r.mirror_blue / r.mirror_sky.0.max(1) as f64;
        let shadow = shadow_check(&r.floor);
        let lit = r.floor.iter().filter(|f| !f.2).count();
        println!(
            "{backend}: sky {} as predicted, {} wrong, {} skipped (sun, horizon); monitor's feed sky {} as predicted, {} wrong, {} skipped (not sky in the feed, sun, horizon); mirror's sky {} as predicted, {} wrong, {} skipped, mean blue - red {blue:.3}; mirror reflecting light/dark squares {}/{} px, linear ratio {:.2}; spot shadow: {} pixels darker than 0.7 x the lit floor within 0.5 m, {} not, {} with too few lit neighbours, largest ratio {:.3} ({lit} lit floor pixels)",
            r.sky.0, r.sky.1, r.sky.2,
            r.monitor.0, r.monitor.1, r.monitor.2,
            r.mirror_sky.0, r.mirror_sky.1, r.mirror_sky.2,
            r.mirror_floor[0].1, r.mirror_floor[1].1, contrast(&r),
            shadow.0, shadow.1, shadow.2, shadow.3,
        );
        let at = out.display();
        assert!(
            r.sky.1 == 0 && r.sky.0 > 20_000,
            "{backend}: sky {:?} ({at})",
            r.sky
        );
        assert!(
            r.monitor.1 == 0 && r.monitor.0 > 500,
            "{backend}: monitor {:?} ({at})",
            r.monitor
        );
        assert!(
            r.mirror_sky.1 == 0 && r.mirror_sky.0 > 500 && blue > 0.1,
            "{backend}: mirror {:?}, blue - red {blue} ({at})",
            r.mirror_sky
        );
        assert!(
            r.mirror_floor.iter().all(|m| m.1 >= 100) && contrast(&r) > 2.0,
            "{backend}: the mirror's floor squares {:?} ({at})",
            r.mirror_floor
        );
        assert!(
            shadow.0 > 500 && shadow.1 == 0,
            "{backend}: spot shadow {shadow:?} ({at})"
        );

        // On purpose: every region moved, the monitor mirrored and upside down, the
        // shadow predicted for a misplaced spot.
        let moved = yard.read(&img, 45, (false, false), SPOT);
        let moved_shadow = shadow_check(&moved.floor);
        let mirrored = yard.read(&img, 0, (true, false), SPOT).monitor;
        let upside_down = yard.read(&img, 0, (false, true), SPOT).monitor;
        let misplaced = yard.read(&img, 0, (false, false), SPOT + Vec3::new(1.5, 0.0, 0.0));
        let misplaced = shadow_check(&misplaced.floor);
        println!(
            "{backend}: on purpose: moved 45 px: sky {} wrong, monitor {} wrong, mirror's sky {} wrong, mirror's squares ratio {:.2}, spot shadow {} wrong ({} as predicted); monitor mirrored {} wrong ({} as predicted), upside down {} wrong ({} as predicted); spot 1.5 m to the right: shadow {} wrong ({} as predicted)",
            moved.sky.1, moved.monitor.1, moved.mirror_sky.1, contrast(&moved),
            moved_shadow.1, moved_shadow.0,
            mirrored.1, mirrored.0, upside_down.1, upside_down.0,
            misplaced.1, misplaced.0,
        );
        assert!(
            moved.sky.1 > 1000 && moved.monitor.1 > 100 && moved.mirror_sky.1 > 100,
            "{backend}: {moved:?}"
        );
        assert!(
            moved_shadow.1 > 100 && contrast(&moved) < 2.0,
            "{backend}: {moved_shadow:?} {}",
            contrast(&moved)
        );
        assert!(
            mirrored.1 > 100 && upside_down.1 > 100,
            "{backend}: {mirrored:?} {upside_down:?}"
        );
        assert!(misplaced.1 > 100, "{backend}: {misplaced:?}");
    }
}
