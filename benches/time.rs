//! Benchmark of the time-domain simulation: per-step time split into the track's
//! forward/back substitutions, the contact evaluation (Newton iteration, flexibilities) and
//! the bookkeeping (history right-hand sides, vehicle step, recording), for each sleeper
//! type, and the wall time of the whole reference case (200 km/h, German low-disturbance
//! irregularity, Δt = 1e-4 s, 140 sleepers — the shortest track that the run accepts
//! with the default margin, lead-in and run-up).
//!
//! The per-step target of issue 5 is measured against one forward/back substitution with
//! the case's factor, timed here on its own.
//!
//! `cargo bench --bench time` (prints a Markdown table; figures in docs/performance.md).

use ballast::model::contact::ContactParams;
use ballast::model::params::{SleeperKind, TrackParams};
use ballast::model::track::TrackModel;
use ballast::model::vehicle::VehicleParams;
use ballast::solve::time::scheme::Coefficients;
use ballast::solve::time::track::{EffectiveFactor, TrackStepper};
use ballast::solve::time::{TimeInput, simulate};
use ballast::study::{Scheme, TimeOptions};
use std::time::Instant;

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    // `cargo bench` passes `--bench`; any other argument filters by sleeper type.
    let filter: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    println!(
        "| sleepers | DOF | L nonzeros | M + C nonzeros (lower) | one solve (µs) | history rhs (µs) | (solve + rhs) / solve | step (µs) | solves/step | solve share (µs) | contact (µs) | bookkeeping (µs) | step / one solve | whole case (s) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for kind in SleeperKind::ALL {
        if !filter.is_empty() && !filter.iter().any(|f| kind.to_string().contains(f.as_str())) {
            continue;
        }
        let mut track = TrackParams::default();
        track.layout.sleepers = 140;
        track.sleeper.kind = kind;
        let opts = TimeOptions {
            log: false,
            ..TimeOptions::default()
        };
        // One forward/back substitution with the case's factor.
        let model = TrackModel::build(&track).unwrap();
        let mut factor =
            EffectiveFactor::new(&model, Coefficients::new(Scheme::Houbolt, opts.dt), 1).unwrap();
        // The fastest of five batches of 100 solves (the least disturbed by other load).
        let mut x = vec![1.0; model.ndof()];
        let one_solve = (0..5)
            .map(|_| {
                let t = Instant::now();
                for _ in 0..100 {
                    factor.solve_vec(&mut x);
                }
                t.elapsed().as_secs_f64() / 100.0
            })
            .fold(f64::INFINITY, f64::min);
        // The history right-hand side −M a_h − C v_h that every implicit step must form
        // (TrackStepper::prepare: the predictors and one pass over M and C): with the
        // solve, the least a step of this formulation can cost.
        let coef = Coefficients::new(Scheme::Houbolt, opts.dt);
        let x0: Vec<f64> = (0..model.ndof()).map(|i| 1e-4 * (i as f64).sin()).collect();
        let mut stepper = TrackStepper::new(&model, factor, coef, &x0);
        let mc_nnz = stepper.history_nonzeros();
        let rhs = (0..5)
            .map(|_| {
                let t = Instant::now();
                for _ in 0..100 {
                    stepper.prepare();
                }
                t.elapsed().as_secs_f64() / 100.0
            })
            .fold(f64::INFINITY, f64::min);
        std::hint::black_box(&stepper.rhs_hist);
        let t = Instant::now();
        let r = simulate(&TimeInput {
            track: &track,
            vehicle: &VehicleParams::default(),
            contact: &ContactParams::default(),
            options: &opts,
            seed: 1,
        })
        .unwrap();
        let wall = t.elapsed().as_secs_f64();
        let n = r.steps as f64;
        let us = |d: std::time::Duration| d.as_secs_f64() / n * 1e6;
        let step = us(r.timing.solve) + us(r.timing.contact) + us(r.timing.bookkeeping);
        println!(
            "| {kind} | {} | {} | {} | {:.0} | {:.0} | {:.2} | {:.0} | {:.2} | {:.0} | {:.0} | {:.0} | {:.2} | {:.1} |",
            r.track_dofs,
            r.factor_nonzeros,
            mc_nnz,
            one_solve * 1e6,
            rhs * 1e6,
            (one_solve + rhs) / one_solve,
            step,
            r.solves as f64 / n,
            us(r.timing.solve),
            us(r.timing.contact),
            us(r.timing.bookkeeping),
            step / (one_solve * 1e6),
            wall
        );
    }
}
