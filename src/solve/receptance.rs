//! Receptance (frequency response) of the track: solves
//! [K + i·K_loss − Ω²M + iΩC] X = F for unit harmonic point loads on the rails.
//!
//! The dynamic stiffness is complex symmetric, not Hermitian, so Cholesky does not apply:
//! each frequency is a sparse LU on `c64`. The LU's symbolic analysis (fill-reducing
//! ordering, elimination structure) depends only on the pattern, so it is done once per
//! sweep and shared by all frequencies, which run in parallel with rayon (faer itself
//! runs sequentially inside each worker).

use crate::fem::dofmap::Side;
use crate::model::track::TrackModel;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::SparseColMat;
use faer::sparse::linalg::lu::{NumericLu, factorize_symbolic_lu};
use faer::{Conj, Par, c64};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt;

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
}

impl Receptance {
    /// The same curves at `points` only (the others dropped; the order of `probes` kept).
    pub fn at_points(mut self, points: &[Point]) -> Self {
        let keep: Vec<bool> = self
            .probes
            .iter()
            .map(|p| points.iter().any(|q| q.name() == *p))
            .collect();
        let pick = |v: Vec<c64>| -> Vec<c64> {
            v.into_iter()
                .zip(&keep)
                .filter_map(|(x, &k)| k.then_some(x))
                .collect()
        };
        self.values = self.values.into_iter().map(pick).collect();
        self.probes = self
            .probes
            .iter()
            .zip(&keep)
            .filter_map(|(p, &k)| k.then_some(*p))
            .collect();
        self
    }

    /// The curve of probe `name`.
    pub fn curve(&self, name: &str) -> Option<Vec<c64>> {
        let p = self.probes.iter().position(|&n| n == name)?;
        Some(self.values.iter().map(|v| v[p]).collect())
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

/// Computes the receptance of `model` for `load` at `frequencies` (Hz), in parallel over
/// frequencies on the current rayon pool.
pub fn receptance(
    model: &TrackModel,
    load: LoadCase,
    frequencies: &[f64],
) -> Result<Receptance, ReceptanceError> {
    if let Some(&f) = frequencies.iter().find(|f| !(f.is_finite() && **f >= 0.0)) {
        return Err(ReceptanceError::BadFrequency(f));
    }
    let (probes, force) = probes_and_load(model, load);
    let sys = &model.matrices;
    let symbolic = factorize_symbolic_lu(sys.symbolic.as_ref(), Default::default())
        .map_err(|e| ReceptanceError::Symbolic(format!("{e:?}")))?;
    let scratch = StackReq::or(
        symbolic.factorize_numeric_lu_scratch::<c64>(Par::Seq, Default::default()),
        symbolic.solve_in_place_scratch::<c64>(1, Par::Seq),
    );
    let n = sys.n();
    let zero = c64::new(0.0, 0.0);
    // One workspace per rayon worker, reused for all its frequencies: the matrix values,
    // the numeric factor's storage, the scratch memory and the right-hand side.
    let workspace = || {
        (
            SparseColMat::new(sys.symbolic.clone(), vec![zero; sys.k.len()]),
            NumericLu::<usize, c64>::new(),
            MemBuffer::new(scratch),
            faer::Mat::<c64>::zeros(n, 1),
        )
    };
    let values: Result<Vec<Vec<c64>>, ReceptanceError> = frequencies
        .par_iter()
        .map_init(workspace, |(d, numeric, buf, x), &f| {
            let w = 2.0 * std::f64::consts::PI * f;
            for (p, v) in d.val_mut().iter_mut().enumerate() {
                *v = c64::new(sys.k[p] - w * w * sys.m[p], sys.k_loss[p] + w * sys.c[p]);
            }
            let lu = symbolic
                .factorize_numeric_lu(
                    numeric,
                    d.as_ref(),
                    Par::Seq,
                    MemStack::new(buf),
                    Default::default(),
                )
                .map_err(|e| ReceptanceError::Singular {
                    frequency_hz: f,
                    reason: format!("{e:?}"),
                })?;
            for (i, &fi) in force.iter().enumerate() {
                x[(i, 0)] = c64::new(fi, 0.0);
            }
            lu.solve_in_place_with_conj(Conj::No, x.as_mut(), Par::Seq, MemStack::new(buf));
            Ok(probes
                .iter()
                .map(|p| {
                    p.coeffs
                        .iter()
                        .fold(zero, |acc, &(i, c)| acc + x[(i, 0)] * c)
                })
                .collect())
        })
        .collect();
    Ok(Receptance {
        load,
        frequencies: frequencies.to_vec(),
        probes: probes.iter().map(|p| p.name).collect(),
        values: values?,
    })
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
