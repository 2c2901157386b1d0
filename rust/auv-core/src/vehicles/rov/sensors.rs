//! The ROV's sensors on its state [x, y, z, psi, v_x, v_y, v_z, w_z]: the generic
//! [`crate::processes::sensing`] process with this vehicle's defaults.

pub use crate::processes::sensing::{self, SensingConfig, Sensors};

/// The ROV's sensors, off by default. The values are typical of the sensors such a
/// vehicle carries ([CHOICE], each a round figure of its class, not a datasheet):
/// - x, y: an acoustic (USBL) position fix, 0.05 m noise and bias at 2 Hz, 0.2 s late;
/// - z: a pressure depth sensor, 0.02 m noise and bias at 10 Hz;
/// - psi: a compass, 0.01 rad (0.6 degree) noise and bias at 10 Hz;
/// - v_x, v_y, v_z: a Doppler velocity log, 0.01 m/s noise at 5 Hz, 0.1 s late;
/// - w_z: a MEMS gyro, 0.002 rad/s noise and bias, drifting 1e-4 rad/s per sqrt(s), at 100 Hz.
///
/// The estimator smooths the velocities (0.2 s) and the rate (0.05 s) and passes the
/// pose through, so the controllers' errors are not delayed further.
pub fn default_sensing() -> SensingConfig<8> {
    SensingConfig {
        enabled: false,
        noise_std: [0.05, 0.05, 0.02, 0.01, 0.01, 0.01, 0.01, 0.002],
        bias_std: [0.05, 0.05, 0.02, 0.01, 0.0, 0.0, 0.0, 0.002],
        bias_drift: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1e-4],
        delay: [0.2, 0.2, 0.0, 0.0, 0.1, 0.1, 0.1, 0.0],
        sample_period: [0.5, 0.5, 0.1, 0.1, 0.2, 0.2, 0.2, 0.01],
        filter_time_constant: [0.0, 0.0, 0.0, 0.0, 0.2, 0.2, 0.2, 0.05],
    }
}
