//! Study manifests: a TOML file in `studies/` → a validated [`Study`] → its [`Case`]s.
//!
//! This module owns the manifest format, its checking and error messages, the expansion
//! into cases, and case identity. It knows nothing of solving, running or writing results.
//!
//! Three stages, as the design asks (parse, then validate, then build):
//! 1. **parse** (`raw`): serde shadow types with `deny_unknown_fields`, every value with its
//!    byte span, so that every error can name file, line and column;
//! 2. **validate** (`manifest::check`): paths looked up in the parameter namespace, values
//!    converted to their parameter's type, ranges expanded, axes checked;
//! 3. **expand** (`manifest::expand`): the cartesian product, each case's parameters
//!    resolved into [`TrackParams`] and the kind's options ([`ReceptanceOptions`]; or
//!    [`TimeOptions`], [`VehicleParams`] and [`ContactParams`]) and checked with their
//!    `validate()`; a value that fails is reported where the manifest set it.
//!
//! # The manifest format
//!
//! ```toml
//! [study]
//! name = "sleeper-types"       # lowercase a-z, 0-9, _ and -; results go to results/<name>/
//! description = "Receptance of the three sleeper types"    # optional
//! kind = "receptance"          # required; "receptance" or "time" (see below)
//!
//! [base]                       # fixed values, by dotted parameter path
//! "layout.sleepers" = 40
//! "ballast.vertical_stiffness" = 8e7
//! "receptance.frequencies" = { start = 1.0, stop = 3000.0, count = 300, spacing = "log" }
//! "receptance.directions" = ["vertical", "lateral"]
//! "receptance.positions" = ["midspan", "sleeper"]
//! "receptance.rails" = "both"
//!
//! [grid]                       # axes: the cases are their cartesian product
//! "sleeper.kind" = ["rigid", "beam", "solid"]
//! "ballast.vertical_stiffness" = { start = 1e7, stop = 2e8, count = 5, spacing = "log" }
//! "ballast.vertical_damping" = { start = 1e4, stop = 1e5, step = 1e4 }
//!
//! [[zip]]                      # parameters varied together: one more axis
//! "ballast.lateral_stiffness" = [2e7, 5e7]
//! "ballast.lateral_damping" = [1e4, 2e4]
//!
//! [[case]]                     # an extra case: base + these values
//! "sleeper.kind" = "solid"
//! "sleeper.solid_elements_length" = 8
//!
//! [repeats]                    # optional: every case this many times, each with its own seed
//! count = 1
//! ```
//!
//! ## Parameter paths
//!
//! Every field of [`TrackParams`] by its dotted path (`layout.*`, `rail.*`, `pad.*`,
//! `sleeper.*`, `ballast.*`; see [`crate::model::params`] for units and defaults), in
//! every kind of study; then the groups of the study's kind:
//!
//! - `kind = "receptance"`: the receptance solver options `receptance.frequencies` (a list
//!   of Hz or a range), `receptance.directions` (`vertical`, `lateral`),
//!   `receptance.positions` (`midspan`, `sleeper`), `receptance.rails` (`both`, `left`,
//!   `right`), `receptance.points` (`rail`, `sleeper_centroid`, `sleeper_seat`: the
//!   response points reported), `receptance.method` (`reduced`, the default, or `direct`)
//!   and `receptance.tolerance` (the reduced method's relative error bound, default 1e-6);
//!   see [`ReceptanceOptions`].
//! - `kind = "time"` (the vehicle running over the track, integrated in time): every field
//!   of [`VehicleParams`] (`vehicle.*`) and of [`ContactParams`] (`contact.*`), and the
//!   time-domain options `time.*` ([`TimeOptions`]: `speed` km/h, `dt` s, `scheme`
//!   (`houbolt`, `newmark`), `margin`, `lead_in` and `run_up` m, `irregularity` (e.g. `german-low`,
//!   `us-class-6+short-wave`, `measured:line7.csv`, `none`), `seed`, `lowpass` Hz,
//!   `tolerance` N, `max_iterations`, `log`, `log_decimation`, `log_groups` (`rail`,
//!   `sleeper`, `wheel`, `car_body`), `psd_segment` s).
//!
//! A path of the other kind's groups is an error (it would have no effect). A parameter
//! not named keeps its default. Any path can be used in `[base]`, as a `[grid]` axis, in a
//! `[[zip]]` group or in a `[[case]]`.
//!
//! File paths in `time.irregularity` (`measured:`, `table:`) are relative to the
//! manifest's directory; the files are read (and checked) when the study is loaded.
//!
//! Paths are best written as quoted keys, `"ballast.vertical_stiffness" = 8e7`. TOML's
//! own nesting means the same thing: `ballast.vertical_stiffness = 8e7` (unquoted) and
//! `[base.ballast]` with `vertical_stiffness = 8e7` are accepted too.
//!
//! Values: numbers for float parameters (an integer such as `40` is fine; `nan` and `inf`
//! are not), whole numbers for counts (`40`, not `40.0`), names for choices (e.g.
//! `sleeper.kind` ∈ `rigid`, `beam`, `solid`; `ballast.basis` ∈ `per_area`,
//! `per_sleeper`, `per_rail_seat`; `ballast.tangential_support` ∈ `bottom`, `sides`). For
//! list options (`receptance.directions`, `receptance.positions`, `receptance.points`,
//! `time.log_groups`) a single name stands for a list of one.
//! Fixed-size numeric parameters (e.g. a `[f64; 3]` field such as a suspension stiffness
//! per direction) take a list of exactly that many numbers; as an axis, a list of such
//! lists.
//!
//! ## Axes and ranges
//!
//! A `[grid]` axis, and each entry of a `[[zip]]` group, is a list of values, or for
//! numeric parameters a range:
//! - `{ start, stop, step }`: `start, start + step, …` up to `stop`, which is included
//!   when it lies a whole number of steps from `start` (within 1e-9 step);
//! - `{ start, stop, count, spacing }`: `count` values from `start` to `stop`, both
//!   included exactly, `spacing = "linear"` (default) or `"log"` (needs `start > 0`).
//!
//! Ranges go upwards (`stop ≥ start`), `step > 0`, `count ≥ 1`; interior linear values are
//! rounded to 12 significant digits (0.3, not 0.30000000000000004). Whole-number
//! parameters take ranges whose values are whole. The values of an axis must be distinct.
//!
//! A `[[zip]]` group's lists must have equal lengths: its n-th case takes the n-th value
//! of each. A parameter is fixed in `[base]` or on one axis, never both; `[[case]]`
//! entries may set anything, including axis parameters.
//!
//! ## Expansion order and identity
//!
//! The cases are: the product of the `[grid]` axes in file order, then the `[[zip]]`
//! groups as further axes (the last axis varies fastest); then the `[[case]]` entries in
//! file order; each repeated `[repeats] count` times (repeats innermost). Without axes,
//! the grid is the single base case — unless there are `[[case]]` entries, which are then
//! the cases. Two cases with identical parameters are an error.
//!
//! Each case has an id, 16 hex digits of a SHA-256 of its fully resolved parameters (those
//! its kind uses: track + receptance options, or track + vehicle + contact + time
//! options), the [`MODEL_VERSION`] and its repeat index (and, for irregularity files, their
//! contents), and a seed made of the same bits (see [`id`]). The id does not depend on
//! formatting, comments, axis order, the case's position in the study or the study's
//! directory; changing any parameter changes it.
//!
//! In a time study the track irregularity's random phases do *not* use that seed: they use
//! `time.seed` (default 1, the same in every case, so that cases compare over the same
//! track), plus 2³² per repeat ([`TimeOptions::irregularity_seed`]).
//!
//! ## Errors
//!
//! Every problem is a [`ManifestError`] whose message names the file, line and column,
//! the section and key path, and what would be accepted, e.g.
//!
//! ```text
//! studies/x.toml:12:1: [grid] "ballast.vertical_stifness": unknown parameter path; did you mean "ballast.vertical_stiffness"?
//! ```
//!
//! All problems found in one stage are reported together ([`ManifestError::Multiple`]).

// A ManifestError is built at most a few times per load, never in a loop that matters;
// flat variants with their data inline are easier to match on than boxed ones.
#![allow(clippy::result_large_err)]

mod error;
mod grid;
pub mod id;
mod manifest;
mod options;
mod paths;
mod raw;

pub use error::{Location, ManifestError, Section};
pub use grid::{MAX_AXIS_VALUES, Range, RangeHow, Spacing, spaced, stepped};
pub use id::{MODEL_VERSION, case_identity, sha256_hex};
pub use manifest::{MAX_CASES, MAX_NAME_LEN, MAX_REPEATS};
pub use options::{
    LogGroup, MAX_FREQUENCIES, MAX_TIME_STEP, ReceptanceOptions, SMOOTH, Scheme, TimeOptions,
    TrackMode,
};

use crate::model::contact::ContactParams;
use crate::model::irregularity::spec::SpecTerm;
use crate::model::params::TrackParams;
use crate::model::vehicle::VehicleParams;
use manifest::Plan;
use serde::{Deserialize, Serialize};
use std::fmt::{self, Write as _};
use std::path::{Path, PathBuf};

/// What a study computes. One enum for every case kind, so that the runner matches on it
/// in one place.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StudyKind {
    /// Receptance (frequency response) sweeps of the track, [`ReceptanceOptions`].
    Receptance,
    /// The vehicle running over the irregular track, integrated in time: [`TimeOptions`],
    /// [`VehicleParams`], [`ContactParams`].
    Time,
}

impl StudyKind {
    /// The kinds available.
    pub const ALL: [StudyKind; 2] = [StudyKind::Receptance, StudyKind::Time];
    /// Kinds planned but not available yet: named in the error when a manifest asks for
    /// one.
    pub const PLANNED: [&'static str; 0] = [];

    /// The name used in manifests.
    pub fn name(self) -> &'static str {
        match self {
            StudyKind::Receptance => "receptance",
            StudyKind::Time => "time",
        }
    }

    /// The parameter groups this kind uses beyond the track's (`layout`, `rail`, `pad`,
    /// `sleeper`, `ballast`, used by every kind): `["receptance"]`, or `["time",
    /// "vehicle", "contact"]`.
    pub fn option_groups(self) -> &'static [&'static str] {
        paths::kind_groups(self)
    }

    /// `"receptance", "time"` (the accepted names, quoted, for messages).
    pub(crate) fn accepted() -> String {
        Self::ALL
            .iter()
            .map(|k| format!("\"{}\"", k.name()))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Parses a manifest's `kind`; the error says what is accepted.
    pub fn from_name(name: &str) -> Result<Self, String> {
        if let Some(k) = Self::ALL.iter().find(|k| k.name() == name) {
            return Ok(*k);
        }
        if Self::PLANNED.contains(&name) {
            return Err(format!(
                "study kind \"{name}\" is not available yet; accepted: {}",
                Self::accepted()
            ));
        }
        Err(format!(
            "unknown study kind \"{name}\"; accepted: {}",
            Self::accepted()
        ))
    }
}

impl fmt::Display for StudyKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The value of a varied parameter in one case, typed for a table column. List-valued
/// options (e.g. `receptance.directions` used as an axis) appear as `Str`, comma-joined
/// (`"vertical,lateral"`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum VariedValue {
    /// A float parameter.
    Float(f64),
    /// A whole-number parameter.
    Int(i64),
    /// A choice (or a comma-joined list).
    Str(String),
    /// A flag.
    Bool(bool),
}

impl fmt::Display for VariedValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            VariedValue::Float(x) => write!(f, "{x}"),
            VariedValue::Int(i) => write!(f, "{i}"),
            VariedValue::Str(s) => f.write_str(s),
            VariedValue::Bool(b) => write!(f, "{b}"),
        }
    }
}

/// Where a case comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CaseOrigin {
    /// A point of the grid: the value index on each axis (`[grid]` axes, then `[[zip]]`
    /// groups). Empty for the single base case of a study without axes.
    Grid(Vec<usize>),
    /// The n-th `[[case]]`, counting from 1.
    Explicit(usize),
}

impl fmt::Display for CaseOrigin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CaseOrigin::Grid(idx) if idx.is_empty() => f.write_str("base"),
            CaseOrigin::Grid(idx) => {
                let idx: Vec<String> = idx.iter().map(ToString::to_string).collect();
                write!(f, "grid[{}]", idx.join(","))
            }
            CaseOrigin::Explicit(n) => write!(f, "case #{n}"),
        }
    }
}

/// A file a case reads (an irregularity CSV), with the hash of its content: part of the
/// case's id, so that a changed file reruns the cases that use it.
#[derive(Debug, Clone, PartialEq)]
pub struct InputFile {
    /// The path as written in the manifest (relative to its directory, or absolute).
    pub written: String,
    /// The path the file was read from (absolute when the manifest's directory could be
    /// made absolute).
    pub path: PathBuf,
    /// SHA-256 of its bytes, 64 hex digits.
    pub sha256: String,
    /// A measured profile's first and last distance, m (`None` for a spectrum table): the
    /// run over it takes its length by default.
    pub extent_m: Option<(f64, f64)>,
    /// The shortest wavelength the file holds, m: a table's shortest tabulated one, twice a
    /// measured profile's shortest sample step (its Nyquist wavelength). The default rail
    /// mesh of a time case follows it ([`excitation_frequency`]). `None` for a wheel or
    /// rail profile.
    pub shortest_wavelength_m: Option<f64>,
}

/// One fully resolved case of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Position in the study's case list, from 0.
    pub index: usize,
    /// Stable identity (16 hex digits), see [`id`].
    pub id: String,
    /// Seed for anything random in this case; the id's bits. (The irregularity of a time
    /// case uses [`Case::irregularity_seed`] instead, which is the same for cases that
    /// should see the same track.)
    pub seed: u64,
    /// Repeat index, from 0.
    pub repeat: u32,
    /// The study's kind: which of the option groups below apply.
    pub kind: StudyKind,
    /// The track parameters, validated.
    pub params: TrackParams,
    /// The receptance options, validated (receptance studies; the defaults otherwise).
    pub receptance: ReceptanceOptions,
    /// The time-domain options, validated (time studies; the defaults otherwise). Their
    /// [`TimeOptions::base_dir`] is the manifest's directory.
    pub time: TimeOptions,
    /// The vehicle, validated (time studies; the defaults otherwise).
    pub vehicle: VehicleParams,
    /// The wheel–rail contact, validated (time studies; the defaults otherwise).
    pub contact: ContactParams,
    /// Files the case reads (the `measured:`/`table:` files of `time.irregularity`, in
    /// order, each once, then the profile files of `contact`), with their content hashes.
    /// Empty for receptance cases.
    pub input_files: Vec<InputFile>,
    /// The parameters that vary across the study (every axis, zip and `[[case]]` path, in
    /// that order; the same list for every case) with this case's value.
    pub varied: Vec<(String, VariedValue)>,
    /// Where the case comes from.
    pub origin: CaseOrigin,
}

/// The highest frequency a time case's irregularity excites, Hz: `time.speed` (km/h) over
/// the shortest wavelength of its terms (the long-wave spectra 1 m, the short-wave one
/// 0.01 m: their synthesis bands; a table its shortest tabulated wavelength; a measured
/// profile twice its shortest sample step), 0 for a smooth track. `files` are the
/// case's input files (their `shortest_wavelength_m`); a table or profile missing from
/// them does not count. Decides the case's default rail mesh
/// ([`crate::solve::time::options::default_rail_elements_per_bay`]).
pub fn excitation_frequency(time: &TimeOptions, files: &[InputFile]) -> f64 {
    use crate::model::irregularity::spec::SpecTerm;
    use crate::model::irregularity::spectrum::Band;
    let Ok(Some(spec)) = options::parse_irregularity(&time.irregularity) else {
        return 0.0;
    };
    let file = |p: &std::path::Path| {
        let written = p.display().to_string();
        files
            .iter()
            .find(|f| f.written == written)
            .and_then(|f| f.shortest_wavelength_m)
    };
    let shortest = spec
        .terms
        .iter()
        .filter_map(|t| match t {
            SpecTerm::ShortWave { .. } => Some(Band::SHORT_WAVE.min_wavelength_m),
            SpecTerm::Fra(_) | SpecTerm::German(_) | SpecTerm::ChinaHsr => {
                Some(Band::LONG_WAVE.min_wavelength_m)
            }
            SpecTerm::Table(p) | SpecTerm::Measured(p) => file(p),
        })
        .fold(f64::INFINITY, f64::min);
    if shortest.is_finite() && shortest > 0.0 {
        time.speed / 3.6 / shortest
    } else {
        0.0
    }
}

impl Case {
    /// The unit of the parameter at `path` in this case (track parameters and `time.*`),
    /// if it has one: see [`TrackParams::unit_of`].
    pub fn unit_of(&self, path: &str) -> Option<&'static str> {
        self.params
            .unit_of(path)
            .or_else(|| TimeOptions::unit_of(path))
    }

    /// Rows this case adds to `receptance.parquet`: frequencies × directions × positions
    /// × response points (`receptance.points`). 0 for other kinds.
    pub fn estimated_receptance_rows(&self) -> usize {
        if self.kind != StudyKind::Receptance {
            return 0;
        }
        self.receptance.frequencies.len()
            * self.receptance.directions.len()
            * self.receptance.positions.len()
            * self.receptance.points.len()
    }

    /// The seed of the track irregularity's random phases:
    /// [`TimeOptions::irregularity_seed`] of this case's repeat.
    pub fn irregularity_seed(&self) -> u64 {
        self.time.irregularity_seed(self.repeat as usize)
    }

    /// The track positions covered by the measured profiles of `time.irregularity` (their
    /// first and last rows), if it has any.
    pub fn profile_extent(&self) -> Option<(f64, f64)> {
        self.input_files
            .iter()
            .filter_map(|f| f.extent_m)
            .reduce(|(a, b), (c, d)| (a.min(c), b.max(d)))
    }

    /// Where a time case's vehicle runs: [`crate::solve::time::run::plan_run`] for its
    /// options, track, vehicle and measured profiles.
    ///
    /// # Errors
    /// Why the run does not fit (see `plan_run`).
    pub fn run_plan(
        &self,
    ) -> Result<crate::solve::time::RunPlan, crate::model::params::InvalidParam> {
        run_plan(
            &self.params,
            &self.time,
            &self.vehicle,
            self.profile_extent(),
        )
    }

    /// The travel of a time case, m ([`Self::run_plan`]; 0 when the run does not fit).
    pub fn run_distance(&self) -> f64 {
        self.run_plan().map_or(0.0, |p| p.distance)
    }

    /// A rough size of what this case writes, for `ballast plan`; `None` unless it is a
    /// time case. See [`TimeOutputEstimate`] for the formulas.
    pub fn estimated_time_output(&self) -> Option<TimeOutputEstimate> {
        if self.kind != StudyKind::Time {
            return None;
        }
        use crate::solve::time::signals::{Group, Quantity, output_signals};
        let t = &self.time;
        let plan = self.run_plan().ok();
        let steps = plan.as_ref().map_or(0, |p| p.steps);
        let group = |g: LogGroup| match g {
            LogGroup::Rail => Group::Rail,
            LogGroup::Sleeper => Group::Sleeper,
            LogGroup::Wheel => Group::Wheel,
            LogGroup::CarBody => Group::CarBody,
        };
        let signals: usize = t
            .log_groups
            .iter()
            .map(|&g| {
                output_signals()
                    .iter()
                    .filter(|s| s.group == group(g))
                    .count()
                    + 1 // the time field
            })
            .sum();
        let logged = if t.log {
            (steps + 1).div_ceil(t.log_decimation.max(1))
        } else {
            0
        };
        let psd_signals = output_signals()
            .iter()
            .filter(|s| s.quantity != Quantity::Count)
            .count();
        let bins = t.psd_segment_steps() / 2;
        // Sleepers passed: the travel plus the wheelset span, one a spacing; sections of
        // the analysed travel (+1: they are aligned to multiples of the length).
        let (envelope_rows, section_rows) = plan.as_ref().map_or((0, 0), |p| {
            let span = wheelset_span(&self.vehicle);
            let analysed = (p.distance - t.lead_in - t.run_up).max(0.0);
            (
                ((analysed + span) / p.spacing).floor() as usize + 1,
                crate::solve::time::sections::section_signals().len()
                    * ((analysed / t.section_length).ceil() as usize + 1),
            )
        });
        Some(TimeOutputEstimate {
            steps,
            maxima_rows: 1,
            psd_rows: psd_signals * bins,
            envelope_rows,
            section_rows,
            mcap_bytes: signals * logged * TimeOutputEstimate::BYTES_PER_SAMPLE,
        })
    }
}

/// Distance from the front to the rear wheelset, m.
pub(crate) fn wheelset_span(v: &VehicleParams) -> f64 {
    2.0 * (v.half_bogie_distance + v.half_wheelbase)
}

/// See [`Case::run_plan`].
pub(crate) fn run_plan(
    p: &TrackParams,
    t: &TimeOptions,
    v: &VehicleParams,
    profile: Option<(f64, f64)>,
) -> Result<crate::solve::time::RunPlan, crate::model::params::InvalidParam> {
    let veh = crate::model::vehicle::VehicleModel::build(v);
    let offsets: Vec<f64> = veh.wheelsets.iter().map(|w| w.x).collect();
    crate::solve::time::plan_run(t, &p.layout, &offsets, profile)
}

/// A rough size of the outputs of time cases (for `ballast plan`).
///
/// - `steps` = ⌊[`Case::run_distance`] / speed / dt⌋ (what the solver integrates);
/// - `maxima_rows` = 1 per case;
/// - `envelope_rows` = the sleepers passed after the run-up: (analysed travel + wheelset
///   span) / spacing + 1;
/// - `section_rows` = the section signals × (analysed travel / section length + 1);
/// - `psd_rows` = the output signals but the iteration count
///   ([`crate::solve::time::signals::output_signals`]) × psd_segment/dt / 2 frequency bins;
/// - `mcap_bytes` = fields of the logged groups (their signals and `time`) × the logged
///   samples ⌈(steps + 1)/log_decimation⌉ × [`Self::BYTES_PER_SAMPLE`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TimeOutputEstimate {
    /// Time steps.
    pub steps: usize,
    /// Rows of the maxima table.
    pub maxima_rows: usize,
    /// Rows of the PSD table.
    pub psd_rows: usize,
    /// Rows of the envelope table.
    pub envelope_rows: usize,
    /// Rows of the sections table.
    pub section_rows: usize,
    /// Bytes of MCAP log.
    pub mcap_bytes: usize,
}

impl TimeOutputEstimate {
    /// Bytes per logged value after compression: measured 15.8 (a 200 km/h reference case,
    /// 383 kB for 397 messages × 61 fields on four channels; JSON text, zstd).
    pub const BYTES_PER_SAMPLE: usize = 16;

    fn add(self, o: Self) -> Self {
        Self {
            steps: self.steps + o.steps,
            maxima_rows: self.maxima_rows + o.maxima_rows,
            psd_rows: self.psd_rows + o.psd_rows,
            envelope_rows: self.envelope_rows + o.envelope_rows,
            section_rows: self.section_rows + o.section_rows,
            mcap_bytes: self.mcap_bytes + o.mcap_bytes,
        }
    }
}

/// A validated study: its header, and its cases, expanded and checked.
#[derive(Debug, Clone)]
pub struct Study {
    /// `[study] name`: `[a-z0-9_-]+`, the results folder name.
    pub name: String,
    /// `[study] description` (empty when not given).
    pub description: String,
    /// `[study] kind`.
    pub kind: StudyKind,
    path: PathBuf,
    manifest_hash: String,
    /// When the text is an unedited resolved manifest ([`Study::resolved_toml`]): the path
    /// and hash of the manifest it was resolved from, which identify the study instead.
    source: Option<(String, String)>,
    plan: Plan,
    cases: Vec<Case>,
}

impl Study {
    /// Reads and validates the manifest at `path`. Every failure is a [`ManifestError`]
    /// naming the file (bad input: the CLI's exit code 2).
    pub fn load(path: &Path) -> Result<Study, ManifestError> {
        let bytes = std::fs::read(path).map_err(|source| ManifestError::Io {
            path: path.to_owned(),
            source,
        })?;
        Study::from_bytes(&bytes, path)
    }

    /// Validates the manifest file contents `bytes`, read as text as
    /// [`crate::model::text::decode`] says (UTF-8 with or without a byte-order mark, UTF-16
    /// with one; LF, CRLF or CR-only line ends); `path` is used in messages.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Study, ManifestError> {
        let text = crate::model::text::decode(bytes).map_err(|e| ManifestError::Encoding {
            at: Location {
                file: path.display().to_string(),
                line: e.line,
                column: e.column,
            },
            message: e.message,
        })?;
        Study::from_str(&text, path)
    }

    /// Validates manifest `text`; `path` is used in messages (and as [`Study::path`]).
    pub fn from_str(text: &str, path: &Path) -> Result<Study, ManifestError> {
        Study::from_str_unescaped(text, path).map_err(ManifestError::escaped)
    }

    fn from_str_unescaped(text: &str, path: &Path) -> Result<Study, ManifestError> {
        let map = raw::SourceMap::new(path.display().to_string(), text);
        let raw = raw::parse(text, &map)?;
        let plan = manifest::check(&raw, &map, &manifest_dir(path))?;
        let cases = manifest::expand(&plan)?;
        let mut study = Study {
            name: plan.name.clone(),
            description: plan.description.clone(),
            kind: plan.kind,
            path: path.to_owned(),
            manifest_hash: sha256_hex(text.as_bytes()),
            source: None,
            plan,
            cases,
        };
        // A resolved manifest that resolves to itself again, byte for byte, is an unedited
        // copy (e.g. the one `ballast submit` freezes for the Slurm tasks): it is the same
        // study as its source, so it carries the source's hash (in the tables' metadata,
        // provenance and its own resolved form) and its runs give the same bytes as runs
        // of the source. An edited copy is a manifest of its own.
        if let Some(src) = resolved_source(text) {
            study.source = Some(src);
            if study.resolved_toml() != text {
                study.source = None;
            }
        }
        Ok(study)
    }

    /// The cases, in expansion order (see the module docs).
    pub fn cases(&self) -> Vec<Case> {
        self.cases.clone()
    }

    /// The cases, borrowed.
    pub fn case_list(&self) -> &[Case] {
        &self.cases
    }

    /// Number of cases.
    pub fn case_count(&self) -> usize {
        self.cases.len()
    }

    /// The varied parameter paths (the column names of [`Case::varied`]).
    pub fn varied_paths(&self) -> &[String] {
        &self.plan.varied
    }

    /// Repeats of each case.
    pub fn repeats(&self) -> u32 {
        self.plan.repeats
    }

    /// The manifest's path as given.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// SHA-256 of the manifest file's bytes, 64 hex digits (for an unedited resolved
    /// manifest, that of the manifest it was resolved from).
    pub fn manifest_hash(&self) -> String {
        match &self.source {
            Some((_, hash)) => hash.clone(),
            None => self.manifest_hash.clone(),
        }
    }

    /// Rows of `receptance.parquet` for the whole study.
    pub fn estimated_receptance_rows(&self) -> usize {
        self.cases.iter().map(Case::estimated_receptance_rows).sum()
    }

    /// The outputs of the whole study's time cases, summed (zero for a receptance study).
    pub fn estimated_time_output(&self) -> TimeOutputEstimate {
        self.cases
            .iter()
            .filter_map(Case::estimated_time_output)
            .fold(TimeOutputEstimate::default(), TimeOutputEstimate::add)
    }

    /// The manifest as resolved, for the results folder: `[base]` with every parameter
    /// spelled out (defaults included, except those on an axis), every range expanded into
    /// its list. It is itself a manifest that gives the same cases with the same ids.
    pub fn resolved_toml(&self) -> String {
        let p = &self.plan;
        let mut out = String::new();
        let q = |s: &str| toml::Value::String(s.to_owned()).to_string();
        let _ = writeln!(out, "[study]\nname = {}", q(&p.name));
        let _ = writeln!(out, "description = {}", q(&p.description));
        let _ = writeln!(out, "kind = {}\n", q(p.kind.name()));

        let schema = paths::schema();
        let resolved = schema
            .resolve(p.base.iter().map(|s| (s.path.as_str(), &s.value)))
            .expect("base values were checked");
        let tree = paths::tree_of(&resolved);
        let on_axis = |path: &str| {
            p.dims
                .iter()
                .any(|d| d.members.iter().any(|m| m.path == path))
        };
        out.push_str("[base]\n");
        for leaf in schema.leaves() {
            if on_axis(&leaf.path) || !paths::kinds_using(leaf.group()).contains(&p.kind) {
                continue;
            }
            // A rail mesh the manifest leaves unset is each case's own, derived from its
            // frequencies or irregularity: writing the default would fix it for all.
            if leaf.path == manifest::RAIL_MESH_PATH && !p.base.iter().any(|s| s.path == leaf.path)
            {
                let _ = writeln!(
                    out,
                    "# {} is not set: each case's follows its frequencies or irregularity",
                    q(&leaf.path)
                );
                continue;
            }
            let v = paths::get(&tree, &leaf.path).expect("every leaf resolves");
            let v = portable(&leaf.path, v, &p.base_dir);
            let _ = writeln!(out, "{} = {}", q(&leaf.path), fmt_value(&v));
        }
        let grid: Vec<_> = p
            .dims
            .iter()
            .filter(|d| d.section == Section::Grid)
            .collect();
        if !grid.is_empty() {
            out.push_str("\n[grid]\n");
            for d in grid {
                write_member(&mut out, &d.members[0], &p.base_dir);
            }
        }
        for d in p
            .dims
            .iter()
            .filter(|d| matches!(d.section, Section::Zip(_)))
        {
            out.push_str("\n[[zip]]\n");
            for m in &d.members {
                write_member(&mut out, m, &p.base_dir);
            }
        }
        for c in &p.explicit {
            out.push_str("\n[[case]]\n");
            for s in &c.settings {
                let v = portable(&s.path, &s.value, &p.base_dir);
                let _ = writeln!(out, "{} = {}", q(&s.path), fmt_value(&v));
            }
        }
        let _ = writeln!(out, "\n[repeats]\ncount = {}", p.repeats);
        // The body's own hash in the header tells an unedited copy from an edited one
        // (see `Study::from_str`).
        format!(
            "# Study \"{}\" as resolved by ballast {} (model {}).\n\
             # Source: {}, sha256 {} (body sha256 {}).\n\
             # Every parameter is spelled out and every range expanded; this file is itself a\n\
             # manifest, and gives the same cases with the same ids.\n\n{out}",
            p.name,
            env!("CARGO_PKG_VERSION"),
            MODEL_VERSION,
            self.source
                .as_ref()
                .map_or_else(|| self.path.display().to_string(), |(p, _)| p.clone()),
            self.manifest_hash(),
            sha256_hex(out.as_bytes())
        )
    }
}

/// The source path and hash named by the header of a resolved manifest (its second line,
/// `# Source: <path>, sha256 <hex> (body sha256 <hex>).`), if `text` starts like one and
/// its body (after the header's blank line) still has the hash the header gives it.
fn resolved_source(text: &str) -> Option<(String, String)> {
    let mut lines = text.lines();
    if !lines.next()?.starts_with("# Study ") {
        return None;
    }
    let rest = lines
        .next()?
        .strip_prefix("# Source: ")?
        .strip_suffix(").")?;
    let (rest, body_hash) = rest.rsplit_once(" (body sha256 ")?;
    let (path, hash) = rest.rsplit_once(", sha256 ")?;
    let (_, body) = text.split_once("\n\n")?;
    (hash.len() == 64 && sha256_hex(body.as_bytes()) == body_hash)
        .then(|| (path.to_owned(), hash.to_owned()))
}

/// The directory of the manifest at `path`, absolute if the current directory is known.
fn manifest_dir(path: &Path) -> PathBuf {
    let dir = path.parent().unwrap_or(Path::new(""));
    if dir.is_absolute() {
        return dir.to_owned();
    }
    match std::env::current_dir() {
        Ok(cwd) if dir.as_os_str().is_empty() => cwd,
        Ok(cwd) => cwd.join(dir),
        Err(_) => dir.to_owned(),
    }
}

/// `value` of `path` as it can be written into a manifest elsewhere: the relative file
/// paths of an irregularity made absolute (against `base_dir`, the manifest's directory).
/// The case ids do not change (they name files by content, see [`id`]).
fn portable(path: &str, value: &toml::Value, base_dir: &Path) -> toml::Value {
    if matches!(path, "contact.wheel_profile" | "contact.rail_profile")
        && let toml::Value::String(s) = value
    {
        use crate::model::contact::profile::{ProfileKind, ProfileSource};
        let kind = if path == "contact.wheel_profile" {
            ProfileKind::Wheel
        } else {
            ProfileKind::Rail
        };
        if let Ok(ProfileSource::File(p)) = ProfileSource::parse(s, kind)
            && p.is_relative()
        {
            return toml::Value::String(base_dir.join(p).display().to_string());
        }
    }
    if path == "time.irregularity"
        && let toml::Value::String(s) = value
        && let Ok(Some(spec)) = options::parse_irregularity(s)
        && spec
            .terms
            .iter()
            .any(|t| matches!(t, SpecTerm::Table(p) | SpecTerm::Measured(p) if p.is_relative()))
    {
        return toml::Value::String(spec.with_base_dir(base_dir).to_string());
    }
    value.clone()
}

fn write_member(out: &mut String, m: &manifest::Member, base_dir: &Path) {
    let list = toml::Value::Array(
        m.values
            .iter()
            .map(|(v, _)| portable(&m.path, v, base_dir))
            .collect(),
    );
    let _ = writeln!(
        out,
        "{} = {}",
        toml::Value::String(m.path.clone()),
        fmt_value(&list)
    );
}

/// A value in TOML syntax; long lists wrapped over several lines.
fn fmt_value(v: &toml::Value) -> String {
    let inline = v.to_string();
    let toml::Value::Array(items) = v else {
        return inline;
    };
    if inline.len() <= 88 {
        return inline;
    }
    let mut out = String::from("[\n");
    let mut line = String::new();
    for item in items {
        let s = format!("{item},");
        if !line.is_empty() && line.len() + 1 + s.len() > 88 {
            let _ = writeln!(out, "    {line}");
            line.clear();
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(&s);
    }
    if !line.is_empty() {
        let _ = writeln!(out, "    {line}");
    }
    out.push(']');
    out
}

#[cfg(test)]
mod tests;
