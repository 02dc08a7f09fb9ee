//! `ballast receptance` and `ballast matrices`.

use super::{CliError, load_params};
use crate::fem::mmio::write_matrix_market;
use crate::model::params::{InvalidParam, SleeperKind};
use crate::model::track::TrackModel;
use crate::output::atomic::write_bytes_atomic;
use crate::output::parquet::write_parquet;
use crate::output::plot::{PlotSpec, Scale, Series, line_plot};
use crate::output::tables::{RECEPTANCE_UNITS, receptance_rows};
use crate::solve::receptance::{
    DEFAULT_TOLERANCE, Direction, LoadCase, Method, Position, Rails, Receptance, SweepOptions,
    default_rail_elements_per_bay, frequency_range, sweep,
};
use polars::prelude::DataFrame;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `ballast receptance`.
#[derive(Debug, clap::Args)]
pub struct ReceptanceArgs {
    /// Sleeper models, comma separated; several are overlaid in the plots.
    #[arg(long, value_delimiter = ',', default_value = "rigid,beam,solid")]
    pub sleeper: Vec<SleeperKind>,
    /// Direction of the unit loads and of the response.
    #[arg(long, value_enum, default_value_t = Direction::Vertical)]
    pub direction: Direction,
    /// Load position: mid-span of the middle bay or over the middle sleeper.
    #[arg(long = "at", value_enum, default_value_t = Position::Midspan)]
    pub position: Position,
    /// Loaded rails: both (symmetric, the paper's case), left or right.
    #[arg(long, value_enum, default_value_t = Rails::Both)]
    pub rails: Rails,
    /// TOML file overriding parameters (see `ballast params`). Unless it sets
    /// `layout.rail_elements_per_bay`, the rail mesh follows the highest frequency and the
    /// direction: 16 elements a bay up to 2.4 kHz vertically (600 Hz laterally), 32 up to
    /// 2.5 kHz (2.3 kHz), 64 above, the smallest within 2 % of the converged receptance
    /// (docs/model.md, "Rail mesh").
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Lowest frequency, Hz.
    #[arg(long, default_value_t = 1.0)]
    pub fmin: f64,
    /// Highest frequency, Hz.
    #[arg(long, default_value_t = 3000.0)]
    pub fmax: f64,
    /// Number of frequencies.
    #[arg(long, default_value_t = 400)]
    pub count: usize,
    /// Spacing of the frequencies.
    #[arg(long, value_enum, default_value_t = Spacing::Log)]
    pub spacing: Spacing,
    /// Explicit list of frequencies (Hz), comma separated; overrides the range.
    #[arg(long, value_delimiter = ',')]
    pub freqs: Option<Vec<f64>>,
    /// How to solve: `reduced` (model order reduction, every value certified within
    /// --tolerance) or `direct` (one factorisation per frequency, for checks).
    #[arg(long, value_enum, default_value_t = Method::Reduced)]
    pub method: Method,
    /// Reduced method: bound on the relative error of every value (> 0 and < 1).
    #[arg(long, default_value_t = DEFAULT_TOLERANCE)]
    pub tolerance: f64,
    /// Output directory.
    #[arg(long, default_value = "results/receptance")]
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Do not draw plots.
    #[arg(long)]
    pub no_plot: bool,
    /// Also write M, C, K and the DOF map of each model (Matrix Market) into the output
    /// directory.
    #[arg(long)]
    pub export_matrices: bool,
}

/// Frequency spacing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Spacing {
    /// Equal steps.
    Linear,
    /// Equal ratios.
    Log,
}

/// Arguments of `ballast matrices`.
#[derive(Debug, clap::Args)]
pub struct MatricesArgs {
    /// Sleeper model.
    #[arg(long, default_value = "beam")]
    pub sleeper: SleeperKind,
    /// TOML file overriding parameters.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "results/matrices")]
    pub out: PathBuf,
}

fn frequencies(a: &ReceptanceArgs) -> Result<Vec<f64>, CliError> {
    if let Some(f) = &a.freqs {
        if f.is_empty() {
            return Err(CliError::Input("--freqs: empty list".into()));
        }
        if let Some(bad) = f.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            return Err(CliError::Input(format!(
                "--freqs: {bad} is not a frequency; expected finite values > 0 Hz"
            )));
        }
        return Ok(f.clone());
    }
    if !(a.fmin.is_finite() && a.fmin > 0.0 && a.fmax.is_finite() && a.fmax > a.fmin) {
        return Err(CliError::Input(format!(
            "--fmin {} --fmax {}: expected 0 < fmin < fmax (finite, Hz)",
            a.fmin, a.fmax
        )));
    }
    if a.count == 0 {
        return Err(CliError::Input("--count: expected at least 1".into()));
    }
    Ok(frequency_range(
        a.fmin,
        a.fmax,
        a.count,
        a.spacing == Spacing::Log,
    ))
}

fn thread_pool(jobs: Option<usize>) -> Result<rayon::ThreadPool, CliError> {
    if jobs == Some(0) {
        return Err(CliError::Input("--jobs: expected at least 1".into()));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()
        .map_err(|e| CliError::Failed(format!("cannot start worker threads: {e}")))
}

/// Runs `ballast receptance`.
pub fn run_receptance(a: ReceptanceArgs) -> Result<(), CliError> {
    let mut params = load_params(a.params.as_deref())?;
    let freqs = frequencies(&a)?;
    // The rail mesh follows the highest frequency unless the parameter file sets it (as
    // in a receptance study; `default_rail_elements_per_bay`).
    let mesh_set = match &a.params {
        Some(path) => std::fs::read(path).is_ok_and(|b| {
            crate::model::params_file::file_sets(&b, "layout.rail_elements_per_bay")
        }),
        None => false,
    };
    if !mesh_set {
        params.layout.rail_elements_per_bay = default_rail_elements_per_bay(&freqs, &[a.direction]);
    }
    let pool = thread_pool(a.jobs)?;
    let mut kinds = a.sleeper.clone();
    kinds.dedup();
    if kinds.is_empty() {
        return Err(CliError::Input(
            "--sleeper: expected at least one model".into(),
        ));
    }
    let load = LoadCase {
        direction: a.direction,
        position: a.position,
        rails: a.rails,
    };
    if !(a.tolerance.is_finite() && a.tolerance > 0.0 && a.tolerance < 1.0) {
        return Err(CliError::Input(format!(
            "--tolerance {}: expected a number > 0 and < 1 (the relative error bound)",
            a.tolerance
        )));
    }
    let opts = SweepOptions {
        method: a.method,
        tolerance: a.tolerance,
    };
    let mut results = Vec::new();
    for &kind in &kinds {
        let t0 = Instant::now();
        let model = TrackModel::build_with_kind(&params, kind)
            .map_err(|errs| CliError::Input(InvalidParam::describe_all(&errs)))?;
        if a.export_matrices {
            export_matrices(&model, &a.out.join(format!("matrices_{kind}")))?;
        }
        let mut s = pool
            .install(|| sweep(&model, &[load], &freqs, &opts))
            .map_err(|e| CliError::Failed(format!("{kind} sleepers: {e}")))?;
        eprintln!(
            "{kind:>5} sleepers: {} DOF ({} rail elements a bay), {} frequencies in {:.1} s ({})",
            model.ndof(),
            params.layout.rail_elements_per_bay,
            freqs.len(),
            t0.elapsed().as_secs_f64(),
            describe_stats(&s.stats, a.tolerance)
        );
        results.push((kind, s.receptances.remove(0)));
    }
    let table = a.out.join("receptance.parquet");
    let mut df = receptance_frame(&results)?;
    let meta = vec![
        ("ballast_version", env!("CARGO_PKG_VERSION").to_string()),
        ("parameters_toml", params.to_toml_string()),
    ];
    write_parquet(&table, &mut df, RECEPTANCE_UNITS, &meta)
        .map_err(|e| CliError::Failed(e.to_string()))?;
    eprintln!("wrote {}", table.display());
    if !a.no_plot {
        for path in plot_receptance(&a.out, &results)? {
            eprintln!("wrote {}", path.display());
        }
    }
    Ok(())
}

/// One line on what a sweep did, for the command's log.
pub fn describe_stats(s: &crate::solve::receptance::SweepStats, tolerance: f64) -> String {
    match s.method {
        Method::Direct => format!("direct: {} factorisations", s.factorisations),
        Method::Reduced => {
            let mut t = format!(
                "reduced: {} factorisations, {} expansion points, {} basis vectors, reduced \
                 models up to {}, largest error estimate {:.1e} (tolerance {tolerance:.0e})",
                s.factorisations,
                s.expansion_points_hz.len(),
                s.vectors,
                s.basis_size,
                s.max_estimate
            );
            if !s.fallback_hz.is_empty() {
                t.push_str(&format!(
                    "; {} frequencies solved directly, their reduced estimate above the \
                     tolerance",
                    s.fallback_hz.len()
                ));
            }
            t
        }
    }
}

/// The receptance table of the `receptance` command: keyed by sleeper type.
fn receptance_frame(results: &[(SleeperKind, Receptance)]) -> Result<DataFrame, CliError> {
    let labelled: Vec<(String, &Receptance)> = results
        .iter()
        .map(|(k, r)| (k.name().to_string(), r))
        .collect();
    receptance_rows("sleeper", &labelled).map_err(|e| CliError::Failed(e.to_string()))
}

fn plot_receptance(
    out: &Path,
    results: &[(SleeperKind, Receptance)],
) -> Result<Vec<PathBuf>, CliError> {
    let mut written = Vec::new();
    let Some((_, first)) = results.first() else {
        return Ok(written);
    };
    let load = first.load;
    for probe in &first.probes {
        let series: Vec<Series> = results
            .iter()
            .filter_map(|(kind, r)| {
                r.curve(probe).map(|c| Series {
                    name: format!("{kind} sleeper"),
                    x: r.frequencies.clone(),
                    y: c.iter().map(|v| v.norm()).collect(),
                })
            })
            .collect();
        let what = match *probe {
            "rail" => "rail, driving point",
            "sleeper_centroid" => "sleeper centroid",
            _ => "sleeper under the rail seat",
        };
        let title = format!(
            "{} receptance, {what}; load at {} on {} rail(s)",
            load.direction.name(),
            load.position.name(),
            load.rails.name()
        );
        let stem = out.join(format!(
            "receptance_{}_{}_{}",
            load.direction.name(),
            load.position.name(),
            probe
        ));
        let spec = PlotSpec {
            title: &title,
            x_label: "frequency (Hz)",
            y_label: "receptance magnitude (m/N)",
            x_scale: Scale::Log,
            y_scale: Scale::Log,
        };
        let paths =
            line_plot(&stem, &spec, &series).map_err(|e| CliError::Failed(e.to_string()))?;
        written.extend(paths);
    }
    Ok(written)
}

/// Writes M, C, K, the structural damping and the DOF map of `model` into `dir`.
pub fn export_matrices(model: &TrackModel, dir: &Path) -> Result<(), CliError> {
    let sys = &model.matrices;
    let comment = format!(
        "ballast {} track, {} sleepers, sleeper model {}; DOF names in dofs.csv",
        env!("CARGO_PKG_VERSION"),
        model.params.layout.sleepers,
        model.params.sleeper.kind
    );
    let fail = |e: std::io::Error| CliError::Failed(format!("writing {}: {e}", dir.display()));
    for (name, m) in [
        ("K", sys.stiffness()),
        ("M", sys.mass()),
        ("C", sys.damping()),
        ("K_loss", sys.structural_damping()),
    ] {
        write_matrix_market(&dir.join(format!("{name}.mtx")), m.as_ref(), true, &comment)
            .map_err(fail)?;
    }
    let mut csv = Vec::new();
    model.dofs.write_csv(&mut csv).map_err(fail)?;
    write_bytes_atomic(&dir.join("dofs.csv"), &csv).map_err(fail)?;
    write_bytes_atomic(
        &dir.join("parameters.toml"),
        model.params.to_toml_string().as_bytes(),
    )
    .map_err(fail)?;
    Ok(())
}

/// Runs `ballast matrices`.
pub fn run_matrices(a: MatricesArgs) -> Result<(), CliError> {
    let params = load_params(a.params.as_deref())?;
    let model = TrackModel::build_with_kind(&params, a.sleeper)
        .map_err(|errs| CliError::Input(InvalidParam::describe_all(&errs)))?;
    export_matrices(&model, &a.out)?;
    eprintln!(
        "wrote K.mtx, M.mtx, C.mtx, K_loss.mtx, dofs.csv ({} DOF) to {}",
        model.ndof(),
        a.out.display()
    );
    Ok(())
}
