//! A discrete PID controller, the paper's "PID Controller" blocks (§IV, Fig. 7).
//!
//! `u = Kp (b r − y) + I − D`, with
//! - **derivative on the measurement** (not on the error, so a reference
//!   step gives no derivative kick), low-pass filtered with time constant
//!   `Tf`: `D = Kd s/(1 + Tf s) · y`, discretised by backward Euler. When the
//!   measured rate is available (a gyro), [`Pid::update_with_rate`] filters
//!   it instead of differencing y;
//! - **anti-windup by clamping (conditional integration)**: the integral
//!   does not grow while the output is saturated in the direction the error
//!   pushes, and it is kept inside the output limits;
//! - **output limits** `[output_min, output_max]`;
//! - **bumpless reset**: [`Pid::reset_bumpless`] presets the integral so that
//!   the next output equals the output in effect (e.g. on switching from
//!   manual to automatic), and remembers the measurement so the derivative
//!   does not jump;
//! - a setpoint weight `b` on the proportional term (1 by default: plain PID);
//! - an optional first-order **reference prefilter** of time constant `Tr`
//!   (0 by default). With integral action on a plant that needs no steady
//!   input (an attitude axis: a double integrator), ∫e dt must come back to
//!   zero after a step, so the output *must* overshoot by as much area as it
//!   lagged during the rise; a smoother reference keeps that area small.

/// PID gains. No invariant, so the fields are public.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidGains {
    /// Proportional gain Kp (output unit per input unit).
    pub kp: f64,
    /// Integral gain Ki (output unit per input unit per second).
    pub ki: f64,
    /// Derivative gain Kd (output unit per input unit per second⁻¹).
    pub kd: f64,
    /// Derivative filter time constant Tf \[s\] (default 0.02 s).
    pub derivative_filter_s: f64,
    /// Setpoint weight b on the proportional term (default 1).
    pub setpoint_weight: f64,
    /// Reference prefilter time constant Tr \[s\] (default 0: none).
    pub setpoint_filter_s: f64,
}

impl Default for PidGains {
    /// All gains 0, Tf = 0.02 s, b = 1.
    fn default() -> Self {
        PidGains {
            kp: 0.0,
            ki: 0.0,
            kd: 0.0,
            derivative_filter_s: 0.02,
            setpoint_weight: 1.0,
            setpoint_filter_s: 0.0,
        }
    }
}

/// A PID controller with its state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pid {
    /// Gains.
    pub gains: PidGains,
    output_min: f64,
    output_max: f64,
    integral: f64,
    derivative: f64,
    prev_measurement: Option<f64>,
    filtered_setpoint: Option<f64>,
    saturated: bool,
}

impl Pid {
    /// A controller with `gains` and output limits `[output_min, output_max]`
    /// (swapped if given in the wrong order).
    pub fn new(gains: PidGains, output_min: f64, output_max: f64) -> Pid {
        let (lo, hi) = if output_min <= output_max {
            (output_min, output_max)
        } else {
            (output_max, output_min)
        };
        Pid {
            gains,
            output_min: lo,
            output_max: hi,
            integral: 0.0,
            derivative: 0.0,
            prev_measurement: None,
            filtered_setpoint: None,
            saturated: false,
        }
    }

    /// Output limits (min, max).
    pub fn limits(&self) -> (f64, f64) {
        (self.output_min, self.output_max)
    }

    /// The integral term.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// Whether the last output was clamped.
    pub fn saturated(&self) -> bool {
        self.saturated
    }

    /// Clears the state (integral, derivative, memory).
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.derivative = 0.0;
        self.prev_measurement = None;
        self.filtered_setpoint = None;
        self.saturated = false;
    }

    /// Bumpless reset: the next update with error `setpoint − measurement`
    /// = 0 outputs `output_in_effect`.
    pub fn reset_bumpless(&mut self, setpoint: f64, measurement: f64, output_in_effect: f64) {
        self.derivative = 0.0;
        self.prev_measurement = Some(measurement);
        self.filtered_setpoint = Some(setpoint);
        let p = self.gains.kp * (self.gains.setpoint_weight * setpoint - measurement);
        self.integral = crate::math::clamp(output_in_effect - p, self.output_min, self.output_max);
        self.saturated = false;
    }

    /// One update of `dt_s` \[s\], differencing the measurement for D.
    pub fn update(&mut self, setpoint: f64, measurement: f64, dt_s: f64) -> f64 {
        let rate = match self.prev_measurement {
            Some(prev) if dt_s > 0.0 => (measurement - prev) / dt_s,
            _ => 0.0,
        };
        self.update_with_rate(setpoint, measurement, rate, dt_s)
    }

    /// One update of `dt_s` \[s\] with the measured rate dy/dt for D.
    pub fn update_with_rate(
        &mut self,
        setpoint: f64,
        measurement: f64,
        measurement_rate: f64,
        dt_s: f64,
    ) -> f64 {
        let g = self.gains;
        let dt = if dt_s.is_finite() && dt_s > 0.0 {
            dt_s
        } else {
            0.0
        };
        let tf = g.derivative_filter_s.max(0.0);
        // Backward Euler of D = Kd s/(1 + Tf s) y  with s y = rate.
        if tf + dt > 0.0 {
            self.derivative = (tf * self.derivative + g.kd * dt * measurement_rate) / (tf + dt);
        }
        self.prev_measurement = Some(measurement);
        let tr = g.setpoint_filter_s.max(0.0);
        let setpoint = match self.filtered_setpoint {
            Some(prev) if tr > 0.0 => prev + (setpoint - prev) * dt / (tr + dt),
            _ => setpoint,
        };
        self.filtered_setpoint = Some(setpoint);
        let error = setpoint - measurement;
        let p = g.kp * (g.setpoint_weight * setpoint - measurement);
        let candidate = self.integral + g.ki * error * dt;
        let unclamped = p + candidate - self.derivative;
        // Conditional integration: integrate unless that drives a saturated
        // output further into saturation.
        let winding_up = (unclamped > self.output_max && g.ki * error > 0.0)
            || (unclamped < self.output_min && g.ki * error < 0.0);
        if !winding_up {
            self.integral = crate::math::clamp(candidate, self.output_min, self.output_max);
        }
        let u = p + self.integral - self.derivative;
        let out = if u.is_nan() {
            0.0
        } else {
            crate::math::clamp(u, self.output_min, self.output_max)
        };
        self.saturated = out != u;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains(kp: f64, ki: f64, kd: f64) -> PidGains {
        PidGains {
            kp,
            ki,
            kd,
            ..PidGains::default()
        }
    }

    #[test]
    fn proportional_integral_and_limits() {
        let mut pid = Pid::new(gains(2.0, 1.0, 0.0), -10.0, 10.0);
        // First step: P = 2·1, I = 1·1·0.1.
        let u = pid.update(1.0, 0.0, 0.1);
        assert!((u - 2.1).abs() < 1e-15);
        let u = pid.update(1.0, 0.0, 0.1);
        assert!((u - 2.2).abs() < 1e-15);
        let u = pid.update(100.0, 0.0, 0.1);
        assert_eq!(u, 10.0);
        assert!(pid.saturated());
    }

    #[test]
    fn derivative_on_measurement_has_no_setpoint_kick() {
        let mut pid = Pid::new(gains(0.0, 0.0, 1.0), -1e9, 1e9);
        pid.update(0.0, 0.0, 0.01);
        // A setpoint step changes nothing in a pure D controller.
        assert_eq!(pid.update(5.0, 0.0, 0.01), 0.0);
        // A measurement ramp of 1/s settles to −Kd · 1 through the filter:
        // after 1 s = 50 Tf the filter error e^{−50·(…)} is negligible.
        let mut y = 0.0;
        let mut u = 0.0;
        for _ in 0..100 {
            y += 0.01;
            u = pid.update(5.0, y, 0.01);
        }
        assert!((u + 1.0).abs() < 1e-9, "u = {u}");
    }

    #[test]
    fn anti_windup_stops_the_integral_in_saturation() {
        let mut pid = Pid::new(gains(1.0, 10.0, 0.0), -1.0, 1.0);
        for _ in 0..1000 {
            pid.update(5.0, 0.0, 0.01);
        }
        // Without anti-windup the integral would be 10·5·10 = 500.
        assert!(pid.integral() <= 1.0);
        // As soon as the error reverses, the output leaves saturation quickly:
        // P = −1 alone cancels an integral of at most 1.
        let u = pid.update(-0.5, 0.0, 0.01);
        assert!(u < 1.0, "u = {u}");
    }

    #[test]
    fn bumpless_reset_continues_the_output() {
        let mut pid = Pid::new(gains(3.0, 2.0, 0.5), -10.0, 10.0);
        pid.reset_bumpless(0.2, 0.2, 4.2);
        let u = pid.update(0.2, 0.2, 0.01);
        // Zero error, unchanged measurement: P = 0·…, I = 4.2 − 3·0, D = 0.
        assert!((u - 4.2).abs() < 1e-12, "u = {u}");
        pid.reset();
        assert_eq!(pid.integral(), 0.0);
    }
}
