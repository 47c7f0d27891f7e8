//! lavapipe's sRGB store on CPUs this machine is not: every recording under
//! `shared/fixtures/cpu/` and `tests/fixtures/cpu/` holds a CPU's `rsqrtps` and the codes
//! lavapipe stored on it for 196,608 inputs. `reference::gpu_math`'s closed form, given
//! that CPU's `rsqrtps`, must reproduce every one; given an exact `1 / sqrt`, it must
//! not (the check can fail). No Vulkan device is needed.

#![forbid(unsafe_code)]

use integration::cpu::{recording_roots, recordings_under, srgb_sweep_inputs, CpuRecording};
use integration::skip::skip;
use reference::cpu::{ExactRsqrt, HostRsqrt, RecordedRsqrt, RsqrtSignature};

/// Every recording, shared ones first; the missing shared folder is a counted skip.
fn all_recordings() -> Vec<CpuRecording> {
    let (shared, project) = recording_roots();
    let mut dirs = Vec::new();
    match shared {
        Some(s) => dirs.extend(recordings_under(&s).unwrap()),
        None => skip(
            "cpu recordings (shared)",
            "../shared/fixtures/cpu not found beside the clone",
        )
        .unwrap(),
    }
    dirs.extend(recordings_under(&project).unwrap());
    dirs.iter()
        .map(|d| CpuRecording::load(d).unwrap_or_else(|e| panic!("{e:#}")))
        .collect()
}

#[test]
fn closed_form_with_each_cpus_rsqrt_reproduces_its_lavapipe() {
    let recordings = all_recordings();
    assert!(
        !recordings.is_empty(),
        "no CPU recordings (tests/fixtures/cpu is part of the project)"
    );
    let sweep: Vec<u32> = srgb_sweep_inputs().iter().map(|x| x.to_bits()).collect();
    let host = RsqrtSignature::host();
    for rec in &recordings {
        let inputs: Vec<u32> = rec.srgb.stores.iter().map(|s| s.0).collect();
        assert_eq!(inputs, sweep, "{}: not the 196,608-input sweep", rec.name());
        let (bad, first) = rec.srgb.mismatches(&rec.rsqrt);
        let (exact_bad, _) = rec.srgb.mismatches(&ExactRsqrt);
        let sig = RsqrtSignature::of(&rec.rsqrt);
        println!(
            "{}: {sig}{}: closed form with its rsqrtps: {bad} of {} stores differ; with exact 1/sqrt: {exact_bad}",
            rec.name(),
            if host == Some(sig) { " (this host's family)" } else { "" },
            rec.srgb.stores.len(),
        );
        assert_eq!(
            bad,
            0,
            "{}: first (input, recorded, computed): {first:x?}",
            rec.name()
        );
        // An exact 1/sqrt reproduces a CPU whose instruction is one (the emulator), and
        // no other: the closed form can tell the instructions apart.
        let is_exact = rec.rsqrt == RecordedRsqrt::Exact;
        assert_eq!(
            exact_bad == 0,
            is_exact,
            "{}: {exact_bad} off with exact 1/sqrt",
            rec.name()
        );
    }
    // Each family's instruction gets another family's stores wrong somewhere.
    for a in &recordings {
        for b in &recordings {
            if RsqrtSignature::of(&a.rsqrt) != RsqrtSignature::of(&b.rsqrt) {
                let (bad, _) = a.srgb.mismatches(&b.rsqrt);
                println!(
                    "{} stores with {}'s rsqrtps: {bad} differ",
                    a.name(),
                    b.name()
                );
                assert!(bad > 0, "{} and {} are not told apart", a.name(), b.name());
            }
        }
    }
}

/// The check can fail: with an exact `1 / sqrt` in place of the AMD Zen 4's `rsqrtps`,
/// 430 of its 196,608 recorded stores come out wrong (each by one step).
#[test]
fn exact_rsqrt_gets_the_amd_zen4_recording_wrong() {
    let (Some(shared), _) = recording_roots() else {
        skip(
            "amd-zen4 recording with exact rsqrt",
            "../shared/fixtures/cpu not found beside the clone",
        )
        .unwrap();
        return;
    };
    let rec = CpuRecording::load(&shared.join("amd-zen4")).unwrap();
    let (bad, first) = rec.srgb.mismatches(&ExactRsqrt);
    assert_eq!(bad, 430, "first: {first:x?}");
    for (_, recorded, computed) in &first {
        assert_eq!((*recorded as i32 - *computed as i32).abs(), 1);
    }
    assert_eq!(RsqrtSignature::of(&rec.rsqrt).one, 0x3f7f_f800);
}

/// A recording of the host's own family agrees with the host's live instruction on all
/// 8,192 recorded inputs; one of another family differs somewhere (else it would be the
/// same family).
#[test]
fn recordings_of_the_host_family_match_the_live_instruction() {
    let Some(host) = HostRsqrt::detect() else {
        skip(
            "recordings against the host's rsqrtps",
            "this host has no rsqrtps (not x86-64)",
        )
        .unwrap();
        return;
    };
    let host_sig = RsqrtSignature::of(&host);
    let live = RecordedRsqrt::record(&host).unwrap();
    for rec in all_recordings() {
        let same = RsqrtSignature::of(&rec.rsqrt) == host_sig;
        assert_eq!(same, rec.rsqrt == live, "{}", rec.name());
        println!(
            "{}: {}",
            rec.name(),
            if same {
                "this host's rsqrtps family"
            } else {
                "another rsqrtps family"
            }
        );
    }
}
