//! The solver's parameters, resolved from the case by setup ([`crate::setup::Setup::params`]):
//! the solver reads these, never the case file's structs.

use crate::case::{Case, ImplicitConfig, Scheme};
use crate::forces::{ViscosityMean, ViscousOperator};
use crate::model::rheology::SigmaNMode;

/// Health-check bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HealthBounds {
    /// Allowed density ratio rho/rho0 band.
    pub density_ratio: (f64, f64),
    /// Smallest acceptable time step (s).
    pub dt_floor_s: f64,
    /// Take particles that leave the domain out of the run instead of stopping it.
    pub remove_leaving: bool,
    /// With `remove_leaving`: the largest share of the initial mass that may leave.
    pub removed_mass_fraction_max: f64,
}

impl Default for HealthBounds {
    fn default() -> Self {
        Self {
            density_ratio: (0.5, 1.5),
            dt_floor_s: 1e-12,
            remove_leaving: false,
            removed_mass_fraction_max: 0.05,
        }
    }
}

/// The numerical parameters of a run (the `[sph]` keys, docs/case-format.md).
#[derive(Clone, Debug, PartialEq)]
pub struct SolverParams {
    /// Time integration (`sph.scheme`).
    pub scheme: Scheme,
    /// The implicit scheme's settings (`[sph.implicit]`).
    pub implicit: ImplicitConfig,
    /// Monaghan artificial viscosity alpha (Eq. 12).
    pub alpha: f64,
    /// Courant factor of the time step (Eqs. 24-25).
    pub cfl: f64,
    /// Factor of the viscous step limit.
    pub viscous_dt_factor: f64,
    /// Free-surface correction of the shear rate.
    pub shear_rate_correction: bool,
    /// Density diffusion coefficient (delta-SPH; 0: off).
    pub density_diffusion: f64,
    /// Particle shifting coefficient (0: off).
    pub shifting: f64,
    /// Largest time step (s), if capped.
    pub max_dt_s: Option<f64>,
    /// XSPH epsilon.
    pub xsph_epsilon: f64,
    /// Verlet skin of the neighbour lists over h.
    pub skin_over_h: f64,
    /// The viscous operator.
    pub viscous_operator: ViscousOperator,
    /// Pair viscosity of the Laplacian.
    pub viscosity_mean: ViscosityMean,
    /// The reading of sigma_n.
    pub sigma_n: SigmaNMode,
    /// The experimental wall-pressure projection.
    pub wall_pressure_projection: bool,
    /// The wall particles' pressure in Eq. 10.
    pub wall_pressure: crate::forces::WallPressure,
    /// When a run counts as diverged (`[health]`).
    pub health: HealthBounds,
    /// `sph.tension = "clip-surface"`: `p >= 0` at the free-surface particles.
    pub surface_clip: bool,
}

impl SolverParams {
    /// The parameters of a case (already validated by setup).
    pub fn from_case(case: &Case) -> Self {
        let s = &case.sph;
        Self {
            scheme: s.scheme,
            implicit: s.implicit.clone(),
            alpha: s.alpha,
            cfl: s.cfl,
            viscous_dt_factor: s.viscous_dt_factor,
            shear_rate_correction: s.shear_rate_correction,
            density_diffusion: s.density_diffusion,
            shifting: s.shifting,
            max_dt_s: s.max_dt_s,
            xsph_epsilon: s.xsph_epsilon,
            skin_over_h: s.skin_over_h,
            viscous_operator: s.viscous_operator,
            viscosity_mean: s.viscosity_mean,
            sigma_n: s.sigma_n,
            wall_pressure_projection: s.wall_pressure_projection,
            wall_pressure: s.wall_pressure,
            health: HealthBounds {
                density_ratio: (case.health.density_ratio_min, case.health.density_ratio_max),
                dt_floor_s: case.health.dt_floor_s,
                remove_leaving: case.health.leaving_domain == crate::case::LeavingDomain::Remove,
                removed_mass_fraction_max: case.health.removed_mass_fraction_max,
            },
            surface_clip: s.tension == crate::case::Tension::ClipSurface,
        }
    }
}
