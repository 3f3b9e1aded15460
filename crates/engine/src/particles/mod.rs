//! Particle storage, structure of arrays: one `Vec` per field, indexed by particle.
//!
//! Fluid particles are reordered by neighbour-search cell from time to time for memory
//! locality; `id` keeps each particle's original index so outputs can follow it.

use crate::base::dim::{Tensor, Vector};
use crate::model::rheology::MaterialState;

/// The fluid (material) particles.
#[derive(Clone, Debug, Default)]
pub struct Fluid<const D: usize> {
    /// Original index of each particle (stable across reorderings).
    pub id: Vec<u32>,
    /// Position (m).
    pub x: Vec<Vector<D>>,
    /// Velocity (m/s).
    pub v: Vec<Vector<D>>,
    /// Density (kg/m^3).
    pub rho: Vec<f64>,
    /// Mass (kg), constant.
    pub mass: Vec<f64>,
    /// Rheological state (VGM contact angle, failure flags).
    pub state: Vec<MaterialState>,
}

impl<const D: usize> Fluid<D> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Reorders every field by `order` (new position k holds old particle `order[k]`; an
    /// `order` shorter than the fluid drops the particles it leaves out).
    pub fn permute(&mut self, order: &[u32]) {
        reorder(&mut self.id, order);
        reorder(&mut self.x, order);
        reorder(&mut self.v, order);
        reorder(&mut self.rho, order);
        reorder(&mut self.mass, order);
        reorder(&mut self.state, order);
    }
}

/// `v` reordered by `order`: new position k holds old element `order[k]` (the per-particle
/// arrays kept beside [`Fluid`] follow its [`Fluid::permute`] with this).
pub fn reorder<T: Clone>(v: &mut Vec<T>, order: &[u32]) {
    let new: Vec<T> = order.iter().map(|&o| v[o as usize].clone()).collect();
    *v = new;
}

/// Boundary (wall) particles: fixed or moving with a prescribed motion.
#[derive(Clone, Debug, Default)]
pub struct Walls<const D: usize> {
    /// Position (m).
    pub x: Vec<Vector<D>>,
    /// Initial position (m), for prescribed motion.
    pub x0: Vec<Vector<D>>,
    /// Velocity (m/s).
    pub v: Vec<Vector<D>>,
    /// Acceleration of the prescribed motion (m/s^2), for the wall pressure (Adami et al.
    /// 2012, Eq. 27); zero for fixed walls and constant velocity. Set by setup and by the
    /// solver's wall placement; a missing entry reads as zero.
    pub a: Vec<Vector<D>>,
    /// Unit normal of the wall surface, pointing into the fluid.
    pub normal: Vec<Vector<D>>,
    /// Distance of the particle behind the wall surface (m), >= 0.
    pub depth: Vec<f64>,
    /// Index of the wall (case `[[walls]]` entry) the particle belongs to.
    pub wall: Vec<u16>,
}

impl<const D: usize> Walls<D> {
    /// Number of wall particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when there are no wall particles.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}

/// Per-particle quantities from the first pass of a force evaluation (strain rate, stress,
/// rheology), read by the second pass at neighbours; kept together for locality.
#[derive(Clone, Copy, Debug)]
pub struct Derived<const D: usize> {
    /// Pressure (Pa), Eq. 11.
    pub p: f64,
    /// Local sound speed (m/s).
    pub c: f64,
    /// Deviatoric (extra) stress tau (Pa), Eq. 3.
    pub tau: Tensor<D>,
    /// Strain-rate invariant gamma_dot (1/s), Eq. 14.
    pub gamma_dot: f64,
    /// Apparent viscosity (Pa s).
    pub viscosity: f64,
    /// Density rate drho/dt (kg/m^3/s), Eq. 9.
    pub drho: f64,
    /// The density-diffusion part of `drho` (kg/m^3/s).
    pub drho_diffusion: f64,
    /// The largest |h v_ij . r_ij / r_ij^2| over the neighbours (m/s), Eq. 25.
    pub mu_max: f64,
    /// p / rho^2 (m^2/s^2/(kg/m^3)... i.e. Pa m^6/kg^2), precomputed for the momentum pass.
    pub p_over_rho2: f64,
    /// 1 / rho (m^3/kg).
    pub inv_rho: f64,
    /// The transposed-gradient stress `eta (L^T - (2/D) tr(L) I)` (Pa) of the
    /// `laplacian-transpose` viscous operator (`forces::transpose_stress`); zero otherwise.
    pub t_hat: Tensor<D>,
}

impl<const D: usize> Default for Derived<D> {
    fn default() -> Self {
        Self {
            p: 0.0,
            c: 0.0,
            tau: Tensor::<D>::zeros(),
            gamma_dot: 0.0,
            viscosity: 0.0,
            drho: 0.0,
            drho_diffusion: 0.0,
            mu_max: 0.0,
            p_over_rho2: 0.0,
            inv_rho: 0.0,
            t_hat: Tensor::<D>::zeros(),
        }
    }
}

pub mod neighbours;
