//! `driver_report`: probes every Vulkan device present (and lavapipe under extra
//! settings) and the software reference, and writes `DIR/index.html` with every image
//! beside it and `DIR/report.json` with every number. See driver_report/README.md.
//!
//! Each Vulkan device runs in its own subprocess (`--worker`), so that settings such as
//! `LP_NATIVE_VECTOR_WIDTH` reach the driver before it loads, and a driver crash costs
//! one device, not the report. The reference runs in this process.

#![forbid(unsafe_code)]

use anyhow::{anyhow, bail, Context as _, Result};
use clap::{Parser, Subcommand};
use driver_report::baseline::{self, Expectations, Expected};
use driver_report::html;
use driver_report::model::{Device, Probe, ProbeResult, Property, Report, Verdict, FORMAT_VERSION};
use driver_report::probes::{self, Finding, Target};
use engine::{vk, Context, ContextDesc};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// Probe and measure every Vulkan device and the reference; write an HTML report.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Cmd>,
    /// Directory for index.html, report.json and the images.
    #[arg(long, default_value = "report")]
    out: PathBuf,
    /// Only devices whose name contains NAME (case-insensitive).
    #[arg(long)]
    device: Option<String>,
    /// Extra runs of lavapipe under these settings, each `NAME=VALUE[;NAME=VALUE...]`
    /// (default: LP_NATIVE_VECTOR_WIDTH=128, against the native 256).
    #[arg(long = "setting", value_name = "ENV")]
    settings: Vec<String>,
    /// No extra lavapipe settings.
    #[arg(long, conflicts_with = "settings")]
    no_settings: bool,
    /// An earlier report.json: mark each result new, fixed, regressed or changed. Or an
    /// earlier failures.csv: mark each failure known, new, changed or fixed.
    #[arg(long)]
    baseline: Option<PathBuf>,
    /// Known results, one `probe,device,driver,verdict,rate,reason` per line. An
    /// unexpected result is run again 3 times, and its rate recorded.
    #[arg(long)]
    expectations: Option<PathBuf>,
    /// Write every result that is neither identical nor skipped to FILE as expectations,
    /// with its driver, rate and reason (the file for `--expectations`).
    #[arg(long, value_name = "FILE")]
    write_expectations: Option<PathBuf>,
    /// This machine's name in the report (default: its CPU model and rsqrtps signature).
    #[arg(long)]
    machine: Option<String>,
    /// Internal: probe the one device `--device` in this process, as report id `--id`.
    #[arg(long, hide = true)]
    worker: bool,
    /// Internal: the worker's device id.
    #[arg(long, hide = true)]
    id: Option<String>,
    /// Internal: render the technique picture ID on `--device` into the PNG `--out`, in
    /// a process of its own (a driver crash then fails that probe alone).
    #[arg(long, hide = true, value_name = "ID")]
    technique: Option<String>,
    /// Internal: the worker leaves out probe ID (it crashed an earlier run).
    #[arg(long = "skip-probe", hide = true, value_name = "ID")]
    skip_probes: Vec<String>,
    /// Internal: the worker runs only probe ID (a crashed probe run again alone).
    #[arg(long = "only-probe", hide = true, value_name = "ID")]
    only_probes: Vec<String>,
    /// Internal: run the workaround probe ID on `--device` in a process of its own.
    #[arg(long, hide = true, value_name = "ID")]
    workaround: Option<String>,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Combine reports from several machines into one HTML report.
    Merge {
        /// The report.json files.
        #[arg(required = true)]
        reports: Vec<PathBuf>,
        /// An earlier merged report.json to compare with.
        #[arg(long)]
        baseline: Option<PathBuf>,
        /// Known differences.
        #[arg(long)]
        expectations: Option<PathBuf>,
        /// Output directory (the images are copied beside the page).
        #[arg(long, default_value = "report")]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    let result = match &cli.command {
        Some(Cmd::Merge {
            reports,
            baseline,
            expectations,
            out,
        }) => merge_command(reports, baseline.as_deref(), expectations.as_deref(), out),
        None if cli.technique.is_some() => technique_worker(&cli),
        None if cli.workaround.is_some() => workaround_worker(&cli),
        None if cli.worker => worker(&cli),
        None => report_command(&cli),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// This machine in the report: its CPU model and its `rsqrtps` signature, what lavapipe's
/// output depends on (`reference::cpu`), rather than a host name that says nothing
/// about it (`vm`).
fn host_name() -> String {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = cpuinfo
        .lines()
        .find(|l| l.split(':').next().map(str::trim) == Some("model name"))
        .and_then(|l| l.split_once(':'))
        .map(|(_, v)| v.trim().to_owned())
        .filter(|m| !m.is_empty())
        .unwrap_or_else(|| "unknown CPU".into());
    match reference::cpu::RsqrtSignature::host() {
        Some(sig) => format!("{model}, {sig}"),
        None => format!("{model}, no rsqrtps"),
    }
}

/// A file name part from a device id.
fn slug(id: &str) -> String {
    id.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect()
}

fn validation_desc(name: &str, device: Option<&str>) -> ContextDesc {
    let mut desc = ContextDesc::for_tests(name);
    desc.validation = engine::context::Validation::Required;
    desc.sync_validation = true;
    desc.device_name = device.map(str::to_owned);
    desc
}

// ---------------------------------------------------------------------------------------
// The report

fn report_command(cli: &Cli) -> Result<ExitCode> {
    std::fs::create_dir_all(&cli.out).with_context(|| format!("creating {}", cli.out.display()))?;
    let machine = cli.machine.clone().unwrap_or_else(host_name);
    // Which devices: from a context of our own (validation on: its messages count too).
    let (names, lister_counts) = {
        let ctx = Context::new(&validation_desc("driver_report", None))
            .context("creating a Vulkan context to list the devices")?;
        let names = ctx.physical_device_names();
        (names, ctx.validation().counts())
    };
    let settings: Vec<String> = if cli.no_settings {
        Vec::new()
    } else if cli.settings.is_empty() {
        vec!["LP_NATIVE_VECTOR_WIDTH=128".into()]
    } else {
        cli.settings.clone()
    };
    let (mut errors, mut warnings) = (lister_counts.errors, lister_counts.warnings);
    let mut report = Report {
        version: FORMAT_VERSION,
        machines: vec![machine.clone()],
        ..Report::default()
    };
    let runs = device_runs(&names, &settings, cli.device.as_deref())?;
    // Devices whose worker died on every run, and how the first run died.
    let mut dead: Vec<(String, String)> = Vec::new();
    for run in &runs {
        let (id, env) = (&run.id, &run.settings);
        let name = run.filter.clone().unwrap_or_else(|| id.clone());
        eprintln!("probing {id} ...");
        // A worker that dies is started again, WORKER_TRIES times in all: lavapipe at
        // 128-bit vectors corrupts its heap now and then (docs/lavapipe-findings.md).
        // One that died in a probe is run again without it, as deqp-runner resumes a
        // test list after a crash; the probe is then run alone RERUNS times for its
        // rate. Every crash is kept and shown in the device's table.
        let mut crashes = Vec::new();
        let mut crashed_in: Vec<(String, String)> = Vec::new();
        let mut outcome = None;
        for _ in 0..WORKER_TRIES {
            let skip: Vec<String> = crashed_in.iter().map(|(p, _)| p.clone()).collect();
            match run_worker(&cli.out, run, &machine, &skip, &[]) {
                Ok(Worker::Done(done)) => {
                    outcome = Some(done);
                    break;
                }
                Ok(Worker::Died { how, in_probe }) => {
                    let at = in_probe
                        .as_deref()
                        .map_or(String::new(), |p| format!(" in {p}"));
                    eprintln!("warning: {id}: the worker died{at}: {how}");
                    crashes.push(format!("died{at}: {how}"));
                    if let Some(p) = in_probe {
                        crashed_in.push((p, how));
                    }
                }
                Err(e) => {
                    eprintln!("warning: {id}: {e:#}");
                    crashes.push(format!("{e:#}"));
                }
            }
        }
        match outcome {
            Some(((mut device, mut findings), e, w)) => {
                errors += e;
                warnings += w;
                for (probe, how) in &crashed_in {
                    let (f, e, w) = crashed_probe(&cli.out, run, &machine, probe, how);
                    errors += e;
                    warnings += w;
                    findings.push(f);
                }
                if !crashes.is_empty() {
                    device.properties.push(Property {
                        name: "(worker crashes before this run)".into(),
                        reported: crashes.len().to_string(),
                        note: crashes.join("; "),
                        ..Property::default()
                    });
                }
                absorb(&mut report, (device, findings));
            }
            None => {
                report.devices.push(Device {
                    id: id.clone(),
                    name: name.clone(),
                    machine: machine.clone(),
                    settings: env.clone(),
                    properties: vec![Property {
                        name: "(run)".into(),
                        reported: "failed 5 times".into(),
                        note: crashes.join("; "),
                        ..Property::default()
                    }],
                    ..Device::default()
                });
                dead.push((id.clone(), crashes[0].clone()));
            }
        }
    }
    // The reference, in this process.
    eprintln!("probing the software reference ...");
    let findings = run_probes(Target::Reference, &cli.out);
    let reference = Device {
        id: "reference".into(),
        name: "software reference rasteriser".into(),
        driver: format!("reference {} (lavapipe rules)", env!("CARGO_PKG_VERSION")),
        machine: machine.clone(),
        settings: Vec::new(),
        properties: measured_only(&findings),
    };
    absorb(&mut report, (reference, findings));
    // A device whose worker never finished is a Crash on every probe, with its rate,
    // not an absence.
    for (id, how) in &dead {
        for p in &mut report.probes {
            p.results.push(ProbeResult {
                device: id.clone(),
                verdict: Verdict::Crash(format!(
                    "the device's worker died on all {WORKER_TRIES} runs: {how}"
                )),
                values: vec![(
                    "tries that died".into(),
                    format!("{WORKER_TRIES} of {WORKER_TRIES}"),
                )],
                ..ProbeResult::default()
            });
        }
    }
    let expected = cli
        .expectations
        .as_deref()
        .map(load_expectations)
        .transpose()?;
    if let Some(e) = &expected {
        let (e, w) = rerun_unexpected(&mut report, &runs, e, &cli.out, &machine)?;
        errors += e;
        warnings += w;
    }
    add_settings_probe(&mut report);
    if let Some(path) = &cli.write_expectations {
        std::fs::write(path, Expectations::write(&report))
            .with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    let flags = flags(
        &report,
        cli.baseline.as_deref(),
        cli.expectations.as_deref().zip(expected.as_ref()),
    )?;
    group_probes(&mut report);
    html::write(&cli.out, &report, &flags)?;
    write_csv(&cli.out, &report, &flags)?;
    print_summary(&report, &flags);
    println!("wrote {}", cli.out.join("index.html").display());
    println!("validation: {errors} errors, {warnings} warnings");
    Ok(if errors + warnings > 0 {
        ExitCode::from(3)
    } else {
        ExitCode::SUCCESS
    })
}

/// How many times a device's worker is started (each without the probes earlier runs
/// died in) before the device counts as crashed.
const WORKER_TRIES: usize = 8;

/// How many times an unexpected result is run again (deqp-runner's reruns).
const RERUNS: usize = 3;

/// Reads and parses the expectations file at `path`.
fn load_expectations(path: &Path) -> Result<Expectations> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    Expectations::parse(&path.display().to_string(), &text)
}

/// Runs again, [`RERUNS`] times, each device with results the expectations `e` did
/// not expect (a Crash or Flake already has its rate, and a skip is not rerun). Each
/// such result gets `runs that reproduced it` (`k of RERUNS`); one that some rerun did
/// not reproduce becomes a Flake. Returns the reruns' validation counts.
fn rerun_unexpected(
    report: &mut Report,
    runs: &[Run],
    e: &Expectations,
    out: &Path,
    machine: &str,
) -> Result<(u64, u64)> {
    let (mut errors, mut warnings) = (0, 0);
    for run in runs {
        let driver = report.driver_of(&run.id).unwrap_or_default().to_owned();
        let unexpected: Vec<(String, &'static str)> = report
            .probes
            .iter()
            .flat_map(|p| p.results.iter().map(move |r| (p, r)))
            .filter(|(_, r)| r.device == run.id)
            .filter(|(_, r)| {
                matches!(
                    r.verdict,
                    Verdict::Identical | Verdict::WithinTolerance(_) | Verdict::Different
                )
            })
            .filter(|(p, r)| {
                matches!(
                    e.judge(&p.id, r, &driver),
                    Expected::Unexpected | Expected::UnexpectedPass(_)
                )
            })
            .map(|(p, r)| (p.id.clone(), r.verdict.word()))
            .collect();
        if unexpected.is_empty() {
            continue;
        }
        eprintln!(
            "rerunning {} {RERUNS} times: {} unexpected result(s)",
            run.id,
            unexpected.len()
        );
        let mut reproduced = vec![0usize; unexpected.len()];
        for _ in 0..RERUNS {
            // A rerun that crashes reproduces nothing.
            let Ok(Worker::Done(((_, findings), e, w))) = run_worker(out, run, machine, &[], &[])
            else {
                continue;
            };
            errors += e;
            warnings += w;
            for (k, (probe, word)) in unexpected.iter().enumerate() {
                if findings
                    .iter()
                    .any(|f| &f.probe.id == probe && f.result.verdict.word() == *word)
                {
                    reproduced[k] += 1;
                }
            }
        }
        for ((probe, word), k) in unexpected.iter().zip(reproduced) {
            let Some(r) = report
                .probes
                .iter_mut()
                .filter(|p| &p.id == probe)
                .flat_map(|p| p.results.iter_mut())
                .find(|r| r.device == run.id)
            else {
                continue;
            };
            r.values
                .push(("runs that reproduced it".into(), format!("{k} of {RERUNS}")));
            if k < RERUNS {
                r.verdict = Verdict::Flake(format!(
                    "{word} on the first run, reproduced by {k} of {RERUNS} reruns"
                ));
            }
        }
    }
    Ok((errors, warnings))
}

/// One device the report probes, in a worker of its own.
#[derive(Debug, Clone)]
struct Run {
    /// Its id in the report: a driver's stable name (`lavapipe-25`), with the settings
    /// (`lavapipe-22 [LP_NATIVE_VECTOR_WIDTH=128]`); or the name of a device the system's
    /// loader offers.
    id: String,
    /// The part of the device's name the worker picks it by (`None`: the only device
    /// its driver environment leaves).
    filter: Option<String>,
    /// `NAME=VALUE[;...]` settings for the driver (`LP_NATIVE_VECTOR_WIDTH=128`).
    settings: Vec<String>,
    /// The environment that selects its driver alone ([`engine::drivers::Driver::env`]).
    driver_env: Vec<(String, String)>,
}

/// The devices to probe: each driver setup made available (`engine::drivers`), lavapipe
/// 22 again under each of `settings`, and every other device the system's loader offers
/// (`names`: a GPU, say). Without a driver list, the system's devices, lavapipe again
/// under each setting. `only` keeps those whose id or device name contains it.
fn device_runs(names: &[String], settings: &[String], only: Option<&str>) -> Result<Vec<Run>> {
    let list = engine::drivers::Drivers::locate()?;
    let current = std::env::var("LD_LIBRARY_PATH").ok();
    let mut runs = Vec::new();
    let with_settings = |runs: &mut Vec<Run>, base: Run, lavapipe: bool| {
        runs.push(base.clone());
        if lavapipe {
            for s in settings {
                runs.push(Run {
                    id: format!("{} [{s}]", base.id),
                    settings: vec![s.clone()],
                    ..base.clone()
                });
            }
        }
    };
    match &list {
        Some(list) => {
            for d in list.usable() {
                // Its driver is the only one loaded; the filter names the device it
                // offers, so `--device llvmpipe` still finds both lavapipes.
                let filter = if d.name.starts_with("lavapipe") {
                    "llvmpipe"
                } else {
                    "SwiftShader"
                };
                let base = Run {
                    id: d.name.clone(),
                    filter: Some(filter.into()),
                    settings: Vec::new(),
                    driver_env: d.env(current.as_deref()),
                };
                with_settings(&mut runs, base, d.name == "lavapipe-22");
            }
            // Devices of other drivers the system has (the list's are CPU drivers).
            for n in names
                .iter()
                .filter(|n| !n.contains("llvmpipe") && !n.to_lowercase().contains("swiftshader"))
            {
                runs.push(Run {
                    id: n.clone(),
                    filter: Some(n.clone()),
                    settings: Vec::new(),
                    driver_env: Vec::new(),
                });
            }
        }
        None => {
            for n in names {
                let base = Run {
                    id: n.clone(),
                    filter: Some(n.clone()),
                    settings: Vec::new(),
                    driver_env: Vec::new(),
                };
                with_settings(&mut runs, base, n.contains("llvmpipe"));
            }
        }
    }
    // lavapipe's name carries its vector width ("256 bits"), which the settings change:
    // find it by its driver instead.
    for r in &mut runs {
        if !r.settings.is_empty() {
            if let Some(f) = &mut r.filter {
                *f = "llvmpipe".into();
            }
        }
    }
    let only = only.map(str::to_lowercase);
    Ok(runs
        .into_iter()
        .filter(|r| {
            only.as_ref().is_none_or(|w| {
                r.id.to_lowercase().contains(w)
                    || r.filter
                        .as_ref()
                        .is_some_and(|f| f.to_lowercase().contains(w))
            })
        })
        .collect())
}

/// How a worker's run ended.
enum Worker {
    /// It finished: its device, findings and validation counts.
    Done(((Device, Vec<Finding>), u64, u64)),
    /// It died (a signal, or a status other than 0 and 3): how, and the probe it had
    /// announced last, if any.
    Died {
        how: String,
        in_probe: Option<String>,
    },
}

/// A probe the worker died in, run again alone [`RERUNS`] times: a Crash when every run
/// died, else a Flake carrying the first finished run's verdict. Returns the finding and
/// the reruns' validation counts.
fn crashed_probe(
    out: &Path,
    run: &Run,
    machine: &str,
    probe: &str,
    how: &str,
) -> (Finding, u64, u64) {
    let (mut died, mut finished, mut errors, mut warnings) = (1, None, 0, 0);
    for _ in 0..RERUNS {
        match run_worker(out, run, machine, &[], &[probe.to_owned()]) {
            Ok(Worker::Done(((_, findings), e, w))) => {
                errors += e;
                warnings += w;
                finished = finished.or(findings.into_iter().find(|f| f.probe.id == probe));
            }
            _ => died += 1,
        }
    }
    let runs = RERUNS + 1;
    let rate = format!("{died} of {runs}");
    let info = probes::ProbeInfo {
        id: probe.to_owned(),
        group: String::new(),
        description: String::new(),
    };
    let mut f = match finished {
        Some(mut f) => {
            let word = f.result.verdict.word();
            f.result.verdict = Verdict::Flake(format!(
                "the device's worker died in it on {rate} runs ({how}); the first run that \
                 finished was {word}"
            ));
            f
        }
        None => Finding {
            probe: info,
            result: ProbeResult {
                device: run.id.clone(),
                verdict: Verdict::Crash(format!(
                    "the device's worker died in it on all {runs} runs: {how}"
                )),
                ..ProbeResult::default()
            },
            measured: Vec::new(),
        },
    };
    f.result.values.push(("tries that died".into(), rate));
    (f, errors, warnings)
}

/// Runs one device in a subprocess, leaving out the probes `skip` (or running `only`
/// them, when not empty).
fn run_worker(
    out: &Path,
    run: &Run,
    machine: &str,
    skip: &[String],
    only: &[String],
) -> Result<Worker> {
    let exe = std::env::current_exe().context("finding this executable")?;
    let mut cmd = Command::new(exe);
    cmd.args(["--worker", "--id", &run.id, "--machine", machine, "--out"])
        .arg(out);
    for p in skip {
        cmd.args(["--skip-probe", p]);
    }
    for p in only {
        cmd.args(["--only-probe", p]);
    }
    if let Some(f) = &run.filter {
        cmd.args(["--device", f]);
    }
    // The driver alone, and no device filter from the environment.
    cmd.envs(run.driver_env.iter().cloned())
        .env_remove(engine::context::DEVICE_ENV);
    for s in &run.settings {
        for kv in s.split(';').filter(|kv| !kv.trim().is_empty()) {
            let (k, v) = kv
                .split_once('=')
                .ok_or_else(|| anyhow!("setting `{kv}` is not NAME=VALUE"))?;
            cmd.env(k.trim(), v.trim());
        }
    }
    let output = cmd.output().context("starting the worker")?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    if !output.status.success() && output.status.code() != Some(3) {
        let in_probe = stderr
            .lines()
            .rev()
            .find_map(|l| l.strip_prefix("probe start: "))
            .map(str::to_owned);
        let last = stderr
            .lines()
            .rev()
            .find(|l| !l.starts_with("probe start: "))
            .unwrap_or("");
        return Ok(Worker::Died {
            how: format!(
                "{}{}",
                output.status,
                if last.is_empty() {
                    String::new()
                } else {
                    format!(": {last}")
                }
            ),
            in_probe,
        });
    }
    let counts = stdout
        .lines()
        .rev()
        .find_map(parse_validation)
        .ok_or_else(|| anyhow!("worker printed no validation line"))?;
    let path = worker_file(out, &run.id);
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let part: Report =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    std::fs::remove_file(&path).ok();
    let device = part
        .devices
        .into_iter()
        .next()
        .ok_or_else(|| anyhow!("{}: no device", path.display()))?;
    let findings = part
        .probes
        .into_iter()
        .flat_map(|p| {
            let info = probes::ProbeInfo {
                id: p.id,
                group: p.group,
                description: p.description,
            };
            p.results.into_iter().map(move |result| Finding {
                probe: info.clone(),
                result,
                measured: Vec::new(),
            })
        })
        .collect();
    Ok(Worker::Done(((device, findings), counts.0, counts.1)))
}

fn parse_validation(line: &str) -> Option<(u64, u64)> {
    let rest = line.strip_prefix("validation: ")?;
    let mut it = rest.split_whitespace();
    let e = it.next()?.parse().ok()?;
    it.next();
    let w = it.next()?.parse().ok()?;
    Some((e, w))
}

fn worker_file(out: &Path, id: &str) -> PathBuf {
    out.join(format!(".worker-{}.json", slug(id)))
}

/// The worker: one device, every probe, a partial report for the parent.
fn worker(cli: &Cli) -> Result<ExitCode> {
    let name = cli.device.as_deref();
    let id = cli
        .id
        .clone()
        .or_else(|| name.map(str::to_owned))
        .ok_or_else(|| anyhow!("--worker needs --id or --device"))?;
    std::fs::create_dir_all(&cli.out)?;
    probes::set_worker_plan(probes::WorkerPlan {
        announce: true,
        skip: cli.skip_probes.clone(),
        only: (!cli.only_probes.is_empty()).then(|| cli.only_probes.clone()),
    });
    let ctx = Context::new(&validation_desc("driver_report worker", name))
        .with_context(|| format!("creating a context on {}", name.unwrap_or(&id)))?;
    let mut findings = run_probes(Target::Vulkan { ctx: &ctx, id: &id }, &cli.out);
    findings.retain(|f| f.result.verdict != Verdict::Skipped(probes::NOT_IN_PLAN.into()));
    let settings: Vec<String> = std::env::vars()
        .filter(|(k, _)| k.starts_with("LP_") || k.starts_with("GALLIUM_"))
        .map(|(k, v)| format!("{k}={v}"))
        .collect();
    let mut properties = properties(&ctx, &findings);
    // Validation messages go in the device's table, each by its VUID, so the report
    // shows what a run's `validation:` count is made of.
    let messages = ctx.validation().messages();
    if !messages.is_empty() {
        let vuids: Vec<String> = messages.iter().map(|m| probes::vuid(m)).collect();
        let c = ctx.validation().counts();
        properties.push(Property {
            name: "(validation messages)".into(),
            reported: format!("{} errors, {} warnings", c.errors, c.warnings),
            note: vuids.join("; "),
            ..Property::default()
        });
    }
    let device = Device {
        id: id.clone(),
        name: ctx.info().name.clone(),
        driver: ctx.info().driver.clone(),
        machine: cli.machine.clone().unwrap_or_else(host_name),
        settings,
        properties,
    };
    let mut part = Report {
        version: FORMAT_VERSION,
        ..Report::default()
    };
    absorb(&mut part, (device, findings));
    let path = worker_file(&cli.out, &id);
    std::fs::write(&path, serde_json::to_string(&part)?)
        .with_context(|| format!("writing {}", path.display()))?;
    let c = ctx.validation().counts();
    drop(ctx);
    println!("validation: {} errors, {} warnings", c.errors, c.warnings);
    Ok(ExitCode::SUCCESS)
}

/// The technique worker: one technique picture on one device, written as a PNG; the
/// validation line last, as the device worker prints it.
fn technique_worker(cli: &Cli) -> Result<ExitCode> {
    let id = cli.technique.as_deref().unwrap_or_default();
    let t = probes::technique::ALL
        .into_iter()
        .find(|t| t.id() == id)
        .ok_or_else(|| anyhow!("no technique picture `{id}`"))?;
    let name = cli
        .device
        .as_deref()
        .ok_or_else(|| anyhow!("--technique needs --device"))?;
    let ctx = Context::new(&validation_desc("driver_report technique", Some(name)))
        .with_context(|| format!("creating a context on {name}"))?;
    let (w, h) = probes::technique::SIZE;
    let passes = probes::technique::render_device_passes(&ctx, t, w, h)?;
    let (passes, rgba) = probes::technique::split_picture(t, passes)?;
    image::save_buffer(&cli.out, &rgba, w, h, image::ColorType::Rgba8)
        .with_context(|| format!("writing {}", cli.out.display()))?;
    probes::technique::write_passes(&cli.out, &passes)?;
    Ok(end_child(ctx))
}

/// How a probe's own process ends: the context dropped (its destruction validated too),
/// each validation message by VUID, the validation line last, status 3 when there was
/// any message.
fn end_child(ctx: Context) -> ExitCode {
    let counter = ctx.validation();
    drop(ctx);
    for m in counter.messages() {
        println!("validation message: {}", probes::vuid(&m));
    }
    let c = counter.counts();
    println!("validation: {} errors, {} warnings", c.errors, c.warnings);
    if c.errors + c.warnings > 0 {
        ExitCode::from(3)
    } else {
        ExitCode::SUCCESS
    }
}

/// The workaround worker: one workaround probe on one device; prints `pixels right: K
/// of N`, the validation messages by VUID, and the validation line last.
fn workaround_worker(cli: &Cli) -> Result<ExitCode> {
    let id = cli.workaround.as_deref().unwrap_or_default();
    if !probes::workaround::ALL.contains(&id) {
        bail!("no workaround probe `{id}`");
    }
    let name = cli
        .device
        .as_deref()
        .ok_or_else(|| anyhow!("--workaround needs --device"))?;
    let ctx = Context::new(&validation_desc("driver_report workaround", Some(name)))
        .with_context(|| format!("creating a context on {name}"))?;
    let (right, all) = probes::workaround::unwritten_binding(&ctx)?;
    println!("pixels right: {right} of {all}");
    Ok(end_child(ctx))
}

fn run_probes(target: Target<'_>, dir: &Path) -> Vec<Finding> {
    let mut f = probes::measure::run(target, dir);
    let model = probes::measure::model_rules(&f);
    f.extend(probes::pictures::run(target, dir, model));
    f.extend(probes::depth::run(target, dir));
    f.extend(probes::seams::run(target, dir));
    f.extend(probes::workaround::run(target));
    f
}

/// deqp-runner's status of a result: `Pass` (identical, or within the stated tolerance,
/// with no validation message), `Fail`, `Crash`, `Flake`, `Skip`; a listed expectation
/// turns a different result's `Fail` into `ExpectedFail`.
fn status(r: &driver_report::model::ProbeResult, expected: bool) -> &'static str {
    // Validation messages fail a probe whatever it rendered.
    if !r.validation.is_empty()
        && matches!(r.verdict, Verdict::Identical | Verdict::WithinTolerance(_))
    {
        return "Fail";
    }
    match (&r.verdict, expected) {
        (Verdict::Identical | Verdict::WithinTolerance(_), _) => "Pass",
        (Verdict::Different, true) => "ExpectedFail",
        (Verdict::Different, false) => "Fail",
        (Verdict::Crash(_), _) => "Crash",
        (Verdict::Flake(_), _) => "Flake",
        (Verdict::Skipped(_), _) => "Skip",
    }
}

/// Writes `results.csv` (every result: `probe,device,status,detail`) and `failures.csv`
/// (those neither `Pass`, `Skip` nor `ExpectedFail`) beside report.json, as deqp-runner
/// does. The detail is the tolerance, the reason, the crash rate, or a difference's
/// re-run with the device's measured parameters.
fn write_csv(dir: &Path, report: &Report, flags: &html::Flags) -> Result<()> {
    let quote = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
    let (mut all, mut failures) = (
        String::from("probe,device,status,detail\n"),
        String::from("probe,device,status,detail\n"),
    );
    for p in &report.probes {
        for r in &p.results {
            let expected = flags
                .expected
                .contains_key(&(p.id.clone(), r.device.clone()));
            let st = status(r, expected);
            let detail = match &r.verdict {
                Verdict::WithinTolerance(t) => t.clone(),
                Verdict::Skipped(w) | Verdict::Crash(w) | Verdict::Flake(w) => w.clone(),
                _ => r.model.as_ref().map_or(String::new(), |m| m.verdict()),
            };
            let rate = baseline::rate_of(r);
            let detail = match (&r.verdict, rate.as_str()) {
                (Verdict::Different, k) if k != "-" => {
                    let runs = format!("reproduced by {k} reruns");
                    [detail, runs]
                        .join("; ")
                        .trim_start_matches("; ")
                        .to_owned()
                }
                _ => detail,
            };
            let detail = if r.validation.is_empty() {
                detail
            } else {
                let v = format!("validation: {}", r.validation.join(" "));
                [v, detail].join("; ").trim_end_matches("; ").to_owned()
            };
            let line = format!(
                "{},{},{st},{}\n",
                quote(&p.id),
                quote(&r.device),
                quote(&detail)
            );
            all.push_str(&line);
            if !["Pass", "Skip", "ExpectedFail"].contains(&st) {
                failures.push_str(&line);
            }
        }
    }
    for (name, text) in [("results.csv", all), ("failures.csv", failures)] {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// Reads a failures.csv written by [`write_csv`]: `(probe, device)` to status. `name`
/// names the file in errors, with the line.
fn parse_failures(
    name: &str,
    text: &str,
) -> Result<std::collections::HashMap<(String, String), String>> {
    let mut out = std::collections::HashMap::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        // "probe","device",Status,"detail": the first two fields are quoted, no commas.
        let fields: Vec<&str> = line.splitn(4, ',').collect();
        let unquote = |f: &str| f.trim().trim_matches('"').to_string();
        let [probe, device, status, _] = fields[..] else {
            return Err(anyhow!(
                "{name}:{}: expected `probe,device,status,detail`, got `{line}`",
                i + 1
            ));
        };
        out.insert((unquote(probe), unquote(device)), status.trim().to_string());
    }
    Ok(out)
}

/// Puts each group's probes together, groups in the order they first appear and probes
/// in their order within a group, so the summary shows each group once.
fn group_probes(report: &mut Report) {
    let mut order: Vec<String> = Vec::new();
    for p in &report.probes {
        if !order.contains(&p.group) {
            order.push(p.group.clone());
        }
    }
    report
        .probes
        .sort_by_key(|p| order.iter().position(|g| g == &p.group));
}

/// Adds a device and its findings to `report`.
fn absorb(report: &mut Report, (device, findings): (Device, Vec<Finding>)) {
    report.devices.push(device);
    for f in findings {
        match report.probes.iter_mut().find(|p| p.id == f.probe.id) {
            Some(p) => {
                // A crashed probe's finding carries only its id.
                if p.group.is_empty() {
                    p.group = f.probe.group;
                    p.description = f.probe.description;
                }
                p.results.push(f.result)
            }
            None => report.probes.push(Probe {
                id: f.probe.id,
                group: f.probe.group,
                description: f.probe.description,
                results: vec![f.result],
            }),
        }
    }
}

/// The formats whose features the report lists: the ones the engine and samples use.
const FORMATS: [vk::Format; 9] = [
    vk::Format::R8G8B8A8_SRGB,
    vk::Format::R8G8B8A8_UNORM,
    vk::Format::B8G8R8A8_SRGB,
    vk::Format::R32_SFLOAT,
    vk::Format::R32G32B32A32_SFLOAT,
    vk::Format::D16_UNORM,
    vk::Format::X8_D24_UNORM_PACK32,
    vk::Format::D24_UNORM_S8_UINT,
    vk::Format::D32_SFLOAT,
];

/// The reported properties that govern rasterisation and sampling, each with what the
/// probes measured (flagged where they disagree).
fn properties(ctx: &Context, findings: &[Finding]) -> Vec<Property> {
    let l = &ctx.info().limits;
    let b = |v: vk::Bool32| (v == vk::TRUE).to_string();
    let mut out: Vec<(String, String)> = vec![
        (
            "subPixelPrecisionBits".into(),
            l.sub_pixel_precision_bits.to_string(),
        ),
        (
            "subTexelPrecisionBits".into(),
            l.sub_texel_precision_bits.to_string(),
        ),
        (
            "mipmapPrecisionBits".into(),
            l.mipmap_precision_bits.to_string(),
        ),
        (
            "viewportSubPixelBits".into(),
            l.viewport_sub_pixel_bits.to_string(),
        ),
        ("lineWidthRange".into(), format!("{:?}", l.line_width_range)),
        (
            "lineWidthGranularity".into(),
            l.line_width_granularity.to_string(),
        ),
        ("strictLines".into(), b(l.strict_lines)),
        (
            "standardSampleLocations".into(),
            b(l.standard_sample_locations),
        ),
        ("pointSizeRange".into(), format!("{:?}", l.point_size_range)),
        (
            "pointSizeGranularity".into(),
            l.point_size_granularity.to_string(),
        ),
        (
            "maxSamplerLodBias".into(),
            l.max_sampler_lod_bias.to_string(),
        ),
        (
            "maxSamplerAnisotropy".into(),
            l.max_sampler_anisotropy.to_string(),
        ),
        ("timestampPeriod".into(), l.timestamp_period.to_string()),
        (
            "framebufferColorSampleCounts".into(),
            format!("{:?}", l.framebuffer_color_sample_counts),
        ),
        (
            "framebufferDepthSampleCounts".into(),
            format!("{:?}", l.framebuffer_depth_sample_counts),
        ),
        (
            "sampledImageColorSampleCounts".into(),
            format!("{:?}", l.sampled_image_color_sample_counts),
        ),
    ];
    let caps = engine::executor::device_caps(ctx, FORMATS);
    for f in FORMATS {
        let features = caps
            .format_features
            .get(&f)
            .copied()
            .unwrap_or(vk::FormatFeatureFlags2::empty());
        out.push((
            format!("optimalTilingFeatures({f:?})"),
            format!("{features:?}"),
        ));
    }
    let mut props: Vec<Property> = out
        .into_iter()
        .map(|(name, reported)| Property {
            name,
            reported,
            ..Property::default()
        })
        .collect();
    for f in findings {
        for (name, measured) in &f.measured {
            let note = format!("measured by {}", f.probe.id);
            match props.iter_mut().find(|p| &p.name == name) {
                Some(p) => {
                    p.agrees = Some(p.reported == *measured);
                    p.measured = Some(measured.clone());
                    p.note = note;
                }
                None => props.push(Property {
                    name: name.clone(),
                    reported: "(not reported)".into(),
                    measured: Some(measured.clone()),
                    agrees: None,
                    note,
                }),
            }
        }
    }
    props
}

/// The reference reports nothing: its properties are what its probes measured.
fn measured_only(findings: &[Finding]) -> Vec<Property> {
    findings
        .iter()
        .flat_map(|f| {
            f.measured.iter().map(move |(name, value)| Property {
                name: name.clone(),
                reported: "(not reported)".into(),
                measured: Some(value.clone()),
                agrees: None,
                note: format!("measured by {}", f.probe.id),
            })
        })
        .collect()
}

/// One probe comparing each lavapipe setting with the native run: the probes whose
/// results differ between them, or that they agree.
fn add_settings_probe(report: &mut Report) {
    let variants: Vec<(String, String)> = report
        .devices
        .iter()
        .filter(|d| !d.settings.is_empty() && d.id.contains(" ["))
        .filter_map(|d| Some((d.id.split(" [").next()?.to_owned(), d.id.clone())))
        .collect();
    if variants.is_empty() {
        return;
    }
    let mut results = Vec::new();
    for (base, variant) in variants {
        let mut differ = Vec::new();
        let mut compared = 0;
        for p in &report.probes {
            let find = |id: &str| p.results.iter().find(|r| r.device == id);
            if let (Some(a), Some(b)) = (find(&base), find(&variant)) {
                compared += 1;
                if a.verdict != b.verdict || a.stats != b.stats || a.values != b.values {
                    differ.push(p.id.clone());
                }
            }
        }
        let verdict = if differ.is_empty() {
            Verdict::Identical
        } else {
            Verdict::Different
        };
        results.push(ProbeResult {
            device: variant.clone(),
            verdict,
            values: vec![
                ("against".into(), base.clone()),
                ("probes compared".into(), compared.to_string()),
                ("probes that differ".into(), differ.len().to_string()),
                (
                    "which".into(),
                    if differ.is_empty() {
                        "none: the two settings agree on every probe".into()
                    } else {
                        differ.join(", ")
                    },
                ),
            ],
            ..ProbeResult::default()
        });
    }
    report.probes.push(Probe {
        id: "settings/lavapipe".into(),
        group: "Settings".into(),
        description: "Each extra lavapipe setting against the native run: every probe's verdict, statistics and values compared.".into(),
        results,
    });
}

/// Baseline changes and expectations, as the page shows them.
fn flags(
    report: &Report,
    baseline: Option<&Path>,
    expectations: Option<(&Path, &Expectations)>,
) -> Result<html::Flags> {
    let mut flags = html::Flags::default();
    let driver_of = |device: &str| report.driver_of(device).unwrap_or_default();
    // A listed flake's outcome varies from run to run: it is not a change.
    let flaky = |probe: &str, device: &str| {
        expectations.is_some_and(|(_, e)| e.is_flaky(probe, device, driver_of(device)))
    };
    // Expectations first: a baseline of failures.csv compares statuses as written,
    // where a known difference is ExpectedFail.
    if let Some((path, e)) = expectations {
        let mut unexpected = Vec::new();
        for p in &report.probes {
            for r in &p.results {
                match e.judge(&p.id, r, driver_of(&r.device)) {
                    Expected::Fine => {}
                    Expected::Known(why) => {
                        flags.expected.insert((p.id.clone(), r.device.clone()), why);
                    }
                    Expected::Unexpected => {
                        unexpected.push(format!("{} on {}: {}", p.id, r.device, r.verdict.word()))
                    }
                    Expected::UnexpectedPass(why) => {
                        unexpected.push(format!("{} on {}: {why}", p.id, r.device))
                    }
                }
            }
        }
        println!(
            "expectations {}: {} unexpected",
            path.display(),
            unexpected.len()
        );
        for u in unexpected {
            println!("  unexpected: {u}");
        }
    }
    if let Some(path) = baseline.filter(|p| p.extension().is_some_and(|e| e == "csv")) {
        // An earlier failures.csv, as deqp-runner takes one: each result is a known
        // failure (listed with the same status), a new one, or fixed (listed, now not
        // failing).
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let listed = parse_failures(&path.display().to_string(), &text)?;
        let mut tally: std::collections::BTreeMap<&str, usize> = Default::default();
        for p in &report.probes {
            for r in &p.results {
                let key = (p.id.clone(), r.device.clone());
                let now = status(r, flags.expected.contains_key(&key));
                let failing = !["Pass", "Skip", "ExpectedFail"].contains(&now);
                let change = match (listed.get(&key), failing) {
                    (Some(was), true) if was == now => "known",
                    (None, false) => continue,
                    _ if flaky(&p.id, &r.device) => "known flake",
                    // A crash and a flake are one standing (the rate varies).
                    (Some(was), true)
                        if ["Crash", "Flake"].contains(&was.as_str())
                            && ["Crash", "Flake"].contains(&now) =>
                    {
                        "known"
                    }
                    (Some(_), true) => "changed",
                    (Some(_), false) => "fixed",
                    (None, true) => "new failure",
                };
                *tally.entry(change).or_insert(0) += 1;
                flags.status.insert(key, change.to_string());
            }
        }
        let parts: Vec<String> = tally.iter().map(|(c, n)| format!("{n} {c}")).collect();
        println!("baseline {}: {}", path.display(), parts.join(", "));
    } else if let Some(path) = baseline {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let old: Report =
            serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
        let mut changes = baseline::compare(&old, report);
        for (k, c) in changes.iter_mut() {
            if *c != baseline::Change::Unchanged && flaky(&k.0, &k.1) {
                *c = baseline::Change::KnownFlake;
            }
        }
        let tally = baseline::tally(&changes);
        for (k, c) in changes {
            flags.status.insert(k, c.to_string());
        }
        let parts: Vec<String> = tally.iter().map(|(c, n)| format!("{n} {c}")).collect();
        println!("baseline {}: {}", path.display(), parts.join(", "));
    }
    Ok(flags)
}

fn print_summary(report: &Report, _flags: &html::Flags) {
    for d in &report.devices {
        let mut counts = [0usize; 6];
        for p in &report.probes {
            for r in p.results.iter().filter(|r| r.device == d.id) {
                counts[match r.verdict {
                    Verdict::Identical => 0,
                    Verdict::WithinTolerance(_) => 1,
                    Verdict::Different => 2,
                    Verdict::Skipped(_) => 3,
                    Verdict::Crash(_) => 4,
                    Verdict::Flake(_) => 5,
                }] += 1;
            }
        }
        println!(
            "{}: {} identical, {} within tolerance, {} different, {} skipped, {} crash, {} flake",
            d.id, counts[0], counts[1], counts[2], counts[3], counts[4], counts[5]
        );
        for p in d.properties.iter().filter(|p| p.measured.is_some()) {
            let flag = if p.agrees == Some(false) {
                "  (disagrees)"
            } else {
                ""
            };
            println!(
                "  {}: reported {}, measured {}{flag}",
                p.name,
                p.reported,
                p.measured.as_deref().unwrap_or("")
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// merge

fn merge_command(
    reports: &[PathBuf],
    baseline: Option<&Path>,
    expectations: Option<&Path>,
    out: &Path,
) -> Result<ExitCode> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut loaded: Vec<Report> = Vec::new();
    for (i, path) in reports.iter().enumerate() {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let mut r: Report =
            serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
        // A device id an earlier report has too (the same GPU model on two machines):
        // its images get a prefix, so they do not overwrite the earlier ones.
        let seen: Vec<String> = loaded
            .iter()
            .flat_map(|l| l.devices.iter().map(|d| d.id.clone()))
            .collect();
        let prefix = format!("{}-{i}--", slug(r.machines.first().map_or("report", |m| m)));
        // The images live beside each report.json: copy them beside the merged page.
        let dir = path.parent().unwrap_or(Path::new("."));
        for p in &mut r.probes {
            for res in &mut p.results {
                let clash = seen.contains(&res.device);
                // The re-run's images too (`model`), which the page shows as well.
                let model = res.model.iter_mut().flat_map(|m| m.images.iter_mut());
                for img in res.images.iter_mut().chain(model) {
                    let from = dir.join(&img.file);
                    if clash {
                        img.file = format!("{prefix}{}", img.file);
                    }
                    let to = out.join(&img.file);
                    if from != to && from.exists() {
                        std::fs::copy(&from, &to)
                            .with_context(|| format!("copying {}", from.display()))?;
                    }
                }
            }
        }
        loaded.push(r);
    }
    let mut merged = baseline::merge(&loaded)?;
    let expected = expectations.map(load_expectations).transpose()?;
    let flags = flags(&merged, baseline, expectations.zip(expected.as_ref()))?;
    group_probes(&mut merged);
    html::write(out, &merged, &flags)?;
    write_csv(out, &merged, &flags)?;
    println!(
        "merged {} reports: {} devices, {} probes; wrote {}",
        loaded.len(),
        merged.devices.len(),
        merged.probes.len(),
        out.join("index.html").display()
    );
    Ok(ExitCode::SUCCESS)
}
