//! The study runner end to end through the CLI: determinism across thread counts, resume
//! after SIGKILL, SIGINT and SIGTERM, failure isolation, stale results, readable tables.

#[path = "common/cli.rs"]
mod cli;

use ballast::output::parquet::{read_parquet, read_units};
use cli::{ballast, column_str, run, stderr, write_manifest};
use polars::prelude::DataFrame;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const MANIFEST: &str = r#"
[study]
name = "runner-test"
description = "small receptance grid for the runner tests"
kind = "receptance"

[base]
"layout.sleepers" = 10
"receptance.frequencies" = [20.0, 80.0, 300.0, 1000.0]
"receptance.directions" = ["vertical", "lateral"]
"receptance.positions" = ["sleeper"]

[grid]
"sleeper.kind" = ["rigid", "beam"]
"ballast.vertical_stiffness" = [3e7, 6e7, 9e7]
"#;

fn table(out: &Path, name: &str) -> DataFrame {
    read_parquet(&out.join(format!("{name}.parquet"))).unwrap()
}

fn column_f64(df: &DataFrame, c: &str) -> Vec<f64> {
    df.column(c)
        .unwrap()
        .f64()
        .unwrap()
        .iter()
        .map(|v| v.unwrap())
        .collect()
}

const CASES: usize = 6;
const ROWS_PER_CASE: usize = 4 * 2 * 3; // frequencies × directions × points

#[test]
fn same_numbers_with_one_or_two_threads_and_readable_tables() {
    let dir = tempfile::tempdir().unwrap();
    let m = write_manifest(dir.path(), MANIFEST);
    let (a, b) = (dir.path().join("j1"), dir.path().join("j2"));
    let o1 = run(&m, &a, &["--jobs", "1"], &[]);
    assert_eq!(o1.status.code(), Some(0), "{}", stderr(&o1));
    let o2 = run(&m, &b, &["--jobs", "2"], &[]);
    assert_eq!(o2.status.code(), Some(0), "{}", stderr(&o2));
    let (ra, rb) = (table(&a, "receptance"), table(&b, "receptance"));
    assert_eq!(ra.height(), CASES * ROWS_PER_CASE);
    for c in ["re", "im", "magnitude", "frequency_hz"] {
        let (x, y) = (column_f64(&ra, c), column_f64(&rb, c));
        let bits = |v: &[f64]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&x),
            bits(&y),
            "column {c} differs between --jobs 1 and 2"
        );
    }
    assert_eq!(column_str(&ra, "case_id"), column_str(&rb, "case_id"));
    // cases.parquet: typed columns, one row per case.
    let cases = table(&a, "cases");
    assert_eq!(cases.height(), CASES);
    assert!(column_str(&cases, "status").iter().all(|s| s == "ok"));
    assert_eq!(
        column_str(&cases, "sleeper.kind"),
        ["rigid", "rigid", "rigid", "beam", "beam", "beam"]
    );
    assert_eq!(
        column_f64(&cases, "ballast.vertical_stiffness"),
        [3e7, 6e7, 9e7, 3e7, 6e7, 9e7]
    );
    let units = read_units(&a.join("receptance.parquet")).unwrap();
    assert_eq!(units["magnitude"], "m/N");
    assert_eq!(units["frequency_hz"], "Hz");
    for f in ["manifest.toml", "provenance.json"] {
        assert!(a.join(f).is_file(), "{f} missing");
    }
    let prov: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("provenance.json")).unwrap()).unwrap();
    for key in [
        "ballast_version",
        "git_commit",
        "git_dirty",
        "manifest_sha256",
        "start_time",
        "end_time",
        "host",
        "threads",
    ] {
        assert!(prov.get(key).is_some(), "provenance lacks {key}");
    }
    assert_eq!(prov["threads"], 1);
    // At most --jobs cases in flight: from the start and end times in the case records.
    assert_eq!(max_cases_at_once(&a), 1, "--jobs 1 ran cases concurrently");
    assert!(
        max_cases_at_once(&b) <= 2,
        "--jobs 2 ran more than 2 cases at once"
    );
}

/// The largest number of cases whose [start, end] intervals (from parts/status/*.json)
/// overlap at one instant.
fn max_cases_at_once(out: &Path) -> usize {
    let mut events: Vec<(f64, i32)> = Vec::new();
    for e in std::fs::read_dir(out.join("parts/status")).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_none_or(|x| x != "json") {
            continue;
        }
        let rec: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let (start, end) = (rec["start_unix_s"].as_f64(), rec["end_unix_s"].as_f64());
        let (start, end) = (start.expect("start time"), end.expect("end time"));
        assert!(end >= start, "{}", path.display());
        events.push((start, 1));
        // An end sorts before a start at the same instant: touching is not overlapping.
        events.push((end, -1));
    }
    assert_eq!(events.len(), 2 * CASES);
    events.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    let (mut now, mut max) = (0, 0);
    for (_, d) in events {
        now += d;
        max = max.max(now);
    }
    max as usize
}

#[test]
fn rerun_skips_complete_cases_and_reruns_changed_ones() {
    let dir = tempfile::tempdir().unwrap();
    let m = write_manifest(dir.path(), MANIFEST);
    let out = dir.path().join("out");
    let o = run(&m, &out, &[], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let first = table(&out, "receptance");
    // Same manifest: everything is skipped, the table is unchanged.
    let o = run(&m, &out, &[], &[]);
    assert!(
        stderr(&o).contains("done 0, failed 0, reused 6"),
        "{}",
        stderr(&o)
    );
    assert!(table(&out, "receptance").equals(&first));
    let reused = table(&out, "cases")
        .column("reused")
        .unwrap()
        .bool()
        .unwrap()
        .clone();
    assert!(reused.iter().all(|v| v == Some(true)));
    // Change one value: only the cases with that value rerun; the old ones' results are
    // not in the tables any more.
    let changed = MANIFEST.replace("9e7]", "1.2e8]");
    let m2 = write_manifest(dir.path(), &changed);
    let o = run(&m2, &out, &[], &[]);
    assert!(
        stderr(&o).contains("done 2, failed 0, reused 4"),
        "{}",
        stderr(&o)
    );
    let cases = table(&out, "cases");
    let ids = column_str(&cases, "case_id");
    let r = table(&out, "receptance");
    assert_eq!(r.height(), CASES * ROWS_PER_CASE);
    let mut rids = column_str(&r, "case_id");
    rids.dedup();
    assert_eq!(
        rids, ids,
        "receptance rows must be exactly the manifest's cases, in order"
    );
    // --force reruns all.
    let o = run(&m2, &out, &["--force"], &[]);
    assert!(
        stderr(&o).contains("done 6, failed 0, reused 0"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_failing_case_is_recorded_and_the_others_go_on() {
    let dir = tempfile::tempdir().unwrap();
    let m = write_manifest(dir.path(), MANIFEST);
    let out = dir.path().join("out");
    // Case 1 returns an error, case 3 panics, case 4 produces a NaN.
    let o = run(&m, &out, &[], &[("BALLAST_FAIL_CASE", "1,3:panic,4:nan")]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("done 3, failed 3"), "{}", stderr(&o));
    let cases = table(&out, "cases");
    let status = column_str(&cases, "status");
    assert_eq!(status, ["ok", "failed", "ok", "failed", "failed", "ok"]);
    let errors = column_str(&cases, "error");
    assert!(errors[1].contains("failure injected"), "{errors:?}");
    assert!(errors[3].contains("panicked: panic injected"), "{errors:?}");
    assert!(errors[4].contains("non-finite"), "{errors:?}");
    assert_eq!(table(&out, "receptance").height(), 3 * ROWS_PER_CASE);
    // The failed cases are rerun next time, the others are skipped.
    let o = run(&m, &out, &[], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("done 3, failed 0, reused 3"),
        "{}",
        stderr(&o)
    );
    assert_eq!(table(&out, "receptance").height(), CASES * ROWS_PER_CASE);
}

/// Finished cases: complete `<id>.json` records only. A run killed mid-write leaves a hidden
/// `.<id>.json.XXXX.tmp` next to them, which is not a finished case.
fn status_files(out: &Path) -> usize {
    std::fs::read_dir(out.join("parts/status"))
        .map(|d| {
            d.filter_map(Result::ok)
                .filter(|e| {
                    let name = e.file_name();
                    let name = name.to_string_lossy();
                    !name.starts_with('.') && name.ends_with(".json")
                })
                .count()
        })
        .unwrap_or(0)
}

fn spawn_slow(m: &Path, out: &Path) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_ballast"))
        .args([
            "run",
            m.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--jobs",
            "1",
        ])
        .env("BALLAST_CASE_DELAY_MS", "400")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn wait_for_status_files(out: &Path, n: usize) {
    let t0 = Instant::now();
    while status_files(out) < n {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "cases did not finish"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn resume_after_sigkill_loses_and_duplicates_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let m = write_manifest(dir.path(), MANIFEST);
    let out = dir.path().join("out");
    let mut child = spawn_slow(&m, &out);
    wait_for_status_files(&out, 2);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let finished = status_files(&out);
    assert!(finished < CASES, "killed too late to test resume");
    // Every part on disk is whole (atomic writes), no temporary file is left behind as a
    // part, and the resumed run recomputes only the unfinished cases.
    for entry in std::fs::read_dir(out.join("parts/receptance")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "parquet") {
            assert_eq!(read_parquet(&p).unwrap().height(), ROWS_PER_CASE, "{p:?}");
        }
    }
    // A temporary file a kill can leave mid-write (its name as output::atomic makes it),
    // for a case that did not finish: the resumed run deletes it.
    let plan = ballast(&["plan", m.to_str().unwrap()], &[]);
    let plan = String::from_utf8_lossy(&plan.stdout).into_owned();
    let unfinished = plan
        .lines()
        .filter_map(|l| l.split('\t').nth(1))
        .find(|id| id.len() == 16 && !out.join("parts/status").join(format!("{id}.json")).exists())
        .expect("an unfinished case in the plan")
        .to_owned();
    let stale = out
        .join("parts/receptance")
        .join(format!(".{unfinished}.parquet.Ab12Cd.tmp"));
    std::fs::write(&stale, b"torn").unwrap();
    let o = run(&m, &out, &[], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!stale.exists(), "the stale temporary file is left");
    let expect = format!("done {}, failed 0, reused {finished}", CASES - finished);
    assert!(stderr(&o).contains(&expect), "{}", stderr(&o));
    let r = table(&out, "receptance");
    assert_eq!(r.height(), CASES * ROWS_PER_CASE);
    // Identical to an uninterrupted run.
    let clean = dir.path().join("clean");
    run(&m, &clean, &[], &[]);
    assert!(r.equals(&table(&clean, "receptance")));
}

fn signal_stops_new_cases_writes_consistent_tables_and_exits_130(signal: &str) {
    let dir = tempfile::tempdir().unwrap();
    let m = write_manifest(dir.path(), MANIFEST);
    let out = dir.path().join("out");
    let child = spawn_slow(&m, &out);
    wait_for_status_files(&out, 1);
    let pid = child.id().to_string();
    assert!(
        Command::new("kill")
            .args([signal, &pid])
            .status()
            .unwrap()
            .success()
    );
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{signal}: {}", stderr(&o));
    let cases = table(&out, "cases");
    let status = column_str(&cases, "status");
    let ok = status.iter().filter(|s| *s == "ok").count();
    assert!((1..CASES).contains(&ok), "{status:?}");
    assert!(
        status.iter().all(|s| s == "ok" || s == "skipped"),
        "{status:?}"
    );
    assert_eq!(table(&out, "receptance").height(), ok * ROWS_PER_CASE);
    let o = run(&m, &out, &[], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(table(&out, "receptance").height(), CASES * ROWS_PER_CASE);
}

#[test]
fn sigint_stops_new_cases_writes_consistent_tables_and_exits_130() {
    signal_stops_new_cases_writes_consistent_tables_and_exits_130("-INT");
}

#[test]
fn sigterm_stops_new_cases_writes_consistent_tables_and_exits_130() {
    signal_stops_new_cases_writes_consistent_tables_and_exits_130("-TERM");
}

#[test]
fn plan_lists_cases_without_solving() {
    let dir = tempfile::tempdir().unwrap();
    let m = write_manifest(dir.path(), MANIFEST);
    let o = ballast(&["plan", m.to_str().unwrap()], &[]);
    assert_eq!(o.status.code(), Some(0));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("index\tid\tsleeper.kind\tballast.vertical_stiffness"),
        "{text}"
    );
    assert!(text.contains("6 cases"), "{text}");
    assert_eq!(
        text.lines()
            .filter(|l| l.starts_with(char::is_numeric) && l.contains('\t'))
            .count(),
        6
    );
    assert!(!dir.path().join("results").exists());
}

#[test]
fn tables_read_with_pyarrow_and_duckdb_when_available() {
    // CI installs pyarrow and duckdb (see .ci/run) and sets CI; elsewhere the test is
    // skipped with a message when they are missing.
    if !cli::python_has(&["pyarrow", "duckdb"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let m = write_manifest(dir.path(), MANIFEST);
    let out = dir.path().join("out");
    assert_eq!(run(&m, &out, &[], &[]).status.code(), Some(0));
    let script = format!(
        r#"
import json, pyarrow.parquet as pq, duckdb
d = "{d}"
t = pq.read_table(d + "/receptance.parquet")
assert t.num_rows == {rows}, t.num_rows
assert str(t.schema.field("magnitude").type) == "double"
assert t.schema.field("magnitude").metadata[b"unit"] == b"m/N"
assert json.loads(t.schema.metadata[b"units"])["frequency_hz"] == "Hz"
c = pq.read_table(d + "/cases.parquet")
assert str(c.schema.field("ballast.vertical_stiffness").type) == "double"
assert str(c.schema.field("case_index").type) == "uint32"
n = duckdb.sql(f"select count(*) from '{{d}}/receptance.parquet' r join '{{d}}/cases.parquet' c using (case_id) where c.status = 'ok'").fetchall()[0][0]
assert n == {rows}, n
print("ok")
"#,
        d = out.display(),
        rows = CASES * ROWS_PER_CASE
    );
    cli::python(&script, cli::NO_ARGS);
}

#[test]
fn built_in_quick_study_is_the_shipped_manifest_and_plans_the_three_sleeper_types() {
    // `ballast run` without a manifest (the README's main job) uses studies/quick.toml.
    let shipped =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/quick.toml"))
            .unwrap();
    assert_eq!(ballast::cli::DEFAULT_STUDY, shipped);
    let o = ballast(&["plan"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for kind in ["rigid", "beam", "solid"] {
        assert!(
            text.lines().any(|l| l.ends_with(&format!("\t{kind}"))),
            "{text}"
        );
    }
    assert!(text.contains("3 cases"), "{text}");
}
