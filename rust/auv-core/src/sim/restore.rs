//! Restoring a saved env. A saved state is a file: it may come from another build, be
//! hand-edited or be corrupted, so nothing in it is stepped before it is checked.
//!
//! The check rests on one fact: everything an episode draws is a function of its
//! configuration and its episode seed ([`super::Task::episode`]). So the restored
//! closed loop is compared with the one its seed draws: every field that does not
//! evolve during an episode (the drawn plant, its derived matrices, dead zones,
//! disturbance parameters, reference, controller gains and fuzzy centres, RNG seeds)
//! must be identical, bit for bit. The fields that evolve (a task's
//! [`super::Task::evolving`] list) must have the drawn loop's shape and bounded
//! values; the task then checks their own invariants ([`super::Task::check_restored`]).

use serde_json::Value;

use crate::error::{CoreError, CoreResult};
use crate::sim::env_core::EnvCore;

/// The format of a saved env or batch state. Version 3 adds the sea (the config's and
/// the plant's `sea`); version 2 has the same layout without it and loads as a state
/// in calm water. Version 2 added the sensors (the config's `sensing`, the loop's
/// `sensors`) and the events (the config's and the plant's `events`); versions 0 (no
/// key) and 1 have the same layout without them and load as states without sensors,
/// events or sea.
pub const STATE_FORMAT_VERSION: u64 = 3;

/// The key of the format version in a saved state.
pub const FORMAT_KEY: &str = "format_version";

/// Largest magnitude a restored evolving value may have: ten orders of magnitude past
/// the divergence limit, so no product the dynamics or a controller forms of it
/// overflows, and far past anything a run reaches.
pub const EVOLVING_BOUND: f64 = 1e12;

/// A [`CoreError::State`] for `field`.
pub fn state_error(field: impl Into<String>, reason: impl Into<String>) -> CoreError {
    CoreError::State {
        field: field.into(),
        reason: reason.into(),
    }
}

/// An env (or anything serializable) as JSON with the current format version.
pub fn save<E: serde::Serialize>(env: &E) -> CoreResult<String> {
    to_versioned_json(to_tree(env, "state")?)
}

/// An env restored from [`save`]: it must satisfy `same_config` (built from the
/// configuration of the env it replaces) and pass [`EnvCore::check_restored`].
pub fn load<E: EnvCore + serde::de::DeserializeOwned>(
    state: &str,
    same_config: impl FnOnce(&E) -> bool,
) -> CoreResult<E> {
    let env: E = serde_json::from_value(parse_versioned(state)?).map_err(|e| state_error("state", e.to_string()))?;
    if !same_config(&env) {
        return Err(state_error(
            "state.cfg",
            "was saved from an env with another configuration",
        ));
    }
    env.check_restored()?;
    Ok(env)
}

/// `err` located in env `i` of a batch: `state.x` becomes `state.envs[i].x`.
pub fn in_env(err: CoreError, i: usize) -> CoreError {
    match err {
        CoreError::State { field, reason } => CoreError::State {
            field: match field.strip_prefix("state") {
                Some(rest) => format!("state.envs[{i}]{rest}"),
                None => format!("state.envs[{i}].{field}"),
            },
            reason,
        },
        other => other,
    }
}

/// `state` parsed, its format version checked and removed; the error names both versions.
pub fn parse_versioned(state: &str) -> CoreResult<Value> {
    let mut value: Value = serde_json::from_str(state).map_err(|e| state_error("state", e.to_string()))?;
    let version = match value.as_object_mut().and_then(|m| m.remove(FORMAT_KEY)) {
        None => 0,
        Some(v) => v
            .as_u64()
            .ok_or_else(|| state_error(FORMAT_KEY, format!("must be a non-negative integer, not {v}")))?,
    };
    if version > STATE_FORMAT_VERSION {
        return Err(state_error(
            FORMAT_KEY,
            format!(
                "the state has format version {version}, this build reads versions 0 to \
                 {STATE_FORMAT_VERSION}: load it with the auv-gym release that saved it, or \
                 upgrade auv-gym"
            ),
        ));
    }
    Ok(value)
}

/// `value` (an object) with the current format version added, as JSON.
pub fn to_versioned_json(mut value: Value) -> CoreResult<String> {
    match value.as_object_mut() {
        Some(m) => {
            m.insert(FORMAT_KEY.to_string(), Value::from(STATE_FORMAT_VERSION));
        }
        None => return Err(state_error("state", "is not a JSON object")),
    }
    serde_json::to_string(&value).map_err(|e| state_error("state", e.to_string()))
}

/// `x` as a JSON tree (the error names `field`).
pub fn to_tree<S: serde::Serialize>(x: &S, field: &str) -> CoreResult<Value> {
    serde_json::to_value(x).map_err(|e| state_error(field, e.to_string()))
}

/// Checks `restored` against `drawn` under `field`: fields matching an `evolving`
/// pattern (slash-separated keys, `#` for any index; a pattern covers everything
/// below it) need `drawn`'s shape and values within [`EVOLVING_BOUND`], every other
/// field must equal `drawn`'s.
pub fn check_against_draw<S: AsRef<str>>(
    restored: &Value,
    drawn: &Value,
    evolving: &[S],
    field: &str,
) -> CoreResult<()> {
    let patterns: Vec<Vec<&str>> = evolving.iter().map(|p| p.as_ref().split('/').collect()).collect();
    let mut path = Vec::new();
    walk(restored, drawn, &patterns, &mut path, field)
}

fn walk(restored: &Value, drawn: &Value, patterns: &[Vec<&str>], path: &mut Vec<String>, root: &str) -> CoreResult<()> {
    let evolving = patterns.iter().any(|p| {
        p.len() <= path.len()
            && p.iter()
                .zip(path.iter())
                .all(|(q, s)| q == s || (*q == "#" && s.parse::<usize>().is_ok()))
    });
    match (restored, drawn) {
        (Value::Object(a), Value::Object(b)) => {
            if let Some(k) = a
                .keys()
                .find(|k| !b.contains_key(*k))
                .or_else(|| b.keys().find(|k| !a.contains_key(*k)))
            {
                path.push(k.clone());
                let e = state_error(dotted(root, path), "is not a field of this episode's state");
                path.pop();
                return Err(e);
            }
            for (k, x) in a {
                path.push(k.clone());
                let r = b.get(k).map_or(Ok(()), |y| walk(x, y, patterns, path, root));
                path.pop();
                r?;
            }
            Ok(())
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                return Err(state_error(
                    dotted(root, path),
                    format!("has {} entries, this episode {}", a.len(), b.len()),
                ));
            }
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                path.push(i.to_string());
                let r = walk(x, y, patterns, path, root);
                path.pop();
                r?;
            }
            Ok(())
        }
        _ if !evolving => {
            if restored == drawn {
                Ok(())
            } else {
                Err(state_error(
                    dotted(root, path),
                    format!("is {restored}, but the episode its seed draws has {drawn} (this field does not change during an episode)"),
                ))
            }
        }
        (Value::Number(x), Value::Number(_)) => match x.as_f64() {
            Some(v) if x.is_f64() && !within(v, EVOLVING_BOUND) => Err(state_error(
                dotted(root, path),
                format!("is {v}, beyond the bound {EVOLVING_BOUND:e} of a restored value"),
            )),
            _ => Ok(()),
        },
        // An optional value that the episode set (or cleared) since its start.
        (Value::Null, _) | (_, Value::Null) => Ok(()),
        (a, b) if std::mem::discriminant(a) == std::mem::discriminant(b) => Ok(()),
        _ => Err(state_error(
            dotted(root, path),
            format!("is {restored}, of another type than {drawn}"),
        )),
    }
}

/// The evolving paths of a part stored under `prefix`: `prefix/path` for each.
pub fn under<S: AsRef<str>>(prefix: &str, paths: &[S]) -> Vec<String> {
    paths.iter().map(|p| format!("{prefix}/{}", p.as_ref())).collect()
}

/// `root.a.b[2].c` for the path `a/b/2/c`.
fn dotted(root: &str, path: &[String]) -> String {
    let mut s = root.to_string();
    for p in path {
        if p.parse::<usize>().is_ok() {
            s.push_str(&format!("[{p}]"));
        } else {
            s.push('.');
            s.push_str(p);
        }
    }
    s
}

/// |`x`| <= `bound` (false for NaN).
pub fn within(x: f64, bound: f64) -> bool {
    x.abs() <= bound
}

/// An error unless |`x` - `expected`| <= `tol` in every component (a cached value
/// that must agree with the state it was derived from).
pub fn check_close(field: &str, x: &[f64], expected: &[f64], tol: f64) -> CoreResult<()> {
    match x.iter().zip(expected).position(|(a, b)| !within(a - b, tol)) {
        None => Ok(()),
        Some(i) => Err(state_error(
            format!("{field}[{i}]"),
            format!("is {}, inconsistent with the state it caches ({})", x[i], expected[i]),
        )),
    }
}

/// An error unless every component of a restored plant state lies within the plant's
/// divergence limit (a state beyond it would have ended its episode).
pub fn check_within(field: &str, state: &[f64], limit: f64) -> CoreResult<()> {
    match state.iter().position(|x| !within(*x, limit)) {
        None => Ok(()),
        Some(i) => Err(state_error(
            format!("{field}[{i}]"),
            format!("is {}, beyond the divergence limit {limit:e}", state[i]),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn frozen_fields_must_match_and_evolving_ones_be_bounded() {
        let drawn = json!({"model": {"mass": [1.0, 2.0]}, "state": [0.0, 0.0], "flags": [true], "ix": 0});
        let ok = json!({"model": {"mass": [1.0, 2.0]}, "state": [3.0, -4.0], "flags": [false], "ix": 0});
        let ev = ["state", "flags"];
        assert_eq!(check_against_draw(&ok, &drawn, &ev, "s"), Ok(()));
        let cases = [
            (
                json!({"model": {"mass": [1.0, 2.5]}, "state": [0.0, 0.0], "flags": [true], "ix": 0}),
                "s.model.mass[1]",
            ),
            (
                json!({"model": {"mass": [1.0, 2.0]}, "state": [0.0, 1e13], "flags": [true], "ix": 0}),
                "s.state[1]",
            ),
            (
                json!({"model": {"mass": [1.0, 2.0]}, "state": [0.0], "flags": [true], "ix": 0}),
                "s.state",
            ),
            (
                json!({"model": {"mass": [1.0, 2.0]}, "state": [0.0, 0.0], "flags": [1.0], "ix": 0}),
                "s.flags[0]",
            ),
            (
                json!({"model": {"mass": [1.0, 2.0]}, "state": [0.0, 0.0], "flags": [true], "ix": 9}),
                "s.ix",
            ),
            (
                json!({"model": {}, "state": [0.0, 0.0], "flags": [true], "ix": 0}),
                "s.model.mass",
            ),
        ];
        for (bad, field) in cases {
            match check_against_draw(&bad, &drawn, &ev, "s") {
                Err(CoreError::State { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{bad}: {other:?}"),
            }
        }
    }

    #[test]
    fn wildcards_match_indices_only() {
        let drawn = json!({"fuzzy": [{"psi": 0.0, "centers": [1.0]}]});
        let moved = json!({"fuzzy": [{"psi": 5.0, "centers": [1.0]}]});
        assert_eq!(check_against_draw(&moved, &drawn, &["fuzzy/#/psi"], "s"), Ok(()));
        let edited = json!({"fuzzy": [{"psi": 0.0, "centers": [2.0]}]});
        assert!(check_against_draw(&edited, &drawn, &["fuzzy/#/psi"], "s").is_err());
        assert!(check_against_draw(&moved, &drawn, &["fuzzy/x/psi"], "s").is_err());
    }

    #[test]
    fn versions_newer_than_this_build_name_both() {
        assert_eq!(parse_versioned(r#"{"a": 1}"#), Ok(json!({"a": 1})));
        assert_eq!(parse_versioned(r#"{"a": 1, "format_version": 1}"#), Ok(json!({"a": 1})));
        match parse_versioned(r#"{"format_version": 7}"#) {
            Err(CoreError::State { field, reason }) => {
                assert_eq!(field, FORMAT_KEY);
                assert!(reason.contains("version 7") && reason.contains("0 to 3"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            parse_versioned(r#"{"format_version": -1}"#),
            Err(CoreError::State { .. })
        ));
        let saved = to_versioned_json(json!({"a": 1})).unwrap_or_default();
        assert_eq!(parse_versioned(&saved), Ok(json!({"a": 1})));
    }

    #[test]
    fn close_names_the_component() {
        assert_eq!(check_close("t", &[1.0, 2.0], &[1.0, 2.0 + 1e-12], 1e-9), Ok(()));
        match check_close("t", &[1.0, 2.5], &[1.0, 2.0], 1e-9) {
            Err(CoreError::State { field, .. }) => assert_eq!(field, "t[1]"),
            other => panic!("{other:?}"),
        }
    }
}
