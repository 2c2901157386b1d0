//! The REMUS's sensors on its state [x, z, theta, u, w, q]: the generic
//! [`crate::processes::sensing`] process with this vehicle's defaults.

pub use crate::processes::sensing::{self, SensingConfig, Sensors};

/// The REMUS's sensors, off by default. The values are typical of the sensors such a
/// vehicle carries ([CHOICE], each a round figure of its class, not a datasheet):
/// - x: along-track position from dead reckoning, 0.1 m noise at 1 Hz;
/// - z: a pressure depth sensor, 0.02 m noise, 0.02 m bias, at 10 Hz;
/// - theta: an AHRS, 0.005 rad (0.3 degree) noise and bias, at 50 Hz;
/// - u, w: a Doppler velocity log, 0.01 m/s noise at 5 Hz, 0.1 s late;
/// - q: a MEMS gyro, 0.002 rad/s noise and bias, drifting 1e-4 rad/s per sqrt(s), at 100 Hz.
///
/// The estimator smooths the velocities (0.2 s) and the rate (0.05 s) and passes the
/// positions and the pitch through, so the controllers' errors are not delayed further.
pub fn default_sensing() -> SensingConfig<6> {
    SensingConfig {
        enabled: false,
        noise_std: [0.1, 0.02, 0.005, 0.01, 0.01, 0.002],
        bias_std: [0.0, 0.02, 0.005, 0.0, 0.0, 0.002],
        bias_drift: [0.0, 0.0, 0.0, 0.0, 0.0, 1e-4],
        delay: [0.0, 0.0, 0.0, 0.1, 0.1, 0.0],
        sample_period: [1.0, 0.1, 0.02, 0.2, 0.2, 0.01],
        filter_time_constant: [0.0, 0.0, 0.0, 0.2, 0.2, 0.05],
    }
}
