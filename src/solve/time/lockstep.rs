//! Cases that share a track, run in lock step through one factor (issue 14).
//!
//! A time case's track effective matrix `αM + γC + K` depends only on the track's
//! resolved parameters, the number of sleepers of its track model (the window's, or the
//! finite track's), the time step and the scheme ([`TrackKey`]). Cases that agree on these
//! — irregularity seeds and spectra, vehicle and contact parameters, speeds, distances,
//! outputs may all differ — form a batch: [`simulate_batch`] assembles and factorises the
//! track once, then advances every case step by step together. Each step, every case does
//! its own window shift, history right-hand side, contact prediction and vehicle step; the
//! track solves of all cases that need one go through **one interleaved pass** over the
//! factor ([`super::track::EffectiveFactor::solve_columns`]); a case whose contact check
//! asks for another solve gets it in the next pass of the same step, with the others that
//! ask too. A case that finishes (a shorter run) or fails (divergence, a contact iteration
//! that does not converge, a failing log, a panic) leaves the batch; the others go on.
//!
//! **Identity.** A case's arithmetic is the same whatever batch it runs in: the kernel
//! gives each column exactly the bits of a solve of it alone, and nothing else is shared
//! but read-only operators (the factor, M and C, the local flexibility, built by the same
//! code from the same parameters). So maxima, PSDs, envelopes, sections and logs are
//! bit-identical between `--batch 1` and any batch (tests/lockstep.rs).

use super::scheme::Coefficients;
use super::track::{
    BatchBuffer, EffectiveFactor, HistoryBuffer, LocalFlexibility, RailGeometry, TrackSystem,
};
use super::{CaseRun, Observer, Prologue, TimeError, TimeInput, TimeResult, TrackKey, prologue};
use crate::model::params::InvalidParam;
use crate::model::track::TrackModel;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;

/// The track operators shared by the cases of a batch: built once, only read after.
pub struct SharedTrack {
    /// The track model (of the window's or the finite track's sleepers).
    pub model: TrackModel,
    /// Where the wheels touch the rails.
    pub geo: RailGeometry,
    /// The factor and the history operators.
    pub system: TrackSystem,
    /// The local dynamic flexibility of the rails.
    pub flex: LocalFlexibility,
    /// The scheme's coefficients.
    pub coef: Coefficients,
    /// Nonzeros of the factor.
    pub factor_nonzeros: usize,
}

impl SharedTrack {
    /// Builds and factorises the track of `key`.
    ///
    /// # Errors
    /// Invalid parameters, a matrix that is not positive definite.
    pub fn build(key: &TrackKey) -> Result<Self, TimeError> {
        let model = TrackModel::build(&key.track)
            .map_err(|e| TimeError::Invalid(InvalidParam::describe_all(&e)))?;
        let coef = Coefficients::new(key.scheme, key.dt);
        let factor =
            EffectiveFactor::new(&model, coef).map_err(|e| TimeError::Singular(e.to_string()))?;
        let geo = RailGeometry::new(&model);
        let flex = LocalFlexibility::new(&model, &geo, &factor);
        let factor_nonzeros = factor.factor_nonzeros();
        let system = TrackSystem::new(&model, factor);
        Ok(Self {
            model,
            geo,
            system,
            flex,
            coef,
            factor_nonzeros,
        })
    }
}

/// A copy of a shared failure for every member of a batch (the error types carry only
/// strings here).
fn copy_error(e: &TimeError) -> TimeError {
    match e {
        TimeError::Invalid(m) => TimeError::Invalid(m.clone()),
        TimeError::Singular(m) => TimeError::Singular(m.clone()),
        TimeError::Panicked(m) => TimeError::Panicked(m.clone()),
        other => TimeError::Singular(other.to_string()),
    }
}

/// The message of a caught panic (its `&str` or `String` payload).
pub(crate) fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic".to_string()
    }
}

/// Runs `f` on a member, turning a panic into that member's error.
fn guarded<T>(f: impl FnOnce() -> Result<T, TimeError>) -> Result<T, TimeError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => Err(TimeError::Panicked(panic_text(p.as_ref()))),
    }
}

/// Runs the cases `inputs` in lock step wherever their tracks agree ([`TrackKey`]); case
/// i reports to `observers[i]`. Returns each case's result in input order: a case's
/// failure is its own.
///
/// # Panics
/// If `observers` and `inputs` differ in length.
pub fn simulate_batch(
    inputs: &[TimeInput<'_>],
    observers: &mut [&mut dyn Observer],
) -> Vec<Result<TimeResult, TimeError>> {
    assert_eq!(inputs.len(), observers.len());
    let t0 = Instant::now();
    let mut results: Vec<Option<Result<TimeResult, TimeError>>> =
        (0..inputs.len()).map(|_| None).collect();
    // Each case's own set-up before the track, and its track.
    let mut prologues: Vec<Option<(Prologue, TrackKey)>> = Vec::with_capacity(inputs.len());
    for (i, input) in inputs.iter().enumerate() {
        match guarded(|| prologue(input)) {
            Ok(p) => prologues.push(Some(p)),
            Err(e) => {
                results[i] = Some(Err(e));
                prologues.push(None);
            }
        }
    }
    // Groups of equal tracks, in input order.
    let mut groups: Vec<(TrackKey, Vec<usize>)> = Vec::new();
    for (i, p) in prologues.iter().enumerate() {
        if let Some((_, key)) = p {
            match groups.iter_mut().find(|(k, _)| k == key) {
                Some((_, members)) => members.push(i),
                None => groups.push((key.clone(), vec![i])),
            }
        }
    }
    let prologue_time = t0.elapsed() / inputs.len().max(1) as u32;
    let mut observers: Vec<Option<&mut &mut dyn Observer>> =
        observers.iter_mut().map(Some).collect();
    for (key, members) in groups {
        let ts = Instant::now();
        let shared = match guarded(|| SharedTrack::build(&key)) {
            Ok(s) => s,
            Err(e) => {
                for &i in &members {
                    results[i] = Some(Err(copy_error(&e)));
                }
                continue;
            }
        };
        let shared_time = ts.elapsed() / members.len() as u32;
        let mut runs: Vec<(usize, CaseRun<'_>)> = Vec::with_capacity(members.len());
        for &i in &members {
            let (pro, _) = prologues[i].take().expect("a prologue per member");
            let obs: &mut dyn Observer = &mut **observers[i].take().expect("an observer");
            match guarded(|| CaseRun::new(&inputs[i], pro, &shared, obs)) {
                Ok(mut r) => {
                    r.add_setup(prologue_time + shared_time);
                    runs.push((i, r));
                }
                Err(e) => results[i] = Some(Err(e)),
            }
        }
        run_lock_step(&shared, &mut runs, &mut results);
    }
    results
        .into_iter()
        .map(|r| r.expect("every case has a result"))
        .collect()
}

/// Advances `runs` together to their ends; each finished or failed run leaves with its
/// result in `results`.
fn run_lock_step<'s>(
    shared: &'s SharedTrack,
    runs: &mut Vec<(usize, CaseRun<'s>)>,
    results: &mut [Option<Result<TimeResult, TimeError>>],
) {
    let mut buf = BatchBuffer::default();
    let mut hbuf = HistoryBuffer::default();
    // Members that need a track solve in this pass.
    let mut pending: Vec<usize> = Vec::with_capacity(runs.len());
    while !runs.is_empty() {
        // Each run's step up to its first solve; finished runs leave.
        let mut failed: Vec<(usize, TimeError)> = Vec::new();
        let mut finished: Vec<usize> = Vec::new();
        pending.clear();
        for (slot, (_, r)) in runs.iter_mut().enumerate() {
            match guarded(|| r.begin_step()) {
                Ok(true) => pending.push(slot),
                Ok(false) => finished.push(slot),
                Err(e) => failed.push((slot, e)),
            }
        }
        if !pending.is_empty() {
            // The history right-hand sides: one interleaved pass over M and C.
            let tb = Instant::now();
            {
                let mut states: Vec<&mut super::track::TrackState> = runs
                    .iter_mut()
                    .enumerate()
                    .filter(|(s, _)| pending.contains(s))
                    .map(|(_, (_, r))| r.track_mut())
                    .collect();
                shared.system.prepare_states(&mut states, &mut hbuf);
            }
            let share = tb.elapsed() / pending.len() as u32;
            for &slot in &pending {
                let r = &mut runs[slot].1;
                r.add_bookkeeping_time(share);
                r.predict();
            }
            // The free head displacements at the contacts, shared by the members whose
            // wheels stand at the same points (e.g. seeds of one speed): each windowed
            // K̂⁻¹ column is loaded once for all of them.
            let tc = Instant::now();
            let mut free: Vec<Option<[[f64; 3]; 8]>> = vec![None; pending.len()];
            let mut done = vec![false; pending.len()];
            let same = |a: &[super::track::RailPoint; 8], b: &[super::track::RailPoint; 8]| {
                a.iter().zip(b).all(|(p, q)| {
                    p.side == q.side && p.elem == q.elem && p.xi.to_bits() == q.xi.to_bits()
                })
            };
            for g in 0..pending.len() {
                if done[g] {
                    continue;
                }
                let pts = *runs[pending[g]].1.points();
                let group: Vec<usize> = (g..pending.len())
                    .filter(|&h| !done[h] && same(&pts, runs[pending[h]].1.points()))
                    .collect();
                let rs: Vec<&[f64]> = group
                    .iter()
                    .map(|&h| runs[pending[h]].1.rhs_hist())
                    .collect();
                let mut d = vec![[[0.0f64; 3]; 8]; group.len()];
                let mut col = vec![[0.0f64; 3]; group.len()];
                let mut ok = true;
                for (k, p) in pts.iter().enumerate() {
                    if !shared.flex.free_heads(p, &rs, &mut col) {
                        ok = false;
                        break;
                    }
                    for (dm, c) in d.iter_mut().zip(&col) {
                        dm[k] = *c;
                    }
                }
                for (m, &h) in group.iter().enumerate() {
                    done[h] = true;
                    free[h] = ok.then_some(d[m]);
                }
            }
            let share = tc.elapsed() / pending.len() as u32;
            for (g, &slot) in pending.iter().enumerate() {
                let r = &mut runs[slot].1;
                r.add_contact_time(share);
                r.start_iteration(free[g]);
            }
        }
        // Passes of solves until every member's contact check is met.
        while !pending.is_empty() {
            let ts = Instant::now();
            {
                let mut works: Vec<&mut [f64]> = Vec::with_capacity(pending.len());
                let mut it = runs.iter_mut().enumerate();
                for &slot in &pending {
                    let (_, (_, r)) = it.find(|(s, _)| *s == slot).expect("pending member");
                    works.push(r.work_mut());
                }
                shared.system.solve_loaded(&mut works, &mut buf);
            }
            let share = ts.elapsed() / pending.len() as u32;
            let mut again = Vec::with_capacity(pending.len());
            for &slot in &pending {
                let r = &mut runs[slot].1;
                r.add_solve_time(share);
                match guarded(|| r.after_solve()) {
                    Ok(true) => {}
                    Ok(false) => again.push(slot),
                    Err(e) => failed.push((slot, e)),
                }
            }
            pending = again;
        }
        // Accept the step of every member still in.
        for (slot, (_, r)) in runs.iter_mut().enumerate() {
            if failed.iter().any(|(s, _)| *s == slot) || finished.contains(&slot) {
                continue;
            }
            if let Err(e) = guarded(|| r.end_step()) {
                failed.push((slot, e));
            }
        }
        // Members leave, from the back so that slots stay valid.
        let mut leaving: Vec<(usize, Option<TimeError>)> = failed
            .into_iter()
            .map(|(s, e)| (s, Some(e)))
            .chain(finished.into_iter().map(|s| (s, None)))
            .collect();
        leaving.sort_by_key(|(s, _)| std::cmp::Reverse(*s));
        for (slot, err) in leaving {
            let (i, r) = runs.remove(slot);
            results[i] = Some(match err {
                Some(e) => {
                    // A panic while flushing changes nothing: the case failed already.
                    let _ = guarded(|| {
                        r.flush_after_failure();
                        Ok(())
                    });
                    Err(e)
                }
                None => guarded(|| r.finish()),
            });
        }
    }
}
