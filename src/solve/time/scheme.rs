//! The step formulas of the two integration schemes, in one form for both the sparse track
//! and the dense vehicle.
//!
//! Both schemes express the new acceleration and velocity as linear functions of the new
//! displacement, `a = α·x + a_h`, `v = γ·x + v_h`, where `a_h`, `v_h` depend only on the
//! history. The equation of motion `M a + C v + K x = f` then becomes
//! `(αM + γC + K) x = f − M a_h − C v_h`, with a constant effective matrix.
//!
//! - **Houbolt** (source paper eq. 13–14): backward differences over four displacements,
//!   `a = (2x − 5x₀ + 4x₁ − x₂)/Δt²`, `v = (11x − 18x₀ + 9x₁ − 2x₂)/(6Δt)`, so
//!   `α = 2/Δt²`, `γ = 11/(6Δt)`. Second order, unconditionally stable, numerically
//!   damping. Started from rest (`x₀ = x₁ = x₂`), which is consistent when the start is a
//!   static equilibrium (PHYSICS.md §6).
//! - **Newmark average acceleration** (β = 1/4, γ = 1/2): `a = 4(x − x₀)/Δt² − 4v₀/Δt − a₀`,
//!   `v = 2(x − x₀)/Δt − v₀`, so `α = 4/Δt²`, `γ = 2/Δt`. Second order, unconditionally
//!   stable, no numerical damping (energy-conserving for a linear undamped system).

use super::options::Scheme;

/// The "no source" entry of an index map ([`History::shift`]).
pub const NO_SOURCE: u32 = u32::MAX;

/// `α` and `γ` of a scheme at a step size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// The scheme.
    pub scheme: Scheme,
    /// Step, s.
    pub dt: f64,
    /// ∂a/∂x, 1/s².
    pub alpha: f64,
    /// ∂v/∂x, 1/s.
    pub gamma: f64,
}

impl Coefficients {
    /// The coefficients of `scheme` at step `dt`.
    pub fn new(scheme: Scheme, dt: f64) -> Self {
        let (alpha, gamma) = match scheme {
            Scheme::Houbolt => (2.0 / (dt * dt), 11.0 / (6.0 * dt)),
            Scheme::Newmark => (4.0 / (dt * dt), 2.0 / dt),
        };
        Self {
            scheme,
            dt,
            alpha,
            gamma,
        }
    }
}

/// The history of one vector of unknowns: for Houbolt the last three displacements, for
/// Newmark the last displacement, velocity and acceleration; plus the current velocity and
/// acceleration (outputs). All vectors are allocated once.
#[derive(Debug, Clone)]
pub struct History {
    c: Coefficients,
    /// x at the current step (x₀).
    pub x: Vec<f64>,
    x1: Vec<f64>,
    x2: Vec<f64>,
    /// Velocity at the current step (after [`Self::advance`]; after
    /// [`Self::advance_with`] only for Newmark).
    pub v: Vec<f64>,
    /// Acceleration at the current step (after [`Self::advance`]; after
    /// [`Self::advance_with`] only for Newmark: [`Acceleration`] gives it for either).
    pub a: Vec<f64>,
}

/// DOF values read one entry at a time: a stored vector, or one computed on demand.
pub trait Field {
    /// The value at DOF `i`.
    fn at(&self, i: usize) -> f64;
}

impl Field for [f64] {
    #[inline]
    fn at(&self, i: usize) -> f64 {
        self[i]
    }
}

/// The acceleration of the step just accepted by [`History::advance_with`], computed where
/// it is read: `α x + a_h` with that step's displacements and acceleration predictor (the
/// operations [`History::advance`] uses, so the same bits as a stored vector).
#[derive(Debug, Clone, Copy)]
pub struct Acceleration<'a> {
    /// The step's displacements.
    pub x: &'a [f64],
    /// The step's acceleration predictor.
    pub a_h: &'a [f64],
    /// The scheme's α.
    pub alpha: f64,
}

impl Field for Acceleration<'_> {
    #[inline]
    fn at(&self, i: usize) -> f64 {
        self.alpha * self.x[i] + self.a_h[i]
    }
}

impl History {
    /// At rest at `x` (zero velocity and acceleration; Houbolt's x₋₁ = x₋₂ = x).
    pub fn at_rest(c: Coefficients, x: &[f64]) -> Self {
        let n = x.len();
        Self {
            c,
            x: x.to_vec(),
            x1: x.to_vec(),
            x2: x.to_vec(),
            v: vec![0.0; n],
            a: vec![0.0; n],
        }
    }

    /// The scheme's coefficients.
    pub fn coefficients(&self) -> Coefficients {
        self.c
    }

    /// The history parts of the next step's acceleration and velocity, at DOF `i`:
    /// `(a_h, v_h)`.
    #[inline]
    pub fn predictor(&self, i: usize) -> (f64, f64) {
        let dt = self.c.dt;
        match self.c.scheme {
            Scheme::Houbolt => (
                (-5.0 * self.x[i] + 4.0 * self.x1[i] - self.x2[i]) / (dt * dt),
                (-18.0 * self.x[i] + 9.0 * self.x1[i] - 2.0 * self.x2[i]) / (6.0 * dt),
            ),
            Scheme::Newmark => (
                -4.0 * self.x[i] / (dt * dt) - 4.0 * self.v[i] / dt - self.a[i],
                -2.0 * self.x[i] / dt - self.v[i],
            ),
        }
    }

    /// Fills `a_h`, `v_h` for every DOF: [`Self::predictor`]'s operations, in its order (the
    /// same bits), with the scheme chosen once per call rather than per DOF so that the loop
    /// vectorises (a time step of a track case reads these vectors once each).
    #[inline(always)]
    pub fn predictors(&self, a_h: &mut [f64], v_h: &mut [f64]) {
        let dt = self.c.dt;
        let n = self.x.len();
        let (a_h, v_h) = (&mut a_h[..n], &mut v_h[..n]);
        match self.c.scheme {
            Scheme::Houbolt => {
                let (x, x1, x2) = (&self.x[..n], &self.x1[..n], &self.x2[..n]);
                for i in 0..n {
                    a_h[i] = (-5.0 * x[i] + 4.0 * x1[i] - x2[i]) / (dt * dt);
                    v_h[i] = (-18.0 * x[i] + 9.0 * x1[i] - 2.0 * x2[i]) / (6.0 * dt);
                }
            }
            Scheme::Newmark => {
                let (x, v, a) = (&self.x[..n], &self.v[..n], &self.a[..n]);
                for i in 0..n {
                    a_h[i] = -4.0 * x[i] / (dt * dt) - 4.0 * v[i] / dt - a[i];
                    v_h[i] = -2.0 * x[i] / dt - v[i];
                }
            }
        }
    }

    /// As [`Self::advance`], with the predictors `a_h`, `v_h` of this step already computed
    /// by [`Self::predictors`] (saves recomputing them), taking `x_new`'s storage: the
    /// displacements move down the history by swapping the vectors (x₂ ← x₁ ← x₀ ← x_new,
    /// the oldest becoming `x_new`'s storage, whose values are then stale), not by copying.
    ///
    /// Houbolt's predictors read only the displacements, so for it the velocity and the
    /// acceleration are not formed here (that pass over every DOF was a tenth of a lock-step
    /// case's time): `v` and `a` stay as they were, and the acceleration of the step is
    /// `α x + a_h`, evaluated where it is read ([`Acceleration`], the same operations and
    /// bits as forming it here). Newmark's predictors need both, so it forms them.
    pub fn advance_with(&mut self, x_new: &mut Vec<f64>, a_h: &[f64], v_h: &[f64]) {
        let c = self.c;
        let n = self.x.len();
        assert_eq!(x_new.len(), n, "the new displacements' length");
        if c.scheme == Scheme::Newmark {
            let (x_new, a_h, v_h) = (&x_new[..n], &a_h[..n], &v_h[..n]);
            let (v, a) = (&mut self.v[..n], &mut self.a[..n]);
            for i in 0..n {
                let xn = x_new[i];
                a[i] = c.alpha * xn + a_h[i];
                v[i] = c.gamma * xn + v_h[i];
            }
        }
        std::mem::swap(&mut self.x2, &mut self.x1);
        std::mem::swap(&mut self.x1, &mut self.x);
        std::mem::swap(&mut self.x, x_new);
    }

    /// Moves every history vector (x, the earlier displacements, v, a) by the index map
    /// `src`: entry j takes entry `src[j]`, or 0 where `src[j]` is [`NO_SOURCE`]. Requires
    /// `src[j] > j` wherever a source exists (a shift towards lower indices, done in place).
    /// 0 is the state at rest in the static unloaded equilibrium (displacements are measured
    /// from it), for either scheme.
    pub fn shift(&mut self, src: &[u32]) {
        for v in [
            &mut self.x,
            &mut self.x1,
            &mut self.x2,
            &mut self.v,
            &mut self.a,
        ] {
            for (j, &s) in src.iter().enumerate() {
                v[j] = if s == NO_SOURCE { 0.0 } else { v[s as usize] };
            }
        }
    }

    /// Accepts `x_new` as the next step: computes its velocity and acceleration and shifts
    /// the history. No allocation.
    pub fn advance(&mut self, x_new: &[f64]) {
        let c = self.c;
        for (i, &xn) in x_new.iter().enumerate() {
            let (ah, vh) = self.predictor(i);
            self.a[i] = c.alpha * xn + ah;
            self.v[i] = c.gamma * xn + vh;
            self.x2[i] = self.x1[i];
            self.x1[i] = self.x[i];
            self.x[i] = xn;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both schemes integrate a single undamped oscillator at ω Δt = 0.05; compared with
    /// cos(ωt) after one period. Halving the step must cut the error by ≈ 4 (second order).
    #[test]
    fn second_order_on_an_oscillator() {
        for scheme in [Scheme::Houbolt, Scheme::Newmark] {
            let err = |dt: f64| {
                let w: f64 = 2.0 * std::f64::consts::PI;
                let c = Coefficients::new(scheme, dt);
                // Start on the exact solution x = cos(ωt) for Houbolt (consistent start).
                let mut h = History::at_rest(c, &[1.0]);
                if scheme == Scheme::Houbolt {
                    h.x1[0] = (w * dt).cos();
                    h.x2[0] = (2.0 * w * dt).cos();
                } else {
                    h.a[0] = -w * w;
                }
                // Largest error over one period (at a peak only the amplitude error shows,
                // which is of higher order for Houbolt).
                let steps = (1.0 / dt).round() as usize;
                let mut err: f64 = 0.0;
                for n in 1..=steps {
                    let (ah, _) = h.predictor(0);
                    // (α + ω²) x = −a_h
                    let x = -ah / (c.alpha + w * w);
                    h.advance(&[x]);
                    err = err.max((x - (w * n as f64 * dt).cos()).abs());
                }
                err
            };
            let (e1, e2) = (err(1.0 / 200.0), err(1.0 / 400.0));
            let ratio = e1 / e2;
            assert!((3.5..4.5).contains(&ratio), "{scheme:?}: {e1} {e2} {ratio}");
        }
    }

    /// Free vibration of an undamped oscillator, started consistently on cos(ωt).
    fn free_vibration(scheme: Scheme, f: f64, dt: f64, steps: usize) -> Vec<f64> {
        let w = 2.0 * std::f64::consts::PI * f;
        let c = Coefficients::new(scheme, dt);
        let mut h = History::at_rest(c, &[1.0]);
        if scheme == Scheme::Houbolt {
            h.x1[0] = (w * dt).cos();
            h.x2[0] = (2.0 * w * dt).cos();
        } else {
            h.a[0] = -w * w;
        }
        let mut out = vec![1.0];
        for _ in 0..steps {
            let (ah, _) = h.predictor(0);
            let x = -ah / (c.alpha + w * w);
            h.advance(&[x]);
            out.push(x);
        }
        out
    }

    /// Damping ratio and period of a decaying oscillation, from its successive maxima
    /// (parabolic interpolation of each peak).
    fn decay(x: &[f64], dt: f64) -> (f64, f64) {
        let mut peaks = Vec::new();
        for i in 1..x.len() - 1 {
            if x[i] > x[i - 1] && x[i] >= x[i + 1] {
                let (a, b, c) = (x[i - 1], x[i], x[i + 1]);
                let d = 0.5 * (a - c) / (a - 2.0 * b + c);
                peaks.push(((i as f64 + d) * dt, b - 0.25 * (a - c) * d));
            }
        }
        let n = peaks.len() - 1;
        let period = (peaks[n].0 - peaks[0].0) / n as f64;
        let delta = (peaks[0].1 / peaks[n].1).ln() / n as f64;
        let xi = delta / (4.0 * std::f64::consts::PI * std::f64::consts::PI + delta * delta).sqrt();
        (xi, period)
    }

    /// Houbolt's numerical damping and period elongation at Δt = 1e-4 s against
    /// PHYSICS.md §6 (an independent analysis of the scheme): 1083 Hz is damped by
    /// ξ ≈ 0.064 and its period lengthened by ~14 %; 300 Hz by ξ ≈ 0.003. Newmark's
    /// average acceleration conserves the energy of an undamped system exactly (no decay).
    #[test]
    fn houbolt_damping_and_newmark_energy() {
        let dt = 1e-4;
        let (xi, period) = decay(&free_vibration(Scheme::Houbolt, 1083.0, dt, 400), dt);
        assert!((xi - 0.064).abs() < 0.006, "ξ(1083 Hz) = {xi}");
        let elongation = period * 1083.0 - 1.0;
        assert!(
            (0.12..0.16).contains(&elongation),
            "elongation {elongation}"
        );
        let (xi, _) = decay(&free_vibration(Scheme::Houbolt, 300.0, dt, 2000), dt);
        assert!((xi - 0.003).abs() < 0.0008, "ξ(300 Hz) = {xi}");
        // Newmark: the energy ½(v² + ω²x²) of the undamped oscillator stays constant.
        let (f, w) = (1083.0, 2.0 * std::f64::consts::PI * 1083.0);
        let c = Coefficients::new(Scheme::Newmark, dt);
        let mut h = History::at_rest(c, &[1.0]);
        h.a[0] = -w * w;
        let e0 = 0.5 * w * w;
        for _ in 0..4000 {
            let (ah, _) = h.predictor(0);
            let x = -ah / (c.alpha + w * w);
            h.advance(&[x]);
        }
        let e = 0.5 * (h.v[0] * h.v[0] + w * w * h.x[0] * h.x[0]);
        assert!(
            (e / e0 - 1.0).abs() < 1e-9,
            "Newmark energy drift {} at {f} Hz",
            e / e0 - 1.0
        );
    }

    /// Houbolt's numerical damping and period elongation up to the 3 kHz of the rail
    /// receptance (docs/model.md, "Rail mesh"), from the principal root z of the scheme's
    /// characteristic equation for ẍ + ω²x = 0, (2 + Ω²) z³ − 5z² + 4z − 1 = 0 (Ω = ωΔt;
    /// eq. 13–14 of the paper), found as an eigenvalue of its companion matrix: ξ =
    /// −ln|z| / |ln z|, period T/T₀ = Ω / arg z. The step formulas must reproduce z exactly:
    /// started on x_n = Re zⁿ (which excites only that root), every later step must be
    /// Re zⁿ⁺¹. At 1083 Hz the root gives PHYSICS.md §6's ξ ≈ 0.064 and +14 %; measured at
    /// 2 and 3 kHz: ξ = 0.167 / 0.261, period +34 % / +60 %.
    #[test]
    fn houbolt_damping_from_its_characteristic_root() {
        let dt = 1e-4;
        let mut seen = Vec::new();
        for f in [300.0, 1083.0, 2000.0, 3000.0] {
            let om = 2.0 * std::f64::consts::PI * f * dt;
            let d = 2.0 + om * om;
            let companion =
                nalgebra::Matrix3::new(5.0 / d, -4.0 / d, 1.0 / d, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
            let roots = companion.complex_eigenvalues();
            let z = roots
                .iter()
                .copied()
                .max_by(|a, b| a.im.abs().total_cmp(&b.im.abs()))
                .unwrap();
            let ln = z.ln();
            let xi = -ln.re / ln.norm();
            let elongation = om / ln.im.abs() - 1.0;
            // The scheme, started on Re zⁿ, n = −2, −1, 0, must continue it.
            let c = Coefficients::new(Scheme::Houbolt, dt);
            let wf = 2.0 * std::f64::consts::PI * f;
            let mut h = History::at_rest(c, &[1.0]);
            h.x1[0] = z.powi(-1).re;
            h.x2[0] = z.powi(-2).re;
            for n in 1..=30 {
                let (ah, _) = h.predictor(0);
                let x = -ah / (c.alpha + wf * wf);
                h.advance(&[x]);
                let exact = z.powi(n).re;
                assert!(
                    (x - exact).abs() < 1e-12,
                    "{f} Hz, step {n}: {x} against Re zⁿ = {exact}"
                );
            }
            seen.push((f, xi, elongation));
        }
        // PHYSICS.md §6 (an independent analysis): 0.003 at 300 Hz, 0.064 and ~14 % at
        // 1083 Hz.
        assert!((seen[0].1 - 0.003).abs() < 0.0005, "{seen:?}");
        assert!((seen[1].1 - 0.064).abs() < 0.002, "{seen:?}");
        assert!((seen[1].2 - 0.14).abs() < 0.01, "{seen:?}");
        // The values quoted in docs/model.md.
        for (i, xi, el) in [(2, 0.167, 0.34), (3, 0.261, 0.60)] {
            assert!(
                (seen[i].1 - xi).abs() < 0.001 && (seen[i].2 - el).abs() < 0.005,
                "{seen:?}"
            );
        }
    }

    /// `advance_with` (swapped storage; Houbolt forms no v, a) and its on-demand
    /// [`Acceleration`] give bit for bit what `advance` stores, for both schemes, over steps
    /// of an arbitrary forced sequence (so that the outputs did not change with it).
    #[test]
    fn advance_with_matches_advance_bit_for_bit() {
        for scheme in [Scheme::Houbolt, Scheme::Newmark] {
            let c = Coefficients::new(scheme, 1e-4);
            let x0 = [1e-3, -2e-4, 5e-5];
            let (mut a, mut b) = (History::at_rest(c, &x0), History::at_rest(c, &x0));
            let (mut ah, mut vh) = (vec![0.0; 3], vec![0.0; 3]);
            for n in 1..=20 {
                let x: Vec<f64> = (0..3)
                    .map(|i| 1e-3 * ((n * (i + 2)) as f64 * 0.37).sin())
                    .collect();
                a.advance(&x);
                b.predictors(&mut ah, &mut vh);
                let mut work = x.clone();
                b.advance_with(&mut work, &ah, &vh);
                let acc = Acceleration {
                    x: &b.x,
                    a_h: &ah,
                    alpha: c.alpha,
                };
                for i in 0..3 {
                    assert_eq!(a.x[i].to_bits(), b.x[i].to_bits(), "{scheme:?} x");
                    assert_eq!(a.a[i].to_bits(), acc.at(i).to_bits(), "{scheme:?} a");
                    if scheme == Scheme::Newmark {
                        assert_eq!(a.v[i].to_bits(), b.v[i].to_bits(), "{scheme:?} v");
                    }
                }
            }
        }
    }
}
