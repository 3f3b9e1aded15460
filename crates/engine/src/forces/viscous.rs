//! The viscous operators of Eq. 10 (`div tau`): the Morris Laplacian with its pair viscosity
//! mean, the transposed-gradient term, the stress route, and the wall weights of the Laplacian.

use crate::base::dim::Tensor;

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
