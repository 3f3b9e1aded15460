//! The pieces of a `[material]` table that the models read: the model keys as written
//! ([`Params`], [`ParamValue`]), the reader that collects their problems ([`KeyReader`]), and
//! the routing of the keys to a model's typed config ([`RheologyModel::Config`]). The table
//! itself, with the slip keys, is `crate::model::material::MaterialConfig`.

use super::presets::SeriesData;
use super::{ModelKind, ParamError, RheologyModel};
use serde::de::{self, IntoDeserializer, Visitor};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The value of a model key as written: a number or a name (`unloading = "regularised-plug"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ParamValue {
    Number(f64),
    Text(String),
}

impl ParamValue {
    /// The value of anything that serializes to a number or a string (an enum of unit variants).
    pub fn of<T: Serialize>(v: &T) -> Option<ParamValue> {
        serde_json::from_value(serde_json::to_value(v).ok()?).ok()
    }

    /// The number, if it is one.
    pub fn number(&self) -> Option<f64> {
        match self {
            ParamValue::Number(x) => Some(*x),
            ParamValue::Text(_) => None,
        }
    }
}

impl From<f64> for ParamValue {
    fn from(x: f64) -> Self {
        ParamValue::Number(x)
    }
}

impl From<&str> for ParamValue {
    fn from(s: &str) -> Self {
        ParamValue::Text(s.to_string())
    }
}

/// A [`ParamValue`] read into a model config's field: a number into `f64`, a name into an enum;
/// `Option` fields take it as `Some`.
impl<'de> de::Deserializer<'de> for ParamValue {
    type Error = de::value::Error;

    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Self::Error> {
        match self {
            ParamValue::Number(x) => v.visit_f64(x),
            ParamValue::Text(s) => v.visit_string(s),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Self::Error> {
        v.visit_some(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, Self::Error> {
        match self {
            ParamValue::Text(s) => v.visit_enum(s.into_deserializer()),
            ParamValue::Number(x) => Err(de::Error::invalid_type(de::Unexpected::Float(x), &v)),
        }
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf unit unit_struct newtype_struct seq tuple
        tuple_struct map struct identifier ignored_any
    }
}

impl IntoDeserializer<'_, de::value::Error> for ParamValue {
    type Deserializer = ParamValue;
    fn into_deserializer(self) -> ParamValue {
        self
    }
}

/// The model keys of a `[material]` table as written; serialized in registration order.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(transparent)]
pub struct Params(pub BTreeMap<String, ParamValue>);

/// Every model key of the registered models, in registration order, each once.
pub(crate) fn all_keys() -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for k in ModelKind::all() {
        for key in k.keys() {
            if !out.contains(key) {
                out.push(key);
            }
        }
    }
    out
}

impl Serialize for Params {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let order = all_keys();
        let mut keys: Vec<&String> = self.0.keys().collect();
        keys.sort_by_key(|k| order.iter().position(|o| o == k).unwrap_or(usize::MAX));
        let mut m = s.serialize_map(Some(keys.len()))?;
        for k in keys {
            m.serialize_entry(k, &self.0[k])?;
        }
        m.end()
    }
}

/// Whether `value` deserializes into `M`'s config as its key `key`.
pub(crate) fn check_key<M: RheologyModel>(key: &str, value: &ParamValue) -> Result<(), String> {
    let one = std::iter::once((key.to_string(), value.clone()));
    M::Config::deserialize(de::value::MapDeserializer::new(one))
        .map(|_| ())
        .map_err(|e| e.to_string())
}

/// `M` from the keys of `params` that it reads.
pub(crate) fn build_model<M: RheologyModel>(
    params: &Params,
    preset: Option<&SeriesData>,
    keys: &mut KeyReader,
) -> M {
    let own = params
        .0
        .iter()
        .filter(|(k, _)| M::KEYS.contains(&k.as_str()))
        .map(|(k, v)| (k.clone(), v.clone()));
    let config = match M::Config::deserialize(de::value::MapDeserializer::new(own)) {
        Ok(c) => c,
        Err(e) => {
            keys.push(ParamError::new(
                "material.model",
                f64::NAN,
                format!("the keys of model \"{}\" do not read: {e}", M::NAME),
            ));
            M::Config::default()
        }
    };
    M::from_config(&config, preset, keys)
}

/// Collects the problems of a `[material]` table while its keys are read.
#[derive(Debug, Default)]
pub struct KeyReader {
    pub(crate) errs: Vec<ParamError>,
    missing: Vec<&'static str>,
}

impl KeyReader {
    /// The value of a required key (the given one or the preset's); when there is none, reports
    /// `material.<key>: missing; expected <expected>` and returns NaN.
    pub fn required(&mut self, key: &'static str, v: Option<f64>, expected: &str) -> f64 {
        v.unwrap_or_else(|| {
            self.errs
                .push(ParamError::missing(format!("material.{key}"), expected));
            self.missing.push(key);
            f64::NAN
        })
    }

    /// Reports a problem.
    pub fn push(&mut self, e: ParamError) {
        self.errs.push(e);
    }

    /// The problems so far.
    pub fn errors(&mut self) -> &mut Vec<ParamError> {
        &mut self.errs
    }

    /// Whether `key` was reported missing.
    pub(crate) fn is_missing(&self, key: &str) -> bool {
        self.missing.contains(&key)
    }
}
