//! One sleeper, modelled as a rigid body, an extensible Euler–Bernoulli beam or 8-node
//! bricks, with its ballast support.
//!
//! All three models describe the same body: a prismatic block `length` (y) × `width` (x)
//! × `height` (z) of uniform density mass / volume, centred at its centroid. They differ
//! only in the kinematics they allow. Everything that connects to a sleeper — rail pads,
//! ballast, the shear springs to the neighbours — does so through [`SleeperModel::interp`],
//! the displacement of a material point as a combination of the sleeper's own DOFs,
//! i.e. through the sleeper's own shape functions (paper eq. 3, 5, 7). That is what makes
//! the three models share the rail-seat positions and the ballast support exactly.
//!
//! Local coordinates: origin at the centroid; x along the track, y along the sleeper
//! (to the right), z downwards (the bottom face is z = +height/2).
//!
//! Ballast (paper eq. 4, 6, 8): springs and dashpots in x, y and z distributed over the
//! bottom face, in two zones of length `support_length / 2` centred under the rail seats,
//! across the full width. With `ballast.tangential_support = "sides"` the x and y ones act
//! instead on the vertical mid-plane x = 0 over the whole length and height (the paper's
//! eq. 4 and 6 put them on vertical faces). The stiffness matrix is ∫ k · N_dᵀ N_d dA for
//! each direction d, integrated by Gauss quadrature that is exact for the polynomial shape
//! functions (four points along y in every element piece; two across x on the bottom,
//! two along z in every element layer on the mid-plane).

use crate::fem::elements::{eb_beam, hex8};
use crate::model::params::{SleeperKind, TangentialSupport, TrackParams};
use nalgebra::DMatrix;

/// Displacement of a material point: for each of u_x, u_y, u_z a list of
/// (local DOF, coefficient).
pub type PointInterp = [Vec<(usize, f64)>; 3];

/// Gauss–Legendre points and weights on [−1, 1].
pub(crate) fn gauss(n: usize) -> &'static [(f64, f64)] {
    const G2: [(f64, f64); 2] = [
        (-0.577_350_269_189_625_8, 1.0),
        (0.577_350_269_189_625_8, 1.0),
    ];
    const G4: [(f64, f64); 4] = [
        (-0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
        (-0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
        (0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
        (0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
    ];
    match n {
        2 => &G2,
        4 => &G4,
        _ => panic!("gauss({n}) not tabulated"),
    }
}

/// Geometry of the sleeper block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    /// Length along y, m.
    pub length: f64,
    /// Width along x, m.
    pub width: f64,
    /// Height along z, m.
    pub height: f64,
}

#[derive(Debug, Clone)]
enum Kinematics {
    Rigid,
    Beam { elements: usize },
    Solid(SolidMesh),
}

/// The matrices and kinematics of one sleeper, identical for every sleeper of a track.
#[derive(Debug, Clone)]
pub struct SleeperModel {
    /// The element type.
    pub kind: SleeperKind,
    /// The block's outer dimensions.
    pub block: Block,
    kin: Kinematics,
    /// Number of nodes.
    pub nodes: usize,
    /// DOFs per node (6 for rigid and beam, 3 for solid).
    pub dofs_per_node: usize,
    /// Elastic stiffness (zero for the rigid body), local DOFs.
    pub k: DMatrix<f64>,
    /// Mass, local DOFs.
    pub m: DMatrix<f64>,
    /// Ballast support stiffness, local DOFs.
    pub k_ballast: DMatrix<f64>,
    /// Ballast support damping, local DOFs.
    pub c_ballast: DMatrix<f64>,
    /// y intervals of the ballast support zones.
    pub support_zones: Vec<(f64, f64)>,
}

impl SleeperModel {
    /// Builds the sleeper of `params` (its kind, mesh, material and ballast support).
    pub fn new(params: &TrackParams) -> Self {
        Self::with_kind(params, params.sleeper.kind)
    }

    /// Builds the sleeper of `params` with the element type `kind`.
    pub fn with_kind(params: &TrackParams, kind: SleeperKind) -> Self {
        let s = &params.sleeper;
        let block = Block {
            length: s.length,
            width: s.width,
            height: s.height,
        };
        let rho = s.density();
        let (kin, nodes, dpn) = match kind {
            SleeperKind::Rigid => (Kinematics::Rigid, 1, 6),
            SleeperKind::Beam => (
                Kinematics::Beam {
                    elements: s.beam_elements,
                },
                s.beam_elements + 1,
                6,
            ),
            SleeperKind::Solid => {
                let (nl, nw, nh) = (
                    s.solid_elements_length,
                    s.solid_elements_width,
                    s.solid_elements_height,
                );
                (
                    Kinematics::Solid(SolidMesh { nl, nw, nh, block }),
                    (nl + 1) * (nw + 1) * (nh + 1),
                    3,
                )
            }
        };
        let n = nodes * dpn;
        let mut k = DMatrix::zeros(n, n);
        let mut m = DMatrix::zeros(n, n);
        match kin {
            Kinematics::Rigid => {
                let mass = s.mass;
                let (l, w, h) = (s.length, s.width, s.height);
                let d = [
                    mass,
                    mass,
                    mass,
                    mass * (l * l + h * h) / 12.0,
                    mass * (w * w + h * h) / 12.0,
                    mass * (l * l + w * w) / 12.0,
                ];
                for (i, v) in d.iter().enumerate() {
                    m[(i, i)] = *v;
                }
            }
            Kinematics::Beam { elements } => {
                let sec = eb_beam::SleeperBeamSection::rectangle(
                    s.young_modulus,
                    s.poisson_ratio,
                    rho,
                    s.width,
                    s.height,
                );
                let le = s.length / elements as f64;
                let ke = eb_beam::stiffness(&sec, le);
                let me = eb_beam::mass(&sec, le);
                for e in 0..elements {
                    let o = 6 * e;
                    for a in 0..12 {
                        for b in 0..12 {
                            k[(o + a, o + b)] += ke[(a, b)];
                            m[(o + a, o + b)] += me[(a, b)];
                        }
                    }
                }
            }
            Kinematics::Solid(mesh) => {
                for el in 0..mesh.nl {
                    for ew in 0..mesh.nw {
                        for eh in 0..mesh.nh {
                            let (coords, ids) = mesh.element(el, ew, eh);
                            let (ke, me) = if s.solid_incompatible_modes {
                                hex8::matrices_incompatible(
                                    &coords,
                                    s.young_modulus,
                                    s.poisson_ratio,
                                    rho,
                                )
                            } else {
                                hex8::matrices(&coords, s.young_modulus, s.poisson_ratio, rho)
                            };
                            for a in 0..24 {
                                let ga = 3 * ids[a / 3] + a % 3;
                                for b in 0..24 {
                                    let gb = 3 * ids[b / 3] + b % 3;
                                    k[(ga, gb)] += ke[(a, b)];
                                    m[(ga, gb)] += me[(a, b)];
                                }
                            }
                        }
                    }
                }
            }
        }
        let mut model = SleeperModel {
            kind,
            block,
            kin,
            nodes,
            dofs_per_node: dpn,
            k,
            m,
            k_ballast: DMatrix::zeros(n, n),
            c_ballast: DMatrix::zeros(n, n),
            support_zones: Vec::new(),
        };
        model.build_ballast(params);
        model
    }

    /// Number of local DOFs.
    pub fn ndof(&self) -> usize {
        self.nodes * self.dofs_per_node
    }

    /// Breakpoints along y where the interpolation changes polynomial piece.
    fn breakpoints(&self) -> Vec<f64> {
        let l = self.block.length;
        let n = match self.kin {
            Kinematics::Rigid => 1,
            Kinematics::Beam { elements } => elements,
            Kinematics::Solid(mesh) => mesh.nl,
        };
        (0..=n)
            .map(|i| -l / 2.0 + l * i as f64 / n as f64)
            .collect()
    }

    /// The two support zones under the rail seats, each `support_length / 2` long and
    /// centred under its seat; shifted inwards if it would pass the sleeper end, merged
    /// into one central zone of length `support_length` if the two would overlap.
    fn zones(params: &TrackParams) -> Vec<(f64, f64)> {
        let half_l = params.sleeper.length / 2.0;
        let seat = params.sleeper.rail_seat_offset;
        let total = params.ballast.support_length;
        let zl = total / 2.0;
        let mut right = (seat - zl / 2.0, seat + zl / 2.0);
        if right.1 > half_l {
            right = (half_l - zl, half_l);
        }
        if right.0 <= 0.0 {
            return vec![(-total / 2.0, total / 2.0)];
        }
        vec![(-right.1, -right.0), right]
    }

    /// Gauss points (coordinate, weight) on [a, b] split at the pieces' `breaks`: within
    /// a piece the shape functions are polynomials, so `n` points per piece integrate
    /// their products exactly up to degree 2n − 1.
    fn split_gauss(a: f64, b: f64, breaks: &[f64], n: usize) -> Vec<(f64, f64)> {
        let mut cuts: Vec<f64> = vec![a, b];
        cuts.extend(breaks.iter().copied().filter(|&v| v > a && v < b));
        cuts.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let mut out = Vec::new();
        for w in cuts.windows(2) {
            let (v0, v1) = (w[0], w[1]);
            let j = (v1 - v0) / 2.0;
            for &(g, wg) in gauss(n) {
                out.push(((v0 + v1) / 2.0 + j * g, wg * j));
            }
        }
        out
    }

    /// Breakpoints along z where the interpolation changes polynomial piece (the solid's
    /// element layers; rigid and beam sections are linear in z throughout).
    fn z_breakpoints(&self) -> Vec<f64> {
        let h = self.block.height;
        let n = match self.kin {
            Kinematics::Solid(mesh) => mesh.nh,
            _ => 1,
        };
        (0..=n)
            .map(|i| -h / 2.0 + h * i as f64 / n as f64)
            .collect()
    }

    fn build_ballast(&mut self, params: &TrackParams) {
        let bal = &params.ballast;
        self.support_zones = Self::zones(params);
        let zone_len: f64 = self.support_zones.iter().map(|(a, b)| b - a).sum();
        let bottom_area = zone_len * self.block.width;
        let sides = bal.tangential_support == TangentialSupport::Sides;
        // Each coefficient is spread over the area it acts on: the tangential ones with
        // `sides` over the vertical mid-plane, length × height.
        let fv = bal.basis.to_per_area(bottom_area);
        let ft = if sides {
            bal.basis.to_per_area(self.block.length * self.block.height)
        } else {
            fv
        };
        let kd = [
            bal.longitudinal_stiffness * ft,
            bal.lateral_stiffness * ft,
            bal.vertical_stiffness * fv,
        ];
        let cd = [
            bal.longitudinal_damping * ft,
            bal.lateral_damping * ft,
            bal.vertical_damping * fv,
        ];
        let n = self.ndof();
        let mut kb = DMatrix::zeros(n, n);
        let mut cb = DMatrix::zeros(n, n);
        let mut add = |p: &PointInterp, dirs: &[usize], weight: f64| {
            for &d in dirs {
                for &(i, ci) in &p[d] {
                    for &(j, cj) in &p[d] {
                        kb[(i, j)] += kd[d] * weight * ci * cj;
                        cb[(i, j)] += cd[d] * weight * ci * cj;
                    }
                }
            }
        };
        // The bottom face over the support zones: four points along y in every element
        // piece (cubic beam shape functions), two across x.
        let bps = self.breakpoints();
        let bottom_dirs: &[usize] = if sides { &[2] } else { &[0, 1, 2] };
        let half_w = self.block.width / 2.0;
        let z = self.block.height / 2.0;
        for &(za, zb) in &self.support_zones {
            for (y, wy) in Self::split_gauss(za, zb, &bps, 4) {
                for &(gx, wx) in gauss(2) {
                    let p = self.interp([half_w * gx, y, z]);
                    add(&p, bottom_dirs, wy * wx * half_w);
                }
            }
        }
        // The vertical mid-plane x = 0, the whole length × the whole height: four points
        // along y per element piece, two along z per layer (linear in z within a layer).
        if sides {
            let (l, h) = (self.block.length, self.block.height);
            let zbs = self.z_breakpoints();
            for (y, wy) in Self::split_gauss(-l / 2.0, l / 2.0, &bps, 4) {
                for (z, wz) in Self::split_gauss(-h / 2.0, h / 2.0, &zbs, 2) {
                    let p = self.interp([0.0, y, z]);
                    add(&p, &[0, 1], wy * wz);
                }
            }
        }
        self.k_ballast = kb;
        self.c_ballast = cb;
    }

    /// Displacement (u_x, u_y, u_z) of the material point `p` = (x, y, z) in local
    /// coordinates, as combinations of the local DOFs. Points outside the block are
    /// clamped to it along y (x and z act as rigid offsets for rigid and beam models).
    pub fn interp(&self, p: [f64; 3]) -> PointInterp {
        let [x, y, z] = p;
        match &self.kin {
            Kinematics::Rigid => rigid_point(0, [x, y, z], [1.0; 6]),
            Kinematics::Beam { elements } => {
                let l = self.block.length;
                let le = l / *elements as f64;
                let s = ((y + l / 2.0) / le).clamp(0.0, *elements as f64);
                let e = (s.floor() as usize).min(elements - 1);
                let eta = s - e as f64;
                let n = eb_beam::shape(le, eta);
                // Section displacement [ux,uy,uz,θx,θy,θz] at the axis, then the rigid
                // cross-section offset (x, 0, z): u = u_axis + θ × r.
                let row = |r: usize| -> Vec<(usize, f64)> {
                    (0..12)
                        .filter(|&c| n[(r, c)] != 0.0)
                        .map(|c| (6 * e + c, n[(r, c)]))
                        .collect()
                };
                let scaled = |r: usize, f: f64| -> Vec<(usize, f64)> {
                    row(r).into_iter().map(|(i, c)| (i, c * f)).collect()
                };
                let mut ux = row(0);
                ux.extend(scaled(4, z)); // + θy·z
                let mut uy = row(1);
                uy.extend(scaled(5, x)); // + θz·x
                uy.extend(scaled(3, -z)); // − θx·z
                let mut uz = row(2);
                uz.extend(scaled(4, -x)); // − θy·x
                [merge(ux), merge(uy), merge(uz)]
            }
            Kinematics::Solid(mesh) => mesh.interp(p),
        }
    }

    /// The local DOF vector of a rigid-body motion: translation `t` and small rotation
    /// `r` about the centroid.
    pub fn rigid_motion(&self, t: [f64; 3], r: [f64; 3]) -> Vec<f64> {
        let mut q = vec![0.0; self.ndof()];
        match &self.kin {
            Kinematics::Rigid => {
                q[..3].copy_from_slice(&t);
                q[3..].copy_from_slice(&r);
            }
            Kinematics::Beam { elements } => {
                let l = self.block.length;
                for i in 0..=*elements {
                    let y = -l / 2.0 + l * i as f64 / *elements as f64;
                    let u = add(t, cross(r, [0.0, y, 0.0]));
                    q[6 * i..6 * i + 3].copy_from_slice(&u);
                    q[6 * i + 3..6 * i + 6].copy_from_slice(&r);
                }
            }
            Kinematics::Solid(mesh) => {
                for id in 0..self.nodes {
                    let c = mesh.node_coords(id);
                    let u = add(t, cross(r, c));
                    q[3 * id..3 * id + 3].copy_from_slice(&u);
                }
            }
        }
        q
    }
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// Sums duplicate DOFs and drops zeros.
pub(crate) fn merge(mut v: Vec<(usize, f64)>) -> Vec<(usize, f64)> {
    v.sort_by_key(|e| e.0);
    let mut out: Vec<(usize, f64)> = Vec::with_capacity(v.len());
    for (i, c) in v {
        match out.last_mut() {
            Some(last) if last.0 == i => last.1 += c,
            _ => out.push((i, c)),
        }
    }
    out.retain(|e| e.1 != 0.0);
    out
}

/// Rigid-body point interpolation u = u₀ + θ × r for a 6-DOF node starting at local DOF
/// `first`; `scale` multiplies each DOF's column (1 for plain use).
pub(crate) fn rigid_point(first: usize, r: [f64; 3], scale: [f64; 6]) -> PointInterp {
    let [x, y, z] = r;
    let d = |k: usize, c: f64| (first + k, c * scale[k]);
    let ux = vec![d(0, 1.0), d(4, z), d(5, -y)];
    let uy = vec![d(1, 1.0), d(5, x), d(3, -z)];
    let uz = vec![d(2, 1.0), d(3, y), d(4, -x)];
    [merge(ux), merge(uy), merge(uz)]
}

/// The structured brick mesh of a solid sleeper.
#[derive(Debug, Clone, Copy)]
struct SolidMesh {
    nl: usize,
    nw: usize,
    nh: usize,
    block: Block,
}

impl SolidMesh {
    /// Node id of grid point (i along y, j along x, k along z).
    fn id(&self, i: usize, j: usize, k: usize) -> usize {
        (i * (self.nw + 1) + j) * (self.nh + 1) + k
    }

    fn node_coords(&self, id: usize) -> [f64; 3] {
        let k = id % (self.nh + 1);
        let j = (id / (self.nh + 1)) % (self.nw + 1);
        let i = id / ((self.nh + 1) * (self.nw + 1));
        let b = self.block;
        [
            -b.width / 2.0 + b.width * j as f64 / self.nw as f64,
            -b.length / 2.0 + b.length * i as f64 / self.nl as f64,
            -b.height / 2.0 + b.height * k as f64 / self.nh as f64,
        ]
    }

    /// Node coordinates (in hex8's node order) and node ids of element (el, ew, eh).
    fn element(&self, el: usize, ew: usize, eh: usize) -> ([[f64; 3]; 8], [usize; 8]) {
        let mut coords = [[0.0; 3]; 8];
        let mut ids = [0; 8];
        for (n, sg) in hex8::NODE_SIGNS.iter().enumerate() {
            // Natural coordinates (s, t, g) run along (x, y, z).
            let j = ew + usize::from(sg[0] > 0.0);
            let i = el + usize::from(sg[1] > 0.0);
            let k = eh + usize::from(sg[2] > 0.0);
            ids[n] = self.id(i, j, k);
            coords[n] = self.node_coords(ids[n]);
        }
        (coords, ids)
    }

    fn interp(&self, p: [f64; 3]) -> PointInterp {
        let b = self.block;
        let locate = |v: f64, len: f64, n: usize| -> (usize, f64) {
            let s = ((v + len / 2.0) / len * n as f64).clamp(0.0, n as f64);
            let e = (s.floor() as usize).min(n - 1);
            (e, 2.0 * (s - e as f64) - 1.0)
        };
        let (ew, s) = locate(p[0], b.width, self.nw);
        let (el, t) = locate(p[1], b.length, self.nl);
        let (eh, g) = locate(p[2], b.height, self.nh);
        let (_, ids) = self.element(el, ew, eh);
        let n = hex8::shape(s, t, g);
        std::array::from_fn(|d| {
            merge(
                ids.iter()
                    .zip(n.iter())
                    .map(|(&id, &w)| (3 * id + d, w))
                    .collect(),
            )
        })
    }
}
