//! Auto-tune: the equivalent of Simulink's PID "Tune" the paper used (§IV).
//!
//! 1. **Linearize** the closed axis about hover: a central-difference
//!    Jacobian of the core model *including the actuator* — the input is the
//!    controller's [`Control`] (thrust, torques), pushed through the mixer,
//!    the inverse Throttle2AV curve, the curve itself and eq. (2) to rotor
//!    speeds and the plant's wrench — giving ẋ = A δx + B δu. The optional
//!    motor lag τ multiplies the input by 1/(τ s + 1) (exact to first order:
//!    δT ∝ 2kω₀ δω), and the zero-order hold of the control period Ts by the
//!    delay e^{−s Ts/2}.
//! 2. **Choose gains** for a target crossover ωc and phase margin (default
//!    60°): with the plant's frequency response P(jωc), the PID
//!    C(s) = Kp + Ki/s + Kd s/(1 + Tf s) must satisfy C P = e^{j(−π + PM)} at
//!    ωc. With Ki = ρ Kp ωc (ρ = 0.1: the integral zero a decade below
//!    crossover) and Tf = 1/(N ωc) (N = 10), that is two real linear
//!    equations in Kp and Kd. If that asks for Kd < 0 (the plant has phase
//!    to spare, as the inner rate loop 1/(I s) of the cascade), the
//!    controller is a PI with Ki from the phase condition. The reference prefilter Tr and the setpoint
//!    weight b (see [`crate::flight::controller::pid`]) are then picked from a few
//!    values for the fastest predicted 2 % settling with overshoot ≤ 5 %;
//!    they shape the reference response only, so the margins stay.
//! 3. **Report** what is achieved: crossover, phase and gain margins, the
//!    closed-loop −3 dB bandwidth, and the step metrics of the *linear*
//!    closed loop simulated with the very controller code the stabilizer
//!    runs (digital, at Ts).
//!
//! Pure, allocation-free and fast (a few milliseconds natively).

use nalgebra::{SMatrix, SVector, Vector4};

use crate::analysis::loops::{C64, cabs, loop_margins, pid_response};
use crate::analysis::metrics::{StepMetrics, StepMetricsBuilder};
use crate::flight::commander::Axis;
use crate::flight::controller::pid::PidGains;
use crate::flight::controller::{AttitudeMode, Controller, ControllerConfig};
use crate::flight::mixer::{Mixer, MixerError};
use crate::flight::types::{Control, FlightMode, Setpoint, StateEstimate};
use crate::model::actuator::ThrustCurve;
use crate::model::newton_euler::{Dynamics, StateVector};
use crate::model::params::VehicleParams;

/// Why tuning failed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum TuneError {
    /// The mixer could not be built.
    #[error("{0}")]
    Mixer(MixerError),
    /// The model could not be evaluated at the operating point.
    #[error("autotune: the model cannot be evaluated at the operating point")]
    Model,
    /// A target is out of range.
    #[error("autotune: {field} must be finite and in {range}, got {value}")]
    BadTarget {
        /// The target's name.
        field: &'static str,
        /// Allowed range.
        range: &'static str,
        /// Its value.
        value: f64,
    },
    /// No PID with positive gains meets the targets at this crossover.
    #[error(
        "autotune: no PID with positive gains gives {phase_margin_deg} deg phase margin at {crossover_rad_s} rad/s on the {axis} axis (got kp = {kp}, kd = {kd}); try a lower crossover"
    )]
    Infeasible {
        /// Axis name.
        axis: &'static str,
        /// Target crossover [rad/s].
        crossover_rad_s: f64,
        /// Target phase margin \[deg\].
        phase_margin_deg: f64,
        /// The solved Kp.
        kp: f64,
        /// The solved Kd.
        kd: f64,
    },
}

/// The linear model ẋ = A (x − x₀) + B (u − u₀) about hover.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linearization {
    /// ∂f/∂x (12 × 12).
    pub a: SMatrix<f64, 12, 12>,
    /// ∂f/∂u (12 × 4), u = [thrust \[N\], τx, τy, τz [N m]].
    pub b: SMatrix<f64, 12, 4>,
    /// Operating state.
    pub x0: StateVector,
    /// Operating input [m g, 0, 0, 0].
    pub u0: Vector4<f64>,
}

/// The derivative ẋ for the controller output `u`, through the actuator.
fn derivative_through_actuator<D: Dynamics>(
    plant: &D,
    params: &VehicleParams,
    mixer: &Mixer,
    x: &StateVector,
    u: &Vector4<f64>,
) -> Option<StateVector> {
    let control = Control {
        thrust_n: u[0],
        torque_in_body_n_m: nalgebra::Vector3::new(u[1], u[2], u[3]),
    };
    let curve = mixer.curve();
    let thrusts = mixer.unconstrained_thrusts_n(&control);
    let speeds = thrusts.map(|t| {
        let command = curve.command_for_thrust(t);
        crate::model::actuator::rotor_speed_for_thrust_eq2(
            params.thrust_coefficient(),
            curve.thrust_n(command),
        )
    });
    plant.derivative(x, &plant.wrench(&speeds)).ok()
}

/// Central-difference Jacobians of `plant` about `x0` and hover thrust.
pub fn linearize<D: Dynamics>(
    plant: &D,
    params: &VehicleParams,
    curve: ThrustCurve,
    x0: &StateVector,
) -> Result<Linearization, TuneError> {
    let mixer = Mixer::new(params, curve).map_err(TuneError::Mixer)?;
    let u0 = Vector4::new(params.mass_kg() * params.gravity_m_s2(), 0.0, 0.0, 0.0);
    let f = |x: &StateVector, u: &Vector4<f64>| {
        derivative_through_actuator(plant, params, &mixer, x, u)
    };
    let mut a = SMatrix::<f64, 12, 12>::zeros();
    for j in 0..12 {
        let h = 1e-6 * x0[j].abs().max(1.0);
        let (mut xp, mut xm) = (*x0, *x0);
        xp[j] += h;
        xm[j] -= h;
        let (Some(fp), Some(fm)) = (f(&xp, &u0), f(&xm, &u0)) else {
            return Err(TuneError::Model);
        };
        a.set_column(j, &((fp - fm) / (2.0 * h)));
    }
    let mut b = SMatrix::<f64, 12, 4>::zeros();
    for j in 0..4 {
        // Thrust steps of 1e-4 N, torque steps of 1e-6 N m: far above the
        // ~1e-12 % resolution of the inverse curve, small against the range.
        let h = if j == 0 { 1e-4 * u0[0].max(1.0) } else { 1e-6 };
        let (mut up, mut um) = (u0, u0);
        up[j] += h;
        um[j] -= h;
        let (Some(fp), Some(fm)) = (f(x0, &up), f(x0, &um)) else {
            return Err(TuneError::Model);
        };
        b.set_column(j, &((fp - fm) / (2.0 * h)));
    }
    Ok(Linearization { a, b, x0: *x0, u0 })
}

/// Indices (input, output, rate output) of an axis in the linear model.
pub fn axis_indices(axis: Axis) -> (usize, usize, usize) {
    match axis {
        Axis::Roll => (1, 6, 9),
        Axis::Pitch => (2, 7, 10),
        Axis::Yaw => (3, 8, 11),
        Axis::Altitude => (0, 2, 5),
    }
}

/// Tuning targets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TuneSpec {
    /// Target crossover ωc [rad/s].
    pub crossover_rad_s: f64,
    /// Target phase margin \[deg\] (default 60).
    pub phase_margin_deg: f64,
    /// ρ in Ki = ρ Kp ωc (default 0.1).
    pub integral_ratio: f64,
    /// N in Tf = 1/(N ωc) (default 10).
    pub derivative_filter_ratio: f64,
}

impl TuneSpec {
    /// Default targets for `axis`: ωc = 6 rad/s for roll and pitch, 3 for
    /// yaw (whose torque, from drag, is weak) and altitude; PM 60°.
    pub fn default_for(axis: Axis) -> TuneSpec {
        TuneSpec {
            crossover_rad_s: match axis {
                Axis::Roll | Axis::Pitch => 6.0,
                Axis::Yaw | Axis::Altitude => 3.0,
            },
            phase_margin_deg: 60.0,
            integral_ratio: 0.1,
            derivative_filter_ratio: 10.0,
        }
    }
}

/// What a tuning achieved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisTune {
    /// Axis.
    pub axis: Axis,
    /// The PID gains (angle PID in angle mode, rate PID in cascaded mode).
    pub gains: PidGains,
    /// Outer angle P gain \[1/s\] in cascaded mode.
    pub angle_to_rate_kp: Option<f64>,
    /// Achieved crossover [rad/s].
    pub crossover_rad_s: f64,
    /// Achieved phase margin \[deg\].
    pub phase_margin_deg: f64,
    /// Gain margin \[dB\] (gain increase to instability), `None` if the phase
    /// never crosses −180° above crossover in the scanned band.
    pub gain_margin_db: Option<f64>,
    /// Closed-loop −3 dB bandwidth of L/(1 + L) [rad/s].
    pub bandwidth_rad_s: Option<f64>,
    /// Step metrics of the linear closed loop (unit step, digital controller).
    pub predicted: StepMetrics,
    /// 2 % settling estimated from the bandwidth and phase margin
    /// (second-order rule: ζ = PM/100, ωn from the bandwidth, ts = 4/(ζ ωn)) \[s\].
    pub settling_from_bandwidth_s: f64,
}

/// Everything the tuner needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TuneSetup {
    /// The linear model.
    pub linearization: Linearization,
    /// Control period Ts \[s\].
    pub control_period_s: f64,
    /// Motor lag τ \[s\], if modelled.
    pub motor_lag_s: Option<f64>,
    /// The controller settings the gains go into (limits, mode, hover thrust).
    pub base: ControllerConfig,
}

impl TuneSetup {
    /// P(jω) from `input` to `output`, with actuator lag and hold delay.
    pub fn plant_response(&self, input: usize, output: usize, w_rad_s: f64) -> C64 {
        let a = &self.linearization.a;
        let m = SMatrix::<C64, 12, 12>::from_fn(|i, j| {
            C64::new(-a[(i, j)], if i == j { w_rad_s } else { 0.0 })
        });
        let rhs =
            SVector::<C64, 12>::from_fn(|i, _| C64::new(self.linearization.b[(i, input)], 0.0));
        let Some(x) = m.lu().solve(&rhs) else {
            return C64::new(f64::INFINITY, 0.0);
        };
        let lag = match self.motor_lag_s {
            Some(tau) => C64::new(1.0, 0.0) / C64::new(1.0, w_rad_s * tau),
            None => C64::new(1.0, 0.0),
        };
        let (s, c) = libm::sincos(-w_rad_s * self.control_period_s / 2.0);
        x[output] * lag * C64::new(c, s)
    }
}

fn check(
    field: &'static str,
    v: f64,
    lo: f64,
    hi: f64,
    range: &'static str,
) -> Result<(), TuneError> {
    if v.is_finite() && v > lo && v < hi {
        Ok(())
    } else {
        Err(TuneError::BadTarget {
            field,
            range,
            value: v,
        })
    }
}

/// [`loop_margins`] as (crossover, PM deg, GM dB, bandwidth), NaN for a
/// missing crossover.
fn margins(
    l: impl Fn(f64) -> C64,
    w_lo: f64,
    w_hi: f64,
    w_target: f64,
) -> (f64, f64, Option<f64>, Option<f64>) {
    let m = loop_margins(l, w_lo, w_hi, w_target);
    (
        m.crossover_rad_s.unwrap_or(f64::NAN),
        m.phase_margin_deg.unwrap_or(f64::NAN),
        m.gain_margin_db,
        m.bandwidth_rad_s,
    )
}

/// Second-order settling rule from the bandwidth and phase margin.
fn settling_rule(bandwidth: Option<f64>, pm_deg: f64) -> f64 {
    let zeta = crate::math::clamp(pm_deg / 100.0, 0.1, 0.99);
    let z2 = zeta * zeta;
    let factor = libm::sqrt(1.0 - 2.0 * z2 + libm::sqrt(4.0 * z2 * z2 - 4.0 * z2 + 2.0));
    match bandwidth {
        Some(wb) => 4.0 / (zeta * wb / factor),
        None => f64::INFINITY,
    }
}

/// States of the sampled linear model: 12 plant, 4 lagged inputs, 4 held inputs.
const NX: usize = 20;

impl TuneSetup {
    /// The exact zero-order-hold discretisation Φ = exp(M Ts) of the linear
    /// model with the lag and the held input as extra states (scaling and
    /// squaring of a 12-term Taylor series).
    pub fn discretize(&self) -> SMatrix<f64, NX, NX> {
        let lin = &self.linearization;
        let mut m = SMatrix::<f64, NX, NX>::zeros();
        m.fixed_view_mut::<12, 12>(0, 0).copy_from(&lin.a);
        match self.motor_lag_s {
            Some(tau) => {
                m.fixed_view_mut::<12, 4>(0, 12).copy_from(&lin.b);
                for i in 0..4 {
                    m[(12 + i, 12 + i)] = -1.0 / tau;
                    m[(12 + i, 16 + i)] = 1.0 / tau;
                }
            }
            None => m.fixed_view_mut::<12, 4>(0, 16).copy_from(&lin.b),
        }
        let mut mt = m * self.control_period_s;
        let norm = mt.abs().row_sum().max();
        let mut squarings = 0;
        let mut scale = 1.0;
        while norm * scale > 0.25 && squarings < 60 {
            scale *= 0.5;
            squarings += 1;
        }
        mt *= scale;
        let mut phi = SMatrix::<f64, NX, NX>::identity();
        let mut term = SMatrix::<f64, NX, NX>::identity();
        for k in 1..=12 {
            term = term * mt / k as f64;
            phi += term;
        }
        for _ in 0..squarings {
            phi = phi * phi;
        }
        phi
    }
}

/// Simulates the linear closed loop for a step of `step` on `axis` with the
/// controller `config` (the stabilizer's own [`Controller`], digital at Ts,
/// the plant sampled exactly), and returns its metrics over `duration_s`,
/// sampled at the control ticks. `phi` is [`TuneSetup::discretize`].
pub fn predicted_step(
    setup: &TuneSetup,
    phi: &SMatrix<f64, NX, NX>,
    config: &ControllerConfig,
    axis: Axis,
    step: f64,
    duration_s: f64,
) -> StepMetrics {
    let lin = &setup.linearization;
    let (_, output, _) = axis_indices(axis);
    let mut controller = Controller::new(*config);
    let mut xi = SVector::<f64, NX>::zeros();
    let x0 = lin.x0;
    let hover_setpoint = Setpoint {
        euler_rad: nalgebra::Vector3::new(x0[6], x0[7], x0[8]),
        altitude_m: x0[2],
        mode: FlightMode::Stabilize,
    };
    let mut setpoint = hover_setpoint;
    match axis {
        Axis::Roll => setpoint.euler_rad.x += step,
        Axis::Pitch => setpoint.euler_rad.y += step,
        Axis::Yaw => setpoint.euler_rad.z += step,
        Axis::Altitude => setpoint.altitude_m += step,
    }
    let estimate_of = |xi: &SVector<f64, NX>| {
        let s = |i: usize| x0[i] + xi[i];
        StateEstimate {
            euler_rad: nalgebra::Vector3::new(s(6), s(7), s(8)),
            body_rates_rad_s: nalgebra::Vector3::new(s(9), s(10), s(11)),
            altitude_m: s(2),
            vertical_velocity_m_s: s(5),
        }
    };
    controller.reset_bumpless(&hover_setpoint, &estimate_of(&xi));
    let ts = setup.control_period_s;
    let n = libm::round(duration_s / ts) as u64;
    let mut metrics = StepMetricsBuilder::new(0.0, 0.0, step);
    for k in 0..=n {
        metrics.push(k as f64 * ts, xi[output]);
        let c = controller.update(&setpoint, &estimate_of(&xi), ts);
        let u = Vector4::new(
            c.thrust_n,
            c.torque_in_body_n_m.x,
            c.torque_in_body_n_m.y,
            c.torque_in_body_n_m.z,
        ) - lin.u0;
        for i in 0..4 {
            xi[16 + i] = u[i];
        }
        xi = phi * xi;
        if !xi.iter().all(|v| v.is_finite() && v.abs() < 1e6) {
            metrics.push((k + 1) as f64 * ts, f64::NAN);
            break;
        }
    }
    metrics.finish()
}

/// Step 2 of the tuning: the controller response C(jωc) = e^{j(−π + PM)} /
/// P(jωc) that makes the loop L = C P cross |L| = 1 at ωc with the phase
/// margin `phase_margin_deg` \[deg\], given the plant's response there.
pub fn controller_at_crossover(plant_at_crossover: C64, phase_margin_deg: f64) -> C64 {
    let (s, c) = libm::sincos(-core::f64::consts::PI + phase_margin_deg.to_radians());
    C64::new(c, s) / plant_at_crossover
}

impl TuneSetup {
    /// The angle loop L(jω) = C(jω) P(jω) of `axis` with the PID `gains`
    /// on the linearised plant (with its lag and hold), at `w_rad_s` > 0.
    pub fn loop_response(&self, axis: Axis, gains: &PidGains, w_rad_s: f64) -> C64 {
        let (input, output, _) = axis_indices(axis);
        pid_response(gains, w_rad_s) * self.plant_response(input, output, w_rad_s)
    }
}

/// Tunes `axis` of `setup` for `spec`, in the mode of `setup.base`.
/// Returns the result and the controller settings with the new gains.
pub fn tune_axis(
    setup: &TuneSetup,
    axis: Axis,
    spec: &TuneSpec,
) -> Result<(AxisTune, ControllerConfig), TuneError> {
    check(
        "crossover",
        spec.crossover_rad_s,
        0.0,
        core::f64::consts::PI / setup.control_period_s,
        "(0, pi/Ts)",
    )?;
    check(
        "phase_margin",
        spec.phase_margin_deg,
        0.0,
        90.0,
        "(0, 90) deg",
    )?;
    check(
        "integral_ratio",
        spec.integral_ratio,
        -1e-300,
        1.0,
        "[0, 1)",
    )?;
    check(
        "derivative_filter_ratio",
        spec.derivative_filter_ratio,
        1.0,
        1e3,
        "(1, 1000)",
    )?;
    let (input, output, rate_output) = axis_indices(axis);
    let axis_idx = match axis {
        Axis::Roll => 0,
        Axis::Pitch => 1,
        Axis::Yaw => 2,
        Axis::Altitude => 3,
    };
    let cascaded = setup.base.mode == AttitudeMode::Cascaded && axis != Axis::Altitude;
    // Cascaded: the inner rate loop crosses over 4× faster than the outer one.
    let inner_wc = if cascaded {
        4.0 * spec.crossover_rad_s
    } else {
        spec.crossover_rad_s
    };
    let inner_out = if cascaded { rate_output } else { output };
    let plant = |w: f64| setup.plant_response(input, inner_out, w);
    let wc = inner_wc;
    let target = controller_at_crossover(plant(wc), spec.phase_margin_deg);
    let tf = 1.0 / (spec.derivative_filter_ratio * wc);
    let jw = C64::new(0.0, wc);
    let g = jw / (C64::new(1.0, 0.0) + jw * tf);
    let rho = spec.integral_ratio;
    // Kp (1 − jρ) + Kd g = target.
    let det = g.im + rho * g.re;
    let mut kd = (target.im + rho * target.re) / det;
    let mut kp = target.re - kd * g.re;
    let mut ki = rho * kp * wc;
    if kd < 0.0 {
        // The plant already has enough phase (e.g. an inner rate loop, 1/(I s)):
        // a PI controller, whose integral gain follows from the phase target.
        kd = 0.0;
        kp = target.re;
        ki = -target.im * wc;
    }
    if !(kp > 0.0 && kd >= 0.0 && ki >= 0.0 && kp.is_finite() && kd.is_finite() && ki.is_finite()) {
        return Err(TuneError::Infeasible {
            axis: axis.name(),
            crossover_rad_s: inner_wc,
            phase_margin_deg: spec.phase_margin_deg,
            kp,
            kd,
        });
    }
    let mut gains = PidGains {
        kp,
        ki,
        kd,
        derivative_filter_s: tf,
        setpoint_weight: 1.0,
        setpoint_filter_s: 0.0,
    };
    let mut config = setup.base;
    let mut angle_kp = None;
    let w_hi = (core::f64::consts::PI / setup.control_period_s).min(200.0 * spec.crossover_rad_s);
    let w_lo = spec.crossover_rad_s / 200.0;
    let (wc_got, pm_got, gm, bw) = if cascaded {
        // Outer loop: L = Kθ T_inner(s) / s with T_inner the closed rate loop.
        let inner = |w: f64| {
            let l = pid_response(&gains, w) * plant(w);
            l / (C64::new(1.0, 0.0) + l)
        };
        let wo = spec.crossover_rad_s;
        let k_outer = 1.0 / cabs(inner(wo) / C64::new(0.0, wo));
        angle_kp = Some(k_outer);
        config.rate[axis_idx] = gains;
        config.angle_to_rate_kp[axis_idx] = k_outer;
        margins(|w| inner(w) / C64::new(0.0, w) * k_outer, w_lo, w_hi, wo)
    } else {
        margins(|w| pid_response(&gains, w) * plant(w), w_lo, w_hi, wc)
    };
    // Reference shaping: prefilter Tr and setpoint weight b for the fastest
    // predicted settling with overshoot ≤ 5 %.
    let horizon = (40.0 / spec.crossover_rad_s).max(3.0);
    let phi = setup.discretize();
    let mut best: Option<(f64, f64, StepMetrics)> = None;
    let score = |m: &StepMetrics| {
        (
            m.overshoot_pct > 5.0,
            m.settling_time_s.unwrap_or(f64::INFINITY),
        )
    };
    for tr_factor in [0.0, 0.5, 1.0, 1.5, 2.0, 3.0] {
        for b in [1.0, 0.7, 0.5] {
            let mut trial = gains;
            trial.setpoint_weight = b;
            trial.setpoint_filter_s = tr_factor / spec.crossover_rad_s;
            let mut cfg = config;
            set_gains(&mut cfg, axis, trial, cascaded);
            let m = predicted_step(setup, &phi, &cfg, axis, 1.0, horizon);
            if best.as_ref().is_none_or(|(_, _, bm)| score(&m) < score(bm)) {
                best = Some((b, trial.setpoint_filter_s, m));
            }
        }
    }
    let (b, tr, predicted) = match best {
        Some(x) => x,
        None => (
            1.0,
            0.0,
            predicted_step(setup, &phi, &config, axis, 1.0, horizon),
        ),
    };
    gains.setpoint_filter_s = tr;
    gains.setpoint_weight = b;
    set_gains(&mut config, axis, gains, cascaded);
    Ok((
        AxisTune {
            axis,
            gains,
            angle_to_rate_kp: angle_kp,
            crossover_rad_s: wc_got,
            phase_margin_deg: pm_got,
            gain_margin_db: gm,
            bandwidth_rad_s: bw,
            predicted,
            settling_from_bandwidth_s: settling_rule(bw, pm_got),
        },
        config,
    ))
}

fn set_gains(cfg: &mut ControllerConfig, axis: Axis, g: PidGains, cascaded: bool) {
    match (axis, cascaded) {
        (Axis::Altitude, _) => cfg.altitude = g,
        (Axis::Roll, false) => cfg.angle[0] = g,
        (Axis::Pitch, false) => cfg.angle[1] = g,
        (Axis::Yaw, false) => cfg.angle[2] = g,
        (Axis::Roll, true) => cfg.rate[0] = g,
        (Axis::Pitch, true) => cfg.rate[1] = g,
        (Axis::Yaw, true) => cfg.rate[2] = g,
    }
}

impl TuneSetup {
    /// The setup for hovering `plant` at `x0` with controller `base`.
    #[allow(clippy::too_many_arguments)]
    pub fn hover<D: Dynamics>(
        plant: &D,
        params: &VehicleParams,
        curve: ThrustCurve,
        x0: &StateVector,
        control_period_s: f64,
        motor_lag_s: Option<f64>,
        base: ControllerConfig,
    ) -> Result<TuneSetup, TuneError> {
        Ok(TuneSetup {
            linearization: linearize(plant, params, curve, x0)?,
            control_period_s,
            motor_lag_s,
            base,
        })
    }
}

/// Tunes every axis in `axes` with its spec, one after the other (each into
/// the configuration the previous ones produced).
pub fn tune_axes(
    setup: &TuneSetup,
    axes: &[(Axis, TuneSpec)],
    out: &mut [Option<AxisTune>; 4],
) -> Result<ControllerConfig, TuneError> {
    let mut s = *setup;
    for (axis, spec) in axes {
        let (t, cfg) = tune_axis(&s, *axis, spec)?;
        s.base = cfg;
        let idx = match axis {
            Axis::Roll => 0,
            Axis::Pitch => 1,
            Axis::Yaw => 2,
            Axis::Altitude => 3,
        };
        out[idx] = Some(t);
    }
    Ok(s.base)
}
