//! Reading back numbers that JSON wrote as `null`: `serde_json` writes a NaN (a mean over no
//! particle, a spread not measured) as `null`, which a plain `f64` does not read. These
//! `deserialize_with` functions read `null` as NaN in a human-readable format (JSON) and are
//! the plain `f64` reader in a binary one (the postcard of a checkpoint), so a checkpoint's
//! format does not change.

use serde::{Deserialize, Deserializer};

/// An `f64`, `null` read as NaN.
pub fn f64<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    if d.is_human_readable() {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    } else {
        <f64 as Deserialize>::deserialize(d)
    }
}

/// A `Vec<f64>`, each `null` read as NaN.
pub fn vec<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    if d.is_human_readable() {
        Ok(Vec::<Option<f64>>::deserialize(d)?
            .into_iter()
            .map(|x| x.unwrap_or(f64::NAN))
            .collect())
    } else {
        Vec::<f64>::deserialize(d)
    }
}

#[cfg(test)]
mod tests {
    /// A row written to JSON with NaN fields reads back with NaN there, and through postcard
    /// as it was.
    #[test]
    fn nan_survives_json_and_postcard() {
        let r = crate::io::run_output::Row {
            time_s: 1.5,
            mean_tau_f_star_pa: f64::NAN,
            extra: vec![0.2, f64::NAN],
            ..Default::default()
        };
        let j = serde_json::to_string(&r).expect("json");
        let back: crate::io::run_output::Row = serde_json::from_str(&j).expect("read");
        assert_eq!(back.time_s, 1.5);
        assert!(back.mean_tau_f_star_pa.is_nan());
        assert_eq!(back.extra[0], 0.2);
        assert!(back.extra[1].is_nan());
        let b = postcard::to_stdvec(&r).expect("postcard");
        let back: crate::io::run_output::Row = postcard::from_bytes(&b).expect("read");
        assert!(back.mean_tau_f_star_pa.is_nan() && back.extra[1].is_nan());
    }
}
