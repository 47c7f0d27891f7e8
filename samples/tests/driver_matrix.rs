//! Every sample on every driver setup made available (`engine::drivers`: lavapipe 22.3.6,
//! lavapipe 25.0.7, SwiftShader), under both validation layers, against the software
//! reference: one small frame per sample and driver, at 1x. Each Vulkan run must end with
//! `validation: 0 errors, 0 warnings` under the system layer (1.3.239) and under the
//! newer one chromium ships. Each frame is compared with the reference's frame of the
//! same sample. Scene samples write their covered share into alpha (`--coverage-alpha`).
//! The measures are:
//! - coverage mismatches: pixels whose alpha differs;
//! - the largest colour difference where coverage agrees;
//! - the fraction of covered pixels that are exactly equal;
//! - the FLIP mean.
//!
//! The test prints the table and checks each driver against
//! `samples/tests/driver_matrix.tsv`. That file holds the bounds measured on the CI
//! machine, and what each bound says about the driver:
//! - lavapipe 22 must be exact (the product's promise);
//! - lavapipe 25 must stay what it was measured to be;
//! - SwiftShader must differ no more than measured.
//!
//! A driver setup could not get is a skipped check, counted by `scripts/test.sh`. The
//! count of drivers used is printed.

#![forbid(unsafe_code)]

mod common;

use engine::drivers::{self, Driver, Drivers, Layer};
use reference::cpu::RsqrtSignature;
use std::path::{Path, PathBuf};

const W: &str = "160";
const H: &str = "90";

/// What a sample's frame is compared with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Against {
    /// The same frame on the software reference (`--backend soft`).
    Reference,
    /// lavapipe 22's frame: the sample's Vulkan picture sets the driver's rasterisation
    /// beside the textbook algorithm's, and its soft picture is the algorithm's alone,
    /// so there is no reference frame of the same picture.
    Lavapipe22,
}

/// The samples, with what each needs to draw the same frame on both backends: (binary,
/// extra arguments, writes coverage into alpha, compared with).
fn samples() -> Vec<(&'static str, Vec<&'static str>, bool, Against)> {
    let cesium = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/fixtures/gltf/CesiumMan/glTF-Binary/CesiumMan.glb"
    );
    use Against::{Lavapipe22 as L22, Reference as R};
    vec![
        ("triangle", vec![], false, R),
        ("lines", vec![], false, L22),
        ("polygon_fill", vec![], false, L22),
        ("antialiasing", vec![], false, L22),
        ("shadow_mapping", vec![], true, R),
        ("shadow_omni", vec![], true, R),
        ("skybox", vec![], true, R),
        ("normal_mapping", vec![], true, R),
        ("cubemap_reflection", vec![], true, R),
        ("sphere_mapping", vec![], true, R),
        ("render_to_texture", vec![], true, R),
        ("msaa", vec![], true, R),
        ("lightmap", vec!["--no-cache"], true, R),
        ("gltf_viewer", vec!["--model", cesium], true, R),
        ("showcase", vec![], true, R),
    ]
}

/// Each run of the matrix: (binary, label, arguments, compared with). Scene samples run
/// at 1x (label: the sample) and at 4x (`<sample> 4x`), writing coverage into alpha.
fn cases() -> Vec<(&'static str, String, Vec<&'static str>, Against)> {
    let mut cases = Vec::new();
    for (sample, extra, coverage, against) in samples() {
        if !coverage {
            cases.push((sample, sample.to_string(), extra, against));
            continue;
        }
        for msaa in ["1", "4"] {
            let mut args = extra.clone();
            args.extend_from_slice(&["--frames", "1", "--msaa", msaa, "--coverage-alpha"]);
            let label = match msaa {
                "1" => sample.to_string(),
                _ => format!("{sample} 4x"),
            };
            cases.push((sample, label, args, against));
        }
    }
    cases
}

fn bin(sample: &str) -> PathBuf {
    // Integration tests see only this package's binaries through CARGO_BIN_EXE_<name>;
    // they all sit in one folder.
    Path::new(env!("CARGO_BIN_EXE_showcase")).with_file_name(sample)
}

/// What one frame measured against the reference's.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Measure {
    coverage_mismatches: usize,
    max_diff: u8,
    exact_fraction: f64,
    flip_mean: f32,
}

/// Compares the two frames. Pictures of panels side by side lose a panel the driver
/// cannot draw (SwiftShader has no smooth lines): then their common top-left region is
/// compared, and the sizes returned.
fn measure(device: &Path, reference: &Path) -> (Measure, Option<String>) {
    let (wa, ha, a) = common::load_rgba(device);
    let (wb, hb, b) = common::load_rgba(reference);
    let (w, h) = (wa.min(wb), ha.min(hb));
    let crop = |p: &[u8], pw: u32| -> Vec<u8> {
        (0..h as usize)
            .flat_map(|y| {
                let row = y * pw as usize * 4;
                p[row..row + w as usize * 4].iter().copied()
            })
            .collect()
    };
    let sizes = ((wa, ha) != (wb, hb)).then(|| format!("{wa}x{ha} against {wb}x{hb}"));
    let (a, b) = (crop(&a, wa), crop(&b, wb));
    let c = common::PixelCounts::of(&a, &b);
    let error = common::flip_error(w, h, &b, &a);
    let m = Measure {
        coverage_mismatches: c.coverage_mismatches,
        max_diff: c.max_diff,
        exact_fraction: c.exact_fraction(),
        flip_mean: nv_flip::FlipPool::from_image(&error).mean(),
    };
    (m, sizes)
}

/// One line of `driver_matrix.tsv`: the bounds one driver's frame of one sample keeps.
#[derive(Debug, Clone, Copy)]
struct Bound {
    coverage_mismatches: usize,
    max_diff: u8,
    min_exact: f64,
    max_flip: f32,
}

/// The `rsqrtps` signature of the CPU family the bounds were measured on.
fn recorded_signature() -> RsqrtSignature {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/driver_matrix.tsv");
    std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .find_map(|l| l.strip_prefix("rsqrtps\t"))
        .and_then(RsqrtSignature::parse)
        .expect("driver_matrix.tsv: no `rsqrtps<TAB>rsqrtps(1.0)=0x... fnv64=...` line")
}

/// Drivers whose bounds hold on every CPU: exact agreement with the reference.
const EXACT_EVERYWHERE: [&str; 2] = ["lavapipe-22", "lavapipe-25"];

fn bounds() -> Vec<(String, String, Bound)> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/driver_matrix.tsv");
    let text = std::fs::read_to_string(&path).unwrap();
    text.lines()
        .enumerate()
        .filter(|(_, l)| {
            !l.trim().is_empty()
                && !l.starts_with('#')
                && !l.starts_with("cpu\t")
                && !l.starts_with("rsqrtps\t")
        })
        .map(|(i, l)| {
            let f: Vec<&str> = l.split('\t').collect();
            assert_eq!(f.len(), 6, "driver_matrix.tsv line {}: {l:?}", i + 1);
            let num = |s: &str| -> f64 {
                s.parse()
                    .unwrap_or_else(|_| panic!("driver_matrix.tsv line {}: {s:?}", i + 1))
            };
            let bound = Bound {
                coverage_mismatches: num(f[2]) as usize,
                max_diff: num(f[3]) as u8,
                min_exact: num(f[4]),
                max_flip: num(f[5]) as f32,
            };
            (f[0].to_string(), f[1].to_string(), bound)
        })
        .collect()
}

/// Runs `sample` with `args` (plus `env`) into `out`; returns stdout, after checking the
/// exit status and, on Vulkan, the validation line.
fn render(sample: &str, args: &[&str], env: &[(String, String)], out: &Path, vk: bool) -> String {
    let mut all: Vec<&str> = vec!["--width", W, "--height", H];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", out.to_str().unwrap()]);
    if vk {
        all.extend_from_slice(&["--backend", "vulkan", "--validation"]);
    } else {
        all.extend_from_slice(&["--backend", "soft"]);
    }
    let env: Vec<(&str, &str)> = env.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
    let (code, stdout, stderr) = common::run_env(bin(sample).to_str().unwrap(), &all, &env);
    assert_eq!(code, 0, "{sample} {all:?} {env:?}: {stdout}{stderr}");
    if vk {
        assert!(
            stdout
                .trim_end()
                .ends_with("validation: 0 errors, 0 warnings"),
            "{sample} {env:?}: {stdout}{stderr}"
        );
    }
    stdout
}

#[test]
fn every_sample_renders_validation_clean_on_every_driver_within_its_measured_bounds() {
    let list = match Drivers::locate() {
        Ok(Some(list)) => list,
        Ok(None) => {
            for name in drivers::NAMES {
                common::skip(
                    &format!("driver matrix on {name}"),
                    "no driver list: scripts/setup.sh writes .cache/drivers/drivers.tsv",
                );
            }
            return;
        }
        Err(e) => panic!("{e}"),
    };
    let layers: Vec<Layer> = drivers::layers(&list)
        .unwrap()
        .into_iter()
        .filter(|l| {
            if !l.available {
                common::skip(&format!("driver matrix under {}", l.name), &l.note);
            }
            l.available
        })
        .collect();
    let mut used: Vec<&Driver> = Vec::new();
    for name in drivers::NAMES {
        match list.available(name) {
            Ok(d) => used.push(d),
            Err(e) => common::skip(&format!("driver matrix on {name}"), &e.to_string()),
        }
    }
    let bounds = bounds();
    let same_cpu = RsqrtSignature::host() == Some(recorded_signature());
    let dir = common::out_dir("driver_matrix");
    let mut table = vec![format!(
        "{:<20} {:<12} {:>9} {:>8} {:>9} {:>9}",
        "sample", "driver", "coverage", "max", "exact", "FLIP"
    )];
    let mut failures = Vec::new();
    for (sample, label, args, against) in cases() {
        let reference = match against {
            Against::Reference => {
                let path = dir.join(format!("{label}-reference.png"));
                render(sample, &args, &[], &path, false);
                path
            }
            Against::Lavapipe22 => {
                if !used.iter().any(|d| d.name == "lavapipe-22") {
                    common::skip(
                        &format!("driver matrix: {label}"),
                        "compared with lavapipe-22's frame, which this machine lacks",
                    );
                    continue;
                }
                dir.join(format!("{label}-lavapipe-22.png"))
            }
        };
        // The frame compared with is drawn first (lavapipe-22 leads `used`).
        for driver in &used {
            let out = dir.join(format!("{label}-{}.png", driver.name));
            let mut first = None;
            // Under each layer (the system's when setup listed none).
            let runs: Vec<Vec<(String, String)>> = if layers.is_empty() {
                vec![Vec::new()]
            } else {
                layers.iter().map(Layer::env).collect()
            };
            for layer_env in runs {
                let mut env = driver.env(std::env::var("LD_LIBRARY_PATH").ok().as_deref());
                env.extend(layer_env);
                let stdout = render(sample, &args, &env, &out, true);
                assert!(
                    stdout.contains(&format!(", {})", driver.name)),
                    "{sample} on {}: the device line should name the driver: {stdout}",
                    driver.name
                );
                let m = measure(&out, &reference);
                // The layer changes nothing drawn.
                assert!(
                    first.as_ref().is_none_or(|f| f == &m),
                    "{label} {}: {m:?}",
                    driver.name
                );
                first = Some(m);
            }
            let (m, sizes) = first.expect("one run at least");
            if against == Against::Lavapipe22 && driver.name == "lavapipe-22" {
                table.push(format!(
                    "{:<20} {:<12} (compared with)",
                    sample, driver.name
                ));
                continue;
            }
            table.push(format!(
                "{:<20} {:<12} {:>9} {:>8} {:>9.4} {:>9.5}{}",
                label,
                driver.name,
                m.coverage_mismatches,
                m.max_diff,
                m.exact_fraction,
                m.flip_mean,
                sizes.map_or(String::new(), |s| format!("  (common region of {s})"))
            ));
            let bound = bounds
                .iter()
                .find(|(d, s, _)| d == &driver.name && s == &label)
                .map(|b| b.2);
            if !same_cpu && !EXACT_EVERYWHERE.contains(&driver.name.as_str()) {
                common::skip(
                    &format!("driver matrix bounds: {label} on {}", driver.name),
                    "measured on another rsqrtps family (samples/tests/driver_matrix.tsv)",
                );
                continue;
            }
            match bound {
                None => failures.push(format!(
                    "{label} on {}: no line in driver_matrix.tsv; measured {m:?}",
                    driver.name
                )),
                Some(b) => {
                    let ok = m.coverage_mismatches <= b.coverage_mismatches
                        && m.max_diff <= b.max_diff
                        && m.exact_fraction >= b.min_exact
                        && m.flip_mean <= b.max_flip;
                    if !ok {
                        failures.push(format!(
                            "{label} on {}: measured {m:?}, bound {b:?} ({} against {})",
                            driver.name,
                            out.display(),
                            reference.display()
                        ));
                    }
                }
            }
        }
    }
    table.push(format!(
        "driver matrix: {} drivers ({}), {} validation layers ({})",
        used.len(),
        used.iter()
            .map(|d| format!("{} {}", d.name, d.version))
            .collect::<Vec<_>>()
            .join(", "),
        layers.len().max(1),
        layers
            .iter()
            .map(|l| format!("{} {}", l.name, l.version))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    let text = table.join("\n");
    println!("{text}");
    // scripts/test.sh prints it after the tests (cargo hides a passing test's output).
    std::fs::write(dir.join("table.txt"), format!("{text}\n")).unwrap();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The bounds file holds both lavapipes to exact agreement for every sample (lavapipe 22
/// where a reference frame exists; lavapipe 25 against it otherwise), and has a
/// SwiftShader line for every sample.
#[test]
fn the_bounds_hold_both_lavapipes_to_exact_agreement_for_every_sample() {
    let bounds = bounds();
    let line = |driver: &str, sample: &str| {
        bounds
            .iter()
            .find(|(d, s, _)| d == driver && s == sample)
            .map(|b| b.2)
    };
    for (_, sample, _, against) in cases() {
        let sample = sample.as_str();
        for driver in EXACT_EVERYWHERE {
            if against == Against::Lavapipe22 && driver == "lavapipe-22" {
                assert!(
                    line(driver, sample).is_none(),
                    "{sample}: compared with itself"
                );
                continue;
            }
            let b = line(driver, sample).unwrap_or_else(|| panic!("no {driver} line for {sample}"));
            assert_eq!(
                (b.coverage_mismatches, b.max_diff, b.min_exact, b.max_flip),
                (0, 0, 1.0, 0.0),
                "{driver} {sample}"
            );
        }
        assert!(line("swiftshader", sample).is_some(), "{sample}");
    }
    assert_eq!(recorded_signature().one, 0x3f7f_f800);
}

/// The comparison sees a coverage mismatch, a colour difference and a size difference.
#[test]
fn the_comparison_reports_coverage_colour_and_size_differences() {
    let dir = common::out_dir("driver_matrix_check");
    let (a, b, c) = (dir.join("a.png"), dir.join("b.png"), dir.join("c.png"));
    let mut img = image::RgbaImage::from_pixel(4, 2, image::Rgba([10, 20, 30, 255]));
    img.save(&a).unwrap();
    img.put_pixel(0, 0, image::Rgba([10, 20, 30, 0])); // coverage differs
    img.put_pixel(1, 0, image::Rgba([10, 27, 30, 255])); // colour differs by 7
    img.save(&b).unwrap();
    let (m, sizes) = measure(&b, &a);
    assert_eq!((m.coverage_mismatches, m.max_diff, sizes), (1, 7, None));
    // 7 covered pixels agree in coverage, 6 of them exactly.
    assert!((m.exact_fraction - 6.0 / 7.0).abs() < 1e-12, "{m:?}");
    assert!(m.flip_mean > 0.0);
    image::RgbaImage::from_pixel(3, 2, image::Rgba([10, 20, 30, 255]))
        .save(&c)
        .unwrap();
    let (m, sizes) = measure(&c, &a);
    assert_eq!(sizes.as_deref(), Some("3x2 against 4x2"));
    assert_eq!(
        (m.coverage_mismatches, m.max_diff, m.exact_fraction),
        (0, 0, 1.0)
    );
}
