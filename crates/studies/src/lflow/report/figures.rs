//! The PNG figures of the L-flow report (the paper's Figs. 7-12) and their captions.
//!
//! Colours follow the mortar (No.1 blue, No.2 orange, No.3 green), line styles the model (VGM
//! solid, Bingham dashed, VGM without slip resistance dotted and darker), drawn in that order so
//! that a dashed or dotted line shows on a VGM line it coincides with. Every axis has a unit; the box, the gate and the
//! channel's end are drawn where they matter.

use super::{get, parts, LflowRun, Study, PRESETS};
use crate::plot::{save_panels_png, FieldPlot, Legend, LinePlot, Overlay, Series, Style, PALETTE};
use plotters::style::RGBColor;
use std::path::Path;

/// One figure: PNG file name (in the report folder) and caption.
pub(super) struct Figure {
    pub file: String,
    pub caption: String,
}

/// Colour of a mortar series (1-3).
fn series_color(k: usize) -> RGBColor {
    PALETTE[k.saturating_sub(1) % 3]
}

/// A darker shade (for the runs without slip resistance).
fn darker(c: RGBColor) -> RGBColor {
    let f = |v: u8| (v as f64 * 0.55).round() as u8;
    RGBColor(f(c.0), f(c.1), f(c.2))
}

/// A lighter tint (guides in a series' colour).
fn lighter(c: RGBColor) -> RGBColor {
    let f = |v: u8| (v as f64 + 0.5 * (255.0 - v as f64)).round() as u8;
    RGBColor(f(c.0), f(c.1), f(c.2))
}

const GREY: RGBColor = RGBColor(120, 120, 120);
const WALL: RGBColor = RGBColor(40, 40, 40);
const GATE: RGBColor = RGBColor(150, 150, 150);

/// Legend label of a run: "No.2 VGM", "No.2 Bingham", "No.2 VGM, no slip resistance".
pub(super) fn label(name: &str) -> String {
    let (k, model) = parts(name);
    format!("No.{k} {model}")
}

/// The runs in drawing order (VGM, Bingham, then VGM without slip resistance on top), with
/// their colour and style.
fn styled<'a>(
    runs: &'a [LflowRun],
    keep: &dyn Fn(&str) -> bool,
) -> Vec<(&'a LflowRun, RGBColor, Style)> {
    let mut out = Vec::new();
    for pass in ["_vgm", "_bingham", "_vgm_noslip"] {
        for r in runs
            .iter()
            .filter(|r| r.name.ends_with(pass) && keep(&r.name))
        {
            let (k, _) = parts(&r.name);
            let c = series_color(k);
            let (c, st) = match pass {
                "_bingham" => (c, Style::Dashed),
                "_vgm" => (c, Style::Line),
                _ => (darker(c), Style::Dotted),
            };
            out.push((r, c, st));
        }
    }
    out
}

/// Time series plot of column `col` of the runs `keep` selects.
fn time_plot(
    runs: &[LflowRun],
    title: &str,
    y_label: &str,
    col: usize,
    keep: &dyn Fn(&str) -> bool,
) -> LinePlot {
    let mut p = LinePlot::new(title, "time (s)", y_label);
    p.legend = Legend::Right;
    let t_end = runs
        .iter()
        .map(|r| r.summary.final_time_s)
        .fold(0.0, f64::max);
    if t_end > 0.0 {
        p.x_range = Some((0.0, t_end));
    }
    for (r, c, st) in styled(runs, keep) {
        let pts = r.series.iter().map(|s| (s[0], s[col])).collect();
        p.add(Series::new(&label(&r.name), pts, st).with_color(c));
    }
    p
}

/// A vertical guide at the time the gate stops, its note near the top, on the side of the
/// line with more room.
fn gate_open_line(study: &Study, (x, y): ((f64, f64), (f64, f64))) -> Overlay {
    let t = study.gate_open_s();
    let line = Overlay::line(vec![(t, y.0 - 1e3), (t, y.1 + 1e3)], GREY, true);
    let (at_y, text) = (
        y.0 + 0.85 * (y.1 - y.0),
        format!("gate fully open ({t:.2} s)"),
    );
    let gap = 0.01 * (x.1 - x.0);
    if t > 0.5 * (x.0 + x.1) {
        line.with_note_left((t - gap, at_y), &text)
    } else {
        line.with_note((t + gap, at_y), &text)
    }
}

/// The walls of the box (back wall, floor, end wall) as one polyline.
fn box_outline(study: &Study) -> Overlay {
    let h = study.geometry.wall_height_m;
    let end = study.end_wall_m();
    Overlay::line(
        vec![(0.0, h), (0.0, 0.0), (end, 0.0), (end, h)],
        WALL,
        false,
    )
}

/// The gate at time `t` (a grey block, raised by the gate's lift).
fn gate(study: &Study, t: f64) -> Overlay {
    let g = &study.geometry;
    let lift = study.gate_lift_m(t);
    Overlay::rect(
        (g.section_length_m, lift),
        (study.gate_face_m(), lift + g.wall_height_m),
        GATE,
    )
}

/// Writes every figure into `dir`; returns them in report order.
pub(super) fn write_all(
    dir: &Path,
    study: &Study,
    runs: &[LflowRun],
) -> Result<Vec<Figure>, String> {
    let mut out = final_shapes(dir, study, runs)?;
    let save = |p: &LinePlot, file: &str| -> Result<(), String> {
        p.save_png(&dir.join(file), 1100, 650).map_err(|e| e.0)
    };
    let all = |_: &str| true;
    let vgm = |n: &str| n.contains("vgm");
    let length = study.geometry.channel_length_m;

    // Fig. 8: flow distance, the axis ending at the channel's end wall.
    let mut p = time_plot(
        runs,
        "Flow distance from the gate (cf. Fig. 8)",
        "flow distance (m)",
        1,
        &all,
    );
    let yr = (0.0, 1.04 * length);
    p.y_range = Some(yr);
    p.overlays.push(
        Overlay::line(vec![(-1e3, length), (1e3, length)], WALL, true).with_note(
            (0.02 * p.x_range.map_or(1.0, |x| x.1), length),
            &format!("end wall of the channel ({length} m from the gate)"),
        ),
    );
    p.overlays.push(gate_open_line(study, p.ranges()));
    save(&p, "fig8_flow_distance.png")?;
    out.push(Figure {
        file: "fig8_flow_distance.png".into(),
        caption: format!(
            "Fig. 8: flow distance against time, all nine runs. The flow distance is measured \
             along the channel floor from the gate's downstream face to the front of the mortar \
             touching the floor. The axis ends just above the end wall of the channel ({length} m \
             from the gate, dashed line): a run that reaches it is stopped by the box, not by the \
             mortar. The vertical line marks the gate reaching its full opening. Colours: No.1 \
             blue, No.2 orange, No.3 green; solid VGM, dashed Bingham, dotted (darker) VGM without \
             slip resistance, drawn in that order, so a dotted line on a solid one means the two \
             runs coincide."
        ),
    });

    // Fig. 9: flow velocity with the stop speed.
    let mut p = time_plot(
        runs,
        "Flow velocity (cf. Fig. 9)",
        "flow velocity (m/s)",
        2,
        &all,
    );
    let stop = study.geometry.stop_speed_m_s;
    p.overlays.push(
        Overlay::line(vec![(-1e3, stop), (1e3, stop)], WALL, true).with_note(
            (0.02 * p.x_range.map_or(1.0, |x| x.1), stop),
            &format!("stop speed {stop} m/s"),
        ),
    );
    p.overlays.push(gate_open_line(study, p.ranges()));
    save(&p, "fig9_flow_velocity.png")?;
    out.push(Figure {
        file: "fig9_flow_velocity.png".into(),
        caption: format!(
            "Fig. 9: flow velocity (the rate of change of the flow distance over the last 0.1 s) \
             against time. The flow counts as stopped when it falls below {stop} m/s (dashed \
             line) once the gate is fully open and after the front has moved at least that fast."
        ),
    });

    out.extend(fields(dir, study, runs)?);

    // Fig. 12: the means over failed, moving particles.
    let empty: Vec<String> = runs
        .iter()
        .filter(|r| vgm(&r.name) && r.series.iter().all(|s| !s[3].is_finite()))
        .map(|r| label(&r.name))
        .collect();
    let no_line = if empty.is_empty() {
        String::new()
    } else {
        let quoted: Vec<String> = empty.iter().map(|l| format!("\"{l}\"")).collect();
        format!(
            " No line for {}: no failed particle of {} moved faster than {stop} m/s at any \
             output.",
            quoted.join(" and "),
            if empty.len() == 1 {
                "that run"
            } else {
                "these runs"
            }
        )
    };
    let p = time_plot(
        runs,
        "Mean τf* of the failed, moving particles (cf. Fig. 12)",
        "τf* (Pa)",
        3,
        &vgm,
    );
    save(&p, "fig12_tau_f_star.png")?;
    out.push(Figure {
        file: "fig12_tau_f_star.png".into(),
        caption: format!(
            "Fig. 12 (left): mean yield stress τf* of the VGM model (Eq. 17) over the particles \
             that have failed and move faster than {stop} m/s, against time.{no_line}"
        ),
    });
    let mut p = time_plot(
        runs,
        "Mean ηt of the failed, moving particles (cf. Fig. 12)",
        "ηt (Pa s)",
        4,
        &vgm,
    );
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut bounds = Vec::new();
    for k in 1..=3 {
        if !runs.iter().any(|r| vgm(&r.name) && parts(&r.name).0 == k) {
            continue;
        }
        let d = PRESETS[k - 1].data();
        let top = d.eta_pa_s / d.theta_f_rad.cos();
        for v in [d.eta_pa_s, top] {
            p.overlays.push(Overlay::line(
                vec![(-1e3, v), (1e3, v)],
                lighter(series_color(k)),
                true,
            ));
        }
        bounds.push(format!("No.{k} {:.0}-{top:.1} Pa s", d.eta_pa_s));
        (lo, hi) = (lo.min(d.eta_pa_s), hi.max(top));
    }
    if lo < hi {
        let m = 0.05 * (hi - lo);
        p.y_range = Some((lo - m, hi + m));
    }
    save(&p, "fig12_eta_t.png")?;
    out.push(Figure {
        file: "fig12_eta_t.png".into(),
        caption: format!(
            "Fig. 12 (right): mean plastic viscosity ηt = η/cos θ of the VGM model (Eq. 17) over \
             the same particles. The light dashed lines in each series' colour are the bounds ηt \
             can take, η (contact structure fully broken down, θ = 0) and η/cos θf (at failure): \
             {}. The axis spans them, so a flat line means ηt hardly changes, not a zoomed-in \
             wobble.{no_line}",
            bounds.join(", ")
        ),
    });
    Ok(out)
}

/// Fig. 7: per series, the final particles of its three runs in three panels, with the box,
/// the gate and the initial fill.
fn final_shapes(dir: &Path, study: &Study, runs: &[LflowRun]) -> Result<Vec<Figure>, String> {
    let g = &study.geometry;
    let end = study.end_wall_m();
    let mut out = Vec::new();
    for k in 1..=3 {
        let mut panels = Vec::new();
        for suffix in ["vgm", "bingham", "vgm_noslip"] {
            let name = format!("series{k}_{suffix}");
            let Some(r) = get(runs, &name) else { continue };
            let Some(s) = r.snapshots.last() else {
                continue;
            };
            let mut p = LinePlot::new(
                &format!(
                    "{}: t = {:.2} s, flow distance {:.3} m",
                    label(&name),
                    s.time_s,
                    r.summary.final_flow_distance_m
                ),
                "x (m)",
                "y (m)",
            );
            p.x_range = Some((-0.03, end + 0.03));
            p.y_range = Some((-0.02, g.wall_height_m + 0.03));
            let (sl, fh) = (g.section_length_m, g.fill_height_m);
            p.overlays.push(
                Overlay::line(vec![(0.0, fh), (sl, fh), (sl, 0.0)], GREY, true)
                    .with_note((0.005, fh + 0.005), "initial fill"),
            );
            let lift = study.gate_lift_m(s.time_s);
            p.overlays.push(gate(study, s.time_s).with_note(
                (study.gate_face_m() + 0.01, lift),
                &format!("gate, raised {lift:.2} m"),
            ));
            p.overlays.push(
                box_outline(study).with_note_left((end - 0.01, g.wall_height_m - 0.03), "end wall"),
            );
            let color = if suffix == "vgm_noslip" {
                darker(series_color(k))
            } else {
                series_color(k)
            };
            p.add(
                Series::new(
                    "",
                    s.x.iter().map(|x| (x[0], x[1])).collect(),
                    Style::Markers,
                )
                .with_color(color),
            );
            panels.push(p);
        }
        if panels.is_empty() {
            continue;
        }
        let file = format!("fig7_final_shape_series{k}.png");
        save_panels_png(
            &dir.join(&file),
            &format!("Final shape, series No.{k} (cf. Fig. 7)"),
            &panels,
            1100,
            330,
        )
        .map_err(|e| e.0)?;
        out.push(Figure {
            file,
            caption: format!(
                "Fig. 7, series No.{k}: the mortar particles at the end of each run, one panel per \
                 model (VGM, Bingham, VGM without slip resistance), so that no run hides another. \
                 Black: the walls of the box (back wall, channel floor, end wall); grey block: the \
                 gate at its final height; dashed: the mortar before the gate opened. Axes in \
                 metres, to the same scale in every panel."
            ),
        });
    }
    Ok(out)
}

/// Figs. 10-11: snapshots of the VGM runs coloured by tau_f* and eta_t, on fixed colour scales.
fn fields(dir: &Path, study: &Study, runs: &[LflowRun]) -> Result<Vec<Figure>, String> {
    let g = &study.geometry;
    let end = study.end_wall_m();
    let mut out = Vec::new();
    for k in 1..=3 {
        let Some(r) = get(runs, &format!("series{k}_vgm")) else {
            continue;
        };
        let d = PRESETS[k - 1].data();
        let sigma_max = d.density_kg_m3 * study.g_m_s2 * g.fill_height_m;
        let tau_top = sigma_max * (d.theta_f_rad + d.phi_rad).tan() + d.c_w1_pa;
        let eta_top = d.eta_pa_s / d.theta_f_rad.cos();
        // The final state is a snapshot of its own unless it falls on a snapshot time.
        let mut last_t = f64::NAN;
        for s in &r.snapshots {
            if (s.time_s - last_t).abs() < 1e-9 {
                continue;
            }
            last_t = s.time_s;
            let failed = s.failed.iter().filter(|f| **f).count();
            let share = 100.0 * failed as f64 / s.failed.len().max(1) as f64;
            for (field, sym, unit, vals, fig, range) in [
                (
                    "tau_f_star",
                    "τf*",
                    "Pa",
                    &s.tau_f_star_pa,
                    10,
                    (d.c_w1_pa, tau_top),
                ),
                (
                    "eta_t",
                    "ηt",
                    "Pa s",
                    &s.eta_t_pa_s,
                    11,
                    (d.eta_pa_s, eta_top),
                ),
            ] {
                let mut fp = FieldPlot::new(
                    &format!(
                        "No.{k} VGM: {sym} at t = {:.2} s (cf. Fig. {fig})",
                        s.time_s
                    ),
                    &format!("{sym} ({unit})"),
                );
                fp.points = s.x.iter().map(|x| (x[0], x[1])).collect();
                fp.values = vals.clone();
                fp.range = Some(range);
                fp.view = Some(((-0.02, end + 0.02), (-0.02, g.wall_height_m + 0.02)));
                fp.overlays.push(gate(study, s.time_s));
                fp.overlays.push(box_outline(study));
                fp.spacing = Some(study.dx_m);
                let file = format!("fig{fig}_series{k}_{field}_t{:.2}.png", s.time_s);
                fp.save_png(&dir.join(&file), 1400).map_err(|e| e.0)?;
                let scale = if fig == 10 {
                    format!(
                        "The colour scale is fixed for the series at {:.0}-{tau_top:.0} Pa: from \
                         Cw1 (the yield stress at zero normal stress) to the failure limit τf of \
                         Eq. 18 at the bottom of the initial fill (σn = ρ g H = {sigma_max:.0} Pa); \
                         larger values take the top colour.",
                        d.c_w1_pa
                    )
                } else {
                    format!(
                        "The colour scale is fixed at the range ηt can take, {:.0}-{eta_top:.1} Pa \
                         s: from η (contact structure fully broken down) to η/cos θf (at failure, \
                         and every particle that has never failed). The whole scale is {:.1} % of η, \
                         so the colours show how far the structure has broken down, not a large \
                         change of viscosity.",
                        d.eta_pa_s,
                        100.0 * (eta_top / d.eta_pa_s - 1.0)
                    )
                };
                out.push(Figure {
                    file,
                    caption: format!(
                        "Fig. {fig}, series No.{k} (VGM) at t = {:.2} s: {} of every particle \
                         (Eq. 17; particles that have never failed carry {}). {share:.0} % of \
                         the particles are on the failed branch at this moment; those that \
                         failed earlier keep the value their shearing left them. {scale} Walls \
                         in black, the gate in grey.",
                        s.time_s,
                        if fig == 10 {
                            "yield stress τf*"
                        } else {
                            "plastic viscosity ηt"
                        },
                        if fig == 10 {
                            "their failure limit τf of Eq. 18 instead"
                        } else {
                            "η/cos θf"
                        },
                    ),
                });
            }
        }
    }
    Ok(out)
}
