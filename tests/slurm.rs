//! A study run as a Slurm array job on a real Slurm: `ballast submit --slurm` splits it into
//! three tasks, a dependent job merges them, and the merged tables equal those of a local
//! run bit for bit; a resubmission after a lost case submits only the shard that holds it.
//!
//! Needs a reachable Slurm with an idle node (`.ci/slurm-up` starts one; `.ci/run` does so
//! and sets `BALLAST_REQUIRE_SLURM=1`, which turns a missing Slurm into a failure). Without
//! one the test says so and passes. The tasks run the test's own `ballast` binary from the
//! shared file system (here: the same machine).

#[path = "common/cli.rs"]
mod cli;

use cli::*;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

const MANIFEST: &str = r#"
[study]
name = "slurm-test"
description = "3 sleeper models x 2 ballast stiffnesses, for the Slurm round trip"
kind = "receptance"

[base]
"layout.sleepers" = 20
"receptance.frequencies" = { start = 10.0, stop = 2000.0, count = 12, spacing = "log" }
"receptance.directions" = ["vertical", "lateral"]
"receptance.positions" = ["sleeper"]

[grid]
"sleeper.kind" = ["rigid", "beam", "solid"]
"ballast.vertical_stiffness" = [4e7, 9e7]
"#;

/// Why Slurm cannot be used here, if it cannot.
fn slurm_unavailable() -> Option<String> {
    let o = match Command::new("sinfo")
        .args(["-h", "-N", "-o", "%t"])
        .output()
    {
        Ok(o) => o,
        Err(e) => return Some(format!("sinfo not found ({e})")),
    };
    if !o.status.success() {
        return Some(format!(
            "sinfo failed: {}",
            String::from_utf8_lossy(&o.stderr).trim()
        ));
    }
    let states = String::from_utf8_lossy(&o.stdout).into_owned();
    if !states
        .lines()
        .any(|s| s.trim_end_matches('*') == "idle" || s == "mix")
    {
        return Some(format!("no idle node (sinfo says {:?})", states.trim()));
    }
    None
}

/// Waits until `out/provenance.json` says the merge ran; on timeout fails with the queue
/// and the task logs.
fn wait_for_merge(out: &Path, timeout: Duration) -> Duration {
    let t0 = Instant::now();
    loop {
        let merged = std::fs::read_to_string(out.join("provenance.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .is_some_and(|p| p["merged"] == true);
        if merged {
            return t0.elapsed();
        }
        if t0.elapsed() > timeout {
            let queue = Command::new("squeue")
                .output()
                .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
                .unwrap_or_default();
            let mut logs = String::new();
            for f in files_under(&out.join("slurm")) {
                if f.ends_with(".out") {
                    let text = std::fs::read_to_string(out.join("slurm").join(&f)).unwrap();
                    logs.push_str(&format!("--- {f}\n{text}"));
                }
            }
            panic!(
                "the merge job did not finish within {timeout:?} ({} has no merged \
                 provenance.json)\nsqueue:\n{queue}\n{logs}",
                out.display()
            );
        }
        std::thread::sleep(Duration::from_millis(250));
    }
}

fn submit(m: &Path, out: &Path, extra: &[&str]) -> (String, String) {
    submit_with_env(m, out, extra, &[])
}

/// `ballast submit`; `env` reaches the jobs too (sbatch exports the environment).
fn submit_with_env(m: &Path, out: &Path, extra: &[&str], env: &[(&str, &str)]) -> (String, String) {
    let mut args = vec![
        "submit",
        m.to_str().unwrap(),
        "--slurm",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = ballast(&args, env);
    assert_code(&o, 0);
    let text = stdout(&o);
    assert!(text.contains("watch: ballast status"), "{text}");
    let job = |after: &str| {
        text.split(after)
            .nth(1)
            .and_then(|t| t.split(|c: char| !c.is_ascii_digit()).next())
            .unwrap_or_else(|| panic!("no job id after {after:?} in {text}"))
            .to_string()
    };
    (job("array job "), job("merge job "))
}

fn array_line(out: &Path) -> String {
    let script = std::fs::read_to_string(out.join("slurm/array.sh")).unwrap();
    script
        .lines()
        .find(|l| l.starts_with("#SBATCH --array="))
        .unwrap_or_else(|| panic!("no --array line:\n{script}"))
        .to_string()
}

/// Skips (returns true) or fails when Slurm is not usable, see the module docs.
fn skip_without_slurm() -> bool {
    let Some(why) = slurm_unavailable() else {
        return false;
    };
    let required = std::env::var("BALLAST_REQUIRE_SLURM").is_ok_and(|v| v == "1");
    assert!(
        !required,
        "BALLAST_REQUIRE_SLURM=1 but Slurm is not usable: {why} (start it with .ci/slurm-up)"
    );
    eprintln!("skipped: no Slurm reachable: {why} (start one with .ci/slurm-up)");
    true
}

#[test]
fn slurm_array_job_merges_to_the_local_tables_bit_for_bit_and_resubmission_fills_the_gap() {
    if skip_without_slurm() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let m = write_manifest(dir.path(), MANIFEST);
    let local = dir.path().join("local");
    let t = Instant::now();
    assert_code(&run(&m, &local, &["--jobs", "2"], &[]), 0);
    eprintln!("local run: {:.1} s", t.elapsed().as_secs_f64());

    let out = dir.path().join("cluster");
    let t = Instant::now();
    let (array, merge) = submit(&m, &out, &["--tasks", "3", "--time", "10:00"]);
    assert_eq!(array_line(&out), "#SBATCH --array=0-2");
    let waited = wait_for_merge(&out, Duration::from_secs(300));
    eprintln!(
        "array job {array} (3 tasks) and merge job {merge}: {:.1} s from submit to merged \
         tables",
        t.elapsed().as_secs_f64().max(waited.as_secs_f64())
    );
    assert_same_tables(&local, &out, &["receptance"]);
    for i in 0..3 {
        let log = out.join(format!("slurm/{array}_{i}.out"));
        assert!(log.is_file(), "task log {} missing", log.display());
    }
    let s = stdout(&ballast(&["status", out.to_str().unwrap()], &[]));
    assert!(
        s.contains("6 cases: 6 done, 0 failed, 0 missing, 0 running"),
        "{s}"
    );

    // Lose case 4 (shard 4 mod 3 = 1): the resubmission runs task 1 only, and fills it.
    let ids = column_str(&frame(&out.join("cases.parquet")), "case_id");
    std::fs::remove_file(out.join(format!("parts/status/{}.json", ids[4]))).unwrap();
    std::fs::remove_file(out.join("provenance.json")).unwrap();
    let s = stdout(&ballast(&["status", out.to_str().unwrap()], &[]));
    assert!(s.contains("5 done, 0 failed, 1 missing"), "{s}");
    let t = Instant::now();
    let (array2, _) = submit(&m, &out, &[]);
    assert_eq!(array_line(&out), "#SBATCH --array=1");
    wait_for_merge(&out, Duration::from_secs(300));
    eprintln!(
        "resubmission (array job {array2}, 1 task) and merge: {:.1} s",
        t.elapsed().as_secs_f64()
    );
    assert!(out.join(format!("slurm/{array2}_1.out")).is_file());
    assert!(!out.join(format!("slurm/{array2}_0.out")).exists());
    assert_same_tables(&local, &out, &["receptance"]);
    let prov: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("provenance.json")).unwrap())
            .unwrap();
    assert_eq!(prov["done"], 6);
    assert_eq!(prov["missing"], 0);
}

/// The running markers in `out`, as JSON.
fn markers(out: &Path) -> Vec<serde_json::Value> {
    files_under(&out.join("parts/running"))
        .iter()
        .filter(|f| f.ends_with(".json") && !f.starts_with('.'))
        .filter_map(|f| std::fs::read_to_string(out.join("parts/running").join(f)).ok())
        .filter_map(|t| serde_json::from_str(&t).ok())
        .collect()
}

fn scancel(args: &[&str]) {
    let o = Command::new("scancel").args(args).output().unwrap();
    assert!(o.status.success(), "scancel {args:?}: {}", stderr(&o));
}

#[test]
fn tasks_stopped_by_sigterm_or_killed_leave_consistent_outputs_and_a_resubmission_completes_them() {
    if skip_without_slurm() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let m = write_manifest(dir.path(), MANIFEST);
    let local = dir.path().join("local");
    assert_code(&run(&m, &local, &["--jobs", "2"], &[]), 0);
    // Slow cases (4 s each), two tasks of three cases; as a time limit does, task 0 gets
    // SIGTERM (what Slurm sends first, --signal earlier) and task 1 SIGKILL (what it sends
    // KillWait later), both while their first cases run.
    let out = dir.path().join("cluster");
    let (array, _) = submit_with_env(
        &m,
        &out,
        &["--tasks", "2"],
        &[("BALLAST_CASE_DELAY_MS", "4000")],
    );
    let t0 = Instant::now();
    let pid_of_task_1 = loop {
        let found = markers(&out);
        let task = |t: &str| {
            found
                .iter()
                .find(|mk| mk["slurm_array_task_id"] == t)
                .map(|mk| mk["pid"].as_u64().unwrap())
        };
        if let (Some(_), Some(pid)) = (task("0"), task("1")) {
            break pid;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the two tasks did not start: {found:?}"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    scancel(&["--signal=TERM", "--full", &format!("{array}_0")]);
    // Slurm's own cancel (and a time limit) starts with SIGTERM too and sends SIGKILL only
    // KillWait (30 s) later; the process is killed directly here for the end state of a
    // SIGKILL without waiting for it. Same host, so the marker's pid is the task's.
    let o = Command::new("kill")
        .args(["-KILL", &pid_of_task_1.to_string()])
        .output()
        .unwrap();
    assert!(o.status.success(), "kill: {}", stderr(&o));
    wait_for_merge(&out, Duration::from_secs(300));
    // The merge ran after both (afterany) and found cases missing.
    let log0 = std::fs::read_to_string(out.join(format!("slurm/{array}_0.out"))).unwrap();
    assert!(
        log0.contains("interrupted"),
        "task 0 did not see SIGTERM:\n{log0}"
    );
    let cases = frame(&out.join("cases.parquet"));
    let status = column_str(&cases, "status");
    let ok = status.iter().filter(|s| *s == "ok").count();
    assert!(
        ok < 6,
        "the signals came too late to test anything: {status:?}"
    );
    assert!(
        status.iter().all(|s| s == "ok" || s == "skipped"),
        "{status:?}"
    );
    // Consistent: the merged table holds exactly the ok cases, every part is whole.
    let rows_per_case = 12 * 2 * 3;
    assert_eq!(
        frame(&out.join("receptance.parquet")).height(),
        ok * rows_per_case
    );
    for f in files_under(&out.join("parts/receptance")) {
        if f.ends_with(".parquet") && !f.starts_with('.') {
            let p = out.join("parts/receptance").join(&f);
            assert_eq!(frame(&p).height(), rows_per_case, "{f}");
        }
    }
    // Task 0 stopped cleanly (no markers of it left); task 1's markers are stale.
    let left = markers(&out);
    assert!(
        left.iter().all(|mk| mk["slurm_array_task_id"] == "1"),
        "{left:?}"
    );
    let s = stdout(&ballast(&["status", out.to_str().unwrap()], &[]));
    assert!(s.contains(", 0 running"), "{s}");
    assert!(
        !left.is_empty() && s.contains("stale running marker"),
        "{s}"
    );
    // The resubmission (fast cases now) runs both incomplete shards and completes the study.
    std::fs::remove_file(out.join("provenance.json")).unwrap();
    submit(&m, &out, &[]);
    assert_eq!(array_line(&out), "#SBATCH --array=0-1");
    wait_for_merge(&out, Duration::from_secs(300));
    assert_same_tables(&local, &out, &["receptance"]);
    assert!(markers(&out).is_empty());
}
