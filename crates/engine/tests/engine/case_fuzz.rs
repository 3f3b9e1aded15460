//! Property test of case loading and validation (issue 6): random text and mutated copies of
//! the shipped cases (lines deleted, duplicated or truncated, values replaced by random
//! numbers, negatives, NaN, infinities, huge numbers, strings, arrays, booleans) go through
//! `Case::from_toml` and `Setup::new`. They must never panic: only `Ok` or a `CaseError`
//! with at least one problem, each naming the file.
//!
//! Bounded for the default suite: 2 x 200 random texts and 600 mutations (under a second
//! in release). `Setup::new` fills the particles, so mutations that ask for more than 2e5 fluid
//! particles or 1e6 wall lattice nodes are only parsed and estimated (the memory check itself
//! is tested in `crates/rheosph/tests/cli/robustness.rs`). `PROPTEST_CASES` raises the counts for a longer run.

use proptest::prelude::*;
use rheosph_engine::base::dim::from_slice;
use rheosph_engine::case::Case;
use rheosph_engine::setup::checks::estimate_fluid_particles;
use rheosph_engine::setup::{dimension_of, Setup};
use std::path::Path;

const CASES: [&str; 6] = [
    include_str!("../../../../cases/hydrostatic_2d.toml"),
    include_str!("../../../../cases/hydrostatic_3d.toml"),
    include_str!("../../../../cases/dam_break_2d.toml"),
    include_str!("../../../../cases/dam_break_3d.toml"),
    include_str!("../../../../cases/poiseuille_2d.toml"),
    include_str!("../../../../cases/bench_dam_break_2d.toml"),
];

/// Upper bound of the wall lattice nodes a case asks for (box walls, all layers).
fn wall_nodes<const D: usize>(case: &Case) -> f64 {
    let dx = case.dx_m;
    let layers = 2.0 * case.h_over_dx.abs().min(1e6) + 2.0;
    case.walls
        .iter()
        .map(|w| {
            match (
                w.min_m.as_deref().and_then(from_slice::<D>),
                w.max_m.as_deref().and_then(from_slice::<D>),
            ) {
                (Some(lo), Some(hi)) => (0..D)
                    .map(|k| ((hi[k] - lo[k]).abs() / dx + 2.0 * layers).max(1.0))
                    .product::<f64>(),
                _ => {
                    // Panels: edges over dx, times the layers.
                    let e: f64 = w
                        .edges_m
                        .iter()
                        .flatten()
                        .map(|v| v.iter().map(|c| c * c).sum::<f64>().sqrt() / dx + 1.0)
                        .product();
                    e * (layers + w.layers.unwrap_or(0) as f64)
                }
            }
        })
        .sum()
}

/// Loads and validates a case text; panics only on a broken contract.
fn load_and_validate(text: &str) {
    let file = Path::new("fuzz.toml");
    let case = match Case::from_toml(text, file) {
        Ok(c) => c,
        Err(e) => {
            assert!(!e.problems.is_empty());
            assert!(e.to_string().starts_with("fuzz.toml: "), "{e}");
            return;
        }
    };
    let Ok(dim) = dimension_of(&case, file) else {
        return;
    };
    let (fluid, walls) = if dim == 2 {
        (estimate_fluid_particles::<2>(&case), wall_nodes::<2>(&case))
    } else {
        (estimate_fluid_particles::<3>(&case), wall_nodes::<3>(&case))
    };
    let wall_layers_ok = case.sph.wall_layers.is_none_or(|l| l <= 20)
        && case.walls.iter().all(|w| w.layers.is_none_or(|l| l <= 20));
    let dx = case.dx_m;
    let small = dx.is_finite() && dx > 0.0 && fluid <= 2e5 && walls <= 1e6 && wall_layers_ok;
    if !small {
        return;
    }
    let r = if dim == 2 {
        Setup::<2>::new(&case, file).map(|_| ())
    } else {
        Setup::<3>::new(&case, file).map(|_| ())
    };
    if let Err(e) = r {
        assert!(!e.problems.is_empty());
    }
}

/// One edit of a case text.
#[derive(Clone, Debug)]
enum Edit {
    Delete(usize),
    Duplicate(usize),
    Replace(usize, String),
    Truncate(usize),
}

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:e}")),
        (-1e3f64..1e3).prop_map(|v| format!("{v}")),
        (0.0f64..0.1).prop_map(|v| format!("{v}")),
        any::<i64>().prop_map(|v| v.to_string()),
        Just("nan".to_string()),
        Just("-nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("18446744073709551615".to_string()),
        Just("\"text\"".to_string()),
        Just("\"\"".to_string()),
        Just("true".to_string()),
        Just("[]".to_string()),
        Just("[1.0]".to_string()),
        Just("[0.0, 0.0, 0.0, 0.0]".to_string()),
        Just("[nan, inf]".to_string()),
        Just("{}".to_string()),
        "[a-z_]{1,8}".prop_map(|s| format!("\"{s}\"")),
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        any::<usize>().prop_map(Edit::Delete),
        any::<usize>().prop_map(Edit::Duplicate),
        (any::<usize>(), value()).prop_map(|(k, v)| Edit::Replace(k, v)),
        any::<usize>().prop_map(Edit::Truncate),
    ]
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for e in edits {
        if lines.is_empty() {
            break;
        }
        let n = lines.len();
        match e {
            Edit::Delete(k) => {
                lines.remove(k % n);
            }
            Edit::Duplicate(k) => {
                let l = lines[k % n].clone();
                lines.insert(k % n, l);
            }
            Edit::Replace(k, v) => {
                // Replace the value of the k-th `key = value` line (any line if none).
                let kv: Vec<usize> = (0..n).filter(|&i| lines[i].contains('=')).collect();
                let i = if kv.is_empty() {
                    k % n
                } else {
                    kv[k % kv.len()]
                };
                let key = lines[i].split('=').next().unwrap_or("x").trim().to_string();
                lines[i] = format!("{key} = {v}");
            }
            Edit::Truncate(k) => {
                let joined = lines.join("\n");
                let mut cut = k % (joined.len() + 1);
                while !joined.is_char_boundary(cut) {
                    cut -= 1;
                }
                lines = joined[..cut].lines().map(str::to_string).collect();
            }
        }
    }
    lines.join("\n")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_text_never_panics(text in "\\PC{0,300}") {
        load_and_validate(&text);
    }

    #[test]
    fn random_toml_like_text_never_panics(
        text in "([a-z_]{1,10} = [-0-9.e\"a-z\\[\\], ]{0,12}\n|\\[[a-z]{1,8}\\]\n|\\[\\[[a-z]{1,8}\\]\\]\n){0,12}"
    ) {
        load_and_validate(&text);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_cases_never_panic(
        which in 0..CASES.len(),
        edits in prop::collection::vec(edit(), 1..5),
    ) {
        load_and_validate(&apply(CASES[which], &edits));
    }
}

/// The shipped cases themselves load and validate.
#[test]
fn shipped_cases_validate() {
    for text in CASES {
        let case = Case::from_toml(text, Path::new("c.toml")).unwrap_or_else(|e| panic!("{e}"));
        let r = if case.dimension == 2 {
            Setup::<2>::new(&case, Path::new("c.toml")).map(|_| ())
        } else {
            Setup::<3>::new(&case, Path::new("c.toml")).map(|_| ())
        };
        r.unwrap_or_else(|e| panic!("{e}"));
    }
}
