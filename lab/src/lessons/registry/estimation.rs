//! Estimation and system identification on the single-axis rig: the
//! complementary filter and the square-wave identification.

use nalgebra::Vector3;
use quadlab_core::analysis::sysid::{Identified, identify_first_order, identify_second_order};
use quadlab_core::flight::commander::{Reference, SquareTarget, SquareWave};
use quadlab_core::flight::estimator::Estimator;
use quadlab_core::flight::estimator::complementary::{self, ComplementaryFilter};
use quadlab_core::flight::stabilizer::{StabilizerConfig, default_controller_config};
use quadlab_core::flight::supervisor::SupervisorConfig;
use quadlab_core::flight::types::{FlightMode, Setpoint};
use quadlab_core::model::actuator::ThrustCurve;
use quadlab_core::model::rig::{RigLinearModel, RigModel, RigParams};
use quadlab_core::model::state::State;
use quadlab_core::sim::closed_loop::{ClosedLoop, ClosedLoopConfig, Plant, SensorMode};
use quadlab_core::sim::sensors::imu::ImuConfig;
use quadlab_core::sim::sensors::sonar::SonarConfig;

use super::control::fly;
use super::helpers::{Trace3, default_params, plot, series, text, value};
use crate::lessons::error::ComputeError;
use crate::lessons::view::{WidgetInputs, WidgetView};

/// The single-axis rig of `examples/scenarios/square-wave-identification.toml`:
/// open loop, motors 3 and 1 swinging ± `amplitude_pct` around 50 % with a
/// 1 s period, a simulated IMU and the complementary filter.
fn rig_run(
    amplitude_pct: f64,
    rig: RigParams,
    imu: ImuConfig,
    alpha: f64,
) -> Result<ClosedLoop, ComputeError> {
    let params = default_params()?;
    let curve = ThrustCurve::example();
    let plant = Plant::Rig(RigModel {
        vehicle: params,
        rig,
    });
    let base = 50.0;
    let mut reference = Reference::hold(Setpoint {
        euler_rad: Vector3::zeros(),
        altitude_m: 0.0,
        mode: FlightMode::Manual([base; 4]),
    });
    reference.square_wave = Some(SquareWave {
        target: SquareTarget::MotorPair {
            plus: 2,
            minus: 0,
            base_pct: base,
        },
        amplitude: amplitude_pct,
        period_s: 1.0,
        start_s: 0.0,
    });
    let config = ClosedLoopConfig {
        sensors: SensorMode::Simulated {
            imu,
            sonar: SonarConfig::default(),
            seed: 5,
        },
        ..ClosedLoopConfig::default()
    };
    let speed = quadlab_core::model::actuator::rotor_speed_for_thrust_eq2(
        params.thrust_coefficient(),
        curve.thrust_n(base),
    );
    let initial = State::at_rest(Vector3::zeros(), speed);
    ClosedLoop::new(
        plant,
        params,
        curve,
        StabilizerConfig {
            control_period_s: 0.01,
            controller: default_controller_config(&params, &curve),
            supervisor: SupervisorConfig::default(),
        },
        Estimator::Complementary(ComplementaryFilter::new(alpha, params.gravity_m_s2())),
        reference,
        config,
        &initial,
    )
    .map_err(ComputeError::core)
}

pub(super) fn rig_params(
    com_offset_m: f64,
    friction_n_m_s: f64,
) -> Result<RigParams, ComputeError> {
    let mut rig = RigParams::for_vehicle(&default_params()?);
    rig.com_offset_m = com_offset_m;
    rig.viscous_friction_n_m_s = friction_n_m_s;
    rig.validate().map_err(ComputeError::core)?;
    Ok(rig)
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    if n == 0 { 0.0 } else { (s / n as f64).sqrt() }
}

pub(super) fn complementary_filter(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let alpha = i.number("alpha")?;
    let bias = i.number("bias")?;
    let accel_noise = i.number("accel_noise")?;
    let defaults = ImuConfig::default();
    let imu = ImuConfig {
        accel_noise_m_s2: accel_noise,
        gyro_bias_rad_s: Vector3::new(bias, bias, bias),
        ..defaults
    };
    // The rig of lesson 16 (d = 0.1 m, c = 5e-3 N m s) under the same ±1 %
    // square wave: its ωn ≈ 6.9 rad/s sits near the wave's 2π rad/s, so 1 %
    // already swings it by about ±19°.
    let rig = rig_params(0.1, 5e-3)?;
    let duration = 6.0;
    let estimate_of = |a: f64| -> Result<Trace3, ComputeError> {
        let sim = rig_run(1.0, rig, imu, a)?;
        let (mut t, mut truth, mut est) = (vec![], vec![], vec![]);
        if let Some(why) = fly(sim, duration, |s| {
            t.push(s.time_s());
            truth.push(s.state().euler.x.to_degrees());
            est.push(s.stabilizer().estimate().euler_rad.x.to_degrees());
        }) {
            return Err(ComputeError::Stopped(why));
        }
        Ok((t, truth, est))
    };
    let (t, truth, est) = estimate_of(alpha)?;
    let (_, _, accel_only) = estimate_of(0.0)?;
    let (_, _, gyro_only) = estimate_of(0.9999)?;
    let err = |v: &[f64]| rms(v.iter().zip(&truth).map(|(a, b)| a - b));
    let tau = complementary::time_constant_from_alpha(alpha, 0.01);
    let items = vec![
        plot(
            "rig roll: truth and estimates (the same noisy IMU samples for all three)",
            "time",
            "s",
            "deg",
            t,
            vec![
                series("truth", truth.clone()),
                series(format!("complementary, α = {alpha:.3}"), est.clone()),
                series("accelerometer only (α = 0)", accel_only.clone()),
                series("gyro only (α → 1)", gyro_only.clone()),
            ],
        ),
        value("RMS error, complementary", err(&est), "deg"),
        value("RMS error, accelerometer only", err(&accel_only), "deg"),
        value("RMS error, gyro only", err(&gyro_only), "deg"),
        value("filter time constant τ = α Δt / (1 − α)", tau, "s"),
        value(
            "steady error the gyro bias leaves, b τ",
            (bias * tau).to_degrees(),
            "deg",
        ),
    ];
    Ok(WidgetView { items })
}

/// Samples (u = u3 − u1 [%], y) of a rig run at the control ticks; `y` is
/// the estimated roll [rad] (`rate`: false) or body rate p [rad/s].
pub(super) fn rig_record(
    amplitude_pct: f64,
    rig: RigParams,
    rate: bool,
    duration_s: f64,
) -> Result<Trace3, ComputeError> {
    let sim = rig_run(
        amplitude_pct,
        rig,
        ImuConfig::default(),
        quadlab_core::flight::estimator::complementary::DEFAULT_ALPHA,
    )?;
    let (mut t, mut u, mut y) = (vec![], vec![], vec![]);
    if let Some(why) = fly(sim, duration_s, |s| {
        let st = s.stabilizer();
        let c = st.commands().commands_pct;
        t.push(s.time_s());
        u.push(c[2] - c[0]);
        let e = st.estimate();
        y.push(if rate {
            e.body_rates_rad_s.x
        } else {
            e.euler_rad.x
        });
    }) {
        return Err(ComputeError::Stopped(why));
    }
    Ok((t, u, y))
}

/// What identification found: (model, NRMSE on the held-out last 30 %).
pub(super) fn identify(
    u: &[f64],
    y: &[f64],
    order: usize,
) -> Result<(Identified, f64), ComputeError> {
    let n_fit = u.len() * 7 / 10;
    let dt = 0.01;
    let model = match order {
        1 => Identified::FirstOrder(
            identify_first_order(&u[..n_fit], &y[..n_fit], dt).map_err(ComputeError::core)?,
        ),
        _ => Identified::SecondOrder(
            identify_second_order(&u[..n_fit], &y[..n_fit], dt).map_err(ComputeError::core)?,
        ),
    };
    let nrmse = model.nrmse(u, y, n_fit..u.len());
    Ok((model, nrmse))
}

/// The rig's small-angle truth (the core's linear model) for the input
/// u3 − u1 [%]: the torque per % is L T′(50 %).
fn rig_truth(rig: &RigParams) -> Result<RigLinearModel, ComputeError> {
    let p = default_params()?;
    let slope = ThrustCurve::example().slope_n_per_pct(50.0);
    Ok(rig.small_angle_model(p.arm_length_m() * slope))
}

pub(super) fn square_wave_id(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let amplitude = i.number("amplitude")?;
    let rig = rig_params(i.number("com_offset")?, i.number("friction")?)?;
    let order: usize = i
        .choice("order")?
        .parse()
        .map_err(|_| ComputeError::Invalid("order must be 1 or 2"))?;
    let (t, u, y) = rig_record(amplitude, rig, order == 1, 20.0)?;
    let (model, nrmse) = identify(&u, &y, order)?;
    let truth = rig_truth(&rig)?;
    let (wn, zeta, gain) = (
        truth.natural_frequency_rad_s,
        truth.damping_ratio,
        truth.gain_rad_per_input,
    );
    let mut items = Vec::new();
    match model {
        Identified::SecondOrder(m) => items.extend([
            value(
                "identified natural frequency ωn",
                m.natural_frequency_rad_s,
                "rad/s",
            ),
            value(
                "rig's inertia about the pivot I = Ixx + m d²",
                truth.inertia_about_pivot_kg_m2,
                "kg m²",
            ),
            value("rig's ωn = √(m g d / I)", wn, "rad/s"),
            value("identified damping ratio ζ", m.damping_ratio, "1"),
            value("rig's ζ = c / (2 √(m g d I))", zeta, "1"),
            value("identified gain K", m.gain, "rad/%"),
            value("rig's gain L T′(50 %) / (m g d)", gain, "rad/%"),
        ]),
        Identified::FirstOrder(m) => items.extend([
            value("identified gain K", m.gain, "rad/(s %)"),
            value("identified time constant T", m.time_constant_s, "s"),
            value("identified delay L", m.delay_s, "s"),
            text(
                "A first-order model of the roll rate of a swinging rig is a poor fit: \
                 compare its held-out NRMSE with the second-order model's.",
            ),
        ]),
    }
    items.push(value(
        "NRMSE on the held-out last 30 % (0 = perfect)",
        nrmse,
        "1",
    ));
    let shown = t.iter().take_while(|s| **s <= 5.0).count();
    let scale = if order == 1 {
        1.0
    } else {
        180.0 / core::f64::consts::PI
    };
    items.push(plot(
        "the input: u3 − u1",
        "time",
        "s",
        "%",
        t[..shown].to_vec(),
        vec![series("u3 − u1", u[..shown].to_vec())],
    ));
    items.push(plot(
        if order == 1 {
            "the output: estimated roll rate p (rad/s)"
        } else {
            "the output: estimated roll φ (deg)"
        },
        "time",
        "s",
        if order == 1 { "rad/s" } else { "deg" },
        t[..shown].to_vec(),
        vec![series(
            "measured",
            y[..shown].iter().map(|v| v * scale).collect(),
        )],
    ));
    Ok(WidgetView { items })
}

/// Lesson 16: the rig released with the motors off, hanging (d > 0) or
/// inverted (d < 0).
pub(super) fn rig_release(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let d = i.number("com_offset")?;
    let mut rig = RigParams::for_vehicle(&default_params()?);
    rig.com_offset_m = d;
    rig.viscous_friction_n_m_s = i.number("friction")?;
    rig.validate().map_err(ComputeError::core)?;
    let phi0 = i.number("phi0")?.to_radians();
    let duration = i.number("duration")?;
    let (mut t, mut phi) = (vec![], vec![]);
    let mut k = 0u64;
    let r = quadlab_core::analysis::rig_release::rig_release(
        &default_params()?,
        &rig,
        phi0,
        1e-3,
        duration,
        |ts, p| {
            if k.is_multiple_of(10) {
                t.push(ts);
                phi.push(p.to_degrees());
            }
            k += 1;
        },
    )
    .map_err(ComputeError::core)?;
    let lin = rig.small_angle_model(1.0);
    let mut items = vec![
        plot(
            "roll of the released rig, motors off",
            "time",
            "s",
            "deg",
            t,
            vec![series("φ", phi)],
        ),
        value(
            "inertia about the pivot I = Ixx + m d²",
            rig.inertia_about_pivot_kg_m2(),
            "kg m²",
        ),
        value(
            "gravity stiffness m g d",
            rig.gravity_stiffness_n_m(),
            "N m/rad",
        ),
    ];
    if d > 0.0 {
        items.push(value(
            "small-angle ωn = √(m g d / I)",
            lin.natural_frequency_rad_s,
            "rad/s",
        ));
        items.push(value(
            "period 2π / ωn",
            2.0 * core::f64::consts::PI / lin.natural_frequency_rad_s,
            "s",
        ));
    } else if d < 0.0 {
        items.push(value(
            "small-angle growth rate √(m g |d| / I) (friction ignored)",
            lin.natural_frequency_rad_s,
            "1/s",
        ));
    }
    items.push(value("largest |φ|", r.max_abs_roll_rad.to_degrees(), "deg"));
    items.push(text(match (d, r.fell_at_s) {
        (_, Some(at)) => format!(
            "The centre of mass is above the pivot: the rig falls away from level and \
             passes 90° at t = {at:.2} s. Open loop it is unstable; only the controller \
             can hold it."
        ),
        (d, None) if d > 0.0 => "The centre of mass hangs below the pivot: the rig swings \
             about level and friction slowly stops it. Open loop it is stable."
            .to_string(),
        _ => "With the centre of mass on the pivot axis nothing pulls the rig back: it \
              stays where it is released (friction stops any motion)."
            .to_string(),
    }));
    Ok(WidgetView { items })
}
