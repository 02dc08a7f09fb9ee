//! Benchmark of the time-domain simulation.
//!
//! `cargo bench --bench time` (the default, `steps`): for each sleeper type, the reference
//! case (200 km/h, German low-disturbance irregularity, Δt = 1e-4 s, the 51.4 m run of the
//! former 140-sleeper track) on the finite track of 140 sleepers and on the travelling
//! window of `time.window` sleepers (default 80), run side by side in one process: DOF,
//! factor size, one isolated forward/back substitution, the history right-hand side, and
//! the per-step split measured in the step loop (track solve, contact, bookkeeping,
//! outputs), µs per step and per simulated metre, and the whole case's wall time.
//!
//! `cargo bench --bench time -- linear [KIND]`: the cost against distance — the same case
//! (default rigid sleepers) over 200 m and 2 km on the window, wall time per simulated
//! metre of each and their ratio.
//!
//! `cargo bench --bench time -- batch [KIND…]`: cases that share a track in lock step
//! (issue 14). First the interleaved kernel alone: one forward/back substitution of 1, 2,
//! 4 and 8 right-hand sides at once, µs per right-hand side (fastest of five batches).
//! Then 8 seeds of the reference case on the default window, each alone and in lock step:
//! one thread (8 cases one after the other; one batch of 8) and two threads (4 cases each;
//! two batches of 4 side by side): wall time, CPU time per case, and the per-step split
//! per case (solve, contact, bookkeeping with the history right-hand side, outputs).
//! `threads=1` measures one thread only.
//!
//! `cargo bench --bench time -- contact [ROUNDS] [KIND]` (issue 13): the cost of the
//! profile contact against the conical one, side by side: the contact table's build
//! (S1002 / 60E1, once per case; fastest of five) and the reference case (default rigid
//! sleepers, default window and rail mesh) with either geometry, run alternately `ROUNDS`
//! times each (default 2) so that a change of the machine's load hits both alike; the
//! per-step split as in `steps`, and the ratio of the fastest rounds' contact time.
//!
//! Any other argument filters the sleeper types (`rigid`, `beam`, `solid`). Prints
//! Markdown tables; figures in docs/performance.md.

use ballast::model::contact::{ContactGeometry, ContactParams};
use ballast::model::params::{SleeperKind, TrackParams};
use ballast::model::track::TrackModel;
use ballast::model::vehicle::{VehicleModel, VehicleParams};
use ballast::solve::time::options::{DEFAULT_WINDOW, Scheme, TimeOptions, TrackMode};
use ballast::solve::time::scheme::Coefficients;
use ballast::solve::time::track::BatchBuffer;
use ballast::solve::time::track::{EffectiveFactor, TrackSystem};
use ballast::solve::time::{NoObserver, Observer, TimeInput, TimeResult, simulate, simulate_batch};
use std::path::Path;
use std::time::Instant;

/// The travel of the reference case, m: the run the former 140-sleeper finite track
/// allowed with the default margin (139 × 0.6 − 2 × 6 − 20).
const REFERENCE_DISTANCE: f64 = 51.4;

fn run(track: &TrackParams, opts: &TimeOptions) -> (TimeResult, f64) {
    run_with(track, &ContactParams::default(), opts)
}

fn run_with(track: &TrackParams, contact: &ContactParams, opts: &TimeOptions) -> (TimeResult, f64) {
    let t = Instant::now();
    let r = simulate(&TimeInput {
        track,
        vehicle: &VehicleParams::default(),
        contact,
        options: opts,
        seed: 1,
    })
    .unwrap();
    (r, t.elapsed().as_secs_f64())
}

/// One isolated forward/back substitution and one history right-hand side (fastest of
/// five batches of 100) of the track `model`: s.
fn kernels(model: &TrackModel, dt: f64) -> (f64, f64, usize) {
    let coef = Coefficients::new(Scheme::Houbolt, dt);
    let factor = EffectiveFactor::new(model, coef).unwrap();
    let mut scratch = factor.scratch(1);
    let mut x = vec![1.0; model.ndof()];
    let fastest = |f: &mut dyn FnMut()| {
        (0..5)
            .map(|_| {
                let t = Instant::now();
                for _ in 0..100 {
                    f();
                }
                t.elapsed().as_secs_f64() / 100.0
            })
            .fold(f64::INFINITY, f64::min)
    };
    let one_solve = fastest(&mut || factor.solve_vec(&mut x, &mut scratch));
    let system = TrackSystem::new(model, factor);
    let x0: Vec<f64> = (0..model.ndof()).map(|i| 1e-4 * (i as f64).sin()).collect();
    let mut state = system.state(coef, &x0);
    let rhs = fastest(&mut || system.prepare(&mut state));
    std::hint::black_box(&state.rhs_hist);
    (one_solve, rhs, system.history_nonzeros())
}

fn steps_table(filter: &[String]) {
    println!(
        "| sleepers | track | DOF | L nonzeros | one solve (µs) | history rhs (µs) | step (µs) | solve (µs) | contact (µs) | bookkeeping (µs) | outputs (µs) | solves/step | µs per m | whole case (s) | step / finite step |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for kind in SleeperKind::ALL {
        if !filter.is_empty() && !filter.iter().any(|f| kind.to_string().contains(f.as_str())) {
            continue;
        }
        let mut finite_step = 0.0;
        for (label, mode, sleepers) in [
            ("finite 140".to_string(), TrackMode::Finite, 140),
            (
                format!("window {DEFAULT_WINDOW}"),
                TrackMode::Window,
                DEFAULT_WINDOW,
            ),
        ] {
            let mut track = TrackParams::default();
            track.layout.sleepers = sleepers;
            track.sleeper.kind = kind;
            let opts = TimeOptions {
                log: false,
                track: mode,
                distance: REFERENCE_DISTANCE,
                ..TimeOptions::default()
            };
            let model = TrackModel::build(&track).unwrap();
            let (one_solve, rhs, _) = kernels(&model, opts.dt);
            let (r, wall) = run(&track, &opts);
            let n = r.steps as f64;
            let us = |d: std::time::Duration| d.as_secs_f64() / n * 1e6;
            let t = &r.timing;
            let step = us(t.solve) + us(t.contact) + us(t.bookkeeping) + us(t.outputs);
            if mode == TrackMode::Finite {
                finite_step = step;
            }
            println!(
                "| {kind} | {label} | {} | {} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.2} | {:.0} | {:.2} | {:.2} |",
                r.track_dofs,
                r.factor_nonzeros,
                one_solve * 1e6,
                rhs * 1e6,
                step,
                us(t.solve),
                us(t.contact),
                us(t.bookkeeping),
                us(t.outputs),
                r.solves as f64 / n,
                wall / r.plan.distance * 1e6,
                wall,
                step / finite_step
            );
        }
    }
}

/// The reference case of `kind` over `distance` m on the default window, no log.
fn reference(kind: SleeperKind, distance: f64) -> (TrackParams, TimeOptions) {
    let mut track = TrackParams::default();
    track.sleeper.kind = kind;
    let opts = TimeOptions {
        log: false,
        distance,
        ..TimeOptions::default()
    };
    (track, opts)
}

fn linear_table(kind: SleeperKind) {
    println!("| sleepers | distance (m) | steps | wall (s) | wall per m (ms) |");
    println!("|---|---|---|---|---|");
    let mut per_m = Vec::new();
    for d in [200.0, 2000.0] {
        let (track, opts) = reference(kind, d);
        let (r, wall) = run(&track, &opts);
        per_m.push(wall / d);
        println!(
            "| {kind} | {d} | {} | {wall:.1} | {:.2} |",
            r.steps,
            wall / d * 1e3
        );
    }
    println!("\nwall per metre, 2 km / 200 m: {:.3}", per_m[1] / per_m[0]);
}

/// The interleaved kernel alone on the default window of `kind`: µs per right-hand side
/// for 1, 2, 4, 8 at once.
fn kernel_row(kind: SleeperKind) {
    let mut track = TrackParams::default();
    track.layout.sleepers = DEFAULT_WINDOW;
    track.sleeper.kind = kind;
    let model = TrackModel::build(&track).unwrap();
    let factor = EffectiveFactor::new(&model, Coefficients::new(Scheme::Houbolt, 1e-4)).unwrap();
    let n = model.ndof();
    let mut buf = BatchBuffer::default();
    let mut cells = Vec::new();
    for k in [1usize, 2, 4, 8] {
        let mut cols: Vec<Vec<f64>> = (0..k)
            .map(|c| (0..n).map(|i| ((i + c) as f64).sin()).collect())
            .collect();
        let best = (0..5)
            .map(|_| {
                let t = Instant::now();
                for _ in 0..50 {
                    let mut v: Vec<&mut [f64]> =
                        cols.iter_mut().map(|c| c.as_mut_slice()).collect();
                    factor.solve_columns(&mut v, &mut buf);
                }
                t.elapsed().as_secs_f64() / 50.0
            })
            .fold(f64::INFINITY, f64::min);
        std::hint::black_box(&cols);
        cells.push(best / k as f64 * 1e6);
    }
    println!(
        "| {kind} | {n} | {} | {:.0} | {:.0} | {:.0} | {:.0} | {:.2} |",
        factor.factor_nonzeros(),
        cells[0],
        cells[1],
        cells[2],
        cells[3],
        cells[0] / cells[3]
    );
}

/// CPU time of the calling thread, s.
fn thread_cpu() -> f64 {
    let t = nix::time::clock_gettime(nix::time::ClockId::CLOCK_THREAD_CPUTIME_ID)
        .expect("the thread's CPU clock");
    t.tv_sec() as f64 + t.tv_nsec() as f64 * 1e-9
}

/// Runs `seeds` of the reference case of `track` on `threads` threads, `per_thread` cases a
/// thread, each alone (`batched` false) or as one batch a thread: (wall s, CPU s, results).
fn seeds_run(
    track: &TrackParams,
    opts: &TimeOptions,
    seeds: &[u64],
    threads: usize,
    batched: bool,
) -> (f64, f64, Vec<TimeResult>) {
    let vehicle = VehicleParams::default();
    let contact = ContactParams::default();
    let t = Instant::now();
    let per = seeds.len().div_ceil(threads);
    let out: Vec<(f64, Vec<TimeResult>)> = std::thread::scope(|s| {
        let hs: Vec<_> = seeds
            .chunks(per)
            .map(|chunk| {
                let (vehicle, contact) = (&vehicle, &contact);
                s.spawn(move || {
                    let c0 = thread_cpu();
                    let inputs: Vec<TimeInput<'_>> = chunk
                        .iter()
                        .map(|&seed| TimeInput {
                            track,
                            vehicle,
                            contact,
                            options: opts,
                            seed,
                        })
                        .collect();
                    let rs: Vec<TimeResult> = if batched {
                        let mut obs: Vec<NoObserver> = chunk.iter().map(|_| NoObserver).collect();
                        let mut o: Vec<&mut dyn Observer> =
                            obs.iter_mut().map(|o| o as &mut dyn Observer).collect();
                        simulate_batch(&inputs, &mut o)
                            .into_iter()
                            .map(|r| r.unwrap())
                            .collect()
                    } else {
                        inputs.iter().map(|i| simulate(i).unwrap()).collect()
                    };
                    (thread_cpu() - c0, rs)
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let wall = t.elapsed().as_secs_f64();
    let cpu = out.iter().map(|(c, _)| c).sum();
    (wall, cpu, out.into_iter().flat_map(|(_, r)| r).collect())
}

fn batch_table(args: &[String]) {
    // `threads=1` (or `threads=1,2`, the default) picks the thread counts.
    let threads: Vec<usize> = args
        .iter()
        .find_map(|a| a.strip_prefix("threads="))
        .map_or(vec![1, 2], |t| {
            t.split(',').filter_map(|v| v.parse().ok()).collect()
        });
    let filter: Vec<String> = args.iter().filter(|a| !a.contains('=')).cloned().collect();
    println!("Interleaved kernel, default window, µs per right-hand side:\n");
    println!("| sleepers | DOF | L nonzeros | 1 | 2 | 4 | 8 | 1 / 8 |");
    println!("|---|---|---|---|---|---|---|---|");
    let kinds: Vec<SleeperKind> = SleeperKind::ALL
        .into_iter()
        .filter(|k| filter.is_empty() || filter.iter().any(|f| k.to_string().contains(f.as_str())))
        .collect();
    for &kind in &kinds {
        kernel_row(kind);
    }
    let seeds: Vec<u64> = (1..=8).collect();
    println!("\n8 seeds of the reference case on the default window (51.4 m):\n");
    println!(
        "| sleepers | threads | mode | wall (s) | CPU per case (s) | CPU ratio | solve (µs/step) | contact | bookkeeping | outputs |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for &kind in &kinds {
        let (track, opts) = reference(kind, REFERENCE_DISTANCE);
        for &threads in &threads {
            let mut alone_cpu = 0.0;
            let mut maxima: Vec<Vec<u64>> = Vec::new();
            for batched in [false, true] {
                let (wall, cpu, rs) = seeds_run(&track, &opts, &seeds, threads, batched);
                let per_case = cpu / seeds.len() as f64;
                if !batched {
                    alone_cpu = per_case;
                }
                let m: Vec<Vec<u64>> = rs
                    .iter()
                    .map(|r| r.summary.maxima.iter().map(|x| x.max.to_bits()).collect())
                    .collect();
                if batched {
                    assert_eq!(m, maxima, "batched maxima differ from the cases alone");
                } else {
                    maxima = m;
                }
                let steps: f64 = rs.iter().map(|r| r.steps as f64).sum();
                let us = |f: &dyn Fn(&TimeResult) -> std::time::Duration| {
                    rs.iter().map(|r| f(r).as_secs_f64()).sum::<f64>() / steps * 1e6
                };
                println!(
                    "| {kind} | {threads} | {} | {wall:.1} | {per_case:.2} | {:.2} | {:.0} | {:.0} | {:.0} | {:.0} |",
                    if batched {
                        format!("lock step, {} a batch", seeds.len() / threads)
                    } else {
                        "each alone".to_string()
                    },
                    alone_cpu / per_case,
                    us(&|r| r.timing.solve),
                    us(&|r| r.timing.contact),
                    us(&|r| r.timing.bookkeeping),
                    us(&|r| r.timing.outputs),
                );
            }
        }
    }
}

/// The profile contact's cost against the conical tread's (issue 13's 20 % limit).
fn contact_table(rounds: usize, kind: SleeperKind) {
    let vehicle = VehicleParams::default();
    let load = VehicleModel::build(&vehicle).static_wheel_load();
    let profiles = ContactParams::default();
    let build = (0..5)
        .map(|_| {
            let t = Instant::now();
            let table = profiles.contact_table(vehicle.wheel_radius, load, Path::new("."));
            std::hint::black_box(&table);
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min);
    println!(
        "contact table (S1002 / 60E1 1:40, ±15 mm, 0.05 mm): {:.1} ms\n",
        build * 1e3
    );
    let (track, opts) = reference(kind, REFERENCE_DISTANCE);
    println!(
        "| sleepers | geometry | round | step (µs) | solve (µs) | contact (µs) | bookkeeping (µs) | outputs (µs) | solves/step | setup (s) | whole case (s) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let mut best = [f64::INFINITY; 2];
    for round in 0..rounds {
        for (g, geometry) in [ContactGeometry::Conical, ContactGeometry::Profiles]
            .into_iter()
            .enumerate()
        {
            let contact = ContactParams {
                geometry,
                ..ContactParams::default()
            };
            let (r, wall) = run_with(&track, &contact, &opts);
            let n = r.steps as f64;
            let us = |d: std::time::Duration| d.as_secs_f64() / n * 1e6;
            let t = &r.timing;
            best[g] = best[g].min(us(t.contact));
            println!(
                "| {kind} | {geometry:?} | {round} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.3} | {:.2} | {wall:.1} |",
                us(t.solve) + us(t.contact) + us(t.bookkeeping) + us(t.outputs),
                us(t.solve),
                us(t.contact),
                us(t.bookkeeping),
                us(t.outputs),
                r.solves as f64 / n,
                t.setup.as_secs_f64(),
            );
        }
    }
    println!(
        "\ncontact per step, fastest round: conical {:.0} µs, profiles {:.0} µs (ratio {:.2})",
        best[0],
        best[1],
        best[1] / best[0]
    );
}

fn kind_arg(arg: Option<&String>) -> SleeperKind {
    match arg.map(String::as_str) {
        Some("beam") => SleeperKind::Beam,
        Some("solid") => SleeperKind::Solid,
        _ => SleeperKind::Rigid,
    }
}

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    // `cargo bench` passes `--bench`.
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    if args.first().map(String::as_str) == Some("batch") {
        batch_table(&args[1..]);
    } else if args.first().map(String::as_str) == Some("linear") {
        linear_table(kind_arg(args.get(1)));
    } else if args.first().map(String::as_str) == Some("contact") {
        let rounds = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(2);
        contact_table(rounds, kind_arg(args.get(2)));
    } else {
        steps_table(&args);
    }
}
