//! The Newton iteration on the eight wheels' contact forces within a time step (see
//! [`super::coupled`]): `F = Φ(F)`, Φ the contact law at the kinematics the forces
//! produce, solved on the local-flexibility model of the track between exact track solves.

use nalgebra::{SMatrix, SVector};

/// The forces of the rails on the eight wheels (global axes, N).
pub(super) type WheelForces = [[f64; 3]; 8];

/// A Newton iteration's Jacobian, kept across steps: the contact law changes little from
/// one step to the next, so the factorised Jacobian of an earlier step is reused
/// (quasi-Newton) until it stops converging fast or grows old. The default has none yet.
#[derive(Default)]
pub(super) struct Jacobian {
    lu: Option<nalgebra::LU<f64, nalgebra::Const<24>, nalgebra::Const<24>>>,
    age: usize,
}

/// Steps after which the Jacobian is recomputed even if it still converges.
const JACOBIAN_MAX_AGE: usize = 50;

/// Solves `F = Φ(F)` from `f0` until the residual is below a tenth of `tol` (the caller checks
/// the result against the exact solve anyway). The Jacobian `I − ∂Φ/∂F` is built by forward
/// differences (24 evaluations of the cheap law) when there is none, when it is old, or
/// when the iteration converges slowly with it.
///
/// **Globalised.** The contact law is not smooth: a wheel that lifts off has Φ = 0 and no
/// slope, a wheel climbing into its flange root sees the contact point jump across the
/// table's two zones. A full Newton step from one side can land on the other, where the
/// linearisation points straight back, and the iteration then cycles between "no contact"
/// and "deep contact" for ever (measured: a beam-sleeper run over 5 km, its leading right
/// wheel in flange contact at 1.02 km, stuck at a residual of 1.8e5 N). So a step is taken
/// only if it reduces the residual's 2-norm: a full step that does not is retried with a
/// Jacobian built at the current iterate if the one used was not, else halved
/// (backtracking, down to 1/256 of the step, then taken anyway). On a smooth stretch the
/// full step always passes this test, and the iteration is the plain (quasi-)Newton one.
pub(super) fn newton(
    eval: &dyn Fn(&WheelForces) -> WheelForces,
    f0: WheelForces,
    tol: f64,
    jac: &mut Jacobian,
) -> WheelForces {
    let mut f = f0;
    if jac.age >= JACOBIAN_MAX_AGE {
        jac.lu = None;
    }
    jac.age += 1;
    let mut fresh = false;
    // The Jacobian in use was built at the current iterate.
    let mut here = false;
    let mut phi = flatten(&eval(&f));
    let mut r = flatten(&f) - phi;
    for it in 0..30 {
        if r.amax() < 0.1 * tol {
            break;
        }
        let step = if jac.lu.is_none() || (it >= 4 && !fresh) {
            (fresh, here) = (true, true);
            rebuilt_step(eval, &f, &phi, &r, jac)
        } else {
            step_of(jac, &r)
        };
        let Some(mut dx) = step else {
            break;
        };
        let norm = r.norm();
        let mut lambda = 1.0;
        loop {
            let mut ft = f;
            for j in 0..24 {
                ft[j / 3][j % 3] += lambda * dx[j];
            }
            let phit = flatten(&eval(&ft));
            let rt = flatten(&ft) - phit;
            if rt.norm() < norm || lambda <= 1.0 / 256.0 {
                f = ft;
                r = rt;
                phi = phit;
                here = false;
                break;
            }
            if !here {
                // A Jacobian of another iterate (or step) need not give a descent
                // direction here: rebuild it at this iterate and retry the full step.
                (fresh, here) = (true, true);
                let Some(d) = rebuilt_step(eval, &f, &phi, &r, jac) else {
                    return f;
                };
                dx = d;
                lambda = 1.0;
                continue;
            }
            lambda *= 0.5;
        }
    }
    f
}

/// The Newton step `−J⁻¹ r` with the factorised Jacobian of `jac`; None (and `jac`
/// cleared) if it is singular.
fn step_of(jac: &mut Jacobian, r: &SVector<f64, 24>) -> Option<SVector<f64, 24>> {
    let dx = jac.lu.as_ref().and_then(|lu| lu.solve(&(-r)));
    if dx.is_none() {
        jac.lu = None;
    }
    dx
}

/// [`step_of`] with `jac` rebuilt at `f` (where the law gives `phi`, the residual is `r`).
fn rebuilt_step(
    eval: &dyn Fn(&WheelForces) -> WheelForces,
    f: &WheelForces,
    phi: &SVector<f64, 24>,
    r: &SVector<f64, 24>,
    jac: &mut Jacobian,
) -> Option<SVector<f64, 24>> {
    jac.lu = Some(jacobian_lu(eval, f, phi));
    jac.age = 0;
    step_of(jac, r)
}

/// The LU factors of the Jacobian `I − ∂Φ/∂F` at `f` (where the law gives `phi`), by forward
/// differences.
fn jacobian_lu(
    eval: &dyn Fn(&WheelForces) -> WheelForces,
    f: &WheelForces,
    phi: &SVector<f64, 24>,
) -> nalgebra::LU<f64, nalgebra::Const<24>, nalgebra::Const<24>> {
    let mut m = SMatrix::<f64, 24, 24>::identity();
    let ff = flatten(f);
    for j in 0..24 {
        let h = 1e-3f64.max(1e-7 * ff[j].abs());
        let mut fp = *f;
        fp[j / 3][j % 3] += h;
        let dphi = (flatten(&eval(&fp)) - phi) / h;
        for i in 0..24 {
            m[(i, j)] -= dphi[i];
        }
    }
    m.lu()
}

fn flatten(f: &[[f64; 3]; 8]) -> SVector<f64, 24> {
    SVector::<f64, 24>::from_fn(|i, _| f[i / 3][i % 3])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every component the same scalar law `f = φ(f)`.
    fn uniform(phi: impl Fn(f64) -> f64) -> impl Fn(&WheelForces) -> WheelForces {
        move |f: &WheelForces| std::array::from_fn(|k| std::array::from_fn(|c| phi(f[k][c])))
    }

    /// `r(f) = f − φ(f) = s·atan(f/s)`: plain Newton on atan diverges from any start beyond
    /// |x₀| ≈ 1.3917 (the root of 2x = (1 + x²)·atan x: each step overshoots further, a
    /// textbook example), the globalised one must reach the root f = 0.
    #[test]
    fn newton_reaches_the_root_where_plain_newton_diverges() {
        let s = 1e4;
        let eval = uniform(move |f| f - s * (f / s).atan());
        let f0 = [[2.0 * s; 3]; 8];
        // Plain Newton from 2s diverges: check the premise with the scalar iteration.
        let mut x: f64 = 2.0;
        for _ in 0..5 {
            x -= x.atan() * (1.0 + x * x);
        }
        assert!(x.abs() > 1e3, "plain Newton on atan from 2 diverges: {x}");
        let f = newton(&eval, f0, 1.0, &mut Jacobian::default());
        for v in flatten(&f).iter() {
            assert!(v.abs() < 0.1, "{v}");
        }
    }

    /// A stiff Hertzian contact with lift-off, the shape of the wheel–rail law: the force
    /// `φ(f) = c·max(0, δ₀ − a·f)^{3/2}` of a compression that the force itself relieves
    /// (through the track's flexibility a). From a start in the lifted-off region the
    /// residual's slope there is 1 and the law's is 0; the iteration must still find the
    /// loaded root, here checked against the scalar bisection of `f − φ(f)`. (Plain Newton
    /// solves this one too, by a first step back to f = 0; the test guards the lift-off
    /// path of the globalised iteration.)
    #[test]
    fn newton_finds_the_contact_root_from_lift_off() {
        let (c, d0, a) = (1e11_f64, 1e-4, 1e-8);
        let phi = move |f: f64| c * (d0 - a * f).max(0.0).powf(1.5);
        let (mut lo, mut hi) = (0.0_f64, d0 / a);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid - phi(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let root = 0.5 * (lo + hi);
        let f = newton(
            &uniform(phi),
            [[3.0 * d0 / a; 3]; 8],
            1.0,
            &mut Jacobian::default(),
        );
        for v in flatten(&f).iter() {
            assert!((v - root).abs() < 0.1, "{v} against {root}");
        }
    }

    /// A smooth law: the root of the quadratic residual, against its closed form.
    #[test]
    fn newton_on_a_smooth_law_takes_full_steps() {
        let eval = uniform(|f| 0.5 * f - 1e-6 * f * f + 1e3);
        let f = newton(&eval, [[0.0; 3]; 8], 1e-3, &mut Jacobian::default());
        // r(f) = 0.5 f + 1e-6 f² − 1e3: root (−0.5 + √(0.25 + 4e-3))/2e-6.
        let root = (-0.5 + (0.25f64 + 4e-3).sqrt()) / 2e-6;
        for v in flatten(&f).iter() {
            assert!((v - root).abs() < 1e-4, "{v} against {root}");
        }
    }
}
