//! One force evaluation of weakly compressible SPH, in the order of the paper:
//!
//! 1. equation of state, Eq. 11: `p_i = B[(rho_i/rho0)^7 - 1]`;
//! 2. [`strain_and_stress`]: velocity gradient `L_i = sum_j V_j (v_j - v_i) (x) grad_i W_ij`
//!    (fluid and wall neighbours, walls with their ghost velocity), strain rate `D = sym(L)`,
//!    the invariant `gamma_dot` of Eq. 14 (of the deviatoric part), the apparent viscosity from
//!    the rheology and the extra stress `tau = 2 eta_app dev(D)`; the continuity equation Eq. 9,
//!    `drho_i/dt = sum_j m_j v_ij . grad_i W_ij` over fluid neighbours plus the wall particles
//!    (mirror mass, normal relative velocity only);
//! 3. [`wall_pressure`]: the wall particles' pressure (Adami et al. 2012);
//! 4. [`momentum`]: Eq. 10 on the total stress `P = -p I + tau` (Eq. 3), the viscous part by the
//!    selected [`ViscousOperator`], Monaghan's artificial viscosity `Pi_ij` (Eq. 12) added to the
//!    pressure term, gravity, the wall particles' pressure and viscous coupling (ghost
//!    velocities), Monaghan's repulsive force along the wall normal (Section 2.6) and Murata's
//!    slip traction (Eq. 20) on walls that use it.
//!
//! Both passes are gather loops over each particle's neighbour list (no atomics), parallel with
//! rayon, so the result does not depend on the thread count.

use crate::base::dim::Vector;
use crate::base::kernel::CubicSpline;
use crate::base::parallel::{FORCE_MAX_CHUNK as MAX_CHUNK, MIN_CHUNK};
use crate::model::eos::Tait;
use crate::model::rheology::Rheology;
use crate::model::walls::repulsive::Repulsive;
use crate::model::walls::WallCondition;
use crate::particles::neighbours::Domain;
use crate::particles::Fluid;
use rayon::prelude::*;

/// Everything a force evaluation needs besides the particles.
pub struct ForceContext<'a, const D: usize> {
    /// The kernel.
    pub kernel: &'a CubicSpline<D>,
    /// The equation of state.
    pub eos: &'a Tait,
    /// The material.
    pub rheology: &'a Rheology,
    /// The box.
    pub domain: &'a Domain<D>,
    /// Gravity / body force (m/s^2).
    pub gravity: Vector<D>,
    /// Artificial viscosity alpha (Eq. 12).
    pub alpha: f64,
    /// XSPH epsilon (0: off).
    pub xsph_epsilon: f64,
    /// Repulsive force law.
    pub repulsive: Repulsive,
    /// Condition of each wall (indexed by `Walls::wall`).
    pub wall_conditions: &'a [WallCondition],
    /// Particle spacing dx (m).
    pub dx: f64,
    /// How the viscous force is discretised.
    pub viscous: ViscousOperator,
    /// Current time step (s), for Murata's stick constraint.
    pub dt_s: f64,
    /// Whether the momentum pass includes the viscous force and Murata's slip traction
    /// (false: the implicit scheme applies them in its own solve, `crates/engine/src/solver/implicit/`).
    pub viscous_explicit: bool,
    /// Whether the pressure force is part of the momentum pass (false with the implicit
    /// pressure, which applies it in its own solve; the artificial viscosity of Eq. 12 stays).
    pub pressure_explicit: bool,
    /// The wall pressure force along the wall normal and gravity only
    /// (`sph.wall_pressure_projection`, [`wall_pressure_direction`]).
    pub wall_projection: bool,
    /// Which pressure the wall particles carry in Eq. 10 (`sph.wall_pressure`).
    pub wall_pressure: WallPressure,
    /// Kernel-gradient correction of the velocity gradient that gives the shear rate
    /// (`sph.shear_rate_correction`, [`corrected_gradient`]).
    pub gradient_correction: bool,
    /// Coefficient delta of the density diffusion term (`sph.density_diffusion`, 0: off).
    pub density_diffusion: f64,
    /// Pair viscosity of the Laplacian (`sph.viscosity_mean`).
    pub viscosity_mean: ViscosityMean,
    /// Artificial pressure against the compressive lattice instability
    /// (`sph.artificial_pressure`), with the explicit pressure only.
    pub artificial_pressure: crate::forces::artificial_pressure::ArtificialPressure,
    /// The free-surface particles whose pressure Eq. 11 bounds by 0 (`sph.tension =
    /// "clip-surface"`, [`free_surface::pressure`]); empty: none.
    pub surface: &'a [bool],
}

/// What pass 1 reads at a fluid neighbour `j`, gathered into one record per particle before
/// the pass (one read per pair instead of four arrays).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrainNeighbour<const D: usize> {
    /// Position (m).
    pub x: Vector<D>,
    /// Velocity (m/s).
    pub v: Vector<D>,
    /// Mass (kg).
    pub mass: f64,
    /// Volume m/rho (m^D).
    pub volume: f64,
}

impl<const D: usize> Default for StrainNeighbour<D> {
    fn default() -> Self {
        Self {
            x: Vector::<D>::zeros(),
            v: Vector::<D>::zeros(),
            mass: 0.0,
            volume: 0.0,
        }
    }
}

/// What pass 2 reads at a fluid neighbour `j`, written by pass 1 into one record per particle
/// (64 bytes in 2D: one cache line, where the arrays and [`Derived`] would cost five reads).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MomentumNeighbour<const D: usize> {
    /// Position (m).
    pub x: Vector<D>,
    /// Velocity (m/s).
    pub v: Vector<D>,
    /// Mass (kg).
    pub mass: f64,
    /// Density (kg/m^3).
    pub rho: f64,
    /// p / rho^2 (Pa m^6/kg^2).
    pub p_over_rho2: f64,
    /// Local sound speed (m/s).
    pub c: f64,
    /// 1 / rho (m^3/kg).
    pub inv_rho: f64,
    /// Apparent viscosity (Pa s).
    pub viscosity: f64,
}

impl<const D: usize> Default for MomentumNeighbour<D> {
    fn default() -> Self {
        Self {
            x: Vector::<D>::zeros(),
            v: Vector::<D>::zeros(),
            mass: 0.0,
            rho: 0.0,
            p_over_rho2: 0.0,
            c: 0.0,
            inv_rho: 0.0,
            viscosity: 0.0,
        }
    }
}

/// Kernel terms of one fluid-fluid pair, computed in pass 1 and reused by pass 2 (the
/// positions do not change in between), stored parallel to the neighbour lists. Both are 0
/// for a listed pair beyond the support radius (the Verlet skin), so pass 2 needs no test.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairTerms {
    /// `(dW/dr)/r` (1/m^(D+2)): `grad_i W_ij = r_ij * grad_factor`.
    pub grad_factor: f64,
    /// `1/(r^2 + 0.01 h^2)` (1/m^2), the regularised inverse squared distance of Eqs. 12 and 25.
    pub inv_r2_eta2: f64,
}

/// Scratch of a force evaluation besides [`Derived`]: kept between evaluations so that none
/// allocates (the pair array grows with the neighbour lists only).
#[derive(Clone, Debug, Default)]
pub struct ForceScratch<const D: usize> {
    /// What pass 1 reads at the neighbours.
    pub strain: Vec<StrainNeighbour<D>>,
    /// What pass 2 reads at the neighbours.
    pub momentum: Vec<MomentumNeighbour<D>>,
    /// Per fluid-fluid pair, parallel to the fluid-fluid lists.
    pub pair: Vec<PairTerms>,
}

impl<const D: usize> ForceScratch<D> {
    /// Sizes the arrays for `n` fluid particles and `pairs` listed fluid-fluid pairs.
    pub fn resize(&mut self, n: usize, pairs: usize) {
        self.strain.resize(n, StrainNeighbour::default());
        self.momentum.resize(n, MomentumNeighbour::default());
        self.pair.resize(pairs, PairTerms::default());
    }
}

/// Gathers what pass 1 reads at the neighbours: position, velocity, mass and the volume
/// `V_i = m_i / rho_i` of every fluid particle.
pub fn gather_strain_neighbours<const D: usize>(fluid: &Fluid<D>, out: &mut [StrainNeighbour<D>]) {
    out.par_iter_mut()
        .with_min_len(MIN_CHUNK)
        .with_max_len(MAX_CHUNK)
        .enumerate()
        .for_each(|(i, o)| {
            *o = StrainNeighbour {
                x: fluid.x[i],
                v: fluid.v[i],
                mass: fluid.mass[i],
                volume: fluid.mass[i] / fluid.rho[i],
            }
        });
}

pub mod artificial_pressure;
pub mod continuity;
pub mod free_surface;
pub mod momentum;
pub mod shifting;
pub mod sigma_n;
pub mod strain_rate;
pub mod viscous;
pub mod wall_pressure;

pub use continuity::continuity_change;
pub use momentum::momentum;
pub use strain_rate::{
    corrected_gradient, strain_and_stress, velocity_gradient, GRADIENT_CORRECTION_MIN_DET,
};
pub use viscous::{
    laplacian_weight, transpose_stress, wall_laplacian_weight, ViscosityMean, ViscousOperator,
};
pub use wall_pressure::{
    mirror_pressure, split_gradient, wall_pressure, wall_pressure_direction, WallPressure,
};
