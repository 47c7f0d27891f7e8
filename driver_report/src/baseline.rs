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

/// One known difference: probe `probe` on devices whose id contains `device` is
/// expected to be `verdict`, because `reason`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Expectation {
    /// Probe id (exact).
    pub probe: String,
    /// A substring of the device id.
    pub device: String,
    /// The expected verdict word: `different`, `within-tolerance` or `skipped`.
    pub verdict: String,
    /// Why.
    pub reason: String,
    /// Line in the file, for messages.
    pub line: usize,
}

/// An expectations file: `probe,device,verdict,reason` per line; `#` starts a comment;
/// blank lines are ignored.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Expectations(pub Vec<Expectation>);

/// How a result stands against the expectations.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Expected {
    /// Identical, and nothing was expected.
    Fine,
    /// Not identical, as expected (the reason).
    Known(String),
    /// Not identical, and not expected: flagged.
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

impl Expectations {
    /// Parses `text` (the file `name`, for errors naming the line).
    pub fn parse(name: &str, text: &str) -> Result<Expectations> {
        let mut out = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let f: Vec<&str> = line.splitn(4, ',').map(str::trim).collect();
            let [probe, device, verdict, reason] = f[..] else {
                return Err(anyhow!(
                    "{name}:{}: expected `probe,device,verdict,reason`, got `{raw}`",
                    i + 1
                ));
            };
            if !["different", "within-tolerance", "skipped"].contains(&verdict) {
                return Err(anyhow!(
                    "{name}:{}: verdict `{verdict}` is not one of different, within-tolerance, skipped",
                    i + 1
                ));
            }
            if probe.is_empty() || device.is_empty() {
                return Err(anyhow!("{name}:{}: empty probe or device", i + 1));
            }
            out.push(Expectation {
                probe: probe.into(),
                device: device.into(),
                verdict: verdict.into(),
                reason: reason.into(),
                line: i + 1,
            });
        }
        Ok(Expectations(out))
    }

    /// How `result` of `probe` stands.
    pub fn judge(&self, probe: &str, result: &ProbeResult) -> Expected {
        let word = verdict_word(&result.verdict);
        let entry = self
            .0
            .iter()
            .find(|e| e.probe == probe && result.device.contains(&e.device));
        match (entry, word) {
            (None, "identical") => Expected::Fine,
            (None, _) => Expected::Unexpected,
            (Some(e), w) if w == e.verdict => Expected::Known(e.reason.clone()),
            (Some(e), _) => Expected::UnexpectedPass(format!(
                "expected {} ({}), got {word}",
                e.verdict, e.reason
            )),
        }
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
            "# known\nb,llvmpipe,different,lavapipe's smooth lines\n",
        )
        .unwrap();
        let r = report();
        assert_eq!(
            e.judge("b", &r.probes[1].results[0]),
            Expected::Known("lavapipe's smooth lines".into())
        );
        assert_eq!(e.judge("a", &r.probes[0].results[0]), Expected::Fine);
        let mut fixed = r.probes[1].results[0].clone();
        fixed.verdict = Verdict::Identical;
        assert!(matches!(e.judge("b", &fixed), Expected::UnexpectedPass(_)));
        let mut broke = r.probes[0].results[0].clone();
        broke.verdict = Verdict::Different;
        assert_eq!(e.judge("a", &broke), Expected::Unexpected);
        let err = Expectations::parse("x.txt", "a,b\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("x.txt:1"), "{err}");
        let err = Expectations::parse("x.txt", "\n\na,b,broken,why\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("x.txt:3") && err.contains("broken"), "{err}");
    }
}
