//! Configuration plumbing shared by every env: user overrides (JSON) are merged
//! into a scenario's defaults and parsed with unknown keys rejected, and every
//! serde failure becomes a [`CoreError`] that names the offending key path.

use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::Value;

use crate::error::{CoreError, CoreResult};

/// `defaults` with the JSON object `overrides` merged in (nested objects merge key
/// by key; anything else replaces), parsed back into `T`.
pub fn resolve<T: Serialize + DeserializeOwned>(defaults: &T, overrides: &str) -> CoreResult<T> {
    resolve_in(defaults, overrides, None, &[])
}

/// [`resolve`], with the top-level keys `renamed` (former name, name) moved to their
/// names and a tuned `base_controller` of preset `family` expanded first (see
/// [`crate::presets`]).
pub fn resolve_in<T: Serialize + DeserializeOwned>(
    defaults: &T,
    overrides: &str,
    family: Option<&str>,
    renamed: &[(&str, &str)],
) -> CoreResult<T> {
    let overrides: Value = serde_json::from_str(overrides).map_err(|e| CoreError::ConfigType {
        field: "<config>".into(),
        reason: format!("not valid JSON: {e}"),
    })?;
    if !overrides.is_object() {
        return Err(CoreError::ConfigType {
            field: "<config>".into(),
            reason: "overrides must be a mapping of keys to values".into(),
        });
    }
    let overrides = rename_keys(overrides, renamed)?;
    let overrides = match family {
        Some(f) => crate::presets::expand(f, overrides)?,
        None => overrides,
    };
    let mut merged = serde_json::to_value(defaults).map_err(|e| CoreError::config("<defaults>", e.to_string()))?;
    merge(&mut merged, overrides, "")?;
    parse(merged)
}

/// `overrides` with each top-level key of `renamed` (former name, name) under its
/// name; both names at once are an error naming the former.
pub fn rename_keys(mut overrides: Value, renamed: &[(&str, &str)]) -> CoreResult<Value> {
    if let Some(map) = overrides.as_object_mut() {
        for &(old, new) in renamed {
            let Some(value) = map.remove(old) else { continue };
            if map.contains_key(new) {
                return Err(CoreError::config(
                    old,
                    format!("is the former name of `{new}`, which is also given: pass `{new}` only"),
                ));
            }
            map.insert(new.to_string(), value);
        }
    }
    Ok(overrides)
}

/// Parses a complete configuration value, naming the key path on failure.
pub fn parse<T: DeserializeOwned>(value: Value) -> CoreResult<T> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let field = e.path().to_string();
        let reason = e.inner().to_string();
        classify(field, reason)
    })
}

/// serde's messages are stable ("unknown field ...", "invalid type ..."); map them
/// to the error class a Python user expects.
fn classify(field: String, reason: String) -> CoreError {
    if let Some(rest) = reason.strip_prefix("unknown field ") {
        let key = rest.split('`').nth(1).unwrap_or(rest).to_string();
        // serde_path_to_error's path already ends with the unknown key.
        let field = if field == "." || field.is_empty() { key } else { field };
        CoreError::UnknownKey { field, reason }
    } else if reason.starts_with("invalid type") || reason.starts_with("invalid length") {
        CoreError::ConfigType { field, reason }
    } else {
        CoreError::Config { field, reason }
    }
}

/// Merges `overrides` into `base` key by key, without the section checks of a
/// configuration (for data that is merged before it is checked).
pub fn merge_values(base: &mut Value, overrides: Value) {
    match (base, overrides) {
        (Value::Object(base), Value::Object(over)) => {
            for (key, value) in over {
                match base.get_mut(&key) {
                    Some(slot) => merge_values(slot, value),
                    None => {
                        base.insert(key, value);
                    }
                }
            }
        }
        (slot, value) => *slot = value,
    }
}

/// Merges `overrides` into `base`. A section (a JSON object in the defaults) only
/// takes a mapping: serde would otherwise fill a struct from a list by position.
fn merge(base: &mut Value, overrides: Value, path: &str) -> CoreResult<()> {
    match (base, overrides) {
        (Value::Object(base), Value::Object(over)) => {
            for (key, value) in over {
                let child = if path.is_empty() {
                    key.clone()
                } else {
                    format!("{path}.{key}")
                };
                match base.get_mut(&key) {
                    Some(slot) => merge(slot, value, &child)?,
                    None => {
                        base.insert(key, value);
                    }
                }
            }
            Ok(())
        }
        (Value::Object(_), other) => Err(CoreError::ConfigType {
            field: path.to_string(),
            reason: format!("is a section and takes a mapping of its keys, got {other}"),
        }),
        (slot, value) => {
            *slot = value;
            Ok(())
        }
    }
}

/// Checks that `[lo, hi]` is a finite, ordered range with `lo >= min`.
pub fn check_range(field: &str, range: [f64; 2], min: f64) -> CoreResult<()> {
    let [lo, hi] = range;
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(CoreError::config(field, format!("must be finite, got [{lo}, {hi}]")));
    }
    if lo > hi {
        return Err(CoreError::config(
            field,
            format!("lower bound {lo} exceeds upper bound {hi}"),
        ));
    }
    if lo < min {
        return Err(CoreError::config(
            field,
            format!("lower bound must be >= {min}, got {lo}"),
        ));
    }
    Ok(())
}

/// Checks that every entry of `values` is finite and strictly positive.
pub fn check_positive(field: &str, values: &[f64]) -> CoreResult<()> {
    for (i, &v) in values.iter().enumerate() {
        if !(v.is_finite() && v > 0.0) {
            let name = if values.len() == 1 {
                field.to_string()
            } else {
                format!("{field}[{i}]")
            };
            return Err(CoreError::config(name, format!("must be finite and > 0, got {v}")));
        }
    }
    Ok(())
}

/// Checks the time steps of an env: positive, the agent step a whole number of
/// physics steps, and sizes that cannot overflow the step counters.
pub fn check_timing(physics_dt: f64, control_dt: f64, episode_time: f64) -> CoreResult<()> {
    check_positive("physics_dt", &[physics_dt])?;
    check_positive("control_dt", &[control_dt])?;
    check_positive("episode_time", &[episode_time])?;
    let ratio = control_dt / physics_dt;
    if (ratio - ratio.round()).abs() > 1e-6 * ratio.max(1.0) || ratio.round() < 1.0 {
        return Err(CoreError::config(
            "control_dt",
            format!("must be a whole number of physics steps (physics_dt = {physics_dt}), got {control_dt}"),
        ));
    }
    if ratio.round() > 1e6 || episode_time / control_dt > 1e9 {
        return Err(CoreError::config(
            "control_dt",
            "too many physics steps per agent step or per episode",
        ));
    }
    Ok(())
}

/// The most a reward's weights may add up to: rewards then stay in [1 - 1e6, 1].
pub const MAX_TOTAL_REWARD_WEIGHT: f64 = 1e6;

/// Checks that the reward weights add up to at most [`MAX_TOTAL_REWARD_WEIGHT`], so
/// every reward (and the minimum given to a diverged step) stays finite.
pub fn check_total_weight(field: &str, total: f64) -> CoreResult<()> {
    if total.is_finite() && total <= MAX_TOTAL_REWARD_WEIGHT {
        Ok(())
    } else {
        Err(CoreError::config(
            field,
            format!("the reward weights add up to {total}; at most {MAX_TOTAL_REWARD_WEIGHT} keeps rewards finite"),
        ))
    }
}

/// Checks that every entry of `values` is finite and non-negative.
pub fn check_non_negative(field: &str, values: &[f64]) -> CoreResult<()> {
    for (i, &v) in values.iter().enumerate() {
        if !(v.is_finite() && v >= 0.0) {
            let name = if values.len() == 1 {
                field.to_string()
            } else {
                format!("{field}[{i}]")
            };
            return Err(CoreError::config(name, format!("must be finite and >= 0, got {v}")));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Serialize, Deserialize, PartialEq)]
    #[serde(default, deny_unknown_fields)]
    struct Inner {
        a: f64,
        b: [f64; 2],
    }
    impl Default for Inner {
        fn default() -> Self {
            Self { a: 1.0, b: [2.0, 3.0] }
        }
    }
    #[derive(Debug, Serialize, Deserialize, PartialEq, Default)]
    #[serde(default, deny_unknown_fields)]
    struct Outer {
        x: f64,
        inner: Inner,
    }

    #[test]
    fn nested_overrides_merge_key_by_key() {
        let out: Outer = resolve(&Outer::default(), r#"{"inner": {"a": 5}}"#).unwrap();
        assert_eq!(out.inner, Inner { a: 5.0, b: [2.0, 3.0] });
    }

    #[test]
    fn errors_name_the_path_and_class() {
        let err = resolve(&Outer::default(), r#"{"inner": {"c": 1}}"#).unwrap_err();
        assert_eq!(
            err,
            CoreError::UnknownKey {
                field: "inner.c".into(),
                reason: err_reason(&err)
            }
        );
        let err = resolve(&Outer::default(), r#"{"y": 1}"#).unwrap_err();
        assert!(matches!(err, CoreError::UnknownKey { ref field, .. } if field == "y"));
        let err = resolve(&Outer::default(), r#"{"inner": {"a": "fast"}}"#).unwrap_err();
        assert!(matches!(err, CoreError::ConfigType { ref field, .. } if field == "inner.a"));
        let err = resolve(&Outer::default(), r#"{"inner": {"b": [1, 2, 3]}}"#).unwrap_err();
        assert!(matches!(err, CoreError::ConfigType { ref field, .. } if field == "inner.b"));
        assert!(resolve(&Outer::default(), "[1]").is_err());
        let err = resolve(&Outer::default(), r#"{"inner": [1, [2, 3]]}"#).unwrap_err();
        assert!(
            matches!(err, CoreError::ConfigType { ref field, .. } if field == "inner"),
            "{err:?}"
        );
    }

    #[test]
    fn renamed_keys_move_to_their_names() {
        let renamed = [("inner_old", "inner")];
        let out: Outer = resolve_in(&Outer::default(), r#"{"inner_old": {"a": 5}}"#, None, &renamed).unwrap();
        assert_eq!(out.inner, Inner { a: 5.0, b: [2.0, 3.0] });
        let err = resolve_in(&Outer::default(), r#"{"inner_old": {}, "inner": {}}"#, None, &renamed).unwrap_err();
        assert!(
            matches!(err, CoreError::Config { ref field, .. } if field == "inner_old"),
            "{err:?}"
        );
        // Without the table the former name is an unknown key.
        let err = resolve(&Outer::default(), r#"{"inner_old": {"a": 5}}"#).unwrap_err();
        assert!(matches!(err, CoreError::UnknownKey { ref field, .. } if field == "inner_old"));
    }

    fn err_reason(e: &CoreError) -> String {
        match e {
            CoreError::UnknownKey { reason, .. } => reason.clone(),
            _ => String::new(),
        }
    }
}
