//! Controllers: the fifth stage of the stabilizer. The paper (§IV, Fig. 7)
//! closes roll, pitch, yaw and altitude with one PID each, whose outputs are
//! the corrections the control mixer turns into motor commands. Besides that
//! angle → torque structure, [`AttitudeMode::Cascaded`] runs an angle P loop
//! that commands body rates to an inner rate PID (as most flight stacks do).

pub mod pid;

use nalgebra::Vector3;

use crate::flight::types::{Control, Setpoint, StateEstimate};
use crate::math;
use pid::{Pid, PidGains};

/// Attitude control structure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AttitudeMode {
    /// One PID per angle, angle → torque (the paper's structure).
    Angle,
    /// Angle P → body-rate setpoint → rate PID → torque.
    Cascaded,
}

impl AttitudeMode {
    /// `"angle"` or `"cascaded"`.
    pub fn name(self) -> &'static str {
        match self {
            AttitudeMode::Angle => "angle",
            AttitudeMode::Cascaded => "cascaded",
        }
    }

    /// Parses a name given by [`AttitudeMode::name`].
    pub fn from_name(name: &str) -> Option<AttitudeMode> {
        [AttitudeMode::Angle, AttitudeMode::Cascaded]
            .into_iter()
            .find(|m| m.name() == name)
    }
}

/// Controller settings. Torques in N m, thrust in N, angles in rad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig {
    /// Angle or cascaded attitude control.
    pub mode: AttitudeMode,
    /// Angle PIDs (roll, pitch, yaw): rad → N m in [`AttitudeMode::Angle`].
    pub angle: [PidGains; 3],
    /// Angle P gains \[1/s\] (rad → rad/s) of the cascaded outer loop.
    pub angle_to_rate_kp: [f64; 3],
    /// Rate PIDs (p, q, r): rad/s → N m of the cascaded inner loop.
    pub rate: [PidGains; 3],
    /// Largest rate setpoint of the cascaded outer loop [rad/s] (default 4).
    pub max_rate_rad_s: f64,
    /// Altitude PID: m → N (added to the hover thrust).
    pub altitude: PidGains,
    /// Whether altitude is controlled; otherwise the thrust is the hover
    /// thrust tilt-compensated (default true).
    pub altitude_enabled: bool,
    /// Torque limits (x, y, z) [N m].
    pub max_torque_n_m: [f64; 3],
    /// Hover thrust m g \[N\].
    pub hover_thrust_n: f64,
    /// Largest total thrust \[N\] (4 T_max).
    pub max_thrust_n: f64,
}

/// The controller with its PID states.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller {
    config: ControllerConfig,
    angle: [Pid; 3],
    rate: [Pid; 3],
    altitude: Pid,
    /// Continuous (unwrapped) yaw measurement, so ±π crossings do not kick D.
    yaw_unwrapped: Option<f64>,
}

/// Wraps an angle to (−π, π] \[rad\].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = 2.0 * core::f64::consts::PI;
    let w = a - two_pi * libm::floor((a + core::f64::consts::PI) / two_pi);
    if w <= -core::f64::consts::PI {
        w + two_pi
    } else {
        w
    }
}

impl Controller {
    /// A controller with `config`, its PIDs reset.
    pub fn new(config: ControllerConfig) -> Controller {
        let t = config.max_torque_n_m;
        let pid = |g: PidGains, lim: f64| Pid::new(g, -lim, lim);
        let dz_max = (config.max_thrust_n - config.hover_thrust_n).max(0.0);
        Controller {
            config,
            angle: [
                pid(config.angle[0], t[0]),
                pid(config.angle[1], t[1]),
                pid(config.angle[2], t[2]),
            ],
            rate: [
                pid(config.rate[0], t[0]),
                pid(config.rate[1], t[1]),
                pid(config.rate[2], t[2]),
            ],
            altitude: Pid::new(config.altitude, -config.hover_thrust_n, dz_max),
            yaw_unwrapped: None,
        }
    }

    /// The settings.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// Clears every PID (on disarm).
    pub fn reset(&mut self) {
        for p in self.angle.iter_mut().chain(self.rate.iter_mut()) {
            p.reset();
        }
        self.altitude.reset();
        self.yaw_unwrapped = None;
    }

    /// Bumpless start from `estimate` towards `setpoint`: every PID is preset
    /// so that, at zero error, it outputs what is in effect (zero torque,
    /// hover thrust), and D does not jump.
    pub fn reset_bumpless(&mut self, setpoint: &Setpoint, estimate: &StateEstimate) {
        for i in 0..3 {
            self.angle[i].reset_bumpless(estimate.euler_rad[i], estimate.euler_rad[i], 0.0);
            self.rate[i].reset_bumpless(
                estimate.body_rates_rad_s[i],
                estimate.body_rates_rad_s[i],
                0.0,
            );
        }
        self.altitude
            .reset_bumpless(setpoint.altitude_m, setpoint.altitude_m, 0.0);
        self.yaw_unwrapped = Some(estimate.euler_rad.z);
    }

    /// One update of `dt_s` \[s\]: torques and thrust for `setpoint` given `estimate`.
    pub fn update(&mut self, setpoint: &Setpoint, estimate: &StateEstimate, dt_s: f64) -> Control {
        let c = self.config;
        // Yaw: continuous measurement, error wrapped to (−π, π].
        let yaw = match self.yaw_unwrapped {
            Some(prev) => prev + wrap_angle(estimate.euler_rad.z - prev),
            None => estimate.euler_rad.z,
        };
        self.yaw_unwrapped = Some(yaw);
        let measured = Vector3::new(estimate.euler_rad.x, estimate.euler_rad.y, yaw);
        let reference = Vector3::new(
            setpoint.euler_rad.x,
            setpoint.euler_rad.y,
            yaw + wrap_angle(setpoint.euler_rad.z - yaw),
        );
        let rates = estimate.body_rates_rad_s;
        let mut torque = Vector3::zeros();
        for i in 0..3 {
            torque[i] = match c.mode {
                AttitudeMode::Angle => {
                    self.angle[i].update_with_rate(reference[i], measured[i], rates[i], dt_s)
                }
                AttitudeMode::Cascaded => {
                    let rate_ref = crate::math::clamp(
                        c.angle_to_rate_kp[i] * (reference[i] - measured[i]),
                        -c.max_rate_rad_s,
                        c.max_rate_rad_s,
                    );
                    self.rate[i].update(rate_ref, rates[i], dt_s)
                }
            };
        }
        let tilt = (math::sin_cos(estimate.euler_rad.x).1 * math::sin_cos(estimate.euler_rad.y).1)
            .max(0.5);
        let collective = if c.altitude_enabled {
            c.hover_thrust_n
                + self.altitude.update_with_rate(
                    setpoint.altitude_m,
                    estimate.altitude_m,
                    estimate.vertical_velocity_m_s,
                    dt_s,
                )
        } else {
            c.hover_thrust_n
        };
        Control {
            thrust_n: crate::math::clamp(collective / tilt, 0.0, c.max_thrust_n),
            torque_in_body_n_m: torque,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_range() {
        let pi = core::f64::consts::PI;
        for (a, w) in [
            (0.0, 0.0),
            (pi, pi),
            (-pi, pi),
            (3.0 * pi, pi),
            (0.5 - 2.0 * pi, 0.5),
        ] {
            // One subtraction of a multiple of 2π: a few ulp of 10.
            assert!((wrap_angle(a) - w).abs() < 1e-14, "{a} → {}", wrap_angle(a));
        }
    }
}
