//! The L-flow test geometry of Cao & Li (2017), Section 3.1 and Fig. 3: a vertical section
//! filled with mortar, a sliding gate on its front face and a horizontal channel.
//!
//! The paper gives no Fig. 3 dimensions. The defaults are the named assumptions of
//! validation.md section 1: a vertical section 100 mm long (along the flow, x), filled 250 mm
//! high and 100 mm deep out of plane (2.5 L, the stated capacity), the gate on its front face,
//! a horizontal channel floor 0.9 m long. The gate rises at 0.1 m/s and stops after 0.25 m
//! (Section 4.2). Every dimension is a key of `[lflow]` and can be overridden.
//!
//! Axes: x along the channel, y up (gravity along -y), z across (3D only; the section and the
//! channel are `depth_m` wide). The `[lflow]` table expands into one fluid block and two walls:
//! `walls[0]` = the box (a tank with an open top around the section and the channel) and
//! `walls[1]` = the gate (a block `gate_thickness_m` thick, moving up); walls written in the case
//! file come after them.

use rheosph_engine::case::{Case, FluidBlock};
use rheosph_engine::model::rheology::ParamError;
use rheosph_engine::model::walls::{MotionConfig, WallCondition, WallConfig, WallShape};
use serde::Deserialize;

/// `[lflow]`.
#[derive(Clone, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LflowConfig {
    /// Inner length of the vertical section along the flow (m), default 0.100.
    #[serde(default = "d_section")]
    pub section_length_m: f64,
    /// Height of the mortar in the section at the start (m), default 0.250.
    #[serde(default = "d_fill")]
    pub fill_height_m: f64,
    /// Height of the walls of the box (m), default 0.300.
    #[serde(default = "d_height")]
    pub wall_height_m: f64,
    /// Channel floor length from the gate's downstream face to the end wall (m), default 0.9.
    #[serde(default = "d_channel")]
    pub channel_length_m: f64,
    /// Width out of plane (m), default 0.100: the z extent in 3D; in 2D only the volume.
    #[serde(default = "d_depth")]
    pub depth_m: f64,
    /// Gate thickness (m), default 3 dx.
    #[serde(default)]
    pub gate_thickness_m: Option<f64>,
    /// Gate speed (m/s), default 0.1 (Section 4.2).
    #[serde(default = "d_gate_speed")]
    pub gate_speed_m_s: f64,
    /// Gate travel before it stops (m), default 0.25 (Section 4.2).
    #[serde(default = "d_gate_travel")]
    pub gate_travel_m: f64,
    /// Time the gate starts to rise (s), default 0.
    #[serde(default)]
    pub gate_start_s: f64,
    /// Tangential condition of the box (floor and walls), default `"murata-material"`
    /// (Murata's law with the material's tau_sy and eta_s, Table 2 for the presets).
    #[serde(default = "d_condition")]
    pub wall_condition: WallCondition,
    /// Tangential condition of the gate, default: as `wall_condition`.
    #[serde(default)]
    pub gate_condition: Option<WallCondition>,
    /// The flow counts as stopped when the flow velocity falls below this (m/s), default
    /// 0.015 (the paper's criterion, Section 4.2).
    #[serde(default = "d_stop_speed")]
    pub stop_speed_m_s: f64,
    /// End the run when the flow has stopped, or when its front has reached the end wall of
    /// the channel and nothing more can be measured (default false).
    #[serde(default)]
    pub stop_when_arrested: bool,
}

fn d_section() -> f64 {
    0.100
}
fn d_fill() -> f64 {
    0.250
}
fn d_height() -> f64 {
    0.300
}
fn d_channel() -> f64 {
    0.9
}
fn d_depth() -> f64 {
    0.100
}
fn d_gate_speed() -> f64 {
    0.1
}
fn d_gate_travel() -> f64 {
    0.25
}
fn d_condition() -> WallCondition {
    WallCondition::MurataMaterial
}
fn d_stop_speed() -> f64 {
    0.015
}

/// Where the measurements of an L-flow run are taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LflowMeasure {
    /// x of the gate's downstream face: flow distances are measured from here (m).
    pub gate_face_x_m: f64,
    /// Height of the channel floor (m).
    pub floor_y_m: f64,
    /// Flow-stop speed (m/s).
    pub stop_speed_m_s: f64,
    /// End the run at flow stop, or when the front reaches the end wall (`end_distance_m`).
    pub stop_when_arrested: bool,
    /// Flow distance at which the front has reached the channel's end wall: the channel
    /// length less 2 dx (m).
    pub end_distance_m: f64,
    /// Time the gate stops rising, `gate_start_s + gate_travel_m / gate_speed_m_s` (s): the
    /// flow-stop criterion is armed only from here on, because while the gate rises the
    /// outflow is throttled by the opening, not arrested by the mortar.
    pub gate_open_s: f64,
}

impl LflowConfig {
    /// Checks the keys: each problem names its key (`lflow.fill_height_m`), its value and
    /// what is allowed.
    pub fn validate(&self, dx: f64) -> Vec<ParamError> {
        let mut e = Vec::new();
        let mut pos = |key: &str, v: f64| {
            if !(v > 0.0 && v.is_finite()) {
                e.push(ParamError::new(format!("lflow.{key}"), v, "must be > 0 m"));
            }
        };
        pos("section_length_m", self.section_length_m);
        pos("fill_height_m", self.fill_height_m);
        pos("wall_height_m", self.wall_height_m);
        pos("channel_length_m", self.channel_length_m);
        pos("depth_m", self.depth_m);
        if let Some(t) = self.gate_thickness_m {
            pos("gate_thickness_m", t);
        }
        pos("gate_travel_m", self.gate_travel_m);
        if !(self.gate_speed_m_s > 0.0 && self.gate_speed_m_s.is_finite()) {
            e.push(ParamError::new(
                "lflow.gate_speed_m_s",
                self.gate_speed_m_s,
                "must be > 0 m/s",
            ));
        }
        if !(self.gate_start_s >= 0.0 && self.gate_start_s.is_finite()) {
            e.push(ParamError::new(
                "lflow.gate_start_s",
                self.gate_start_s,
                "must be >= 0 s",
            ));
        }
        if !(self.stop_speed_m_s > 0.0 && self.stop_speed_m_s.is_finite()) {
            e.push(ParamError::new(
                "lflow.stop_speed_m_s",
                self.stop_speed_m_s,
                "must be > 0 m/s",
            ));
        }
        if self.fill_height_m > self.wall_height_m {
            e.push(ParamError::new(
                "lflow.fill_height_m",
                self.fill_height_m,
                format!(
                    "must not exceed lflow.wall_height_m = {}",
                    self.wall_height_m
                ),
            ));
        }
        if dx > 0.0 {
            for (k, v) in [
                ("section_length_m", self.section_length_m),
                ("fill_height_m", self.fill_height_m),
                ("channel_length_m", self.channel_length_m),
            ] {
                if v < 3.0 * dx {
                    e.push(ParamError::new(
                        format!("lflow.{k}"),
                        v,
                        "must be at least 3 dx",
                    ));
                }
            }
        }
        e
    }

    /// Gate thickness (m).
    pub fn gate_thickness(&self, dx: f64) -> f64 {
        self.gate_thickness_m.unwrap_or(3.0 * dx)
    }

    /// The measurement places.
    pub fn measure(&self, dx: f64) -> LflowMeasure {
        LflowMeasure {
            gate_face_x_m: self.section_length_m + self.gate_thickness(dx),
            floor_y_m: 0.0,
            stop_speed_m_s: self.stop_speed_m_s,
            stop_when_arrested: self.stop_when_arrested,
            end_distance_m: self.channel_length_m - 2.0 * dx,
            gate_open_s: self.gate_start_s + self.gate_travel_m / self.gate_speed_m_s,
        }
    }

    /// The case with the L-flow fluid block and walls put in front of its own.
    pub fn expand(&self, case: &Case) -> Case {
        let d = case.dimension;
        let dx = case.dx_m;
        let gt = self.gate_thickness(dx);
        let v = |x: f64, y: f64, z: f64| -> Vec<f64> {
            if d == 3 {
                vec![x, y, z]
            } else {
                vec![x, y]
            }
        };
        let mut out = case.clone();
        let fluid = FluidBlock {
            min_m: v(0.0, 0.0, 0.0),
            max_m: v(self.section_length_m, self.fill_height_m, self.depth_m),
            velocity_m_s: None,
            velocity_gradient_1_s: None,
        };
        let length = self.section_length_m + gt + self.channel_length_m;
        let tank = WallConfig {
            name: Some("lflow box".into()),
            kind: WallShape::Tank,
            min_m: Some(v(0.0, 0.0, 0.0)),
            max_m: Some(v(length, self.wall_height_m, self.depth_m)),
            open: vec!["+y".into()],
            origin_m: None,
            edges_m: None,
            layers: None,
            condition: self.wall_condition,
            motion: None,
            surface_velocity_m_s: None,
            clip_min_m: None,
            clip_max_m: None,
        };
        let mut gate = WallConfig {
            name: Some("lflow gate".into()),
            kind: WallShape::Block,
            min_m: Some(v(self.section_length_m, 0.0, 0.0)),
            max_m: Some(v(
                self.section_length_m + gt,
                self.wall_height_m,
                self.depth_m,
            )),
            layers: None,
            condition: self.gate_condition.unwrap_or(self.wall_condition),
            motion: Some(MotionConfig {
                velocity_m_s: v(0.0, self.gate_speed_m_s, 0.0),
                start_s: self.gate_start_s,
                stop_after_m: Some(self.gate_travel_m),
                stop_after_s: None,
                ..Default::default()
            }),
            ..tank.clone()
        };
        gate.open = Vec::new();
        out.fluid.insert(0, fluid);
        out.walls.insert(0, tank);
        out.walls.insert(1, gate);
        out.flow_axis = rheosph_engine::case::Axis::X;
        out
    }
}

/// The L-flow stop rule (`lflow.stop_when_arrested`), installed on a run by the study: the run
/// ends at the flow stop, or when the front has reached the end wall of the channel.
#[derive(Clone, Copy, Debug)]
pub struct LflowStop {
    /// Where the run is measured.
    pub measure: LflowMeasure,
}

impl rheosph_engine::run::RunObserver for LflowStop {
    fn output(
        &mut self,
        obs: &rheosph_engine::run::Observation<'_>,
    ) -> rheosph_engine::run::Control {
        use rheosph_engine::run::{Control, StopReason};
        let m = &self.measure;
        if !m.stop_when_arrested {
            return Control::Continue;
        }
        let num = crate::format::num;
        if let Some(t) = obs.flow_stop_time_s {
            return Control::Stop(StopReason::new(
                "flow_stop",
                format!(
                    "flow stopped at {} s (flow velocity below {} m/s)",
                    num(t, 3),
                    num(m.stop_speed_m_s, 3)
                ),
            ));
        }
        if obs.row.flow_distance_m >= m.end_distance_m {
            return Control::Stop(StopReason::new(
                "end_wall",
                format!(
                    "the front reached the end wall of the channel at {} s",
                    num(obs.row.time_s, 3)
                ),
            ));
        }
        Control::Continue
    }
}
