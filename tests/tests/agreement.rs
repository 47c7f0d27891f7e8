//! lavapipe and the reference rasteriser agree sample for sample on every case family, at
//! 1x and 4x, and on the CesiumMan glTF fixture; every run is on lavapipe (asserted by
//! driver ID) and validation-clean.
//!
//! Agreement is exact: coverage, flat and interpolated colour equal, depth 0 ULPs
//! ([`Tolerance::Exact`]); `AGREEMENT_TOLERANCE=unpinned` selects the looser, documented
//! mode for hosts where lavapipe cannot be pinned. Every family must also cover a
//! minimum share of the target, so two empty frames cannot agree.
//!
//! Regression pins: each family draws 5 seeds x 2,000 triangles (10,000 in total) at
//! 150x110 through four passes: coverage counting, flat colour, interpolated colour and
//! depth only. The size is deliberately not a power of two (the viewport scale would make
//! every multiply by it exact and hide FMA-versus-separate rounding rules) nor a multiple
//! of the 64-pixel tile. These seeds and this size are what the clipper was tuned on.
//!
//! Unseen runs: one seed per test run, fresh from the clock (printed; repeat it with
//! `AGREEMENT_SEED=N`), 3,000 triangles at 229x157 (odd, non-square, over three tiles
//! wide and two high) through a viewport offset from the origin.

#![forbid(unsafe_code)]

use integration::agree::{explain, pin_lavapipe_cpu, Harness, Passes, Report, Tolerance};
use integration::cases::Case;
use integration::scene::{Msaa, Viewport};
use integration::skip::skip;
use integration::{cases, compare, gltf_scene, with_lavapipe_context};
use std::path::PathBuf;
use std::sync::{Once, OnceLock};

/// The regression pins: the seeds and size the clipper was tuned on.
const W: u32 = 150;
const H: u32 = 110;
const SEEDS: u64 = 5;
const PER_SEED: usize = 2000;

/// The unseen runs: odd, non-square, more than one 64-pixel tile in both directions, and
/// drawn through a viewport offset from the target's origin.
const UNSEEN_W: u32 = 229;
const UNSEEN_H: u32 = 157;
const UNSEEN_PER_RUN: usize = 3000;
/// Environment variable that repeats an unseen run: its seed.
const SEED_ENV: &str = "AGREEMENT_SEED";

/// Pins llvmpipe's CPU features once, before any test creates a Vulkan context.
fn pin() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let setting = pin_lavapipe_cpu();
        eprintln!("lavapipe CPU setting: {setting}");
    });
}

/// The tolerance in force: exact unless `AGREEMENT_TOLERANCE=unpinned` says otherwise.
fn tolerance() -> Tolerance {
    Tolerance::from_env().unwrap_or_else(|e| panic!("{e}"))
}

/// The unseen runs' seed: `AGREEMENT_SEED` when set, else fresh from the clock, once
/// per test process, printed so that a failure can be repeated.
fn unseen_seed() -> u64 {
    static SEED: OnceLock<u64> = OnceLock::new();
    *SEED.get_or_init(|| {
        let seed = match std::env::var(SEED_ENV) {
            Ok(s) => s
                .parse()
                .unwrap_or_else(|_| panic!("{SEED_ENV}={s:?} is not an unsigned integer")),
            Err(_) => {
                let t = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .expect("clock after 1970");
                // Past the pinned seeds 1..=5 whatever the clock says.
                1000 + (t.as_nanos() as u64 % 1_000_000_000)
            }
        };
        eprintln!("agreement unseen seed: {seed} (repeat with {SEED_ENV}={seed})");
        seed
    })
}

/// Smallest fraction of the drawable pixels (target, viewport and scissor intersected)
/// that a family's draws must cover: two empty frames would agree. Set at about half of
/// the least coverage measured over the pinned seeds and 15 clock seeds.
fn min_covered_fraction(family: &str) -> f64 {
    match family {
        // Sub-pixel triangles at 1x light a pixel only where they hold its centre.
        "subpixel" => 0.003,
        // Zero-area triangles among tiny ones.
        "degenerate" => 0.08,
        "mesh" => 0.15,
        "sliver" => 0.2,
        _ => 0.4,
    }
}

/// Draws `case` at every pass, reports culprits of coverage mismatches and checks every
/// comparison; returns the report and the failures.
fn run_case(
    harness: &mut Harness,
    label: &str,
    case: &Case,
    (w, h): (u32, u32),
    msaa: Msaa,
) -> (Report, Vec<String>) {
    let mut one = Report::new(w, h);
    harness
        .run(case, w, h, msaa, Passes::ALL, &mut one)
        .expect("draw");
    let mut failures = Vec::new();
    if one.coverage.mismatched_pixels() > 0 {
        let culprits = explain(harness, case, w, h, msaa, &one, 3).expect("explain");
        failures.push(format!(
            "{label}: {} mismatched pixels; first: {:?}\n  {}",
            one.coverage.mismatched_pixels(),
            one.coverage.first.first(),
            culprits
                .iter()
                .map(|c| c.to_string())
                .collect::<Vec<_>>()
                .join("\n  ")
        ));
    }
    (one, failures)
}

/// Checks the merged figures of one family: every comparison within the tolerance, at
/// least the family's share of the `drawable` pixels covered (the union of every
/// merged case's [`Case::drawable_mask`]), and no covered pixel outside them. `inside`
/// is the same without the 4x scissor leak: covered pixels outside it are lavapipe's
/// (reproduced) fragments outside the scissor, counted in the printout.
fn check_report(
    label: &str,
    family: &str,
    report: &Report,
    (drawable, inside): (&[bool], &[bool]),
    failures: &mut Vec<String>,
) {
    eprintln!("{label}:\n{}", report.summary());
    failures.extend(
        report
            .check(tolerance())
            .into_iter()
            .map(|f| format!("{label}: {f}")),
    );
    let covered = report.coverage.covered_pixels();
    let n = drawable.iter().filter(|&&d| d).count() as u64;
    let (w, h) = report.coverage.size();
    let outside: Vec<(u32, u32)> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| report.coverage.is_covered(x, y) && !drawable[(y * w + x) as usize])
        .collect();
    let leaked = (0..w * h)
        .filter(|&i| report.coverage.is_covered(i % w, i / w) && !inside[i as usize])
        .count();
    let min = (min_covered_fraction(family) * n as f64).ceil().max(1.0) as u64;
    eprintln!(
        "{label}: covered {covered} of {n} drawable pixels (minimum {min}), {} outside; \
         {leaked} in the 4x scissor leak",
        outside.len()
    );
    if covered < min {
        failures.push(format!(
            "{label}: only {covered} of {n} drawable pixels covered (at least {min} \
             expected): agreement on an almost empty frame proves little"
        ));
    }
    if !outside.is_empty() {
        failures.push(format!(
            "{label}: {} covered pixels outside the drawable region (first {:?})",
            outside.len(),
            &outside[..outside.len().min(5)]
        ));
    }
}

/// `mask |= other`, pixel by pixel.
fn union(mask: &mut [bool], other: &[bool]) {
    for (m, o) in mask.iter_mut().zip(other) {
        *m |= *o;
    }
}

/// The regression pins: seeds 1..=5, 2,000 triangles each, at 150x110.
fn check_family(name: &str, msaa: Msaa) {
    pin();
    let label = format!("agreement {name} {}x", msaa.count());
    let failures = with_lavapipe_context(&label, |ctx| {
        let mut harness = Harness::new(ctx);
        let mut report = Report::new(W, H);
        let mut failures = Vec::new();
        let mut drawable = vec![false; (W * H) as usize];
        let mut inside = vec![false; (W * H) as usize];
        for seed in 1..=SEEDS {
            let case =
                cases::generate(name, seed, PER_SEED, W, H).expect("family from cases::list()");
            let run_label = format!(
                "{name} seed {seed} ({PER_SEED} triangles, {W}x{H}, {}x)",
                msaa.count()
            );
            let (one, f) = run_case(&mut harness, &run_label, &case, (W, H), msaa);
            failures.extend(f);
            report.merge(&one).expect("same target size");
            union(&mut drawable, &case.drawable_mask(W, H, msaa == Msaa::X4));
            union(&mut inside, &case.drawable_mask(W, H, false));
        }
        assert_eq!(report.triangles, SEEDS as usize * PER_SEED);
        check_report(&label, name, &report, (&drawable, &inside), &mut failures);
        failures
    });
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Family `name` at seed `seed` for the unseen size. Families that bring no viewport of
/// their own are generated for a smaller target and drawn through a viewport offset by a
/// whole number of pixels (derived from the seed, so a repeat gives the same case).
fn unseen_case(name: &str, seed: u64) -> Case {
    let generate = |w, h| cases::generate(name, seed, UNSEEN_PER_RUN, w, h).expect("known family");
    let full = generate(UNSEEN_W, UNSEEN_H);
    if full.viewport.is_some() {
        return full;
    }
    let (ox, oy) = (1 + (seed % 37) as u32, 1 + (seed / 37 % 23) as u32);
    let (vw, vh) = (UNSEEN_W - ox - 7, UNSEEN_H - oy - 5);
    let mut case = generate(vw, vh);
    case.viewport = Some(Viewport {
        x: ox as f32,
        y: oy as f32,
        ..Viewport::full(vw, vh)
    });
    case
}

/// A seed the code was never tuned on (fresh per run), at the unseen size and offset.
fn check_family_unseen(name: &str, msaa: Msaa) {
    pin();
    let seed = unseen_seed();
    let label = format!(
        "agreement {name} {}x unseen seed {seed} ({UNSEEN_PER_RUN} triangles, {UNSEEN_W}x{UNSEEN_H}, repeat with {SEED_ENV}={seed})",
        msaa.count()
    );
    let case = unseen_case(name, seed);
    let failures = with_lavapipe_context(&label, |ctx| {
        let mut harness = Harness::new(ctx);
        let size = (UNSEEN_W, UNSEEN_H);
        let (report, mut failures) = run_case(&mut harness, &label, &case, size, msaa);
        let drawable = case.drawable_mask(UNSEEN_W, UNSEEN_H, msaa == Msaa::X4);
        let inside = case.drawable_mask(UNSEEN_W, UNSEEN_H, false);
        check_report(&label, name, &report, (&drawable, &inside), &mut failures);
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
                #[test]
                fn agrees_on_an_unseen_seed_at_1x() {
                    check_family_unseen($family, Msaa::X1);
                }
                #[test]
                fn agrees_on_an_unseen_seed_at_4x() {
                    check_family_unseen($family, Msaa::X4);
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
        skip(
            "cesium_man_agrees_at_4x",
            &format!(
                "glTF fixture not found under {} (the shared fixtures are not checked out)",
                dir.display()
            ),
        )
        .unwrap();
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
    let report = with_lavapipe_context("agreement cesium man", |ctx| {
        let mut harness = Harness::new(ctx);
        let mut report = Report::new(256, 256);
        harness
            .run(&case, 256, 256, Msaa::X4, Passes::ALL, &mut report)
            .expect("draw");
        report
    });
    eprintln!("CesiumMan 4x:\n{}", report.summary());
    // Coverage, flat and interpolated colour and depth, all within the tolerance.
    let failures = report.check(tolerance());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // The model must actually be on screen.
    let covered = report.depth.both_written;
    assert!(
        covered > 10_000,
        "only {covered} samples covered: the camera missed the model"
    );
    assert!(
        report.coverage.covered_pixels() > 3_000,
        "{}",
        report.summary()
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
