//! Reading config dicts with serde: errors that name the key path, the nested dicts'
//! `type`, and the lenient forms of integers that highway-env's Python configs use.

use serde::de::{Deserialize, Deserializer};
use serde_json::{Map, Value};
use serde_path_to_error::Segment;

use crate::error::Error;

/// Deserialises `value`; an error names its key below `prefix`, joined with dots
/// (`observation` and `grid_step` give `observation.grid_step`), and the list
/// position in its message.
pub(crate) fn parse<'a, T: Deserialize<'a>>(prefix: &str, value: &'a Value) -> crate::Result<T> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let mut key = prefix.to_string();
        let mut position = String::new();
        for segment in e.path().iter() {
            match segment {
                Segment::Map { key: k } => {
                    if !key.is_empty() {
                        key.push('.');
                    }
                    key.push_str(k);
                }
                Segment::Seq { index } => position.push_str(&format!("[{index}]")),
                Segment::Enum { .. } | Segment::Unknown => {}
            }
        }
        let message = e.into_inner().to_string();
        match (key.is_empty(), position.is_empty()) {
            (true, _) => Error::config("<root>", message),
            (false, true) => Error::config(key, message),
            (false, false) => Error::config(key, format!("item {position}: {message}")),
        }
    })
}

/// The `type` of a nested `section` dict (`observation`, `action`), one of `kinds`,
/// and its other keys.
///
/// serde's internally tagged enums buffer the dict before reading it, which loses the
/// key path of an error inside; reading the tag first and the chosen type's struct from
/// the other keys with [`parse`] keeps it.
pub(crate) fn split_tag<'k>(
    section: &str,
    value: &Value,
    kinds: &[&'k str],
) -> crate::Result<(&'k str, Map<String, Value>)> {
    let mut keys = value
        .as_object()
        .cloned()
        .ok_or_else(|| Error::config(section, "must be a mapping with a `type`"))?;
    let key = format!("{section}.type");
    let kind = match keys.remove("type") {
        Some(Value::String(kind)) => kind,
        Some(other) => return Err(Error::config(key, format!("must be a string, got {other}"))),
        None => return Err(Error::config(key, "is missing")),
    };
    match kinds.iter().find(|k| **k == kind) {
        Some(k) => Ok((k, keys)),
        None => Err(Error::config(
            key,
            format!(
                "unsupported {section} type `{kind}`; allowed: {}",
                kinds.join(", ")
            ),
        )),
    }
}

/// An integer key: a non-negative whole number, also written as a float (`2.0`).
pub(crate) fn whole<'de, D: Deserializer<'de>, T: TryFrom<u64>>(d: D) -> Result<T, D::Error> {
    whole_of(&Value::deserialize(d)?)
}

/// An optional integer key: `null` or a non-negative whole number.
pub(crate) fn whole_or_null<'de, D, T>(d: D) -> Result<Option<T>, D::Error>
where
    D: Deserializer<'de>,
    T: TryFrom<u64>,
{
    match Value::deserialize(d)? {
        Value::Null => Ok(None),
        v => whole_of(&v).map(Some),
    }
}

/// The integer of `v` for [`whole`] and [`whole_or_null`], as highway-env's Python reads it.
fn whole_of<E: serde::de::Error, T: TryFrom<u64>>(v: &Value) -> Result<T, E> {
    let whole_float = |f: f64| (f >= 0.0 && f.fract() == 0.0 && f < 1e15).then_some(f as u64);
    let n = v
        .as_u64()
        .or_else(|| v.as_f64().and_then(whole_float))
        .ok_or_else(|| E::custom(format!("must be a non-negative integer, got {v}")))?;
    T::try_from(n).map_err(|_| E::custom(format!("is too large: {n}")))
}
