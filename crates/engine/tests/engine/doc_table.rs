//! The key tables of `docs/case-format.md` read as data: the rows (key, default cell) of a
//! section's table, the literal a default cell states, and its comparison with the value the
//! code serialises. Shared by the engine's `doc_defaults` test and the studies' test of the
//! `[lflow]` and `[flow_table]` defaults (included there with `#[path]`).
#![allow(dead_code)]

use serde_json::Value;

/// A documented default, as written in the table's "default" cell.
#[derive(Debug, PartialEq)]
pub enum Documented {
    Number(f64),
    Bool(bool),
    Text(String),
    /// `none`: the key is left unset.
    Unset,
    /// A formula, `required` or a phrase: not compared.
    NotALiteral,
}

/// The heading text without `#`, spaces and backticks.
pub fn heading(line: &str) -> Option<String> {
    let t = line.trim_start();
    if !t.starts_with('#') {
        return None;
    }
    Some(t.trim_start_matches('#').trim().replace('`', ""))
}

/// The cells of a table row (`| a | b |`), trimmed; `None` for a line that is not a row.
pub fn cells(line: &str) -> Option<Vec<String>> {
    let t = line.trim();
    if !t.starts_with('|') {
        return None;
    }
    let inner = t.trim_start_matches('|').trim_end_matches('|');
    Some(inner.split('|').map(|c| c.trim().to_string()).collect())
}

/// The rows (key, default cell) of the first table after the heading `name`.
pub fn table_of(doc: &str, name: &str) -> Vec<(String, String)> {
    let mut lines = doc
        .lines()
        .skip_while(|l| heading(l).as_deref() != Some(name));
    assert!(
        lines.next().is_some(),
        "docs/case-format.md has no section `{name}`"
    );
    let mut rows = Vec::new();
    let mut default_col = None;
    for line in lines {
        if heading(line).is_some() {
            break;
        }
        let Some(c) = cells(line) else {
            if default_col.is_some() && !rows.is_empty() {
                break; // the end of the first table
            }
            continue;
        };
        match default_col {
            None => {
                default_col = Some(
                    c.iter()
                        .position(|h| h == "default")
                        .unwrap_or_else(|| panic!("`{name}`: no default column in {line}")),
                );
            }
            Some(col) => {
                if c[0].starts_with("---") || c[0].starts_with(":-") {
                    continue;
                }
                for key in c[0].split(',') {
                    let key = key.trim().trim_matches('`').to_string();
                    rows.push((key, c[col].clone()));
                }
            }
        }
    }
    assert!(!rows.is_empty(), "`{name}`: no table rows");
    rows
}

/// The literal a default cell states: backticks dropped, a trailing remark in brackets
/// (`0 (off)`, `0.5 (...)`) dropped, and then a single token.
pub fn documented(cell: &str) -> Documented {
    let mut s = cell.replace('`', "");
    if let Some(i) = s.find(" (") {
        if s.trim_end().ends_with(')') {
            s.truncate(i);
        }
    }
    let s = s.trim();
    if s.contains(' ') || s.is_empty() {
        return Documented::NotALiteral;
    }
    if s == "true" || s == "false" {
        return Documented::Bool(s == "true");
    }
    if s == "none" {
        return Documented::Unset;
    }
    if s.len() >= 2 && s.starts_with('"') && s.ends_with('"') {
        return Documented::Text(s[1..s.len() - 1].to_string());
    }
    match s.parse::<f64>() {
        Ok(x) => Documented::Number(x),
        Err(_) => Documented::NotALiteral,
    }
}

/// Whether the code's value is the documented one; the mismatch, described, if not.
pub fn compare(doc: &Documented, code: &Value) -> Result<(), String> {
    let ok = match (doc, code) {
        (Documented::Number(d), Value::Number(n)) => {
            let c = n.as_f64().expect("a JSON number");
            (c - d).abs() <= 1e-12 * d.abs().max(1e-300)
        }
        (Documented::Bool(d), Value::Bool(c)) => d == c,
        (Documented::Text(d), Value::String(c)) => d == c,
        (Documented::Unset, Value::Null) => true,
        _ => false,
    };
    if ok {
        Ok(())
    } else {
        Err(format!("documented {doc:?}, the code gives {code}"))
    }
}

#[test]
fn a_default_cell_reads_as_its_literal() {
    assert_eq!(documented("0.02"), Documented::Number(0.02));
    assert_eq!(documented("0 (off)"), Documented::Number(0.0));
    assert_eq!(documented("1e-6"), Documented::Number(1e-6));
    assert_eq!(documented("true"), Documented::Bool(true));
    assert_eq!(
        documented("`\"laplacian-transpose\"`"),
        Documented::Text("laplacian-transpose".into())
    );
    assert_eq!(documented("none"), Documented::Unset);
    assert_eq!(
        documented("`10 max(U, sqrt(2 g H))`"),
        Documented::NotALiteral
    );
    assert_eq!(
        documented("`ceil(2h/dx)` (3 at h/dx = 1.3)"),
        Documented::NotALiteral
    );
    assert_eq!(documented("required"), Documented::NotALiteral);
}
