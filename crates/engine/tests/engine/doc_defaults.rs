//! The defaults written in `docs/case-format.md` are the defaults in the code.
//!
//! For the key tables of the top level, `[sph]`, `[sph.implicit]`, `[sph.repulsive]`,
//! `[output]` and `[health]`, every row whose "default" cell is a literal (a number, `true` /
//! `false`, a quoted string, or `none` for a key left unset) is compared with the value the
//! code gives that key in a minimal case, serialised to JSON. Two minimal cases: one without
//! the tables (the structs' `Default` impls) and one with each table present and empty (serde's
//! per-field defaults), since the two are written separately in `case.rs`. A default written as
//! a formula (`10 max(U, sqrt(2 g H))`, `ceil(2h/dx)`) or as `required` is not compared.
//! Source: `docs/case-format.md`; tolerance: numbers equal to 1e-12 relative, the rest exact.
//! Every documented key of these tables must exist in the code, and every key the code
//! serialises in `[sph]`, `[sph.implicit]`, `[sph.repulsive]`, `[output]` and `[health]` must be
//! documented.

use crate::doc_table::{compare, documented, table_of, Documented};
use rheosph_engine::case::Case;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The minimal case: what every case file must give, and nothing else.
const MINIMAL: &str = r#"
dimension = 2
dx_m = 0.01
gravity_m_s2 = [0.0, -9.81]
end_time_s = 0.1
output_interval_s = 0.05

[material]
model = "newtonian"
mu_pa_s = 1.0e-3
density_kg_m3 = 1000.0

[[fluid]]
min_m = [0.0, 0.0]
max_m = [0.1, 0.1]

[[walls]]
kind = "tank"
min_m = [0.0, 0.0]
max_m = [0.3, 0.2]
open = ["+y"]
"#;

/// The same with every table of the check present and empty.
fn with_empty_tables() -> String {
    format!("{MINIMAL}\n[sph]\n\n[sph.implicit]\n\n[sph.repulsive]\n\n[output]\n\n[health]\n")
}

/// The tables checked: the heading of their section in case-format.md and their path in the
/// serialised case.
const SECTIONS: [(&str, &[&str]); 6] = [
    ("Top level", &[]),
    ("[sph]", &["sph"]),
    ("[sph.implicit]", &["sph", "implicit"]),
    ("[sph.repulsive]", &["sph", "repulsive"]),
    ("[output]", &["output"]),
    ("[health]", &["health"]),
];

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn case_json(text: &str) -> Value {
    let case = Case::from_toml(text, Path::new("doc_defaults.toml"))
        .unwrap_or_else(|e| panic!("the minimal case does not load: {e:?}"));
    serde_json::to_value(&case).expect("the case serialises")
}

fn at<'a>(v: &'a Value, path: &[&str]) -> &'a Value {
    path.iter().fold(v, |v, k| {
        v.get(k).unwrap_or_else(|| panic!("no `{k}` in {path:?}"))
    })
}

/// Checks one serialised case against the documented tables; returns the number of keys
/// compared and the problems found.
fn check(doc: &str, code: &Value, label: &str) -> (usize, Vec<String>) {
    let mut compared = 0;
    let mut problems = Vec::new();
    for (section, path) in SECTIONS {
        let table = at(code, path);
        let rows = table_of(doc, section);
        for (key, cell) in &rows {
            let Some(value) = table.get(key) else {
                // A key the code does not serialise when unset (skipped when empty).
                if !matches!(
                    documented(cell),
                    Documented::NotALiteral | Documented::Unset
                ) {
                    problems.push(format!(
                        "{label}: `{section}` `{key}` is documented with default {cell} but the code has no such key"
                    ));
                }
                continue;
            };
            let d = documented(cell);
            if d == Documented::NotALiteral {
                continue;
            }
            compared += 1;
            if let Err(e) = compare(&d, value) {
                problems.push(format!("{label}: `{section}` `{key}`: {e}"));
            }
        }
        if !path.is_empty() {
            let obj = table.as_object().expect("a table");
            for (key, value) in obj {
                if value.is_object() {
                    continue; // a sub-table, checked as its own section
                }
                if !rows.iter().any(|(k, _)| k == key) {
                    problems.push(format!(
                        "{label}: `{section}` `{key}` (default {value}) is not in docs/case-format.md"
                    ));
                }
            }
        }
    }
    (compared, problems)
}

#[test]
fn documented_defaults_are_the_code_defaults() {
    let path = workspace_root().join("docs/case-format.md");
    let doc = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let mut problems = Vec::new();
    for (label, text) in [
        ("tables left out", MINIMAL.to_string()),
        ("tables empty", with_empty_tables()),
    ] {
        let (compared, p) = check(&doc, &case_json(&text), label);
        assert!(
            compared >= 30,
            "{label}: only {compared} documented defaults compared"
        );
        problems.extend(p);
    }
    assert!(
        problems.is_empty(),
        "docs/case-format.md and the code disagree:\n{}",
        problems.join("\n")
    );
}
