//! `render_to_texture --test-card`: the security camera films a test card (white, with a
//! red L whose foot is blue and a green square at the top right), and the monitor must
//! show it where, and the way round, the geometry says. The prediction is written here
//! from the scene's numbers alone: for each pixel of the main view, the main camera's ray
//! (a pinhole: eye, look-at target, vertical field of view) meets the monitor's plane;
//! the point's place on the screen (seen from the front: left to right, top to bottom)
//! is the place in the camera's picture, so it names one of the feed's 320 x 180 texels
//! (NEAREST); that texel's centre gives the security camera's ray, which meets the
//! card's plane, and the card's pattern there is the expected colour. Pixels whose answer
//! would change under a small shift (a pattern edge within 0.35 texel of the texel's
//! centre, a feed-texel boundary within 0.02 texel, the screen's rim) are skipped and
//! counted. The same check with the prediction mirrored (u flipped) and upside down
//! (v flipped) must fail, on both backends.

#![forbid(unsafe_code)]

mod common;

use common::Camera;

use engine::glam::Vec3;

/// A rectangle in space: centre, unit right and up axes, full width and height.
struct Rect {
    centre: Vec3,
    right: Vec3,
    up: Vec3,
    size: (f32, f32),
}

impl Rect {
    /// Where the ray from `o` along `d` meets the rectangle's plane, as (s, t): s from
    /// the left edge, t from the top, both 0..1 inside (seen from the front).
    fn hit(&self, o: Vec3, d: Vec3) -> Option<(f32, f32)> {
        let n = self.right.cross(self.up);
        let k = (self.centre - o).dot(n) / d.dot(n);
        // In front of the ray's origin only (a NaN, for a parallel ray, is not).
        if k.is_nan() || k <= 0.0 {
            return None;
        }
        let q = o + d * k - self.centre;
        Some((
            q.dot(self.right) / self.size.0 + 0.5,
            0.5 - q.dot(self.up) / self.size.1,
        ))
    }
}

// The scene's numbers (src/bin/render_to_texture.rs).
const FEED: (u32, u32) = (320, 180);
const CARD_PATTERN: [[f32; 4]; 3] = [
    [0.12, 0.12, 0.32, 0.88], // red bar
    [0.32, 0.68, 0.72, 0.88], // blue foot
    [0.62, 0.12, 0.88, 0.38], // green square
];
/// White card, then the pattern's colours (unlit, linear 0 or 1: exact sRGB bytes).
const COLOURS: [[u8; 3]; 4] = [[255, 255, 255], [255, 0, 0], [0, 0, 255], [0, 255, 0]];
const NAMES: [&str; 4] = ["white", "red", "blue", "green"];

/// What the security camera sees along a ray: the card's colour index, or the room.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Seen {
    Card(usize),
    Room,
}

struct Scene {
    main: Camera,
    monitor: Rect,
    security: Camera,
    card: Rect,
    marks: Rect,
}

impl Scene {
    fn new(width: u32, height: u32) -> Scene {
        let (yaw, pitch) = (0.25f32, 0.3f32);
        let target = Vec3::new(-0.3, 0.8, -1.2);
        let eye = target
            + Vec3::new(
                pitch.cos() * yaw.sin(),
                pitch.sin(),
                pitch.cos() * yaw.cos(),
            ) * 4.2;
        let main = Camera::look_at(eye, target, 50.0, width as f32 / height as f32);
        // The screen: 1.6 x 0.9, turned 0.6 rad about +Y, 1 cm in front of its bezel.
        let a = 0.6f32;
        let (right, front) = (
            Vec3::new(a.cos(), 0.0, -a.sin()),
            Vec3::new(a.sin(), 0.0, a.cos()),
        );
        let monitor = Rect {
            centre: Vec3::new(-1.6, 1.3, -1.2) + front * 0.01,
            right,
            up: Vec3::Y,
            size: (1.6, 0.9),
        };
        let security = Camera::look_at(
            Vec3::new(2.6, 2.6, 1.0),
            Vec3::new(0.0, 0.5, -1.2),
            55.0,
            FEED.0 as f32 / FEED.1 as f32,
        );
        // The card: 1.4 x 1.0 at (1.2, 1.3, -0.4), turned 45 degrees about +Y; its marks
        // 5 mm in front.
        let c = std::f32::consts::FRAC_PI_4;
        let (right, front) = (
            Vec3::new(c.cos(), 0.0, -c.sin()),
            Vec3::new(c.sin(), 0.0, c.cos()),
        );
        let centre = Vec3::new(1.2, 1.3, -0.4);
        let rect = |centre| Rect {
            centre,
            right,
            up: Vec3::Y,
            size: (1.4, 1.0),
        };
        let (card, marks) = (rect(centre), rect(centre + front * 0.005));
        Scene {
            main,
            monitor,
            security,
            card,
            marks,
        }
    }

    /// What the security camera sees through the feed's point (`fx`, `fy`) (texels).
    fn seen(&self, fx: f32, fy: f32) -> Seen {
        let (w, h) = (FEED.0 as f32, FEED.1 as f32);
        let d = self.security.ray(fx, fy, w, h);
        let inside = |(s, t): (f32, f32)| (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t);
        match self.card.hit(self.security.eye, d) {
            Some(st) if inside(st) => {}
            _ => return Seen::Room,
        }
        let Some((s, t)) = self.marks.hit(self.security.eye, d) else {
            return Seen::Card(0);
        };
        let mark = CARD_PATTERN
            .iter()
            .position(|&[s0, t0, s1, t1]| (s0..s1).contains(&s) && (t0..t1).contains(&t));
        Seen::Card(mark.map_or(0, |m| m + 1))
    }

    /// What the feed's texel (`i`, `j`) holds, if no edge passes within 0.35 texel of
    /// its centre (the rasteriser samples the centre).
    fn texel(&self, i: i64, j: i64) -> Option<Seen> {
        let (x, y) = (i as f32 + 0.5, j as f32 + 0.5);
        let c = self.seen(x, y);
        let e = 0.35;
        [(e, 0.0), (-e, 0.0), (0.0, e), (0.0, -e)]
            .iter()
            .all(|&(dx, dy)| self.seen(x + dx, y + dy) == c)
            .then_some(c)
    }
}

/// The expected content of one pixel of the main view.
enum Expect {
    OffScreen,
    /// On the screen but too near its rim (`true`), or near a texel boundary or a
    /// pattern edge (`false`).
    Skipped(bool),
    Shows(Seen),
}

/// The prediction for pixel (`x`, `y`); `flip_u` / `flip_v` mirror it or turn it upside
/// down (the on-purpose failures).
fn expect(s: &Scene, (x, y): (u32, u32), (w, h): (u32, u32), flip_u: bool, flip_v: bool) -> Expect {
    let d = s
        .main
        .ray(x as f32 + 0.5, y as f32 + 0.5, w as f32, h as f32);
    let Some((u, v)) = s.monitor.hit(s.main.eye, d) else {
        return Expect::OffScreen;
    };
    if !(0.0..1.0).contains(&u) || !(0.0..1.0).contains(&v) {
        return Expect::OffScreen;
    }
    // The screen's rim (half a percent), where the bezel's edge may win the pixel.
    let rim = 0.005;
    if u < rim || u > 1.0 - rim || v < rim || v > 1.0 - rim {
        return Expect::Skipped(true);
    }
    let u = if flip_u { 1.0 - u } else { u };
    let v = if flip_v { 1.0 - v } else { v };
    let (fx, fy) = (u * FEED.0 as f32, v * FEED.1 as f32);
    let e = 0.02;
    let mut seen = None;
    for (dx, dy) in [(0.0, 0.0), (e, 0.0), (-e, 0.0), (0.0, e), (0.0, -e)] {
        let i = ((fx + dx).floor() as i64).clamp(0, FEED.0 as i64 - 1);
        let j = ((fy + dy).floor() as i64).clamp(0, FEED.1 as i64 - 1);
        let Some(c) = s.texel(i, j) else {
            return Expect::Skipped(false);
        };
        if seen.is_some_and(|p| p != c) {
            return Expect::Skipped(false);
        }
        seen = Some(c);
    }
    seen.map_or(Expect::Skipped(false), Expect::Shows)
}

fn near(p: [u8; 4], c: [u8; 3], tol: u8) -> bool {
    (0..3).all(|i| p[i].abs_diff(c[i]) <= tol)
}

/// Whether pixel `p` is what `want` predicts: the card's colour (within 2 steps), or for
/// the room, none of the three pattern colours (within 8).
fn matches(p: [u8; 4], want: Seen) -> bool {
    match want {
        Seen::Card(c) => near(p, COLOURS[c], 2),
        Seen::Room => !COLOURS[1..].iter().any(|&c| near(p, c, 8)),
    }
}

/// What one prediction made of an image.
struct Checked {
    /// Pixels showing the predicted card colour, per colour.
    per: [usize; 4],
    /// Pixels predicted to show the room that show no pattern colour.
    room: usize,
    /// Pixels that differ from the prediction: (x, y, predicted, found).
    wrong: Vec<(u32, u32, Seen, [u8; 4])>,
    /// Skipped at the screen's rim, and near a texel boundary or pattern edge.
    skipped: (usize, usize),
}

/// Checks the image against a prediction.
fn check(img: &image::RgbaImage, s: &Scene, flip: (bool, bool)) -> Checked {
    let (w, h) = img.dimensions();
    let (mut per, mut room, mut wrong, mut skipped) = ([0usize; 4], 0, Vec::new(), (0, 0));
    for y in 0..h {
        for x in 0..w {
            match expect(s, (x, y), (w, h), flip.0, flip.1) {
                Expect::OffScreen => {}
                Expect::Skipped(true) => skipped.0 += 1,
                Expect::Skipped(false) => skipped.1 += 1,
                Expect::Shows(want) => {
                    let p = img.get_pixel(x, y).0;
                    if !matches(p, want) {
                        wrong.push((x, y, want, p));
                    } else if let Seen::Card(c) = want {
                        per[c] += 1;
                    } else {
                        room += 1;
                    }
                }
            }
        }
    }
    Checked {
        per,
        room,
        wrong,
        skipped,
    }
}

/// The centroid of the monitor's pixels within 2 steps of `c` (the image's colours; the
/// card itself, also in the main view, is left out with everything off the screen).
fn centroid(img: &image::RgbaImage, s: &Scene, c: [u8; 3]) -> Option<(f32, f32)> {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    let (w, h) = img.dimensions();
    for (x, y, p) in img.enumerate_pixels() {
        let on_screen = !matches!(expect(s, (x, y), (w, h), false, false), Expect::OffScreen);
        if on_screen && near(p.0, c, 2) {
            (sx, sy, n) = (sx + x as f32, sy + y as f32, n + 1);
        }
    }
    (n > 0).then(|| (sx / n as f32, sy / n as f32))
}

#[test]
fn the_monitor_shows_the_test_card_where_and_the_way_round_the_geometry_says() {
    let bin = env!("CARGO_BIN_EXE_render_to_texture");
    let dir = common::out_dir("monitor_orientation");
    let (w, h) = (1280u32, 720u32);
    let scene = Scene::new(w, h);
    let (ws, hs) = (w.to_string(), h.to_string());
    for backend in ["vulkan", "soft"] {
        let out = dir.join(format!("card_{backend}.png"));
        let args = [
            "--test-card",
            "--width",
            &ws,
            "--height",
            &hs,
            "--msaa",
            "1",
        ];
        let img = common::render_on(bin, &args, backend, &out);
        let Checked {
            per,
            room,
            wrong,
            skipped,
        } = check(&img, &scene, (false, false));
        let mirrored = check(&img, &scene, (true, false)).wrong;
        let upside_down = check(&img, &scene, (false, true)).wrong;
        println!(
            "{backend}: monitor pixels as predicted: card {per:?} ({}), room {room}; {} wrong; skipped {} at the screen's rim, {} near a texel boundary or pattern edge; a mirrored prediction gets {} wrong, an upside-down one {}",
            NAMES.join(" "),
            wrong.len(),
            skipped.0,
            skipped.1,
            mirrored.len(),
            upside_down.len()
        );
        assert!(
            wrong.is_empty(),
            "{backend}: {} monitor pixels differ from the prediction, e.g. {:?} ({})",
            wrong.len(),
            &wrong[..wrong.len().min(5)],
            out.display()
        );
        for (c, &n) in per.iter().enumerate() {
            assert!(
                n >= 200,
                "{backend}: only {n} {} pixels on the monitor",
                NAMES[c]
            );
        }
        assert!(
            room >= 10_000,
            "{backend}: only {room} room pixels on the monitor"
        );
        // The on-purpose failures: each wrong prediction must miss many pixels.
        assert!(
            mirrored.len() > 1000,
            "{backend}: a mirrored prediction fails only {} pixels",
            mirrored.len()
        );
        assert!(
            upside_down.len() > 1000,
            "{backend}: an upside-down prediction fails only {} pixels",
            upside_down.len()
        );
        // The orientation read off the image alone: the L's bar left of the green square
        // and above the L's foot, on the monitor as on the card.
        let c = |i: usize| centroid(&img, &scene, COLOURS[i]).unwrap();
        let (red, blue, green) = (c(1), c(2), c(3));
        println!("{backend}: centroids red {red:?}, blue {blue:?}, green {green:?}");
        assert!(
            red.0 < green.0 && red.1 < blue.1 && green.1 < blue.1,
            "{backend}: the L reads wrong way round: red {red:?}, blue {blue:?}, green {green:?}"
        );
    }
}
