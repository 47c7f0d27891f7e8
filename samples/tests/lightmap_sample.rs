//! The `lightmap` sample: baked and dynamic lighting of the same static courtyard agree
//! away from shadow edges, the split image is exactly the baked left half and the dynamic
//! right half, a second run loads the light map from the cache, and bad light-map options
//! are usage errors. The measured numbers are printed (`--nocapture`).

#![forbid(unsafe_code)]

mod common;

use std::path::Path;

const BIN: &str = env!("CARGO_BIN_EXE_lightmap");

fn rgba(path: &Path) -> image::RgbaImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba8()
}

/// Runs the sample with `args`, `--out dir/name.png`; returns the image and stdout.
fn render(dir: &Path, name: &str, args: &[&str]) -> (image::RgbaImage, String) {
    let out = dir.join(format!("{name}.png"));
    let mut all = args.to_vec();
    all.extend_from_slice(&["--out", out.to_str().unwrap()]);
    let (code, stdout, stderr) = common::run(BIN, &all);
    assert_eq!(code, 0, "lightmap {all:?}: {stdout}{stderr}");
    (rgba(&out), stdout)
}

/// The largest channel difference of two pixels.
fn diff(a: &image::Rgba<u8>, b: &image::Rgba<u8>) -> u8 {
    (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap()
}

/// How much darker `a` is than `b` in its darkest channel (0 when not darker).
fn darker(a: &image::Rgba<u8>, b: &image::Rgba<u8>) -> u8 {
    (0..3).map(|c| b[c].saturating_sub(a[c])).max().unwrap()
}

/// Baked (`--mode baked`) against dynamic (`--mode dynamic`) lighting of the same view.
///
/// Where they may differ, and why:
/// - shadow edges: the bake casts one hard ray per light-map texel (a texel is 1/32 unit,
///   about 1.2 pixels here) and filters bilinearly; the dynamic half compares against a
///   2048² D16 shadow map with 3 x 3 PCF and a depth bias. The edges are found from the
///   dynamic half itself: a pixel is shadowed where the dynamic render is darker than the
///   same render without its shadow map (`--no-shadows`), and pixels within `EDGE`
///   pixels of a change between shadowed and unshadowed are left out;
/// - lit surfaces: the light map holds the light at texel centres, interpolated
///   bilinearly, against light evaluated per pixel (the spot cone's smooth edge and the
///   inverse-square falloff are curved, so interpolation errs by a little); the light map
///   is stored as RGBA8 `light / max`, so the light is quantised to `max / 510`; the
///   dynamic half adds the specular term of roughness 1 (0.002 x (n.h)², which the bake
///   leaves out). All three are below a few steps of the sRGB output.
#[test]
fn baked_and_dynamic_lighting_agree_away_from_shadow_edges() {
    const EDGE: i64 = 2;
    const DYNAMIC_SHADOW: u8 = 1;
    const BAKED_SHADOW: u8 = 4;
    let dir = common::out_dir("lightmap_baked_vs_dynamic");
    let size = [
        "--width",
        "480",
        "--height",
        "270",
        "--msaa",
        "1",
        "--backend",
        "soft",
        "--no-cache",
    ];
    let run = |name: &str, extra: &[&str]| {
        let mut args = size.to_vec();
        args.extend_from_slice(extra);
        render(&dir, name, &args).0
    };
    let baked = run("baked", &["--mode", "baked"]);
    let dynamic = run("dynamic", &["--mode", "dynamic"]);
    let unshadowed = run("unshadowed", &["--mode", "dynamic", "--no-shadows"]);
    let (w, h) = baked.dimensions();
    // Per pixel: shadowed in the dynamic render, shadowed in the baked one.
    let shadowed = |x: i64, y: i64| {
        let (x, y) = (
            x.clamp(0, w as i64 - 1) as u32,
            y.clamp(0, h as i64 - 1) as u32,
        );
        let u = unshadowed.get_pixel(x, y);
        (
            darker(dynamic.get_pixel(x, y), u) > DYNAMIC_SHADOW,
            darker(baked.get_pixel(x, y), u) > BAKED_SHADOW,
        )
    };
    let mut compared = 0usize;
    let mut excluded = 0usize;
    let mut sum = 0u64;
    let mut max = 0u8;
    let mut histogram = [0usize; 256];
    let (mut lit_max, mut shadow_max) = (0u8, 0u8);
    let mut all_max = 0u8;
    let mut all_sum = 0u64;
    // Differences x 16, shadow edges (left out) in blue: written for a look.
    let mut map = image::RgbaImage::new(w, h);
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let d = diff(
                baked.get_pixel(x as u32, y as u32),
                dynamic.get_pixel(x as u32, y as u32),
            );
            all_max = all_max.max(d);
            all_sum += d as u64;
            let s = shadowed(x, y);
            let edge =
                (-EDGE..=EDGE).any(|dy| (-EDGE..=EDGE).any(|dx| shadowed(x + dx, y + dy) != s));
            let v = (d as u32 * 16).min(255) as u8;
            map.put_pixel(
                x as u32,
                y as u32,
                image::Rgba([v, v, if edge { 128 } else { v }, 255]),
            );
            if edge {
                excluded += 1;
                continue;
            }
            compared += 1;
            sum += d as u64;
            max = max.max(d);
            histogram[d as usize] += 1;
            if s.0 {
                shadow_max = shadow_max.max(d);
            } else {
                lit_max = lit_max.max(d);
            }
        }
    }
    map.save(dir.join("difference.png")).unwrap();
    let mean = sum as f64 / compared as f64;
    let within = |t: usize| histogram[..=t].iter().sum::<usize>() as f64 / compared as f64;
    println!(
        "baked vs dynamic: {compared} pixels compared, {excluded} within {EDGE} px of a shadow edge left out; \
         max diff {max} (lit {lit_max}, shadowed {shadow_max}), mean {mean:.4}, \
         <= 1: {:.4}, <= 2: {:.4}, <= 4: {:.4}; over all pixels max {all_max}, mean {:.4}",
        within(1),
        within(2),
        within(4),
        all_sum as f64 / (w * h) as f64
    );
    // Pinned to what was measured: 125,941 of 129,600 pixels compared, max 3 (lit 3,
    // shadowed 0), mean 0.5561, 98.44% within 1 step.
    let files = format!("(images and difference map in {})", dir.display());
    assert!(
        compared >= 125_000,
        "only {compared} pixels compared {files}"
    );
    assert!(max <= 3, "max diff {max} > 3 {files}");
    assert_eq!(shadow_max, 0, "shadowed pixels differ {files}");
    assert!(mean <= 0.56, "mean diff {mean} > 0.56 {files}");
    assert!(within(1) >= 0.984, "{} within 1 step {files}", within(1));
}

/// The split image's columns left of the middle are the baked render's and the others
/// the dynamic render's, exactly: on lavapipe (two scissor rectangles in one pass, see
/// `Frame::split_column` in the sample for the 4x samples that stray over the left edge
/// of a scissor rectangle) and on the reference (two renders stitched), at 1x and 4x.
#[test]
fn split_is_the_baked_left_and_the_dynamic_right_half() {
    let dir = common::out_dir("lightmap_split");
    for (backend, msaa) in [
        ("vulkan", "1"),
        ("vulkan", "4"),
        ("soft", "1"),
        ("soft", "4"),
    ] {
        let mut args = vec![
            "--width",
            "320",
            "--height",
            "180",
            "--msaa",
            msaa,
            "--no-cache",
            "--backend",
            backend,
            // The split's labels are drawn over it; this compares its halves.
            "--no-labels",
        ];
        if backend == "vulkan" {
            args.extend_from_slice(&["--device", "llvmpipe"]);
        }
        let run = |mode: &str| {
            let mut a = args.clone();
            a.extend_from_slice(&["--mode", mode]);
            render(&dir, &format!("{backend}_{msaa}x_{mode}"), &a).0
        };
        let (split, baked, dynamic) = (run("split"), run("baked"), run("dynamic"));
        let (w, h) = split.dimensions();
        let mut differ = [0usize; 2];
        for y in 0..h {
            for x in 0..w {
                let (half, want) = if x < w / 2 {
                    (0, baked.get_pixel(x, y))
                } else {
                    (1, dynamic.get_pixel(x, y))
                };
                differ[half] += (split.get_pixel(x, y) != want) as usize;
            }
        }
        let apart = baked
            .pixels()
            .zip(dynamic.pixels())
            .filter(|(a, b)| a != b)
            .count();
        println!(
            "split {backend} {msaa}x: pixels differing from baked {}, from dynamic {}; baked and dynamic differ in {apart}",
            differ[0], differ[1]
        );
        assert_eq!(
            differ,
            [0, 0],
            "{backend} {msaa}x (images in {})",
            dir.display()
        );
        assert!(
            apart > 1000,
            "{backend} {msaa}x: baked and dynamic differ in only {apart} pixels"
        );
    }
}

/// The first run bakes and writes the cache, the second with the same inputs loads it and
/// draws the same image; another texel density is another key; `--no-cache` neither
/// reads nor writes, and without `--cache-dir` the cache lives under `$XDG_CACHE_HOME`.
#[test]
fn a_second_run_loads_the_light_map_from_the_cache() {
    let dir = common::out_dir("lightmap_cache");
    let cache = dir.join("cache");
    let xdg = dir.join("xdg");
    for d in [&cache, &xdg] {
        let _ = std::fs::remove_dir_all(d);
    }
    let files = |d: &Path| -> Vec<String> {
        std::fs::read_dir(d).map_or(vec![], |r| {
            r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
    };
    let cache_arg = cache.to_str().unwrap();
    let base = [
        "--width",
        "160",
        "--height",
        "90",
        "--backend",
        "soft",
        "--msaa",
        "1",
    ];
    fn with<'a>(base: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        [base, extra].concat()
    }
    let (first, out1) = render(&dir, "first", &with(&base, &["--cache-dir", cache_arg]));
    println!("first run: {}", out1.trim_end());
    assert!(
        out1.contains(", baked in ") && out1.contains("written to the cache"),
        "{out1}"
    );
    assert_eq!(files(&cache).len(), 1, "{:?}", files(&cache));
    let (second, out2) = render(&dir, "second", &with(&base, &["--cache-dir", cache_arg]));
    println!("second run: {}", out2.trim_end());
    assert!(out2.contains("loaded from the cache in"), "{out2}");
    assert_eq!(
        first.as_raw(),
        second.as_raw(),
        "the cached map draws another image"
    );

    let (_, out3) = render(
        &dir,
        "denser",
        &with(
            &base,
            &["--cache-dir", cache_arg, "--texels-per-unit", "24"],
        ),
    );
    assert!(out3.contains(", baked in "), "{out3}");
    assert_eq!(files(&cache).len(), 2, "{:?}", files(&cache));

    let xdg_env = [("XDG_CACHE_HOME", xdg.to_str().unwrap())];
    let run = |args: &[&str]| {
        let out = dir.join("xdg.png");
        let mut a = args.to_vec();
        a.extend_from_slice(&["--out", out.to_str().unwrap()]);
        let (code, stdout, stderr) = common::run_env(BIN, &a, &xdg_env);
        assert_eq!(code, 0, "{stdout}{stderr}");
        stdout
    };
    let out4 = run(&with(&base, &["--no-cache"]));
    assert!(out4.contains("(no cache)"), "{out4}");
    assert!(!xdg.exists(), "--no-cache wrote {}", xdg.display());
    let out5 = run(&base);
    let default_dir = xdg.join("vkengine").join("lightmaps");
    assert!(out5.contains(default_dir.to_str().unwrap()), "{out5}");
    assert_eq!(files(&default_dir).len(), 1);
    let out6 = run(&base);
    assert!(out6.contains("loaded from the cache"), "{out6}");
}

/// Light-map options out of range, an atlas too small for the charts, and a cache
/// option with `--no-cache` exit with status 2 and one message.
#[test]
fn bad_light_map_options_are_usage_errors() {
    let dir = common::out_dir("lightmap_bad");
    let out = dir.join("x.png");
    for (args, says) in [
        (vec!["--bake-size", "8"], "bake-size"),
        (vec!["--texels-per-unit", "0"], "texel density"),
        (vec!["--texels-per-unit", "nan"], "texel density"),
        (vec!["--bake-size", "64"], "atlas"),
        (
            vec!["--no-cache", "--cache-dir", "/tmp"],
            "cannot be used with",
        ),
        (vec!["--model", "/does/not/exist.glb"], "exist.glb"),
    ] {
        let mut a = args.clone();
        a.extend_from_slice(&["--backend", "soft", "--out", out.to_str().unwrap()]);
        let (code, stdout, stderr) = common::run(BIN, &a);
        assert_eq!(code, 2, "{args:?}: {stdout}{stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
}
