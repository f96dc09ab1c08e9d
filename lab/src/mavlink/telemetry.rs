//! The vehicle's telemetry as MAVLink messages, and the MAVLink mode and
//! attitude numbers as the lab's.
//!
//! **Frames.** The lab's body frame is x forward, y left, z up (and the
//! Earth frame z up); MAVLink's are FRD and NED. The change of frame is the
//! half turn about x, `S = diag(1, −1, −1)`, so for ZYX Euler angles
//! `R' = S R S` gives (φ, −θ, −ψ), body rates (p, −q, −r) and specific
//! forces (x, −y, −z). Roll keeps its sign (right side down is positive in
//! both).

use mavlink::dialects::common::{
    ATTITUDE_DATA, DISTANCE_SENSOR_DATA, HEARTBEAT_DATA, MavAutopilot, MavDistanceSensor,
    MavModeFlag, MavSensorOrientation, MavSeverity, MavState, MavSysStatusSensor, MavType,
    SCALED_IMU_DATA, SERVO_OUTPUT_RAW_DATA, STATUSTEXT_DATA, SYS_STATUS_DATA,
};
use quadlab_core::flight::protocol::{
    ControlMode, FailsafeCode, Telemetry, TextLevel, VehicleMode,
};

/// Standard gravity \[m/s²\] (MAVLink's milli-g).
const G0_M_S2: f32 = 9.806_65;

/// The HC-SR04's range reported in DISTANCE_SENSOR \[cm\] (2 cm to 4 m).
pub const SONAR_RANGE_CM: (u16, u16) = (2, 400);

/// The MAVLink `custom_mode` of a lab control mode: 1 manual, 2 single
/// axis, 3 square wave (0 is "none": no telemetry yet).
pub fn custom_mode(mode: ControlMode) -> u32 {
    match mode {
        ControlMode::Manual => 1,
        ControlMode::SingleAxis => 2,
        ControlMode::SquareWave => 3,
    }
}

/// The lab control mode of a MAVLink `custom_mode`, if it is one.
pub fn control_mode(custom_mode: u32) -> Option<ControlMode> {
    match custom_mode {
        1 => Some(ControlMode::Manual),
        2 => Some(ControlMode::SingleAxis),
        3 => Some(ControlMode::SquareWave),
        _ => None,
    }
}

/// Roll φ \[rad\] of an attitude quaternion `[w, x, y, z]` (FRD to NED, as
/// SET_ATTITUDE_TARGET sends it), or `None` if it is not finite or has no
/// length. The quaternion need not be normalised.
pub fn roll_from_quaternion(q: [f32; 4]) -> Option<f32> {
    let [w, x, y, z] = q.map(f64::from);
    let norm2 = w * w + x * x + y * y + z * z;
    if !norm2.is_finite() || norm2 < 1e-6 {
        return None;
    }
    // ZYX roll: atan2(2(wx + yz), w² − x² − y² + z²), unnormalised form.
    let roll = (2.0 * (w * x + y * z)).atan2(w * w - x * x - y * y + z * z);
    Some(roll as f32)
}

/// The angle in (−π, π].
fn wrap_pi(angle_rad: f32) -> f32 {
    let pi = core::f32::consts::PI;
    if angle_rad > -pi && angle_rad <= pi {
        return angle_rad;
    }
    let a = (angle_rad + pi).rem_euclid(2.0 * pi) - pi;
    if a <= -pi { a + 2.0 * pi } else { a }
}

/// A value rounded into an `i16`.
fn to_i16(v: f32) -> i16 {
    if v.is_finite() {
        v.round().clamp(f32::from(i16::MIN), f32::from(i16::MAX)) as i16
    } else {
        0
    }
}

/// ATTITUDE: the vehicle's estimate, in MAVLink's frames.
pub fn attitude(t: &Telemetry) -> ATTITUDE_DATA {
    let [roll, pitch, yaw] = t.euler_rad;
    let [p, q, r] = t.body_rates_rad_s;
    ATTITUDE_DATA {
        time_boot_ms: t.time_ms,
        roll,
        pitch: -pitch,
        yaw: wrap_pi(-yaw),
        rollspeed: p,
        pitchspeed: -q,
        yawspeed: -r,
    }
}

/// SCALED_IMU: the raw IMU sample, FRD, in milli-g and milli-rad/s (no
/// magnetometer: zeros).
pub fn scaled_imu(t: &Telemetry) -> SCALED_IMU_DATA {
    let [ax, ay, az] = t.accel_m_s2.map(|a| a / G0_M_S2 * 1000.0);
    let [gx, gy, gz] = t.gyro_rad_s.map(|g| g * 1000.0);
    SCALED_IMU_DATA {
        time_boot_ms: t.time_ms,
        xacc: to_i16(ax),
        yacc: to_i16(-ay),
        zacc: to_i16(-az),
        xgyro: to_i16(gx),
        ygyro: to_i16(-gy),
        zgyro: to_i16(-gz),
        ..SCALED_IMU_DATA::default()
    }
}

/// A motor command \[%\] as an ESC pulse \[µs\]: 0 % → 1000, 100 % → 2000.
pub fn motor_pulse_us(pct: f32) -> u16 {
    let pct = if pct.is_finite() {
        pct.clamp(0.0, 100.0)
    } else {
        0.0
    };
    (1000.0 + 10.0 * pct).round() as u16
}

/// SERVO_OUTPUT_RAW: motors 1–4 on servos 1–4 (1000–2000 µs), 5–16 unused (0).
pub fn servo_output_raw(t: &Telemetry) -> SERVO_OUTPUT_RAW_DATA {
    let [m1, m2, m3, m4] = t.motors_pct.map(motor_pulse_us);
    SERVO_OUTPUT_RAW_DATA {
        time_usec: t.time_ms.wrapping_mul(1000),
        servo1_raw: m1,
        servo2_raw: m2,
        servo3_raw: m3,
        servo4_raw: m4,
        ..SERVO_OUTPUT_RAW_DATA::default()
    }
}

/// DISTANCE_SENSOR: the HC-SR04 looking down, reporting the vehicle's
/// height estimate \[cm\] (which the sonar feeds).
pub fn distance_sensor(t: &Telemetry) -> DISTANCE_SENSOR_DATA {
    let cm = if t.height_m.is_finite() {
        (t.height_m * 100.0).round().clamp(0.0, f32::from(u16::MAX)) as u16
    } else {
        0
    };
    DISTANCE_SENSOR_DATA {
        time_boot_ms: t.time_ms,
        min_distance: SONAR_RANGE_CM.0,
        max_distance: SONAR_RANGE_CM.1,
        current_distance: cm,
        mavtype: MavDistanceSensor::MAV_DISTANCE_SENSOR_ULTRASOUND,
        id: 0,
        orientation: MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_270,
        covariance: u8::MAX,
        ..DISTANCE_SENSOR_DATA::default()
    }
}

/// HEARTBEAT from the last telemetry (`None`: none yet): a generic
/// quadrotor; SAFETY_ARMED while armed; CUSTOM_MODE_ENABLED always, with
/// the lab mode as `custom_mode`; CRITICAL in failsafe, EMERGENCY with the
/// emergency stop latched, ACTIVE armed, STANDBY disarmed, BOOT before any
/// telemetry.
pub fn heartbeat(t: Option<&Telemetry>) -> HEARTBEAT_DATA {
    let mut base_mode = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
    let (custom, status) = match t {
        None => (0, MavState::MAV_STATE_BOOT),
        Some(t) => {
            if t.armed {
                base_mode |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
            }
            let status = match t.mode {
                VehicleMode::Failsafe => MavState::MAV_STATE_CRITICAL,
                VehicleMode::EmergencyStop => MavState::MAV_STATE_EMERGENCY,
                _ if t.armed => MavState::MAV_STATE_ACTIVE,
                _ => MavState::MAV_STATE_STANDBY,
            };
            (custom_mode(t.control_mode), status)
        }
    };
    HEARTBEAT_DATA {
        custom_mode: custom,
        mavtype: MavType::MAV_TYPE_QUADROTOR,
        autopilot: MavAutopilot::MAV_AUTOPILOT_GENERIC,
        base_mode,
        system_status: status,
        ..HEARTBEAT_DATA::default()
    }
}

/// Link counters for SYS_STATUS.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinkHealth {
    /// Fraction of the vehicle's telemetry frames lost on the lab link, 0–1.
    pub telemetry_loss: f64,
    /// Bad frames on the lab link (the bridge's decoder).
    pub lab_link_errors: u64,
    /// MAVLink datagrams rejected (garbage, truncated, bad CRC).
    pub mavlink_rejected: u64,
}

fn sat_u16(v: u64) -> u16 {
    u16::try_from(v).unwrap_or(u16::MAX)
}

/// SYS_STATUS: gyro, accelerometer, attitude stabilization and motor
/// outputs present and enabled; the sensors unhealthy on a sensor timeout;
/// no battery (unknown); `drop_rate_comm` the lab link's telemetry loss
/// \[c%\], `errors_comm` its bad frames; `errors_count1`–`3` the vehicle's
/// CRC, framing and malformed-frame counters, `errors_count4` the MAVLink
/// datagrams the bridge rejected.
pub fn sys_status(t: &Telemetry, health: &LinkHealth) -> SYS_STATUS_DATA {
    let sensors = MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_GYRO
        | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_ACCEL
        | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
        | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS;
    let mut healthy = sensors;
    if t.failsafe == FailsafeCode::SensorTimeout {
        healthy.remove(
            MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_GYRO
                | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_ACCEL,
        );
    }
    let loss = (health.telemetry_loss.clamp(0.0, 1.0) * 10_000.0).round() as u16;
    SYS_STATUS_DATA {
        onboard_control_sensors_present: sensors,
        onboard_control_sensors_enabled: sensors,
        onboard_control_sensors_health: healthy,
        load: 0,
        voltage_battery: u16::MAX,
        current_battery: -1,
        drop_rate_comm: loss,
        errors_comm: sat_u16(health.lab_link_errors),
        errors_count1: sat_u16(u64::from(t.errors.crc)),
        errors_count2: sat_u16(u64::from(t.errors.framing)),
        errors_count3: sat_u16(u64::from(t.errors.malformed)),
        errors_count4: sat_u16(health.mavlink_rejected),
        battery_remaining: -1,
        ..SYS_STATUS_DATA::default()
    }
}

/// The MAVLink severity of a lab log level.
pub fn severity(level: TextLevel) -> MavSeverity {
    match level {
        TextLevel::Info => MavSeverity::MAV_SEVERITY_INFO,
        TextLevel::Warning => MavSeverity::MAV_SEVERITY_WARNING,
        TextLevel::Error => MavSeverity::MAV_SEVERITY_ERROR,
    }
}

/// Bytes of text in one STATUSTEXT.
pub const STATUSTEXT_LEN: usize = 50;

/// STATUSTEXT of `text`: one message if it fits in 50 bytes (`id` 0), else
/// chunks of 50 bytes cut at character boundaries with `id` and
/// `chunk_seq` set (MAVLink 2's long texts; the last chunk is shorter, an
/// empty one if need be). At most 8 chunks: the rest is cut.
pub fn statustexts(severity: MavSeverity, text: &str, id: u16) -> Vec<STATUSTEXT_DATA> {
    let mut chunks = Vec::new();
    let mut rest = text;
    loop {
        let mut end = rest.len().min(STATUSTEXT_LEN);
        while !rest.is_char_boundary(end) {
            end -= 1;
        }
        let (chunk, tail) = rest.split_at(end);
        chunks.push(STATUSTEXT_DATA {
            severity,
            text: chunk.into(),
            id: 0,
            chunk_seq: chunks.len() as u8,
        });
        rest = tail;
        // A chunk shorter than 50 bytes ends the text.
        if chunk.len() < STATUSTEXT_LEN || chunks.len() == 8 {
            break;
        }
    }
    if chunks.len() > 1 {
        for c in chunks.iter_mut() {
            c.id = id;
        }
    }
    chunks
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadlab_core::flight::protocol::{ErrorCounters, VehicleLink};

    fn telemetry() -> Telemetry {
        Telemetry {
            seq: 1,
            time_ms: 1234,
            euler_rad: [0.1, 0.2, 0.3],
            body_rates_rad_s: [0.01, 0.02, 0.03],
            gyro_rad_s: [0.5, -0.25, 0.125],
            accel_m_s2: [0.0, 0.0, 9.806_65],
            height_m: 1.234,
            reference_roll_rad: 0.0,
            motors_pct: [0.0, 50.0, 100.0, 150.0],
            mode: VehicleMode::SingleAxis,
            control_mode: ControlMode::SingleAxis,
            armed: true,
            failsafe: FailsafeCode::None,
            link: VehicleLink::Alive,
            errors: ErrorCounters::default(),
        }
    }

    #[test]
    fn attitude_and_imu_are_in_frd() {
        let t = telemetry();
        let a = attitude(&t);
        assert_eq!((a.roll, a.pitch, a.yaw), (0.1, -0.2, -0.3));
        assert_eq!(
            (a.rollspeed, a.pitchspeed, a.yawspeed),
            (0.01, -0.02, -0.03)
        );
        let imu = scaled_imu(&t);
        // At rest the accelerometer reads +1 g up, which is −1000 mG in FRD.
        assert_eq!((imu.xacc, imu.yacc, imu.zacc), (0, 0, -1000));
        assert_eq!((imu.xgyro, imu.ygyro, imu.zgyro), (500, 250, -125));
        assert_eq!(distance_sensor(&t).current_distance, 123);
        let s = servo_output_raw(&t);
        assert_eq!(
            [s.servo1_raw, s.servo2_raw, s.servo3_raw, s.servo4_raw],
            [1000, 1500, 2000, 2000]
        );
        assert_eq!(motor_pulse_us(f32::NAN), 1000);
    }

    #[test]
    fn heartbeat_flags_follow_the_vehicle() {
        let mut t = telemetry();
        let hb = heartbeat(Some(&t));
        assert_eq!(hb.custom_mode, 2);
        assert!(
            hb.base_mode
                .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED)
        );
        assert!(
            hb.base_mode
                .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
        );
        assert_eq!(hb.system_status, MavState::MAV_STATE_ACTIVE);
        t.armed = false;
        t.mode = VehicleMode::Failsafe;
        t.failsafe = FailsafeCode::LinkLost;
        let hb = heartbeat(Some(&t));
        assert!(
            !hb.base_mode
                .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED)
        );
        assert_eq!(hb.system_status, MavState::MAV_STATE_CRITICAL);
        assert_eq!(heartbeat(None).custom_mode, 0);
        for m in [
            ControlMode::Manual,
            ControlMode::SingleAxis,
            ControlMode::SquareWave,
        ] {
            assert_eq!(control_mode(custom_mode(m)), Some(m));
        }
        assert_eq!(control_mode(0), None);
    }

    #[test]
    fn quaternion_roll() {
        let half = 10f32.to_radians() / 2.0;
        let q = [half.cos(), half.sin(), 0.0, 0.0];
        let Some(roll) = roll_from_quaternion(q) else {
            panic!()
        };
        // f32 trigonometry: well within a microradian.
        assert!((roll - 10f32.to_radians()).abs() < 1e-6, "{roll}");
        // Unnormalised, the same.
        let Some(again) = roll_from_quaternion(q.map(|c| 3.0 * c)) else {
            panic!()
        };
        assert!((again - roll).abs() < 1e-6);
        assert_eq!(roll_from_quaternion([0.0; 4]), None);
        assert_eq!(roll_from_quaternion([f32::NAN, 0.0, 0.0, 0.0]), None);
        let one = statustexts(MavSeverity::MAV_SEVERITY_INFO, "hello", 7);
        assert_eq!((one.len(), one[0].id), (1, 0));
        // 40 two-byte characters: 50 bytes, then 30, in two chunks of id 7.
        let long = statustexts(MavSeverity::MAV_SEVERITY_INFO, &"é".repeat(40), 7);
        let parts: Vec<(usize, u16, u8)> = long
            .iter()
            .map(|c| (c.text.to_str().map_or(99, str::len), c.id, c.chunk_seq))
            .collect();
        assert_eq!(parts, [(50, 7, 0), (30, 7, 1)]);
        // Exactly 50 bytes: an empty last chunk says it ended.
        assert_eq!(
            statustexts(MavSeverity::MAV_SEVERITY_INFO, &"a".repeat(50), 1).len(),
            2
        );
    }
}
