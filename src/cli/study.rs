//! `ballast plan` and `ballast run`: study manifests.

use super::CliError;
use crate::runner::{RunOptions, STOP, Shard, Status, run_study};
use crate::study::{Study, StudyKind};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

/// The study `ballast run` and `ballast plan` use when no manifest is given: the vehicle at
/// 200 km/h over an irregular track on the three sleeper types, in the time domain
/// (studies/quick.toml).
pub const DEFAULT_STUDY: &str = include_str!("../../studies/quick.toml");

/// Arguments of `ballast plan`.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// Study manifest (TOML); the built-in studies/quick.toml when omitted.
    pub manifest: Option<PathBuf>,
}

/// Arguments of `ballast run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Study manifest (TOML); the built-in studies/quick.toml when omitted.
    pub manifest: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Output directory (default: results/<study name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Rerun every case, even those whose results are complete.
    #[arg(long)]
    pub force: bool,
    /// Plain one-line-per-case progress, no bars.
    #[arg(long)]
    pub quiet: bool,
    /// Run only shard I of N (0 <= I < N): the cases whose index k has k mod N = I. Writes
    /// the case parts and the shard's own tables under shards/, never the top-level
    /// tables (`ballast merge` builds those).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// When another run holds the results directory (or this shard of it), wait until it
    /// has finished instead of stopping with exit code 2 (for scripted pipelines); then
    /// run, reusing what it completed.
    #[arg(long)]
    pub wait: bool,
    /// Most time cases that share a track (they differ only in irregularity, vehicle,
    /// contact, speed or distance) run in lock step through one factorisation; 1 runs
    /// every case on its own. Results are bit-identical either way.
    #[arg(long, value_name = "B", default_value_t = crate::runner::DEFAULT_BATCH)]
    pub batch: usize,
}

pub(super) fn load(manifest: Option<&Path>) -> Result<Study, CliError> {
    match manifest {
        Some(p) => Study::load(p),
        None => Study::from_str(DEFAULT_STUDY, Path::new("studies/quick.toml (built in)")),
    }
    .map_err(|e| CliError::Input(e.to_string()))
}

fn human_bytes(n: usize) -> String {
    let n = n as f64;
    if n < 1e3 {
        format!("{n:.0} B")
    } else if n < 1e6 {
        format!("{:.1} kB", n / 1e3)
    } else if n < 1e9 {
        format!("{:.1} MB", n / 1e6)
    } else {
        format!("{:.2} GB", n / 1e9)
    }
}

/// Runs `ballast plan`.
pub fn run_plan(a: PlanArgs) -> Result<(), CliError> {
    let study = load(a.manifest.as_deref())?;
    let cases = study.case_list();
    println!(
        "study {} ({}): {}",
        study.name, study.kind, study.description
    );
    let paths = study.varied_paths();
    let header: Vec<String> = ["index".to_string(), "id".to_string()]
        .into_iter()
        .chain(paths.iter().cloned())
        .collect();
    println!("{}", header.join("\t"));
    for c in cases {
        let mut row = vec![c.index.to_string(), c.id.clone()];
        row.extend(c.varied.iter().map(|(_, v)| v.to_string()));
        println!("{}", row.join("\t"));
    }
    // The rail mesh, which a case that does not set it derives from its frequencies or
    // its irregularity (`layout.rail_elements_per_bay`): say what the cases got.
    let mut meshes: Vec<(usize, usize)> = Vec::new();
    for c in cases {
        let n = c.params.layout.rail_elements_per_bay;
        match meshes.iter_mut().find(|(m, _)| *m == n) {
            Some((_, k)) => *k += 1,
            None => meshes.push((n, 1)),
        }
    }
    meshes.sort_unstable();
    let meshes: Vec<String> = match meshes.as_slice() {
        [(n, _)] => vec![format!("{n} (every case)")],
        _ => meshes
            .iter()
            .map(|(n, k)| format!("{n} ({k} of {})", cases.len()))
            .collect(),
    };
    if !cases.is_empty() {
        println!("rail elements a bay: {}", meshes.join(", "));
    }
    match study.kind {
        StudyKind::Receptance => {
            let rows = study.estimated_receptance_rows();
            // ~10 columns of 8 bytes before compression; zstd roughly halves it.
            let bytes = rows * 80 / 2;
            println!(
                "{} cases; receptance.parquet ≈ {} rows, ≈ {} on disk",
                cases.len(),
                rows,
                human_bytes(bytes)
            );
        }
        StudyKind::Time => {
            // Formulas in `TimeOutputEstimate`: steps = run distance / speed / dt; maxima
            // one row per case; PSD rows = PSD signals × (psd_segment/dt/2 + 1) bins; MCAP
            // ≈ logged signals × steps/log_decimation × ~12 bytes (compressed).
            let e = study.estimated_time_output();
            println!(
                "{} cases, {} time steps in all; maxima.parquet {} rows, psd.parquet ≈ {} \
                 rows (≈ {}), envelope.parquet ≈ {} rows, sections.parquet ≈ {} rows, MCAP \
                 logs ≈ {}",
                cases.len(),
                e.steps,
                e.maxima_rows,
                e.psd_rows,
                // case_id, signal, frequency, value: ~4 columns of 8 bytes, halved by zstd.
                human_bytes(e.psd_rows * 32 / 2),
                e.envelope_rows,
                e.section_rows,
                human_bytes(e.mcap_bytes)
            );
        }
    }
    Ok(())
}

/// Installs the SIGINT/SIGTERM handler: the first signal stops new cases from
/// starting; a second one exits at once (the finished cases' parts are on disk).
pub(super) fn install_signal_handler() {
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("interrupted: finishing the running cases, starting no new one");
    });
}

/// Runs `ballast run`; returns the process exit code (0, 1 or 130).
pub fn run_run(a: RunArgs) -> Result<i32, CliError> {
    let study = load(a.manifest.as_deref())?;
    if a.jobs == Some(0) {
        return Err(CliError::Input("--jobs: expected at least 1".into()));
    }
    if a.batch == 0 {
        return Err(CliError::Input("--batch: expected at least 1".into()));
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&study.name));
    if let Some(s) = a.shard {
        let other: Vec<String> = crate::runner::shard::existing_counts(&out)
            .into_iter()
            .filter(|&n| n != s.count)
            .map(|n| n.to_string())
            .collect();
        if !other.is_empty() {
            return Err(CliError::Input(format!(
                "--shard {s}: {} already holds the tables of a split into {} shards; the \
                 shards of one directory must share one count (their files are read \
                 together), so use that count, or remove {} to split differently",
                out.display(),
                other.join(" and "),
                out.join("shards").display()
            )));
        }
    }
    install_signal_handler();
    let opts = RunOptions {
        jobs: a.jobs,
        out: out.clone(),
        force: a.force,
        quiet: a.quiet,
        shard: a.shard,
        wait: a.wait,
        batch: a.batch,
    };
    match a.shard {
        None => eprintln!(
            "study {}: {} cases → {}",
            study.name,
            study.case_count(),
            out.display()
        ),
        Some(s) => eprintln!(
            "study {}: shard {s}, {} of {} cases → {}",
            study.name,
            s.case_indices(study.case_count()).count(),
            study.case_count(),
            out.display()
        ),
    }
    let (summary, records) = run_study(&study, &opts)?;
    let failed = records
        .iter()
        .flatten()
        .filter(|r| r.status == Status::Failed)
        .count();
    eprintln!(
        "done {}, failed {}, reused {} (already complete), skipped {} (not run); wall time {:.1} s",
        summary.done, failed, summary.reused, summary.skipped, summary.wall_time_s
    );
    for (c, r) in study.case_list().iter().zip(&records) {
        if let Some(r) = r.as_ref().filter(|r| r.status == Status::Failed) {
            eprintln!(
                "  failed: case {} {}: {}",
                c.index,
                c.id,
                r.error.as_deref().unwrap_or("")
            );
        }
    }
    if summary.interrupted {
        eprintln!("interrupted; run the same command again to finish the study");
    }
    match a.shard {
        None => eprintln!("tables in {}", out.display()),
        Some(_) => eprintln!(
            "shard tables in {} (`ballast merge {}` builds the study's tables)",
            out.join("shards").display(),
            out.display()
        ),
    }
    Ok(summary.exit_code(failed))
}
