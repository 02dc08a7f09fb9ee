//! Cases that share a track run in lock step through one factor (issue 14): the
//! interleaved solve against faer's own, a case's results independent of its batch (bit for
//! bit, with a diverging member), and the grouping of a mixed study.

#[path = "common/cli.rs"]
mod cli;

use ballast::fem::dofmap::Side;
use ballast::model::params::TrackParams;
use ballast::model::track::TrackModel;
use ballast::output::parquet::read_parquet;
use ballast::runner::{Unit, batches};
use ballast::solve::time::options::Scheme;
use ballast::solve::time::scheme::Coefficients;
use ballast::solve::time::track::{BatchBuffer, EffectiveFactor, LocalFlexibility, RailGeometry};
use ballast::study::Study;
use polars::prelude::DataFrame;
use std::collections::BTreeMap;
use std::path::Path;

/// A deterministic pseudo-random vector (no two entries alike, signs mixed).
fn vector(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        })
        .collect()
}

/// The free head displacements from the windowed K̂⁻¹ columns (the contact iteration's
/// start) against the exact solve: `row · (K̂⁻¹ r)` at the point, for points in several
/// bays (the window moved there by the track's periodicity) on both rails; the columns
/// beyond ±8 bays that the window drops decay like e^(−x/0.37 m) (the rail's axial decay
/// length at Δt = 1e-4 s, docs of `WINDOW_BAYS`), so the difference is of the order of
/// e^(−4.8/0.37) ≈ 2.3e-6 of the value at most (the tolerance: 10× that; a wrong column or
/// row gives O(1)). And several right-hand sides at once
/// (blocks of 4 and a remainder) give each exactly the bits of its own, whatever the others.
#[test]
fn windowed_free_heads_match_the_exact_solve_and_do_not_depend_on_the_batch() {
    let (model, f) = beam_track(40);
    let geo = RailGeometry::new(&model);
    let flex = LocalFlexibility::new(&model, &geo, &f);
    let n = f.n();
    let mut scratch = f.scratch(1);
    let rs: Vec<Vec<f64>> = (0..9).map(|s| vector(n, 100 + s as u64)).collect();
    let s = model.params.layout.spacing;
    let tol = 10.0 * (-8.0 * s / 0.37f64).exp();
    let mut checked = 0;
    for x in [12.3 * s, 19.55 * s, 20.0 * s, 26.9 * s] {
        for side in Side::BOTH {
            let pt = geo.point(side, x);
            let alone: Vec<[f64; 3]> = rs
                .iter()
                .map(|r| flex.free_head(&pt, r).expect("inside the window"))
                .collect();
            for (r, u) in rs.iter().zip(&alone).take(3) {
                let mut xr = r.clone();
                f.solve_vec(&mut xr, &mut scratch);
                let exact = pt.eval(&xr);
                let scale = exact.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                assert!(scale > 0.0);
                for d in 0..3 {
                    assert!(
                        (u[d] - exact[d]).abs() <= tol * scale,
                        "x = {x}, {side:?}, dof {d}: windowed {} exact {}",
                        u[d],
                        exact[d]
                    );
                }
                checked += 1;
            }
            for k in 1..=rs.len() {
                let order: Vec<usize> = (0..k).map(|i| (i * 5 + k) % rs.len()).collect();
                let views: Vec<&[f64]> = order.iter().map(|&i| rs[i].as_slice()).collect();
                let mut out = vec![[0.0; 3]; k];
                assert!(flex.free_heads(&pt, &views, &mut out));
                for (o, &i) in out.iter().zip(&order) {
                    assert_eq!(o.map(f64::to_bits), alone[i].map(f64::to_bits), "k = {k}");
                }
            }
        }
    }
    assert_eq!(checked, 4 * 2 * 3);
}

/// The Houbolt coefficients at Δt = 1e-4 s of the tests' factors.
fn houbolt() -> Coefficients {
    Coefficients::new(Scheme::Houbolt, 1e-4)
}

/// A beam-sleeper track of `sleepers` with the coarse rail mesh (4 elements a bay, set so
/// that the tests' cost does not follow the default) and its factor ([`houbolt`]).
fn beam_track(sleepers: usize) -> (TrackModel, EffectiveFactor) {
    let mut p = TrackParams::default();
    p.layout.sleepers = sleepers;
    p.layout.rail_elements_per_bay = 4;
    p.sleeper.kind = "beam".parse().unwrap();
    let model = TrackModel::build(&p).unwrap();
    let f = EffectiveFactor::new(&model, houbolt()).unwrap();
    (model, f)
}

/// The interleaved kernel gives every column exactly the bits of faer's own solve of it
/// alone, for every batch width (1 … 11: one pass, a full pass of 8 and a remainder), and
/// solves the system (residual at round-off). faer's simplicial solve is the independent
/// reference: a kernel with another operation order, a wrong permutation or a missed
/// entry differs in the bits (or the values).
#[test]
fn interleaved_solve_is_bit_identical_to_faer_column_by_column() {
    let (model, f) = beam_track(12);
    let n = f.n();
    let mut scratch = f.scratch(1);
    let cols: Vec<Vec<f64>> = (0..11).map(|s| vector(n, s as u64 + 1)).collect();
    let alone: Vec<Vec<f64>> = cols
        .iter()
        .map(|b| {
            let mut x = b.clone();
            f.solve_vec(&mut x, &mut scratch);
            x
        })
        .collect();
    // The solution solves the system: K̂ x = b to round-off (K̂ from the model's matrices).
    let sys = &model.matrices;
    let (cp, ri) = (sys.symbolic.col_ptr(), sys.symbolic.row_idx());
    let mut r = cols[0].clone();
    let mut bmax: f64 = 0.0;
    let coef = houbolt();
    for j in 0..n {
        for q in cp[j]..cp[j + 1] {
            let v = coef.alpha * sys.m[q] + coef.gamma * sys.c[q] + sys.k[q];
            r[ri[q]] -= v * alone[0][j];
        }
        bmax = bmax.max(cols[0][j].abs());
    }
    let rmax = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(rmax < 1e-9 * bmax, "residual {rmax:e} of |b| {bmax:e}");
    let mut buf = BatchBuffer::default();
    for k in 1..=cols.len() {
        // The columns in another order each time: position in the batch must not matter.
        let order: Vec<usize> = (0..k).map(|i| (i * 7 + k) % cols.len()).collect();
        let mut xs: Vec<Vec<f64>> = order.iter().map(|&i| cols[i].clone()).collect();
        let mut views: Vec<&mut [f64]> = xs.iter_mut().map(|x| x.as_mut_slice()).collect();
        f.solve_columns(&mut views, &mut buf);
        for (x, &i) in xs.iter().zip(&order) {
            let same = x
                .iter()
                .zip(&alone[i])
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(
                same,
                "batch of {k}: column {i} differs from its solve alone"
            );
        }
    }
}

/// 8 seeds × 2 speeds: a short rigid-sleeper run on a small window.
fn seeds_manifest() -> String {
    r#"
[study]
name = "lockstep-test"
description = "8 seeds x 2 speeds, one track: batched in lock step"
kind = "time"

[base]
# Small and short: these tests are about the batching, not the physics.
"layout.rail_elements_per_bay" = 4
"sleeper.kind" = "rigid"
"time.window" = 50
"time.distance" = 27.0
"time.run_up" = 0.0
"time.irregularity" = "german-low"
"time.log_decimation" = 5

# Seeds outer, speeds inner: every batch holds both speeds, so members of different run
# lengths (the faster ones finish first and leave) and at different wheel positions.
[grid]
"time.seed" = [1, 2, 3, 4, 5, 6, 7, 8]
"time.speed" = [200.0, 250.0]
"#
    .to_string()
}

fn table(out: &Path, name: &str) -> DataFrame {
    read_parquet(&out.join(format!("{name}.parquet"))).unwrap()
}

/// Every row of `name`, as text of its cells with floats by their bits, grouped by case id
/// (the table's own order kept within a case). Columns that say when or how long a case
/// ran are left out.
fn rows_by_case(out: &Path, name: &str) -> BTreeMap<String, Vec<String>> {
    let df = table(out, name);
    let skip = ["wall_time_s", "start_unix_s", "end_unix_s"];
    let ids = df.column("case_id").unwrap().str().unwrap().clone();
    let mut m: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for i in 0..df.height() {
        let mut cells = Vec::new();
        for c in df.columns() {
            if skip.contains(&c.name().as_str()) {
                continue;
            }
            let v = c.get(i).unwrap();
            cells.push(match v {
                polars::prelude::AnyValue::Float64(x) => format!("{:016x}", x.to_bits()),
                other => format!("{other}"),
            });
        }
        m.entry(ids.get(i).unwrap().to_string())
            .or_default()
            .push(cells.join("|"));
    }
    m
}

fn record(out: &Path, id: &str) -> serde_json::Value {
    let p = out.join("parts/status").join(format!("{id}.json"));
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// A case's results do not depend on the batch it ran in: `--batch 1` and `--batch 8`
/// (two batches of 8 on two threads) write bit-identical maxima, PSDs, envelopes, sections
/// and MCAP logs; the member made to diverge half-way (`BALLAST_FAIL_CASE=5:diverge`) is
/// recorded failed with the divergence in both, and leaves its batch without disturbing the
/// others. A resumed batched run reruns only the unfinished cases, batched again.
#[test]
fn batched_cases_are_bit_identical_to_cases_alone_with_a_diverging_member() {
    let dir = tempfile::tempdir().unwrap();
    let m = cli::write_manifest(dir.path(), &seeds_manifest());
    let (one, eight) = (dir.path().join("b1"), dir.path().join("b8"));
    let env = [("BALLAST_FAIL_CASE", "5:diverge")];
    let o1 = cli::run(&m, &one, &["--batch", "1", "--jobs", "2"], &env);
    let o8 = cli::run(&m, &eight, &["--batch", "8", "--jobs", "2"], &env);
    assert_eq!(o1.status.code(), Some(1), "{}", cli::stderr(&o1));
    assert_eq!(o8.status.code(), Some(1), "{}", cli::stderr(&o8));
    let cases = table(&eight, "cases");
    assert_eq!(cases.height(), 16);
    let ids: Vec<String> = cases
        .column("case_id")
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .map(|s| s.unwrap().to_string())
        .collect();
    // The diverging member failed, with the step half-way through its run, in both runs.
    for out in [&one, &eight] {
        let r = record(out, &ids[5]);
        assert_eq!(r["status"], "failed");
        let e = r["error"].as_str().unwrap();
        assert!(e.contains("diverged"), "{e}");
        for (k, id) in ids.iter().enumerate() {
            if k != 5 {
                assert_eq!(record(out, id)["status"], "ok", "case {k}");
            }
        }
    }
    let r1 = record(&one, &ids[5]);
    let r8 = record(&eight, &ids[5]);
    assert_eq!(r1["error"], r8["error"]);
    // The batched run really ran in lock step: two batches of 8 (members share a start).
    let mut starts: BTreeMap<String, usize> = BTreeMap::new();
    for id in &ids {
        let s = record(&eight, id)["start_unix_s"].as_f64().unwrap();
        *starts.entry(format!("{s}")).or_default() += 1;
    }
    let mut sizes: Vec<usize> = starts.values().copied().collect();
    sizes.sort();
    assert_eq!(sizes, vec![8, 8], "batches by start time: {starts:?}");
    // Bit-identical tables for the 15 finished cases.
    for t in ["maxima", "psd", "envelope", "sections"] {
        let (a, b) = (rows_by_case(&one, t), rows_by_case(&eight, t));
        assert_eq!(a.len(), 15, "{t}: cases");
        assert_eq!(a, b, "{t} differs between --batch 1 and --batch 8");
    }
    // Byte-identical logs.
    for (k, id) in ids.iter().enumerate() {
        let (a, b) = (
            one.join("logs").join(format!("{id}.mcap")),
            eight.join("logs").join(format!("{id}.mcap")),
        );
        if k == 5 {
            assert!(
                !a.exists() && !b.exists(),
                "a failed case has no log of a case"
            );
            // Its log up to the failure is kept aside, the same in both runs.
            let (fa, fb) = (
                one.join("logs").join(format!("{id}.failed.mcap")),
                eight.join("logs").join(format!("{id}.failed.mcap")),
            );
            assert!(
                r1["error"]
                    .as_str()
                    .unwrap()
                    .contains(&format!("logs/{id}.failed.mcap"))
            );
            assert_eq!(
                std::fs::read(&fa).unwrap(),
                std::fs::read(&fb).unwrap(),
                "the failed case's kept log differs"
            );
            continue;
        }
        assert_eq!(
            std::fs::read(&a).unwrap(),
            std::fs::read(&b).unwrap(),
            "log of case {k} differs"
        );
    }
    // Resume: without the fault, only the failed case runs again, and its results join
    // the others'.
    let o = cli::run(&m, &eight, &["--batch", "8", "--jobs", "2"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", cli::stderr(&o));
    let err = cli::stderr(&o);
    assert!(err.contains("done 1, failed 0, reused 15"), "{err}");
    assert_eq!(record(&eight, &ids[5])["status"], "ok");
    let logs = eight.join("logs");
    assert!(logs.join(format!("{}.mcap", ids[5])).exists());
    assert!(
        !logs.join(format!("{}.failed.mcap", ids[5])).exists(),
        "the failed attempt's log is removed when the case succeeds"
    );
    assert_eq!(rows_by_case(&eight, "maxima").len(), 16);
}

/// The grouping of a mixed study: cases that differ in a track parameter (sleeper type,
/// ballast stiffness), the window or the time step never share a batch; cases that differ
/// only in seed, speed or irregularity do, up to the batch size; the batch size shrinks so
/// that every thread gets work.
#[test]
fn batches_never_mix_tracks() {
    let text = r#"
[study]
name = "grouping"
description = "mixed"
kind = "time"

[base]
"time.distance" = 60.0

[grid]
"sleeper.kind" = ["rigid", "beam"]
"ballast.vertical_stiffness" = [5e7, 1e8]
"time.seed" = [1, 2, 3]
"time.speed" = [160.0, 200.0]
"time.dt" = [1e-4, 5e-5]
"#;
    let study = Study::from_str(text, Path::new("grouping.toml")).unwrap();
    let cases = study.case_list();
    assert_eq!(cases.len(), 48);
    let todo: Vec<usize> = (0..cases.len()).collect();
    let track_of = |k: usize| {
        let c = &cases[k];
        (
            format!("{:?}", c.params.sleeper.kind),
            c.params.ballast.vertical_stiffness.to_bits(),
            c.time.dt.to_bits(),
        )
    };
    for (batch, threads) in [(8, 1), (8, 2), (4, 1), (1, 1)] {
        let units = batches(cases, &todo, batch, threads);
        let mut seen = vec![0; cases.len()];
        for Unit(members) in &units {
            assert!(!members.is_empty() && members.len() <= batch);
            for &k in members {
                seen[k] += 1;
                assert_eq!(
                    track_of(k),
                    track_of(members[0]),
                    "mixed tracks: {members:?}"
                );
            }
        }
        assert!(seen.iter().all(|&s| s == 1), "every case once");
        // 8 tracks of 6 cases (3 seeds × 2 speeds): with one thread, batches of 6 (or 4 and
        // 2 at --batch 4); with two threads, 2 batches of 3 per track.
        let mut sizes: Vec<usize> = units.iter().map(|u| u.0.len()).collect();
        sizes.sort();
        let expect: Vec<usize> = match (batch, threads) {
            (8, 1) => vec![6; 8],
            (8, 2) => vec![3; 16],
            (4, 1) => vec![3; 16],
            _ => vec![1; 48],
        };
        assert_eq!(sizes, expect, "batch {batch}, threads {threads}");
    }
}

/// Receptance cases that differ only in their loads (direction, position).
const RECEPTANCE_MANIFEST: &str = r#"
[study]
name = "lockstep-receptance"
description = "four load cases on one track"
kind = "receptance"

[base]
"layout.sleepers" = 10
"layout.rail_elements_per_bay" = 4
"receptance.frequencies" = [20.0, 80.0, 300.0, 1000.0, 2000.0]
"receptance.method" = "direct"

[grid]
"receptance.directions" = ["vertical", "lateral"]
"receptance.positions" = ["midspan", "sleeper"]
"#;

/// Receptance cases that share a track and frequencies are swept together: each
/// frequency is factorised once for the whole batch (not once per case), and every case's
/// values equal those of its sweep alone (to round-off: the multi-column solve of one
/// factor).
#[test]
fn receptance_cases_sharing_a_track_factorise_each_frequency_once() {
    use ballast::runner::case::execute_receptance_batch;
    let study = Study::from_str(RECEPTANCE_MANIFEST, Path::new("r.toml")).unwrap();
    let cases = study.case_list();
    assert_eq!(cases.len(), 4);
    let all: Vec<&_> = cases.iter().collect();
    let (together, stats) = execute_receptance_batch(&all);
    let stats = stats.unwrap();
    assert_eq!(
        stats.factorisations, 5,
        "one factorisation per frequency for the batch"
    );
    let mut alone_factorisations = 0;
    for (k, c) in cases.iter().enumerate() {
        let (mut one, s) = execute_receptance_batch(&[c]);
        alone_factorisations += s.unwrap().factorisations;
        let a = &one.pop().unwrap().unwrap().tables[0].1;
        let b = &together[k].as_ref().unwrap().tables[0].1;
        assert_eq!(a.height(), b.height());
        for col in ["re", "im"] {
            let (x, y) = (
                a.column(col).unwrap().f64().unwrap(),
                b.column(col).unwrap().f64().unwrap(),
            );
            for (p, q) in x.iter().zip(y.iter()) {
                let (p, q) = (p.unwrap(), q.unwrap());
                assert!(
                    (p - q).abs() <= 1e-12 * p.abs().max(q.abs()),
                    "case {k} {col}: {p} vs {q}"
                );
            }
        }
    }
    assert_eq!(alone_factorisations, 20);
    // End to end: the runner batches them (and `--batch 1` does not); the tables agree.
    let dir = tempfile::tempdir().unwrap();
    let m = cli::write_manifest(dir.path(), RECEPTANCE_MANIFEST);
    let (one, eight) = (dir.path().join("b1"), dir.path().join("b8"));
    for (out, b) in [(&one, "1"), (&eight, "8")] {
        let o = cli::run(&m, out, &["--batch", b, "--jobs", "1"], &[]);
        assert_eq!(o.status.code(), Some(0), "{}", cli::stderr(&o));
    }
    let (a, b) = (table(&one, "receptance"), table(&eight, "receptance"));
    assert_eq!(a.height(), b.height());
    let (x, y) = (
        a.column("re").unwrap().f64().unwrap(),
        b.column("re").unwrap().f64().unwrap(),
    );
    for (p, q) in x.iter().zip(y.iter()) {
        let (p, q) = (p.unwrap(), q.unwrap());
        assert!((p - q).abs() <= 1e-12 * p.abs().max(q.abs()), "{p} vs {q}");
    }
    let starts: std::collections::BTreeSet<String> = table(&eight, "cases")
        .column("case_id")
        .unwrap()
        .str()
        .unwrap()
        .iter()
        .map(|id| format!("{}", record(&eight, id.unwrap())["start_unix_s"]))
        .collect();
    assert_eq!(starts.len(), 1, "one batch of four: {starts:?}");
}
