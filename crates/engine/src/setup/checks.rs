//! Checks of a case that need more than one key: the particle count against the available
//! memory, fluid blocks against the walls and the domain, fluid overlapping wall particles,
//! and the `[health]` bounds. Each returns `(key, message)` problems for `setup.rs` to report
//! with all the others at once.
//!
//! The memory estimate is made before any particle is allocated: the fluid particle count
//! from the block volumes, `prod_k (L_k / dx + 1)` per block, times the bytes one particle
//! holds in the solver ([`fluid_bytes_per_particle`]), plus the wall particles, against
//! `MemAvailable` of `/proc/meminfo` (where it cannot be read, only the hard limit of 2^32
//! particles of the `u32` particle ids applies).

use crate::base::dim::{from_slice, Vector};
use crate::case::{Case, HealthConfig};
use crate::forces::{MomentumNeighbour, PairTerms, StrainNeighbour};
use crate::model::rheology::MaterialState;
use crate::model::walls::WallShape;
use crate::particles::neighbours::{CellGrid, Domain};
use crate::particles::{Derived, Fluid, Walls};
use rayon::prelude::*;
use std::mem::size_of;

/// The problems found in a case, each naming its key.
pub(crate) struct Problems {
    pub(crate) list: Vec<String>,
}

impl Problems {
    /// A typed problem, `key `PREFIX.KEY` = VALUE: ALLOWED` (or `: missing; ...`).
    pub(crate) fn param(&mut self, prefix: &str, e: &crate::model::rheology::ParamError) {
        let text = e.to_string();
        let rest = text.strip_prefix(e.key.as_str()).unwrap_or(&text);
        self.list.push(format!("key `{prefix}{}`{rest}", e.key));
    }
    pub(crate) fn push(&mut self, key: &str, msg: impl AsRef<str>) {
        self.list.push(format!("key `{key}` {}", msg.as_ref()));
    }
    pub(crate) fn range(&mut self, key: &str, v: f64, ok: bool, allowed: &str) {
        if !ok || !v.is_finite() {
            self.push(key, format!("= {v}: must be {allowed}"));
        }
    }
    pub(crate) fn vector<const D: usize>(
        &mut self,
        key: &str,
        v: &[f64],
        unit: &str,
    ) -> Option<Vector<D>> {
        match from_slice::<D>(v) {
            Some(x) if x.iter().all(|c| c.is_finite()) => Some(x),
            _ => {
                self.push(key, format!("= {v:?}: must be {D} finite numbers ({unit})"));
                None
            }
        }
    }
}

/// A problem: (key, message after the key).
pub type Problem = (String, String);

/// Checks the `[health]` bounds.
pub fn health(h: &HealthConfig) -> Vec<Problem> {
    let mut out = Vec::new();
    let (lo, hi) = (h.density_ratio_min, h.density_ratio_max);
    if !(lo.is_finite() && lo > 0.0 && lo < 1.0) {
        out.push((
            "health.density_ratio_min".into(),
            format!("= {lo}: must be in (0, 1)"),
        ));
    }
    if !(hi.is_finite() && hi > 1.0) {
        out.push((
            "health.density_ratio_max".into(),
            format!("= {hi}: must be a finite number > 1"),
        ));
    }
    let f = h.dt_floor_s;
    if !(f.is_finite() && f > 0.0) {
        out.push((
            "health.dt_floor_s".into(),
            format!("= {f}: must be a finite number > 0 s"),
        ));
    }
    let m = h.removed_mass_fraction_max;
    if !(m.is_finite() && m > 0.0 && m <= 1.0) {
        out.push((
            "health.removed_mass_fraction_max".into(),
            format!("= {m}: must be in (0, 1]"),
        ));
    }
    out
}

/// The fluid particles the blocks of a case give, estimated from their volumes before any is
/// made: `sum over blocks of prod_k (L_k / dx + 1)`. Blocks with invalid corners count 0.
pub fn estimate_fluid_particles<const D: usize>(case: &Case) -> f64 {
    let dx = case.dx_m;
    if !(dx.is_finite() && dx > 0.0) {
        return 0.0;
    }
    case.fluid
        .iter()
        .filter_map(|b| {
            let lo = from_slice::<D>(&b.min_m)?;
            let hi = from_slice::<D>(&b.max_m)?;
            Some(
                (0..D)
                    .map(|k| ((hi[k] - lo[k]) / dx).max(0.0) + 1.0)
                    .product::<f64>(),
            )
        })
        .filter(|n| n.is_finite())
        .sum()
}

/// Fluid neighbours within the list radius `(2 h / dx) (1 + skin_over_h / 2)` of a particle
/// in the bulk, in lattice spacings.
fn neighbours_per_particle<const D: usize>(h_over_dx: f64, skin_over_h: f64) -> f64 {
    let r = h_over_dx * (2.0 + skin_over_h);
    if D == 2 {
        std::f64::consts::PI * r * r
    } else {
        4.0 / 3.0 * std::f64::consts::PI * r * r * r
    }
}

/// Bytes one fluid particle holds in the solver: its arrays (`Fluid`, `Derived`, the pair
/// passes' neighbour records, accelerations, XSPH, sigma_n, the step start, the Verlet
/// reference positions, the cell grid), its neighbour list (4 bytes per neighbour plus the
/// per-pair kernel terms of the fluid-fluid pairs) and the per-particle arrays of a VTU
/// snapshot; times 1.5 for the growth of vectors while particles are made and reordered.
pub fn fluid_bytes_per_particle<const D: usize>(h_over_dx: f64, skin_over_h: f64) -> f64 {
    let v = size_of::<Vector<D>>();
    let fluid = size_of::<u32>() + 2 * v + 2 * size_of::<f64>() + size_of::<MaterialState>();
    let solver = size_of::<Derived<D>>()
        + size_of::<StrainNeighbour<D>>()
        + size_of::<MomentumNeighbour<D>>()
        + 2 * v // acc, xsph
        + size_of::<f64>() // sigma_n
        + 2 * v + size_of::<f64>() // step start
        + v // x_ref
        + 2 * size_of::<u32>() // grid
        + 2 * size_of::<u32>(); // list start and count
    let lists =
        (4 + size_of::<PairTerms>()) as f64 * neighbours_per_particle::<D>(h_over_dx, skin_over_h);
    let snapshot = 2 * size_of::<[f64; 3]>() + 9 * size_of::<f64>() + 2 * size_of::<i32>();
    1.5 * ((fluid + solver + snapshot) as f64 + lists)
}

/// Bytes one wall particle holds (its arrays, pressure, reference position, lists).
pub fn wall_bytes_per_particle<const D: usize>(h_over_dx: f64, skin_over_h: f64) -> f64 {
    let v = size_of::<Vector<D>>();
    let arrays = 5 * v + size_of::<f64>() + size_of::<u16>() + 2 * size_of::<f64>();
    // A wall particle lists about half a support of fluid, and is listed by as many.
    let lists = 4.0 * neighbours_per_particle::<D>(h_over_dx, skin_over_h);
    1.5 * (arrays as f64 + 4.0 * size_of::<u32>() as f64 + lists)
}

/// The most sample points of one line probe.
pub const MAX_PROBE_POINTS: usize = 100_000;

/// Cells of a grid of cells at least `radius` wide over `domain` (as `CellGrid::new`).
fn grid_cells<const D: usize>(domain: &Domain<D>, radius: f64) -> f64 {
    let len = domain.lengths();
    (0..D).map(|k| (len[k] / radius).floor().max(1.0)).product()
}

/// The neighbour-search grids over the domain (4 bytes a cell, two grids of cells of the
/// list radius, one of 3 dx for the overlap check) against the cell limit of the grid and
/// the available memory: a `[domain]` much larger than the fluid would need them.
pub fn grid_memory<const D: usize>(case: &Case, domain: &Domain<D>) -> Option<Problem> {
    let dx = case.dx_m;
    let r_list = case.h_over_dx * dx * (2.0 + case.sph.skin_over_h);
    let r = r_list.min(3.0 * dx);
    let cells = grid_cells(domain, r);
    let key = if case.domain.is_some() {
        "domain.max_m"
    } else {
        "dx_m"
    };
    let what = format!(
        "the domain {:?}..{:?} m needs about {cells:.3e} neighbour-search cells at dx_m = {dx}",
        domain.min.as_slice(),
        domain.max.as_slice()
    );
    if !cells.is_finite() || cells > (u32::MAX / 2) as f64 {
        return Some((
            key.into(),
            format!(
                "= {:?}: {what}, over the {:.3e} allowed: shrink the domain or use a larger dx_m",
                domain.max.as_slice(),
                (u32::MAX / 2) as f64
            ),
        ));
    }
    let need = 4.0 * (2.0 * grid_cells(domain, r_list) + cells);
    let avail = mem_available_bytes()?;
    (need > avail).then(|| {
        (
            key.into(),
            format!(
                "= {:?}: {what}, about {:.2} GiB of memory, but only {:.2} GiB are available \
                 (MemAvailable in /proc/meminfo): shrink the domain or use a larger dx_m",
                domain.max.as_slice(),
                need / 1073741824.0,
                avail / 1073741824.0
            ),
        )
    })
}

/// `MemAvailable` of `/proc/meminfo` in bytes, if it can be read.
pub fn mem_available_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// The fluid particle count alone (before any wall is built) against the hard `u32` limit
/// and the available memory: a dx far too small for the blocks is refused with this one
/// problem, before the walls and the lattice are made at it.
pub fn memory_fluid<const D: usize>(case: &Case, n_fluid: f64) -> Option<Problem> {
    let dx = case.dx_m;
    if n_fluid > u32::MAX as f64 {
        return Some((
            "dx_m".into(),
            format!(
                "= {dx}: gives about {n_fluid:.3e} fluid particles, over the {:.3e} particle ids \
                 this build can hold: use a larger dx_m or smaller [[fluid]] blocks",
                u32::MAX as f64
            ),
        ));
    }
    let need = n_fluid * fluid_bytes_per_particle::<D>(case.h_over_dx, case.sph.skin_over_h);
    let avail = mem_available_bytes()?;
    (need > avail).then(|| {
        let gib = |b: f64| b / (1024.0 * 1024.0 * 1024.0);
        (
            "dx_m".into(),
            format!(
                "= {dx}: gives about {n_fluid:.3e} fluid particles, which need about {:.2} GiB \
                 of memory (the wall particles not counted), but only {:.2} GiB are available \
                 (MemAvailable in /proc/meminfo): use a larger dx_m or smaller [[fluid]] blocks",
                gib(need),
                gib(avail)
            ),
        )
    })
}

/// The particle count against the hard `u32` limit and the available memory.
pub fn memory<const D: usize>(case: &Case, n_fluid: f64, n_walls: f64) -> Option<Problem> {
    let dx = case.dx_m;
    if n_fluid > u32::MAX as f64 || n_walls > u32::MAX as f64 {
        return Some((
            "dx_m".into(),
            format!(
                "= {dx}: gives about {n_fluid:.3e} fluid and {n_walls:.3e} wall particles, over the \
                 {:.3e} particle ids this build can hold: use a larger dx_m or smaller [[fluid]] blocks",
                u32::MAX as f64
            ),
        ));
    }
    let need = n_fluid * fluid_bytes_per_particle::<D>(case.h_over_dx, case.sph.skin_over_h)
        + n_walls * wall_bytes_per_particle::<D>(case.h_over_dx, case.sph.skin_over_h);
    let avail = mem_available_bytes()?;
    (need > avail).then(|| {
        let gib = |b: f64| b / (1024.0 * 1024.0 * 1024.0);
        (
            "dx_m".into(),
            format!(
                "= {dx}: gives about {n_fluid:.3e} fluid and {n_walls:.3e} wall particles, which need \
                 about {:.2} GiB of memory, but only {:.2} GiB are available (MemAvailable in \
                 /proc/meminfo): use a larger dx_m or smaller [[fluid]] blocks",
                gib(need),
                gib(avail)
            ),
        )
    })
}

/// Fluid blocks outside every tank: when the case has tanks, each block must lie inside one
/// of them (beyond an open face it may stick out), within `1e-9 dx`.
pub fn blocks_inside_tanks<const D: usize>(
    case: &Case,
    blocks: &[(usize, Vector<D>, Vector<D>)],
) -> Vec<Problem> {
    let tol = 1e-9 * case.dx_m.abs();
    // (index, min, max, open faces (axis, max side))
    let mut tanks = Vec::new();
    for (k, w) in case.walls.iter().enumerate() {
        if w.kind != WallShape::Tank {
            continue;
        }
        let (Some(lo), Some(hi)) = (
            w.min_m.as_deref().and_then(from_slice::<D>),
            w.max_m.as_deref().and_then(from_slice::<D>),
        ) else {
            continue;
        };
        let open: Vec<(usize, bool)> = w
            .open
            .iter()
            .filter_map(|o| {
                let axis = ["x", "y", "z"]
                    .iter()
                    .position(|a| o.get(1..) == Some(*a))?;
                Some((axis, o.starts_with('+')))
            })
            .collect();
        tanks.push((k, lo, hi, open));
    }
    if tanks.is_empty() {
        return Vec::new();
    }
    let mut out = Vec::new();
    for (b, lo, hi) in blocks {
        let inside = tanks.iter().any(|(_, tlo, thi, open)| {
            (0..D).all(|k| {
                (lo[k] >= tlo[k] - tol || open.contains(&(k, false)))
                    && (hi[k] <= thi[k] + tol || open.contains(&(k, true)))
            })
        });
        if !inside {
            let names: Vec<String> = tanks
                .iter()
                .map(|(k, tlo, thi, _)| {
                    format!("walls[{k}] {:?}..{:?}", tlo.as_slice(), thi.as_slice())
                })
                .collect();
            out.push((
                format!("fluid[{b}]"),
                format!(
                    "= {:?}..{:?} m: lies outside the walls; a block must lie inside a tank ({})",
                    lo.as_slice(),
                    hi.as_slice(),
                    names.join(", ")
                ),
            ));
        }
    }
    out
}

/// Fluid blocks reaching outside an explicit `[domain]`.
pub fn blocks_inside_domain<const D: usize>(
    blocks: &[(usize, Vector<D>, Vector<D>)],
    domain: &Domain<D>,
) -> Vec<Problem> {
    blocks
        .iter()
        .filter(|(_, lo, hi)| {
            (0..D).any(|k| !domain.periodic[k] && (lo[k] < domain.min[k] || hi[k] > domain.max[k]))
        })
        .map(|(b, lo, hi)| {
            (
                format!("fluid[{b}]"),
                format!(
                    "= {:?}..{:?} m: reaches outside the domain {:?}..{:?} m",
                    lo.as_slice(),
                    hi.as_slice(),
                    domain.min.as_slice(),
                    domain.max.as_slice()
                ),
            )
        })
        .collect()
}

/// Fluid particles overlapping walls: closer than dx/2 to a wall particle, or inside a solid
/// `block` wall. Reports the first such particle (lowest index) only.
pub fn overlap<const D: usize>(
    case: &Case,
    fluid: &Fluid<D>,
    walls: &Walls<D>,
    domain: &Domain<D>,
    dx: f64,
) -> Option<Problem> {
    let solids: Vec<(usize, Vector<D>, Vector<D>)> = case
        .walls
        .iter()
        .enumerate()
        .filter(|(_, w)| w.kind == WallShape::Block)
        .filter_map(|(k, w)| {
            Some((
                k,
                w.min_m.as_deref().and_then(from_slice::<D>)?,
                w.max_m.as_deref().and_then(from_slice::<D>)?,
            ))
        })
        .collect();
    let tol = 1e-9 * dx;
    let in_solid = |x: &Vector<D>| {
        solids
            .iter()
            .find(|(_, lo, hi)| (0..D).all(|k| x[k] > lo[k] + tol && x[k] < hi[k] - tol))
            .map(|s| s.0)
    };
    let grid = if walls.is_empty() {
        None
    } else {
        let mut g = CellGrid::new(domain, 3.0 * dx).ok()?;
        g.bin(&walls.x);
        Some(g)
    };
    let r2 = (0.5 * dx) * (0.5 * dx);
    let near_wall = |x: &Vector<D>| {
        let g = grid.as_ref()?;
        let mut hit = None;
        g.for_each_candidate(x, |j| {
            if hit.is_none() && domain.displacement(x, &walls.x[j as usize]).norm_squared() < r2 {
                hit = Some(walls.wall[j as usize] as usize);
            }
        });
        hit
    };
    let first = (0..fluid.len())
        .into_par_iter()
        .find_first(|&i| in_solid(&fluid.x[i]).is_some() || near_wall(&fluid.x[i]).is_some())?;
    let x = &fluid.x[first];
    let wall = in_solid(x).or_else(|| near_wall(x)).unwrap_or(0);
    Some((
        "fluid".into(),
        format!(
            "overlaps walls[{wall}]: fluid particle {first} at {:?} m lies inside the wall or \
             closer than dx/2 to a wall particle; move the [[fluid]] block off the wall",
            x.as_slice()
        ),
    ))
}

/// The range of every single key (top level, `[health]`, `[sph]`, `[sph.implicit]`,
/// `[sph.repulsive]`): each problem goes to `problems`. (Long but flat: one check per key, in the
/// order of docs/case-format.md; split, the list would only be harder to hold against it.)
pub(crate) fn key_ranges<const D: usize>(case: &Case, problems: &mut Problems) {
    let dx = case.dx_m;
    problems.range("dx_m", dx, dx > 0.0, "> 0 m");
    problems.range(
        "h_over_dx",
        case.h_over_dx,
        (1.0..=2.5).contains(&case.h_over_dx),
        "in [1.0, 2.5]",
    );
    problems.range(
        "end_time_s",
        case.end_time_s,
        case.end_time_s > 0.0,
        "> 0 s",
    );
    problems.range(
        "output_interval_s",
        case.output_interval_s,
        case.output_interval_s > 0.0 && case.output_interval_s <= case.end_time_s.max(0.0),
        "> 0 s and <= end_time_s",
    );
    for (k, m) in health(&case.health) {
        problems.push(&k, m);
    }
    let sph = &case.sph;
    problems.range(
        "sph.alpha",
        sph.alpha,
        (0.0..=10.0).contains(&sph.alpha),
        "in [0, 10]",
    );
    problems.range(
        "sph.cfl",
        sph.cfl,
        sph.cfl > 0.0 && sph.cfl <= 1.0,
        "in (0, 1]",
    );
    problems.range(
        "sph.viscous_dt_factor",
        sph.viscous_dt_factor,
        sph.viscous_dt_factor > 0.0 && sph.viscous_dt_factor <= 0.5,
        "in (0, 0.5]",
    );
    problems.range(
        "sph.density_diffusion",
        sph.density_diffusion,
        (0.0..=1.0).contains(&sph.density_diffusion),
        "in [0, 1] (0: off; 0.1 is usual)",
    );
    problems.range(
        "sph.artificial_pressure",
        sph.artificial_pressure,
        (0.0..=0.5).contains(&sph.artificial_pressure),
        "in [0, 0.5] (0: off; 0.05 is usual; 0.05-0.15 makes the lattice stable at h/dx = 1.3)",
    );
    problems.range(
        "sph.shifting",
        sph.shifting,
        (0.0..=10.0).contains(&sph.shifting),
        "in [0, 10] (0: off; 2 is usual)",
    );
    if let Some(m) = sph.max_dt_s {
        problems.range("sph.max_dt_s", m, m.is_finite() && m > 0.0, "> 0 (s)");
    }
    problems.range(
        "sph.xsph_epsilon",
        sph.xsph_epsilon,
        (0.0..=1.0).contains(&sph.xsph_epsilon),
        "in [0, 1]",
    );
    problems.range(
        "sph.skin_over_h",
        sph.skin_over_h,
        (0.0..=1.0).contains(&sph.skin_over_h),
        "in [0, 1]",
    );
    if let crate::model::rheology::SigmaNMode::UniformPa(v) = sph.sigma_n {
        problems.range(
            "sph.sigma_n.uniform_pa",
            v,
            v >= 0.0 && v.is_finite(),
            ">= 0 Pa",
        );
    }
    let imp = &sph.implicit;
    if sph.scheme == crate::case::Scheme::Implicit
        && sph.viscous_operator == crate::forces::ViscousOperator::Stress
    {
        problems.push(
            "sph.viscous_operator",
            "= \"stress\": the implicit scheme needs \"laplacian\" or \"laplacian-transpose\"",
        );
    }
    problems.range(
        "sph.implicit.viscosity_tolerance",
        imp.viscosity_tolerance,
        imp.viscosity_tolerance >= 1e-14 && imp.viscosity_tolerance <= 0.1,
        "in [1e-14, 0.1]",
    );
    if !(1..=1_000_000).contains(&imp.max_iterations) {
        problems.push(
            "sph.implicit.max_iterations",
            format!("= {}: must be in 1..=1000000", imp.max_iterations),
        );
    }
    if !(1..=100).contains(&imp.picard_iterations) {
        problems.push(
            "sph.implicit.picard_iterations",
            format!("= {}: must be in 1..=100", imp.picard_iterations),
        );
    }
    problems.range(
        "sph.implicit.picard_tolerance",
        imp.picard_tolerance,
        imp.picard_tolerance > 0.0 && imp.picard_tolerance <= 1.0,
        "in (0, 1]",
    );
    problems.range(
        "sph.implicit.pressure_tolerance",
        imp.pressure_tolerance,
        imp.pressure_tolerance >= 1e-12 && imp.pressure_tolerance <= 1e-2,
        "in [1e-12, 1e-2]",
    );
    problems.range(
        "sph.implicit.acoustic_courant",
        imp.acoustic_courant,
        imp.acoustic_courant > 0.0 && imp.acoustic_courant <= 100.0,
        "in (0, 100]",
    );
    problems.range(
        "sph.implicit.pressure_theta",
        imp.pressure_theta,
        (0.5..=1.0).contains(&imp.pressure_theta),
        "in [0.5, 1]",
    );
    // Options that act on the explicit pressure step only.
    if sph.scheme == crate::case::Scheme::Implicit
        && imp.pressure == crate::case::PressureScheme::Implicit
    {
        for (key, value, what) in [
            ("sph.xsph_epsilon", sph.xsph_epsilon, "XSPH is"),
            (
                "sph.artificial_pressure",
                sph.artificial_pressure,
                "the artificial pressure acts on the explicit pressure force and is",
            ),
        ] {
            if value > 0.0 {
                problems.push(
                    key,
                    format!(
                        "= {value}: {what} not available with sph.implicit.pressure = \"implicit\" (use 0)"
                    ),
                );
            }
        }
    }
    let rep = &sph.repulsive;
    problems.range(
        "sph.repulsive.r0_over_dx",
        rep.r0_over_dx,
        rep.r0_over_dx > 0.0 && rep.r0_over_dx <= 2.0,
        "in (0, 2]",
    );
    if rep.p1 <= rep.p2 || rep.p2 < 1 {
        problems.push(
            "sph.repulsive.p1",
            format!("= {}: must exceed p2 = {} >= 1", rep.p1, rep.p2),
        );
    }
    if let Some(d) = rep.d_m2_s2 {
        problems.range("sph.repulsive.d_m2_s2", d, d > 0.0, "> 0 m^2/s^2");
    }
}
