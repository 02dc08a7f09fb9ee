//! The options of a time-domain run ([`TimeOptions`], the `time.*` paths of a study
//! manifest): speed, step and scheme, the track the vehicle runs on (a travelling window or
//! a finite track), how far it runs, the irregularity, the post-processing and the log.
//!
//! They live with the solver that reads them; the study module validates manifests into
//! them (the dependency points from `study` to the solver, never back).

use crate::model::irregularity::spec::{ACCEPTED, IrregularitySpec, SpecError};
use crate::model::params::InvalidParam;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Time integration scheme of a time-domain case (`time.scheme`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scheme {
    /// Houbolt's implicit four-point backward-difference scheme, the paper's eqs. (13)–(14).
    Houbolt,
    /// Newmark's average-acceleration scheme (β = 1/4, γ = 1/2), for comparison.
    Newmark,
}

impl Scheme {
    /// The name used in manifests.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Houbolt => "houbolt",
            Scheme::Newmark => "newmark",
        }
    }
}

/// A group of signals of the MCAP log of a time-domain case (`time.log_groups`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LogGroup {
    /// Rail displacements, velocities and accelerations.
    Rail,
    /// Sleeper motions.
    Sleeper,
    /// Wheelset motions and wheel–rail contact forces.
    Wheel,
    /// Car-body (and bogie) motions.
    CarBody,
}

impl LogGroup {
    /// Every group, in log order.
    pub const ALL: [LogGroup; 4] = [
        LogGroup::Rail,
        LogGroup::Sleeper,
        LogGroup::Wheel,
        LogGroup::CarBody,
    ];

    /// The name used in manifests.
    pub fn name(self) -> &'static str {
        match self {
            LogGroup::Rail => "rail",
            LogGroup::Sleeper => "sleeper",
            LogGroup::Wheel => "wheel",
            LogGroup::CarBody => "car_body",
        }
    }
}

/// The track a time-domain case runs on (`time.track`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackMode {
    /// A window of `time.window` sleepers centred on the vehicle that travels with it: each
    /// time the vehicle has advanced one sleeper bay, the track state moves back by one bay
    /// (the bay at the rear is dropped, a bay at rest enters at the front), so the run can
    /// be as long as `time.distance` at a cost per step independent of it. The default.
    Window,
    /// The whole run on one finite track of `layout.sleepers` sleepers (the behaviour
    /// before the window): the rear wheelset starts `time.margin` from the track start, the
    /// run ends at most when the front wheelset is `time.margin` from its end. The
    /// reference for the window (its tests compare the two).
    Finite,
}

impl TrackMode {
    /// The name used in manifests.
    pub fn name(self) -> &'static str {
        match self {
            TrackMode::Window => "window",
            TrackMode::Finite => "finite",
        }
    }
}

/// Default sleepers of the travelling window (`time.window`): see [`TimeOptions::window`].
pub const DEFAULT_WINDOW: usize = 80;

/// Fewest sleepers a window may have (the vehicle's own length decides the real minimum,
/// checked when the run is planned: [`crate::solve::time::run::plan_run`]).
pub const MIN_WINDOW: usize = 10;

/// Default travel of a run over a synthesized irregularity, m (`time.distance` = 0 and no
/// measured profile).
pub const DEFAULT_DISTANCE: f64 = 100.0;

/// Default length of the sections of `sections.parquet`, m.
pub const DEFAULT_SECTION_LENGTH: f64 = 100.0;

/// Longest section of `sections.parquet`, m: a section's samples are held until it ends
/// (36 signals × 8 bytes a step: 5 MB for 100 m at 200 km/h, Δt = 1e-4 s).
pub const MAX_SECTION_LENGTH: f64 = 1000.0;

/// Lowest low-pass cut-off, Hz: the streaming zero-phase filter holds ~60/(f_c·Δt) samples
/// of each filtered signal (and of every sleeper in the track: the envelope), so memory
/// grows as the cut-off falls. 20 Hz is EN 14363's force filter.
pub const MIN_LOWPASS: f64 = 20.0;

/// Largest time step, s: above it the contact (~1 kHz) and the rail's pinned-pinned
/// resonance (~1 kHz) are not resolved.
pub const MAX_TIME_STEP: f64 = 1e-3;

/// Highest irregularity excitation frequency (speed / shortest wavelength, Hz) up to
/// which a time case keeps the default 16 rail elements a bay; above it a case that does
/// not set `layout.rail_elements_per_bay` gets 32 ([`default_rail_elements_per_bay`]).
/// 600 Hz is where 16 stops holding the lateral rail receptance within 2 % (docs/model.md,
/// "Rail mesh"; `crate::solve::receptance::RAIL_MESH_16_LATERAL`).
pub const RAIL_MESH_16_EXCITATION: f64 = 600.0;

/// The rail mesh (elements per sleeper bay) of a time case that does not set
/// `layout.rail_elements_per_bay`, from the highest frequency its irregularity excites at
/// its speed, `excitation_hz` = speed / shortest wavelength: 16 up to
/// [`RAIL_MESH_16_EXCITATION`], 32 above. Measured (docs/model.md, "Rail mesh"; the
/// short-wave and german-low cases of studies/rail-mesh-convergence.toml, 200 km/h,
/// against 64): over german-low alone (1–120 m, 56 Hz) 16 is within 2 % in every maximum
/// but the unfiltered rail accelerations (converged at no mesh; their 300 Hz low-pass
/// values are, within 1.1 %) and the rigid model's unfiltered sleeper vertical
/// acceleration (+4.1 %); with short waves (0.01 m, 5.6 kHz) 16 is 2.0–2.7 % off in P
/// and Q and 32 within 1.9 % in every maximum but the rigid model's unfiltered rail
/// acceleration over the sleeper (−2.01 %; a quantity that converges erratically, −2.3 %
/// with 16). Against 128 (added later to check 64): with short waves 32 is within 1.0 % in
/// P and every vertical acceleration but that one (−4.9 %; it rises with every refinement,
/// as the german-low rail accelerations do), while the lateral maxima move by ~5 % from 64
/// to 128 after agreeing within 1 % from 4 to 32, so 128 is no reference for them (cause
/// not established). 64 is not chosen: at Δt = 1e-4 s Houbolt
/// damps the band where 32 and 64 differ (ξ = 0.17 at 2 kHz, 0.26 at 3 kHz), and a step
/// costs 1.5–2.2× that of 32 (docs/performance.md).
pub fn default_rail_elements_per_bay(excitation_hz: f64) -> usize {
    if excitation_hz <= RAIL_MESH_16_EXCITATION {
        16
    } else {
        32
    }
}

/// The `time.irregularity` value that means a smooth track (no irregularity).
pub const SMOOTH: &str = "none";

/// What a time-domain case computes: the vehicle running at constant `speed` over the
/// track with the irregularity `irregularity`, integrated with `scheme` at step `dt`.
/// Paths `time.<field>` in a manifest.
///
/// **Where the vehicle runs.** Positions are measured along the track from its start
/// (x = 0, where a measured profile's first row lies). The rear wheelset starts `margin`
/// after it; the vehicle then travels `distance` (or `duration` × speed; by default the
/// whole measured profile, or [`DEFAULT_DISTANCE`] over a synthesized one). With
/// `track = "window"` (the default) the track model is a window of `window` sleepers that
/// travels with the vehicle; with `track = "finite"` it is the finite track of
/// `layout.sleepers` sleepers and the run must fit on it.
///
/// The irregularity is ramped in over the first `lead_in` of travel, so every wheel starts
/// on smooth track in static equilibrium; the vehicle then runs `run_up` further before its
/// front wheelset reaches the first probe sleeper, and the maxima, PSDs, envelope and
/// section statistics are taken from that point on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TimeOptions {
    /// Vehicle speed, km/h, > 0. Default 200 (the paper's speed).
    pub speed: f64,
    /// Time step, s, > 0 and ≤ 1e-3 ([`MAX_TIME_STEP`]). Default 1e-4 (the paper's).
    pub dt: f64,
    /// Time integration scheme. Default `houbolt` (the paper's eqs. 13–14); `newmark`
    /// (average acceleration) for comparison.
    pub scheme: Scheme,
    /// The track model: `window` (default; a window of [`Self::window`] sleepers that
    /// travels with the vehicle, so the run's length is free) or `finite` (the whole run on
    /// `layout.sleepers` sleepers, as before the window existed; `layout.sleepers` has no
    /// effect with the window, `time.window` none on a finite track).
    pub track: TrackMode,
    /// Sleepers of the travelling window (–), ≥ [`MIN_WINDOW`] and long enough for the
    /// vehicle (its wheelsets span 20 m; at least ~37 sleepers). Default
    /// [`DEFAULT_WINDOW`] = 80 (47.4 m), from the measurements of docs/model.md ("The
    /// travelling window"): with 80 the maxima and wheel–rail forces differ from those of
    /// a 186-sleeper finite track by less than 0.1 % (rigid sleepers, German low), and a
    /// moving load's deflection by 0.18 / 0.06 / < 0.1 % of the static one with 40 / 60 / 80.
    /// The sweep over W (`cargo run --release --example window`: rigid sleepers, 4 rail
    /// elements a bay, 2026-12-23; table in docs/model.md) puts the shortest window within
    /// the tolerances at 60 for the forces, the car body, the PSDs, the probe and
    /// the envelope's displacements and low-pass accelerations; 80 meets them with more
    /// margin. The same sweep at the default 16 rail elements a bay, for rigid, beam and
    /// solid sleepers: 80 meets the tolerances for every model (vertical ≤ 0.59 %,
    /// lateral ≤ 2.2 %, PSDs ≤ 0.09 dB) and 60 is again the shortest that does. The
    /// envelope's raw (unfiltered) accelerations differ by 1.0–2.1 % at 60–120 and do not
    /// fall with W (3.35 % at 80 with 4 elements a bay): a floor the window does not set.
    pub window: usize,
    /// Travel of the vehicle, m, ≥ 0; 0 (the default) means: from the track — over a
    /// measured profile the whole profile (the front wheelset ends `margin` before its last
    /// row), over a synthesized irregularity [`DEFAULT_DISTANCE`] = 100 m, and on a finite
    /// track (`track = "finite"`) the run the track allows. At most one of `distance` and
    /// `duration` may be set.
    pub distance: f64,
    /// Duration of the run, s, ≥ 0; 0 (the default): not set (see [`Self::distance`]). The
    /// travel is then duration × speed.
    pub duration: f64,
    /// Least distance between any wheelset and the ends of the track, m, ≥ 0. Default 6.0.
    /// The rear wheelset starts `margin` after the track start (x = 0, the first row of a
    /// measured profile) and, when the distance comes from a measured profile, the front
    /// wheelset ends `margin` before its last row; on a finite track it also keeps the
    /// wheels away from the free rail ends, whose reflections would otherwise reach the
    /// contact.
    pub margin: f64,
    /// Travel over which the irregularity is ramped in from zero, m, ≥ 0. Default 5.0: every
    /// wheel starts on smooth track in static equilibrium, so the start causes no transient.
    pub lead_in: f64,
    /// Travel after the lead-in before the front wheelset reaches the (first) probe sleeper,
    /// m, ≥ 0; the maxima, PSDs, envelope and section statistics are taken from then on
    /// (the MCAP log holds the whole run).
    /// Default 10.0: the vehicle's response to the ramped-in irregularity settles — measured
    /// (tests/time_findings.rs), the vertical maxima and the low-pass accelerations at the
    /// probes change by less than 2 % (≤ 1.2 %) when the run-up grows from 14 m to 26 m.
    /// The wheelsets' lateral motion remembers the start much longer (lateral
    /// displacements and Q still change by up to 20 %); see the test. On a finite track
    /// the track must be long enough: 140 sleepers with the defaults.
    pub run_up: f64,
    /// The track irregularity, as [`IrregularitySpec::parse`] accepts it (`us-class-6`,
    /// `german-low`, `china-hsr`, `short-wave`, `measured:PATH.csv`, `table:PATH.csv`,
    /// terms joined with `+`), or `none` for a smooth track. Default `german-low` (the
    /// paper's). `PATH`s are relative to the manifest's directory (see [`Self::base_dir`]);
    /// the text as written is part of the case id, and so is each file's content (see
    /// [`super::id`]). Use [`Self::irregularity_spec`] to get the parsed specification.
    pub irregularity: String,
    /// Seed of the irregularity's random phases (–). Default 1, the same for every case, so
    /// that cases that differ by sleeper type or stiffness run over the same track, as a
    /// comparison needs; an axis `"time.seed" = [1, 2, 3]` gives independent realisations.
    /// With `[repeats]`, repeat `r` uses [`Self::irregularity_seed`]`(r)` = seed + r·2³².
    pub seed: u64,
    /// Low-pass cut-off, Hz, ≥ [`MIN_LOWPASS`] (20) and below the Nyquist frequency
    /// 1/(2·dt). Default 300: accelerations are also reported low-pass filtered, so that
    /// figures compare across models whatever their high-frequency content.
    pub lowpass: f64,
    /// Convergence tolerance of the wheel–rail contact forces within a time step, N, > 0.
    /// Default 1.0 (against static wheel loads of ~70 kN).
    pub tolerance: f64,
    /// Most contact iterations per time step (–), ≥ 1. Default 30; a step that does not
    /// converge within them fails the case.
    pub max_iterations: usize,
    /// Whether to write the MCAP log of the run. Default true.
    pub log: bool,
    /// Log every n-th time step (–), ≥ 1. Default 10: 1 kHz at the default `dt`, enough for
    /// the 300 Hz low-pass band.
    pub log_decimation: usize,
    /// Signal groups in the log, each once, at least one when `log` is true. Default all:
    /// `rail`, `sleeper`, `wheel`, `car_body`. A single name stands for a list of one.
    pub log_groups: Vec<LogGroup>,
    /// Welch segment length of the response PSDs, s, > 0 and at least 8 time steps.
    /// Default 0.1 (10 Hz resolution).
    pub psd_segment: f64,
    /// Length of the sections of `sections.parquet`, m, > 0 and ≤ [`MAX_SECTION_LENGTH`].
    /// Default 100: the statistics (max, min, mean, standard deviation, 0.15th and 99.85th
    /// percentiles) of the wheel–rail forces and the car-body accelerations per 100 m of
    /// track, sections aligned to multiples of the length along the track (by the car-body
    /// centre's position).
    pub section_length: f64,
    /// The directory relative `measured:`/`table:` paths of `irregularity` are taken
    /// against: the manifest's directory, made absolute when the study is loaded (so the
    /// case works from any current directory). `None` (the default, and for options built
    /// in code): the current directory. Not a manifest path, not part of the case id.
    #[serde(skip)]
    pub base_dir: Option<PathBuf>,
    /// Fault injection for the tests of failure isolation: the track state is poisoned
    /// (NaN) after this step, so the case fails as a diverging one does. Set only by
    /// `BALLAST_FAIL_CASE=…:diverge`; not a manifest path, not part of the case id.
    #[serde(skip)]
    pub inject_divergence_at: Option<usize>,
}

impl Default for TimeOptions {
    fn default() -> Self {
        Self {
            speed: 200.0,
            dt: 1e-4,
            scheme: Scheme::Houbolt,
            track: TrackMode::Window,
            window: DEFAULT_WINDOW,
            distance: 0.0,
            duration: 0.0,
            margin: 6.0,
            lead_in: 5.0,
            run_up: 10.0,
            irregularity: "german-low".into(),
            seed: 1,
            lowpass: 300.0,
            tolerance: 1.0,
            max_iterations: 30,
            log: true,
            log_decimation: 10,
            log_groups: LogGroup::ALL.to_vec(),
            psd_segment: 0.1,
            section_length: DEFAULT_SECTION_LENGTH,
            base_dir: None,
            inject_divergence_at: None,
        }
    }
}

/// Parses a `time.irregularity` value: `None` for [`SMOOTH`]; the error message says what
/// is accepted.
pub fn parse_irregularity(text: &str) -> Result<Option<IrregularitySpec>, String> {
    if text.trim() == SMOOTH {
        return Ok(None);
    }
    IrregularitySpec::parse(text).map(Some).map_err(|e| {
        let m = e.to_string();
        if matches!(
            e,
            SpecError::Empty | SpecError::EmptyTerm { .. } | SpecError::Unknown { .. }
        ) && m.ends_with(ACCEPTED)
        {
            format!("{m}, or \"{SMOOTH}\" (a smooth track)")
        } else {
            m
        }
    })
}

impl TimeOptions {
    /// The unit of the numeric option `time.<name>` (`time.speed` → `km/h`), in the ASCII
    /// form of the tables' units; `None` for the others.
    pub fn unit_of(path: &str) -> Option<&'static str> {
        Some(match path.strip_prefix("time.")? {
            "speed" => "km/h",
            "dt" | "psd_segment" | "duration" => "s",
            "margin" | "lead_in" | "run_up" | "distance" | "section_length" => "m",
            "lowpass" => "Hz",
            "tolerance" => "N",
            _ => return None,
        })
    }

    /// Speed, m/s.
    pub fn speed_m_per_s(&self) -> f64 {
        self.speed / 3.6
    }

    /// The irregularity, parsed, with relative file paths taken against
    /// [`Self::base_dir`]; `None` for a smooth track (`"none"`).
    ///
    /// # Errors
    /// The parse error, when `irregularity` is not a valid specification (never for the
    /// options of a [`super::Case`], which are validated).
    pub fn try_irregularity_spec(&self) -> Result<Option<IrregularitySpec>, String> {
        let spec = parse_irregularity(&self.irregularity)?;
        Ok(match (&self.base_dir, spec) {
            (Some(dir), Some(s)) => Some(s.with_base_dir(dir)),
            (_, s) => s,
        })
    }

    /// As [`Self::try_irregularity_spec`], for validated options.
    ///
    /// # Panics
    /// When `irregularity` does not parse (see [`Self::validate`]).
    pub fn irregularity_spec(&self) -> Option<IrregularitySpec> {
        self.try_irregularity_spec()
            .unwrap_or_else(|e| panic!("time.irregularity was not validated: {e}"))
    }

    /// The seed of the irregularity's random phases in repeat `repeat` (from 0) of a case:
    /// `seed + repeat · 2³²` (wrapping). Repeat 0 uses `seed` itself; for seeds below 2³²
    /// every (seed, repeat) pair gets its own seed, so a `time.seed` axis and `[repeats]`
    /// never give two cases the same track by accident.
    pub fn irregularity_seed(&self, repeat: usize) -> u64 {
        self.seed.wrapping_add((repeat as u64).wrapping_shl(32))
    }

    /// Number of time steps per Welch segment of the PSDs (rounded).
    pub fn psd_segment_steps(&self) -> usize {
        (self.psd_segment / self.dt).round() as usize
    }

    /// The base directory for relative irregularity files (the current directory when
    /// [`Self::base_dir`] is `None`).
    pub fn base_dir_or_cwd(&self) -> &Path {
        self.base_dir.as_deref().unwrap_or(Path::new("."))
    }

    /// Checks the options; returns all problems found, in the form
    /// [`TrackParams::validate`](crate::model::params::TrackParams::validate) uses (paths
    /// `time.<field>`).
    pub fn validate(&self) -> Result<(), Vec<InvalidParam>> {
        let mut errs = Vec::new();
        let mut push = |path: &str, value: String, expected: String| {
            errs.push(InvalidParam {
                path: format!("time.{path}"),
                value,
                expected,
            })
        };
        let positive = "must be a finite number > 0";
        for (path, v, unit) in [
            ("speed", self.speed, "km/h"),
            ("lowpass", self.lowpass, "Hz"),
            ("tolerance", self.tolerance, "N"),
            ("psd_segment", self.psd_segment, "s"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                push(path, format!("{v}"), format!("{positive} ({unit})"));
            }
        }
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= MAX_TIME_STEP) {
            push(
                "dt",
                format!("{}", self.dt),
                format!("must be > 0 and ≤ {MAX_TIME_STEP} (s); the paper uses 1e-4"),
            );
        }
        for (path, v) in [
            ("margin", self.margin),
            ("lead_in", self.lead_in),
            ("run_up", self.run_up),
            ("distance", self.distance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                push(
                    path,
                    format!("{v}"),
                    "must be a finite number ≥ 0 (m)".into(),
                );
            }
        }
        if !(self.duration.is_finite() && self.duration >= 0.0) {
            push(
                "duration",
                format!("{}", self.duration),
                "must be a finite number ≥ 0 (s; 0: not set)".into(),
            );
        } else if self.duration > 0.0 && self.distance > 0.0 {
            push(
                "duration",
                format!("{}", self.duration),
                format!(
                    "time.distance = {} m is set too: give the run's length by one of them",
                    self.distance
                ),
            );
        }
        if self.window < MIN_WINDOW {
            push(
                "window",
                self.window.to_string(),
                format!(
                    "must be ≥ {MIN_WINDOW} sleepers (and hold the vehicle: ~37 with the default vehicle)"
                ),
            );
        }
        if !(self.section_length.is_finite()
            && self.section_length > 0.0
            && self.section_length <= MAX_SECTION_LENGTH)
        {
            push(
                "section_length",
                format!("{}", self.section_length),
                format!("must be > 0 and ≤ {MAX_SECTION_LENGTH} (m)"),
            );
        }
        if self.lowpass.is_finite() && self.lowpass > 0.0 && self.lowpass < MIN_LOWPASS {
            push(
                "lowpass",
                format!("{}", self.lowpass),
                format!(
                    "must be ≥ {MIN_LOWPASS} Hz: the streaming zero-phase filter holds ~60/(f_c·dt) samples of every filtered signal"
                ),
            );
        }
        if let Err(e) = parse_irregularity(&self.irregularity) {
            push("irregularity", format!("{:?}", self.irregularity), e);
        }
        if self.max_iterations == 0 {
            push("max_iterations", "0".into(), "must be ≥ 1".into());
        }
        if self.log_decimation == 0 {
            push(
                "log_decimation",
                "0".into(),
                "must be ≥ 1 (1 logs every step)".into(),
            );
        }
        let names: Vec<&str> = self.log_groups.iter().map(|g| g.name()).collect();
        if self.log && names.is_empty() {
            push(
                "log_groups",
                "[]".into(),
                "give at least one group, or set time.log = false".into(),
            );
        } else if names
            .iter()
            .enumerate()
            .any(|(i, n)| names[..i].contains(n))
        {
            push(
                "log_groups",
                format!("{names:?}"),
                "each may appear only once".into(),
            );
        }
        // Cross-checks, once the values themselves are fine.
        let dt_ok = self.dt.is_finite() && self.dt > 0.0 && self.dt <= MAX_TIME_STEP;
        if dt_ok && self.lowpass.is_finite() && self.lowpass >= 0.5 / self.dt {
            push(
                "lowpass",
                format!("{}", self.lowpass),
                format!(
                    "must be below the Nyquist frequency 1/(2·dt) = {} Hz",
                    0.5 / self.dt
                ),
            );
        }
        if dt_ok && self.psd_segment.is_finite() && self.psd_segment > 0.0 {
            let n = self.psd_segment / self.dt;
            if n < 8.0 {
                push(
                    "psd_segment",
                    format!("{}", self.psd_segment),
                    format!(
                        "must span at least 8 time steps (8·dt = {} s)",
                        8.0 * self.dt
                    ),
                );
            }
        }
        if errs.is_empty() { Ok(()) } else { Err(errs) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_defaults_are_valid() {
        let o = TimeOptions::default();
        o.validate().unwrap();
        assert_eq!(o.scheme, Scheme::Houbolt);
        assert_eq!(o.log_groups, LogGroup::ALL);
        assert_eq!(o.psd_segment_steps(), 1000);
        assert_eq!(o.irregularity_seed(0), 1);
        assert_eq!(o.irregularity_seed(2), 1 + (2 << 32));
        assert!(o.irregularity_spec().is_some());
        let smooth = TimeOptions {
            irregularity: " none ".into(),
            ..TimeOptions::default()
        };
        assert_eq!(smooth.irregularity_spec(), None);
    }

    #[test]
    fn time_validation_names_each_bad_field() {
        let o = TimeOptions {
            speed: 0.0,
            dt: 2e-3,
            margin: -1.0,
            irregularity: "german-lo".into(),
            max_iterations: 0,
            log_decimation: 0,
            log_groups: vec![LogGroup::Rail, LogGroup::Rail],
            ..TimeOptions::default()
        };
        let errs = o.validate().unwrap_err();
        let paths: Vec<_> = errs.iter().map(|e| e.path.as_str()).collect();
        assert_eq!(
            paths,
            [
                "time.speed",
                "time.dt",
                "time.margin",
                "time.irregularity",
                "time.max_iterations",
                "time.log_decimation",
                "time.log_groups"
            ]
        );
        assert!(errs[3].expected.contains("did you mean \"german-low\""));
        assert!(errs[3].expected.ends_with("or \"none\" (a smooth track)"));
        let o = TimeOptions {
            dt: 1e-3,
            lowpass: 600.0,
            psd_segment: 5e-3,
            ..TimeOptions::default()
        };
        let paths: Vec<_> = o
            .validate()
            .unwrap_err()
            .into_iter()
            .map(|e| e.path)
            .collect();
        assert_eq!(paths, ["time.lowpass", "time.psd_segment"]);
    }

    #[test]
    fn relative_irregularity_files_use_the_base_dir() {
        let o = TimeOptions {
            irregularity: "measured:data/x.csv+short-wave".into(),
            base_dir: Some("/studies".into()),
            ..TimeOptions::default()
        };
        let s = o.irregularity_spec().unwrap();
        assert_eq!(
            s.terms[0],
            crate::model::irregularity::spec::SpecTerm::Measured("/studies/data/x.csv".into())
        );
    }
}
