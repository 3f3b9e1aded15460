//! The seam shown with a toy study: a column of water in a tank (`[column]`: its width and
//! height), measured by the height of its top at every output (`height_m`), and stopped by
//! its own rule at a given time. Everything the toy needs is in this file; it is registered
//! in one line (`Registry::shipped().with(&Column)`) and run through the same case reader and
//! runner as the shipped studies.

use super::{ParamError, Registry, Study};
use crate::case_file::CaseFile;
use crate::format::num;
use rheosph_engine::case::{Case, FluidBlock};
use rheosph_engine::run::{
    Control, NoObserver, Observation, RunObserver, RunOptions, Snapshot, StopReason, StudyColumns,
};
use std::path::Path;
use std::sync::Arc;

/// The toy study.
#[derive(Clone, Copy, Debug, Default)]
struct Column;

/// `[column]`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ColumnConfig {
    /// Width of the column (m).
    width_m: f64,
    /// Height of the column (m).
    height_m: f64,
    /// End the run at the first output at or after this time (s).
    stop_at_s: f64,
}

/// `height_m`: the top of the highest particle (its centre plus dx/2).
#[derive(Debug)]
struct Height {
    dx_m: f64,
}

impl StudyColumns for Height {
    fn names(&self) -> Vec<String> {
        vec!["height_m".into()]
    }
    fn values(&self, s: &Snapshot) -> Vec<f64> {
        let top = s.x.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
        vec![top + 0.5 * self.dx_m]
    }
}

/// The toy's stop rule.
struct StopAt(f64);

impl RunObserver for StopAt {
    fn output(&mut self, obs: &Observation<'_>) -> Control {
        if obs.row.time_s >= self.0 - 1e-12 {
            Control::Stop(StopReason::new(
                "column_stop",
                format!("the column stopped at {} s", num(obs.row.time_s, 3)),
            ))
        } else {
            Control::Continue
        }
    }
}

impl Study for Column {
    type Config = ColumnConfig;
    const SECTION: &'static str = "column";

    fn check(&self, c: &ColumnConfig, _case: &Case) -> Vec<ParamError> {
        let mut e = Vec::new();
        for (key, v) in [
            ("column.width_m", c.width_m),
            ("column.height_m", c.height_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                e.push(ParamError::new(key, v, "must be > 0 m"));
            }
        }
        e
    }

    fn expand(&self, c: &ColumnConfig, case: &Case) -> Case {
        let mut out = case.clone();
        out.fluid.insert(
            0,
            FluidBlock {
                min_m: vec![0.0, 0.0],
                max_m: vec![c.width_m, c.height_m],
                velocity_m_s: None,
                velocity_gradient_1_s: None,
            },
        );
        out
    }

    fn columns(&self, _c: &ColumnConfig, case: &Case) -> Option<Arc<dyn StudyColumns>> {
        Some(Arc::new(Height { dx_m: case.dx_m }))
    }

    fn stop_rule(&self, c: &ColumnConfig, _case: &Case) -> Option<Box<dyn RunObserver>> {
        Some(Box::new(StopAt(c.stop_at_s)))
    }

    fn stop_rule_words(&self, c: &ColumnConfig, _case: &Case) -> Option<String> {
        Some(format!("ends at {} s", c.stop_at_s))
    }
}

const CASE: &str = "name = \"column\"\ndimension = 2\ndx_m = 0.01\n\
    gravity_m_s2 = [0.0, -9.81]\nend_time_s = 1.0\noutput_interval_s = 0.002\n\
    [output]\nvtk = false\n\
    [material]\nmodel = \"newtonian\"\nmu_pa_s = 0.01\ndensity_kg_m3 = 1000.0\n\
    [[walls]]\nkind = \"tank\"\nmin_m = [0.0, 0.0]\nmax_m = [0.2, 0.2]\n\
    [column]\nwidth_m = 0.05\nheight_m = 0.1\nstop_at_s = 0.004\n";

/// The toy, registered in one line, is read from its section, expanded, measured and stopped
/// by its rule through the shipped runner; `summary.json` holds its column's last value.
#[test]
fn a_toy_study_registered_in_one_line_runs_through_the_runner() {
    let registry = Registry::shipped().with(&Column);
    let cf = CaseFile::from_toml_in(&registry, CASE, Path::new("column.toml")).expect("reads");
    assert_eq!(
        cf.studies.get::<ColumnConfig>().map(|c| c.height_m),
        Some(0.1)
    );
    let input = cf.run_input(Path::new("column.toml")).expect("expands");
    assert_eq!(input.stop_rule.as_deref(), Some("ends at 0.004 s"));
    assert_eq!(input.case.fluid.len(), 1);
    assert_eq!(input.as_given["column"]["height_m"], 0.1);
    let dir = std::env::temp_dir().join(format!("rheosph-toy-study-{}", std::process::id()));
    let opts = RunOptions {
        out_dir: dir.clone(),
        threads: Some(1),
        overwrite: true,
        ..Default::default()
    };
    let s = crate::runs::run_case_file(&cf, Path::new("column.toml"), &opts, &mut NoObserver)
        .expect("runs");
    assert_eq!(
        (s.stop_reason.as_str(), s.stop_message.as_str()),
        ("column_stop", "the column stopped at 0.004 s")
    );
    assert!((s.final_time_s - 0.004).abs() < 1e-12, "{}", s.final_time_s);
    // The column's top: 0.1 m at the start (the particles fill it at dx), and after 4 ms of
    // settling within a particle spacing of it.
    let h = s.study_finals.get("final_height_m").copied().flatten();
    assert!(h.is_some_and(|h| (h - 0.1).abs() < 0.01), "{h:?}");
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).expect("csv");
    let header = csv.lines().next().unwrap_or("");
    assert!(header.ends_with(",height_m"), "{header}");
    let first: f64 = csv
        .lines()
        .nth(1)
        .and_then(|l| l.rsplit(',').next())
        .and_then(|v| v.parse().ok())
        .expect("first height");
    assert!((first - 0.1).abs() < 1e-9, "{first}");
    let json = std::fs::read_to_string(dir.join("summary.json")).expect("summary");
    assert!(json.contains("\"final_height_m\""), "{json}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The toy's keys are checked as the shipped studies' are: an unknown key is refused with
/// its line, a bad value with its key, value and range; without the toy in the registry its
/// section is the engine's, which refuses it.
#[test]
fn a_toy_study_is_checked_as_the_shipped_ones() {
    let registry = Registry::shipped().with(&Column);
    let e = CaseFile::from_toml_in(
        &registry,
        &CASE.replace("stop_at_s", "stop_at"),
        Path::new("c.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("line 20") && e.contains("unknown field `stop_at`"),
        "{e}"
    );
    let cf = CaseFile::from_toml_in(
        &registry,
        &CASE.replace("height_m = 0.1", "height_m = -0.1"),
        Path::new("c.toml"),
    )
    .expect("reads");
    let e = cf.run_input(Path::new("c.toml")).unwrap_err().to_string();
    assert!(
        e.contains("key `column.height_m` = -0.1: must be > 0 m"),
        "{e}"
    );
    let e = CaseFile::from_toml(CASE, Path::new("c.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("column"), "{e}");
}
