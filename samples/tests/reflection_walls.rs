//! `cubemap_reflection --six-walls`: a perfect mirror sphere (radius 0.5) at the centre of
//! a room whose six walls (3 from the centre) have six flat unlit colours, seen from
//! (0, 0, 2.2) with a 60-degree field of view. For each pixel the test casts the camera
//! ray, intersects the sphere, reflects the view vector about the sphere's normal there
//! and asks which wall the reflected ray hits from the centre (where the cube map was
//! captured): its major axis. That wall's colour must be the pixel's, on both backends.
//! Pixels whose reflected ray is near a wall's edge (second-largest component over 0.85
//! of the largest) or near the sphere's silhouette (n·v < 0.15, where the 64-segment
//! tessellation departs from the sphere) are skipped and counted.

#![forbid(unsafe_code)]

mod common;

use engine::glam::Vec3;

const WALLS: [[u8; 3]; 6] = [
    [255, 0, 0],
    [0, 255, 0],
    [0, 0, 255],
    [255, 255, 0],
    [255, 0, 255],
    [0, 255, 255],
];
const NAMES: [&str; 6] = ["+x", "-x", "+y", "-y", "+z", "-z"];

fn major(d: Vec3) -> Option<usize> {
    let a = d.abs();
    let mut v = [a.x, a.y, a.z];
    let axis = (0..3).max_by(|&i, &j| v[i].total_cmp(&v[j]))?;
    let m = v[axis];
    v[axis] = 0.0;
    if v.iter().any(|&x| x > 0.85 * m) {
        return None;
    }
    Some(2 * axis + (d[axis] < 0.0) as usize)
}

#[test]
fn a_mirror_sphere_reflects_each_wall_where_the_geometry_says() {
    let bin = env!("CARGO_BIN_EXE_cubemap_reflection");
    let dir = common::out_dir("reflection_walls");
    let size = 257u32;
    let s = size.to_string();
    let eye = Vec3::new(0.0, 0.0, 2.2);
    let t = 30f32.to_radians().tan();
    for backend in ["vulkan", "soft"] {
        let out = dir.join(format!("walls_{backend}.png"));
        let mut args = vec!["--six-walls", "--width", &s, "--height", &s, "--msaa", "1"];
        args.extend_from_slice(&["--out", out.to_str().unwrap(), "--backend", backend]);
        if backend == "vulkan" {
            args.extend_from_slice(&["--device", "llvmpipe", "--validation"]);
        }
        let (code, stdout, stderr) = common::run(bin, &args);
        assert_eq!(code, 0, "{stdout}{stderr}");
        let img = image::open(&out).unwrap().to_rgba8();
        let (mut per_wall, mut wrong, mut skipped) = ([0usize; 6], Vec::new(), 0);
        // The same check against a mirrored prediction (x flipped, the classic cube-map
        // bug) must fail: it counts how many pixels that prediction gets wrong.
        let mut mirrored_wrong = 0;
        for y in 0..size {
            for x in 0..size {
                let nx = (x as f32 + 0.5) / size as f32 * 2.0 - 1.0;
                let ny = (y as f32 + 0.5) / size as f32 * 2.0 - 1.0;
                let d = Vec3::new(nx * t, -ny * t, -1.0).normalize();
                // |eye + k d| = 0.5
                let b = eye.dot(d);
                let disc = b * b - (eye.length_squared() - 0.25);
                if disc <= 0.0 {
                    continue;
                }
                let p = eye + d * (-b - disc.sqrt());
                let n = p / 0.5;
                let v = -d;
                if n.dot(v) < 0.15 {
                    skipped += 1;
                    continue;
                }
                let r = -v + 2.0 * n.dot(v) * n;
                let Some(wall) = major(r) else {
                    skipped += 1;
                    continue;
                };
                let px = img.get_pixel(x, y).0;
                let shows = |w: usize| (0..3).all(|c| px[c].abs_diff(WALLS[w][c]) <= 2);
                if let Some(m) = major(Vec3::new(-r.x, r.y, r.z)) {
                    mirrored_wrong += !shows(m) as usize;
                }
                if shows(wall) {
                    per_wall[wall] += 1;
                } else {
                    wrong.push((x, y, NAMES[wall], px));
                }
            }
        }
        println!("{backend}: pixels showing the predicted wall {per_wall:?} (+x -x +y -y +z -z), {} wrong, {skipped} skipped; a mirrored prediction gets {mirrored_wrong} wrong", wrong.len());
        assert!(
            wrong.is_empty(),
            "{backend}: {} pixels show another colour, e.g. {:?} ({})",
            wrong.len(),
            &wrong[..wrong.len().min(5)],
            out.display()
        );
        assert!(
            mirrored_wrong > 1000,
            "{backend}: a mirrored prediction fails only {mirrored_wrong} pixels"
        );
        for (w, &n) in per_wall.iter().enumerate() {
            assert!(
                n >= 20,
                "{backend}: only {n} pixels reflect wall {}",
                NAMES[w]
            );
        }
    }
}
