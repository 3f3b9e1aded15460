//! The output folder of a run: `timeseries.csv`, `particles.pvd` + `particles/*.vtu`,
//! `walls.pvd` + `walls/*.vtu`, `probes/NAME.csv` and `summary.json`. Every file is written
//! atomically (temp file, then rename), so an interrupted run never leaves a torn file.

use super::atomic::write_atomic;
use super::vtk::{write_vtu_at_time, Field, FieldData, PvdSeries};
use crate::dim::to_3d;
use crate::measure::{bulk, front, interpolate};
use crate::sim::Simulation;
use std::fmt::Write as _;
use std::io;
use std::path::{Path, PathBuf};

/// One row of `timeseries.csv`.
#[derive(Clone, Debug, PartialEq, Default, serde::Serialize)]
pub struct Row {
    /// Simulated time (s).
    pub time_s: f64,
    /// Step count.
    pub step: u64,
    /// The time step of the scheme at this time (s) (before any shortening to land on an
    /// output time).
    pub dt_s: f64,
    /// The limit that sets it: force, courant or viscous.
    pub dt_limit: String,
    /// Kinetic energy (J; J/m in 2D).
    pub kinetic_energy_j: f64,
    /// Largest speed (m/s).
    pub max_speed_m_s: f64,
    /// Total mass (kg; kg/m in 2D).
    pub mass_kg: f64,
    /// Front along the flow axis (m).
    pub front_m: f64,
    /// Implicit scheme, last step: CG iterations of the viscosity solve (0: explicit).
    pub viscosity_iterations: u64,
    /// Implicit scheme, last step: relative residual of the viscosity solve (0: explicit).
    pub viscosity_residual: f64,
    /// Implicit scheme, last step: Picard passes (viscous solves) (0: explicit).
    pub picard_passes: u64,
}

/// Columns of `timeseries.csv`, in order (a public interface: add, never rename).
pub const TIMESERIES_HEADER: &str = "time_s,step,dt_s,dt_limit,kinetic_energy_J,max_speed_m_s,mass_kg,front_m,viscosity_iterations,viscosity_residual,picard_passes";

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
}

impl Recorder {
    /// Prepares the output folder.
    pub fn new<const D: usize>(dir: &Path, sim: &Simulation<D>) -> io::Result<Self> {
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
        })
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
        let stats = sim.solve_stats();
        let row = Row {
            time_s: sim.time_s,
            step: sim.step,
            dt_s: sim.natural_dt.0,
            dt_limit: sim.natural_dt.1.name().to_string(),
            kinetic_energy_j: b.kinetic_energy_j,
            max_speed_m_s: b.max_speed_m_s,
            mass_kg: b.mass_kg,
            front_m: front(sim, sim.setup.flow_axis).unwrap_or(f64::NAN),
            viscosity_iterations: stats.viscosity_iterations,
            viscosity_residual: stats.viscosity_residual,
            picard_passes: stats.picard_passes,
        };
        self.rows.push(row.clone());
        let mut csv = String::with_capacity(64 * (self.rows.len() + 1));
        csv.push_str(TIMESERIES_HEADER);
        csv.push('\n');
        for r in &self.rows {
            let _ = writeln!(
                csv,
                "{:.9e},{},{:.6e},{},{:.9e},{:.9e},{:.9e},{:.9e},{},{:.3e},{}",
                r.time_s,
                r.step,
                r.dt_s,
                r.dt_limit,
                r.kinetic_energy_j,
                r.max_speed_m_s,
                r.mass_kg,
                r.front_m,
                r.viscosity_iterations,
                r.viscosity_residual,
                r.picard_passes
            );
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
        let mut theta = Vec::with_capacity(f.len());
        let mut failed = Vec::with_capacity(f.len());
        for i in 0..f.len() {
            let r = s
                .rheology
                .response(sim.derived[i].gamma_dot, sim.sigma_n[i], &f.state[i]);
            tau.push(r.tau_pa);
            yield_stress.push(r.yield_stress_pa);
            eta_t.push(r.eta_t_pa_s);
            theta.push(f.state[i].theta_rad);
            failed.push(f.state[i].failed as i32);
        }
        let fields = [
            Field {
                name: "velocity",
                data: FieldData::Vector(&vel),
            },
            Field {
                name: "pressure",
                data: FieldData::Scalar(&p),
            },
            Field {
                name: "density",
                data: FieldData::Scalar(&f.rho),
            },
            Field {
                name: "gamma_dot",
                data: FieldData::Scalar(&gd),
            },
            Field {
                name: "viscosity",
                data: FieldData::Scalar(&visc),
            },
            Field {
                name: "tau",
                data: FieldData::Scalar(&tau),
            },
            Field {
                name: "sigma_n",
                data: FieldData::Scalar(&sim.sigma_n),
            },
            Field {
                name: "tau_f_star",
                data: FieldData::Scalar(&yield_stress),
            },
            Field {
                name: "eta_t",
                data: FieldData::Scalar(&eta_t),
            },
            Field {
                name: "theta",
                data: FieldData::Scalar(&theta),
            },
            Field {
                name: "failed",
                data: FieldData::Int(&failed),
            },
            Field {
                name: "id",
                data: FieldData::Int(&id),
            },
        ];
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
                Field {
                    name: "velocity",
                    data: FieldData::Vector(&wv),
                },
                Field {
                    name: "normal",
                    data: FieldData::Vector(&wn),
                },
                Field {
                    name: "depth",
                    data: FieldData::Scalar(&w.depth),
                },
                Field {
                    name: "wall",
                    data: FieldData::Int(&wid),
                },
            ];
            let rel = format!("walls/walls_{tag}.vtu");
            write_vtu_at_time(&self.dir.join(&rel), sim.time_s, &wp, &fields)?;
            self.walls.push(sim.time_s, &rel);
            self.walls.write(&self.dir.join("walls.pvd"))?;
        }
        Ok(())
    }
}
