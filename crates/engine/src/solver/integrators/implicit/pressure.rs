//! Implicit pressure (`[sph.implicit] pressure = "implicit"`, docs/equations.md section 13):
//! the weakly compressible pressure of Eqs. 9-11 integrated by the theta rule (backward Euler
//! at `theta = 1`, the default; trapezoidal at 1/2), so that the time step no longer follows
//! the sound speed (Eq. 25's `h / c`) but the flow velocity.
//!
//! With the velocity `v_adv = v^n + dt a_other` (gravity and the wall repulsion), the pressure
//! acting over the step, `p^theta = theta p^{n+1} + (1 - theta) p^n`, solves, per fluid
//! particle `i`,
//!
//! ```text
//! p_i^theta = p(rho_i^n) + theta c_i^2 dt [theta C_i(v_adv + dt G(p^theta))
//!             + (1 - theta) C_i(v^n)]                        (Eq. 11 linearised, Eq. 9)
//! ```
//!
//! where `G(p)` is the pressure part of Eq. 10 (the symmetric SPH gradient with the Adami
//! wall pressure of `forces::wall_pressure`, affine in `p`) and `C(v)` the continuity rate of
//! Eq. 9 with the wall term of `forces::add_wall_strain`, both at `x^n` and with the
//! coefficients (`rho^n`, `c_i`, the wall densities) frozen. This is the density-invariance
//! equation of IISPH (Ihmsen et al. 2014) with the compressibility `p / c^2` kept: for
//! `c -> infinity` it is IISPH's, for `dt -> 0` it is the explicit weakly compressible scheme.
//! The `1/c^2` term makes the system diagonally weighted and bounds its condition number by
//! about `(c dt / h)^2`; it is solved by BiCGSTAB (van der Vorst 1992; the operator is not
//! symmetric because of the Shepard wall pressure and the local densities) with a Jacobi
//! preconditioner, matrix-free over the neighbour lists, with fixed-chunk reductions (the
//! same bits with any thread count).

use super::cg::dot_scalar as dot;
use super::{force_context, FirstIterate, ImplicitSolver};
use crate::base::dim::Vector;
use crate::base::kernel::Kernel;
use crate::forces::wall_pressure::PressureParts;
use crate::forces::{
    mirror_pressure, split_gradient, wall_pressure_direction, ForceContext, WallPressure,
};
use crate::particles::neighbours::NeighbourList;
use crate::particles::{Fluid, Walls};
use crate::solver::step::Reorder;
use crate::solver::{Divergence, Simulation};
use rayon::prelude::*;

use crate::base::parallel::{IMPLICIT_MAX_CHUNK as MAX_CHUNK, MIN_CHUNK};

/// The frozen geometry of one fluid-wall pair of the pressure solve.
#[derive(Clone, Copy, Debug)]
pub struct WallPair<const D: usize> {
    /// `grad_i W_iw`.
    g: Vector<D>,
    /// Its parts (projected by `forces::wall_pressure_direction` where asked) that carry the
    /// fluid particle's and the Shepard wall pressure and the mirrored pair
    /// (`forces::split_gradient`).
    parts: PressureParts<D>,
    /// The hydrostatic part of the mirrored wall pressure, `-rho_i g . (x_i - x_w)` (Pa).
    h_mirror: f64,
}

impl<const D: usize> Default for WallPair<D> {
    fn default() -> Self {
        let z = Vector::<D>::zeros();
        Self {
            g: z,
            parts: PressureParts {
                own: z,
                wall: z,
                mirror: z,
            },
            h_mirror: 0.0,
        }
    }
}

/// What a pressure solve achieved.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PressureOutcome {
    /// BiCGSTAB iterations (two operator applications each).
    pub iterations: usize,
    /// Final RMS residual of the density equation over `rho0` (dimensionless).
    pub residual: f64,
    /// Whether `residual <= tolerance`.
    pub converged: bool,
}

/// Scratch and frozen coefficients of the pressure solve, owned by the implicit solver.
#[derive(Clone, Debug, Default)]
pub struct PressureSolver<const D: usize> {
    /// `grad_i W_ij` per fluid-fluid pair (zero beyond the support).
    g_ff: Vec<Vector<D>>,
    /// `grad_i W_iw` per fluid-wall pair, and the part of it that carries the wall pressure
    /// force (`forces::wall_pressure_direction`), and the hydrostatic part of the mirrored
    /// wall pressure, `-rho_i g . (x_i - x_w)` (Pa; `sph.wall_pressure = "mirror"`,
    /// `forces::mirror_pressure`).
    g_fw: Vec<WallPair<D>>,
    /// Shepard weight `W_wf / sum_f W_wf` per wall-fluid pair.
    s_wf: Vec<f64>,
    /// Hydrostatic part of the wall pressure, `g . sum_f rho_f (x_w - x_f) W_wf / sum W` (Pa).
    h_w: Vec<f64>,
    /// Wall densities (frozen, from the wall pressure at the start of the step).
    rho_w: Vec<f64>,
    /// `1 / c_i^2` (s^2/m^2) at `rho^n`.
    inv_c2: Vec<f64>,
    /// `1 / rho_i^2`.
    inv_rho2: Vec<f64>,
    /// `p(rho^n)` of Eq. 11 (Pa).
    p_eos: Vec<f64>,
    /// The velocity before the pressure force (m/s).
    pub v_adv: Vec<Vector<D>>,
    /// Wall pressures of the current iterate (Pa).
    pw: Vec<f64>,
    /// Pressure acceleration of the current iterate (m/s^2).
    a: Vec<Vector<D>>,
    /// Velocity of the current iterate (m/s).
    pub u: Vec<Vector<D>>,
    /// Density change over the step, `dt C(u) + dt drho_explicit`, of the last affine
    /// evaluation (kg/m^3).
    pub drho_step: Vec<f64>,
    /// Explicit part of the density rate, `drho_explicit + (1 - theta) C(v^n)` (kg/m^3/s).
    extra: Vec<f64>,
    /// Jacobi preconditioner: the diagonal of the operator.
    diag: Vec<f64>,
    /// The solution (Pa).
    pub p: Vec<f64>,
    /// The equation at the solution (its true residual).
    check: Vec<f64>,
    /// Scratch residual of the clipped pressure's evaluation (`sph.tension = "clip"`).
    t_scratch: Vec<f64>,
    r: Vec<f64>,
    r0: Vec<f64>,
    dir: Vec<f64>,
    v: Vec<f64>,
    s: Vec<f64>,
    t: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    partials: Vec<f64>,
}

/// Everything a pressure solve reads.
pub struct PressureInputs<'a, const D: usize> {
    pub ctx: &'a ForceContext<'a, D>,
    pub fluid: &'a Fluid<D>,
    pub walls: &'a Walls<D>,
    pub fluid_fluid: &'a NeighbourList,
    pub fluid_wall: &'a NeighbourList,
    pub wall_fluid: &'a NeighbourList,
    /// Wall pressure and density at the start of the step (`forces::wall_pressure`).
    pub wall_p: &'a [(f64, f64)],
    /// Explicit density rate added to the equation (density diffusion), kg/m^3/s.
    pub drho_explicit: &'a [f64],
    /// The velocity at the start of the step (m/s), for the `(1 - theta)` part of Eq. 9.
    pub v_n: &'a [Vector<D>],
    /// Weight of the end-of-step state (1 = backward Euler, 1/2 = trapezoidal).
    pub theta: f64,
    /// Kernel factors of the fluid-fluid pairs at `x^n` from the step's force evaluation
    /// (aligned with `fluid_fluid`): the gradients are `r_ij grad_factor`, no kernel evaluated again.
    pub pair: &'a [crate::forces::PairTerms],
    pub dt: f64,
}

/// The continuity rate of Eq. 9 of fluid particle `i` for the velocity field `u` with the
/// stored kernel gradients: `sum_j m_j (u_i - u_j) . g_ij + sum_w rho_i V (u_i - [v_w]) . n_w
/// (n_w . g_iw)`, the wall velocities in only when `with_wall_velocity` (the affine part).
fn continuity_rate<const D: usize>(
    inp: &PressureInputs<'_, D>,
    g_ff: &[Vector<D>],
    g_fw: &[WallPair<D>],
    i: usize,
    u: &[Vector<D>],
    with_wall_velocity: bool,
) -> f64 {
    let (fluid, walls) = (inp.fluid, inp.walls);
    let vol = inp.ctx.dx.powi(D as i32);
    let ui = u[i];
    let mut c = 0.0;
    let base = inp.fluid_fluid.offset(i);
    for (k, &j) in inp.fluid_fluid.of(i).iter().enumerate() {
        c += fluid.mass[j as usize] * (ui - u[j as usize]).dot(&g_ff[base + k]);
    }
    let wbase = inp.fluid_wall.offset(i);
    for (k, &w) in inp.fluid_wall.of(i).iter().enumerate() {
        let w = w as usize;
        let n = walls.normal[w];
        let rel = if with_wall_velocity {
            ui - walls.v[w]
        } else {
            ui
        };
        c += fluid.rho[i] * vol * rel.dot(&n) * n.dot(&g_fw[wbase + k].g);
    }
    c
}

impl<const D: usize> PressureSolver<D> {
    /// Freezes the geometry and coefficients at the current state (`x^n`, `rho^n`). The
    /// velocity before the pressure force must be in `v_adv`.
    fn prepare(&mut self, inp: &PressureInputs<'_, D>) {
        let (ctx, fluid, walls) = (inp.ctx, inp.fluid, inp.walls);
        let n = fluid.len();
        let nw = walls.len();
        let rc2 = ctx.kernel.support_radius().powi(2);
        let grad = |xa: &Vector<D>, xb: &Vector<D>| {
            let r = ctx.domain.displacement(xa, xb);
            let r2 = r.norm_squared();
            if r2 < rc2 {
                r * ctx.kernel.grad_factor(r2.sqrt())
            } else {
                Vector::<D>::zeros()
            }
        };
        self.g_ff
            .resize(inp.fluid_fluid.pairs(), Vector::<D>::zeros());
        self.g_fw
            .resize(inp.fluid_wall.pairs(), WallPair::default());
        self.s_wf.resize(inp.wall_fluid.pairs(), 0.0);
        for v in [
            &mut self.inv_c2,
            &mut self.inv_rho2,
            &mut self.p_eos,
            &mut self.diag,
            &mut self.p,
        ] {
            v.resize(n, 0.0);
        }
        self.h_w.resize(nw, 0.0);
        self.rho_w.resize(nw, 0.0);
        self.pw.resize(nw, 0.0);
        self.a.resize(n, Vector::<D>::zeros());
        self.u.resize(n, Vector::<D>::zeros());
        inp.fluid_fluid.par_for_each_mut(
            &mut self.inv_c2[..],
            &mut self.g_ff,
            MIN_CHUNK,
            &|i, c, g| {
                let base = inp.fluid_fluid.offset(i);
                for (k, (gk, &j)) in g.iter_mut().zip(inp.fluid_fluid.of(i)).enumerate() {
                    let r = ctx.domain.displacement(&fluid.x[i], &fluid.x[j as usize]);
                    *gk = r * inp.pair[base + k].grad_factor;
                }
                let ci = ctx.eos.sound_speed(fluid.rho[i]);
                *c = 1.0 / (ci * ci);
            },
        );
        inp.fluid_wall.par_for_each_mut(
            &mut self.inv_rho2[..],
            &mut self.g_fw,
            MIN_CHUNK,
            &|i, q, g| {
                for (gk, &w) in g.iter_mut().zip(inp.fluid_wall.of(i)) {
                    let w = w as usize;
                    let gw = grad(&fluid.x[i], &walls.x[w]);
                    let r = ctx.domain.displacement(&fluid.x[i], &walls.x[w]);
                    let gp = if ctx.wall_projection {
                        wall_pressure_direction(&gw, &r, &walls.normal[w], &ctx.gravity)
                    } else {
                        gw
                    };
                    *gk = WallPair {
                        g: gw,
                        parts: split_gradient(
                            ctx.wall_pressure,
                            &gp,
                            &r,
                            &walls.normal[w],
                            &ctx.gravity,
                        ),
                        h_mirror: mirror_pressure(
                            0.0,
                            fluid.rho[i],
                            &crate::forces::wall_pressure::body_force(ctx.gravity, walls, w),
                            &r,
                        ),
                    };
                }
                *q = 1.0 / (fluid.rho[i] * fluid.rho[i]);
            },
        );

        // Shepard weights and the hydrostatic increment of the wall pressure (as in
        // forces::wall_pressure).
        let (h_w, rho_w) = (&mut self.h_w, &mut self.rho_w);
        inp.wall_fluid.par_for_each_mut(
            (&mut h_w[..], &mut rho_w[..]),
            &mut self.s_wf,
            MIN_CHUNK,
            &|w, (hw, rw), s| {
                let xw = walls.x[w];
                let mut sw = 0.0;
                let mut sr = Vector::<D>::zeros();
                for (sk, &f) in s.iter_mut().zip(inp.wall_fluid.of(w)) {
                    let f = f as usize;
                    let r = ctx.domain.displacement(&xw, &fluid.x[f]);
                    let r2 = r.norm_squared();
                    *sk = if r2 < rc2 {
                        ctx.kernel.w(r2.sqrt())
                    } else {
                        0.0
                    };
                    sw += *sk;
                    sr += r * (fluid.rho[f] * *sk);
                }
                if sw > 0.0 {
                    for sk in s.iter_mut() {
                        *sk /= sw;
                    }
                    *hw = crate::forces::wall_pressure::body_force(ctx.gravity, walls, w).dot(&sr)
                        / sw;
                } else {
                    *hw = 0.0;
                }
                *rw = inp.wall_p[w].1;
            },
        );
        self.p_eos
            .par_iter_mut()
            .zip(fluid.rho.par_iter())
            .for_each(|(p, &r)| *p = ctx.eos.pressure(r));
        // The start-of-step part of the continuity rate, `(1 - theta) C(v^n)`, with the
        // geometry of `eval`.
        let (g_ff, g_fw) = (&self.g_ff, &self.g_fw);
        let w_n = 1.0 - inp.theta;
        self.extra.resize(n, 0.0);
        self.extra
            .par_iter_mut()
            .with_min_len(MIN_CHUNK)
            .with_max_len(MAX_CHUNK)
            .enumerate()
            .for_each(|(i, e)| {
                *e = inp.drho_explicit[i];
                if w_n == 0.0 {
                    return;
                }
                let c = continuity_rate(inp, g_ff, g_fw, i, inp.v_n, true);
                *e += w_n * c;
            });
        self.diagonal(inp);
    }

    /// The diagonal of the operator (Jacobi preconditioner), without the Shepard wall
    /// pressure's dependence on the particle's own pressure:
    /// `1/c_i^2 - dt^2 [sum_j m_j (G_ii - G_ji) . g_ij + rho_i V sum_w (G_ii . n_w)(n_w . g_iw)]`
    /// with `G_ii = -(1/rho_i^2) (sum_j m_j g_ij + sum_w rho_w V g_iw)` and
    /// `G_ji = (m_i / rho_i^2) g_ij`.
    fn diagonal(&mut self, inp: &PressureInputs<'_, D>) {
        let (fluid, walls) = (inp.fluid, inp.walls);
        let vol = inp.ctx.dx.powi(D as i32);
        let dt2 = inp.dt * inp.dt;
        let theta = inp.theta;
        let (g_ff, g_fw, rho_w) = (&self.g_ff, &self.g_fw, &self.rho_w);
        let (inv_c2, inv_rho2) = (&self.inv_c2, &self.inv_rho2);

        self.diag
            .par_iter_mut()
            .with_min_len(MIN_CHUNK)
            .with_max_len(MAX_CHUNK)
            .enumerate()
            .for_each(|(i, d)| {
                let q = inv_rho2[i];
                let mi = fluid.mass[i];
                let mut sum_g = Vector::<D>::zeros();
                let mut sum_g2 = 0.0;
                let base = inp.fluid_fluid.offset(i);
                for (k, &j) in inp.fluid_fluid.of(i).iter().enumerate() {
                    let g = g_ff[base + k];
                    let mj = fluid.mass[j as usize];
                    sum_g += g * mj;
                    sum_g2 += mj * g.norm_squared();
                }
                let wbase = inp.fluid_wall.offset(i);
                for (k, &w) in inp.fluid_wall.of(i).iter().enumerate() {
                    // The coefficient of p_i in the wall term of G: rho_w V on the Shepard part
                    // (its dependence on p_i through p_w left out), 2 rho_i V on the mirrored.
                    let q = &g_fw[wbase + k];
                    sum_g += q.parts.own * (rho_w[w as usize] * vol)
                        + q.parts.mirror * (2.0 * fluid.rho[i] * vol);
                }
                let g_ii = sum_g * (-q);
                let mut c = 0.0;
                for (k, &j) in inp.fluid_fluid.of(i).iter().enumerate() {
                    let g = g_ff[base + k];
                    c += fluid.mass[j as usize] * g_ii.dot(&g);
                }
                c -= mi * q * sum_g2;
                for (k, &w) in inp.fluid_wall.of(i).iter().enumerate() {
                    let n = walls.normal[w as usize];
                    c += fluid.rho[i] * vol * g_ii.dot(&n) * n.dot(&g_fw[wbase + k].g);
                }
                *d = inv_c2[i] / theta - theta * dt2 * c;
            });
    }

    /// The density equation at pressure `p`: `out_i = p_i/(theta c_i^2) - theta dt C_i(u)
    /// [- p(rho_i)/(theta c_i^2) - dt extra_i]` with `u = [v_adv +] dt G(p)` and `extra` the
    /// explicit density rate of `prepare`; the bracketed (affine) parts only when
    /// `affine` is true. `affine = false` is the linear operator `A p`; `affine = true` at `p =
    /// 0` is `-b`. Leaves `G(p)` in `self.a` and `u` in `self.u`.
    fn eval(&mut self, inp: &PressureInputs<'_, D>, p: &[f64], affine: bool, out: &mut [f64]) {
        let (ctx, fluid) = (inp.ctx, inp.fluid);
        let vol = ctx.dx.powi(D as i32);
        let dt = inp.dt;
        let (s_wf, h_w) = (&self.s_wf, &self.h_w);
        let (shepard, mirror) = (
            ctx.wall_pressure != WallPressure::Mirror,
            matches!(
                ctx.wall_pressure,
                WallPressure::Mirror | WallPressure::Split
            ),
        );
        // Adami's Eq. 27 term as written, one product of the whole gradient.
        let plain = ctx.wall_pressure == WallPressure::Shepard;
        // The Shepard wall pressure (not needed mirrored).
        let nw = if shepard { self.pw.len() } else { 0 };
        self.pw[..nw]
            .par_iter_mut()
            .with_min_len(MIN_CHUNK)
            .with_max_len(MAX_CHUNK)
            .enumerate()
            .for_each(|(w, pw)| {
                let base = inp.wall_fluid.offset(w);
                let mut s = if affine { h_w[w] } else { 0.0 };
                for (k, &f) in inp.wall_fluid.of(w).iter().enumerate() {
                    s += s_wf[base + k] * p[f as usize];
                }
                *pw = s;
            });
        let (g_ff, g_fw, rho_w, pw) = (&self.g_ff, &self.g_fw, &self.rho_w, &self.pw);

        let inv_rho2 = &self.inv_rho2;
        let v_adv = &self.v_adv;
        self.a
            .par_iter_mut()
            .zip(self.u.par_iter_mut())
            .with_min_len(MIN_CHUNK)
            .with_max_len(MAX_CHUNK)
            .enumerate()
            .for_each(|(i, (a, u))| {
                let qi = p[i] * inv_rho2[i];
                let mut acc = Vector::<D>::zeros();
                let base = inp.fluid_fluid.offset(i);
                for (k, &j) in inp.fluid_fluid.of(i).iter().enumerate() {
                    let j = j as usize;
                    acc -= g_ff[base + k] * (fluid.mass[j] * (qi + p[j] * inv_rho2[j]));
                }
                let wbase = inp.fluid_wall.offset(i);
                let inv_rho_i = fluid.rho[i] * inv_rho2[i];
                for (k, &w) in inp.fluid_wall.of(i).iter().enumerate() {
                    let q = &g_fw[wbase + k];
                    if shepard {
                        let rw = rho_w[w as usize];
                        let pw2 = pw[w as usize] / (rw * rw);
                        acc -= if plain {
                            q.parts.own * ((qi + pw2) * rw * vol)
                        } else {
                            (q.parts.own * qi + q.parts.wall * pw2) * (rw * vol)
                        };
                    }
                    if mirror {
                        // (p_i/rho_i^2 + p_w/rho_i^2) rho_i V with p_w = p_i + h_iw.
                        let h = if affine { q.h_mirror } else { 0.0 };
                        acc -= q.parts.mirror * ((2.0 * p[i] + h) * inv_rho_i * vol);
                    }
                }
                *a = acc;
                *u = if affine {
                    v_adv[i] + acc * dt
                } else {
                    acc * dt
                };
            });
        let u = &self.u;
        let (inv_c2, p_eos, extra) = (&self.inv_c2, &self.p_eos, &self.extra);
        let theta = inp.theta;
        self.drho_step.resize(out.len(), 0.0);
        out.par_iter_mut()
            .zip(self.drho_step.par_iter_mut())
            .with_min_len(MIN_CHUNK)
            .with_max_len(MAX_CHUNK)
            .enumerate()
            .for_each(|(i, (o, dr))| {
                let c = continuity_rate(inp, g_ff, g_fw, i, u, affine);
                let mut e = p[i] * inv_c2[i] / theta - theta * dt * c;
                if affine {
                    e -= p_eos[i] * inv_c2[i] / theta + dt * extra[i];
                    *dr = dt * (theta * c + extra[i]);
                }
                *o = e;
            });
    }

    /// Solves for the end-of-step pressure from the initial guess `p(rho^n)`, to an RMS
    /// residual of `tol rho0` (the equation is in density units), at most `max_it` BiCGSTAB
    /// iterations. On return `self.p` is the pressure, `self.a` its acceleration `G(p)` (with
    /// the hydrostatic wall part) and `self.u` the velocity `v_adv + dt G(p)`.
    pub fn solve(
        &mut self,
        inp: &PressureInputs<'_, D>,
        tol: f64,
        max_it: usize,
    ) -> PressureOutcome {
        self.prepare(inp);
        let n = inp.fluid.len();
        for v in [
            &mut self.check,
            &mut self.r,
            &mut self.r0,
            &mut self.dir,
            &mut self.v,
            &mut self.s,
            &mut self.t,
            &mut self.y,
            &mut self.z,
        ] {
            v.resize(n, 0.0);
        }
        let scale = 1.0 / (inp.ctx.eos.rho0_kg_m3 * (n.max(1) as f64).sqrt());
        // r = b - A p0 = -F(p0), F the affine equation.
        let mut check = std::mem::take(&mut self.check);
        let mut x = std::mem::take(&mut self.p);
        x.copy_from_slice(&self.p_eos);
        let mut r = std::mem::take(&mut self.r);
        self.eval(inp, &x, true, &mut r);
        r.par_iter_mut().for_each(|v| *v = -*v);
        let mut res = dot(&r, &r, &mut self.partials).sqrt() * scale;
        let mut it = 0;
        // The recursive residual drifts from the true one: iterate to half the tolerance and
        // judge the solve by the true residual below.
        let inner = 0.5 * tol;
        if res > inner {
            self.r0.copy_from_slice(&r);
            let (mut rho, mut alpha, mut omega) = (1.0f64, 1.0f64, 1.0f64);
            self.dir.par_iter_mut().for_each(|v| *v = 0.0);
            self.v.par_iter_mut().for_each(|v| *v = 0.0);
            while it < max_it {
                it += 1;
                let rho_new = dot(&self.r0, &r, &mut self.partials);
                if rho_new == 0.0 || !rho_new.is_finite() {
                    break;
                }
                let beta = (rho_new / rho) * (alpha / omega);
                rho = rho_new;
                {
                    let (v, rr) = (&self.v, &r);
                    self.dir
                        .par_iter_mut()
                        .enumerate()
                        .for_each(|(i, d)| *d = rr[i] + beta * (*d - omega * v[i]));
                }
                let mut y = std::mem::take(&mut self.y);
                y.resize(n, 0.0);
                {
                    let (dir, diag) = (&self.dir, &self.diag);
                    y.par_iter_mut()
                        .enumerate()
                        .for_each(|(i, yi)| *yi = dir[i] / diag[i]);
                }
                let mut vv = std::mem::take(&mut self.v);
                self.eval(inp, &y, false, &mut vv);
                let r0v = dot(&self.r0, &vv, &mut self.partials);
                if r0v == 0.0 || !r0v.is_finite() {
                    self.y = y;
                    self.v = vv;
                    break;
                }
                alpha = rho / r0v;
                // s = r - alpha v; x += alpha y.
                {
                    let rr = &r;
                    self.s
                        .par_iter_mut()
                        .enumerate()
                        .for_each(|(i, s)| *s = rr[i] - alpha * vv[i]);
                }
                x.par_iter_mut()
                    .zip(y.par_iter())
                    .for_each(|(xi, yi)| *xi += alpha * yi);
                self.y = y;
                self.v = vv;
                let sres = dot(&self.s, &self.s, &mut self.partials).sqrt() * scale;
                if sres <= inner {
                    r.copy_from_slice(&self.s);
                    res = sres;
                    break;
                }
                let mut z = std::mem::take(&mut self.z);
                {
                    let (s, diag) = (&self.s, &self.diag);
                    z.par_iter_mut()
                        .enumerate()
                        .for_each(|(i, zi)| *zi = s[i] / diag[i]);
                }
                let mut t = std::mem::take(&mut self.t);
                self.eval(inp, &z, false, &mut t);
                let tt = dot(&t, &t, &mut self.partials);
                omega = if tt > 0.0 {
                    dot(&t, &self.s, &mut self.partials) / tt
                } else {
                    0.0
                };
                x.par_iter_mut()
                    .zip(z.par_iter())
                    .for_each(|(xi, zi)| *xi += omega * zi);
                {
                    let s = &self.s;
                    r.par_iter_mut()
                        .enumerate()
                        .for_each(|(i, ri)| *ri = s[i] - omega * t[i]);
                }
                self.z = z;
                self.t = t;
                res = dot(&r, &r, &mut self.partials).sqrt() * scale;
                if res <= inner || omega == 0.0 {
                    break;
                }
            }
        }
        // Final state: the acceleration and velocity of the solution, and its true residual.
        self.eval(inp, &x, true, &mut check);
        let true_res = dot(&check, &check, &mut self.partials).sqrt() * scale;
        let clip_all = inp.ctx.eos.clips_tension();
        let surface = inp.ctx.surface;
        let clipped = |i: usize| clip_all || surface.get(i).copied().unwrap_or(false);
        if (clip_all || !surface.is_empty())
            && x.iter().enumerate().any(|(i, &p)| p < 0.0 && clipped(i))
        {
            // `sph.tension = "clip"`: the pressure that acts over the step is `max(p, 0)` (as
            // IISPH clamps its pressures, Ihmsen et al. 2014): the velocity and the density
            // change of the clipped pressure; the residual is the solve's. `"clip-surface"`:
            // the same at the free-surface particles only.
            x.par_iter_mut().enumerate().for_each(|(i, p)| {
                if clipped(i) {
                    *p = p.max(0.0)
                }
            });
            let mut scratch = std::mem::take(&mut self.t_scratch);
            scratch.resize(check.len(), 0.0);
            self.eval(inp, &x, true, &mut scratch);
            self.t_scratch = scratch;
        }
        self.check = check;
        self.r = r;
        self.p = x;
        let residual = if res.is_finite() { true_res } else { res };
        PressureOutcome {
            iterations: it,
            residual,
            converged: residual <= tol,
        }
    }
}

impl<const D: usize> ImplicitSolver<D> {
    /// One step with the implicit pressure and the implicit viscosity (docs/equations.md
    /// section 13): the rates at `n` without the pressure force, `v_adv = v^n + dt a`, the
    /// pressure solve at `x^n`, `v' = v_adv + dt G(p^theta)`, `x = x^n + dt (theta v' + (1 -
    /// theta) v^n)`, `rho = rho^n + dt (theta C(v') + (1 - theta) C(v^n))`, then the viscous
    /// solve on `v'` with the positions and densities corrected by `theta` times the viscous
    /// change (`x^{n+1} = x^n + dt (theta v^{n+1} + (1 - theta) v^n)`, and the same for
    /// `rho^{n+1}` up to the geometry of the correction).
    pub(crate) fn pressure_step(
        &mut self,
        sim: &mut Simulation<D>,
        t0: f64,
        dt: f64,
    ) -> Result<(), Divergence> {
        let sv = self;
        let n = sim.n_fluid();
        sim.save_step_start();
        sv.pressure.v_adv.resize(n, Vector::<D>::zeros());
        {
            let (v, acc) = (&sim.setup.fluid.v, &sim.acc);
            sv.pressure
                .v_adv
                .par_iter_mut()
                .enumerate()
                .for_each(|(i, va)| *va = v[i] + acc[i] * dt);
        }
        sv.drho_explicit.resize(n, 0.0);
        {
            let der = &sim.derived;
            sv.drho_explicit
                .par_iter_mut()
                .enumerate()
                .for_each(|(i, d)| *d = der[i].drho_diffusion);
        }
        let cfg = sim.setup.params.implicit.clone();
        let outcome = {
            let s = &sim.setup;
            let ctx = ForceContext {
                surface: &sim.surface,
                ..force_context(s, dt)
            };
            let inp = PressureInputs {
                ctx: &ctx,
                fluid: &s.fluid,
                walls: &s.walls,
                fluid_fluid: &sim.fluid_fluid,
                fluid_wall: &sim.fluid_wall,
                wall_fluid: &sim.wall_fluid,
                wall_p: &sim.wall_p,
                drho_explicit: &sv.drho_explicit,
                v_n: &sim.start.v,
                theta: cfg.pressure_theta,
                pair: sim.force_pairs(),
                dt,
            };
            sv.pressure
                .solve(&inp, cfg.pressure_tolerance, cfg.max_iterations)
        };
        sv.stats.pressure_iterations = outcome.iterations as u64;
        sv.stats.pressure_residual = outcome.residual;
        if !outcome.converged {
            return Err(Divergence {
                what: format!(
                    "pressure solve did not converge: RMS residual {:.3e} rho0 after {} iterations (cap sph.implicit.max_iterations = {}, tolerance sph.implicit.pressure_tolerance = {:.1e})",
                    outcome.residual, outcome.iterations, cfg.max_iterations, cfg.pressure_tolerance
                ),
                particle: None,
                position: None,
                time_s: sim.time_s,
                step: sim.step,
            });
        }
        {
            let s = &mut sim.setup;
            let (u, dr) = (&sv.pressure.u, &sv.pressure.drho_step);
            let dom = &s.domain;
            let (x0, v0) = (&sim.start.x, &sim.start.v);
            let theta = cfg.pressure_theta;
            s.fluid
                .x
                .par_iter_mut()
                .zip(s.fluid.v.par_iter_mut())
                .zip(s.fluid.rho.par_iter_mut())
                .enumerate()
                .for_each(|(i, ((x, v), r))| {
                    *v = u[i];
                    *x = x0[i] + (u[i] * theta + v0[i] * (1.0 - theta)) * dt;
                    dom.wrap(x);
                    *r += dr[i];
                });
        }
        sim.move_walls(t0 + dt);
        sim.rebuild_if_stale(Reorder::KeepOrder);
        sv.viscous_step(sim, dt, cfg.pressure_theta, FirstIterate::StepStart)?;
        // Pressure of the end state (Eq. 11) for the outputs and sigma_n, the free surface
        // flagged at x^{n+1}.
        sim.flag_free_surface();
        let eos = sim.setup.eos;
        let (rho, surface) = (&sim.setup.fluid.rho, &sim.surface);
        sim.derived.par_iter_mut().enumerate().for_each(|(i, d)| {
            d.p = crate::forces::free_surface::pressure(&eos, rho[i], surface, i)
        });
        Ok(())
    }
}
