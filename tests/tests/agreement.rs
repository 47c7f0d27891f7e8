//! lavapipe and the reference rasteriser agree sample for sample on every case family, at
//! 1x and 4x, and on the CesiumMan glTF fixture; every run is validation-clean.
//!
//! Each family draws 5 seeds x 2,000 triangles (10,000 in total) at 150x110 through four
//! passes: coverage counting, flat colour, interpolated colour and depth only. The size is
//! deliberately not a power of two (the viewport scale would make every multiply by it
//! exact and hide FMA-versus-separate rounding rules) nor a multiple of the 64-pixel tile.

use integration::agree::{explain, pin_lavapipe_cpu, Harness, Passes, Report};
use integration::scene::Msaa;
use integration::{cases, compare, gltf_scene, with_validated_context};
use std::path::PathBuf;
use std::sync::Once;

const W: u32 = 150;
const H: u32 = 110;
const SEEDS: u64 = 5;
const PER_SEED: usize = 2000;
/// Largest depth difference accepted, in units in the last place.
const MAX_DEPTH_ULPS: u64 = 4;

/// Pins llvmpipe's CPU features once, before any test creates a Vulkan context.
fn pin() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let setting = pin_lavapipe_cpu();
        eprintln!("lavapipe CPU setting: {setting}");
    });
}

fn check_family(name: &str, msaa: Msaa) {
    pin();
    let label = format!("agreement {name} {}x", msaa.count());
    let failures = with_validated_context(&label, |ctx| {
        let mut harness = Harness::new(ctx);
        let mut report = Report::new(W, H);
        let mut failures = Vec::new();
        for seed in 1..=SEEDS {
            let case =
                cases::generate(name, seed, PER_SEED, W, H).expect("family from cases::list()");
            let mut one = Report::new(W, H);
            harness
                .run(&case, W, H, msaa, Passes::ALL, &mut one)
                .expect("draw");
            if one.coverage.mismatched_pixels() > 0 {
                let culprits = explain(&mut harness, &case, W, H, msaa, &one, 3).expect("explain");
                failures.push(format!(
                    "{name} seed {seed} ({PER_SEED} triangles, {W}x{H}, {}x): {} mismatched pixels; first: {:?}\n  {}",
                    msaa.count(),
                    one.coverage.mismatched_pixels(),
                    one.coverage.first.first(),
                    culprits.iter().map(|c| c.to_string()).collect::<Vec<_>>().join("\n  ")
                ));
            }
            report.merge(&one);
        }
        eprintln!("{label}:\n{}", report.summary());
        assert_eq!(report.triangles, SEEDS as usize * PER_SEED);
        if report.flat.exact_fraction() != 1.0 || report.flat_resolved.exact_fraction() != 1.0 {
            failures.push(format!(
                "{label}: flat colour differs: {} / resolved {}",
                report.flat, report.flat_resolved
            ));
        }
        if report.smooth.max() > 1 || report.smooth_resolved.max() > 1 {
            failures.push(format!(
                "{label}: interpolated colour differs by more than 1/255: {} / resolved {}",
                report.smooth, report.smooth_resolved
            ));
        }
        // Depth is float arithmetic that the reference reproduces operation for operation
        // (measured: 0 ULPs everywhere on this machine); a few ULPs leave room for hosts
        // whose llvmpipe fuses differently, while one-sided writes would be a coverage bug.
        if report.depth.one_written > 0 || report.depth.max_ulps > MAX_DEPTH_ULPS {
            failures.push(format!("{label}: depth differs: {}", report.depth));
        }
        failures
    });
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

macro_rules! family_tests {
    ($($name:ident => $family:literal),* $(,)?) => {
        $(
            mod $name {
                use super::*;
                #[test]
                fn agrees_at_1x() {
                    check_family($family, Msaa::X1);
                }
                #[test]
                fn agrees_at_4x() {
                    check_family($family, Msaa::X4);
                }
            }
        )*
        #[test]
        fn every_family_is_tested() {
            let tested = [$($family),*];
            assert_eq!(cases::list(), tested.to_vec());
        }
    };
}

family_tests! {
    soup => "soup",
    mesh => "mesh",
    fan => "fan",
    sliver => "sliver",
    subpixel => "subpixel",
    clip => "clip",
    huge => "huge",
    degenerate => "degenerate",
    viewport => "viewport",
}

#[test]
fn cases_are_deterministic_and_complete() {
    for name in cases::list() {
        let a = cases::generate(name, 7, 300, 64, 48).expect("known family");
        let b = cases::generate(name, 7, 300, 64, 48).expect("known family");
        assert_eq!(a, b, "{name} is not deterministic");
        assert_eq!(a.triangles.len(), 300, "{name} gave the wrong count");
        assert!(cases::describe(name).is_some());
        let c = cases::generate(name, 8, 300, 64, 48).expect("known family");
        assert_ne!(a, c, "{name} ignores the seed");
    }
    assert!(cases::generate("no-such-family", 1, 10, 64, 64).is_none());
}

#[test]
fn ulps_counts_representable_steps() {
    assert_eq!(compare::ulps(1.0, 1.0), 0);
    assert_eq!(compare::ulps(1.0, f32::from_bits(1.0f32.to_bits() + 3)), 3);
    assert_eq!(compare::ulps(-0.0, 0.0), 0);
    assert_eq!(compare::ulps(f32::from_bits(1), -f32::from_bits(1)), 2);
}

fn fixture_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/fixtures/gltf/CesiumMan")
}

#[test]
fn cesium_man_agrees_at_4x() {
    pin();
    let dir = fixture_dir();
    let files = [
        dir.join("glTF/CesiumMan.gltf"),
        dir.join("glTF-Embedded/CesiumMan.gltf"),
        dir.join("glTF-Binary/CesiumMan.glb"),
    ];
    if !files.iter().all(|f| f.exists()) {
        eprintln!(
            "SKIPPED: glTF fixture not found under {} (the shared fixtures are not checked out)",
            dir.display()
        );
        return;
    }
    let models: Vec<_> = files
        .iter()
        .map(|f| gltf_scene::load(f).unwrap_or_else(|e| panic!("{}: {e:#}", f.display())))
        .collect();
    // The three encodings hold the same mesh.
    for m in &models[1..] {
        assert_eq!(
            m.positions, models[0].positions,
            "{} differs from the .gltf",
            m.name
        );
    }
    let case = models[0].case(256, 256);
    assert!(
        case.triangles.len() > 1000,
        "CesiumMan has {} triangles",
        case.triangles.len()
    );
    let report = with_validated_context("agreement cesium man", |ctx| {
        let mut harness = Harness::new(ctx);
        let mut report = Report::new(256, 256);
        harness
            .run(&case, 256, 256, Msaa::X4, Passes::ALL, &mut report)
            .expect("draw");
        report
    });
    eprintln!("CesiumMan 4x:\n{}", report.summary());
    assert_eq!(
        report.coverage.mismatched_pixels(),
        0,
        "{}",
        report.summary()
    );
    assert!(report.smooth.max() <= 1, "{}", report.smooth);
    // The model must actually be on screen.
    let covered = report.depth.both_written;
    assert!(
        covered > 10_000,
        "only {covered} samples covered: the camera missed the model"
    );
}

#[test]
fn bad_gltf_is_an_error_not_a_panic() {
    let dir = std::env::temp_dir().join(format!("agreement-bad-gltf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let bad = dir.join("bad.gltf");
    std::fs::write(&bad, b"{ not json").expect("write");
    assert!(gltf_scene::load(&bad).is_err());
    assert!(gltf_scene::load(&dir.join("missing.glb")).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}
