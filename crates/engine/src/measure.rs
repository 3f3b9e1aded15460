//! Measurements on the particle state: energies, front position, SPH interpolation at points.
//!
//! In 2D, masses and energies are per metre of depth (kg/m, J/m): a 2D particle carries
//! `rho dx^2` per unit depth.

use crate::base::dim::Vector;
use crate::base::kernel::Kernel;
use crate::solver::Simulation;
use rayon::prelude::*;

/// Minimum number of fluid neighbours within the kernel support for a particle to count in
/// the front position: isolated splash particles and droplets of one or two particles have
/// fewer and are ignored.
pub const FRONT_MIN_NEIGHBOURS: usize = 3;

/// The flow-stop criterion of the L-flow test (Section 4.2; docs/equations.md section 11).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowStop {
    /// The flow counts as stopped below this flow velocity (m/s): 0.015 in the paper.
    pub stop_speed_m_s: f64,
    /// The flow has started once the flow distance exceeds this (m): 2 dx.
    pub started_m: f64,
    /// The criterion is armed from this time on (s): the later of the flow-velocity window
    /// and the time the gate stops rising.
    pub armed_from_s: f64,
    /// The flow velocity reached the stop speed at an earlier output: a stop means the flow
    /// slowed below the criterion after it had flowed.
    pub flowed: bool,
}

impl FlowStop {
    /// Whether an output at `time_s` with this flow distance and velocity is the flow stop.
    pub fn is_met(&self, time_s: f64, flow_distance_m: f64, flow_velocity_m_s: f64) -> bool {
        self.flowed
            && flow_distance_m > self.started_m
            && time_s >= self.armed_from_s - 1e-9
            && flow_velocity_m_s.abs() < self.stop_speed_m_s
    }
}

/// Where `flow_distance_m` is counted from, and when the flow counts as stopped: the
/// measurement a study installs on a run (the L-flow study measures on its channel floor from
/// its gate, other runs from the initial front).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowMeasure {
    /// The origin of the flow distance.
    pub origin: FlowOrigin,
    /// The flow counts as stopped below this flow velocity (m/s); default 0.015, the paper's
    /// criterion (Section 4.2).
    pub stop_speed_m_s: f64,
    /// The stop criterion is armed from this time on (s) (and never before the flow-velocity
    /// window has passed); default 0.
    pub armed_from_s: f64,
}

/// The origin of `flow_distance_m`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FlowOrigin {
    /// `front_m` minus its value at the first output.
    InitialFront,
    /// The front on a floor, from a face: [`flow_distance_with`] with the face at `face_x_m`
    /// (along x) and the floor at height `floor_y_m` (m).
    FloorFront {
        /// x of the face the distance is counted from (m).
        face_x_m: f64,
        /// Height of the floor (m).
        floor_y_m: f64,
    },
}

impl Default for FlowMeasure {
    fn default() -> Self {
        Self {
            origin: FlowOrigin::InitialFront,
            stop_speed_m_s: 0.015,
            armed_from_s: 0.0,
        }
    }
}

/// Bulk quantities of the fluid.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Bulk {
    /// Total kinetic energy (J; J/m in 2D).
    pub kinetic_energy_j: f64,
    /// Largest particle speed (m/s).
    pub max_speed_m_s: f64,
    /// Total mass (kg; kg/m in 2D).
    pub mass_kg: f64,
    /// Total momentum, `dimension` components (kg m/s; kg/s in 2D, per metre of depth).
    pub momentum_kg_m_s: Vec<f64>,
    /// `-sum_i m_i g . x_i` (J; J/m in 2D), the potential energy up to a constant; subtract
    /// its initial value for the potential energy relative to the initial state.
    pub potential_j: f64,
}

/// Particles per chunk of the deterministic sums (fixed, so results never depend on the
/// thread count).
const SUM_CHUNK: usize = 4096;

/// Kinetic energy, speed, mass, momentum and potential energy.
///
/// Deterministic: the sums run over the particles in the order of their ids (not their
/// storage order, which changes when particles are sorted by cell), in fixed chunks of
/// [`SUM_CHUNK`] summed serially and combined in order. The result is bit-identical for any
/// thread count, and the total mass, a sum of constant particle masses in a fixed order, is
/// the same at every output.
pub fn bulk<const D: usize>(sim: &Simulation<D>) -> Bulk {
    let f = &sim.setup.fluid;
    let g = sim.setup.gravity;
    // Storage index of each id, in the order of the ids (which are 0..n, or a subset of them
    // once particles have left the run: `health.leaving_domain = "remove"`).
    let mut by_id: Vec<u32> = (0..f.len() as u32).collect();
    by_id.sort_unstable_by_key(|&k| f.id[k as usize]);
    // Per chunk: kinetic energy, max v^2, mass, potential, momentum.
    type Acc<const D: usize> = (f64, f64, f64, f64, Vector<D>);
    let chunks: Vec<Acc<D>> = by_id
        .par_chunks(SUM_CHUNK)
        .map(|ids| {
            let mut a: Acc<D> = (0.0, 0.0, 0.0, 0.0, Vector::<D>::zeros());
            for &k in ids {
                let k = k as usize;
                let m = f.mass[k];
                let v2 = f.v[k].norm_squared();
                a.0 += 0.5 * m * v2;
                a.1 = a.1.max(v2);
                a.2 += m;
                a.3 -= m * g.dot(&f.x[k]);
                a.4 += f.v[k] * m;
            }
            a
        })
        .collect();
    let mut t: Acc<D> = (0.0, 0.0, 0.0, 0.0, Vector::<D>::zeros());
    for c in &chunks {
        t.0 += c.0;
        t.1 = t.1.max(c.1);
        t.2 += c.2;
        t.3 += c.3;
        t.4 += c.4;
    }
    Bulk {
        kinetic_energy_j: t.0,
        max_speed_m_s: t.1.sqrt(),
        mass_kg: t.2,
        momentum_kg_m_s: t.4.as_slice().to_vec(),
        potential_j: t.3,
    }
}

/// Number of fluid neighbours of each particle within the kernel support.
pub fn neighbour_counts<const D: usize>(sim: &Simulation<D>) -> Vec<usize> {
    let f = &sim.setup.fluid;
    let rc2 = sim.setup.kernel.support_radius().powi(2);
    let nl = sim.fluid_neighbours();
    let dom = &sim.setup.domain;
    (0..f.len())
        .into_par_iter()
        .map(|i| {
            nl.of(i)
                .iter()
                .filter(|&&j| dom.displacement(&f.x[i], &f.x[j as usize]).norm_squared() < rc2)
                .count()
        })
        .collect()
}

/// The front: the largest coordinate along `axis` reached by the fluid, over particles with at
/// least [`FRONT_MIN_NEIGHBOURS`] neighbours, plus dx/2 (a particle stands for a cell of side dx
/// centred on it, so the initial front of a block is its face). Returns `None` without fluid.
pub fn front<const D: usize>(sim: &Simulation<D>, axis: usize) -> Option<f64> {
    front_with(sim, axis, &neighbour_counts(sim))
}

/// [`front`] with the [`neighbour_counts`] already at hand.
pub fn front_with<const D: usize>(
    sim: &Simulation<D>,
    axis: usize,
    counts: &[usize],
) -> Option<f64> {
    let f = &sim.setup.fluid;
    (0..f.len())
        .filter(|&i| counts[i] >= FRONT_MIN_NEIGHBOURS)
        .map(|i| f.x[i][axis])
        .fold(None, |acc: Option<f64>, x| {
            Some(acc.map_or(x, |a| a.max(x)))
        })
        .map(|x| x + 0.5 * sim.setup.dx)
}

/// A Shepard-normalised SPH interpolation at a point: velocity (m/s) and pressure (Pa), or
/// `None` where no fluid particle is within the support.
pub fn interpolate<const D: usize>(sim: &Simulation<D>, x: &Vector<D>) -> Option<(Vector<D>, f64)> {
    let f = &sim.setup.fluid;
    let k = &sim.setup.kernel;
    let rc2 = k.support_radius().powi(2);
    let dom = &sim.setup.domain;
    let mut wsum = 0.0;
    let mut v = Vector::<D>::zeros();
    let mut p = 0.0;
    sim.fluid_grid().for_each_candidate(x, |j| {
        let j = j as usize;
        let r2 = dom.displacement(x, &f.x[j]).norm_squared();
        if r2 < rc2 {
            let w = k.w(r2.sqrt()) * f.mass[j] / f.rho[j];
            wsum += w;
            v += f.v[j] * w;
            p += sim.derived[j].p * w;
        }
    });
    // Require a reasonably filled support (a tenth of a full one) to report a value.
    if wsum < 0.1 {
        return None;
    }
    Some((v / wsum, p / wsum))
}

/// Height above the floor (m) within which a particle counts for the flow distance: the
/// paper's tape line lies on the channel floor, so only the layer touching it is measured.
pub const FLOOR_BAND_DX: f64 = 3.0;

/// The L-flow flow distance (m): the front along x of the fluid touching the channel floor
/// (centres within [`FLOOR_BAND_DX`] dx of it, at least [`FRONT_MIN_NEIGHBOURS`] neighbours),
/// plus dx/2, measured from `origin_x_m` (the gate's downstream face); 0 before the fluid
/// passes the gate.
pub fn flow_distance<const D: usize>(sim: &Simulation<D>, origin_x_m: f64, floor_y_m: f64) -> f64 {
    flow_distance_with(sim, origin_x_m, floor_y_m, &neighbour_counts(sim))
}

/// [`flow_distance`] with the [`neighbour_counts`] already at hand.
pub fn flow_distance_with<const D: usize>(
    sim: &Simulation<D>,
    origin_x_m: f64,
    floor_y_m: f64,
    counts: &[usize],
) -> f64 {
    let f = &sim.setup.fluid;
    let dx = sim.setup.dx;
    let x = (0..f.len())
        .filter(|&i| {
            counts[i] >= FRONT_MIN_NEIGHBOURS && f.x[i][1] - floor_y_m < FLOOR_BAND_DX * dx
        })
        .map(|i| f.x[i][0])
        .fold(f64::NEG_INFINITY, f64::max);
    (x + 0.5 * dx - origin_x_m).max(0.0)
}

/// Means of the VGM yield stress tau_f* (Pa) and plastic viscosity eta_t (Pa s) over the
/// particles that are failed (on the Eq. 17 branch) and moving faster than `speed_m_s`
/// (Fig. 12 of the paper), and how many there are. For the other models every moving particle
/// counts (their yield stress and plastic viscosity are constants). NaN when there are none.
pub fn failed_means<const D: usize>(sim: &Simulation<D>, speed_m_s: f64) -> (f64, f64, usize) {
    let s = &sim.setup;
    let f = &s.fluid;
    let (mut st, mut se, mut n) = (0.0, 0.0, 0usize);
    for i in 0..f.len() {
        // a model without a failure state counts every moving particle
        let failed = s.rheology.failed(&f.state[i]).unwrap_or(true);
        if !failed || f.v[i].norm() <= speed_m_s {
            continue;
        }
        let r = s
            .rheology
            .response(sim.derived[i].gamma_dot, sim.sigma_n[i], &f.state[i]);
        st += r.yield_stress_pa;
        se += r.eta_t_pa_s;
        n += 1;
    }
    if n == 0 {
        (f64::NAN, f64::NAN, 0)
    } else {
        (st / n as f64, se / n as f64, n)
    }
}

/// Columns a study measures at every output time and appends to `timeseries.csv` (the flow
/// table's spread): names with their units (`spread_m`), and the values of a snapshot, one
/// per name (NaN: not measurable now, written as an empty field).
pub trait StudyColumns: Send + Sync + std::fmt::Debug {
    /// The column names, units in the names.
    fn names(&self) -> Vec<String>;
    /// The values at this output, one per name.
    fn values(&self, snapshot: &Snapshot) -> Vec<f64>;
}

/// The particles at one output time, dimension-free, for reports and plots.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Snapshot {
    /// Simulated time (s).
    pub time_s: f64,
    /// Positions (m), padded to 3 components.
    pub x: Vec<[f64; 3]>,
    /// Speed (m/s).
    pub speed_m_s: Vec<f64>,
    /// Yield stress tau_f* (VGM; tau0 for Bingham) (Pa).
    pub tau_f_star_pa: Vec<f64>,
    /// Plastic viscosity eta_t (VGM; eta_b for Bingham) (Pa s).
    pub eta_t_pa_s: Vec<f64>,
    /// Failed: the model's failure state (VGM: on the Eq. 17 branch); false for models without
    /// one.
    pub failed: Vec<bool>,
    /// Pressure (Pa), Eq. 11 (as the outputs write it).
    pub pressure_pa: Vec<f64>,
    /// Volume `m / rho` (m^D).
    pub volume: Vec<f64>,
    /// Shear stress `eta_app gamma_dot` (Pa), the outputs' `tau`: the magnitude of the
    /// deviatoric stress, `sqrt(tau : tau / 2)`.
    pub shear_stress_pa: Vec<f64>,
    /// The reference density rho0 of Eq. 11 (kg/m^3).
    pub rho0_kg_m3: f64,
}

impl Snapshot {
    /// The snapshot of a simulation's current state.
    pub fn of<const D: usize>(sim: &Simulation<D>) -> Self {
        let s = &sim.setup;
        let f = &s.fluid;
        let mut out = Snapshot {
            time_s: sim.time_s,
            rho0_kg_m3: s.eos.rho0_kg_m3,
            ..Default::default()
        };
        for i in 0..f.len() {
            let r = s
                .rheology
                .response(sim.derived[i].gamma_dot, sim.sigma_n[i], &f.state[i]);
            out.x.push(crate::base::dim::to_3d(&f.x[i]));
            out.speed_m_s.push(f.v[i].norm());
            out.tau_f_star_pa.push(r.yield_stress_pa);
            out.eta_t_pa_s.push(r.eta_t_pa_s);
            out.failed
                .push(s.rheology.failed(&f.state[i]).unwrap_or(false));
            out.pressure_pa.push(sim.derived[i].p);
            out.volume.push(f.mass[i] / f.rho[i]);
            out.shear_stress_pa.push(r.tau_pa);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::FlowStop;

    /// The criterion of docs/equations.md section 11: flowed (faster than the stop speed at an
    /// earlier output), started (distance > 2 dx), armed (the gate has stopped), and slower
    /// than the stop speed, each needed.
    #[test]
    fn flow_stop_needs_start_gate_and_slow_front() {
        let c = FlowStop {
            stop_speed_m_s: 0.015,
            started_m: 0.0064,
            armed_from_s: 2.5,
            flowed: true,
        };
        // A creeping series 1 VGM: 6.6 mm past the gate at 0.010 m/s, gate still rising.
        assert!(!c.is_met(2.10, 0.0066, 0.010));
        assert!(c.is_met(2.50, 0.0066, 0.010));
        assert!(!c.is_met(3.0, 0.0060, 0.0));
        assert!(!c.is_met(3.0, 0.30, 0.015));
        assert!(c.is_met(3.0, 0.30, -0.0149));
        // Series 1 VGM as shipped: 0.011 m past the gate, never faster than 0.015 m/s before
        // the criterion armed at 2.50 s: not a stop (it then crept on to 0.093 m at 8 s).
        let never = FlowStop { flowed: false, ..c };
        assert!(!never.is_met(2.50, 0.011, 0.010));
        assert!(!never.is_met(3.0, 0.30, -0.0149));
    }
}
