//! The viscous part of the implicit step (steps 2-5 of [`super`]'s docs): Murata's slip
//! impulse on `v*`, backward Euler on the viscous force with Picard passes on the viscosity
//! (Anderson-accelerated, block-Jacobi PCG with a coarse level), and the commit of the
//! velocity with the position, density and rheology-state corrections.

use super::cg::{self, dist2, dot, pcg, CgOutcome};
use super::viscosity::{
    assemble, rheology_pass, transpose_term, AssembleInputs, StoredGradients, ViscousMatrix,
    NO_WALL,
};
use super::{force_context, ImplicitSolver, SolveStats, COARSE_EDGE_OVER_H};
use crate::base::dim::{Tensor, Vector};
use crate::base::kernel::Kernel;
use crate::base::parallel::{IMPLICIT_MAX_CHUNK as MAX_CHUNK, MIN_CHUNK};
use crate::case::{ImplicitConfig, TransposeSolve};
use crate::forces::{continuity_change, ForceContext, ViscousOperator};
use crate::model::rheology::Rheology;
use crate::model::walls::slip::{murata_acceleration, NearestSlipWall};
use crate::model::walls::WallCondition;
use crate::solver::{Divergence, Simulation};
use rayon::prelude::*;

/// The first Picard iterate of the viscous solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum FirstIterate {
    /// The velocity `v*` after the explicit part of the step (and the slip impulse).
    VStar,
    /// The velocity `v^n` at the start of the step: after the implicit pressure `v*` carries
    /// the whole inviscid kick of the step (in creeping flow the viscous force takes it back),
    /// so `v^n` is the closer first iterate, for the shear rate of the first Picard pass and
    /// for CG.
    StepStart,
}

impl<const D: usize> ImplicitSolver<D> {
    /// Steps 2-5 of the module docs on the state after the explicit (or implicit-pressure)
    /// part of the step, with time step `dt`: the viscous solve on the current velocity `v*`.
    /// `fix` is the fraction of the step over which the positions and densities were
    /// integrated with `v*` and must be corrected for the viscous change (1/2 after the
    /// explicit trapezoidal part, `theta` after the implicit pressure's theta rule). On a
    /// failed solve the velocity is left as it was and the divergence (naming the solve, its
    /// residual and the iteration cap) returned.
    pub(crate) fn viscous_step(
        &mut self,
        sim: &mut Simulation<D>,
        dt: f64,
        fix: f64,
        first: FirstIterate,
    ) -> Result<(), Divergence> {
        self.pair_geometry(sim);
        self.slip_impulse(sim, dt);
        self.first_iterate(sim, first);
        self.refresh_coarse_level(sim);
        self.picard(sim, dt)?;
        self.commit_viscous(sim, dt, fix);
        Ok(())
    }

    /// Binds the solver's pair geometry to the neighbour lists (when they were rebuilt) and
    /// computes it at the current positions.
    fn pair_geometry(&mut self, sim: &Simulation<D>) {
        let sv = self;
        if sv.lists_seen != sim.rebuilds {
            sv.ff.bind(&sim.fluid_fluid);
            sv.fw.bind(&sim.fluid_wall);
            sv.lists_seen = sim.rebuilds;
        }
        let s = &sim.setup;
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

    /// Murata's slip yield stress as a stick/slip impulse on `v*` (into `v_star`), from the
    /// nearest Murata wall particle ([`NearestSlipWall`]); `murata` records that wall
    /// particle per fluid particle for the solve's drag.
    fn slip_impulse(&mut self, sim: &Simulation<D>, dt: f64) {
        let sv = self;
        let n = sim.n_fluid();
        let s = &sim.setup;
        // Murata's tau_sy: nearest Murata wall particle (the selection of forces::momentum)
        // and the stick/slip impulse on v*.
        sv.v_star.resize(n, Vector::<D>::zeros());
        sv.murata.resize(n, NO_WALL);
        {
            let (fluid_wall, fw) = (&sim.fluid_wall, &sv.fw);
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

    /// The first Picard iterate into `v_iter`, and the per-particle scratch sized.
    fn first_iterate(&mut self, sim: &Simulation<D>, first: FirstIterate) {
        let n = sim.n_fluid();
        self.v_iter.clear();
        if first == FirstIterate::StepStart && sim.start.v.len() == n {
            self.v_iter.extend_from_slice(&sim.start.v);
        } else {
            self.v_iter.extend_from_slice(&self.v_star);
        }
        self.v_new.resize(n, Vector::<D>::zeros());
        self.eta.resize(n, 0.0);
        self.gamma_dot.resize(n, 0.0);
        self.tau.resize(n, Tensor::<D>::zeros());
    }

    /// The two-level preconditioner's aggregates (implicit/coarse.rs, edge 3h), rebuilt with
    /// the neighbour lists from the positions they were built at (the Verlet reference, which
    /// checkpoints keep: a resumed run builds the same aggregates).
    fn refresh_coarse_level(&mut self, sim: &Simulation<D>) {
        if sim.setup.params.implicit.coarse_level && self.coarse_seen != sim.rebuilds {
            self.coarse.build(
                sim.list_reference().0,
                &sim.fluid_fluid,
                COARSE_EDGE_OVER_H * sim.setup.kernel.smoothing_length(),
            );
            self.coarse_seen = sim.rebuilds;
        }
    }

    /// The rheology at the current iterate `v_iter`: shear rates, viscosities and stresses.
    fn rheology_at_iterate(&mut self, sim: &Simulation<D>, ctx: &ForceContext<'_, D>) {
        let s = &sim.setup;
        rheology_pass(
            ctx,
            &s.fluid,
            &self.v_iter,
            &s.walls,
            &sim.fluid_fluid,
            &sim.fluid_wall,
            &sim.sigma_n,
            &mut self.gamma_dot,
            &mut self.eta,
            &mut self.tau,
            Some(StoredGradients {
                g_ff: &self.g_ff,
                g_fw: &self.g_fw,
                d_i: &self.fw.d_i,
                vol: &self.vol,
            }),
        );
    }

    /// Backward Euler on the viscous force with Picard passes on the viscosity: the rheology
    /// at the iterate, a linear solve, the Picard change, an Anderson step; the iterate of the
    /// last pass is left in `v_iter` with its rheology, the statistics in `stats`.
    fn picard(&mut self, sim: &Simulation<D>, dt: f64) -> Result<(), Divergence> {
        let s = &sim.setup;
        let cfg = &s.params.implicit;
        let mut stats = SolveStats {
            pressure_iterations: self.stats.pressure_iterations,
            pressure_residual: self.stats.pressure_residual,
            ..Default::default()
        };
        let ctx = force_context(s, dt);
        // A Newtonian viscosity does not depend on the velocity: one solve is exact.
        let newtonian = matches!(s.rheology, Rheology::Newtonian(_));
        let tolerance = cg_tolerance(cfg, newtonian);
        // The Laplacian and the transposed-gradient term together are positive definite for
        // smooth fields (viscosity.rs, TransposeTerm), not always: where a particle's
        // neighbourhood is thin (one lifted by the L-flow's gate at dx 1.6 mm) the pairwise
        // Laplacian no longer bounds the transposed term's negative part, CG meets p.Ap <= 0
        // and stops. Then the step's remaining passes take the transposed term of the last
        // Picard iterate to the right-hand side (the Laplacian part stays implicit and is
        // positive definite); the Picard iteration converges it with the viscosity, to the same
        // fixed point (docs/equations.md section 12, "Fallback").
        let mut lagged = cfg.transpose_term == TransposeSolve::Lagged;
        let mut pass = 0usize;
        let mut have_prev = false;
        loop {
            self.rheology_at_iterate(sim, &ctx);
            // (Lagged, the transposed term needs the passes even then.)
            if pass >= cfg.picard_iterations || (newtonian && pass == 1 && !lagged) {
                break;
            }
            let out = self.linear_solve(sim, dt, pass, tolerance, &mut lagged, &mut stats);
            stats.viscosity_iterations += out.iterations as u64;
            stats.viscosity_residual = out.residual;
            stats.picard_passes += 1;
            if !out.converged {
                self.stats = stats;
                return Err(viscosity_divergence(sim, &out, cfg, tolerance));
            }
            // Picard change |v_new - v_iter| / |v_new|.
            let diff = dist2(&self.v_new, &self.v_iter, &mut self.partials).sqrt();
            let norm = dot(&self.v_new, &self.v_new, &mut self.partials).sqrt();
            pass += 1;
            let converged = diff <= cfg.picard_tolerance * norm;
            if !converged && pass < cfg.picard_iterations && cfg.picard_acceleration {
                // Anderson acceleration of depth 1 (docs/equations.md section 12): the next
                // iterate mixes the last two solve outputs g_k, g_{k-1} with the weight that
                // minimises the linearised residual |f_k - gamma (f_k - f_{k-1})|,
                // f = g - x (Walker & Ni 2011).
                anderson_step(self, have_prev);
                have_prev = true;
            } else {
                std::mem::swap(&mut self.v_iter, &mut self.v_new);
            }
            if converged {
                // Converged: one more rheology pass gives gamma_dot and eta of this velocity.
                self.rheology_at_iterate(sim, &ctx);
                break;
            }
        }
        self.stats = stats;
        Ok(())
    }

    /// The linear solve of one Picard pass (`pass`, from 0) into `v_new`, from `v_iter`: the
    /// system assembled with the pass's viscosities, the coarse matrix factored at the first
    /// pass, the coupled operator solved by PCG; where that fails with the transposed term
    /// on, the fallback with the term lagged (`lagged` then stays set for the step).
    fn linear_solve(
        &mut self,
        sim: &Simulation<D>,
        dt: f64,
        pass: usize,
        tolerance: f64,
        lagged: &mut bool,
        stats: &mut SolveStats,
    ) -> CgOutcome {
        let s = &sim.setup;
        let cfg = &s.params.implicit;
        let use_coarse = cfg.coarse_level;
        let transpose = s.params.viscous_operator == ViscousOperator::LaplacianTranspose;
        let sv = self;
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
            fluid_fluid: &sim.fluid_fluid,
            fluid_wall: &sim.fluid_wall,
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
        let coupled = (!*lagged).then(|| {
            let mut op = ViscousMatrix {
                nl: &sim.fluid_fluid,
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
                tolerance,
                cfg.max_iterations,
                &mut sv.cg,
                use_coarse.then_some(&mut sv.coarse),
            )
        });
        match coupled {
            Some(o) if o.converged || !transpose => o,
            // (`lagged` is only ever set with the transposed term: here it is on.)
            failed => {
                // The fallback: rhs - T(v_iter), the Laplacian operator alone.
                if let Some(o) = failed {
                    stats.viscosity_iterations += o.iterations as u64;
                }
                *lagged = true;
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
                    nl: &sim.fluid_fluid,
                    sys: &sv.sys,
                    transpose: None,
                };
                pcg(
                    &mut op,
                    &sv.rhs_lagged,
                    &mut sv.v_new,
                    tolerance,
                    cfg.max_iterations,
                    &mut sv.cg,
                    use_coarse.then_some(&mut sv.coarse),
                )
            }
        }
    }

    /// Commits the viscous solve `v_iter`: the positions and densities corrected for the
    /// viscous change over the fraction `fix` of the step, the velocity, the rheology state
    /// (Eq. 26) and the derived fields of the outputs.
    fn commit_viscous(&mut self, sim: &mut Simulation<D>, dt: f64, fix: f64) {
        let sv = self;
        let n = sim.n_fluid();
        // Commit: velocity, rheology state (Eq. 26) and the derived fields of the outputs.
        let s = &mut sim.setup;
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
                (&s.fluid, &s.walls, &sim.fluid_fluid, &sim.fluid_wall);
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
        let sig = &sim.sigma_n;
        let (gd, eta, tau) = (&sv.gamma_dot, &sv.eta, &sv.tau);
        s.fluid
            .state
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, st)| rh.advance(st, gd[i], sig[i], dt));
        sim.derived.par_iter_mut().enumerate().for_each(|(i, d)| {
            d.gamma_dot = gd[i];
            d.viscosity = eta[i];
            d.tau = tau[i];
        });
    }
}

/// The CG tolerance of the viscous solves. Picard passes stop at a velocity change of
/// `picard_tolerance`: a linear solve ten times tighter than that is as accurate as the
/// iteration can use (an exact one halves nothing but the speed: docs/equations.md section
/// 12). One pass (a Newtonian viscosity, or `picard_iterations = 1`) solves to
/// `viscosity_tolerance`.
fn cg_tolerance(cfg: &ImplicitConfig, newtonian: bool) -> f64 {
    if newtonian || cfg.picard_iterations == 1 {
        cfg.viscosity_tolerance
    } else {
        cfg.viscosity_tolerance.max(0.1 * cfg.picard_tolerance)
    }
}

/// The divergence of a viscous solve that did not converge, naming its residual, its
/// iterations and the keys that set the cap and the tolerance.
fn viscosity_divergence<const D: usize>(
    sim: &Simulation<D>,
    out: &CgOutcome,
    cfg: &ImplicitConfig,
    tolerance: f64,
) -> Divergence {
    Divergence {
        what: format!(
            "viscosity solve did not converge: relative residual {:.3e} after {} iterations (cap sph.implicit.max_iterations = {}, tolerance {:.1e}: sph.implicit.viscosity_tolerance, or 0.1 sph.implicit.picard_tolerance when Picard passes iterate and that is larger)",
            out.residual, out.iterations, cfg.max_iterations, tolerance
        ),
        particle: None,
        position: None,
        time_s: sim.time_s,
        step: sim.step,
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
        sv.pair_geometry(self);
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

