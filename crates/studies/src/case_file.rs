//! A case file as the program reads it: the engine's keys ([`rheosph_engine::case::Case`]) and
//! the sections of the studies built on it (one top-level table per study of the
//! [`Registry`]: `[lflow]`, `[flow_table]`).
//!
//! The engine's schema refuses unknown keys, so a study's sections are cut out of the text
//! before the engine parses it: every line of a study's table (`[lflow]` or `[lflow.*]`, from
//! its header to the next header of another table) and every top-level `lflow = ...` /
//! `lflow.* = ...` line is blanked in the engine's copy, and each study parses a copy in which
//! everything but its own section is blanked. Line numbers stay those of the file in every
//! copy, so every message points at the file's own line.
//!
//! [`CaseFile::run_input`] turns the file into what the engine runs: the study's geometry
//! expanded into fluid blocks and walls, the case as given (JSON, for `summary.json` and
//! checkpoints), how the flow is measured and the study's columns.
//!
//! `--set KEY=VALUE` ([`Override`], [`CaseFile::from_toml_with_overrides`]) edits the file's
//! text before it is parsed: the dotted key path is set to the TOML value in the document (an
//! existing key is replaced on its own line, a new key goes into its table, a missing table
//! is added), so an override is checked exactly as the same line in the file would be, and a
//! bad one gets the same message, naming the key, the value and what is allowed. Line numbers
//! in messages stay those of the file; a problem on a line an override wrote names the
//! `--set` instead.

pub use crate::study::StudySections;
use crate::study::{problem_line, Registry};
use rheosph_engine::case::{Case, CaseError};
use rheosph_engine::run::RunInput;
use rheosph_engine::setup::{dimension_of, Setup};
use std::cell::RefCell;
use std::path::Path;
use toml_edit::{DocumentMut, Item, TableLike, Value};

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
/// the other's lines blanked), for the shipped studies.
pub fn split_sections(text: &str) -> (String, String) {
    let r = Registry::shipped();
    split_by(text, |k| r.is_section(k))
}

/// Splits case-file text into the lines outside and the lines inside the top-level sections
/// named `is_study` (same lines, each with the other's lines blanked).
fn split_by(text: &str, is_study: impl Fn(&str) -> bool) -> (String, String) {
    let mut engine = String::with_capacity(text.len());
    let mut study = String::new();
    // None: top level; Some(true): inside a study table.
    let mut table: Option<bool> = None;
    for line in text.split_inclusive('\n') {
        let newline = if line.ends_with('\n') { "\n" } else { "" };
        let in_study = match header_key(line) {
            Some(k) => {
                let s = is_study(k);
                table = Some(s);
                s
            }
            None => match table {
                Some(s) => s,
                None => line_key(line).is_some_and(&is_study),
            },
        };
        if in_study {
            engine.push_str(newline);
            study.push_str(line);
        } else {
            engine.push_str(line);
            study.push_str(newline);
        }
    }
    (engine, study)
}

/// One `--set KEY=VALUE` override of a case file: a dotted key path (`sph.density_diffusion`,
/// `lflow.channel_length_m`; a number picks an entry of an array, as in `walls.0.condition`)
/// and a TOML value (`0.1`, `true`, `"regularised-plug"`, `[0.0, -9.81]`,
/// `{ murata = { tau_sy_Pa = 2.0, eta_s_Pa_s_per_m = 100.0 } }`).
#[derive(Clone, Debug)]
pub struct Override {
    /// The key path as given.
    pub key: String,
    /// The value as given (TOML text).
    pub value: String,
    path: Vec<String>,
    parsed: Value,
}

impl Override {
    /// Parses `KEY=VALUE` (the text of one `--set`); the message names what is wrong.
    pub fn parse(arg: &str) -> Result<Override, String> {
        let Some((key, value)) = arg.split_once('=') else {
            return Err(format!(
                "--set {arg}: expected KEY=VALUE, e.g. --set sph.density_diffusion=0.1"
            ));
        };
        let (key, value) = (key.trim(), value.trim());
        let path: Vec<String> = key.split('.').map(|p| p.trim().to_string()).collect();
        let bare = |p: &String| {
            !p.is_empty()
                && p.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        };
        if !path.iter().all(bare) {
            return Err(format!(
                "--set {arg}: `{key}` is not a dotted key path (letters, digits, `_` and `-` \
                 between dots, e.g. sph.implicit.acoustic_courant)"
            ));
        }
        let parsed: Value = value.parse().map_err(|e: toml_edit::TomlError| {
            format!(
                "--set {arg}: `{value}` is not a TOML value ({}); a string keeps its quotes: \
                 --set {key}='\"text\"'",
                e.message().replace('\n', " ").trim()
            )
        })?;
        Ok(Override {
            key: key.to_string(),
            value: value.to_string(),
            path,
            parsed,
        })
    }

    /// Parses every `--set` of a command line.
    pub fn parse_all(args: &[String]) -> Result<Vec<Override>, String> {
        args.iter().map(|a| Override::parse(a)).collect()
    }

    /// `--set KEY=VALUE`, for messages.
    pub fn arg(&self) -> String {
        format!("--set {}={}", self.key, self.value)
    }

    /// Sets the value in the document.
    fn apply(&self, doc: &mut DocumentMut) -> Result<(), String> {
        set_in_table(doc.as_table_mut(), &self.path, &self.parsed, 0).map_err(|(at, what)| {
            format!(
                "{}: `{}` {what}",
                self.arg(),
                self.path[..(at + 1).min(self.path.len())].join(".")
            )
        })
    }
}

/// `value` with the formatting (spaces, trailing comment) of the value it replaces.
fn replace_value(old: &mut Value, value: &Value) {
    let mut v = value.clone();
    *v.decor_mut() = old.decor().clone();
    *old = v;
}

/// Sets `path` (relative to `table`, whose key is `path[..]` from part `depth` of the whole
/// key) to `value`; on failure, the index of the part at fault and what is wrong.
fn set_in_table(
    table: &mut dyn TableLike,
    path: &[String],
    value: &Value,
    depth: usize,
) -> Result<(), (usize, String)> {
    let Some((part, rest)) = path.split_first() else {
        return Err((depth, "is empty".into()));
    };
    if rest.is_empty() {
        match table.get_mut(part) {
            Some(Item::Value(old)) => replace_value(old, value),
            Some(Item::None) | None => {
                table.insert(part, Item::Value(value.clone()));
            }
            Some(_) => {
                return Err((
                    depth,
                    "is a table: set its keys one by one (KEY.SUBKEY=VALUE)".into(),
                ))
            }
        }
        return Ok(());
    }
    if table.get(part).is_none() {
        let mut t = toml_edit::Table::new();
        t.set_implicit(true);
        table.insert(part, Item::Table(t));
    }
    let Some(child) = table.get_mut(part) else {
        return Err((depth, "cannot be created".into()));
    };
    set_in_item(child, rest, value, depth + 1)
}

/// Sets `path` inside `item` (a table, an inline table, an array of tables or an array).
fn set_in_item(
    item: &mut Item,
    path: &[String],
    value: &Value,
    depth: usize,
) -> Result<(), (usize, String)> {
    let Some((part, rest)) = path.split_first() else {
        return Err((depth, "is empty".into()));
    };
    let index = |n: usize| {
        part.parse::<usize>().ok().filter(|&i| i < n).ok_or((
            depth.saturating_sub(1),
            format!("is an array of {n}: the next part must be an index from 0 to {n} - 1, not `{part}`"),
        ))
    };
    match item {
        Item::ArrayOfTables(a) => {
            let i = index(a.len())?;
            let Some(t) = a.get_mut(i) else {
                return Err((depth, "is out of range".into()));
            };
            if rest.is_empty() {
                return Err((depth, "is a table: set its keys one by one".into()));
            }
            set_in_table(t, rest, value, depth + 1)
        }
        Item::Value(Value::Array(a)) => {
            let i = index(a.len())?;
            let Some(v) = a.get_mut(i) else {
                return Err((depth, "is out of range".into()));
            };
            match (rest.is_empty(), v) {
                (true, v) => {
                    replace_value(v, value);
                    Ok(())
                }
                (false, Value::InlineTable(t)) => set_in_table(t, rest, value, depth + 1),
                (false, v) => Err((depth, format!("is a {}, not a table", v.type_name()))),
            }
        }
        other => {
            let kind = other.type_name();
            match other.as_table_like_mut() {
                Some(t) => set_in_table(t, path, value, depth),
                None => Err((depth.saturating_sub(1), format!("is a {kind}, not a table"))),
            }
        }
    }
}

/// For each line of `new`, the line of `old` it is (1-based), by the longest common
/// subsequence of the two texts' lines; `None` for a line an edit wrote.
fn line_map(old: &str, new: &str) -> Vec<Option<usize>> {
    let a: Vec<&str> = old.lines().collect();
    let b: Vec<&str> = new.lines().collect();
    let (n, m) = (a.len(), b.len());
    let mut l = vec![vec![0u32; m + 1]; n + 1];
    for i in (0..n).rev() {
        for j in (0..m).rev() {
            l[i][j] = if a[i] == b[j] {
                l[i + 1][j + 1] + 1
            } else {
                l[i + 1][j].max(l[i][j + 1])
            };
        }
    }
    let mut map = vec![None; m];
    let (mut i, mut j) = (0, 0);
    while i < n && j < m {
        if a[i] == b[j] {
            map[j] = Some(i + 1);
            i += 1;
            j += 1;
        } else if l[i + 1][j] >= l[i][j + 1] {
            i += 1;
        } else {
            j += 1;
        }
    }
    map
}

/// A problem of the edited text as one of the file: "line N, column C: ..." on a line of the
/// file gets the file's line number; on a line an override wrote, the `--set` is named.
fn remap_problem(p: &str, map: &[Option<usize>], edited: &str, overrides: &[Override]) -> String {
    let Some(rest) = p.strip_prefix("line ") else {
        return p.to_string();
    };
    let Some((num, tail)) = rest.split_once(", column ") else {
        return p.to_string();
    };
    let Ok(n) = num.parse::<usize>() else {
        return p.to_string();
    };
    match map.get(n.wrapping_sub(1)) {
        Some(Some(orig)) => format!("line {orig}, column {tail}"),
        _ => {
            let msg = tail.split_once(": ").map_or(tail, |(_, m)| m);
            let line = edited.lines().nth(n.wrapping_sub(1)).unwrap_or("");
            let leaf = |o: &Override| o.path.last().cloned().unwrap_or_default();
            let by = overrides
                .iter()
                .rev()
                .find(|o| {
                    let l = line.trim_start();
                    l.starts_with(&leaf(o))
                        && l[leaf(o).len()..].trim_start().starts_with(['=', '.'])
                })
                .or(overrides.last());
            match by {
                Some(o) => format!("{}: {msg}", o.arg()),
                None => p.to_string(),
            }
        }
    }
}

thread_local! {
    /// Overrides applied by every [`CaseFile::from_toml`] on this thread inside
    /// [`with_overrides`].
    static SCOPED: RefCell<Vec<Override>> = const { RefCell::new(Vec::new()) };
}

/// Runs `f` with `overrides` applied by every [`CaseFile::from_toml`] on this thread (after
/// the overrides it is given): how `rheosph lflow --set` reaches the nine embedded cases,
/// which the study parses on the calling thread before it starts its runs. The previous
/// scope is restored afterwards.
pub fn with_overrides<R>(overrides: &[Override], f: impl FnOnce() -> R) -> R {
    let old = SCOPED.with(|s| s.replace(overrides.to_vec()));
    struct Restore(Option<Vec<Override>>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let old = self.0.take().unwrap_or_default();
            SCOPED.with(|s| *s.borrow_mut() = old);
        }
    }
    let _restore = Restore(Some(old));
    f()
}

/// The text with the overrides applied (an `Err` names the `--set` that cannot be applied).
/// `Ok(None)`: the text is not valid TOML, so the parser's own message is the one to give.
pub fn apply_overrides(text: &str, overrides: &[Override]) -> Result<Option<String>, String> {
    let Ok(mut doc) = text.parse::<DocumentMut>() else {
        return Ok(None);
    };
    for o in overrides {
        o.apply(&mut doc)?;
    }
    Ok(Some(doc.to_string()))
}

impl CaseFile {
    /// Parses case-file text (`file` is used in messages), with the overrides of an enclosing
    /// [`with_overrides`] if any.
    pub fn from_toml(text: &str, file: &Path) -> Result<CaseFile, CaseError> {
        Self::from_toml_in(&Registry::shipped(), text, file)
    }

    /// [`CaseFile::from_toml`] with the studies of `registry`.
    pub fn from_toml_in(
        registry: &Registry,
        text: &str,
        file: &Path,
    ) -> Result<CaseFile, CaseError> {
        let scoped = SCOPED.with(|s| s.borrow().clone());
        if scoped.is_empty() {
            Self::parse_text(registry, text, file)
        } else {
            Self::overridden(registry, text, file, &scoped)
        }
    }

    /// Parses case-file text with `--set` overrides applied first (see the module docs); then
    /// those of an enclosing [`with_overrides`].
    pub fn from_toml_with_overrides(
        text: &str,
        file: &Path,
        overrides: &[Override],
    ) -> Result<CaseFile, CaseError> {
        let registry = Registry::shipped();
        let mut all = overrides.to_vec();
        all.extend(SCOPED.with(|s| s.borrow().clone()));
        if all.is_empty() {
            Self::parse_text(&registry, text, file)
        } else {
            Self::overridden(&registry, text, file, &all)
        }
    }

    fn overridden(
        registry: &Registry,
        text: &str,
        file: &Path,
        overrides: &[Override],
    ) -> Result<CaseFile, CaseError> {
        let edited = match apply_overrides(text, overrides) {
            Ok(Some(t)) => t,
            // A syntax error of the file itself: the parser's message, with its line.
            Ok(None) => return Self::parse_text(registry, text, file),
            Err(e) => {
                return Err(CaseError {
                    file: file.to_path_buf(),
                    problems: vec![e],
                })
            }
        };
        Self::parse_text(registry, &edited, file).map_err(|mut e| {
            let map = line_map(text, &edited);
            for p in e.problems.iter_mut() {
                *p = remap_problem(p, &map, &edited, overrides);
            }
            e
        })
    }

    /// The engine's keys and each study's section, every problem of all of them in one list.
    fn parse_text(registry: &Registry, text: &str, file: &Path) -> Result<CaseFile, CaseError> {
        let (engine, _) = split_by(text, |k| registry.is_section(k));
        let mut problems = Vec::new();
        let case = Case::from_toml(&engine, file).map_err(|e| problems.extend(e.problems));
        let mut sections = Vec::new();
        for study in registry.studies() {
            let (_, own) = split_by(text, |k| k == study.section());
            match study.read(&own, file) {
                Ok(Some(s)) => sections.push(s),
                Ok(None) => {}
                Err(e) => problems.extend(e.problems),
            }
        }
        match case {
            Ok(case) if problems.is_empty() => Ok(CaseFile {
                case,
                studies: StudySections(sections),
            }),
            _ => Err(CaseError {
                file: file.to_path_buf(),
                problems,
            }),
        }
    }

    /// Reads and parses a case file; the name defaults to the file stem.
    pub fn load(path: &Path) -> Result<CaseFile, CaseError> {
        Self::load_with_overrides(path, &[])
    }

    /// Reads a case file and parses it with `--set` overrides
    /// ([`CaseFile::from_toml_with_overrides`]); the name defaults to the file stem.
    pub fn load_with_overrides(path: &Path, overrides: &[Override]) -> Result<CaseFile, CaseError> {
        let text = std::fs::read_to_string(path).map_err(|e| CaseError {
            file: path.to_path_buf(),
            problems: vec![format!("cannot read the case file: {e}")],
        })?;
        let mut cf = Self::from_toml_with_overrides(&text, path, overrides)?;
        if cf.case.name.is_none() {
            cf.case.name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        }
        Ok(cf)
    }

    /// The case as given, as JSON: the engine's keys in their order, with the study sections
    /// the case gives (and `null` for a study that is always shown,
    /// [`crate::study::Study::NULL_WHEN_ABSENT`]) in the registry's order before `health`.
    pub fn as_given(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(&self.case).unwrap_or_default();
        if let Some(map) = v.as_object_mut() {
            let mut at = map.keys().position(|k| k == "health").unwrap_or(map.len());
            for study in Registry::shipped().studies() {
                let given = self.studies.named(study.section()).map(|s| s.to_json());
                if let Some(json) =
                    given.or_else(|| study.null_when_absent().then_some(serde_json::Value::Null))
                {
                    map.shift_insert(at, study.section().to_string(), json);
                    at += 1;
                }
            }
            // A study of another registry (a test's) goes after the shipped ones.
            for s in &self.studies.0 {
                if !Registry::shipped().is_section(s.section()) {
                    map.shift_insert(at, s.section().to_string(), s.to_json());
                    at += 1;
                }
            }
        }
        v
    }

    /// The case file back from its [`CaseFile::as_given`] JSON (a checkpoint's stored case).
    pub fn from_as_given(json: &str) -> Result<CaseFile, String> {
        let v: serde_json::Value = serde_json::from_str(json).map_err(|e| e.to_string())?;
        Self::from_as_given_value(&Registry::shipped(), v)
    }

    /// [`CaseFile::from_as_given`] of the JSON value, with the studies of `registry` (a
    /// summary's `case`).
    pub fn from_as_given_value(
        registry: &Registry,
        mut v: serde_json::Value,
    ) -> Result<CaseFile, String> {
        let mut sections = Vec::new();
        for study in registry.studies() {
            let json = v
                .as_object_mut()
                .and_then(|m| m.shift_remove(study.section()))
                .unwrap_or_default();
            sections.extend(study.from_json(json)?);
        }
        let case: Case = serde_json::from_value(v).map_err(|e| e.to_string())?;
        Ok(CaseFile {
            case,
            studies: StudySections(sections),
        })
    }

    /// What the engine runs: the study's geometry expanded into the case, its flow
    /// measurement, stop rule (in words) and columns. Problems of the study sections are
    /// reported together (and, for a study whose geometry expands whatever its keys, with the
    /// engine's problems of the expanded case).
    pub fn run_input(&self, file: &Path) -> Result<RunInput, CaseError> {
        let sections = &self.studies.0;
        let Some(study) = self.studies.running() else {
            let mut input = RunInput::plain(&self.case, file);
            input.as_given = self.as_given();
            return Ok(input);
        };
        let mut problems: Vec<String> = sections
            .iter()
            .flat_map(|s| s.check(&self.case))
            .map(|e| problem_line(&e))
            .collect();
        if sections.len() > 1 {
            let names: Vec<String> = sections
                .iter()
                .map(|s| format!("[{}]", s.section()))
                .collect();
            problems.push(format!(
                "{}: a case is one study; give one of the {}",
                names.join(" and "),
                if names.len() == 2 { "two" } else { "them" }
            ));
        }
        if !problems.is_empty() {
            if study.engine_problems_too() && sections.len() == 1 {
                // The engine's problems of the expanded case come after them, as one list.
                let case = study.expand(&self.case);
                let engine = match dimension_of(&case, file) {
                    Ok(2) => Setup::<2>::new(&case, file).err(),
                    Ok(_) => Setup::<3>::new(&case, file).err(),
                    Err(e) => Some(e),
                };
                problems.extend(engine.map(|e| e.problems).unwrap_or_default());
            }
            return Err(CaseError {
                file: file.to_path_buf(),
                problems,
            });
        }
        let mut input = RunInput::plain(&study.expand(&self.case), file);
        input.as_given = self.as_given();
        input.flow = study.flow(&self.case);
        input.stop_rule = study.stop_rule_words(&self.case);
        input.columns = study.columns(&self.case);
        Ok(input)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lflow::geometry::LflowConfig;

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

    const LFLOW: &str = include_str!("../../../cases/lflow/series1_vgm.toml");

    fn set(args: &[&str]) -> Vec<Override> {
        args.iter()
            .map(|a| Override::parse(a).unwrap_or_else(|e| panic!("{e}")))
            .collect()
    }

    fn parse_set(text: &str, args: &[&str]) -> Result<CaseFile, CaseError> {
        CaseFile::from_toml_with_overrides(text, Path::new("c.toml"), &set(args))
    }

    /// A nested key that the file has is replaced on its own line; a top-level key too; the
    /// rest of the text is untouched.
    #[test]
    fn override_replaces_a_nested_key_in_place() {
        let o = set(&[
            "sph.implicit.acoustic_courant=1.5",
            "dx_m = 0.01",
            "lflow.stop_when_arrested=false",
        ]);
        let edited = apply_overrides(LFLOW, &o).expect("applies").expect("toml");
        assert_eq!(edited.lines().count(), LFLOW.lines().count(), "{edited}");
        assert!(
            edited.contains("acoustic_courant = 1.5     # 0.6 %"),
            "{edited}"
        );
        let cf = CaseFile::from_toml_with_overrides(LFLOW, Path::new("c.toml"), &o).expect("ok");
        assert_eq!(cf.case.sph.implicit.acoustic_courant, 1.5);
        assert_eq!(cf.case.dx_m, 0.01);
        assert_eq!(
            cf.studies
                .get::<LflowConfig>()
                .map(|l| l.stop_when_arrested),
            Some(false)
        );
        // Without overrides: the file as it is.
        let plain = parse_set(LFLOW, &[]).expect("ok");
        assert_eq!(
            plain,
            CaseFile::from_toml(LFLOW, Path::new("c.toml")).expect("ok")
        );
        assert_eq!(plain.case.sph.implicit.acoustic_courant, 2.0);
    }

    /// A key the file leaves out goes into its existing table; a table the file lacks is
    /// added; an array of tables is indexed.
    #[test]
    fn override_adds_keys_and_tables() {
        let cf = parse_set(
            LFLOW,
            &[
                "lflow.channel_length_m=0.65",
                "sph.density_diffusion=0.1",
                "output.vtk=false",
                "material.unloading=\"regularised-plug\"",
            ],
        )
        .expect("ok");
        assert_eq!(
            cf.studies.get::<LflowConfig>().map(|l| l.channel_length_m),
            Some(0.65)
        );
        assert_eq!(cf.case.sph.density_diffusion, 0.1);
        assert!(!cf.case.output.vtk);
        let text = &TEXT_TANK.replace("bogus_key = 1\n", "");
        let cf = parse_set(text, &["walls.0.max_m=[0.3, 0.4]"]).expect("ok");
        assert_eq!(cf.case.walls[0].max_m, Some(vec![0.3, 0.4]));
        let e = parse_set(text, &["walls.3.max_m=[0.3, 0.4]"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--set walls.3.max_m") && e.contains("index"),
            "{e}"
        );
    }

    const TEXT_TANK: &str = "dimension = 2\ndx_m = 0.01\ngravity_m_s2 = [0.0, -9.81]\n\
        end_time_s = 1.0\noutput_interval_s = 0.1\n[material]\nmodel = \"newtonian\"\n\
        mu_pa_s = 0.001\ndensity_kg_m3 = 1000.0\n[[fluid]]\nmin_m = [0.0, 0.0]\n\
        max_m = [0.1, 0.1]\n[[walls]]\nkind = \"tank\"\nmin_m = [0.0, 0.0]\n\
        max_m = [0.5, 0.5]\nbogus_key = 1\n";

    /// An unknown key is refused with its name and the `--set` that wrote it; a problem of
    /// the file itself keeps the file's line number when an override added a line above it.
    #[test]
    fn override_of_an_unknown_key_is_refused_with_its_name() {
        let e = parse_set(LFLOW, &["sph.no_such_key=1"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--set sph.no_such_key=1") && e.contains("no_such_key"),
            "{e}"
        );
        assert!(!e.contains("line"), "{e}");
        let e = parse_set(LFLOW, &["lflow.fill_heigth_m=0.2"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("fill_heigth_m") && e.contains("--set"), "{e}");
        // The tank text's own unknown key is on line 17; the override adds a line before it.
        let plain = parse_set(TEXT_TANK, &[]).unwrap_err().to_string();
        assert!(
            plain.contains("line 17") && plain.contains("bogus_key"),
            "{plain}"
        );
        let e = parse_set(TEXT_TANK, &["material.h=1"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 17") && e.contains("bogus_key"), "{e}");
        assert!(e.contains("--set material.h=1"), "{e}");
    }

    /// A bad value is refused as in the file: a wrong type names the `--set`; a value out of
    /// range names the key, the value and what is allowed (checked when the case is set up).
    #[test]
    fn override_with_a_bad_value_is_refused() {
        let e = parse_set(LFLOW, &["dx_m=\"fine\""])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--set dx_m=\"fine\"") && e.contains("string"),
            "{e}"
        );
        let cf = parse_set(LFLOW, &["dx_m=-0.01"]).expect("parses");
        let input = cf.run_input(Path::new("c.toml")).expect("expands");
        let e = Setup::<2>::new(&input.case, Path::new("c.toml"))
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            e.contains("dx_m") && e.contains("-0.01") && e.contains("> 0"),
            "{e}"
        );
        let cf = parse_set(LFLOW, &["lflow.channel_length_m=-1"]).expect("parses");
        let e = cf.run_input(Path::new("c.toml")).unwrap_err().to_string();
        assert!(
            e.contains("lflow.channel_length_m") && e.contains("-1"),
            "{e}"
        );
        // Not KEY=VALUE, not a key path, not a TOML value, a table set to a value.
        for (arg, says) in [
            ("dx_m", "KEY=VALUE"),
            ("sph..alpha=1", "dotted key path"),
            ("material.unloading=regularised-plug", "quotes"),
            ("dx_m=", "not a TOML value"),
        ] {
            let e = Override::parse(arg).unwrap_err();
            assert!(e.contains(arg) && e.contains(says), "{e}");
        }
        let e = parse_set(LFLOW, &["material=1"]).unwrap_err().to_string();
        assert!(e.contains("--set material=1") && e.contains("table"), "{e}");
        let e = parse_set(LFLOW, &["dx_m.x=1"]).unwrap_err().to_string();
        assert!(e.contains("`dx_m`") && e.contains("not a table"), "{e}");
    }

    /// `with_overrides` reaches the nine embedded L-flow cases, and ends with its scope.
    #[test]
    fn scoped_overrides_reach_the_nine_lflow_cases() {
        let opts = crate::lflow::report::LflowOptions {
            out_dir: "unused".into(),
            dx_m: None,
            end_time_s: None,
            jobs: 1,
            threads_per_job: 1,
            only: Vec::new(),
        };
        let o = set(&["lflow.channel_length_m=0.65", "sph.density_diffusion=0.2"]);
        let list = with_overrides(&o, || crate::lflow::report::cases(&opts)).expect("cases");
        assert_eq!(list.len(), 9);
        for (name, cf) in &list {
            assert_eq!(
                cf.studies.get::<LflowConfig>().map(|l| l.channel_length_m),
                Some(0.65),
                "{name}"
            );
            assert_eq!(cf.case.sph.density_diffusion, 0.2, "{name}");
        }
        // The shipped cases' own 0.1 once the scope has ended.
        let after = crate::lflow::report::cases(&opts).expect("cases");
        assert!(after
            .iter()
            .all(|(_, cf)| cf.case.sph.density_diffusion == 0.1));
        let bad = set(&["lflow.no_such=1"]);
        let e = with_overrides(&bad, || crate::lflow::report::cases(&opts)).unwrap_err();
        assert!(e.contains("--set lflow.no_such=1"), "{e}");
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
