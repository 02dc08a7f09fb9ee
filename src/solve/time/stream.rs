//! The outputs of a run computed while it runs, in memory bounded independently of the
//! run's length: the zero-phase low-pass filter of the accelerations applied block by
//! block ([`LowpassBank`]), the maxima ([`Extremes`]), the Welch PSDs ([`WelchStream`]),
//! and the pipeline that turns each step's recorded signals into complete output records
//! (recorded + low-pass) for them, for the section statistics and for the caller's
//! [`super::Observer`] (the MCAP log) ([`OutputPipeline`]).
//!
//! **The streaming zero-phase filter.** [`super::signals::lowpass`] runs the 4th-order
//! Butterworth forward over the whole signal, then backward (each pass settled on the
//! value it starts from). Forward is causal: it runs sample by sample, unchanged. The
//! backward pass at sample k depends on the forward output after k only through a decaying
//! impulse response: its slowest pole decays with the time constant
//! τ = 1/(2π f_c sin(π/8)) (≈ 14 samples at 300 Hz and Δt = 1e-4 s). So the backward pass
//! is run over blocks of B samples from a start L samples beyond the block's end, from
//! the steady state of the value there; the start's error has decayed by e^(−L/τ) when it
//! reaches the block. With L = 40 τ (e^(−40) ≈ 4e-18) the result equals the whole-signal
//! filter to round-off (tested), and the last block, which ends at the signal's end, is
//! computed exactly as the whole-signal filter does. Each stream holds B + L of its
//! forward outputs; the outputs are final B + L samples after their step at the latest.

use super::signals::{Quantity, output_signals, signals};
use crate::model::irregularity::welch::{PsdEstimate, WelchSegments};
use biquad::{Coefficients, ToHertz, Type};
use std::ops::Range;

/// One biquad section's coefficients, run as the `biquad` crate's transposed direct form
/// II (the same arithmetic, so the same numbers as [`super::signals::lowpass`]).
#[derive(Debug, Clone, Copy)]
struct Biquad {
    b0: f64,
    b1: f64,
    b2: f64,
    a1: f64,
    a2: f64,
}

impl Biquad {
    #[inline]
    fn run(&self, s: &mut [f64; 2], x: f64) -> f64 {
        let out = s[0] + self.b0 * x;
        s[0] = s[1] + self.b1 * x - self.a1 * out;
        s[1] = self.b2 * x - self.a2 * out;
        out
    }

    /// The state in which a constant input `u` passes unchanged through the recursion
    /// (its fixed point).
    fn steady(&self, u: f64) -> [f64; 2] {
        let y = (self.b0 + self.b1 + self.b2) / (1.0 + self.a1 + self.a2) * u;
        [y - self.b0 * u, self.b2 * u - self.a2 * y]
    }

    /// A fresh section settled on `x0` as [`super::signals::lowpass`] settles it.
    fn settled(&self, x0: f64) -> [f64; 2] {
        let mut s = [0.0; 2];
        for _ in 0..SETTLE_RUNS {
            self.run(&mut s, x0);
        }
        s
    }
}

/// Runs of the settling at the ends of the signal ([`super::signals::lowpass`]).
pub(crate) const SETTLE_RUNS: usize = 2000;

/// The two sections of the 4th-order Butterworth low-pass at `fc` Hz for samples at `fs`
/// Hz; `None` when `fc` ≥ the Nyquist frequency (no filtering).
fn butterworth(fs: f64, fc: f64) -> Option<[Biquad; 2]> {
    if fc >= fs / 2.0 {
        return None;
    }
    let qs = super::signals::butterworth_q();
    Some(qs.map(|q| {
        let c = Coefficients::<f64>::from_params(Type::LowPass, fs.hz(), fc.hz(), q)
            .expect("cut-off below Nyquist");
        Biquad {
            b0: c.b0,
            b1: c.b1,
            b2: c.b2,
            a1: c.a1,
            a2: c.a2,
        }
    }))
}

/// Samples over which the backward pass's start error decays by e^(−`taus`): `taus` time
/// constants of the filter's slowest pole (at least 16).
pub fn tail_samples(fs: f64, fc: f64, taus: f64) -> usize {
    let tau = fs / (2.0 * std::f64::consts::PI * fc * (std::f64::consts::PI / 8.0).sin());
    ((taus * tau).ceil() as usize).max(16)
}

/// Time constants of the backward pass's start for the signals (round-off: e^(−40)).
pub const EXACT_TAUS: f64 = 40.0;

/// A bank of `n` signals sampled together, filtered by the streaming zero-phase low-pass
/// (module docs).
#[derive(Debug, Clone)]
pub struct LowpassBank {
    n: usize,
    f: Option<[Biquad; 2]>,
    tail: usize,
    block: usize,
    cap: usize,
    /// Forward state of each stream: two sections.
    fwd: Vec<[[f64; 2]; 2]>,
    /// Backward state of each stream during [`Self::backward`] (scratch).
    bwd: Vec<[[f64; 2]; 2]>,
    /// Forward outputs, ring: sample k of stream i at `(k % cap)·n + i`.
    z: Vec<f64>,
    count: usize,
    emitted: usize,
    /// Outputs of the last range returned: sample k of stream i at `(k − start)·n + i`.
    out: Vec<f64>,
    out_start: usize,
}

impl LowpassBank {
    /// A bank of `n` streams at `fs` Hz, cut-off `fc` Hz, the backward start `taus` time
    /// constants before each block.
    pub fn new(n: usize, fs: f64, fc: f64, taus: f64) -> Self {
        let f = butterworth(fs, fc);
        let tail = if f.is_some() {
            tail_samples(fs, fc, taus)
        } else {
            0
        };
        let block = tail.max(1);
        let cap = block + tail;
        Self {
            n,
            f,
            tail,
            block,
            cap,
            fwd: vec![[[0.0; 2]; 2]; n],
            bwd: vec![[[0.0; 2]; 2]; n],
            z: vec![0.0; cap * n],
            count: 0,
            emitted: 0,
            out: vec![0.0; cap * n],
            out_start: 0,
        }
    }

    /// Samples held per stream (the delay of the outputs at most).
    pub fn capacity(&self) -> usize {
        self.cap
    }

    /// Starts a new signal (the bank's memory is reused).
    pub fn reset(&mut self) {
        self.count = 0;
        self.emitted = 0;
    }

    /// Samples pushed since the start.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Pushes the next sample of every stream (`x.len() == n`). Returns the samples whose
    /// outputs became final (possibly none), readable with [`Self::output`] until the next
    /// push.
    pub fn push(&mut self, x: &[f64]) -> Range<usize> {
        let n = self.n;
        let k = self.count;
        let slot = (k % self.cap) * n;
        match &self.f {
            None => {
                self.z[slot..slot + n].copy_from_slice(x);
                self.out[..n].copy_from_slice(x);
                self.count += 1;
                self.emitted = self.count;
                self.out_start = k;
                return k..k + 1;
            }
            Some(f) => {
                for (i, &xi) in x.iter().enumerate() {
                    let st = &mut self.fwd[i];
                    if k == 0 {
                        st[0] = f[0].settled(xi);
                    }
                    let y1 = f[0].run(&mut st[0], xi);
                    if k == 0 {
                        st[1] = f[1].settled(y1);
                    }
                    self.z[slot + i] = f[1].run(&mut st[1], y1);
                }
            }
        }
        self.count += 1;
        if self.count - self.emitted >= self.block + self.tail {
            let a = self.emitted;
            self.backward(a, self.count - 1, a + self.block, false);
            a..a + self.block
        } else {
            self.emitted..self.emitted
        }
    }

    /// The signal has ended: the outputs of every sample not yet final, computed as the
    /// whole-signal filter computes them at its end.
    pub fn finish(&mut self) -> Range<usize> {
        let a = self.emitted;
        if self.count == a {
            return a..a;
        }
        if self.f.is_none() {
            return a..a;
        }
        self.backward(a, self.count - 1, self.count, true);
        a..self.count
    }

    /// Backward pass from sample `e` down to `a`, keeping the outputs of `a..keep`;
    /// `exact_end`: settled as the whole-signal filter (at the signal's end), else from the
    /// steady state.
    fn backward(&mut self, a: usize, e: usize, keep: usize, exact_end: bool) {
        let f = self.f.expect("a filter");
        let (n, cap) = (self.n, self.cap);
        let (zbuf, out, bwd) = (&self.z, &mut self.out, &mut self.bwd);
        // Sample by sample across the streams (each stream's arithmetic is the same as
        // stream by stream, so the same bits): the ring is read row by row, one index
        // computation a sample, and the streams' recursions are independent lanes.
        let row = |k: usize| &zbuf[(k % cap) * n..(k % cap) * n + n];
        for (i, (st, &ze)) in bwd.iter_mut().zip(row(e)).enumerate() {
            let mut s0 = if exact_end {
                f[0].settled(ze)
            } else {
                f[0].steady(ze)
            };
            let w = f[0].run(&mut s0, ze);
            let mut s1 = if exact_end {
                f[1].settled(w)
            } else {
                f[1].steady(w)
            };
            let y = f[1].run(&mut s1, w);
            if e < keep {
                out[(e - a) * n + i] = y;
            }
            *st = [s0, s1];
        }
        for k in (a..e).rev() {
            let z = row(k);
            if k < keep {
                let o = &mut out[(k - a) * n..(k - a) * n + n];
                for ((st, &x), y) in bwd.iter_mut().zip(z).zip(o) {
                    let w = f[0].run(&mut st[0], x);
                    *y = f[1].run(&mut st[1], w);
                }
            } else {
                for (st, &x) in bwd.iter_mut().zip(z) {
                    let w = f[0].run(&mut st[0], x);
                    f[1].run(&mut st[1], w);
                }
            }
        }
        self.out_start = a;
        self.emitted = keep;
    }

    /// The outputs of sample `k` of the range last returned.
    pub fn output(&self, k: usize) -> &[f64] {
        let j = (k - self.out_start) * self.n;
        &self.out[j..j + self.n]
    }
}

/// Max |x|, min and max of a signal, accumulated sample by sample (NaN once any sample is
/// NaN, as [`super::signals::extremes`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremes {
    /// Smallest value (+∞ before the first sample).
    pub min: f64,
    /// Largest value (−∞ before the first sample).
    pub max: f64,
    nan: bool,
    samples: usize,
}

impl Default for Extremes {
    fn default() -> Self {
        Self {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            nan: false,
            samples: 0,
        }
    }
}

impl Extremes {
    /// Takes a sample.
    #[inline]
    pub fn add(&mut self, v: f64) {
        if v.is_nan() {
            self.nan = true;
        }
        self.min = self.min.min(v);
        self.max = self.max.max(v);
        self.samples += 1;
    }

    /// `(max |x|, min, max)`: zeros for no sample, NaNs after a NaN.
    pub fn get(&self) -> (f64, f64, f64) {
        if self.samples == 0 {
            (0.0, 0.0, 0.0)
        } else if self.nan {
            (f64::NAN, f64::NAN, f64::NAN)
        } else {
            (self.min.abs().max(self.max.abs()), self.min, self.max)
        }
    }

    /// Marks the signal as non-finite (fault injection in tests of the runner).
    pub fn poison(&mut self) {
        self.nan = true;
        self.samples = self.samples.max(1);
    }
}

/// A Welch PSD of a signal arriving one sample at a time: segments of M samples every
/// M/2, the same segments and numbers as [`crate::model::irregularity::welch::welch`] on
/// the whole signal.
#[derive(Debug, Clone)]
pub struct WelchStream {
    ring: Vec<f64>,
    scratch: Vec<f64>,
    count: usize,
    hop: usize,
    seg: WelchSegments,
}

impl WelchStream {
    /// Segments of `m` ≥ 4 samples.
    pub fn new(m: usize) -> Self {
        Self {
            ring: vec![0.0; m],
            scratch: vec![0.0; m],
            count: 0,
            hop: m / 2,
            seg: WelchSegments::new(m),
        }
    }

    /// Takes the next sample.
    #[inline]
    pub fn add(&mut self, v: f64) {
        let m = self.ring.len();
        self.ring[self.count % m] = v;
        self.count += 1;
        if self.count >= m && (self.count - m).is_multiple_of(self.hop) {
            let start = self.count - m;
            for q in 0..m {
                self.scratch[q] = self.ring[(start + q) % m];
            }
            self.seg.add(&self.scratch);
        }
    }

    /// The estimate for samples `step` apart (`None` before the first whole segment).
    pub fn estimate(&self, step: f64) -> Option<PsdEstimate> {
        (self.seg.segments() > 0).then(|| self.seg.estimate(step))
    }
}

/// Consumes the complete output records of a run, one per step in order.
pub trait RecordSink {
    /// The record of step `step` at time `t`: every output signal
    /// ([`super::signals::output_signals`] order).
    fn record(&mut self, step: usize, t: f64, values: &[f64]) -> Result<(), String>;
}

/// What the pipeline computed by the end of a run.
#[derive(Debug, Clone)]
pub struct StreamSummary {
    /// Extremes of every output signal over the analysis window.
    pub maxima: Vec<Extremes>,
    /// Welch PSD of every output signal over the analysis window (`None` for the iteration
    /// count, and when the window is shorter than 4 samples).
    pub psd: Vec<Option<PsdEstimate>>,
}

/// Turns each step's recorded signals into complete output records (the accelerations
/// low-pass filtered, a bounded delay later) and accumulates the maxima and PSDs of the
/// analysis window (module docs).
pub struct OutputPipeline {
    nrec: usize,
    accel: Vec<usize>,
    cap: usize,
    raw: Vec<f64>,
    times: Vec<f64>,
    acc_in: Vec<f64>,
    bank: LowpassBank,
    record: Vec<f64>,
    analysis_start: usize,
    maxima: Vec<Extremes>,
    welch: Vec<Option<WelchStream>>,
    dt: f64,
}

impl OutputPipeline {
    /// A pipeline for a run with steps 0 … `steps`, sampled every `dt` s, low-pass at
    /// `lowpass` Hz, analysis from step `analysis_start`, Welch segments of
    /// `segment_steps` samples (shortened to the analysis window if that is shorter).
    pub fn new(
        steps: usize,
        dt: f64,
        lowpass: f64,
        analysis_start: usize,
        segment_steps: usize,
    ) -> Self {
        let rec = signals();
        let accel: Vec<usize> = rec
            .iter()
            .enumerate()
            .filter(|(_, s)| s.quantity == Quantity::Acceleration)
            .map(|(i, _)| i)
            .collect();
        let bank = LowpassBank::new(accel.len(), 1.0 / dt, lowpass, EXACT_TAUS);
        let cap = bank.capacity();
        let nrec = rec.len();
        let analysed = (steps + 1).saturating_sub(analysis_start);
        let m = segment_steps.min(analysed);
        let welch = output_signals()
            .iter()
            .map(|s| (s.quantity != Quantity::Count && m >= 4).then(|| WelchStream::new(m)))
            .collect();
        Self {
            nrec,
            cap,
            raw: vec![0.0; cap * nrec],
            times: vec![0.0; cap],
            acc_in: vec![0.0; accel.len()],
            record: vec![0.0; output_signals().len()],
            accel,
            bank,
            analysis_start,
            maxima: vec![Extremes::default(); output_signals().len()],
            welch,
            dt,
        }
    }

    /// Takes the recorded signals of step `step` (steps in order from 0) at time `t`;
    /// passes the records that became complete to `sinks`.
    pub fn push(
        &mut self,
        step: usize,
        t: f64,
        raw: &[f64],
        sinks: &mut [&mut dyn RecordSink],
    ) -> Result<(), String> {
        debug_assert_eq!(step, self.bank.count());
        let slot = step % self.cap;
        self.raw[slot * self.nrec..(slot + 1) * self.nrec].copy_from_slice(raw);
        self.times[slot] = t;
        for (j, &i) in self.accel.iter().enumerate() {
            self.acc_in[j] = raw[i];
        }
        let r = self.bank.push(&self.acc_in);
        self.emit(r, sinks)
    }

    /// The run has ended: the remaining records.
    pub fn finish(&mut self, sinks: &mut [&mut dyn RecordSink]) -> Result<(), String> {
        let r = self.bank.finish();
        self.emit(r, sinks)
    }

    fn emit(&mut self, r: Range<usize>, sinks: &mut [&mut dyn RecordSink]) -> Result<(), String> {
        for k in r {
            let slot = k % self.cap;
            let nrec = self.nrec;
            self.record[..nrec].copy_from_slice(&self.raw[slot * nrec..(slot + 1) * nrec]);
            self.record[nrec..].copy_from_slice(self.bank.output(k));
            if k >= self.analysis_start {
                for (m, &v) in self.maxima.iter_mut().zip(&self.record) {
                    m.add(v);
                }
                for (w, &v) in self.welch.iter_mut().zip(&self.record) {
                    if let Some(w) = w {
                        w.add(v);
                    }
                }
            }
            let t = self.times[slot];
            for s in sinks.iter_mut() {
                s.record(k, t, &self.record)?;
            }
        }
        Ok(())
    }

    /// The maxima and PSDs (after [`Self::finish`]).
    pub fn summary(&self) -> StreamSummary {
        StreamSummary {
            maxima: self.maxima.clone(),
            psd: self
                .welch
                .iter()
                .map(|w| w.as_ref().and_then(|w| w.estimate(self.dt)))
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solve::time::signals::lowpass;

    /// A test signal: a few sines, a step and noise-like content, so that every frequency
    /// band and a discontinuity are exercised.
    fn signal(n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let t = i as f64 * 1e-4;
                (2.0 * std::f64::consts::PI * 40.0 * t).sin()
                    + 0.3 * (2.0 * std::f64::consts::PI * 900.0 * t).cos()
                    + if i > n / 3 { 0.5 } else { 0.0 }
                    + 0.1 * ((i * 7919 % 1000) as f64 / 1000.0 - 0.5)
                    + 3.0
            })
            .collect()
    }

    /// The block-wise streaming filter equals the whole-signal zero-phase filter to
    /// round-off (relative 1e-12 of the signal's range) at every sample, for signals longer
    /// and shorter than its blocks and at several cut-offs; the last samples exactly.
    #[test]
    fn streaming_lowpass_equals_the_whole_signal_filter() {
        for &(fc, n) in &[
            (300.0, 20_000),
            (300.0, 700),
            (60.0, 30_000),
            (1000.0, 5_001),
        ] {
            let x = signal(n);
            let reference = lowpass(&x, 1e4, fc);
            // Two streams: x and −2x (the bank filters each on its own).
            let mut bank = LowpassBank::new(2, 1e4, fc, EXACT_TAUS);
            let mut got = vec![[f64::NAN; 2]; n];
            let mut take = |b: &LowpassBank, r: Range<usize>| {
                for k in r {
                    let o = b.output(k);
                    got[k] = [o[0], o[1]];
                }
            };
            for &v in &x {
                let r = bank.push(&[v, -2.0 * v]);
                take(&bank, r);
            }
            let r = bank.finish();
            take(&bank, r);
            let scale = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let mut worst: f64 = 0.0;
            for k in 0..n {
                worst = worst.max((got[k][0] - reference[k]).abs());
                worst = worst.max((got[k][1] + 2.0 * reference[k]).abs() / 2.0);
            }
            assert!(
                worst <= 1e-12 * scale,
                "fc {fc}, n {n}: worst {worst:e} (scale {scale})"
            );
            // The final block is computed as the reference computes the signal's end.
            assert_eq!(got[n - 1][0], reference[n - 1]);
            assert!(bank.capacity() < n || n < 1000);
        }
    }

    /// The streaming Welch estimate is the batch estimate, bit for bit.
    #[test]
    fn welch_stream_is_welch() {
        let x = signal(10_000);
        for m in [1000, 999, 64] {
            let mut w = WelchStream::new(m);
            for &v in &x {
                w.add(v);
            }
            let a = w.estimate(1e-4).unwrap();
            let b = crate::model::irregularity::welch::welch(&x, 1e-4, m).unwrap();
            assert_eq!(a, b);
        }
    }

    #[test]
    fn extremes_match_the_batch_ones() {
        let x = signal(1000);
        let mut e = Extremes::default();
        x.iter().for_each(|&v| e.add(v));
        assert_eq!(e.get(), super::super::signals::extremes(&x));
        assert_eq!(Extremes::default().get(), (0.0, 0.0, 0.0));
        e.add(f64::NAN);
        assert!(e.get().0.is_nan());
    }
}
