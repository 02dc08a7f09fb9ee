//! Verification of the assembled track against independent values: closed forms, limit
//! cases and convergence. Run with `cargo test --release` (numeric tests are slow
//! unoptimised).

mod common;

use ballast::fem::dofmap::Side;
use ballast::model::params::{SleeperKind, SupportBasis, TrackParams};
use ballast::model::track::TrackModel;
use ballast::solve::receptance::{
    Direction, LoadCase, Position, Rails, default_rail_elements_per_bay, frequency_range,
    probes_and_load, receptance,
};
use ballast::solve::statics::StaticSolver;
use common::{params_with, peak_frequency};
use faer::c64;
use std::f64::consts::PI;

fn vertical(position: Position) -> LoadCase {
    LoadCase {
        direction: Direction::Vertical,
        position,
        rails: Rails::Both,
    }
}

fn magnitudes(model: &TrackModel, load: LoadCase, f: &[f64], probe: &str) -> Vec<f64> {
    receptance(model, load, f)
        .unwrap()
        .curve(probe)
        .unwrap()
        .iter()
        .map(|v| v.norm())
        .collect()
}

#[test]
fn assembled_matrices_are_symmetric_and_positive_definite() {
    faer::set_global_parallelism(faer::Par::Seq);
    for kind in SleeperKind::ALL {
        let model = TrackModel::build_with_kind(&params_with(8), kind).unwrap();
        let s = &model.matrices;
        for (name, v) in [("K", &s.k), ("M", &s.m), ("C", &s.c)] {
            let a = s.asymmetry(v);
            assert!(a < 1e-13, "{kind}: {name} asymmetry {a:e}");
        }
        // K positive definite once supported: a Cholesky factorisation exists.
        StaticSolver::new(s).unwrap_or_else(|e| panic!("{kind}: K: {e}"));
        // M positive definite likewise.
        let mut as_k = s.clone();
        as_k.k = s.m.clone();
        StaticSolver::new(&as_k).unwrap_or_else(|e| panic!("{kind}: M: {e}"));
    }
}

#[test]
fn free_sleepers_have_six_zero_energy_rigid_motions() {
    let p = TrackParams::default();
    for kind in [SleeperKind::Beam, SleeperKind::Solid] {
        let sm = ballast::model::track::sleeper::SleeperModel::with_kind(&p, kind);
        let knorm = sm.k.abs().max();
        for (t, r) in [
            ([1.0, 0.0, 0.0], [0.0; 3]),
            ([0.0, 1.0, 0.0], [0.0; 3]),
            ([0.0, 0.0, 1.0], [0.0; 3]),
            ([0.0; 3], [1.0, 0.0, 0.0]),
            ([0.0; 3], [0.0, 1.0, 0.0]),
            ([0.0; 3], [0.0, 0.0, 1.0]),
        ] {
            let q = nalgebra::DVector::from_vec(sm.rigid_motion(t, r));
            let f = &sm.k * &q;
            let rel = f.amax() / (knorm * q.amax());
            assert!(
                rel < 1e-12,
                "{kind}: rigid motion {t:?} {r:?} loads K: {rel:e}"
            );
        }
    }
}

#[test]
fn three_sleeper_models_have_the_same_rigid_body_inertia() {
    // The 6×6 rigid-body mass matrix RᵀMR of each model must equal that of a uniform
    // block: m, m, m, m(L²+h²)/12, m(w²+h²)/12, m(L²+w²)/12 (no products of inertia).
    let p = TrackParams::default();
    let s = &p.sleeper;
    let m = s.mass;
    let (l, w, h) = (s.length, s.width, s.height);
    let expected = [
        m,
        m,
        m,
        m * (l * l + h * h) / 12.0,
        m * (w * w + h * h) / 12.0,
        m * (l * l + w * w) / 12.0,
    ];
    for kind in SleeperKind::ALL {
        let sm = ballast::model::track::sleeper::SleeperModel::with_kind(&p, kind);
        let basis: Vec<_> = (0..6)
            .map(|i| {
                let mut t = [0.0; 3];
                let mut r = [0.0; 3];
                if i < 3 {
                    t[i] = 1.0
                } else {
                    r[i - 3] = 1.0
                }
                nalgebra::DVector::from_vec(sm.rigid_motion(t, r))
            })
            .collect();
        for a in 0..6 {
            for b in 0..6 {
                let v = basis[a].dot(&(&sm.m * &basis[b]));
                let want = if a == b { expected[a] } else { 0.0 };
                assert!(
                    (v - want).abs() <= 1e-9 * expected[a.max(b)],
                    "{kind}: rigid mass ({a},{b}) = {v}, expected {want}"
                );
            }
        }
    }
    // And the assembled track carries N × 250 kg of sleepers.
    for kind in SleeperKind::ALL {
        let model = TrackModel::build_with_kind(&params_with(6), kind).unwrap();
        assert!((model.sleeper_mass_total() - 6.0 * m).abs() < 1e-9 * m);
    }
}

/// Winkler closed form for one rail under a point load P: w0 = Pβ/2k, β = (k/4EI)^¼.
fn winkler_deflection(p: &TrackParams, load: f64) -> f64 {
    let area = p.ballast.support_length * p.sleeper.width;
    let kb_sleeper = p.ballast.vertical_stiffness * area * p.ballast.basis.to_per_area(area);
    let kb_seat = kb_sleeper / 2.0;
    let kp = p.pad.vertical_stiffness;
    let k = 1.0 / (1.0 / kp + 1.0 / kb_seat) / p.layout.spacing;
    let ei = p.rail.young_modulus * p.rail.i_vertical;
    let beta = (k / (4.0 * ei)).powf(0.25);
    load * beta / (2.0 * k)
}

#[test]
fn static_deflection_matches_winkler_closed_form() {
    faer::set_global_parallelism(faer::Par::Seq);
    // Limit case of the closed form: rigid sleepers, no shear coupling between sleepers,
    // a shear-rigid rail (Euler–Bernoulli, κ → ∞), symmetric loads so the sleepers do not
    // roll. The discrete supports (0.6 m) are short against the 6.7 m bending wavelength
    // 2π/β, so the deflection over a sleeper and at mid-span bracket the continuous value
    // within ~1 %.
    let load = 78.7e3; // static wheel load from Table A1 (PHYSICS.md §1)
    for (basis, reference_mm) in [
        (SupportBasis::PerArea, 1.79),
        (SupportBasis::PerRailSeat, 0.79),
    ] {
        let mut p = params_with(80);
        p.sleeper.kind = SleeperKind::Rigid;
        p.ballast.shear_stiffness = 0.0;
        p.ballast.basis = basis;
        p.rail.shear_coefficient = 1e6;
        let w0 = winkler_deflection(&p, load);
        // The closed form reproduces PHYSICS.md §3's numbers (1.79 / 0.79 mm).
        assert!(
            (w0 * 1e3 - reference_mm).abs() < 0.006,
            "{basis:?}: w0 = {w0}"
        );
        let model = TrackModel::build(&p).unwrap();
        let solver = StaticSolver::new(&model.matrices).unwrap();
        let i = model.middle_sleeper();
        for (node, what) in [
            (model.rail_node_over_sleeper(i), "over sleeper"),
            (model.rail_node_midspan(i), "mid-span"),
        ] {
            let mut f = vec![0.0; model.ndof()];
            for s in Side::BOTH {
                f[model.rail_dof(s, node, 2)] = load;
            }
            let x = solver.solve(&f);
            let w = x[model.rail_dof(Side::Left, node, 2)];
            let rel = (w - w0) / w0;
            eprintln!(
                "{basis:?} {what}: FE {:.4} mm, Winkler {:.4} mm ({:+.2} %)",
                w * 1e3,
                w0 * 1e3,
                rel * 100.0
            );
            assert!(rel.abs() < 0.02, "{basis:?} {what}: {w} vs {w0}");
        }
    }
}

/// Lowest simply supported Timoshenko beam frequency (Hz) of span `l`: the smaller root in
/// ω² of (κGAk² − ρAω²)(EIk² + κGA − ρIω²) = (κGAk)², k = π/l.
fn timoshenko_ss_frequency(p: &TrackParams, l: f64, i: f64) -> f64 {
    let r = &p.rail;
    let a = r.mass_per_length / r.density;
    let g = r.young_modulus / (2.0 * (1.0 + r.poisson_ratio));
    let kga = r.shear_coefficient * g * a;
    let ei = r.young_modulus * i;
    let (ra, ri) = (r.mass_per_length, r.density * i);
    let k = PI / l;
    let qa = ra * ri;
    let qb = -(kga * k * k * ri + ra * (ei * k * k + kga));
    let qc = kga * k * k * ei * k * k;
    let w2 = (-qb - (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
    w2.sqrt() / (2.0 * PI)
}

/// The frequency of the largest rail receptance in `freqs` on the rigid-sleeper track
/// `base` under `load`, for each number of rail elements per bay in `meshes` (printed
/// beside the analytic value `f_ss`).
fn rail_peaks(
    base: &TrackParams,
    load: LoadCase,
    freqs: &[f64],
    meshes: &[usize],
    f_ss: f64,
) -> Vec<f64> {
    meshes
        .iter()
        .map(|&ne| {
            let mut p = base.clone();
            p.layout.rail_elements_per_bay = ne;
            p.sleeper.kind = SleeperKind::Rigid;
            let model = TrackModel::build(&p).unwrap();
            let mag = magnitudes(&model, load, freqs, "rail");
            let f = peak_frequency(freqs, &mag);
            eprintln!(
                "pinned-pinned, {:?}, {ne} elements/bay: {f:.1} Hz (analytic {f_ss:.1} Hz)",
                load.direction
            );
            f
        })
        .collect()
}

#[test]
fn pinned_pinned_frequency_matches_timoshenko_and_converges() {
    faer::set_global_parallelism(faer::Par::Seq);
    let base = params_with(30);
    let f_ss = timoshenko_ss_frequency(&base, base.layout.spacing, base.rail.i_vertical);
    // PHYSICS.md §3: 1083 Hz (an Euler beam would give 1456 Hz).
    assert!((f_ss - 1083.0).abs() < 2.0, "analytic {f_ss}");
    let freqs = frequency_range(950.0, 1250.0, 301, false);
    let peaks = rail_peaks(&base, vertical(Position::Midspan), &freqs, &[2, 4, 8], f_ss);
    let e: Vec<f64> = peaks.iter().map(|f| (f - f_ss).abs() / f_ss).collect();
    assert!(
        e[2] <= e[1] + 1e-3 && e[1] <= e[0] + 1e-3,
        "not converging: {peaks:?}"
    );
    // The pinned-pinned mode has nodes at the sleepers, so the supports barely matter; the
    // remaining difference is the pads' rotational freedom and the coupling to the sleepers.
    assert!(
        e[2] < 0.03,
        "finest mesh {:.1} Hz vs {f_ss:.1} Hz",
        peaks[2]
    );
}

#[test]
fn lateral_pinned_pinned_frequency_matches_timoshenko_and_converges() {
    faer::set_global_parallelism(faer::Par::Seq);
    let base = params_with(30);
    // The same Timoshenko simply supported span with I_z (PHYSICS.md §3: 551 Hz; an Euler
    // beam would give 588 Hz).
    let f_ss = timoshenko_ss_frequency(&base, base.layout.spacing, base.rail.i_lateral);
    assert!((f_ss - 551.0).abs() < 2.0, "analytic lateral {f_ss}");
    let freqs = frequency_range(450.0, 700.0, 251, false);
    let load = LoadCase {
        direction: Direction::Lateral,
        position: Position::Midspan,
        rails: Rails::Both,
    };
    let peaks = rail_peaks(&base, load, &freqs, &[2, 4, 8, 16], f_ss);
    // Convergence of the FE peak itself: each halving of the element length shrinks the
    // change at least twofold (measured 6.6, 1.4, 0.35 Hz: ratio ≈ 4, the O(h²) of the
    // consistent mass). The FE peak passes the analytic value between 4 and 8 elements
    // and settles 0.5 % below it, so |FE − analytic| is not monotonic and is not tested so.
    let d: Vec<f64> = peaks.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    assert!(
        d[1] < 0.5 * d[0] && d[2] < 0.5 * d[1],
        "not converging: {peaks:?}"
    );
    // Richardson limit for O(h²): f∞ ≈ f₁₆ + (f₁₆ − f₈)/3.
    let f_inf = peaks[3] + (peaks[3] - peaks[2]) / 3.0;
    // The limit and every mesh from 4 elements/bay on must be within 2 % of the simply
    // supported span. The mode has near-nodes at the sleepers, so the pads barely matter
    // (a point pad instead of the 0.17 m one moves it +0.1 %); what remains is mainly
    // rail roll coupled to lateral bending through the pads at the foot, 81 mm below the
    // loaded neutral axis: a 10⁴ times stiffer rail torsion raises the 8-element peak from
    // 548.8 to 557.6 Hz (+1.6 %, measured). 2 % covers that coupling, not more.
    for (ne, f) in [4, 8, 16].iter().zip(&peaks[1..]).chain([(&0, &f_inf)]) {
        let e = (f - f_ss).abs() / f_ss;
        assert!(
            e < 0.02,
            "{ne} elements/bay (0 = limit): {f:.1} Hz vs {f_ss:.1} Hz"
        );
    }
}

/// Receptance of an Euler–Bernoulli beam on a continuous complex foundation K(ω) per
/// unit length: w(0)/F = i Σ 1/(4 EI k³) over the two roots of EI k⁴ = ρAω² − K in the
/// upper half plane (residues of the Fourier integral).
fn continuous_receptance(ei: f64, rho_a: f64, kf: c64, w: f64) -> c64 {
    let rhs = (c64::new(rho_a * w * w, 0.0) - kf) / ei; // k⁴ = rhs
    let r = rhs.norm().powf(0.25);
    let th = rhs.arg() / 4.0;
    let mut sum = c64::new(0.0, 0.0);
    for j in 0..4 {
        let k = c64::from_polar(r, th + j as f64 * PI / 2.0);
        if k.im > 0.0 {
            sum += c64::new(1.0, 0.0) / (k * k * k * 4.0 * ei);
        }
    }
    c64::new(0.0, 1.0) * sum
}

#[test]
fn rigid_sleeper_receptance_matches_continuous_two_layer_model() {
    faer::set_global_parallelism(faer::Par::Seq);
    // Independent method: the rail as an Euler beam on a continuous two-layer foundation
    // (pad – half sleeper mass – ballast, smeared over the spacing), solved in closed form
    // by residues. Valid where the wavelength is long against the sleeper spacing: below
    // ~300 Hz. The FE rail is made shear-rigid (κ → ∞) to match the Euler beam; with
    // κ = 0.4 the rail's shear flexibility adds ~3 % at low frequency and up to ~14 %
    // above the sleeper's antiresonance (~165 Hz).
    let mut p = params_with(60);
    p.sleeper.kind = SleeperKind::Rigid;
    p.ballast.shear_stiffness = 0.0;
    p.ballast.shear_damping = 0.0;
    p.rail.shear_coefficient = 1e6;
    // Up to 500 Hz four rail elements per bay are within 0.4 % of the converged rail
    // (docs/model.md, "Rail mesh"), at 1/1.6 of the default's cost a frequency.
    p.layout.rail_elements_per_bay = 4;
    let model = TrackModel::build(&p).unwrap();
    let freqs = frequency_range(10.0, 300.0, 146, false);
    let r = receptance(&model, vertical(Position::Sleeper), &freqs).unwrap();
    let rm = receptance(&model, vertical(Position::Midspan), &freqs).unwrap();
    let fe: Vec<f64> = r
        .curve("rail")
        .unwrap()
        .iter()
        .zip(rm.curve("rail").unwrap())
        .map(|(a, b)| 0.5 * (a.norm() + b.norm()))
        .collect();
    let d = p.layout.spacing;
    let area = p.ballast.support_length * p.sleeper.width;
    let (kb, cb) = (
        p.ballast.vertical_stiffness * area / 2.0,
        p.ballast.vertical_damping * area / 2.0,
    );
    let (kp, cp) = (p.pad.vertical_stiffness, p.pad.vertical_damping);
    let ms = p.sleeper.mass / 2.0;
    let ei = p.rail.young_modulus * p.rail.i_vertical;
    let an: Vec<f64> = freqs
        .iter()
        .map(|&f| {
            let w = 2.0 * PI * f;
            let zp = c64::new(kp, w * cp);
            let zb = c64::new(kb - w * w * ms, w * cb);
            let ks = zp * zb / (zp + zb);
            continuous_receptance(ei, p.rail.mass_per_length, ks / d, w).norm()
        })
        .collect();
    let (f_fe, f_an) = (peak_frequency(&freqs, &fe), peak_frequency(&freqs, &an));
    let (m_fe, m_an) = (
        fe.iter().cloned().fold(0.0, f64::max),
        an.iter().cloned().fold(0.0, f64::max),
    );
    eprintln!("first peak: FE {f_fe:.1} Hz {m_fe:.3e} m/N; continuous {f_an:.1} Hz {m_an:.3e} m/N");
    assert!((f_fe - f_an).abs() / f_an < 0.02, "peak {f_fe} vs {f_an}");
    assert!(
        (m_fe - m_an).abs() / m_an < 0.05,
        "peak magnitude {m_fe} vs {m_an}"
    );
    // Whole band 10–300 Hz within 5 % (measured: at most 4.3 %, on the steep flank just
    // above the peak; below 1 % elsewhere).
    for (i, f) in freqs.iter().enumerate() {
        let rel = (fe[i] - an[i]).abs() / an[i];
        assert!(
            rel < 0.05,
            "{f} Hz: FE {} vs continuous {} ({rel})",
            fe[i],
            an[i]
        );
    }
    // The lumped two-layer estimate (PHYSICS.md §3): roots of
    // (k_p − ω²m_r d)(k_p + k_b − ω²M_s) = k_p² for the first peak; it ignores the rail's
    // bending spread, so it is only a ±15 % estimate.
    let mr = p.rail.mass_per_length * d;
    let (a, b, c) = (mr * ms, -(kp * ms + (kp + kb) * mr), kp * kb);
    let w2 = (-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
    let f_lumped = w2.sqrt() / (2.0 * PI);
    eprintln!("lumped two-layer first peak {f_lumped:.1} Hz");
    assert!((f_fe - f_lumped).abs() / f_lumped < 0.15);
    // Its anti-resonance: the half sleeper on pad and ballast is a vibration absorber for
    // the rail, ω² = (k_p + k_b)/M_s; the rail receptance over the sleeper has its minimum
    // between the two peaks there (the distributed rail turns the zero into a minimum).
    let f_anti = ((kp + kb) / ms).sqrt() / (2.0 * PI);
    let over: Vec<f64> = r.curve("rail").unwrap().iter().map(|v| v.norm()).collect();
    let band: Vec<usize> = (0..freqs.len())
        .filter(|&i| freqs[i] > 100.0 && freqs[i] < 260.0)
        .collect();
    let i_min = band
        .iter()
        .copied()
        .min_by(|&a, &b| over[a].partial_cmp(&over[b]).unwrap())
        .unwrap();
    eprintln!(
        "anti-resonance: FE {:.1} Hz, lumped {f_anti:.1} Hz",
        freqs[i_min]
    );
    assert!((freqs[i_min] - f_anti).abs() / f_anti < 0.10);
}

#[test]
fn default_track_first_peak_is_near_physics_md_values() {
    faer::set_global_parallelism(faer::Par::Seq);
    // PHYSICS.md §3: ~46 Hz with the per-area reading of the ballast coefficient, ~88 Hz
    // with the literal per-rail-seat reading. Rigid sleepers, full default model
    // (including the shear springs), over-sleeper load.
    let freqs = frequency_range(20.0, 160.0, 141, false);
    for (basis, expected) in [
        (SupportBasis::PerArea, 46.0),
        (SupportBasis::PerRailSeat, 88.0),
    ] {
        let mut p = params_with(60);
        p.sleeper.kind = SleeperKind::Rigid;
        p.ballast.basis = basis;
        let model = TrackModel::build(&p).unwrap();
        let mag = magnitudes(&model, vertical(Position::Sleeper), &freqs, "rail");
        let f = peak_frequency(&freqs, &mag);
        eprintln!("{basis:?}: first peak {f:.1} Hz (PHYSICS.md ~{expected} Hz)");
        assert!((f - expected).abs() / expected < 0.15, "{basis:?}: {f} Hz");
    }
}

#[test]
fn elastic_sleepers_approach_rigid_as_stiffness_grows() {
    faer::set_global_parallelism(faer::Par::Seq);
    // Limit case: with E_s → ∞ beam and solid sleepers become the rigid body of the same
    // mass and inertia, so all three receptances coincide; the gap shrinks with E_s.
    let freqs = frequency_range(20.0, 800.0, 40, true);
    let gap = |e_s: f64, kind: SleeperKind| -> f64 {
        let mut p = params_with(20);
        p.sleeper.young_modulus = e_s;
        // A limit of the sleepers, not of the rail: the rail mesh of the earlier default
        // (4 per bay, cheaper than the default's 16) is the same in both models.
        p.layout.rail_elements_per_bay = 4;
        let rigid = TrackModel::build_with_kind(&p, SleeperKind::Rigid).unwrap();
        let other = TrackModel::build_with_kind(&p, kind).unwrap();
        let load = vertical(Position::Sleeper);
        let (ra, rb) = (
            receptance(&rigid, load, &freqs).unwrap(),
            receptance(&other, load, &freqs).unwrap(),
        );
        let mut worst = 0.0f64;
        for probe in ["rail", "sleeper_centroid", "sleeper_seat"] {
            let (a, b) = (ra.curve(probe).unwrap(), rb.curve(probe).unwrap());
            for (x, y) in a.iter().zip(&b) {
                worst = worst.max((x.norm() - y.norm()).abs() / x.norm());
            }
        }
        worst
    };
    for kind in [SleeperKind::Beam, SleeperKind::Solid] {
        let g: Vec<f64> = [2e10, 2e12, 2e14].iter().map(|&e| gap(e, kind)).collect();
        eprintln!("{kind}: worst relative gap to rigid at E_s = 2e10, 2e12, 2e14: {g:?}");
        assert!(
            g[0] > 0.05,
            "{kind}: concrete sleeper should differ from rigid"
        );
        assert!(
            g[1] < g[0] && g[2] < g[1],
            "{kind}: gap not shrinking: {g:?}"
        );
        assert!(g[2] < 0.005, "{kind}: stiff limit gap {}", g[2]);
    }
}

/// Frequencies of the local maxima of `y` (interior points, refined by a parabola),
/// keeping peaks at least `prominence` times the neighbouring minima on both sides.
fn peak_frequencies(f: &[f64], y: &[f64], prominence: f64) -> Vec<f64> {
    let mut out = Vec::new();
    for i in 1..y.len() - 1 {
        if y[i] > y[i - 1] && y[i] >= y[i + 1] {
            let left = y[..i]
                .iter()
                .rev()
                .take_while(|&&v| v < y[i])
                .cloned()
                .fold(f64::MAX, f64::min);
            let right = y[i + 1..]
                .iter()
                .take_while(|&&v| v <= y[i])
                .cloned()
                .fold(f64::MAX, f64::min);
            if y[i] > prominence * left.max(right).min(y[i]) {
                out.push(peak_frequency(&f[i - 1..=i + 1], &y[i - 1..=i + 1]));
            }
        }
    }
    out
}

#[test]
fn sleeper_response_converges_with_element_count() {
    faer::set_global_parallelism(faer::Par::Seq);
    // Paper Figs 3–4 (4–6 sleeper elements suffice). The measure here: the sleeper's
    // resonance under the rail seat (its third bending mode in the track, ~550–610 Hz)
    // and the level of the seat receptance (mean |Δ| in dB over 60–400 Hz, the band of
    // the first bending modes), against a 24-element reference.
    let freqs = frequency_range(60.0, 1500.0, 300, true);
    let ns = [2usize, 4, 6, 8, 12, 24];
    for kind in [SleeperKind::Beam, SleeperKind::Solid] {
        let runs: Vec<(Vec<f64>, Vec<f64>)> = ns
            .iter()
            .map(|&n| {
                let mut p = params_with(16);
                p.sleeper.beam_elements = n;
                p.sleeper.solid_elements_length = n;
                // The table of docs/model.md was measured with 4 rail elements per bay
                // (the earlier default); this test is about the sleeper's mesh.
                p.layout.rail_elements_per_bay = 4;
                let model = TrackModel::build_with_kind(&p, kind).unwrap();
                let m = magnitudes(&model, vertical(Position::Sleeper), &freqs, "sleeper_seat");
                (peak_frequencies(&freqs, &m, 1.3), m)
            })
            .collect();
        let (ref_peaks, ref_mag) = &runs[5];
        let f_ref = ref_peaks[0];
        let mut peak = Vec::new();
        let mut db = Vec::new();
        for (n, (peaks, mag)) in ns.iter().zip(&runs[..5]) {
            let v: Vec<f64> = mag
                .iter()
                .zip(ref_mag)
                .zip(&freqs)
                .filter(|(_, f)| **f <= 400.0)
                .map(|((a, b), _)| (20.0 * (a / b).log10()).abs())
                .collect();
            let d = v.iter().sum::<f64>() / v.len() as f64;
            // The resonance nearest the reference one (coarse meshes may miss it).
            let p = peaks
                .iter()
                .cloned()
                .min_by(|a, b| (a - f_ref).abs().partial_cmp(&(b - f_ref).abs()).unwrap())
                .unwrap_or(f64::NAN);
            eprintln!(
                "{kind} n={n}: resonance {p:.0} Hz (24: {f_ref:.0} Hz); mean |dB| < 400 Hz {d:.3}"
            );
            peak.push(p);
            db.push(d);
        }
        match kind {
            SleeperKind::Beam => {
                // Converged from 4 elements on: resonance within 1.5 %, level within 0.5 dB.
                for k in 1..5 {
                    assert!(
                        (peak[k] - f_ref).abs() / f_ref < 0.015,
                        "beam n={}: {}",
                        ns[k],
                        peak[k]
                    );
                    assert!(db[k] < 0.5, "beam n={}: {} dB", ns[k], db[k]);
                }
                assert!(db[3] < 0.1 && db[4] < 0.05, "beam: {db:?}");
            }
            _ => {
                // 8-node bricks converge from above and slowly (error ∝ h²): the resonance
                // falls monotonically towards the reference and the level error shrinks.
                for k in 2..5 {
                    assert!(
                        peak[k] < peak[k - 1] && peak[k] > f_ref,
                        "solid resonances {peak:?}"
                    );
                    assert!(db[k] < db[k - 1], "solid levels {db:?}");
                }
                // Observed order from n = 8, 12 against 24: e(8)/e(12) ≈ (12/8)^p, p ≈ 2.
                let p = ((peak[3] - f_ref) / (peak[4] - f_ref)).ln() / 1.5f64.ln();
                eprintln!("solid: observed order {p:.2}");
                assert!(p > 1.0, "solid convergence order {p}");
            }
        }
    }
}

#[test]
fn free_free_sleeper_models_match_beam_theory() {
    // The assembled free sleeper (no ballast): six rigid modes, then the first vertical
    // bending mode. Euler–Bernoulli: f₁ = 4.730²/(2πL²)·√(EI/ρA) = 126.4 Hz for the
    // default block; rotary inertia lowers it by 1.6 % (the beam model includes it) and
    // shear by another ~1 % (the solid includes both: converged 3-D value ≈ 123.3 Hz).
    let p = TrackParams::default();
    let s = &p.sleeper;
    let (w, h) = (s.width, s.height);
    let ei = s.young_modulus * w * h.powi(3) / 12.0;
    let rho_a = s.mass / s.length;
    let f_eb = 4.730f64.powi(2) / (2.0 * PI * s.length.powi(2)) * (ei / rho_a).sqrt();
    for (kind, lo, hi) in [
        (SleeperKind::Beam, 0.975, 0.990),
        (SleeperKind::Solid, 0.965, 1.02),
    ] {
        let sm = ballast::model::track::sleeper::SleeperModel::with_kind(&p, kind);
        let (f, shapes) = common::generalized_modes(&sm.k, &sm.m);
        assert!(f[5] < 1e-3 * f[6], "{kind}: rigid modes {:?}", &f[..7]);
        // The first mode whose translations are mostly u_z: the vertical bending mode.
        let dir = |i: usize| match kind {
            SleeperKind::Beam => i % 6,
            _ => i % 3,
        };
        let k = (6..f.len())
            .find(|&k| {
                let col = shapes.column(k);
                let sq = |d: usize| -> f64 {
                    (0..col.len())
                        .filter(|&i| dir(i) == d)
                        .map(|i| col[i] * col[i])
                        .sum()
                };
                sq(2) > 0.9 * (sq(0) + sq(1) + sq(2))
            })
            .unwrap();
        let ratio = f[k] / f_eb;
        eprintln!(
            "{kind}: first vertical bending {:.2} Hz, Euler–Bernoulli {f_eb:.2} Hz (×{ratio:.4})",
            f[k]
        );
        assert!(ratio > lo && ratio < hi, "{kind}: {} Hz", f[k]);
    }
}

#[test]
fn rayleigh_and_loss_factor_damping_enter_as_their_definitions() {
    faer::set_global_parallelism(faer::Par::Seq);
    // Matrix level, exact up to round-off: Rayleigh α on rails and sleepers adds α·M (all
    // the mass is in rails and sleepers), and Rayleigh β adds β·K_el, the same element
    // stiffness that the loss factor η puts into K_loss; so β = η gives C − C₀ = K_loss.
    let base = params_with(6);
    for kind in SleeperKind::ALL {
        let m0 = TrackModel::build_with_kind(&base, kind).unwrap().matrices;
        let (a, b) = (3.0, 2e-5);
        let mut p = base.clone();
        p.rail.rayleigh_alpha = a;
        p.sleeper.rayleigh_alpha = a;
        let ma = TrackModel::build_with_kind(&p, kind).unwrap().matrices;
        let mut p = base.clone();
        p.rail.rayleigh_beta = b;
        p.sleeper.rayleigh_beta = b;
        let mb = TrackModel::build_with_kind(&p, kind).unwrap().matrices;
        let mut p = base.clone();
        p.rail.loss_factor = b;
        p.sleeper.loss_factor = b;
        let me = TrackModel::build_with_kind(&p, kind).unwrap().matrices;
        for other in [&ma, &mb, &me] {
            assert_eq!(m0.symbolic.col_ptr(), other.symbolic.col_ptr(), "{kind}");
            assert_eq!(m0.symbolic.row_idx(), other.symbolic.row_idx(), "{kind}");
        }
        let scale = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let (sm, sk) = (scale(&m0.m), scale(&me.k_loss));
        assert!(sk > 0.0 && m0.k_loss.iter().all(|&v| v == 0.0), "{kind}");
        for p in 0..m0.c.len() {
            let da = ma.c[p] - m0.c[p] - a * m0.m[p];
            let db = mb.c[p] - m0.c[p] - me.k_loss[p];
            assert!(da.abs() <= 1e-12 * a * sm, "{kind}: α entry {p}: {da:e}");
            assert!(db.abs() <= 1e-12 * sk, "{kind}: β entry {p}: {db:e}");
        }
    }
    // Receptance level: a hysteretic loss factor η gives the complex stiffness K(1 + iη),
    // stiffness-proportional Rayleigh damping K + iωβK; they are the same dynamic
    // stiffness where η = βω₀, and at any other ω the Rayleigh model is the hysteretic one
    // with η(ω) = βω (an algebraic identity, so 1e-10 is only the LU round-off's room).
    // Away from ω₀ the two differ by the effect of changing η to η·ω/ω₀: measured 0.35 %
    // (ω₀/2) and 1.0 % (2ω₀) for the rail, 0.7 % for the sleeper, so > 0.1 % is "clearly"
    // (a billion times the round-off) without being tuned.
    let load = vertical(Position::Midspan);
    let eta = 0.02;
    // (where the damping goes, the probe, f₀): the rail near its pinned-pinned range,
    // beam sleepers near their bending resonance under the seat.
    for (on_sleeper, probe, f0) in [(false, "rail", 1000.0), (true, "sleeper_seat", 600.0)] {
        let w0 = 2.0 * PI * f0;
        let freqs = [f0 / 2.0, f0, 2.0 * f0];
        let run = |loss: f64, beta: f64, f: &[f64]| -> Vec<c64> {
            let mut p = params_with(30);
            p.sleeper.kind = SleeperKind::Beam;
            if on_sleeper {
                p.sleeper.loss_factor = loss;
                p.sleeper.rayleigh_beta = beta;
            } else {
                p.rail.loss_factor = loss;
                p.rail.rayleigh_beta = beta;
            }
            let model = TrackModel::build(&p).unwrap();
            receptance(&model, load, f).unwrap().curve(probe).unwrap()
        };
        let hyst = run(eta, 0.0, &freqs);
        let rayl = run(0.0, eta / w0, &freqs);
        let rel = |a: c64, b: c64| (a - b).norm() / a.norm();
        assert!(
            rel(hyst[1], rayl[1]) < 1e-10,
            "{probe} at f₀ = {f0} Hz: {} vs {}",
            hyst[1],
            rayl[1]
        );
        for k in [0, 2] {
            let f = freqs[k];
            let same = run(eta * f / f0, 0.0, &[f])[0];
            let (d_same, d_const) = (rel(same, rayl[k]), rel(hyst[k], rayl[k]));
            eprintln!(
                "{probe} {f} Hz: Rayleigh β vs η(ω) = βω {d_same:.1e}, vs constant η {d_const:.2e}"
            );
            assert!(d_same < 1e-10, "{probe} {f} Hz: β vs η = βω: {d_same:e}");
            assert!(
                d_const > 1e-3,
                "{probe} {f} Hz: β vs constant η: {d_const:e}"
            );
        }
    }
}

/// The default parameters with every viscous damper (pads, ballast, shear) set to zero.
fn without_viscous_damping(mut p: TrackParams) -> TrackParams {
    p.pad.longitudinal_damping = 0.0;
    p.pad.lateral_damping = 0.0;
    p.pad.vertical_damping = 0.0;
    p.ballast.longitudinal_damping = 0.0;
    p.ballast.lateral_damping = 0.0;
    p.ballast.vertical_damping = 0.0;
    p.ballast.shear_damping = 0.0;
    p
}

/// Half-power bandwidth (Hz) of the peak at the maximum of `y`: where |y| falls to
/// max/√2 on either side, linearly interpolated between grid points.
fn half_power_bandwidth(f: &[f64], y: &[f64]) -> f64 {
    let i = common::argmax(y);
    let half = y[i] / 2f64.sqrt();
    let cross = |a: usize, b: usize| f[a] + (half - y[a]) / (y[b] - y[a]) * (f[b] - f[a]);
    let lo = (0..i)
        .rev()
        .find(|&k| y[k] < half)
        .expect("lower half-power point");
    let hi = (i + 1..y.len())
        .find(|&k| y[k] < half)
        .expect("upper half-power point");
    cross(hi - 1, hi) - cross(lo, lo + 1)
}

#[test]
fn rail_loss_factor_sets_the_pinned_pinned_bandwidth_and_peak() {
    faer::set_global_parallelism(faer::Par::Seq);
    // The rail's loss factor η as the only damping (validation accepts zero viscous
    // damping). Near the vertical pinned-pinned frequency the sleepers sit near nodes
    // and the rail carries nearly all the strain energy; a hysteretic mode with a share r
    // of its strain energy in the rail has the modal loss factor η_m = r·η (modal strain
    // energy), a half-power bandwidth Δf = η_m·f_n (to O(η²)) and a peak ∝ 1/η_m.
    // Measured over 950–1250 Hz: one clean peak at 1055 Hz (the next maxima, ~1000 and
    // ~1167 Hz, are at 1/12 and 1/4 of its level); the lateral band (two peaks of equal
    // height at 461 and 524 Hz) is not clean and is not used.
    let base = without_viscous_damping({
        let mut p = params_with(30);
        p.sleeper.kind = SleeperKind::Rigid;
        // The measured values below (peak at 1055 Hz, bandwidths) are those of 4 rail
        // elements per bay, the earlier default; the test is about the damping, and the
        // relations it checks hold for any mesh.
        p.layout.rail_elements_per_bay = 4;
        p
    });
    let freqs = frequency_range(1025.0, 1085.0, 241, false);
    let load = vertical(Position::Midspan);
    let sweep = |eta: f64, stiffness_scale: f64| -> Vec<f64> {
        let mut p = base.clone();
        p.rail.loss_factor = eta;
        p.rail.young_modulus *= stiffness_scale; // scales G = E/2(1+ν) with it
        p.rail.torsional_stiffness *= stiffness_scale;
        let model = TrackModel::build(&p).unwrap();
        magnitudes(&model, load, &freqs, "rail")
    };
    // r independently, by Rayleigh's quotient: ω² = (U_rail + U_rest)/T, so scaling the
    // whole rail stiffness by s moves the mode by d ln f / d ln s = r/2 (central
    // difference, s = 1 ± 2 %).
    let (up, down) = (sweep(0.01, 1.02), sweep(0.01, 0.98));
    let (f_up, f_down) = (peak_frequency(&freqs, &up), peak_frequency(&freqs, &down));
    let r = 2.0 * (f_up / f_down).ln() / (1.02f64 / 0.98).ln();
    eprintln!("rail strain-energy share r = {r:.4} ({f_down:.2} / {f_up:.2} Hz)");
    assert!(
        r > 0.9 && r <= 1.0,
        "rail should carry nearly all the energy: r = {r}"
    );
    let (eta1, eta2) = (0.005, 0.01);
    let (m1, m2) = (sweep(eta1, 1.0), sweep(eta2, 1.0));
    for (eta, m) in [(eta1, &m1), (eta2, &m2)] {
        let f = peak_frequency(&freqs, m);
        let bw = half_power_bandwidth(&freqs, m);
        let want = r * eta * f;
        eprintln!(
            "η = {eta}: peak {f:.2} Hz, bandwidth {bw:.3} Hz, r·η·f {want:.3} Hz, η·f {:.3} Hz",
            eta * f
        );
        // 3 %: the neighbouring modes of the finite track add to the flanks; measured
        // +2.2 % (η = 0.005) and +1.1 % (0.01).
        assert!(
            (bw - want).abs() / want < 0.03,
            "η = {eta}: {bw} Hz vs {want} Hz"
        );
    }
    // Peak ratio for η vs 2η: 2 for one hysteretic mode. The rest of the mode family adds
    // a part that does not scale with 1/η, a few % of the peak (measured ratio 1.967 for
    // 0.005/0.01, 1.942 for 0.01/0.02): 5 %.
    let peak = |m: &[f64]| m.iter().cloned().fold(0.0, f64::max);
    let ratio = peak(&m1) / peak(&m2);
    eprintln!("peak ratio η = {eta1} / {eta2}: {ratio:.4}");
    assert!((ratio - 2.0).abs() < 0.1, "peak ratio {ratio}");
}

/// The 6×6 rigid-body projection RᵀAR of a sleeper matrix `a` (R: the model's rigid
/// motions, translations x, y, z then rotations about x, y, z through the centroid).
fn rigid_projection(
    sm: &ballast::model::track::sleeper::SleeperModel,
    a: &nalgebra::DMatrix<f64>,
) -> nalgebra::Matrix6<f64> {
    let basis: Vec<_> = (0..6)
        .map(|i| {
            let (mut t, mut r) = ([0.0; 3], [0.0; 3]);
            if i < 3 {
                t[i] = 1.0
            } else {
                r[i - 3] = 1.0
            }
            nalgebra::DVector::from_vec(sm.rigid_motion(t, r))
        })
        .collect();
    nalgebra::Matrix6::from_fn(|i, j| basis[i].dot(&(a * &basis[j])))
}

#[test]
fn rigid_sleeper_ballast_matches_the_face_integrals() {
    use ballast::model::params::TangentialSupport;
    use ballast::model::track::sleeper::SleeperModel;
    // Closed form for a rigid block (centroid origin, z down): a bed modulus k_d acting on
    // u_d over a face gives K = k_d ∫ N_dᵀN_d dA with u_x = u₀ₓ + θ_y z − θ_z y,
    // u_y = u₀ᵧ + θ_z x − θ_x z, u_z = u₀₂ + θ_x y − θ_y x.
    // - vertical, bottom zones (z = h/2, |y| in [a, b], |x| ≤ w/2): k_z·A, roll
    //   k_z·w·∫y², pitch k_z·(2(b − a))·w³/12, no coupling (symmetric zones);
    // - `sides`, the mid-plane x = 0, |y| ≤ L/2, |z| ≤ h/2: k_x·hL, k_y·hL, pitch
    //   k_x·L·h³/12, yaw k_x·h·L³/12, roll k_y·L·h³/12 and no translation–rotation
    //   coupling (the face is centred at the centroid);
    // - `bottom`: k_x·A, k_y·A at z = h/2: couplings x–θ_y k_x·A·h/2 and y–θ_x −k_y·A·h/2,
    //   rotations k_x·A·h²/4 + yaw k_x·w∫y² … (checked here through the couplings only).
    let mut p = TrackParams::default();
    p.sleeper.kind = SleeperKind::Rigid;
    let (s, b) = (&p.sleeper, &p.ballast);
    let (l, w, h) = (s.length, s.width, s.height);
    let zl = b.support_length / 2.0;
    let (ya, yb) = (s.rail_seat_offset - zl / 2.0, s.rail_seat_offset + zl / 2.0);
    let area = 2.0 * zl * w;
    let y2 = 2.0 * (yb.powi(3) - ya.powi(3)) / 3.0 * w; // ∫y² dA over both zones
    let (kx, ky, kz) = (
        b.longitudinal_stiffness,
        b.lateral_stiffness,
        b.vertical_stiffness,
    );
    p.ballast.tangential_support = TangentialSupport::Sides;
    let k = SleeperModel::new(&p).k_ballast;
    let face = h * l;
    let mut want = nalgebra::Matrix6::<f64>::zeros();
    want[(0, 0)] = kx * face;
    want[(1, 1)] = ky * face;
    want[(2, 2)] = kz * area;
    want[(3, 3)] = ky * l * h.powi(3) / 12.0 + kz * y2;
    want[(4, 4)] = kx * l * h.powi(3) / 12.0 + kz * 2.0 * zl * w.powi(3) / 12.0;
    want[(5, 5)] = kx * h * l.powi(3) / 12.0;
    let scale = want.amax();
    for i in 0..6 {
        for j in 0..6 {
            assert!(
                (k[(i, j)] - want[(i, j)]).abs() <= 1e-12 * scale,
                "sides ({i},{j}): {} vs {}",
                k[(i, j)],
                want[(i, j)]
            );
        }
    }
    // No lateral–roll coupling about the centroid; with `bottom` there is, −k_y·A·h/2.
    assert_eq!(k[(1, 3)], 0.0);
    p.ballast.tangential_support = TangentialSupport::Bottom;
    let kb = SleeperModel::new(&p).k_ballast;
    let coupling = -ky * area * h / 2.0;
    assert!((kb[(1, 3)] - coupling).abs() <= 1e-12 * coupling.abs());
    assert!((kb[(0, 4)] - kx * area * h / 2.0).abs() <= 1e-12 * kx * area * h);
    assert!((kb[(1, 1)] - ky * area).abs() <= 1e-12 * ky * area);
    // The per-sleeper and per-rail-seat bases spread the coefficient over the face it acts
    // on: the total lateral stiffness is then the coefficient itself (twice for two seats),
    // whichever face carries it.
    for (basis, seats) in [
        (SupportBasis::PerSleeper, 1.0),
        (SupportBasis::PerRailSeat, 2.0),
    ] {
        for t in [TangentialSupport::Bottom, TangentialSupport::Sides] {
            p.ballast.basis = basis;
            p.ballast.tangential_support = t;
            let k = SleeperModel::new(&p).k_ballast;
            for (d, coef) in [(0, kx), (1, ky), (2, kz)] {
                let want = seats * coef;
                assert!(
                    (k[(d, d)] - want).abs() <= 1e-12 * want,
                    "{basis:?} {t:?} direction {d}: {} vs {want}",
                    k[(d, d)]
                );
            }
        }
    }
}

#[test]
fn three_sleeper_models_share_the_side_ballast_support() {
    use ballast::model::params::TangentialSupport;
    use ballast::model::track::sleeper::SleeperModel;
    // Every model reaches the ballast through its own shape functions, integrated exactly,
    // and represents rigid motions exactly: the rigid-body projection of the ballast
    // stiffness and damping must be the same for all three (1e-10: round-off of sums of
    // a few hundred terms).
    let mut p = TrackParams::default();
    p.ballast.tangential_support = TangentialSupport::Sides;
    // A longitudinal bed modulus unlike the lateral one, so that the x and y translations
    // are not a degenerate pair of modes.
    p.ballast.longitudinal_stiffness = 3e7;
    // A solid with several layers and columns, so that the splits in z (and x = 0 on an
    // element boundary) are exercised; and the default one.
    let mut layered = p.clone();
    layered.sleeper.solid_elements_height = 3;
    layered.sleeper.solid_elements_width = 2;
    let models = [
        SleeperModel::with_kind(&p, SleeperKind::Rigid),
        SleeperModel::with_kind(&p, SleeperKind::Beam),
        SleeperModel::with_kind(&p, SleeperKind::Solid),
        SleeperModel::with_kind(&layered, SleeperKind::Solid),
    ];
    let k0 = rigid_projection(&models[0], &models[0].k_ballast);
    let c0 = rigid_projection(&models[0], &models[0].c_ballast);
    for sm in &models[1..] {
        let (k, c) = (
            rigid_projection(sm, &sm.k_ballast),
            rigid_projection(sm, &sm.c_ballast),
        );
        assert!(
            (k - k0).amax() <= 1e-10 * k0.amax(),
            "{}: K_b {k} vs {k0}",
            sm.kind
        );
        assert!(
            (c - c0).amax() <= 1e-10 * c0.amax(),
            "{}: C_b {c} vs {c0}",
            sm.kind
        );
    }
    // The lateral rigid-body frequency on the ballast: with the bed on the mid-plane the
    // lateral force is spread along the length and over the height like the mass, so a
    // uniform lateral translation is an exact mode of every model (no elastic coupling),
    // at f = √(k_y·h·L / m)/2π, the closed form of the rigid block. (Not for a solid
    // meshed across its width: the mid-plane load meets only the x = 0 nodes while the
    // mass is spread over the width, so the block shears slightly; measured −0.005 %.)
    let s = &p.sleeper;
    let f_rigid = (p.ballast.lateral_stiffness * s.height * s.length / s.mass).sqrt() / (2.0 * PI);
    for sm in &models[..3] {
        let (f, shapes) = common::generalized_modes(&(&sm.k + &sm.k_ballast), &sm.m);
        let q = nalgebra::DVector::from_vec(sm.rigid_motion([0.0, 1.0, 0.0], [0.0; 3]));
        // The mode most like the translation (M-weighted cosine).
        let mq = &sm.m * &q;
        let cos = |k: usize| {
            let v = shapes.column(k);
            v.dot(&mq).abs() / ((v.dot(&(&sm.m * v))).sqrt() * q.dot(&mq).sqrt())
        };
        let k = (0..f.len())
            .max_by(|&a, &b| cos(a).partial_cmp(&cos(b)).unwrap())
            .unwrap();
        eprintln!(
            "{}: lateral mode {:.4} Hz (closed form {f_rigid:.4} Hz), |cos| {:.9}",
            sm.kind,
            f[k],
            cos(k)
        );
        assert!(
            (f[k] - f_rigid).abs() <= 1e-8 * f_rigid,
            "{}: {}",
            sm.kind,
            f[k]
        );
        assert!(cos(k) > 1.0 - 1e-9, "{}: not a pure translation", sm.kind);
    }
}

// ---- rail mesh (docs/model.md, "Rail mesh"; issue 17) -------------------------------------

/// The four rail receptances of the rail-mesh convergence study: vertical and lateral, at
/// mid-span and over the middle sleeper, symmetric loads on both rails.
const RAIL_LOADS: [(Direction, Position); 4] = [
    (Direction::Vertical, Position::Midspan),
    (Direction::Vertical, Position::Sleeper),
    (Direction::Lateral, Position::Midspan),
    (Direction::Lateral, Position::Sleeper),
];

fn rail_load(i: usize) -> LoadCase {
    LoadCase {
        direction: RAIL_LOADS[i].0,
        position: RAIL_LOADS[i].1,
        rails: Rails::Both,
    }
}

fn rail_load_name(i: usize) -> String {
    format!("{} {}", RAIL_LOADS[i].0, RAIL_LOADS[i].1.name())
}

/// A track of `sleepers` `kind` sleepers with `ne` rail elements per bay (everything else
/// the default).
fn rail_mesh_track(kind: SleeperKind, sleepers: usize, ne: usize) -> TrackModel {
    let mut p = params_with(sleepers);
    p.layout.rail_elements_per_bay = ne;
    p.sleeper.kind = kind;
    TrackModel::build(&p).unwrap()
}

/// A load case's rail probe (Σ c·X[dof]) and its force vector.
type ProbeAndForce = (Vec<(usize, f64)>, Vec<f64>);

/// The rail's driving-point receptance of each of [`RAIL_LOADS`] at `freqs`, `out[load][f]`:
/// one LU factorisation a frequency shared by the four right-hand sides (a quarter of the
/// cost of four `receptance` calls; the order test checks it against `receptance`).
fn rail_receptances(model: &TrackModel, freqs: &[f64]) -> Vec<Vec<c64>> {
    use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
    use faer::sparse::SparseColMat;
    use faer::sparse::linalg::lu::{NumericLu, factorize_symbolic_lu};
    use faer::{Conj, Par};
    let loads: Vec<ProbeAndForce> = (0..RAIL_LOADS.len())
        .map(|i| {
            let (probes, f) = probes_and_load(model, rail_load(i));
            (probes[0].coeffs.clone(), f)
        })
        .collect();
    let sys = &model.matrices;
    let nrhs = loads.len();
    let symbolic = factorize_symbolic_lu(sys.symbolic.as_ref(), Default::default()).unwrap();
    let mut buf = MemBuffer::new(StackReq::or(
        symbolic.factorize_numeric_lu_scratch::<c64>(Par::Seq, Default::default()),
        symbolic.solve_in_place_scratch::<c64>(nrhs, Par::Seq),
    ));
    let zero = c64::new(0.0, 0.0);
    let mut d = SparseColMat::new(sys.symbolic.clone(), vec![zero; sys.k.len()]);
    let mut numeric = NumericLu::<usize, c64>::new();
    let mut x = faer::Mat::<c64>::zeros(sys.n(), nrhs);
    let mut out = vec![Vec::with_capacity(freqs.len()); nrhs];
    for &f in freqs {
        let w = 2.0 * PI * f;
        for (p, v) in d.val_mut().iter_mut().enumerate() {
            *v = c64::new(sys.k[p] - w * w * sys.m[p], sys.k_loss[p] + w * sys.c[p]);
        }
        let lu = symbolic
            .factorize_numeric_lu(
                &mut numeric,
                d.as_ref(),
                Par::Seq,
                MemStack::new(&mut buf),
                Default::default(),
            )
            .unwrap();
        for (j, (_, force)) in loads.iter().enumerate() {
            for (i, &fi) in force.iter().enumerate() {
                x[(i, j)] = c64::new(fi, 0.0);
            }
        }
        lu.solve_in_place_with_conj(Conj::No, x.as_mut(), Par::Seq, MemStack::new(&mut buf));
        for (j, (probe, _)) in loads.iter().enumerate() {
            out[j].push(probe.iter().fold(zero, |acc, &(i, c)| acc + x[(i, j)] * c));
        }
    }
    out
}

/// Frequency (Hz) of the largest (`peak`) or smallest |R| of load `i` in [lo, hi]: 11
/// points, then 11 points over the two grid steps around the best one until the step is
/// below 0.1 %, then a parabola through the best three (log-magnitude).
fn rail_extremum(model: &TrackModel, i: usize, (lo, hi): (f64, f64), peak: bool) -> f64 {
    let (mut a, mut b) = (lo, hi);
    loop {
        let f = frequency_range(a, b, 11, false);
        let m: Vec<f64> = receptance(model, rail_load(i), &f)
            .unwrap()
            .curve("rail")
            .unwrap()
            .iter()
            .map(|v| if peak { v.norm() } else { 1.0 / v.norm() })
            .collect();
        let j = common::argmax(&m).clamp(1, f.len() - 2);
        if f[1] - f[0] < 0.001 * f[j] {
            return peak_frequency(&f, &m);
        }
        (a, b) = (f[j - 1], f[j + 1]);
    }
}

/// Richardson extrapolation of order 2 (the order the next test measures) from the
/// results with n and 2n elements per bay: R∞ ≈ R₂ₙ + (R₂ₙ − Rₙ)/(2² − 1).
fn richardson<T>(r_n: T, r_2n: T) -> T
where
    T: Copy
        + std::ops::Sub<Output = T>
        + std::ops::Add<Output = T>
        + std::ops::Div<f64, Output = T>,
{
    r_2n + (r_2n - r_n) / 3.0
}

/// Convergence rate of the rail receptance with the rail mesh: at 1 and 2 kHz (clear of
/// the pinned-pinned peak at 1086 Hz and its second order at 2.9 kHz), for the four
/// receptances, the ratio of successive differences |R₈ − R₁₆| / |R₁₆ − R₃₂| of the complex
/// receptance with 8, 16 and 32 elements per bay must be 2^p with p the element's order,
/// 2: the frequencies of the consistent-mass element converge as h² (as the pinned-pinned
/// tests above measure), because the bending elements are shear-dominated at these lengths
/// (Φ = 12EI/κGAl² = 58–920 in the vertical plane; the shape functions tend to linear ones)
/// and the torsion and axial interpolations are linear. ±0.3 separates order 2 from 1 and
/// from 4 (Euler–Bernoulli Hermite elements would give 4); measured p = 1.93–2.20
/// (docs/model.md). The Richardson extrapolation of docs/model.md and of the next test uses
/// this order. Rigid sleepers, 30 of them: the track of the study in docs/model.md.
#[test]
fn rail_receptance_converges_at_second_order_in_the_rail_mesh() {
    faer::set_global_parallelism(faer::Par::Seq);
    let freqs = [1000.0, 2000.0];
    let r: Vec<Vec<Vec<c64>>> = [8, 16, 32]
        .iter()
        .map(|&ne| {
            let model = rail_mesh_track(SleeperKind::Rigid, 30, ne);
            let r = rail_receptances(&model, &freqs);
            // The shared-LU solve must be the library's receptance.
            for (i, ri) in r.iter().enumerate() {
                let lib = receptance(&model, rail_load(i), &freqs[..1])
                    .unwrap()
                    .curve("rail")
                    .unwrap();
                let e = (lib[0] - ri[0]).norm() / lib[0].norm();
                assert!(
                    e < 1e-9,
                    "{}: shared-LU solve differs by {e:e}",
                    rail_load_name(i)
                );
            }
            r
        })
        .collect();
    // r[mesh][load][frequency]
    for (i, ((r8, r16), r32)) in r[0].iter().zip(&r[1]).zip(&r[2]).enumerate() {
        for (j, f) in freqs.iter().enumerate() {
            let p = ((r8[j] - r16[j]).norm() / (r16[j] - r32[j]).norm()).log2();
            let what = format!("{} at {f} Hz", rail_load_name(i));
            eprintln!("{what}: order {p:.2}");
            assert!((p - 2.0).abs() < 0.3, "{what}: order {p:.2}, expected 2");
        }
    }
}

/// The default rail mesh against the converged receptance, every sleeper model: the
/// default (n elements per bay) against the Richardson extrapolation of order 2 from n and
/// 2n (the reference of the issue), on a grid of 12 log-spaced frequencies from 1 Hz to
/// 500 Hz and 50 Hz steps from 550 Hz to 3 kHz, leaving out ±2 % of frequency around the
/// pinned-pinned peak of the load's direction (located on the rigid-sleeper track; the
/// beam and solid sleepers move it by < 0.3 %), where the error is a frequency shift,
/// checked instead on the rigid track (< 0.2 %).
///
/// What holds, and is asserted with the 2 %: vertically from 1 Hz to 2.4 kHz,
/// laterally from 1 Hz to 600 Hz. What does not (docs/model.md, "Rail mesh"; printed
/// here): the 2 % up to 3 kHz. Vertically the second-order pinned-pinned
/// anti-resonance at 2.89 kHz sits 0.46 % high with 16 elements (asserted < 0.6 %), and
/// next to an anti-resonance a small shift is a large relative error (25 % at 2.88 kHz);
/// laterally the error grows from 600 Hz (4 % near 680 Hz over the sleeper on a dense
/// grid, 5–6 % in 1–2 kHz, 13–21 % in 2–3 kHz), as the lateral bending waves
/// are shorter than the vertical ones at the same frequency (I_z ≈ I_y/6). Half the
/// default, 8 elements, is 4.3–4.7 % off vertically at 1.1 kHz, so this test fails for it.
/// A 20-sleeper track (the mesh differences are those of the 30-sleeper measurement).
#[test]
fn default_rail_mesh_is_within_two_percent_of_the_extrapolated_receptance() {
    faer::set_global_parallelism(faer::Par::Seq);
    let sleepers = 20;
    let n = TrackParams::default().layout.rail_elements_per_bay;
    // The default of a time case and of a receptance sweep to 2.4 kHz vertically or
    // 600 Hz laterally.
    assert_eq!(
        n,
        default_rail_elements_per_bay(&[2400.0], &[Direction::Vertical])
    );
    assert_eq!(
        n,
        default_rail_elements_per_bay(&[600.0], &[Direction::Lateral])
    );
    let base = params_with(sleepers);
    let l = base.layout.spacing;
    let mut freqs = frequency_range(1.0, 500.0, 12, true);
    freqs.extend((11..=60).map(|k| 50.0 * k as f64));
    // The pinned-pinned peaks (vertical, lateral), and the vertical second-order
    // anti-resonance, on the rigid track; they are where the simply supported span's
    // frequencies are (one bay, half a bay).
    let (rigid_n, rigid_2n) = (
        rail_mesh_track(SleeperKind::Rigid, sleepers, n),
        rail_mesh_track(SleeperKind::Rigid, sleepers, 2 * n),
    );
    let mut f_pp = [0.0; 2];
    for (d, (load, inertia)) in [(0, base.rail.i_vertical), (2, base.rail.i_lateral)]
        .into_iter()
        .enumerate()
    {
        let f_ss = timoshenko_ss_frequency(&base, l, inertia);
        let peak = |m| rail_extremum(m, load, (0.9 * f_ss, 1.1 * f_ss), true);
        let f_n = peak(&rigid_n);
        f_pp[d] = richardson(f_n, peak(&rigid_2n));
        let shift = f_n / f_pp[d] - 1.0;
        eprintln!(
            "{}: pinned-pinned peak {f_n:.1} Hz with {n}/bay, {:+.3} % from {:.1} Hz",
            rail_load_name(load),
            100.0 * shift,
            f_pp[d]
        );
        assert!(shift.abs() < 0.002, "pinned-pinned shift {shift}");
    }
    let f2 = timoshenko_ss_frequency(&base, l / 2.0, base.rail.i_vertical);
    let dip = |m| rail_extremum(m, 0, (0.97 * f2, 1.06 * f2), false);
    let d_n = dip(&rigid_n);
    let d_inf = richardson(d_n, dip(&rigid_2n));
    let shift = d_n / d_inf - 1.0;
    eprintln!(
        "vertical midspan: 2nd-order anti-resonance {d_n:.1} Hz, {:+.3} % from {d_inf:.1} Hz",
        100.0 * shift
    );
    assert!(
        shift.abs() < 0.006,
        "2nd-order anti-resonance shift {shift}"
    );
    for kind in SleeperKind::ALL {
        let (rn, r2n) = if kind == SleeperKind::Rigid {
            (
                rail_receptances(&rigid_n, &freqs),
                rail_receptances(&rigid_2n, &freqs),
            )
        } else {
            (
                rail_receptances(&rail_mesh_track(kind, sleepers, n), &freqs),
                rail_receptances(&rail_mesh_track(kind, sleepers, 2 * n), &freqs),
            )
        };
        for i in 0..RAIL_LOADS.len() {
            let (pp, top) = match RAIL_LOADS[i].0 {
                Direction::Vertical => (f_pp[0], 2400.0),
                Direction::Lateral => (f_pp[1], 600.0),
            };
            // Largest relative error up to `to`, and where.
            let worst = |to: f64| {
                (0..freqs.len())
                    .filter(|&j| freqs[j] <= to && (freqs[j] / pp - 1.0).abs() > 0.02)
                    .map(|j| {
                        let r_inf = richardson(rn[i][j], r2n[i][j]);
                        ((rn[i][j] - r_inf).norm() / r_inf.norm(), freqs[j])
                    })
                    .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
            };
            let (e, at) = worst(top);
            let (e3, at3) = worst(3000.0);
            // The first grid frequency above which the error exceeds 2 %.
            let first = (0..freqs.len())
                .filter(|&j| (freqs[j] / pp - 1.0).abs() > 0.02)
                .find(|&j| {
                    let r_inf = richardson(rn[i][j], r2n[i][j]);
                    (rn[i][j] - r_inf).norm() / r_inf.norm() > 0.02
                })
                .map_or(f64::NAN, |j| freqs[j]);
            let what = format!("{kind}, {}", rail_load_name(i));
            eprintln!(
                "{what}: {n}/bay within {:.2} % (at {at:.0} Hz) up to {top} Hz; first above 2 % at {first:.0} Hz; up to 3 kHz {:.2} % (at {at3:.0} Hz)",
                100.0 * e,
                100.0 * e3
            );
            assert!(e < 0.02, "{what}: {:.2} % at {at:.0} Hz", 100.0 * e);
        }
    }
}

/// The finer rail meshes a receptance sweep gets by default from its highest frequency
/// (`default_rail_elements_per_bay`: 32 to 2.5 kHz vertically and 2.3 kHz laterally, 64
/// to 3 kHz), each against the Richardson extrapolation of order 2 from it and twice it
/// (the order the test above measures; the reference of the issue), within the issue's
/// 2 % up to the frequency it is chosen for, every sleeper model, all four rail
/// receptances, on the grid of the test of the 16-element mesh (12 log-spaced
/// frequencies to 500 Hz, 50 Hz steps from 550 Hz to 3 kHz), leaving out ±2 % of frequency
/// around the pinned-pinned peak of the load's direction (located on the rigid track with
/// 32 elements, 0.02 % from its extrapolated frequency). 64 is the mesh that meets 2 % up
/// to 3 kHz: 32 is 4.3–7.7 % off in 2–3 kHz (docs/model.md), so the test fails if the rule
/// picks 32 for 3 kHz. A 12-sleeper track keeps the 128-element mesh small (the mesh
/// error is a local property of the rail; the test of the 16-element mesh uses 20).
#[test]
fn receptance_rail_mesh_default_is_within_two_percent_up_to_its_frequency() {
    faer::set_global_parallelism(faer::Par::Seq);
    let sleepers = 12;
    let base = params_with(sleepers);
    let l = base.layout.spacing;
    let both = [Direction::Vertical, Direction::Lateral];
    let n32 = default_rail_elements_per_bay(&[2500.0], &[Direction::Vertical]);
    assert_eq!(
        n32,
        default_rail_elements_per_bay(&[2300.0], &[Direction::Lateral])
    );
    let n64 = default_rail_elements_per_bay(&[3000.0], &both);
    assert_eq!(n64, 2 * n32, "the test computes n, 2n and 4n");
    let mut freqs = frequency_range(1.0, 500.0, 12, true);
    freqs.extend((11..=60).map(|k| 50.0 * k as f64));
    let rigid32 = rail_mesh_track(SleeperKind::Rigid, sleepers, n32);
    let f_pp: Vec<f64> = [(0, base.rail.i_vertical), (2, base.rail.i_lateral)]
        .into_iter()
        .map(|(load, inertia)| {
            let f_ss = timoshenko_ss_frequency(&base, l, inertia);
            rail_extremum(&rigid32, load, (0.9 * f_ss, 1.1 * f_ss), true)
        })
        .collect();
    for kind in SleeperKind::ALL {
        // r[k][load][frequency] with n32·2^k elements a bay.
        let r: Vec<Vec<Vec<c64>>> = (0..3)
            .map(|k| {
                let model = if k == 0 && kind == SleeperKind::Rigid {
                    rigid32.clone()
                } else {
                    rail_mesh_track(kind, sleepers, n32 << k)
                };
                rail_receptances(&model, &freqs)
            })
            .collect();
        for i in 0..RAIL_LOADS.len() {
            let (pp, top32) = match RAIL_LOADS[i].0 {
                Direction::Vertical => (f_pp[0], 2500.0),
                Direction::Lateral => (f_pp[1], 2300.0),
            };
            // Largest relative error of mesh k against Richardson from k and k + 1, up to
            // `to`, and where.
            let worst = |k: usize, to: f64| {
                (0..freqs.len())
                    .filter(|&j| freqs[j] <= to && (freqs[j] / pp - 1.0).abs() > 0.02)
                    .map(|j| {
                        let r_inf = richardson(r[k][i][j], r[k + 1][i][j]);
                        ((r[k][i][j] - r_inf).norm() / r_inf.norm(), freqs[j])
                    })
                    .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
            };
            let what = format!("{kind}, {}", rail_load_name(i));
            let (e32, at32) = worst(0, top32);
            let (e32_3k, at32_3k) = worst(0, 3000.0);
            let (e64, at64) = worst(1, 3000.0);
            eprintln!(
                "{what}: {n32}/bay within {:.2} % (at {at32:.0} Hz) up to {top32} Hz, {:.2} % (at {at32_3k:.0} Hz) up to 3 kHz; {n64}/bay within {:.2} % (at {at64:.0} Hz) up to 3 kHz",
                100.0 * e32,
                100.0 * e32_3k,
                100.0 * e64
            );
            assert!(
                e32 < 0.02,
                "{what}: {n32}/bay {:.2} % at {at32:.0} Hz",
                100.0 * e32
            );
            assert!(
                e64 < 0.02,
                "{what}: {n64}/bay {:.2} % at {at64:.0} Hz",
                100.0 * e64
            );
        }
    }
}
