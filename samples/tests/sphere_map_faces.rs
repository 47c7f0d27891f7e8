//! `sphere_mapping --six-colours`: the sky, the cube map and the sphere map all show six
//! flat faces (+X red, -X cyan, +Y green, -Y magenta, +Z blue, -Z yellow), and every pixel
//! of both mirror balls, and of the sky behind them, must show the face the geometry
//! predicts. The prediction is ray casting written here from the scene's numbers: the
//! camera's ray, its intersection with the ball (centre, radius) and the normal there,
//! the reflected ray r.
//!
//! - The cube-mapped ball shows the face r points at (its major axis).
//! - The sphere map is a picture of a mirror ball taken along the view of the camera it
//!   was made for (rotation V0, eye from world): its point that reflects that camera's
//!   eye ray into the eye-space direction e shows the world along V0^T e. The lookup
//!   uses the reflection in the current camera's eye space, e = V r. So the ball shows
//!   the face of V0^T V r: for the view the map was made for, r itself (a true mirror);
//!   after `--yaw 90` with the map kept, the reflection turns with the camera.
//! - The sky shows the face the view ray points at.
//!
//! Skipped and counted: pixels near the balls' silhouettes (n . v < 0.15, where the
//! 96-segment mesh departs from the sphere), directions within 1.7 degrees of a face
//! boundary (second-largest component over 0.97 of the largest), and sphere-ball pixels
//! whose face changes within one map texel of the lookup point (near the map's rim).
//! The written map (`--write-map`) is checked texel by texel as an upright picture of a
//! mirror ball. Wrong predictions must fail: a sphere map mirrored left to right, a cube
//! map with +X and -X swapped, and (after the camera turns) a sphere map that would
//! follow the camera.

#![forbid(unsafe_code)]

mod common;

use engine::glam::Vec3;
use techniques::sky::SIX_COLOURS;

const NAMES: [&str; 6] = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"];
// The scene's numbers (src/bin/sphere_mapping.rs).
const CENTER: Vec3 = Vec3::new(0.0, 0.1, 0.0);
const RADIUS: f32 = 0.7;
const OFFSET: f32 = 0.85;
const DISTANCE: f32 = 3.4;
const PITCH: f32 = -0.05;
const FOV_DEG: f32 = 50.0;
const MAP_SIZE: u32 = 512;

/// The face `d` points at, if no other face is within the margin (the second-largest
/// component under 0.97 of the largest: 1.7 degrees from an edge or more).
fn face(d: Vec3) -> Option<usize> {
    let a = d.abs();
    let mut v = [a.x, a.y, a.z];
    let axis = (0..3).max_by(|&i, &j| v[i].total_cmp(&v[j]))?;
    let m = v[axis];
    v[axis] = 0.0;
    if v.iter().any(|&x| x > 0.97 * m) {
        return None;
    }
    Some(2 * axis + (d[axis] < 0.0) as usize)
}

/// The camera orbiting `CENTER` at `yaw` (radians): eye and its basis (right, up, back:
/// the rows of the view rotation, eye from world).
struct Camera {
    eye: Vec3,
    right: Vec3,
    up: Vec3,
    back: Vec3,
}

impl Camera {
    fn orbit(yaw: f32) -> Camera {
        let dir = Vec3::new(
            PITCH.cos() * yaw.sin(),
            PITCH.sin(),
            PITCH.cos() * yaw.cos(),
        );
        let eye = CENTER + dir * DISTANCE;
        let fwd = (CENTER - eye).normalize();
        let right = fwd.cross(Vec3::Y).normalize();
        Camera {
            eye,
            right,
            up: right.cross(fwd),
            back: -fwd,
        }
    }

    /// World to eye space.
    fn to_eye(&self, w: Vec3) -> Vec3 {
        Vec3::new(w.dot(self.right), w.dot(self.up), w.dot(self.back))
    }

    /// Eye space to world.
    fn to_world(&self, e: Vec3) -> Vec3 {
        self.right * e.x + self.up * e.y + self.back * e.z
    }

    /// The ray through pixel (x, y)'s centre of a `w` x `h` image (first row at the top).
    fn ray(&self, x: u32, y: u32, w: u32, h: u32) -> Vec3 {
        let t = (FOV_DEG.to_radians() * 0.5).tan();
        let nx = ((x as f32 + 0.5) / w as f32 * 2.0 - 1.0) * t * w as f32 / h as f32;
        let ny = (1.0 - (y as f32 + 0.5) / h as f32 * 2.0) * t;
        (-self.back + self.right * nx + self.up * ny).normalize()
    }
}

/// The eye-space direction the mirror-ball picture's point `p` (disc coordinates: x
/// right, y up, the ball's outline the unit circle) reflects the viewer's ray (0, 0, -1)
/// into; off the ball, the rim's direction straight away from the viewer.
fn disc_reflection(p: (f32, f32)) -> Vec3 {
    let r2 = p.0 * p.0 + p.1 * p.1;
    if r2 >= 1.0 {
        return Vec3::NEG_Z;
    }
    let n = Vec3::new(p.0, p.1, (1.0 - r2).sqrt());
    Vec3::NEG_Z + 2.0 * n.z * n
}

/// The face the sphere map made for `map_cam` shows for the eye-space reflection `e`, if
/// it is the same across one map texel around the lookup point (`mirror`: the map
/// mirrored left to right, an on-purpose failure).
fn sphere_map_face(map_cam: &Camera, e: Vec3, mirror: bool) -> Option<usize> {
    // The picture's point whose normal reflects (0, 0, -1) into e: the half vector.
    let h = (e + Vec3::Z).normalize_or_zero();
    let texel = 2.0 / MAP_SIZE as f32;
    let sx = if mirror { -1.0 } else { 1.0 };
    let shows = |p: (f32, f32)| face(map_cam.to_world(disc_reflection((sx * p.0, p.1))));
    let f = face(map_cam.to_world(Vec3::new(sx * e.x, e.y, e.z)))?;
    let around = [(texel, 0.0), (-texel, 0.0), (0.0, texel), (0.0, -texel)];
    around
        .iter()
        .all(|&(dx, dy)| shows((h.x + dx, h.y + dy)) == Some(f))
        .then_some(f)
}

/// Where the camera ray `d` first meets a ball of `centre`: (point, unit normal).
fn hit_ball(eye: Vec3, d: Vec3, centre: Vec3) -> Option<(f32, Vec3)> {
    let oc = eye - centre;
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - RADIUS * RADIUS);
    if disc <= 0.0 {
        return None;
    }
    let k = -b - disc.sqrt();
    Some((k, (eye + d * k - centre) / RADIUS))
}

/// Which of the six colours `p` is (within 2 steps per channel).
fn shows(p: [u8; 4], f: usize) -> bool {
    (0..3).all(|i| p[i].abs_diff(SIX_COLOURS[f][i]) <= 2)
}

#[derive(Default, Debug)]
struct Counts {
    /// Pixels showing the predicted face: sky, cube ball, sphere ball.
    ok: [usize; 3],
    /// Per face, over both balls.
    per_face: [usize; 6],
    wrong: Vec<(u32, u32, &'static str, &'static str, [u8; 4])>,
    skipped_silhouette: usize,
    skipped_edge: usize,
    skipped_map_texel: usize,
    /// Wrong pixels of the on-purpose failures: the sphere map mirrored, the cube map's
    /// +X and -X swapped, a sphere map that follows the camera.
    mirrored_map: usize,
    swapped_cube: usize,
    following_map: usize,
}

fn check(img: &image::RgbaImage, yaw: f32, map_yaw: f32) -> Counts {
    let (w, h) = img.dimensions();
    let cam = Camera::orbit(yaw);
    let map_cam = Camera::orbit(map_yaw);
    let right = Vec3::Y.cross(cam.eye - CENTER).normalize();
    let balls = [CENTER - right * OFFSET, CENTER + right * OFFSET];
    let mut c = Counts::default();
    for y in 0..h {
        for x in 0..w {
            let d = cam.ray(x, y, w, h);
            let px = img.get_pixel(x, y).0;
            let hits = balls.map(|b| hit_ball(cam.eye, d, b));
            let nearest = (0..2)
                .filter_map(|i| hits[i].map(|(k, n)| (i, k, n)))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let Some((ball, _, n)) = nearest else {
                match face(d) {
                    Some(f) if shows(px, f) => c.ok[0] += 1,
                    Some(f) => c.wrong.push((x, y, "sky", NAMES[f], px)),
                    None => c.skipped_edge += 1,
                }
                continue;
            };
            if n.dot(-d) < 0.15 {
                c.skipped_silhouette += 1;
                continue;
            }
            let r = d - 2.0 * d.dot(n) * n;
            let e = cam.to_eye(r);
            let (want, alt) = if ball == 0 {
                let Some(f) = face(r) else {
                    c.skipped_edge += 1;
                    continue;
                };
                let swapped = match f {
                    0 => 1,
                    1 => 0,
                    f => f,
                };
                (f, [Some(swapped), None])
            } else {
                let Some(f) = face(map_cam.to_world(e)) else {
                    c.skipped_edge += 1;
                    continue;
                };
                if sphere_map_face(&map_cam, e, false) != Some(f) {
                    c.skipped_map_texel += 1;
                    continue;
                }
                (f, [sphere_map_face(&map_cam, e, true), face(r)])
            };
            if shows(px, want) {
                c.ok[1 + ball] += 1;
                c.per_face[want] += 1;
            } else {
                let what = ["cube ball", "sphere ball"][ball];
                c.wrong.push((x, y, what, NAMES[want], px));
            }
            let fails = |f: Option<usize>| f.is_some_and(|f| !shows(px, f)) as usize;
            if ball == 0 {
                c.swapped_cube += fails(alt[0]);
            } else {
                c.mirrored_map += fails(alt[0]);
                c.following_map += fails(alt[1]);
            }
        }
    }
    c
}

/// Checks the written map texel by texel as the upright picture of a mirror ball seen
/// along the view of `map_cam`: texel (i, j)'s centre is the disc point
/// (2u - 1, 1 - 2v), first row at the top. Returns (as predicted, wrong, skipped near an
/// edge or the rim, wrong for a map mirrored left to right).
fn check_map(map: &image::RgbaImage, map_cam: &Camera) -> (usize, usize, usize, usize) {
    let n = map.width();
    let (mut ok, mut wrong, mut skipped, mut mirrored) = (0, 0, 0, 0);
    for (i, j, p) in map.enumerate_pixels() {
        let u = (i as f32 + 0.5) / n as f32;
        let v = (j as f32 + 0.5) / n as f32;
        let q = (2.0 * u - 1.0, 1.0 - 2.0 * v);
        let r = (q.0 * q.0 + q.1 * q.1).sqrt();
        if (0.97..1.03).contains(&r) {
            skipped += 1;
            continue;
        }
        let (Some(f), Some(m)) = (
            face(map_cam.to_world(disc_reflection(q))),
            face(map_cam.to_world(disc_reflection((-q.0, q.1)))),
        ) else {
            skipped += 1;
            continue;
        };
        if shows(p.0, f) {
            ok += 1;
        } else {
            wrong += 1;
        }
        mirrored += !shows(p.0, m) as usize;
    }
    (ok, wrong, skipped, mirrored)
}

#[test]
fn both_mirror_balls_and_the_sky_show_the_faces_the_geometry_predicts() {
    let bin = env!("CARGO_BIN_EXE_sphere_mapping");
    let dir = common::out_dir("sphere_map_faces");
    let (w, h) = (640u32, 360u32);
    let (ws, hs, ms) = (w.to_string(), h.to_string(), MAP_SIZE.to_string());
    // (yaw, map yaw) in degrees: the view the map is made for, the camera turned with
    // the map kept, and the map remade for the turned camera.
    for (yaw, map_yaw) in [(0.0f32, 0.0f32), (90.0, 0.0), (90.0, 90.0)] {
        for backend in ["vulkan", "soft"] {
            let tag = format!("{backend}_yaw{yaw}_map{map_yaw}");
            let out = dir.join(format!("{tag}.png"));
            let map_out = dir.join(format!("{tag}_map.png"));
            let (ys, ms_yaw) = (yaw.to_string(), map_yaw.to_string());
            let mut args = vec![
                "--six-colours",
                "--face-size",
                "16",
                "--map-size",
                &ms,
                "--yaw",
                &ys,
                "--map-yaw",
                &ms_yaw,
                "--width",
                &ws,
                "--height",
                &hs,
                "--msaa",
                "1",
            ];
            args.extend_from_slice(&["--write-map", map_out.to_str().unwrap()]);
            let img = common::render_on(bin, &args, backend, &out);
            let c = check(&img, yaw.to_radians(), map_yaw.to_radians());
            println!(
                "{tag}: as predicted: sky {}, cube ball {}, sphere ball {} (per face over both balls {:?}, {}); {} wrong; skipped: {} silhouette, {} face edge, {} map texel; on-purpose failures: mirrored sphere map {} wrong, cube map with +X/-X swapped {} wrong, sphere map following the camera {} wrong",
                c.ok[0],
                c.ok[1],
                c.ok[2],
                c.per_face,
                NAMES.join(" "),
                c.wrong.len(),
                c.skipped_silhouette,
                c.skipped_edge,
                c.skipped_map_texel,
                c.mirrored_map,
                c.swapped_cube,
                c.following_map
            );
            assert!(
                c.wrong.is_empty(),
                "{tag}: {} pixels show another face, e.g. {:?} ({})",
                c.wrong.len(),
                &c.wrong[..c.wrong.len().min(5)],
                out.display()
            );
            assert!(c.ok[0] > 100_000, "{tag}: only {} sky pixels", c.ok[0]);
            for ball in [1, 2] {
                assert!(
                    c.ok[ball] > 10_000,
                    "{tag}: only {} ball pixels",
                    c.ok[ball]
                );
            }
            // Every face is seen in the balls (the one behind them, -Z or -X, the least).
            for (f, &n) in c.per_face.iter().enumerate() {
                assert!(n >= 200, "{tag}: only {n} ball pixels show {}", NAMES[f]);
            }
            assert!(
                c.mirrored_map > 2000,
                "{tag}: a mirrored sphere map fails only {}",
                c.mirrored_map
            );
            assert!(
                c.swapped_cube > 2000,
                "{tag}: a cube map with +X/-X swapped fails only {}",
                c.swapped_cube
            );
            // A map that followed the camera is the right answer only when the camera
            // has not turned away from the map's view.
            if yaw == map_yaw {
                assert_eq!(c.following_map, 0, "{tag}");
            } else {
                assert!(
                    c.following_map > 5000,
                    "{tag}: a camera-following sphere map fails only {}",
                    c.following_map
                );
            }

            let map = image::open(&map_out).unwrap().to_rgba8();
            assert_eq!(map.dimensions(), (MAP_SIZE, MAP_SIZE));
            let (ok, wrong, skipped, mirrored) =
                check_map(&map, &Camera::orbit(map_yaw.to_radians()));
            println!(
                "{tag}: the map as an upright mirror-ball picture: {ok} texels as predicted, {wrong} wrong, {skipped} skipped (rim or face edge); mirrored: {mirrored} wrong"
            );
            assert_eq!(wrong, 0, "{tag}: {}", map_out.display());
            assert!(ok > 150_000 && mirrored > 30_000, "{tag}: {ok} {mirrored}");
        }
    }
}
