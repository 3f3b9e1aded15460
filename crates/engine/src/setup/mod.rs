//! From a case file to a ready-to-run simulation: validates every value (all problems reported
//! at once, each naming its key), fills fluid blocks on the lattice, builds walls, resolves
//! the sound speed, the repulsive strength and the domain.
//!
//! Documented defaults (see `docs/equations.md`):
//! - `c0 = 10 max(U, sqrt(2 g H))` (H: the tallest fluid block along gravity, U: the expected
//!   speed) keeps density variations near 1 % (Monaghan 1994);
//! - repulsive strength `D = max(5 g H, U^2, (c0/10)^2)` (Monaghan 1994: D of the order of the
//!   square of the largest velocity, 5 g H for dam breaks), `r0 = dx`, `p1 = 12`, `p2 = 4`;
//! - domain: the bounding box of fluid and walls enlarged by a quarter of its size plus 4 h.

use crate::base::dim::Vector;
use crate::base::kernel::CubicSpline;
use crate::case::{Axis, Case, CaseError};
use crate::forces::artificial_pressure::ArtificialPressure;
use crate::model::eos::Tait;
use crate::model::rheology::Rheology;
use crate::model::walls::motion::Motion;
use crate::model::walls::repulsive::Repulsive;
use crate::model::walls::{build_walls_in, WallCondition};
use crate::particles::neighbours::Domain;
use crate::particles::{Fluid, Walls};
use checks::Problems;
use std::path::Path;

/// A resolved line probe.
#[derive(Clone, Debug, PartialEq)]
pub struct Probe<const D: usize> {
    /// File stem.
    pub name: String,
    /// Sample points (m).
    pub points: Vec<Vector<D>>,
    /// Sample times (s), sorted; empty: every output.
    pub times_s: Vec<f64>,
}

/// Everything resolved from a case, before particles are bound to a solver.
#[derive(Clone, Debug)]
pub struct Setup<const D: usize> {
    /// The case (a study's sections, such as `[lflow]`, already expanded into fluid blocks and
    /// walls by the study).
    pub case: Case,
    /// The solver's parameters, resolved from the case.
    pub params: crate::solver::params::SolverParams,
    /// dx (m).
    pub dx: f64,
    /// The kernel.
    pub kernel: CubicSpline<D>,
    /// The equation of state.
    pub eos: Tait,
    /// The material.
    pub rheology: Rheology,
    /// The material's own slip law (its `[material]` slip keys or preset), the condition of the
    /// `murata-material` walls; None: the material gives none.
    pub material_slip: Option<WallCondition>,
    /// Body force (m/s^2).
    pub gravity: Vector<D>,
    /// Simulation box.
    pub domain: Domain<D>,
    /// Fluid particles.
    pub fluid: Fluid<D>,
    /// Wall particles.
    pub walls: Walls<D>,
    /// Condition per wall entry.
    pub wall_conditions: Vec<WallCondition>,
    /// Motion per wall entry.
    pub wall_motion: Vec<Option<Motion<D>>>,
    /// Repulsive force.
    pub repulsive: Repulsive,
    /// The artificial pressure (`sph.artificial_pressure`).
    pub artificial_pressure: ArtificialPressure,
    /// Probes.
    pub probes: Vec<Probe<D>>,
    /// Axis of `front_m`.
    pub flow_axis: usize,
    /// Tallest fluid column along gravity (m).
    pub fluid_height_m: f64,
}

/// Checks the dimension key; the caller dispatches on it.
pub fn dimension_of(case: &Case, file: &Path) -> Result<usize, CaseError> {
    match case.dimension {
        2 | 3 => Ok(case.dimension),
        d => Err(CaseError {
            file: file.to_path_buf(),
            problems: vec![format!("key `dimension` = {d}: must be 2 or 3")],
        }),
    }
}

impl<const D: usize> Setup<D> {
    /// Validates and resolves a case; every problem found is reported. The steps, in order:
    /// the single keys ([`checks::key_ranges`]), the material, the fluid blocks, c0 and the
    /// repulsive strength, the walls, the lattice fill, the domain, the probes; only then are
    /// the problems returned, all at once (so the function reads as that list of steps).
    pub fn new(case: &Case, file: &Path) -> Result<Self, CaseError> {
        let mut problems = Problems { list: Vec::new() };
        let invalid = |problems: Vec<String>| CaseError {
            file: file.to_path_buf(),
            problems,
        };
        let dx = case.dx_m;
        checks::key_ranges::<D>(case, &mut problems);
        let gravity = problems.vector::<D>("gravity_m_s2", &case.gravity_m_s2, "m/s^2");
        let flow_axis = flow_axis_of::<D>(case, &mut problems);
        let lattice_origin = match &case.lattice_origin_m {
            Some(v) => problems.vector::<D>("lattice_origin_m", v, "m"),
            None => Some(Vector::<D>::zeros()),
        };
        let (rheology, rho0, material_slip) = material_of(case, &mut problems);
        check_fluid_given(case, &mut problems);
        // One message per cause: a bad dx_m makes every check that counts or places
        // particles meaningless (the lattice, the sound speed from the fluid's height, the
        // domain's cells), so the problems of the single keys are all that is reported.
        if !(dx > 0.0 && dx.is_finite()) {
            return Err(invalid(problems.list));
        }
        let (blocks, block_boxes) = fluid_blocks::<D>(case, dx, &mut problems);
        // Far too many fluid particles for the ids or the memory: the walls, the lattice and
        // the domain at this dx are not built, and their checks would only repeat the cause.
        if let Some((k, m)) =
            checks::memory_fluid::<D>(case, checks::estimate_fluid_particles::<D>(case))
        {
            problems.push(&k, m);
            return Err(invalid(problems.list));
        }
        let base_dir = file.parent().unwrap_or(Path::new(""));
        let shape_fills = fluid_shape_fills::<D>(case, dx, lattice_origin, base_dir, &mut problems);
        let g = gravity.unwrap_or_else(Vector::<D>::zeros);
        let (up, gnorm) = up_of(&g);
        let fluid_height_m = fluid_height::<D>(&blocks, &shape_fills, &up, gnorm);
        // c0 not derivable because gravity or every block is already refused: that problem
        // is the cause, reported once.
        let follows = gravity.is_none() || (blocks.is_empty() && !case.fluid.is_empty());
        let (c0, rep_d) =
            sound_speed_and_repulsion(case, gnorm, fluid_height_m, follows, &mut problems);
        let h = case.h_over_dx * dx;
        let material_ok = rheology.is_some();
        let walls = WallSetup::<D>::of(
            case,
            file,
            lattice_origin,
            material_slip,
            material_ok,
            &mut problems,
        );
        let eos = eos_of(case, rho0, c0);
        let lattice = LatticeFill {
            origin: lattice_origin,
            dx,
            up,
            gnorm,
            rho0,
            // The shapes' particles are counted with the walls for the memory check.
            n_walls: walls.particles.len()
                + shape_fills.iter().map(|s| s.nodes.len()).sum::<usize>(),
        };
        let fills = (blocks.as_slice(), shape_fills.as_slice());
        let fluid =
            fluid_particles::<D>(case, fills, lattice, &eos, rheology.as_ref(), &mut problems);
        // The domain and its checks need the walls: where they could not be built, the
        // domain's problems would follow from theirs.
        if !walls.built {
            let _ = probes::<D>(case, &mut problems);
            return Err(invalid(problems.list));
        }
        let domain = checked_domain::<D>(case, &block_boxes, &fluid, &walls, &mut problems);
        let probes = probes::<D>(case, &mut problems);
        if !problems.list.is_empty() {
            return Err(invalid(problems.list));
        }
        let rheology = rheology.ok_or_else(|| invalid(vec!["key `material`: invalid".into()]))?;
        let (kernel, ap) = (CubicSpline::new(h), case.sph.artificial_pressure);
        Ok(Self {
            case: case.clone(),
            params: crate::solver::params::SolverParams::from_case(case),
            dx,
            artificial_pressure: ArtificialPressure::new::<D, _>(ap, &kernel, dx),
            kernel,
            eos,
            rheology,
            material_slip,
            gravity: g,
            domain,
            fluid,
            walls: walls.particles,
            wall_conditions: walls.conditions,
            wall_motion: walls.motion,
            repulsive: repulsive_of(case, rep_d),
            probes,
            flow_axis: flow_axis.unwrap_or(0),
            fluid_height_m,
        })
    }
}

pub mod checks;

/// The unit vector against gravity (zero without gravity) and the gravity's magnitude (m/s^2).
fn up_of<const D: usize>(g: &Vector<D>) -> (Vector<D>, f64) {
    let gnorm = g.norm();
    let up = if gnorm > 0.0 {
        -g / gnorm
    } else {
        Vector::<D>::zeros()
    };
    (up, gnorm)
}

/// The equation of state: Tait with rho0 and c0, without tension under `sph.tension = "clip"`.
fn eos_of(case: &Case, rho0: f64, c0: f64) -> Tait {
    let eos = Tait::new(rho0, c0.max(1e-12));
    if case.sph.tension == crate::case::Tension::Clip {
        eos.without_tension()
    } else {
        eos
    }
}

/// Monaghan's repulsive force with strength `d_m2_s2` and the case's `sph.repulsive` keys.
fn repulsive_of(case: &Case, d_m2_s2: f64) -> Repulsive {
    let rep = &case.sph.repulsive;
    Repulsive {
        d: d_m2_s2,
        r0: rep.r0_over_dx * case.dx_m,
        p1: rep.p1,
        p2: rep.p2,
    }
}

/// The walls resolved from the `[[walls]]` entries: each entry's condition and motion, and the
/// wall particles.
struct WallSetup<const D: usize> {
    conditions: Vec<WallCondition>,
    motion: Vec<Option<Motion<D>>>,
    particles: Walls<D>,
    /// The wall particles were built without a problem (the domain's checks need them).
    built: bool,
}

impl<const D: usize> WallSetup<D> {
    /// The walls of `case`, `murata-material` resolved to `material_slip`; wall particles in
    /// `sph.wall_layers` layers (default: enough to cover the kernel, `ceil(2 h / dx)`).
    fn of(
        case: &Case,
        file: &Path,
        lattice_origin: Option<Vector<D>>,
        material_slip: Option<WallCondition>,
        material_ok: bool,
        problems: &mut Problems,
    ) -> Self {
        let dx = case.dx_m;
        let h = case.h_over_dx * dx;
        let default_layers = case
            .sph
            .wall_layers
            .unwrap_or(((2.0 * h / dx) - 1e-9).ceil() as usize);
        let (conditions, motion) =
            wall_conditions_and_motion::<D>(case, file, material_slip, material_ok, problems);
        let base_dir = file.parent().unwrap_or(Path::new(""));
        let before = problems.list.len();
        let particles =
            wall_particles::<D>(case, dx, lattice_origin, default_layers, base_dir, problems);
        WallSetup {
            conditions,
            motion,
            particles,
            built: problems.list.len() == before,
        }
    }
}

/// The fluid particles: the blocks filled on the lattice, then the shapes' fills.
fn fluid_particles<const D: usize>(
    case: &Case,
    (blocks, shape_fills): (&[Block<D>], &[ShapeFill<D>]),
    lattice: LatticeFill<D>,
    eos: &Tait,
    rheology: Option<&Rheology>,
    problems: &mut Problems,
) -> Fluid<D> {
    let before = problems.list.len();
    let mut fluid = fill_blocks::<D>(case, blocks, lattice, eos, rheology, problems);
    fill_shapes::<D>(case, shape_fills, &lattice, eos, rheology, &mut fluid);
    // An empty fluid because the fill was refused (memory) is that problem, not this one.
    let filled = problems.list.len() == before;
    if !blocks.is_empty() && fluid.is_empty() && case.dx_m > 0.0 && filled {
        problems.push("fluid", "holds no lattice node: blocks are smaller than dx");
    }
    fluid
}

/// The index of `flow_axis` (x, y or z in 3D); a problem and None otherwise.
fn flow_axis_of<const D: usize>(case: &Case, problems: &mut Problems) -> Option<usize> {
    let flow_axis = case.flow_axis.index(D);
    if flow_axis.is_none() {
        problems.push(
            "flow_axis",
            format!(
                "= {:?}: must be one of {}",
                case.flow_axis.name(),
                Axis::allowed(D)
            ),
        );
    }
    flow_axis
}

/// The largest height (m) of a fluid block or shape along `up` (0 without gravity).
fn fluid_height<const D: usize>(
    blocks: &[Block<D>],
    shape_fills: &[ShapeFill<D>],
    up: &Vector<D>,
    gnorm: f64,
) -> f64 {
    blocks
        .iter()
        .map(|(lo, hi, _, _)| (lo, hi))
        .chain(shape_fills.iter().map(|s| (&s.lo, &s.hi)))
        .map(|(lo, hi)| {
            if gnorm > 0.0 {
                ((hi - lo).abs()).dot(&up.abs())
            } else {
                0.0
            }
        })
        .fold(0.0, f64::max)
}

/// The sound speed c0 (m/s), given or `10 max(u, sqrt(2 g H))`, and the repulsive strength D
/// (m^2/s^2), given or `max(5 g H, u^2, (c0/10)^2)`. `follows`: a c0 that cannot be derived
/// follows from a problem already reported (no message of its own).
fn sound_speed_and_repulsion(
    case: &Case,
    gnorm: f64,
    fluid_height_m: f64,
    follows: bool,
    problems: &mut Problems,
) -> (f64, f64) {
    let sph = &case.sph;
    let u = sph.expected_speed_m_s.unwrap_or(0.0);
    if let Some(u) = sph.expected_speed_m_s {
        problems.range("sph.expected_speed_m_s", u, u >= 0.0, ">= 0 m/s");
    }
    let c0 = match sph.sound_speed_m_s {
        Some(c) => {
            problems.range("sph.sound_speed_m_s", c, c > 0.0, "> 0 m/s");
            c
        }
        None => {
            let c = 10.0 * u.max((2.0 * gnorm * fluid_height_m).sqrt());
            if (c.is_nan() || c <= 0.0) && !follows {
                problems.push(
                    "sph.sound_speed_m_s",
                    "is missing and cannot be derived (no gravity head and no sph.expected_speed_m_s): give one of them",
                );
            }
            c
        }
    };
    let rep_d = sph.repulsive.d_m2_s2.unwrap_or_else(|| {
        (5.0 * gnorm * fluid_height_m)
            .max(u * u)
            .max((0.1 * c0).powi(2))
    });
    (c0, rep_d)
}

/// The simulation box ([`domain_of`]), with the checks of the particles against it
/// ([`check_domain`]).
fn checked_domain<const D: usize>(
    case: &Case,
    block_boxes: &[(usize, Vector<D>, Vector<D>)],
    fluid: &Fluid<D>,
    walls: &WallSetup<D>,
    problems: &mut Problems,
) -> Domain<D> {
    let h = case.h_over_dx * case.dx_m;
    let domain = domain_of::<D>(case, fluid, &walls.particles, &walls.motion, h, problems);
    check_domain::<D>(
        case,
        block_boxes,
        fluid,
        &walls.particles,
        &domain,
        problems,
    );
    domain
}

/// The checks of the particles against the domain: blocks inside a given domain, the cell
/// grid's memory, overlaps of fluid and walls, and every fluid particle inside.
fn check_domain<const D: usize>(
    case: &Case,
    block_boxes: &[(usize, Vector<D>, Vector<D>)],
    fluid: &Fluid<D>,
    walls: &Walls<D>,
    domain: &Domain<D>,
    problems: &mut Problems,
) {
    if case.domain.is_some() {
        for (k, m) in checks::blocks_inside_domain::<D>(block_boxes, domain) {
            problems.push(&k, m);
        }
    }
    if let Some((k, m)) = checks::grid_memory::<D>(case, domain) {
        problems.push(&k, m);
    } else if let Some((k, m)) = checks::overlap::<D>(case, fluid, walls, domain, case.dx_m) {
        problems.push(&k, m);
    }
    for (i, x) in fluid.x.iter().enumerate() {
        if !domain.contains(x) {
            problems.push(
                "fluid",
                format!("particle {i} at {:?} lies outside the domain", x.as_slice()),
            );
            break;
        }
    }
}

/// The simulation box: `[domain]` as given, or the bounding box of the fluid and the walls
/// (over the whole travel of moving walls) enlarged by a quarter of its size plus 4 h.
fn domain_of<const D: usize>(
    case: &Case,
    fluid: &Fluid<D>,
    walls: &Walls<D>,
    wall_motion: &[Option<Motion<D>>],
    h: f64,
    problems: &mut Problems,
) -> Domain<D> {
    match &case.domain {
        Some(dc) => {
            let lo = problems.vector::<D>("domain.min_m", &dc.min_m, "m");
            let hi = problems.vector::<D>("domain.max_m", &dc.max_m, "m");
            let mut periodic = [false; D];
            for a in &dc.periodic {
                match a.index(D) {
                    Some(k) => periodic[k] = true,
                    None => problems.push(
                        "domain.periodic",
                        format!("= {:?}: allowed axes are {}", a.name(), Axis::allowed(D)),
                    ),
                }
            }
            match (lo, hi) {
                (Some(lo), Some(hi)) if (0..D).all(|k| hi[k] > lo[k]) => Domain {
                    min: lo,
                    max: hi,
                    periodic,
                },
                (Some(_), Some(_)) => {
                    problems.push(
                        "domain.max_m",
                        format!("= {:?}: must exceed domain.min_m on every axis", dc.max_m),
                    );
                    Domain {
                        min: Vector::<D>::zeros(),
                        max: Vector::<D>::from_element(1.0),
                        periodic,
                    }
                }
                _ => Domain {
                    min: Vector::<D>::zeros(),
                    max: Vector::<D>::from_element(1.0),
                    periodic,
                },
            }
        }
        None => {
            let mut lo = Vector::<D>::from_element(f64::INFINITY);
            let mut hi = Vector::<D>::from_element(f64::NEG_INFINITY);
            for x in fluid.x.iter().chain(walls.x.iter()) {
                lo = lo.inf(x);
                hi = hi.sup(x);
            }
            for m in wall_motion.iter().flatten() {
                let (dlo, dhi) = m.displacement_bounds();
                if dlo.iter().chain(dhi.iter()).all(|c| c.is_finite()) {
                    for x in walls.x.iter() {
                        lo = lo.inf(&(x + dlo));
                        hi = hi.sup(&(x + dhi));
                    }
                }
            }
            if !(lo.iter().all(|c| c.is_finite())) {
                lo = Vector::<D>::zeros();
                hi = Vector::<D>::from_element(1.0);
            }
            let pad = (hi - lo) * 0.25 + Vector::<D>::from_element(4.0 * h);
            Domain {
                min: lo - pad,
                max: hi + pad,
                periodic: [false; D],
            }
        }
    }
}

/// Where and how the blocks are filled: the lattice origin and spacing, the upward direction
/// and the gravity (for the hydrostatic initial density), rho0, and the number of wall
/// particles (for the memory check).
#[derive(Clone, Copy)]
struct LatticeFill<const D: usize> {
    origin: Option<Vector<D>>,
    dx: f64,
    up: Vector<D>,
    gnorm: f64,
    rho0: f64,
    n_walls: usize,
}

/// The fluid particles: every block filled on the lattice (`origin + (i + 1/2) dx`), with the
/// block's velocity field, the hydrostatic density if `sph.hydrostatic_init`, and the
/// material's initial state.
fn fill_blocks<const D: usize>(
    case: &Case,
    blocks: &[Block<D>],
    lattice: LatticeFill<D>,
    eos: &Tait,
    rheology: Option<&Rheology>,
    problems: &mut Problems,
) -> Fluid<D> {
    let LatticeFill {
        origin: lattice_origin,
        dx,
        up,
        gnorm,
        rho0,
        n_walls,
    } = lattice;
    let mut fluid = Fluid::<D>::default();
    if let (Some(origin), true) = (lattice_origin, dx > 0.0 && dx.is_finite()) {
        let vol = dx.powi(D as i32);
        let estimate = checks::estimate_fluid_particles::<D>(case);
        if let Some((k, m)) = checks::memory::<D>(case, estimate, n_walls as f64) {
            problems.push(&k, m);
        } else {
            for (lo, hi, vel, grad) in blocks {
                let top = if gnorm > 0.0 {
                    (0..D)
                        .map(|k| {
                            if up[k] > 0.0 {
                                hi[k] * up[k]
                            } else {
                                lo[k] * up[k]
                            }
                        })
                        .sum::<f64>()
                } else {
                    0.0
                };
                let i0: Vec<i64> = (0..D)
                    .map(|k| ((lo[k] - origin[k]) / dx - 0.5 - 1e-9).ceil() as i64)
                    .collect();
                let i1: Vec<i64> = (0..D)
                    .map(|k| ((hi[k] - origin[k]) / dx - 0.5 + 1e-9).floor() as i64)
                    .collect();
                let n: Vec<i64> = (0..D).map(|k| (i1[k] - i0[k] + 1).max(0)).collect();
                let total: i64 = n.iter().product();
                let mut idx = vec![0i64; D];
                for _ in 0..total {
                    let x = Vector::<D>::from_fn(|k, _| {
                        origin[k] + ((i0[k] + idx[k]) as f64 + 0.5) * dx
                    });
                    for k in 0..D {
                        idx[k] += 1;
                        if idx[k] < n[k] {
                            break;
                        }
                        idx[k] = 0;
                    }
                    let depth = (top - x.dot(&up)).max(0.0);
                    let rho = if case.sph.hydrostatic_init && gnorm > 0.0 {
                        eos.density(rho0 * gnorm * depth)
                    } else {
                        rho0
                    };
                    fluid.id.push(fluid.x.len() as u32);
                    fluid.x.push(x);
                    fluid.v.push(*vel + *grad * (x - *lo));
                    fluid.rho.push(rho);
                    fluid.mass.push(rho * vol);
                    if let Some(r) = rheology {
                        fluid.state.push(r.initial_state());
                    }
                }
            }
        }
    }
    fluid
}

/// A `[[fluid_shape]]` fill as resolved: its lattice nodes, its bounding box and its velocity.
struct ShapeFill<const D: usize> {
    nodes: Vec<Vector<D>>,
    lo: Vector<D>,
    hi: Vector<D>,
    vel: Vector<D>,
}

/// The `[[fluid_shape]]` fills, checked (`stl` paths relative to `base_dir`).
fn fluid_shape_fills<const D: usize>(
    case: &Case,
    dx: f64,
    lattice_origin: Option<Vector<D>>,
    base_dir: &Path,
    problems: &mut Problems,
) -> Vec<ShapeFill<D>> {
    let mut out = Vec::new();
    let Some(origin) = lattice_origin.filter(|_| dx > 0.0 && dx.is_finite()) else {
        return out;
    };
    for (k, f) in case.fluid_shapes.iter().enumerate() {
        let prefix = format!("fluid_shape[{k}]");
        let vel = match &f.velocity_m_s {
            Some(v) => problems.vector::<D>(&format!("{prefix}.velocity_m_s"), v, "m/s"),
            None => Some(Vector::<D>::zeros()),
        };
        let mut errs = Vec::new();
        let got = crate::model::walls::shapes::fluid_shape_nodes::<D>(
            f, &prefix, dx, &origin, base_dir, &mut errs,
        );
        for (key, msg) in errs {
            problems.push(&key, msg);
        }
        if let (Some((nodes, lo, hi)), Some(vel)) = (got, vel) {
            if nodes.is_empty() {
                problems.push(
                    &prefix,
                    "holds no lattice node: the shape is smaller than dx",
                );
            }
            out.push(ShapeFill { nodes, lo, hi, vel });
        }
    }
    out
}

/// The fluid particles of the shape fills, appended after the blocks' (density as for the
/// blocks: hydrostatic from the top of the shape's bounding box if `sph.hydrostatic_init`).
fn fill_shapes<const D: usize>(
    case: &Case,
    fills: &[ShapeFill<D>],
    lattice: &LatticeFill<D>,
    eos: &Tait,
    rheology: Option<&Rheology>,
    fluid: &mut Fluid<D>,
) {
    let vol = lattice.dx.powi(D as i32);
    let up = lattice.up;
    for s in fills {
        let top = (0..D)
            .map(|k| up[k] * if up[k] > 0.0 { s.hi[k] } else { s.lo[k] })
            .sum::<f64>();
        for x in &s.nodes {
            let depth = (top - x.dot(&up)).max(0.0);
            let rho = if case.sph.hydrostatic_init && lattice.gnorm > 0.0 {
                eos.density(lattice.rho0 * lattice.gnorm * depth)
            } else {
                lattice.rho0
            };
            fluid.id.push(fluid.x.len() as u32);
            fluid.x.push(*x);
            fluid.v.push(s.vel);
            fluid.rho.push(rho);
            fluid.mass.push(rho * vol);
            if let Some(r) = rheology {
                fluid.state.push(r.initial_state());
            }
        }
    }
}

/// A fluid block as resolved: corners, initial velocity and velocity gradient.
type Block<const D: usize> = (Vector<D>, Vector<D>, Vector<D>, crate::base::dim::Tensor<D>);

/// A case without `[[fluid]]` blocks and shapes is a problem (an empty domain cannot run).
fn check_fluid_given(case: &Case, problems: &mut Problems) {
    if case.fluid.is_empty() && case.fluid_shapes.is_empty() {
        problems.push(
            "fluid",
            "is empty: give at least one [[fluid]] block (an empty domain cannot run)",
        );
    }
}

/// The `[[fluid]]` blocks, checked: the resolved blocks and, for the placement checks, their
/// boxes with their index.
#[allow(clippy::type_complexity)]
fn fluid_blocks<const D: usize>(
    case: &Case,
    dx: f64,
    problems: &mut Problems,
) -> (Vec<Block<D>>, Vec<(usize, Vector<D>, Vector<D>)>) {
    let mut blocks = Vec::new();
    let mut block_boxes = Vec::new();
    for (b, f) in case.fluid.iter().enumerate() {
        let lo = problems.vector::<D>(&format!("fluid[{b}].min_m"), &f.min_m, "m");
        let hi = problems.vector::<D>(&format!("fluid[{b}].max_m"), &f.max_m, "m");
        let vel = match &f.velocity_m_s {
            Some(v) => problems.vector::<D>(&format!("fluid[{b}].velocity_m_s"), v, "m/s"),
            None => Some(Vector::<D>::zeros()),
        };
        let mut grad = crate::base::dim::Tensor::<D>::zeros();
        if let Some(rows) = &f.velocity_gradient_1_s {
            let key = format!("fluid[{b}].velocity_gradient_1_s");
            if rows.len() != D || rows.iter().any(|r| r.len() != D) {
                problems.push(
                    &key,
                    format!("= {rows:?}: must be {D} rows of {D} numbers (1/s)"),
                );
            } else if rows.iter().flatten().any(|c| !c.is_finite()) {
                problems.push(&key, format!("= {rows:?}: must be finite numbers (1/s)"));
            } else {
                for a in 0..D {
                    for c in 0..D {
                        grad[(a, c)] = rows[a][c];
                    }
                }
            }
        }
        if let (Some(lo), Some(hi), Some(vel)) = (lo, hi, vel) {
            if (0..D).any(|k| hi[k] - lo[k] < dx) {
                problems.push(
                    &format!("fluid[{b}].max_m"),
                    format!(
                        "= {:?}: must exceed min_m by at least dx on every axis",
                        f.max_m
                    ),
                );
            } else {
                blocks.push((lo, hi, vel, grad));
                block_boxes.push((b, lo, hi));
            }
        }
    }
    for (k, m) in checks::blocks_inside_tanks::<D>(case, &block_boxes) {
        problems.push(&k, m);
    }
    (blocks, block_boxes)
}

/// The material's model, density (kg/m^3) and slip law; its problems go to `problems` (then
/// no model, and 1000 kg/m^3 so that the other checks still run), with those of the sigma_n
/// mode that needs the material.
fn material_of(
    case: &Case,
    problems: &mut Problems,
) -> (Option<Rheology>, f64, Option<WallCondition>) {
    let material = match case.material.build() {
        Ok((rheology, rho0, slip)) => (Some(rheology), rho0, slip),
        Err(errs) => {
            for e in &errs {
                problems.param("", e);
            }
            (None, 1000.0, None)
        }
    };
    // sigma_n modes that need the material (SigmaNMode::check).
    if let Some(msg) = material.0.as_ref().and_then(|r| case.sph.sigma_n.check(r)) {
        problems.push("sph.sigma_n", msg);
    }
    material
}

/// The tangential condition and the motion of every `[[walls]]` entry (`murata-material`
/// resolved to the material's slip law).
fn wall_conditions_and_motion<const D: usize>(
    case: &Case,
    file: &Path,
    material_slip: Option<WallCondition>,
    material_ok: bool,
    problems: &mut Problems,
) -> (Vec<WallCondition>, Vec<Option<Motion<D>>>) {
    let mut wall_conditions = Vec::new();
    let mut wall_motion = Vec::new();
    for (k, w) in case.walls.iter().enumerate() {
        if let Err(e) = w.condition.validate() {
            problems.param(&format!("walls[{k}]."), &e);
        }
        let condition = match w.condition {
            WallCondition::MurataMaterial => match material_slip {
                Some(c) => c,
                // A material that is refused has no slip parameters because of its own
                // problem, already reported.
                None if !material_ok => WallCondition::FreeSlip,
                None => {
                    problems.push(
                        &format!("walls[{k}].condition"),
                        "= \"murata-material\": the material has no slip parameters (give `material.tau_sy_pa` and `material.eta_s_pa_s_per_m` (or `eta_s_pa_s`), or a preset)",
                    );
                    WallCondition::FreeSlip
                }
            },
            c => c,
        };
        wall_conditions.push(condition);
        if w.surface_velocity_m_s.is_some() && w.motion.is_some() {
            problems.push(
                &format!("walls[{k}].surface_velocity_m_s"),
                "cannot be combined with `motion` (a moving wall's surface moves with it)",
            );
        }
        match &w.motion {
            None => wall_motion.push(None),
            Some(m) => match m.resolve_in::<D>(
                &format!("walls[{k}].motion"),
                file.parent().unwrap_or(Path::new("")),
            ) {
                Ok(m) => wall_motion.push(Some(m)),
                Err((key, msg)) => {
                    problems.push(&key, format!("= {msg}"));
                    wall_motion.push(None);
                }
            },
        }
    }
    (wall_conditions, wall_motion)
}

/// The wall particles on the lattice, with the surface velocities of fixed walls.
fn wall_particles<const D: usize>(
    case: &Case,
    dx: f64,
    lattice_origin: Option<Vector<D>>,
    default_layers: usize,
    base_dir: &Path,
    problems: &mut Problems,
) -> Walls<D> {
    let mut walls = Walls::<D>::default();
    if dx > 0.0 && dx.is_finite() {
        if let Some(origin) = lattice_origin {
            match build_walls_in::<D>(&case.walls, dx, &origin, default_layers, base_dir) {
                Ok(w) => {
                    walls = w;
                    walls.a = vec![Vector::<D>::zeros(); walls.len()];
                    // Surface velocities of fixed walls (conveyor, Couette plates).
                    for (k, wc) in case.walls.iter().enumerate() {
                        let Some(sv) = &wc.surface_velocity_m_s else {
                            continue;
                        };
                        let key = format!("walls[{k}].surface_velocity_m_s");
                        if let Some(u) = problems.vector::<D>(&key, sv, "m/s") {
                            for i in 0..walls.len() {
                                if walls.wall[i] as usize == k {
                                    walls.v[i] = u;
                                }
                            }
                        }
                    }
                }
                Err(errs) => {
                    for (key, msg) in errs {
                        problems.push(&key, msg);
                    }
                }
            }
        }
    }
    walls
}

/// The `[[probes]]`, checked and resolved to their sample points.
fn probes<const D: usize>(case: &Case, problems: &mut Problems) -> Vec<Probe<D>> {
    let mut probes = Vec::new();
    for (k, p) in case.probes.iter().enumerate() {
        let a = problems.vector::<D>(&format!("probes[{k}].start_m"), &p.start_m, "m");
        let b = problems.vector::<D>(&format!("probes[{k}].end_m"), &p.end_m, "m");
        if !(2..=checks::MAX_PROBE_POINTS).contains(&p.points) {
            problems.push(
                &format!("probes[{k}].points"),
                format!(
                    "= {}: must be in [2, {}]",
                    p.points,
                    checks::MAX_PROBE_POINTS
                ),
            );
        }
        if p.name.is_empty()
            || !p
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            problems.push(
                &format!("probes[{k}].name"),
                format!("= {:?}: must be non-empty letters, digits, _ or -", p.name),
            );
        }
        let mut times = p.times_s.clone();
        if times.iter().any(|t| !t.is_finite() || *t < 0.0) {
            problems.push(
                &format!("probes[{k}].times_s"),
                format!("= {times:?}: must be >= 0 s"),
            );
        }
        times.sort_by(f64::total_cmp);
        if let (Some(a), Some(b)) = (a, b) {
            let n = p.points.clamp(2, checks::MAX_PROBE_POINTS);
            let points = (0..n)
                .map(|i| a + (b - a) * (i as f64 / (n - 1) as f64))
                .collect();
            probes.push(Probe {
                name: p.name.clone(),
                points,
                times_s: times,
            });
        }
    }
    probes
}
