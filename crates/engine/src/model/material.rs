//! The case file's `[material]` table ([`MaterialConfig`]): the keys every material has
//! (`density_kg_m3`, `model`, `preset`, the slip keys of [`MaterialSlipKeys`]) and the chosen model's
//! own keys ([`Params`]), which go to the model's typed config (`RheologyModel::Config`). It sits
//! above the rheology and the walls, whose parts it joins: the model from the one, Murata's slip
//! law as a wall condition from the other.
//!
//! # Resolution rules of [`MaterialConfig::build`]
//! 1. `model` is required; `preset` is optional and fills density, the model's keys that Table 2
//!    gives (each model says which) and the slip keys.
//! 2. Every key given in the table overrides the preset's value.
//! 3. Each model reads only its own keys (`RheologyModel::KEYS`). A key written in the table that
//!    the chosen model does not read is an error (a preset's unused keys are not); a key that no
//!    registered model reads is refused when the table is read, as is a value of the wrong type.
//! 4. The slip keys map onto Murata's wall law ([`MaterialSlipKeys`]).
//! 5. Every missing required key and every bad value is reported, all at once.

use crate::model::rheology::config::{all_keys, KeyReader, ParamValue, Params};
use crate::model::rheology::presets::{Preset, SeriesData};
use crate::model::rheology::{check_gt0, model_names, ModelKind, ParamError, Rheology};
use crate::model::walls::slip::{MaterialSlipKeys, SlipLaw};
use crate::model::walls::WallCondition;
use serde::de::{self, Visitor};
use serde::{Deserialize, Serialize};

/// The case file's `[material]` table. Every field is optional here; [`MaterialConfig::build`]
/// says which ones the chosen model needs. Units are in the key names (SI).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MaterialConfig {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub density_kg_m3: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelKind>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preset: Option<Preset>,
    /// The keys of Murata's slip law (Eq. 20), mapped onto the walls' `murata-material` condition.
    #[serde(flatten)]
    pub slip: MaterialSlipKeys,
    /// The model's own keys.
    #[serde(flatten)]
    pub params: Params,
}

/// The keys of `[material]` that every material has, besides the slip keys.
const COMMON_KEYS: [&str; 3] = ["density_kg_m3", "model", "preset"];

/// Every key a `[material]` table may hold: the common keys, the registered models' keys, the
/// slip keys.
fn table_keys() -> Vec<&'static str> {
    let mut out: Vec<&'static str> = COMMON_KEYS.to_vec();
    out.extend(all_keys());
    out.extend(MaterialSlipKeys::KEYS);
    out
}

impl<'de> Deserialize<'de> for MaterialConfig {
    /// Reads the table key by key, so that each problem is reported at its own line (and the
    /// next problems after it): a key that no registered model reads is refused, as is a value
    /// of the wrong type for every model that reads its key.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(MaterialVisitor)
    }
}

struct MaterialVisitor;

impl<'de> Visitor<'de> for MaterialVisitor {
    type Value = MaterialConfig;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("the [material] table")
    }

    fn visit_map<A: de::MapAccess<'de>>(self, mut map: A) -> Result<MaterialConfig, A::Error> {
        let mut out = MaterialConfig::default();
        while let Some(key) = map.next_key_seed(KeySeed)? {
            match key.as_str() {
                "density_kg_m3" => out.density_kg_m3 = Some(map.next_value()?),
                "model" => out.model = Some(map.next_value()?),
                "preset" => out.preset = Some(map.next_value()?),
                k if MaterialSlipKeys::KEYS.contains(&k) => out.slip.read_value(k, &mut map)?,
                _ => {
                    let value = map.next_value_seed(ParamSeed(&key))?;
                    out.params.0.insert(key, value);
                }
            }
        }
        Ok(out)
    }
}

/// A key of `[material]`, refused (at the key) unless some part of the table reads it.
struct KeySeed;

impl<'de> de::DeserializeSeed<'de> for KeySeed {
    type Value = String;

    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<String, D::Error> {
        let key = String::deserialize(d)?;
        let known = table_keys();
        if known.contains(&key.as_str()) {
            return Ok(key);
        }
        let expected: Vec<String> = known.iter().map(|k| format!("`{k}`")).collect();
        Err(de::Error::custom(format!(
            "unknown field `{key}`, expected one of {}",
            expected.join(", ")
        )))
    }
}

/// The value of a model key, refused (at the value) when it has the wrong type for every model
/// that reads the key.
struct ParamSeed<'k>(&'k str);

impl<'de> de::DeserializeSeed<'de> for ParamSeed<'_> {
    type Value = ParamValue;

    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<ParamValue, D::Error> {
        let key = self.0;
        let value = ParamValue::deserialize(d)?;
        let owners: Vec<ModelKind> = ModelKind::all()
            .into_iter()
            .filter(|k| k.keys().contains(&key))
            .collect();
        let errs: Vec<String> = owners
            .iter()
            .filter_map(|k| k.check_key(key, &value).err())
            .collect();
        match errs.first() {
            Some(e) if errs.len() == owners.len() => Err(de::Error::custom(e)),
            _ => Ok(value),
        }
    }
}

impl MaterialConfig {
    /// The value of a model key, if given.
    pub fn param(&self, key: &str) -> Option<&ParamValue> {
        self.params.0.get(key)
    }

    /// Sets a model key (a number, or a name: [`ParamValue::of`]).
    pub fn set(&mut self, key: &str, value: impl Into<ParamValue>) {
        self.params.0.insert(key.to_string(), value.into());
    }

    /// Sets a model key to a name given as its typed value (`&Unloading::RegularisedPlug`); a value
    /// that is neither a number nor a name is left out.
    pub fn set_value<T: Serialize>(&mut self, key: &str, value: &T) {
        if let Some(v) = ParamValue::of(value) {
            self.params.0.insert(key.to_string(), v);
        }
    }

    /// Removes a model key.
    pub fn remove(&mut self, key: &str) -> Option<ParamValue> {
        self.params.0.remove(key)
    }

    /// Resolves the preset, applies the overrides and builds the model, the density (kg/m^3) and
    /// the material's slip law as a wall condition (None when neither slip key is set). Reports
    /// every missing required key and every bad value at once, keyed `material.<key>`.
    pub fn build(&self) -> Result<(Rheology, f64, Option<WallCondition>), Vec<ParamError>> {
        let preset = self.preset.map(Preset::data);
        let mut keys = KeyReader::default();
        let density = self.density(preset, &mut keys);
        let model = match self.model {
            None => {
                keys.push(ParamError::missing("material.model", &model_names()));
                None
            }
            Some(kind) => {
                self.foreign_keys(kind, &mut keys);
                Some(kind.build(&self.params, preset, &mut keys))
            }
        };
        let slip = self.slip.condition(preset, &mut keys);
        if let Some(m) = &model {
            if let Err(model_errs) = m.validate() {
                // a missing key is already reported; drop its follow-up "must be finite" error
                let follow_up = |e: &ParamError| {
                    e.key
                        .strip_prefix("material.")
                        .is_some_and(|k| keys.is_missing(k))
                };
                let kept: Vec<ParamError> =
                    model_errs.into_iter().filter(|e| !follow_up(e)).collect();
                keys.errs.extend(kept);
            }
        }
        match model {
            Some(m) if keys.errs.is_empty() => Ok((m, density, slip)),
            _ => Err(keys.errs),
        }
    }

    /// `density_kg_m3`, given or from the preset; > 0 when given.
    fn density(&self, preset: Option<&SeriesData>, keys: &mut KeyReader) -> f64 {
        let v = keys.required(
            "density_kg_m3",
            self.density_kg_m3.or(preset.map(|p| p.density_kg_m3)),
            "a number > 0 (kg/m^3), or a preset",
        );
        if self.density_kg_m3.is_some() || preset.is_some() {
            check_gt0(keys.errors(), "material.density_kg_m3", v);
        }
        v
    }

    /// Reports the keys written in the table that `kind` does not read: numbers first ("is not a
    /// parameter of"), then names ("is a variant of" the model that reads them), each group in
    /// registration order.
    fn foreign_keys(&self, kind: ModelKind, keys: &mut KeyReader) {
        let foreign: Vec<(&'static str, &ParamValue)> = all_keys()
            .into_iter()
            .filter(|k| !kind.keys().contains(k))
            .filter_map(|k| self.params.0.get(k).map(|v| (k, v)))
            .collect();
        for (key, v) in &foreign {
            if let ParamValue::Number(x) = v {
                keys.push(ParamError::new(
                    format!("material.{key}"),
                    *x,
                    format!(
                        "is not a parameter of model \"{}\" (remove it)",
                        kind.name()
                    ),
                ));
            }
        }
        for (key, v) in &foreign {
            if let ParamValue::Text(_) = v {
                let owner = ModelKind::all()
                    .into_iter()
                    .find(|k| k.keys().contains(key))
                    .map_or("?", ModelKind::name);
                keys.push(ParamError::new(
                    format!("material.{key}"),
                    f64::NAN,
                    format!(
                        "is a variant of model \"{owner}\", not of \"{}\" (remove it)",
                        kind.name()
                    ),
                ));
            }
        }
        for key in self.params.0.keys() {
            if !all_keys().contains(&key.as_str()) {
                keys.push(ParamError::new(
                    format!("material.{key}"),
                    f64::NAN,
                    format!("is not a key of any material model ({})", model_names()),
                ));
            }
        }
    }
}

impl Preset {
    /// The slip law of Table 2 (Eq. 20) read with the default law (Pa*s/m), as a wall condition.
    pub fn slip(self) -> WallCondition {
        let d = self.data();
        WallCondition::Murata {
            tau_sy_pa: d.tau_sy_pa,
            eta_s: d.eta_s_pa_s_per_m,
            slip_law: SlipLaw::PaSPerM,
            slip_layer_m: None,
        }
    }
}

#[cfg(test)]
mod tests;
