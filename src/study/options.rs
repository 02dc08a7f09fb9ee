//! Solver options of a case: the `receptance.*` paths of a manifest ([`ReceptanceOptions`],
//! receptance studies); the `time.*` paths are the time solver's own [`TimeOptions`]
//! (`crate::solve::time::options`), re-exported here.

use super::grid::{Spacing, spaced};
use crate::model::params::InvalidParam;
use crate::solve::receptance::{
    DEFAULT_TOLERANCE, Direction, LoadCase, Method, Point, Position, Rails, SweepOptions,
};
use serde::{Deserialize, Serialize};

pub(crate) use crate::solve::time::options::parse_irregularity;
pub use crate::solve::time::options::{
    LogGroup, MAX_TIME_STEP, SMOOTH, Scheme, TimeOptions, TrackMode,
};

/// Most frequencies one case may sweep.
pub const MAX_FREQUENCIES: usize = 100_000;

/// What a receptance case computes: one frequency sweep per direction × position, with unit
/// loads on `rails`, reported at `points`, solved by `method` within `tolerance`. Paths
/// `receptance.frequencies`, `receptance.directions`, `receptance.positions`,
/// `receptance.rails`, `receptance.points`, `receptance.method`, `receptance.tolerance`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReceptanceOptions {
    /// Frequencies, Hz, strictly increasing, each finite and > 0. Default: 300 values from
    /// 1 to 3000 Hz, log-spaced (endpoints exact). In a manifest a list of Hz, or a range
    /// `{ start, stop, count, spacing = "log" }` / `{ start, stop, step }`.
    pub frequencies: Vec<f64>,
    /// Load and response directions, each once. Default `["vertical"]`. A single string
    /// stands for a list of one.
    pub directions: Vec<Direction>,
    /// Load positions, each once. Default `["midspan"]`. A single string stands for a list
    /// of one.
    pub positions: Vec<Position>,
    /// Loaded rails. Default `both` (the paper's case).
    pub rails: Rails,
    /// Response points reported (the rows of `receptance.parquet`), each once: `rail`
    /// (driving point), `sleeper_centroid`, `sleeper_seat`. Default all three. Computing
    /// costs the same whatever is chosen (one solve gives every DOF); fewer points make
    /// smaller tables. A single string stands for a list of one. Left out of the case id
    /// while at its default, so that the ids of existing cases did not change.
    #[serde(skip_serializing_if = "points_omitted_from_case_id")]
    pub points: Vec<Point>,
    /// How the sweeps are solved: `reduced` (the default; model order reduction with a
    /// certified error estimate, see [`crate::solve::receptance`]) or `direct` (one sparse
    /// factorisation per frequency, exact to round-off; for checks). All sweeps of a case
    /// share the track: either method factorises each frequency (or expansion point) once
    /// for all of them. Left out of the case id when `direct`, so that results stored
    /// before the reduced method existed (all direct) keep their ids; `reduced` cases get
    /// ids of their own, since their values differ from the direct ones (by less than
    /// `tolerance`).
    #[serde(skip_serializing_if = "method_omitted_from_case_id")]
    pub method: Method,
    /// Reduced method: the bound on the relative error |ΔH|/|H| of every receptance value
    /// (–), > 0 and < 1. Default 1e-6. A value whose estimate does not meet it is solved
    /// directly. Ignored by the direct method (and then not part of the case id); left out
    /// of the id at its default.
    #[serde(skip_serializing_if = "tolerance_omitted_from_case_id")]
    pub tolerance: f64,
}

/// `skip_serializing_if` of [`ReceptanceOptions::method`]: see
/// [`crate::model::params::serialize_for_case_id`].
fn method_omitted_from_case_id(method: &Method) -> bool {
    crate::model::params::omit_from_case_id(method, &Method::Direct)
}

/// `skip_serializing_if` of [`ReceptanceOptions::tolerance`] (the case id normalises it to
/// the default for the direct method, see [`super::id`]).
fn tolerance_omitted_from_case_id(tolerance: &f64) -> bool {
    crate::model::params::omit_from_case_id(tolerance, &DEFAULT_TOLERANCE)
}

/// `skip_serializing_if` of [`ReceptanceOptions::points`]: see
/// [`crate::model::params::serialize_for_case_id`].
fn points_omitted_from_case_id(points: &Vec<Point>) -> bool {
    crate::model::params::omit_from_case_id(points, &Point::ALL.to_vec())
}

impl Default for ReceptanceOptions {
    fn default() -> Self {
        Self {
            frequencies: spaced(1.0, 3000.0, 300, Spacing::Log),
            directions: vec![Direction::Vertical],
            positions: vec![Position::Midspan],
            rails: Rails::Both,
            points: Point::ALL.to_vec(),
            method: Method::Reduced,
            tolerance: DEFAULT_TOLERANCE,
        }
    }
}

impl ReceptanceOptions {
    /// The sweeps to run: every direction × position (directions outer), in the given order.
    pub fn load_cases(&self) -> Vec<LoadCase> {
        self.directions
            .iter()
            .flat_map(|&direction| {
                self.positions.iter().map(move |&position| LoadCase {
                    direction,
                    position,
                    rails: self.rails,
                })
            })
            .collect()
    }

    /// The rail mesh of a case that does not set `layout.rail_elements_per_bay`: from the
    /// highest frequency and the directions asked for
    /// ([`crate::solve::receptance::default_rail_elements_per_bay`]).
    pub fn default_rail_elements_per_bay(&self) -> usize {
        crate::solve::receptance::default_rail_elements_per_bay(&self.frequencies, &self.directions)
    }

    /// The solver settings of the sweeps.
    pub fn sweep_options(&self) -> SweepOptions {
        SweepOptions {
            method: self.method,
            tolerance: self.tolerance,
        }
    }

    /// Checks the options; returns all problems found, in the form
    /// [`TrackParams::validate`](crate::model::params::TrackParams::validate) uses.
    pub fn validate(&self) -> Result<(), Vec<InvalidParam>> {
        let mut errs = Vec::new();
        let f = &self.frequencies;
        let mut push = |path: &str, value: String, expected: &str| {
            errs.push(InvalidParam {
                path: path.into(),
                value,
                expected: expected.into(),
            })
        };
        if f.is_empty() {
            push(
                "receptance.frequencies",
                "[]".into(),
                "give at least one frequency",
            );
        } else if f.len() > MAX_FREQUENCIES {
            push(
                "receptance.frequencies",
                format!("{} values", f.len()),
                &format!("at most {MAX_FREQUENCIES} frequencies per case"),
            );
        } else if let Some(bad) = f.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
            push(
                "receptance.frequencies",
                format!("[… {bad} …]"),
                "every frequency must be a finite number > 0 (Hz)",
            );
        } else if let Some(w) = f.windows(2).find(|w| w[1] <= w[0]) {
            push(
                "receptance.frequencies",
                format!("[… {}, {} …]", w[0], w[1]),
                "frequencies must be strictly increasing (sorted, no repeats)",
            );
        }
        for (path, names) in [
            (
                "receptance.directions",
                self.directions.iter().map(|d| d.name()).collect::<Vec<_>>(),
            ),
            (
                "receptance.positions",
                self.positions.iter().map(|p| p.name()).collect(),
            ),
            (
                "receptance.points",
                self.points.iter().map(|p| p.name()).collect(),
            ),
        ] {
            let shown = format!("{names:?}");
            if names.is_empty() {
                push(path, shown, "give at least one");
            } else if names
                .iter()
                .enumerate()
                .any(|(i, n)| names[..i].contains(n))
            {
                push(path, shown, "each may appear only once");
            }
        }
        let t = self.tolerance;
        if !(t.is_finite() && t > 0.0 && t < 1.0) {
            push(
                "receptance.tolerance",
                format!("{t}"),
                "must be a number > 0 and < 1 (the relative error bound, e.g. 1e-6)",
            );
        }
        if errs.is_empty() { Ok(()) } else { Err(errs) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_with_exact_endpoints() {
        let o = ReceptanceOptions::default();
        o.validate().unwrap();
        assert_eq!(o.frequencies.len(), 300);
        assert_eq!(o.frequencies[0], 1.0);
        assert_eq!(o.frequencies[299], 3000.0);
        assert_eq!(o.load_cases().len(), 1);
    }

    #[test]
    fn validation_finds_unsorted_and_duplicate_entries() {
        let o = ReceptanceOptions {
            frequencies: vec![10.0, 5.0],
            directions: vec![Direction::Vertical, Direction::Vertical],
            positions: vec![],
            rails: Rails::Both,
            points: vec![Point::Rail, Point::Rail],
            method: Method::Reduced,
            tolerance: 0.0,
        };
        let errs = o.validate().unwrap_err();
        let paths: Vec<_> = errs.iter().map(|e| e.path.as_str()).collect();
        assert_eq!(
            paths,
            [
                "receptance.frequencies",
                "receptance.directions",
                "receptance.positions",
                "receptance.points",
                "receptance.tolerance"
            ]
        );
        for bad in [1.0, f64::NAN, -1e-6] {
            let o = ReceptanceOptions {
                tolerance: bad,
                ..ReceptanceOptions::default()
            };
            assert_eq!(o.validate().unwrap_err()[0].path, "receptance.tolerance");
        }
    }
}
