//! Gyro calibration at boot (the paper: "required calibrations are
//! performed (for computing of sensors offsets)" before the scheduler
//! starts): the offsets are the mean of a window of samples taken while the
//! board is still, a window with motion is retried, and persistent motion
//! ends in a fault. The state machine is the core's
//! [`quadlab_core::flight::calibration`] (tested there, and taught by lesson
//! 22 with the same code); the sensor task feeds it one sample per 10 ms.

pub use quadlab_core::flight::calibration::{
    CalibrationConfig, CalibrationStatus, GyroCalibrator, apply_offsets,
};
