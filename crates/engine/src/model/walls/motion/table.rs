//! The tabulated motion law: a `time_s,x_m,y_m[,z_m]` file of displacements, linear between
//! its rows.

use super::TableLaw;
use crate::base::dim::Vector;
use std::path::Path;

/// Most rows of a table (a guard against a wrong file).
const MAX_TABLE_ROWS: usize = 10_000_000;

/// Reads a `time_s,x_m,y_m[,z_m]` table: a header line naming the columns in that order, then
/// one row per time, strictly increasing; blank lines and lines starting with `#` are skipped.
/// A problem names the file, the line and what is wrong.
pub fn read_table<const D: usize>(path: &Path) -> Result<(Vec<f64>, Vec<Vector<D>>), String> {
    let shown = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{shown}: cannot read: {e}"))?;
    let names: Vec<&str> = ["time_s", "x_m", "y_m", "z_m"][..D + 1].to_vec();
    let mut header = false;
    let mut t_s: Vec<f64> = Vec::new();
    let mut x: Vec<Vector<D>> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let n = n + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if !header {
            for (k, name) in names.iter().enumerate() {
                match fields.get(k) {
                    Some(f) if f == name => {}
                    Some(f) => {
                        return Err(format!(
                            "{shown} line {n}: column {} is {f:?}, expected {name:?} (header {})",
                            k + 1,
                            names.join(",")
                        ))
                    }
                    None => {
                        return Err(format!(
                            "{shown} line {n}: missing column {name:?} (header {})",
                            names.join(",")
                        ))
                    }
                }
            }
            if fields.len() > names.len() {
                return Err(format!(
                    "{shown} line {n}: {} columns, expected {} ({}) for dimension {D}",
                    fields.len(),
                    names.len(),
                    names.join(",")
                ));
            }
            header = true;
            continue;
        }
        if fields.len() != names.len() {
            return Err(format!(
                "{shown} line {n}: {} values, expected {} ({})",
                fields.len(),
                names.len(),
                names.join(",")
            ));
        }
        let mut row = [0.0; 4];
        for (k, f) in fields.iter().enumerate() {
            row[k] = match f.parse::<f64>() {
                Ok(v) if v.is_finite() => v,
                _ => {
                    return Err(format!(
                        "{shown} line {n}: {} = {f:?} is not a finite number",
                        names[k]
                    ))
                }
            };
        }
        if let Some(&prev) = t_s.last() {
            if row[0] <= prev {
                return Err(format!(
                    "{shown} line {n}: time_s = {} does not increase (previous {prev})",
                    row[0]
                ));
            }
        }
        if t_s.len() >= MAX_TABLE_ROWS {
            return Err(format!("{shown} line {n}: more than {MAX_TABLE_ROWS} rows"));
        }
        t_s.push(row[0]);
        x.push(Vector::<D>::from_fn(|k, _| row[k + 1]));
    }
    if !header {
        return Err(format!(
            "{shown}: no header line ({}) and no rows",
            names.join(",")
        ));
    }
    if t_s.len() < 2 {
        return Err(format!(
            "{shown}: {} data row(s), at least 2 needed",
            t_s.len()
        ));
    }
    Ok((t_s, x))
}

impl<const D: usize> TableLaw<D> {
    /// Displacement and velocity at `t_s`: linear between rows (the velocity the slope of
    /// the interval, right-continuous at a row), the end values at rest outside.
    pub fn state(&self, t_s: f64) -> (Vector<D>, Vector<D>) {
        let zero = Vector::<D>::zeros();
        let tau = t_s - self.start_s;
        let n = self.t_s.len();
        let eps = super::change_eps(t_s);
        if tau.is_nan() || tau < self.t_s[0] - eps {
            return (self.x[0], zero);
        }
        if tau >= self.t_s[n - 1] - eps {
            return (self.x[n - 1], zero);
        }
        let i = self.t_s.partition_point(|&t| t <= tau + eps).max(1) - 1;
        let span = self.t_s[i + 1] - self.t_s[i];
        let dx = self.x[i + 1] - self.x[i];
        (self.x[i] + dx * ((tau - self.t_s[i]) / span), dx / span)
    }
}
