//! 8-node trilinear isoparametric brick (hexahedron) for **solid sleepers**.
//!
//! # Theory
//!
//! Standard compatible displacement element (Q1 / "H8"): geometry and
//! displacements are interpolated with the same trilinear shape functions
//!
//! `N_k(s, t, g) = ⅛ (1 + s_k s)(1 + t_k t)(1 + g_k g)`,
//!
//! where `(s_k, t_k, g_k) = NODE_SIGNS[k]`. For an isotropic linear-elastic
//! material
//!
//! * stiffness `K = ∫ Bᵀ D B dV` with engineering strains in Voigt order
//!   `[ε_xx, ε_yy, ε_zz, γ_xy, γ_yz, γ_zx]` and the isotropic `D(E, ν)`,
//! * consistent mass `M = ρ ∫ Nᵀ N dV`,
//!
//! both integrated with the full 2 × 2 × 2 Gauss–Legendre rule
//! (`±1/√3`, unit weights), `dV = det J ds dt dg`. The element passes the
//! patch test (reproduces any linear displacement field exactly, also when
//! distorted), has exactly six zero-energy modes (rigid-body motions) and no
//! spurious ones. Being fully integrated it is known to **lock in bending**
//! (parasitic shear) on coarse meshes, so bending frequencies converge from
//! above and slowly; use several elements through the depth, or
//! [`matrices_incompatible`] (Wilson–Taylor incompatible modes), which is exact
//! in pure bending for rectangular elements.
//!
//! # Conventions
//!
//! * Global axes: `x` along the track, `y` lateral, `z` vertical
//!   **downwards**; right-handed; SI units.
//! * Natural coordinates `(s, t, g) ∈ [−1, 1]³` run along `(x, y, z)` for an
//!   undistorted brick. Node ordering ([`NODE_SIGNS`]): the face `g = −1`
//!   (smaller `z`, i.e. the physically *upper* face because `z` points down)
//!   counter-clockwise seen from `−z` (about `+z`: `s`, then `t`), then the face
//!   `g = +1` in the same order:
//!
//!   ```text
//!   k :  0   1   2   3   4   5   6   7
//!   s : −1  +1  +1  −1  −1  +1  +1  −1
//!   t : −1  −1  +1  +1  −1  −1  +1  +1
//!   g : −1  −1  −1  −1  +1  +1  +1  +1
//!   ```
//!
//!   With this ordering a right-handed brick has `det J > 0`.
//! * DOF order node-major: `[u_x, u_y, u_z]` of node 0, then node 1, …
//!
//! # References
//!
//! * O. C. Zienkiewicz, R. L. Taylor, J. Z. Zhu, *The Finite Element Method:
//!   Its Basis and Fundamentals*, 7th ed., Butterworth-Heinemann, 2013, ch. 6
//!   and 9.
//! * K.-J. Bathe, *Finite Element Procedures*, 2nd ed., 2014, §5.3 (isoparametric
//!   elements), §4.2.4 (consistent mass).
//! * T. J. R. Hughes, *The Finite Element Method*, Dover, 2000, §3.5 (8-node brick),
//!   §4.7 (locking of fully integrated elements).

use nalgebra::{Matrix3, SMatrix, Vector3};

/// 24 × 24 element matrix (stiffness or mass), node-major `[u_x, u_y, u_z]` DOFs.
pub type Mat24 = SMatrix<f64, 24, 24>;

/// Strain–displacement matrix at one point (Voigt strains × element DOFs).
type Mat6x24 = SMatrix<f64, 6, 24>;

/// Natural-coordinate signs `(s_k, t_k, g_k)` of node `k`: face `g = −1`
/// counter-clockwise about `+g` starting at `(−1, −1)`, then face `g = +1`
/// (see the module docs).
pub const NODE_SIGNS: [[f64; 3]; 8] = [
    [-1.0, -1.0, -1.0],
    [1.0, -1.0, -1.0],
    [1.0, 1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [1.0, -1.0, 1.0],
    [1.0, 1.0, 1.0],
    [-1.0, 1.0, 1.0],
];

/// Trilinear shape functions `N_k(s, t, g)`, `k` in [`NODE_SIGNS`] order.
pub fn shape(s: f64, t: f64, g: f64) -> [f64; 8] {
    NODE_SIGNS.map(|[a, b, c]| 0.125 * (1.0 + a * s) * (1.0 + b * t) * (1.0 + c * g))
}

/// Natural derivatives `[∂N_k/∂s, ∂N_k/∂t, ∂N_k/∂g]` of the shape functions.
pub fn shape_derivatives(s: f64, t: f64, g: f64) -> [[f64; 3]; 8] {
    NODE_SIGNS.map(|[a, b, c]| {
        let (fs, ft, fg) = (1.0 + a * s, 1.0 + b * t, 1.0 + c * g);
        [
            0.125 * a * ft * fg,
            0.125 * b * fs * fg,
            0.125 * c * fs * ft,
        ]
    })
}

/// Isotropic elasticity matrix for Voigt strains `[ε_xx, ε_yy, ε_zz, γ_xy, γ_yz, γ_zx]`.
fn elasticity(e: f64, nu: f64) -> SMatrix<f64, 6, 6> {
    let lambda = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
    let mu = e / (2.0 * (1.0 + nu));
    let mut d = SMatrix::<f64, 6, 6>::zeros();
    for i in 0..3 {
        for j in 0..3 {
            d[(i, j)] = lambda;
        }
        d[(i, i)] += 2.0 * mu;
        d[(i + 3, i + 3)] = mu;
    }
    d
}

/// Jacobian `J_ij = ∂x_j/∂ξ_i` of the isoparametric map at natural derivatives `dn`.
fn jacobian(nodes: &[[f64; 3]; 8], dn: &[[f64; 3]; 8]) -> Matrix3<f64> {
    let mut j = Matrix3::zeros();
    for (d, x) in dn.iter().zip(nodes) {
        j += Vector3::from(*d) * Vector3::from(*x).transpose();
    }
    j
}

/// Stiffness and consistent mass of an isotropic linear-elastic brick.
///
/// `nodes` are the `(x, y, z)` coordinates of the eight nodes in
/// [`NODE_SIGNS`] order; `e` Young's modulus, `nu` Poisson's ratio
/// (`−1 < ν < ½`), `density` mass density. Full 2 × 2 × 2 Gauss integration.
/// DOF order node-major `[u_x, u_y, u_z]` per node. Returns `(K, M)`.
///
/// # Panics
///
/// If the Jacobian determinant is not positive at a Gauss point (inverted,
/// degenerate or wrongly ordered element).
pub fn matrices(nodes: &[[f64; 3]; 8], e: f64, nu: f64, density: f64) -> (Mat24, Mat24) {
    let d = elasticity(e, nu);
    let gp = 1.0 / 3.0_f64.sqrt();
    let mut k = Mat24::zeros();
    let mut m = Mat24::zeros();
    for [a, b, c] in NODE_SIGNS {
        let (s, t, g) = (a * gp, b * gp, c * gp);
        let dn = shape_derivatives(s, t, g);
        let jac = jacobian(nodes, &dn);
        let det = jac.determinant();
        assert!(
            det > 0.0,
            "hex8: non-positive Jacobian determinant {det:e} at ({s:.3}, {t:.3}, {g:.3})"
        );
        let jinv = jac.try_inverse().expect("hex8: singular Jacobian");
        let bm = b_matrix(&jinv, &dn);
        // Unit Gauss weights.
        k += bm.tr_mul(&(d * bm)) * det;
        add_consistent_mass(&mut m, density * det, s, t, g);
    }
    (k, m)
}

/// Writes into columns `col..col + 3` of `b` the Voigt strains of the vector
/// field `φ e_i` (`i = x, y, z`) whose scalar `φ` has Cartesian gradient `dx`.
fn strain_block<const C: usize>(b: &mut SMatrix<f64, 6, C>, col: usize, dx: &Vector3<f64>) {
    b[(0, col)] = dx[0];
    b[(1, col + 1)] = dx[1];
    b[(2, col + 2)] = dx[2];
    b[(3, col)] = dx[1];
    b[(3, col + 1)] = dx[0];
    b[(4, col + 1)] = dx[2];
    b[(4, col + 2)] = dx[1];
    b[(5, col)] = dx[2];
    b[(5, col + 2)] = dx[0];
}

/// Compatible strain–displacement matrix from the inverse Jacobian and the
/// natural shape-function derivatives at one point.
fn b_matrix(jinv: &Matrix3<f64>, dn: &[[f64; 3]; 8]) -> Mat6x24 {
    let mut bm = Mat6x24::zeros();
    for (node, dnk) in dn.iter().enumerate() {
        strain_block(&mut bm, 3 * node, &(jinv * Vector3::from(*dnk)));
    }
    bm
}

/// Adds `w Nᵀ N` at `(s, t, g)` to the consistent mass `m` (`w = ρ det J × weight`).
fn add_consistent_mass(m: &mut Mat24, w: f64, s: f64, t: f64, g: f64) {
    let n = shape(s, t, g);
    for (p, np) in n.iter().enumerate() {
        for (q, nq) in n.iter().enumerate() {
            let mpq = w * np * nq;
            for i in 0..3 {
                m[(3 * p + i, 3 * q + i)] += mpq;
            }
        }
    }
}

/// Stiffness with Wilson's nine incompatible bubble modes (1−s²), (1−t²), (1−g²) in each
/// direction, statically condensed out, with Taylor's modification (derivatives of the
/// incompatible modes evaluated with the Jacobian at the element centre, scaled by
/// det J₀/det J) so that the element passes the patch test on distorted meshes; the mass
/// matrix is the consistent mass of the compatible part (the standard choice).
///
/// Same arguments, conventions, return value `(K, M)` and 2 × 2 × 2 Gauss rule as
/// [`matrices`]; `M` is identical to the one of [`matrices`].
///
/// # Theory
///
/// The displacement is enriched with nine internal ("incompatible") parameters
/// `α`, three Cartesian components for each bubble `P_a = 1 − ξ_a²`
/// (`ξ = (s, t, g)`), which vanish at the nodes but not along the edges, so
/// neighbouring elements do not match (non-conforming). The strains are
/// `ε = B q + G α` with Taylor's
///
/// `∇ₓP_a(ξ) = (det J₀ / det J(ξ)) J₀⁻¹ ∂P_a/∂ξ`,  `J₀ = J(0, 0, 0)`,
///
/// for which `∫ G dV = det J₀ J₀⁻¹ ∫ ∂P/∂ξ dξ = 0` exactly (also for the Gauss
/// rule), hence a constant stress does no work on `α`: the patch test is passed
/// for any shape (the original Wilson modes, with `J(ξ)`, pass it only for
/// parallelepipeds). With `K_cc = ∫ Bᵀ D B dV`, `K_cα = ∫ Bᵀ D G dV`,
/// `K_αα = ∫ Gᵀ D G dV`, the internal parameters are condensed element by
/// element:
///
/// `K = K_cc − K_cα K_αα⁻¹ K_αc`.
///
/// The quadratic bubbles represent the curvature of the exact pure-bending field
/// (including its Poisson terms), which removes the parasitic shear (shear
/// locking) and Poisson (volumetric) stiffening of [`matrices`] in bending: a
/// rectangular element reproduces pure bending exactly. The energy is no longer
/// a Ritz upper bound (non-conforming), so frequencies need not converge from
/// above. Parasitic shear returns on strongly distorted (non-parallelepiped)
/// elements. Only the stiffness is enriched; the mass is the consistent mass of
/// the compatible (nodal) field, as in the references and in commercial codes.
///
/// # References
///
/// * E. L. Wilson, R. L. Taylor, W. P. Doherty, J. Ghaboussi, "Incompatible
///   displacement models", in S. J. Fenves et al. (eds.), *Numerical and
///   Computer Methods in Structural Mechanics*, Academic Press, 1973, pp. 43–57
///   (the nine modes, static condensation).
/// * R. L. Taylor, P. J. Beresford, E. L. Wilson, "A non-conforming element for
///   stress analysis", *Int. J. Numer. Methods Eng.* 10 (1976) 1211–1219
///   (the centre-Jacobian modification that restores the patch test).
/// * J. C. Simo, M. S. Rifai, "A class of mixed assumed strain methods and the
///   method of incompatible modes", *Int. J. Numer. Methods Eng.* 29 (1990)
///   1595–1638 (enhanced assumed strain; for parallelepipeds, where `J` is
///   constant and Taylor's modification is void, this element coincides with the
///   nine-parameter enhanced strain brick).
/// * E. L. Wilson, A. Ibrahimbegovic, "Use of incompatible displacement modes for
///   the calculation of element stiffnesses or stresses", *Finite Elements in
///   Analysis and Design* 7 (1990) 229–241.
/// * Ansys Mechanical APDL element library: SOLID185 with KEYOPT(2) = 2
///   (enhanced strain) and the legacy SOLID45 with KEYOPT(1) = 0 (extra
///   displacement shapes) use this formulation.
///
/// # Panics
///
/// If the Jacobian determinant is not positive at a Gauss point or at the
/// centre.
pub fn matrices_incompatible(
    nodes: &[[f64; 3]; 8],
    e: f64,
    nu: f64,
    density: f64,
) -> (Mat24, Mat24) {
    condensed_incompatible(nodes, e, nu, density, true)
}

/// Incompatible-mode brick; `taylor = false` gives Wilson's original modes
/// (derivatives with `J(ξ)`), which fail the patch test on distorted elements
/// (used only in the tests, to show why the modification is needed).
fn condensed_incompatible(
    nodes: &[[f64; 3]; 8],
    e: f64,
    nu: f64,
    density: f64,
    taylor: bool,
) -> (Mat24, Mat24) {
    let d = elasticity(e, nu);
    let gp = 1.0 / 3.0_f64.sqrt();
    let j0 = jacobian(nodes, &shape_derivatives(0.0, 0.0, 0.0));
    let det0 = j0.determinant();
    assert!(
        det0 > 0.0,
        "hex8: non-positive Jacobian determinant {det0:e} at the element centre"
    );
    let j0inv = j0.try_inverse().expect("hex8: singular centre Jacobian");
    let mut kcc = Mat24::zeros();
    let mut kca = SMatrix::<f64, 24, 9>::zeros();
    let mut kaa = SMatrix::<f64, 9, 9>::zeros();
    let mut m = Mat24::zeros();
    for [a, b, c] in NODE_SIGNS {
        let xi = [a * gp, b * gp, c * gp];
        let dn = shape_derivatives(xi[0], xi[1], xi[2]);
        let jac = jacobian(nodes, &dn);
        let det = jac.determinant();
        assert!(
            det > 0.0,
            "hex8: non-positive Jacobian determinant {det:e} at ({:.3}, {:.3}, {:.3})",
            xi[0],
            xi[1],
            xi[2]
        );
        let jinv = jac.try_inverse().expect("hex8: singular Jacobian");
        let bm = b_matrix(&jinv, &dn);
        let (map, scale) = if taylor {
            (j0inv, det0 / det)
        } else {
            (jinv, 1.0)
        };
        // Columns 3a..3a+3: x, y, z components of the bubble P_a = 1 − ξ_a².
        let mut gm = SMatrix::<f64, 6, 9>::zeros();
        for (mode, &x) in xi.iter().enumerate() {
            let mut dp = Vector3::zeros();
            dp[mode] = -2.0 * x;
            strain_block(&mut gm, 3 * mode, &(map * dp * scale));
        }
        // Unit Gauss weights.
        let dg = d * gm;
        kcc += bm.tr_mul(&(d * bm)) * det;
        kca += bm.tr_mul(&dg) * det;
        kaa += gm.tr_mul(&dg) * det;
        add_consistent_mass(&mut m, density * det, xi[0], xi[1], xi[2]);
    }
    let x = kaa
        .cholesky()
        .expect("hex8: incompatible-mode stiffness not positive definite")
        .solve(&kca.transpose());
    let k = kcc - kca * x;
    // Remove round-off asymmetry of the condensation.
    ((k + k.transpose()) * 0.5, m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector, SVector};
    use std::f64::consts::PI;

    type Vec24 = SVector<f64, 24>;

    const E: f64 = 2e10;
    const NU: f64 = 0.2;

    fn max_abs(m: &Mat24) -> f64 {
        m.iter().fold(0.0_f64, |a, &b| a.max(b.abs()))
    }

    fn box_nodes(x0: [f64; 3], size: [f64; 3]) -> [[f64; 3]; 8] {
        NODE_SIGNS.map(|sg| std::array::from_fn(|i| x0[i] + 0.5 * (1.0 + sg[i]) * size[i]))
    }

    /// A clearly distorted (non-parallelepiped, warped-face) brick.
    fn distorted() -> [[f64; 3]; 8] {
        [
            [0.0, 0.0, 0.0],
            [1.2, 0.1, -0.05],
            [1.0, 0.9, 0.1],
            [-0.1, 1.1, 0.0],
            [0.1, -0.1, 0.8],
            [1.1, 0.0, 1.0],
            [1.3, 1.2, 0.9],
            [0.0, 0.8, 1.1],
        ]
    }

    /// Frustum of a square pyramid: base 2 × 2 at z = 0, top 1 × 1 at z = 1 (offset).
    /// Planar faces, not a parallelepiped; V = (4 + 2 + 1)/3.
    fn frustum() -> [[f64; 3]; 8] {
        let mut n = [[0.0; 3]; 8];
        for (k, sg) in NODE_SIGNS.iter().enumerate() {
            let half = if sg[2] < 0.0 { 1.0 } else { 0.5 };
            let off = if sg[2] < 0.0 { 0.0 } else { 0.2 };
            n[k] = [off + half * sg[0], half * sg[1], 0.5 * (1.0 + sg[2])];
        }
        n
    }

    fn nodal_field(nodes: &[[f64; 3]; 8], f: impl Fn([f64; 3]) -> [f64; 3]) -> Vec24 {
        let mut q = Vec24::zeros();
        for (k, x) in nodes.iter().enumerate() {
            let u = f(*x);
            for i in 0..3 {
                q[3 * k + i] = u[i];
            }
        }
        q
    }

    fn rigid_modes(nodes: &[[f64; 3]; 8]) -> [Vec24; 6] {
        std::array::from_fn(|m| {
            nodal_field(nodes, |x| {
                let mut w = [0.0; 3];
                if m < 3 {
                    w[m] = 1.0;
                    w
                } else {
                    w[m - 3] = 1.0;
                    // ω × x
                    [
                        w[1] * x[2] - w[2] * x[1],
                        w[2] * x[0] - w[0] * x[2],
                        w[0] * x[1] - w[1] * x[0],
                    ]
                }
            })
        })
    }

    #[test]
    fn shape_function_properties() {
        for (k, sg) in NODE_SIGNS.iter().enumerate() {
            let n = shape(sg[0], sg[1], sg[2]);
            for (j, nj) in n.iter().enumerate() {
                assert_eq!(*nj, if j == k { 1.0 } else { 0.0 });
            }
        }
        let (s, t, g) = (0.31, -0.72, 0.45);
        let n = shape(s, t, g);
        assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        let dn = shape_derivatives(s, t, g);
        let h = 1e-6;
        for i in 0..3 {
            let sum: f64 = dn.iter().map(|d| d[i]).sum();
            assert!(sum.abs() < 1e-15);
        }
        let np = [shape(s + h, t, g), shape(s, t + h, g), shape(s, t, g + h)];
        let nm = [shape(s - h, t, g), shape(s, t - h, g), shape(s, t, g - h)];
        for k in 0..8 {
            for i in 0..3 {
                let fd = (np[i][k] - nm[i][k]) / (2.0 * h);
                assert!((fd - dn[k][i]).abs() < 1e-9);
            }
        }
        // Ordering: right-handed undistorted brick has det J > 0.
        let j = jacobian(&box_nodes([0.0; 3], [2.0, 0.3, 0.2]), &dn);
        assert!((j.determinant() - 1.0 * 0.15 * 0.1).abs() < 1e-15);
    }

    #[test]
    fn symmetry() {
        for nodes in [
            box_nodes([1.0, 2.0, 3.0], [0.5, 0.3, 0.2]),
            distorted(),
            frustum(),
        ] {
            let (k, m) = matrices(&nodes, E, NU, 2400.0);
            assert!(max_abs(&(k - k.transpose())) <= 1e-13 * max_abs(&k));
            assert!(max_abs(&(m - m.transpose())) <= 1e-13 * max_abs(&m));
        }
    }

    #[test]
    fn mass_positive_definite_and_total() {
        let rho = 2400.0;
        let cases = [
            (
                box_nodes([0.1, -0.2, 0.3], [0.5, 0.3, 0.2]),
                0.5 * 0.3 * 0.2,
            ),
            (frustum(), 7.0 / 3.0),
            (
                // Affine (sheared) parallelepiped: V = |det A| · 8 for the map x = A ξ + c.
                NODE_SIGNS.map(|[s, t, g]| {
                    [
                        0.5 * s + 0.1 * t + 0.05 * g,
                        0.2 * s + 0.3 * t,
                        0.1 * t + 0.25 * g,
                    ]
                }),
                8.0 * nalgebra::Matrix3::new(0.5, 0.1, 0.05, 0.2, 0.3, 0.0, 0.0, 0.1, 0.25)
                    .determinant(),
            ),
        ];
        for (nodes, vol) in cases {
            let (_, m) = matrices(&nodes, E, NU, rho);
            let ev = m.symmetric_eigenvalues();
            assert!(
                ev.min() > 1e-6 * ev.max(),
                "M not PD: min {} max {}",
                ev.min(),
                ev.max()
            );
            for r in &rigid_modes(&nodes)[..3] {
                let mt = (r.transpose() * m * r)[0];
                assert!(
                    (mt - rho * vol).abs() < 1e-12 * rho * vol,
                    "{mt} vs {}",
                    rho * vol
                );
            }
        }
        // Distorted (warped faces): still positive definite.
        let (_, m) = matrices(&distorted(), E, NU, rho);
        assert!(m.cholesky().is_some());
    }

    #[test]
    fn six_rigid_body_modes_distorted() {
        for nodes in [distorted(), frustum()] {
            let (k, _) = matrices(&nodes, E, NU, 2400.0);
            let kn = k.norm();
            for r in rigid_modes(&nodes) {
                let res = (k * r).norm() / (kn * r.norm());
                assert!(res < 1e-14, "rigid residual {res}");
            }
            let mut ev: Vec<f64> = k.symmetric_eigenvalues().iter().copied().collect();
            ev.sort_by(f64::total_cmp);
            let top = ev[23];
            let zeros = ev.iter().filter(|&&e| e.abs() < 1e-10 * top).count();
            assert_eq!(zeros, 6, "{ev:?}");
            assert!(ev[6] > 1e-4 * top, "near-zero-energy mode: {}", ev[6] / top);
        }
    }

    /// Constant strain of the linear field u = A x + c.
    fn strain(a: &Matrix3<f64>) -> SVector<f64, 6> {
        SVector::<f64, 6>::from([
            a[(0, 0)],
            a[(1, 1)],
            a[(2, 2)],
            a[(0, 1)] + a[(1, 0)],
            a[(1, 2)] + a[(2, 1)],
            a[(2, 0)] + a[(0, 2)],
        ])
    }

    fn linear_field(a: Matrix3<f64>, c: [f64; 3]) -> impl Fn([f64; 3]) -> [f64; 3] {
        move |x| {
            let u = a * Vector3::from(x) + Vector3::from(c);
            [u[0], u[1], u[2]]
        }
    }

    #[test]
    fn patch_test_single_element_energy() {
        let a = Matrix3::new(1.0, 0.3, -0.2, 0.1, -0.5, 0.4, 0.25, -0.15, 0.7) * 1e-3;
        let eps = strain(&a);
        let d = elasticity(E, NU);
        for (nodes, vol) in [
            (frustum(), 7.0 / 3.0),
            (box_nodes([0.0; 3], [2.6, 0.273, 0.23]), 2.6 * 0.273 * 0.23),
        ] {
            let (k, _) = matrices(&nodes, E, NU, 1.0);
            let q = nodal_field(&nodes, linear_field(a, [0.01, -0.02, 0.03]));
            let u = 0.5 * (q.transpose() * k * q)[0];
            let ex = 0.5 * (eps.transpose() * d * eps)[0] * vol;
            assert!((u - ex).abs() < 1e-12 * ex, "{u} vs {ex}");
        }
        // Distorted brick: volume from the mass matrix (ρ = 1).
        let nodes = distorted();
        let (k, m) = matrices(&nodes, E, NU, 1.0);
        let r = rigid_modes(&nodes)[0];
        let vol = (r.transpose() * m * r)[0];
        let q = nodal_field(&nodes, linear_field(a, [0.0; 3]));
        let u = 0.5 * (q.transpose() * k * q)[0];
        let ex = 0.5 * (eps.transpose() * d * eps)[0] * vol;
        assert!((u - ex).abs() < 1e-12 * ex, "{u} vs {ex}");
    }

    /// Structured mesh of `nx × ny × nz` bricks over `[0,lx]×[0,ly]×[0,lz]`
    /// with optional perturbation of interior nodes. Returns nodes and connectivity.
    fn mesh(
        size: [f64; 3],
        n: [usize; 3],
        perturb: impl Fn([usize; 3]) -> [f64; 3],
    ) -> (Vec<[f64; 3]>, Vec<[usize; 8]>) {
        let id = |i: usize, j: usize, k: usize| i + (n[0] + 1) * (j + (n[1] + 1) * k);
        let mut nodes = vec![[0.0; 3]; (n[0] + 1) * (n[1] + 1) * (n[2] + 1)];
        for k in 0..=n[2] {
            for j in 0..=n[1] {
                for i in 0..=n[0] {
                    let p = perturb([i, j, k]);
                    let ijk = [i, j, k];
                    nodes[id(i, j, k)] =
                        std::array::from_fn(|d| size[d] * ijk[d] as f64 / n[d] as f64 + p[d]);
                }
            }
        }
        let mut elems = Vec::new();
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    elems.push(NODE_SIGNS.map(|[s, t, g]| {
                        let o = |sg: f64| usize::from(sg > 0.0);
                        id(i + o(s), j + o(t), k + o(g))
                    }));
                }
            }
        }
        (nodes, elems)
    }

    /// Element routine: [`matrices`] or [`matrices_incompatible`].
    type ElemFn = fn(&[[f64; 3]; 8], f64, f64, f64) -> (Mat24, Mat24);

    fn assemble(
        elem: ElemFn,
        nodes: &[[f64; 3]],
        elems: &[[usize; 8]],
        e: f64,
        nu: f64,
        rho: f64,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let ndof = 3 * nodes.len();
        let mut kg = DMatrix::zeros(ndof, ndof);
        let mut mg = DMatrix::zeros(ndof, ndof);
        for el in elems {
            let xe = el.map(|i| nodes[i]);
            let (ke, me) = elem(&xe, e, nu, rho);
            for (a, &na) in el.iter().enumerate() {
                for (b, &nb) in el.iter().enumerate() {
                    for i in 0..3 {
                        for j in 0..3 {
                            kg[(3 * na + i, 3 * nb + j)] += ke[(3 * a + i, 3 * b + j)];
                            mg[(3 * na + i, 3 * nb + j)] += me[(3 * a + i, 3 * b + j)];
                        }
                    }
                }
            }
        }
        (kg, mg)
    }

    /// Multi-element patch test: 2×2×2 patch with a displaced interior node, the
    /// boundary nodes prescribed from a linear field; the FE solution must
    /// reproduce the field at the interior node.
    #[test]
    fn patch_test_multi_element() {
        let err = interior_node_patch_error(matrices);
        assert!(err < 1e-12, "interior-node error {err}");
    }

    /// Largest error of the interior-node displacement in the 2×2×2 patch
    /// described at [`patch_test_multi_element`] (the field is of order 1e-3).
    fn interior_node_patch_error(elem: ElemFn) -> f64 {
        let (nodes, elems) = mesh([1.0, 0.8, 0.6], [2, 2, 2], |ijk| {
            if ijk == [1, 1, 1] {
                [0.13, -0.07, 0.05]
            } else {
                [0.0; 3]
            }
        });
        let (k, _) = assemble(elem, &nodes, &elems, E, NU, 1.0);
        let a = Matrix3::new(1.0, 0.3, -0.2, 0.1, -0.5, 0.4, 0.25, -0.15, 0.7) * 1e-3;
        let f = linear_field(a, [1e-3, 0.0, -2e-3]);
        let interior = 1 + 3 + 9; // id(1,1,1)
        let inner: Vec<usize> = (0..3).map(|i| 3 * interior + i).collect();
        let mut ub = DVector::zeros(3 * nodes.len());
        for (n, x) in nodes.iter().enumerate() {
            if n != interior {
                let u = f(*x);
                for i in 0..3 {
                    ub[3 * n + i] = u[i];
                }
            }
        }
        let rhs = -(&k * &ub);
        let kii = Matrix3::from_fn(|i, j| k[(inner[i], inner[j])]);
        let fi = Vector3::from_fn(|i, _| rhs[inner[i]]);
        let ui = kii.lu().solve(&fi).unwrap();
        let ex = f(nodes[interior]);
        (0..3).fold(0.0_f64, |m, i| m.max((ui[i] - ex[i]).abs()))
    }

    /// Eigenpairs of K φ = λ M φ, ascending, via Cholesky of M + symmetric eigen.
    fn gen_eig(k: &DMatrix<f64>, m: &DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
        let l = m.clone().cholesky().expect("M SPD").l();
        let x = l.solve_lower_triangular(k).unwrap();
        let a = l.solve_lower_triangular(&x.transpose()).unwrap();
        let a = (&a + a.transpose()) * 0.5;
        let ndof = a.nrows();
        let eig = a.symmetric_eigen();
        let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
        order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
        let y = DMatrix::from_fn(ndof, order.len(), |r, c| eig.eigenvectors[(r, order[c])]);
        let phi = l.transpose().solve_upper_triangular(&y).unwrap(); // φ = L⁻ᵀ y
        (order.iter().map(|&i| eig.eigenvalues[i]).collect(), phi)
    }

    /// First vertical bending frequency of the free–free sleeper block
    /// (length along y, width along x, height along z), identified by mode shape.
    fn vertical_bending_frequency(n_len: usize, n_cross: usize) -> f64 {
        vertical_bending_frequency_with(matrices, n_len, n_cross)
    }

    fn vertical_bending_frequency_with(elem: ElemFn, n_len: usize, n_cross: usize) -> f64 {
        let (lx, ly, lz) = (0.273, 2.6, 0.23);
        let rho = 250.0 / (lx * ly * lz);
        let (nodes, elems) = mesh([lx, ly, lz], [n_cross, n_len, n_cross], |_| [0.0; 3]);
        let (k, m) = assemble(elem, &nodes, &elems, E, NU, rho);
        let (ev, phi) = gen_eig(&k, &m);
        let top = ev[ev.len() - 1];
        assert!(
            ev[..6].iter().all(|e| e.abs() < 1e-9 * top),
            "rigid modes: {:?}",
            &ev[..7]
        );
        assert!(ev[6] > 1e-6 * top);
        // Mirror partner of each node about the mid-length plane y = ly/2.
        let nx = n_cross + 1;
        let ny = n_len + 1;
        let mirror = |n: usize| {
            let (i, j, k) = (n % nx, (n / nx) % ny, n / (nx * ny));
            i + nx * ((n_len - j) + ny * k)
        };
        for (mode, &lam) in ev.iter().enumerate().skip(6) {
            let v = phi.column(mode);
            let (mut ez, mut etot, mut sym, mut anti) = (0.0, 0.0, 0.0, 0.0);
            for n in 0..nodes.len() {
                for i in 0..3 {
                    etot += v[3 * n + i] * v[3 * n + i];
                }
                let (a, b) = (v[3 * n + 2], v[3 * mirror(n) + 2]);
                ez += a * a;
                sym += (a + b) * (a + b);
                anti += (a - b) * (a - b);
            }
            if ez > 0.8 * etot && sym > 0.99 * (sym + anti) {
                return lam.sqrt() / (2.0 * PI);
            }
        }
        panic!("no vertical bending mode found");
    }

    const BETA1_L: f64 = 4.730_040_744_862_704;

    /// Euler–Bernoulli free–free first vertical bending frequency of the block.
    fn f_euler_bernoulli() -> f64 {
        let (w, h, l) = (0.273, 0.23, 2.6);
        let rho = 250.0 / (w * h * l);
        let ei = E * w * h.powi(3) / 12.0;
        BETA1_L.powi(2) / (2.0 * PI * l * l) * (ei / (rho * w * h)).sqrt()
    }

    /// Convergence of the first vertical bending frequency. For reference
    /// (computed separately, 1-D beams, same data): Euler–Bernoulli 126.39 Hz,
    /// Rayleigh beam (with rotary inertia) 124.40 Hz, Timoshenko (κ = 0.845)
    /// 123.09 Hz. The fine 3-D meshes of the ignored test below give 126.72 Hz
    /// (n_len 32, 4×4) and ≈ 124.3 Hz (Richardson, 2×2, n_len 32/64).
    #[test]
    fn free_free_block_vertical_bending_converges_from_above() {
        let f_eb = f_euler_bernoulli();
        println!("Euler–Bernoulli free–free f1 = {f_eb:.3} Hz");
        let n_lens = [2usize, 4, 8, 16];
        let mut table = [[0.0; 4]; 2];
        for (c, n_cross) in [1usize, 2].into_iter().enumerate() {
            let mut prev = f64::INFINITY;
            for (r, &n_len) in n_lens.iter().enumerate() {
                let f = vertical_bending_frequency(n_len, n_cross);
                println!(
                    "  cross {n_cross}x{n_cross}, n_len {n_len:2}: f1 = {f:9.3} Hz ({:+.2} % vs EB)",
                    100.0 * (f / f_eb - 1.0)
                );
                // Nested refinements + consistent mass: monotone from above.
                assert!(f < prev, "not decreasing: {f} after {prev}");
                prev = f;
                table[c][r] = f;
            }
        }
        for (f1x1, f2x2) in table[0].iter().zip(&table[1]) {
            // The 2×2 cross-section mesh contains the 1×1 one.
            assert!(f2x2 < f1x1);
        }
        // Shear locking of the fully integrated brick: still 8.4 % (2×2) and 10.5 % (1×1) stiff
        // at n_len = 16 (measured: 137.0 and 139.6 Hz against Euler–Bernoulli 126.4 Hz).
        assert!(table[1][3] < 1.15 * f_eb && table[0][3] < 1.15 * f_eb);
    }

    /// Finer meshes (slow in debug builds): run with
    /// `cargo test --release -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn free_free_block_vertical_bending_fine_meshes() {
        let f_eb = f_euler_bernoulli();
        println!("Euler–Bernoulli free–free f1 = {f_eb:.3} Hz");
        let mut f2 = Vec::new();
        for (n_len, n_cross) in [(16, 2), (32, 2), (64, 2), (32, 4)] {
            let f = vertical_bending_frequency(n_len, n_cross);
            println!(
                "  cross {n_cross}x{n_cross}, n_len {n_len:2}: f1 = {f:9.3} Hz ({:+.2} % vs EB)",
                100.0 * (f / f_eb - 1.0)
            );
            if n_cross == 2 {
                f2.push(f);
            }
        }
        // Error ~ h²: Richardson extrapolation of the 2×2 sequence.
        let ext = (4.0 * f2[2] - f2[1]) / 3.0;
        println!(
            "  Richardson (2x2, n_len 32/64): {ext:.3} Hz ({:+.2} % vs EB)",
            100.0 * (ext / f_eb - 1.0)
        );
    }

    // ---- Incompatible-mode (Wilson–Taylor) brick -------------------------------

    /// Wilson's original incompatible modes (no Taylor modification).
    fn wilson_unmodified(nodes: &[[f64; 3]; 8], e: f64, nu: f64, rho: f64) -> (Mat24, Mat24) {
        condensed_incompatible(nodes, e, nu, rho, false)
    }

    #[test]
    fn incompatible_symmetric_rigid_modes_softer() {
        for nodes in [
            box_nodes([1.0, 2.0, 3.0], [0.5, 0.3, 0.2]),
            box_nodes([0.0; 3], [0.273, 2.6 / 6.0, 0.23]),
            distorted(),
            frustum(),
        ] {
            let (k, m) = matrices_incompatible(&nodes, E, NU, 2400.0);
            let (kc, mc) = matrices(&nodes, E, NU, 2400.0);
            assert!(max_abs(&(k - k.transpose())) <= 1e-13 * max_abs(&k));
            // Only the stiffness is enriched.
            assert_eq!(m, mc);
            let kn = k.norm();
            for r in rigid_modes(&nodes) {
                let res = (k * r).norm() / (kn * r.norm());
                assert!(res < 1e-14, "rigid residual {res}");
            }
            let mut ev: Vec<f64> = k.symmetric_eigenvalues().iter().copied().collect();
            ev.sort_by(f64::total_cmp);
            let top = ev[23];
            let zeros = ev.iter().filter(|&&e| e.abs() < 1e-10 * top).count();
            assert_eq!(zeros, 6, "{ev:?}");
            assert!(ev[6] > 1e-4 * top, "near-zero-energy mode: {}", ev[6] / top);
            // Condensation only removes energy: K_compatible − K = K_cα K_αα⁻¹ K_αc ⪰ 0.
            let dmin = (kc - k).symmetric_eigenvalues().min();
            assert!(dmin > -1e-12 * top, "K_c − K not PSD: {}", dmin / top);
        }
    }

    #[test]
    fn incompatible_patch_test_single_element_energy() {
        let a = Matrix3::new(1.0, 0.3, -0.2, 0.1, -0.5, 0.4, 0.25, -0.15, 0.7) * 1e-3;
        let eps = strain(&a);
        let d = elasticity(E, NU);
        for (nodes, parallelepiped) in [
            (distorted(), false),
            (frustum(), false),
            (box_nodes([0.0; 3], [2.6, 0.273, 0.23]), true),
        ] {
            // Volume from the mass matrix (ρ = 1).
            let (k, m) = matrices_incompatible(&nodes, E, NU, 1.0);
            let r = rigid_modes(&nodes)[0];
            let vol = (r.transpose() * m * r)[0];
            let q = nodal_field(&nodes, linear_field(a, [0.01, -0.02, 0.03]));
            let u = 0.5 * (q.transpose() * k * q)[0];
            let ex = 0.5 * (eps.transpose() * d * eps)[0] * vol;
            assert!((u - ex).abs() < 1e-12 * ex, "{u} vs {ex}");
            // Without Taylor's modification the condensed modes absorb energy
            // from a constant stress state on non-parallelepipeds.
            let (kw, _) = wilson_unmodified(&nodes, E, NU, 1.0);
            // (Measured: U/U_exact = 0.99847 distorted, 0.84466 frustum.)
            let uw = 0.5 * (q.transpose() * kw * q)[0];
            if parallelepiped {
                assert!((uw - ex).abs() < 1e-12 * ex, "{uw} vs {ex}");
            } else {
                assert!(uw < (1.0 - 1e-4) * ex, "Wilson unmodified {uw} vs {ex}");
            }
        }
    }

    #[test]
    fn incompatible_patch_test_multi_element() {
        let err = interior_node_patch_error(matrices_incompatible);
        assert!(err < 1e-12, "interior-node error {err}");
        // Without Taylor's modification the patch test fails (measured 2.0e-5,
        // i.e. 2 % of the 1e-3 field).
        let err_w = interior_node_patch_error(wilson_unmodified);
        assert!(
            err_w > 1e-7,
            "Wilson unmodified interior-node error {err_w:e}"
        );
    }

    /// Pure bending of one rectangular element, beam axis y, bending in the y–z plane.
    ///
    /// Exact 3-D solution (Saint-Venant pure bending, Timoshenko & Goodier,
    /// *Theory of Elasticity*, §102): with coordinates `(X, Y, Z)` from the
    /// centroid and curvature `κ`,
    /// `u = −ν κ X Z`, `v = κ Y Z`, `w = −κ/2 (Y² + ν (Z² − X²))`, the only
    /// stress is `σ_yy = E κ Z` (anticlastic curvature included, free lateral
    /// faces), so the energy is exactly the Euler–Bernoulli
    /// `U = ½ E I κ² L`, `I = W H³/12`.
    ///
    /// The compatible element interpolates `w` as a constant at the nodes, so it
    /// carries the parasitic shears `γ_yz = κ Y`, `γ_zx = −ν κ X` and a
    /// plane-strain-like normal part; integrated exactly (2-point Gauss is exact
    /// for these quadratics):
    /// `U_c / U = [λ (1 − ν)² + 2μ (1 + ν²)] / E + μ (L² + ν² W²) / (E H²)`.
    #[test]
    fn incompatible_pure_bending_exact() {
        let (w, l, h) = (0.273, 2.6 / 6.0, 0.23);
        let x0 = [0.1, -0.2, 0.3];
        let nodes = box_nodes(x0, [w, l, h]);
        let c = [x0[0] + 0.5 * w, x0[1] + 0.5 * l, x0[2] + 0.5 * h];
        let kappa = 1e-3;
        let q = nodal_field(&nodes, |x| {
            let (xx, yy, zz) = (x[0] - c[0], x[1] - c[1], x[2] - c[2]);
            [
                -NU * kappa * xx * zz,
                kappa * yy * zz,
                -0.5 * kappa * (yy * yy + NU * (zz * zz - xx * xx)),
            ]
        });
        let u_exact = 0.5 * E * (w * h.powi(3) / 12.0) * kappa * kappa * l;
        let (ki, _) = matrices_incompatible(&nodes, E, NU, 1.0);
        let (kc, _) = matrices(&nodes, E, NU, 1.0);
        let ui = 0.5 * (q.transpose() * ki * q)[0];
        let uc = 0.5 * (q.transpose() * kc * q)[0];
        let lambda = E * NU / ((1.0 + NU) * (1.0 - 2.0 * NU));
        let mu = E / (2.0 * (1.0 + NU));
        let ratio_c = (lambda * (1.0 - NU).powi(2) + 2.0 * mu * (1.0 + NU * NU)) / E
            + mu * (l * l + NU * NU * w * w) / (E * h * h);
        println!(
            "pure bending: U_incompatible/U = {:.15}, U_compatible/U = {:.6} (closed form {ratio_c:.6})",
            ui / u_exact,
            uc / u_exact
        );
        assert!((ui - u_exact).abs() < 1e-12 * u_exact, "{ui} vs {u_exact}");
        assert!((uc / u_exact - ratio_c).abs() < 1e-12 * ratio_c);
        assert!(uc > 2.0 * u_exact);
    }

    /// Free–free sleeper block, 1×1 cross-section, incompatible-mode bricks.
    ///
    /// References (1-D beams, same data, computed separately): Euler–Bernoulli
    /// 126.39 Hz, Rayleigh 124.40 Hz, Timoshenko (Cowper κ = 0.845) 123.09 Hz.
    /// 3-D with this element (ignored test below): Richardson of 1×1,
    /// n_len 32/64 gives 123.30 Hz and refining the section 2×2 → 4×4 at
    /// n_len 32 lowers f by a further 0.13 Hz, so the 3-D limit is ≈ 123.2 Hz,
    /// i.e. Timoshenko. (The ≈ 124.3 Hz obtained with the compatible element
    /// was still locked.)
    ///
    /// Measured: 151.64, 133.83, 128.32, 126.18, 124.03 Hz for n_len 2, 4, 6, 8,
    /// 16 (compatible 6×1×1: 201.86 Hz). Here the sequence decreases
    /// monotonically with an O(h²) error along the length (this is not a
    /// bound: the non-conforming element is not an upper-bound method), and
    /// crosses the Euler–Bernoulli value between n_len 6 and 8. The error at
    /// n_len = 6 is +4.2 % (+3.2 % vs 124.3 Hz), length discretisation, not
    /// section: a 4×4 section at n_len = 6 gives 128.24 Hz.
    #[test]
    fn incompatible_free_free_block_vertical_bending() {
        const F_TIMOSHENKO: f64 = 123.09;
        let f_eb = f_euler_bernoulli();
        let n_lens = [2usize, 4, 6, 8, 16];
        let f = n_lens.map(|n| vertical_bending_frequency_with(matrices_incompatible, n, 1));
        let fc6 = vertical_bending_frequency(6, 1);
        println!("Euler–Bernoulli {f_eb:.3} Hz; compatible 6x1x1: {fc6:.3} Hz");
        for (n, fi) in n_lens.iter().zip(&f) {
            println!(
                "  incompatible 1x1, n_len {n:2}: f1 = {fi:9.4} Hz ({:+.2} % vs EB, {:+.2} % vs Timoshenko)",
                100.0 * (fi / f_eb - 1.0),
                100.0 * (fi / F_TIMOSHENKO - 1.0)
            );
        }
        // Observed monotone decrease on this nested sequence (not guaranteed in general).
        assert!(f.windows(2).all(|w| w[1] < w[0]), "{f:?}");
        // Changes shrink: on halving h (2 → 4 → 8 → 16) by more than 2×.
        let (d1, d2, d3) = (f[0] - f[1], f[1] - f[3], f[3] - f[4]);
        assert!(d2 < 0.5 * d1 && d3 < 0.5 * d2, "{d1} {d2} {d3}");
        // O(h²): Richardson from n_len 8/16, then the n_len 6 error must scale as (16/6)².
        let f_inf = (4.0 * f[4] - f[3]) / 3.0;
        let scale = (f[2] - f_inf) / ((f[4] - f_inf) * (16.0_f64 / 6.0).powi(2));
        println!("  Richardson (8/16): {f_inf:.3} Hz; h² scaling check {scale:.3}");
        assert!((scale - 1.0).abs() < 0.05, "{scale}");
        assert!((f_inf / F_TIMOSHENKO - 1.0).abs() < 0.005, "{f_inf}");
        // Accuracy vs Timoshenko: n_len 6 within 4.5 %, 8 within 3 %, 16 within 1 %.
        for (fi, tol) in [(f[2], 0.045), (f[3], 0.03), (f[4], 0.01)] {
            assert!(
                (fi / F_TIMOSHENKO - 1.0).abs() < tol,
                "{fi} vs {F_TIMOSHENKO}"
            );
        }
        // Locking removed: the compatible mesh is > 50 % stiffer in frequency.
        assert!(fc6 > 1.5 * f[2]);
    }

    /// Finer incompatible-mode meshes, the 3-D reference quoted above (≈ 1.5 min
    /// in release): `cargo test --release -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn incompatible_free_free_block_fine_meshes() {
        let f = [(6, 4), (32, 1), (64, 1), (32, 2), (32, 4)].map(|(n_len, n_cross)| {
            let f = vertical_bending_frequency_with(matrices_incompatible, n_len, n_cross);
            println!("  incompatible {n_cross}x{n_cross}, n_len {n_len:2}: f1 = {f:9.4} Hz");
            f
        });
        let ext = (4.0 * f[2] - f[1]) / 3.0;
        println!(
            "  Richardson (1x1, n_len 32/64): {ext:.3} Hz; section 2x2 -> 4x4 at n_len 32: {:+.3} Hz",
            f[4] - f[3]
        );
    }
}
