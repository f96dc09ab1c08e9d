//! Validating the closed-loop tables of a scenario file — `[controller]`,
//! `[reference]`, `[sensors]`, `[actuator]`, `[[disturbance]]` and `[rig]` —
//! into a [`ClosedSpec`].

use std::path::Path;

use nalgebra::Vector3;
use quadlab_core::analysis::autotune::TuneSpec;
use quadlab_core::flight::commander::{Axis, Reference, ReferenceStep, SquareTarget, SquareWave};
use quadlab_core::flight::controller::AttitudeMode;
use quadlab_core::flight::controller::pid::PidGains;
use quadlab_core::flight::estimator::Estimator;
use quadlab_core::flight::estimator::complementary::{
    ComplementaryFilter, DEFAULT_ALPHA, alpha_from_time_constant,
};
use quadlab_core::flight::stabilizer::default_controller_config;
use quadlab_core::flight::types::{FlightMode, Setpoint};
use quadlab_core::model::actuator::{DEFAULT_DEGREE, EXAMPLE_THRUST_CSV, ThrustCurve, ThrustFit};
use quadlab_core::model::params::VehicleParams;
use quadlab_core::model::rig::RigParams;
use quadlab_core::model::state::State;
use quadlab_core::sim::closed_loop::SensorMode;
use quadlab_core::sim::disturbance::{Disturbance, Disturbances, Profile};
use quadlab_core::sim::sensors::imu::ImuConfig;
use quadlab_core::sim::sensors::sonar::SonarConfig;
use toml::Spanned;

use super::parse::{
    ActuatorTable, ControllerTable, DisturbanceTable, Exact, ReferenceTable, RigTable,
    SensorsTable, Source, any, non_negative, positive,
};
use super::{AXES, ClosedSpec};
use crate::error::ScenarioError;
use crate::num::Short;

/// The lowest crossover a scenario may ask the tuner for \[rad/s\]: below it
/// the tuning and the settling take minutes (1e-3 rad/s ran 27 s).
pub const MIN_CROSSOVER_RAD_S: f64 = 0.01;

/// The longest control period a scenario may set \[s\] (2 Hz): the paper's
/// loop runs at 100 Hz (10 ms).
pub const MAX_CONTROL_PERIOD_S: f64 = 0.5;

/// The closed-loop tables of a scenario file.
pub(super) struct Sections<'a> {
    /// `[controller]`.
    pub controller: &'a ControllerTable,
    /// `[reference]`.
    pub reference: Option<&'a ReferenceTable>,
    /// `[sensors]`.
    pub sensors: Option<&'a SensorsTable>,
    /// `[actuator]`.
    pub actuator: Option<&'a ActuatorTable>,
    /// `[[disturbance]]`.
    pub disturbance: &'a [DisturbanceTable],
    /// `[rig]`.
    pub rig: Option<&'a RigTable>,
}

/// Parses and validates the closed-loop tables.
pub(super) fn closed_spec(
    src: &Source,
    s: &Sections,
    params: &VehicleParams,
    initial: &State,
    dt_s: f64,
) -> Result<ClosedSpec, ScenarioError> {
    let c = s.controller;
    // Actuator first: the controller's limits depend on the curve.
    let (fit, motor_lag_s) = parse_actuator(src, s.actuator)?;
    let curve = fit.curve;
    let mut base = default_controller_config(params, &curve);
    if let Some(m) = &c.mode {
        base.mode = AttitudeMode::from_name(m.get_ref()).ok_or_else(|| {
            src.error(
                "controller.mode",
                &m.span(),
                format!("must be \"angle\" or \"cascaded\", got '{}'", m.get_ref()),
            )
        })?;
    }
    let period_s = src.opt(
        "controller.period",
        &c.period,
        0.01,
        |x| x > 0.0 && x <= MAX_CONTROL_PERIOD_S,
        "in (0, 0.5] s",
    )?;
    let steps = (period_s / dt_s).round();
    if steps < 1.0 || ((steps * dt_s) - period_s).abs() > 1e-9 * period_s.max(1.0) {
        let span = c.period.as_ref().map(Spanned::span);
        return Err(src.error_or_default(
            "controller.period",
            span,
            format!("must be a whole number of steps dt = {dt_s}, got {period_s}"),
        ));
    }
    base.altitude_enabled = c.altitude_hold.unwrap_or(true);
    base.max_rate_rad_s = src.opt(
        "controller.max_rate",
        &c.max_rate,
        base.max_rate_rad_s,
        positive,
        "> 0",
    )?;
    let pm = src.opt(
        "controller.phase_margin",
        &c.phase_margin,
        60.0,
        |x| x > 0.0 && x < 90.0,
        "in (0, 90) deg",
    )?;
    let ratio = src.opt(
        "controller.integral_ratio",
        &c.integral_ratio,
        0.1,
        |x| (0.0..1.0).contains(&x),
        "in [0, 1)",
    )?;
    let crossovers = [
        &c.roll_crossover,
        &c.pitch_crossover,
        &c.yaw_crossover,
        &c.altitude_crossover,
    ];
    let mut specs = AXES.map(TuneSpec::default_for);
    for (i, (axis, w)) in AXES.iter().zip(crossovers).enumerate() {
        let key = format!("controller.{}_crossover", axis.name());
        specs[i].crossover_rad_s = src.opt(
            &key,
            w,
            specs[i].crossover_rad_s,
            |x| x >= MIN_CROSSOVER_RAD_S,
            ">= 0.01 rad/s (a lower crossover takes minutes to tune and to settle)",
        )?;
        // The sampled loop cannot have a crossover at or past the Nyquist
        // frequency of its control period.
        let nyquist_rad_s = std::f64::consts::PI / period_s;
        if let Some(w) = w
            && *w.get_ref() >= nyquist_rad_s
        {
            return Err(src.error(
                &key,
                &w.span(),
                format!(
                    "must be below the Nyquist limit π/period = {nyquist_rad_s:.1} rad/s \
                     (controller.period = {period_s} s), got {}",
                    w.get_ref()
                ),
            ));
        }
        specs[i].phase_margin_deg = pm;
        specs[i].integral_ratio = ratio;
    }
    let tables = [&c.roll, &c.pitch, &c.yaw, &c.altitude];
    let mut given = [false; 4];
    for (i, (axis, t)) in AXES.iter().zip(tables).enumerate() {
        let Some(t) = t else { continue };
        given[i] = true;
        let key = |k: &str| format!("controller.{}.{k}", axis.name());
        let g = PidGains {
            kp: src.checked(&key("kp"), &t.kp, any, "finite")?,
            ki: src.opt(&key("ki"), &t.ki, 0.0, any, "finite")?,
            kd: src.opt(&key("kd"), &t.kd, 0.0, any, "finite")?,
            derivative_filter_s: src.opt(&key("tf"), &t.tf, 0.02, non_negative, ">= 0 s")?,
            setpoint_weight: src.opt(&key("b"), &t.b, 1.0, any, "finite")?,
            setpoint_filter_s: src.opt(&key("tr"), &t.tr, 0.0, non_negative, ">= 0 s")?,
        };
        let cascaded = base.mode == AttitudeMode::Cascaded && *axis != Axis::Altitude;
        match (i, cascaded) {
            (3, _) => base.altitude = g,
            (_, false) => base.angle[i] = g,
            (_, true) => {
                base.rate[i] = g;
                let Some(k) = &t.rate_kp else {
                    return Err(src.error_without_line(
                        Some(&key("kp")),
                        "cascaded mode needs rate_kp (the angle P gain, 1/s)".to_string(),
                    ));
                };
                base.angle_to_rate_kp[i] = src.checked(&key("rate_kp"), k, any, "finite")?;
            }
        }
    }
    let link_loss_at_s = match &c.link_loss_at {
        None => None,
        Some(v) => Some(src.checked("controller.link_loss_at", v, non_negative, ">= 0 s")?),
    };
    Ok(ClosedSpec {
        base,
        given,
        specs,
        period_s,
        steps_per_tick: steps as u32,
        reference: parse_reference(src, s.reference, initial)?,
        sensors: parse_sensors(src, s.sensors)?.0,
        estimator: parse_sensors(src, s.sensors)?.1.unwrap_or(Estimator::Ideal),
        disturbances: parse_disturbances(src, s.disturbance)?,
        rig: parse_rig(src, s.rig, params)?,
        fit,
        motor_lag_s,
        link_loss_at_s,
    })
}

fn parse_actuator(
    src: &Source,
    a: Option<&ActuatorTable>,
) -> Result<(ThrustFit, Option<f64>), ScenarioError> {
    let degree = match a.and_then(|a| a.degree.as_ref()) {
        None => DEFAULT_DEGREE,
        Some(d) => *d.get_ref(),
    };
    let fit = match a.and_then(|a| a.thrust_csv.as_ref()) {
        None => ThrustCurve::fit_csv(EXAMPLE_THRUST_CSV, degree)
            .map_err(|e| src.error_without_line(Some("actuator"), e.to_string()))?,
        Some(p) => {
            let dir = Path::new(src.name).parent().unwrap_or(Path::new("."));
            let path = dir.join(p.get_ref());
            let text =
                crate::read_limited(&path, crate::MAX_CSV_BYTES).map_err(|e| ScenarioError {
                    source: Some(e),
                    ..src.error(
                        "actuator.thrust_csv",
                        &p.span(),
                        format!("cannot read {}", path.display()),
                    )
                })?;
            let fit = ThrustCurve::fit_csv(&text, degree).map_err(|e| {
                src.error_without_line(
                    Some("actuator.thrust_csv"),
                    format!("{}: {e}", path.display()),
                )
            })?;
            excited(&fit).map_err(|why| {
                src.error(
                    "actuator.thrust_csv",
                    &p.span(),
                    format!("{}: {why}", path.display()),
                )
            })?;
            fit
        }
    };
    let lag = match a.and_then(|a| a.motor_lag.as_ref()) {
        None => None,
        Some(v) => {
            Some(src.checked("actuator.motor_lag", v, non_negative, ">= 0 s (0 = no lag)")?)
                .filter(|t| *t > 0.0)
        }
    };
    Ok((fit, lag))
}

/// The smallest rise of a fitted thrust curve from 0 % to 100 % command,
/// relative to its thrust at 100 %: a flatter curve has no slope for the
/// mixer to invert and the tuner to design on (it reported `kp = NaN`).
const MIN_THRUST_RISE: f64 = 1e-3;

/// Whether `fit` comes from data that excite the fit: thrust that rises with
/// the command. A flat thrust CSV (every point the same thrust) fits a
/// constant, which would pass on as a plant with no gain.
fn excited(fit: &ThrustFit) -> Result<(), NoExcitation> {
    let curve = &fit.curve;
    let (low_n, high_n) = (curve.thrust_n(0.0), curve.max_thrust_n());
    if high_n - low_n > MIN_THRUST_RISE * high_n {
        return Ok(());
    }
    Err(NoExcitation { low_n, high_n })
}

/// A thrust fit whose curve does not rise with the command.
#[derive(Debug, thiserror::Error)]
#[error(
    "thrust fit: no excitation: the fitted thrust is {} N at 0 % and {} N at 100 % \
     (it must rise by more than {} % of full thrust); measure the thrust at commands \
     across 0-100 %",
    Short(*low_n),
    Short(*high_n),
    MIN_THRUST_RISE * 100.0
)]
struct NoExcitation {
    /// Fitted thrust at 0 % command [N].
    low_n: f64,
    /// Fitted thrust at 100 % command [N].
    high_n: f64,
}

fn parse_reference(
    src: &Source,
    r: Option<&ReferenceTable>,
    initial: &State,
) -> Result<Reference, ScenarioError> {
    let deg = |key: &str, v: &Option<Spanned<f64>>, d: f64| -> Result<f64, ScenarioError> {
        Ok(src.opt(key, v, d.to_degrees(), any, "finite")?.to_radians())
    };
    let Some(r) = r else {
        return Ok(Reference::hold(Setpoint {
            euler_rad: initial.euler,
            altitude_m: initial.position.z,
            mode: FlightMode::Stabilize,
        }));
    };
    let mut reference = Reference::hold(Setpoint {
        euler_rad: Vector3::new(
            deg("reference.roll_deg", &r.roll_deg, initial.euler.x)?,
            deg("reference.pitch_deg", &r.pitch_deg, initial.euler.y)?,
            deg("reference.yaw_deg", &r.yaw_deg, initial.euler.z)?,
        ),
        altitude_m: src.opt(
            "reference.altitude",
            &r.altitude,
            initial.position.z,
            any,
            "finite",
        )?,
        mode: FlightMode::Stabilize,
    });
    for (i, st) in r.steps.iter().flatten().enumerate() {
        let t = src.checked(
            &format!("reference.steps[{i}].t"),
            &st.t,
            non_negative,
            ">= 0 s",
        )?;
        let given: Vec<(Axis, &Spanned<f64>)> = [
            (Axis::Roll, &st.roll_deg),
            (Axis::Pitch, &st.pitch_deg),
            (Axis::Yaw, &st.yaw_deg),
            (Axis::Altitude, &st.altitude),
        ]
        .into_iter()
        .filter_map(|(a, v)| v.as_ref().map(|v| (a, v)))
        .collect();
        let [(axis, v)] = given.as_slice() else {
            return Err(src.error(
                &format!("reference.steps[{i}]"),
                &st.t.span(),
                "give exactly one of roll_deg, pitch_deg, yaw_deg, altitude".to_string(),
            ));
        };
        let value = src.checked(
            &format!("reference.steps[{i}].{}", axis.name()),
            v,
            any,
            "finite",
        )?;
        let value = if *axis == Axis::Altitude {
            value
        } else {
            value.to_radians()
        };
        if !reference.add_step(ReferenceStep {
            t_s: t,
            axis: *axis,
            value,
        }) {
            return Err(src.error(
                "reference.steps",
                &st.t.span(),
                format!(
                    "at most {} steps",
                    quadlab_core::flight::commander::MAX_STEPS
                ),
            ));
        }
    }
    if let Some(sq) = &r.square_wave {
        let period = src.opt(
            "reference.square_wave.period",
            &sq.period,
            1.0,
            positive,
            "> 0 s",
        )?;
        let start = src.opt(
            "reference.square_wave.start",
            &sq.start,
            0.0,
            non_negative,
            ">= 0 s",
        )?;
        let amplitude = src.checked(
            "reference.square_wave.amplitude",
            &sq.amplitude,
            any,
            "finite",
        )?;
        let target = sq.target.get_ref().as_str();
        let (target, amplitude) = match target {
            "motors" => {
                let motor = |key: &str,
                             v: &Option<Spanned<usize>>,
                             d: usize|
                 -> Result<usize, ScenarioError> {
                    let m = v.as_ref().map_or(d, |v| *v.get_ref());
                    if !(1..=4).contains(&m) {
                        let span = v.as_ref().map(Spanned::span);
                        return Err(src.error_or_default(
                            &format!("reference.square_wave.{key}"),
                            span,
                            format!("must be a motor number 1 to 4, got {m}"),
                        ));
                    }
                    Ok(m - 1)
                };
                let base = src.opt(
                    "reference.square_wave.base",
                    &sq.base,
                    50.0,
                    |x| (0.0..=100.0).contains(&x),
                    "in 0..=100 %",
                )?;
                (
                    SquareTarget::MotorPair {
                        plus: motor("plus_motor", &sq.plus_motor, 3)?,
                        minus: motor("minus_motor", &sq.minus_motor, 1)?,
                        base_pct: base,
                    },
                    amplitude,
                )
            }
            "altitude" => (SquareTarget::Axis(Axis::Altitude), amplitude),
            name => match Axis::from_name(name) {
                Some(a) => (SquareTarget::Axis(a), amplitude.to_radians()),
                None => {
                    return Err(src.error(
                        "reference.square_wave.target",
                        &sq.target.span(),
                        format!("must be roll, pitch, yaw, altitude or motors, got '{name}'"),
                    ));
                }
            },
        };
        reference.square_wave = Some(SquareWave {
            target,
            amplitude,
            period_s: period,
            start_s: start,
        });
    }
    Ok(reference)
}

fn parse_sensors(
    src: &Source,
    s: Option<&SensorsTable>,
) -> Result<(SensorMode, Option<Estimator>), ScenarioError> {
    let Some(s) = s else {
        return Ok((SensorMode::Ideal, None));
    };
    let simulated = match s.kind.as_ref().map(|k| (k.get_ref().as_str(), k.span())) {
        None | Some(("ideal", _)) => false,
        Some(("simulated", _)) => true,
        Some((other, span)) => {
            return Err(src.error(
                "sensors.kind",
                &span,
                format!("must be \"ideal\" or \"simulated\", got '{other}'"),
            ));
        }
    };
    let mut imu = ImuConfig::default();
    imu.gyro_noise_rad_s = src.opt(
        "sensors.gyro_noise",
        &s.gyro_noise,
        imu.gyro_noise_rad_s,
        non_negative,
        ">= 0 rad/s",
    )?;
    imu.gyro_bias_walk_rad_s_sqrt_s = src.opt(
        "sensors.gyro_bias_walk",
        &s.gyro_bias_walk,
        imu.gyro_bias_walk_rad_s_sqrt_s,
        non_negative,
        ">= 0 rad/s/sqrt(s)",
    )?;
    imu.accel_noise_m_s2 = src.opt(
        "sensors.accel_noise",
        &s.accel_noise,
        imu.accel_noise_m_s2,
        non_negative,
        ">= 0 m/s^2",
    )?;
    if let Some(b) = &s.gyro_bias {
        if !b.get_ref().iter().all(|v| v.is_finite()) {
            return Err(src.error("sensors.gyro_bias", &b.span(), "must be finite".to_string()));
        }
        imu.gyro_bias_rad_s = Vector3::from(b.get_ref().0);
    }
    let mut sonar = SonarConfig::default();
    sonar.noise_m = src.opt(
        "sensors.sonar_noise",
        &s.sonar_noise,
        sonar.noise_m,
        non_negative,
        ">= 0 m",
    )?;
    let mode = if simulated {
        SensorMode::Simulated {
            imu,
            sonar,
            seed: s.seed.unwrap_or(1),
        }
    } else {
        SensorMode::Ideal
    };
    let alpha = match (&s.alpha, &s.time_constant) {
        (Some(a), None) => {
            src.checked("sensors.alpha", a, |x| (0.0..1.0).contains(&x), "in [0, 1)")?
        }
        (None, Some(t)) => alpha_from_time_constant(
            src.checked("sensors.time_constant", t, positive, "> 0 s")?,
            0.01,
        ),
        (None, None) => DEFAULT_ALPHA,
        (Some(a), Some(_)) => {
            return Err(src.error(
                "sensors.alpha",
                &a.span(),
                "give alpha or time_constant, not both".to_string(),
            ));
        }
    };
    let estimator = match s
        .estimator
        .as_ref()
        .map(|e| (e.get_ref().as_str(), e.span()))
    {
        None if simulated => Some(Estimator::Complementary(ComplementaryFilter::new(
            alpha, 9.81,
        ))),
        None | Some(("ideal", _)) => Some(Estimator::Ideal),
        Some(("complementary", _)) => Some(Estimator::Complementary(ComplementaryFilter::new(
            alpha, 9.81,
        ))),
        Some((other, span)) => {
            return Err(src.error(
                "sensors.estimator",
                &span,
                format!("must be \"ideal\" or \"complementary\", got '{other}'"),
            ));
        }
    };
    Ok((mode, estimator))
}

fn vec3(
    src: &Source,
    key: &str,
    v: &Option<Spanned<Exact<3>>>,
) -> Result<Vector3<f64>, ScenarioError> {
    match v {
        None => Ok(Vector3::zeros()),
        Some(v) if v.get_ref().iter().all(|x| x.is_finite()) => Ok(Vector3::from(v.get_ref().0)),
        Some(v) => Err(src.error(key, &v.span(), "must be finite".to_string())),
    }
}

fn parse_disturbances(
    src: &Source,
    list: &[DisturbanceTable],
) -> Result<Disturbances, ScenarioError> {
    let mut out = Disturbances::none();
    for (i, d) in list.iter().enumerate() {
        let key = |k: &str| format!("disturbance[{i}].{k}");
        let t = src.opt(&key("t"), &d.t, 0.0, non_negative, ">= 0 s")?;
        let profile = match d.kind.get_ref().as_str() {
            "constant" => Profile::Constant,
            "step" => Profile::Step { t_s: t },
            "impulse" => Profile::Impulse {
                t_s: t,
                duration_s: src.opt(&key("duration"), &d.duration, 0.01, positive, "> 0 s")?,
            },
            "random" => Profile::Random {
                t_s: t,
                hold_s: src.opt(&key("hold"), &d.hold, 0.01, positive, "> 0 s")?,
                seed: d.seed.unwrap_or(1),
            },
            other => {
                return Err(src.error(
                    &key("kind"),
                    &d.kind.span(),
                    format!("must be constant, step, impulse or random, got '{other}'"),
                ));
            }
        };
        let dist = Disturbance {
            profile,
            force_in_world_n: vec3(src, &key("force"), &d.force)?,
            torque_in_body_n_m: vec3(src, &key("torque"), &d.torque)?,
        };
        if !out.add(dist) {
            return Err(src.error(
                "disturbance",
                &d.kind.span(),
                format!(
                    "at most {} entries",
                    quadlab_core::sim::disturbance::MAX_DISTURBANCES
                ),
            ));
        }
    }
    Ok(out)
}

fn parse_rig(
    src: &Source,
    r: Option<&RigTable>,
    params: &VehicleParams,
) -> Result<RigParams, ScenarioError> {
    let d = RigParams::for_vehicle(params);
    let Some(r) = r else { return Ok(d) };
    Ok(RigParams {
        com_inertia_kg_m2: d.com_inertia_kg_m2,
        // `rig.inertia` is the inertia about the pivot; absent, the core uses
        // the parallel-axis value Ixx + m d².
        pivot_inertia_override_kg_m2: match &r.inertia {
            None => None,
            Some(v) => Some(src.checked("rig.inertia", v, positive, "> 0 kg m^2")?),
        },
        viscous_friction_n_m_s: src.opt(
            "rig.viscous_friction",
            &r.viscous_friction,
            d.viscous_friction_n_m_s,
            non_negative,
            ">= 0 N m s",
        )?,
        coulomb_friction_n_m: src.opt(
            "rig.coulomb_friction",
            &r.coulomb_friction,
            d.coulomb_friction_n_m,
            non_negative,
            ">= 0 N m",
        )?,
        com_offset_m: src.opt(
            "rig.com_offset",
            &r.com_offset,
            d.com_offset_m,
            any,
            "finite",
        )?,
        mass_kg: src.opt("rig.mass", &r.mass, d.mass_kg, positive, "> 0 kg")?,
        gravity_m_s2: d.gravity_m_s2,
    })
}
