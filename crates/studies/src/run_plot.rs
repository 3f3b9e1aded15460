//! `timeseries.png` of a run folder: the flow distance (or a study's spread), the flow velocity
//! and the largest particle speed, and the kinetic energy against time, three panels drawn
//! from the folder's `timeseries.csv`. `rheosph run` writes it at the end of a run and `rheosph
//! plot DIR` redraws it for any run folder.

use crate::plot::{save_panels_png, LinePlot, Series, Style, PALETTE};
use std::path::{Path, PathBuf};

/// The file name of the plot in a run folder.
pub const FILE: &str = "timeseries.png";

/// The columns of a `timeseries.csv`: (header names, rows; an empty field is NaN).
struct Table {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn parse(text: &str) -> Result<Self, String> {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let names: Vec<String> = lines
            .next()
            .ok_or("timeseries.csv is empty")?
            .split(',')
            .map(|s| s.trim().to_string())
            .collect();
        let rows = lines
            .map(|l| {
                l.split(',')
                    .map(|f| f.trim().parse::<f64>().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        Ok(Table { names, rows })
    }

    /// (time, value) of a column, finite points only; None if the column is absent.
    fn points(&self, name: &str) -> Option<Vec<(f64, f64)>> {
        let t = self.names.iter().position(|n| n == "time_s")?;
        let k = self.names.iter().position(|n| n == name)?;
        Some(
            self.rows
                .iter()
                .filter_map(|r| Some((*r.get(t)?, *r.get(k)?)))
                .filter(|(a, b)| a.is_finite() && b.is_finite())
                .collect(),
        )
    }
}

/// The panels of a run's `timeseries.csv` text, titled with the run's name.
fn panels(text: &str) -> Result<Vec<LinePlot>, String> {
    let t = Table::parse(text)?;
    if t.points("time_s").is_none() {
        return Err("timeseries.csv has no time_s column".into());
    }
    let mut out = Vec::new();
    // What the run measures: a study's spread, else the flow distance (the front's travel).
    let (col, what) = if t.names.iter().any(|n| n == "spread_m") {
        ("spread_m", "spread (m)")
    } else {
        ("flow_distance_m", "flow distance (m)")
    };
    if let Some(p) = t.points(col) {
        let mut plot = LinePlot::new(what, "time (s)", "m");
        plot.add(Series::new(col, p, Style::Line).with_color(PALETTE[0]));
        out.push(plot);
    }
    let mut v = LinePlot::new("velocity (m/s)", "time (s)", "m/s");
    for (k, c) in ["flow_velocity_m_s", "max_speed_m_s"].iter().enumerate() {
        if let Some(p) = t.points(c) {
            v.add(Series::new(c, p, Style::Line).with_color(PALETTE[k + 1]));
        }
    }
    if !v.series.is_empty() {
        out.push(v);
    }
    if let Some(p) = t.points("kinetic_energy_J") {
        let mut e = LinePlot::new("kinetic energy (J)", "time (s)", "J");
        e.add(Series::new("kinetic_energy_J", p, Style::Line).with_color(PALETTE[3]));
        out.push(e);
    }
    if out.is_empty() {
        return Err(
            "timeseries.csv has none of flow_distance_m, flow_velocity_m_s, kinetic_energy_J"
                .into(),
        );
    }
    // One time axis for all panels.
    let ts: Vec<f64> = t
        .points("time_s")
        .unwrap_or_default()
        .iter()
        .map(|p| p.0)
        .collect();
    let (lo, hi) = ts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    if hi > lo {
        for p in &mut out {
            p.x_range = Some((lo, hi));
        }
    }
    Ok(out)
}

/// Draws `DIR/timeseries.png` from `DIR/timeseries.csv`; returns its path. Err (a sentence for
/// people) when the folder has no `timeseries.csv` or it cannot be read or drawn.
pub fn write_timeseries_png(dir: &Path) -> Result<PathBuf, String> {
    let csv = dir.join("timeseries.csv");
    if !csv.is_file() {
        return Err(format!(
            "{} has no timeseries.csv: give a run folder (one that `rheosph run --out` wrote, \
             or a study's runs/NAME/)",
            dir.display()
        ));
    }
    let text =
        std::fs::read_to_string(&csv).map_err(|e| format!("cannot read {}: {e}", csv.display()))?;
    let plots = panels(&text).map_err(|e| format!("{}: {e}", csv.display()))?;
    let name = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
        .and_then(|v| v["case_name"].as_str().map(str::to_string))
        .unwrap_or_else(|| {
            dir.file_name()
                .map_or("run".into(), |n| n.to_string_lossy().into_owned())
        });
    let path = dir.join(FILE);
    save_panels_png(&path, &name, &plots, 1000, 300)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    const CSV: &str = "time_s,step,kinetic_energy_J,max_speed_m_s,flow_distance_m,flow_velocity_m_s,mean_tau_f_star_Pa\n\
                       0,0,0,0,0,0,\n\
                       0.1,10,0.5,0.2,0.01,0.1,\n\
                       0.2,20,0.25,0.1,0.02,0.1,3\n";

    /// Three panels (distance, the two speeds, the kinetic energy) on one time axis; a study's
    /// spread replaces the flow distance; a table without the columns is refused.
    #[test]
    fn panels_of_a_timeseries() {
        let p = panels(CSV).expect("panels");
        assert_eq!(p.len(), 3);
        assert_eq!(p[0].title, "flow distance (m)");
        assert_eq!(p[0].series[0].points.len(), 3);
        assert_eq!(p[1].series.len(), 2);
        assert_eq!(p[2].series[0].points[1], (0.1, 0.5));
        assert!(p.iter().all(|q| q.x_range == Some((0.0, 0.2))));
        let spread = CSV.replace("flow_distance_m", "spread_m");
        assert_eq!(panels(&spread).expect("panels")[0].title, "spread (m)");
        assert!(panels("time_s,step\n0,0\n").is_err());
    }

    /// The PNG is written beside the CSV; a folder without a CSV is refused by name.
    #[test]
    fn png_beside_the_csv_or_a_clear_refusal() {
        let dir = std::env::temp_dir().join(format!("rheosph-run-plot-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("dir");
        let e = write_timeseries_png(&dir).expect_err("no csv");
        assert!(e.contains("has no timeseries.csv"), "{e}");
        std::fs::write(dir.join("timeseries.csv"), CSV).expect("csv");
        let p = write_timeseries_png(&dir).expect("png");
        assert!(std::fs::read(&p).expect("png").starts_with(b"\x89PNG"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
