//! The defaults `docs/case-format.md` writes for the study tables `[lflow]` and
//! `[flow_table]` are the code's: every row whose default cell is a literal (a number, `true` /
//! `false`, a quoted string, `none`) equals the value an empty table gives that key, serialised
//! to JSON, and every key the code serialises is documented. A default written as a formula
//! (`3 dx`, `dx/2`, "the lift's end", "as `wall_condition`") is not compared. Source:
//! docs/case-format.md; tolerance: numbers equal to 1e-12 relative, the rest exact (as the
//! engine's `doc_defaults` test, whose table reader this shares).

use crate::doc_table::{compare, documented, table_of, Documented};
use rheosph_studies::flow_table::geometry::FlowTableConfig;
use rheosph_studies::lflow::geometry::LflowConfig;
use serde_json::Value;
use std::path::Path;

/// One study table: its documented rows against the JSON of its config read from `[]`.
fn check(doc: &str, heading: &str, code: &Value) -> (usize, Vec<String>) {
    let rows = table_of(doc, heading);
    let mut compared = 0;
    let mut problems = Vec::new();
    let obj = code.as_object().expect("a table");
    for (key, cell) in &rows {
        let d = documented(cell);
        let Some(value) = obj.get(key) else {
            if !matches!(d, Documented::NotALiteral | Documented::Unset) {
                problems.push(format!(
                    "`{heading}` `{key}`: documented {cell}, not in the code"
                ));
            }
            continue;
        };
        if d == Documented::NotALiteral {
            continue;
        }
        compared += 1;
        if let Err(e) = compare(&d, value) {
            problems.push(format!("`{heading}` `{key}`: {e}"));
        }
    }
    for (key, value) in obj {
        if !rows.iter().any(|(k, _)| k == key) {
            problems.push(format!(
                "`{heading}` `{key}` (default {value}) is not in docs/case-format.md"
            ));
        }
    }
    (compared, problems)
}

#[test]
fn documented_study_defaults_are_the_code_defaults() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/case-format.md");
    let doc = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let lflow: LflowConfig = toml::from_str("").expect("an empty [lflow] reads");
    let table: FlowTableConfig = toml::from_str("").expect("an empty [flow_table] reads");
    let mut problems = Vec::new();
    for (heading, code, at_least) in [
        (
            "[lflow]: the L-flow test (Cao & Li 2017, Section 3.1, Fig. 3)",
            serde_json::to_value(&lflow).expect("serialises"),
            10,
        ),
        (
            "[flow_table]: the mortar flow-table test (JIS R 5201 / EN 1015-3; Cao & Li 2017, Table 1)",
            serde_json::to_value(&table).expect("serialises"),
            15,
        ),
    ] {
        let (compared, p) = check(&doc, heading, &code);
        assert!(
            compared >= at_least,
            "`{heading}`: only {compared} documented defaults compared"
        );
        problems.extend(p);
    }
    assert!(
        problems.is_empty(),
        "docs/case-format.md and the code disagree:\n{}",
        problems.join("\n")
    );
}
