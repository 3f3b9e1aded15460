//! The implicit scheme (`[sph] scheme = "implicit"`, docs/equations.md "Implicit scheme"): a
//! time step that follows the flow velocity, not the sound speed nor the viscosity.
//!
//! One step from t^n (positions x^n fixed during the step):
//! 1. neighbour lists, sigma_n, per-pair kernel geometry ([`PairGeometry`]) and the summation
//!    density with wall particles (Akinci et al. 2012), normalised on the lattice;
//! 2. time step `dt = min(cfl h / v_max, cfl sqrt(h / |g|), max_dt_s)`, shortened to land on
//!    output times;
//! 3. explicit forces: `v* = v^n + dt (g + repulsion + hydrostatic wall pressure)`, then
//!    Murata's slip yield stress tau_sy as a stick/slip impulse ([`murata_acceleration`]);
//! 4. implicit viscosity ([`viscosity`]): `(M + dt K(eta)) v = M v* + wall terms`, block-Jacobi
//!    PCG ([`cg`]), eta from the rheology re-evaluated by Picard passes;
//! 5. pressure projection ([`pressure`], IISPH): `v^{n+1} = v + dt a^p`;
//! 6. symplectic Euler `x^{n+1} = x^n + dt v^{n+1}`, rheology state update (Eq. 26).

pub mod cg;
pub mod pressure;
pub mod viscosity;

use crate::dim::{Tensor, Vector};
use crate::integrators::timestep::DtLimit;
use crate::kernel::{CubicSpline, Kernel};
use crate::neighbours::{Domain, NeighbourList};
use crate::particles::{Derived, Walls};
use crate::physics::ForceContext;
use crate::sim::{Divergence, Simulation};
use crate::walls::slip::murata_acceleration;
use crate::walls::WallCondition;
use cg::{dist2, dot, pcg, CgScratch};
use pressure::{PressureInputs, PressureSolver};
use rayon::prelude::*;
use viscosity::{assemble, rheology_pass, AssembleInputs, ViscousMatrix, ViscousSystem, NO_WALL};

const MIN_CHUNK: usize = 64;

/// Kernel geometry of every pair of one neighbour list at x^n, aligned with the list (zeros
/// for pairs beyond the support).
#[derive(Clone, Debug, Default)]
pub struct PairGeometry<const D: usize> {
    /// Query (fluid particle) of each pair.
    pub owner: Vec<u32>,
    /// Neighbour of each pair.
    pub other: Vec<u32>,
    /// `W(r)` (1/m^D).
    pub w: Vec<f64>,
    /// `grad_i W` (1/m^(D+1)).
    pub gw: Vec<Vector<D>>,
    /// `(r . grad W) / (r^2 + 0.01 h^2)` (1/m^(D+2)... the Morris factor).
    pub f: Vec<f64>,
    /// Displacement `x_i - x_j` (m).
    pub r: Vec<Vector<D>>,
    /// Walls only: distance of the fluid particle to the wall surface, `>= dx/2` (m).
    pub d_i: Vec<f64>,
}

impl<const D: usize> PairGeometry<D> {
    fn bind(&mut self, nl: &NeighbourList) {
        nl.owners(&mut self.owner);
        self.other.clear();
        for i in 0..nl.queries() {
            self.other.extend_from_slice(nl.of(i));
        }
        let n = self.owner.len();
        self.w.resize(n, 0.0);
        self.gw.resize(n, Vector::<D>::zeros());
        self.f.resize(n, 0.0);
        self.r.resize(n, Vector::<D>::zeros());
        self.d_i.resize(n, 0.0);
    }

    /// Fills the geometry for queries at `xq` and neighbours at `xn`; with `walls`, also
    /// `d_i = max(depth_w + r . n_w, dx/2)`.
    fn compute(
        &mut self,
        kernel: &CubicSpline<D>,
        domain: &Domain<D>,
        xq: &[Vector<D>],
        xn: &[Vector<D>],
        walls: Option<&Walls<D>>,
        half_dx: f64,
    ) {
        let rc2 = kernel.support_radius().powi(2);
        let h = kernel.smoothing_length();
        let eta2 = 0.01 * h * h;
        let (owner, other) = (&self.owner, &self.other);
        self.w
            .par_iter_mut()
            .with_min_len(4 * MIN_CHUNK)
            .zip(self.gw.par_iter_mut())
            .zip(self.f.par_iter_mut())
            .zip(self.r.par_iter_mut())
            .zip(self.d_i.par_iter_mut())
            .enumerate()
            .for_each(|(p, ((((w, gw), f), rr), di))| {
                let i = owner[p] as usize;
                let j = other[p] as usize;
                let r = domain.displacement(&xq[i], &xn[j]);
                let r2 = r.norm_squared();
                *rr = r;
                if r2 >= rc2 {
                    *w = 0.0;
                    *gw = Vector::<D>::zeros();
                    *f = 0.0;
                    *di = half_dx;
                    return;
                }
                let d = r2.sqrt();
                *w = kernel.w(d);
                *gw = r * kernel.grad_factor(d);
                *f = r.dot(gw) / (r2 + eta2);
                *di = match walls {
                    Some(wl) => (r.dot(&wl.normal[j]) - wl.depth[j]).max(half_dx),
                    None => half_dx,
                };
            });
    }
}

/// Iterations and residuals of the last implicit step (0 for the explicit scheme).
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize)]
pub struct SolveStats {
    /// CG iterations of the viscosity solve, summed over the Picard passes.
    pub viscosity_iterations: u64,
    /// Relative residual of the last CG solve.
    pub viscosity_residual: f64,
    /// Picard passes (linear solves) taken.
    pub picard_passes: u64,
    /// Jacobi iterations of the pressure solve.
    pub pressure_iterations: u64,
    /// Final mean relative compression of the pressure solve.
    pub pressure_density_error: f64,
}

/// Scratch and warm-start state of the implicit scheme, owned by the [`Simulation`].
#[derive(Clone, Debug, Default)]
pub struct ImplicitSolver<const D: usize> {
    ff: PairGeometry<D>,
    fw: PairGeometry<D>,
    lists_seen: u64,
    /// Lattice normalisation of the summation density: `1 / sum_lattice W dx^D`.
    pub kappa: f64,
    v_star: Vec<Vector<D>>,
    v_iter: Vec<Vector<D>>,
    v_new: Vec<Vector<D>>,
    eta: Vec<f64>,
    gamma_dot: Vec<f64>,
    tau: Vec<Tensor<D>>,
    murata: Vec<u32>,
    sys: ViscousSystem<D>,
    cg: CgScratch<D>,
    /// The pressure solve (its pressures are the next step's initial guess).
    pub pres: PressureSolver<D>,
    partials: Vec<f64>,
    /// Statistics of the last step.
    pub stats: SolveStats,
}

/// `1 / sum_{lattice n} W(|n| dx) dx^D`: the summation density of a full lattice of spacing
/// dx is then exactly rho0 (about 1 - 2e-3 for the cubic spline at h = 1.3 dx, 2D).
pub fn lattice_kappa<const D: usize>(kernel: &CubicSpline<D>, dx: f64) -> f64 {
    let reach = (kernel.support_radius() / dx).ceil() as i64;
    let side = (2 * reach + 1) as usize;
    let total = side.pow(D as u32);
    let mut s = 0.0;
    for flat in 0..total {
        let mut rem = flat;
        let mut r2 = 0.0;
        for _ in 0..D {
            let c = (rem % side) as i64 - reach;
            rem /= side;
            r2 += (c as f64 * dx).powi(2);
        }
        s += kernel.w(r2.sqrt());
    }
    1.0 / (s * dx.powi(D as i32))
}

impl<const D: usize> ImplicitSolver<D> {
    /// A solver for `n` fluid particles.
    pub fn new(kernel: &CubicSpline<D>, dx: f64, n: usize) -> Self {
        Self {
            kappa: lattice_kappa(kernel, dx),
            lists_seen: u64::MAX,
            pres: PressureSolver::with_particles(n),
            ..Default::default()
        }
    }

    /// Reorders the per-particle warm-start state with the fluid (`order[k]` = old index).
    pub fn permute(&mut self, order: &[u32]) {
        let p = &self.pres.p;
        if p.len() == order.len() {
            self.pres.p = order.iter().map(|&o| p[o as usize]).collect();
        }
    }
}

/// The implicit time step at the current state: (dt, limit) before landing on output times.
pub fn natural_dt<const D: usize>(sim: &Simulation<D>) -> (f64, DtLimit) {
    let s = &sim.setup;
    let cfg = &s.case.sph.implicit;
    let h = s.kernel.smoothing_length();
    let vf = s
        .fluid
        .v
        .par_iter()
        .map(|v| v.norm())
        .reduce(|| 0.0, f64::max);
    let moving = s.wall_motion.iter().any(|m| m.is_some());
    let vw = if moving {
        s.walls
            .v
            .par_iter()
            .map(|v| v.norm())
            .reduce(|| 0.0, f64::max)
    } else {
        0.0
    };
    let vmax = vf.max(vw);
    let mut best = (cfg.max_dt_s, DtLimit::MaxDt);
    if vmax > 0.0 && cfg.cfl * h / vmax < best.0 {
        best = (cfg.cfl * h / vmax, DtLimit::Velocity);
    }
    let g = s.gravity.norm();
    if g > 0.0 && cfg.cfl * (h / g).sqrt() < best.0 {
        best = (cfg.cfl * (h / g).sqrt(), DtLimit::Force);
    }
    best
}

impl<const D: usize> Simulation<D> {
    /// One step of the implicit scheme (module docs). On a failed solve or health check the
    /// state is left at (or rolled back to) the start of the step.
    pub(crate) fn step_implicit(&mut self, t_max_s: f64) -> Result<(), Divergence> {
        let t0 = self.time_s;
        self.move_walls(t0);
        if self.lists_stale() {
            self.rebuild(true);
        }
        self.update_sigma_n();
        let mut solver = match self.implicit.take() {
            Some(s) => s,
            None => Box::new(ImplicitSolver::new(
                &self.setup.kernel,
                self.setup.dx,
                self.n_fluid(),
            )),
        };
        let out = self.implicit_inner(&mut solver, t0, t_max_s);
        self.implicit = Some(solver);
        out
    }

    fn implicit_inner(
        &mut self,
        sv: &mut ImplicitSolver<D>,
        t0: f64,
        t_max_s: f64,
    ) -> Result<(), Divergence> {
        let n = self.n_fluid();
        {
            let s = &self.setup;
            self.start.save(&s.fluid.x, &s.fluid.v, &s.fluid.rho);
        }
        // 1. Geometry and summation density at x^n.
        if sv.lists_seen != self.rebuilds {
            sv.ff.bind(&self.nl_ff);
            sv.fw.bind(&self.nl_fw);
            sv.lists_seen = self.rebuilds;
        }
        let half_dx = 0.5 * self.setup.dx;
        {
            let s = &self.setup;
            sv.ff
                .compute(&s.kernel, &s.domain, &s.fluid.x, &s.fluid.x, None, half_dx);
            sv.fw.compute(
                &s.kernel,
                &s.domain,
                &s.fluid.x,
                &s.walls.x,
                Some(&s.walls),
                half_dx,
            );
        }
        let rho0 = self.setup.eos.rho0_kg_m3;
        let wall_volume = self.setup.dx.powi(D as i32);
        let kappa = sv.kappa;
        {
            let s = &mut self.setup;
            let w0 = s.kernel.w(0.0);
            let (nl_ff, nl_fw, ff, fw, mass) =
                (&self.nl_ff, &self.nl_fw, &sv.ff, &sv.fw, &s.fluid.mass);
            s.fluid
                .rho
                .par_iter_mut()
                .with_min_len(MIN_CHUNK)
                .enumerate()
                .for_each(|(i, rho)| {
                    let mut acc = mass[i] * w0;
                    let base = nl_ff.offset(i);
                    for (k, &j) in nl_ff.of(i).iter().enumerate() {
                        acc += mass[j as usize] * ff.w[base + k];
                    }
                    let wbase = nl_fw.offset(i);
                    let mut sw = 0.0;
                    for k in 0..nl_fw.of(i).len() {
                        sw += fw.w[wbase + k];
                    }
                    *rho = kappa * (acc + rho0 * wall_volume * sw);
                });
        }
        // 2. Time step.
        let (mut dt, mut which) = natural_dt(self);
        self.natural_dt = (dt, which);
        if dt.is_nan() || dt < self.bounds.dt_floor_s {
            return Err(self.fail(format!(
                "implicit time step {dt:.3e} s fell below the floor {:.1e} s",
                self.bounds.dt_floor_s
            )));
        }
        if t0 + dt > t_max_s {
            dt = (t_max_s - t0).max(0.0);
            which = DtLimit::Output;
        } else if t0 + 1.5 * dt > t_max_s {
            dt = 0.5 * (t_max_s - t0);
            which = DtLimit::Output;
        }
        self.dt_s = dt;
        self.dt_limit = which;
        // 3. Explicit forces and the Murata stick/slip impulse.
        sv.v_star.resize(n, Vector::<D>::zeros());
        sv.murata.resize(n, NO_WALL);
        {
            let s = &self.setup;
            let psi = kappa * rho0 * wall_volume;
            let (nl_fw, fw) = (&self.nl_fw, &sv.fw);
            let rep = s.repulsive;
            let g = s.gravity;
            let dx = s.dx;
            let area = dx.powi(D as i32 - 1);
            let conds = &s.wall_conditions;
            sv.v_star
                .par_iter_mut()
                .with_min_len(MIN_CHUNK)
                .zip(sv.murata.par_iter_mut())
                .enumerate()
                .for_each(|(i, (vs, mw))| {
                    let vi = s.fluid.v[i];
                    let rho_i = s.fluid.rho[i];
                    let mut a_hyd = Vector::<D>::zeros();
                    let mut a_rep = Vector::<D>::zeros();
                    let mut r_min = f64::INFINITY;
                    let mut nearest: Option<(f64, usize, f64)> = None;
                    let wbase = nl_fw.offset(i);
                    for (k, &w) in nl_fw.of(i).iter().enumerate() {
                        let q = wbase + k;
                        if fw.w[q] == 0.0 {
                            continue;
                        }
                        let w = w as usize;
                        let r = fw.r[q];
                        // Hydrostatic part of the wall pressure p_w = p_i + rho_i g.(x_w - x_i).
                        if std::env::var_os("NOHYD").is_none() {
                            a_hyd += fw.gw[q] * (psi * g.dot(&r) / rho_i);
                        }
                        let rr = r.norm();
                        let nrm = &s.walls.normal[w];
                        if rr < rep.r0 {
                            a_rep += nrm * (r.dot(nrm) * rep.factor(rr));
                            r_min = r_min.min(rr);
                        }
                        if let WallCondition::Murata { .. } = conds[s.walls.wall[w] as usize] {
                            let d_i = r.dot(nrm) - s.walls.depth[w];
                            let r2 = rr * rr;
                            if d_i < dx + 0.5 * dx && nearest.is_none_or(|(b, _, _)| r2 < b) {
                                nearest = Some((r2, w, d_i));
                            }
                        }
                    }
                    // The repulsion is explicit: cap its velocity change at what moves the
                    // particle back out of the range r0 within the step.
                    let mut dv_rep = a_rep * dt;
                    if r_min.is_finite() {
                        let cap = (rep.r0 - r_min) / dt + vi.norm();
                        let m = dv_rep.norm();
                        if m > cap {
                            dv_rep *= cap / m;
                        }
                    }
                    let mut v = vi + (g + a_hyd) * dt + dv_rep;
                    *mw = NO_WALL;
                    if let Some((_, w, d_i)) = nearest {
                        if d_i < dx {
                            if let WallCondition::Murata { tau_sy_pa, .. } =
                                conds[s.walls.wall[w] as usize]
                            {
                                *mw = w as u32;
                                let nrm = s.walls.normal[w];
                                let rel = v - s.walls.v[w];
                                let u_t = rel - nrm * rel.dot(&nrm);
                                v += murata_acceleration(
                                    tau_sy_pa,
                                    0.0,
                                    &u_t,
                                    &Vector::<D>::zeros(),
                                    area / s.fluid.mass[i],
                                    dt,
                                ) * dt;
                            }
                        }
                    }
                    *vs = v;
                });
        }
        // 4. Implicit viscosity with Picard passes.
        let cfg = self.setup.case.sph.implicit.clone();
        sv.v_iter.clear();
        sv.v_iter.extend_from_slice(&self.setup.fluid.v);
        sv.v_new.resize(n, Vector::<D>::zeros());
        sv.eta.resize(n, 0.0);
        sv.gamma_dot.resize(n, 0.0);
        sv.tau.resize(n, Tensor::<D>::zeros());
        let mut stats = SolveStats::default();
        {
            let s = &self.setup;
            let ctx = force_context(s, dt);
            let mut pass = 0usize;
            loop {
                rheology_pass(
                    &ctx,
                    &s.fluid,
                    &sv.v_iter,
                    &s.walls,
                    &self.nl_ff,
                    &self.nl_fw,
                    &self.sigma_n,
                    &mut sv.gamma_dot,
                    &mut sv.eta,
                    &mut sv.tau,
                );
                if pass >= cfg.picard_iterations {
                    break;
                }
                assemble(
                    &mut sv.sys,
                    &AssembleInputs {
                        fluid: &s.fluid,
                        walls: &s.walls,
                        conditions: &s.wall_conditions,
                        nl_ff: &self.nl_ff,
                        nl_fw: &self.nl_fw,
                        ff: &sv.ff,
                        fw: &sv.fw,
                        eta: &sv.eta,
                        murata: &sv.murata,
                        v_star: &sv.v_star,
                        dt,
                        dx: s.dx,
                    },
                );
                sv.v_new.copy_from_slice(&sv.v_iter);
                let mut op = ViscousMatrix {
                    nl: &self.nl_ff,
                    sys: &sv.sys,
                };
                let out = pcg(
                    &mut op,
                    &sv.sys.rhs,
                    &mut sv.v_new,
                    cfg.viscosity_tolerance,
                    cfg.max_iterations,
                    &mut sv.cg,
                );
                stats.viscosity_iterations += out.iterations as u64;
                stats.viscosity_residual = out.residual;
                stats.picard_passes += 1;
                if !out.converged {
                    sv.stats = stats;
                    let e = format!(
                        "viscosity solve did not converge: relative residual {:.3e} after {} iterations (cap sph.implicit.max_iterations = {}, tolerance sph.implicit.viscosity_tolerance = {:.1e})",
                        out.residual, out.iterations, cfg.max_iterations, cfg.viscosity_tolerance
                    );
                    self.setup.fluid.rho.copy_from_slice(&self.start.rho);
                    return Err(self.fail(e));
                }
                // Picard change |v_new - v_iter| / |v_new|.
                let diff = dist2(&sv.v_new, &sv.v_iter, &mut sv.partials).sqrt();
                let norm = dot(&sv.v_new, &sv.v_new, &mut sv.partials).sqrt();
                std::mem::swap(&mut sv.v_iter, &mut sv.v_new);
                pass += 1;
                if diff <= cfg.picard_tolerance * norm.max(1e-300) {
                    // Converged: evaluate gamma_dot and eta of the final velocity and stop.
                    rheology_pass(
                        &ctx,
                        &s.fluid,
                        &sv.v_iter,
                        &s.walls,
                        &self.nl_ff,
                        &self.nl_fw,
                        &self.sigma_n,
                        &mut sv.gamma_dot,
                        &mut sv.eta,
                        &mut sv.tau,
                    );
                    break;
                }
            }
        }
        // 5. Pressure projection.
        {
            let s = &self.setup;
            let inp = PressureInputs {
                nl_ff: &self.nl_ff,
                nl_fw: &self.nl_fw,
                ff: &sv.ff,
                fw: &sv.fw,
                mass: &s.fluid.mass,
                rho: &s.fluid.rho,
                wall_v: &s.walls.v,
                kappa,
                psi: kappa * rho0 * wall_volume,
                rho0,
                dt,
                tolerance: cfg.pressure_tolerance,
                max_iterations: cfg.max_iterations,
            };
            let out = if std::env::var_os("NOPRES").is_some() {
                pressure::PressureOutcome {
                    converged: true,
                    ..Default::default()
                }
            } else {
                sv.pres.solve(&inp, &mut sv.v_iter)
            };
            stats.pressure_iterations = out.iterations as u64;
            stats.pressure_density_error = out.density_error;
            sv.stats = stats;
            if !out.converged {
                let e = format!(
                    "pressure solve did not converge: mean density error {:.3e} after {} iterations (cap sph.implicit.max_iterations = {}, tolerance sph.implicit.pressure_tolerance = {:.1e})",
                    out.density_error, out.iterations, cfg.max_iterations, cfg.pressure_tolerance
                );
                self.setup.fluid.rho.copy_from_slice(&self.start.rho);
                return Err(self.fail(e));
            }
        }
        if std::env::var_os("RHEOSPH_DEBUG").is_some() {
            let f = &self.setup.fluid;
            let (mut im, mut vm) = (0, 0.0);
            for i in 0..n {
                if sv.v_iter[i].norm() > vm {
                    vm = sv.v_iter[i].norm();
                    im = i;
                }
            }
            let pmax = sv.pres.p.iter().cloned().fold(0.0, f64::max);
            let rmin = f.rho.iter().cloned().fold(f64::INFINITY, f64::min);
            let rmax = f.rho.iter().cloned().fold(0.0, f64::max);
            eprintln!(
                "step {} dt {:.3e} vmax {:.3e} at {:?} v* {:?} pmax {:.1} rho [{:.1},{:.1}] it {:?}",
                self.step, dt, vm, f.x[im].as_slice(), sv.v_star[im].as_slice(), pmax, rmin, rmax, stats
            );
        }
        // 6. Commit: velocity, positions, rheology state, derived fields.
        {
            let s = &mut self.setup;
            let dom = &s.domain;
            s.fluid.v.copy_from_slice(&sv.v_iter);
            s.fluid
                .x
                .par_iter_mut()
                .zip(s.fluid.v.par_iter())
                .for_each(|(x, v)| {
                    *x += v * dt;
                    dom.wrap(x);
                });
            let rh = &s.rheology;
            let sig = &self.sigma_n;
            let gd = &sv.gamma_dot;
            s.fluid
                .state
                .par_iter_mut()
                .enumerate()
                .for_each(|(i, st)| rh.advance(st, gd[i], sig[i], dt));
            let c0 = s.eos.c0_m_s;
            let (rho, p, eta, tau) = (&s.fluid.rho, &sv.pres.p, &sv.eta, &sv.tau);
            self.derived.par_iter_mut().enumerate().for_each(|(i, d)| {
                let r = rho[i];
                *d = Derived {
                    p: p[i],
                    c: c0,
                    tau: tau[i],
                    gamma_dot: gd[i],
                    viscosity: eta[i],
                    drho: 0.0,
                    mu_max: 0.0,
                    p_over_rho2: p[i] / (r * r),
                    inv_rho: 1.0 / r,
                };
            });
        }
        self.time_s = t0 + dt;
        self.step += 1;
        self.move_walls(self.time_s);
        if let Err(e) = self.check_health() {
            let s = &mut self.setup;
            s.fluid.x.copy_from_slice(&self.start.x);
            s.fluid.v.copy_from_slice(&self.start.v);
            s.fluid.rho.copy_from_slice(&self.start.rho);
            self.time_s = t0;
            self.step -= 1;
            self.move_walls(t0);
            return Err(e);
        }
        Ok(())
    }

    fn fail(&self, what: String) -> Divergence {
        Divergence {
            what,
            particle: None,
            position: None,
            time_s: self.time_s,
            step: self.step,
        }
    }
}

/// The force context of the implicit scheme's rheology passes.
fn force_context<const D: usize>(s: &crate::setup::Setup<D>, dt: f64) -> ForceContext<'_, D> {
    ForceContext {
        kernel: &s.kernel,
        eos: &s.eos,
        rheology: &s.rheology,
        domain: &s.domain,
        gravity: s.gravity,
        alpha: 0.0,
        xsph_epsilon: 0.0,
        repulsive: s.repulsive,
        wall_conditions: &s.wall_conditions,
        dx: s.dx,
        viscous: crate::physics::ViscousOperator::Laplacian,
        dt_s: dt,
    }
}
