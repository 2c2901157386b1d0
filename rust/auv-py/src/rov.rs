//! `ROVPositioning-v0` bindings: the single env, the batch and the standalone base-controller run.

use auv_core::rov::{RovEnv, RovTask};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::to_py_err;
use crate::native::{batch_class, single_env_class};
use crate::simulate::simulate_function;

single_env_class!(PyRovEnv, "RovEnv", RovEnv);
batch_class!(PyRovBatch, "RovBatch", RovEnv);

simulate_function!(
    /// Runs the configured ROV base controller alone for `steps` physics steps of the
    /// first episode of master seed `seed`; returns 1 kHz series as arrays.
    simulate_rov,
    RovTask,
    |col, d| {
        d.set_item("time", col(&|s| s.time))?;
        for (i, name) in ["x", "y", "z", "psi", "vx", "vy", "vz", "wz"].iter().enumerate() {
            d.set_item(*name, col(&|s| s.state[i]))?;
        }
        for (i, name) in ["x", "y", "z", "psi"].iter().enumerate() {
            d.set_item(format!("{name}_ref"), col(&|s| s.pose_ref[i]))?;
            d.set_item(format!("tau_{name}"), col(&|s| s.record.tau_command[i]))?;
            d.set_item(format!("tau_applied_{name}"), col(&|s| s.record.tau_applied[i]))?;
            d.set_item(format!("disturbance_{name}"), col(&|s| s.record.disturbance[i]))?;
            d.set_item(format!("base_{name}"), col(&|s| s.terms.total[i]))?;
            d.set_item(format!("fuzzy_{name}"), col(&|s| s.terms.fuzzy[i]))?;
            d.set_item(format!("switching_{name}"), col(&|s| s.terms.switching[i]))?;
            d.set_item(format!("s_{name}"), col(&|s| s.terms.s[i]))?;
        }
        for j in 0..8 {
            d.set_item(format!("u{}", j + 1), col(&|s| s.record.thrust_command[j]))?;
            d.set_item(format!("thrust{}", j + 1), col(&|s| s.record.thrust_applied[j]))?;
        }
        d.set_item("command_change", col(&|s| s.record.command_change))?;
        d.set_item("channels_in_band", col(&|s| f64::from(s.record.channels_in_band)))?;
    }
);
