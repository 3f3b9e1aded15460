//! The implicit scheme (`[sph] scheme = "implicit"`, docs/equations.md "Implicit scheme"): the
//! viscous force of the rheology, the wall coupling and Murata's slip law (Eq. 20) are integrated
//! implicitly, so the time step no longer depends on the viscosity (the explicit limit
//! `dt <= 0.125 h^2 rho / eta_max` of validation.md section 1 is lifted). The pressure stays
//! weakly compressible (Eqs. 9-12 with the predictor-corrector of Eqs. 21-23), so the step is
//! still set by Eqs. 24-25 (sound speed and force).
//!
//! One step (Lie splitting):
//! 1. the explicit predictor-corrector step of [`Simulation::step`] with the viscous force and
//!    the slip traction left out (`ForceContext::viscous_explicit = false`): x^{n+1}, rho^{n+1}
//!    and the velocity `v*`;
//! 2. Murata's slip yield stress tau_sy as a stick/slip impulse on `v*`
//!    ([`murata_acceleration`] with the particle's tangential velocity and no other force:
//!    it stops the slip, never reverses it);
//! 3. backward Euler on the viscous force at x^{n+1} ([`viscosity`]):
//!    `(M + dt K(eta)) v^{n+1} = M v* + wall terms`, block-Jacobi PCG ([`cg`]), with eta from
//!    the rheology lagged and re-evaluated from the new velocity by Picard passes
//!    (Anderson-accelerated);
//! 4. the half-step of the viscous velocity change `v^{n+1} - v*` added to the positions and,
//!    through Eq. 9 (affine in v), to the densities, so that both are integrated with the
//!    velocity of the whole step as in the explicit corrector;
//! 5. the rheology state update (Eq. 26) with the final gamma_dot and dt.

pub mod cg;
pub mod coarse;
pub mod pressure;
pub mod viscosity;

use crate::base::dim::{Tensor, Vector};
use crate::base::kernel::{CubicSpline, Kernel};
use crate::forces::{continuity_change, ForceContext};
use crate::model::walls::slip::{murata_acceleration, NearestSlipWall};
use crate::model::walls::WallCondition;
use crate::particles::neighbours::{Domain, NeighbourList};
use crate::particles::Walls;
use crate::solver::{Divergence, Simulation};
use cg::{dist2, dot, pcg, CgScratch};
use rayon::prelude::*;
use viscosity::{
    assemble, rheology_pass, transpose_term, AssembleInputs, StoredGradients, ViscousMatrix,
    ViscousSystem, NO_WALL,
};

use crate::base::parallel::{IMPLICIT_MAX_CHUNK as MAX_CHUNK, MIN_CHUNK};

/// Edge of the coarse level's aggregates over h (about 15 particles in 2D at h = 1.3 dx). On
/// the paper's L-flow (first 3 s, 2 threads) 2h gave 7.3 CG iterations per step and 70.3 s,
/// 3h 8.3 and 65.8 s (the coarse factor is a quarter the work), 4h 9.1 iterations; block
/// Jacobi alone 17.5 and 68.7 s.
const COARSE_EDGE_OVER_H: f64 = 3.0;

/// Kernel geometry of every pair of one neighbour list, aligned with the list (zeros for pairs
/// beyond the support).
#[derive(Clone, Debug, Default)]
pub struct PairGeometry {
    /// Query (fluid particle) of each pair.
    pub owner: Vec<u32>,
    /// Neighbour of each pair.
    pub other: Vec<u32>,
    /// 1 inside the kernel support, 0 beyond.
    pub inside: Vec<f64>,
    /// The Morris factor `(r . grad W) / (r^2 + 0.01 h^2)` (1/m^(D+2)).
    pub f: Vec<f64>,
    /// Walls only: distance of the fluid particle to the wall surface, `max(r . n - depth,
    /// dx/2)` (m), as in `forces::momentum`.
    pub d_i: Vec<f64>,
}

impl PairGeometry {
    fn bind(&mut self, nl: &NeighbourList) {
        nl.owners(&mut self.owner);
        self.other.clear();
        for i in 0..nl.queries() {
            self.other.extend_from_slice(nl.of(i));
        }
        let n = self.owner.len();
        self.inside.resize(n, 0.0);
        self.f.resize(n, 0.0);
        self.d_i.resize(n, 0.0);
    }

    /// Fills the geometry for queries at `xq` and neighbours at `xn` (`walls`: the neighbours
    /// are wall particles, whose normal and depth give `d_i`), and the kernel gradients of the
    /// pairs into `g`.
    #[allow(clippy::too_many_arguments)]
    fn compute<const D: usize>(
        &mut self,
        kernel: &CubicSpline<D>,
        domain: &Domain<D>,
        xq: &[Vector<D>],
        xn: &[Vector<D>],
        walls: Option<&Walls<D>>,
        half_dx: f64,
        g: &mut Vec<Vector<D>>,
    ) {
        g.resize(self.owner.len(), Vector::<D>::zeros());
        let rc2 = kernel.support_radius().powi(2);
        let h = kernel.smoothing_length();
        let eta2 = 0.01 * h * h;
        let (owner, other) = (&self.owner, &self.other);
        self.inside
            .par_iter_mut()
            .with_min_len(4 * MIN_CHUNK)
            .zip(self.f.par_iter_mut())
            .zip(self.d_i.par_iter_mut())
            .zip(g.par_iter_mut())
            .enumerate()
            .for_each(|(p, (((inside, f), di), gp))| {
                let i = owner[p] as usize;
                let j = other[p] as usize;
                let r = domain.displacement(&xq[i], &xn[j]);
                let r2 = r.norm_squared();
                if r2 >= rc2 {
                    *inside = 0.0;
                    *f = 0.0;
                    *di = half_dx;
                    *gp = Vector::<D>::zeros();
                    return;
                }
                let gw = r * kernel.grad_factor(r2.sqrt());
                *gp = gw;
                *inside = 1.0;
                *f = r.dot(&gw) / (r2 + eta2);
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
    /// Relative residual `|b - A v| / |b|` of the last CG solve.
    pub viscosity_residual: f64,
    /// Picard passes (linear solves) taken.
    pub picard_passes: u64,
    /// BiCGSTAB iterations of the implicit pressure solve (0 with the explicit pressure).
    pub pressure_iterations: u64,
    /// RMS residual of the implicit pressure's density equation over rho0.
    pub pressure_residual: f64,
    /// Whether the step fell back to the transposed-gradient term lagged by one Picard pass
    /// (`laplacian-transpose` only: the coupled system was not positive definite; see
    /// `viscosity_solve`).
    pub transpose_lagged: bool,
}

/// Scratch of the implicit viscosity solve, owned by the [`Simulation`] (sized once, reused).
#[derive(Clone, Debug, Default)]
pub struct ImplicitSolver<const D: usize> {
    ff: PairGeometry,
    fw: PairGeometry,
    lists_seen: u64,
    v_star: Vec<Vector<D>>,
    v_iter: Vec<Vector<D>>,
    v_new: Vec<Vector<D>>,
    eta: Vec<f64>,
    gamma_dot: Vec<f64>,
    tau: Vec<Tensor<D>>,
    murata: Vec<u32>,
    sys: ViscousSystem<D>,
    cg: CgScratch<D>,
    /// Kernel gradients `grad_i W` of the fluid-fluid and fluid-wall pairs at the positions of
    /// the viscous solve, and the particle volumes `m / rho` (for the Picard passes' shear
    /// rates).
    g_ff: Vec<Vector<D>>,
    g_fw: Vec<Vector<D>>,
    vol: Vec<f64>,
    /// Coarse level of the viscous preconditioner.
    coarse: coarse::CoarseSpace<D>,
    coarse_seen: u64,
    partials: Vec<f64>,
    /// Continuity-rate change of the viscous velocity change, per particle (1/s kg/m^3).
    drho_fix: Vec<f64>,
    /// The transposed-gradient stresses of the CG argument (`laplacian-transpose`).
    t_hat: Vec<Tensor<D>>,
    /// The right-hand side with the transposed term of the last iterate taken over (the
    /// fallback of `viscosity_solve`).
    rhs_lagged: Vec<Vector<D>>,
    /// Anderson acceleration: the last residual `f = g - x`, the last solve output `g`, and
    /// scratch.
    f_prev: Vec<Vector<D>>,
    g_prev: Vec<Vector<D>>,
    f_cur: Vec<Vector<D>>,
    /// The implicit pressure (`pressure = "implicit"` only).
    pub(crate) pressure: pressure::PressureSolver<D>,
    /// Density-diffusion rates of the step (kg/m^3/s), for the implicit pressure.
    pub(crate) drho_explicit: Vec<f64>,
    /// Statistics of the last step.
    pub stats: SolveStats,
}

impl<const D: usize> ImplicitSolver<D> {
    /// An empty solver (sized at the first step).
    pub fn new() -> Self {
        Self {
            lists_seen: u64::MAX,
            coarse_seen: u64::MAX,
            ..Default::default()
        }
    }
}

impl<const D: usize> Simulation<D> {
    /// Steps 2-4 of the module docs on the state after the explicit part of the step, with
    /// time step `dt`. On a failed solve the velocity is left as it was and the divergence
    /// (naming the solve, its residual and the iteration cap) returned.
    /// Binds the solver's pair geometry to the neighbour lists (when they were rebuilt) and
    /// computes it at the current positions.
    fn pair_geometry(&self, sv: &mut ImplicitSolver<D>) {
        if sv.lists_seen != self.rebuilds {
            sv.ff.bind(&self.fluid_fluid);
            sv.fw.bind(&self.fluid_wall);
            sv.lists_seen = self.rebuilds;
        }
        let s = &self.setup;
        let half_dx = 0.5 * s.dx;
        sv.ff.compute(
            &s.kernel,
            &s.domain,
            &s.fluid.x,
            &s.fluid.x,
            None,
            half_dx,
            &mut sv.g_ff,
        );
        sv.fw.compute(
            &s.kernel,
            &s.domain,
            &s.fluid.x,
            &s.walls.x,
            Some(&s.walls),
            half_dx,
            &mut sv.g_fw,
        );
        let f = &s.fluid;
        sv.vol.resize(f.len(), 0.0);
        sv.vol
            .par_iter_mut()
            .enumerate()
            .for_each(|(j, v)| *v = f.mass[j] / f.rho[j]);
    }

    pub(crate) fn implicit_viscosity(&mut self, dt: f64) -> Result<(), Divergence> {
        let mut sv = self
            .implicit
            .take()
            .unwrap_or_else(|| Box::new(ImplicitSolver::new()));
        let out = self.implicit_viscosity_with(&mut sv, dt, 0.5, false);
        self.implicit = Some(sv);
        out
    }

    /// The viscous solve on the current velocity `v*`; `fix` is the fraction of the step over
    /// which the positions and densities were integrated with `v*` and must be corrected for
    /// the viscous change (1/2 after the explicit trapezoidal part, `theta` after the implicit
    /// pressure's theta rule); `start_from_v_n`: the first Picard iterate is `v^n` (after the
    /// implicit pressure) instead of `v*`.
    // Long because the Picard loop (rheology pass, assembly, CG, Anderson step, convergence
    // test) shares its scratch and statistics across passes; its stages are functions.
    pub(crate) fn implicit_viscosity_with(
        &mut self,
        sv: &mut ImplicitSolver<D>,
        dt: f64,
        fix: f64,
        start_from_v_n: bool,
    ) -> Result<(), Divergence> {
        let n = self.n_fluid();
        self.pair_geometry(sv);
        self.slip_impulse(sv, dt);
        let s = &self.setup;
        // Backward Euler on the viscous force with Picard passes on the viscosity.
        let cfg = &s.params.implicit;
        sv.v_iter.clear();
        if start_from_v_n && self.start.v.len() == n {
            // After the implicit pressure `v*` carries the whole inviscid kick of the step
            // (in creeping flow the viscous force takes it back): `v^n` is the closer first
            // iterate, for the shear rate of the first Picard pass and for CG.
            sv.v_iter.extend_from_slice(&self.start.v);
        } else {
            sv.v_iter.extend_from_slice(&sv.v_star);
        }
        sv.v_new.resize(n, Vector::<D>::zeros());
        sv.eta.resize(n, 0.0);
        sv.gamma_dot.resize(n, 0.0);
        sv.tau.resize(n, Tensor::<D>::zeros());
        let mut stats = SolveStats {
            pressure_iterations: sv.stats.pressure_iterations,
            pressure_residual: sv.stats.pressure_residual,
            ..Default::default()
        };
        let ctx = force_context(s, dt);
        // Two-level preconditioner (implicit/coarse.rs): aggregates of edge 3h, rebuilt with
        // the neighbour lists from the positions they were built at (the Verlet reference,
        // which checkpoints keep: a resumed run builds the same aggregates).
        let use_coarse = cfg.coarse_level;
        if use_coarse && sv.coarse_seen != self.rebuilds {
            sv.coarse.build(
                self.list_reference().0,
                &self.fluid_fluid,
                COARSE_EDGE_OVER_H * s.kernel.smoothing_length(),
            );
            sv.coarse_seen = self.rebuilds;
        }
        let transpose =
            s.params.viscous_operator == crate::forces::ViscousOperator::LaplacianTranspose;
        // The Laplacian and the transposed-gradient term together are positive definite for
        // smooth fields (viscosity.rs, TransposeTerm), not always: where a particle's
        // neighbourhood is thin (one lifted by the L-flow's gate at dx 1.6 mm) the pairwise
        // Laplacian no longer bounds the transposed term's negative part, CG meets p.Ap <= 0
        // and stops. Then the step's remaining passes take the transposed term of the last
        // Picard iterate to the right-hand side (the Laplacian part stays implicit and is
        // positive definite); the Picard iteration converges it with the viscosity, to the same
        // fixed point (docs/equations.md section 12, "Fallback").
        let mut lagged = cfg.transpose_term == crate::case::TransposeSolve::Lagged;
        let mut pass = 0usize;
        let mut have_prev = false;
        loop {
            rheology_pass(
                &ctx,
                &s.fluid,
                &sv.v_iter,
                &s.walls,
                &self.fluid_fluid,
                &self.fluid_wall,
                &self.sigma_n,
                &mut sv.gamma_dot,
                &mut sv.eta,
                &mut sv.tau,
                Some(StoredGradients {
                    g_ff: &sv.g_ff,
                    g_fw: &sv.g_fw,
                    d_i: &sv.fw.d_i,
                    vol: &sv.vol,
                }),
            );
            // A Newtonian viscosity does not depend on the velocity: one solve is exact.
            let newtonian = matches!(s.rheology, crate::model::rheology::Rheology::Newtonian(_));
            // Picard passes stop at a velocity change of picard_tolerance: a linear solve ten
            // times tighter than that is as accurate as the iteration can use (an exact one
            // halves nothing but the speed: docs/equations.md section 12).
            let cg_tolerance = if newtonian || cfg.picard_iterations == 1 {
                cfg.viscosity_tolerance
            } else {
                cfg.viscosity_tolerance.max(0.1 * cfg.picard_tolerance)
            };
            // (Lagged, the transposed term needs the passes even then.)
            if pass >= cfg.picard_iterations || (newtonian && pass == 1 && !lagged) {
                break;
            }
            let stored = StoredGradients {
                g_ff: &sv.g_ff,
                g_fw: &sv.g_fw,
                d_i: &sv.fw.d_i,
                vol: &sv.vol,
            };
            let inputs = AssembleInputs {
                fluid: &s.fluid,
                walls: &s.walls,
                conditions: &s.wall_conditions,
                fluid_fluid: &self.fluid_fluid,
                fluid_wall: &self.fluid_wall,
                ff: &sv.ff,
                fw: &sv.fw,
                eta: &sv.eta,
                mean: s.params.viscosity_mean,
                murata: &sv.murata,
                v_star: &sv.v_star,
                dt,
                dx: s.dx,
                transpose: transpose.then_some(stored),
            };
            assemble(&mut sv.sys, &inputs);
            sv.v_new.copy_from_slice(&sv.v_iter);
            // The coarse matrix is factored at the first Picard pass of each step: a
            // preconditioner need not follow the viscosity exactly (refactoring at every pass
            // changed the CG iterations of the paper's L-flow by none), and once per step keeps
            // the run a function of its state (a resumed run gives the same bits).
            if use_coarse && pass == 0 {
                let diag = &sv.sys.diag;
                sv.coarse.factor(|i| diag[i].trace() / D as f64, &sv.sys.k);
            }
            let coupled = (!lagged).then(|| {
                let mut op = ViscousMatrix {
                    nl: &self.fluid_fluid,
                    sys: &sv.sys,
                    transpose: if transpose {
                        Some((transpose_term(&inputs, &stored, &sv.sys), &mut sv.t_hat))
                    } else {
                        None
                    },
                };
                pcg(
                    &mut op,
                    &sv.sys.rhs,
                    &mut sv.v_new,
                    cg_tolerance,
                    cfg.max_iterations,
                    &mut sv.cg,
                    use_coarse.then_some(&mut sv.coarse),
                )
            });
            let out = match coupled {
                Some(o) if o.converged || !transpose => o,
                // (`lagged` is only ever set with the transposed term: here it is on.)
                failed => {
                    // The fallback: rhs - T(v_iter), the Laplacian operator alone.
                    if let Some(o) = failed {
                        stats.viscosity_iterations += o.iterations as u64;
                    }
                    lagged = true;
                    stats.transpose_lagged = true;
                    let tt = transpose_term(&inputs, &stored, &sv.sys);
                    let v_iter = &sv.v_iter;
                    tt.stresses(|i| tt.gradient(i, v_iter), &mut sv.t_hat);
                    let t_hat = &sv.t_hat;
                    sv.rhs_lagged.resize(sv.sys.rhs.len(), Vector::<D>::zeros());
                    sv.rhs_lagged
                        .par_iter_mut()
                        .with_min_len(MIN_CHUNK)
                        .with_max_len(MAX_CHUNK)
                        .enumerate()
                        .for_each(|(i, b)| *b = sv.sys.rhs[i] - tt.row(i, t_hat));
                    sv.v_new.copy_from_slice(&sv.v_iter);
                    let mut op = ViscousMatrix {
                        nl: &self.fluid_fluid,
                        sys: &sv.sys,
                        transpose: None,
                    };
                    pcg(
                        &mut op,
                        &sv.rhs_lagged,
                        &mut sv.v_new,
                        cg_tolerance,
                        cfg.max_iterations,
                        &mut sv.cg,
                        use_coarse.then_some(&mut sv.coarse),
                    )
                }
            };
            stats.viscosity_iterations += out.iterations as u64;
            stats.viscosity_residual = out.residual;
            stats.picard_passes += 1;
            if !out.converged {
                sv.stats = stats;
                return Err(Divergence {
                    what: format!(
                        "viscosity solve did not converge: relative residual {:.3e} after {} iterations (cap sph.implicit.max_iterations = {}, tolerance {:.1e}: sph.implicit.viscosity_tolerance, or 0.1 sph.implicit.picard_tolerance when Picard passes iterate and that is larger)",
                        out.residual, out.iterations, cfg.max_iterations, cg_tolerance
                    ),
                    particle: None,
                    position: None,
                    time_s: self.time_s,
                    step: self.step,
                });
            }
            // Picard change |v_new - v_iter| / |v_new|.
            let diff = dist2(&sv.v_new, &sv.v_iter, &mut sv.partials).sqrt();
            let norm = dot(&sv.v_new, &sv.v_new, &mut sv.partials).sqrt();
            pass += 1;
            let converged = diff <= cfg.picard_tolerance * norm;
            if !converged && pass < cfg.picard_iterations && cfg.picard_acceleration {
                // Anderson acceleration of depth 1 (docs/equations.md section 12): the next
                // iterate mixes the last two solve outputs g_k, g_{k-1} with the weight that
                // minimises the linearised residual |f_k - gamma (f_k - f_{k-1})|,
                // f = g - x (Walker & Ni 2011).
                anderson_step(sv, have_prev);
                have_prev = true;
            } else {
                std::mem::swap(&mut sv.v_iter, &mut sv.v_new);
            }
            if converged {
                // Converged: one more rheology pass gives gamma_dot and eta of this velocity.
                rheology_pass(
                    &ctx,
                    &s.fluid,
                    &sv.v_iter,
                    &s.walls,
                    &self.fluid_fluid,
                    &self.fluid_wall,
                    &self.sigma_n,
                    &mut sv.gamma_dot,
                    &mut sv.eta,
                    &mut sv.tau,
                    Some(StoredGradients {
                        g_ff: &sv.g_ff,
                        g_fw: &sv.g_fw,
                        d_i: &sv.fw.d_i,
                        vol: &sv.vol,
                    }),
                );
                break;
            }
        }
        sv.stats = stats;
        self.commit_viscous(sv, dt, fix)
    }

    /// Murata's slip yield stress as a stick/slip impulse on `v*` (into `sv.v_star`), from the
    /// nearest Murata wall particle ([`NearestSlipWall`]); `sv.murata` records that wall
    /// particle per fluid particle for the solve's drag.
    fn slip_impulse(&self, sv: &mut ImplicitSolver<D>, dt: f64) {
        let n = self.n_fluid();
        let s = &self.setup;
        // Murata's tau_sy: nearest Murata wall particle (the selection of forces::momentum)
        // and the stick/slip impulse on v*.
        sv.v_star.resize(n, Vector::<D>::zeros());
        sv.murata.resize(n, NO_WALL);
        {
            let (fluid_wall, fw) = (&self.fluid_wall, &sv.fw);
            let dx = s.dx;
            let area = dx.powi(D as i32 - 1);
            let conds = &s.wall_conditions;
            let walls = &s.walls;
            sv.v_star
                .par_iter_mut()
                .with_min_len(MIN_CHUNK)
                .with_max_len(MAX_CHUNK)
                .zip(sv.murata.par_iter_mut())
                .enumerate()
                .for_each(|(i, (vs, mw))| {
                    let mut v = s.fluid.v[i];
                    *mw = NO_WALL;
                    let mut nearest = NearestSlipWall::default();
                    let wbase = fluid_wall.offset(i);
                    for (k, &w) in fluid_wall.of(i).iter().enumerate() {
                        let q = wbase + k;
                        let w = w as usize;
                        if fw.inside[q] == 0.0 {
                            continue;
                        }
                        if let WallCondition::Murata { .. } = conds[walls.wall[w] as usize] {
                            let r = s.domain.displacement(&s.fluid.x[i], &walls.x[w]);
                            let d_i = r.dot(&walls.normal[w]) - walls.depth[w];
                            nearest.offer(w, r.norm_squared(), d_i, dx);
                        }
                    }
                    if let Some((w, _)) = nearest.contact(dx) {
                        if let WallCondition::Murata { tau_sy_pa, .. } =
                            conds[walls.wall[w] as usize]
                        {
                            *mw = w as u32;
                            let nrm = walls.normal[w];
                            let rel = v - walls.v[w];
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
                    *vs = v;
                });
        }
    }

    /// Commits the viscous solve `sv.v_iter`: the positions and densities corrected for the
    /// viscous change over the fraction `fix` of the step, the velocity, the rheology state
    /// (Eq. 26) and the derived fields of the outputs.
    fn commit_viscous(
        &mut self,
        sv: &mut ImplicitSolver<D>,
        dt: f64,
        fix: f64,
    ) -> Result<(), Divergence> {
        let n = self.n_fluid();
        // Commit: velocity, rheology state (Eq. 26) and the derived fields of the outputs.
        let s = &mut self.setup;
        // The explicit part moved the particles with the velocity before the viscous and slip
        // forces; add their half of the position update, `x += dt/2 (v^{n+1} - v*)`, so that
        // x^{n+1} = x^n + dt (v^n + v^{n+1})/2 holds as in Eq. 23 (second order in the
        // position instead of the first order of a plain splitting).
        {
            let dom = &s.domain;
            let (vn, v0) = (&sv.v_iter, &s.fluid.v);
            s.fluid.x.par_iter_mut().enumerate().for_each(|(i, x)| {
                *x += (vn[i] - v0[i]) * (fix * dt);
                dom.wrap(x);
            });
        }
        {
            // The same for the density: the explicit part integrated Eq. 9 with the velocity
            // before the viscous and slip forces. Eq. 9 is affine in v, so adding
            // dt/2 C(v^{n+1} - v*) gives the continuity rate of the velocity corrected by half
            // the viscous change, as in the explicit corrector (without it the implicit run of
            // a gate release lagged the explicit one by 11 % in kinetic energy at the same dt).
            let dv = &mut sv.v_new;
            dv.par_iter_mut()
                .zip(sv.v_iter.par_iter())
                .zip(sv.v_star.par_iter())
                .for_each(|((d, a), b)| *d = a - b);
            let dv = &sv.v_new;
            let ctx = force_context(s, dt);
            let (fluid, walls, fluid_fluid, fluid_wall) =
                (&s.fluid, &s.walls, &self.fluid_fluid, &self.fluid_wall);
            sv.drho_fix.clear();
            sv.drho_fix.par_extend(
                (0..n)
                    .into_par_iter()
                    .with_min_len(MIN_CHUNK)
                    .with_max_len(MAX_CHUNK)
                    .map(|i| continuity_change(&ctx, i, fluid, dv, walls, fluid_fluid, fluid_wall)),
            );
        }
        {
            let c = &sv.drho_fix;
            s.fluid
                .rho
                .par_iter_mut()
                .enumerate()
                .for_each(|(i, r)| *r += fix * dt * c[i]);
        }
        s.fluid.v.copy_from_slice(&sv.v_iter);
        let rh = &s.rheology;
        let sig = &self.sigma_n;
        let (gd, eta, tau) = (&sv.gamma_dot, &sv.eta, &sv.tau);
        s.fluid
            .state
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, st)| rh.advance(st, gd[i], sig[i], dt));
        self.derived.par_iter_mut().enumerate().for_each(|(i, d)| {
            d.gamma_dot = gd[i];
            d.viscosity = eta[i];
            d.tau = tau[i];
        });
        Ok(())
    }
}

impl<const D: usize> Simulation<D> {
    /// The viscous acceleration (m/s^2) of the implicit operator for the velocity field `v`
    /// at the current positions, with the viscosities of the rheology at `v`:
    /// `a_i = -(1/m_i) [sum_j k_ij (v_i - v_j) + sum_w k_iw B_iw (v_i - v_w)]` (the viscous
    /// solve's matrix minus the mass matrix, applied to `v`, without Murata's drag). For
    /// tests and diagnostics; allocates.
    pub fn implicit_viscous_acceleration(&mut self, v: &[Vector<D>]) -> Vec<Vector<D>> {
        let n = self.n_fluid();
        let mut sv = ImplicitSolver::<D>::new();
        self.pair_geometry(&mut sv);
        let s = &self.setup;
        let (mut gd, mut eta, mut tau) =
            (vec![0.0; n], vec![0.0; n], vec![Tensor::<D>::zeros(); n]);
        let ctx = force_context(s, 1.0);
        rheology_pass(
            &ctx,
            &s.fluid,
            v,
            &s.walls,
            &self.fluid_fluid,
            &self.fluid_wall,
            &self.sigma_n,
            &mut gd,
            &mut eta,
            &mut tau,
            None,
        );
        let zeros = vec![Vector::<D>::zeros(); n];
        let no_murata = vec![NO_WALL; n];
        let transpose =
            s.params.viscous_operator == crate::forces::ViscousOperator::LaplacianTranspose;
        let stored = StoredGradients {
            g_ff: &sv.g_ff,
            g_fw: &sv.g_fw,
            d_i: &sv.fw.d_i,
            vol: &sv.vol,
        };
        let inputs = AssembleInputs {
            fluid: &s.fluid,
            walls: &s.walls,
            conditions: &s.wall_conditions,
            fluid_fluid: &self.fluid_fluid,
            fluid_wall: &self.fluid_wall,
            ff: &sv.ff,
            fw: &sv.fw,
            eta: &eta,
            mean: s.params.viscosity_mean,
            murata: &no_murata,
            v_star: &zeros,
            dt: 1.0,
            dx: s.dx,
            transpose: transpose.then_some(stored),
        };
        assemble(&mut sv.sys, &inputs);
        let mut out = vec![Vector::<D>::zeros(); n];
        let mut op = ViscousMatrix {
            nl: &self.fluid_fluid,
            sys: &sv.sys,
            transpose: if transpose {
                Some((transpose_term(&inputs, &stored, &sv.sys), &mut sv.t_hat))
            } else {
                None
            },
        };
        cg::BlockOperator::prepare(&mut op, v);
        cg::BlockOperator::apply(&op, v, &mut out);
        // A v - M v - (known wall terms, here rhs with v* = 0) = K v; a = -K v / m.
        (0..n)
            .map(|i| -(out[i] - v[i] * s.fluid.mass[i] - sv.sys.rhs[i]) / s.fluid.mass[i])
            .collect()
    }
}

/// One Anderson(1) update of the Picard iteration: with `x = sv.v_iter` the last iterate and
/// `g = sv.v_new` the solve output for it, `f = g - x`; the next iterate is
/// `g - gamma (g - g_prev)` with `gamma = f . (f - f_prev) / |f - f_prev|^2` when a previous
/// pair exists (`have_prev`), else `g`. Leaves the next iterate in `sv.v_iter` and stores `f`
/// and `g` for the next pass. Deterministic (fixed-chunk dot products).
fn anderson_step<const D: usize>(sv: &mut ImplicitSolver<D>, have_prev: bool) {
    let n = sv.v_new.len();
    sv.f_cur.resize(n, Vector::<D>::zeros());
    sv.f_prev.resize(n, Vector::<D>::zeros());
    sv.g_prev.resize(n, Vector::<D>::zeros());
    sv.f_cur
        .par_iter_mut()
        .zip(sv.v_new.par_iter().zip(sv.v_iter.par_iter()))
        .for_each(|(f, (g, x))| *f = g - x);
    if have_prev {
        // f_prev <- f - f_prev
        sv.f_prev
            .par_iter_mut()
            .zip(sv.f_cur.par_iter())
            .for_each(|(fp, f)| *fp = f - *fp);
        let num = dot(&sv.f_cur, &sv.f_prev, &mut sv.partials);
        let den = dot(&sv.f_prev, &sv.f_prev, &mut sv.partials);
        let gamma = if den > 0.0 { num / den } else { 0.0 };
        let (g, gp) = (&sv.v_new, &sv.g_prev);
        sv.v_iter
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, x)| *x = g[i] - (g[i] - gp[i]) * gamma);
    } else {
        sv.v_iter.copy_from_slice(&sv.v_new);
    }
    std::mem::swap(&mut sv.f_prev, &mut sv.f_cur);
    sv.g_prev.copy_from_slice(&sv.v_new);
}

/// The force context of the implicit scheme's rheology passes: the Laplacian alone, viscosity
/// implicit, pressure explicit (the implicit pressure has its own pass).
pub(crate) fn force_context<const D: usize>(
    s: &crate::setup::Setup<D>,
    dt: f64,
) -> ForceContext<'_, D> {
    crate::solver::force_context(
        s,
        crate::forces::ViscousOperator::Laplacian,
        dt,
        false,
        true,
    )
}
