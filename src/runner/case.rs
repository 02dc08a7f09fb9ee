//! What one case computes, per study kind, and the tables it produces.
//!
//! The runner knows nothing of receptances: [`execute`] returns a [`CaseOutput`] — named
//! tables of rows tagged with the case id — and [`TABLES`] lists every table a kind can
//! write. The `time` kind plugs in here with its own tables (e.g. `maxima`).

use crate::model::params::InvalidParam;
use crate::model::track::TrackModel;
use crate::output::tables::{RECEPTANCE_UNITS, receptance_rows};
use crate::output::time_tables;
use crate::solve::receptance::sweep;
use crate::solve::time::signals::Group;
use crate::solve::time::{Observer, TimeInput, simulate_batch, simulate_with};
use crate::study::LogGroup;
use crate::study::{Case, StudyKind};
use polars::prelude::DataFrame;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::LazyLock;

/// A result table a study can produce.
pub struct TableSpec {
    /// File stem: `<name>.parquet`.
    pub name: &'static str,
    /// Units of its columns.
    pub units: Units,
    /// An empty frame with the table's columns.
    pub empty: fn() -> DataFrame,
}

/// Every result table, for all study kinds.
pub static TABLES: LazyLock<Vec<TableSpec>> = LazyLock::new(|| {
    vec![
        TableSpec {
            name: "receptance",
            units: RECEPTANCE_UNITS,
            empty: empty_receptance,
        },
        TableSpec {
            name: "maxima",
            units: time_tables::maxima_units(),
            empty: time_tables::empty_maxima,
        },
        TableSpec {
            name: "psd",
            units: time_tables::PSD_UNITS,
            empty: time_tables::empty_psd,
        },
        TableSpec {
            name: "envelope",
            units: time_tables::envelope_units(),
            empty: time_tables::empty_envelope,
        },
        TableSpec {
            name: "sections",
            units: time_tables::SECTIONS_UNITS,
            empty: time_tables::empty_sections,
        },
    ]
});

/// The tables a study kind writes.
pub fn tables_of(kind: StudyKind) -> &'static [&'static str] {
    match kind {
        StudyKind::Receptance => &["receptance"],
        StudyKind::Time => &["maxima", "psd", "envelope", "sections"],
    }
}

/// Units of a table's columns: (column, unit) pairs.
pub type Units = &'static [(&'static str, &'static str)];

/// One case's results.
pub struct CaseOutput {
    /// (table name, rows, units) triples.
    pub tables: Vec<(&'static str, DataFrame, Units)>,
    /// Tables whose part the case wrote itself while it ran (a long time case's envelope),
    /// already in place.
    pub written: Vec<&'static str>,
}

/// Why a case failed.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The parameters build no valid model.
    #[error("invalid parameters: {0}")]
    Invalid(String),
    /// The solver failed.
    #[error("{0}")]
    Solve(String),
    /// The results contain NaN or infinity.
    #[error("non-finite result: {0}")]
    NonFinite(String),
    /// Fault injection for tests (`BALLAST_FAIL_CASE`).
    #[error("failure injected by BALLAST_FAIL_CASE")]
    Injected,
}

fn empty_receptance() -> DataFrame {
    receptance_rows("case_id", &[]).expect("empty frame")
}

/// Fault injected into a case by `BALLAST_FAIL_CASE` (for the tests of failure
/// isolation): a comma-separated list of `INDEX[:error|panic|nan|diverge]` or `ID[:…]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// The case returns an error.
    Error,
    /// The case panics.
    Panic,
    /// The case's results are not finite.
    NonFinite,
    /// A time case's state becomes non-finite half-way: it fails as a diverging case.
    Diverge,
}

fn injected_fault(case: &Case) -> Option<Fault> {
    let v = std::env::var("BALLAST_FAIL_CASE").ok()?;
    v.split(',').find_map(|item| {
        let (who, how) = item.split_once(':').unwrap_or((item, "error"));
        let fault = match how {
            "panic" => Fault::Panic,
            "nan" => Fault::NonFinite,
            "diverge" => Fault::Diverge,
            _ => Fault::Error,
        };
        (who == case.id || who == case.index.to_string()).then_some(fault)
    })
}

/// Path of a case's MCAP log under the study's output directory.
pub fn log_path(out: &Path, id: &str) -> std::path::PathBuf {
    out.join("logs").join(format!("{id}.mcap"))
}

/// Path of the MCAP log of a case whose solve failed, kept up to the failure (to see
/// what led to it); removed when the case later succeeds. Never read as a case's log.
pub fn failed_log_path(out: &Path, id: &str) -> std::path::PathBuf {
    out.join("logs").join(format!("{id}.failed.mcap"))
}

/// Progress of a running case: `(done, total)` in the case's own unit (metres travelled
/// for a time case).
pub type Progress<'a> = &'a (dyn Fn(f64, f64) + Sync);

/// Computes one case; time cases also write their MCAP log under `out/logs/` (while they
/// run) and report their progress by distance to `progress`.
pub fn execute(case: &Case, out: &Path, progress: Progress<'_>) -> Result<CaseOutput, CaseError> {
    let fault = injected_fault(case);
    match fault {
        Some(Fault::Error) => return Err(CaseError::Injected),
        Some(Fault::Panic) => panic!("panic injected by BALLAST_FAIL_CASE"),
        _ => {}
    }
    delay_cases(1);
    if case.kind == StudyKind::Time {
        return execute_time(case, out, fault, progress);
    }
    let (mut outcomes, _) = execute_receptance_batch(&[case]);
    outcomes.pop().expect("one member")
}

/// Sleeps `BALLAST_CASE_DELAY_MS` for each of `n` cases (slows cases down, for the tests
/// of interruption and resume).
fn delay_cases(n: usize) {
    if let Some(ms) = std::env::var("BALLAST_CASE_DELAY_MS")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
    {
        std::thread::sleep(std::time::Duration::from_millis(ms * n as u64));
    }
}

/// What decides a receptance case's sweep, beside its loads and reported points: the
/// track, the frequencies and the solver settings. Cases with equal keys share one sweep
/// ([`execute_receptance_batch`]).
pub fn receptance_key(case: &Case) -> String {
    let o = &case.receptance;
    let freqs: Vec<u64> = o.frequencies.iter().map(|f| f.to_bits()).collect();
    format!(
        "{:?}|{freqs:?}|{:?}|{}",
        case.params,
        o.method,
        o.tolerance.to_bits()
    )
}

/// Computes the receptance cases `cases`, which share a track, frequencies and solver
/// settings ([`receptance_key`]), with **one** sweep for the load cases of all of them: one
/// factorisation per frequency (direct) or per expansion point (reduced) for the batch, a
/// multi-column right-hand side for the loads. Returns each case's outcome and the
/// sweep's statistics. Each member's injected fault (`BALLAST_FAIL_CASE`) is its own
/// (a panic is injected by the callers, [`execute`] and [`execute_batch`]).
pub fn execute_receptance_batch(
    cases: &[&Case],
) -> (
    Vec<Result<CaseOutput, CaseError>>,
    Option<crate::solve::receptance::SweepStats>,
) {
    let faults: Vec<Option<Fault>> = cases.iter().map(|c| injected_fault(c)).collect();
    let mut outs: Vec<Option<Result<CaseOutput, CaseError>>> =
        (0..cases.len()).map(|_| None).collect();
    let mut loads: Vec<crate::solve::receptance::LoadCase> = Vec::new();
    for (i, c) in cases.iter().enumerate() {
        if faults[i] == Some(Fault::Error) {
            outs[i] = Some(Err(CaseError::Injected));
            continue;
        }
        for l in c.receptance.load_cases() {
            if !loads.contains(&l) {
                loads.push(l);
            }
        }
    }
    if loads.is_empty() {
        return (outs.into_iter().map(|o| o.expect("failed")).collect(), None);
    }
    let first = &cases[outs
        .iter()
        .position(|o| o.is_none())
        .expect("a member left")];
    let swept = TrackModel::build(&first.params)
        .map_err(|errs| CaseError::Invalid(InvalidParam::describe_all(&errs)))
        .and_then(|model| {
            let o = &first.receptance;
            sweep(&model, &loads, &o.frequencies, &o.sweep_options())
                .map_err(|e| CaseError::Solve(e.to_string()))
        });
    let (receptances, stats) = match swept {
        Ok(s) => (s.receptances, Some(s.stats)),
        Err(e) => {
            let text = e.to_string();
            let invalid = matches!(e, CaseError::Invalid(_));
            for o in outs.iter_mut().filter(|o| o.is_none()) {
                *o = Some(Err(if invalid {
                    CaseError::Invalid(text.clone())
                } else {
                    CaseError::Solve(text.clone())
                }));
            }
            return (outs.into_iter().map(|o| o.expect("set")).collect(), None);
        }
    };
    for (i, case) in cases.iter().enumerate() {
        if outs[i].is_some() {
            continue;
        }
        let opts = &case.receptance;
        let mut results: Vec<_> = opts
            .load_cases()
            .iter()
            .map(|l| {
                receptances
                    .iter()
                    .find(|r| r.load == *l)
                    .expect("every load swept")
                    .clone()
                    .at_points(&opts.points)
            })
            .collect();
        if faults[i] == Some(Fault::NonFinite) {
            results[0].values[0][0].re = f64::NAN;
        }
        let labelled: Vec<(String, &_)> = results.iter().map(|r| (case.id.clone(), r)).collect();
        let df = receptance_rows("case_id", &labelled).map_err(table_error);
        outs[i] = Some(df.map(|df| CaseOutput {
            tables: vec![("receptance", df, RECEPTANCE_UNITS)],
            written: Vec::new(),
        }));
    }
    (outs.into_iter().map(|o| o.expect("set")).collect(), stats)
}

/// A case's error for a table that could not be made: non-finite results, or another
/// failure of the solve's output.
fn table_error(e: crate::output::tables::TableError) -> CaseError {
    match e {
        crate::output::tables::TableError::NonFinite(m) => CaseError::NonFinite(m),
        other => CaseError::Solve(other.to_string()),
    }
}

/// The observer of a time case: the streamed MCAP log (if any), the progress, and the
/// envelope rows closed while the case runs, written into its part file as they come (a
/// long run holds none of them; see [`Observer::envelope`]).
struct CaseObserver<'a> {
    log: Option<time_tables::StreamingLog>,
    progress: Progress<'a>,
    envelope: EnvelopePart<'a>,
}

/// The envelope rows a time case handed out while it ran ([`Observer::envelope`]): spilled,
/// bit for bit, to a hidden temporary file in `parts/envelope/` (named for the case, so
/// that the runner's clean-up of interrupted writes removes it), and turned into the
/// case's part a chunk at a time when its results are complete ([`time_output`]). A plain
/// file rather than Parquet while the case runs: nothing of polars' (its pools and
/// encoders) is held beside the track model, and a row costs its 236 bytes on disk only.
struct EnvelopePart<'a> {
    case_id: &'a str,
    dir: std::path::PathBuf,
    spill: Option<(tempfile::NamedTempFile, std::io::BufWriter<std::fs::File>)>,
}

impl<'a> EnvelopePart<'a> {
    fn new(case: &'a Case, out: &Path) -> Self {
        EnvelopePart {
            case_id: &case.id,
            dir: super::parts_dir(out, "envelope"),
            spill: None,
        }
    }

    /// Appends `rows` to the spill file (created with the first).
    fn write(&mut self, rows: &[crate::solve::time::envelope::EnvelopeRow]) -> Result<(), String> {
        let fail = |e: std::io::Error| {
            format!(
                "spilling the envelope to {}: {}",
                self.dir.display(),
                crate::output::errno::describe(&e)
            )
        };
        if self.spill.is_none() {
            std::fs::create_dir_all(&self.dir).map_err(fail)?;
            let name = format!("{}.rows", self.case_id);
            let tmp =
                crate::output::atomic::hidden_temp_file(&self.dir, name.as_ref()).map_err(fail)?;
            let file = tmp.reopen().map_err(fail)?;
            self.spill = Some((tmp, std::io::BufWriter::new(file)));
        }
        let (_, w) = self.spill.as_mut().expect("created");
        for r in rows {
            r.write_to(w).map_err(fail)?;
        }
        Ok(())
    }

    /// Writes the case's part: the spilled rows, `ENVELOPE_CHUNK` at a time, then `rest`
    /// (the rows still in the result). `Ok(false)` if nothing was spilled (the part is
    /// then written as the other tables are).
    fn finish(self, path: &Path, rest: &DataFrame) -> Result<bool, CaseError> {
        use std::io::{Seek, Write};
        let Some((tmp, mut w)) = self.spill else {
            return Ok(false);
        };
        let io = |e: std::io::Error| {
            CaseError::Solve(format!(
                "writing the envelope: {}",
                crate::output::errno::describe(&e)
            ))
        };
        let pq = |e: crate::output::parquet::ParquetError| {
            CaseError::Solve(format!("writing the envelope: {e}"))
        };
        w.flush().map_err(io)?;
        drop(w);
        let mut file = tmp.reopen().map_err(io)?;
        file.rewind().map_err(io)?;
        let mut rd = std::io::BufReader::new(file);
        let mut part = crate::output::parquet::PartWriter::create(
            path,
            rest,
            time_tables::envelope_units(),
            &[],
        )
        .map_err(pq)?;
        let mut chunk = Vec::with_capacity(crate::solve::time::ENVELOPE_CHUNK);
        loop {
            let row = crate::solve::time::envelope::EnvelopeRow::read_from(&mut rd).map_err(io)?;
            let end = row.is_none();
            chunk.extend(row);
            if chunk.len() == crate::solve::time::ENVELOPE_CHUNK || (end && !chunk.is_empty()) {
                let df = time_tables::envelope_frame(self.case_id, &chunk).map_err(table_error)?;
                part.write(&df).map_err(pq)?;
                chunk.clear();
            }
            if end {
                break;
            }
        }
        part.write(rest).map_err(pq)?;
        part.finish().map_err(pq)?;
        // `tmp` (the spill) is deleted when dropped.
        Ok(true)
    }
}

impl Observer for CaseObserver<'_> {
    fn sample(&mut self, step: usize, t: f64, values: &[f64]) -> Result<(), String> {
        match &mut self.log {
            Some(log) => log
                .record(step, t, values)
                .map_err(|e| format!("writing the log: {e}")),
            None => Ok(()),
        }
    }

    fn progress(&mut self, travelled: f64, distance: f64) {
        (self.progress)(travelled, distance);
    }

    fn envelope(
        &mut self,
        rows: &mut Vec<crate::solve::time::envelope::EnvelopeRow>,
    ) -> Result<(), String> {
        self.envelope.write(rows)?;
        rows.clear();
        Ok(())
    }

    /// [`crate::solve::time::ENVELOPE_CHUNK`], or `BALLAST_ENVELOPE_CHUNK` rows (for the
    /// tests, whose runs are far shorter than a chunk).
    fn envelope_chunk(&self) -> usize {
        static CHUNK: LazyLock<usize> = LazyLock::new(|| {
            std::env::var("BALLAST_ENVELOPE_CHUNK")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(crate::solve::time::ENVELOPE_CHUNK)
        });
        *CHUNK
    }
}

/// The MCAP log of a time case, created (streamed while it runs) when the case logs.
fn open_log(case: &Case, out: &Path) -> Result<Option<time_tables::StreamingLog>, CaseError> {
    let opts = &case.time;
    if !opts.log {
        return Ok(None);
    }
    let groups: Vec<Group> = opts
        .log_groups
        .iter()
        .map(|g| match g {
            LogGroup::Rail => Group::Rail,
            LogGroup::Sleeper => Group::Sleeper,
            LogGroup::Wheel => Group::Wheel,
            LogGroup::CarBody => Group::CarBody,
        })
        .collect();
    let mut meta = BTreeMap::new();
    meta.insert("case_id".to_string(), case.id.clone());
    meta.insert("case_index".to_string(), case.index.to_string());
    for (path, v) in &case.varied {
        meta.insert(path.clone(), v.to_string());
    }
    meta.insert("irregularity".into(), opts.irregularity.clone());
    meta.insert(
        "irregularity_seed".into(),
        case.irregularity_seed().to_string(),
    );
    meta.insert("speed_kmh".into(), opts.speed.to_string());
    meta.insert("dt_s".into(), opts.dt.to_string());
    meta.insert("scheme".into(), opts.scheme.name().to_string());
    meta.insert("sleeper_kind".into(), case.params.sleeper.kind.to_string());
    meta.insert("track".into(), opts.track.name().to_string());
    if let Ok(plan) = case.run_plan() {
        meta.insert("track_sleepers".into(), plan.sleepers.to_string());
        meta.insert("distance_m".into(), plan.distance.to_string());
        meta.insert("probe_x0_m".into(), plan.probe_x0.to_string());
        meta.insert("probe_spacing_m".into(), plan.probe_spacing.to_string());
    }
    time_tables::StreamingLog::create(
        &log_path(out, &case.id),
        &groups,
        opts.log_decimation,
        &meta,
    )
    .map(Some)
    .map_err(|e| CaseError::Solve(format!("writing the log: {e}")))
}

/// The time options of a case, with the divergence that `BALLAST_FAIL_CASE=…:diverge`
/// injects (half-way through the run).
fn time_options(case: &Case, fault: Option<Fault>) -> crate::solve::time::TimeOptions {
    let mut opts = case.time.clone();
    if fault == Some(Fault::Diverge) {
        let steps = case.run_plan().map_or(2, |p| p.steps);
        opts.inject_divergence_at = Some((steps / 2).max(1));
    }
    opts
}

/// A time case's tables from its result; closes its log.
fn time_output(
    case: &Case,
    out: &Path,
    r: Result<crate::solve::time::TimeResult, crate::solve::time::TimeError>,
    log: Option<time_tables::StreamingLog>,
    envelope: EnvelopePart<'_>,
    fault: Option<Fault>,
) -> Result<CaseOutput, CaseError> {
    let (mut r, log) = match (r, log) {
        (Ok(r), log) => (r, log),
        (Err(crate::solve::time::TimeError::Invalid(m)), _) => return Err(CaseError::Invalid(m)),
        // A solve that failed on the way (divergence, no convergence) keeps its log up to
        // the failure under a name of its own, and says where.
        (Err(e), Some(log)) => {
            let failed = failed_log_path(out, &case.id);
            let kept = match log.finish_as(&failed) {
                Ok(_) => format!(
                    "; its log up to the failure: {}",
                    failed.strip_prefix(out).unwrap_or(&failed).display()
                ),
                Err(le) => format!("; its log could not be kept: {le}"),
            };
            return Err(CaseError::Solve(format!("{e}{kept}")));
        }
        (Err(e), None) => return Err(CaseError::Solve(e.to_string())),
    };
    if fault == Some(Fault::NonFinite) {
        r.summary.maxima[0].poison();
    }
    // The tables first: a case whose results are not finite keeps no log (dropping the
    // unfinished log removes its temporary file).
    let maxima = time_tables::maxima_row(&case.id, &r).map_err(table_error)?;
    let psd = time_tables::psd_rows(&case.id, &r).map_err(table_error)?;
    let rest = time_tables::envelope_rows(&case.id, &r).map_err(table_error)?;
    let sections = time_tables::section_rows(&case.id, &r).map_err(table_error)?;
    // The envelope: the rows still in the result after those written while the case ran,
    // or, if none were, the whole table as the other tables are written.
    let mut tables = vec![
        ("maxima", maxima, time_tables::maxima_units()),
        ("psd", psd, time_tables::PSD_UNITS),
    ];
    let mut written = Vec::new();
    let part = super::parts_dir(out, "envelope").join(format!("{}.parquet", case.id));
    if envelope.finish(&part, &rest)? {
        written.push("envelope");
    } else {
        tables.push(("envelope", rest, time_tables::envelope_units()));
    }
    tables.push(("sections", sections, time_tables::SECTIONS_UNITS));
    if let Some(log) = log {
        log.finish()
            .map_err(|e| CaseError::Solve(format!("writing the log: {e}")))?;
    }
    // A failed attempt's log is out of date now.
    let _ = std::fs::remove_file(failed_log_path(out, &case.id));
    Ok(CaseOutput { tables, written })
}

fn execute_time(
    case: &Case,
    out: &Path,
    fault: Option<Fault>,
    progress: Progress<'_>,
) -> Result<CaseOutput, CaseError> {
    let log = open_log(case, out)?;
    let opts = time_options(case, fault);
    let mut observer = CaseObserver {
        log,
        progress,
        envelope: EnvelopePart::new(case, out),
    };
    let r = simulate_with(
        &TimeInput {
            track: &case.params,
            vehicle: &case.vehicle,
            contact: &case.contact,
            options: &opts,
            seed: case.irregularity_seed(),
        },
        &mut observer,
    );
    time_output(case, out, r, observer.log.take(), observer.envelope, fault)
}

/// One member's outcome in a batch: its output, or its error, or the message of its
/// panic.
pub type MemberOutcome = std::thread::Result<Result<CaseOutput, CaseError>>;

/// Computes the batch `cases` (all of one kind, sharing a track: see
/// [`super::batches`]): time cases in lock step ([`execute_time_batch`]), receptance cases
/// with one sweep ([`execute_receptance_batch`]). Each case's outcome is its own.
pub fn execute_batch(cases: &[&Case], out: &Path, progress: &[Progress<'_>]) -> Vec<MemberOutcome> {
    use std::panic::{AssertUnwindSafe, catch_unwind};
    delay_cases(cases.len());
    if cases.first().is_some_and(|c| c.kind == StudyKind::Time) {
        return execute_time_batch(cases, out, progress);
    }
    // Receptance: an injected panic is that member's; a panic of the sweep is everyone's.
    let panics: Vec<bool> = cases
        .iter()
        .map(|c| injected_fault(c) == Some(Fault::Panic))
        .collect();
    let rest: Vec<&Case> = cases
        .iter()
        .zip(&panics)
        .filter(|(_, p)| !**p)
        .map(|(c, _)| *c)
        .collect();
    let swept = catch_unwind(AssertUnwindSafe(|| execute_receptance_batch(&rest).0));
    let mut swept = match swept {
        Ok(v) => v.into_iter().map(Ok).collect::<Vec<MemberOutcome>>(),
        Err(p) => {
            let text = super::panic_message(p.as_ref());
            rest.iter()
                .map(|_| Err(Box::new(text.clone()) as Box<dyn std::any::Any + Send>))
                .collect()
        }
    }
    .into_iter();
    panics
        .iter()
        .map(|&p| {
            if p {
                Err(Box::new("panic injected by BALLAST_FAIL_CASE")
                    as Box<dyn std::any::Any + Send>)
            } else {
                swept.next().expect("an outcome per member")
            }
        })
        .collect()
}

/// Computes the time cases `cases`, which share a track ([`crate::solve::time::TrackKey`]),
/// in lock step through one factor ([`simulate_batch`]); `progress[i]` reports case i's.
/// Each case's outcome is its own: a fault injected into one (`BALLAST_FAIL_CASE`, any
/// kind: an error, a panic, non-finite results, a divergence half-way), a failure of its
/// solve or its log, leaves the others' results exactly as they are alone.
fn execute_time_batch(
    cases: &[&Case],
    out: &Path,
    progress: &[Progress<'_>],
) -> Vec<MemberOutcome> {
    use std::panic::{AssertUnwindSafe, catch_unwind};
    let mut outcomes: Vec<Option<MemberOutcome>> = (0..cases.len()).map(|_| None).collect();
    let faults: Vec<Option<Fault>> = cases.iter().map(|c| injected_fault(c)).collect();
    // Members that start: their options, observers (logs) and inputs.
    let mut starting: Vec<usize> = Vec::new();
    let mut opts = Vec::new();
    let mut observers: Vec<CaseObserver<'_>> = Vec::new();
    for (i, case) in cases.iter().enumerate() {
        let opened = catch_unwind(AssertUnwindSafe(|| {
            match faults[i] {
                Some(Fault::Error) => return Err(CaseError::Injected),
                Some(Fault::Panic) => panic!("panic injected by BALLAST_FAIL_CASE"),
                _ => {}
            }
            open_log(case, out)
        }));
        match opened {
            Ok(Ok(log)) => {
                starting.push(i);
                opts.push(time_options(case, faults[i]));
                observers.push(CaseObserver {
                    log,
                    progress: progress[i],
                    envelope: EnvelopePart::new(case, out),
                });
            }
            Ok(Err(e)) => outcomes[i] = Some(Ok(Err(e))),
            Err(p) => outcomes[i] = Some(Err(p)),
        }
    }
    let inputs: Vec<TimeInput<'_>> = starting
        .iter()
        .zip(&opts)
        .map(|(&i, o)| TimeInput {
            track: &cases[i].params,
            vehicle: &cases[i].vehicle,
            contact: &cases[i].contact,
            options: o,
            seed: cases[i].irregularity_seed(),
        })
        .collect();
    // A member's own panics are caught inside the batch; one in the passes the members
    // share (a bug) fails all of them, and the run goes on.
    let results = catch_unwind(AssertUnwindSafe(|| {
        let mut obs: Vec<&mut dyn Observer> = observers
            .iter_mut()
            .map(|o| o as &mut dyn Observer)
            .collect();
        simulate_batch(&inputs, &mut obs)
    }));
    let results = match results {
        Ok(r) => r,
        Err(p) => {
            let text = super::panic_message(p.as_ref());
            for &i in &starting {
                outcomes[i] = Some(Err(Box::new(text.clone())));
            }
            return outcomes
                .into_iter()
                .map(|o| o.expect("an outcome per member"))
                .collect();
        }
    };
    for ((&i, r), o) in starting.iter().zip(results).zip(observers) {
        let CaseObserver { log, envelope, .. } = o;
        outcomes[i] = Some(catch_unwind(AssertUnwindSafe(|| {
            time_output(cases[i], out, r, log, envelope, faults[i])
        })));
    }
    outcomes
        .into_iter()
        .map(|o| o.expect("an outcome per member"))
        .collect()
}
