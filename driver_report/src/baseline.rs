//! Reports over time and across machines, the way piglit's summaries and Mesa's CI
//! expectation files work:
//!
//! - [`compare`]: each (probe, device) result against a baseline report: new, fixed,
//!   regressed, changed or unchanged;
//! - [`merge`]: reports made on different machines combined into one;
//! - [`Expectations`]: known differences per driver, with reasons (like Mesa's
//!   `lvp-fails.txt`), so that only unexpected ones are flagged.

use crate::model::{ProbeResult, Report, Verdict};
use anyhow::{anyhow, Result};
use std::collections::BTreeMap;
use std::fmt;

/// How a result moved since the baseline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Change {
    /// Not in the baseline.
    New,
    /// Was different, is not now.
    Fixed,
    /// Was not different, is now.
    Regressed,
    /// Same standing, other numbers (verdict, statistics or values).
    Changed,
    /// Moved, but listed as a flake in the expectations: its outcome varies from run to
    /// run, so this is not a change.
    KnownFlake,
    /// Exactly as before.
    Unchanged,
    /// In the baseline, not in this report.
    Removed,
}

impl fmt::Display for Change {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Change::New => "new",
            Change::Fixed => "fixed",
            Change::Regressed => "regressed",
            Change::Changed => "changed",
            Change::KnownFlake => "known flake",
            Change::Unchanged => "unchanged",
            Change::Removed => "removed",
        })
    }
}

/// (probe id, device id).
pub type Key = (String, String);

fn results(report: &Report) -> BTreeMap<Key, &ProbeResult> {
    report
        .probes
        .iter()
        .flat_map(|p| {
            p.results
                .iter()
                .map(move |r| ((p.id.clone(), r.device.clone()), r))
        })
        .collect()
}

/// A crash or a flake: the driver died on it, at some rate.
fn unstable(r: &ProbeResult) -> bool {
    matches!(r.verdict, Verdict::Crash(_) | Verdict::Flake(_))
}

fn bad(r: &ProbeResult) -> bool {
    r.verdict == Verdict::Different || unstable(r)
}

/// What matters in a result for "changed": everything but image file names (which are
/// derived from the ids anyway).
fn same(a: &ProbeResult, b: &ProbeResult) -> bool {
    a.verdict == b.verdict && a.stats == b.stats && a.values == b.values
}

/// Every result of `new` (and every one only in `old`) against `old`.
pub fn compare(old: &Report, new: &Report) -> BTreeMap<Key, Change> {
    let (o, n) = (results(old), results(new));
    let mut out = BTreeMap::new();
    for (k, r) in &n {
        let c = match o.get(k) {
            None => Change::New,
            // A crash and a flake are one standing: the driver dies on it now and then,
            // and the rate (in the result) varies from run to run.
            Some(before) if unstable(before) && unstable(r) => Change::Unchanged,
            Some(before) if bad(before) && !bad(r) => Change::Fixed,
            Some(before) if !bad(before) && bad(r) => Change::Regressed,
            Some(before) if same(before, r) => Change::Unchanged,
            Some(_) => Change::Changed,
        };
        out.insert(k.clone(), c);
    }
    for k in o.keys() {
        if !n.contains_key(k) {
            out.insert(k.clone(), Change::Removed);
        }
    }
    out
}

/// Counts per kind of change, for the summary line.
pub fn tally(changes: &BTreeMap<Key, Change>) -> BTreeMap<Change, usize> {
    let mut t = BTreeMap::new();
    for c in changes.values() {
        *t.entry(*c).or_insert(0) += 1;
    }
    t
}

/// Combines reports from several machines: their devices side by side (a device id that
/// two reports share gets its machine appended, `id @ machine`), each probe's results
/// gathered under its id. Errors when the reports' format versions differ.
pub fn merge(reports: &[Report]) -> Result<Report> {
    let mut out = Report {
        version: crate::model::FORMAT_VERSION,
        ..Report::default()
    };
    for r in reports {
        if r.version != crate::model::FORMAT_VERSION {
            return Err(anyhow!(
                "report format {} cannot be merged with format {}",
                r.version,
                crate::model::FORMAT_VERSION
            ));
        }
        // Renames of this report's device ids, where they collide.
        let mut rename = BTreeMap::new();
        for d in &r.devices {
            let mut d = d.clone();
            if out.devices.iter().any(|e| e.id == d.id) {
                let new_id = format!("{} @ {}", d.id, d.machine);
                rename.insert(d.id.clone(), new_id.clone());
                d.id = new_id;
            }
            out.devices.push(d);
        }
        for m in &r.machines {
            if !out.machines.contains(m) {
                out.machines.push(m.clone());
            }
        }
        for p in &r.probes {
            let results = p.results.iter().cloned().map(|mut res| {
                if let Some(n) = rename.get(&res.device) {
                    res.device = n.clone();
                }
                res
            });
            match out.probes.iter_mut().find(|q| q.id == p.id) {
                Some(q) => q.results.extend(results),
                None => {
                    let mut q = p.clone();
                    q.results = results.collect();
                    out.probes.push(q);
                }
            }
        }
    }
    Ok(out)
}

/// One known result, as Mesa's CI keeps `lvp-fails.txt` and `lvp-flakes.txt`, with what
/// their complaint (dri-devel, 2023) says those lack: the driver and its version, the
/// measured failure rate, and a reason.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Expectation {
    /// Probe id, exact, or a prefix ending in `*` (`techniques/*`; `*` alone is every
    /// probe), as deqp-runner's flake lists take patterns.
    pub probe: String,
    /// A substring of the device id (the driver's stable name, `lavapipe-22`).
    pub device: String,
    /// A substring of the device's driver and version as the report names it
    /// (`Mesa 22.3.6`, `SwiftShader driver (version 5.0.0)`), or `*` for any version.
    pub driver: String,
    /// The expected verdict word: `different`, `within-tolerance`, `skipped`, `crash` or
    /// `flake`. A crash entry also knows a flake (the rate varies). A flake entry knows
    /// every outcome: the result may pass on one run and die on the next, as Mesa's
    /// `lvp-flakes.txt` entries do.
    pub verdict: String,
    /// The failure rate measured when the entry was written, `k/n` (tries that died, or
    /// runs that reproduced the difference), or `-`.
    pub rate: String,
    /// Why, in one line.
    pub reason: String,
    /// Line in the file, for messages.
    pub line: usize,
}

/// An expectations file: `probe,device,driver,verdict,rate,reason` per line (the reason
/// may contain commas); `#` starts a comment; blank lines are ignored.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Expectations(pub Vec<Expectation>);

/// The verdicts an expectation may name.
const VERDICTS: [&str; 5] = ["different", "within-tolerance", "skipped", "crash", "flake"];

/// How a result stands against the expectations.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Expected {
    /// Passing (identical or within tolerance) or skipped, and nothing was expected.
    Fine,
    /// Not identical, as expected (the reason, and the rates then and now).
    Known(String),
    /// Failing (different, a crash or a flake), and not expected: flagged, and run
    /// again.
    Unexpected,
    /// Expected to differ but now identical (or another verdict): flagged, so stale
    /// entries get removed, as Mesa's CI does for unexpected passes.
    UnexpectedPass(String),
}

fn verdict_word(v: &Verdict) -> &'static str {
    match v {
        Verdict::Identical => "identical",
        Verdict::WithinTolerance(_) => "within-tolerance",
        Verdict::Different => "different",
        Verdict::Skipped(_) => "skipped",
        Verdict::Crash(_) => "crash",
        Verdict::Flake(_) => "flake",
    }
}

/// The failure rate a result carries: the tries that died (`4 of 5` -> `4/5`), or the
/// reruns that reproduced a difference; `-` when none was measured.
pub fn rate_of(r: &ProbeResult) -> String {
    r.values
        .iter()
        .find(|(k, _)| k == "tries that died" || k == "runs that reproduced it")
        .and_then(|(_, v)| {
            let (k, n) = v.split_once(" of ")?;
            Some(format!("{}/{}", k.trim(), n.trim()))
        })
        .unwrap_or_else(|| "-".into())
}

/// A crash and a flake are one standing.
fn same_standing(a: &str, b: &str) -> bool {
    a == b || (["crash", "flake"].contains(&a) && ["crash", "flake"].contains(&b))
}

impl Expectations {
    /// Parses `text` (the file `name`, for errors naming the line).
    pub fn parse(name: &str, text: &str) -> Result<Expectations> {
        let mut out = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let f: Vec<&str> = line.splitn(6, ',').map(str::trim).collect();
            let [probe, device, driver, verdict, rate, reason] = f[..] else {
                return Err(anyhow!(
                    "{name}:{}: expected `probe,device,driver,verdict,rate,reason`, got `{raw}`",
                    i + 1
                ));
            };
            if !VERDICTS.contains(&verdict) {
                return Err(anyhow!(
                    "{name}:{}: verdict `{verdict}` is not one of {}",
                    i + 1,
                    VERDICTS.join(", ")
                ));
            }
            let rate_ok = rate == "-"
                || rate.split_once('/').is_some_and(|(k, n)| {
                    matches!((k.parse::<u32>(), n.parse::<u32>()), (Ok(k), Ok(n)) if k <= n && n > 0)
                });
            if !rate_ok {
                return Err(anyhow!(
                    "{name}:{}: rate `{rate}` is not `k/n` (k <= n, n > 0) or `-`",
                    i + 1
                ));
            }
            if probe.is_empty() || device.is_empty() || driver.is_empty() || reason.is_empty() {
                return Err(anyhow!(
                    "{name}:{}: empty probe, device, driver or reason",
                    i + 1
                ));
            }
            out.push(Expectation {
                probe: probe.into(),
                device: device.into(),
                driver: driver.into(),
                verdict: verdict.into(),
                rate: rate.into(),
                reason: reason.into(),
                line: i + 1,
            });
        }
        Ok(Expectations(out))
    }

    /// The entry for `probe` on `device` (whose driver is `driver`): the first that
    /// matches.
    pub fn entry(&self, probe: &str, device: &str, driver: &str) -> Option<&Expectation> {
        self.0.iter().find(|e| {
            let probe_matches = match e.probe.strip_suffix('*') {
                Some(prefix) => probe.starts_with(prefix),
                None => e.probe == probe,
            };
            probe_matches
                && device.contains(&e.device)
                && (e.driver == "*" || driver.contains(&e.driver))
        })
    }

    /// Whether `probe` on `device` is listed as a flake: any outcome of it is known, and
    /// a baseline comparison does not count its changes.
    pub fn is_flaky(&self, probe: &str, device: &str, driver: &str) -> bool {
        self.entry(probe, device, driver)
            .is_some_and(|e| e.verdict == "flake")
    }

    /// How `result` of `probe`, on a device whose driver is `driver`, stands.
    pub fn judge(&self, probe: &str, result: &ProbeResult, driver: &str) -> Expected {
        let word = verdict_word(&result.verdict);
        let entry = self.entry(probe, &result.device, driver);
        if let Some(e) = entry.filter(|e| e.verdict == "flake") {
            return Expected::Known(format!(
                "a known flake: {} (rate {} when written; {word} this run)",
                e.reason, e.rate
            ));
        }
        match (entry, word) {
            // deqp-runner's rule: only a failing status is unexpected when unlisted.
            (None, "different" | "crash" | "flake") => Expected::Unexpected,
            (None, _) => Expected::Fine,
            (Some(e), w) if same_standing(w, &e.verdict) => {
                let now = rate_of(result);
                Expected::Known(if e.rate == "-" && now == "-" {
                    e.reason.clone()
                } else {
                    format!("{} (rate {} when written, {now} now)", e.reason, e.rate)
                })
            }
            (Some(e), _) => Expected::UnexpectedPass(format!(
                "expected {} ({}), got {word}",
                e.verdict, e.reason
            )),
        }
    }

    /// An expectations file listing every result of `report` that is neither identical
    /// nor skipped, each with its device's driver, its rate and its reason (the first
    /// sentence of the report's explanation, or the re-run's verdict).
    pub fn write(report: &Report) -> String {
        let mut out = String::from(
            "# probe,device,driver,verdict,rate,reason\n\
             # Written by driver_report --write-expectations; edit the reasons.\n",
        );
        for p in &report.probes {
            for r in &p.results {
                let word = verdict_word(&r.verdict);
                if ["identical", "skipped"].contains(&word) || r.device == "reference" {
                    continue;
                }
                let driver = report.driver_of(&r.device).unwrap_or("*");
                let value = |key: &str| {
                    r.values
                        .iter()
                        .find(|(k, _)| k == key)
                        .map(|(_, v)| v.clone())
                };
                let reason = r
                    .model
                    .as_ref()
                    .map(|m| m.verdict())
                    .or_else(|| {
                        value("first diverging pass")
                            .filter(|v| !v.starts_with("none"))
                            .map(|v| format!("first diverging pass: {v}"))
                    })
                    .or_else(|| {
                        r.explanation.as_ref().map(|e| {
                            e.split(". ")
                                .next()
                                .unwrap_or(e)
                                .trim_end_matches('.')
                                .to_owned()
                        })
                    })
                    .or_else(|| match &r.verdict {
                        Verdict::Crash(w) | Verdict::Flake(w) | Verdict::WithinTolerance(w) => {
                            Some(w.clone())
                        }
                        _ => None,
                    })
                    .or_else(|| value("which").map(|v| format!("differs on {v}")))
                    .unwrap_or_else(|| "no known cause yet".into());
                let clean = |s: &str| s.replace(['#', '\n'], " ");
                out.push_str(&format!(
                    "{},{},{},{word},{},{}\n",
                    p.id,
                    clean(&r.device).replace(',', " "),
                    clean(driver).replace(',', " "),
                    rate_of(r),
                    clean(&reason)
                ));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Device, Probe, Stats};

    fn report() -> Report {
        let r = |device: &str, verdict: Verdict, differing: u64| ProbeResult {
            device: device.into(),
            verdict,
            stats: Some(Stats {
                pixels: 100,
                differing,
                ..Stats::default()
            }),
            ..ProbeResult::default()
        };
        Report {
            version: crate::model::FORMAT_VERSION,
            machines: vec!["here".into()],
            devices: vec![
                Device {
                    id: "llvmpipe".into(),
                    machine: "here".into(),
                    ..Device::default()
                },
                Device {
                    id: "reference".into(),
                    machine: "here".into(),
                    ..Device::default()
                },
            ],
            probes: vec![
                Probe {
                    id: "a".into(),
                    results: vec![
                        r("llvmpipe", Verdict::Identical, 0),
                        r("reference", Verdict::Identical, 0),
                    ],
                    ..Probe::default()
                },
                Probe {
                    id: "b".into(),
                    results: vec![r("llvmpipe", Verdict::Different, 7)],
                    ..Probe::default()
                },
            ],
        }
    }

    #[test]
    fn a_report_against_itself_has_no_changes() {
        let t = tally(&compare(&report(), &report()));
        assert_eq!(t.len(), 1);
        assert_eq!(t[&Change::Unchanged], 3);
    }

    #[test]
    fn a_crash_and_a_flake_at_any_rate_are_one_standing() {
        let key = ("b".to_string(), "llvmpipe".to_string());
        let with = |v: Verdict| {
            let mut r = report();
            r.probes[1].results[0].verdict = v;
            r
        };
        let crash = with(Verdict::Crash("died on all 5 tries".into()));
        let flake = with(Verdict::Flake("died on 4 of 5 tries".into()));
        let other_rate = with(Verdict::Flake("died on 2 of 5 tries".into()));
        assert_eq!(compare(&crash, &flake)[&key], Change::Unchanged);
        assert_eq!(compare(&flake, &other_rate)[&key], Change::Unchanged);
        // Crashing where it passed is a regression; passing where it crashed, a fix.
        let pass = with(Verdict::Identical);
        assert_eq!(compare(&pass, &crash)[&key], Change::Regressed);
        assert_eq!(compare(&flake, &pass)[&key], Change::Fixed);
    }

    #[test]
    fn one_altered_result_is_exactly_one_change() {
        let old = report();
        let mut new = report();
        new.probes[1].results[0].verdict = Verdict::Identical;
        new.probes[1].results[0].stats.as_mut().unwrap().differing = 0;
        new.probes[0].results[1].stats.as_mut().unwrap().differing = 1;
        let c = compare(&old, &new);
        assert_eq!(c[&("b".to_string(), "llvmpipe".to_string())], Change::Fixed);
        assert_eq!(
            c[&("a".to_string(), "reference".to_string())],
            Change::Changed
        );
        let t = tally(&c);
        assert_eq!(
            (
                t[&Change::Unchanged],
                t[&Change::Fixed],
                t[&Change::Changed]
            ),
            (1, 1, 1)
        );
        // And back: the fix undone is a regression.
        let back = compare(&new, &old);
        assert_eq!(
            back[&("b".to_string(), "llvmpipe".to_string())],
            Change::Regressed
        );
    }

    #[test]
    fn merging_keeps_both_machines_devices_apart() {
        let mut other = report();
        other.machines = vec!["there".into()];
        for d in &mut other.devices {
            d.machine = "there".into();
        }
        let m = merge(&[report(), other]).unwrap();
        let ids: Vec<&str> = m.devices.iter().map(|d| d.id.as_str()).collect();
        assert_eq!(
            ids,
            [
                "llvmpipe",
                "reference",
                "llvmpipe @ there",
                "reference @ there"
            ]
        );
        assert_eq!(m.probes[0].results.len(), 4);
        assert_eq!(m.probes[1].results[1].device, "llvmpipe @ there");
    }

    #[test]
    fn expectations_mark_known_and_unexpected_results() {
        let e = Expectations::parse(
            "lvp.txt",
            "# known\nb,llvmpipe,Mesa 22.3.6,different,-,lavapipe's smooth lines, measured\n",
        )
        .unwrap();
        assert_eq!(e.0[0].reason, "lavapipe's smooth lines, measured");
        let r = report();
        let mesa = "llvmpipe (Mesa 22.3.6 (LLVM 15.0.6))";
        assert_eq!(
            e.judge("b", &r.probes[1].results[0], mesa),
            Expected::Known("lavapipe's smooth lines, measured".into())
        );
        // Another driver version is not covered by the entry.
        assert_eq!(
            e.judge("b", &r.probes[1].results[0], "llvmpipe (Mesa 25.0.7)"),
            Expected::Unexpected
        );
        assert_eq!(e.judge("a", &r.probes[0].results[0], mesa), Expected::Fine);
        let mut fixed = r.probes[1].results[0].clone();
        fixed.verdict = Verdict::Identical;
        assert!(matches!(
            e.judge("b", &fixed, mesa),
            Expected::UnexpectedPass(_)
        ));
        let mut broke = r.probes[0].results[0].clone();
        broke.verdict = Verdict::Different;
        assert_eq!(e.judge("a", &broke, mesa), Expected::Unexpected);
        for (text, at, what) in [
            (
                "a,b\n",
                "x.txt:1",
                "probe,device,driver,verdict,rate,reason",
            ),
            ("\n\na,b,*,broken,-,why\n", "x.txt:3", "broken"),
            ("a,b,*,crash,6/5,why\n", "x.txt:1", "6/5"),
            ("a,b,*,crash,often,why\n", "x.txt:1", "often"),
            ("a,b,,crash,-,why\n", "x.txt:1", "empty"),
        ] {
            let err = Expectations::parse("x.txt", text).unwrap_err().to_string();
            assert!(err.contains(at) && err.contains(what), "{err}");
        }
    }

    #[test]
    fn a_crash_entry_knows_a_flake_and_carries_both_rates() {
        let e = Expectations::parse(
            "x.txt",
            "t,lavapipe-22 [LP,Mesa 22.3.6,crash,5/5,heap corruption in the JIT code\n",
        )
        .unwrap();
        let r = ProbeResult {
            device: "lavapipe-22 [LP_NATIVE_VECTOR_WIDTH=128]".into(),
            verdict: Verdict::Flake("died on 4 of 5 tries".into()),
            values: vec![("tries that died".into(), "4 of 5".into())],
            ..ProbeResult::default()
        };
        assert_eq!(
            e.judge("t", &r, "llvmpipe (Mesa 22.3.6 (LLVM 15.0.6))"),
            Expected::Known(
                "heap corruption in the JIT code (rate 5/5 when written, 4/5 now)".into()
            )
        );
        assert_eq!(rate_of(&r), "4/5");
    }

    /// A flake pattern knows every outcome of every probe it matches, on its device only.
    #[test]
    fn a_flake_pattern_knows_every_outcome_of_its_probes() {
        let e = Expectations::parse(
            "x.txt",
            "*,lavapipe-22 [LP,Mesa 22.3.6,flake,16/25,heap corruption at 128-bit vectors\n\
             techniques/*,swift,*,different,-,another rasteriser\n",
        )
        .unwrap();
        let mesa = "llvmpipe (Mesa 22.3.6 (LLVM 15.0.6))";
        for verdict in [
            Verdict::Identical,
            Verdict::Different,
            Verdict::Crash("died".into()),
            Verdict::Flake("died once".into()),
        ] {
            let r = ProbeResult {
                device: "lavapipe-22 [LP_NATIVE_VECTOR_WIDTH=128]".into(),
                verdict,
                ..ProbeResult::default()
            };
            assert!(matches!(
                e.judge("coverage/soup", &r, mesa),
                Expected::Known(_)
            ));
            assert!(e.is_flaky("coverage/soup", &r.device, mesa));
        }
        let r = ProbeResult {
            device: "lavapipe-22".into(),
            verdict: Verdict::Different,
            ..ProbeResult::default()
        };
        assert_eq!(e.judge("coverage/soup", &r, mesa), Expected::Unexpected);
        assert!(!e.is_flaky("coverage/soup", "lavapipe-22", mesa));
        let sw = ProbeResult {
            device: "swiftshader".into(),
            verdict: Verdict::Different,
            ..ProbeResult::default()
        };
        assert!(matches!(
            e.judge("techniques/msaa_4x", &sw, "SwiftShader"),
            Expected::Known(_)
        ));
        assert_eq!(
            e.judge("coverage/soup", &sw, "SwiftShader"),
            Expected::Unexpected
        );
    }

    /// What `write` lists parses back and knows every result it lists.
    #[test]
    fn written_expectations_know_every_result_they_list() {
        let mut r = report();
        r.devices[0].driver = "llvmpipe (Mesa 22.3.6 (LLVM 15.0.6))".into();
        r.probes[1].results[0].explanation = Some("Smooth lines differ. More here.".into());
        let text = Expectations::write(&r);
        let e = Expectations::parse("w.txt", &text).unwrap();
        assert_eq!(e.0.len(), 1, "{text}");
        assert_eq!(
            e.0[0],
            Expectation {
                probe: "b".into(),
                device: "llvmpipe".into(),
                driver: "llvmpipe (Mesa 22.3.6 (LLVM 15.0.6))".into(),
                verdict: "different".into(),
                rate: "-".into(),
                reason: "Smooth lines differ".into(),
                line: 3,
            }
        );
        for p in &r.probes {
            for res in &p.results {
                let d = &r
                    .devices
                    .iter()
                    .find(|d| d.id == res.device)
                    .unwrap()
                    .driver;
                assert!(
                    !matches!(
                        e.judge(&p.id, res, d),
                        Expected::Unexpected | Expected::UnexpectedPass(_)
                    ),
                    "{} on {}",
                    p.id,
                    res.device
                );
            }
        }
    }
}
