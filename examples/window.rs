//! The window-length convergence study: the vehicle on travelling windows of W sleepers
//! against the same run on a long finite track, for several W, printing how the
//! differences fall with W (docs/model.md, "The travelling window"). An example rather than
//! a bench so that it builds with the test profile's dependencies (no separate target).
//!
//! ```sh
//! cargo run --release --example window                    # rigid sleepers, default track, W = 50 … 120
//! cargo run --release --example window -- beam            # another sleeper type
//! cargo run --release --example window -- rigid ballast.vertical_stiffness=1e7 rail_elements=8
//! cargo run --release --example window -- rigid windows=60,80,100
//! cargo run --release --example window -- solid rail_elements=16   # the default mesh (docs/model.md)
//! ```
//!
//! The run: 200 km/h over German low disturbance (seed 1), 51.4 m of travel from a 30 m
//! margin. The reference is the finite track of 220 sleepers (131.4 m): its middle sleeper
//! is the window's first probe (66 m), its ends stay ≥ 30 m from the wheels (rail ends that
//! far change no maximum by more than 0.1 %, tests/time_findings.rs). For each W it prints
//! the largest relative difference (%) over
//!
//! - the wheel loads P (max and min of the 8 wheels) and the lateral forces Q;
//! - the car-body accelerations (low-pass);
//! - the probe's maxima while it is the first probe (rail and sleeper, vertical and
//!   lateral, displacements and low-pass accelerations), and
//! - the envelope columns of the sleepers the whole vehicle passed (vertical and lateral
//!   apart; raw accelerations apart from the rest),
//!
//! and the largest PSD difference (dB) below 500 Hz of the wheel loads and car-body
//! accelerations. Options: a sleeper type; `windows=…`; `rail_elements=N` (rail elements
//! per bay, even); `ballast.vertical_stiffness=…`, `ballast.lateral_stiffness=…`;
//! `speed=…` (km/h); `tolerance=…` (the contact iteration's, N; default 1).

use ballast::model::contact::ContactParams;
use ballast::model::params::{SleeperKind, TrackParams};
use ballast::model::vehicle::VehicleParams;
use ballast::solve::time::envelope::track_columns;
use ballast::solve::time::options::{TimeOptions, TrackMode};
use ballast::solve::time::signals::output_signals;
use ballast::solve::time::{TimeInput, TimeResult, simulate};
use std::time::Instant;

fn index(name: &str) -> usize {
    output_signals()
        .iter()
        .position(|s| s.name == name)
        .unwrap_or_else(|| panic!("no signal {name}"))
}

fn run(track: &TrackParams, opts: &TimeOptions) -> (TimeResult, f64) {
    let t = Instant::now();
    let r = simulate(&TimeInput {
        track,
        vehicle: &VehicleParams::default(),
        contact: &ContactParams::default(),
        options: opts,
        seed: 1,
    })
    .unwrap();
    (r, t.elapsed().as_secs_f64())
}

fn rel(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        0.0
    } else {
        (a / b - 1.0).abs() * 100.0
    }
}

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let mut track = TrackParams::default();
    track.sleeper.kind = SleeperKind::Rigid;
    // The rail mesh of the published figures, explicitly (`rail_elements=N` changes it).
    track.layout.rail_elements_per_bay = 4;
    let mut windows = vec![50, 60, 70, 80, 100, 120];
    let mut speed = 200.0;
    let mut tolerance = TimeOptions::default().tolerance;
    for a in &args {
        match a.split_once('=') {
            None => {
                track.sleeper.kind = match a.as_str() {
                    "beam" => SleeperKind::Beam,
                    "solid" => SleeperKind::Solid,
                    _ => SleeperKind::Rigid,
                }
            }
            Some(("windows", v)) => windows = v.split(',').map(|w| w.parse().unwrap()).collect(),
            Some(("rail_elements", v)) => track.layout.rail_elements_per_bay = v.parse().unwrap(),
            Some(("ballast.vertical_stiffness", v)) => {
                track.ballast.vertical_stiffness = v.parse().unwrap()
            }
            Some(("ballast.lateral_stiffness", v)) => {
                track.ballast.lateral_stiffness = v.parse().unwrap()
            }
            Some(("speed", v)) => speed = v.parse().unwrap(),
            Some(("tolerance", v)) => tolerance = v.parse().unwrap(),
            Some((k, _)) => panic!("unknown option {k}"),
        }
    }
    let base = TimeOptions {
        log: false,
        margin: 30.0,
        distance: 51.4,
        speed,
        tolerance,
        ..TimeOptions::default()
    };
    let mut long = track.clone();
    long.layout.sleepers = 220;
    let finite = TimeOptions {
        track: TrackMode::Finite,
        ..base.clone()
    };
    let (rf, wall_f) = run(&long, &finite);
    println!(
        "{} sleepers, {} rail elements a bay, ballast {:e} / {:e} N/m^3, {speed} km/h; reference: finite 220 sleepers ({} DOF, {:.1} s)\n",
        track.sleeper.kind,
        track.layout.rail_elements_per_bay,
        track.ballast.vertical_stiffness,
        track.ballast.lateral_stiffness,
        rf.track_dofs,
        wall_f
    );
    println!(
        "| W | edge (m) | P, car body vertical (%) | Q, car body lateral (%) | PSD P, car body (dB) | probe vertical (%) | probe lateral (%) | envelope vertical (%) | envelope lateral (%) | envelope raw accelerations (%) | DOF | wall (s) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let columns = track_columns();
    for w in windows {
        let o = TimeOptions {
            window: w,
            ..base.clone()
        };
        let (r, wall) = run(&track, &o);
        assert_eq!(r.plan.probe_x0, rf.plan.probe_x0);
        let m = |r: &TimeResult, n: &str| r.summary.maxima[index(n)].get();
        let (mut pv, mut ql) = (0.0f64, 0.0f64);
        for k in 1..=8 {
            let n = format!("wheel_{k}_vertical_force");
            pv = pv.max(rel(m(&r, &n).1, m(&rf, &n).1));
            pv = pv.max(rel(m(&r, &n).2, m(&rf, &n).2));
            let n = format!("wheel_{k}_lateral_force");
            ql = ql.max(rel(m(&r, &n).0, m(&rf, &n).0));
        }
        pv = pv.max(rel(
            m(&r, "car_body_vertical_acceleration_lp").0,
            m(&rf, "car_body_vertical_acceleration_lp").0,
        ));
        ql = ql.max(rel(
            m(&r, "car_body_lateral_acceleration_lp").0,
            m(&rf, "car_body_lateral_acceleration_lp").0,
        ));
        let mut db: f64 = 0.0;
        for n in (1..=8).map(|k| format!("wheel_{k}_vertical_force")).chain([
            "car_body_vertical_acceleration_lp".to_string(),
            "car_body_lateral_acceleration_lp".to_string(),
        ]) {
            let (a, b) = (
                r.summary.psd[index(&n)].as_ref().unwrap(),
                rf.summary.psd[index(&n)].as_ref().unwrap(),
            );
            let peak = b.psd.iter().cloned().fold(0.0, f64::max);
            for k in 0..b.psd.len() {
                let f = b.omega[k] / (2.0 * std::f64::consts::PI);
                if f < 500.0 && b.psd[k] > 1e-4 * peak {
                    db = db.max((10.0 * (a.psd[k] / b.psd[k]).log10()).abs());
                }
            }
        }
        // Envelope rows of the sleepers the whole vehicle passed; the first probe is one of
        // them (the probe's maxima while it is the first probe).
        let (mut ev, mut el, mut ea, mut probe_v, mut probe_l) =
            (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let probe = (rf.plan.probe_x0 / rf.plan.spacing).round() as i64;
        for e in r.envelope.iter().filter(|e| e.wheels == 8) {
            let Some(f) = rf.envelope.iter().find(|f| f.sleeper == e.sleeper) else {
                continue;
            };
            for (c, (name, _)) in columns.iter().enumerate() {
                let d = rel(e.track[c], f.track[c]);
                let raw_acc = name.ends_with("acceleration");
                if raw_acc {
                    ea = ea.max(d);
                } else if name.contains("lateral") {
                    el = el.max(d);
                } else {
                    ev = ev.max(d);
                }
                if e.sleeper == probe && !raw_acc {
                    if name.contains("lateral") {
                        probe_l = probe_l.max(d);
                    } else {
                        probe_v = probe_v.max(d);
                    }
                }
            }
            ev = ev.max(rel(e.p_max, f.p_max)).max(rel(e.p_min, f.p_min));
            el = el.max(rel(e.q_max, f.q_max));
        }
        // The least distance from a wheel to the window's ends (wheelsets ±10 m).
        let edge = (w as f64 - 2.0) * track.layout.spacing / 2.0 - 10.0;
        println!(
            "| {w} | {edge:.1} | {pv:.3} | {ql:.3} | {db:.3} | {probe_v:.3} | {probe_l:.3} | {ev:.3} | {el:.3} | {ea:.2} | {} | {wall:.1} |",
            r.track_dofs
        );
    }
}
