//! Tuned presets of the classical controllers: `base_controller = "<name>-tuned"`
//! stands for a base controller with gains found on a validation suite by
//! `python -m training.tune_classical`, which writes `presets/tuned.json` (with each
//! preset's provenance: suite, objective, trials, seed, date). The file is compiled in.

use serde_json::Value;

use crate::error::{CoreError, CoreResult};

/// The presets file: `{family: {"<name>-tuned": {"base_controller", "controller", "provenance"}}}`.
pub const TUNED_JSON: &str = include_str!("../presets/tuned.json");

/// The names of `family`'s tuned presets (`"Depth"`, `"Rov"`), sorted.
pub fn tuned_names(family: &str) -> Vec<String> {
    let all: Value = serde_json::from_str(TUNED_JSON).unwrap_or(Value::Null);
    let mut names: Vec<String> = all
        .get(family)
        .and_then(Value::as_object)
        .map(|m| m.keys().cloned().collect())
        .unwrap_or_default();
    names.sort();
    names
}

/// `overrides` with a tuned `base_controller` expanded: the preset's base controller
/// and `controller` section go underneath, and the user's own keys (gains included)
/// still win. Anything else passes unchanged.
pub fn expand(family: &str, overrides: Value) -> CoreResult<Value> {
    let name = match overrides.get("base_controller").and_then(Value::as_str) {
        Some(MPC) => return Ok(under(mpc_preset(family)?, overrides)),
        Some(name) if name.ends_with("-tuned") => name.to_string(),
        _ => return Ok(overrides),
    };
    let all: Value = serde_json::from_str(TUNED_JSON)
        .map_err(|e| CoreError::config("base_controller", format!("presets/tuned.json is not valid JSON: {e}")))?;
    let Some(entry) = all.get(family).and_then(|f| f.get(&name)) else {
        return Err(CoreError::config(
            "base_controller",
            format!("no tuned preset {name:?}; tuned presets: {:?}", tuned_names(family)),
        ));
    };
    let mut out = serde_json::Map::new();
    for key in ["base_controller", "controller", "mpc"] {
        if let Some(v) = entry.get(key) {
            out.insert(key.to_string(), v.clone());
        }
    }
    Ok(under(Value::Object(out), overrides))
}

/// `base_controller = "mpc"`: the model-predictive controller over the family's full
/// paper controller (computed torque with both compensators; AFSMC), at the default
/// planner budget with the causal planners' tail of 10 agent steps (selected on the
/// validation suites, BENCHMARKS.md). The env's `mpc` key sets any other planner.
pub const MPC: &str = "mpc";

/// The base controller under `base_controller = "mpc"`, per family.
fn mpc_preset(family: &str) -> CoreResult<Value> {
    let base = match family {
        "Depth" => "ct-aftc-dzc",
        "Rov" => "afsmc",
        other => return Err(CoreError::config("base_controller", format!("{other} has no MPC"))),
    };
    Ok(serde_json::json!({"base_controller": base, "mpc": {"tail": 10}}))
}

/// `preset` with the user's `overrides` (less `base_controller`) merged over it: the
/// user's own keys (gains, planner settings) win.
fn under(mut preset: Value, mut overrides: Value) -> Value {
    if let Some(obj) = overrides.as_object_mut() {
        obj.remove("base_controller");
    }
    crate::config::merge_values(&mut preset, overrides);
    preset
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_names_pass_and_unknown_tuned_names_are_named() {
        let plain = serde_json::json!({"base_controller": "ct", "controller": {"kp": 3.0}});
        assert_eq!(expand("Depth", plain.clone()).unwrap(), plain);
        let err = expand("Depth", serde_json::json!({"base_controller": "nope-tuned"})).unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "base_controller"));
    }
}
