//! Checkpoints: everything a run needs to continue bit for bit, in one binary file.
//!
//! A checkpoint holds the particle arrays in their current (cell-sorted) storage order,
//! including ids, masses and the rheology state; sigma_n and the per-particle results of the
//! last force evaluation (the `pressure` sigma_n mode reads them, lagged); the clock (time,
//! step, the time step and its limit, counters); the wall positions and velocities; the Verlet
//! reference positions the neighbour lists were built from (so the lists are rebuilt on resume
//! from exactly those positions and go stale at the same steps); the [`Recorder`] state (rows,
//! series, probe files, next frame) and the run loop's next output and checkpoint times; and
//! the case itself (JSON) with its hash, so that a checkpoint is never resumed with another
//! case.
//!
//! File layout (little endian): the 12 bytes `RHEOSPH-CKPT`, the format version (u32), the
//! payload length (u64), the FNV-1a 64 hash of the payload (u64), then the payload: a
//! [`Checkpoint`] encoded with `postcard` (floats are stored as their IEEE 754 bits, so they
//! round-trip exactly).
//!
//! Files: `DIR/checkpoint/latest.bin`, and the one before it as `DIR/checkpoint/previous.bin`.
//! Writing renames `latest.bin` to `previous.bin`, then writes the new `latest.bin` atomically
//! (temp file, fsync, rename): a crash at any point leaves at least one complete checkpoint,
//! and [`find_latest`] falls back to `previous.bin` when `latest.bin` is missing or damaged.
//!
//! [`Recorder`]: crate::io::run_output::Recorder
//!
//! Nothing can be forgotten: `capture` names every field of the structs it mirrors
//! (`Fluid`, `Walls`, `Derived`, `Limits`) and `Simulation` names its own in
//! `Simulation::checkpointed_reference`, all without `..`, so a field added to any of them does
//! not compile until it is stored or marked as recomputed on resume. The rheology state is stored
//! by the names of the fields the model declares (`RheologyModel::STATE`), one column each, so a
//! checkpoint knows no model's state. The stored state itself is
//! the serde struct [`SimState`]; resumed runs are bit-identical to uninterrupted ones
//! (`crates/rheosph/tests/cli/robustness.rs`).

use crate::base::dim::{from_slice, Tensor, Vector};
use crate::io::atomic::write_atomic;
use crate::io::run_output::RecorderState;
use crate::model::rheology::{MaterialState, Rheology};
use crate::particles::{Derived, Fluid, Walls};
use crate::solver::timestep::{DtLimit, Limits};
use crate::solver::Simulation;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The first bytes of a checkpoint file.
pub const MAGIC: &[u8; 12] = b"RHEOSPH-CKPT";
/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 3;
/// Folder of the checkpoints inside an output folder.
pub const FOLDER: &str = "checkpoint";
/// The latest checkpoint.
pub const LATEST: &str = "latest.bin";
/// The one before it.
pub const PREVIOUS: &str = "previous.bin";
const HEADER_LEN: usize = 12 + 4 + 8 + 8;
/// Numbers per particle of [`Derived`] besides the stress tensor.
const DERIVED_SCALARS: usize = 8;

/// A whole checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// [`case_hash`] of the case.
    pub case_hash: u64,
    /// The case, as JSON.
    pub case_json: String,
    /// The case file the run was started from (for messages).
    pub case_file: String,
    /// 2 or 3.
    pub dimension: u32,
    /// The solver state.
    pub sim: SimState,
    /// The outputs so far.
    pub recorder: RecorderState,
    /// The next output time of the run loop (s).
    pub next_output_s: f64,
    /// The checkpoint interval of the run (s of simulated time), if any.
    pub checkpoint_every_s: Option<f64>,
    /// The next checkpoint time (s), if any.
    pub next_checkpoint_s: Option<f64>,
}

/// The solver state of a checkpoint; vectors are flattened, `dimension` numbers each.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimState {
    /// Simulated time (s).
    pub time_s: f64,
    /// Steps taken.
    pub step: u64,
    /// Last time step (s).
    pub dt_s: f64,
    /// Its limit (see [`limit_code`]).
    pub dt_limit: u8,
    /// The scheme's step before landing on an output time (s), and its limit.
    pub natural_dt_s: f64,
    /// Limit of `natural_dt_s`.
    pub natural_dt_limit: u8,
    /// Force, Courant and viscous limits of the last step (s).
    pub last_limits_s: [f64; 3],
    /// Force evaluations so far.
    pub force_evals: u64,
    /// Neighbour-list rebuilds so far.
    pub rebuilds: u64,
    /// Particle ids.
    pub id: Vec<u32>,
    /// Positions (m).
    pub x: Vec<f64>,
    /// Velocities (m/s).
    pub v: Vec<f64>,
    /// Densities (kg/m^3).
    pub rho: Vec<f64>,
    /// Masses (kg).
    pub mass: Vec<f64>,
    /// The rheology model's name (`model = "..."`).
    pub model: String,
    /// The model's per-particle state, one column per field it declares (flags as 0 or 1).
    pub state: Vec<StateColumn>,
    /// sigma_n (Pa).
    pub sigma_n: Vec<f64>,
    /// The last force evaluation's per-particle results, `8 + D^2` numbers each.
    pub derived: Vec<f64>,
    /// Verlet reference positions of the fluid (m).
    pub x_ref: Vec<f64>,
    /// Verlet reference positions of the walls (m).
    pub wx_ref: Vec<f64>,
    /// Wall positions (m).
    pub walls_x: Vec<f64>,
    /// Wall velocities (m/s).
    pub walls_v: Vec<f64>,
}

/// One named per-particle state field of the rheology model, in storage order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StateColumn {
    /// The field's name ([`crate::model::rheology::StateField::name`]).
    pub name: String,
    /// Its value per particle.
    pub values: Vec<f64>,
}

/// A stable 64-bit FNV-1a hash.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The hash of a case as given (its JSON form, see [`crate::run::RunInput::as_given`]):
/// FNV-1a of the JSON text without the name (so comments, layout and the file name do not
/// count; every value does).
pub fn case_hash(case_as_given: &serde_json::Value) -> u64 {
    let mut c = case_as_given.clone();
    if let Some(name) = c.get_mut("name") {
        *name = serde_json::Value::Null;
    }
    fnv1a(serde_json::to_string(&c).unwrap_or_default().as_bytes())
}

/// The code of a time-step limit in a checkpoint.
pub fn limit_code(l: DtLimit) -> u8 {
    match l {
        DtLimit::Force => 0,
        DtLimit::Courant => 1,
        DtLimit::Viscous => 2,
        DtLimit::Output => 3,
        DtLimit::Max => 4,
        DtLimit::Velocity => 5,
        DtLimit::Acoustic => 6,
    }
}

fn limit_of(c: u8) -> DtLimit {
    match c {
        0 => DtLimit::Force,
        1 => DtLimit::Courant,
        2 => DtLimit::Viscous,
        4 => DtLimit::Max,
        5 => DtLimit::Velocity,
        6 => DtLimit::Acoustic,
        _ => DtLimit::Output,
    }
}

fn flat<const D: usize>(v: &[Vector<D>]) -> Vec<f64> {
    v.iter().flat_map(|x| x.iter().copied()).collect()
}

fn unflat<const D: usize>(v: &[f64], what: &str, n: usize) -> Result<Vec<Vector<D>>, String> {
    if v.len() != n * D {
        return Err(format!(
            "{what}: {} numbers for {n} particles in {D}D",
            v.len()
        ));
    }
    Ok(v.chunks_exact(D).filter_map(from_slice::<D>).collect())
}

/// Captures the state of a run; `case_as_given` is the case as the user wrote it (JSON), which
/// the checkpoint stores and hashes.
pub fn capture<const D: usize>(
    sim: &Simulation<D>,
    case_as_given: &serde_json::Value,
    case_file: &Path,
    recorder: RecorderState,
    next_output_s: f64,
    checkpoint_every_s: Option<f64>,
    next_checkpoint_s: Option<f64>,
) -> Checkpoint {
    let s = &sim.setup;
    let f = &s.fluid;
    // Every field of the structs a checkpoint mirrors is named (no `..`): a new field does not
    // compile until it is stored here or said to be recomputed (Simulation's own fields:
    // `Simulation::checkpointed_reference`).
    let Fluid {
        id,
        x,
        v,
        rho,
        mass,
        state,
    } = f;
    let Walls {
        x: walls_x,
        v: walls_v,
        // From the case (rebuilt with the same particles).
        x0: _,
        // From the motion law at the step's start time (`Simulation::move_walls`).
        a: _,
        normal: _,
        depth: _,
        wall: _,
    } = &s.walls;
    let mut derived = Vec::with_capacity(f.len() * (DERIVED_SCALARS + D * D));
    for d in &sim.derived {
        let Derived {
            p,
            c,
            gamma_dot,
            viscosity,
            drho,
            mu_max,
            p_over_rho2,
            inv_rho,
            tau,
            // Recomputed within a step before they are read.
            drho_diffusion: _,
            t_hat: _,
        } = d;
        derived.extend_from_slice(&[
            *p,
            *c,
            *gamma_dot,
            *viscosity,
            *drho,
            *mu_max,
            *p_over_rho2,
            *inv_rho,
        ]);
        derived.extend(tau.iter().copied());
    }
    let state_columns = s
        .rheology
        .state_fields()
        .iter()
        .map(|sf| StateColumn {
            name: sf.name.to_string(),
            values: state.iter().map(|st| sf.get(st)).collect(),
        })
        .collect();
    let (x_ref, wx_ref) = sim.checkpointed_reference();
    let Limits {
        force_s,
        courant_s,
        viscous_s,
        // Not stored: it only names the limit of the implicit pressure's next step.
        acoustic_s: _,
    } = sim.last_limits;
    Checkpoint {
        case_hash: case_hash(case_as_given),
        case_json: serde_json::to_string(case_as_given).unwrap_or_default(),
        case_file: case_file.display().to_string(),
        dimension: D as u32,
        sim: SimState {
            time_s: sim.time_s,
            step: sim.step,
            dt_s: sim.dt_s,
            dt_limit: limit_code(sim.dt_limit),
            natural_dt_s: sim.natural_dt.0,
            natural_dt_limit: limit_code(sim.natural_dt.1),
            last_limits_s: [force_s, courant_s, viscous_s],
            force_evals: sim.force_evals,
            rebuilds: sim.rebuilds,
            id: id.clone(),
            x: flat(x),
            v: flat(v),
            rho: rho.clone(),
            mass: mass.clone(),
            model: s.rheology.name().to_string(),
            state: state_columns,
            sigma_n: sim.sigma_n.clone(),
            derived,
            x_ref: flat(x_ref),
            wx_ref: flat(wx_ref),
            walls_x: flat(walls_x),
            walls_v: flat(walls_v),
        },
        recorder,
        next_output_s,
        checkpoint_every_s,
        next_checkpoint_s,
    }
}

/// Puts a checkpoint's state into a simulation freshly built from the same case.
pub fn apply<const D: usize>(ck: &Checkpoint, sim: &mut Simulation<D>) -> Result<(), String> {
    let st = &ck.sim;
    let n = sim.n_fluid();
    let nw = sim.setup.walls.len();
    if ck.dimension as usize != D {
        return Err(format!(
            "the checkpoint is {}D, the case {D}D",
            ck.dimension
        ));
    }
    // With `health.leaving_domain = "remove"` the run may have taken particles out: the
    // checkpoint then holds fewer than the case makes, each id once.
    let n_case = n;
    let n = if sim.bounds.remove_leaving && st.id.len() <= n_case {
        st.id.len()
    } else {
        n_case
    };
    let scalars = [
        ("id", st.id.len()),
        ("rho", st.rho.len()),
        ("mass", st.mass.len()),
        ("sigma_n", st.sigma_n.len()),
    ];
    for (what, len) in scalars {
        if len != n {
            return Err(format!(
                "{what}: {len} values, but the case has {n} fluid particles"
            ));
        }
    }
    let state = state_of(st, &sim.setup.rheology, n)?;
    let per = DERIVED_SCALARS + D * D;
    if st.derived.len() != n * per {
        return Err(format!(
            "derived: {} numbers for {n} particles",
            st.derived.len()
        ));
    }
    let x = unflat::<D>(&st.x, "x", n)?;
    let v = unflat::<D>(&st.v, "v", n)?;
    let x_ref = unflat::<D>(&st.x_ref, "x_ref", n)?;
    let wx_ref = unflat::<D>(&st.wx_ref, "wx_ref", nw)?;
    let wx = unflat::<D>(&st.walls_x, "walls_x", nw)?;
    let wv = unflat::<D>(&st.walls_v, "walls_v", nw)?;
    let mut ids = st.id.clone();
    ids.sort_unstable();
    if n == n_case && ids.iter().enumerate().any(|(k, &id)| id as usize != k) {
        return Err("id: not a permutation of the particle indices".into());
    }
    if ids.windows(2).any(|w| w[0] == w[1]) || ids.last().is_some_and(|&l| l as usize >= n_case) {
        return Err("id: not distinct indices of the case's particles".into());
    }
    {
        let f = &mut sim.setup.fluid;
        f.id.clone_from(&st.id);
        f.x = x;
        f.v = v;
        f.rho.clone_from(&st.rho);
        f.mass.clone_from(&st.mass);
        f.state = state;
        let w = &mut sim.setup.walls;
        w.x = wx;
        w.v = wv;
    }
    if n != n_case {
        // The kept particles' masses are the checkpoint's; the per-step arrays are resized
        // here and recomputed by the next evaluation.
        sim.resize_step_arrays(n);
    }
    sim.sigma_n.clone_from(&st.sigma_n);
    sim.derived = st
        .derived
        .chunks_exact(per)
        .map(|c| Derived {
            p: c[0],
            c: c[1],
            gamma_dot: c[2],
            viscosity: c[3],
            drho: c[4],
            // Only read within a step (recomputed by its first evaluation).
            drho_diffusion: 0.0,
            mu_max: c[5],
            p_over_rho2: c[6],
            inv_rho: c[7],
            tau: Tensor::<D>::from_column_slice(&c[DERIVED_SCALARS..]),
            // Recomputed by the first pass of every evaluation before it is read.
            t_hat: Tensor::<D>::zeros(),
        })
        .collect();
    sim.rebuild_lists_from(x_ref, wx_ref)?;
    sim.time_s = st.time_s;
    sim.step = st.step;
    sim.dt_s = st.dt_s;
    sim.dt_limit = limit_of(st.dt_limit);
    sim.natural_dt = (st.natural_dt_s, limit_of(st.natural_dt_limit));
    sim.last_limits = Limits {
        force_s: st.last_limits_s[0],
        courant_s: st.last_limits_s[1],
        viscous_s: st.last_limits_s[2],
        // Not stored: it only names the limit of the implicit pressure's next step.
        acoustic_s: f64::INFINITY,
    };
    sim.force_evals = st.force_evals;
    sim.rebuilds = st.rebuilds;
    Ok(())
}

/// The per-particle rheology state of a checkpoint: every field the case's model declares, by
/// name, `n` values each; a checkpoint of another model, or one missing or adding a field, is
/// refused.
fn state_of(st: &SimState, rheology: &Rheology, n: usize) -> Result<Vec<MaterialState>, String> {
    if st.model != rheology.name() {
        return Err(format!(
            "the checkpoint is of model \"{}\", the case's material is \"{}\"",
            st.model,
            rheology.name()
        ));
    }
    let fields = rheology.state_fields();
    let names: Vec<&str> = st.state.iter().map(|c| c.name.as_str()).collect();
    let declared: Vec<&str> = fields.iter().map(|f| f.name).collect();
    if names != declared {
        return Err(format!(
            "state fields {names:?}, but model \"{}\" has {declared:?}",
            rheology.name()
        ));
    }
    let mut out = vec![rheology.initial_state(); n];
    for (sf, col) in fields.iter().zip(&st.state) {
        if col.values.len() != n {
            return Err(format!(
                "{}: {} values, but the case has {n} fluid particles",
                col.name,
                col.values.len()
            ));
        }
        for (s, &v) in out.iter_mut().zip(&col.values) {
            sf.set(s, v);
        }
    }
    Ok(out)
}

/// Encodes a checkpoint into the file layout of the module documentation.
pub fn encode(ck: &Checkpoint) -> Result<Vec<u8>, String> {
    let payload =
        postcard::to_stdvec(ck).map_err(|e| format!("cannot encode the checkpoint: {e}"))?;
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&fnv1a(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    Ok(out)
}

/// Decodes a checkpoint, checking its tag, version, length and hash.
pub fn decode(bytes: &[u8]) -> Result<Checkpoint, String> {
    if bytes.len() < HEADER_LEN || &bytes[..12] != MAGIC {
        return Err("not a rheosph checkpoint (no RHEOSPH-CKPT tag)".into());
    }
    let word = |a: usize, b: usize| bytes.get(a..b).unwrap_or(&[]).to_vec();
    let version = u32::from_le_bytes(word(12, 16).try_into().unwrap_or([0; 4]));
    if version != FORMAT_VERSION {
        return Err(format!(
            "checkpoint format version {version}; this build reads version {FORMAT_VERSION} only \
             (the checkpoint was written by another version of rheosph: run the case again \
             from the start, without --resume)"
        ));
    }
    let len = u64::from_le_bytes(word(16, 24).try_into().unwrap_or([0; 8])) as usize;
    let hash = u64::from_le_bytes(word(24, 32).try_into().unwrap_or([0; 8]));
    let payload = &bytes[HEADER_LEN..];
    if payload.len() != len {
        return Err(format!(
            "checkpoint truncated or damaged: payload of {} bytes, {len} expected",
            payload.len()
        ));
    }
    if fnv1a(payload) != hash {
        return Err("checkpoint damaged: its hash does not match".into());
    }
    postcard::from_bytes(payload).map_err(|e| format!("checkpoint damaged: {e}"))
}

/// Reads a checkpoint file.
pub fn read(path: &Path) -> Result<Checkpoint, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    decode(&bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// Writes a checkpoint into `out_dir/checkpoint/latest.bin` (the previous one kept as
/// `previous.bin`); returns the path.
pub fn write(out_dir: &Path, ck: &Checkpoint) -> std::io::Result<PathBuf> {
    let bytes = encode(ck).map_err(std::io::Error::other)?;
    let dir = out_dir.join(FOLDER);
    std::fs::create_dir_all(&dir)?;
    let latest = dir.join(LATEST);
    if latest.exists() {
        std::fs::rename(&latest, dir.join(PREVIOUS))?;
    }
    write_atomic(&latest, &bytes)?;
    Ok(latest)
}

/// The newest readable checkpoint of an output folder: `latest.bin`, else `previous.bin`.
pub fn find_latest(out_dir: &Path) -> Result<(PathBuf, Checkpoint), String> {
    let dir = out_dir.join(FOLDER);
    let mut errs = Vec::new();
    for name in [LATEST, PREVIOUS] {
        let p = dir.join(name);
        if !p.exists() {
            continue;
        }
        match read(&p) {
            Ok(c) => return Ok((p, c)),
            Err(e) => errs.push(e),
        }
    }
    if errs.is_empty() {
        Err(format!(
            "{}: no checkpoint ({LATEST} or {PREVIOUS}) to resume from; a run writes one with \
             --checkpoint-every SECONDS or when it is interrupted",
            dir.display()
        ))
    } else {
        Err(errs.join("; "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Checkpoint {
        Checkpoint {
            case_hash: 7,
            case_json: "{}".into(),
            case_file: "c.toml".into(),
            dimension: 2,
            sim: SimState {
                time_s: 0.1 + 0.2,
                step: 3,
                dt_s: 1e-300,
                dt_limit: 1,
                natural_dt_s: f64::MIN_POSITIVE,
                natural_dt_limit: 0,
                last_limits_s: [f64::INFINITY, 1.0, -0.0],
                force_evals: 6,
                rebuilds: 1,
                id: vec![1, 0],
                x: vec![0.1, 0.2, 0.3, std::f64::consts::PI],
                v: vec![-0.0, 1e-310, 5.0, 6.0],
                rho: vec![1000.0, 1000.000000001],
                mass: vec![0.1, 0.1],
                model: "vgm".into(),
                state: vec![
                    StateColumn {
                        name: "theta_rad".into(),
                        values: vec![0.2, 0.3],
                    },
                    StateColumn {
                        name: "failed".into(),
                        values: vec![1.0, 0.0],
                    },
                ],
                sigma_n: vec![0.0, 1.0],
                derived: vec![],
                x_ref: vec![],
                wx_ref: vec![],
                walls_x: vec![],
                walls_v: vec![],
            },
            recorder: RecorderState::default(),
            next_output_s: 0.5,
            checkpoint_every_s: Some(0.25),
            next_checkpoint_s: None,
        }
    }

    #[test]
    fn round_trips_floats_exactly() {
        let ck = sample();
        let back = decode(&encode(&ck).expect("encode")).expect("decode");
        assert_eq!(back, ck);
        for (a, b) in ck.sim.v.iter().zip(&back.sim.v) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    #[test]
    fn damaged_files_are_refused() {
        let bytes = encode(&sample()).expect("encode");
        let e = decode(&bytes[..bytes.len() - 3]).unwrap_err();
        assert!(e.contains("truncated"), "{e}");
        let mut flipped = bytes.clone();
        let last = flipped.len() - 1;
        flipped[last] ^= 1;
        assert!(decode(&flipped).unwrap_err().contains("hash"));
        let mut other = bytes.clone();
        other[12] = 99;
        assert!(decode(&other).unwrap_err().contains("version"));
        // a checkpoint of the format before named state fields (version 2) is refused, saying why
        let mut old = bytes.clone();
        old[12..16].copy_from_slice(&2u32.to_le_bytes());
        let e = decode(&old).unwrap_err();
        assert!(
            e.contains("format version 2; this build reads version 3 only")
                && e.contains("--resume"),
            "{e}"
        );
        assert!(decode(b"hello")
            .unwrap_err()
            .contains("not a rheosph checkpoint"));
    }
}
