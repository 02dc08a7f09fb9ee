//! A time study over a measured track-geometry file, from the CLI, as a user runs one:
//! the distance comes from the profile (no `layout.sleepers`, no `time.distance`), the
//! vehicle runs on the travelling window to the profile's end, and the study writes
//! maxima, PSDs, the envelope of every sleeper passed, the section statistics and a
//! streamed MCAP log. A run killed mid-case resumes and gives the same results as an
//! uninterrupted one, to the byte.
//!
//! Lean for CI: a 160 m synthetic profile, rigid sleepers, a 60-sleeper window, the coarse
//! rail mesh set explicitly, 50 m sections (≈ 23 000 steps a run).

#[path = "common/cli.rs"]
mod cli;

use ballast::output::parquet::read_parquet;
use polars::prelude::{DataFrame, SerReader};
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Length of the synthetic profile, m (rows every 0.25 m from 0).
const PROFILE_M: f64 = 160.0;
/// Sleeper spacing of the default layout, m.
const SPACING: f64 = 0.6;

/// A smooth synthetic track-geometry file: vertical and lateral sines of 12–37 m
/// wavelength, 1–2 mm, different on the two rails.
fn write_profile(path: &Path) {
    let mut f = std::fs::File::create(path).unwrap();
    writeln!(
        f,
        "distance_m,left_vertical_mm,right_vertical_mm,left_lateral_mm,right_lateral_mm"
    )
    .unwrap();
    let tau = std::f64::consts::TAU;
    let mut k = 0;
    loop {
        let s = k as f64 * 0.25;
        if s > PROFILE_M + 1e-9 {
            break;
        }
        let lv = 2.0 * (tau * s / 23.0).sin();
        let rv = 1.5 * (tau * s / 17.0 + 0.4).sin();
        let ll = 1.0 * (tau * s / 37.0).sin();
        let rl = 1.0 * (tau * s / 12.0 + 1.0).sin();
        writeln!(f, "{s:.2},{lv:.6},{rv:.6},{ll:.6},{rl:.6}").unwrap();
        k += 1;
    }
}

const MANIFEST: &str = r#"
[study]
name = "measured-run"
description = "Rigid sleepers over a measured profile, the whole profile on the travelling window"
kind = "time"

[base]
"sleeper.kind" = "rigid"
"layout.rail_elements_per_bay" = 4
"time.window" = 60
"time.irregularity" = "measured:profile.csv"
"time.section_length" = 50.0
"#;

fn table(out: &Path, name: &str) -> DataFrame {
    read_parquet(&out.join(format!("{name}.parquet")))
        .unwrap_or_else(|e| panic!("{name}.parquet in {}: {e}", out.display()))
}

fn f64s(df: &DataFrame, c: &str) -> Vec<f64> {
    df.column(c)
        .unwrap()
        .cast(&polars::prelude::DataType::Float64)
        .unwrap()
        .f64()
        .unwrap()
        .iter()
        .map(|v| v.unwrap())
        .collect()
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn a_measured_profile_runs_to_its_end_and_a_killed_case_resumes_to_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    write_profile(&dir.path().join("profile.csv"));
    let m = cli::write_manifest(dir.path(), MANIFEST);

    // An uninterrupted run.
    let full = dir.path().join("full");
    let o = cli::run(&m, &full, &[], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", cli::stderr(&o));

    // The run covers the whole profile: the rear wheelset starts `margin` (6 m) after its
    // first row and the front wheelset ends 6 m before its last row, so the sleepers
    // passed by a wheel reach to within 6 m (+ half a spacing) of the profile's end.
    let env = table(&full, "envelope");
    let x = f64s(&env, "x_m");
    let last = x.iter().cloned().fold(f64::MIN, f64::max);
    assert!(
        (last - (PROFILE_M - 6.0)).abs() <= SPACING,
        "last sleeper passed at {last} m"
    );
    // Every sleeper between the first and the last has its row, in track order.
    for w in x.windows(2) {
        assert!((w[1] - w[0] - SPACING).abs() < 1e-9, "{} → {}", w[0], w[1]);
    }
    let wheels = f64s(&env, "wheels");
    let complete = wheels.iter().filter(|&&n| n == 8.0).count();
    // All 8 wheels pass (within the analysis window) the sleepers from the front
    // wheelset's position at the analysis start (6 + 20.5 + 15 = 41.5 m) to the rear
    // wheelset's at the end (160 − 6 − 20.5 = 133.5 m): ~92 m of track.
    eprintln!("{complete} sleepers passed by all 8 wheels");
    let covered = complete as f64 * SPACING;
    assert!(
        covered > 85.0 && covered < 97.0,
        "{complete} sleepers passed by all 8 wheels"
    );
    // Sections of 50 m along the track: the analysis covers the car-body centre from
    // ~31 m to ~138 m, so sections 0 … 2 ([0, 50), [50, 100), [100, 150)).
    let sec = table(&full, "sections");
    let starts: std::collections::BTreeSet<i64> =
        f64s(&sec, "start_m").iter().map(|&v| v as i64).collect();
    assert_eq!(starts.into_iter().collect::<Vec<_>>(), vec![0, 50, 100]);
    assert_eq!(table(&full, "maxima").height(), 1);
    assert!(table(&full, "psd").height() > 0);
    let logs = files_in(&full.join("logs"));
    assert_eq!(logs.len(), 1, "{logs:?}");
    assert!(logs[0].ends_with(".mcap"));

    // The same study killed while its case runs (the streamed log is half written), then
    // resumed: the same tables and the same log, to the byte. Both these runs hand the
    // envelope rows out every 16 sleepers (a real run every ENVELOPE_CHUNK = 1 024, ~610 m)
    // and write them into the case's part while it runs, as a long run does; the
    // uninterrupted run above kept them to the end: the tables must not tell the two apart.
    let chunked = [("BALLAST_ENVELOPE_CHUNK", "16")];
    let killed = dir.path().join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_ballast"))
        .args(["run", m.to_str().unwrap(), "--out"])
        .arg(&killed)
        .arg("--quiet")
        .envs(chunked)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    // Wait for the case's running marker, then let it run a little.
    while files_in(&killed.join("parts/running")).is_empty() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the case never started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(700));
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(
        !killed.join("maxima.parquet").exists(),
        "killed too late: the case had finished"
    );
    let o = cli::run(&m, &killed, &[], &chunked);
    assert_eq!(o.status.code(), Some(0), "{}", cli::stderr(&o));
    // No part file half written by the killed process is left.
    let parts = files_in(&killed.join("parts/envelope"));
    assert!(parts.iter().all(|f| !f.ends_with(".tmp")), "{parts:?}");
    assert_eq!(parts.len(), 1, "{parts:?}");
    // The chunked runs did hand the rows out: their part is written from the rows spilled
    // while the case ran (one row group: fewer than 1 024) and then the rows still in the
    // window at the end (another); the uninterrupted run's at once.
    let row_groups = |out: &Path| {
        let f = std::fs::File::open(out.join("parts/envelope").join(&parts[0])).unwrap();
        polars::prelude::ParquetReader::new(f)
            .get_metadata()
            .unwrap()
            .row_groups
            .len()
    };
    assert_eq!(row_groups(&full), 1);
    assert_eq!(row_groups(&killed), 2);
    for t in ["maxima", "psd", "envelope", "sections"] {
        let (a, b) = (
            std::fs::read(full.join(format!("{t}.parquet"))).unwrap(),
            std::fs::read(killed.join(format!("{t}.parquet"))).unwrap(),
        );
        assert!(a == b, "{t}.parquet differs after the resume");
    }
    assert_eq!(files_in(&killed.join("logs")), logs, "one finished log");
    let (a, b) = (
        std::fs::read(full.join("logs").join(&logs[0])).unwrap(),
        std::fs::read(killed.join("logs").join(&logs[0])).unwrap(),
    );
    assert!(a == b, "the MCAP log differs after the resume");
}
