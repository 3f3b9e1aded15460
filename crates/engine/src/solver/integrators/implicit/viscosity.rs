//! The implicit viscosity solve of the implicit scheme (docs/equations.md, "Implicit scheme"):
//! backward Euler on the Morris pairwise Laplacian (the explicit operator of
//! `forces::momentum`, `ViscousOperator::Laplacian`), multiplied by the particle masses so that
//! the system is symmetric positive definite (Weiler et al. 2018 solve the same kind of system
//! with CG):
//!
//! ```text
//! m_i v_i + dt sum_j k_ij (v_i - v_j) + dt sum_w k_iw B_iw (v_i - v_w) + dt eta_s A P_t (v_i - v_w)
//!     = m_i v*_i,
//! k_ij = -m_i m_j (eta_i + eta_j)/(rho_i rho_j) (r_ij . grad W_ij)/(r_ij^2 + 0.01 h^2)  >= 0,
//! k_iw = -m_i 2 eta_i / rho_i (r_iw . grad W_iw)/(r_iw^2 + 0.01 h^2) V_w                 >= 0,
//! ```
//!
//! with `B_iw` the ghost-velocity map of the wall's condition (`WallCondition::ghost_coupling`),
//! `A = dx^(D-1)` the contact area and `P_t = I - n n^T` for the particle next to a Murata wall
//! (Eq. 20's eta_s term as an implicit drag). The wall terms with `v_w` go to the right-hand
//! side. Solved matrix-free with block-Jacobi PCG ([`super::cg`]); pair weights are stored per
//! neighbour-list entry once per Picard pass.

use super::cg::BlockOperator;
use super::PairGeometry;
use crate::base::dim::{deviator, shear_rate_invariant, sym, Tensor, Vector};
use crate::forces::{
    laplacian_weight, transpose_stress, velocity_gradient, wall_laplacian_weight, ForceContext,
    ViscosityMean,
};
use crate::model::walls::WallCondition;
use crate::particles::neighbours::NeighbourList;
use crate::particles::{Fluid, Walls};
use rayon::prelude::*;

/// Marks a particle without a Murata wall next to it.
pub const NO_WALL: u32 = u32::MAX;

use crate::base::parallel::{IMPLICIT_MAX_CHUNK as MAX_CHUNK, MIN_CHUNK};

/// The assembled system: per-pair weights `dt k_ij`, per-particle diagonal blocks and their
/// inverses, and the right-hand side.
#[derive(Clone, Debug, Default)]
pub struct ViscousSystem<const D: usize> {
    /// `dt k_ij` per fluid-fluid pair (0 beyond the support).
    pub k: Vec<f64>,
    /// Diagonal block of row i.
    pub diag: Vec<Tensor<D>>,
    /// Its inverse (the block-Jacobi preconditioner).
    pub diag_inv: Vec<Tensor<D>>,
    /// Right-hand side `m_i v*_i` plus the known wall terms.
    pub rhs: Vec<Vector<D>>,
    /// `V_w B_iw` per fluid-wall entry for the transposed-gradient term (empty without it).
    pub wall_b: Vec<Tensor<D>>,
    /// `V_j grad_i W_ij` per fluid-fluid entry for the transposed-gradient term.
    pub w_ff: Vec<Vector<D>>,
    /// `sum_j V_j grad_i W_ij` per fluid particle for the transposed-gradient term.
    pub c_ff: Vec<Vector<D>>,
    /// Scratch: the wall-velocity stresses of the right-hand side, then the stresses of the
    /// operator's argument.
    pub t_hat: Vec<Tensor<D>>,
    /// Viscosity of each particle's transposed-gradient stress
    /// (`ViscosityMean::transpose_viscosity`, Pa s); not filled with the arithmetic mean, whose
    /// transposed term takes the particles' own viscosities.
    pub eta_t: Vec<f64>,
}

/// The matrix-free operator of [`ViscousSystem`] over the fluid neighbour lists.
pub struct ViscousMatrix<'a, const D: usize> {
    /// Fluid-fluid lists.
    pub nl: &'a NeighbourList,
    /// The system.
    pub sys: &'a ViscousSystem<D>,
    /// The transposed-gradient term (`viscous_operator = "laplacian-transpose"`) and the
    /// per-particle stresses `T_j` of the current argument (filled by `prepare`).
    pub transpose: Option<(TransposeTerm<'a, D>, &'a mut Vec<Tensor<D>>)>,
}

impl<const D: usize> BlockOperator<D> for ViscousMatrix<'_, D> {
    #[inline]
    fn row(&self, i: usize, x: impl Fn(usize) -> Vector<D>) -> Vector<D> {
        let sys = self.sys;
        let mut acc = sys.diag[i] * x(i);
        let base = self.nl.offset(i);
        let js = self.nl.of(i);
        match &self.transpose {
            None => {
                for (&j, k) in js.iter().zip(&sys.k[base..]) {
                    acc -= x(j as usize) * *k;
                }
            }
            Some((tt, t)) => {
                // The Laplacian and the transposed-gradient sums in one loop over the pairs
                // (TransposeTerm::row, fused: the same sums in the same order).
                let mut a = t[i] * tt.c_ff[i];
                for ((&j, k), w) in js.iter().zip(&sys.k[base..]).zip(&tt.w_ff[base..]) {
                    let j = j as usize;
                    acc -= x(j) * *k;
                    a += t[j] * w;
                }
                acc += tt.wall_row(i, t, a);
            }
        }
        acc
    }

    #[inline]
    fn precondition_row(&self, i: usize, r: &Vector<D>) -> Vector<D> {
        self.sys.diag_inv[i] * r
    }

    fn needs_prepare(&self) -> bool {
        self.transpose.is_some()
    }

    fn prepare(&mut self, x: &[Vector<D>]) {
        if let Some((tt, t)) = &mut self.transpose {
            tt.stresses(|i| tt.gradient(i, x), t);
        }
    }
}

/// The transposed-gradient term of `ViscousOperator::LaplacianTranspose` in the implicit
/// operator: `-dt m_i a_T(x)_i` with `a_T` the acceleration of `forces::momentum`,
/// `a_T,i = 1/rho_i [sum_j V_j (T_i + T_j) . grad_i W_ij + sum_w V_w B_iw T_i . grad_i W_iw]`,
/// `T_i = eta_i (G_i^T - (2/D) tr(G_i) I)` and `G_i(x) = -sum_j V_j (x_i - x_j) (x) grad_i W_ij
/// - sum_w V_w B_iw x_i (x) grad_i W_iw` (the wall velocities go to the right-hand side). It
/// is the Hessian of `dt/2 sum_i V_i eta_i [tr(G_i G_i) - (2/D) tr(G_i)^2]`, so symmetric; with
/// the Laplacian part it is `dt sum_i V_i 2 eta_i |dev sym G_i|^2` for smooth fields.
pub struct TransposeTerm<'a, const D: usize> {
    /// Fluid-fluid lists.
    pub fluid_fluid: &'a NeighbourList,
    /// Fluid-wall lists.
    pub fluid_wall: &'a NeighbourList,
    /// `grad_i W_iw` per fluid-wall entry.
    pub g_fw: &'a [Vector<D>],
    /// `V_w B_iw` per fluid-wall entry (zero beyond the support).
    pub wall_b: &'a [Tensor<D>],
    /// `V_j grad_i W_ij` per fluid-fluid entry.
    pub w_ff: &'a [Vector<D>],
    /// `c_i = sum_j V_j grad_i W_ij` per fluid particle.
    pub c_ff: &'a [Vector<D>],
    /// `m_j / rho_j` per fluid particle.
    pub vol: &'a [f64],
    /// Apparent viscosity per particle (Pa s).
    pub eta: &'a [f64],
    /// Time step (s).
    pub dt: f64,
}

impl<const D: usize> TransposeTerm<'_, D> {
    /// `G_i(x)`, the homogeneous velocity gradient (walls at rest). The fluid sum is
    /// evaluated as `sum_j x_j (x) w_ij - x_i (x) c_i` with `w_ij = V_j grad_i W_ij` and
    /// `c_i = sum_j w_ij`, the same sum with one product per pair.
    #[inline]
    pub fn gradient(&self, i: usize, x: &[Vector<D>]) -> Tensor<D> {
        let xi = x[i];
        let base = self.fluid_fluid.offset(i);
        let mut l = -(xi * self.c_ff[i].transpose());
        for (&j, w) in self.fluid_fluid.of(i).iter().zip(&self.w_ff[base..]) {
            l += x[j as usize] * w.transpose();
        }
        let wbase = self.fluid_wall.offset(i);
        for q in wbase..wbase + self.fluid_wall.of(i).len() {
            l -= (self.wall_b[q] * xi) * self.g_fw[q].transpose();
        }
        l
    }

    /// The wall-velocity part of the gradient, `+sum_w V_w B_iw v_w (x) grad_i W_iw`.
    #[inline]
    fn wall_gradient(&self, i: usize, walls: &Walls<D>) -> Tensor<D> {
        let mut l = Tensor::<D>::zeros();
        let wbase = self.fluid_wall.offset(i);
        for (k, &w) in self.fluid_wall.of(i).iter().enumerate() {
            let q = wbase + k;
            l += (self.wall_b[q] * walls.v[w as usize]) * self.g_fw[q].transpose();
        }
        l
    }

    /// `out_i = eta_i (G_i^T - (2/D) tr(G_i) I)` for the gradients `grad(i)`.
    pub fn stresses(&self, grad: impl Fn(usize) -> Tensor<D> + Sync, out: &mut Vec<Tensor<D>>) {
        out.resize(self.vol.len(), Tensor::<D>::zeros());
        out.par_iter_mut()
            .with_min_len(MIN_CHUNK)
            .with_max_len(MAX_CHUNK)
            .enumerate()
            .for_each(|(i, o)| *o = transpose_stress(self.eta[i], &grad(i)));
    }

    /// Row `i` of the term for the stresses `t`: `-dt V_i [sum_j V_j (T_i + T_j) . grad_i W_ij
    /// + sum_w V_w B_iw T_i . grad_i W_iw]`.
    #[inline]
    pub fn row(&self, i: usize, t: &[Tensor<D>]) -> Vector<D> {
        // sum_j (T_i + T_j) w_ij = T_i c_i + sum_j T_j w_ij.
        let mut a = t[i] * self.c_ff[i];
        let base = self.fluid_fluid.offset(i);
        for (&j, w) in self.fluid_fluid.of(i).iter().zip(&self.w_ff[base..]) {
            a += t[j as usize] * w;
        }
        self.wall_row(i, t, a)
    }

    /// Row `i` from its fluid sum `a = sum_j (T_i + T_j) V_j grad_i W_ij`: adds the wall
    /// sum and the factor `-dt V_i`.
    #[inline]
    pub fn wall_row(&self, i: usize, t: &[Tensor<D>], mut a: Vector<D>) -> Vector<D> {
        let ti = t[i];
        let wbase = self.fluid_wall.offset(i);
        for q in wbase..wbase + self.fluid_wall.of(i).len() {
            a += self.wall_b[q] * (ti * self.g_fw[q]);
        }
        a * (-self.dt * self.vol[i])
    }
}

/// Inputs of [`assemble`] besides the system itself.
pub struct AssembleInputs<'a, const D: usize> {
    /// Fluid particles (mass, density at x^n).
    pub fluid: &'a Fluid<D>,
    /// Wall particles.
    pub walls: &'a Walls<D>,
    /// Condition of each wall entry.
    pub conditions: &'a [WallCondition],
    /// Fluid-fluid lists and geometry.
    pub fluid_fluid: &'a NeighbourList,
    /// Fluid-wall lists.
    pub fluid_wall: &'a NeighbourList,
    /// Fluid-fluid pair geometry.
    pub ff: &'a PairGeometry,
    /// Fluid-wall pair geometry.
    pub fw: &'a PairGeometry,
    /// Apparent viscosity per particle (Pa s).
    pub eta: &'a [f64],
    /// How the pair viscosity is formed.
    pub mean: ViscosityMean,
    /// Nearest Murata wall particle per fluid particle, or [`NO_WALL`].
    pub murata: &'a [u32],
    /// Velocity after the explicit forces (m/s).
    pub v_star: &'a [Vector<D>],
    /// Time step (s).
    pub dt: f64,
    /// Particle spacing (m).
    pub dx: f64,
    /// The transposed-gradient term (`laplacian-transpose`): the stored kernel gradients and
    /// volumes it needs.
    pub transpose: Option<StoredGradients<'a, D>>,
}

/// Fills `sys` for the viscosities `inp.eta`.
pub fn assemble<const D: usize>(sys: &mut ViscousSystem<D>, inp: &AssembleInputs<'_, D>) {
    let f = inp.fluid;
    let n = f.len();
    let dt = inp.dt;
    sys.k.resize(inp.ff.owner.len(), 0.0);
    sys.diag.resize(n, Tensor::<D>::zeros());
    sys.diag_inv.resize(n, Tensor::<D>::zeros());
    sys.rhs.resize(n, Vector::<D>::zeros());
    let ff = inp.ff;
    let eta = inp.eta;
    sys.k
        .par_iter_mut()
        .with_min_len(4 * MIN_CHUNK)
        .enumerate()
        .for_each(|(p, k)| {
            let i = ff.owner[p] as usize;
            let j = ff.other[p] as usize;
            let mean = inp.mean.pair_sum(eta[i], eta[j]);
            let w = laplacian_weight(mean, 1.0 / f.rho[i], 1.0 / f.rho[j], ff.f[p], 1.0);
            *k = -dt * f.mass[i] * f.mass[j] * w;
        });
    let wall_volume = inp.dx.powi(D as i32);
    let area = inp.dx.powi(D as i32 - 1);
    let (k, fw, walls) = (&sys.k, inp.fw, inp.walls);
    sys.diag
        .par_iter_mut()
        .with_min_len(MIN_CHUNK)
        .with_max_len(MAX_CHUNK)
        .zip(sys.diag_inv.par_iter_mut())
        .zip(sys.rhs.par_iter_mut())
        .enumerate()
        .for_each(|(i, ((d, dinv), b))| {
            let m_i = f.mass[i];
            let base = inp.fluid_fluid.offset(i);
            let mut sk = 0.0;
            for kk in &k[base..base + inp.fluid_fluid.of(i).len()] {
                sk += kk;
            }
            let mut diag = Tensor::<D>::identity() * (m_i + sk);
            let mut rhs = inp.v_star[i] * m_i;
            let wbase = inp.fluid_wall.offset(i);
            for (q, &w) in inp.fluid_wall.of(i).iter().enumerate() {
                let q = wbase + q;
                if fw.inside[q] == 0.0 {
                    continue;
                }
                let w = w as usize;
                let kw =
                    -dt * m_i * wall_laplacian_weight(eta[i], f.rho[i], fw.f[q], 1.0) * wall_volume;
                let cond = inp.conditions[walls.wall[w] as usize];
                let bmap =
                    cond.ghost_coupling(&walls.v[w], &walls.normal[w], walls.depth[w], fw.d_i[q])
                        * kw;
                diag += bmap;
                rhs += bmap * walls.v[w];
            }
            let mw = inp.murata[i];
            if mw != NO_WALL {
                let w = mw as usize;
                // The particle's wall distance to its Murata wall particle (the pair's d_i,
                // floored at dx/2), the delta of slip_law = "pa-s-over-delta" (walls::slip).
                let d_i = inp
                    .fluid_wall
                    .of(i)
                    .iter()
                    .position(|&x| x as usize == w)
                    .map_or(0.5 * inp.dx, |q| fw.d_i[wbase + q]);
                if let Some((_, k_s)) =
                    inp.conditions[walls.wall[w] as usize].murata_law(d_i, 0.5 * inp.dx)
                {
                    let nrm = walls.normal[w];
                    let pt = (Tensor::<D>::identity() - nrm * nrm.transpose()) * (dt * k_s * area);
                    diag += pt;
                    rhs += pt * walls.v[w];
                }
            }
            *d = diag;
            *dinv = diag
                .try_inverse()
                .unwrap_or_else(|| Tensor::<D>::from_diagonal(&diag.diagonal().map(|x| 1.0 / x)));
            *b = rhs;
        });
    if let Some(sg) = &inp.transpose {
        let nl = inp.fluid_fluid;
        // The arithmetic mean's transposed-term viscosity is the particle's own (`inp.eta`,
        // see `transpose_term`); the others need the neighbourhood's.
        if inp.mean != ViscosityMean::Arithmetic {
            sys.eta_t.resize(n, 0.0);
            sys.eta_t
                .par_iter_mut()
                .with_min_len(MIN_CHUNK)
                .with_max_len(MAX_CHUNK)
                .enumerate()
                .for_each(|(i, e)| {
                    let neighbours = nl
                        .of(i)
                        .iter()
                        .zip(&ff.inside[nl.range(i)])
                        .filter(|(_, inside)| **inside > 0.0)
                        .map(|(&j, _)| eta[j as usize]);
                    *e = inp.mean.transpose_viscosity(eta[i], neighbours);
                });
        }
        let fw = inp.fw;
        sys.wall_b.resize(fw.owner.len(), Tensor::<D>::zeros());
        sys.wall_b
            .par_iter_mut()
            .with_min_len(4 * MIN_CHUNK)
            .enumerate()
            .for_each(|(q, b)| {
                let w = fw.other[q] as usize;
                let cond = inp.conditions[walls.wall[w] as usize];
                *b = cond.ghost_coupling(&walls.v[w], &walls.normal[w], walls.depth[w], fw.d_i[q])
                    * (wall_volume * fw.inside[q]);
            });
        sys.w_ff.resize(inp.ff.owner.len(), Vector::<D>::zeros());
        sys.w_ff
            .par_iter_mut()
            .with_min_len(4 * MIN_CHUNK)
            .enumerate()
            .for_each(|(p, w)| *w = sg.g_ff[p] * sg.vol[ff.other[p] as usize]);
        sys.c_ff.resize(n, Vector::<D>::zeros());
        let w_ff = &sys.w_ff;
        sys.c_ff
            .par_iter_mut()
            .with_min_len(MIN_CHUNK)
            .with_max_len(MAX_CHUNK)
            .enumerate()
            .for_each(|(i, c)| {
                let base = nl.offset(i);
                *c = w_ff[base..base + nl.of(i).len()]
                    .iter()
                    .fold(Vector::<D>::zeros(), |a, w| a + w);
            });
        // The moving walls' part of the gradient is known: its term goes to the right-hand
        // side, `rhs_i -= row_i(T(G^w))`.
        if walls.v.iter().any(|v| *v != Vector::<D>::zeros()) {
            let mut t = std::mem::take(&mut sys.t_hat);
            let mut rhs = std::mem::take(&mut sys.rhs);
            let tt = transpose_term(inp, sg, sys);
            tt.stresses(|i| tt.wall_gradient(i, walls), &mut t);
            rhs.par_iter_mut()
                .with_min_len(MIN_CHUNK)
                .with_max_len(MAX_CHUNK)
                .enumerate()
                .for_each(|(i, b)| *b -= tt.row(i, &t));
            sys.t_hat = t;
            sys.rhs = rhs;
        }
    }
}

/// The [`TransposeTerm`] of an assembled system.
pub fn transpose_term<'a, const D: usize>(
    inp: &AssembleInputs<'a, D>,
    sg: &StoredGradients<'a, D>,
    sys: &'a ViscousSystem<D>,
) -> TransposeTerm<'a, D> {
    TransposeTerm {
        fluid_fluid: inp.fluid_fluid,
        fluid_wall: inp.fluid_wall,
        g_fw: sg.g_fw,
        wall_b: &sys.wall_b,
        w_ff: &sys.w_ff,
        c_ff: &sys.c_ff,
        vol: sg.vol,
        eta: if inp.mean == ViscosityMean::Arithmetic {
            inp.eta
        } else {
            &sys.eta_t
        },
        dt: inp.dt,
    }
}

/// Strain rate, apparent viscosity and extra stress of every particle for the velocity field
/// `v` (one Picard evaluation): `gamma_dot` of Eq. 14 from [`velocity_gradient`] (walls with
/// their ghost velocities), `eta = Rheology::response(gamma_dot, sigma_n, state)`,
/// `tau = 2 eta dev(D)`.
#[allow(clippy::too_many_arguments)]
pub fn rheology_pass<const D: usize>(
    ctx: &ForceContext<'_, D>,
    fluid: &Fluid<D>,
    v: &[Vector<D>],
    walls: &Walls<D>,
    fluid_fluid: &NeighbourList,
    fluid_wall: &NeighbourList,
    sigma_n: &[f64],
    gamma_dot: &mut [f64],
    eta: &mut [f64],
    tau: &mut [Tensor<D>],
    stored: Option<StoredGradients<'_, D>>,
) {
    // The stored gradients serve only the plain gradient (the corrected one needs the
    // moment M as well).
    let stored = stored.filter(|_| !ctx.gradient_correction);
    gamma_dot
        .par_iter_mut()
        .with_min_len(MIN_CHUNK)
        .with_max_len(MAX_CHUNK)
        .zip(eta.par_iter_mut())
        .zip(tau.par_iter_mut())
        .enumerate()
        .for_each(|(i, ((g, e), t))| {
            let l = match &stored {
                Some(sg) => stored_velocity_gradient(ctx, sg, i, v, walls, fluid_fluid, fluid_wall),
                None => velocity_gradient(ctx, i, fluid, v, walls, fluid_fluid, fluid_wall).0,
            };
            let dev = deviator(&sym(&l));
            let gd = shear_rate_invariant(&dev);
            let resp = ctx.rheology.response(gd, sigma_n[i], &fluid.state[i]);
            *g = gd;
            *e = resp.viscosity_pa_s;
            *t = dev * (2.0 * resp.viscosity_pa_s);
        });
}

/// Kernel gradients stored per pair at the positions of the viscous solve
/// (`PairGeometry::compute`), zeros beyond the support, and the particle volumes `m / rho`.
#[derive(Clone, Copy)]
pub struct StoredGradients<'a, const D: usize> {
    /// `grad_i W_ij` per fluid-fluid list entry.
    pub g_ff: &'a [Vector<D>],
    /// `grad_i W_iw` per fluid-wall list entry.
    pub g_fw: &'a [Vector<D>],
    /// Distance to the wall surface per fluid-wall entry (as in `forces::add_wall_strain`).
    pub d_i: &'a [f64],
    /// `m_j / rho_j` per fluid particle.
    pub vol: &'a [f64],
}

/// [`velocity_gradient`]'s `L_i` (plain, without the kernel correction) from stored kernel
/// gradients: the same sums in the same order, without evaluating the kernel again.
#[inline]
fn stored_velocity_gradient<const D: usize>(
    ctx: &ForceContext<'_, D>,
    sg: &StoredGradients<'_, D>,
    i: usize,
    v: &[Vector<D>],
    walls: &Walls<D>,
    fluid_fluid: &NeighbourList,
    fluid_wall: &NeighbourList,
) -> Tensor<D> {
    let vi = v[i];
    let mut l = Tensor::<D>::zeros();
    let base = fluid_fluid.offset(i);
    for (k, &j) in fluid_fluid.of(i).iter().enumerate() {
        let j = j as usize;
        let vij = vi - v[j];
        l -= (vij * sg.vol[j]) * sg.g_ff[base + k].transpose();
    }
    let wall_volume = ctx.dx.powi(D as i32);
    let wbase = fluid_wall.offset(i);
    for (k, &w) in fluid_wall.of(i).iter().enumerate() {
        let w = w as usize;
        let gw = sg.g_fw[wbase + k];
        let n = walls.normal[w];
        let cond = ctx.wall_conditions[walls.wall[w] as usize];
        let ghost = cond.ghost_velocity(&vi, &walls.v[w], &n, walls.depth[w], sg.d_i[wbase + k]);
        l -= ((vi - ghost) * wall_volume) * gw.transpose();
    }
    l
}
