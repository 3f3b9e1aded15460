//! A case file as the program reads it: the engine's keys ([`rheosph_engine::case::Case`]) and
//! the sections of the studies built on it (today `[lflow]`, the L-flow geometry of
//! [`crate::lflow::geometry`]).
//!
//! The engine's schema refuses unknown keys, so a study's sections are cut out of the text
//! before the engine parses it: every line of a `[lflow]` or `[lflow.*]` table (from its header
//! to the next header of another table) and every top-level `lflow = ...` / `lflow.* = ...`
//! line is blanked in the engine's copy, and the study parses a copy in which everything else
//! is blanked. Line numbers stay those of the file in both, so every message points at the
//! file's own line.
//!
//! [`CaseFile::run_input`] turns the file into what the engine runs: the study's geometry
//! expanded into fluid blocks and walls, the case as given (JSON, for `summary.json` and
//! checkpoints) and how the flow is measured.

use crate::lflow::geometry::LflowConfig;
use rheosph_engine::case::{parse_toml, Case, CaseError};
use rheosph_engine::measure::{FlowMeasure, FlowOrigin};
use rheosph_engine::run::RunInput;
use rheosph_engine::setup::{dimension_of, Setup};
use serde::Deserialize;
use std::path::Path;

/// The top-level sections owned by studies, not by the engine.
pub const STUDY_SECTIONS: [&str; 1] = ["lflow"];

/// The study sections of a case file.
#[derive(Clone, Debug, Default, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StudySections {
    /// `[lflow]`: the L-flow test geometry (adds a fluid block, the box and the gate).
    #[serde(default)]
    pub lflow: Option<LflowConfig>,
}

/// A whole case file: the engine's case and the study sections.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseFile {
    /// The engine's keys.
    pub case: Case,
    /// The study sections.
    pub studies: StudySections,
}

/// The first key of a table header line (`[a.b]`, `[[a]]`), if the line is one.
fn header_key(line: &str) -> Option<&str> {
    let s = line.trim();
    let s = s.split('#').next().unwrap_or("").trim_end();
    let inner = s.strip_prefix("[[").and_then(|r| r.strip_suffix("]]"));
    let inner = inner.or_else(|| s.strip_prefix('[').and_then(|r| r.strip_suffix(']')))?;
    let first = inner
        .split('.')
        .next()?
        .trim()
        .trim_matches(|c| c == '"' || c == '\'');
    let bare = !first.is_empty()
        && first
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    bare.then_some(first)
}

/// The key of a top-level `key = value` or `key.sub = value` line.
fn line_key(line: &str) -> Option<&str> {
    let s = line.trim_start();
    let end = s.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '-'))?;
    let rest = s[end..].trim_start();
    (end > 0 && (rest.starts_with('=') || rest.starts_with('.'))).then_some(&s[..end])
}

/// Splits case-file text into the engine's copy and the studies' copy (same lines, each with
/// the other's lines blanked).
pub fn split_sections(text: &str) -> (String, String) {
    let mut engine = String::with_capacity(text.len());
    let mut study = String::new();
    // None: top level; Some(true): inside a study table.
    let mut table: Option<bool> = None;
    for line in text.split_inclusive('\n') {
        let newline = if line.ends_with('\n') { "\n" } else { "" };
        let is_study = match header_key(line) {
            Some(k) => {
                let s = STUDY_SECTIONS.contains(&k);
                table = Some(s);
                s
            }
            None => match table {
                Some(s) => s,
                None => line_key(line).is_some_and(|k| STUDY_SECTIONS.contains(&k)),
            },
        };
        if is_study {
            engine.push_str(newline);
            study.push_str(line);
        } else {
            engine.push_str(line);
            study.push_str(newline);
        }
    }
    (engine, study)
}

impl CaseFile {
    /// Parses case-file text (`file` is used in messages).
    pub fn from_toml(text: &str, file: &Path) -> Result<CaseFile, CaseError> {
        let (engine, study) = split_sections(text);
        let case = Case::from_toml(&engine, file);
        let studies = parse_toml::<StudySections>(&study, file);
        match (case, studies) {
            (Ok(case), Ok(studies)) => Ok(CaseFile { case, studies }),
            (Err(e), Ok(_)) | (Ok(_), Err(e)) => Err(e),
            (Err(mut a), Err(b)) => {
                a.problems.extend(b.problems);
                Err(a)
            }
        }
    }

    /// Reads and parses a case file; the name defaults to the file stem.
    pub fn load(path: &Path) -> Result<CaseFile, CaseError> {
        let text = std::fs::read_to_string(path).map_err(|e| CaseError {
            file: path.to_path_buf(),
            problems: vec![format!("cannot read the case file: {e}")],
        })?;
        let mut cf = Self::from_toml(&text, path)?;
        if cf.case.name.is_none() {
            cf.case.name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        }
        Ok(cf)
    }

    /// The case as given, as JSON: the engine's keys in their order with the study sections
    /// where the case schema kept them before the split (before `health`).
    pub fn as_given(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(&self.case).unwrap_or_default();
        if let Some(map) = v.as_object_mut() {
            let at = map.keys().position(|k| k == "health").unwrap_or(map.len());
            let lflow = serde_json::to_value(&self.studies.lflow).unwrap_or_default();
            map.shift_insert(at, "lflow".to_string(), lflow);
        }
        v
    }

    /// The case file back from its [`CaseFile::as_given`] JSON (a checkpoint's stored case).
    pub fn from_as_given(json: &str) -> Result<CaseFile, String> {
        let mut v: serde_json::Value = serde_json::from_str(json).map_err(|e| e.to_string())?;
        let lflow = v
            .as_object_mut()
            .and_then(|m| m.shift_remove("lflow"))
            .unwrap_or_default();
        let case: Case = serde_json::from_value(v).map_err(|e| e.to_string())?;
        let lflow: Option<LflowConfig> =
            serde_json::from_value(lflow).map_err(|e| e.to_string())?;
        Ok(CaseFile {
            case,
            studies: StudySections { lflow },
        })
    }

    /// What the engine runs: the L-flow geometry expanded into the case, the flow measured on
    /// its channel floor from its gate. Problems of the study sections are reported together
    /// with the engine's problems of the expanded case.
    pub fn run_input(&self, file: &Path) -> Result<RunInput, CaseError> {
        let Some(l) = &self.studies.lflow else {
            let mut input = RunInput::plain(&self.case, file);
            input.as_given = self.as_given();
            return Ok(input);
        };
        let dx = self.case.dx_m;
        let mut problems: Vec<String> = l
            .validate(dx)
            .into_iter()
            .map(|(key, msg)| format!("key `{key}` {msg}"))
            .collect();
        let case = l.expand(&self.case);
        if !problems.is_empty() {
            // The engine's problems of the expanded case come after them, as one list.
            let engine = match dimension_of(&case, file) {
                Ok(2) => Setup::<2>::new(&case, file).err(),
                Ok(_) => Setup::<3>::new(&case, file).err(),
                Err(e) => Some(e),
            };
            problems.extend(engine.map(|e| e.problems).unwrap_or_default());
            return Err(CaseError {
                file: file.to_path_buf(),
                problems,
            });
        }
        let m = l.measure(dx);
        Ok(RunInput {
            case,
            file: file.to_path_buf(),
            as_given: self.as_given(),
            flow: FlowMeasure {
                origin: FlowOrigin::FloorFront {
                    face_x_m: m.gate_face_x_m,
                    floor_y_m: m.floor_y_m,
                },
                stop_speed_m_s: m.stop_speed_m_s,
                armed_from_s: m.gate_open_s,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name = \"t\"\ndimension = 2\n[material]\nmodel = \"newtonian\"\n\
                        [lflow]\nfill_height_m = 0.2\n[lflow.x]\n[health]\ndt_floor_s = 1e-12\n";

    #[test]
    fn sections_are_split_line_for_line() {
        let (e, s) = split_sections(TEXT);
        assert_eq!(e.lines().count(), TEXT.lines().count());
        assert_eq!(s.lines().count(), TEXT.lines().count());
        assert!(!e.contains("lflow") && e.contains("[health]") && e.contains("[material]"));
        assert!(s.contains("[lflow]\nfill_height_m = 0.2\n[lflow.x]\n"));
        assert!(!s.contains("health") && !s.contains("material"));
    }

    #[test]
    fn top_level_dotted_keys_and_headers_with_comments() {
        let (e, s) = split_sections("lflow.depth_m = 0.1\ndx_m = 1\n[ lflow ] # geometry\na = 1\n");
        assert_eq!(e, "\ndx_m = 1\n\n\n");
        assert_eq!(s, "lflow.depth_m = 0.1\n\n[ lflow ] # geometry\na = 1\n");
        assert_eq!(header_key("  [0.5, 1.0],"), None);
        assert_eq!(header_key("[[walls]]"), Some("walls"));
    }
}
