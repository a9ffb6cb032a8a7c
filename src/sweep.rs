//! Parameter sweeps from the facade: a study (file or command line) against its model, run on
//! one compiled `design::Simulator` in parallel, streamed as a summary CSV (and,
//! on request, every point's trajectory), sharded for a cluster and merged back.

use crate::Derived;
use design::{
    Column, SimulateError, Simulation, Simulator, SimulatorConfig, Study, SummaryLayout,
    SweepObserver, SweepOptions, SweepOutcome,
};
use std::fmt::Write as _;
use std::io::Write;

/// How to run a sweep.
#[derive(Debug, Clone, Default)]
pub struct SweepSettings {
    /// Run only shard `K` of `N` (`--shard K/N`): a contiguous slice of the points.
    pub shard: Option<(usize, usize)>,
    /// Threads and chunk size.
    pub options: SweepOptions,
    /// Compile settings (back end, fused stages).
    pub simulator: SimulatorConfig,
    /// Also write every point's trajectory, long format (`point,t [s],…`).
    pub trajectories: bool,
    /// Also write every point's trajectory as its own CSV (`point-00042.csv`, the CSV of
    /// `hydrobond simulate`) into this directory, which must exist.
    pub trajectory_dir: Option<std::path::PathBuf>,
    /// Keep this output of every point for an overlay plot.
    pub overlay: Option<String>,
}

/// What a sweep did.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// Points run, failed, cancelled.
    pub outcome: SweepOutcome,
    /// The points this run covered (a shard's slice, or all).
    pub range: std::ops::Range<usize>,
    /// The study's points in all.
    pub total: usize,
    /// The overlay plot, when asked for and at least one point succeeded.
    pub overlay: Option<String>,
}

/// Why a sweep could not run or go on (a failing point is a row, not this).
#[derive(Debug, thiserror::Error)]
pub enum SweepFailure {
    /// The study and the model do not fit, or a setting is wrong (usage).
    #[error("{0}")]
    Usage(String),
    /// Compiling the model failed.
    #[error("{0}")]
    Compile(SimulateError),
    /// An output could not be written.
    #[error("{0}")]
    Io(String),
}

/// The first line of a summary: the study's fingerprint and what the file covers. A merge
/// checks it and an unsharded run and a merge write the same one.
fn first_line(study: &Study, shard: Option<((usize, usize), &std::ops::Range<usize>)>) -> String {
    let fp = study.fingerprint();
    match shard {
        None => format!("# hydrobond sweep: study {fp}, {} points\n", study.len()),
        Some(((k, n), range)) => format!(
            "# hydrobond sweep: study {fp}, shard {k}/{n}, points {}..{} of {}\n",
            range.start,
            range.end,
            study.len()
        ),
    }
}

/// A number for a legend: 3 significant digits, SI.
fn short(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e4).contains(&a) {
        format!("{v:.3e}")
    } else {
        let text = format!("{v:.4}");
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// The physical check of a point's parameter values ([`crate::check_physical`]), when the
/// study varies a parameter it can find fault with: a point with `B = 0` fails with the
/// element named instead of giving numbers.
#[allow(clippy::type_complexity)]
fn physical_check<'a>(
    derived: &'a Derived,
    study: &'a Study,
) -> Option<Box<dyn Fn(&[f64]) -> Option<String> + Sync + 'a>> {
    let relevant = crate::physical_parameters(&derived.checked.graph);
    let varied: Vec<(usize, &str)> = study
        .axes()
        .iter()
        .enumerate()
        .filter_map(|(i, a)| match &a.target {
            design::Target::Parameter(name) => Some((i, name.as_str())),
            design::Target::Initial(_) => None,
        })
        .collect();
    if !varied.iter().any(|(_, name)| relevant.contains(*name)) {
        return None;
    }
    Some(Box::new(move |values: &[f64]| {
        let overrides = varied
            .iter()
            .filter_map(|&(i, name)| Some((name.to_string(), *values.get(i)?)))
            .collect();
        let faults = crate::check_physical(&derived.checked.graph, &overrides).err()?;
        let messages: Vec<String> = faults.iter().map(ToString::to_string).collect();
        Some(messages.join("; "))
    }))
}

/// Run `study` (already resolved against `derived`'s state model), writing the summary CSV to
/// `summary` chunk by chunk (so a cancelled sweep leaves the finished points written) and,
/// with [`SweepSettings::trajectories`], every point's trajectory to `trajectories`.
///
/// # Errors
/// [`SweepFailure::Usage`] for a bad shard or an unknown output, [`SweepFailure::Compile`],
/// [`SweepFailure::Io`] when a write fails.
pub fn sweep(
    derived: &Derived,
    study: &Study,
    settings: &SweepSettings,
    summary: &mut dyn Write,
    mut trajectories: Option<&mut dyn Write>,
    observer: &dyn SweepObserver,
) -> Result<SweepReport, SweepFailure> {
    let range = match settings.shard {
        None => 0..study.len(),
        Some((k, n)) => study.shard(k, n).ok_or_else(|| {
            SweepFailure::Usage(format!(
                "--shard {k}/{n}: the shard must be 0 ≤ K < N (here K = {k}, N = {n})"
            ))
        })?,
    };
    let simulator =
        Simulator::new(&derived.state, &settings.simulator).map_err(SweepFailure::Compile)?;
    let axes = study
        .axes()
        .iter()
        .map(|a| (a.target.name().to_string(), a.unit()))
        .collect();
    let outputs: Vec<String> = if study.outputs().is_empty() {
        derived
            .state
            .states
            .iter()
            .map(|s| s.name.clone())
            .collect()
    } else {
        study.outputs().to_vec()
    };
    let layout = SummaryLayout::new(&simulator, axes, &outputs, Default::default())
        .map_err(|e| SweepFailure::Usage(e.to_string()))?;
    let overlay_column = match &settings.overlay {
        None => None,
        Some(name) => Some(column_of(simulator.columns(), name)?),
    };
    let io = |e: std::io::Error| SweepFailure::Io(format!("cannot write the sweep's output: {e}"));
    let shard = settings.shard.map(|s| (s, &range));
    summary
        .write_all(first_line(study, shard).as_bytes())
        .and_then(|()| summary.write_all(layout.header().as_bytes()))
        .map_err(io)?;
    if let Some(out) = trajectories.as_deref_mut() {
        out.write_all(trajectory_header(simulator.columns()).as_bytes())
            .map_err(io)?;
    }
    struct Kept {
        row: String,
        trajectory: Option<String>,
        own_file: Option<String>,
        overlay: Option<(String, Vec<f64>, Vec<f64>)>,
    }
    let label = |values: &[f64]| -> String {
        study
            .axes()
            .iter()
            .zip(values.iter().copied())
            .map(|(a, v)| {
                let unit = a.unit();
                let sep = if unit.is_empty() { "" } else { " " };
                format!("{} = {}{sep}{unit}", a.target.name(), short(v))
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let physical = physical_check(derived, study);
    let reduce = |point: &design::Point, result: Result<Simulation, SimulateError>| {
        let k = point.index;
        let result = match physical.as_ref().and_then(|check| check(&point.values)) {
            Some(fault) => Err(SimulateError::Config(fault)),
            None => result,
        };
        let (row, ok) = layout.row(k, &point.values, &result);
        let sim = result.ok();
        let trajectory = settings
            .trajectories
            .then(|| sim.as_ref().map(|s| trajectory_rows(k, s)))
            .flatten();
        let own_file = settings
            .trajectory_dir
            .as_ref()
            .and_then(|_| sim.as_ref().map(Simulation::to_csv));
        let overlay = overlay_column.and_then(|c| {
            sim.as_ref().map(|s| {
                (
                    label(&point.values),
                    s.times.clone(),
                    s.rows().map(|r| r[c]).collect(),
                )
            })
        });
        (
            Kept {
                row,
                trajectory,
                own_file,
                overlay,
            },
            ok,
        )
    };
    let mut curves: Vec<(String, Vec<f64>, Vec<f64>)> = Vec::new();
    let digits = study.len().saturating_sub(1).to_string().len().max(5);
    let sink = |k: usize, kept: Kept| -> Result<(), std::io::Error> {
        summary.write_all(kept.row.as_bytes())?;
        if let (Some(dir), Some(text)) = (&settings.trajectory_dir, &kept.own_file) {
            let file = dir.join(format!("point-{k:0digits$}.csv"));
            crate::output::write_whole(&file, text.as_bytes()).map_err(std::io::Error::other)?;
        }
        if let (Some(out), Some(text)) = (trajectories.as_deref_mut(), &kept.trajectory) {
            out.write_all(text.as_bytes())?;
        }
        if let Some(curve) = kept.overlay {
            curves.push(curve);
        }
        Ok(())
    };
    let outcome = design::run_study(
        &simulator,
        study,
        range.clone(),
        reduce,
        sink,
        &settings.options,
        observer,
    )
    .map_err(|e| match e {
        design::SweepError::Sink(e) => io(e),
        other => SweepFailure::Usage(other.to_string()),
    })?;
    summary.flush().map_err(io)?;
    let overlay = match (&settings.overlay, curves.first()) {
        (Some(name), Some((_, times, _))) => {
            let unit = simulator
                .columns()
                .iter()
                .find(|c| &c.name == name)
                .map(|c| c.unit.as_str())
                .unwrap_or_default();
            let variable = report::Series {
                name,
                unit,
                values: &[],
            };
            let plotted: Vec<report::Curve<'_>> = curves
                .iter()
                .map(|(label, _, values)| report::Curve { label, values })
                .collect();
            let title = format!("{name}: {} points", curves.len());
            Some(
                report::overlay_svg(&title, variable, times, &plotted)
                    .map_err(|e| SweepFailure::Io(e.to_string()))?,
            )
        }
        _ => None,
    };
    Ok(SweepReport {
        outcome,
        range,
        total: study.len(),
        overlay,
    })
}

fn column_of(columns: &[Column], name: &str) -> Result<usize, SweepFailure> {
    columns.iter().position(|c| c.name == name).ok_or_else(|| {
        let known: Vec<&str> = columns.iter().map(|c| c.name.as_str()).collect();
        SweepFailure::Usage(format!(
            "--plot-var: no output `{name}`{} (outputs: {})",
            expr::suggest::did_you_mean(&expr::suggest::suggest(name, known.iter().copied())),
            known.join(", ")
        ))
    })
}

fn trajectory_header(columns: &[Column]) -> String {
    let mut out = String::from("point,t [s]");
    for c in columns {
        if c.unit.is_empty() {
            let _ = write!(out, ",{}", c.name);
        } else {
            let _ = write!(out, ",{} [{}]", c.name, c.unit);
        }
    }
    out.push('\n');
    out
}

fn trajectory_rows(k: usize, sim: &Simulation) -> String {
    let mut out = String::new();
    for (t, row) in sim.times.iter().zip(sim.rows()) {
        let _ = write!(out, "{k},{t}");
        for v in row {
            let _ = write!(out, ",{v}");
        }
        out.push('\n');
    }
    out
}

/// Why shard parts could not be merged.
#[derive(Debug, thiserror::Error)]
#[error("{part}: {reason}")]
pub struct MergeError {
    /// The part at fault.
    pub part: String,
    /// Why.
    pub reason: String,
}

/// The parsed first line of a shard part.
struct PartHead {
    fingerprint: String,
    shard: (usize, usize),
    total: usize,
}

fn part_head(name: &str, line: &str) -> Result<PartHead, MergeError> {
    let bad = || MergeError {
        part: name.to_string(),
        reason: format!(
            "does not start with a shard line (`# hydrobond sweep: study …, shard K/N, points a..b of n`): `{}`",
            line.chars().take(120).collect::<String>()
        ),
    };
    let rest = line
        .strip_prefix("# hydrobond sweep: study ")
        .ok_or_else(bad)?;
    let (fingerprint, rest) = rest.split_once(", shard ").ok_or_else(bad)?;
    let (shard, rest) = rest.split_once(", points ").ok_or_else(bad)?;
    let (k, n) = shard.split_once('/').ok_or_else(bad)?;
    let (_, total) = rest.split_once(" of ").ok_or_else(bad)?;
    let parse = |s: &str| s.trim().parse::<usize>().map_err(|_| bad());
    Ok(PartHead {
        fingerprint: fingerprint.to_string(),
        shard: (parse(k)?, parse(n)?),
        total: parse(total)?,
    })
}

/// Join the summaries of shards `0/N … (N−1)/N` of one study (`(name, text)` in any order)
/// into exactly the summary an unsharded run writes; also gives how many points failed.
///
/// # Errors
/// A part without a shard line, parts of different studies (fingerprints), of different
/// shard counts or headers, a missing or repeated shard.
pub fn merge(parts: &[(String, String)]) -> Result<(String, usize), MergeError> {
    let mut heads = Vec::with_capacity(parts.len());
    for (name, text) in parts {
        let first = text.lines().next().unwrap_or_default();
        heads.push((part_head(name, first)?, name, text));
    }
    let Some((first, first_name, first_text)) = heads.first() else {
        return Err(MergeError {
            part: "merge".into(),
            reason: "no parts given".into(),
        });
    };
    let header = first_text.lines().nth(1).unwrap_or_default().to_string();
    let n = first.shard.1;
    let mut by_shard: Vec<Option<&String>> = vec![None; n];
    for (head, name, text) in &heads {
        let differ = |what: &str| MergeError {
            part: (*name).clone(),
            reason: format!("{what} differs from `{first_name}`'s"),
        };
        if head.fingerprint != first.fingerprint {
            return Err(MergeError {
                part: (*name).clone(),
                reason: format!(
                    "comes from another study (fingerprint {} against {} in `{first_name}`)",
                    head.fingerprint, first.fingerprint
                ),
            });
        }
        if head.shard.1 != n || head.total != first.total {
            return Err(differ("the shard count or number of points"));
        }
        if text.lines().nth(1).unwrap_or_default() != header {
            return Err(differ("the header"));
        }
        let slot = by_shard.get_mut(head.shard.0).ok_or_else(|| MergeError {
            part: (*name).clone(),
            reason: format!("shard {}/{n} is out of range", head.shard.0),
        })?;
        if slot.is_some() {
            return Err(MergeError {
                part: (*name).clone(),
                reason: format!("shard {}/{n} is given twice", head.shard.0),
            });
        }
        *slot = Some(text);
    }
    if let Some(missing) = by_shard.iter().position(Option::is_none) {
        return Err(MergeError {
            part: "merge".into(),
            reason: format!("shard {missing}/{n} is missing"),
        });
    }
    let mut out = format!(
        "# hydrobond sweep: study {}, {} points\n{header}\n",
        first.fingerprint, first.total
    );
    let mut failed = 0;
    for text in by_shard.into_iter().flatten() {
        for line in text.lines().skip(2) {
            failed += usize::from(line.split(',').nth(header_status(&header)) == Some("failed"));
            out.push_str(line);
            out.push('\n');
        }
    }
    Ok((out, failed))
}

/// The index of the `status` column of a summary header.
fn header_status(header: &str) -> usize {
    header
        .split(',')
        .position(|c| c == "status")
        .unwrap_or(usize::MAX)
}
