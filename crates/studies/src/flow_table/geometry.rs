//! The flow-table test (JIS R 5201 / EN 1015-3) as a `[flow_table]` section: a frustum mould
//! filled with mortar on a flat circular table, the mould lifted vertically, then the table
//! dropped N times (raised by a cam, let fall freely onto its frame).
//!
//! Dimensions (defaults), from JIS R 5201:2015 (Physical testing methods for cement, the flow
//! test) and EN 1015-3 (consistence of fresh mortar by flow table), which use the same mould:
//! the flow cone is a frustum 60 mm high, 100 mm inner diameter at the bottom and 70 mm at the
//! top, on a flat table 300 mm across. The drops are those the paper states for its test (Cao &
//! Li 2017, Section 3.1: "after the table was dropped through a height of 12.5 mm, 15 times in
//! 15 s", per JIS R 5201:2015). The lift speed is not in the paper: the default lift clears the
//! mortar in 1.2 s and stops at 2 s. Every dimension is a key.
//!
//! Axes: z up (gravity along -z, 3D only), the mould's axis on x = y = 0, the table's top at
//! z = 0 (at rest on its frame). The section expands into one `[[fluid_shape]]` (the mould's
//! inside, filled) and two walls put before the case's own: `walls[0]` = the table (a disc
//! moving with the drop law), `walls[1]` = the mould (a frustum open at both ends, lifted at a
//! constant speed). With `symmetry = "quarter"` the fill is cut to x >= 0, y >= 0 and
//! `walls[2]`, `walls[3]` are the free-slip symmetry planes x = 0 and y = 0, moving with the
//! table.

use rheosph_engine::case::{Case, FluidShapeConfig, FluidShapeKind};
use rheosph_engine::model::rheology::ParamError;
use rheosph_engine::model::walls::{
    motion::SegmentConfig, MotionConfig, ShapeKeys, WallCondition, WallConfig, WallShape,
};
use serde::Deserialize;

/// `[flow_table]`.
#[derive(Clone, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FlowTableConfig {
    /// Inner diameter of the mould at its bottom (m), default 0.100.
    #[serde(default = "d_bottom")]
    pub mould_bottom_diameter_m: f64,
    /// Inner diameter of the mould at its top (m), default 0.070.
    #[serde(default = "d_top")]
    pub mould_top_diameter_m: f64,
    /// Height of the mould, filled to the brim (m), default 0.060.
    #[serde(default = "d_mould_h")]
    pub mould_height_m: f64,
    /// Speed of the vertical lift of the mould (m/s), default 0.05.
    #[serde(default = "d_lift_speed")]
    pub lift_speed_m_s: f64,
    /// How far the mould is lifted (m), default 0.10: it clears the mortar after 1.2 s and
    /// stops at 2 s.
    #[serde(default = "d_lift_height")]
    pub lift_height_m: f64,
    /// Time the lift starts (s), default 0.
    #[serde(default)]
    pub lift_start_s: f64,
    /// Number of drops, default 15; 0: no drop (a mini-slump / slump-flow test).
    #[serde(default = "d_drops")]
    pub drops: u64,
    /// Height of each drop (m), default 0.0125.
    #[serde(default = "d_drop_height")]
    pub drop_height_m: f64,
    /// Time from one drop to the next (s), default 1.0 (15 drops in 15 s).
    #[serde(default = "d_drop_period")]
    pub drop_period_s: f64,
    /// Time the cam takes to raise the table by `drop_height_m` (s), default 0.2 (up at
    /// constant acceleration for half of it, to rest at the same deceleration).
    #[serde(default = "d_rise")]
    pub drop_rise_s: f64,
    /// Time the first drop cycle starts (s), default: when the lift ends.
    #[serde(default)]
    pub drops_start_s: Option<f64>,
    /// Radius of the table (m), default 0.15 (300 mm across).
    #[serde(default = "d_table_radius")]
    pub table_radius_m: f64,
    /// Gap between the filled frustum and the mould's wall surface, normal to the axis (m),
    /// default dx/2. The fill takes the lattice nodes inside the frustum, some of them on its
    /// surface; a mould wall right on it would put its first particles dx/2 from them and the
    /// repulsion would cut the first time step to about 1e-5 s at dx 5 mm. The fill (the
    /// mortar's volume) keeps the mould's dimensions.
    #[serde(default)]
    pub mould_clearance_m: Option<f64>,
    /// Tangential condition of the mould, default `"murata-material"` (as the L-flow box).
    #[serde(default = "d_condition")]
    pub wall_condition: WallCondition,
    /// Tangential condition of the table, default: as `wall_condition`.
    #[serde(default)]
    pub table_condition: Option<WallCondition>,
    /// The deposit counts as at rest when `spread_m` changes slower than this (m/s) over
    /// [`REST_WINDOW_S`], default 0.002.
    #[serde(default = "d_rest_speed")]
    pub rest_speed_m_s: f64,
    /// End the run when the deposit is at rest after the last drop (after the lift with
    /// `drops = 0`), default true.
    #[serde(default = "d_true")]
    pub stop_when_at_rest: bool,
    /// With drops: end the run, and measure the spread, when the drop cycles are over
    /// ([`FlowTableConfig::end_of_drops_s`]: `drops_start_s + drops * drop_period_s`, 17 s by
    /// default, the 15 drops in 15 s after the 2 s lift), default true. JIS R 5201 and EN
    /// 1015-3 measure the spread right after the drops, not once the mortar is at rest; and a
    /// deposit of these models keeps creeping after the drops (Eq. 19's pre-failure line and
    /// the regularised Bingham plateau are viscous, and Table 2's slip yield stresses of 0.2-2
    /// Pa barely hold it on the table), so it may never count as at rest. No effect without
    /// drops.
    #[serde(default = "d_true")]
    pub measure_after_drops: bool,
    /// `"full"` (default) or `"quarter"`: only the quarter x >= 0, y >= 0 of the mortar, between
    /// two free-slip symmetry planes at x = 0 and y = 0 that move with the table (the test is
    /// axisymmetric and the drops vertical); a quarter of the particles. The measures read the
    /// whole deposit (`measure::deposit_quarter`).
    #[serde(default)]
    pub symmetry: Symmetry,
}

/// `flow_table.symmetry`.
#[derive(Clone, Copy, Debug, Default, Deserialize, serde::Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Symmetry {
    /// The whole deposit.
    #[default]
    Full,
    /// The quarter x >= 0, y >= 0 between free-slip symmetry planes.
    Quarter,
}

fn d_bottom() -> f64 {
    0.100
}
fn d_top() -> f64 {
    0.070
}
fn d_mould_h() -> f64 {
    0.060
}
fn d_lift_speed() -> f64 {
    0.05
}
fn d_lift_height() -> f64 {
    0.10
}
fn d_drops() -> u64 {
    15
}
fn d_drop_height() -> f64 {
    0.0125
}
fn d_drop_period() -> f64 {
    1.0
}
fn d_rise() -> f64 {
    0.2
}
fn d_table_radius() -> f64 {
    0.15
}
fn d_condition() -> WallCondition {
    WallCondition::MurataMaterial
}
fn d_rest_speed() -> f64 {
    0.002
}
fn d_true() -> bool {
    true
}

/// Window over which the spread's rate of change is taken for the rest criterion (s).
pub const REST_WINDOW_S: f64 = 0.2;

/// Most drops (a guard against typos).
pub const MAX_DROPS: u64 = 1000;

impl Default for FlowTableConfig {
    fn default() -> Self {
        // An empty table takes every default.
        toml::from_str("").unwrap_or_else(|_| unreachable!("defaults"))
    }
}

/// Where and when a flow-table run is measured.
#[derive(Clone, Debug, PartialEq)]
pub struct FlowTableMeasure {
    /// Particle spacing (m).
    pub dx_m: f64,
    /// The table's motion ([`FlowTableConfig::table_motion`]); None: it does not move.
    pub table_motion: Option<MotionConfig>,
    /// Time the last drop has landed (the lift's end with no drops) (s).
    pub settle_from_s: f64,
    /// Rest speed of the spread (m/s).
    pub rest_speed_m_s: f64,
    /// Whether the run ends at rest.
    pub stop_when_at_rest: bool,
    /// When the run ends to measure after the drops (s); None: no drops, or
    /// `measure_after_drops = false`.
    pub measure_at_s: Option<f64>,
    /// Whether the run holds only the quarter x >= 0, y >= 0 ([`Symmetry::Quarter`]).
    pub quarter: bool,
}

/// The problems of a flow-table case's gravity, one per component: it must point along -z,
/// e.g. `[0.0, 0.0, -9.81]`.
fn gravity_problems(g: &[f64]) -> Vec<ParamError> {
    const NEEDS: &str = "a [flow_table] case needs gravity along -z, e.g. [0.0, 0.0, -9.81]";
    let mut e = Vec::new();
    for (k, &v) in g.iter().enumerate().take(2) {
        if v != 0.0 {
            e.push(ParamError::new(
                format!("gravity_m_s2[{k}]"),
                v,
                format!("must be 0: {NEEDS}"),
            ));
        }
    }
    match g.get(2) {
        Some(&z) if z < 0.0 && z.is_finite() => {}
        Some(&z) => e.push(ParamError::new(
            "gravity_m_s2[2]",
            z,
            format!("must be finite and < 0: {NEEDS}"),
        )),
        None => e.push(ParamError::missing(
            "gravity_m_s2[2]",
            &format!("a number < 0 (m/s^2): {NEEDS}"),
        )),
    }
    if g.len() > 3 {
        e.push(ParamError::new(
            "gravity_m_s2",
            g.len() as f64,
            format!("components given; must be 3: {NEEDS}"),
        ));
    }
    e
}

impl FlowTableConfig {
    /// Time the lift ends (s).
    pub fn lift_end_s(&self) -> f64 {
        self.lift_start_s + self.lift_height_m / self.lift_speed_m_s
    }

    /// Time the first drop cycle starts (s).
    pub fn drops_start(&self) -> f64 {
        self.drops_start_s.unwrap_or_else(|| self.lift_end_s())
    }

    /// Time of the free fall of one drop (s): `sqrt(2 h / g)`.
    pub fn fall_s(&self, g_m_s2: f64) -> f64 {
        (2.0 * self.drop_height_m / g_m_s2).sqrt()
    }

    /// Time the last drop lands (s); the lift's end with no drops.
    pub fn last_landing_s(&self, g_m_s2: f64) -> f64 {
        if self.drops == 0 {
            return self.lift_end_s();
        }
        self.drops_start()
            + (self.drops - 1) as f64 * self.drop_period_s
            + self.drop_rise_s
            + self.fall_s(g_m_s2)
    }

    /// Checks the keys against the case (`dx`, gravity, dimension): each problem names its
    /// key, its value and what is allowed.
    pub fn validate(&self, case: &Case) -> Vec<ParamError> {
        let mut e = Vec::new();
        let mut pos = |key: &str, v: f64, unit: &str| {
            if !(v > 0.0 && v.is_finite()) {
                e.push(ParamError::new(
                    format!("flow_table.{key}"),
                    v,
                    format!("must be a finite number > 0 {unit}"),
                ));
            }
        };
        pos("mould_bottom_diameter_m", self.mould_bottom_diameter_m, "m");
        pos("mould_top_diameter_m", self.mould_top_diameter_m, "m");
        pos("mould_height_m", self.mould_height_m, "m");
        pos("lift_speed_m_s", self.lift_speed_m_s, "m/s");
        pos("lift_height_m", self.lift_height_m, "m");
        pos("table_radius_m", self.table_radius_m, "m");
        pos("rest_speed_m_s", self.rest_speed_m_s, "m/s");
        if self.drops > 0 {
            pos("drop_height_m", self.drop_height_m, "m");
            pos("drop_period_s", self.drop_period_s, "s");
            pos("drop_rise_s", self.drop_rise_s, "s");
        }
        let mut nonneg = |key: &str, v: f64| {
            if !(v >= 0.0 && v.is_finite()) {
                e.push(ParamError::new(
                    format!("flow_table.{key}"),
                    v,
                    "must be a finite number >= 0 s",
                ));
            }
        };
        nonneg("lift_start_s", self.lift_start_s);
        if let Some(t) = self.drops_start_s {
            nonneg("drops_start_s", t);
        }
        if let Some(c) = self.mould_clearance_m {
            if !(c >= 0.0 && c.is_finite()) {
                e.push(ParamError::new(
                    "flow_table.mould_clearance_m",
                    c,
                    "must be a finite number >= 0 m",
                ));
            }
        }
        if self.drops > MAX_DROPS {
            e.push(ParamError::new(
                "flow_table.drops",
                self.drops as f64,
                format!("must be 0 to {MAX_DROPS}"),
            ));
        }
        if case.dimension != 3 {
            e.push(ParamError::new(
                "dimension",
                case.dimension as f64,
                "a [flow_table] case must be 3 (the test is axisymmetric, not planar)",
            ));
        }
        e.extend(gravity_problems(&case.gravity_m_s2));
        let (rb, rt) = (
            0.5 * self.mould_bottom_diameter_m,
            0.5 * self.mould_top_diameter_m,
        );
        if self.table_radius_m < rb {
            e.push(ParamError::new(
                "flow_table.table_radius_m",
                self.table_radius_m,
                format!("must be at least the mould's bottom radius {rb} m"),
            ));
        }
        if self.lift_height_m < self.mould_height_m {
            e.push(ParamError::new(
                "flow_table.lift_height_m",
                self.lift_height_m,
                format!(
                    "must be at least flow_table.mould_height_m = {} (the mould must clear the mortar)",
                    self.mould_height_m
                ),
            ));
        }
        if rt > rb {
            e.push(ParamError::new(
                "flow_table.mould_top_diameter_m",
                self.mould_top_diameter_m,
                format!(
                    "must not exceed flow_table.mould_bottom_diameter_m = {} (a mould narrower at the bottom cannot be lifted off)",
                    self.mould_bottom_diameter_m
                ),
            ));
        }
        let g = &case.gravity_m_s2;
        let gz = g.get(2).map_or(9.81, |z| z.abs());
        if self.drops > 0 && gz > 0.0 {
            let busy = self.drop_rise_s + self.fall_s(gz);
            if busy > self.drop_period_s {
                e.push(ParamError::new(
                    "flow_table.drop_period_s",
                    self.drop_period_s,
                    format!(
                        "must be at least drop_rise_s + sqrt(2 drop_height_m / g) = {busy:.4} s"
                    ),
                ));
            }
            if let Some(t) = self.drops_start_s {
                if t < self.lift_end_s() - 1e-12 {
                    e.push(ParamError::new(
                        "flow_table.drops_start_s",
                        t,
                        format!(
                            "must not be before the lift ends at {} s",
                            self.lift_end_s()
                        ),
                    ));
                }
            }
        }
        let dx = case.dx_m;
        if dx > 0.0 {
            for (k, v) in [
                ("mould_top_diameter_m", self.mould_top_diameter_m),
                ("mould_height_m", self.mould_height_m),
            ] {
                if v < 3.0 * dx {
                    e.push(ParamError::new(
                        format!("flow_table.{k}"),
                        v,
                        format!("must be at least 3 dx ({} m)", 3.0 * dx),
                    ));
                }
            }
        }
        e
    }

    /// The table's motion: `drops` cycles from `drops_start_s`, `drop_period_s` apart, each
    /// the cam's rise (up at `a = 4 h / T^2` for `T/2`, then down at `-a` to rest at `h`) and
    /// the free fall at `-g` for `sqrt(2 h / g)` onto the frame; None with no drops.
    pub fn table_motion(&self, g_m_s2: f64) -> Option<MotionConfig> {
        if self.drops == 0 {
            return None;
        }
        let (h, t) = (self.drop_height_m, self.drop_rise_s);
        let a = 4.0 * h / (t * t);
        let seg = |az: f64, d: f64| SegmentConfig {
            velocity_m_s: None,
            acceleration_m_s2: Some(vec![0.0, 0.0, az]),
            duration_s: d,
        };
        Some(MotionConfig {
            start_s: self.drops_start(),
            segments: vec![
                seg(a, 0.5 * t),
                seg(-a, 0.5 * t),
                seg(-g_m_s2, self.fall_s(g_m_s2)),
            ],
            repeat: Some(self.drops),
            period_s: (self.drops > 1).then_some(self.drop_period_s),
            ..Default::default()
        })
    }

    /// Time the drop cycles are over (s): `drops_start + drops * drop_period_s`; the lift's end
    /// with no drops.
    pub fn end_of_drops_s(&self) -> f64 {
        self.drops_start() + self.drops as f64 * self.drop_period_s
    }

    /// Magnitude of the case's gravity (m/s^2).
    pub fn gravity(case: &Case) -> f64 {
        case.gravity_m_s2.get(2).map_or(9.81, |z| z.abs())
    }

    /// The measurement and stop rule of a run.
    pub fn measure(&self, case: &Case) -> FlowTableMeasure {
        let g = Self::gravity(case);
        FlowTableMeasure {
            dx_m: case.dx_m,
            table_motion: self.table_motion(g),
            settle_from_s: self.last_landing_s(g),
            rest_speed_m_s: self.rest_speed_m_s,
            stop_when_at_rest: self.stop_when_at_rest,
            measure_at_s: (self.drops > 0 && self.measure_after_drops)
                .then(|| self.end_of_drops_s()),
            quarter: self.symmetry == Symmetry::Quarter,
        }
    }

    /// The frustum's shape keys.
    fn frustum(&self) -> ShapeKeys {
        ShapeKeys {
            axis_m: Some(vec![0.0, 0.0, 1.0]),
            bottom_radius_m: Some(0.5 * self.mould_bottom_diameter_m),
            top_radius_m: Some(0.5 * self.mould_top_diameter_m),
            height_m: Some(self.mould_height_m),
            ..Default::default()
        }
    }

    /// The case with the filled mould and the table put in front of its own.
    pub fn expand(&self, case: &Case) -> Case {
        let mut out = case.clone();
        let g = Self::gravity(case);
        let k = self.frustum();
        let fill = FluidShapeConfig {
            shape: FluidShapeKind::Frustum,
            origin_m: Some(vec![0.0, 0.0, 0.0]),
            axis_m: k.axis_m.clone(),
            radius_m: None,
            bottom_radius_m: k.bottom_radius_m,
            top_radius_m: k.top_radius_m,
            height_m: k.height_m,
            stl: None,
            velocity_m_s: None,
            // The quarter: every node of the lattice (i + 1/2) dx lies off the planes x = 0
            // and y = 0, so the quarter's nodes are exactly those of the whole fill there.
            clip_min_m: (self.symmetry == Symmetry::Quarter).then(|| vec![0.0, 0.0, -1.0]),
            clip_max_m: None,
        };
        // The quarter: the symmetry planes reach `margin` across each other, and the table and
        // the mould are cut `margin` beyond the planes (more than a kernel support, so that
        // every fluid particle sees the same wall as in the whole table: the rest of the disc,
        // three quarters of the wall particles, never has a fluid neighbour).
        let quarter = self.symmetry == Symmetry::Quarter;
        let margin = 4.0 * case.dx_m;
        let cut = quarter.then(|| vec![-margin, -margin, -1.0]);
        let table = WallConfig {
            name: Some("flow table".into()),
            kind: WallShape::Disc(ShapeKeys {
                normal_m: Some(vec![0.0, 0.0, 1.0]),
                radius_m: Some(self.table_radius_m),
                ..Default::default()
            }),
            min_m: None,
            max_m: None,
            open: Vec::new(),
            origin_m: Some(vec![0.0, 0.0, 0.0]),
            edges_m: None,
            layers: None,
            condition: self.table_condition.unwrap_or(self.wall_condition),
            motion: self.table_motion(g),
            surface_velocity_m_s: None,
            clip_min_m: cut.clone(),
            clip_max_m: None,
        };
        let gap = self.mould_clearance_m.unwrap_or(0.5 * case.dx_m);
        let mould = WallConfig {
            name: Some("flow-table mould".into()),
            kind: WallShape::Frustum(ShapeKeys {
                fluid_side: Some(rheosph_engine::model::walls::FluidSide::Inside),
                bottom_radius_m: k.bottom_radius_m.map(|r| r + gap),
                top_radius_m: k.top_radius_m.map(|r| r + gap),
                ..k
            }),
            open: vec!["bottom".into(), "top".into()],
            condition: self.wall_condition,
            motion: Some(MotionConfig {
                velocity_m_s: vec![0.0, 0.0, self.lift_speed_m_s],
                start_s: self.lift_start_s,
                stop_after_m: Some(self.lift_height_m),
                ..Default::default()
            }),
            ..table.clone()
        };
        out.fluid_shapes.insert(0, fill);
        if quarter {
            // Two free-slip planes through the axis, from the table's top up past the mould's
            // brim and out past the table's rim, each reaching `margin` across the other plane
            // (the corner at the axis stays covered); they move with the table, so that no
            // particle of theirs ever overlaps the table's. Free slip couples only the velocity
            // normal to the plane, and the planes move along themselves.
            let reach = self.table_radius_m + margin;
            let height = self.mould_height_m + 0.02;
            let plane = |name: &str, origin: Vec<f64>, edges: Vec<Vec<f64>>| WallConfig {
                name: Some(name.into()),
                kind: WallShape::Panel,
                origin_m: Some(origin),
                edges_m: Some(edges),
                condition: WallCondition::FreeSlip,
                clip_min_m: None,
                ..table.clone()
            };
            // Normals edge0 x edge1: +x and +y, into the quarter.
            out.walls.insert(
                0,
                plane(
                    "symmetry plane x = 0",
                    vec![0.0, -margin, 0.0],
                    vec![vec![0.0, reach + margin, 0.0], vec![0.0, 0.0, height]],
                ),
            );
            out.walls.insert(
                1,
                plane(
                    "symmetry plane y = 0",
                    vec![-margin, 0.0, 0.0],
                    vec![vec![0.0, 0.0, height], vec![reach + margin, 0.0, 0.0]],
                ),
            );
        }
        out.walls.insert(0, table);
        out.walls.insert(1, mould);
        out
    }
}
