//! Paper B's ROV coefficients (EQUATIONS.md B.1) and the per-coefficient multipliers
//! that turn the nominal model into the simulated plant.

use serde::{Deserialize, Serialize};

/// Physical parameters of the 4-DOF ROV (surge, sway, heave, yaw), body frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RovParams {
    /// Diagonal of M (rigid body plus added mass) [kg, kg, kg, kg m^2]. Default (80, 80, 100, 8).
    pub mass: [f64; 4],
    /// Quadratic damping c_i of h_i = c_i v_i |v_i| [kg/m (x3), kg m^2]. Default (125, 175, 250, 12.5).
    pub quadratic_damping: [f64; 4],
    /// Linear damping l_i added to h_i as l_i v_i [kg/s (x3), kg m^2/s]. Default 0 (not in Paper B).
    pub linear_damping: [f64; 4],
    /// Include the Coriolis/centripetal term k(v) of B.1 (Fossen, diagonal M). Default true.
    pub coriolis: bool,
}

impl Default for RovParams {
    fn default() -> Self {
        Self {
            mass: [80.0, 80.0, 100.0, 8.0],
            quadratic_damping: [125.0, 175.0, 250.0, 12.5],
            linear_damping: [0.0; 4],
            coriolis: true,
        }
    }
}

/// Dimensionless multipliers of [`RovParams`] (1 = nominal) building the true plant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RovScales {
    /// Multipliers of `mass`. Default 1.
    pub mass: [f64; 4],
    /// Multipliers of `quadratic_damping`. Default 1.
    pub quadratic_damping: [f64; 4],
    /// Multipliers of `linear_damping`. Default 1.
    pub linear_damping: [f64; 4],
}

impl Default for RovScales {
    fn default() -> Self {
        Self {
            mass: [1.0; 4],
            quadratic_damping: [1.0; 4],
            linear_damping: [1.0; 4],
        }
    }
}

impl RovScales {
    /// The three multiplier groups with their key names, in draw order.
    pub fn groups_mut(&mut self) -> [(&'static str, &mut [f64; 4]); 3] {
        [
            ("mass", &mut self.mass),
            ("quadratic_damping", &mut self.quadratic_damping),
            ("linear_damping", &mut self.linear_damping),
        ]
    }

    /// The three multiplier groups with their key names.
    pub fn groups(&self) -> [(&'static str, &[f64; 4]); 3] {
        [
            ("mass", &self.mass),
            ("quadratic_damping", &self.quadratic_damping),
            ("linear_damping", &self.linear_damping),
        ]
    }
}

impl RovParams {
    /// The parameters multiplied by `s`, coefficient by coefficient.
    pub fn scaled(&self, s: &RovScales) -> Self {
        let mul = |a: [f64; 4], b: [f64; 4]| std::array::from_fn(|i| a[i] * b[i]);
        Self {
            mass: mul(self.mass, s.mass),
            quadratic_damping: mul(self.quadratic_damping, s.quadratic_damping),
            linear_damping: mul(self.linear_damping, s.linear_damping),
            coriolis: self.coriolis,
        }
    }
}
