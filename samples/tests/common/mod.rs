//! Helpers shared by the sample command-line tests: run a real binary, scratch folders.
#![allow(dead_code)] // each test file uses a different subset

use std::path::PathBuf;
use std::process::Command;

/// A scratch folder `name` under the target's test directory.
pub fn out_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `bin` with `args` and extra environment variables; returns (status, stdout, stderr).
pub fn run_env(bin: &str, args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let mut cmd = Command::new(bin);
    cmd.args(args).env("XDG_RUNTIME_DIR", "/tmp");
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().expect("run sample");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs `bin` with `args`; returns (status, stdout, stderr).
pub fn run(bin: &str, args: &[&str]) -> (i32, String, String) {
    run_env(bin, args, &[])
}

/// Loads an RGBA8 PNG: (width, height, bytes).
pub fn load_rgba(path: &std::path::Path) -> (u32, u32, Vec<u8>) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba8();
    (img.width(), img.height(), img.into_raw())
}

/// Per-pixel counts of a frame (`test`) against another (`reference`), both RGBA8 of
/// the same size, whose alpha holds each pixel's covered share (`--coverage-alpha`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PixelCounts {
    /// Pixels whose alpha differs.
    pub coverage_mismatches: usize,
    /// The largest colour-channel difference where the alpha agrees.
    pub max_diff: u8,
    /// Covered pixels (alpha above 0, agreeing), and how many are exactly equal.
    pub covered: usize,
    /// Of `covered`, exactly equal.
    pub covered_exact: usize,
    /// Background pixels (alpha 0, agreeing), and how many are exactly equal.
    pub background: usize,
    /// Of `background`, exactly equal.
    pub background_exact: usize,
}

impl PixelCounts {
    /// Counts `test` against `reference`.
    pub fn of(test: &[u8], reference: &[u8]) -> Self {
        let mut c = Self::default();
        for (pa, pb) in test.chunks_exact(4).zip(reference.chunks_exact(4)) {
            if pa[3] != pb[3] {
                c.coverage_mismatches += 1;
                continue;
            }
            let d = (0..3).map(|i| pa[i].abs_diff(pb[i])).max().unwrap_or(0);
            c.max_diff = c.max_diff.max(d);
            let exact = (d == 0) as usize;
            if pa[3] != 0 {
                c.covered += 1;
                c.covered_exact += exact;
            } else {
                c.background += 1;
                c.background_exact += exact;
            }
        }
        c
    }

    /// Exactly equal covered pixels over covered pixels (1 when none is covered).
    pub fn exact_fraction(&self) -> f64 {
        self.covered_exact as f64 / self.covered.max(1) as f64
    }
}

/// The FLIP error image (`nv-flip`) of `test` against `reference`, both `w` x `h` RGBA8
/// (alpha ignored).
pub fn flip_error(w: u32, h: u32, reference: &[u8], test: &[u8]) -> nv_flip::FlipImageFloat {
    let rgb = |p: &[u8]| {
        p.chunks_exact(4)
            .flat_map(|q| [q[0], q[1], q[2]])
            .collect::<Vec<u8>>()
    };
    let r = nv_flip::FlipImageRgb8::with_data(w, h, &rgb(reference));
    let t = nv_flip::FlipImageRgb8::with_data(w, h, &rgb(test));
    nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE)
}

/// Records a skipped check with [`probekit::skip::skip`] (a line on stderr and one in
/// the file `ENGINE_SKIP_LOG` names, which `scripts/test.sh` counts); a skip that cannot
/// be logged fails the test.
pub fn skip(check: &str, reason: &str) {
    if let Err(e) = probekit::skip::skip(check, reason) {
        panic!("{e}");
    }
}

/// The lists of the frame loop's `objects: created by kind: ...; after frame 3: ...;
/// live at the end: L` line, as (all created, created after frame 3): `(kind, count)` in
/// the printed order, empty for `none`.
pub type KindList = Vec<(String, u64)>;

/// Parses the `objects:` line of `stdout` (see [`KindList`]); panics if there is none.
pub fn objects_line(stdout: &str) -> (KindList, KindList) {
    let line = stdout
        .lines()
        .find(|l| l.starts_with("objects: "))
        .unwrap_or_else(|| panic!("no objects line: {stdout}"));
    let parts: Vec<&str> = line.split("; ").collect();
    assert_eq!(parts.len(), 3, "{line}");
    let list = |part: &str, prefix: &str| -> KindList {
        let rest = part
            .strip_prefix(prefix)
            .unwrap_or_else(|| panic!("{part:?} should start with {prefix:?}"));
        if rest == "none" {
            return Vec::new();
        }
        rest.split(", ")
            .map(|item| {
                let (kind, n) = item.rsplit_once(' ').unwrap_or_else(|| panic!("{item}"));
                (
                    kind.to_owned(),
                    n.parse().unwrap_or_else(|_| panic!("{item}")),
                )
            })
            .collect()
    };
    assert!(parts[2].starts_with("live at the end: "), "{line}");
    (
        list(parts[0], "objects: created by kind: "),
        list(parts[1], "after frame 3: "),
    )
}

/// A pinhole camera as a ray generator (right-handed, +Y up, vertical field of view): the
/// geometric predictions' camera, written apart from the samples' view code.
pub struct Camera {
    /// Eye position.
    pub eye: engine::glam::Vec3,
    fwd: engine::glam::Vec3,
    right: engine::glam::Vec3,
    up: engine::glam::Vec3,
    tan_half: f32,
    aspect: f32,
}

impl Camera {
    /// Looks from `eye` at `target`, `fov_y_deg` vertical field of view.
    pub fn look_at(
        eye: engine::glam::Vec3,
        target: engine::glam::Vec3,
        fov_y_deg: f32,
        aspect: f32,
    ) -> Camera {
        let fwd = (target - eye).normalize();
        let right = fwd.cross(engine::glam::Vec3::Y).normalize();
        Camera {
            eye,
            fwd,
            right,
            up: right.cross(fwd),
            tan_half: (fov_y_deg.to_radians() * 0.5).tan(),
            aspect,
        }
    }

    /// The ray through the point (`px`, `py`) of a `w` x `h` picture (pixels, y down:
    /// the picture's first row is the top of the view).
    pub fn ray(&self, px: f32, py: f32, w: f32, h: f32) -> engine::glam::Vec3 {
        let x = (px / w * 2.0 - 1.0) * self.tan_half * self.aspect;
        let y = (1.0 - py / h * 2.0) * self.tan_half;
        (self.fwd + self.right * x + self.up * y).normalize()
    }
}

/// Runs sample `bin` with `args` on `backend` (`vulkan`: on llvmpipe with validation)
/// writing `out`; asserts exit 0 and, on Vulkan, `validation: 0 errors, 0 warnings`
/// last; returns the picture.
pub fn render_on(
    bin: &str,
    args: &[&str],
    backend: &str,
    out: &std::path::Path,
) -> image::RgbaImage {
    let mut args = args.to_vec();
    args.extend_from_slice(&["--out", out.to_str().unwrap(), "--backend", backend]);
    if backend == "vulkan" {
        args.extend_from_slice(&["--device", "llvmpipe", "--validation"]);
    }
    let (code, stdout, stderr) = run(bin, &args);
    assert_eq!(code, 0, "{stdout}{stderr}");
    if backend == "vulkan" {
        assert_eq!(
            stdout.trim_end().lines().last(),
            Some("validation: 0 errors, 0 warnings"),
            "{stdout}"
        );
    }
    image::open(out).unwrap().to_rgba8()
}
