//! The implicit scheme (`[sph] scheme = "implicit"`, docs/equations.md "Implicit scheme"): the
//! viscous force of the rheology, the wall coupling and Murata's slip law (Eq. 20) are integrated
//! implicitly, so the time step no longer depends on the viscosity (the explicit limit
//! `dt <= 0.125 h^2 rho / eta_max` of validation.md section 1 is lifted). The pressure stays
//! weakly compressible (Eqs. 9-12 with the predictor-corrector of Eqs. 21-23), so the step is
//! still set by Eqs. 24-25 (sound speed and force).
//!
//! One step (Lie splitting):
//! 1. the explicit predictor-corrector of Eqs. 21-23
//!    ([`super::predictor_corrector::predict_evaluate_correct`]) with the viscous force and
//!    the slip traction left out (the viscosity's [`Treatment::Implicit`]): x^{n+1}, rho^{n+1}
//!    and the velocity `v*` (with `sph.implicit.pressure = "implicit"`, the pressure step of
//!    [`pressure`] instead);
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
mod viscous_step;

use super::predictor_corrector::predict_evaluate_correct;
use super::{Integrator, Treatment, Treatments};
use crate::base::dim::{Tensor, Vector};
use crate::base::kernel::{CubicSpline, Kernel};
use crate::base::parallel::MIN_CHUNK;
use crate::case::PressureScheme;
use crate::forces::{ForceContext, ViscousOperator};
use crate::particles::neighbours::{Domain, NeighbourList};
use crate::particles::Walls;
use crate::solver::step::Reorder;
use crate::solver::{Divergence, Simulation, SolverParams};
use cg::CgScratch;
use rayon::prelude::*;
use viscosity::ViscousSystem;
pub(crate) use viscous_step::FirstIterate;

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
        let eta2 = crate::base::kernel::pair_eta2(h);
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
    /// How the pressure is integrated (`sph.implicit.pressure`).
    pressure_scheme: PressureScheme,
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

impl<const D: usize> Integrator<D> for ImplicitSolver<D> {
    fn from_params(params: &SolverParams) -> Self {
        Self {
            pressure_scheme: params.implicit.pressure,
            ..Self::new()
        }
    }

    fn treatments(&self) -> Treatments {
        Treatments {
            viscosity: Treatment::Implicit,
            pressure: match self.pressure_scheme {
                PressureScheme::Explicit => Treatment::Explicit,
                PressureScheme::Implicit => Treatment::Implicit,
            },
        }
    }

    /// One step of the module docs: the explicit predictor-corrector without the viscous
    /// force (or the implicit pressure step), then the viscous step at `x^{n+1}`.
    fn step(&mut self, sim: &mut Simulation<D>, t_max_s: f64) -> Result<(), Divergence> {
        let t0 = sim.time_s;
        sim.begin_step(t0);
        let dt = sim.choose_step(t0, t_max_s)?;
        let failed = match self.pressure_scheme {
            PressureScheme::Explicit => {
                predict_evaluate_correct(sim, t0, dt);
                // Implicit viscosity (and Murata slip) over the whole step at x^{n+1}.
                sim.move_walls(t0 + dt);
                sim.rebuild_if_stale(Reorder::KeepOrder);
                self.viscous_step(sim, dt, 0.5, FirstIterate::VStar).err()
            }
            PressureScheme::Implicit => self.pressure_step(sim, t0, dt).err(),
        };
        sim.finish_step(t0, dt, failed)
    }

    fn solve_stats(&self) -> SolveStats {
        self.stats
    }

    fn pressure_solution(&self) -> Option<&[f64]> {
        (self.pressure_scheme == PressureScheme::Implicit && !self.pressure.p.is_empty())
            .then_some(&self.pressure.p[..])
    }
}

/// How the implicit scheme's rheology passes integrate the forces: the viscosity implicit,
/// the pressure explicit (the implicit pressure has its own pass).
const RHEOLOGY_PASS: Treatments = Treatments {
    viscosity: Treatment::Implicit,
    pressure: Treatment::Explicit,
};

/// The force context of the implicit scheme's rheology passes: the Laplacian alone, with
/// [`RHEOLOGY_PASS`].
pub(crate) fn force_context<const D: usize>(
    s: &crate::setup::Setup<D>,
    dt: f64,
) -> ForceContext<'_, D> {
    crate::solver::force_context(s, ViscousOperator::Laplacian, dt, RHEOLOGY_PASS)
}
