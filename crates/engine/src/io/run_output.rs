//! The output folder of a run: `timeseries.csv`, `particles.pvd` + `particles/*.vtu`,
//! `walls.pvd` + `walls/*.vtu`, `probes/NAME.csv` and `summary.json`. Every file is written
//! atomically (temp file, then rename), so an interrupted run never leaves a torn file.

use super::atomic::write_atomic;
use super::vtk::{write_vtu_at_time, Field, PvdSeries};
use crate::base::dim::to_3d;
use crate::measure::{
    bulk, failed_means, flow_distance_with, front_with, interpolate, neighbour_counts, FlowMeasure,
    FlowOrigin, FlowStop,
};
use crate::model::rheology::{Rheology, StateField};
use crate::solver::Simulation;
use std::fmt::Write as _;
use std::io;
use std::path::{Path, PathBuf};

/// One row of `timeseries.csv`.
#[derive(Clone, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Row {
    /// Simulated time (s).
    #[serde(deserialize_with = "super::nan_null::f64")]
    pub time_s: f64,
    /// Step count.
    pub step: u64,
    /// The time step of the scheme at this time (s) (before any shortening to land on an
    /// output time).
    #[serde(deserialize_with = "super::nan_null::f64")]
    pub dt_s: f64,
    /// The limit that sets it: force, courant or viscous.
    pub dt_limit: String,
    /// Kinetic energy (J; J/m in 2D).
    #[serde(deserialize_with = "super::nan_null::f64")]
    pub kinetic_energy_j: f64,
    /// Largest speed (m/s).
    #[serde(deserialize_with = "super::nan_null::f64")]
    pub max_speed_m_s: f64,
    /// Total mass (kg; kg/m in 2D).
    #[serde(deserialize_with = "super::nan_null::f64")]
    pub mass_kg: f64,
    /// Front along the flow axis (m).
    #[serde(deserialize_with = "super::nan_null::f64")]
    pub front_m: f64,
    /// Flow distance (m): L-flow cases, the front on the channel floor from the gate's
    /// downstream face (`measure::flow_distance`); other cases, `front_m` minus its initial value.
    #[serde(deserialize_with = "super::nan_null::f64")]
    pub flow_distance_m: f64,
    /// Rate of change of `flow_distance_m` (m/s), backward difference over the last
    /// [`FLOW_VELOCITY_WINDOW_S`] (or one output interval if longer).
    #[serde(deserialize_with = "super::nan_null::f64")]
    pub flow_velocity_m_s: f64,
    /// Mean tau_f* (Pa) over failed particles moving faster than the flow-stop speed (Fig. 12);
    /// for the other models over every particle moving faster than it. NaN when no particle
    /// qualifies (a flow at rest, a VGM material that has not failed): `timeseries.csv` then
    /// has an empty field, `summary.json` `null`.
    #[serde(deserialize_with = "super::nan_null::f64")]
    pub mean_tau_f_star_pa: f64,
    /// Mean eta_t (Pa s) over the same particles (Fig. 12); NaN, written as an empty field,
    /// when there are none.
    #[serde(deserialize_with = "super::nan_null::f64")]
    pub mean_eta_t_pa_s: f64,
    /// Total momentum, `dimension` components (kg m/s; per metre of depth in 2D).
    #[serde(deserialize_with = "super::nan_null::vec")]
    pub momentum_kg_m_s: Vec<f64>,
    /// Potential energy in the body force relative to the initial state,
    /// `-sum_i m_i g . (x_i - x_i(0))` (J; J/m in 2D).
    #[serde(deserialize_with = "super::nan_null::f64")]
    pub potential_energy_j: f64,
    /// Kinetic plus potential energy (J; J/m in 2D); what it loses is dissipated (viscosity,
    /// artificial viscosity, wall friction) or stored in the compression of the fluid.
    #[serde(deserialize_with = "super::nan_null::f64")]
    pub total_energy_j: f64,
    /// Implicit scheme, last step: CG iterations of the viscosity solve (0: explicit).
    pub viscosity_iterations: u64,
    /// Implicit scheme, last step: relative residual of the viscosity solve (0: explicit).
    #[serde(deserialize_with = "super::nan_null::f64")]
    pub viscosity_residual: f64,
    /// Implicit scheme, last step: Picard passes (viscous solves) (0: explicit).
    pub picard_passes: u64,
    /// Implicit pressure, last step: BiCGSTAB iterations (0: explicit pressure).
    #[serde(default)]
    pub pressure_iterations: u64,
    /// Implicit pressure, last step: RMS residual of the density equation over rho0.
    #[serde(default)]
    #[serde(deserialize_with = "super::nan_null::f64")]
    pub pressure_residual: f64,
    /// The values of a study's columns ([`crate::measure::StudyColumns`]), in their order (empty:
    /// none); NaN is written as an empty field.
    #[serde(default)]
    #[serde(deserialize_with = "super::nan_null::vec")]
    pub extra: Vec<f64>,
}

/// Window of the backward difference of `flow_velocity_m_s` (s): smooths the particle-scale
/// jumps of the front (one dx at a time).
pub const FLOW_VELOCITY_WINDOW_S: f64 = 0.1;

/// The first columns of `timeseries.csv`, in order (a public interface: add, never rename).
/// The full header is [`timeseries_header`].
pub const TIMESERIES_HEADER: &str =
    "time_s,step,dt_s,dt_limit,kinetic_energy_J,max_speed_m_s,mass_kg,front_m,flow_distance_m,flow_velocity_m_s,mean_tau_f_star_Pa,mean_eta_t_Pa_s";

/// The header of `timeseries.csv` in `dimension` dimensions: [`TIMESERIES_HEADER`], then the
/// momentum components `momentum_x_kg_m_s`, `momentum_y_kg_m_s` (and `momentum_z_kg_m_s` in
/// 3D), `potential_energy_J` and `total_energy_J`, then the implicit solver's
/// `viscosity_iterations`, `viscosity_residual` and `picard_passes`, and the implicit
/// pressure's `pressure_iterations` and `pressure_residual`.
pub fn timeseries_header(dimension: usize) -> String {
    let mut h = TIMESERIES_HEADER.to_string();
    for a in ["x", "y", "z"].iter().take(dimension) {
        h.push_str(&format!(",momentum_{a}_kg_m_s"));
    }
    h.push_str(
        ",potential_energy_J,total_energy_J,viscosity_iterations,viscosity_residual,picard_passes,pressure_iterations,pressure_residual",
    );
    h
}

/// Which of the model-dependent particle fields a material model has, so that a snapshot
/// carries no field that is zero by construction: `sigma_n` where the rheology uses it (VGM),
/// `tau_f_star` where it has a yield stress (Bingham, Herschel-Bulkley, VGM), and the model's
/// state fields that have a VTU name (the VGM's `theta` and `failed`), after `eta_t`. The other
/// fields (`velocity`, `pressure`, `density`, `gamma_dot`, `viscosity`, `tau`, `eta_t`, `id`) are
/// written for every model, and every field keeps its name and its place in the order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModelFields {
    /// `sigma_n`.
    pub sigma_n: bool,
    /// `tau_f_star`.
    pub yield_stress: bool,
    /// The model's state fields.
    pub state: &'static [StateField],
}

impl ModelFields {
    /// The fields of a model.
    pub fn of(rheology: &Rheology) -> Self {
        Self {
            sigma_n: rheology.uses_sigma_n(),
            yield_stress: rheology.has_yield_stress(),
            state: rheology.state_fields(),
        }
    }

    /// The names of the particle fields written for the model, in file order.
    pub fn names(&self) -> Vec<&'static str> {
        let on = [
            ("velocity", true),
            ("pressure", true),
            ("density", true),
            ("gamma_dot", true),
            ("viscosity", true),
            ("tau", true),
            ("sigma_n", self.sigma_n),
            ("tau_f_star", self.yield_stress),
            ("eta_t", true),
        ];
        let mut names: Vec<&'static str> =
            on.into_iter().filter_map(|(n, b)| b.then_some(n)).collect();
        names.extend(self.state.iter().filter_map(|f| f.vtu_name));
        names.push("id");
        names
    }
}

/// What a [`Recorder`] must carry over a checkpoint to continue its outputs exactly.
#[derive(Clone, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct RecorderState {
    /// Next snapshot number.
    pub frame: usize,
    /// The time-series rows so far.
    pub rows: Vec<Row>,
    /// Entries of `particles.pvd`: (time, relative file).
    pub particles_pvd: Vec<(f64, String)>,
    /// Entries of `walls.pvd`.
    pub walls_pvd: Vec<(f64, String)>,
    /// Text of each probe file so far: (name, CSV text).
    pub probe_text: Vec<(String, String)>,
    /// Index of the next sample time of each probe.
    pub probe_next: Vec<usize>,
    /// `-sum m g . x` of the first recorded state (J), the zero of `potential_energy_J`.
    pub potential_ref_j: Option<f64>,
    /// The initial front (m), the zero of `flow_distance_m` outside L-flow cases.
    pub front0_m: Option<f64>,
    /// The flow-stop time found so far (s).
    pub flow_stop_time_s: Option<f64>,
}

/// Writes the outputs of one run as it goes.
pub struct Recorder {
    dir: PathBuf,
    vtk: bool,
    particles: PvdSeries,
    walls: PvdSeries,
    walls_move: bool,
    frame: usize,
    /// Rows so far.
    pub rows: Vec<Row>,
    probe_text: Vec<(String, String)>,
    probe_next: Vec<usize>,
    front0: Option<f64>,
    /// First output time at which the flow counts as stopped (s): the flow has started
    /// (distance above 2 dx) and its velocity is below the stop speed.
    pub flow_stop_time_s: Option<f64>,
    potential_ref_j: Option<f64>,
    dimension: usize,
    flow: FlowMeasure,
    columns: Option<(
        Vec<String>,
        std::sync::Arc<dyn crate::measure::StudyColumns>,
    )>,
}

impl Recorder {
    /// Prepares the output folder; `flow` says how `flow_distance_m` and the flow stop are
    /// measured.
    pub fn new<const D: usize>(
        dir: &Path,
        sim: &Simulation<D>,
        flow: FlowMeasure,
    ) -> io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        let vtk = sim.setup.case.output.vtk;
        if vtk {
            std::fs::create_dir_all(dir.join("particles"))?;
            std::fs::create_dir_all(dir.join("walls"))?;
        }
        if !sim.setup.probes.is_empty() {
            std::fs::create_dir_all(dir.join("probes"))?;
        }
        let coords = ["x_m", "y_m", "z_m"];
        let vels = ["vx_m_s", "vy_m_s", "vz_m_s"];
        let header = format!(
            "time_s,{},{},p_Pa\n",
            coords[..D].join(","),
            vels[..D].join(",")
        );
        Ok(Self {
            dir: dir.to_path_buf(),
            vtk,
            particles: PvdSeries::new(),
            walls: PvdSeries::new(),
            walls_move: sim.setup.wall_motion.iter().any(|m| m.is_some()),
            frame: 0,
            rows: Vec::new(),
            probe_text: sim
                .setup
                .probes
                .iter()
                .map(|p| (p.name.clone(), header.clone()))
                .collect(),
            probe_next: vec![0; sim.setup.probes.len()],
            front0: None,
            flow_stop_time_s: None,
            potential_ref_j: None,
            dimension: D,
            flow,
            columns: None,
        })
    }

    /// Adds a study's columns to `timeseries.csv` (after the engine's), measured at every
    /// output from a [`crate::measure::Snapshot`].
    pub fn set_columns(
        &mut self,
        columns: Option<std::sync::Arc<dyn crate::measure::StudyColumns>>,
    ) {
        self.columns = columns.map(|c| (c.names(), c));
    }

    /// The state to store in a checkpoint.
    pub fn state(&self) -> RecorderState {
        RecorderState {
            frame: self.frame,
            rows: self.rows.clone(),
            particles_pvd: self.particles.entries().to_vec(),
            walls_pvd: self.walls.entries().to_vec(),
            probe_text: self.probe_text.clone(),
            probe_next: self.probe_next.clone(),
            potential_ref_j: self.potential_ref_j,
            front0_m: self.front0,
            flow_stop_time_s: self.flow_stop_time_s,
        }
    }

    /// Continues from a checkpointed state: later outputs extend the stored rows, series and
    /// probe files (anything written after the checkpoint is overwritten).
    pub fn restore(&mut self, st: RecorderState) -> io::Result<()> {
        if st.probe_next.len() != self.probe_next.len()
            || st.probe_text.len() != self.probe_text.len()
        {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                "checkpoint: the probes do not match the case",
            ));
        }
        self.frame = st.frame;
        self.rows = st.rows;
        self.particles = PvdSeries::new();
        for (t, f) in &st.particles_pvd {
            self.particles.push(*t, f);
        }
        self.walls = PvdSeries::new();
        for (t, f) in &st.walls_pvd {
            self.walls.push(*t, f);
        }
        self.probe_text = st.probe_text;
        self.probe_next = st.probe_next;
        self.potential_ref_j = st.potential_ref_j;
        self.front0 = st.front0_m;
        self.flow_stop_time_s = st.flow_stop_time_s;
        Ok(())
    }

    /// Whether the flow velocity reached `stop_speed_m_s` at any output so far: a flow stop
    /// needs it (measure::FlowStop); a run without it never flowed.
    pub fn flowed(&self, stop_speed_m_s: f64) -> bool {
        self.rows
            .iter()
            .any(|r| r.flow_velocity_m_s.abs() >= stop_speed_m_s)
    }

    /// The next probe time after `t_s` among all probes (for landing steps on it).
    pub fn next_probe_time<const D: usize>(&self, sim: &Simulation<D>) -> Option<f64> {
        sim.setup
            .probes
            .iter()
            .zip(&self.probe_next)
            .filter_map(|(p, &k)| p.times_s.get(k).copied())
            .fold(None, |a: Option<f64>, t| Some(a.map_or(t, |a| a.min(t))))
    }

    /// Samples probes whose next time has been reached (within 1e-12 s).
    pub fn sample_probes<const D: usize>(
        &mut self,
        sim: &Simulation<D>,
        at_output: bool,
    ) -> io::Result<()> {
        let t = sim.time_s;
        let mut dirty = false;
        for (k, p) in sim.setup.probes.iter().enumerate() {
            let due = if p.times_s.is_empty() {
                at_output
            } else {
                p.times_s
                    .get(self.probe_next[k])
                    .is_some_and(|&pt| t >= pt - 1e-12)
            };
            if !due {
                continue;
            }
            if !p.times_s.is_empty() {
                while p
                    .times_s
                    .get(self.probe_next[k])
                    .is_some_and(|&pt| t >= pt - 1e-12)
                {
                    self.probe_next[k] += 1;
                }
            }
            let text = &mut self.probe_text[k].1;
            for x in &p.points {
                let (v, pr) = match interpolate(sim, x) {
                    Some((v, pr)) => (v.as_slice().to_vec(), pr),
                    None => (vec![f64::NAN; D], f64::NAN),
                };
                let _ = write!(text, "{t:.9e}");
                for c in x.iter() {
                    let _ = write!(text, ",{c:.9e}");
                }
                for c in &v {
                    let _ = write!(text, ",{c:.9e}");
                }
                let _ = writeln!(text, ",{pr:.9e}");
            }
            dirty = true;
        }
        if dirty {
            for (name, text) in &self.probe_text {
                write_atomic(
                    &self.dir.join("probes").join(format!("{name}.csv")),
                    text.as_bytes(),
                )?;
            }
        }
        Ok(())
    }

    /// Records one output time: a time-series row and the snapshots.
    pub fn record<const D: usize>(&mut self, sim: &Simulation<D>) -> io::Result<Row> {
        let b = bulk(sim);
        // One neighbour count for both fronts.
        let counts = neighbour_counts(sim);
        let front_m = front_with(sim, sim.setup.flow_axis, &counts).unwrap_or(f64::NAN);
        let dx = sim.setup.dx;
        let flow_distance_m = match self.flow.origin {
            FlowOrigin::FloorFront {
                face_x_m,
                floor_y_m,
            } => flow_distance_with(sim, face_x_m, floor_y_m, &counts),
            FlowOrigin::InitialFront => {
                let f0 = *self.front0.get_or_insert(front_m);
                front_m - f0
            }
        };
        let (stop_speed, armed_from_s) = (self.flow.stop_speed_m_s, self.flow.armed_from_s);
        let window = FLOW_VELOCITY_WINDOW_S.max(sim.setup.case.output_interval_s);
        let t = sim.time_s;
        let flow_velocity_m_s = self
            .rows
            .iter()
            .rev()
            .find(|r| r.time_s <= t - window + 1e-9)
            .or(self.rows.first())
            .filter(|r| r.time_s < t)
            .map_or(0.0, |r| {
                (flow_distance_m - r.flow_distance_m) / (t - r.time_s)
            });
        let stop = FlowStop {
            stop_speed_m_s: stop_speed,
            started_m: 2.0 * dx,
            armed_from_s: window.max(armed_from_s),
            // Earlier outputs (before the gate rises the flow distance, so the velocity, is 0).
            flowed: self.flowed(stop_speed),
        };
        if self.flow_stop_time_s.is_none() && stop.is_met(t, flow_distance_m, flow_velocity_m_s) {
            self.flow_stop_time_s = Some(t);
        }
        let (mean_tau_f_star_pa, mean_eta_t_pa_s, _) = failed_means(sim, stop_speed);
        let pe_ref = *self.potential_ref_j.get_or_insert(b.potential_j);
        let pe = b.potential_j - pe_ref;
        let stats = sim.solve_stats();
        let row = Row {
            time_s: sim.time_s,
            step: sim.step,
            dt_s: sim.natural_dt.0,
            dt_limit: sim.natural_dt.1.name().to_string(),
            kinetic_energy_j: b.kinetic_energy_j,
            max_speed_m_s: b.max_speed_m_s,
            mass_kg: b.mass_kg,
            front_m,
            flow_distance_m,
            flow_velocity_m_s,
            mean_tau_f_star_pa,
            mean_eta_t_pa_s,
            momentum_kg_m_s: b.momentum_kg_m_s.clone(),
            potential_energy_j: pe,
            total_energy_j: b.kinetic_energy_j + pe,
            viscosity_iterations: stats.viscosity_iterations,
            viscosity_residual: stats.viscosity_residual,
            picard_passes: stats.picard_passes,
            pressure_iterations: stats.pressure_iterations,
            pressure_residual: stats.pressure_residual,
            extra: match &self.columns {
                Some((_, c)) => c.values(&crate::measure::Snapshot::of(sim)),
                None => Vec::new(),
            },
        };
        self.rows.push(row.clone());
        let mut csv = String::with_capacity(160 * (self.rows.len() + 1));
        csv.push_str(&timeseries_header(self.dimension));
        if let Some((names, _)) = &self.columns {
            for n in names {
                csv.push(',');
                csv.push_str(n);
            }
        }
        csv.push('\n');
        // The Fig. 12 means are empty fields when no particle qualifies (NaN in the row).
        let mean = |x: f64| {
            if x.is_nan() {
                String::new()
            } else {
                format!("{x:.9e}")
            }
        };
        for r in &self.rows {
            let _ = write!(
                csv,
                "{:.9e},{},{:.6e},{},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{},{}",
                r.time_s,
                r.step,
                r.dt_s,
                r.dt_limit,
                r.kinetic_energy_j,
                r.max_speed_m_s,
                r.mass_kg,
                r.front_m,
                r.flow_distance_m,
                r.flow_velocity_m_s,
                mean(r.mean_tau_f_star_pa),
                mean(r.mean_eta_t_pa_s)
            );
            for m in &r.momentum_kg_m_s {
                let _ = write!(csv, ",{m:.9e}");
            }
            let _ = write!(
                csv,
                ",{:.9e},{:.9e},{},{:.3e},{},{},{:.3e}",
                r.potential_energy_j,
                r.total_energy_j,
                r.viscosity_iterations,
                r.viscosity_residual,
                r.picard_passes,
                r.pressure_iterations,
                r.pressure_residual
            );
            for x in &r.extra {
                csv.push(',');
                csv.push_str(&mean(*x));
            }
            csv.push('\n');
        }
        write_atomic(&self.dir.join("timeseries.csv"), csv.as_bytes())?;
        if self.vtk {
            self.write_snapshot(sim, &format!("{:06}", self.frame))?;
        }
        self.sample_probes(sim, true)?;
        self.frame += 1;
        Ok(row)
    }

    /// Writes the particle (and, when they move or at the first frame, wall) VTU files.
    pub fn write_snapshot<const D: usize>(
        &mut self,
        sim: &Simulation<D>,
        tag: &str,
    ) -> io::Result<()> {
        let s = &sim.setup;
        let f = &s.fluid;
        let pts: Vec<[f64; 3]> = f.x.iter().map(to_3d).collect();
        let vel: Vec<[f64; 3]> = f.v.iter().map(to_3d).collect();
        let p: Vec<f64> = sim.derived.iter().map(|d| d.p).collect();
        let gd: Vec<f64> = sim.derived.iter().map(|d| d.gamma_dot).collect();
        let visc: Vec<f64> = sim.derived.iter().map(|d| d.viscosity).collect();
        let id: Vec<i32> = f.id.iter().map(|&i| i as i32).collect();
        let mut tau = Vec::with_capacity(f.len());
        let mut yield_stress = Vec::with_capacity(f.len());
        let mut eta_t = Vec::with_capacity(f.len());
        for i in 0..f.len() {
            let r = s
                .rheology
                .response(sim.derived[i].gamma_dot, sim.sigma_n[i], &f.state[i]);
            tau.push(r.tau_pa);
            yield_stress.push(r.yield_stress_pa);
            eta_t.push(r.eta_t_pa_s);
        }
        let model = ModelFields::of(&s.rheology);
        let names = model.names();
        // The model's state fields with a VTU name: reals as Float64, flags as Int32.
        let written: Vec<(&'static str, &StateField)> = model
            .state
            .iter()
            .filter_map(|sf| sf.vtu_name.map(|n| (n, sf)))
            .collect();
        let reals: Vec<Vec<f64>> = written
            .iter()
            .map(|(_, sf)| f.state.iter().map(|st| sf.get(st)).collect())
            .collect();
        let flags: Vec<Vec<i32>> = written
            .iter()
            .map(|(_, sf)| f.state.iter().map(|st| sf.get(st) as i32).collect())
            .collect();
        let state_fields = written.iter().enumerate().map(|(k, (n, sf))| {
            if sf.is_flag() {
                Field::int(n, &flags[k])
            } else {
                Field::scalar(n, &reals[k])
            }
        });
        let fields: Vec<Field<'_>> = [
            Field::vector("velocity", &vel),
            Field::scalar("pressure", &p),
            Field::scalar("density", &f.rho),
            Field::scalar("gamma_dot", &gd),
            Field::scalar("viscosity", &visc),
            Field::scalar("tau", &tau),
            Field::scalar("sigma_n", &sim.sigma_n),
            Field::scalar("tau_f_star", &yield_stress),
            Field::scalar("eta_t", &eta_t),
        ]
        .into_iter()
        .chain(state_fields)
        .chain([Field::int("id", &id)])
        .filter(|f| names.contains(&f.name))
        .collect();
        let rel = format!("particles/particles_{tag}.vtu");
        write_vtu_at_time(&self.dir.join(&rel), sim.time_s, &pts, &fields)?;
        self.particles.push(sim.time_s, &rel);
        self.particles.write(&self.dir.join("particles.pvd"))?;
        if self.walls_move || self.walls.is_empty() {
            let w = &s.walls;
            let wp: Vec<[f64; 3]> = w.x.iter().map(to_3d).collect();
            let wv: Vec<[f64; 3]> = w.v.iter().map(to_3d).collect();
            let wn: Vec<[f64; 3]> = w.normal.iter().map(to_3d).collect();
            let wid: Vec<i32> = w.wall.iter().map(|&k| k as i32).collect();
            let fields = [
                Field::vector("velocity", &wv),
                Field::vector("normal", &wn),
                Field::scalar("depth", &w.depth),
                Field::int("wall", &wid),
            ];
            let rel = format!("walls/walls_{tag}.vtu");
            write_vtu_at_time(&self.dir.join(&rel), sim.time_s, &wp, &fields)?;
            self.walls.push(sim.time_s, &rel);
            self.walls.write(&self.dir.join("walls.pvd"))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::ModelFields;
    use crate::model::rheology::presets::Preset;
    use crate::model::rheology::{newtonian::Newtonian, Rheology};

    /// Water has no yield stress, no sigma_n and no VGM state; Bingham adds its yield stress;
    /// the VGM has every field, in the order of the files before per-model fields.
    #[test]
    fn particle_fields_follow_the_model() {
        let water = ModelFields::of(&Rheology::Newtonian(Newtonian { mu_pa_s: 1e-3 })).names();
        assert_eq!(
            water,
            [
                "velocity",
                "pressure",
                "density",
                "gamma_dot",
                "viscosity",
                "tau",
                "eta_t",
                "id"
            ]
        );
        let bingham = ModelFields::of(&Rheology::Bingham(Preset::Series1.bingham(0.01))).names();
        assert_eq!(bingham.len(), 9);
        assert!(bingham.contains(&"tau_f_star") && !bingham.contains(&"theta"));
        let vgm = ModelFields::of(&Rheology::Vgm(Preset::Series1.vgm())).names();
        assert_eq!(
            vgm,
            [
                "velocity",
                "pressure",
                "density",
                "gamma_dot",
                "viscosity",
                "tau",
                "sigma_n",
                "tau_f_star",
                "eta_t",
                "theta",
                "failed",
                "id"
            ]
        );
    }
}
