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
//! - `manifest.toml` (the manifest as resolved) and `provenance.json`.
//!
//! A rerun skips complete cases with the same id (ids hash the resolved parameters and the
//! model version) and reruns the rest; `--force` reruns all.
//!
//! `cases.parquet` has one row per case of the manifest: `case_index`, `case_id`,
//! `status` (`ok`, `failed`, or `pending` when an interrupted run never started it),
//! `seed`, `repeat`, one typed column per varied parameter (named by its path),
//! `reused` (true when the results were complete from an earlier run and skipped this
//! time), `wall_time_s` (elapsed time of the case; cases share the cores) and `error`.
//! Units are in the schema metadata: `wall_time_s` and each varied parameter that has one
//! (`ballast.vertical_stiffness`: `N/m^3`, `time.speed`: `km/h`).

pub mod case;
mod progress;

use crate::output::atomic::write_bytes_atomic;
use crate::output::parquet::{read_parquet, write_parquet};
use crate::study::{Case, Study, VariedValue};
use case::{CaseOutput, execute};
use polars::prelude::{Column, DataFrame};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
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
}

/// Final state of a case in `cases.parquet`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Results complete.
    Ok,
    /// The case returned an error, panicked or produced non-finite values.
    Failed,
    /// Not run (the study was interrupted first).
    Pending,
}

impl Status {
    fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Failed => "failed",
            Status::Pending => "pending",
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
}

/// Counts at the end of a run.
#[derive(Debug, Clone, Default)]
pub struct RunSummary {
    /// Cases computed in this run and ok.
    pub done: usize,
    /// Cases failed in this run.
    pub failed: usize,
    /// Cases whose complete results were reused.
    pub skipped: usize,
    /// Cases not run because the study was interrupted.
    pub pending: usize,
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

/// An error that stops the whole run (output directory unusable, tables unwritable).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct RunError(pub String);

fn parts_dir(out: &Path, table: &str) -> PathBuf {
    out.join("parts").join(table)
}

fn status_path(out: &Path, id: &str) -> PathBuf {
    parts_dir(out, "status").join(format!("{id}.json"))
}

/// The record of a case whose results are complete on disk, if any.
pub fn complete_record(out: &Path, id: &str) -> Option<CaseRecord> {
    let text = std::fs::read_to_string(status_path(out, id)).ok()?;
    let rec: CaseRecord = serde_json::from_str(&text).ok()?;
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
    Ok(tables)
}

fn write_record(out: &Path, rec: &CaseRecord) -> Result<(), RunError> {
    let bytes = serde_json::to_vec_pretty(rec).expect("record serializes");
    write_bytes_atomic(&status_path(out, &rec.id), &bytes)
        .map_err(|e| RunError(format!("writing the record of case {}: {e}", rec.id)))
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic".to_string()
    }
}

/// Runs one case with failure isolation; writes its parts and its record.
fn run_case(out: &Path, case: &Case) -> Result<CaseRecord, RunError> {
    let t0 = Instant::now();
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| execute(case, out)));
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
    };
    write_record(out, &rec)?;
    Ok(rec)
}

/// Runs `study` with `opts`. Returns the summary and the final record of every case
/// (None = pending).
pub fn run_study(
    study: &Study,
    opts: &RunOptions,
) -> Result<(RunSummary, Vec<Option<CaseRecord>>), RunError> {
    let t0 = Instant::now();
    let started = SystemTime::now();
    let cases = study.cases();
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| RunError(format!("cannot create {}: {e}", opts.out.display())))?;
    write_bytes_atomic(
        &opts.out.join("manifest.toml"),
        study.resolved_toml().as_bytes(),
    )
    .map_err(|e| RunError(format!("writing manifest.toml: {e}")))?;

    let mut records: Vec<Option<CaseRecord>> = vec![None; cases.len()];
    let mut reused = vec![false; cases.len()];
    let mut summary = RunSummary::default();
    let mut todo = Vec::new();
    for (k, case) in cases.iter().enumerate() {
        match (!opts.force)
            .then(|| complete_record(&opts.out, &case.id))
            .flatten()
        {
            Some(rec) => {
                records[k] = Some(rec);
                reused[k] = true;
                summary.skipped += 1;
            }
            None => todo.push(k),
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.unwrap_or(0))
        .build()
        .map_err(|e| RunError(format!("cannot start worker threads: {e}")))?;
    let threads = pool.current_num_threads();
    let reporter = progress::Reporter::new(cases.len(), summary.skipped, opts.quiet);
    // Quiet panics: a failing case is reported through its record, not a backtrace.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let results: Vec<(usize, Option<Result<CaseRecord, RunError>>)> = pool.install(|| {
        use rayon::prelude::*;
        todo.par_iter()
            .map(|&k| {
                if STOP.load(Ordering::SeqCst) {
                    return (k, None);
                }
                let case = &cases[k];
                let token = reporter.start(case);
                let rec = run_case(&opts.out, case);
                if let Ok(r) = &rec {
                    reporter.finish(token, case, r);
                }
                (k, Some(rec))
            })
            .collect()
    });
    std::panic::set_hook(hook);
    reporter.done();
    for (k, r) in results {
        match r {
            None => summary.pending += 1,
            Some(r) => {
                let r = r?;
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
    write_tables(study, &cases, &records, &reused, &opts.out)?;
    let provenance = serde_json::json!({
        "ballast_version": env!("CARGO_PKG_VERSION"),
        "model_version": crate::study::MODEL_VERSION,
        "git_commit": env!("BALLAST_GIT_COMMIT"),
        "git_dirty": env!("BALLAST_GIT_DIRTY") == "true",
        "manifest_sha256": study.manifest_hash(),
        "study": study.name,
        "start_time": humantime::format_rfc3339_seconds(started).to_string(),
        "end_time": humantime::format_rfc3339_seconds(SystemTime::now()).to_string(),
        "host": gethostname::gethostname().to_string_lossy(),
        "threads": threads,
        "cases": cases.len(),
        "done": summary.done,
        "failed": summary.failed,
        "skipped": summary.skipped,
        "pending": summary.pending,
        "interrupted": summary.interrupted,
        "wall_time_s": summary.wall_time_s,
    });
    write_bytes_atomic(
        &opts.out.join("provenance.json"),
        serde_json::to_string_pretty(&provenance)
            .unwrap()
            .as_bytes(),
    )
    .map_err(|e| RunError(format!("writing provenance.json: {e}")))?;
    Ok((summary, records))
}

/// A typed column of the varied parameter `name`: f64, i64, bool or string after the
/// first case's value (a case lacking the parameter gives null).
fn varied_column(name: &str, values: &[&VariedValue]) -> Column {
    fn typed<T>(values: &[&VariedValue], f: impl Fn(&VariedValue) -> Option<T>) -> Vec<Option<T>> {
        values.iter().map(|v| f(v)).collect()
    }
    match values.first() {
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

/// Rebuilds `cases.parquet` and every result table from the parts of `cases`.
fn write_tables(
    study: &Study,
    cases: &[Case],
    records: &[Option<CaseRecord>],
    reused: &[bool],
    out: &Path,
) -> Result<(), RunError> {
    let fail = |e: String| {
        RunError(format!(
            "writing the study tables in {}: {e}",
            out.display()
        ))
    };
    // cases.parquet
    let n = cases.len();
    let mut paths: Vec<String> = Vec::new();
    for c in cases {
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
                .map(|r| r.as_ref().map_or(Status::Pending, |r| r.status).name())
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
    for p in &paths {
        let vals: Vec<&VariedValue> = cases
            .iter()
            .map(|c| {
                c.varied
                    .iter()
                    .find(|(q, _)| q == p)
                    .map_or(&missing, |(_, v)| v)
            })
            .collect();
        cols.push(varied_column(p, &vals));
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
    // Units: wall time, and each varied parameter's where every case agrees on it (a
    // ballast stiffness is N/m³ or N/m by the case's basis).
    let mut units: Vec<(&str, &str)> = vec![("wall_time_s", "s")];
    for p in &paths {
        let mut of_cases = cases.iter().map(|c| c.unit_of(p));
        if let Some(Some(u)) = of_cases.next()
            && of_cases.all(|v| v == Some(u))
        {
            units.push((p.as_str(), u));
        }
    }
    write_parquet(&out.join("cases.parquet"), &mut df, &units, &meta)
        .map_err(|e| fail(e.to_string()))?;
    // Result tables: the parts of ok cases, in case order.
    let mut by_table: BTreeMap<String, Vec<DataFrame>> = BTreeMap::new();
    for (c, r) in cases.iter().zip(records) {
        let Some(r) = r.as_ref().filter(|r| r.status == Status::Ok) else {
            continue;
        };
        for t in &r.tables {
            let part = parts_dir(out, t).join(format!("{}.parquet", c.id));
            let df = read_parquet(&part).map_err(|e| fail(e.to_string()))?;
            by_table.entry(t.clone()).or_default().push(df);
        }
    }
    for table in case::TABLES.iter() {
        let frames = by_table.remove(table.name).unwrap_or_default();
        let mut df = match frames.split_first() {
            None => (table.empty)(),
            Some((first, rest)) => {
                let mut df = first.clone();
                for f in rest {
                    df.vstack_mut(f).map_err(|e| fail(e.to_string()))?;
                }
                df
            }
        };
        if df.height() == 0 && frames_absent(study, table.name) {
            continue;
        }
        df.align_chunks();
        write_parquet(
            &out.join(format!("{}.parquet", table.name)),
            &mut df,
            table.units,
            &meta,
        )
        .map_err(|e| fail(e.to_string()))?;
    }
    Ok(())
}

/// True when the study's kind never produces `table`.
fn frames_absent(study: &Study, table: &str) -> bool {
    !case::tables_of(study.kind).contains(&table)
}
