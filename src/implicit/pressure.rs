//! The pressure projection of the implicit scheme: the density-invariance pressure equation of
//! implicit incompressible SPH (IISPH, Ihmsen et al. 2014), written in symmetric form and solved
//! by conjugate gradient instead of IISPH's relaxed Jacobi (which needs O(rows^2) sweeps to build
//! a hydrostatic pressure from scratch and, stopped at a loose tolerance, lets the pressure
//! decay or carry a stiff memory from step to step).
//!
//! Boundary particles contribute to the density (Akinci et al. 2012) and mirror the fluid
//! particle: pressure `p_w = p_i + rho_i g . (x_w - x_i)` (the hydrostatic mirror of Adami et al.
//! 2012; Band et al. 2018 extrapolate the same way) and normal velocity `2 v_w - v_i`, so each wall
//! particle counts twice in the pressure force and the compression rate. The `g` part of `p_w`
//! is a known force added before the solve. With `m~ = kappa m` (kappa: lattice normalisation of
//! the summation density) and `Psi = kappa rho0 V_w`:
//!
//! ```text
//! a^p_i     = -sum_j m~_j (p_i/rho_i^2 + p_j/rho_j^2) grad W_ij - 2 sum_w Psi p_i/rho_i^2 grad W_iw
//! (D v)_i   = sum_j m~_j (v_i - v_j) . grad W_ij + 2 sum_w Psi (v_i - v_w) . grad W_iw
//! rho_adv,i = rho_i + dt (D v*)_i,        s_i = rho0 - rho_adv,i
//! dt^2 (D a^p)_i = s_i                    (predicted density rho0 after v = v* + dt a^p)
//! ```
//!
//! `a^p = -M~^-1 D^T q` with `q_i = m~_i p_i / rho_i^2`, so in `q` the system
//! `dt^2 D M~^-1 D^T q = -s` is symmetric positive semi-definite: block-Jacobi PCG ([`super::cg`],
//! `D = 1`). Free surface: particles whose summation density is below 98 % of rho0 (the outer
//! row of a lattice has 76 %, the next 99 %) have `p = 0` (Dirichlet rows); particles that come
//! out with `p < 0` join them and the system is solved again (active set, up to
//! [`ACTIVE_SET_ROUNDS`] rounds; IISPH clamps the same way), remaining negatives are clamped.
//! The solve stops when the RMS density error `|r| / (rho0 sqrt(N))` is below the tolerance
//! (the residual `r = -s - dt^2 D M~^-1 D^T q` is the predicted density error).

use super::cg::{pcg, BlockOperator, CgScratch};
use super::PairGeometry;
use crate::dim::Vector;
use crate::neighbours::NeighbourList;
use rayon::prelude::*;

const MIN_CHUNK: usize = 64;

/// Summation density below this fraction of rho0 marks a free-surface particle (p = 0).
pub const SURFACE_DENSITY_RATIO: f64 = 0.98;

/// Rounds of the free-surface active set (solves with negative-pressure particles released).
pub const ACTIVE_SET_ROUNDS: usize = 3;

/// Scratch and warm-start state of the pressure solve.
#[derive(Clone, Debug, Default)]
pub struct PressureSolver<const D: usize> {
    /// Pressure per particle (Pa), kept as the next step's initial guess.
    pub p: Vec<f64>,
    q: Vec<Vector<1>>,
    b: Vec<Vector<1>>,
    diag_inv: Vec<f64>,
    fixed: Vec<bool>,
    a_p: Vec<Vector<D>>,
    cg: CgScratch<1>,
}

/// Inputs of a pressure solve.
pub struct PressureInputs<'a, const D: usize> {
    /// Fluid-fluid lists.
    pub nl_ff: &'a NeighbourList,
    /// Fluid-wall lists.
    pub nl_fw: &'a NeighbourList,
    /// Fluid-fluid geometry.
    pub ff: &'a PairGeometry<D>,
    /// Fluid-wall geometry.
    pub fw: &'a PairGeometry<D>,
    /// Particle masses (kg), multiplied by `kappa` inside.
    pub mass: &'a [f64],
    /// Summation density at x^n (kg/m^3).
    pub rho: &'a [f64],
    /// Wall velocities (m/s).
    pub wall_v: &'a [Vector<D>],
    /// kappa (see module docs).
    pub kappa: f64,
    /// `Psi = kappa rho0 V_w` (kg).
    pub psi: f64,
    /// Rest density (kg/m^3).
    pub rho0: f64,
    /// Time step (s).
    pub dt: f64,
    /// RMS density error to reach.
    pub tolerance: f64,
    /// Iteration cap (per CG solve).
    pub max_iterations: usize,
}

/// What a pressure solve achieved.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PressureOutcome {
    /// CG iterations, summed over the active-set rounds.
    pub iterations: usize,
    /// Final RMS relative density error of the active particles.
    pub density_error: f64,
    /// Whether it is below the tolerance.
    pub converged: bool,
}

/// `a^p` from the scaled pressures `q` (module docs), gathered over each particle's lists.
fn pressure_acceleration<const D: usize>(
    inp: &PressureInputs<'_, D>,
    q: &[Vector<1>],
    out: &mut [Vector<D>],
) {
    let (ff, fw, kappa, psi) = (inp.ff, inp.fw, inp.kappa, inp.psi);
    out.par_iter_mut()
        .with_min_len(MIN_CHUNK)
        .enumerate()
        .for_each(|(i, a)| {
            // p_i / rho_i^2 = q_i / m~_i
            let pi = q[i][0] / (kappa * inp.mass[i]);
            let mut acc = Vector::<D>::zeros();
            let base = inp.nl_ff.offset(i);
            for (k, &j) in inp.nl_ff.of(i).iter().enumerate() {
                let j = j as usize;
                let mj = kappa * inp.mass[j];
                let pj = q[j][0] / mj;
                acc -= ff.gw[base + k] * (mj * (pi + pj));
            }
            let wbase = inp.nl_fw.offset(i);
            let mut sb = Vector::<D>::zeros();
            for k in 0..inp.nl_fw.of(i).len() {
                sb += fw.gw[wbase + k];
            }
            acc -= sb * (2.0 * psi * pi);
            *a = acc;
        });
}

/// `(D u)_i` (module docs) with wall velocity `wall_v` (zero for the operator, the walls'
/// velocities for the source term).
fn divergence<const D: usize>(
    inp: &PressureInputs<'_, D>,
    u: &[Vector<D>],
    wall_v: Option<&[Vector<D>]>,
    i: usize,
) -> f64 {
    let (ff, fw, kappa, psi) = (inp.ff, inp.fw, inp.kappa, inp.psi);
    let mut div = 0.0;
    let base = inp.nl_ff.offset(i);
    for (k, &j) in inp.nl_ff.of(i).iter().enumerate() {
        let j = j as usize;
        div += kappa * inp.mass[j] * (u[i] - u[j]).dot(&ff.gw[base + k]);
    }
    let wbase = inp.nl_fw.offset(i);
    for (k, &w) in inp.nl_fw.of(i).iter().enumerate() {
        let rel = match wall_v {
            Some(wv) => u[i] - wv[w as usize],
            None => u[i],
        };
        div += 2.0 * psi * rel.dot(&fw.gw[wbase + k]);
    }
    div
}

/// The operator `dt^2 D M~^-1 D^T` on the active particles (identity on fixed ones).
struct Ppe<'a, 'b, const D: usize> {
    inp: &'a PressureInputs<'b, D>,
    fixed: &'a [bool],
    diag_inv: &'a [f64],
    a_p: &'a mut [Vector<D>],
}

impl<const D: usize> BlockOperator<1> for Ppe<'_, '_, D> {
    fn apply(&mut self, x: &[Vector<1>], out: &mut [Vector<1>]) {
        pressure_acceleration(self.inp, x, self.a_p);
        let a_p = &*self.a_p;
        let (inp, fixed) = (self.inp, self.fixed);
        let dt2 = inp.dt * inp.dt;
        out.par_iter_mut()
            .with_min_len(MIN_CHUNK)
            .enumerate()
            .for_each(|(i, o)| {
                o[0] = if fixed[i] {
                    x[i][0]
                } else {
                    -dt2 * divergence(inp, a_p, None, i)
                };
            });
    }

    fn precondition(&self, r: &[Vector<1>], z: &mut [Vector<1>]) {
        z.par_iter_mut()
            .with_min_len(MIN_CHUNK)
            .zip(r.par_iter())
            .zip(self.diag_inv.par_iter())
            .for_each(|((z, r), d)| z[0] = r[0] * d);
    }
}

impl<const D: usize> PressureSolver<D> {
    /// A solver with zero initial pressures for `n` particles.
    pub fn with_particles(n: usize) -> Self {
        Self {
            p: vec![0.0; n],
            ..Default::default()
        }
    }

    /// Projects `v` (in: the velocity after the viscous solve, out: corrected).
    pub fn solve(&mut self, inp: &PressureInputs<'_, D>, v: &mut [Vector<D>]) -> PressureOutcome {
        let n = v.len();
        self.p.resize(n, 0.0);
        self.q.resize(n, Vector::<1>::zeros());
        self.b.resize(n, Vector::<1>::zeros());
        self.diag_inv.resize(n, 0.0);
        self.fixed.resize(n, false);
        self.a_p.resize(n, Vector::<D>::zeros());
        if n == 0 {
            return PressureOutcome {
                converged: true,
                ..Default::default()
            };
        }
        let dt2 = inp.dt * inp.dt;
        let (ff, fw, kappa, psi, rho0) = (inp.ff, inp.fw, inp.kappa, inp.psi, inp.rho0);
        // Source, diagonal, free surface and the initial guess from the last pressures.
        {
            let vv = &*v;
            self.b
                .par_iter_mut()
                .with_min_len(MIN_CHUNK)
                .zip(self.diag_inv.par_iter_mut())
                .zip(self.fixed.par_iter_mut())
                .zip(self.q.par_iter_mut())
                .enumerate()
                .for_each(|(i, (((b, dinv), fixed), q))| {
                    let rho_i = inp.rho[i];
                    let mi = kappa * inp.mass[i];
                    // A free-surface particle (kernel support deficient) is held at its
                    // spacing (only its compression rate counts) instead of being pulled into
                    // the fluid; elsewhere the density error is corrected both ways.
                    *fixed = false;
                    let rho_ref = if rho_i < SURFACE_DENSITY_RATIO * rho0 {
                        rho0
                    } else {
                        rho_i
                    };
                    let s = rho0 - (rho_ref + inp.dt * divergence(inp, vv, Some(inp.wall_v), i));
                    // Diagonal of dt^2 D M~^-1 D^T in q: -(d (D a^p)_i / d p_i) dt^2 rho_i^2/m~_i.
                    let inv2 = 1.0 / (rho_i * rho_i);
                    let mut sf = Vector::<D>::zeros();
                    let base = inp.nl_ff.offset(i);
                    for (k, &j) in inp.nl_ff.of(i).iter().enumerate() {
                        sf += ff.gw[base + k] * (kappa * inp.mass[j as usize]);
                    }
                    let mut sb = Vector::<D>::zeros();
                    let wbase = inp.nl_fw.offset(i);
                    for k in 0..inp.nl_fw.of(i).len() {
                        sb += fw.gw[wbase + k] * psi;
                    }
                    let c = -(sf + sb * 2.0) * inv2;
                    let mut aii = 0.0;
                    for (k, &j) in inp.nl_ff.of(i).iter().enumerate() {
                        let g = ff.gw[base + k];
                        aii += kappa * inp.mass[j as usize] * (c - g * (mi * inv2)).dot(&g);
                    }
                    aii += 2.0 * c.dot(&sb);
                    let lii = -dt2 * aii / (inv2 * mi);
                    if *fixed || !(lii > 0.0) {
                        *fixed = true;
                        *b = Vector::<1>::zeros();
                        *q = Vector::<1>::zeros();
                        *dinv = 1.0;
                    } else {
                        *b = Vector::<1>::new(-s);
                        *q = Vector::<1>::new(self.p[i] * mi * inv2);
                        *dinv = 1.0 / lii;
                    }
                });
        }
        let mut total_it = 0;
        let mut err = 0.0;
        let mut converged = true;
        for round in 0..ACTIVE_SET_ROUNDS {
            let active = self.fixed.iter().filter(|f| !**f).count();
            let bnorm = super::cg::dot(&self.b, &self.b, &mut Vec::new()).sqrt();
            let target = inp.tolerance * rho0 * (active.max(1) as f64).sqrt();
            let rel = if bnorm > 0.0 { target / bnorm } else { 1.0 };
            let mut op = Ppe {
                inp,
                fixed: &self.fixed,
                diag_inv: &self.diag_inv,
                a_p: &mut self.a_p,
            };
            let out = pcg(
                &mut op,
                &self.b,
                &mut self.q,
                rel,
                inp.max_iterations,
                &mut self.cg,
            );
            total_it += out.iterations;
            err = out.residual * bnorm / (rho0 * (active.max(1) as f64).sqrt());
            converged = out.converged;
            // Release particles that came out in tension (free surface) and solve again.
            let mut released = 0usize;
            if round + 1 < ACTIVE_SET_ROUNDS {
                for i in 0..n {
                    if !self.fixed[i] && self.q[i][0] < 0.0 {
                        self.fixed[i] = true;
                        self.q[i] = Vector::<1>::zeros();
                        self.b[i] = Vector::<1>::zeros();
                        self.diag_inv[i] = 1.0;
                        released += 1;
                    }
                }
            }
            if released == 0 || !converged {
                break;
            }
        }
        // Pressures (clamped at >= 0), the pressure force and the corrected velocity.
        for q in self.q.iter_mut() {
            if q[0] < 0.0 {
                q[0] = 0.0;
            }
        }
        {
            let q = &self.q;
            self.p.par_iter_mut().enumerate().for_each(|(i, p)| {
                let r = inp.rho[i];
                *p = q[i][0] * r * r / (kappa * inp.mass[i]);
            });
        }
        pressure_acceleration(inp, &self.q, &mut self.a_p);
        let dt = inp.dt;
        v.par_iter_mut()
            .zip(self.a_p.par_iter())
            .for_each(|(v, a)| *v += a * dt);
        PressureOutcome {
            iterations: total_it,
            density_error: err,
            converged,
        }
    }
}
