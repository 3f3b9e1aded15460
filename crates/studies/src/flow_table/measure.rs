//! What a flow-table run measures at every output ([`FlowTableColumns`], the columns it adds to
//! `timeseries.csv`) and its stop rule ([`FlowTableStop`]: at the end of the drop cycles, when
//! the standard measures the spread, or, without drops, when the deposit is at rest).
//!
//! The deposit's footprint: the fluid particles within [`FOOTPRINT_DX`] dx above the table's
//! top (the table moves: its height at the output time comes from its motion law), projected
//! on a grid of dx x dx cells, gaps one cell wide closed (an ordered block of particles a little
//! more than dx apart leaves empty rows of cells); only the largest 8-connected patch of occupied
//! cells counts, so a particle splashed off the deposit or one fallen off the table's edge does
//! not widen it.
//!
//! - `spread_x_m`, `spread_y_m`: the footprint's extent along x and along y: from the outer
//!   edge of the outermost particle of the patch on one side to that on the other, a particle
//!   standing for a cell of side dx centred on it (so a disc of particles of diameter D gives
//!   D within dx). The standard measures the spread's largest diameter and the one
//!   perpendicular to it; the deposit of an axisymmetric test is round, so its extents along
//!   two fixed perpendicular axes are taken. The extent is read from the particles' positions,
//!   not counted in cells: counted in cells it moved in steps of dx (of 2 dx in a quarter run,
//!   whose extent is twice the quarter's), 4.8 % of the spread at dx 3.75 mm, too coarse to
//!   tell a change under 3 % between two resolutions.
//! - `spread_m`: their mean, the quantity JIS R 5201 reports.
//! - `spread_area_m`: the diameter of the circle of the footprint's area, `sqrt(4 A / pi)` with
//!   A the occupied cells times dx^2 (below `spread_m` when the edge is ragged or thin).
//! - `centre_height_m`: the deposit's height at the axis above the table's top: the highest
//!   particle within dx of the axis plus dx/2 (a particle stands for a cell of side dx); 0 with
//!   none there.
//! - `table_z_m`: the table's top (m), from its motion law.
//!
//! A quarter run (`flow_table.symmetry = "quarter"`) is measured on its own largest patch,
//! mirrored into the four quarters ([`deposit_quarter`]), so every measure reads the whole
//! deposit.

use super::geometry::{FlowTableMeasure, REST_WINDOW_S};
use rheosph_engine::io::run_output::Row;
use rheosph_engine::model::walls::motion::Motion;
use rheosph_engine::run::{Control, Observation, RunObserver, Snapshot, StopReason, StudyColumns};
use std::collections::BTreeSet;

/// A particle counts in the footprint within this many dx above the table's top.
pub const FOOTPRINT_DX: f64 = 3.0;

/// The columns added to `timeseries.csv`, in order.
pub const COLUMNS: [&str; 6] = [
    "spread_m",
    "spread_x_m",
    "spread_y_m",
    "spread_area_m",
    "centre_height_m",
    "table_z_m",
];

/// The measures of one deposit.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Deposit {
    /// Mean of the extents along x and y (m).
    pub spread_m: f64,
    /// Extent along x (m).
    pub spread_x_m: f64,
    /// Extent along y (m).
    pub spread_y_m: f64,
    /// Equivalent-area diameter (m).
    pub spread_area_m: f64,
    /// Height at the axis (m).
    pub centre_height_m: f64,
}

/// The morphological closing of `cells` by the 3 x 3 square (dilation, then erosion): every
/// occupied cell stays, and an empty cell is filled when the dilation covers all its 8
/// neighbours, i.e. it lies in a gap one cell wide. An ordered block of particles spaced a
/// little more than dx apart leaves a whole empty row or column of cells every few cells
/// (aliasing: seen at dx 3.75 mm under the No.1 plug, its particles 1.13 dx apart, a row empty
/// every 8), which split the footprint into pieces and read 48 mm against about 130 mm; the
/// closing joins them. The outline's extent is unchanged (a cell beyond it has an empty
/// neighbour in the dilation).
fn close_gaps(cells: &BTreeSet<(i64, i64)>) -> BTreeSet<(i64, i64)> {
    let around =
        |(i, j): (i64, i64)| (-1..=1).flat_map(move |di| (-1..=1).map(move |dj| (i + di, j + dj)));
    let dilated: BTreeSet<(i64, i64)> = cells.iter().flat_map(|&c| around(c)).collect();
    dilated
        .iter()
        .copied()
        .filter(|&c| cells.contains(&c) || around(c).all(|n| dilated.contains(&n)))
        .collect()
}

/// The largest 8-connected patch of `cells` (ties: the one holding the smallest cell).
fn largest_patch(cells: &BTreeSet<(i64, i64)>) -> Vec<(i64, i64)> {
    let mut seen: BTreeSet<(i64, i64)> = BTreeSet::new();
    let mut best: Vec<(i64, i64)> = Vec::new();
    for &start in cells {
        if seen.contains(&start) {
            continue;
        }
        let mut patch = vec![start];
        seen.insert(start);
        let mut k = 0;
        while k < patch.len() {
            let (i, j) = patch[k];
            k += 1;
            for di in -1..=1 {
                for dj in -1..=1 {
                    let c = (i + di, j + dj);
                    if cells.contains(&c) && seen.insert(c) {
                        patch.push(c);
                    }
                }
            }
        }
        if patch.len() > best.len() {
            best = patch;
        }
    }
    best
}

/// The deposit of particles at `x` (m) on a table whose top is at `table_z_m`, the axis at
/// x = y = 0, for particle spacing `dx_m`.
pub fn deposit(x: &[[f64; 3]], table_z_m: f64, dx_m: f64) -> Deposit {
    deposit_of(x, table_z_m, dx_m, false)
}

/// The whole deposit of a quarter run: the particles at `x` (m) lie in the quarter x >= 0,
/// y >= 0 between symmetry planes. The largest patch is found among the quarter's own cells
/// and then mirrored (cell `i` to `-1 - i`), so the four images always join across the planes:
/// mirroring the particles first would split the deposit wherever the quarter's particles
/// keep more than a cell from a plane (seen at dx 5 mm in the thin sheet after the first
/// drops: the mirrored footprint fell apart into quarters and read 45-75 mm against 120-200 mm).
/// For a quarter that does reach the planes this is [`deposit`] of [`mirror_quarter`].
pub fn deposit_quarter(x: &[[f64; 3]], table_z_m: f64, dx_m: f64) -> Deposit {
    deposit_of(x, table_z_m, dx_m, true)
}

fn deposit_of(x: &[[f64; 3]], table_z_m: f64, dx_m: f64, quarter: bool) -> Deposit {
    let cell = |p: &[f64; 3]| ((p[0] / dx_m).floor() as i64, (p[1] / dx_m).floor() as i64);
    let mut cells = BTreeSet::new();
    let mut footprint: Vec<&[f64; 3]> = Vec::new();
    let mut top: Option<f64> = None;
    for p in x {
        if !(p.iter().all(|c| c.is_finite())) {
            continue;
        }
        let above = p[2] - table_z_m;
        if above > -dx_m && above < FOOTPRINT_DX * dx_m {
            cells.insert(cell(p));
            footprint.push(p);
        }
        if p[0].hypot(p[1]) < dx_m && above > -dx_m {
            top = Some(top.map_or(above, |t: f64| t.max(above)));
        }
    }
    let mut cells = close_gaps(&cells);
    if quarter {
        cells.retain(|&(i, j)| i >= 0 && j >= 0);
    }
    let patch = largest_patch(&cells);
    if patch.is_empty() {
        return Deposit::default();
    }
    // The outermost particles of the patch (a cell the closing filled holds none; every
    // patch holds at least one occupied cell).
    let in_patch: BTreeSet<(i64, i64)> = patch.iter().copied().collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in footprint.iter().filter(|p| in_patch.contains(&cell(p))) {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    // A quarter's patch and its mirror images (x to -x, y to -y) span -hi ..= hi.
    let (lo, copies) = if quarter {
        ([-hi[0], -hi[1]], 4.0)
    } else {
        (lo, 1.0)
    };
    let sx = hi[0] - lo[0] + dx_m;
    let sy = hi[1] - lo[1] + dx_m;
    let area = copies * patch.len() as f64 * dx_m * dx_m;
    Deposit {
        spread_m: 0.5 * (sx + sy),
        spread_x_m: sx,
        spread_y_m: sy,
        spread_area_m: (4.0 * area / std::f64::consts::PI).sqrt(),
        centre_height_m: top.map_or(0.0, |t| (t + 0.5 * dx_m).max(0.0)),
    }
}

/// The particles of a quarter x >= 0, y >= 0 and their mirror images in the other three
/// quarters (x -> -x, y -> -y, both): the whole deposit of a run between symmetry planes.
pub fn mirror_quarter(x: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(4 * x.len());
    for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
        out.extend(x.iter().map(|p| [sx * p[0], sy * p[1], p[2]]));
    }
    out
}

/// The flow table's columns of `timeseries.csv` ([`COLUMNS`]).
#[derive(Clone, Debug)]
pub struct FlowTableColumns {
    dx_m: f64,
    table: Option<Motion<3>>,
    quarter: bool,
}

impl FlowTableColumns {
    /// The columns of a run measured by `m` (the table's motion resolved; a law the engine
    /// refuses is refused by the setup first, so here it counts as a table at rest).
    pub fn new(m: &FlowTableMeasure) -> Self {
        Self {
            dx_m: m.dx_m,
            table: m
                .table_motion
                .as_ref()
                .and_then(|c| c.resolve::<3>("flow_table").ok()),
            quarter: m.quarter,
        }
    }

    /// The table's top at `t_s` (m).
    pub fn table_z(&self, t_s: f64) -> f64 {
        self.table.as_ref().map_or(0.0, |m| m.displacement(t_s)[2])
    }

    /// The values of one output in [`COLUMNS`]' order.
    pub fn row_values(m: &Measured) -> Vec<f64> {
        let d = &m.deposit;
        vec![
            d.spread_m,
            d.spread_x_m,
            d.spread_y_m,
            d.spread_area_m,
            d.centre_height_m,
            m.table_z_m,
        ]
    }

    /// What a time-series row of a flow-table run holds (its study values, in [`COLUMNS`]'
    /// order); None for a row without them.
    pub fn of_row(row: &Row) -> Option<Measured> {
        let e = &row.extra;
        (e.len() == COLUMNS.len()).then(|| Measured {
            deposit: Deposit {
                spread_m: e[0],
                spread_x_m: e[1],
                spread_y_m: e[2],
                spread_area_m: e[3],
                centre_height_m: e[4],
            },
            table_z_m: e[5],
        })
    }
}

/// What a flow-table run measures at one output: the deposit and the table's top.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Measured {
    /// The deposit's measures (m; NaN: not measurable).
    pub deposit: Deposit,
    /// The table's top (m).
    pub table_z_m: f64,
}

impl StudyColumns for FlowTableColumns {
    fn names(&self) -> Vec<String> {
        COLUMNS.iter().map(|s| s.to_string()).collect()
    }

    fn values(&self, snapshot: &Snapshot) -> Vec<f64> {
        let z = self.table_z(snapshot.time_s);
        let deposit = if self.quarter {
            deposit_quarter(&snapshot.x, z, self.dx_m)
        } else {
            deposit(&snapshot.x, z, self.dx_m)
        };
        Self::row_values(&Measured {
            deposit,
            table_z_m: z,
        })
    }
}

/// The stop rule. With drops (`flow_table.measure_after_drops`), the run ends at the first
/// output at or after the end of the drop cycles, when the standard measures the spread. And
/// (`flow_table.stop_when_at_rest`) from the last drop's landing (the lift's end with no
/// drops) on, it ends at the first output at which `spread_m` and `centre_height_m` have both
/// changed by less than `rest_speed_m_s` times [`REST_WINDOW_S`] over the last
/// [`REST_WINDOW_S`].
#[derive(Clone, Debug)]
pub struct FlowTableStop {
    /// The measurement.
    pub measure: FlowTableMeasure,
    /// (t, spread, centre height) of the outputs since the last landing.
    history: Vec<(f64, f64, f64)>,
}

impl FlowTableStop {
    /// The stop rule of a run measured by `m`.
    pub fn new(measure: FlowTableMeasure) -> Self {
        Self {
            measure,
            history: Vec::new(),
        }
    }
}

impl FlowTableStop {
    /// The verdict at an output at `t` (s) with spread `s` and centre height `h` (m): the drops
    /// are over ([`FlowTableMeasure::measure_at_s`]), or the deposit is at rest.
    pub fn verdict(&mut self, t: f64, s: f64, h: f64) -> Control {
        let m = &self.measure;
        if let Some(end) = m.measure_at_s {
            if t >= end - 1e-9 {
                return Control::Stop(StopReason::new(
                    "end_of_drops",
                    format!(
                        "the drops are over at {} s: the spread is measured (JIS R 5201, EN \
                         1015-3)",
                        crate::format::num(t, 3)
                    ),
                ));
            }
        }
        if !m.stop_when_at_rest || t < m.settle_from_s - 1e-9 {
            return Control::Continue;
        }
        self.history.push((t, s, h));
        let Some(&(t0, s0, h0)) = self
            .history
            .iter()
            .rev()
            .find(|e| e.0 <= t - REST_WINDOW_S + 1e-9)
        else {
            return Control::Continue;
        };
        let w = t - t0;
        let limit = m.rest_speed_m_s * w;
        if (s - s0).abs() <= limit && (h - h0).abs() <= limit {
            return Control::Stop(StopReason::new(
                "at_rest",
                format!(
                    "the deposit is at rest at {} s (spread {} m, changing by less than {} m/s)",
                    crate::format::num(t, 3),
                    crate::format::num(s, 3),
                    crate::format::num(m.rest_speed_m_s, 3)
                ),
            ));
        }
        Control::Continue
    }
}

impl RunObserver for FlowTableStop {
    fn output(&mut self, obs: &Observation<'_>) -> Control {
        let Some(m) = FlowTableColumns::of_row(obs.row) else {
            return Control::Continue;
        };
        let d = m.deposit;
        self.verdict(obs.row.time_s, d.spread_m, d.centre_height_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The particles of `p` in the quarter x > 0, y > 0.
    fn quarter_of(p: &[[f64; 3]]) -> Vec<[f64; 3]> {
        p.iter()
            .filter(|x| x[0] > 0.0 && x[1] > 0.0)
            .copied()
            .collect()
    }

    /// Lattice nodes `(i + 1/2) dx` within a disc of diameter `d`, `layers` deep above `z0`.
    fn disc(d: f64, dx: f64, layers: usize, z0: f64, cx: f64) -> Vec<[f64; 3]> {
        let n = (d / dx).ceil() as i64 + 2;
        let mut out = Vec::new();
        for k in 0..layers {
            for i in -n..n {
                for j in -n..n {
                    let (x, y) = ((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx);
                    if x.hypot(y) <= 0.5 * d {
                        out.push([x + cx, y, z0 + (k as f64 + 0.5) * dx]);
                    }
                }
            }
        }
        out
    }

    /// A disc of particles of known diameter gives that diameter within dx, by both measures;
    /// its height at the axis is its thickness.
    #[test]
    fn a_disc_of_particles_gives_its_diameter_within_dx() {
        for (d, dx) in [(0.2, 0.005), (0.168, 0.0025), (0.205, 0.01), (0.1, 0.004)] {
            let p = disc(d, dx, 2, 0.0, 0.0);
            let r = deposit(&p, 0.0, dx);
            for (what, v) in [
                ("spread", r.spread_m),
                ("x", r.spread_x_m),
                ("y", r.spread_y_m),
                ("area", r.spread_area_m),
            ] {
                assert!(
                    (v - d).abs() <= dx * (1.0 + 1e-9),
                    "d {d} dx {dx}: {what} {v}"
                );
            }
            assert!((r.centre_height_m - 2.0 * dx).abs() < 1e-12, "{r:?}");
        }
    }

    /// Particles high above the table, a splash off the deposit and particles fallen below
    /// the table do not count; the table's height is followed.
    #[test]
    fn splashes_and_high_particles_do_not_widen_the_footprint() {
        let dx = 0.005;
        let z = 0.0125;
        let mut p = disc(0.2, dx, 2, z, 0.0);
        let base = deposit(&p, z, dx);
        p.push([0.14, 0.0, z + 0.5 * dx]); // splash, not connected
        p.push([0.0, -0.13, z - 0.5 * dx]); // below the top, within dx: still a splash
        p.push([0.3, 0.3, z - 0.05]); // fallen off
        p.extend(disc(0.3, dx, 1, z + 0.05, 0.0)); // a layer high above
        let r = deposit(&p, z, dx);
        assert_eq!(r.spread_m, base.spread_m);
        assert_eq!(r.spread_area_m, base.spread_area_m);
        assert!(r.centre_height_m > 0.05, "{r:?}");
        assert_eq!(deposit(&[], 0.0, dx), Deposit::default());
    }

    /// The quarter of a disc, mirrored, measures as the whole disc (every measure equal), and
    /// the mirror holds each particle four times over.
    #[test]
    fn a_mirrored_quarter_measures_as_the_whole_disc() {
        let dx = 0.005;
        let p = disc(0.2, dx, 2, 0.0, 0.0);
        let q = quarter_of(&p);
        assert_eq!(4 * q.len(), p.len());
        let m = mirror_quarter(&q);
        assert_eq!(m.len(), p.len());
        assert_eq!(deposit(&m, 0.0, dx), deposit(&p, 0.0, dx));
        assert_eq!(deposit_quarter(&q, 0.0, dx), deposit(&p, 0.0, dx));
    }

    /// A quarter whose particles keep more than a cell from the symmetry planes still measures
    /// as one deposit: the whole disc's extents and four times the quarter's area; mirroring the
    /// particles first splits it into four patches and reads about half the diameter.
    #[test]
    fn a_quarter_apart_from_its_planes_still_measures_whole() {
        let dx = 0.005;
        let q: Vec<[f64; 3]> = disc(0.2, dx, 1, 0.0, 0.0)
            .into_iter()
            .filter(|x| x[0] > 2.0 * dx && x[1] > 2.0 * dx)
            .collect();
        let r = deposit_quarter(&q, 0.0, dx);
        assert!((r.spread_m - 0.2).abs() <= dx * (1.0 + 1e-9), "{r:?}");
        let cells = q.len() as f64;
        assert!(
            (r.spread_area_m - (16.0 * cells * dx * dx / std::f64::consts::PI).sqrt()).abs()
                < 1e-12
        );
        let split = deposit(&mirror_quarter(&q), 0.0, dx);
        assert!(split.spread_m < 0.6 * r.spread_m, "{split:?}");
    }

    /// An ordered block of particles 1.13 dx apart (the No.1 plug at dx 3.75 mm) leaves an empty
    /// row and column of cells every 8: the footprint still measures as one square of the
    /// block's extent within dx, its area that of the square, and the quarter of it as the
    /// whole; without the closing the largest piece is an eighth of the width.
    #[test]
    fn a_lattice_a_little_coarser_than_the_cells_measures_whole() {
        let dx = 0.00375;
        let s = 1.13 * dx;
        let n = 24;
        let side = n as f64 * s;
        let mut p = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let (x, y) = (
                    (i as f64 + 0.5) * s - 0.5 * side,
                    (j as f64 + 0.5) * s - 0.5 * side,
                );
                p.push([x, y, 0.5 * dx]);
            }
        }
        // The particles' edges reach over (n - 1) s + dx: the span (n - 1) s, within dx.
        let span = (n - 1) as f64 * s;
        let r = deposit(&p, 0.0, dx);
        assert!((r.spread_x_m - span - dx).abs() < 1e-12, "{r:?}");
        assert!((r.spread_y_m - span - dx).abs() < 1e-12, "{r:?}");
        let square = (4.0 * span * span / std::f64::consts::PI).sqrt();
        assert!((r.spread_area_m - square).abs() <= dx, "{r:?} vs {square}");
        let q = quarter_of(&p);
        let rq = deposit_quarter(&q, 0.0, dx);
        assert!((rq.spread_m - span - dx).abs() < 1e-12, "{rq:?}");
        assert!(
            (rq.spread_area_m - square).abs() <= dx,
            "{rq:?} vs {square}"
        );
        let open = largest_patch(
            &p.iter()
                .map(|x| ((x[0] / dx).floor() as i64, (x[1] / dx).floor() as i64))
                .collect(),
        );
        assert!(open.len() * 4 < (n * n) / 2, "{} cells", open.len());
    }

    /// The extent follows the particles, not the cells: a deposit stretched by 1 % about its
    /// axis (its outer particles 0.5 mm farther out, every one still in its cell) reads its
    /// extent (outermost centres apart, plus dx) grown by exactly 1 % of the centres' span, in
    /// a quarter run as in a whole one; counted in cells it would not change.
    #[test]
    fn the_extent_moves_with_the_outermost_particles() {
        let dx = 0.005;
        let p = disc(0.2, dx, 1, 0.0, 0.0);
        let q = quarter_of(&p);
        let stretch = |v: &[[f64; 3]]| -> Vec<[f64; 3]> {
            v.iter().map(|x| [1.01 * x[0], 1.01 * x[1], x[2]]).collect()
        };
        let span = p.iter().map(|x| x[0]).fold(f64::NEG_INFINITY, f64::max)
            - p.iter().map(|x| x[0]).fold(f64::INFINITY, f64::min);
        let (r0, r1) = (deposit(&p, 0.0, dx), deposit(&stretch(&p), 0.0, dx));
        let (q0, q1) = (
            deposit_quarter(&q, 0.0, dx),
            deposit_quarter(&stretch(&q), 0.0, dx),
        );
        for (a, b) in [(r0, r1), (q0, q1)] {
            assert!((a.spread_x_m - span - dx).abs() < 1e-12, "{a:?}");
            assert!(
                (b.spread_x_m - a.spread_x_m - 0.01 * span).abs() < 1e-12,
                "{a:?} {b:?}"
            );
            assert!(
                (b.spread_m - a.spread_m - 0.01 * span).abs() < 1e-12,
                "{a:?} {b:?}"
            );
        }
    }

    fn stop_of(drops: bool) -> FlowTableStop {
        FlowTableStop::new(FlowTableMeasure {
            dx_m: 0.005,
            table_motion: None,
            settle_from_s: 16.25,
            rest_speed_m_s: 0.002,
            stop_when_at_rest: true,
            measure_at_s: drops.then_some(17.0),
            quarter: true,
        })
    }

    /// With drops, a deposit still sliding at 4 mm/s after the last landing (16.25 s) ends the
    /// run at the end of the drop cycles (17 s), not before; without drops the same deposit
    /// runs on, and a deposit whose spread and height change by under 2 mm/s over 0.2 s ends
    /// it at rest (at the first output where the 0.2 s window holds under 0.4 mm).
    #[test]
    fn the_run_ends_when_the_drops_are_over_or_at_rest() {
        let creep = |t: f64| 0.2 + 0.004 * t;
        for drops in [true, false] {
            let mut stop = stop_of(drops);
            let mut ended = None;
            for k in 300..400 {
                let t = 0.05 * k as f64;
                if let Control::Stop(why) = stop.verdict(t, creep(t), 0.02) {
                    ended = Some((t, why));
                    break;
                }
            }
            match (drops, ended) {
                (true, Some((t, why))) => {
                    assert!(
                        (t - 17.0).abs() < 1e-9
                            && why.code == "end_of_drops"
                            && why.message.contains("drops are over"),
                        "{why:?}"
                    )
                }
                (false, None) => {}
                (d, e) => panic!("drops {d}: {e:?}"),
            }
        }
        let mut stop = stop_of(false);
        let mut ended = None;
        for k in 300..400 {
            let t = 0.05 * k as f64;
            // Sliding at 4 mm/s until 17.5 s, then at 1 mm/s.
            let s = 0.2 + 0.004 * t.min(17.5) + 0.001 * (t - 17.5).max(0.0);
            if let Control::Stop(why) = stop.verdict(t, s, 0.02) {
                ended = Some((t, why));
                break;
            }
        }
        let (t, why) = ended.expect("at rest");
        // Over [17.45, 17.65]: 0.05 s at 4 mm/s and 0.15 s at 1 mm/s, 0.35 mm < 0.4 mm.
        assert!(
            (t - 17.65).abs() < 1e-9 && why.code == "at_rest" && why.message.contains("at rest"),
            "{t} {why:?}"
        );
    }

    /// An elongated deposit: the mean of the two extents.
    #[test]
    fn an_ellipse_gives_the_mean_of_its_axes() {
        let dx = 0.005;
        let mut p = Vec::new();
        for i in -60..60 {
            for j in -60..60 {
                let (x, y) = ((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx);
                if (x / 0.12).powi(2) + (y / 0.08).powi(2) <= 1.0 {
                    p.push([x, y, 0.5 * dx]);
                }
            }
        }
        let r = deposit(&p, 0.0, dx);
        assert!((r.spread_x_m - 0.24).abs() <= 2.0 * dx, "{r:?}");
        assert!((r.spread_y_m - 0.16).abs() <= 2.0 * dx, "{r:?}");
        assert!((r.spread_m - 0.2).abs() <= 2.0 * dx, "{r:?}");
    }
}
