//! The track side of a time step: the effective matrix, factorised once per case, the
//! history right-hand side, the contact points on the rails, and the local dynamic
//! flexibility used to predict the contact forces.
//!
//! **Contact points.** A wheel at x lies on rail element e at ξ = (x − x_e)/l. Its contact
//! point is the top of the rail head, `h = rail.height − rail.neutral_axis_height` above
//! the element's axis; the head displacement is `u_head = H·N(ξ)·q_e`, with the element's
//! own Timoshenko interpolation N (the one K and M are integrated from) and
//! `H` the small-rotation offset `u + θ × (0, 0, −h)`: `u_x − hθ_y`, `u_y + hθ_x`, `u_z`.
//! A force F on the rail head goes to the nodes as `(H N)ᵀ F` — the same functions, so the
//! coupling is work-consistent, and a lateral force at the head loads rail torsion.
//!
//! **Local flexibility.** The step's effective matrix `K̂ = αM + γC + K` is dominated at
//! Δt = 1e-4 s by `αM`: a unit load deflects the rail only within a few tenths of a metre.
//! The contact iteration needs `∂u_head/∂F` at the current contact points; it is taken
//! from `K̂⁻¹` columns of the rail nodes of one bay in the middle of the track (computed
//! once per case with one multi-right-hand-side solve), at the node of the same position
//! within its bay. It only steers the Newton iteration: every accepted step is checked
//! against the exact solve (see `coupled`), so an approximate flexibility costs iterations,
//! never accuracy.

// Numeric kernels over parallel arrays (wheels, DOFs, pattern entries): index loops read
// more plainly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use super::scheme::{Coefficients, History};
use super::simd;
use crate::fem::dofmap::Side;
use crate::fem::elements::timoshenko::{self, Shape6x12};
use crate::model::track::TrackModel;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::SparseColMatRef;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymbolicCholeskyRaw,
    factorize_symbolic_cholesky,
};
use faer::{Conj, MatMut, Par};
use nalgebra::{SMatrix, SVector};

/// 3×12 map from an element's nodal DOFs to the displacement of its rail-head point.
pub type HeadRow = SMatrix<f64, 3, 12>;

/// Why the track side failed.
#[derive(Debug, thiserror::Error)]
pub enum TrackStepError {
    /// The effective matrix is not positive definite.
    #[error("effective track matrix is not positive definite: {0}")]
    NotPositiveDefinite(String),
}

/// The effective matrix's Cholesky factor: computed once per case (or once per batch of
/// cases run in lock step) and only read after that, so several track states can share
/// it. Solves take the caller's scratch memory ([`Self::scratch`], [`BatchBuffer`]).
///
/// **Simplicial, always.** The factor is faer's *simplicial* LLᵀ (column by column, the
/// diagonal first in each column), forced whatever faer's supernodal heuristic would pick:
/// its triangular solves apply the same scalar operations in the same order to every
/// right-hand side, so that a column's result does not depend on how many other columns
/// are solved with it or where it sits among them. The step loop's solves go through
/// [`Self::solve_columns`], this crate's own kernel over faer's symbolic structure and
/// values: it interleaves the right-hand sides (row-major across the batch) so that each
/// entry of L is loaded once and applied to all of them, and it repeats faer's per-column
/// arithmetic exactly (`x_j ← x_j·(1/l_jj)`, `x_i ← x_i − l_ij·x_j` forward; backward the
/// column's entries accumulated in reverse storage order from zero, then
/// `x_j ← (x_j − acc)·(1/l_jj)`), so one column through it is bit-identical to faer's own
/// solve (tested), and k columns are bit-identical to k single solves. (A supernodal
/// factor's dense kernels block the columns differently by their count, so they could not
/// promise that.)
pub struct EffectiveFactor {
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    n: usize,
    /// L's column pointers and row indices (32-bit), faer's simplicial storage order.
    l_col_ptr: Vec<u32>,
    l_row: Vec<u32>,
    /// The fill-reducing permutation: row i of the permuted system is row `perm_fwd[i]`
    /// of the original; `perm_inv` its inverse.
    perm_fwd: Vec<u32>,
    perm_inv: Vec<u32>,
}

/// Calls `$f::<K>(chunk, buf)` with the chunk's length as the const `K` (1 …
/// [`MAX_INTERLEAVE`]): the interleaved kernels are compiled per width, so that their
/// inner loops over the batch are fixed-length (vectorised, no bounds checks).
macro_rules! interleave {
    ($($f:ident).+, $chunk:expr, $buf:expr) => {
        match $chunk.len() {
            1 => $($f).+::<1>($chunk, $buf),
            2 => $($f).+::<2>($chunk, $buf),
            3 => $($f).+::<3>($chunk, $buf),
            4 => $($f).+::<4>($chunk, $buf),
            5 => $($f).+::<5>($chunk, $buf),
            6 => $($f).+::<6>($chunk, $buf),
            7 => $($f).+::<7>($chunk, $buf),
            8 => $($f).+::<8>($chunk, $buf),
            _ => unreachable!("chunks of at most MAX_INTERLEAVE"),
        }
    };
}

/// Most right-hand sides [`EffectiveFactor::solve_columns`] interleaves in one pass; more
/// are solved in passes of this many.
pub const MAX_INTERLEAVE: usize = 8;

/// The interleaved work arrays of [`TrackSystem::prepare_states`] (grown on first use).
#[derive(Debug, Default)]
pub struct HistoryBuffer {
    a: Vec<f64>,
    v: Vec<f64>,
    y: Vec<f64>,
}

/// The interleaved work array of [`EffectiveFactor::solve_columns`], owned by whoever
/// solves (grown on first use, then reused: no allocation in the step loop).
#[derive(Debug, Default)]
pub struct BatchBuffer {
    x: Vec<f64>,
}

impl EffectiveFactor {
    /// Factorises `αM + γC + K` of `model` (symbolic and numeric).
    pub fn new(model: &TrackModel, c: Coefficients) -> Result<Self, TrackStepError> {
        let sys = &model.matrices;
        let n = sys.n();
        let vals: Vec<f64> = (0..sys.k.len())
            .map(|p| c.alpha * sys.m[p] + c.gamma * sys.c[p] + sys.k[p])
            .collect();
        let symbolic = factorize_symbolic_cholesky(
            sys.symbolic.as_ref(),
            faer::Side::Lower,
            Default::default(),
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
                ..Default::default()
            },
        )
        .map_err(|e| TrackStepError::NotPositiveDefinite(format!("{e:?}")))?;
        let SymbolicCholeskyRaw::Simplicial(simplicial) = symbolic.raw() else {
            unreachable!("a simplicial factor was forced");
        };
        let l = simplicial.factor();
        let to_u32 = |v: &[usize]| v.iter().map(|&i| i as u32).collect::<Vec<u32>>();
        let (l_col_ptr, l_row) = (to_u32(l.col_ptr()), to_u32(l.row_idx()));
        let (perm_fwd, perm_inv) = match symbolic.perm() {
            Some(p) => {
                let (f, i) = p.arrays();
                (to_u32(f), to_u32(i))
            }
            None => ((0..n as u32).collect(), (0..n as u32).collect()),
        };
        let mut scratch = MemBuffer::new(
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
        );
        let mut f = Self {
            l_values: vec![0.0; symbolic.len_val()],
            symbolic,
            n,
            l_col_ptr,
            l_row,
            perm_fwd,
            perm_inv,
        };
        let a = SparseColMatRef::new(sys.symbolic.as_ref(), &vals);
        f.symbolic
            .factorize_numeric_llt::<f64>(
                &mut f.l_values,
                a,
                faer::Side::Lower,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut scratch),
                Default::default(),
            )
            .map_err(|e| TrackStepError::NotPositiveDefinite(format!("{e:?}")))?;
        Ok(f)
    }

    /// Scratch memory for solves of up to `nrhs` right-hand sides at once.
    pub fn scratch(&self, nrhs: usize) -> Scratch {
        Scratch {
            buf: MemBuffer::new(StackReq::any_of(&[self
                .symbolic
                .solve_in_place_scratch::<f64>(nrhs.max(1), Par::Seq)])),
            nrhs: nrhs.max(1),
        }
    }

    /// Solves `K̂ X = B` in place for the columns of `b` (at most `scratch`'s count).
    pub fn solve_in_place(&self, b: MatMut<'_, f64>, scratch: &mut Scratch) {
        debug_assert!(b.ncols() <= scratch.nrhs);
        LltRef::new(&self.symbolic, &self.l_values).solve_in_place_with_conj(
            Conj::No,
            b,
            Par::Seq,
            MemStack::new(&mut scratch.buf),
        );
    }

    /// Solves `K̂ x = b` in place for one vector (faer's own solve).
    pub fn solve_vec(&self, x: &mut [f64], scratch: &mut Scratch) {
        let n = self.n;
        let m = faer::MatMut::from_column_major_slice_mut(x, n, 1);
        self.solve_in_place(m, scratch);
    }

    /// Solves `K̂ xᵢ = bᵢ` in place for every vector of `cols` (each of length n), with the
    /// interleaved kernel (type docs): passes of up to [`MAX_INTERLEAVE`] columns, each
    /// column's result bit-identical to a solve of it alone.
    pub fn solve_columns(&self, cols: &mut [&mut [f64]], buf: &mut BatchBuffer) {
        simd::kernel!(Solve<'a, 'b> { f: &'a EffectiveFactor, cols: &'a mut [&'b mut [f64]], buf: &'a mut BatchBuffer } => {
            for chunk in cols.chunks_mut(MAX_INTERLEAVE) {
                interleave!(f.interleaved, chunk, buf);
            }
        });
        simd::dispatch(Solve { f: self, cols, buf });
    }

    /// The kernel for exactly `K` columns: gather (permuted) into rows of K, forward and
    /// backward substitution with faer's per-column arithmetic, scatter back.
    #[inline(always)]
    fn interleaved<const K: usize>(&self, cols: &mut [&mut [f64]], buf: &mut BatchBuffer) {
        let n = self.n;
        debug_assert_eq!(cols.len(), K);
        if buf.x.len() < n * K {
            buf.x.resize(n * K, 0.0);
        }
        let x = &mut buf.x[..n * K];
        let (cp, ri, lv) = (&self.l_col_ptr, &self.l_row, &self.l_values);
        for (i, &src) in self.perm_fwd.iter().enumerate() {
            for c in 0..K {
                x[i * K + c] = cols[c][src as usize];
            }
        }
        // Forward: L y = b.
        for j in 0..n {
            let (a, b) = (cp[j] as usize, cp[j + 1] as usize);
            let dinv = 1.0 / lv[a];
            let mut xj = [0.0f64; K];
            {
                let row: &mut [f64; K] = (&mut x[j * K..j * K + K]).try_into().unwrap();
                for c in 0..K {
                    xj[c] = row[c] * dinv;
                    row[c] = xj[c];
                }
            }
            for p in a + 1..b {
                let i = ri[p] as usize;
                let l = lv[p];
                let row: &mut [f64; K] = (&mut x[i * K..i * K + K]).try_into().unwrap();
                for c in 0..K {
                    row[c] -= l * xj[c];
                }
            }
        }
        // Backward: Lᵀ x = y.
        for j in (0..n).rev() {
            let (a, b) = (cp[j] as usize, cp[j + 1] as usize);
            let mut acc = [0.0f64; K];
            for p in (a + 1..b).rev() {
                let i = ri[p] as usize;
                let l = lv[p];
                let row: &[f64; K] = (&x[i * K..i * K + K]).try_into().unwrap();
                for c in 0..K {
                    acc[c] += l * row[c];
                }
            }
            let dinv = 1.0 / lv[a];
            let row: &mut [f64; K] = (&mut x[j * K..j * K + K]).try_into().unwrap();
            for c in 0..K {
                row[c] = (row[c] - acc[c]) * dinv;
            }
        }
        for (i, &src) in self.perm_inv.iter().enumerate() {
            let s = src as usize;
            for c in 0..K {
                cols[c][i] = x[s * K + c];
            }
        }
    }

    /// Order of the matrix.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Nonzeros of the factor L.
    pub fn factor_nonzeros(&self) -> usize {
        self.l_values.len()
    }
}

/// Scratch memory of [`EffectiveFactor`]'s solves, owned by whoever solves.
pub struct Scratch {
    buf: MemBuffer,
    nrhs: usize,
}

/// Where a wheel touches a rail: element, local coordinate, the nodal DOFs and the
/// head-point interpolation.
#[derive(Debug, Clone, Copy)]
pub struct RailPoint {
    /// Rail.
    pub side: Side,
    /// Element index (its nodes are `elem` and `elem + 1`).
    pub elem: usize,
    /// Local coordinate ξ ∈ [0, 1].
    pub xi: f64,
    /// Global DOFs of the element's 12 nodal DOFs (node `elem` 0…5, node `elem + 1` 0…5).
    pub dofs: [usize; 12],
    /// `u_head = row · q_e`.
    pub row: HeadRow,
}

impl RailPoint {
    /// Head displacement (x, y, z) from a global vector.
    #[inline]
    pub fn eval(&self, x: &[f64]) -> [f64; 3] {
        let mut u = [0.0; 3];
        for (k, &d) in self.dofs.iter().enumerate() {
            let q = x[d];
            if q != 0.0 {
                for (r, ur) in u.iter_mut().enumerate() {
                    *ur += self.row[(r, k)] * q;
                }
            }
        }
        u
    }

    /// Adds the nodal loads of the force `f` (x, y, z) acting on the rail head to `rhs`.
    #[inline]
    pub fn add_load(&self, f: [f64; 3], rhs: &mut [f64]) {
        for (k, &d) in self.dofs.iter().enumerate() {
            rhs[d] += self.row[(0, k)] * f[0] + self.row[(1, k)] * f[1] + self.row[(2, k)] * f[2];
        }
    }
}

/// Locates contact points on the rails.
#[derive(Debug, Clone)]
pub struct RailGeometry {
    x0: f64,
    le: f64,
    elements: usize,
    per_bay: usize,
    head: f64,
    section: timoshenko::BeamSection,
    node_dof: [Vec<usize>; 2],
}

impl RailGeometry {
    /// The rail geometry of `model`.
    pub fn new(model: &TrackModel) -> Self {
        let x = &model.rail_x;
        let r = &model.params.rail;
        Self {
            x0: x[0],
            le: x[1] - x[0],
            elements: x.len() - 1,
            per_bay: model.params.layout.rail_elements_per_bay,
            head: r.height - r.neutral_axis_height,
            section: model.rail_section,
            node_dof: model.rail_node_dof.clone(),
        }
    }

    /// Track length covered by the rails, m: `[start, end]`.
    pub fn span(&self) -> (f64, f64) {
        (self.x0, self.x0 + self.le * self.elements as f64)
    }

    /// Element length, m.
    pub fn element_length(&self) -> f64 {
        self.le
    }

    /// Height of the contact point above the rail's axis, m.
    pub fn head_height(&self) -> f64 {
        self.head
    }

    /// The contact point at `x` on rail `side` (x is clamped to the rails).
    pub fn point(&self, side: Side, x: f64) -> RailPoint {
        let s = ((x - self.x0) / self.le).clamp(0.0, self.elements as f64);
        let elem = (s.floor() as usize).min(self.elements - 1);
        let xi = s - elem as f64;
        let n: Shape6x12 = timoshenko::shape(&self.section, self.le, xi);
        let h = self.head;
        // u_head = H · [u; θ], H = [[1,0,0, 0,−h,0], [0,1,0, h,0,0], [0,0,1, 0,0,0]].
        let mut row = HeadRow::zeros();
        for k in 0..12 {
            row[(0, k)] = n[(0, k)] - h * n[(4, k)];
            row[(1, k)] = n[(1, k)] + h * n[(3, k)];
            row[(2, k)] = n[(2, k)];
        }
        let nd = &self.node_dof[side.index()];
        let mut dofs = [0; 12];
        for a in 0..6 {
            dofs[a] = nd[elem] + a;
            dofs[6 + a] = nd[elem + 1] + a;
        }
        RailPoint {
            side,
            elem,
            xi,
            dofs,
            row,
        }
    }
}

/// Columns of `K̂⁻¹` for the nodes of one reference bay in the middle of the track (both
/// rails, 6 DOFs each, nodes `bay·n_e … bay·n_e + n_e`), restricted to the same DOFs:
/// the local dynamic flexibility of the rails.
#[derive(Debug, Clone)]
pub struct LocalFlexibility {
    per_bay: usize,
    /// `table[(i, j)] = (K̂⁻¹)[dofs[i], dofs[j]]`.
    table: nalgebra::DMatrix<f64>,
    /// The same columns over a window of ±[`WINDOW_BAYS`] bays around the reference bay,
    /// for [`Self::free_head`]; `None` when the track is too short for it.
    window: Option<Window>,
}

/// Half-width of the window of [`LocalFlexibility::free_head`], bays. A column of K̂⁻¹
/// decays with the distance from its DOF: at Δt = 1e-4 s the mass term αM dominates K̂ and
/// the slowest decay, the rail's axial one, has a length √(EA/αm) ≈ 0.37 m, so over
/// 6 bays (3.6 m) the truncated part is ~e⁻¹⁰ of the column. The estimate only steers the
/// iteration (every step is checked against the exact solve): a worse truncation costs a
/// second solve in that step, never accuracy.
pub const WINDOW_BAYS: usize = 8;

/// Windowed K̂⁻¹ columns of the reference nodes; DOFs are numbered bay by bay with a
/// constant stride (all bays but the last), so a window moves by whole strides.
#[derive(Debug, Clone)]
struct Window {
    /// DOFs per bay.
    stride: usize,
    /// First DOF of the window at the reference bay.
    lo: usize,
    /// Window length, DOFs.
    len: usize,
    /// Reference bay.
    bay: usize,
    /// Bays of the track (sleepers); bays 0 … sleepers − 2 have the constant stride.
    bays: usize,
    /// Node-major: the 6 columns (table order) of node `n` at rows `i` of the window at
    /// `cols[(n·len + i)·6 + d]`, so that an element's columns are two sequential streams of
    /// 6 entries a row (a window row is read whole by [`LocalFlexibility::free_heads`]).
    cols: Vec<f64>,
}

impl Window {
    /// The window's rows of node `n`'s 6 columns (table order), row-major.
    fn node_block(&self, n: usize) -> &[f64] {
        &self.cols[n * self.len * 6..(n + 1) * self.len * 6]
    }

    /// Entry `i` of column `c` (table order).
    fn at(&self, i: usize, c: usize) -> f64 {
        self.cols[((c / 6) * self.len + i) * 6 + c % 6]
    }
}

impl LocalFlexibility {
    /// Computes the table with one multi-right-hand-side solve.
    pub fn new(model: &TrackModel, geo: &RailGeometry, factor: &EffectiveFactor) -> Self {
        let per_bay = geo.per_bay;
        let bay = (model.params.layout.sleepers - 1) / 2;
        let mut dofs = Vec::new();
        for side in Side::BOTH {
            for node in bay * per_bay..=(bay + 1) * per_bay {
                for d in 0..6 {
                    dofs.push(model.rail_dof(side, node, d));
                }
            }
        }
        let n = model.ndof();
        let m = dofs.len();
        let mut b = faer::Mat::<f64>::zeros(n, m);
        for (j, &d) in dofs.iter().enumerate() {
            b[(d, j)] = 1.0;
        }
        // Solve in blocks of 16 right-hand sides.
        let block = 16;
        let mut scratch = factor.scratch(block);
        for start in (0..m).step_by(block) {
            let end = (start + block).min(m);
            factor.solve_in_place(b.as_mut().subcols_mut(start, end - start), &mut scratch);
        }
        let table = nalgebra::DMatrix::from_fn(m, m, |i, j| b[(dofs[i], j)]);
        let ns = model.params.layout.sleepers;
        let stride = model.rail_node_dof[0][per_bay] - model.rail_node_dof[0][0];
        let w = WINDOW_BAYS;
        let window = (bay >= w && bay + w + 2 <= ns).then(|| {
            let lo = (bay - w) * stride;
            let len = (2 * w + 1) * stride;
            let mut cols = Vec::with_capacity(m * len);
            for node in 0..m / 6 {
                for i in lo..lo + len {
                    cols.extend((0..6).map(|d| b[(i, node * 6 + d)]));
                }
            }
            Window {
                stride,
                lo,
                len,
                bay,
                bays: ns,
                cols,
            }
        });
        Self {
            per_bay,
            table,
            window,
        }
    }

    /// The head displacement at `p` that the right-hand side `r` alone produces,
    /// `row · (K̂⁻¹ r)[dofs]`, from the windowed columns of the reference bay moved to
    /// `p`'s bay; `None` where the window does not fit the track.
    pub fn free_head(&self, p: &RailPoint, r: &[f64]) -> Option<[f64; 3]> {
        let mut u = [[0.0; 3]];
        self.free_heads(p, &[r], &mut u).then_some(u[0])
    }

    /// [`Self::free_head`] at one point `p` for several right-hand sides `rs` at once
    /// (cases in lock step whose wheel is at the same point): each table entry is loaded
    /// once for all of them, and each right-hand side gets the operations of a lone one in
    /// their order, so its result does not depend on the others. Writes
    /// `out[m]` for `rs[m]`; false (nothing written) where the window does not fit.
    pub fn free_heads(&self, p: &RailPoint, rs: &[&[f64]], out: &mut [[f64; 3]]) -> bool {
        let Some(w) = self.window.as_ref() else {
            return false;
        };
        let bay = p.elem / self.per_bay;
        if bay < WINDOW_BAYS || bay + WINDOW_BAYS + 2 > w.bays {
            return false;
        }
        let k = p.elem % self.per_bay;
        let start = w.lo + bay * w.stride - w.bay * w.stride;
        let c0 = self.index(p.side, k, 0);
        simd::kernel!(Heads<'a, 'b> { w: &'a Window, p: &'a RailPoint, start: usize, c0: usize, rs: &'a [&'b [f64]], out: &'a mut [[f64; 3]] } => {
            LocalFlexibility::windowed_heads(w, p, start, c0, rs, out)
        });
        simd::dispatch(Heads {
            w,
            p,
            start,
            c0,
            rs,
            out,
        });
        true
    }

    /// The kernel of [`Self::free_heads`]: the members in blocks of [`HEADS_BLOCK`], each
    /// block one pass over the element's two node blocks of the window with its
    /// accumulators in registers. Every member's sums are taken over the window in order,
    /// as for a member alone (the same bits whatever the block).
    #[inline(always)]
    fn windowed_heads(
        w: &Window,
        p: &RailPoint,
        start: usize,
        c0: usize,
        rs: &[&[f64]],
        out: &mut [[f64; 3]],
    ) {
        debug_assert_eq!(c0 % 6, 0);
        let (na, nb) = (w.node_block(c0 / 6), w.node_block(c0 / 6 + 1));
        for (rs, out) in rs.chunks(HEADS_BLOCK).zip(out.chunks_mut(HEADS_BLOCK)) {
            match rs.len() {
                1 => heads_block::<1>(na, nb, start, rs, p, out),
                2 => heads_block::<2>(na, nb, start, rs, p, out),
                3 => heads_block::<3>(na, nb, start, rs, p, out),
                4 => heads_block::<4>(na, nb, start, rs, p, out),
                _ => unreachable!("blocks of at most HEADS_BLOCK"),
            }
        }
    }

    /// Table row of (side, node offset in the reference bay, DOF).
    fn index(&self, side: Side, offset: usize, dof: usize) -> usize {
        (side.index() * (self.per_bay + 1) + offset) * 6 + dof
    }

    /// `∂u_head(a)/∂F(b)`: the 3×3 flexibility between the head points `a` and `b`, from
    /// the windowed columns of `a`'s nodes moved to `a`'s bay (exact up to the window's
    /// truncation, for any `b` inside the window: the wheels of one bogie), else — or without
    /// a window — from the reference table for two points on the same element (the two
    /// wheels of a wheelset; exact at the reference bay, elsewhere the periodic
    /// approximation), else zero (wheels far apart).
    pub fn between(&self, a: &RailPoint, b: &RailPoint) -> SMatrix<f64, 3, 3> {
        let k = a.elem % self.per_bay;
        let mut z = SMatrix::<f64, 12, 12>::zeros();
        if let Some(w) = &self.window {
            let bay = a.elem / self.per_bay;
            if bay >= WINDOW_BAYS && bay + WINDOW_BAYS + 2 <= w.bays {
                let start = w.lo + bay * w.stride - w.bay * w.stride;
                if b.dofs.iter().all(|&d| d >= start && d < start + w.len) {
                    let c0 = self.index(a.side, k, 0);
                    for j in 0..12 {
                        for i in 0..12 {
                            z[(i, j)] = w.at(b.dofs[j] - start, c0 + i);
                        }
                    }
                    return a.row * z * b.row.transpose();
                }
            }
        }
        if a.elem != b.elem {
            return SMatrix::zeros();
        }
        for i in 0..12 {
            let ii = self.index(a.side, k + i / 6, i % 6);
            for j in 0..12 {
                z[(i, j)] = self.table[(ii, self.index(b.side, k + j / 6, j % 6))];
            }
        }
        a.row * z * b.row.transpose()
    }
}

/// Members [`LocalFlexibility::free_heads`] accumulates in registers at once: 4 × 12
/// accumulators and one row of 12 window entries fill AVX2's 16 registers.
const HEADS_BLOCK: usize = 4;

/// [`LocalFlexibility::windowed_heads`] for `B` members: `q_m = Zᵀ r_m` over the window
/// (`na`, `nb`: the window's rows of the element's two nodes, 6 entries each), then
/// `row · q_m`.
#[inline(always)]
fn heads_block<const B: usize>(
    na: &[f64],
    nb: &[f64],
    start: usize,
    rs: &[&[f64]],
    p: &RailPoint,
    out: &mut [[f64; 3]],
) {
    let len = na.len() / 6;
    let r: [&[f64]; B] = std::array::from_fn(|m| &rs[m][start..start + len]);
    let mut q = [[0.0f64; 12]; B];
    for (i, (za, zb)) in na.chunks_exact(6).zip(nb.chunks_exact(6)).enumerate() {
        let z: [f64; 12] = std::array::from_fn(|c| if c < 6 { za[c] } else { zb[c - 6] });
        for m in 0..B {
            let ri = r[m][i];
            for c in 0..12 {
                q[m][c] += z[c] * ri;
            }
        }
    }
    for (qm, o) in q.iter().zip(out.iter_mut()) {
        let mut u = [0.0; 3];
        for (i, &qi) in qm.iter().enumerate() {
            for (r_, ur) in u.iter_mut().enumerate() {
                *ur += p.row[(r_, i)] * qi;
            }
        }
        *o = u;
    }
}

/// A symmetric matrix's lower triangle in compact CSC form (32-bit indices, only the
/// nonzero entries): `y −= A x` reads each stored value once.
#[derive(Debug, Clone)]
struct LowerCsc {
    col_ptr: Vec<u32>,
    row: Vec<u32>,
    val: Vec<f64>,
}

impl LowerCsc {
    /// The nonzeros of the lower triangle of `vals` on the shared pattern of `model`.
    fn new(model: &TrackModel, vals: &[f64]) -> Self {
        let sys = &model.matrices;
        let cp = sys.symbolic.col_ptr();
        let ri = sys.symbolic.row_idx();
        let mut col_ptr = Vec::with_capacity(sys.n() + 1);
        let (mut row, mut val) = (Vec::new(), Vec::new());
        col_ptr.push(0);
        for j in 0..sys.n() {
            for p in cp[j]..cp[j + 1] {
                if ri[p] >= j && vals[p] != 0.0 {
                    row.push(ri[p] as u32);
                    val.push(vals[p]);
                }
            }
            col_ptr.push(row.len() as u32);
        }
        Self { col_ptr, row, val }
    }

    /// `y −= A x` for `K` interleaved vectors (entry i of vector c at `i·K + c`), with
    /// [`Self::sub_mul`]'s operations in its order for each of them: the same bits.
    #[inline(always)]
    fn sub_mul_k<const K: usize>(&self, x: &[f64], y: &mut [f64]) {
        let n = self.col_ptr.len() - 1;
        for j in 0..n {
            let (a, b) = (self.col_ptr[j] as usize, self.col_ptr[j + 1] as usize);
            let xj: [f64; K] = x[j * K..j * K + K].try_into().unwrap();
            let mut acc = [0.0f64; K];
            for p in a..b {
                let i = self.row[p] as usize;
                let v = self.val[p];
                let yi: &mut [f64; K] = (&mut y[i * K..i * K + K]).try_into().unwrap();
                for c in 0..K {
                    yi[c] -= v * xj[c];
                }
                if i != j {
                    let xi: &[f64; K] = (&x[i * K..i * K + K]).try_into().unwrap();
                    for c in 0..K {
                        acc[c] += v * xi[c];
                    }
                }
            }
            for c in 0..K {
                y[j * K + c] -= acc[c];
            }
        }
    }

    /// `y −= A x` (A symmetric, from its lower triangle): [`Self::sub_mul_k`] of one vector.
    #[inline]
    fn sub_mul(&self, x: &[f64], y: &mut [f64]) {
        self.sub_mul_k::<1>(x, y);
    }
}

/// The track's constant operators of a step: the factor of the effective matrix and the
/// lower triangles of M and C for the history right-hand side. Built once per case and
/// only read by the step loop, so that several [`TrackState`]s can share one (cases run
/// in lock step through one factor).
pub struct TrackSystem {
    /// The factor of the effective matrix.
    pub factor: EffectiveFactor,
    m: LowerCsc,
    c: LowerCsc,
}

/// The track's state at the current step and the per-step work vectors of one run.
pub struct TrackState {
    /// Displacement history (x at the current step, velocity, acceleration).
    pub hist: History,
    /// The history part of the right-hand side, `−M a_h − C v_h` (+ static loads).
    pub rhs_hist: Vec<f64>,
    /// Work vector: the right-hand side, then the solution.
    pub work: Vec<f64>,
    a_h: Vec<f64>,
    v_h: Vec<f64>,
    buf: BatchBuffer,
}

impl TrackSystem {
    /// The operators of `model` with its factor `factor`.
    pub fn new(model: &TrackModel, factor: EffectiveFactor) -> Self {
        Self {
            factor,
            m: LowerCsc::new(model, &model.matrices.m),
            c: LowerCsc::new(model, &model.matrices.c),
        }
    }

    /// A state of this track at rest at `x0` (scheme `c`).
    pub fn state(&self, c: Coefficients, x0: &[f64]) -> TrackState {
        let n = x0.len();
        TrackState {
            hist: History::at_rest(c, x0),
            rhs_hist: vec![0.0; n],
            work: vec![0.0; n],
            // At rest the acceleration α x + a_h ([`TrackState::acceleration`]) is zero:
            // α x₀ + (−α x₀) = +0 exactly. Every step's history right-hand side overwrites it.
            a_h: x0.iter().map(|&x| -(c.alpha * x)).collect(),
            v_h: vec![0.0; n],
            buf: BatchBuffer::default(),
        }
    }

    /// Computes `st.rhs_hist = −M a_h − C v_h` for the next step (gravity of the track is
    /// not modelled: its static deflection is not of interest). M and C are read once
    /// each, as compact lower triangles.
    pub fn prepare(&self, st: &mut TrackState) {
        st.hist.predictors(&mut st.a_h, &mut st.v_h);
        st.rhs_hist.iter_mut().for_each(|v| *v = 0.0);
        self.m.sub_mul(&st.a_h, &mut st.rhs_hist);
        self.c.sub_mul(&st.v_h, &mut st.rhs_hist);
    }

    /// The right-hand side of a step's track solve, for the contact forces on the rail
    /// heads `loads` (point, force): `st.work = rhs_hist + Σ loads`.
    pub fn load(&self, st: &mut TrackState, loads: impl Iterator<Item = (RailPoint, [f64; 3])>) {
        st.work.copy_from_slice(&st.rhs_hist);
        for (p, f) in loads {
            p.add_load(f, &mut st.work);
        }
    }

    /// The track solve of a step: `st.work = K̂⁻¹ (rhs_hist + Σ loads)` ([`Self::load`],
    /// then [`Self::solve_loaded`] of this one state).
    pub fn solve(&self, st: &mut TrackState, loads: impl Iterator<Item = (RailPoint, [f64; 3])>) {
        self.load(st, loads);
        let TrackState { work, buf, .. } = st;
        self.factor.solve_columns(&mut [work.as_mut_slice()], buf);
    }

    /// The track solves of several states in lock step, each loaded by [`Self::load`]:
    /// `work = K̂⁻¹ work` for every state, through one interleaved pass over the factor
    /// (each state's result bit-identical to its solve alone). `buf` is the batch's work
    /// array.
    pub fn solve_loaded(&self, works: &mut [&mut [f64]], buf: &mut BatchBuffer) {
        self.factor.solve_columns(works, buf);
    }

    /// [`Self::prepare`] for several states in lock step: each state's predictors, then one
    /// interleaved pass over M and one over C for all of them (passes of up to
    /// [`MAX_INTERLEAVE`]), so each stored entry is loaded once per pass; every state's
    /// `rhs_hist` bit-identical to its own [`Self::prepare`].
    pub fn prepare_states(&self, states: &mut [&mut TrackState], buf: &mut HistoryBuffer) {
        simd::kernel!(Prepare<'a, 'b> { sys: &'a TrackSystem, states: &'a mut [&'b mut TrackState], buf: &'a mut HistoryBuffer } => {
            for chunk in states.chunks_mut(MAX_INTERLEAVE) {
                interleave!(sys.prepare_k, chunk, buf);
            }
        });
        simd::dispatch(Prepare {
            sys: self,
            states,
            buf,
        });
    }

    #[inline(always)]
    fn prepare_k<const K: usize>(&self, states: &mut [&mut TrackState], buf: &mut HistoryBuffer) {
        let n = states[0].work.len();
        for b in [&mut buf.a, &mut buf.v, &mut buf.y] {
            if b.len() < n * K {
                b.resize(n * K, 0.0);
            }
        }
        let (xa, xv, y) = (
            &mut buf.a[..n * K],
            &mut buf.v[..n * K],
            &mut buf.y[..n * K],
        );
        for st in states.iter_mut() {
            let st = &mut **st;
            st.hist.predictors(&mut st.a_h, &mut st.v_h);
        }
        // The transposes run along the interleaved arrays (row i of K at a time), so each
        // is one sequential pass and K sequential streams, not K strided passes. (Computing
        // the predictors inside this loop was slower: their divisions no longer vectorise.)
        {
            let ah: [&[f64]; K] = std::array::from_fn(|c| &states[c].a_h[..n]);
            let vh: [&[f64]; K] = std::array::from_fn(|c| &states[c].v_h[..n]);
            for (i, (ra, rv)) in xa
                .chunks_exact_mut(K)
                .zip(xv.chunks_exact_mut(K))
                .enumerate()
            {
                for c in 0..K {
                    ra[c] = ah[c][i];
                    rv[c] = vh[c][i];
                }
            }
        }
        y.iter_mut().for_each(|v| *v = 0.0);
        self.m.sub_mul_k::<K>(xa, y);
        self.c.sub_mul_k::<K>(xv, y);
        let out: [&mut [f64]; K] = {
            let mut it = states.iter_mut();
            std::array::from_fn(|_| &mut it.next().expect("K states").rhs_hist[..n])
        };
        for (i, row) in y.chunks_exact(K).enumerate() {
            for c in 0..K {
                out[c][i] = row[c];
            }
        }
    }

    /// Stored entries of M and C that [`Self::prepare`] reads each step (their lower
    /// triangles' nonzeros).
    pub fn history_nonzeros(&self) -> usize {
        self.m.val.len() + self.c.val.len()
    }
}

impl TrackState {
    /// The history part `v_h` of the next step's head velocity at `p` (after
    /// [`TrackSystem::prepare`]): the velocity is `γ·u_head + v_h`.
    pub fn history_velocity(&self, p: &RailPoint) -> [f64; 3] {
        p.eval(&self.v_h)
    }

    /// Accepts the solution in `work` as the new step.
    pub fn accept(&mut self) {
        let TrackState {
            hist,
            work,
            a_h,
            v_h,
            ..
        } = self;
        hist.advance_with(work, a_h, v_h);
    }

    /// The acceleration of the step last accepted (valid until the next step's history
    /// right-hand side); zero at rest, before the first step.
    pub fn acceleration(&self) -> super::scheme::Acceleration<'_> {
        super::scheme::Acceleration {
            x: &self.hist.x,
            a_h: &self.a_h,
            alpha: self.hist.coefficients().alpha,
        }
    }
}

/// 3-vector helper.
pub type V3 = SVector<f64, 3>;
