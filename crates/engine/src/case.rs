//! Case files: the TOML schema (serde, unknown keys refused), loading, and validation that
//! reports every problem at once, each naming the key, the value and what is allowed.
//!
//! See `docs/case-format.md` for the format with examples.

use crate::model::material::MaterialConfig;
use crate::model::walls::repulsive::RepulsiveConfig;
use crate::model::walls::WallConfig;
use serde::Deserialize;
use std::fmt;
use std::path::{Path, PathBuf};

/// A whole case file.
#[derive(Clone, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Case name (default: the file stem).
    #[serde(default)]
    pub name: Option<String>,
    /// 2 or 3.
    pub dimension: usize,
    /// Initial particle spacing dx (m).
    pub dx_m: f64,
    /// Smoothing length over dx (default 1.3).
    #[serde(default = "default_h_over_dx")]
    pub h_over_dx: f64,
    /// Gravity or body force per unit mass (m/s^2), `dimension` components.
    pub gravity_m_s2: Vec<f64>,
    /// Simulated end time (s).
    pub end_time_s: f64,
    /// Interval between outputs (s).
    pub output_interval_s: f64,
    /// Axis along which `front_m` is measured: "x", "y" or "z" (default "x").
    #[serde(default)]
    pub flow_axis: Axis,
    /// Lattice origin (m): particles sit at origin + (i + 1/2) dx (default 0).
    #[serde(default)]
    pub lattice_origin_m: Option<Vec<f64>>,
    /// The simulation box and its periodic axes (default: around walls and fluid).
    #[serde(default)]
    pub domain: Option<DomainConfig>,
    /// The material (rheology) of the fluid.
    pub material: MaterialConfig,
    /// Numerical parameters.
    #[serde(default)]
    pub sph: SphConfig,
    /// Blocks of fluid.
    #[serde(default)]
    pub fluid: Vec<FluidBlock>,
    /// Fluid filling a frustum, a cylinder or a closed STL mesh (`[[fluid_shape]]`), on the
    /// same lattice as the blocks.
    #[serde(default, rename = "fluid_shape", skip_serializing_if = "Vec::is_empty")]
    pub fluid_shapes: Vec<FluidShapeConfig>,
    /// Walls.
    #[serde(default)]
    pub walls: Vec<WallConfig>,
    /// Line probes.
    #[serde(default)]
    pub probes: Vec<ProbeConfig>,
    /// Output options.
    #[serde(default)]
    pub output: OutputConfig,
    /// Bounds of the per-step health checks.
    #[serde(default)]
    pub health: HealthConfig,
}

/// `[health]`: when a run counts as diverged (exit status 3).
#[derive(Clone, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HealthConfig {
    /// Smallest allowed density ratio rho/rho0 (default 0.5).
    #[serde(default = "default_ratio_min")]
    pub density_ratio_min: f64,
    /// Largest allowed density ratio rho/rho0 (default 1.5).
    #[serde(default = "default_ratio_max")]
    pub density_ratio_max: f64,
    /// Smallest acceptable time step (s) (default 1e-12).
    #[serde(default = "default_dt_floor")]
    pub dt_floor_s: f64,
    /// What a fluid particle that leaves the domain does (default `"stop"`: the run stops as
    /// diverged).
    #[serde(default)]
    pub leaving_domain: LeavingDomain,
    /// With `leaving_domain = "remove"`: the largest share of the fluid's initial mass that
    /// may leave before the run counts as diverged (default 0.05).
    #[serde(default = "default_removed_max")]
    pub removed_mass_fraction_max: f64,
}

/// `health.leaving_domain`: what a fluid particle that leaves the domain does.
#[derive(Clone, Copy, Debug, Default, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum LeavingDomain {
    /// The run stops as diverged (exit status 3), keeping its last good snapshot.
    #[default]
    Stop,
    /// The particle is taken out of the run at the end of the step (an outflow: mortar that
    /// falls off the flow table). The count and mass removed go into `summary.json`.
    Remove,
}

fn default_ratio_min() -> f64 {
    0.5
}
fn default_ratio_max() -> f64 {
    1.5
}
fn default_dt_floor() -> f64 {
    1e-12
}
fn default_removed_max() -> f64 {
    0.05
}

impl Default for HealthConfig {
    fn default() -> Self {
        Self {
            density_ratio_min: default_ratio_min(),
            density_ratio_max: default_ratio_max(),
            dt_floor_s: default_dt_floor(),
            leaving_domain: LeavingDomain::Stop,
            removed_mass_fraction_max: default_removed_max(),
        }
    }
}

fn default_h_over_dx() -> f64 {
    1.3
}

/// `[domain]`.
#[derive(Clone, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DomainConfig {
    /// Lower corner (m).
    pub min_m: Vec<f64>,
    /// Upper corner (m).
    pub max_m: Vec<f64>,
    /// Periodic axes, e.g. `["x"]`.
    #[serde(default)]
    pub periodic: Vec<Axis>,
}

/// `[sph]`: numerical parameters, all with documented defaults.
#[derive(Clone, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SphConfig {
    /// Reference sound speed c0 (m/s). Default: 10 max(U, sqrt(2 g H)).
    #[serde(default)]
    pub sound_speed_m_s: Option<f64>,
    /// Expected flow speed U (m/s), used for the default c0 and repulsive strength.
    #[serde(default)]
    pub expected_speed_m_s: Option<f64>,
    /// Artificial viscosity alpha of Eq. 12 (default 0.02).
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// Factor of Eq. 24 (default 0.3).
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// Factor of the viscous limit dt <= k h^2 rho / mu (default 0.125).
    #[serde(default = "default_visc")]
    pub viscous_dt_factor: f64,
    /// Kernel-gradient correction of the velocity gradient that gives the shear rate of Eq. 14
    /// (default false).
    #[serde(default)]
    pub shear_rate_correction: bool,
    /// Coefficient delta of the density diffusion term (default 0: off; 0.1 is usual).
    #[serde(default)]
    pub density_diffusion: f64,
    /// Artificial pressure `eps` against the compressive lattice instability (default 0: off;
    /// 0.05 for a low-viscosity fluid at rest; `artificial_pressure.rs`).
    #[serde(default)]
    pub artificial_pressure: f64,
    /// Particle shifting coefficient A of `dr = -A h |v| dt grad C` (default 0: off; 2 is
    /// usual; `shifting.rs`).
    #[serde(default)]
    pub shifting: f64,
    /// Upper bound on the time step (s), on top of the limits of Eqs. 24-25 (default: none).
    #[serde(default)]
    pub max_dt_s: Option<f64>,
    /// XSPH epsilon (default 0: off). Deprecated ([`Case::deprecations`]): `shifting` keeps
    /// the particles ordered instead.
    #[serde(default)]
    pub xsph_epsilon: f64,
    /// Verlet skin of the neighbour lists over h (default 0.15).
    #[serde(default = "default_skin")]
    pub skin_over_h: f64,
    /// Initialise densities from the hydrostatic pressure of each fluid block (default true).
    #[serde(default = "default_true")]
    pub hydrostatic_init: bool,
    /// Repulsive wall force.
    #[serde(default)]
    pub repulsive: RepulsiveConfig,
    /// Rows of wall particles (default: ceil(2 h / dx)).
    #[serde(default)]
    pub wall_layers: Option<usize>,
    /// Viscous operator: "laplacian-transpose" (default: the Laplacian plus the transposed-
    /// gradient term, `div(2 eta dev D)`), "laplacian" (the Laplacian alone) or "stress" (the
    /// stress route of Eq. 10).
    #[serde(default)]
    pub viscous_operator: crate::forces::ViscousOperator,
    /// Pair viscosity of the Laplacian: "arithmetic" (default), "harmonic" or "geometric"
    /// (`forces::ViscosityMean`).
    #[serde(default)]
    pub viscosity_mean: crate::forces::ViscosityMean,
    /// How sigma_n is found per particle for pressure-dependent rheology: "overburden"
    /// (default), "pressure", `{ uniform_pa = ... }`, "table2" or "overburden-surcharge"
    /// (`model::rheology::SigmaNMode`).
    #[serde(default)]
    pub sigma_n: crate::model::rheology::SigmaNMode,
    /// The wall pressure force of Eq. 10 along the wall normal and gravity only
    /// (`forces::wall_pressure_direction`; default false, the whole kernel gradient as in
    /// Adami et al. 2012). See docs/equations.md "Wall pressure" for what it fixes and breaks.
    /// Deprecated ([`Case::deprecations`]): `wall_pressure = "split"` removes the along-wall
    /// push without it.
    #[serde(default)]
    pub wall_pressure_projection: bool,
    /// The wall particles' pressure in Eq. 10: "shepard" (default, Adami et al. 2012 Eq. 27),
    /// "mirror" (per pair, the fluid particle's own pressure extrapolated hydrostatically),
    /// "split" (Shepard along the wall normal, mirrored along the wall) or "shepard-normal"
    /// (the wall particle's half along the normal and gravity only; `forces::WallPressure`).
    #[serde(default)]
    pub wall_pressure: crate::forces::WallPressure,
    /// Negative pressures: "allow" (default, Eq. 11 as it is), "clip" (`p >= 0`: the
    /// material carries no isotropic tension) or "clip-surface" (`p >= 0` at the free-surface
    /// particles only); docs/equations.md section 6.
    #[serde(default)]
    pub tension: Tension,

    /// Time integration scheme: "explicit-wcsph" (default) or "implicit".
    #[serde(default)]
    pub scheme: Scheme,
    /// Controls of the implicit scheme (`[sph.implicit]`), read only with `scheme = "implicit"`.
    #[serde(default)]
    pub implicit: ImplicitConfig,
}

/// `[sph] scheme`: how a step is integrated; each value is bound to its integrator by one line
/// of `solver::integrators` (docs/architecture.md "How to add an integrator").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// Weakly compressible SPH with the predictor-corrector of Eqs. 21-23 (the paper's scheme).
    #[default]
    ExplicitWcsph,
    /// The same weakly compressible pressure, with the viscous force and the wall slip law
    /// integrated implicitly (backward Euler, conjugate gradient): no viscous time-step limit
    /// (`crates/engine/src/solver/integrators/implicit/`).
    Implicit,
    /// The toy symplectic Euler of `solver/integrators/forward_euler_toy.rs` (unit tests only).
    #[cfg(test)]
    ForwardEulerToy,
}

/// `[sph.implicit]`: convergence controls of the implicit scheme, all with safe defaults.
#[derive(Clone, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ImplicitConfig {
    /// Relative residual `|b - A v| / |b|` at which the viscosity solve stops, default 1e-6.
    #[serde(default = "default_visc_tol")]
    pub viscosity_tolerance: f64,
    /// Iteration cap of each CG solve of the viscosity, default 1000.
    #[serde(default = "default_max_iterations")]
    pub max_iterations: usize,
    /// Largest number of Picard passes (viscosity re-evaluated from the new velocity), default 10.
    #[serde(default = "default_picard")]
    pub picard_iterations: usize,
    /// Picard stops once the velocity changes by less than this fraction, default 1e-3.
    #[serde(default = "default_picard_tol")]
    pub picard_tolerance: f64,
    /// Anderson acceleration (depth 1) of the Picard passes (default true).
    #[serde(default = "default_true")]
    pub picard_acceleration: bool,
    /// How the pressure is integrated: "explicit" (the weakly compressible predictor-corrector
    /// of Eqs. 21-23, step limited by the sound speed) or "implicit" (backward Euler on the
    /// linearised Eq. 11, step limited by the flow velocity; docs/equations.md section 13).
    #[serde(default)]
    pub pressure: PressureScheme,
    /// RMS residual of the implicit pressure's density equation, as a fraction of rho0, at
    /// which the solve stops (default 1e-5).
    #[serde(default = "default_pressure_tol")]
    pub pressure_tolerance: f64,
    /// Implicit pressure: largest acoustic Courant number `c dt / h` (default 0.5).
    #[serde(default = "default_acoustic_courant")]
    pub acoustic_courant: f64,
    /// Implicit pressure: weight `theta` of the end-of-step state in the pressure and the
    /// continuity update (1 = backward Euler, 0.5 = trapezoidal, no acoustic damping;
    /// docs/equations.md section 13). Default 1.
    #[serde(default = "default_theta")]
    pub pressure_theta: f64,
    /// Two-level preconditioner of the viscous solve: block Jacobi plus a coarse correction on
    /// aggregates of edge 2h (`implicit/coarse.rs`; default true).
    #[serde(default = "default_true")]
    pub coarse_level: bool,
    /// How the viscous solve treats the transposed-gradient term of `laplacian-transpose`:
    /// `"coupled"` (default: in the operator; a step whose coupled system is not positive
    /// definite falls back to `"lagged"`) or `"lagged"` (always from the last Picard iterate,
    /// on the right-hand side; docs/equations.md section 12).
    #[serde(default)]
    pub transpose_term: TransposeSolve,
}

/// `[sph] tension`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Tension {
    /// Eq. 11 as it is: negative pressures below rho0.
    #[default]
    Allow,
    /// `p = max(p_Tait, 0)`, in the explicit scheme and in the implicit pressure.
    Clip,
    /// `p = max(p_Tait, 0)` at the free-surface particles only (`forces::free_surface`):
    /// the atmosphere's `p = 0` at a free surface, Eq. 11 inside.
    ClipSurface,
}

/// `[sph.implicit] transpose_term`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TransposeSolve {
    /// In the operator (falls back to `Lagged` for a step where CG breaks down).
    #[default]
    Coupled,
    /// From the last Picard iterate, on the right-hand side.
    Lagged,
}

fn default_theta() -> f64 {
    1.0
}

fn default_acoustic_courant() -> f64 {
    0.5
}

/// `[sph.implicit] pressure`: explicit (weakly compressible) or implicit pressure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum PressureScheme {
    /// Eqs. 9-11 with the explicit predictor-corrector (step below `h / c`).
    #[default]
    Explicit,
    /// Backward Euler on the linearised Eq. 11 with Eq. 9 (step set by the flow velocity).
    Implicit,
}

fn default_pressure_tol() -> f64 {
    1e-5
}

fn default_visc_tol() -> f64 {
    1e-6
}
fn default_max_iterations() -> usize {
    1000
}
fn default_picard() -> usize {
    10
}
fn default_picard_tol() -> f64 {
    1e-3
}

impl Default for ImplicitConfig {
    fn default() -> Self {
        Self {
            viscosity_tolerance: default_visc_tol(),
            max_iterations: default_max_iterations(),
            picard_iterations: default_picard(),
            picard_tolerance: default_picard_tol(),
            picard_acceleration: true,
            pressure: PressureScheme::default(),
            pressure_tolerance: default_pressure_tol(),
            acoustic_courant: default_acoustic_courant(),
            pressure_theta: default_theta(),
            coarse_level: true,
            transpose_term: TransposeSolve::Coupled,
        }
    }
}

fn default_alpha() -> f64 {
    0.02
}
fn default_cfl() -> f64 {
    0.3
}
fn default_visc() -> f64 {
    0.125
}
fn default_skin() -> f64 {
    0.15
}
fn default_true() -> bool {
    true
}

impl Default for SphConfig {
    fn default() -> Self {
        Self {
            sound_speed_m_s: None,
            expected_speed_m_s: None,
            alpha: default_alpha(),
            cfl: default_cfl(),
            viscous_dt_factor: default_visc(),
            max_dt_s: None,
            shear_rate_correction: false,
            density_diffusion: 0.0,
            shifting: 0.0,
            artificial_pressure: 0.0,
            xsph_epsilon: 0.0,
            skin_over_h: default_skin(),
            hydrostatic_init: true,
            repulsive: RepulsiveConfig::default(),
            wall_layers: None,
            viscous_operator: Default::default(),
            viscosity_mean: Default::default(),
            sigma_n: Default::default(),
            wall_pressure_projection: false,
            wall_pressure: Default::default(),
            tension: Default::default(),
            scheme: Scheme::default(),
            implicit: ImplicitConfig::default(),
        }
    }
}

/// `[[fluid]]`: a box filled with particles on the lattice.
#[derive(Clone, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FluidBlock {
    /// Lower corner (m).
    pub min_m: Vec<f64>,
    /// Upper corner (m).
    pub max_m: Vec<f64>,
    /// Initial velocity (m/s), default zero.
    #[serde(default)]
    pub velocity_m_s: Option<Vec<f64>>,
    /// Initial velocity gradient (1/s): `dimension` rows, row a = d v_a / d x_b, so that
    /// v(x) = velocity_m_s + G (x - min_m). Default zero (e.g. a Couette profile:
    /// `[[0, 10], [0, 0]]`).
    #[serde(default)]
    pub velocity_gradient_1_s: Option<Vec<Vec<f64>>>,
}

pub use crate::model::walls::shapes::{FluidShapeConfig, FluidShapeKind};

/// `[[probes]]`: a line probe sampling SPH-interpolated velocity and pressure.
#[derive(Clone, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ProbeConfig {
    /// File name stem: `probes/NAME.csv`.
    pub name: String,
    /// Start of the line (m).
    pub start_m: Vec<f64>,
    /// End of the line (m).
    pub end_m: Vec<f64>,
    /// Number of sample points (>= 2).
    pub points: usize,
    /// Sample times (s); empty means at every output.
    #[serde(default)]
    pub times_s: Vec<f64>,
}

/// `[output]`.
#[derive(Clone, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Write VTU snapshots (default true).
    #[serde(default = "default_true")]
    pub vtk: bool,
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self { vtk: true }
    }
}

/// A case that could not be loaded: every problem found, each naming its key.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseError {
    /// The file (or "<string>").
    pub file: PathBuf,
    /// One line per problem.
    pub problems: Vec<String>,
}

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, p) in self.problems.iter().enumerate() {
            if k > 0 {
                writeln!(f)?;
            }
            write!(f, "{}: {}", self.file.display(), p)?;
        }
        Ok(())
    }
}

impl std::error::Error for CaseError {}

impl Case {
    /// Parses a case from TOML text (`file` is used in messages only).
    ///
    /// The parser stops at the first schema error (unknown key, wrong type, missing key); to
    /// report more than one, the line at fault is blanked out and the text parsed again, up to
    /// [`MAX_SCHEMA_PROBLEMS`] times, as long as the fault is on a one-line `key = value`. A
    /// "missing" error for a key already reported is not repeated.
    pub fn from_toml(text: &str, file: &Path) -> Result<Case, CaseError> {
        parse_toml::<Case>(text, file)
    }

    /// Reads and parses a case file.
    pub fn load(path: &Path) -> Result<Case, CaseError> {
        let text = std::fs::read_to_string(path).map_err(|e| CaseError {
            file: path.to_path_buf(),
            problems: vec![format!("cannot read the case file: {e}")],
        })?;
        let mut case = Self::from_toml(&text, path)?;
        if case.name.is_none() {
            case.name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        }
        Ok(case)
    }

    /// The case name.
    pub fn display_name(&self) -> &str {
        self.name.as_deref().unwrap_or("case")
    }
}

/// Parses TOML text into `T` (a case, or a study's sections of a case file; `file` is used
/// in messages only), reporting up to [`MAX_SCHEMA_PROBLEMS`] schema problems at once (see
/// [`Case::from_toml`]).
pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, file: &Path) -> Result<T, CaseError> {
    let first = match toml::from_str::<T>(text) {
        Ok(c) => return Ok(c),
        Err(e) => e,
    };
    let mut problems = vec![one_line(&first, text)];
    let mut keys: Vec<String> = fault_key(&first, text).into_iter().collect();
    let mut work = text.to_string();
    let mut err = first;
    while problems.len() < MAX_SCHEMA_PROBLEMS {
        let Some(blanked) = blank_fault_line(&err, &work) else {
            break;
        };
        work = blanked;
        match toml::from_str::<T>(&work) {
            Ok(_) => break,
            Err(e) => {
                let msg = e.message();
                // A syntax error from blanking (e.g. a broken multi-line value) ends it.
                if e.span().is_none() && !msg.starts_with("missing field") {
                    break;
                }
                if let Some(missing) = missing_field(msg) {
                    if keys.iter().any(|k| k == missing) {
                        break;
                    }
                }
                if let Some(k) = fault_key(&e, &work) {
                    keys.push(k);
                }
                let line = one_line(&e, &work);
                if problems.contains(&line) {
                    break;
                }
                problems.push(line);
                err = e;
            }
        }
    }
    Err(CaseError {
        file: file.to_path_buf(),
        problems,
    })
}

/// At most this many schema problems are reported from one case file.
pub const MAX_SCHEMA_PROBLEMS: usize = 20;

/// The key named by a "missing field `k`" message.
fn missing_field(msg: &str) -> Option<&str> {
    let rest = msg.strip_prefix("missing field `")?;
    rest.split('`').next()
}

/// The byte range of the line holding the error's span, if any.
fn fault_line(e: &toml::de::Error, text: &str) -> Option<(usize, usize)> {
    let span = e.span()?;
    let mut start = span.start.min(text.len());
    while !text.is_char_boundary(start) {
        start -= 1;
    }
    let line_start = text[..start].rfind('\n').map_or(0, |k| k + 1);
    let line_end = text[start..].find('\n').map_or(text.len(), |k| start + k);
    Some((line_start, line_end))
}

/// The key of the `key = value` line at fault, if the error is on one.
fn fault_key(e: &toml::de::Error, text: &str) -> Option<String> {
    let (a, b) = fault_line(e, text)?;
    let line = text.get(a..b)?;
    let (key, _) = line.split_once('=')?;
    let key = key.trim();
    (!key.is_empty() && !key.starts_with('[') && !key.starts_with('#')).then(|| key.to_string())
}

/// The text with the `key = value` line at fault replaced by an empty line, or `None` when
/// the fault is not on such a line (a table header, a multi-line value, no position).
fn blank_fault_line(e: &toml::de::Error, text: &str) -> Option<String> {
    if missing_field(e.message()).is_some() {
        return None;
    }
    let (a, b) = fault_line(e, text)?;
    let line = text.get(a..b)?;
    let trimmed = line.trim_start();
    if trimmed.starts_with('[')
        || trimmed.starts_with('#')
        || !line.contains('=')
        || line.contains("[[")
    {
        return None;
    }
    // Brackets and braces must balance on the line (a one-line value).
    let opens = line.matches(['[', '{']).count();
    let closes = line.matches([']', '}']).count();
    if opens != closes {
        return None;
    }
    let mut out = String::with_capacity(text.len());
    out.push_str(&text[..a]);
    out.push_str(&text[b..]);
    Some(out)
}

/// A TOML error on one line: "line L, column C: key `k`: message".
fn one_line(e: &toml::de::Error, text: &str) -> String {
    let msg = e.message().replace('\n', " ");
    let mut s = String::new();
    if let Some(span) = e.span() {
        let mut start = span.start.min(text.len());
        while !text.is_char_boundary(start) {
            start -= 1;
        }
        let line_no = text[..start].matches('\n').count() + 1;
        let line_start = text[..start].rfind('\n').map_or(0, |k| k + 1);
        let col = text[line_start..start].chars().count() + 1;
        let _ = std::fmt::Write::write_fmt(&mut s, format_args!("line {line_no}, column {col}: "));
        // Name the key whose value is at fault, if the span is on a `key = value` line and
        // the message does not name it already.
        let line = text[line_start..].lines().next().unwrap_or("");
        if let Some((key, _)) = line.split_once('=') {
            let key = key.trim();
            if !key.is_empty()
                && !key.starts_with('[')
                && !key.starts_with('#')
                && !msg.contains(key)
            {
                let _ = std::fmt::Write::write_fmt(&mut s, format_args!("key `{key}`: "));
            }
        }
    }
    s.push_str(msg.trim());
    s
}

/// An axis of the lattice, read and written as "x", "y" or "z" (`flow_axis`,
/// `domain.periodic`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// The first axis.
    #[default]
    X,
    /// The second axis.
    Y,
    /// The third axis (3D only).
    Z,
}

impl Axis {
    /// The case-file name.
    pub fn name(self) -> &'static str {
        match self {
            Axis::X => "x",
            Axis::Y => "y",
            Axis::Z => "z",
        }
    }

    /// The index of the axis in `dims` dimensions, `None` where it has none (`z` in 2D).
    pub fn index(self, dims: usize) -> Option<usize> {
        let k = self as usize;
        (k < dims).then_some(k)
    }

    /// The allowed names in `dims` dimensions, for messages: "x, y" or "x, y, z".
    pub fn allowed(dims: usize) -> &'static str {
        if dims == 3 {
            "x, y, z"
        } else {
            "x, y"
        }
    }
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A key that is still read, and acts as documented, but is deprecated: what is set and what
/// to use instead (`rheosph check` and `rheosph run` print one line per key set).
#[derive(Clone, Debug, PartialEq)]
pub struct Deprecation {
    /// The key, with its table (`sph.xsph_epsilon`).
    pub key: &'static str,
    /// The value given.
    pub value: String,
    /// What to use instead.
    pub instead: &'static str,
}

impl fmt::Display for Deprecation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "key `{}` = {} is deprecated: {}",
            self.key, self.value, self.instead
        )
    }
}

impl Case {
    /// The deprecated keys this case sets to anything but their default (docs/case-format.md
    /// names each with what replaces it).
    pub fn deprecations(&self) -> Vec<Deprecation> {
        let mut out = Vec::new();
        let sph = &self.sph;
        if sph.xsph_epsilon != 0.0 {
            out.push(Deprecation {
                key: "sph.xsph_epsilon",
                value: sph.xsph_epsilon.to_string(),
                instead: "use `sph.shifting` (particle shifting, e.g. 2) to keep the particles ordered; XSPH is not part of the paper's scheme and is refused with the implicit pressure",
            });
        }
        if sph.wall_pressure_projection {
            out.push(Deprecation {
                key: "sph.wall_pressure_projection",
                value: "true".into(),
                instead: "use `sph.wall_pressure = \"split\"`, which removes the along-wall push of the wall pressure under a heap and keeps the hydrostatic tank within its tolerance (docs/equations.md \"Wall pressure\")",
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
dimension = 2
dx_m = 0.01
gravity_m_s2 = [0.0, -9.81]
end_time_s = 1.0
output_interval_s = 0.1
[material]
model = "newtonian"
mu_pa_s = 0.001
density_kg_m3 = 1000.0
[[fluid]]
min_m = [0.0, 0.0]
max_m = [0.1, 0.1]
[[walls]]
kind = "tank"
min_m = [0.0, 0.0]
max_m = [0.5, 0.5]
open = ["+y"]
condition = { murata = { tau_sy_Pa = 2.0, eta_s_Pa_s_per_m = 100.0 } }
"#;

    /// Axes read as their names; a name outside x, y, z is refused naming the key, the value
    /// and the allowed names; `z` has no index in 2D.
    #[test]
    fn axes_read_their_names_and_refuse_others() {
        let text = MINIMAL.replace("dx_m = 0.01", "dx_m = 0.01\nflow_axis = \"y\"");
        let c = Case::from_toml(&text, Path::new("t.toml")).expect("parses");
        assert_eq!(c.flow_axis, Axis::Y);
        assert_eq!(Axis::Y.index(2), Some(1));
        assert_eq!(Axis::Z.index(2), None);
        assert_eq!(Axis::Z.index(3), Some(2));
        let text = MINIMAL.replace("dx_m = 0.01", "dx_m = 0.01\nflow_axis = \"w\"");
        let e = Case::from_toml(&text, Path::new("t.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("flow_axis") && e.contains("`w`") && e.contains("`x`, `y`, `z`"),
            "{e}"
        );
    }

    /// The deprecated keys are read and named with what replaces them; the defaults name
    /// none.
    #[test]
    fn deprecated_keys_are_read_and_named() {
        let c = Case::from_toml(MINIMAL, Path::new("t.toml")).expect("parses");
        assert!(c.deprecations().is_empty());
        let text = MINIMAL.replace(
            "[[fluid]]",
            "[sph]\nxsph_epsilon = 0.5\nwall_pressure_projection = true\n[[fluid]]",
        );
        let c = Case::from_toml(&text, Path::new("t.toml")).expect("still read");
        assert_eq!(c.sph.xsph_epsilon, 0.5);
        let d: Vec<String> = c.deprecations().iter().map(|d| d.to_string()).collect();
        assert_eq!(d.len(), 2, "{d:?}");
        assert!(d[0].contains("sph.xsph_epsilon") && d[0].contains("sph.shifting"));
        assert!(d[1].contains("sph.wall_pressure_projection") && d[1].contains("split"));
    }

    #[test]
    fn minimal_case_parses() {
        let c = Case::from_toml(MINIMAL, Path::new("t.toml")).expect("parses");
        assert_eq!(c.dimension, 2);
        assert_eq!(c.h_over_dx, 1.3);
        assert_eq!(c.walls[0].open, vec!["+y".to_string()]);
        assert!(matches!(
            c.walls[0].condition,
            crate::model::walls::WallCondition::Murata { .. }
        ));
    }

    #[test]
    fn unknown_key_is_named_with_its_line() {
        let text = MINIMAL.replace("dx_m = 0.01", "dx_m = 0.01\nd_x = 3");
        let e = Case::from_toml(&text, Path::new("t.toml")).unwrap_err();
        let s = e.to_string();
        assert!(s.contains("d_x") && s.contains("line"), "{s}");
        assert_eq!(s.lines().count(), 1, "{s}");
    }

    #[test]
    fn wrong_type_and_missing_key_are_named() {
        let e = Case::from_toml(
            &MINIMAL.replace("dx_m = 0.01", "dx_m = \"small\""),
            Path::new("t.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("dx_m") || e.contains("invalid type"), "{e}");
        let e = Case::from_toml(&MINIMAL.replace("dx_m = 0.01", ""), Path::new("t.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("dx_m"), "{e}");
        let e = Case::from_toml(
            &MINIMAL.replace("kind = \"tank\"", "kind = \"tunk\""),
            Path::new("t.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("tunk"), "{e}");
    }
}
