//! Receptance (frequency response) of the track: solves
//! Z(ω)·X = F, Z(ω) = K + i·K_loss + iωC − ω²M, for unit harmonic point loads on the rails,
//! and reads the response at a few probes (rail, sleeper centroid, sleeper seat).
//!
//! Z is complex symmetric, not Hermitian, so Cholesky does not apply: a factorisation is a
//! sparse LU on `c64`. Its symbolic analysis (fill-reducing ordering, elimination
//! structure) depends only on the pattern, so it is done once per sweep. All load cases of
//! a sweep share the track: each factorisation serves every load vector at once (one
//! multi-column solve). Two methods ([`Method`], `receptance.method`):
//!
//! **Direct** ([`Method::Direct`]): one numeric LU per frequency, frequencies in parallel
//! on the rayon pool (faer sequential inside each worker). Exact to round-off; the
//! reference for checks.
//!
//! **Reduced** ([`Method::Reduced`], the default): model order reduction by multi-point
//! Galerkin projection with a certified error.
//! 1. *Expansion points.* At a frequency ω_j the sweep factorises Z_j = Z(ω_j) once and takes
//!    the Taylor moments of the solution x(ω_j + δ) = Σ δ^k x_k of each load vector b,
//!    Z_j x_0 = b, Z_j x_k = −(iC − 2ω_j M) x_{k−1} + M x_{k−2} (second-order Krylov
//!    sequence, 10 moments of each load and 2 of each probe vector, the dual problem's
//!    Z^T = Z), orthonormalised into a block U_j. The exact values at ω_j come with it.
//! 2. *Local reduced models.* A frequency between expansion points is solved in the span V
//!    of the blocks of the 2 (or, if that does not certify, 4) nearest points: the
//!    projected matrices V^T A V (A = K, M, C, K_loss; V^T rather than V^H keeps the
//!    reduced Z complex symmetric, so the Galerkin value is also the dual-corrected one)
//!    give a dense system of order ≤ ~100, solved by a dense LU per frequency.
//! 3. *The estimate.* With the residual r = b − Z V y of the load and the error e_d of the
//!    probe's dual solution, |ΔH| = |r^T e_d| ≤ ‖r‖_{K⁻¹}·‖e_d‖_K. ‖r‖_{K⁻¹} is computed
//!    from a fixed random sketch of K^{-1/2} (128 rows, one real Cholesky of K per sweep,
//!    applied to the projected blocks Ψ·A·V once per window) with a safety factor for the
//!    sketch's lower tail; ‖e_d‖_K is estimated by the change of the dual solution from a
//!    narrower window to the one used. The bound on |ΔH| becomes a bound on the relative
//!    error |ΔH|/|H| (plus 1e-10 for round-off).
//! 4. *Calibration.* Every expansion point added after the first round is a frequency
//!    where the reduced value had been estimated: the true error there is compared with
//!    the estimate, and if the true error exceeded half of its estimate, every estimate is
//!    scaled up accordingly and the certificates it no longer gives are withdrawn.
//!    [`SweepStats::worst_effectivity`] reports the worst ratio seen.
//! 5. *Adaptivity.* Points start evenly over the band (4); each round adds, in each gap
//!    between points that holds an uncertified frequency, the frequency of largest
//!    estimate (up to 8 a round, factorised in parallel), until every value meets
//!    [`SweepOptions::tolerance`] (default 1e-6 relative). Frequencies left in a gap with
//!    too few to be worth a point, or beyond the adaptivity limit, are solved directly:
//!    no value that failed its check is returned as a reduced one. [`Receptance::direct`]
//!    and [`Receptance::estimates`] say how each value was obtained (the `solver` and
//!    `error_estimate` columns of receptance.parquet).
//!
//! Load cases of different directions get separate bases (the vertical and lateral
//! responses of the symmetric track share hardly a mode; the load positions of one
//! direction share most). A sweep of few frequencies (≤ 8) is solved directly.

use crate::fem::dofmap::Side;
use crate::model::track::TrackModel;
use faer::c64;
use serde::{Deserialize, Serialize};
use std::fmt;

mod direct;
mod reduced;

#[doc(hidden)]
pub use reduced::{Grouping, Tuning, Uncertified};

/// Direction of the load and of the reported response.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// z (downwards).
    Vertical,
    /// y (to the right).
    Lateral,
}

impl Direction {
    /// DOF direction index (u_z = 2, u_y = 1).
    pub fn dof(self) -> usize {
        match self {
            Direction::Vertical => 2,
            Direction::Lateral => 1,
        }
    }
    /// Lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Vertical => "vertical",
            Direction::Lateral => "lateral",
        }
    }
}

impl fmt::Display for Direction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Where along the track the load acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Position {
    /// Mid-span of the bay after the middle sleeper.
    Midspan,
    /// Over the middle sleeper.
    Sleeper,
}

impl Position {
    /// Lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            Position::Midspan => "midspan",
            Position::Sleeper => "sleeper",
        }
    }
}

/// Which rails carry a unit load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Rails {
    /// Unit loads on both rails at the same x, in the same direction (the paper's case).
    Both,
    /// The left rail only.
    Left,
    /// The right rail only.
    Right,
}

impl Rails {
    /// Lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            Rails::Both => "both",
            Rails::Left => "left",
            Rails::Right => "right",
        }
    }
}

/// A response point of a receptance: the rail at the load (driving point), the loaded
/// sleeper's centroid, or the top of that sleeper under the loaded rail's seat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Point {
    /// The rail node under the load (driving point).
    Rail,
    /// The centroid of the sleeper at or next to the load.
    SleeperCentroid,
    /// The top of that sleeper under the (first) loaded rail.
    SleeperSeat,
}

impl Point {
    /// Every point, in the order of [`Receptance::probes`].
    pub const ALL: [Point; 3] = [Point::Rail, Point::SleeperCentroid, Point::SleeperSeat];

    /// The name in tables and manifests.
    pub fn name(self) -> &'static str {
        match self {
            Point::Rail => "rail",
            Point::SleeperCentroid => "sleeper_centroid",
            Point::SleeperSeat => "sleeper_seat",
        }
    }
}

/// One receptance computation: load direction, position and rails.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct LoadCase {
    /// Direction of load and response.
    pub direction: Direction,
    /// Mid-span or over a sleeper.
    pub position: Position,
    /// Loaded rails.
    pub rails: Rails,
}

/// A response point: a named combination of global DOFs.
#[derive(Debug, Clone)]
pub struct Probe {
    /// `rail`, `sleeper_centroid` or `sleeper_seat`.
    pub name: &'static str,
    /// Response = Σ c·X[dof].
    pub coeffs: Vec<(usize, f64)>,
}

/// The rail mesh (elements per sleeper bay) a receptance sweep gets when it does not set
/// `layout.rail_elements_per_bay`: the smallest of 16, 32 and 64 whose rail receptance is
/// within 2 % of the converged one up to the sweep's highest frequency in every direction
/// it asks for, by the measured convergence tables of docs/model.md ("Rail mesh"; all
/// three sleeper models, mid-span and over the sleeper, ±2 % of frequency around the
/// pinned-pinned peak left out, the reference the Richardson extrapolation from n and 2n):
///
/// | mesh | vertical within 2 % up to | lateral within 2 % up to |
/// |---|---|---|
/// | 16 | 2.4 kHz | 600 Hz |
/// | 32 | 2.5 kHz | 2.3 kHz |
/// | 64 | 3 kHz (0.6–1.4 %) | 3 kHz (1.2–1.4 %) |
///
/// The limits are the measured ones rounded down (16: vertical 2.45–2.7 kHz by model and
/// position, lateral 654 Hz over the sleeper; 32: laterally 2.36 kHz, vertically 2.7 kHz
/// with rigid and beam sleepers but only 2.5 kHz with solid ones, whose own modes near
/// 2.5 kHz make it 2.1 % off at 2.55 kHz over the sleeper). Above 3 kHz nothing was
/// measured and 64 is kept (the error grows about as f², and falls as h²). Time cases
/// follow their excitation instead
/// ([`crate::solve::time::options::default_rail_elements_per_bay`]).
/// The tests `receptance_rail_mesh_default_is_within_two_percent_up_to_its_frequency`
/// (tests/track_verification.rs) check every row of the table.
pub fn default_rail_elements_per_bay(frequencies: &[f64], directions: &[Direction]) -> usize {
    let f_max = frequencies
        .iter()
        .copied()
        .filter(|f| f.is_finite())
        .fold(0.0_f64, f64::max);
    directions
        .iter()
        .map(|d| {
            let (to16, to32) = match d {
                Direction::Vertical => (RAIL_MESH_16_VERTICAL, RAIL_MESH_32_VERTICAL),
                Direction::Lateral => (RAIL_MESH_16_LATERAL, RAIL_MESH_32_LATERAL),
            };
            if f_max <= to16 {
                16
            } else if f_max <= to32 {
                32
            } else {
                64
            }
        })
        .max()
        .unwrap_or(16)
}

/// Highest frequency (Hz) up to which 16 rail elements a bay keep the vertical rail
/// receptance within 2 % (see [`default_rail_elements_per_bay`]).
pub const RAIL_MESH_16_VERTICAL: f64 = 2400.0;
/// The same, lateral.
pub const RAIL_MESH_16_LATERAL: f64 = 600.0;
/// The same for 32 elements a bay, vertical.
pub const RAIL_MESH_32_VERTICAL: f64 = 2500.0;
/// The same for 32 elements a bay, lateral.
pub const RAIL_MESH_32_LATERAL: f64 = 2300.0;

/// Receptance curves at the probes.
#[derive(Debug, Clone)]
pub struct Receptance {
    /// The load case.
    pub load: LoadCase,
    /// Frequencies, Hz.
    pub frequencies: Vec<f64>,
    /// Probe names, in the order of `values`' inner vectors.
    pub probes: Vec<&'static str>,
    /// `values[f][p]`: complex receptance (m/N) at frequency f and probe p.
    pub values: Vec<Vec<c64>>,
    /// `estimates[f][p]`: the estimated bound on the relative error |ΔH|/|H| of
    /// `values[f][p]` (–); 0 where the value comes from a sparse factorisation at that
    /// frequency (see [`Self::direct`]).
    pub estimates: Vec<Vec<f64>>,
    /// `direct[f]`: whether the values at frequency f come from a sparse factorisation of
    /// the dynamic stiffness at f (the direct method; with the reduced method an expansion
    /// point, or a frequency the reduced model could not certify), rather than from the
    /// reduced model.
    pub direct: Vec<bool>,
}

impl Receptance {
    /// The same curves at `points` only (the others dropped; the order of `probes` kept).
    pub fn at_points(mut self, points: &[Point]) -> Self {
        let keep: Vec<bool> = self
            .probes
            .iter()
            .map(|p| points.iter().any(|q| q.name() == *p))
            .collect();
        fn pick<T>(v: Vec<T>, keep: &[bool]) -> Vec<T> {
            v.into_iter()
                .zip(keep)
                .filter_map(|(x, &k)| k.then_some(x))
                .collect()
        }
        self.values = self.values.into_iter().map(|v| pick(v, &keep)).collect();
        self.estimates = self.estimates.into_iter().map(|v| pick(v, &keep)).collect();
        self.probes = pick(self.probes, &keep);
        self
    }

    /// The curve of probe `name`.
    pub fn curve(&self, name: &str) -> Option<Vec<c64>> {
        let p = self.probes.iter().position(|&n| n == name)?;
        Some(self.values.iter().map(|v| v[p]).collect())
    }

    /// The largest error estimate of all values (0 for a direct sweep).
    pub fn max_estimate(&self) -> f64 {
        self.estimates
            .iter()
            .flatten()
            .fold(0.0, |m: f64, &e| m.max(e))
    }
}

/// Errors of the receptance solver.
#[derive(Debug, thiserror::Error)]
pub enum ReceptanceError {
    /// The dynamic stiffness could not be factorised.
    #[error("dynamic stiffness is singular at {frequency_hz} Hz ({reason})")]
    Singular {
        /// Frequency, Hz.
        frequency_hz: f64,
        /// faer's reason.
        reason: String,
    },
    /// Symbolic analysis failed.
    #[error("symbolic LU analysis failed: {0}")]
    Symbolic(String),
    /// A frequency is not a finite number ≥ 0.
    #[error("frequency {0} Hz is not a finite number ≥ 0")]
    BadFrequency(f64),
    /// The tolerance is not a number in (0, 1).
    #[error("tolerance {0} is not a number > 0 and < 1")]
    BadTolerance(f64),
    /// No load case was given.
    #[error("no load case to solve")]
    NoLoad,
}

/// How a sweep is solved (`receptance.method`, `ballast receptance --method`).
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Model order reduction: a few sparse factorisations at expansion frequencies build a
    /// small basis, every requested frequency is solved in it, and each value carries a
    /// certified error estimate below the tolerance (or is solved directly). The default.
    #[default]
    Reduced,
    /// One sparse complex LU per frequency: exact to round-off, for checks and references.
    Direct,
}

impl Method {
    /// Lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Reduced => "reduced",
            Method::Direct => "direct",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Default relative tolerance of the reduced method on every receptance value.
pub const DEFAULT_TOLERANCE: f64 = 1e-6;

/// Solver settings of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepOptions {
    /// Direct or reduced.
    pub method: Method,
    /// Reduced method: the bound on the relative error |ΔH|/|H| that every value must
    /// meet (–), in (0, 1). Ignored by the direct method.
    pub tolerance: f64,
}

impl Default for SweepOptions {
    fn default() -> Self {
        Self {
            method: Method::Reduced,
            tolerance: DEFAULT_TOLERANCE,
        }
    }
}

impl SweepOptions {
    /// The direct method.
    pub fn direct() -> Self {
        Self {
            method: Method::Direct,
            ..Self::default()
        }
    }
}

/// What a sweep did (for logs, benchmarks and tests).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SweepStats {
    /// The method used.
    pub method: Method,
    /// Sparse numeric factorisations of the dynamic stiffness (for the direct method one
    /// per frequency, whatever the number of load cases; for the reduced method one per
    /// expansion point plus one per frequency solved directly).
    pub factorisations: usize,
    /// Reduced method: the expansion frequencies, Hz, in the order they were added.
    pub expansion_points_hz: Vec<f64>,
    /// Reduced method: the largest dimension of a reduced model (a window of expansion
    /// points' blocks, for one load case or all of them).
    pub basis_size: usize,
    /// Reduced method: the number of basis vectors computed (the moment blocks of all
    /// expansion points, all load cases).
    pub vectors: usize,
    /// Reduced method: rounds of the adaptive greedy (each factorises a batch of points).
    pub rounds: usize,
    /// Reduced method: frequencies (Hz) whose reduced values could not be certified
    /// within the tolerance by the adaptivity limit and were solved directly instead.
    pub fallback_hz: Vec<f64>,
    /// The largest error estimate of a returned value (0 for the direct method).
    pub max_estimate: f64,
    /// Reduced method, a check of the estimate made at every expansion point that was
    /// added after the first round: the largest ratio (true relative error of the reduced
    /// model before the point was added) / (its estimate) over all probes. Below 1 the
    /// estimate bounded the true error at every point where it could be checked.
    pub worst_effectivity: f64,
}

/// The result of [`sweep`]: one receptance per load case, and statistics.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// In the order of the load cases given.
    pub receptances: Vec<Receptance>,
    /// What the solver did.
    pub stats: SweepStats,
}

/// The probes and the load vector of a load case.
pub fn probes_and_load(model: &TrackModel, load: LoadCase) -> (Vec<Probe>, Vec<f64>) {
    let i = model.middle_sleeper();
    let node = match load.position {
        Position::Midspan => model.rail_node_midspan(i),
        Position::Sleeper => model.rail_node_over_sleeper(i),
    };
    let d = load.direction.dof();
    let mut f = vec![0.0; model.ndof()];
    let sides: &[Side] = match load.rails {
        Rails::Both => &Side::BOTH,
        Rails::Left => &[Side::Left],
        Rails::Right => &[Side::Right],
    };
    for &s in sides {
        f[model.rail_dof(s, node, d)] = 1.0;
    }
    // Report the rail and the sleeper seat on the (first) loaded side.
    let side = sides[0];
    let centroid = model.sleeper_point(i, [0.0, 0.0, 0.0]);
    let top = -model.params.sleeper.height / 2.0;
    let seat = model.sleeper_point(i, [0.0, model.seat_y(side), top]);
    let probes = vec![
        Probe {
            name: "rail",
            coeffs: vec![(model.rail_dof(side, node, d), 1.0)],
        },
        Probe {
            name: "sleeper_centroid",
            coeffs: centroid[d].clone(),
        },
        Probe {
            name: "sleeper_seat",
            coeffs: seat[d].clone(),
        },
    ];
    (probes, f)
}

/// A sparse real vector: (DOF, value) pairs, sorted by DOF, no repeats.
pub(crate) type SparseVec = Vec<(usize, f64)>;

fn sparse(coeffs: &[(usize, f64)]) -> SparseVec {
    let mut v = coeffs.to_vec();
    v.sort_by_key(|&(i, _)| i);
    let mut out: SparseVec = Vec::with_capacity(v.len());
    for (i, c) in v {
        match out.last_mut() {
            Some((j, d)) if *j == i => *d += c,
            _ => out.push((i, c)),
        }
    }
    out.retain(|&(_, c)| c != 0.0);
    out
}

/// The distinct vectors of several load cases on one track: each load vector and each
/// probe vector once (a probe shared by two load cases, or a probe equal to a load, is
/// one vector), so that each is solved for once.
#[derive(Debug, Clone)]
pub(crate) struct Inputs {
    /// The distinct vectors.
    pub vectors: Vec<SparseVec>,
    /// Per load case: the index of its load vector.
    pub load: Vec<usize>,
    /// Per load case: the index of each probe's vector.
    pub probes: Vec<Vec<usize>>,
    /// Per load case: the probe names.
    pub names: Vec<Vec<&'static str>>,
    /// Per load case: its direction.
    pub direction: Vec<Direction>,
}

impl Inputs {
    fn new(model: &TrackModel, loads: &[LoadCase]) -> Self {
        let mut vectors: Vec<SparseVec> = Vec::new();
        let mut index = |v: SparseVec| -> usize {
            if let Some(i) = vectors.iter().position(|w| *w == v) {
                i
            } else {
                vectors.push(v);
                vectors.len() - 1
            }
        };
        let (mut load, mut probes, mut names) = (Vec::new(), Vec::new(), Vec::new());
        for &l in loads {
            let (ps, f) = probes_and_load(model, l);
            let f: Vec<(usize, f64)> = f
                .iter()
                .enumerate()
                .filter(|&(_, &v)| v != 0.0)
                .map(|(i, &v)| (i, v))
                .collect();
            load.push(index(sparse(&f)));
            probes.push(ps.iter().map(|p| index(sparse(&p.coeffs))).collect());
            names.push(ps.iter().map(|p| p.name).collect());
        }
        Self {
            vectors,
            load,
            probes,
            names,
            direction: loads.iter().map(|l| l.direction).collect(),
        }
    }

    /// The distinct load vectors (indices into `vectors`), in first-use order.
    pub fn load_vectors(&self) -> Vec<usize> {
        let mut out: Vec<usize> = Vec::new();
        for &l in &self.load {
            if !out.contains(&l) {
                out.push(l);
            }
        }
        out
    }
}

/// Values at every (load case, probe) of one frequency, with their estimates.
#[derive(Debug, Clone)]
pub(crate) struct Solved {
    /// `values[case][probe]`.
    pub values: Vec<Vec<c64>>,
    /// `estimates[case][probe]` (relative; 0 for a direct solve).
    pub estimates: Vec<Vec<f64>>,
    /// From a sparse factorisation at this frequency.
    pub direct: bool,
}

/// Computes the receptances of `model` for several load cases at once at `frequencies`
/// (Hz), in parallel on the current rayon pool. All load cases share the track, so the
/// direct method factorises each frequency once for all of them (one multi-column solve),
/// and the reduced method builds one basis for all of them (see the module docs).
pub fn sweep(
    model: &TrackModel,
    loads: &[LoadCase],
    frequencies: &[f64],
    opts: &SweepOptions,
) -> Result<Sweep, ReceptanceError> {
    if let Some(&f) = frequencies.iter().find(|f| !(f.is_finite() && **f >= 0.0)) {
        return Err(ReceptanceError::BadFrequency(f));
    }
    if loads.is_empty() {
        return Err(ReceptanceError::NoLoad);
    }
    let inputs = Inputs::new(model, loads);
    let (solved, stats) = match opts.method {
        Method::Direct => direct::sweep(&model.matrices, &inputs, frequencies)?,
        Method::Reduced => {
            let t = opts.tolerance;
            if !(t.is_finite() && t > 0.0 && t < 1.0) {
                return Err(ReceptanceError::BadTolerance(t));
            }
            reduced::sweep(&model.matrices, &inputs, frequencies, t)?
        }
    };
    Ok(assemble(loads, &inputs, frequencies, solved, stats))
}

/// [`sweep`] by the reduced method with explicit settings (for measurements).
#[doc(hidden)]
pub fn sweep_tuned(
    model: &TrackModel,
    loads: &[LoadCase],
    frequencies: &[f64],
    tolerance: f64,
    tuning: &Tuning,
) -> Result<Sweep, ReceptanceError> {
    let inputs = Inputs::new(model, loads);
    let (solved, stats) =
        reduced::sweep_tuned(&model.matrices, &inputs, frequencies, tolerance, tuning)?;
    Ok(assemble(loads, &inputs, frequencies, solved, stats))
}

fn assemble(
    loads: &[LoadCase],
    inputs: &Inputs,
    frequencies: &[f64],
    solved: Vec<Solved>,
    stats: SweepStats,
) -> Sweep {
    let receptances = loads
        .iter()
        .enumerate()
        .map(|(c, &load)| Receptance {
            load,
            frequencies: frequencies.to_vec(),
            probes: inputs.names[c].clone(),
            values: solved.iter().map(|s| s.values[c].clone()).collect(),
            estimates: solved.iter().map(|s| s.estimates[c].clone()).collect(),
            direct: solved.iter().map(|s| s.direct).collect(),
        })
        .collect();
    Sweep { receptances, stats }
}

/// Computes the receptance of `model` for `load` at `frequencies` (Hz) by the direct
/// method (one factorisation per frequency), in parallel over frequencies on the current
/// rayon pool: the reference the reduced method is checked against.
pub fn receptance(
    model: &TrackModel,
    load: LoadCase,
    frequencies: &[f64],
) -> Result<Receptance, ReceptanceError> {
    let mut s = sweep(model, &[load], frequencies, &SweepOptions::direct())?;
    Ok(s.receptances.remove(0))
}

/// Frequencies from `start` to `stop` (Hz, inclusive), `count` of them, linearly or
/// logarithmically spaced.
pub fn frequency_range(start: f64, stop: f64, count: usize, log: bool) -> Vec<f64> {
    if count == 1 {
        return vec![start];
    }
    (0..count)
        .map(|i| {
            let t = i as f64 / (count - 1) as f64;
            if i + 1 == count {
                stop
            } else if log {
                (start.ln() + t * (stop.ln() - start.ln())).exp()
            } else {
                start + t * (stop - start)
            }
        })
        .collect()
}

#[cfg(test)]
mod tests;
