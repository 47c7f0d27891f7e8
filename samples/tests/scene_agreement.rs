//! Agreement of the scene samples on both backends: each sample renders the same frame
//! on lavapipe (`--backend vulkan --device llvmpipe`) and on the software reference
//! (`--backend soft`), at 1x and 4x, with `--coverage-alpha` so the alpha channel holds
//! each pixel's covered share (cleared to 0, shaded fragments write 1; resolved 4x alpha
//! is the covered-sample count / 4). The test reports per run:
//! - coverage mismatches: pixels whose covered share differs (must be 0);
//! - the maximum per-channel colour difference over the pixels whose coverage agrees
//!   (all of them, background included);
//! - the fraction of the covered pixels (alpha above 0) that are exactly equal, and
//!   apart from it the same for the background (alpha 0), so that a large background
//!   cannot hide a differing model (CesiumMan covers about 3,400 of 57,600 pixels);
//! - the FLIP mean (`nv-flip`) over the whole image.
//!
//! Every sample agrees exactly: no pixel differs, FLIP 0. Measured on AMD Zen 4 (the
//! CI machine) and under QEMU's emulated x86 CPU, whose `rsqrtps` differs, with Mesa
//! 22.3.6 llvmpipe (LLVM 15, AVX2 + FMA). That holds on every CPU family because the
//! reference's sRGB store uses the host's own `rsqrtps` (`reference::cpu`); a host without
//! one counts the colour checks as skipped. On failure the two images and the FLIP
//! error map are written next to the test's output and named in the message.

#![forbid(unsafe_code)]

mod common;

use std::path::Path;

use common::load_rgba as load;

/// What one comparison measured.
#[derive(Debug)]
struct Agreement {
    coverage_mismatches: usize,
    covered: usize,
    max_diff: u8,
    /// Exactly equal covered pixels over covered pixels (1 when none is covered).
    exact_fraction: f64,
    /// Background pixels, and how many of them are exactly equal.
    background: usize,
    background_exact: usize,
    flip_mean: f32,
}

fn compare(vk: &Path, soft: &Path, flip_out: &Path) -> Agreement {
    let (w, h, a) = load(vk);
    let (w2, h2, b) = load(soft);
    assert_eq!((w, h), (w2, h2), "image sizes differ");
    // Background pixels (alpha 0: the clear colour) count for colour too, apart.
    let c = common::PixelCounts::of(&a, &b);
    let error = common::flip_error(w, h, &b, &a);
    let flip_mean = nv_flip::FlipPool::from_image(&error).mean();
    let map = error.apply_color_lut(&nv_flip::magma_lut());
    image::RgbImage::from_raw(w, h, map.to_vec())
        .expect("flip map size")
        .save(flip_out)
        .expect("write flip map");
    Agreement {
        coverage_mismatches: c.coverage_mismatches,
        covered: c.covered,
        max_diff: c.max_diff,
        exact_fraction: c.exact_fraction(),
        background: c.background,
        background_exact: c.background_exact,
        flip_mean,
    }
}

/// Pinned bounds for one sample at one sample count: exact colour (the covered pixels
/// rounded down from what was measured). Before the reference's sRGB store used the
/// host's `rsqrtps` (a threshold table measured on another CPU), up to 1% of pixels were
/// one step off here.
struct Bound {
    max_diff: u8,
    min_exact: f64,
    max_flip: f32,
    min_covered: usize,
}

fn check(test: &str, sample: &str, bin: &str, extra: &[&str], msaa: &str, bound: Bound) {
    // Named after the test, so two tests of one sample never share files.
    let dir = common::out_dir(&format!("scene_agreement_{test}"));
    let vk = dir.join("vulkan.png");
    let soft = dir.join("soft.png");
    let flip = dir.join("flip.png");
    let size = [
        "--width",
        "320",
        "--height",
        "180",
        "--msaa",
        msaa,
        "--coverage-alpha",
    ];
    let run = |backend: &str, out: &Path| {
        let mut args: Vec<&str> = size.to_vec();
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out.to_str().unwrap(), "--backend", backend]);
        if backend == "vulkan" {
            args.extend_from_slice(&["--device", "llvmpipe", "--validation"]);
        }
        let (code, stdout, stderr) = common::run(bin, &args);
        assert_eq!(code, 0, "{sample} --backend {backend}: {stdout}{stderr}");
        if backend == "vulkan" {
            assert!(
                stdout
                    .trim_end()
                    .ends_with("validation: 0 errors, 0 warnings"),
                "{stdout}"
            );
        }
    };
    run("vulkan", &vk);
    run("soft", &soft);
    let a = compare(&vk, &soft, &flip);
    println!(
        "agreement {sample} {msaa}x: coverage mismatches {} of {} covered pixels, max channel diff {}, \
         exact {:.4} of covered pixels, background {} of {} exact, FLIP mean {:.6}",
        a.coverage_mismatches,
        a.covered,
        a.max_diff,
        a.exact_fraction,
        a.background_exact,
        a.background,
        a.flip_mean
    );
    let files = format!(
        "(images: {}, {}; FLIP map: {})",
        vk.display(),
        soft.display(),
        flip.display()
    );
    assert_eq!(
        a.coverage_mismatches, 0,
        "{sample} {msaa}x: coverage differs {files}"
    );
    assert!(
        a.covered >= bound.min_covered,
        "{sample} {msaa}x: only {} pixels covered {files}",
        a.covered
    );
    if reference::cpu::HostRsqrt::detect().is_none() {
        common::skip(
            &format!("scene agreement colour, {sample} {msaa}x"),
            "this host has no rsqrtps: the reference's sRGB store is Mesa's square-root branch, unverified",
        );
        return;
    }
    assert!(
        a.max_diff <= bound.max_diff,
        "{sample} {msaa}x: max diff {} > {} {files}",
        a.max_diff,
        bound.max_diff
    );
    assert_eq!(
        a.background_exact, a.background,
        "{sample} {msaa}x: background pixels differ {files}"
    );
    assert!(
        a.exact_fraction >= bound.min_exact,
        "{sample} {msaa}x: exact {} < {} {files}",
        a.exact_fraction,
        bound.min_exact
    );
    assert!(
        a.flip_mean <= bound.max_flip,
        "{sample} {msaa}x: FLIP {} > {} {files}",
        a.flip_mean,
        bound.max_flip
    );
}

const CESIUM: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../shared/fixtures/gltf/CesiumMan/glTF-Binary/CesiumMan.glb"
);

/// One test per sample and sample count, with the bounds pinned for it.
macro_rules! agreement_test {
    ($test:ident, $sample:literal, [$($arg:expr),*], $msaa:literal,
     max_diff $d:literal, min_exact $e:literal, max_flip $f:literal, min_covered $c:literal) => {
        #[test]
        fn $test() {
            let bound = Bound { max_diff: $d, min_exact: $e, max_flip: $f, min_covered: $c };
            let bin = env!(concat!("CARGO_BIN_EXE_", $sample));
            check(stringify!($test), $sample, bin, &[$($arg),*], $msaa, bound);
        }
    };
}

agreement_test!(gltf_viewer_agrees_1x, "gltf_viewer", ["--model", CESIUM], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 3000);
agreement_test!(gltf_viewer_agrees_4x, "gltf_viewer", ["--model", CESIUM], "4",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 3000);
agreement_test!(normal_mapping_agrees_1x, "normal_mapping", [], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 28000);
agreement_test!(normal_mapping_agrees_4x, "normal_mapping", [], "4",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 28000);
agreement_test!(normal_mapping_without_maps_agrees_1x, "normal_mapping", ["--no-normal-map"], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 28000);
agreement_test!(msaa_agrees_1x, "msaa", [], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 30000);
agreement_test!(msaa_agrees_4x, "msaa", [], "4",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 30000);
agreement_test!(render_to_texture_agrees_1x, "render_to_texture", [], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 40000);
agreement_test!(render_to_texture_agrees_4x, "render_to_texture", [], "4",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 40000);
agreement_test!(skybox_agrees_1x, "skybox", [], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 57600);
agreement_test!(skybox_agrees_4x, "skybox", [], "4",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 57600);
// The sky alone (NEAREST cube lookups, no Phong): bit for bit.
agreement_test!(skybox_sky_only_agrees_1x, "skybox", ["--no-objects"], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 57600);
agreement_test!(skybox_sky_only_agrees_4x, "skybox", ["--no-objects"], "4",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 57600);
// Shadow maps: D16 depth with depth bias, comparison sampling (lavapipe's PCF
// arithmetic in `reference::shadow`).
agreement_test!(shadow_mapping_agrees_1x, "shadow_mapping", [], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 34000);
agreement_test!(shadow_mapping_agrees_4x, "shadow_mapping", [], "4",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 34000);
agreement_test!(shadow_mapping_nearest_directional_agrees_1x, "shadow_mapping",
    ["--light", "directional", "--filter", "nearest", "--pcf", "5"], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 34000);
agreement_test!(shadow_mapping_no_bias_agrees_1x, "shadow_mapping", ["--no-bias"], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 34000);
// A dynamic environment map: six capture passes (clockwise fronts), NEAREST lookups
// along the reflected view vector.
agreement_test!(cubemap_reflection_agrees_1x, "cubemap_reflection", [], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 50000);
agreement_test!(cubemap_reflection_agrees_4x, "cubemap_reflection", [], "4",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 50000);
agreement_test!(cubemap_reflection_six_walls_agrees_1x, "cubemap_reflection", ["--six-walls"], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 57600);
// The showcase: every pass above in one graph.
agreement_test!(showcase_agrees_1x, "showcase", [], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 57600);
agreement_test!(showcase_agrees_4x, "showcase", [], "4",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 57600);
// A point light's cube shadow map: six face passes, NEAREST cube comparisons.
agreement_test!(shadow_omni_agrees_1x, "shadow_omni", [], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 57600);
agreement_test!(shadow_omni_agrees_4x, "shadow_omni", [], "4",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 57600);

#[test]
fn the_comparison_reports_one_coverage_and_one_colour_difference() {
    let dir = common::out_dir("scene_agreement_checker");
    let mut a = image::RgbaImage::from_pixel(16, 8, image::Rgba([10, 20, 30, 0]));
    for x in 4..12 {
        a.put_pixel(x, 4, image::Rgba([200, 100, 50, 255]));
    }
    let mut b = a.clone();
    b.put_pixel(4, 4, image::Rgba([10, 20, 30, 0])); // one pixel less covered
    b.put_pixel(7, 4, image::Rgba([200, 101, 50, 255])); // one step in green
    let (pa, pb) = (dir.join("a.png"), dir.join("b.png"));
    a.save(&pa).unwrap();
    b.save(&pb).unwrap();
    let r = compare(&pa, &pb, &dir.join("flip.png"));
    assert_eq!(r.coverage_mismatches, 1);
    assert_eq!(r.covered, 7);
    assert_eq!(r.max_diff, 1);
    // 7 covered pixels agree in coverage, one of them a step off; the 120 background
    // pixels all agree.
    assert!(
        (r.exact_fraction - 6.0 / 7.0).abs() < 1e-12,
        "{}",
        r.exact_fraction
    );
    assert_eq!((r.background, r.background_exact), (120, 120));
    assert!(r.flip_mean > 0.0);
    // A background step is counted apart from the covered pixels.
    let mut c = a.clone();
    c.put_pixel(0, 0, image::Rgba([11, 20, 30, 0]));
    let pc = dir.join("c.png");
    c.save(&pc).unwrap();
    let r = compare(&pa, &pc, &dir.join("flip_bg.png"));
    assert_eq!(
        (r.exact_fraction, r.background, r.background_exact),
        (1.0, 120, 119)
    );
    let same = compare(&pa, &pa, &dir.join("flip_same.png"));
    assert_eq!(
        (same.coverage_mismatches, same.max_diff, same.exact_fraction),
        (0, 0, 1.0)
    );
    assert_eq!(same.flip_mean, 0.0);
}
// Mirror balls (NEAREST cube and sphere-map lookups of reflected vectors) over the sky:
// bit for bit at 1x and 4x (the 4x resolve's sRGB store included).
agreement_test!(sphere_mapping_agrees_1x, "sphere_mapping", [], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 57600);
agreement_test!(sphere_mapping_agrees_4x, "sphere_mapping", [], "4",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 57600);
// LINEAR sphere-map filtering: sRGB texels decoded, then fused lerps, then the store.
agreement_test!(sphere_mapping_linear_agrees_1x, "sphere_mapping", ["--linear"], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 57600);
agreement_test!(sphere_mapping_linear_agrees_4x, "sphere_mapping", ["--linear"], "4",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 57600);
agreement_test!(sphere_mapping_yaw_agrees_1x, "sphere_mapping", ["--yaw", "90"], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 57600);
// Light maps: the baked half samples an RGBA8 UNORM atlas bilinearly (no mips), the
// dynamic half a shadow map; split mode, then the whole view baked.
agreement_test!(lightmap_agrees_1x, "lightmap", ["--no-cache"], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 55600);
agreement_test!(lightmap_agrees_4x, "lightmap", ["--no-cache"], "4",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 55700);
agreement_test!(lightmap_baked_agrees_1x, "lightmap", ["--no-cache", "--mode", "baked"], "1",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 55600);
agreement_test!(lightmap_baked_agrees_4x, "lightmap", ["--no-cache", "--mode", "baked"], "4",
    max_diff 0, min_exact 1.0, max_flip 0.0, min_covered 55700);
