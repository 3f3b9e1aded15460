//! The checks of what a user types on the command line, shared by the commands: numeric flags
//! against their ranges (clap value parsers, so that the range is the message shown; the
//! flags accept negative numbers as values, so `--dx -0.01` reaches the range check), and
//! names against the list they must come from, with the nearest one suggested.

/// A length in metres: a finite number > 0 (`--dx`).
pub fn positive_m(s: &str) -> Result<f64, String> {
    positive(s, "m")
}

/// A time in seconds: a finite number > 0 (`--end-time`, `--checkpoint-every`, `--max-time`).
pub fn positive_s(s: &str) -> Result<f64, String> {
    positive(s, "s")
}

fn positive(s: &str, unit: &str) -> Result<f64, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("must be a finite number > 0 {unit}"))?;
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(format!("must be a finite number > 0 {unit}"))
    }
}

/// A count: a whole number >= 1 (`--jobs`, `--threads`).
pub fn count(s: &str) -> Result<usize, String> {
    match s.trim().parse::<i128>() {
        Ok(n) if n >= 1 && n <= usize::MAX as i128 => Ok(n as usize),
        _ => Err("must be a whole number >= 1".into()),
    }
}

/// A count as u64: a whole number >= 1 (`--explicit-steps`).
pub fn count_u64(s: &str) -> Result<u64, String> {
    count(s).map(|n| n as u64)
}

/// The name of `valid` nearest to `name` (Levenshtein distance; the first of equals).
pub fn nearest<'a>(name: &str, valid: &[&'a str]) -> Option<&'a str> {
    valid
        .iter()
        .copied()
        .min_by_key(|v| strsim::levenshtein(name, v))
}

/// Every name of `given` that is not in `valid`, one problem each: "`--FLAG NAME`: no such
/// WHAT; did you mean NEAREST? (the WHATs are ...)". Empty when all are valid.
pub fn unknown_names(flag: &str, what: &str, given: &[String], valid: &[&str]) -> Vec<String> {
    given
        .iter()
        .filter(|g| !valid.contains(&g.as_str()))
        .map(|g| {
            let hint = nearest(g, valid).map_or(String::new(), |n| format!("did you mean {n}? "));
            format!(
                "{flag} {g}: no such {what}; {hint}(the {what}s are {})",
                valid.join(", ")
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_names() {
        assert_eq!(positive_m("0.01"), Ok(0.01));
        for bad in ["0", "-0.01", "inf", "NaN", "x"] {
            assert!(positive_m(bad).is_err(), "{bad}");
        }
        assert_eq!(count("2"), Ok(2));
        assert!(count("0").is_err() && count("-1").is_err() && count("1.5").is_err());
        let valid = ["series1_vgm", "series2_vgm", "series1_bingham"];
        assert_eq!(nearest("series1_vgn", &valid), Some("series1_vgm"));
        let p = unknown_names(
            "--only",
            "case",
            &["series1_vgm".into(), "typo".into(), "series1_bingam".into()],
            &valid,
        );
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(p[1].contains("did you mean series1_bingham?"), "{p:?}");
    }
}
