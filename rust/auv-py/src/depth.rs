//! `AUVDepth-v0` bindings: the single env, the batch and the standalone base-controller run.

use auv_core::depth::{DepthEnv, DepthTask};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::to_py_err;
use crate::native::{batch_class, single_env_class};
use crate::simulate::simulate_function;

single_env_class!(PyDepthEnv, "DepthEnv", DepthEnv);
batch_class!(PyDepthBatch, "DepthBatch", DepthEnv);

simulate_function!(
    /// Runs the configured base controller alone (zero residual) for `steps` physics
    /// steps of the first episode of master seed `seed`; returns 1 kHz series as arrays.
    simulate_base,
    DepthTask,
    |column, d| {
        d.set_item("time", column(&|s| s.time))?;
        d.set_item("depth_ref", column(&|s| s.depth_ref))?;
        for (i, name) in ["x", "depth", "pitch", "u", "w", "q"].iter().enumerate() {
            d.set_item(*name, column(&|s| s.state[i]))?;
        }
        for i in 0..3 {
            let n = i + 1;
            d.set_item(format!("tau{n}"), column(&|s| s.record.command[i]))?;
            d.set_item(format!("tau_applied{n}"), column(&|s| s.record.tau_applied[i]))?;
            d.set_item(format!("disturbance{n}"), column(&|s| s.record.disturbance[i]))?;
            d.set_item(format!("tau_ct{n}"), column(&|s| s.terms.computed_torque[i]))?;
            d.set_item(format!("tau_f{n}"), column(&|s| s.terms.tau_f[i]))?;
            d.set_item(format!("b_minus_hat{n}"), column(&|s| s.terms.b_minus_hat[i]))?;
            d.set_item(format!("b_plus_hat{n}"), column(&|s| s.terms.b_plus_hat[i]))?;
        }
        d.set_item("y_f", column(&|s| s.terms.y_f))?;
        d.set_item("command_change", column(&|s| s.record.command_change))?;
        d.set_item("channels_in_band", column(&|s| f64::from(s.record.channels_in_band)))?;
    }
);
