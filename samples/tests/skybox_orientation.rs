//! The classic cube-map bug is a mirrored or rotated face, which looks almost right. This
//! test renders the `skybox` sample with six flat faces of six colours
//! (`techniques::sky::six_colour_faces`) on both backends (`--backend vulkan --device
//! llvmpipe` and `--backend soft`), looking along each of the six axes and along
//! directions between two faces, and checks which face each of five pixels shows: the
//! centre (the view direction) and the middle of each image edge (a 120-degree view, so
//! the edges reach the neighbouring faces: right, left, up and down of the camera).

#![forbid(unsafe_code)]

mod common;

use engine::glam::Vec3;
use techniques::sky::SIX_COLOURS;

/// The face a direction's major axis selects (ties do not occur here).
fn face_of(d: Vec3) -> usize {
    let a = d.abs();
    if a.x >= a.y && a.x >= a.z {
        (d.x < 0.0) as usize
    } else if a.y >= a.z {
        2 + (d.y < 0.0) as usize
    } else {
        4 + (d.z < 0.0) as usize
    }
}

const NAMES: [&str; 6] = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"];

/// Which of the six colours `p` is (within 2 steps per channel), if any.
fn which(p: &[u8]) -> Option<usize> {
    SIX_COLOURS
        .iter()
        .position(|c| (0..3).all(|i| c[i].abs_diff(p[i]) <= 2))
}

#[test]
fn each_view_direction_shows_its_face() {
    let bin = env!("CARGO_BIN_EXE_skybox");
    let dir = common::out_dir("skybox_orientation");
    let size = 33u32; // odd: the centre pixel's centre is exactly the view direction
    let looks: [(&str, Vec3); 9] = [
        ("1,0,0", Vec3::X),
        ("-1,0,0", Vec3::NEG_X),
        ("0,1,0", Vec3::Y),
        ("0,-1,0", Vec3::NEG_Y),
        ("0,0,1", Vec3::Z),
        ("0,0,-1", Vec3::NEG_Z),
        // Between two faces.
        ("1,0,-0.8", Vec3::new(1.0, 0.0, -0.8)),
        ("0.8,0,-1", Vec3::new(0.8, 0.0, -1.0)),
        ("0.3,1.1,1", Vec3::new(0.3, 1.1, 1.0)),
    ];
    let mut checked = 0;
    for backend in ["vulkan", "soft"] {
        for (i, (arg, look)) in looks.iter().enumerate() {
            let out = dir.join(format!("{backend}_{i}.png"));
            let s = size.to_string();
            let mut args = vec![
                "--six-colours",
                "--face-size",
                "8",
                "--msaa",
                "1",
                "--fov",
                "120",
                "--width",
                &s,
                "--height",
                &s,
                "--look",
                arg,
                "--backend",
                backend,
                "--out",
                out.to_str().unwrap(),
            ];
            if backend == "vulkan" {
                args.extend_from_slice(&["--device", "llvmpipe", "--validation"]);
            }
            let (code, stdout, stderr) = common::run(bin, &args);
            assert_eq!(code, 0, "{stdout}{stderr}");
            if backend == "vulkan" {
                assert!(
                    stdout.contains("validation: 0 errors, 0 warnings"),
                    "{stdout}"
                );
            }
            let img = image::open(&out).unwrap().to_rgba8();
            // The camera basis the sample builds (glam's look_at_rh: right = forward x up).
            let fwd = look.normalize();
            let up = if fwd.cross(Vec3::Y).length() < 1e-4 {
                Vec3::Z * -fwd.y.signum()
            } else {
                Vec3::Y
            };
            let right = fwd.cross(up).normalize();
            let cam_up = right.cross(fwd);
            let t = 3f32.sqrt(); // tan(60 degrees): the edges of a 120-degree view
            let c = size / 2;
            let probes = [
                ("centre", (c, c), fwd),
                ("right edge", (size - 1, c), fwd + right * t),
                ("left edge", (0, c), fwd - right * t),
                ("top edge", (c, 0), fwd + cam_up * t),
                ("bottom edge", (c, size - 1), fwd - cam_up * t),
            ];
            for (what, (x, y), d) in probes {
                let want = face_of(d);
                let got = which(&img.get_pixel(x, y).0);
                assert_eq!(
                    got,
                    Some(want),
                    "{backend}, looking along {arg}: the {what} pixel shows {:?}, want {} ({})",
                    got.map(|f| NAMES[f]),
                    NAMES[want],
                    out.display()
                );
                checked += 1;
            }
        }
    }
    println!("skybox orientation: {checked} pixels on the expected faces");
}
