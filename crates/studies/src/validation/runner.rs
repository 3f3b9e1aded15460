//! `rheosph validate`: runs the validation cases at full resolution (or coarse with `quick`),
//! compares them with their references through [`crate::validation::closed_form`] and reports one
//! [`Check`] per comparison; `DIR/validation.md` holds the table and `DIR/NAME.png` one plot
//! per case. Runs go into `DIR/runs/NAME/`.
//!
//! Cases (validation.md section 2) and checks:
//! - `hydrostatic_2d`, `hydrostatic_3d` (2.1): probe pressure against `rho g depth`, the
//!   kinetic energy decays, no mass lost;
//! - `poiseuille_2d` (2.2): the velocity profile against the Morris et al. (1997) series at
//!   every probe time;
//! - `dam_break_2d` (2.4): the front against Martin & Moyce (1952), unshifted and shifted;
//! - `dam_break_3d`: runs to its end time without diverging, mass conserved.

use crate::plot::{LinePlot, Series, Style};
use crate::validation::closed_form::{
    front_errors, hydrostatic_errors, martin_moyce, poiseuille_exact, profile_l2_errors,
    read_probe, read_timeseries, settled_kinetic_energy_ratio,
};
use rheosph_engine::case::Case;
use rheosph_engine::io::atomic::write_atomic;
use rheosph_engine::run::{run_case, RunOptions, RunSummary};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Largest relative error of the hydrostatic pressure (source: the `rheosph validate` issue;
/// validation.md 2.1).
pub const HYDROSTATIC_MAX_REL_ERROR: f64 = 0.03;
/// The kinetic energy over the last quarter of the run must stay below its maximum over the
/// run divided by this (source: the `rheosph validate` issue: the tank settles and stays at
/// rest; [`settled_kinetic_energy_ratio`]).
pub const KINETIC_ENERGY_DECAY_FACTOR: f64 = 10.0;
/// Largest relative change of the total mass between the first and last output (source: the
/// `rheosph validate` issue: no particle lost).
pub const MASS_REL_TOLERANCE: f64 = 1e-12;
/// Largest L2 error of the Poiseuille profile at each probe time (source: the `rheosph
/// validate` issue; reference Morris, Fox & Zhu 1997, validation.md 2.2).
pub const POISEUILLE_MAX_L2_ERROR: f64 = 0.02;
/// Largest mean relative front error without a time shift (source: the `rheosph validate`
/// issue; reference Martin & Moyce 1952, validation.md 2.4).
pub const FRONT_MEAN_UNSHIFTED: f64 = 0.13;
/// Largest relative front error after the best time shift (source: the `rheosph validate`
/// issue).
pub const FRONT_MAX_SHIFTED: f64 = 0.04;
/// Largest time shift searched, in T = t sqrt(2 g / a) (source: the `rheosph validate` issue).
pub const FRONT_MAX_SHIFT: f64 = 0.3;
/// The compared range of T (source: the `rheosph validate` issue).
pub const FRONT_T_RANGE: (f64, f64) = (0.5, 3.0);
/// Column width a of Martin & Moyce (1952) in `cases/dam_break_2d.toml` (m).
pub const DAM_BREAK_A_M: f64 = 0.05715;
/// Gravity (m/s^2) of the dam-break scaling T = t sqrt(2 g / a).
pub const G_M_S2: f64 = 9.81;
/// rho g of water (Pa/m) for the hydrostatic reference.
pub const RHO_G_PA_M: f64 = 1000.0 * G_M_S2;
/// Poiseuille case (validation.md 2.2): channel width (m), body force (m/s^2), nu (m^2/s).
pub const POISEUILLE_L_F_NU: (f64, f64, f64) = (1e-3, 2e-4, 1e-6);
/// With `quick`, every case runs at dx times this.
pub const QUICK_DX_FACTOR: f64 = 2.0;

/// How to validate.
#[derive(Clone, Debug)]
pub struct ValidateOptions {
    /// Output folder.
    pub out_dir: PathBuf,
    /// Coarse variants (dx x [`QUICK_DX_FACTOR`]) for a smoke run.
    pub quick: bool,
    /// Folder of the case files (default `cases`).
    pub cases_dir: PathBuf,
    /// Worker threads (None: all cores).
    pub threads: Option<usize>,
}

impl ValidateOptions {
    /// Options with the cases in `cases/` and all cores.
    pub fn new(out_dir: PathBuf, quick: bool) -> Self {
        Self {
            out_dir,
            quick,
            cases_dir: PathBuf::from("cases"),
            threads: None,
        }
    }
}

/// One comparison of a case with its reference.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Check {
    /// The case name.
    pub case: String,
    /// What is compared.
    pub check: String,
    /// The measured value, as shown.
    pub value: String,
    /// The tolerance, as shown.
    pub tolerance: String,
    /// Whether the check passes.
    pub pass: bool,
}

impl Check {
    fn new(case: &str, check: &str, value: String, tolerance: String, pass: bool) -> Self {
        Self {
            case: case.into(),
            check: check.into(),
            value,
            tolerance,
            pass,
        }
    }

    fn fail(case: &str, check: &str, why: &str) -> Self {
        Self::new(case, check, why.to_string(), "-".into(), false)
    }
}

/// What `validate` produced.
#[derive(Clone, Debug)]
pub struct ValidateReport {
    /// Every check, in case order.
    pub checks: Vec<Check>,
    /// The PNGs written.
    pub plots: Vec<PathBuf>,
}

impl ValidateReport {
    /// True when every check passes.
    pub fn all_pass(&self) -> bool {
        self.checks.iter().all(|c| c.pass)
    }
}

/// A percentage for the table.
fn pct(x: f64) -> String {
    format!("{:.2} %", 100.0 * x)
}

/// A Markdown table cell: `|` escaped, no line breaks.
fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// The Markdown table of the checks.
pub fn format_table(checks: &[Check]) -> String {
    let mut s =
        String::from("| case | check | value | tolerance | result |\n|---|---|---:|---:|---|\n");
    for c in checks {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            cell(&c.case),
            cell(&c.check),
            cell(&c.value),
            cell(&c.tolerance),
            if c.pass { "PASS" } else { "FAIL" }
        );
    }
    s
}

/// A loaded (and with `quick`, coarsened) case and its run folder.
struct Prepared {
    name: String,
    case: Case,
    file: PathBuf,
    run_dir: PathBuf,
}

/// Loads `cases_dir/NAME.toml` (coarsened when quick) or reports it missing/bad.
fn prepare(opts: &ValidateOptions, name: &str) -> Result<Prepared, Check> {
    let file = opts.cases_dir.join(format!("{name}.toml"));
    if !file.exists() {
        return Err(Check::fail(name, "case file", "case missing"));
    }
    let mut case = Case::load(&file).map_err(|e| Check::fail(name, "case file", &e.to_string()))?;
    if opts.quick {
        case.dx_m *= QUICK_DX_FACTOR;
    }
    let run_dir = opts.out_dir.join("runs").join(name);
    Ok(Prepared {
        name: name.into(),
        case,
        file,
        run_dir,
    })
}

/// Runs a prepared case into its run folder (old outputs removed first).
fn run(p: &Prepared, opts: &ValidateOptions) -> Result<RunSummary, Check> {
    let _ = std::fs::remove_dir_all(&p.run_dir);
    let ro = RunOptions {
        out_dir: p.run_dir.clone(),
        threads: opts.threads,
        end_time_s: None,
        overwrite: true,
        checkpoint_every_s: None,
    };
    eprintln!(
        "validate: running {} (dx {} m) into {}",
        p.name,
        p.case.dx_m,
        p.run_dir.display()
    );
    let t0 = std::time::Instant::now();
    let r =
        run_case(&p.case, &p.file, &ro).map_err(|e| Check::fail(&p.name, "run", &e.to_string()));
    eprintln!(
        "validate: {} done in {:.1} s",
        p.name,
        t0.elapsed().as_secs_f64()
    );
    r
}

/// Mass conservation: first against last `mass_kg` of `timeseries.csv`.
fn mass_check(p: &Prepared) -> Check {
    let name = "mass conserved (rel. change first to last output)";
    match read_timeseries(&p.run_dir.join("timeseries.csv"), "mass_kg") {
        Ok(m) if m.len() >= 2 => {
            let (m0, m1) = (m[0].1, m[m.len() - 1].1);
            let rel = ((m1 - m0) / m0).abs();
            Check::new(
                &p.name,
                name,
                format!("{rel:.1e}"),
                format!("<= {MASS_REL_TOLERANCE:.0e}"),
                rel <= MASS_REL_TOLERANCE,
            )
        }
        Ok(_) => Check::fail(&p.name, name, "fewer than 2 outputs"),
        Err(e) => Check::fail(&p.name, name, &e),
    }
}

/// The hydrostatic checks of a tank of water at rest along `axis` (2D: 1, 3D: 2).
fn hydrostatic(
    opts: &ValidateOptions,
    name: &str,
    axis: usize,
    surface_m: f64,
    out: &mut ValidateReport,
) {
    let p = match prepare(opts, name) {
        Ok(p) => p,
        Err(c) => return out.checks.push(c),
    };
    if let Err(c) = run(&p, opts) {
        return out.checks.push(c);
    }
    let check = "max rel. error of p against rho g depth at the last probe time";
    let h = p.case.h_over_dx * p.case.dx_m;
    match read_probe(&p.run_dir.join("probes").join("vertical.csv")) {
        Err(e) => out.checks.push(Check::fail(name, check, &e)),
        Ok(samples) => {
            let t = samples
                .iter()
                .map(|s| s.time_s)
                .fold(f64::NEG_INFINITY, f64::max);
            let errs = hydrostatic_errors(&samples, t, axis, surface_m, 0.0, RHO_G_PA_M, 2.0 * h);
            if errs.is_empty() {
                out.checks
                    .push(Check::fail(name, check, "no probe point deep enough"));
            } else {
                let worst = errs.iter().map(|e| e.1.abs()).fold(0.0, f64::max);
                out.checks.push(Check::new(
                    name,
                    check,
                    format!("{} (t = {t} s, {} points)", pct(worst), errs.len()),
                    format!("< {}", pct(HYDROSTATIC_MAX_REL_ERROR)),
                    worst < HYDROSTATIC_MAX_REL_ERROR,
                ));
            }
            let sph: Vec<(f64, f64)> = samples
                .iter()
                .filter(|s| s.time_s == t)
                .map(|s| (s.x[axis], s.p))
                .collect();
            let exact: Vec<(f64, f64)> = (0..=50)
                .map(|k| surface_m * k as f64 / 50.0)
                .map(|y| (y, RHO_G_PA_M * (surface_m - y)))
                .collect();
            let mut plot = LinePlot::new(
                &format!("{name}: pressure at t = {t} s"),
                &format!("height {} (m)", ["x", "y", "z"][axis]),
                "pressure (Pa)",
            );
            plot.add(Series::new("SPH (probe)", sph, Style::Markers));
            plot.add(Series::new("rho g depth", exact, Style::Line));
            save(&plot, &opts.out_dir.join(format!("{name}.png")), name, out);
        }
    }
    let check = "kinetic energy: max over the last quarter < max / 10";
    match read_timeseries(&p.run_dir.join("timeseries.csv"), "kinetic_energy_J") {
        Ok(ke) if !ke.is_empty() => {
            let ratio = settled_kinetic_energy_ratio(&ke);
            out.checks.push(Check::new(
                name,
                check,
                format!("late/max = {ratio:.3e}"),
                format!("< {:.2}", 1.0 / KINETIC_ENERGY_DECAY_FACTOR),
                ratio < 1.0 / KINETIC_ENERGY_DECAY_FACTOR,
            ));
        }
        Ok(_) => out
            .checks
            .push(Check::fail(name, check, "empty time series")),
        Err(e) => out.checks.push(Check::fail(name, check, &e)),
    }
    out.checks.push(mass_check(&p));
}

/// Start-up Poiseuille flow against the Morris et al. (1997) series.
fn poiseuille(opts: &ValidateOptions, out: &mut ValidateReport) {
    let name = "poiseuille_2d";
    let p = match prepare(opts, name) {
        Ok(p) => p,
        Err(c) => return out.checks.push(c),
    };
    if let Err(c) = run(&p, opts) {
        return out.checks.push(c);
    }
    let (l, f, nu) = POISEUILLE_L_F_NU;
    let exact = |y: f64, t: f64| poiseuille_exact(y, t, l, f, nu);
    let samples = match read_probe(&p.run_dir.join("probes").join("profile.csv")) {
        Ok(s) => s,
        Err(e) => return out.checks.push(Check::fail(name, "profile probe", &e)),
    };
    let errs = profile_l2_errors(&samples, 1, 0, 0.0, l, exact);
    if errs.is_empty() {
        out.checks
            .push(Check::fail(name, "L2 error of u(y)", "no probe samples"));
    }
    let mut plot = LinePlot::new(name, "y (mm)", "u (µm/s)");
    for &(t, e) in &errs {
        out.checks.push(Check::new(
            name,
            &format!("L2 error of u(y) at t = {t} s"),
            pct(e),
            format!("< {}", pct(POISEUILLE_MAX_L2_ERROR)),
            e < POISEUILLE_MAX_L2_ERROR,
        ));
        let sph: Vec<(f64, f64)> = samples
            .iter()
            .filter(|s| s.time_s == t)
            .map(|s| (s.x[1] * 1e3, s.v[0] * 1e6))
            .collect();
        let ex: Vec<(f64, f64)> = (0..=100)
            .map(|k| l * k as f64 / 100.0)
            .map(|y| (y * 1e3, exact(y, t) * 1e6))
            .collect();
        plot.add(Series::new(&format!("SPH t = {t} s"), sph, Style::Markers));
        plot.add(Series::new(&format!("exact t = {t} s"), ex, Style::Line));
    }
    save(&plot, &opts.out_dir.join(format!("{name}.png")), name, out);
}

/// The 2D dam-break front against Martin & Moyce (1952).
fn dam_break_2d(opts: &ValidateOptions, out: &mut ValidateReport) {
    let name = "dam_break_2d";
    let p = match prepare(opts, name) {
        Ok(p) => p,
        Err(c) => return out.checks.push(c),
    };
    if let Err(c) = run(&p, opts) {
        return out.checks.push(c);
    }
    let a = DAM_BREAK_A_M;
    let scale = (2.0 * G_M_S2 / a).sqrt();
    let front = match read_timeseries(&p.run_dir.join("timeseries.csv"), "front_m") {
        Ok(f) => f,
        Err(e) => return out.checks.push(Check::fail(name, "front", &e)),
    };
    let sim: Vec<(f64, f64)> = front
        .iter()
        .filter(|r| r.1.is_finite())
        .map(|&(t, x)| (t * scale, x / a))
        .collect();
    let exp = martin_moyce();
    let (lo, hi) = FRONT_T_RANGE;
    let mut plot = LinePlot::new(name, "T = t sqrt(2g/a)", "Z = front / a");
    plot.add(Series::new("SPH", sim.clone(), Style::Line));
    plot.add(Series::new(
        "Martin & Moyce (1952)",
        exp.clone(),
        Style::Markers,
    ));
    match front_errors(&sim, &exp, lo, hi, FRONT_MAX_SHIFT) {
        None => out.checks.push(Check::fail(
            name,
            "front",
            "the run does not cover the compared range of T",
        )),
        Some(e) => {
            out.checks.push(Check::new(
                name,
                &format!("front: mean rel. error, unshifted ({lo} <= T <= {hi})"),
                pct(e.mean_unshifted),
                format!("< {}", pct(FRONT_MEAN_UNSHIFTED)),
                e.mean_unshifted < FRONT_MEAN_UNSHIFTED,
            ));
            let ok =
                e.max_shifted < FRONT_MAX_SHIFTED && e.best_shift.abs() <= FRONT_MAX_SHIFT + 1e-12;
            out.checks.push(Check::new(
                name,
                &format!(
                    "front: max rel. error after the best shift (abs(shift) <= {FRONT_MAX_SHIFT})"
                ),
                format!("{} (shift {:+.3})", pct(e.max_shifted), e.best_shift),
                format!("< {}", pct(FRONT_MAX_SHIFTED)),
                ok,
            ));
            // front_errors compares Z_exp(T) with Z_sim(T + shift): the shifted curve is
            // Z_sim drawn at T - shift.
            let shifted: Vec<(f64, f64)> =
                sim.iter().map(|&(t, z)| (t - e.best_shift, z)).collect();
            plot.add(Series::new(
                &format!("SPH shifted by {:+.3}", -e.best_shift),
                shifted,
                Style::Dashed,
            ));
        }
    }
    save(&plot, &opts.out_dir.join(format!("{name}.png")), name, out);
    save(
        &plot,
        &opts.out_dir.join(format!("{name}_front.png")),
        name,
        out,
    );
}

/// The 3D dam break: runs to its end time, mass conserved.
fn dam_break_3d(opts: &ValidateOptions, out: &mut ValidateReport) {
    let name = "dam_break_3d";
    let p = match prepare(opts, name) {
        Ok(p) => p,
        Err(c) => return out.checks.push(c),
    };
    let s = match run(&p, opts) {
        Ok(s) => s,
        Err(c) => return out.checks.push(c),
    };
    let done = s.final_time_s >= p.case.end_time_s - 1e-9;
    out.checks.push(Check::new(
        name,
        "run reaches its end time without diverging",
        format!("t = {:.4} s, {} steps", s.final_time_s, s.steps),
        format!("t = {} s", p.case.end_time_s),
        done,
    ));
    out.checks.push(mass_check(&p));
    if let Ok(front) = read_timeseries(&p.run_dir.join("timeseries.csv"), "front_m") {
        let mut plot = LinePlot::new(name, "t (s)", "front (m)");
        plot.add(Series::new(
            "SPH",
            front.into_iter().filter(|r| r.1.is_finite()).collect(),
            Style::Line,
        ));
        save(&plot, &opts.out_dir.join(format!("{name}.png")), name, out);
    }
}

/// Writes a plot; a failure becomes a failed check.
fn save(plot: &LinePlot, path: &Path, case: &str, out: &mut ValidateReport) {
    match plot.save_png(path, 900, 600) {
        Ok(()) => out.plots.push(path.to_path_buf()),
        Err(e) => out.checks.push(Check::fail(case, "plot", &e.to_string())),
    }
}

/// Runs every validation case, writes `validation.md` and the plots, and returns the checks.
pub fn run_validate(opts: &ValidateOptions) -> Result<ValidateReport, String> {
    std::fs::create_dir_all(opts.out_dir.join("runs"))
        .map_err(|e| format!("{}: {e}", opts.out_dir.display()))?;
    let mut out = ValidateReport {
        checks: Vec::new(),
        plots: Vec::new(),
    };
    hydrostatic(opts, "hydrostatic_2d", 1, 0.2, &mut out);
    hydrostatic(opts, "hydrostatic_3d", 2, 0.1, &mut out);
    poiseuille(opts, &mut out);
    dam_break_2d(opts, &mut out);
    dam_break_3d(opts, &mut out);
    let table = format_table(&out.checks);
    let mut md = String::from("# rheosph validate\n\n");
    let _ = writeln!(
        md,
        "{} resolution{}; references in validation.md section 2; runs in `runs/NAME/`.\n",
        if opts.quick { "Coarse" } else { "Full" },
        if opts.quick {
            format!(" (dx x {QUICK_DX_FACTOR}, --quick)")
        } else {
            String::new()
        }
    );
    md.push_str(&table);
    md.push('\n');
    let failed = out.checks.iter().filter(|c| !c.pass).count();
    let _ = writeln!(md, "{} checks, {} failed.\n", out.checks.len(), failed);
    for p in &out.plots {
        if let Some(f) = p.file_name() {
            let f = f.to_string_lossy();
            let _ = writeln!(md, "![{f}]({f})");
        }
    }
    write_atomic(&opts.out_dir.join("validation.md"), md.as_bytes()).map_err(|e| e.to_string())?;
    print!("{table}");
    println!(
        "{} checks, {} failed; report in {}",
        out.checks.len(),
        failed,
        opts.out_dir.join("validation.md").display()
    );
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_marks_pass_and_fail() {
        let checks = vec![
            Check::new("a", "x", pct(0.01), format!("< {}", pct(0.03)), true),
            Check::fail("b", "case file", "case missing"),
        ];
        let t = format_table(&checks);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 4, "{t}");
        assert_eq!(lines[2], "| a | x | 1.00 % | < 3.00 % | PASS |");
        assert_eq!(lines[3], "| b | case file | case missing | - | FAIL |");
        let t = format_table(&[Check::fail("c", "a|b", "x\ny")]);
        assert_eq!(t.lines().nth(2), Some("| c | a\\|b | x y | - | FAIL |"));
    }

    #[test]
    fn missing_case_is_a_failed_check() {
        let opts = ValidateOptions {
            out_dir: std::env::temp_dir(),
            quick: true,
            cases_dir: PathBuf::from("/nonexistent-rheosph-cases"),
            threads: Some(1),
        };
        let c = prepare(&opts, "hydrostatic_3d").err().expect("missing");
        assert!(!c.pass && c.value == "case missing");
    }
}
