//! The tables of a time-domain case: `maxima` (one row per case), `psd` (long format),
//! `envelope` (one row per sleeper passed), `sections` (long format: section × signal),
//! and the MCAP log of its signals, written while the case runs ([`StreamingLog`]).

use crate::output::mcap_log::{LogError, McapLog, SignalGroup};
use crate::output::tables::TableError;
use crate::solve::time::TimeResult;
use crate::solve::time::envelope::{EnvelopeRow, track_columns};
use crate::solve::time::sections::section_signals;
use crate::solve::time::signals::{Group, Quantity, output_signals};
use polars::prelude::{Column, DataFrame};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::LazyLock;

/// The maxima columns after `case_id`: for every output signal `<name>` (max |value|),
/// and for the forces also `<name>_min` and `<name>_max`; then the overall
/// `wheel_vertical_force_min/max`, `wheel_lateral_force_max` (max |Q|),
/// `derailment_quotient_max`, `unloading_ratio_max` over the eight wheels.
fn maxima_columns() -> &'static [(String, &'static str)] {
    static C: LazyLock<Vec<(String, &'static str)>> = LazyLock::new(|| {
        let mut v = Vec::new();
        for s in output_signals() {
            v.push((s.name.clone(), s.quantity.unit()));
            if s.quantity == Quantity::Force {
                v.push((format!("{}_min", s.name), "N"));
                v.push((format!("{}_max", s.name), "N"));
            }
        }
        for (n, u) in [
            ("wheel_vertical_force_min", "N"),
            ("wheel_vertical_force_max", "N"),
            ("wheel_lateral_force_max", "N"),
            ("derailment_quotient_max", "1"),
            ("unloading_ratio_max", "1"),
        ] {
            v.push((n.to_string(), u));
        }
        v
    });
    &C
}

/// Units of the maxima table's columns.
pub fn maxima_units() -> &'static [(&'static str, &'static str)] {
    static U: LazyLock<Vec<(&'static str, &'static str)>> = LazyLock::new(|| {
        maxima_columns()
            .iter()
            .map(|(n, u)| (&*Box::leak(n.clone().into_boxed_str()), *u))
            .collect()
    });
    &U
}

/// Units of the PSD table's columns (the PSD's own unit is in its `unit` column, per row).
pub const PSD_UNITS: &[(&str, &str)] = &[("frequency_hz", "Hz")];

fn check(name: &str, v: f64) -> Result<f64, TableError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(TableError::NonFinite(format!("maximum of {name}")))
    }
}

/// The case's row of `maxima.parquet`: extremes over the analysis window (from
/// [`TimeResult::analysis_start`], after the lead-in and the run-up), as the run
/// accumulated them.
pub fn maxima_row(case_id: &str, r: &TimeResult) -> Result<DataFrame, TableError> {
    let mut values: BTreeMap<String, f64> = BTreeMap::new();
    let (mut p_min, mut p_max, mut q_max, mut qp_max, mut dp_max) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.0f64,
        0.0f64,
        f64::NEG_INFINITY,
    );
    for (s, e) in output_signals().iter().zip(&r.summary.maxima) {
        let (abs, lo, hi) = e.get();
        values.insert(s.name.clone(), abs);
        if s.quantity == Quantity::Force {
            values.insert(format!("{}_min", s.name), lo);
            values.insert(format!("{}_max", s.name), hi);
            if s.name.ends_with("vertical_force") {
                p_min = p_min.min(lo);
                p_max = p_max.max(hi);
            } else {
                q_max = q_max.max(abs);
            }
        }
        if s.name.ends_with("derailment_quotient") {
            qp_max = qp_max.max(hi);
        }
        if s.name.ends_with("unloading_ratio") {
            dp_max = dp_max.max(hi);
        }
    }
    values.insert("wheel_vertical_force_min".into(), p_min);
    values.insert("wheel_vertical_force_max".into(), p_max);
    values.insert("wheel_lateral_force_max".into(), q_max);
    values.insert("derailment_quotient_max".into(), qp_max);
    values.insert("unloading_ratio_max".into(), dp_max);
    let mut cols = vec![Column::new("case_id".into(), [case_id])];
    for (name, _) in maxima_columns() {
        let v = check(name, values[name])?;
        cols.push(Column::new(name.as_str().into(), [v]));
    }
    DataFrame::new(1, cols).map_err(|e| TableError::Frame(e.to_string()))
}

/// An empty maxima table.
pub fn empty_maxima() -> DataFrame {
    let mut cols = vec![Column::new("case_id".into(), Vec::<String>::new())];
    for (name, _) in maxima_columns() {
        cols.push(Column::new(name.as_str().into(), Vec::<f64>::new()));
    }
    DataFrame::new(0, cols).expect("empty frame")
}

/// Welch PSDs over the analysis window of every output signal (except the iteration
/// count), as the run accumulated them (segments of `time.psd_segment`, or the analysis
/// window if shorter): long format `case_id, signal, frequency_hz, psd, unit`, one-sided,
/// per Hz.
pub fn psd_rows(case_id: &str, r: &TimeResult) -> Result<DataFrame, TableError> {
    let (mut id, mut sig, mut freq, mut psd, mut unit) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let two_pi = 2.0 * std::f64::consts::PI;
    for (s, est) in output_signals().iter().zip(&r.summary.psd) {
        if s.quantity == Quantity::Count {
            continue;
        }
        let Some(est) = est else {
            return Err(TableError::Frame(format!(
                "PSD of {}: the analysis window has fewer than 4 samples",
                s.name
            )));
        };
        for (w, p) in est.omega.iter().zip(&est.psd) {
            // welch works in "rad per unit of the step": Ω = 2πf, S_f = 2π·S_Ω.
            let v = p * two_pi;
            if !v.is_finite() {
                return Err(TableError::NonFinite(format!("PSD of {}", s.name)));
            }
            id.push(case_id.to_string());
            sig.push(s.name.clone());
            freq.push(w / two_pi);
            psd.push(v);
            unit.push(s.quantity.psd_unit());
        }
    }
    let n = id.len();
    DataFrame::new(
        n,
        vec![
            Column::new("case_id".into(), id),
            Column::new("signal".into(), sig),
            Column::new("frequency_hz".into(), freq),
            Column::new("psd".into(), psd),
            Column::new("unit".into(), unit),
        ],
    )
    .map_err(|e| TableError::Frame(e.to_string()))
}

/// An empty PSD table.
pub fn empty_psd() -> DataFrame {
    psd_rows_empty()
}

fn psd_rows_empty() -> DataFrame {
    DataFrame::new(
        0,
        vec![
            Column::new("case_id".into(), Vec::<String>::new()),
            Column::new("signal".into(), Vec::<String>::new()),
            Column::new("frequency_hz".into(), Vec::<f64>::new()),
            Column::new("psd".into(), Vec::<f64>::new()),
            Column::new("unit".into(), Vec::<String>::new()),
        ],
    )
    .expect("empty frame")
}

/// The columns of `envelope.parquet` after `case_id`, `sleeper` (i64), `x_m` and
/// `wheels` (u32), with their units: the track maxima (named after the probe signals;
/// the larger of the two rails or seats), then the wheel–rail force extremes.
fn envelope_value_columns() -> &'static [(String, &'static str)] {
    static C: LazyLock<Vec<(String, &'static str)>> = LazyLock::new(|| {
        let mut v = track_columns();
        for n in [
            "wheel_vertical_force_max",
            "wheel_vertical_force_min",
            "wheel_lateral_force_max",
        ] {
            v.push((n.to_string(), "N"));
        }
        v
    });
    &C
}

/// Units of the envelope table's columns.
pub fn envelope_units() -> &'static [(&'static str, &'static str)] {
    static U: LazyLock<Vec<(&'static str, &'static str)>> = LazyLock::new(|| {
        let mut v: Vec<(&'static str, &'static str)> = vec![("x_m", "m")];
        v.extend(
            envelope_value_columns()
                .iter()
                .map(|(n, u)| (&*Box::leak(n.clone().into_boxed_str()), *u)),
        );
        v
    });
    &U
}

/// The case's rows of `envelope.parquet`: one per sleeper passed, in track order (those
/// still in the result: see [`envelope_frame`] for rows handed out while the case ran).
pub fn envelope_rows(case_id: &str, r: &TimeResult) -> Result<DataFrame, TableError> {
    envelope_frame(case_id, &r.envelope)
}

/// `rows` of case `case_id` as rows of `envelope.parquet`.
///
/// # Errors
/// [`TableError::NonFinite`] naming the first non-finite value.
pub fn envelope_frame(case_id: &str, rows: &[EnvelopeRow]) -> Result<DataFrame, TableError> {
    let n = rows.len();
    let mut cols = vec![
        Column::new("case_id".into(), vec![case_id; n]),
        Column::new(
            "sleeper".into(),
            rows.iter().map(|r| r.sleeper).collect::<Vec<i64>>(),
        ),
        Column::new(
            "x_m".into(),
            rows.iter().map(|r| r.x_m).collect::<Vec<f64>>(),
        ),
        Column::new(
            "wheels".into(),
            rows.iter().map(|r| r.wheels).collect::<Vec<u32>>(),
        ),
    ];
    for (j, (name, _)) in envelope_value_columns().iter().enumerate() {
        let values: Vec<f64> = rows
            .iter()
            .map(|r| match j.checked_sub(r.track.len()) {
                None => r.track[j],
                Some(0) => r.p_max,
                Some(1) => r.p_min,
                Some(_) => r.q_max,
            })
            .collect();
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(TableError::NonFinite(format!("envelope {name} = {v}")));
        }
        cols.push(Column::new(name.as_str().into(), values));
    }
    DataFrame::new(n, cols).map_err(|e| TableError::Frame(e.to_string()))
}

/// An empty envelope table.
pub fn empty_envelope() -> DataFrame {
    let mut cols = vec![
        Column::new("case_id".into(), Vec::<String>::new()),
        Column::new("sleeper".into(), Vec::<i64>::new()),
        Column::new("x_m".into(), Vec::<f64>::new()),
        Column::new("wheels".into(), Vec::<u32>::new()),
    ];
    for (name, _) in envelope_value_columns() {
        cols.push(Column::new(name.as_str().into(), Vec::<f64>::new()));
    }
    DataFrame::new(0, cols).expect("empty frame")
}

/// Units of the sections table's columns (the statistics' unit is in `unit`, per row).
pub const SECTIONS_UNITS: &[(&str, &str)] = &[("start_m", "m"), ("end_m", "m"), ("length_m", "m")];

/// The statistics columns of `sections.parquet`.
const SECTION_STATS: [&str; 6] = ["max", "min", "mean", "std", "p99_85", "p00_15"];

/// The case's rows of `sections.parquet`: long format `case_id, section, start_m, end_m,
/// length_m, samples, signal, max, min, mean, std, p99_85, p00_15, unit`, sections in track
/// order, signals in output order within each.
pub fn section_rows(case_id: &str, r: &TimeResult) -> Result<DataFrame, TableError> {
    let sig = section_signals();
    let outs = output_signals();
    let n = r.sections.len() * sig.len();
    let (mut section, mut start, mut end, mut length, mut samples) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    let (mut name, mut unit) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut stats: [Vec<f64>; 6] = std::array::from_fn(|_| Vec::with_capacity(n));
    for row in &r.sections {
        for (j, &i) in sig.iter().enumerate() {
            let s = &row.stats[j];
            section.push(row.index);
            start.push(row.start_m);
            end.push(row.end_m);
            length.push(row.length_m);
            samples.push(row.samples as u32);
            name.push(outs[i].name.as_str());
            unit.push(outs[i].quantity.unit());
            for (c, v) in [s.max, s.min, s.mean, s.std, s.p99_85, s.p00_15]
                .into_iter()
                .enumerate()
            {
                if !v.is_finite() {
                    return Err(TableError::NonFinite(format!(
                        "section {} {} of {}",
                        row.index, SECTION_STATS[c], outs[i].name
                    )));
                }
                stats[c].push(v);
            }
        }
    }
    let mut cols = vec![
        Column::new("case_id".into(), vec![case_id; n]),
        Column::new("section".into(), section),
        Column::new("start_m".into(), start),
        Column::new("end_m".into(), end),
        Column::new("length_m".into(), length),
        Column::new("samples".into(), samples),
        Column::new("signal".into(), name),
    ];
    for (c, v) in SECTION_STATS.iter().zip(stats) {
        cols.push(Column::new((*c).into(), v));
    }
    cols.push(Column::new("unit".into(), unit));
    DataFrame::new(n, cols).map_err(|e| TableError::Frame(e.to_string()))
}

/// An empty sections table.
pub fn empty_sections() -> DataFrame {
    let mut cols = vec![
        Column::new("case_id".into(), Vec::<String>::new()),
        Column::new("section".into(), Vec::<i64>::new()),
        Column::new("start_m".into(), Vec::<f64>::new()),
        Column::new("end_m".into(), Vec::<f64>::new()),
        Column::new("length_m".into(), Vec::<f64>::new()),
        Column::new("samples".into(), Vec::<u32>::new()),
        Column::new("signal".into(), Vec::<String>::new()),
    ];
    for c in SECTION_STATS {
        cols.push(Column::new(c.into(), Vec::<f64>::new()));
    }
    cols.push(Column::new("unit".into(), Vec::<String>::new()));
    DataFrame::new(0, cols).expect("empty frame")
}

/// The MCAP log of a run, written while it runs: one channel per selected signal group
/// (`/rail`, `/sleeper`, `/wheel`, `/car_body`), every `decimation`-th step, log time =
/// simulated time; a metadata record `case` with the case's metadata. The data go to a
/// hidden temporary file in chunks of about 1 MiB as the records arrive;
/// [`Self::finish`] completes it and renames it over the target, dropping it discards it
/// (see [`McapLog`]).
pub struct StreamingLog {
    log: McapLog,
    members: Vec<Vec<usize>>,
    decimation: usize,
    buf: Vec<f64>,
}

impl StreamingLog {
    /// Creates the log at `path` for `groups`.
    ///
    /// # Errors
    /// [`LogError`] from creating the file.
    pub fn create(
        path: &Path,
        groups: &[Group],
        decimation: usize,
        metadata: &BTreeMap<String, String>,
    ) -> Result<Self, LogError> {
        let sigs = output_signals();
        let mut specs = Vec::new();
        let mut members: Vec<Vec<usize>> = Vec::new();
        for &g in groups {
            let idx: Vec<usize> = (0..sigs.len()).filter(|&i| sigs[i].group == g).collect();
            let fields: Vec<(&str, &str)> = idx
                .iter()
                .map(|&i| (sigs[i].name.as_str(), sigs[i].quantity.unit()))
                .collect();
            specs.push(SignalGroup::new(&format!("/{}", g.name()), &fields));
            members.push(idx);
        }
        let log = McapLog::create(path, "case", metadata, &specs)?;
        let most = members.iter().map(Vec::len).max().unwrap_or(0);
        Ok(Self {
            log,
            members,
            decimation: decimation.max(1),
            buf: Vec::with_capacity(most),
        })
    }

    /// Writes the record of step `step` (every output signal) if it is a logged one.
    ///
    /// # Errors
    /// [`LogError`] from writing.
    pub fn record(&mut self, step: usize, t: f64, values: &[f64]) -> Result<(), LogError> {
        if !step.is_multiple_of(self.decimation) {
            return Ok(());
        }
        for (g, idx) in self.members.iter().enumerate() {
            self.buf.clear();
            self.buf.extend(idx.iter().map(|&i| values[i]));
            self.log.write(g, t, &self.buf)?;
        }
        Ok(())
    }

    /// Completes the log.
    ///
    /// # Errors
    /// [`LogError`] from finishing.
    pub fn finish(self) -> Result<crate::output::mcap_log::LogStats, LogError> {
        self.log.finish()
    }

    /// Completes the log under another name (see [`McapLog::finish_as`]).
    ///
    /// # Errors
    /// [`LogError`] from finishing.
    pub fn finish_as(self, path: &Path) -> Result<crate::output::mcap_log::LogStats, LogError> {
        self.log.finish_as(path)
    }
}
