//! Comparisons of runs against their references (validation.md section 2), shared by the test
//! suite (coarse runs) and `rheosph validate` (full resolution):
//! - [`hydrostatic_errors`]: probe pressure against `rho g depth` (2.1);
//! - [`poiseuille_exact`] / [`profile_l2_errors`]: Morris et al. (1997) start-up series (2.2);
//! - [`martin_moyce`] / [`front_errors`]: the dam-break front of Martin & Moyce (1952) (2.4).

use std::f64::consts::PI;
use std::path::Path;

/// One probe sample: time (s), position (m), velocity (m/s), pressure (Pa).
#[derive(Clone, Debug, PartialEq)]
pub struct ProbeSample {
    /// Time (s).
    pub time_s: f64,
    /// Position (m).
    pub x: Vec<f64>,
    /// Velocity (m/s).
    pub v: Vec<f64>,
    /// Pressure (Pa).
    pub p: f64,
}

/// Reads `probes/NAME.csv` (`time_s, x_m, y_m[, z_m], vx_m_s, vy_m_s[, vz_m_s], p_Pa`).
pub fn read_probe(path: &Path) -> Result<Vec<ProbeSample>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or("empty probe file")?.split(',').collect();
    let d = (header.len() - 2) / 2;
    let mut out = Vec::new();
    for (k, l) in lines.enumerate() {
        let f: Result<Vec<f64>, _> = l.split(',').map(|s| s.trim().parse::<f64>()).collect();
        let f = f.map_err(|e| format!("{} line {}: {e}", path.display(), k + 2))?;
        if f.len() != 2 + 2 * d {
            return Err(format!(
                "{} line {}: {} columns, expected {}",
                path.display(),
                k + 2,
                f.len(),
                2 + 2 * d
            ));
        }
        out.push(ProbeSample {
            time_s: f[0],
            x: f[1..1 + d].to_vec(),
            v: f[1 + d..1 + 2 * d].to_vec(),
            p: f[1 + 2 * d],
        });
    }
    Ok(out)
}

/// Reads one named column of `timeseries.csv` with `time_s`; an empty field reads as NaN.
pub fn read_timeseries(path: &Path, column: &str) -> Result<Vec<(f64, f64)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or("empty time series")?
        .split(',')
        .collect();
    let ti = header
        .iter()
        .position(|h| *h == "time_s")
        .ok_or("no time_s column")?;
    let ci = header
        .iter()
        .position(|h| *h == column)
        .ok_or_else(|| format!("no {column} column"))?;
    let mut out = Vec::new();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let t = f[ti].parse::<f64>().map_err(|e| e.to_string())?;
        // An empty field is a column's "no value" (the Fig. 12 means): NaN.
        let v = match f[ci] {
            "" => f64::NAN,
            x => x.parse::<f64>().map_err(|e| e.to_string())?,
        };
        out.push((t, v));
    }
    Ok(out)
}

/// Relative errors of the probe pressure against `rho g (surface - height)` at the samples of
/// time `time_s` that lie at least `min_depth_m` below the free surface (the kernel support
/// must be inside the fluid) and above `floor_m + min_depth_m`. Returns (height, rel. error).
pub fn hydrostatic_errors(
    samples: &[ProbeSample],
    time_s: f64,
    axis: usize,
    surface_m: f64,
    floor_m: f64,
    rho_g: f64,
    min_depth_m: f64,
) -> Vec<(f64, f64)> {
    samples
        .iter()
        .filter(|s| (s.time_s - time_s).abs() < 1e-9)
        .filter(|s| surface_m - s.x[axis] >= min_depth_m && s.x[axis] - floor_m >= min_depth_m)
        .map(|s| {
            let exact = rho_g * (surface_m - s.x[axis]);
            (s.x[axis], (s.p - exact) / exact)
        })
        .collect()
}

/// Whether a tank has settled: the largest kinetic energy over the last quarter of the run
/// divided by its largest over the whole run (`ke`: `(time_s, kinetic_energy_J)` rows in time
/// order). The last quarter, not the last row alone: the settling oscillation of a tank is an
/// acoustic mode (period `4 H / c0`, 0.04 s for the 2D tank) that the output interval aliases,
/// so a single row can land on a node or an antinode; a quarter of the run covers several of
/// its beats and also catches a late regrowth (the lattice instability of
/// docs/equations.md "Artificial pressure"). 0 for an empty or motionless series.
pub fn settled_kinetic_energy_ratio(ke: &[(f64, f64)]) -> f64 {
    let (Some(first), Some(last)) = (ke.first(), ke.last()) else {
        return 0.0;
    };
    let from = last.0 - 0.25 * (last.0 - first.0);
    let max = ke.iter().map(|r| r.1).fold(0.0, f64::max);
    let late = ke
        .iter()
        .filter(|r| r.0 >= from)
        .map(|r| r.1)
        .fold(0.0, f64::max);
    if max > 0.0 {
        late / max
    } else {
        0.0
    }
}

/// Morris, Fox & Zhu (1997) start-up plane Poiseuille series solution (validation.md 2.2):
/// velocity (m/s) at height `y` (m) and time `t` (s) in a channel of width `l` with body force
/// `f` (m/s^2) and kinematic viscosity `nu` (m^2/s). 400 terms.
pub fn poiseuille_exact(y: f64, t: f64, l: f64, f: f64, nu: f64) -> f64 {
    let mut u = f / (2.0 * nu) * y * (l - y);
    for n in 0..400 {
        let k = (2 * n + 1) as f64;
        u -= 4.0 * f * l * l / (nu * PI.powi(3) * k.powi(3))
            * (k * PI * y / l).sin()
            * (-(k * k) * PI * PI * nu * t / (l * l)).exp();
    }
    u
}

/// L2 errors `sqrt(sum (u - u_exact)^2 / sum u_exact^2)` of a velocity-profile probe per
/// sample time, over points strictly inside the channel (the wall points themselves are
/// extrapolations). `exact(y, t)` is the reference; `axis`/`component` select the coordinate
/// and velocity component. Returns (time, error).
pub fn profile_l2_errors(
    samples: &[ProbeSample],
    axis: usize,
    component: usize,
    lo_m: f64,
    hi_m: f64,
    exact: impl Fn(f64, f64) -> f64,
) -> Vec<(f64, f64)> {
    let mut times: Vec<f64> = samples.iter().map(|s| s.time_s).collect();
    times.dedup();
    let eps = 1e-9 * (hi_m - lo_m);
    times
        .iter()
        .map(|&t| {
            let (mut num, mut den) = (0.0, 0.0);
            for s in samples.iter().filter(|s| s.time_s == t) {
                let y = s.x[axis];
                if y <= lo_m + eps || y >= hi_m - eps {
                    continue;
                }
                let e = exact(y, t);
                num += (s.v[component] - e).powi(2);
                den += e * e;
            }
            (t, (num / den).sqrt())
        })
        .collect()
}

/// The Martin & Moyce (1952) front data (T, Z), shipped in `cases/data/`.
pub fn martin_moyce() -> Vec<(f64, f64)> {
    include_str!("../../../../cases/data/martin_moyce_1952_front.csv")
        .lines()
        .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .filter_map(|l| {
            let mut f = l.split(',');
            Some((
                f.next()?.trim().parse().ok()?,
                f.next()?.trim().parse().ok()?,
            ))
        })
        .collect()
}

/// Linear interpolation in a sorted (x, y) table; `None` outside it.
pub fn interp(table: &[(f64, f64)], x: f64) -> Option<f64> {
    table
        .windows(2)
        .find(|w| w[0].0 <= x && x <= w[1].0)
        .map(|w| {
            let s = if w[1].0 > w[0].0 {
                (x - w[0].0) / (w[1].0 - w[0].0)
            } else {
                0.0
            };
            w[0].1 + s * (w[1].1 - w[0].1)
        })
}

/// The front errors of a dam-break run against the experiment for `t_lo <= T <= t_hi`.
#[derive(Clone, Debug, PartialEq)]
pub struct FrontErrors {
    /// Mean relative error |Z_sim - Z_exp| / Z_exp without a time shift.
    pub mean_unshifted: f64,
    /// Largest relative error without a shift.
    pub max_unshifted: f64,
    /// The shift in T (|shift| <= max_shift) that minimises the largest error.
    pub best_shift: f64,
    /// The largest relative error after that shift.
    pub max_shifted: f64,
    /// Per point: (T, Z_exp, Z_sim unshifted).
    pub points: Vec<(f64, f64, f64)>,
}

/// Compares a simulated front curve (T, Z) with the experiment (T, Z) on `[t_lo, t_hi]`,
/// searching shifts in steps of 0.001 within `max_shift`.
pub fn front_errors(
    sim: &[(f64, f64)],
    exp: &[(f64, f64)],
    t_lo: f64,
    t_hi: f64,
    max_shift: f64,
) -> Option<FrontErrors> {
    let pts: Vec<(f64, f64)> = exp
        .iter()
        .copied()
        .filter(|&(t, _)| t >= t_lo && t <= t_hi)
        .collect();
    let mut points = Vec::new();
    let mut errs = Vec::new();
    for &(t, z) in &pts {
        let zs = interp(sim, t)?;
        points.push((t, z, zs));
        errs.push(((zs - z) / z).abs());
    }
    let mean_unshifted = errs.iter().sum::<f64>() / errs.len() as f64;
    let max_unshifted = errs.iter().cloned().fold(0.0, f64::max);
    let steps = (max_shift / 0.001).round() as i64;
    let mut best = (f64::INFINITY, 0.0);
    for k in -steps..=steps {
        let s = k as f64 * 0.001;
        let m = pts
            .iter()
            .map(|&(t, z)| interp(sim, t + s).map(|zs| ((zs - z) / z).abs()))
            .try_fold(0.0f64, |acc, e| e.map(|e| acc.max(e)));
        if let Some(m) = m {
            if m < best.0 {
                best = (m, s);
            }
        }
    }
    Some(FrontErrors {
        mean_unshifted,
        max_unshifted,
        best_shift: best.1,
        max_shifted: best.0,
        points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The series tends to the steady parabola u_max = F L^2 / (8 nu) = 2.5e-5 m/s (Morris'
    /// case) and is zero at t = 0 (1e-3 of u_max: the series truncation).
    #[test]
    fn poiseuille_series_limits() {
        let (l, f, nu) = (1e-3, 2e-4, 1e-6);
        assert!((poiseuille_exact(0.5e-3, 100.0, l, f, nu) - 2.5e-5).abs() < 1e-12);
        assert!(poiseuille_exact(0.5e-3, 0.0, l, f, nu).abs() < 2.5e-8);
    }

    /// A decaying series settles (late max / max = the value at t = 3 over the one at 0); a
    /// late regrowth does not, though the last row alone is small.
    #[test]
    fn settled_ratio_sees_the_last_quarter() {
        let decay: Vec<(f64, f64)> = (0..=40)
            .map(|k| (0.1 * k as f64, (-(k as f64)).exp()))
            .collect();
        let r = settled_kinetic_energy_ratio(&decay);
        assert!((r - (-30.0f64).exp()).abs() < 1e-20, "{r:e}");
        let mut regrow = decay.clone();
        regrow[35].1 = 0.5;
        assert_eq!(settled_kinetic_energy_ratio(&regrow), 0.5);
        assert_eq!(settled_kinetic_energy_ratio(&[]), 0.0);
        assert_eq!(settled_kinetic_energy_ratio(&[(0.0, 0.0), (1.0, 0.0)]), 0.0);
    }

    #[test]
    fn martin_moyce_table_loads() {
        let d = martin_moyce();
        assert_eq!(d.len(), 16);
        assert_eq!(d[0], (0.0, 1.0));
        assert_eq!(d[15], (3.33, 4.11));
    }

    /// A run 0.2 ahead in T (sim(T) = exp(T + 0.2)) is matched by the shift -0.2 exactly.
    #[test]
    fn front_shift_is_found() {
        let exp = martin_moyce();
        let sim: Vec<(f64, f64)> = exp.iter().map(|&(t, z)| (t - 0.2, z)).collect();
        let e = front_errors(&sim, &exp, 0.5, 3.0, 0.3).expect("overlap");
        assert!((e.best_shift + 0.2).abs() < 1e-9, "{}", e.best_shift);
        assert!(e.max_shifted < 1e-12);
        assert!(e.mean_unshifted > 0.01);
    }
}
