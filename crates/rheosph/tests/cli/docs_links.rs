//! Every link and every repository path in `README.md` and `docs/*.md` leads somewhere.
//!
//! Two kinds of reference are checked, outside fenced code blocks:
//! - markdown links `[text](target)` with a relative target: the file or folder must exist
//!   (relative to the document), and an `#anchor` into a Markdown file must be one of its
//!   headings (GitHub's anchors: lower case, punctuation dropped, spaces as `-`) or an
//!   explicit `<a id="...">`;
//! - backticked tokens that look like repository paths: a `/` in them and either a known file
//!   extension or a first component that is a top-level folder (`crates/`, `cases/`, `docs/`,
//!   `scripts/`). They must exist relative to the repository root, the document, or a crate
//!   (`crates/*/` or `crates/*/src/`: the tables of docs/architecture.md name files inside a
//!   crate's `src/`). A token with `*`, `<`, `{`, a space or a placeholder (`DIR`, `OUT`, `NAME`,
//!   `CASE`, `NNN`) is a pattern, and `out/...` an output: both are skipped. A Rust path suffix
//!   (`file.rs::test_name`) is cut off before the check.
//!
//! `docs/archive/` is history and not checked.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

const EXTENSIONS: [&str; 12] = [
    ".rs", ".md", ".toml", ".py", ".sh", ".stl", ".json", ".csv", ".png", ".txt", ".ttf", ".lock",
];
const TOP_LEVEL: [&str; 4] = ["crates", "cases", "docs", "scripts"];
const PATTERN_MARKS: [&str; 9] = ["*", "<", "{", " ", "DIR", "OUT", "NAME", "CASE", "NNN"];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("workspace root")
}

/// README.md and docs/*.md (not the archive).
fn documents() -> Vec<PathBuf> {
    let root = root();
    let mut docs = vec![root.join("README.md")];
    let mut in_docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .expect("docs/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    in_docs.sort();
    docs.extend(in_docs);
    docs
}

/// The text with fenced code blocks blanked out (line count kept for the messages).
fn prose(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        } else if !fenced {
            out.push_str(line);
        }
        out.push('\n');
    }
    out
}

fn line_of(text: &str, byte: usize) -> usize {
    text[..byte].matches('\n').count() + 1
}

/// GitHub's anchor of a heading.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == '-' || *c == '_' || *c == ' ')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a Markdown file: its headings' (a repeated heading gets `-1`, `-2`, ...) and
/// the explicit `<a id="...">` / `<a name="...">` ones.
fn anchors(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let mut seen: HashMap<String, usize> = HashMap::new();
    let mut out = Vec::new();
    for line in prose(&text).lines() {
        for mark in ["<a id=\"", "<a name=\""] {
            let mut rest = line;
            while let Some(i) = rest.find(mark) {
                rest = &rest[i + mark.len()..];
                if let Some(j) = rest.find('"') {
                    out.push(rest[..j].to_string());
                    rest = &rest[j..];
                }
            }
        }
        let t = line.trim_start();
        if t.starts_with('#') {
            let s = slug(t.trim_start_matches('#'));
            let n = seen.entry(s.clone()).or_insert(0);
            out.push(if *n == 0 {
                s.clone()
            } else {
                format!("{s}-{n}")
            });
            *n += 1;
        }
    }
    out
}

/// The targets of the markdown links `[..](target)`, with their byte offsets.
fn links(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(i) = text[from..].find("](") {
        let start = from + i + 2;
        let end = text[start..]
            .find(|c: char| c == ')' || c.is_whitespace())
            .map_or(text.len(), |j| start + j);
        out.push((start, text[start..end].to_string()));
        from = end;
    }
    out
}

/// The inline code spans `` `...` ``, with their byte offsets.
fn code_spans(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut parts = text.split('`');
    let mut offset = 0;
    if let Some(first) = parts.next() {
        offset += first.len() + 1;
    }
    let mut inside = true;
    for part in parts {
        if inside && !part.is_empty() {
            out.push((offset, part.to_string()));
        }
        inside = !inside;
        offset += part.len() + 1;
    }
    out
}

/// Whether a backticked token names a repository path that must exist.
fn looks_like_a_path(token: &str) -> bool {
    if !token.contains('/') || token.starts_with("out/") || token.contains("://") {
        return false;
    }
    if token.chars().any(char::is_whitespace) || PATTERN_MARKS.iter().any(|m| token.contains(m)) {
        return false;
    }
    let first = token.split('/').next().unwrap_or("");
    EXTENSIONS.iter().any(|e| token.ends_with(e)) || TOP_LEVEL.contains(&first)
}

/// Where a repository path may be relative to: the root, the document, a crate, its `src/`.
fn bases(root: &Path, doc_dir: &Path) -> Vec<PathBuf> {
    let mut b = vec![root.to_path_buf(), doc_dir.to_path_buf()];
    if let Ok(crates) = std::fs::read_dir(root.join("crates")) {
        let mut c: Vec<PathBuf> = crates.map(|e| e.expect("entry").path()).collect();
        c.sort();
        for krate in c {
            b.push(krate.join("src"));
            b.push(krate);
        }
    }
    b
}

fn problems_of(doc: &Path) -> Vec<String> {
    let root = root();
    let name = doc.strip_prefix(&root).unwrap_or(doc).display().to_string();
    let raw = std::fs::read_to_string(doc).unwrap_or_else(|e| panic!("{doc:?}: {e}"));
    let text = prose(&raw);
    let dir = doc.parent().expect("a folder");
    let mut problems = Vec::new();
    for (at, target) in links(&text) {
        if target.is_empty()
            || target.starts_with("http://")
            || target.starts_with("https://")
            || target.starts_with("mailto:")
        {
            continue;
        }
        let (file, anchor) = match target.split_once('#') {
            Some((f, a)) => (f, Some(a)),
            None => (target.as_str(), None),
        };
        let path = if file.is_empty() {
            doc.to_path_buf()
        } else {
            dir.join(file)
        };
        if !path.exists() {
            problems.push(format!(
                "{name}:{}: link to `{target}`: no such file",
                line_of(&text, at)
            ));
            continue;
        }
        if let Some(a) = anchor {
            if path.extension().is_some_and(|e| e == "md") && !anchors(&path).iter().any(|h| h == a)
            {
                problems.push(format!(
                    "{name}:{}: link to `{target}`: no heading with the anchor `#{a}`",
                    line_of(&text, at)
                ));
            }
        }
    }
    let bases = bases(&root, dir);
    for (at, token) in code_spans(&text) {
        if !looks_like_a_path(&token) {
            continue;
        }
        let path = token.split("::").next().unwrap_or(&token);
        if !bases.iter().any(|b| b.join(path).exists()) {
            problems.push(format!(
                "{name}:{}: `{token}` names a path that does not exist",
                line_of(&text, at)
            ));
        }
    }
    problems
}

#[test]
fn every_doc_link_and_path_exists() {
    let docs = documents();
    assert!(docs.len() >= 5, "README.md and docs/*.md: {docs:?}");
    let problems: Vec<String> = docs.iter().flat_map(|d| problems_of(d)).collect();
    assert!(
        problems.is_empty(),
        "{} broken references:\n{}",
        problems.len(),
        problems.join("\n")
    );
}

#[test]
fn the_checker_finds_links_paths_and_anchors() {
    let text = "see [a](docs/x.md#b-c) and `crates/engine/src/case.rs::tests` or `DIR/runs/`\n";
    assert_eq!(links(text), vec![(8, "docs/x.md#b-c".to_string())]);
    let spans: Vec<String> = code_spans(text).into_iter().map(|s| s.1).collect();
    assert_eq!(spans, ["crates/engine/src/case.rs::tests", "DIR/runs/"]);
    assert!(looks_like_a_path("crates/engine/src/case.rs::tests"));
    assert!(looks_like_a_path("lflow/report/mod.rs"));
    assert!(!looks_like_a_path("DIR/runs/"));
    assert!(!looks_like_a_path("out/series1_vgm/"));
    assert!(!looks_like_a_path("m/s"));
    assert_eq!(
        slug("Overriding keys on the command line: `--set KEY=VALUE`"),
        "overriding-keys-on-the-command-line---set-keyvalue"
    );
    assert_eq!(prose("a\n```\n`x/y.rs`\n```\nb\n"), "a\n\n\n\nb\n");
}
