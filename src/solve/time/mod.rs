//! Time-domain simulation: the vehicle running over the irregular track, coupled through
//! wheel–rail contact, integrated with Houbolt's method (or Newmark's, for comparison).
//!
//! # The run
//!
//! The vehicle moves at constant speed V. Its model ([`crate::model::vehicle`]) lives in a
//! frame moving with it; wheel i is at `x_i(t) = c₀ + a_i + V t` along the track (a_i its
//! nominal offset, the small longitudinal perturbation of the bodies is neglected in
//! locating the contact). [`run`] says where it starts, how far it goes and on which
//! track model: a window of `time.window` sleepers that travels with the vehicle
//! ([`window`]; the default), or the finite track of `layout.sleepers` (`time.track =
//! "finite"`).
//!
//! **Start.** The case starts in the static equilibrium of the coupled system under
//! gravity on smooth track (nonlinear Hertz contact, solved by Newton with the track's
//! static flexibility at the eight contact points), with zero velocities: Houbolt's
//! `x(−Δt) = x(−2Δt) = x(0)` is then consistent (PHYSICS.md §6). The irregularity is
//! ramped in over the first `time.lead_in` of travel (a cosine ramp on its amplitude), so
//! the start causes no jolt.
//!
//! **Step.** The track's and the vehicle's effective matrices `αM + γC + K` are constant:
//! the track's is factorised once per case (sparse Cholesky, `Par::Seq`), the vehicle's
//! inverted once. The contact forces enter both as loads; the Newton iteration of
//! [`coupled`] finds forces that satisfy the contact law with the exact new state. Each
//! step: (1) move the window if the vehicle has advanced a bay ([`window`]); (2) the
//! history right-hand sides and the contact points; (3) the contact iteration around
//! **one track solve** ([`track::TrackSystem::solve`], the only call that touches the
//! factor); (4) accept, record.
//!
//! **Outputs, streamed.** Nothing is kept per step: each step's recorded signals go
//! through [`stream::OutputPipeline`] (low-pass, maxima, PSDs), [`sections::Sections`]
//! and the caller's [`Observer`] (the MCAP log is written while the run goes on), and the
//! track state into [`envelope::Envelope`]. Memory is bounded by the window and the
//! filters, not by the run's length.
//!
//! **No allocation of state in the step loop**: every vector of a case is allocated before
//! it (the lock-step driver keeps a few short per-step lists of its members).
//!
//! **Lock step.** A case is a [`CaseRun`] on a [`lockstep::SharedTrack`]; [`simulate_with`]
//! runs a batch of one, [`lockstep::simulate_batch`] several cases that share a track, their
//! history right-hand sides, free head displacements and track solves each in one
//! interleaved pass per step, with the same bits as alone.

// Numeric kernels over parallel arrays (wheels, DOFs, pattern entries): index loops read
// more plainly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

pub mod coupled;
pub mod envelope;
pub mod lockstep;
mod newton;
pub mod options;
pub mod run;
pub mod scheme;
pub mod sections;
pub mod signals;
mod simd;
pub mod stream;
pub mod track;
pub mod vehicle;
pub mod window;

use crate::fem::dofmap::Side;
use crate::model::contact::{ContactModel, ContactParams, WheelsetGeometry};
use crate::model::irregularity::Profile;
use crate::model::irregularity::combined::{BuildOptions, Irregularity};
use crate::model::irregularity::measured::read_measured_csv;
use crate::model::irregularity::spec::SpecTerm;
use crate::model::params::{InvalidParam, TrackParams};
use crate::model::track::TrackModel;
use crate::model::vehicle::{N_DOF, VehicleModel, VehicleParams, VehicleVector};
use crate::solve::statics::StaticSolver;
use coupled::{WheelsetKinematics, wheelset_forces};
use envelope::{Envelope, EnvelopeRow};
pub use lockstep::simulate_batch;
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use newton::{Jacobian, WheelForces, newton};
pub use options::TimeOptions;
pub use run::{PROBE_CLEARANCE, RunPlan, plan_run, run_window};
use sections::{SectionRow, Sections};
use signals::idx;
use std::time::{Duration, Instant};
use stream::{OutputPipeline, RecordSink, StreamSummary};
use track::RailPoint;
use vehicle::VehicleStepper;
use window::TrackWindow;

/// Why a simulation failed.
#[derive(Debug, thiserror::Error)]
pub enum TimeError {
    /// Invalid parameters.
    #[error("invalid parameters: {0}")]
    Invalid(String),
    /// The run does not fit (a finite track too short, a window too short for the vehicle,
    /// a distance too short or beyond the measured profile).
    #[error("{0}")]
    Run(InvalidParam),
    /// The irregularity cannot be built.
    #[error("irregularity: {0}")]
    Irregularity(String),
    /// A matrix is not positive definite.
    #[error("{0}")]
    Singular(String),
    /// The static equilibrium was not found.
    #[error("static equilibrium did not converge: {0}")]
    Static(String),
    /// The contact iteration did not converge within a step.
    #[error(
        "contact iteration did not converge at step {step} (t = {time_s:.5} s): residual {residual:.3e} N after {iterations} track solves"
    )]
    NotConverged {
        /// Step number.
        step: usize,
        /// Time, s.
        time_s: f64,
        /// Final residual, N.
        residual: f64,
        /// Track solves.
        iterations: usize,
    },
    /// The state became non-finite.
    #[error("the solution diverged (non-finite values) at step {step} (t = {time_s:.5} s)")]
    Diverged {
        /// Step number.
        step: usize,
        /// Time, s.
        time_s: f64,
    },
    /// The observer (e.g. the MCAP log) failed.
    #[error("{0}")]
    Observer(String),
    /// The case's code panicked (a bug): the case fails, the others of its batch go on.
    #[error("panicked: {0}")]
    Panicked(String),
}

/// Everything a run needs.
#[derive(Debug, Clone)]
pub struct TimeInput<'a> {
    /// The track.
    pub track: &'a TrackParams,
    /// The vehicle.
    pub vehicle: &'a VehicleParams,
    /// The contact.
    pub contact: &'a ContactParams,
    /// The solver options.
    pub options: &'a TimeOptions,
    /// Seed of the irregularity.
    pub seed: u64,
}

/// Watches a run: every complete output record as it is produced (in step order, a
/// bounded delay after its step), and the progress.
pub trait Observer {
    /// The record of step `step` at time `t`: every output signal
    /// ([`signals::output_signals`] order).
    ///
    /// # Errors
    /// A message; the run stops with [`TimeError::Observer`].
    fn sample(&mut self, step: usize, t: f64, values: &[f64]) -> Result<(), String> {
        let _ = (step, t, values);
        Ok(())
    }

    /// The vehicle has travelled `travelled` of `distance` m (called every
    /// [`PROGRESS_STEPS`] steps and at the end).
    fn progress(&mut self, travelled: f64, distance: f64) {
        let _ = (travelled, distance);
    }

    /// Rows of the envelope closed so far (sleepers the vehicle has left, in track order),
    /// offered every [`ENVELOPE_CHUNK`] rows while the case runs. An observer that stores
    /// them elsewhere (the runner writes them into the case's part file) takes them out of
    /// `rows`, so that a long run does not hold them; those left are in
    /// [`TimeResult::envelope`] with the rest, after them in track order. The default
    /// leaves them.
    ///
    /// # Errors
    /// A message; the run stops with [`TimeError::Observer`].
    fn envelope(&mut self, rows: &mut Vec<envelope::EnvelopeRow>) -> Result<(), String> {
        let _ = rows;
        Ok(())
    }

    /// How many closed envelope rows to gather before offering them to
    /// [`Self::envelope`]. Default [`ENVELOPE_CHUNK`].
    fn envelope_chunk(&self) -> usize {
        ENVELOPE_CHUNK
    }
}

/// Steps between two [`Observer::progress`] calls.
pub const PROGRESS_STEPS: usize = 1000;

/// Envelope rows gathered before they are offered to [`Observer::envelope`]: 1 024 rows
/// (~0.25 MB, ~610 m of track at 0.6 m sleeper spacing), so that a run of a kilometre
/// already holds no more than that.
pub const ENVELOPE_CHUNK: usize = 1024;

/// An observer that watches nothing.
pub struct NoObserver;

impl Observer for NoObserver {}

/// An observer that keeps every record: the whole time history in memory. For tests and
/// short runs only (65 values a step).
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    /// Time of each step, s.
    pub time: Vec<f64>,
    /// Per output signal ([`signals::output_signals`] order), its value at each step.
    pub series: Vec<Vec<f64>>,
}

impl Observer for Recorder {
    fn sample(&mut self, step: usize, t: f64, values: &[f64]) -> Result<(), String> {
        if self.series.is_empty() {
            self.series = vec![Vec::new(); values.len()];
        }
        debug_assert_eq!(step, self.time.len());
        self.time.push(t);
        for (s, &v) in self.series.iter_mut().zip(values) {
            s.push(v);
        }
        Ok(())
    }
}

/// Wall-time split of a run.
#[derive(Debug, Clone, Copy, Default)]
pub struct Timing {
    /// Assembly, factorisation, static start.
    pub setup: Duration,
    /// Track forward/back substitutions.
    pub solve: Duration,
    /// Contact law, Newton iterations, flexibilities.
    pub contact: Duration,
    /// History right-hand sides, vehicle step, window shifts.
    pub bookkeeping: Duration,
    /// The outputs: probes, low-pass, maxima, PSDs, sections, envelope, the observer.
    pub outputs: Duration,
}

/// The result of a run.
#[derive(Debug, Clone)]
pub struct TimeResult {
    /// Where the vehicle ran, on which track model.
    pub plan: RunPlan,
    /// Steps integrated.
    pub steps: usize,
    /// First step of the analysis window (maxima, PSDs, envelope, sections): where the
    /// vehicle has travelled `lead_in + run_up`.
    pub analysis_start: usize,
    /// Maxima and PSDs of every output signal over the analysis window.
    pub summary: StreamSummary,
    /// One row per sleeper passed (track order).
    pub envelope: Vec<EnvelopeRow>,
    /// The section statistics, in track order.
    pub sections: Vec<SectionRow>,
    /// Track solves, in all.
    pub solves: usize,
    /// Most track solves in one step.
    pub max_solves_per_step: usize,
    /// Window shifts done.
    pub shifts: usize,
    /// The static wheel load, N.
    pub static_wheel_load: f64,
    /// Track DOFs.
    pub track_dofs: usize,
    /// Nonzeros of the effective matrix's Cholesky factor.
    pub factor_nonzeros: usize,
    /// Time split.
    pub timing: Timing,
    /// The static equilibrium's wheel loads, N.
    pub static_loads: [f64; 8],
    /// The static equilibrium's rail-head vertical displacement under each wheel, m.
    pub static_rail_deflection: [f64; 8],
}

/// Wheel k (0 … 7): wheelset k/2, left for even k.
fn side_of(k: usize) -> Side {
    if k.is_multiple_of(2) {
        Side::Left
    } else {
        Side::Right
    }
}

/// Passes the pipeline's records on to the caller's observer.
struct ToObserver<'o>(&'o mut dyn Observer);

impl RecordSink for ToObserver<'_> {
    fn record(&mut self, step: usize, t: f64, values: &[f64]) -> Result<(), String> {
        self.0.sample(step, t, values)
    }
}

/// The track positions (first and last row) covered by the measured profiles of the
/// irregularity specification, if it has any.
fn measured_extent(opts: &TimeOptions) -> Result<Option<(f64, f64)>, TimeError> {
    let Some(spec) = opts
        .try_irregularity_spec()
        .map_err(TimeError::Irregularity)?
    else {
        return Ok(None);
    };
    let mut extent: Option<(f64, f64)> = None;
    for t in &spec.terms {
        if let SpecTerm::Measured(p) = t {
            let m = read_measured_csv(p).map_err(|e| TimeError::Irregularity(e.to_string()))?;
            let (a, b) = m.range();
            extent = Some(match extent {
                None => (a, b),
                Some((x, y)) => (x.min(a), y.max(b)),
            });
        }
    }
    Ok(extent)
}

/// Runs one case, keeping nothing but its summaries.
///
/// # Errors
/// As [`simulate_with`].
pub fn simulate(input: &TimeInput<'_>) -> Result<TimeResult, TimeError> {
    simulate_with(input, &mut NoObserver)
}

/// Runs one case and keeps its whole time history ([`Recorder`]): for tests and short
/// runs.
///
/// # Errors
/// As [`simulate_with`].
pub fn simulate_recorded(input: &TimeInput<'_>) -> Result<(TimeResult, Recorder), TimeError> {
    let mut rec = Recorder::default();
    let r = simulate_with(input, &mut rec)?;
    Ok((r, rec))
}

/// Runs one case; `observer` sees every output record as it is produced. (A batch of
/// one: [`lockstep::simulate_batch`].)
///
/// # Errors
/// [`TimeError`]: invalid parameters, a run that does not fit, an unbuildable
/// irregularity, a singular matrix, a step that does not converge, divergence, a failing
/// observer.
pub fn simulate_with(
    input: &TimeInput<'_>,
    observer: &mut dyn Observer,
) -> Result<TimeResult, TimeError> {
    let mut obs: [&mut dyn Observer; 1] = [observer];
    lockstep::simulate_batch(std::slice::from_ref(input), &mut obs)
        .pop()
        .expect("one result")
}

/// What decides a time case's track effective matrix `αM + γC + K`: the resolved track
/// parameters with the track model's sleepers (the window's, or the finite track's), the
/// scheme and the time step. Cases with equal keys can share one factor
/// ([`lockstep`]); nothing else of a case (irregularity, vehicle, contact, speed,
/// distance, outputs) enters the matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackKey {
    /// The track parameters, `layout.sleepers` set to the track model's.
    pub track: TrackParams,
    /// The scheme.
    pub scheme: options::Scheme,
    /// The time step, s.
    pub dt: f64,
}

impl TrackKey {
    /// The key of a case on `track` with `opts`, whose run is `plan`.
    pub fn of(track: &TrackParams, opts: &TimeOptions, plan: &RunPlan) -> Self {
        let mut track = track.clone();
        track.layout.sleepers = plan.sleepers;
        Self {
            track,
            scheme: opts.scheme,
            dt: opts.dt,
        }
    }
}

/// A case's own set-up before its track: the vehicle, the contact law, the run.
pub(crate) struct Prologue {
    veh: VehicleModel,
    law: ContactModel,
    offsets: Vec<f64>,
    plan: RunPlan,
    started: Instant,
}

/// The vehicle, the contact law and the run of `input`, and the key of its track.
pub(crate) fn prologue(input: &TimeInput<'_>) -> Result<(Prologue, TrackKey), TimeError> {
    let started = Instant::now();
    let opts = input.options;
    input
        .vehicle
        .validate()
        .map_err(|e| TimeError::Invalid(e.join("; ")))?;
    let veh = VehicleModel::build(input.vehicle);
    let law = ContactModel::new(input.contact).map_err(|e| TimeError::Invalid(e.join("; ")))?;
    let offsets: Vec<f64> = veh.wheelsets.iter().map(|w| w.x).collect();
    let profile = measured_extent(opts)?;
    let plan = plan_run(opts, &input.track.layout, &offsets, profile).map_err(TimeError::Run)?;
    let key = TrackKey::of(input.track, opts, &plan);
    Ok((
        Prologue {
            veh,
            law,
            offsets,
            plan,
            started,
        },
        key,
    ))
}

/// One case's run on a shared track ([`lockstep::SharedTrack`]), advanced a step at a
/// time: [`Self::begin_step`] (window, history, contact prediction, the first track
/// right-hand side), then the caller's track solve and [`Self::after_solve`] until it
/// returns true, then [`Self::end_step`]; at the end [`Self::finish`].
pub(crate) struct CaseRun<'a> {
    shared: &'a lockstep::SharedTrack,
    opts: &'a TimeOptions,
    observer: &'a mut dyn Observer,
    plan: RunPlan,
    veh: VehicleModel,
    law: ContactModel,
    tread: WheelsetGeometry,
    offsets: Vec<f64>,
    irregularity: Option<Irregularity>,
    irr_step: f64,
    t_rows: [SMatrix<f64, 3, 6>; 8],
    stat_loads: [f64; 8],
    stat_rail_z: [f64; 8],
    win: TrackWindow,
    trk: track::TrackState,
    vst: VehicleStepper,
    gt: [SMatrix<f64, N_DOF, 3>; 8],
    p0: f64,
    pipeline: OutputPipeline,
    sections: Sections,
    env: Envelope,
    raw: Vec<f64>,
    forces: WheelForces,
    f_prev: WheelForces,
    f_base: WheelForces,
    f_try: WheelForces,
    d_base: WheelForces,
    vh_rail: [[f64; 3]; 8],
    a_blocks: [[SMatrix<f64, 3, 3>; 8]; 8],
    jacobian: Jacobian,
    have_base: bool,
    /// The step being computed (0 = the static start, recorded).
    step: usize,
    /// Track solves of this step.
    solves: usize,
    solves_total: usize,
    max_solves: usize,
    points: [RailPoint; 8],
    irr: [[f64; 3]; 8],
    xs: [f64; 8],
    timing: Timing,
}

impl<'a> CaseRun<'a> {
    /// Sets the case up on `shared` (whose key is the case's): contact geometry,
    /// irregularity, static equilibrium, steppers, outputs; records step 0.
    pub(crate) fn new(
        input: &'a TimeInput<'a>,
        pro: Prologue,
        shared: &'a lockstep::SharedTrack,
        observer: &'a mut dyn Observer,
    ) -> Result<Self, TimeError> {
        let Prologue {
            veh,
            law,
            offsets,
            plan,
            started,
        } = pro;
        let opts = input.options;
        let model = &shared.model;
        let geo = &shared.geo;
        // The contact geometry (the profile table is built here, once per case).
        let seat_offset = model.params.sleeper.rail_seat_offset;
        let tread = law
            .geometry(
                input.contact,
                seat_offset,
                input.vehicle.wheel_radius,
                veh.static_wheel_load(),
                opts.base_dir_or_cwd(),
            )
            .map_err(|e| TimeError::Invalid(format!("contact geometry: {e}")))?;
        let win = TrackWindow::new(model, plan.origin0, plan.centre_lo);
        // Irregularity along the track (x from 0).
        let irregularity: Option<Irregularity> = match opts.try_irregularity_spec() {
            Err(e) => return Err(TimeError::Irregularity(e)),
            Ok(None) => None,
            Ok(Some(spec)) => {
                let mut b = BuildOptions::defaults_for(&spec, Some(plan.extent_end + 1.0));
                b.seed = input.seed;
                b.taper_m = 0.0;
                let irr = spec
                    .build(&b)
                    .map_err(|e| TimeError::Irregularity(e.to_string()))?;
                Some(irr)
            }
        };
        let irr_step = irregularity.as_ref().map_or(0.01, |i| i.step_m);
        // Contact geometry: wheel k on the rail of its side.
        let lateral = |k: usize| tread.contact_lateral(side_of(k), seat_offset);
        let t_rows: [SMatrix<f64, 3, 6>; 8] =
            std::array::from_fn(|k| veh.wheelsets[k / 2].contact_row(lateral(k)));
        let first = |k: usize| veh.wheelsets[k / 2].first_dof;
        // Static equilibrium.
        let points0: [RailPoint; 8] = {
            let c = plan.centre_at(0);
            std::array::from_fn(|k| geo.point(side_of(k), win.relative(c + offsets[k / 2])))
        };
        let stat = static_equilibrium(model, &veh, &law, &tread, &points0, &t_rows, &first)?;
        // Steppers: the track's state on the shared operators.
        let coef = shared.coef;
        let trk = shared.system.state(coef, &stat.x_track);
        let vst = VehicleStepper::new(&veh, coef, &stat.x_vehicle);
        // G_V Tᵀ of each wheel: the vehicle's response to a unit contact force.
        let gt: [SMatrix<f64, N_DOF, 3>; 8] = std::array::from_fn(|k| {
            let mut m = SMatrix::<f64, N_DOF, 3>::zeros();
            let tt = t_rows[k].transpose();
            for c in 0..3 {
                for r in 0..N_DOF {
                    let mut s = 0.0;
                    for j in 0..6 {
                        s += vst.g[(r, first(k) + j)] * tt[(j, c)];
                    }
                    m[(r, c)] = s;
                }
            }
            m
        });
        // Outputs.
        let p0 = veh.static_wheel_load();
        let (steps, dt, speed, c0) = (plan.steps, plan.dt, plan.speed, plan.c0);
        let analysis_start = plan.analysis_start;
        let pipeline = OutputPipeline::new(
            steps,
            dt,
            opts.lowpass,
            analysis_start,
            opts.psd_segment_steps(),
        );
        let sections = Sections::new(opts.section_length, c0, speed * dt, steps, analysis_start);
        let rows = (plan.distance / plan.spacing).ceil() as usize + plan.sleepers + 2;
        let passage = envelope::Passage {
            c0,
            step_m: speed * dt,
            half: plan.passage_half,
        };
        let env = Envelope::new(
            model,
            win.first,
            dt,
            opts.lowpass,
            analysis_start,
            passage,
            rows,
        );
        let mut forces = [[0.0f64; 3]; 8];
        for k in 0..8 {
            forces[k] = [0.0, 0.0, -stat.loads[k]];
        }
        let mut run = Self {
            shared,
            opts,
            observer,
            veh,
            law,
            tread,
            offsets,
            irregularity,
            irr_step,
            t_rows,
            stat_loads: stat.loads,
            stat_rail_z: stat.rail_z,
            win,
            trk,
            vst,
            gt,
            p0,
            pipeline,
            sections,
            env,
            raw: vec![0.0; signals::signals().len()],
            forces,
            f_prev: forces,
            f_base: [[0.0; 3]; 8],
            f_try: [[0.0; 3]; 8],
            d_base: [[0.0; 3]; 8],
            vh_rail: [[0.0; 3]; 8],
            a_blocks: [[SMatrix::<f64, 3, 3>::zeros(); 8]; 8],
            jacobian: Jacobian::default(),
            have_base: false,
            step: 0,
            solves: 0,
            solves_total: 0,
            max_solves: 0,
            points: points0,
            irr: [[0.0; 3]; 8],
            xs: [0.0; 8],
            timing: Timing::default(),
            plan,
        };
        run.xs = run.positions(0);
        let t_out = Instant::now();
        run.record(0);
        run.push_outputs(0, 0.0)?;
        run.timing.setup = started.elapsed();
        run.timing.outputs += t_out.elapsed();
        Ok(run)
    }

    /// Adds the case's share of the batch's set-up (its prologue and the shared track).
    pub(crate) fn add_setup(&mut self, d: Duration) {
        self.timing.setup += d;
    }

    /// Adds the case's share of a batched track solve.
    pub(crate) fn add_solve_time(&mut self, d: Duration) {
        self.timing.solve += d;
    }

    /// Wheel positions along the track at step n.
    fn positions(&self, n: usize) -> [f64; 8] {
        std::array::from_fn(|k| self.plan.centre_at(n) + self.offsets[k / 2])
    }

    /// The irregularity (vertical, lateral, lateral slope) under a wheel at `x` on `side`,
    /// ramped in over the lead-in.
    fn irr_at(&self, x: f64, travelled: f64, side: Side) -> [f64; 3] {
        let Some(irr) = &self.irregularity else {
            return [0.0; 3];
        };
        let lead_in = self.opts.lead_in;
        let ramp = if lead_in <= 0.0 || travelled >= lead_in {
            1.0
        } else {
            0.5 * (1.0 - (std::f64::consts::PI * travelled / lead_in).cos())
        };
        let s = x + irr.origin_m;
        let v = irr.at(s);
        let h = 0.5 * self.irr_step;
        let (vp, vm) = (irr.at(s + h), irr.at(s - h));
        let (iv, il) = match side {
            Side::Left => (0, 2),
            Side::Right => (1, 3),
        };
        [
            ramp * v[iv],
            ramp * v[il],
            ramp * (vp[il] - vm[il]) / (2.0 * h),
        ]
    }

    /// The track's work vector: the loaded right-hand side before a solve, its solution
    /// after.
    pub(crate) fn work_mut(&mut self) -> &mut [f64] {
        &mut self.trk.work
    }

    /// Starts the next step (phase A): moves the window, places the contact points and
    /// looks up the irregularity. Returns false when the run is complete (no step left).
    /// Then the caller forms the history right-hand side ([`TrackSystem::prepare_states`]
    /// of [`Self::track_mut`], in lock step with the batch), calls [`Self::predict`], gives
    /// the free head displacements to [`Self::start_iteration`], and solves.
    ///
    /// [`TrackSystem::prepare_states`]: track::TrackSystem::prepare_states
    pub(crate) fn begin_step(&mut self) -> Result<bool, TimeError> {
        if self.step >= self.plan.steps {
            return Ok(false);
        }
        self.step += 1;
        let step = self.step;
        let geo = &self.shared.geo;
        let t = step as f64 * self.plan.dt;
        let tb = Instant::now();
        // (1) The window follows the vehicle.
        while self.win.due(self.plan.centre_at(step)) {
            let leaving = self.win.first;
            self.win.map.apply_history(&mut self.trk.hist);
            self.win.advance();
            self.env.shift(
                leaving,
                self.win.first + self.plan.sleepers as i64 - 1,
                step,
            );
        }
        if self.env.rows.len() >= self.observer.envelope_chunk().max(1) {
            self.observer
                .envelope(&mut self.env.rows)
                .map_err(TimeError::Observer)?;
        }
        // (2) Contact points (window-relative), irregularity (absolute).
        self.xs = self.positions(step);
        let travelled = self.plan.speed * t;
        let (xs, win) = (self.xs, &self.win);
        self.points = std::array::from_fn(|k| geo.point(side_of(k), win.relative(xs[k])));
        self.irr = std::array::from_fn(|k| self.irr_at(xs[k], travelled, side_of(k)));
        self.timing.bookkeeping += tb.elapsed();
        Ok(true)
    }

    /// The track state, for the batch's history right-hand side.
    pub(crate) fn track_mut(&mut self) -> &mut track::TrackState {
        &mut self.trk
    }

    /// The track's history right-hand side of this step (after the batch's
    /// `prepare_states`).
    pub(crate) fn rhs_hist(&self) -> &[f64] {
        &self.trk.rhs_hist
    }

    /// This step's contact points.
    pub(crate) fn points(&self) -> &[RailPoint; 8] {
        &self.points
    }

    /// Adds the case's share of the batch's history right-hand side.
    pub(crate) fn add_bookkeeping_time(&mut self, d: Duration) {
        self.timing.bookkeeping += d;
    }

    /// Adds the case's share of the batch's free head displacements.
    pub(crate) fn add_contact_time(&mut self, d: Duration) {
        self.timing.contact += d;
    }

    /// Phase B, after the history right-hand side: the vehicle's history, the rails'
    /// history velocities, the flexibilities between the wheels, the force predictor.
    pub(crate) fn predict(&mut self) {
        let flex = &self.shared.flex;
        let tb = Instant::now();
        self.vst.prepare(&self.veh);
        for k in 0..8 {
            self.vh_rail[k] = self.trk.history_velocity(&self.points[k]);
        }
        self.timing.bookkeeping += tb.elapsed();
        let tc = Instant::now();
        // Flexibilities between the wheels of each bogie (wheels 0–3 and 4–7).
        for i in 0..8 {
            for j in 0..8 {
                self.a_blocks[i][j] = if i / 4 == j / 4 {
                    flex.between(&self.points[i], &self.points[j])
                } else {
                    SMatrix::zeros()
                };
            }
        }
        // Predictor: linear extrapolation of the forces.
        for k in 0..8 {
            for c in 0..3 {
                self.f_base[k][c] = 2.0 * self.forces[k][c] - self.f_prev[k][c];
            }
        }
        self.solves = 0;
        self.f_try = self.f_base;
        self.timing.contact += tc.elapsed();
    }

    /// Phase C: with the head displacements at the contacts that the history right-hand
    /// side alone produces (`free`, from the windowed K̂⁻¹ columns, `None` where the window
    /// does not fit), the first forces to try — with an estimate they already satisfy the
    /// contact law — loaded into the track right-hand side.
    pub(crate) fn start_iteration(&mut self, free: Option<[[f64; 3]; 8]>) {
        self.have_base = free.is_some();
        if let Some(d) = free {
            self.d_base = d;
            self.f_base = [[0.0; 3]; 8];
        }
        self.load();
    }

    /// (3) The contact forces to try next (Newton on the contact law around the last
    /// solve, or its estimate), loaded into the track right-hand side.
    fn load(&mut self) {
        let tc = Instant::now();
        if self.have_base {
            let mut jac = std::mem::take(&mut self.jacobian);
            let eval = |f: &[[f64; 3]; 8]| -> [[f64; 3]; 8] { self.law_forces(f) };
            let f = newton(&eval, self.f_try, self.opts.tolerance, &mut jac);
            self.f_try = f;
            self.jacobian = jac;
        }
        let f_try = self.f_try;
        let points = self.points;
        self.shared.system.load(
            &mut self.trk,
            (0..8).map(|k| {
                let f = f_try[k];
                (points[k], [-f[0], -f[1], -f[2]])
            }),
        );
        self.timing.contact += tc.elapsed();
    }

    /// Φ(F) at this step's state ([`law_forces`]).
    fn law_forces(&self, f: &[[f64; 3]; 8]) -> [[f64; 3]; 8] {
        law_forces(
            f,
            &self.f_base,
            &self.d_base,
            &self.vh_rail,
            &self.a_blocks,
            &self.gt,
            &self.t_rows,
            &self.vst,
            &self.veh,
            &self.law,
            &self.tread,
            &self.irr,
            self.plan.speed,
            self.shared.coef.gamma,
        )
    }

    /// After the track solve of the loaded right-hand side: checks the contact law with
    /// the exact state. True when the step's forces are found; false when another solve
    /// is needed (already loaded).
    ///
    /// # Errors
    /// [`TimeError::NotConverged`] after `time.max_iterations` solves.
    pub(crate) fn after_solve(&mut self) -> Result<bool, TimeError> {
        self.solves += 1;
        let tc = Instant::now();
        for k in 0..8 {
            self.d_base[k] = self.points[k].eval(&self.trk.work);
        }
        self.f_base = self.f_try;
        self.have_base = true;
        let phi = self.law_forces(&self.f_try);
        let residual = max_diff(&self.f_try, &phi);
        self.timing.contact += tc.elapsed();
        if residual <= self.opts.tolerance {
            return Ok(true);
        }
        if self.solves >= self.opts.max_iterations {
            return Err(TimeError::NotConverged {
                step: self.step,
                time_s: self.step as f64 * self.plan.dt,
                residual,
                iterations: self.solves,
            });
        }
        self.load();
        Ok(false)
    }

    /// (4) Accepts the step and records it.
    ///
    /// # Errors
    /// Divergence, a failing observer.
    pub(crate) fn end_step(&mut self) -> Result<(), TimeError> {
        let step = self.step;
        let t = step as f64 * self.plan.dt;
        let tb = Instant::now();
        self.solves_total += self.solves;
        self.max_solves = self.max_solves.max(self.solves);
        self.f_prev = self.forces;
        self.forces = self.f_try;
        // The vehicle with the accepted forces.
        let mut xv = self.vst.free;
        for k in 0..8 {
            xv += self.gt[k] * SVector::<f64, 3>::from(self.forces[k]);
        }
        self.trk.accept();
        self.vst.accept(&xv);
        if self.opts.inject_divergence_at == Some(step) {
            self.trk.hist.x[0] = f64::NAN;
        }
        if !self.trk.hist.x.iter().all(|v| v.is_finite()) || !xv.iter().all(|v| v.is_finite()) {
            return Err(TimeError::Diverged { step, time_s: t });
        }
        self.timing.bookkeeping += tb.elapsed();
        let to = Instant::now();
        self.record(step);
        self.push_outputs(step, t)?;
        if step.is_multiple_of(PROGRESS_STEPS) {
            self.observer
                .progress(self.plan.speed * t, self.plan.distance);
        }
        self.timing.outputs += to.elapsed();
        Ok(())
    }

    /// Step `n`'s record: the probe chain, the wheels, the car body; the envelope.
    fn record(&mut self, n: usize) {
        let model = &self.shared.model;
        let plan = &self.plan;
        let (x, a) = (&self.trk.hist.x, self.trk.acceleration());
        let raw = &mut self.raw;
        // The probe recorded now, if it is in the track model (at rest before it enters,
        // dropped after it leaves: 0).
        let probe = plan.probe_x(plan.probe_index(plan.centre_at(n)));
        let j = (probe / plan.spacing).round() as i64;
        let v = self
            .win
            .index_of(j)
            .map_or([0.0; 28], |i| self.env.points().values(model, i, x, &a));
        // Left rail over the sleeper, left rail at the mid-span after it, centroid, left seat.
        for (g, p) in [0usize, 2, 4, 5].into_iter().enumerate() {
            for q in 0..4 {
                raw[idx::RAIL + 4 * g + q] = v[4 * p + q];
            }
        }
        let p0 = self.p0;
        let mut p = [0.0; 8];
        let mut q = [0.0; 8];
        for k in 0..8 {
            p[k] = -self.forces[k][2];
            q[k] = self.forces[k][1];
            let o = idx::WHEEL + 4 * k;
            raw[o] = p[k];
            raw[o + 1] = q[k];
            raw[o + 2] = if p[k] > 0.01 * p0 {
                q[k].abs() / p[k]
            } else {
                0.0
            };
            raw[o + 3] = (p0 - p[k]) / p0;
        }
        raw[idx::ITERATIONS] = self.solves as f64;
        raw[idx::CAR] = self.vst.hist.a[2];
        raw[idx::CAR + 1] = self.vst.hist.a[1];
        self.env
            .update(model, self.win.first, n, x, &a, &self.xs, &p, &q);
    }

    /// Pushes the current record through the pipeline to the sections and the observer.
    fn push_outputs(&mut self, n: usize, t: f64) -> Result<(), TimeError> {
        let mut obs = ToObserver(&mut *self.observer);
        let mut sinks: [&mut dyn RecordSink; 2] = [&mut self.sections, &mut obs];
        self.pipeline
            .push(n, t, &self.raw, &mut sinks)
            .map_err(TimeError::Observer)
    }

    /// After a failure (divergence, no convergence): flushes the records still in the
    /// low-pass filter's pipeline to the observer, best effort, so that the case's log
    /// reaches the last accepted step (the filter treats it as the end of the signal).
    pub(crate) fn flush_after_failure(mut self) {
        let mut obs = ToObserver(&mut *self.observer);
        let mut sinks: [&mut dyn RecordSink; 1] = [&mut obs];
        let _ = self.pipeline.finish(&mut sinks);
    }

    /// Flushes the outputs and returns the result.
    ///
    /// # Errors
    /// A failing observer.
    pub(crate) fn finish(mut self) -> Result<TimeResult, TimeError> {
        let to = Instant::now();
        {
            let mut obs = ToObserver(&mut *self.observer);
            let mut sinks: [&mut dyn RecordSink; 2] = [&mut self.sections, &mut obs];
            self.pipeline
                .finish(&mut sinks)
                .map_err(TimeError::Observer)?;
        }
        self.sections.finish();
        self.env.finish();
        let plan = &self.plan;
        self.observer
            .progress(plan.speed * plan.steps as f64 * plan.dt, plan.distance);
        self.timing.outputs += to.elapsed();
        Ok(TimeResult {
            steps: plan.steps,
            analysis_start: plan.analysis_start,
            summary: self.pipeline.summary(),
            envelope: std::mem::take(&mut self.env.rows),
            sections: std::mem::take(&mut self.sections.rows),
            solves: self.solves_total,
            max_solves_per_step: self.max_solves,
            shifts: self.win.shifts,
            static_wheel_load: self.p0,
            track_dofs: self.shared.model.ndof(),
            factor_nonzeros: self.shared.factor_nonzeros,
            timing: self.timing,
            static_loads: self.stat_loads,
            static_rail_deflection: self.stat_rail_z,
            plan: self.plan.clone(),
        })
    }
}

fn max_diff(a: &[[f64; 3]; 8], b: &[[f64; 3]; 8]) -> f64 {
    let mut m: f64 = 0.0;
    for k in 0..8 {
        for c in 0..3 {
            m = m.max((a[k][c] - b[k][c]).abs());
        }
    }
    m
}

/// Φ(F): the contact law evaluated at the kinematics that the forces `f` produce (see
/// [`coupled`]).
#[allow(clippy::too_many_arguments)]
fn law_forces(
    f: &[[f64; 3]; 8],
    f_base: &[[f64; 3]; 8],
    d_base: &[[f64; 3]; 8],
    vh_rail: &[[f64; 3]; 8],
    a_blocks: &[[SMatrix<f64, 3, 3>; 8]; 8],
    gt: &[SMatrix<f64, N_DOF, 3>; 8],
    t_rows: &[SMatrix<f64, 3, 6>; 8],
    vst: &VehicleStepper,
    veh: &VehicleModel,
    law: &ContactModel,
    tread: &WheelsetGeometry,
    irr: &[[f64; 3]; 8],
    speed: f64,
    gamma: f64,
) -> [[f64; 3]; 8] {
    let mut xv: VehicleVector = vst.free;
    for k in 0..8 {
        xv += gt[k] * SVector::<f64, 3>::from(f[k]);
    }
    let vv = vst.velocity_of(&xv);
    let mut out = [[0.0; 3]; 8];
    for w in 0..4 {
        let fd = veh.wheelsets[w].first_dof;
        let q = xv.fixed_rows::<6>(fd).into_owned();
        let qv = vv.fixed_rows::<6>(fd).into_owned();
        let mut kin = WheelsetKinematics {
            y: q[1],
            y_rate: qv[1],
            x_rate: qv[0],
            pitch_rate: qv[4],
            roll_rate: qv[3],
            roll: q[3],
            yaw: q[5],
            yaw_rate: qv[5],
            ..Default::default()
        };
        for s in 0..2 {
            let k = 2 * w + s;
            let u = t_rows[k] * q;
            let uv = t_rows[k] * qv;
            kin.wheel[s] = [u[0], u[1], u[2]];
            kin.wheel_v[s] = [uv[0], uv[1], uv[2]];
            // d = d_base − Σ A (F − F_base) over the wheels of the bogie: the rail gets −F.
            let mut d = SVector::<f64, 3>::from(d_base[k]);
            let b0 = (k / 4) * 4;
            for kb in b0..b0 + 4 {
                let df = SVector::<f64, 3>::from(f[kb]) - SVector::<f64, 3>::from(f_base[kb]);
                d -= a_blocks[k][kb] * df;
            }
            kin.rail[s] = [d[0], d[1], d[2]];
            kin.rail_v[s] = [
                gamma * d[0] + vh_rail[k][0],
                gamma * d[1] + vh_rail[k][1],
                gamma * d[2] + vh_rail[k][2],
            ];
            kin.irr[s] = irr[k];
        }
        let r = wheelset_forces(law, tread, speed, &kin);
        out[2 * w] = r.f[0];
        out[2 * w + 1] = r.f[1];
    }
    out
}

/// The coupled static equilibrium on smooth track.
struct Static {
    x_track: Vec<f64>,
    x_vehicle: VehicleVector,
    loads: [f64; 8],
    rail_z: [f64; 8],
}

/// Newton on the vehicle DOFs and the eight normal loads, with the track's static
/// flexibility at the contact points (8 static solves). The wheelsets' longitudinal,
/// lateral, spin and yaw DOFs carry no static load but are not held by the suspension
/// alone: weak springs to the ground (1 kN/m, 1 kN·m/rad) make the system regular without
/// changing the solution (their DOFs stay exactly zero by symmetry of the loads).
fn static_equilibrium(
    model: &TrackModel,
    veh: &VehicleModel,
    law: &ContactModel,
    tread: &WheelsetGeometry,
    points: &[RailPoint; 8],
    t_rows: &[SMatrix<f64, 3, 6>; 8],
    first: &dyn Fn(usize) -> usize,
) -> Result<Static, TimeError> {
    let solver =
        StaticSolver::new(&model.matrices).map_err(|e| TimeError::Singular(e.to_string()))?;
    let n = model.ndof();
    // Track: head z-displacement at contact i under a unit downward head load at j.
    let mut cols = Vec::with_capacity(8);
    for p in points {
        let mut f = vec![0.0; n];
        p.add_load([0.0, 0.0, 1.0], &mut f);
        cols.push(solver.solve(&f));
    }
    let s = SMatrix::<f64, 8, 8>::from_fn(|i, j| points[i].eval(&cols[j])[2]);
    // Vehicle rows: z of each wheel's contact point.
    let tz: [SVector<f64, N_DOF>; 8] = std::array::from_fn(|k| {
        let mut r = SVector::<f64, N_DOF>::zeros();
        for j in 0..6 {
            r[first(k) + j] = t_rows[k][(2, j)];
        }
        r
    });
    let mut kreg = veh.k;
    for w in &veh.wheelsets {
        for d in [0, 1, 4, 5] {
            kreg[(w.first_dof + d, w.first_dof + d)] += 1e3;
        }
    }
    let p_guess = veh.static_wheel_load();
    let delta0 = tread.static_compression(law, p_guess);
    let m = N_DOF + 8;
    let mut xv = VehicleVector::zeros();
    let mut p = [p_guess; 8];
    let mut converged = false;
    for _ in 0..100 {
        let mut r = DVector::<f64>::zeros(m);
        let mut jac = DMatrix::<f64>::zeros(m, m);
        // K x − g + Σ tz_i P_i = 0  (the rail pushes the wheel up: force −P in z).
        let kx = kreg * xv;
        for i in 0..N_DOF {
            r[i] = kx[i] - veh.gravity[i];
            for j in 0..N_DOF {
                jac[(i, j)] = kreg[(i, j)];
            }
        }
        for k in 0..8 {
            for i in 0..N_DOF {
                r[i] += tz[k][i] * p[k];
                jac[(i, N_DOF + k)] = tz[k][i];
            }
        }
        // P_k − hertz(tz_k·x − Σ S_kj P_j) = 0.
        for k in 0..8 {
            let mut delta = tz[k].dot(&xv);
            for j in 0..8 {
                delta -= s[(k, j)] * p[j];
            }
            let (pk, _) = tread.static_normal_force(law, delta);
            let (_, kh) = tread.static_normal_force(law, delta.max(delta0 * 0.5));
            r[N_DOF + k] = p[k] - pk;
            for i in 0..N_DOF {
                jac[(N_DOF + k, i)] = -kh * tz[k][i];
            }
            for j in 0..8 {
                jac[(N_DOF + k, N_DOF + j)] = if j == k { 1.0 } else { 0.0 } + kh * s[(k, j)];
            }
        }
        let Some(dx) = jac.lu().solve(&(-&r)) else {
            return Err(TimeError::Static("singular Jacobian".into()));
        };
        for i in 0..N_DOF {
            xv[i] += dx[i];
        }
        for k in 0..8 {
            p[k] += dx[N_DOF + k];
        }
        if r.amax() < 1e-6 * p_guess && dx.rows(N_DOF, 8).amax() < 1e-6 * p_guess {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(TimeError::Static(format!("loads {p:?}")));
    }
    let mut f = vec![0.0; n];
    for (k, pt) in points.iter().enumerate() {
        pt.add_load([0.0, 0.0, p[k]], &mut f);
    }
    let x_track = solver.solve(&f);
    let rail_z = std::array::from_fn(|k| points[k].eval(&x_track)[2]);
    Ok(Static {
        x_track,
        x_vehicle: xv,
        loads: p,
        rail_z,
    })
}
