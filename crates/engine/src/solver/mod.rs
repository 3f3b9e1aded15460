//! The solver state and its time step. A step reads like the paper's pipeline: walls move ->
//! neighbour lists (rebuilt when needed) -> force evaluation (EOS, strain rate, rheology,
//! continuity, momentum; [`Simulation::evaluate`]) -> time step (Eqs. 24-25 + viscous limit)
//! -> the integrator of `sph.scheme` moves the particles ([`integrators`]; the
//! predictor-corrector of Eqs. 21-23 evaluates the forces again at `n+1/2`) -> rheology state
//! update (Eq. 26) -> health checks. The building blocks every integrator composes are in
//! [`step`].

use crate::base::dim::Vector;
use crate::base::kernel::Kernel;
use crate::forces::free_surface::{free_surface, Moments};
use crate::forces::{
    gather_strain_neighbours, momentum, strain_and_stress, wall_pressure, ForceContext,
    ForceScratch,
};
use crate::particles::neighbours::{CellGrid, NeighbourList};
use crate::particles::{reorder, Derived};
use crate::setup::Setup;
use crate::solver::implicit::SolveStats;
use crate::solver::integrators::{Detached, Integrator, Treatment, Treatments};
use crate::solver::step::{Reorder, StepStart};
use crate::solver::timestep::{choose, limits, DtLimit, Limits};
use rayon::prelude::*;
use std::fmt;

/// Why a run stopped early.
#[derive(Clone, Debug, PartialEq)]
pub struct Divergence {
    /// What tripped.
    pub what: String,
    /// Particle id (original index), if one particle is to blame.
    pub particle: Option<u32>,
    /// Its position (m).
    pub position: Option<Vec<f64>>,
    /// Simulated time (s).
    pub time_s: f64,
    /// Step.
    pub step: u64,
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "run diverged at t = {:.6e} s (step {}): {}",
            self.time_s, self.step, self.what
        )?;
        if let Some(p) = self.particle {
            write!(f, " (particle {p}")?;
            if let Some(x) = &self.position {
                write!(f, " at {x:?} m")?;
            }
            write!(f, ")")?;
        }
        Ok(())
    }
}

impl std::error::Error for Divergence {}

pub use params::{HealthBounds, SolverParams};

/// The solver: particles, neighbour search, scratch, clock.
pub struct Simulation<const D: usize> {
    /// The resolved case, with the particles.
    pub setup: Setup<D>,
    /// Per-particle results of the first pass of the last force evaluation.
    pub derived: Vec<Derived<D>>,
    /// Accelerations of the last force evaluation (m/s^2).
    pub acc: Vec<Vector<D>>,
    pub(crate) xsph: Vec<Vector<D>>,
    shift: Vec<Vector<D>>,
    scratch: ForceScratch<D>,
    /// Normal stress on the shear plane per particle (Pa).
    pub sigma_n: Vec<f64>,
    grid_f: CellGrid<D>,
    grid_w: CellGrid<D>,
    /// Neighbour lists: the fluid neighbours of each fluid particle,
    pub(crate) fluid_fluid: NeighbourList,
    /// the wall neighbours of each fluid particle,
    pub(crate) fluid_wall: NeighbourList,
    /// and the fluid neighbours of each wall particle.
    pub(crate) wall_fluid: NeighbourList,
    /// Pressure (Pa) and density (kg/m^3) of each wall particle.
    pub wall_p: Vec<(f64, f64)>,
    x_ref: Vec<Vector<D>>,
    wx_ref: Vec<Vector<D>>,
    pub(crate) start: StepStart<D>,
    list_radius: f64,
    skin: f64,
    /// Simulated time (s).
    pub time_s: f64,
    /// Steps taken.
    pub step: u64,
    /// Last time step (s).
    pub dt_s: f64,
    /// What set the last time step.
    pub dt_limit: DtLimit,
    /// The step the scheme chose before landing on an output time (s), and its limit.
    pub natural_dt: (f64, DtLimit),
    /// Limits of the last step (s).
    pub last_limits: Limits,
    /// Force evaluations so far.
    pub force_evals: u64,
    /// Neighbour-list rebuilds so far.
    pub rebuilds: u64,
    /// Health bounds.
    pub bounds: HealthBounds,
    /// Fluid particles and their mass (kg) at the start ([`Self::removed`]).
    initial_fluid: (usize, f64),
    /// The time integrator of `sph.scheme` ([`integrators`]), with its own state.
    integrator: Box<dyn Integrator<D>>,
    /// Which forces the integrator solves for itself (its [`Integrator::treatments`]).
    treatments: Treatments,
    /// Which fluid particles are at a free surface, at the last force evaluation
    /// (`sph.tension = "clip-surface"` only; empty otherwise).
    pub(crate) surface: Vec<bool>,
}

impl<const D: usize> Simulation<D> {
    /// Binds a resolved case to a solver.
    pub fn new(setup: Setup<D>) -> Result<Self, String> {
        let n = setup.fluid.len();
        let h = setup.kernel.smoothing_length();
        let skin = setup.params.skin_over_h * h;
        let list_radius = setup.kernel.support_radius() + skin;
        let grid_f = CellGrid::new(&setup.domain, list_radius)?;
        let grid_w = CellGrid::new(&setup.domain, list_radius)?;
        let integrator = integrators::build::<D>(&setup.params);
        let treatments = integrator.treatments();
        let mut sim = Self {
            derived: vec![Derived::default(); n],
            acc: vec![Vector::<D>::zeros(); n],
            xsph: vec![Vector::<D>::zeros(); n],
            shift: vec![Vector::<D>::zeros(); n],
            scratch: ForceScratch::default(),
            sigma_n: vec![0.0; n],
            grid_f,
            grid_w,
            fluid_fluid: NeighbourList::default(),
            fluid_wall: NeighbourList::default(),
            wall_fluid: NeighbourList::default(),
            wall_p: vec![(0.0, 0.0); setup.walls.len()],
            x_ref: Vec::new(),
            wx_ref: Vec::new(),
            start: StepStart::default(),
            list_radius,
            skin,
            time_s: 0.0,
            step: 0,
            dt_s: 0.0,
            dt_limit: DtLimit::Courant,
            natural_dt: (0.0, DtLimit::Courant),
            last_limits: Limits {
                force_s: f64::INFINITY,
                courant_s: f64::INFINITY,
                viscous_s: f64::INFINITY,
                acoustic_s: f64::INFINITY,
            },
            force_evals: 0,
            rebuilds: 0,
            bounds: setup.params.health,
            initial_fluid: (n, setup.fluid.mass.iter().sum()),
            integrator,
            treatments,
            surface: Vec::new(),
            setup,
        };
        sim.rebuild(Reorder::SortByCell);
        sim.update_sigma_n();
        sim.evaluate();
        let (dt, lim) = sim.dt_from(&sim.current_limits());
        sim.dt_s = dt;
        sim.dt_limit = lim;
        sim.natural_dt = (dt, lim);
        Ok(sim)
    }

    /// Number of fluid particles.
    pub fn n_fluid(&self) -> usize {
        self.setup.fluid.len()
    }

    /// Which fluid particles were at a free surface at the last pressure evaluation
    /// (`forces::free_surface`), with `sph.tension = "clip-surface"`; empty otherwise.
    pub fn free_surface_flags(&self) -> &[bool] {
        &self.surface
    }

    /// The fluid-fluid neighbour lists (radius support + skin).
    pub fn fluid_neighbours(&self) -> &NeighbourList {
        &self.fluid_fluid
    }

    /// The fluid cell grid (binned at the last rebuild).
    pub fn fluid_grid(&self) -> &CellGrid<D> {
        &self.grid_f
    }

    /// Rebuilds the neighbour lists at the current positions (sorting the particles by cell
    /// first with [`Reorder::SortByCell`]) and takes them as the Verlet reference.
    pub fn rebuild(&mut self, reorder: Reorder) {
        let s = &mut self.setup;
        if reorder == Reorder::SortByCell {
            // Sort particles by cell for memory locality (deterministic counting sort).
            self.grid_f.bin(&s.fluid.x);
            let order: Vec<u32> = self.grid_f.sorted().to_vec();
            s.fluid.permute(&order);
            crate::particles::reorder(&mut self.sigma_n, &order);
        }
        self.grid_f.bin(&s.fluid.x);
        self.fluid_fluid
            .build(&self.grid_f, &s.fluid.x, &s.fluid.x, self.list_radius, true);
        self.grid_w.bin(&s.walls.x);
        self.fluid_wall.build(
            &self.grid_w,
            &s.walls.x,
            &s.fluid.x,
            self.list_radius,
            false,
        );
        self.wall_fluid.build(
            &self.grid_f,
            &s.fluid.x,
            &s.walls.x,
            self.list_radius,
            false,
        );
        self.x_ref.clear();
        self.x_ref.extend_from_slice(&s.fluid.x);
        self.wx_ref.clear();
        self.wx_ref.extend_from_slice(&s.walls.x);
        self.rebuilds += 1;
    }

    /// Names every field of the solver state, for the checkpoint ([`crate::io::checkpoint`]):
    /// the destructuring below has no `..`, so a field added to [`Simulation`] does not
    /// compile until it is sorted here into what a checkpoint stores or what the next step
    /// recomputes before reading it. Returns the Verlet reference positions (stored).
    pub(crate) fn checkpointed_reference(&self) -> (&[Vector<D>], &[Vector<D>]) {
        let Simulation {
            // Stored: the particle arrays and wall positions (checkpoint::capture), the case.
            setup: _,
            // Stored: the last force evaluation's per-particle results, sigma_n, the clock.
            derived: _,
            sigma_n: _,
            time_s: _,
            step: _,
            dt_s: _,
            dt_limit: _,
            natural_dt: _,
            last_limits: _,
            force_evals: _,
            rebuilds: _,
            // Stored: the Verlet reference the lists are rebuilt from.
            x_ref,
            wx_ref,
            // Rebuilt on resume from the stored reference positions.
            grid_f: _,
            grid_w: _,
            fluid_fluid: _,
            fluid_wall: _,
            wall_fluid: _,
            // Recomputed by the first force evaluation of the next step before they are read.
            acc: _,
            xsph: _,
            shift: _,
            scratch: _,
            wall_p: _,
            start: _,
            integrator: _,
            treatments: _,
            surface: _,
            // From the case.
            list_radius: _,
            skin: _,
            bounds: _,
            initial_fluid: _,
        } = self;
        (x_ref, wx_ref)
    }

    /// The positions (fluid, walls) the neighbour lists were last built from: the Verlet
    /// reference of [`lists_stale`](Self::lists_stale). Stored in checkpoints.
    pub fn list_reference(&self) -> (&[Vector<D>], &[Vector<D>]) {
        (&self.x_ref, &self.wx_ref)
    }

    /// Rebuilds the cell grids and neighbour lists from the given reference positions, without
    /// reordering particles, and keeps them as the Verlet reference (resuming from a
    /// checkpoint: the lists are then exactly those the interrupted run had, and go stale at
    /// the same steps). The current positions are left as they are.
    pub fn rebuild_lists_from(
        &mut self,
        x_ref: Vec<Vector<D>>,
        wx_ref: Vec<Vector<D>>,
    ) -> Result<(), String> {
        if x_ref.len() != self.setup.fluid.len() || wx_ref.len() != self.setup.walls.len() {
            return Err("reference positions do not match the particle counts".into());
        }
        let x = std::mem::replace(&mut self.setup.fluid.x, x_ref);
        let wx = std::mem::replace(&mut self.setup.walls.x, wx_ref);
        self.rebuild(Reorder::KeepOrder);
        self.setup.fluid.x = x;
        self.setup.walls.x = wx;
        Ok(())
    }

    pub(crate) fn lists_stale(&self) -> bool {
        let dom = &self.setup.domain;
        let maxd = |a: &[Vector<D>], b: &[Vector<D>]| {
            a.par_iter()
                .zip(b.par_iter())
                .with_max_len(crate::base::parallel::STREAM_CHUNK)
                .map(|(x, y)| dom.displacement(x, y).norm_squared())
                .reduce(|| 0.0, f64::max)
                .sqrt()
        };
        let df = maxd(&self.setup.fluid.x, &self.x_ref);
        let dw = if self.setup.wall_motion.iter().any(|m| m.is_some()) {
            maxd(&self.setup.walls.x, &self.wx_ref)
        } else {
            0.0
        };
        // Two particles approach by at most df + max(df, dw).
        df + df.max(dw) > self.skin
    }

    /// Recomputes sigma_n per particle (only for rheologies that use it).
    pub fn update_sigma_n(&mut self) {
        if self.setup.rheology.uses_sigma_n() {
            let mut out = std::mem::take(&mut self.sigma_n);
            let s = &self.setup;
            let input = crate::forces::sigma_n::SigmaNInput {
                fluid: &s.fluid,
                gravity: s.gravity,
                domain: &s.domain,
                dx: s.dx,
                rho0_kg_m3: s.eos.rho0_kg_m3,
                kernel: &s.kernel,
                neighbours: &self.fluid_fluid,
                derived: &self.derived,
                table2_pa: crate::model::rheology::SigmaNMode::table2_pa(&s.rheology),
            };
            crate::forces::sigma_n::compute(&input, s.params.sigma_n, &mut out);
            self.sigma_n = out;
        }
    }

    /// Places moving walls at time `t_s`.
    pub(crate) fn move_walls(&mut self, t_s: f64) {
        let s = &mut self.setup;
        if s.wall_motion.iter().all(|m| m.is_none()) {
            return;
        }
        s.walls.a.resize(s.walls.len(), Vector::<D>::zeros());
        // Each wall's law once (a repeated segment law searches its segments), then its
        // particles.
        let states: Vec<Option<[Vector<D>; 3]>> = s
            .wall_motion
            .iter()
            .map(|m| {
                m.as_ref().map(|m| {
                    [
                        m.displacement(t_s),
                        m.velocity_at(t_s),
                        m.acceleration_at(t_s),
                    ]
                })
            })
            .collect();
        for w in 0..s.walls.len() {
            if let Some([d, v, a]) = states[s.walls.wall[w] as usize] {
                s.walls.x[w] = s.walls.x0[w] + d;
                s.walls.v[w] = v;
                s.walls.a[w] = a;
            }
        }
    }

    /// One force evaluation at the current state (both passes): pressure, strain rate,
    /// rheology, continuity rate and accelerations in `derived` and the accelerations. Public
    /// for tests and diagnostics that set a state and read the rates.
    pub fn evaluate(&mut self) {
        self.flag_free_surface();
        let s = &self.setup;
        let dt_s = if self.dt_s > 0.0 {
            self.dt_s
        } else {
            f64::INFINITY
        };
        let ctx = ForceContext {
            surface: &self.surface,
            ..force_context(s, s.params.viscous_operator, dt_s, self.treatments)
        };
        let sc = &mut self.scratch;
        sc.resize(s.fluid.len(), self.fluid_fluid.pairs());
        gather_strain_neighbours(&s.fluid, &mut sc.strain);
        strain_and_stress(
            &ctx,
            &s.fluid,
            &sc.strain,
            &self.sigma_n,
            &s.walls,
            &self.fluid_fluid,
            &self.fluid_wall,
            &mut self.derived,
            &mut sc.momentum,
            &mut sc.pair,
        );
        wall_pressure(
            &ctx,
            &s.fluid,
            &self.derived,
            &s.walls,
            &self.wall_fluid,
            &mut self.wall_p,
        );
        momentum(
            &ctx,
            &s.fluid,
            &s.walls,
            &self.fluid_fluid,
            &self.fluid_wall,
            &self.derived,
            &sc.momentum,
            &sc.pair,
            &self.wall_p,
            &mut self.acc,
            &mut self.xsph,
        );
        self.force_evals += 1;
    }

    /// The neighbour sums of the free-surface test and the shifting at the current positions
    /// (`forces::free_surface::Moments`).
    fn moments(&self) -> Moments<'_, D> {
        let s = &self.setup;
        Moments {
            kernel: &s.kernel,
            domain: &s.domain,
            dx: s.dx,
            fluid: &s.fluid,
            walls: &s.walls,
            fluid_fluid: &self.fluid_fluid,
            fluid_wall: &self.fluid_wall,
        }
    }

    /// `sph.tension = "clip-surface"`: flags the free-surface particles at the current
    /// positions (`forces::free_surface`) for the pressures taken next; nothing otherwise.
    pub(crate) fn flag_free_surface(&mut self) {
        if !self.setup.params.surface_clip {
            return;
        }
        let mut flags = std::mem::take(&mut self.surface);
        free_surface(&self.moments(), &mut flags);
        self.surface = flags;
    }

    /// The time step of Eqs. 24-25 (and the viscous limit of the explicit scheme) at the
    /// current state, capped by `sph.max_dt_s`, and the limit that set it.
    pub fn next_dt(&self) -> (f64, DtLimit) {
        self.dt_from(&self.current_limits())
    }

    /// The step of the same rule as [`Self::next_dt`] if the particles also moved at
    /// `speed_m_s`: the speed is added to the one that sets the Courant limit of Eq. 25
    /// (`c + mu_max`) or, with the implicit pressure, the velocity limit (`|v| + sqrt(|p| / rho)`);
    /// the force, viscous and acoustic limits and `sph.max_dt_s` as they are. `rheosph check`
    /// brackets its estimate of the steps with it.
    pub fn dt_at_speed(&self, speed_m_s: f64) -> (f64, DtLimit) {
        let mut l = self.current_limits();
        let h = self.setup.kernel.smoothing_length();
        l.courant_s = h / (h / l.courant_s + speed_m_s.max(0.0));
        self.dt_from(&l)
    }

    /// Whether the pressure is integrated implicitly (`scheme = "implicit"` with
    /// `sph.implicit.pressure = "implicit"`).
    pub fn pressure_implicit(&self) -> bool {
        self.treatments.pressure == Treatment::Implicit
    }

    /// Which forces the integrator solves for itself.
    pub fn treatments(&self) -> Treatments {
        self.treatments
    }

    /// Advances one step, never past `t_max_s`, with the integrator of `sph.scheme`. On a
    /// failed solve or health check the state is rolled back to the start of the step (the
    /// last good state) and the divergence returned.
    pub fn step(&mut self, t_max_s: f64) -> Result<(), Divergence> {
        let mut integrator = std::mem::replace(&mut self.integrator, Box::new(Detached));
        let out = integrator.step(self, t_max_s);
        self.integrator = integrator;
        out
    }

    pub(crate) fn dt_from(&self, lim: &Limits) -> (f64, DtLimit) {
        let (dt, mut which) = choose(lim, self.setup.params.cfl);
        if which == DtLimit::Courant && self.pressure_implicit() {
            which = DtLimit::Velocity;
        }
        match self.setup.params.max_dt_s {
            Some(cap) if dt > cap => (cap, DtLimit::Max),
            _ => (dt, which),
        }
    }

    pub(crate) fn current_limits(&self) -> Limits {
        let s = &self.setup;
        let mut l = limits(
            s.kernel.smoothing_length(),
            s.params.viscous_dt_factor,
            &self.acc,
            &self.derived,
            &s.fluid.rho,
        );
        if self.treatments.viscosity == Treatment::Implicit {
            // The viscous force is implicit: no viscous diffusion limit.
            l.viscous_s = f64::INFINITY;
        }
        if self.pressure_implicit() {
            // The pressure is implicit: the Courant limit of Eq. 25 without the sound speed,
            // h / max |v| over the fluid and the moving walls. The pressure's geometric
            // stiffness (the pressure force of Eq. 10 changes with the particle spacing at
            // fixed p) is explicit: its speed sqrt(|p| / rho) joins the flow speed
            // (docs/equations.md section 13). One pass also gives the largest sound speed.
            let (vf, cmax) = s
                .fluid
                .v
                .par_iter()
                .zip(self.derived.par_iter())
                .zip(s.fluid.rho.par_iter())
                .map(|((v, d), &r)| (v.norm() + (d.p.abs() / r).sqrt(), d.c))
                .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
            let vw = s.walls.v.iter().map(|v| v.norm()).fold(0.0, f64::max);
            let vmax = vf.max(vw);
            let h = s.kernel.smoothing_length();
            l.courant_s = if vmax > 0.0 { h / vmax } else { f64::INFINITY };
            // The artificial viscosity of Eq. 12 stays explicit: it acts as a kinematic
            // viscosity alpha h c / 8 (Monaghan 2005), so the diffusion limit 0.125 h^2 / nu
            // gives h / (alpha c).
            let alpha = s.params.alpha;
            if cmax > 0.0 {
                if alpha > 0.0 {
                    l.viscous_s = l.viscous_s.min(h / (alpha * cmax));
                }
                // The acoustic Courant number c dt / h: backward Euler damps the pressure waves
                // it resolves poorly, and the L-flow departs from the explicit run when it
                // exceeds about 0.5 (docs/equations.md section 13).
                l.acoustic_s = s.params.implicit.acoustic_courant * h / cmax;
            }
        }
        l
    }

    /// The pressure (Pa) of the last implicit pressure solve, per fluid particle in the current
    /// order (`None` without the implicit pressure or before its first step).
    pub fn last_pressure_solution(&self) -> Option<&[f64]> {
        self.integrator.pressure_solution()
    }

    /// Kernel factors of the fluid-fluid pairs of the last force evaluation (aligned with the
    /// fluid-fluid lists).
    pub(crate) fn force_pairs(&self) -> &[crate::forces::PairTerms] {
        &self.scratch.pair
    }

    /// Iterations and residuals of the last step's solves (zeros for the explicit scheme).
    pub fn solve_stats(&self) -> SolveStats {
        self.integrator.solve_stats()
    }

    pub(crate) fn divergence(&self, what: String, particle: Option<usize>) -> Divergence {
        let f = &self.setup.fluid;
        Divergence {
            what,
            particle: particle.map(|i| f.id[i]),
            position: particle.map(|i| f.x[i].as_slice().to_vec()),
            time_s: self.time_s,
            step: self.step,
        }
    }

    /// Cheap per-step checks: finite values, density band, particles inside the domain.
    pub fn check_health(&self) -> Result<(), Divergence> {
        let f = &self.setup.fluid;
        let rho0 = self.setup.eos.rho0_kg_m3;
        let (lo, hi) = self.bounds.density_ratio;
        let dom = &self.setup.domain;
        let finite = |i: usize| {
            f.x[i].iter().all(|c| c.is_finite())
                && f.v[i].iter().all(|c| c.is_finite())
                && f.rho[i].is_finite()
        };
        let bad = (0..f.len())
            .into_par_iter()
            .with_max_len(crate::base::parallel::STREAM_CHUNK)
            .find_first(|&i| {
                !finite(i)
                    || !(lo..=hi).contains(&(f.rho[i] / rho0))
                    || (!self.bounds.remove_leaving && !dom.contains(&f.x[i]))
            });
        if let Some(i) = bad {
            let r = f.rho[i] / rho0;
            let what = if !finite(i) {
                "non-finite position, velocity or density".to_string()
            } else if !(lo..=hi).contains(&r) {
                format!("density ratio rho/rho0 = {r:.4} outside the band [{lo}, {hi}]")
            } else {
                "particle left the domain".to_string()
            };
            return Err(self.divergence(what, Some(i)));
        }
        if self.bounds.remove_leaving {
            // The particles outside now (removed at the end of this step) and those removed
            // before; only a step that takes particles out can cross the bound.
            let (out_n, out_kg) = (0..f.len())
                .filter(|&i| !dom.contains(&f.x[i]))
                .fold((0usize, 0.0), |(n, m), i| (n + 1, m + f.mass[i]));
            if out_n > 0 {
                let (n0, m0) = self.initial_fluid;
                let (removed_n, removed_kg) = self.removed();
                let share = (removed_kg + out_kg) / m0.max(f64::MIN_POSITIVE);
                if share > self.bounds.removed_mass_fraction_max {
                    return Err(self.divergence(
                        format!(
                            "{:.2} % of the fluid's mass has left the domain ({} of {n0} particles so far), over health.removed_mass_fraction_max = {}",
                            100.0 * share,
                            removed_n + out_n,
                            self.bounds.removed_mass_fraction_max
                        ),
                        None,
                    ));
                }
            }
        }
        Ok(())
    }

    /// Resizes the per-particle arrays a step recomputes before reading (resuming a run that
    /// has removed particles).
    pub(crate) fn resize_step_arrays(&mut self, n: usize) {
        self.acc.resize(n, Vector::<D>::zeros());
        self.xsph.resize(n, Vector::<D>::zeros());
        self.shift.resize(n, Vector::<D>::zeros());
    }

    /// The fluid particles taken out of the run so far (`health.leaving_domain = "remove"`):
    /// their count and mass (kg).
    pub fn removed(&self) -> (usize, f64) {
        let (n0, m0) = self.initial_fluid;
        let m: f64 = self.setup.fluid.mass.iter().sum();
        (n0 - self.setup.fluid.len(), (m0 - m).max(0.0))
    }

    /// Takes the fluid particles outside the domain out of the run (`health.leaving_domain =
    /// "remove"`), keeping the order of the others, and rebuilds the lists. True if any was.
    fn remove_leaving(&mut self) -> bool {
        let dom = &self.setup.domain;
        let f = &self.setup.fluid;
        if f.x.iter().all(|x| dom.contains(x)) {
            return false;
        }
        let keep: Vec<u32> = (0..f.len() as u32)
            .filter(|&i| dom.contains(&f.x[i as usize]))
            .collect();
        self.setup.fluid.permute(&keep);
        reorder(&mut self.sigma_n, &keep);
        reorder(&mut self.derived, &keep);
        reorder(&mut self.acc, &keep);
        reorder(&mut self.xsph, &keep);
        reorder(&mut self.shift, &keep);
        self.rebuild(Reorder::SortByCell);
        true
    }
}

pub mod integrators;
#[cfg(test)]
mod option_tests;
pub mod params;
pub mod step;
pub mod timestep;
pub use integrators::implicit;

/// The force context of a force evaluation: the setup's models and parameters, with the
/// viscous operator, the time step and how viscosity and pressure are integrated.
pub(crate) fn force_context<const D: usize>(
    s: &Setup<D>,
    viscous: crate::forces::ViscousOperator,
    dt_s: f64,
    treatments: Treatments,
) -> ForceContext<'_, D> {
    ForceContext {
        kernel: &s.kernel,
        eos: &s.eos,
        rheology: &s.rheology,
        domain: &s.domain,
        gravity: s.gravity,
        alpha: s.params.alpha,
        xsph_epsilon: s.params.xsph_epsilon,
        repulsive: s.repulsive,
        wall_conditions: &s.wall_conditions,
        dx: s.dx,
        viscous,
        dt_s,
        viscous_explicit: treatments.viscosity == Treatment::Explicit,
        pressure_explicit: treatments.pressure == Treatment::Explicit,
        wall_projection: s.params.wall_pressure_projection,
        wall_pressure: s.params.wall_pressure,
        gradient_correction: s.params.shear_rate_correction,
        density_diffusion: s.params.density_diffusion,
        viscosity_mean: s.params.viscosity_mean,
        artificial_pressure: s.artificial_pressure,
        surface: &[],
    }
}
