//! REMUS 100 vertical-plane coefficients (Prestero 2001, as used by Paper A) and the
//! per-coefficient multipliers that turn the nominal model into an uncertain plant.
//!
//! Both structs are generated from one list so their fields can never drift apart.
//! Signs follow Prestero's convention: hydrodynamic derivatives are forces on the
//! right-hand side, so added masses and drag coefficients are negative.

use serde::{Deserialize, Serialize};

macro_rules! remus_coefficients {
    ($( $(#[doc = $doc:literal])* $name:ident = $default:expr ),+ $(,)?) => {
        /// Physical parameters of the REMUS vertical-plane model (EQUATIONS.md A.1, C.1).
        #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct RemusParams {
            $( $(#[doc = $doc])* pub $name: f64, )+
            /// Add the rigid-body/added-mass Coriolis terms that Paper A's design model
            /// drops: `(X_wq - m) w q + X_qq q^2` in surge and `m u q` in heave (A.3).
            pub coriolis: bool,
        }

        impl Default for RemusParams {
            fn default() -> Self {
                Self { $( $name: $default, )+ coriolis: true }
            }
        }

        /// Dimensionless multipliers applied coefficient by coefficient to
        /// [`RemusParams`] to build the simulated ("true") plant. 1.0 is the nominal model.
        #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct PlantScales {
            $( #[doc = concat!("Multiplier of `", stringify!($name), "` (1 = nominal).")] pub $name: f64, )+
        }

        impl Default for PlantScales {
            fn default() -> Self {
                Self { $( $name: 1.0, )+ }
            }
        }

        impl PlantScales {
            /// Names and values of every multiplier, in declaration order.
            pub fn entries(&self) -> Vec<(&'static str, f64)> {
                vec![ $( (stringify!($name), self.$name), )+ ]
            }

            /// Mutable access to every multiplier, in declaration order.
            pub fn entries_mut(&mut self) -> Vec<(&'static str, &mut f64)> {
                vec![ $( (stringify!($name), &mut self.$name), )+ ]
            }
        }

        impl RemusParams {
            /// Names and values of every coefficient, in declaration order.
            pub fn entries(&self) -> Vec<(&'static str, f64)> {
                vec![ $( (stringify!($name), self.$name), )+ ]
            }

            /// The coefficients multiplied by `scales`, coefficient by coefficient.
            pub fn scaled(&self, scales: &PlantScales) -> RemusParams {
                RemusParams { $( $name: self.$name * scales.$name, )+ coriolis: self.coriolis }
            }
        }
    };
}

remus_coefficients! {
    /// Vehicle mass m [kg]; Paper A uses W/g = 299 N / 9.81 = 30.48 kg.
    mass = 30.48,
    /// Pitch moment of inertia I_y [kg m^2]; Paper A: 3.5.
    iy = 3.5,
    /// Surge added mass X_udot [kg].
    x_udot = -0.93,
    /// Heave added mass Z_wdot [kg].
    z_wdot = -35.5,
    /// Heave-pitch added mass Z_qdot = M_wdot [kg m/rad]; one value keeps M symmetric.
    z_qdot = -1.93,
    /// Pitch added inertia M_qdot [kg m^2/rad].
    m_qdot = -4.88,
    /// Axial drag X_u|u| [kg/m].
    x_uu = -1.62,
    /// Heave cross-flow drag Z_w|w| [kg/m] (-131; Prestero's -1310 for Y_vv is the suspect value).
    z_ww = -131.0,
    /// Heave drag from pitch rate Z_q|q| [kg m/rad^2].
    z_qq = -0.632,
    /// Body and fin lift Z_uw [kg/m].
    z_uw = -28.6,
    /// Added-mass cross term and fin lift Z_uq [kg/rad].
    z_uq = -5.22,
    /// Pitch moment from heave cross-flow M_w|w| [kg].
    m_ww = 3.18,
    /// Pitch cross-flow drag M_q|q| [kg m^2/rad^2].
    m_qq = -188.0,
    /// Munk moment and fin lift M_uw [kg] (destabilising).
    m_uw = 24.0,
    /// Added-mass cross term and fin lift M_uq [kg m/rad].
    m_uq = -2.0,
    /// Surge added-mass Coriolis term X_wq [kg/rad]; used only when `coriolis` is on.
    x_wq = -35.5,
    /// Surge added-mass Coriolis term X_qq [kg m/rad]; used only when `coriolis` is on.
    x_qq = -1.93,
}

/// Coefficients that are not rigid-body properties: what Paper A's +20 % applies to.
pub fn is_hydrodynamic(name: &str) -> bool {
    !matches!(name, "mass" | "iy")
}
