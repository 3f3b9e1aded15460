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

use crate::dim::{deviator, shear_rate_invariant, sym, Tensor, Vector};
use crate::eos::Tait;
use crate::kernel::{CubicSpline, Kernel};
use crate::neighbours::{Domain, NeighbourList};
use crate::particles::{Derived, Fluid, Walls};
use crate::rheology::Rheology;
use crate::walls::repulsive::Repulsive;
use crate::walls::slip::murata_acceleration;
use crate::walls::WallCondition;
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
    /// (false: the implicit scheme applies them in its own solve, `src/implicit/`).
    pub viscous_explicit: bool,
    /// Whether the pressure force is part of the momentum pass (false with the implicit
    /// pressure, which applies it in its own solve; the artificial viscosity of Eq. 12 stays).
    pub pressure_explicit: bool,
    /// The wall pressure force along the wall normal and gravity only
    /// (`sph.wall_pressure_projection`, [`wall_pressure_direction`]).
    pub wall_projection: bool,
    /// Kernel-gradient correction of the velocity gradient that gives the shear rate
    /// (`sph.shear_rate_correction`, [`corrected_gradient`]).
    pub gradient_correction: bool,
    /// Coefficient delta of the density diffusion term (`sph.density_diffusion`, 0: off).
    pub density_diffusion: f64,
    /// Pair viscosity of the Laplacian (`sph.viscosity_mean`).
    pub viscosity_mean: ViscosityMean,
    /// Artificial pressure against the compressive lattice instability
    /// (`sph.artificial_pressure`), with the explicit pressure only.
    pub artificial_pressure: crate::artificial_pressure::ArtificialPressure,
}

const MIN_CHUNK: usize = 64;
/// Largest run of particles one rayon job takes in the per-particle force passes. Rayon's
/// adaptive splitting leaves a few large pieces per thread, and where the work per particle
/// varies (a free surface, wall neighbours, a splash) one thread then waits for the other's
/// last piece: the momentum pass of the 20k dam break ran 1.75x faster on 2 threads than on 1,
/// and 1.89-1.99x with pieces of at most 512 particles (docs: README "Performance").
pub(crate) const MAX_CHUNK: usize = 512;
/// The same for the cheap streaming passes (predictor, corrector, limits, checks).
pub(crate) const STREAM_CHUNK: usize = 2048;

/// The discretisation of the viscous force `div(tau)` in Eq. 10.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ViscousOperator {
    /// Pairwise Laplacian with the particles' apparent viscosities (Morris et al. 1997 for
    /// Newtonian fluids; Shao & Lo 2003 and Zhu et al. 2010, refs. [18] and [30] of the paper,
    /// for non-Newtonian ones): `sum_j m_j (eta_i + eta_j)/(rho_i rho_j) (r.grad W)/(r^2 + 0.01 h^2) v_ij`.
    /// No zero-energy modes, but at a free surface its traction lacks `eta (grad v)^T . n`:
    /// a stretching sheet resists half as much as it should.
    Laplacian,
    /// The stress route of Eq. 10 (Bui et al. 2008): `sum_j m_j (tau_i/rho_i^2 + tau_j/rho_j^2) . grad W`.
    /// Two nested first derivatives: a zig-zag velocity mode has zero strain rate and is not
    /// damped, so in start-up Poiseuille flow the profile decouples row by row.
    Stress,
    /// The Laplacian plus the divergence of the transposed-gradient stress
    /// `T = eta (L^T - (2/D) tr(L) I)` ([`transpose_stress`]), so that the two together
    /// discretise `div(2 eta dev D)` and not `div(eta grad v)` alone:
    /// `a_i += 1/rho_i [sum_j V_j (T_i + T_j) . grad_i W_ij + sum_w V_w B_iw T_i . grad_i W_iw]`
    /// (`B_iw` the wall's ghost-velocity map). Inside the fluid with a uniform viscosity the
    /// extra term vanishes (it is `(1 - 2/D) eta grad(div v)`); at a free surface it supplies
    /// the part `eta (grad v)^T . n` of the viscous traction that the Laplacian lacks, which
    /// halves the resistance of a sheet to stretching (docs/equations.md, "Viscous
    /// operator"). Zig-zag modes have `L = 0` and are damped by the Laplacian part. It is the
    /// gradient of the energy `1/2 sum_i V_i eta_i [tr(L_i L_i) - (2/D) tr(L_i)^2]`, so the
    /// implicit operator stays symmetric. The default.
    #[default]
    LaplacianTranspose,
}

/// How the Laplacian's pair viscosity is formed from the apparent viscosities of the two
/// particles (`sph.viscosity_mean`; docs/equations.md "Pair viscosity"). The SPH Laplacian's
/// pair term is a flux between the two particles. Across a yield surface, where the
/// regularised viscosity jumps 100-10 000 times within a particle or two, the arithmetic mean
/// lets the plug's viscosity carry stress into the sheared layer, and a sheared zone a few
/// particles thick locks (`cases/bingham_film_2d.toml`: -43 % surface speed at dx 2.5 mm,
/// -96 % near the Bingham limit); the harmonic mean, the flux-consistent mean of two
/// resistances in series (Hu & Adams 2006 for multiphase SPH), follows the weaker side (-1.6 %),
/// but over a well-resolved sheared zone (10 particles, Bingham Poiseuille) it is as far above
/// the solution (+4.6 %) as the arithmetic mean is below it (-4.2 %).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ViscosityMean {
    /// `(eta_i + eta_j) / 2` (Morris et al. 1997; Shao & Lo 2003).
    #[default]
    Arithmetic,
    /// `2 eta_i eta_j / (eta_i + eta_j)`; the transposed-gradient term then takes the smallest
    /// viscosity of each particle's neighbourhood ([`ViscosityMean::transpose_viscosity`]).
    Harmonic,
    /// `sqrt(eta_i eta_j)`; the transposed-gradient term as for the harmonic mean.
    Geometric,
}

impl ViscosityMean {
    /// Twice the pair viscosity (Pa s): `eta_i + eta_j`, `4 eta_i eta_j / (eta_i + eta_j)` (0
    /// when both are 0) or `2 sqrt(eta_i eta_j)`. All `2 eta` for equal viscosities.
    #[inline]
    pub fn pair_sum(self, eta_i: f64, eta_j: f64) -> f64 {
        match self {
            Self::Arithmetic => eta_i + eta_j,
            Self::Harmonic => {
                let s = eta_i + eta_j;
                if s > 0.0 {
                    4.0 * eta_i * eta_j / s
                } else {
                    0.0
                }
            }
            Self::Geometric => 2.0 * (eta_i * eta_j).sqrt(),
        }
    }

    /// The viscosity of particle `i`'s transposed-gradient stress (Pa s) from its own `eta_i`
    /// and its fluid neighbours' inside the support: `eta_i` with the arithmetic mean; with the
    /// harmonic or geometric mean the smallest of them, so that no particle's transposed stress exceeds what
    /// its weakest pair carries (a plug particle beside a sheared one would otherwise push its
    /// plateau viscosity through the term, and the implicit operator loses its positivity).
    #[inline]
    pub fn transpose_viscosity(self, eta_i: f64, neighbours: impl Iterator<Item = f64>) -> f64 {
        match self {
            Self::Arithmetic => eta_i,
            Self::Harmonic | Self::Geometric => neighbours.fold(eta_i, f64::min),
        }
    }
}

/// The transposed-gradient stress `eta (L^T - (2/D) tr(L) I)` (Pa) of
/// [`ViscousOperator::LaplacianTranspose`]: with the Laplacian's `eta L` it makes up the
/// deviatoric stress `2 eta dev(sym L)` of Eq. 3 for `L` the velocity gradient.
#[inline]
pub fn transpose_stress<const D: usize>(eta: f64, l: &Tensor<D>) -> Tensor<D> {
    (l.transpose() - Tensor::<D>::identity() * (2.0 / D as f64 * l.trace())) * eta
}

/// The pairwise Laplacian weight of the Morris viscous term between fluid particles,
/// `eta_sum / (rho_i rho_j) (r_ij . grad_i W_ij) / (r_ij^2 + 0.01 h^2)` with `eta_sum` twice
/// the pair viscosity ([`ViscosityMean::pair_sum`]; `eta_i + eta_j` in Morris et al. 1997)
/// (1/(kg/m^3) * Pa s / m^2 ...: times `m_j v_ij` it is an acceleration). Negative (the kernel
/// decreases), so `a_i += m_j k v_ij` damps relative motion. Shared by the explicit and
/// implicit schemes.
#[inline]
pub fn laplacian_weight(
    eta_sum: f64,
    inv_rho_i: f64,
    inv_rho_j: f64,
    r_dot_gw: f64,
    inv_r2eta: f64,
) -> f64 {
    eta_sum * inv_rho_i * inv_rho_j * r_dot_gw * inv_r2eta
}

/// The Laplacian weight against a wall particle (its ghost velocity carries the fluid
/// particle's own viscosity): `2 eta_i / rho_i (r . grad W) / (r^2 + 0.01 h^2)`; times
/// `V_w (v_i - v_ghost)` it is an acceleration.
#[inline]
pub fn wall_laplacian_weight(eta_i: f64, rho_i: f64, r_dot_gw: f64, r2_plus_eta2: f64) -> f64 {
    2.0 * eta_i / rho_i * r_dot_gw / r2_plus_eta2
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

/// Pass 1: pressure, strain rate, rheology, extra stress and continuity. `sigma_n` is the
/// per-particle normal stress (Pa) for pressure-dependent rheologies; `strain` from
/// [`gather_strain_neighbours`]. Also fills the [`MomentumNeighbour`] records and the per-pair
/// [`PairTerms`] for pass 2.
#[allow(clippy::too_many_arguments)]
pub fn strain_and_stress<const D: usize>(
    ctx: &ForceContext<'_, D>,
    fluid: &Fluid<D>,
    strain: &[StrainNeighbour<D>],
    sigma_n: &[f64],
    walls: &Walls<D>,
    nl_ff: &NeighbourList,
    nl_fw: &NeighbourList,
    out: &mut [Derived<D>],
    momentum: &mut [MomentumNeighbour<D>],
    pair: &mut [PairTerms],
) {
    if ctx.domain.any_periodic() {
        strain_and_stress_as::<D, true>(
            ctx, fluid, strain, sigma_n, walls, nl_ff, nl_fw, out, momentum, pair,
        );
    } else {
        strain_and_stress_as::<D, false>(
            ctx, fluid, strain, sigma_n, walls, nl_ff, nl_fw, out, momentum, pair,
        );
    }
}

#[allow(clippy::too_many_arguments)]
fn strain_and_stress_as<const D: usize, const PERIODIC: bool>(
    ctx: &ForceContext<'_, D>,
    fluid: &Fluid<D>,
    strain: &[StrainNeighbour<D>],
    sigma_n: &[f64],
    walls: &Walls<D>,
    nl_ff: &NeighbourList,
    nl_fw: &NeighbourList,
    out: &mut [Derived<D>],
    momentum: &mut [MomentumNeighbour<D>],
    pair: &mut [PairTerms],
) {
    let rc2 = ctx.kernel.support_radius().powi(2);
    let h = ctx.kernel.smoothing_length();
    let eta2 = 0.01 * h * h;
    // Density diffusion (Molteni & Colagrossi 2009 with the hydrostatic part removed,
    // Fourtakas et al. 2019): drho_i += 2 delta h c0 sum_j V_j (rho_j - rho_i - rho^H_ji)
    // (-r_ij . grad_i W_ij) / (r_ij^2 + 0.01 h^2), rho^H_ji = -rho_i g . r_ij / c_i^2 the
    // hydrostatic density difference (the Tait hydrostatic state has grad rho = rho g / c^2,
    // Eq. 11), so a fluid at rest under gravity feels nothing.
    let diffusion = 2.0 * ctx.density_diffusion * h * ctx.eos.c0_m_s;
    // Either option off: no per-pair work for it (the moment M, the diffusion sum).
    let (diffuse, correct) = (ctx.density_diffusion > 0.0, ctx.gradient_correction);
    let transpose_term = ctx.viscous == ViscousOperator::LaplacianTranspose && ctx.viscous_explicit;
    let body =
        |i: usize, o: &mut Derived<D>, mn: &mut MomentumNeighbour<D>, pt: &mut [PairTerms]| {
            let xi = fluid.x[i];
            let vi = fluid.v[i];
            let rho_i = fluid.rho[i];
            let hydro = if diffuse {
                let c_i = ctx.eos.sound_speed(rho_i);
                ctx.gravity * (-rho_i / (c_i * c_i))
            } else {
                Vector::<D>::zeros()
            };
            let mut l = Tensor::<D>::zeros();
            let mut m = Tensor::<D>::zeros();
            let mut drho = 0.0;
            let mut diff = 0.0;
            // max |v_ij . r_ij| / (r^2 + 0.01 h^2); times h below (Eq. 25).
            let mut vr_max: f64 = 0.0;
            for (&j, t) in nl_ff.of(i).iter().zip(pt.iter_mut()) {
                let nj = &strain[j as usize];
                let r = ctx.domain.displacement_as::<PERIODIC>(&xi, &nj.x);
                let r2 = r.norm_squared();
                // Listed pairs beyond the support (the Verlet skin) get zero terms: the kernel
                // gradient vanishes there, and the selected inverse distance keeps them out of
                // the Courant limit. No branch.
                let f = ctx.kernel.grad_factor(r2.sqrt());
                let inv_r2_eta2 = if r2 < rc2 { 1.0 / (r2 + eta2) } else { 0.0 };
                *t = PairTerms {
                    grad_factor: f,
                    inv_r2_eta2,
                };
                let gw = r * f;
                let vij = vi - nj.v;
                drho += nj.mass * vij.dot(&gw);
                if diffuse {
                    let rho_h = hydro.dot(&r);
                    diff += (nj.mass - nj.volume * (rho_i + rho_h)) * (-r.dot(&gw)) * inv_r2_eta2;
                }
                l -= (vij * nj.volume) * gw.transpose();
                if correct {
                    m -= (r * nj.volume) * gw.transpose();
                }
                vr_max = vr_max.max((vij.dot(&r) * inv_r2_eta2).abs());
            }
            add_wall_strain::<D, PERIODIC>(
                ctx,
                &xi,
                &vi,
                rho_i,
                walls,
                nl_fw.of(i),
                &mut l,
                &mut m,
                &mut drho,
            );
            let l_plain = l;
            let l = corrected_gradient(ctx.gradient_correction, l, &m);
            let drho_diffusion = diffusion * diff;
            drho += drho_diffusion;
            let dev = deviator(&sym(&l));
            let gamma_dot = shear_rate_invariant(&dev);
            let state = &fluid.state[i];
            let resp = ctx.rheology.response(gamma_dot, sigma_n[i], state);
            let rho = rho_i;
            let p = ctx.eos.pressure(rho);
            let inv_rho = 1.0 / rho;
            *o = Derived {
                p,
                p_over_rho2: p * inv_rho * inv_rho,
                inv_rho,
                c: ctx.eos.sound_speed(rho),
                tau: dev * (2.0 * resp.viscosity_pa_s),
                gamma_dot,
                viscosity: resp.viscosity_pa_s,
                drho,
                drho_diffusion,
                mu_max: h * vr_max,
                t_hat: if transpose_term {
                    transpose_stress(resp.viscosity_pa_s, &l_plain)
                } else {
                    Tensor::<D>::zeros()
                },
            };
            *mn = MomentumNeighbour {
                x: xi,
                v: vi,
                mass: fluid.mass[i],
                rho,
                p_over_rho2: o.p_over_rho2,
                c: o.c,
                inv_rho,
                viscosity: o.viscosity,
            };
        };
    nl_ff.par_for_each_mut(
        (&mut *out, &mut *momentum),
        pair,
        MIN_CHUNK,
        &|i, (o, mn), pt| body(i, o, mn, pt),
    );
    // The transposed-gradient stress takes the viscosity of ViscosityMean::transpose_viscosity:
    // T_i scales with it, so a rescale once all viscosities are known.
    if transpose_term && ctx.viscosity_mean != ViscosityMean::Arithmetic {
        let mn: &[MomentumNeighbour<D>] = momentum;
        let pt: &[PairTerms] = pair;
        out.par_iter_mut()
            .with_min_len(MIN_CHUNK)
            .with_max_len(MAX_CHUNK)
            .enumerate()
            .for_each(|(i, o)| {
                if o.viscosity <= 0.0 {
                    return;
                }
                let range = nl_ff.range(i);
                let neighbours = nl_ff
                    .of(i)
                    .iter()
                    .zip(&pt[range])
                    .filter(|(_, t)| t.inv_r2_eta2 > 0.0)
                    .map(|(&j, _)| mn[j as usize].viscosity);
                let eta_t = ctx
                    .viscosity_mean
                    .transpose_viscosity(o.viscosity, neighbours);
                o.t_hat *= eta_t / o.viscosity;
            });
    }
}

/// The velocity gradient `L_i = -sum_j V_j v_ij (x) grad_i W_ij - sum_w V_w (v_i - v_ghost) (x)
/// grad_i W_iw` of fluid particle `i` for the velocity field `v` (fluid and walls with their
/// ghost velocities), with the continuity rate of Eq. 9 and the largest `|h v_ij . r_ij /
/// (r_ij^2 + 0.01 h^2)|` of Eq. 25 as by-products: (L, drho/dt, mu_max), for a velocity field
/// other than the particles' own (the implicit scheme's Picard passes; the explicit pass 1
/// reuses its pair records instead). The wall part is [`add_wall_strain`], as in pass 1.
#[inline]
pub fn velocity_gradient<const D: usize>(
    ctx: &ForceContext<'_, D>,
    i: usize,
    fluid: &Fluid<D>,
    v: &[Vector<D>],
    walls: &Walls<D>,
    nl_ff: &NeighbourList,
    nl_fw: &NeighbourList,
) -> (Tensor<D>, f64, f64) {
    let rc2 = ctx.kernel.support_radius().powi(2);
    let h = ctx.kernel.smoothing_length();
    let xi = fluid.x[i];
    let vi = v[i];
    let mut l = Tensor::<D>::zeros();
    let mut m = Tensor::<D>::zeros();
    let mut drho = 0.0;
    let mut mu_max: f64 = 0.0;
    for &j in nl_ff.of(i) {
        let j = j as usize;
        let r = ctx.domain.displacement(&xi, &fluid.x[j]);
        let r2 = r.norm_squared();
        if r2 >= rc2 {
            continue;
        }
        let gw = r * ctx.kernel.grad_factor(r2.sqrt());
        let vij = vi - v[j];
        let mj = fluid.mass[j];
        drho += mj * vij.dot(&gw);
        let vol = mj / fluid.rho[j];
        l -= (vij * vol) * gw.transpose();
        if ctx.gradient_correction {
            m -= (r * vol) * gw.transpose();
        }
        let vr = vij.dot(&r);
        mu_max = mu_max.max((h * vr / (r2 + 0.01 * h * h)).abs());
    }
    add_wall_strain::<D, true>(
        ctx,
        &xi,
        &vi,
        fluid.rho[i],
        walls,
        nl_fw.of(i),
        &mut l,
        &mut m,
        &mut drho,
    );
    (
        corrected_gradient(ctx.gradient_correction, l, &m),
        drho,
        mu_max,
    )
}

/// The change of the continuity rate of Eq. 9 of fluid particle `i` when the fluid velocities
/// change by `dv` and the walls do not: `sum_j m_j (dv_i - dv_j) . grad_i W_ij + sum_w rho_i
/// V_w (dv_i . n_w)(n_w . grad_i W_iw)` (Eq. 9 is affine in the velocities; the wall part is
/// that of [`add_wall_strain`]). The implicit scheme corrects the density with it for the
/// velocity change of its viscous solve (docs/equations.md section 12).
pub fn continuity_change<const D: usize>(
    ctx: &ForceContext<'_, D>,
    i: usize,
    fluid: &Fluid<D>,
    dv: &[Vector<D>],
    walls: &Walls<D>,
    nl_ff: &NeighbourList,
    nl_fw: &NeighbourList,
) -> f64 {
    let rc2 = ctx.kernel.support_radius().powi(2);
    let xi = fluid.x[i];
    let dvi = dv[i];
    let mut drho = 0.0;
    for &j in nl_ff.of(i) {
        let j = j as usize;
        let r = ctx.domain.displacement(&xi, &fluid.x[j]);
        let r2 = r.norm_squared();
        if r2 < rc2 {
            let gw = r * ctx.kernel.grad_factor(r2.sqrt());
            drho += fluid.mass[j] * (dvi - dv[j]).dot(&gw);
        }
    }
    let wall_volume = ctx.dx.powi(D as i32);
    for &w in nl_fw.of(i) {
        let w = w as usize;
        let r = ctx.domain.displacement(&xi, &walls.x[w]);
        let r2 = r.norm_squared();
        if r2 < rc2 {
            let gw = r * ctx.kernel.grad_factor(r2.sqrt());
            let n = walls.normal[w];
            drho += fluid.rho[i] * wall_volume * dvi.dot(&n) * n.dot(&gw);
        }
    }
    drho
}

/// Smallest `det M` (of the `D x D` moment below) for which the correction is applied: a
/// particle that has lost most of its kernel support (a splash, a corner of the free surface)
/// keeps the uncorrected gradient rather than an amplified one. A flat free surface has
/// `det M` about 0.5 in 2D.
pub const GRADIENT_CORRECTION_MIN_DET: f64 = 0.1;

/// The kernel-gradient correction of Bonet & Lok (1999) / Randles & Libersky (1996) applied to
/// the velocity gradient: `L M^-1` with `M = sum_j V_j (x_j - x_i) (x) grad_i W_ij` over fluid
/// and wall particles, so that a linear velocity field gives its exact gradient even where the
/// kernel support is cut by the free surface (where the plain sum underestimates the shear
/// rate by up to half). `M` is the identity for a full support, so only particles near the
/// free surface change. `L` unchanged when `apply` is false or `det M <
/// GRADIENT_CORRECTION_MIN_DET`.
#[inline]
pub fn corrected_gradient<const D: usize>(apply: bool, l: Tensor<D>, m: &Tensor<D>) -> Tensor<D> {
    if !apply || det(m) < GRADIENT_CORRECTION_MIN_DET {
        return l;
    }
    match m.try_inverse() {
        Some(minv) => l * minv,
        None => l,
    }
}

/// Determinant of a 1x1, 2x2 or 3x3 tensor (nalgebra offers it only for typenum dimensions).
#[inline]
fn det<const D: usize>(m: &Tensor<D>) -> f64 {
    match D {
        1 => m[(0, 0)],
        2 => m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)],
        _ => {
            m[(0, 0)] * (m[(1, 1)] * m[(2, 2)] - m[(1, 2)] * m[(2, 1)])
                - m[(0, 1)] * (m[(1, 0)] * m[(2, 2)] - m[(1, 2)] * m[(2, 0)])
                + m[(0, 2)] * (m[(1, 0)] * m[(2, 1)] - m[(1, 1)] * m[(2, 0)])
        }
    }
}

/// Adds the wall particles' part of the velocity gradient and of the continuity rate of a fluid
/// particle at `xi` with velocity `vi` and density `rho_i`: `L -= V_w (v_i - v_ghost) (x)
/// grad_i W_iw` with the ghost velocity of the wall's condition, and Eq. 9 with the wall
/// particle as a mirror of mass `rho_i V_w` moving with the wall. Only the normal relative
/// velocity compresses the fluid: sliding along a flat wall must not (nor excite the wall's
/// particle corrugation). Shared by pass 1 and [`velocity_gradient`].
#[allow(clippy::too_many_arguments)]
#[inline]
fn add_wall_strain<const D: usize, const PERIODIC: bool>(
    ctx: &ForceContext<'_, D>,
    xi: &Vector<D>,
    vi: &Vector<D>,
    rho_i: f64,
    walls: &Walls<D>,
    wall_list: &[u32],
    l: &mut Tensor<D>,
    m: &mut Tensor<D>,
    drho: &mut f64,
) {
    let rc2 = ctx.kernel.support_radius().powi(2);
    let wall_volume = ctx.dx.powi(D as i32);
    let half_dx = 0.5 * ctx.dx;
    for &w in wall_list {
        let w = w as usize;
        let r = ctx.domain.displacement_as::<PERIODIC>(xi, &walls.x[w]);
        let r2 = r.norm_squared();
        if r2 >= rc2 {
            continue;
        }
        let gw = r * ctx.kernel.grad_factor(r2.sqrt());
        let n = walls.normal[w];
        let d_i = (r.dot(&n) - walls.depth[w]).max(half_dx);
        let cond = ctx.wall_conditions[walls.wall[w] as usize];
        let ghost = cond.ghost_velocity(vi, &walls.v[w], &n, walls.depth[w], d_i);
        *l -= ((vi - ghost) * wall_volume) * gw.transpose();
        if ctx.gradient_correction {
            *m -= (r * wall_volume) * gw.transpose();
        }
        *drho += rho_i * wall_volume * (vi - walls.v[w]).dot(&n) * n.dot(&gw);
    }
}

/// Wall pressure (Adami, Hu & Adams 2012, Eq. 27): each wall particle takes the
/// Shepard-weighted pressure of its fluid neighbours plus the hydrostatic increment to its
/// position, `p_w = [sum_f p_f W_wf + (g - a_w) . sum_f rho_f (x_w - x_f) W_wf] / sum_f W_wf`,
/// and the density of that pressure (Eq. 11 inverted). Walls move at constant velocity, so
/// `a_w = 0`. Writes `(p_w, rho_w)` per wall particle.
pub fn wall_pressure<const D: usize>(
    ctx: &ForceContext<'_, D>,
    fluid: &Fluid<D>,
    derived: &[Derived<D>],
    walls: &Walls<D>,
    nl_wf: &NeighbourList,
    out: &mut [(f64, f64)],
) {
    let rc2 = ctx.kernel.support_radius().powi(2);
    out.par_iter_mut()
        .with_min_len(MIN_CHUNK)
        .with_max_len(MAX_CHUNK)
        .enumerate()
        .for_each(|(w, o)| {
            let xw = walls.x[w];
            let mut sw = 0.0;
            let mut sp = 0.0;
            let mut sr = Vector::<D>::zeros();
            for &f in nl_wf.of(w) {
                let f = f as usize;
                let r = ctx.domain.displacement(&xw, &fluid.x[f]);
                let r2 = r.norm_squared();
                if r2 >= rc2 {
                    continue;
                }
                let wk = ctx.kernel.w(r2.sqrt());
                sw += wk;
                sp += derived[f].p * wk;
                sr += r * (fluid.rho[f] * wk);
            }
            *o = if sw > 0.0 {
                let p = (sp + ctx.gravity.dot(&sr)) / sw;
                (p, ctx.eos.density(p))
            } else {
                (0.0, ctx.eos.rho0_kg_m3)
            };
        });
}

/// The part of the kernel gradient `gw` (fluid particle at offset `r = x_i - x_w` from a wall
/// particle with normal `n`) that carries the wall pressure force of Eq. 10: its projection on
/// the plane spanned by `n` and gravity `g` for a particle in front of the wall particle
/// (`r . n > |r| / 2`), all of `gw` beside or behind it (the edges and corners of blocks, as
/// for the repulsion). With `g` along `n` (a floor) or `g = 0` it is the projection on `n`.
///
/// The wall particles complete the kernel of a fluid particle next to the wall. Along
/// gravity this completion is the hydrostatic support the particle needs (without it the
/// particles along a side wall sink). Along the wall and across gravity it is the along-wall
/// pressure gradient, whose sum over the wall is a net force that a flat wall cannot exert (its
/// pressure acts along its normal): under a heap whose depth falls towards its front the
/// Shepard wall pressure pushed a plug sliding on the floor forward, `~ h rho g dH` per unit
/// width, and on the L-flow it ran away (docs/equations.md "Wall pressure").
#[inline]
pub fn wall_pressure_direction<const D: usize>(
    gw: &Vector<D>,
    r: &Vector<D>,
    n: &Vector<D>,
    gravity: &Vector<D>,
) -> Vector<D> {
    if r.dot(n) <= 0.5 * r.norm() {
        return *gw;
    }
    let mut out = n * n.dot(gw);
    let t = gravity - n * n.dot(gravity);
    let t2 = t.norm_squared();
    if t2 > 1e-12 * gravity.norm_squared() && t2 > 0.0 {
        out += t * (t.dot(gw) / t2);
    }
    out
}

/// Pass 2: the momentum equation (Eq. 10) with artificial viscosity (Eq. 12), wall coupling,
/// repulsion (Section 2.6), slip traction (Eq. 20) and gravity; also the XSPH correction.
/// `momentum` and `pair` are pass 1's.
#[allow(clippy::too_many_arguments)]
pub fn momentum<const D: usize>(
    ctx: &ForceContext<'_, D>,
    fluid: &Fluid<D>,
    walls: &Walls<D>,
    nl_ff: &NeighbourList,
    nl_fw: &NeighbourList,
    derived: &[Derived<D>],
    momentum: &[MomentumNeighbour<D>],
    pair: &[PairTerms],
    wall_p: &[(f64, f64)],
    acc: &mut [Vector<D>],
    xsph: &mut [Vector<D>],
) {
    if ctx.domain.any_periodic() {
        momentum_as::<D, true>(
            ctx, fluid, walls, nl_ff, nl_fw, derived, momentum, pair, wall_p, acc, xsph,
        );
    } else {
        momentum_as::<D, false>(
            ctx, fluid, walls, nl_ff, nl_fw, derived, momentum, pair, wall_p, acc, xsph,
        );
    }
}

#[allow(clippy::too_many_arguments)]
fn momentum_as<const D: usize, const PERIODIC: bool>(
    ctx: &ForceContext<'_, D>,
    fluid: &Fluid<D>,
    walls: &Walls<D>,
    nl_ff: &NeighbourList,
    nl_fw: &NeighbourList,
    derived: &[Derived<D>],
    momentum: &[MomentumNeighbour<D>],
    pair: &[PairTerms],
    wall_p: &[(f64, f64)],
    acc: &mut [Vector<D>],
    xsph: &mut [Vector<D>],
) {
    let rc2 = ctx.kernel.support_radius().powi(2);
    let h = ctx.kernel.smoothing_length();
    let eta2 = 0.01 * h * h;
    let alpha_h = ctx.alpha * h;
    let wall_mass_factor = ctx.dx.powi(D as i32);
    let contact_area = ctx.dx.powi(D as i32 - 1);
    let half_dx = 0.5 * ctx.dx;
    let r0 = ctx.repulsive.r0;
    let ap = ctx.artificial_pressure;
    acc.par_iter_mut()
        .zip(xsph.par_iter_mut())
        .with_min_len(MIN_CHUNK)
        .with_max_len(MAX_CHUNK)
        .enumerate()
        .for_each(|(i, (a_out, xs_out))| {
            let xi = fluid.x[i];
            let vi = fluid.v[i];
            let di = &derived[i];
            let ni = momentum[i];
            let rho_i = fluid.rho[i];
            let inv_rho_i = ni.inv_rho;
            let inv_rho_i2 = inv_rho_i * inv_rho_i;
            let p_i = ni.p_over_rho2;
            let tau_i = di.tau * inv_rho_i2;
            let mut a = ctx.gravity;
            let mut xs = Vector::<D>::zeros();
            for (&j, t) in nl_ff.of(i).iter().zip(&pair[nl_ff.range(i)]) {
                let j = j as usize;
                let nj = &momentum[j];
                let r = ctx.domain.displacement_as::<PERIODIC>(&xi, &nj.x);
                // Pass 1's kernel terms; both 0 beyond the support, where every term below
                // vanishes.
                let gw = r * t.grad_factor;
                let mj = nj.mass;
                let vij = vi - nj.v;
                let vr = vij.dot(&r);
                // Eq. 12: Monaghan's artificial viscosity, only for approaching pairs (vr < 0),
                // with c_bar = (c_i + c_j)/2 and rho_bar = (rho_i + rho_j)/2.
                let pi_ij =
                    alpha_h * (ni.c + nj.c) * (-vr).max(0.0) * t.inv_r2_eta2 / (rho_i + nj.rho);
                // With the implicit pressure only the artificial viscosity stays here.
                let scalar = if ctx.pressure_explicit {
                    let extra = if ap.is_on() {
                        ap.pair(ctx.kernel.w(r.norm()), p_i, nj.p_over_rho2)
                    } else {
                        0.0
                    };
                    p_i + nj.p_over_rho2 + pi_ij + extra
                } else {
                    pi_ij
                };
                match ctx.viscous {
                    ViscousOperator::Laplacian | ViscousOperator::LaplacianTranspose
                        if !ctx.viscous_explicit =>
                    {
                        a -= gw * (scalar * mj);
                    }
                    ViscousOperator::Laplacian | ViscousOperator::LaplacianTranspose => {
                        // r . grad W = r^2 (dW/dr)/r.
                        let k = ctx.viscosity_mean.pair_sum(ni.viscosity, nj.viscosity)
                            * inv_rho_i
                            * nj.inv_rho
                            * r.norm_squared()
                            * t.grad_factor
                            * t.inv_r2_eta2;
                        a += (vij * k - gw * scalar) * mj;
                        if ctx.viscous == ViscousOperator::LaplacianTranspose {
                            // 1/rho_i V_j (T_i + T_j) . grad W, with V_j = m_j / rho_j.
                            a += ((di.t_hat + derived[j].t_hat) * gw)
                                * (inv_rho_i * mj * nj.inv_rho);
                        }
                    }
                    ViscousOperator::Stress => {
                        let dj = &derived[j];
                        let stress = tau_i + dj.tau * (nj.inv_rho * nj.inv_rho);
                        a += (stress * gw - gw * scalar) * mj;
                    }
                }
                if ctx.xsph_epsilon > 0.0 {
                    let r2 = r.norm_squared();
                    if r2 < rc2 {
                        xs -= vij * (mj / (0.5 * (rho_i + nj.rho)) * ctx.kernel.w(r2.sqrt()));
                    }
                }
            }
            // Walls: viscous coupling (fluid stress mirrored), repulsion, slip traction.
            let mut nearest_slip: Option<(f64, usize, f64)> = None; // (r2, wall particle, d_i)
            for &w in nl_fw.of(i) {
                let w = w as usize;
                let r = ctx.domain.displacement_as::<PERIODIC>(&xi, &walls.x[w]);
                let r2 = r.norm_squared();
                if r2 >= rc2 {
                    continue;
                }
                let rr = r2.sqrt();
                let gw = r * ctx.kernel.grad_factor(rr);
                // Viscous coupling: the Laplacian form against the wall particle's ghost
                // velocity, or (stress route) the fluid particle's extra stress mirrored onto it.
                match ctx.viscous {
                    ViscousOperator::Laplacian | ViscousOperator::LaplacianTranspose
                        if !ctx.viscous_explicit => {}
                    ViscousOperator::Laplacian | ViscousOperator::LaplacianTranspose => {
                        let n = walls.normal[w];
                        let d_i = (r.dot(&n) - walls.depth[w]).max(half_dx);
                        let cond = ctx.wall_conditions[walls.wall[w] as usize];
                        let ghost = cond.ghost_velocity(&vi, &walls.v[w], &n, walls.depth[w], d_i);
                        let k = wall_laplacian_weight(di.viscosity, rho_i, r.dot(&gw), r2 + eta2);
                        a += (vi - ghost) * (k * wall_mass_factor);
                        if ctx.viscous == ViscousOperator::LaplacianTranspose {
                            // 1/rho_i V_w B_iw T_i . grad W (the adjoint of the wall part of L).
                            let b = cond.ghost_coupling(&n, walls.depth[w], d_i);
                            a += (b * (di.t_hat * gw)) * (inv_rho_i * wall_mass_factor);
                        }
                    }
                    ViscousOperator::Stress => a += (tau_i * gw) * (2.0 * rho_i * wall_mass_factor),
                }
                // Eq. 12 against the wall particle (moving with the wall) damps wall-normal
                // oscillations as between fluid particles.
                let viw = vi - walls.v[w];
                let vr = viw.dot(&r);
                let pi_iw = if vr < 0.0 {
                    -ctx.alpha * di.c * h * vr / (rho_i * (r2 + eta2))
                } else {
                    0.0
                };
                let (p_w, rho_w) = wall_p[w];
                // Eq. 10 against the wall particle of mass rho_w V (Adami et al. 2012); with
                // `wall_projection` along the wall normal and gravity only.
                if ctx.pressure_explicit {
                    let gp = if ctx.wall_projection {
                        wall_pressure_direction(&gw, &r, &walls.normal[w], &ctx.gravity)
                    } else {
                        gw
                    };
                    let p_w2 = p_w / (rho_w * rho_w);
                    let extra = if ap.is_on() {
                        ap.pair(ctx.kernel.w(rr), p_i, p_w2)
                    } else {
                        0.0
                    };
                    a -= gp * ((p_i + p_w2 + extra) * rho_w * wall_mass_factor);
                }
                a -= gw * (pi_iw * rho_w * wall_mass_factor);
                let n = &walls.normal[w];
                if rr < r0 {
                    // Monaghan's force projected on the wall normal for a particle in front of
                    // the wall particle: no tangential (friction-like) component from the
                    // particle corrugation. Beside or behind it (at the edges and corners of
                    // blocks, such as the bottom of a rising gate) the normal says nothing about
                    // the approach direction: there the force is Monaghan's radial one.
                    let rn = r.dot(n);
                    if rn > 0.5 * rr {
                        a += n * (rn * ctx.repulsive.factor(rr));
                    } else {
                        a += r * ctx.repulsive.factor(rr);
                    }
                }
                if let WallCondition::Murata { .. } = ctx.wall_conditions[walls.wall[w] as usize] {
                    let d_i = r.dot(&walls.normal[w]) - walls.depth[w];
                    if d_i < ctx.dx + half_dx && nearest_slip.is_none_or(|(b, _, _)| r2 < b) {
                        nearest_slip = Some((r2, w, d_i));
                    }
                }
            }
            if let (Some((_, w, d_i)), true) = (nearest_slip, ctx.viscous_explicit) {
                if d_i < ctx.dx {
                    // Eq. 20 in the wall's slip law (walls::slip: delta from d_i).
                    if let Some((tau_sy_pa, k_s)) =
                        ctx.wall_conditions[walls.wall[w] as usize].murata_law(d_i, half_dx)
                    {
                        let n = walls.normal[w];
                        let rel = vi - walls.v[w];
                        let u_t = rel - n * rel.dot(&n);
                        let a_t = a - n * a.dot(&n);
                        a += murata_acceleration(
                            tau_sy_pa,
                            k_s,
                            &u_t,
                            &a_t,
                            contact_area / fluid.mass[i],
                            ctx.dt_s,
                        );
                    }
                }
            }
            *a_out = a;
            *xs_out = xs * ctx.xsph_epsilon;
        });
}

#[cfg(test)]
mod tests {
    use super::ViscosityMean;

    /// `pair_sum` is twice the mean: for 1 and 100 Pa s the arithmetic 101, the harmonic
    /// 4 * 100 / 101 = 3.960..., the geometric 2 * 10 = 20; equal viscosities give 2 eta for
    /// all three; two zero viscosities give 0 (no NaN). `transpose_viscosity`: the particle's
    /// own with the arithmetic mean, the smallest of the neighbourhood otherwise.
    #[test]
    fn pair_means_and_transpose_viscosity() {
        use ViscosityMean::*;
        assert_eq!(Arithmetic.pair_sum(1.0, 100.0), 101.0);
        assert!((Harmonic.pair_sum(1.0, 100.0) - 400.0 / 101.0).abs() < 1e-12);
        assert!((Geometric.pair_sum(1.0, 100.0) - 20.0).abs() < 1e-12);
        for m in [Arithmetic, Harmonic, Geometric] {
            assert!((m.pair_sum(7.0, 7.0) - 14.0).abs() < 1e-12, "{m:?}");
            assert_eq!(m.pair_sum(0.0, 0.0), 0.0, "{m:?}");
        }
        let nb = [50.0, 3.0, 80.0];
        assert_eq!(Arithmetic.transpose_viscosity(10.0, nb.into_iter()), 10.0);
        assert_eq!(Harmonic.transpose_viscosity(10.0, nb.into_iter()), 3.0);
        assert_eq!(Geometric.transpose_viscosity(2.0, nb.into_iter()), 2.0);
    }
}
