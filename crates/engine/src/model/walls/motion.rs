//! Prescribed wall motion. Three laws, each evaluated in closed form from the time `t` (never
//! by integrating a velocity over the time steps, so a change of law inside a step is exact at
//! the step's ends):
//!
//! - constant velocity from a start time until it has moved a given distance or for a given
//!   time (the L-flow gate of Cao & Li 2017, Section 4.2, rises at 0.1 m/s and stops after
//!   0.25 m): `motion = { velocity_m_s = [0, 0.1], start_s = 0, stop_after_m = 0.25 }`;
//! - piecewise constant acceleration (`segments`), optionally repeated with a period (the JIS
//!   R 5201 flow table: raised by a cam, let fall freely 12.5 mm, stopped on its frame, 15
//!   times in 15 s);
//! - a tabulated time-displacement file (`table`), linearly interpolated.
//!
//! The wall acceleration of the law enters the wall pressure of Adami et al. 2012, Eq. 27
//! (docs/equations.md "Wall pressure").

use crate::base::dim::{from_slice, Vector};
use serde::Deserialize;
use std::path::Path;

mod table;
pub use table::read_table;

/// Most segments of one law, most repeats and most table rows (guards against typos that
/// would allocate without bound).
const MAX_SEGMENTS: usize = 10_000;
const MAX_REPEAT: u64 = 1_000_000_000;

/// Times within `change_eps(t)` of a change of a law (segment start or end, table row) count
/// as at or after the change, so that a time step landing on a change (its time summed in
/// another order, e.g. `start + k period + t_i` against `t - k period`) sees the new state.
pub(crate) fn change_eps(t_s: f64) -> f64 {
    1e-12 * (1.0 + t_s.abs())
}

/// With `repeat > 1`, the displacement at the end of the segments must be back at the start
/// within this fraction of the largest displacement of the period (plus 1e-12 m).
pub const CLOSURE_TOLERANCE: f64 = 1e-6;

/// `motion = { ... }` of a `[[walls]]` entry: exactly one of `velocity_m_s` (constant
/// velocity), `segments` or `table`; `start_s` for all three.
#[derive(Clone, Debug, Default, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MotionConfig {
    /// Velocity while moving (m/s), the constant-velocity law (empty: not this law).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub velocity_m_s: Vec<f64>,
    /// Time the motion starts (s).
    #[serde(default)]
    pub start_s: f64,
    /// Stop after this distance (m), constant velocity.
    #[serde(default)]
    pub stop_after_m: Option<f64>,
    /// Stop after this duration of motion (s), constant velocity.
    #[serde(default)]
    pub stop_after_s: Option<f64>,
    /// Constant-acceleration segments, one after the other from `start_s`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub segments: Vec<SegmentConfig>,
    /// How many times the segments run (default 1), one period apart.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repeat: Option<u64>,
    /// Time from one repeat's start to the next (s); required with `repeat > 1`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period_s: Option<f64>,
    /// A CSV file `time_s,x_m,y_m[,z_m]` of displacements, relative to the case file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<String>,
}

/// One constant-acceleration segment: `{ velocity_m_s = [..], acceleration_m_s2 = [..],
/// duration_s = .. }`.
#[derive(Clone, Debug, Default, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SegmentConfig {
    /// Velocity at the start of the segment (m/s); without it the segment continues from the
    /// end velocity of the previous one (the first one of a period from rest). Giving it makes
    /// an abrupt change of velocity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_m_s: Option<Vec<f64>>,
    /// Acceleration during the segment (m/s^2), default zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration_m_s2: Option<Vec<f64>>,
    /// Duration (s), > 0.
    pub duration_s: f64,
}

/// A resolved motion law.
#[derive(Clone, Debug, PartialEq)]
pub enum Motion<const D: usize> {
    /// Constant velocity between two times.
    Constant(ConstantVelocity<D>),
    /// Piecewise constant acceleration, repeated.
    Segments(SegmentLaw<D>),
    /// Tabulated displacements, linear between the rows.
    Table(TableLaw<D>),
}

/// Constant velocity from `start_s` for `duration_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantVelocity<const D: usize> {
    /// Velocity while moving (m/s).
    pub velocity: Vector<D>,
    /// Start time (s).
    pub start_s: f64,
    /// Duration of the motion (s), may be infinite.
    pub duration_s: f64,
}

/// One resolved segment, with its state at its start (within a period).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment<const D: usize> {
    /// Start, from the start of the period (s).
    pub t0_s: f64,
    /// Duration (s).
    pub duration_s: f64,
    /// Displacement at the start (m).
    pub x0: Vector<D>,
    /// Velocity at the start (m/s).
    pub v0: Vector<D>,
    /// Acceleration (m/s^2).
    pub a: Vector<D>,
}

impl<const D: usize> Segment<D> {
    /// Displacement, velocity and acceleration `dt` after the segment's start.
    fn at(&self, dt: f64) -> (Vector<D>, Vector<D>, Vector<D>) {
        (
            self.x0 + self.v0 * dt + self.a * (0.5 * dt * dt),
            self.v0 + self.a * dt,
            self.a,
        )
    }
}

/// Segments from `start_s`, `repeat` times `period_s` apart; between the end of the segments
/// and the next period the wall is at rest at the end displacement.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentLaw<const D: usize> {
    /// Start time (s).
    pub start_s: f64,
    /// The segments of one period, in order, without gaps.
    pub segments: Vec<Segment<D>>,
    /// Number of periods.
    pub repeat: u64,
    /// Period (s), infinite for one run.
    pub period_s: f64,
    /// Displacement at the end of the segments (m).
    pub end: Vector<D>,
}

/// Displacements `x` at times `t_s` (from `start_s`), linear between them, held outside.
#[derive(Clone, Debug, PartialEq)]
pub struct TableLaw<const D: usize> {
    /// Time origin of the table (s).
    pub start_s: f64,
    /// Strictly increasing times (s).
    pub t_s: Vec<f64>,
    /// Displacements (m).
    pub x: Vec<Vector<D>>,
}

/// A problem with a motion key: (key, message).
pub type MotionError = (String, String);

fn vector_key<const D: usize>(v: &[f64], key: &str, unit: &str) -> Result<Vector<D>, MotionError> {
    from_slice::<D>(v)
        .filter(|v| v.iter().all(|c| c.is_finite()))
        .ok_or_else(|| {
            (
                key.to_string(),
                format!("{v:?}: must be {D} finite numbers ({unit})"),
            )
        })
}

impl MotionConfig {
    /// Resolves the motion, or says which key is wrong; a `table` path is taken as given
    /// (relative to the working directory). Cases use [`Self::resolve_in`].
    pub fn resolve<const D: usize>(&self, prefix: &str) -> Result<Motion<D>, MotionError> {
        self.resolve_in(prefix, Path::new(""))
    }

    /// Resolves the motion; a `table` path is relative to `case_dir` (the case file's folder).
    pub fn resolve_in<const D: usize>(
        &self,
        prefix: &str,
        case_dir: &Path,
    ) -> Result<Motion<D>, MotionError> {
        if !self.start_s.is_finite() || self.start_s < 0.0 {
            return Err((
                format!("{prefix}.start_s"),
                format!("{}: must be >= 0 s", self.start_s),
            ));
        }
        let laws = [
            !self.velocity_m_s.is_empty(),
            !self.segments.is_empty(),
            self.table.is_some(),
        ];
        let n_laws = laws.iter().filter(|&&b| b).count();
        if n_laws != 1 {
            return Err((
                prefix.to_string(),
                format!(
                    "{}: give exactly one of `velocity_m_s` (constant velocity), `segments` \
                     (constant-acceleration segments) or `table` (a time-displacement file)",
                    if n_laws == 0 {
                        "no motion law"
                    } else {
                        "more than one motion law"
                    }
                ),
            ));
        }
        // Keys of one law given with another.
        let foreign: &[(&str, bool)] = if laws[0] {
            &[
                ("repeat", self.repeat.is_some()),
                ("period_s", self.period_s.is_some()),
            ]
        } else {
            &[
                ("stop_after_m", self.stop_after_m.is_some()),
                ("stop_after_s", self.stop_after_s.is_some()),
                ("repeat", laws[2] && self.repeat.is_some()),
                ("period_s", laws[2] && self.period_s.is_some()),
            ]
        };
        if let Some((k, _)) = foreign.iter().find(|(_, given)| *given) {
            let law = if laws[0] {
                "velocity_m_s"
            } else if laws[1] {
                "segments"
            } else {
                "table"
            };
            return Err((format!("{prefix}.{k}"), format!("not allowed with `{law}`")));
        }
        if laws[0] {
            self.resolve_constant(prefix).map(Motion::Constant)
        } else if laws[1] {
            self.resolve_segments(prefix).map(Motion::Segments)
        } else {
            let name = self.table.as_deref().unwrap_or_default();
            let (t_s, x) = read_table::<D>(&case_dir.join(name))
                .map_err(|m| (format!("{prefix}.table"), m))?;
            Ok(Motion::Table(TableLaw {
                start_s: self.start_s,
                t_s,
                x,
            }))
        }
    }

    fn resolve_constant<const D: usize>(
        &self,
        prefix: &str,
    ) -> Result<ConstantVelocity<D>, MotionError> {
        let v = vector_key::<D>(&self.velocity_m_s, &format!("{prefix}.velocity_m_s"), "m/s")?;
        let mut duration = f64::INFINITY;
        if let Some(d) = self.stop_after_m {
            if !(d > 0.0 && d.is_finite()) {
                return Err((
                    format!("{prefix}.stop_after_m"),
                    format!("{d}: must be > 0 m"),
                ));
            }
            let speed = v.norm();
            if speed > 0.0 {
                duration = duration.min(d / speed);
            }
        }
        if let Some(t) = self.stop_after_s {
            if !(t > 0.0 && t.is_finite()) {
                return Err((
                    format!("{prefix}.stop_after_s"),
                    format!("{t}: must be > 0 s"),
                ));
            }
            duration = duration.min(t);
        }
        Ok(ConstantVelocity {
            velocity: v,
            start_s: self.start_s,
            duration_s: duration,
        })
    }

    fn resolve_segments<const D: usize>(&self, prefix: &str) -> Result<SegmentLaw<D>, MotionError> {
        if self.segments.len() > MAX_SEGMENTS {
            return Err((
                format!("{prefix}.segments"),
                format!("{} segments: at most {MAX_SEGMENTS}", self.segments.len()),
            ));
        }
        let mut segs: Vec<Segment<D>> = Vec::with_capacity(self.segments.len());
        let (mut t, mut x, mut v) = (0.0, Vector::<D>::zeros(), Vector::<D>::zeros());
        for (i, sc) in self.segments.iter().enumerate() {
            let p = format!("{prefix}.segments[{i}]");
            let d = sc.duration_s;
            if !(d > 0.0 && d.is_finite()) {
                return Err((format!("{p}.duration_s"), format!("{d}: must be > 0 s")));
            }
            if let Some(v0) = &sc.velocity_m_s {
                v = vector_key::<D>(v0, &format!("{p}.velocity_m_s"), "m/s")?;
            }
            let a = match &sc.acceleration_m_s2 {
                Some(a) => vector_key::<D>(a, &format!("{p}.acceleration_m_s2"), "m/s^2")?,
                None => Vector::<D>::zeros(),
            };
            let s = Segment {
                t0_s: t,
                duration_s: d,
                x0: x,
                v0: v,
                a,
            };
            let (x1, v1, _) = s.at(d);
            segs.push(s);
            t += d;
            x = x1;
            v = v1;
        }
        let repeat = self.repeat.unwrap_or(1);
        if repeat == 0 || repeat > MAX_REPEAT {
            return Err((
                format!("{prefix}.repeat"),
                format!("{repeat}: must be 1..={MAX_REPEAT}"),
            ));
        }
        let period = match self.period_s {
            Some(p) => {
                if !(p.is_finite() && p > 0.0 && p >= t) {
                    return Err((
                        format!("{prefix}.period_s"),
                        format!(
                            "{p}: must be finite and at least the segments' total duration {t} s"
                        ),
                    ));
                }
                p
            }
            None if repeat > 1 => {
                return Err((
                    format!("{prefix}.period_s"),
                    format!("missing: required with repeat = {repeat} (s, >= the segments' total duration {t} s)"),
                ))
            }
            None => f64::INFINITY,
        };
        let law = SegmentLaw {
            start_s: self.start_s,
            segments: segs,
            repeat,
            period_s: period,
            end: x,
        };
        if repeat > 1 {
            let (lo, hi) = law.bounds();
            let peak = lo.abs().max().max(hi.abs().max());
            let tol = CLOSURE_TOLERANCE * peak + 1e-12;
            if x.norm() > tol {
                return Err((
                    format!("{prefix}.segments"),
                    format!(
                        "end at displacement {:?} m: with repeat = {repeat} every period must \
                         end back at its start (within {tol:.3e} m, {CLOSURE_TOLERANCE} of the \
                         largest displacement {peak} m); check the durations and accelerations",
                        x.as_slice()
                    ),
                ));
            }
        }
        Ok(law)
    }
}

impl<const D: usize> SegmentLaw<D> {
    /// Displacement, velocity, acceleration at time `t_s`. Right-continuous: at a segment's
    /// start the state of that segment (after a velocity jump).
    pub fn state(&self, t_s: f64) -> (Vector<D>, Vector<D>, Vector<D>) {
        let zero = Vector::<D>::zeros();
        let tau = t_s - self.start_s;
        if tau.is_nan() || tau < 0.0 {
            return (zero, zero, zero);
        }
        let local = if self.repeat == 1 {
            tau
        } else {
            let k = (tau / self.period_s).floor();
            if k >= self.repeat as f64 {
                return (self.end, zero, zero);
            }
            (tau - k * self.period_s).clamp(0.0, self.period_s)
        };
        let eps = change_eps(t_s);
        let i = self.segments.partition_point(|s| s.t0_s <= local + eps);
        let Some(s) = i.checked_sub(1).map(|i| &self.segments[i]) else {
            return (zero, zero, zero);
        };
        let dt = local - s.t0_s;
        if i == self.segments.len() && dt >= s.duration_s - eps {
            // After the last segment: at rest at the end.
            return (self.end, zero, zero);
        }
        s.at(dt)
    }

    /// Per axis the least and the largest displacement of the segments (m).
    pub fn bounds(&self) -> (Vector<D>, Vector<D>) {
        let zero = Vector::<D>::zeros();
        let (mut lo, mut hi) = (zero, zero);
        for s in &self.segments {
            let x1 = s.at(s.duration_s).0;
            lo = lo.inf(&x1);
            hi = hi.sup(&x1);
            for k in 0..D {
                if s.a[k] != 0.0 {
                    let tk = -s.v0[k] / s.a[k];
                    if tk > 0.0 && tk < s.duration_s {
                        let xk = s.at(tk).0[k];
                        lo[k] = lo[k].min(xk);
                        hi[k] = hi[k].max(xk);
                    }
                }
            }
        }
        (lo, hi)
    }

    /// The times in `(after_s, ..)` where the law changes (segment ends and starts), the
    /// first of them.
    pub fn next_change_after(&self, after_s: f64) -> Option<f64> {
        let tau = after_s - self.start_s;
        let eps = change_eps(after_s);
        let k0 = if tau <= 0.0 || self.repeat == 1 {
            0.0
        } else {
            (tau / self.period_s).floor()
        };
        // This period and the next one.
        for k in [k0, k0 + 1.0] {
            if k >= self.repeat as f64 {
                return None;
            }
            let base = self.start_s + if k > 0.0 { k * self.period_s } else { 0.0 };
            for s in &self.segments {
                for t in [base + s.t0_s, base + s.t0_s + s.duration_s] {
                    if t > after_s + eps {
                        return Some(t);
                    }
                }
            }
        }
        None
    }
}

impl<const D: usize> Motion<D> {
    /// Displacement from the initial position at time `t_s` (m).
    pub fn displacement(&self, t_s: f64) -> Vector<D> {
        match self {
            Motion::Constant(m) => m.velocity * (t_s - m.start_s).clamp(0.0, m.duration_s),
            Motion::Segments(m) => m.state(t_s).0,
            Motion::Table(m) => m.state(t_s).0,
        }
    }

    /// Velocity at time `t_s` (m/s).
    pub fn velocity_at(&self, t_s: f64) -> Vector<D> {
        match self {
            Motion::Constant(m) => {
                if t_s >= m.start_s && t_s < m.start_s + m.duration_s {
                    m.velocity
                } else {
                    Vector::<D>::zeros()
                }
            }
            Motion::Segments(m) => m.state(t_s).1,
            Motion::Table(m) => m.state(t_s).1,
        }
    }

    /// Acceleration at time `t_s` (m/s^2): that of the segment; zero for constant velocity
    /// and tables (their velocity jumps are not accelerations a wall pressure can use).
    pub fn acceleration_at(&self, t_s: f64) -> Vector<D> {
        match self {
            Motion::Segments(m) => m.state(t_s).2,
            _ => Vector::<D>::zeros(),
        }
    }

    /// The largest speed of the law (m/s).
    pub fn max_speed(&self) -> f64 {
        match self {
            Motion::Constant(m) => m.velocity.norm(),
            // |v0 + a t| is convex in t: its largest value is at an end of a segment.
            Motion::Segments(m) => m
                .segments
                .iter()
                .map(|s| s.v0.norm().max(s.at(s.duration_s).1.norm()))
                .fold(0.0, f64::max),
            Motion::Table(m) => m
                .t_s
                .windows(2)
                .zip(m.x.windows(2))
                .map(|(t, x)| (x[1] - x[0]).norm() / (t[1] - t[0]))
                .fold(0.0, f64::max),
        }
    }

    /// Per axis the least and the largest displacement the law reaches (m); infinite for a
    /// constant velocity without a stop (callers skip those).
    pub fn displacement_bounds(&self) -> (Vector<D>, Vector<D>) {
        let zero = Vector::<D>::zeros();
        match self {
            Motion::Constant(_) => {
                let far = self.displacement(f64::INFINITY);
                (zero.inf(&far), zero.sup(&far))
            }
            Motion::Segments(m) => m.bounds(),
            Motion::Table(m) => {
                m.x.iter()
                    .fold((m.x[0], m.x[0]), |(lo, hi), x| (lo.inf(x), hi.sup(x)))
            }
        }
    }

    /// The first time after `after_s` at which the velocity may jump or the acceleration
    /// change (segment and table ends), for the time step to land on. `None` for the
    /// constant-velocity law: its stop is not landed on (as before the other laws existed,
    /// so that existing cases run the same steps).
    pub fn next_change_after(&self, after_s: f64) -> Option<f64> {
        match self {
            Motion::Constant(_) => None,
            Motion::Segments(m) => m.next_change_after(after_s),
            Motion::Table(m) => {
                let eps = change_eps(after_s);
                let i = m.t_s.partition_point(|&t| m.start_s + t <= after_s + eps);
                m.t_s.get(i).map(|t| m.start_s + t)
            }
        }
    }
}

#[cfg(test)]
mod tests;
