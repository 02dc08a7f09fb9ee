//! Runs a study's cases in parallel, isolates failures, resumes interrupted studies and
//! writes the study's tables.
//!
//! Layout of `results/<study>/`:
//! - `parts/<table>/<case-id>.parquet`: one case's rows of each table, written atomically
//!   when the case finishes;
//! - `parts/status/<case-id>.json`: the case's record (status, wall time, error, the tables
//!   it wrote), written atomically **after** its table parts — a case is complete exactly
//!   when this file says `ok` and its parts exist;
//! - `cases.parquet`, `<table>.parquet` (e.g. `receptance.parquet`): the study's tables,
//!   rebuilt from the parts of the cases in the manifest, in case order, at the end of
//!   every run (also an interrupted one), so stale cases never mix in and a crash never
//!   leaves a torn table;
//! - `manifest.toml` (the manifest as resolved) and `provenance.json`;
//! - `parts/running/<case-id>.json`: a marker (host, pid, start time, Slurm job and task)
//!   that exists while the case runs: created when it starts, removed once its record is
//!   written. `ballast status` counts running cases from these without asking a scheduler;
//!   a marker left by a killed process is stale (its pid is dead on its host).
//!
//! A sharded run (`--shard I/N`, see [`shard`]) runs only its share of the cases and writes
//! its tables under `shards/` instead of the top level; [`merge_study`] builds the
//! top-level tables from the parts afterwards, exactly as an unsharded run would.
//!
//! A rerun skips complete cases with the same id (ids hash the resolved parameters and the
//! model version) and reruns the rest; `--force` reruns all.
//!
//! `cases.parquet` has one row per case of the manifest: `case_index`, `case_id`,
//! `status` (`ok`, `failed`, or `skipped` when no run has computed it yet: an interrupted
//! run never started it, or it belongs to another shard),
//! `seed`, `repeat`, one typed column per varied parameter (named by its path),
//! `reused` (true when the results were complete from an earlier run and skipped this
//! time), `wall_time_s` (elapsed time of the case; cases share the cores) and `error`.
//! Units are in the schema metadata: `wall_time_s` and each varied parameter that has one
//! (`ballast.vertical_stiffness`: `N/m^3`, `time.speed`: `km/h`).

pub mod case;
pub mod lock;
mod progress;
pub mod shard;

pub use progress::describe;

use crate::output::atomic::write_bytes_atomic;
use crate::output::parquet::{PartWriter, read_parquet_slices, write_parquet};
use crate::study::{Case, Study, VariedValue};
use case::{CaseOutput, execute};
use polars::prelude::{Column, DataFrame};
use serde::{Deserialize, Serialize};
pub use shard::Shard;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Instant, SystemTime};

/// Set by SIGINT/SIGTERM: no new case starts once it is true.
pub static STOP: AtomicBool = AtomicBool::new(false);

/// Options of one run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Worker threads; `None` = all cores.
    pub jobs: Option<usize>,
    /// The study's output directory.
    pub out: PathBuf,
    /// Rerun cases even if their results are complete.
    pub force: bool,
    /// Plain one-line-per-case progress even on a terminal.
    pub quiet: bool,
    /// Run only this shard's cases and write its tables under `shards/`.
    pub shard: Option<Shard>,
    /// When another process holds the directory (or the shard): wait for it instead of
    /// failing with [`lock::LockError::Busy`].
    pub wait: bool,
    /// Most time cases run in lock step through one factor ([`batches`]); 1 = every case
    /// on its own.
    pub batch: usize,
}

/// Default of `--batch`: the most time cases that share a track run in lock step. From the
/// measurement in docs/performance.md ("Cases in lock step"): the interleaved solve's
/// cost per case falls up to 8 columns (its widest pass) and a batch's memory grows with
/// each member.
pub const DEFAULT_BATCH: usize = 8;

/// What the runner runs at once on one thread: one case, or a batch of time cases that
/// share a track (indices into the study's case list, in case order).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unit(pub Vec<usize>);

/// Groups the cases `todo` (indices into `cases`) into [`Unit`]s: time cases whose track
/// effective matrices are the same — decided from their resolved parameters
/// ([`crate::solve::time::TrackKey`]: the track parameters with the track model's
/// sleepers, the scheme, the time step), never from the matrices' bits — go into batches
/// of at most `batch`, run in lock step; receptance cases with the same track, frequencies
/// and solver settings ([`case::receptance_key`]) go into batches swept together (one
/// factorisation per frequency or expansion point for all their loads); time cases whose
/// run does not fit (they fail on their own) are single units.
///
/// A group of n cases is cut into ⌈n / size⌉ batches of nearly equal size, with
/// `size = min(batch, ⌈n / threads⌉)`: so that a group smaller than `batch × threads` still
/// gives every thread a batch rather than leaving threads idle. Units come in the order
/// of their first case.
pub fn batches(cases: &[Case], todo: &[usize], batch: usize, threads: usize) -> Vec<Unit> {
    use crate::solve::time::TrackKey;
    let batch = batch.max(1);
    /// What must agree for cases to share a batch.
    #[derive(PartialEq)]
    enum Key {
        Time(Box<TrackKey>),
        Receptance(String),
    }
    let mut groups: Vec<(Option<Key>, Vec<usize>)> = Vec::new();
    for &k in todo {
        let c = &cases[k];
        let key = if batch <= 1 {
            None
        } else if c.kind == crate::study::StudyKind::Time {
            c.run_plan()
                .ok()
                .map(|plan| Key::Time(Box::new(TrackKey::of(&c.params, &c.time, &plan))))
        } else {
            Some(Key::Receptance(case::receptance_key(c)))
        };
        match key {
            None => groups.push((None, vec![k])),
            Some(key) => match groups.iter_mut().find(|(g, _)| g.as_ref() == Some(&key)) {
                Some((_, members)) => members.push(k),
                None => groups.push((Some(key), vec![k])),
            },
        }
    }
    let mut units = Vec::new();
    for (_, members) in groups {
        let n = members.len();
        let size = batch.min(n.div_ceil(threads.max(1))).max(1);
        let count = n.div_ceil(size);
        // Nearly equal parts: the first `n % count` get one more.
        let (base, extra) = (n / count, n % count);
        let mut it = members.into_iter();
        for b in 0..count {
            let len = base + usize::from(b < extra);
            units.push(Unit(it.by_ref().take(len).collect()));
        }
    }
    units.sort_by_key(|u| u.0[0]);
    units
}

/// Final state of a case in `cases.parquet`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Results complete.
    Ok,
    /// The case returned an error, panicked or produced non-finite values.
    Failed,
    /// Not run, so no results (the study was interrupted before the case started, or
    /// the case is another shard's).
    Skipped,
}

impl Status {
    fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Failed => "failed",
            Status::Skipped => "skipped",
        }
    }
}

/// What `parts/status/<id>.json` holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CaseRecord {
    /// Case id.
    pub id: String,
    /// ok or failed.
    pub status: Status,
    /// Wall time of the case, s.
    pub wall_time_s: f64,
    /// Why it failed.
    pub error: Option<String>,
    /// Tables the case wrote parts of.
    pub tables: Vec<String>,
    /// When the case started and ended, s since the Unix epoch (absent from records written
    /// before ballast recorded them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_unix_s: Option<f64>,
    /// See `start_unix_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_unix_s: Option<f64>,
}

/// Counts at the end of a run.
#[derive(Debug, Clone, Default)]
pub struct RunSummary {
    /// Cases computed in this run and ok.
    pub done: usize,
    /// Cases failed in this run.
    pub failed: usize,
    /// Cases whose complete results from an earlier run were reused (skipped by this run
    /// because they are done).
    pub reused: usize,
    /// Cases not run because the study was interrupted.
    pub skipped: usize,
    /// Whether SIGINT/SIGTERM stopped the run.
    pub interrupted: bool,
    /// Wall time, s.
    pub wall_time_s: f64,
}

impl RunSummary {
    /// The process exit code: 130 interrupted, 1 some case failed, 0 all ok.
    pub fn exit_code(&self, records_failed: usize) -> i32 {
        if self.interrupted {
            130
        } else if records_failed > 0 {
            1
        } else {
            0
        }
    }
}

/// An error that stops the whole run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The results directory (or the shard) is in use by another process, or the wait for
    /// it was interrupted.
    #[error(transparent)]
    Locked(#[from] lock::LockError),
    /// A file the run needs cannot be written (a full disk, a read-only directory …), or
    /// another failure of the output: the message names the path and the errno.
    #[error("{0}")]
    Output(String),
}

impl RunError {
    /// "writing PATH (WHAT): MESSAGE (os error N, ENAME)".
    fn write(path: &Path, what: &str, e: &std::io::Error) -> RunError {
        let what = if what.is_empty() {
            String::new()
        } else {
            format!(" ({what})")
        };
        RunError::Output(format!(
            "writing {}{what}: {}",
            path.display(),
            crate::output::errno::describe(e)
        ))
    }
}

fn parts_dir(out: &Path, table: &str) -> PathBuf {
    out.join("parts").join(table)
}

/// Deletes the hidden temporary files (`.<id>.<ext>.XXXXXX.tmp`, see
/// [`crate::output::atomic`]) that a killed process left for the cases `ids`, which this
/// run is about to compute, in `parts/*/` and `logs/`. Such a file is never read (a case
/// is complete only by its renamed files), but it wastes space. Files of other cases are
/// left alone: another shard may be writing them right now.
fn remove_stale_temporaries<'a>(out: &Path, ids: impl Iterator<Item = &'a str>) {
    let ids: std::collections::HashSet<&str> = ids.collect();
    if ids.is_empty() {
        return;
    }
    let mut dirs = vec![out.join("logs")];
    if let Ok(entries) = std::fs::read_dir(out.join("parts")) {
        dirs.extend(entries.flatten().map(|e| e.path()));
    }
    for dir in dirs {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let name = e.file_name();
            let Some(name) = name.to_str() else { continue };
            let id = name
                .strip_prefix('.')
                .filter(|_| name.ends_with(".tmp"))
                .and_then(|rest| rest.split('.').next());
            if id.is_some_and(|id| ids.contains(id)) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// Deletes the hidden temporary files a killed process left of the study-wide files at
/// `at` (the top-level tables, or this shard's files under `shards/`), which only the
/// holder of their lock writes (see [`lock`]).
fn remove_stale_table_temporaries(out: &Path, at: TablesAt) {
    let (dirs, prefix) = match at {
        TablesAt::Study => (vec![out.to_path_buf()], ".".to_string()),
        TablesAt::Shard(s) => (
            std::fs::read_dir(out.join("shards"))
                .map(|d| d.flatten().map(|e| e.path()).collect())
                .unwrap_or_default(),
            format!(".{}.", s.stem()),
        ),
    };
    for dir in dirs {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let name = e.file_name();
            let name = name.to_string_lossy();
            if name.starts_with(&prefix) && name.ends_with(".tmp") && e.path().is_file() {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

fn status_path(out: &Path, id: &str) -> PathBuf {
    parts_dir(out, "status").join(format!("{id}.json"))
}

/// The JSON file at `path` (a record or a marker), if it is there and reads as a `T`.
fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Option<T> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

/// Writes `value` as pretty JSON to `path`, atomically; `what` names it in the error.
fn write_json<T: Serialize>(path: &Path, value: &T, what: &str) -> Result<(), RunError> {
    let bytes = serde_json::to_vec_pretty(value).expect("record and marker serialize");
    write_bytes_atomic(path, &bytes).map_err(|e| RunError::write(path, what, &e))
}

/// The record of a case, whatever its status, if a readable one is on disk.
pub fn read_record(out: &Path, id: &str) -> Option<CaseRecord> {
    read_json(&status_path(out, id))
}

/// The record of a case whose results are complete on disk, if any.
pub fn complete_record(out: &Path, id: &str) -> Option<CaseRecord> {
    let rec = read_record(out, id)?;
    let parts_ok = rec
        .tables
        .iter()
        .all(|t| parts_dir(out, t).join(format!("{id}.parquet")).is_file());
    (rec.status == Status::Ok && parts_ok).then_some(rec)
}

fn write_case_output(out: &Path, case: &Case, output: CaseOutput) -> Result<Vec<String>, String> {
    let mut tables = Vec::new();
    for (table, mut df, units) in output.tables {
        let path = parts_dir(out, table).join(format!("{}.parquet", case.id));
        write_parquet(&path, &mut df, units, &[]).map_err(|e| e.to_string())?;
        tables.push(table.to_string());
    }
    tables.extend(output.written.iter().map(|t| t.to_string()));
    // In the order of the table list, wherever each part was written.
    tables.sort_by_key(|t| case::TABLES.iter().position(|d| d.name == t.as_str()));
    Ok(tables)
}

fn write_record(out: &Path, rec: &CaseRecord) -> Result<(), RunError> {
    let what = format!("the record of case {}", rec.id);
    write_json(&status_path(out, &rec.id), rec, &what)
}

pub(crate) fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    crate::solve::time::lockstep::panic_text(p)
}

/// What `parts/running/<case-id>.json` holds while a case runs.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunningMarker {
    /// Case id.
    pub id: String,
    /// Host name of the process running the case.
    pub host: String,
    /// Its process id.
    pub pid: u32,
    /// When the case started (RFC 3339, UTC).
    pub start_time: String,
    /// `SLURM_JOB_ID`, when run by Slurm.
    pub slurm_job_id: Option<String>,
    /// `SLURM_ARRAY_JOB_ID`, when run by a Slurm array job.
    pub slurm_array_job_id: Option<String>,
    /// `SLURM_ARRAY_TASK_ID`, when run by a Slurm array job.
    pub slurm_array_task_id: Option<String>,
    /// The shard (`I/N`) of the run, if sharded.
    pub shard: Option<String>,
}

impl RunningMarker {
    /// Whether the process that wrote the marker is known to be gone: it ran on this host
    /// and no process has its pid any more, or the lock its run held in `out` (its shard's,
    /// or the study's for an unsharded run, see [`lock`]) is not held by anyone now — which
    /// also judges the markers of other hosts, where the file system shares its locks
    /// between hosts.
    pub fn is_stale(&self, out: &Path) -> bool {
        if self.host == this_host() && !Path::new(&format!("/proc/{}", self.pid)).exists() {
            return true;
        }
        let shard = match &self.shard {
            Some(s) => match s.parse::<Shard>() {
                Ok(s) => Some(s),
                Err(_) => return false,
            },
            None => None,
        };
        !lock::is_held(out, shard)
    }
}

fn this_host() -> String {
    gethostname::gethostname().to_string_lossy().into_owned()
}

fn running_path(out: &Path, id: &str) -> PathBuf {
    parts_dir(out, "running").join(format!("{id}.json"))
}

/// The running marker of a case, if any.
pub fn read_running(out: &Path, id: &str) -> Option<RunningMarker> {
    read_json(&running_path(out, id))
}

fn write_running(out: &Path, case: &Case, shard: Option<Shard>) -> Result<(), RunError> {
    let env = |k: &str| std::env::var(k).ok();
    let marker = RunningMarker {
        id: case.id.clone(),
        host: this_host(),
        pid: std::process::id(),
        start_time: humantime::format_rfc3339_seconds(SystemTime::now()).to_string(),
        slurm_job_id: env("SLURM_JOB_ID"),
        slurm_array_job_id: env("SLURM_ARRAY_JOB_ID"),
        slurm_array_task_id: env("SLURM_ARRAY_TASK_ID"),
        shard: shard.map(|s| s.to_string()),
    };
    let what = format!("the running marker of case {}", case.id);
    write_json(&running_path(out, &case.id), &marker, &what)
}

/// Runs one case with failure isolation; writes its running marker, its parts, its record,
/// and removes the marker.
///
/// An error is a file the run cannot write (its marker, or its record — a failure to write
/// its results is recorded in the record instead): the run stops then. The marker is
/// removed either way, so that a case whose record could not be written counts as missing.
fn run_case(
    out: &Path,
    case: &Case,
    shard: Option<Shard>,
    progress: case::Progress<'_>,
) -> Result<CaseRecord, RunError> {
    write_running(out, case, shard)?;
    let rec = compute_case(out, case, progress);
    // The record is on disk (or cannot be written): the case is no longer running. A
    // failure to remove the marker is harmless (status prefers the record, and judges a
    // marker by its process and its lock).
    let _ = std::fs::remove_file(running_path(out, &case.id));
    rec
}

/// Seconds since the Unix epoch, now.
fn unix_s() -> f64 {
    SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Computes one case with failure isolation; writes its parts and its record.
fn compute_case(
    out: &Path,
    case: &Case,
    progress: case::Progress<'_>,
) -> Result<CaseRecord, RunError> {
    let t0 = Instant::now();
    let start_unix_s = unix_s();
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        execute(case, out, progress)
    }));
    record_case(out, case, result, t0, start_unix_s)
}

/// Runs the batch `members` (time cases sharing a track) in lock step with failure
/// isolation per case: writes every member's running marker, then its parts and its record,
/// and removes the markers. The error is a file the run cannot write (a marker, a record),
/// as for [`run_case`].
fn run_batch(
    out: &Path,
    members: &[&Case],
    shard: Option<Shard>,
    progress: &[case::Progress<'_>],
) -> Vec<Result<CaseRecord, RunError>> {
    let mut started: Vec<usize> = Vec::new();
    let mut recs: Vec<Option<Result<CaseRecord, RunError>>> =
        (0..members.len()).map(|_| None).collect();
    for (i, case) in members.iter().enumerate() {
        match write_running(out, case, shard) {
            Ok(()) => started.push(i),
            Err(e) => recs[i] = Some(Err(e)),
        }
    }
    let t0 = Instant::now();
    let start_unix_s = unix_s();
    let cases: Vec<&Case> = started.iter().map(|&i| members[i]).collect();
    let progress: Vec<case::Progress<'_>> = started.iter().map(|&i| progress[i]).collect();
    let outcomes = case::execute_batch(&cases, out, &progress);
    for (&i, outcome) in started.iter().zip(outcomes) {
        recs[i] = Some(record_case(out, members[i], outcome, t0, start_unix_s));
        let _ = std::fs::remove_file(running_path(out, &members[i].id));
    }
    recs.into_iter()
        .map(|r| r.expect("a record per member"))
        .collect()
}

/// Writes a computed case's parts and its record. `t0` and `start_unix_s` are when it
/// started (a batch's members share them: their wall time is the batch's).
fn record_case(
    out: &Path,
    case: &Case,
    result: case::MemberOutcome,
    t0: Instant,
    start_unix_s: f64,
) -> Result<CaseRecord, RunError> {
    let start_unix_s = Some(start_unix_s);
    let (status, error, tables) = match result {
        Ok(Ok(output)) => match write_case_output(out, case, output) {
            Ok(tables) => (Status::Ok, None, tables),
            Err(e) => (
                Status::Failed,
                Some(format!("writing results: {e}")),
                vec![],
            ),
        },
        Ok(Err(e)) => (Status::Failed, Some(e.to_string()), vec![]),
        Err(p) => (
            Status::Failed,
            Some(format!("panicked: {}", panic_message(p.as_ref()))),
            vec![],
        ),
    };
    let rec = CaseRecord {
        id: case.id.clone(),
        status,
        wall_time_s: t0.elapsed().as_secs_f64(),
        error,
        tables,
        start_unix_s,
        end_unix_s: Some(unix_s()),
    };
    write_record(out, &rec)?;
    Ok(rec)
}

/// Runs `study` with `opts`. Returns the summary and the final record of every case of the
/// study (None = skipped: not run, or not in the run's shard).
pub fn run_study(
    study: &Study,
    opts: &RunOptions,
) -> Result<(RunSummary, Vec<Option<CaseRecord>>), RunError> {
    let t0 = Instant::now();
    let started = SystemTime::now();
    let cases = study.case_list();
    std::fs::create_dir_all(&opts.out).map_err(|e| {
        RunError::Output(format!(
            "cannot create {}: {}",
            opts.out.display(),
            crate::output::errno::describe(&e)
        ))
    })?;
    let role = match opts.shard {
        Some(s) => lock::Role::Shard(s),
        None => lock::Role::Run,
    };
    // Held until the run returns: one writer per directory (per shard).
    let _lock = lock::acquire(&opts.out, role, opts.wait)?;
    let at = match opts.shard {
        Some(s) => TablesAt::Shard(s),
        None => TablesAt::Study,
    };
    write_manifest(study, &opts.out, at)?;
    let selected: Vec<usize> = match opts.shard {
        Some(s) => s.case_indices(cases.len()).collect(),
        None => (0..cases.len()).collect(),
    };

    let mut records: Vec<Option<CaseRecord>> = vec![None; cases.len()];
    let mut reused = vec![false; cases.len()];
    let mut summary = RunSummary::default();
    let mut todo = Vec::new();
    for &k in &selected {
        let case = &cases[k];
        match (!opts.force)
            .then(|| complete_record(&opts.out, &case.id))
            .flatten()
        {
            Some(rec) => {
                records[k] = Some(rec);
                reused[k] = true;
                summary.reused += 1;
            }
            None => todo.push(k),
        }
    }
    // At most `threads` cases run at once: every thread of the pool runs one loop that
    // takes the next case when it has finished its last (`broadcast`), so cases are never
    // rayon jobs. Were they (a `par_iter` over the cases), a thread waiting inside a case
    // for its frequencies, or for polars' writer pool, would steal and start further
    // cases: more than `--jobs` cases in flight, and each case's wall time counting the
    // cases nested in it. The only jobs in the pool are the frequencies of the running
    // receptance cases, which idle threads (once the cases are all taken) help with.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.unwrap_or(0))
        .build()
        .map_err(|e| RunError::Output(format!("cannot start worker threads: {e}")))?;
    let threads = pool.current_num_threads();
    remove_stale_temporaries(&opts.out, todo.iter().map(|&k| cases[k].id.as_str()));
    remove_stale_table_temporaries(&opts.out, at);
    let reporter = progress::Reporter::new(selected.len(), summary.reused, opts.quiet);
    // Quiet panics: a failing case is reported through its record, not a backtrace.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    type Outcome = (usize, Option<Result<CaseRecord, RunError>>);
    let next = AtomicUsize::new(0);
    // Set when a file the run needs cannot be written (a full disk): no new case starts,
    // as after SIGINT, but the run then ends with that error (exit code 1).
    let broken = AtomicBool::new(false);
    let results: Mutex<Vec<Outcome>> = Mutex::new(Vec::with_capacity(todo.len()));
    // Time cases that share a track run in lock step (`--batch`); a unit is one case or
    // one such batch, and each thread takes the next unit when it has finished its last.
    let units = batches(cases, &todo, opts.batch, threads);
    pool.broadcast(|_| {
        while let Some(unit) = units.get(next.fetch_add(1, Ordering::SeqCst)) {
            if STOP.load(Ordering::SeqCst) || broken.load(Ordering::SeqCst) {
                let mut r = results.lock().unwrap_or_else(|p| p.into_inner());
                r.extend(unit.0.iter().map(|&k| (k, None)));
                continue;
            }
            let outcomes: Vec<(usize, Option<Result<CaseRecord, RunError>>)> = match unit.0[..] {
                [k] => {
                    let case = &cases[k];
                    let token = reporter.start(case);
                    let rec = run_case(&opts.out, case, opts.shard, &|done, total| {
                        reporter.progress(&token, done, total)
                    });
                    match &rec {
                        Ok(r) => reporter.finish(token, case, r),
                        Err(_) => broken.store(true, Ordering::SeqCst),
                    }
                    vec![(k, Some(rec))]
                }
                ref ks => {
                    let members: Vec<&Case> = ks.iter().map(|&k| &cases[k]).collect();
                    let tokens: Vec<_> = members.iter().map(|c| reporter.start(c)).collect();
                    let rep = &reporter;
                    let fns: Vec<Box<dyn Fn(f64, f64) + Sync + '_>> = tokens
                        .iter()
                        .map(|t| {
                            Box::new(move |done, total| rep.progress(t, done, total))
                                as Box<dyn Fn(f64, f64) + Sync>
                        })
                        .collect();
                    let progress: Vec<case::Progress<'_>> = fns.iter().map(|f| &**f).collect();
                    let recs = run_batch(&opts.out, &members, opts.shard, &progress);
                    drop(progress);
                    drop(fns);
                    let mut out = Vec::with_capacity(ks.len());
                    for ((&k, rec), token) in ks.iter().zip(recs).zip(tokens) {
                        match &rec {
                            Ok(r) => reporter.finish(token, &cases[k], r),
                            Err(_) => broken.store(true, Ordering::SeqCst),
                        }
                        out.push((k, Some(rec)));
                    }
                    out
                }
            };
            results
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .extend(outcomes);
        }
    });
    let mut results = results.into_inner().unwrap_or_else(|p| p.into_inner());
    results.sort_by_key(|(k, _)| *k);
    std::panic::set_hook(hook);
    reporter.done();
    let mut first_error = None;
    for (k, r) in results {
        match r {
            None => summary.skipped += 1,
            Some(Err(e)) => {
                summary.skipped += 1;
                first_error.get_or_insert(e);
            }
            Some(Ok(r)) => {
                match r.status {
                    Status::Ok => summary.done += 1,
                    _ => summary.failed += 1,
                }
                records[k] = Some(r);
            }
        }
    }
    summary.interrupted = STOP.load(Ordering::SeqCst);
    summary.wall_time_s = t0.elapsed().as_secs_f64();
    let shard_cases: Vec<Case> = selected.iter().map(|&k| cases[k].clone()).collect();
    let shard_records: Vec<Option<CaseRecord>> =
        selected.iter().map(|&k| records[k].clone()).collect();
    let shard_reused: Vec<bool> = selected.iter().map(|&k| reused[k]).collect();
    let tables = write_tables(
        study,
        &shard_cases,
        &shard_records,
        &shard_reused,
        &opts.out,
        at,
    );
    if let Some(e) = first_error {
        // Tables of what is complete, if they can still be written (atomically: if not,
        // the earlier ones stay whole); the error that stopped the run is the one told.
        let tables = match tables {
            Ok(()) => "the tables were rebuilt from them",
            Err(_) => "the tables could not be rebuilt either; an earlier run's stay as they were",
        };
        return Err(RunError::Output(format!(
            "{e}\nthe run stopped there and started no further case; the {} complete cases \
             are kept ({tables}). Free space (or make the directory writable) and run the \
             same command again: it reuses them and runs the rest",
            summary.done + summary.reused
        )));
    }
    tables?;
    let provenance = serde_json::json!({
        "threads": threads,
        "batch": opts.batch,
        "cases": selected.len(),
        "done": summary.done,
        "failed": summary.failed,
        "reused": summary.reused,
        "skipped": summary.skipped,
        "interrupted": summary.interrupted,
    });
    write_provenance(
        study,
        &opts.out,
        at,
        started,
        summary.wall_time_s,
        provenance,
    )?;
    Ok((summary, records))
}

/// Where a run puts the study-wide files: the top level of the output directory (an
/// unsharded run, `merge`), or a shard's own files under `shards/`.
#[derive(Debug, Clone, Copy)]
enum TablesAt {
    Study,
    Shard(Shard),
}

impl TablesAt {
    /// The file of table (or `manifest`, `provenance`) `name` with extension `ext`.
    fn file(self, out: &Path, name: &str, ext: &str) -> PathBuf {
        match self {
            TablesAt::Study => out.join(format!("{name}.{ext}")),
            TablesAt::Shard(s) => s.file(out, name, ext),
        }
    }
}

fn write_manifest(study: &Study, out: &Path, at: TablesAt) -> Result<(), RunError> {
    let path = at.file(out, "manifest", "toml");
    write_bytes_atomic(&path, study.resolved_toml().as_bytes())
        .map_err(|e| RunError::write(&path, "", &e))
}

/// Writes `provenance.json` (or the shard's): what produced the tables, and `extra`.
fn write_provenance(
    study: &Study,
    out: &Path,
    at: TablesAt,
    started: SystemTime,
    wall_time_s: f64,
    extra: serde_json::Value,
) -> Result<(), RunError> {
    let mut provenance = serde_json::json!({
        "ballast_version": env!("CARGO_PKG_VERSION"),
        "model_version": crate::study::MODEL_VERSION,
        "git_commit": env!("BALLAST_GIT_COMMIT"),
        // true / false, or null when git could not tell (built outside a checkout).
        "git_dirty": match env!("BALLAST_GIT_DIRTY") {
            "true" => serde_json::Value::Bool(true),
            "false" => serde_json::Value::Bool(false),
            _ => serde_json::Value::Null,
        },
        "manifest_sha256": study.manifest_hash(),
        "study": study.name,
        "start_time": humantime::format_rfc3339_seconds(started).to_string(),
        "end_time": humantime::format_rfc3339_seconds(SystemTime::now()).to_string(),
        "host": this_host(),
        "wall_time_s": wall_time_s,
    });
    if let TablesAt::Shard(s) = at {
        provenance["shard"] = serde_json::json!({ "index": s.index, "count": s.count });
        let env = |k: &str| std::env::var(k).ok();
        provenance["slurm_job_id"] = env("SLURM_JOB_ID").into();
        provenance["slurm_array_task_id"] = env("SLURM_ARRAY_TASK_ID").into();
    }
    if let (Some(p), serde_json::Value::Object(e)) = (provenance.as_object_mut(), extra) {
        p.extend(e);
    }
    let path = at.file(out, "provenance", "json");
    write_bytes_atomic(
        &path,
        serde_json::to_string_pretty(&provenance)
            .expect("provenance serializes")
            .as_bytes(),
    )
    .map_err(|e| RunError::write(&path, "", &e))
}

/// Where a case of a study stands, from the files in its output directory only.
#[derive(Debug, Clone)]
pub enum CaseState {
    /// Complete: an ok record and its parts.
    Done,
    /// The last run of the case failed, with this error.
    Failed(String),
    /// A process is running it (a live marker, or one of another host).
    Running(RunningMarker),
    /// Not run, or its results are incomplete; `stale` is the marker a killed process left.
    Missing {
        /// A marker whose process is dead.
        stale: Option<RunningMarker>,
    },
}

/// The state of every case of `study` in `out`, in case order. Reads the records and the
/// running markers only (never a scheduler).
pub fn case_states(study: &Study, out: &Path) -> Vec<CaseState> {
    study
        .case_list()
        .iter()
        .map(|c| {
            if complete_record(out, &c.id).is_some() {
                return CaseState::Done;
            }
            // A running marker wins over an old failed record: the case is being rerun.
            match read_running(out, &c.id) {
                Some(m) if !m.is_stale(out) => return CaseState::Running(m),
                Some(m) => return CaseState::Missing { stale: Some(m) },
                None => {}
            }
            match read_record(out, &c.id) {
                Some(r) if r.status == Status::Failed => {
                    CaseState::Failed(r.error.unwrap_or_default())
                }
                _ => CaseState::Missing { stale: None },
            }
        })
        .collect()
}

/// Builds the study's top-level tables (`cases.parquet`, the result tables),
/// `manifest.toml` and `provenance.json` in `out` from the case parts on disk, exactly as
/// an unsharded run that found them would (the same [`write_tables`]), computing nothing.
/// Idempotent: the same parts give the same bytes of every table. `reused` is true for
/// every case with a record (its results come from an earlier run). Returns the record of
/// every case (None = missing).
///
/// Holds the study lock exclusively while it reads the parts: it refuses (or, with
/// `wait`, waits) while a run or a shard of the directory is running.
pub fn merge_study(
    study: &Study,
    out: &Path,
    wait: bool,
) -> Result<Vec<Option<CaseRecord>>, RunError> {
    let _lock = lock::acquire(out, lock::Role::Merge, wait)?;
    let t0 = Instant::now();
    let started = SystemTime::now();
    let cases = study.case_list();
    let records: Vec<Option<CaseRecord>> = cases
        .iter()
        .map(|c| {
            complete_record(out, &c.id)
                .or_else(|| read_record(out, &c.id).filter(|r| r.status == Status::Failed))
        })
        .collect();
    let reused: Vec<bool> = records.iter().map(Option::is_some).collect();
    write_manifest(study, out, TablesAt::Study)?;
    write_tables(study, cases, &records, &reused, out, TablesAt::Study)?;
    let count = |s: Status| records.iter().flatten().filter(|r| r.status == s).count();
    let extra = serde_json::json!({
        "merged": true,
        "cases": cases.len(),
        "done": count(Status::Ok),
        "failed": count(Status::Failed),
        "missing": records.iter().filter(|r| r.is_none()).count(),
    });
    write_provenance(
        study,
        out,
        TablesAt::Study,
        started,
        t0.elapsed().as_secs_f64(),
        extra,
    )?;
    Ok(records)
}

/// A typed column of the varied parameter `name`: f64, i64, bool or string after `sample`,
/// the value of the study's first case (a case lacking the parameter gives null). The type
/// comes from the whole study, not from `values`, so that the cases tables of all shards
/// have one schema and can be read together.
fn varied_column(name: &str, sample: Option<&VariedValue>, values: &[&VariedValue]) -> Column {
    fn typed<T>(values: &[&VariedValue], f: impl Fn(&VariedValue) -> Option<T>) -> Vec<Option<T>> {
        values.iter().map(|v| f(v)).collect()
    }
    match sample {
        Some(VariedValue::Float(_)) | None => Column::new(
            name.into(),
            typed(values, |v| match v {
                VariedValue::Float(x) => Some(*x),
                VariedValue::Int(i) => Some(*i as f64),
                _ => None,
            }),
        ),
        Some(VariedValue::Int(_)) => Column::new(
            name.into(),
            typed(values, |v| match v {
                VariedValue::Int(i) => Some(*i),
                _ => None,
            }),
        ),
        Some(VariedValue::Bool(_)) => Column::new(
            name.into(),
            typed(values, |v| match v {
                VariedValue::Bool(b) => Some(*b),
                _ => None,
            }),
        ),
        Some(VariedValue::Str(_)) => Column::new(
            name.into(),
            typed(values, |v| match v {
                VariedValue::Str(s) if s.is_empty() => None,
                VariedValue::Str(s) => Some(s.clone()),
                other => Some(other.to_string()),
            }),
        ),
    }
}

/// Rebuilds `cases.parquet` and every result table from the parts of `cases` (all the
/// study's cases, or a shard's), at `at`.
fn write_tables(
    study: &Study,
    cases: &[Case],
    records: &[Option<CaseRecord>],
    reused: &[bool],
    out: &Path,
    at: TablesAt,
) -> Result<(), RunError> {
    let fail = |e: String| {
        RunError::Output(format!(
            "writing the study tables in {}: {e}",
            out.display()
        ))
    };
    // cases.parquet
    let n = cases.len();
    let mut paths: Vec<String> = Vec::new();
    for c in study.case_list() {
        for (p, _) in &c.varied {
            if !paths.contains(p) {
                paths.push(p.clone());
            }
        }
    }
    let mut cols = vec![
        Column::new(
            "case_index".into(),
            cases.iter().map(|c| c.index as u32).collect::<Vec<_>>(),
        ),
        Column::new(
            "case_id".into(),
            cases.iter().map(|c| c.id.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "status".into(),
            records
                .iter()
                .map(|r| r.as_ref().map_or(Status::Skipped, |r| r.status).name())
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "seed".into(),
            cases.iter().map(|c| c.seed).collect::<Vec<_>>(),
        ),
        Column::new(
            "repeat".into(),
            cases.iter().map(|c| c.repeat).collect::<Vec<_>>(),
        ),
    ];
    let missing = VariedValue::Str(String::new());
    fn value_of<'a>(c: &'a Case, p: &str, missing: &'a VariedValue) -> &'a VariedValue {
        c.varied
            .iter()
            .find(|(q, _)| q == p)
            .map_or(missing, |(_, v)| v)
    }
    for p in &paths {
        let vals: Vec<&VariedValue> = cases.iter().map(|c| value_of(c, p, &missing)).collect();
        let sample = study.case_list().first().map(|c| value_of(c, p, &missing));
        cols.push(varied_column(p, sample, &vals));
    }
    cols.push(Column::new("reused".into(), reused.to_vec()));
    cols.push(Column::new(
        "wall_time_s".into(),
        records
            .iter()
            .map(|r| r.as_ref().map(|r| r.wall_time_s))
            .collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "error".into(),
        records
            .iter()
            .map(|r| r.as_ref().and_then(|r| r.error.clone()))
            .collect::<Vec<_>>(),
    ));
    let mut df = DataFrame::new(n, cols).map_err(|e| fail(e.to_string()))?;
    let meta = vec![
        ("study", study.name.clone()),
        ("manifest_sha256", study.manifest_hash()),
    ];
    // Units: wall time, and each varied parameter's where every case of the study agrees
    // on it (a ballast stiffness is N/m³ or N/m by the case's basis); from the whole
    // study, so that every shard's file carries the same metadata.
    let mut units: Vec<(&str, &str)> = vec![("wall_time_s", "s")];
    for p in &paths {
        let mut of_cases = study.case_list().iter().map(|c| c.unit_of(p));
        if let Some(Some(u)) = of_cases.next()
            && of_cases.all(|v| v == Some(u))
        {
            units.push((p.as_str(), u));
        }
    }
    write_parquet(&at.file(out, "cases", "parquet"), &mut df, &units, &meta)
        .map_err(|e| fail(e.to_string()))?;
    // Result tables: the parts of ok cases, in case order, read and written one part at a
    // time (a table is never whole in memory: a long run's envelope is 1 667 rows a km).
    for table in case::TABLES.iter() {
        let parts: Vec<PathBuf> = cases
            .iter()
            .zip(records)
            .filter_map(|(c, r)| {
                r.as_ref()
                    .filter(|r| r.status == Status::Ok && r.tables.iter().any(|t| t == table.name))
                    .map(|_| parts_dir(out, table.name).join(format!("{}.parquet", c.id)))
            })
            .collect();
        let path = at.file(out, table.name, "parquet");
        let mut writer: Option<PartWriter> = None;
        for part in &parts {
            // A slice of rows at a time (one row group each: a part streamed in chunks
            // reads back in several chunks).
            let slices = read_parquet_slices(part, crate::solve::time::ENVELOPE_CHUNK, |mut df| {
                df.rechunk_mut();
                if writer.is_none() {
                    writer = Some(PartWriter::create(&path, &df, table.units, &meta)?);
                }
                writer.as_mut().expect("started").write(&df)
            });
            slices.map_err(|e: crate::output::parquet::ParquetError| fail(e.to_string()))?;
        }
        match writer {
            Some(w) if w.rows() > 0 => w.finish().map_err(|e| fail(e.to_string()))?,
            _ => {
                if frames_absent(study, table.name) {
                    continue;
                }
                let mut df = (table.empty)();
                write_parquet(&path, &mut df, table.units, &meta)
                    .map_err(|e| fail(e.to_string()))?;
            }
        }
    }
    Ok(())
}

/// True when the study's kind never produces `table`.
fn frames_absent(study: &Study, table: &str) -> bool {
    !case::tables_of(study.kind).contains(&table)
}
