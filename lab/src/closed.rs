//! Closed-loop scenarios: the `[controller]`, `[reference]`, `[sensors]`,
//! `[actuator]`, `[[disturbance]]` and `[rig]` tables (`docs/scenarios.md`),
//! the closed-loop CSV, and the `tune` / `identify` commands' core calls.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use nalgebra::Vector3;
use quadlab_core::analysis::autotune::{AxisTune, TuneSetup, TuneSpec, tune_axis};
use quadlab_core::flight::commander::{Axis, Reference, ReferenceStep, SquareTarget, SquareWave};
use quadlab_core::flight::controller::pid::PidGains;
use quadlab_core::flight::controller::{AttitudeMode, ControllerConfig};
use quadlab_core::flight::estimator::Estimator;
use quadlab_core::flight::estimator::complementary::{
    ComplementaryFilter, DEFAULT_ALPHA, alpha_from_time_constant,
};
use quadlab_core::flight::stabilizer::{StabilizerConfig, default_controller_config};
use quadlab_core::flight::supervisor::SupervisorConfig;
use quadlab_core::flight::types::{FlightMode, Setpoint};
use quadlab_core::model::actuator::{DEFAULT_DEGREE, EXAMPLE_THRUST_CSV, ThrustCurve, ThrustFit};
use quadlab_core::model::newton_euler::Dynamics;
use quadlab_core::model::params::VehicleParams;
use quadlab_core::model::rig::{RigModel, RigParams};
use quadlab_core::model::state::State;
use quadlab_core::sim::closed_loop::{ClosedLoop, ClosedLoopConfig, Plant, SensorMode};
use quadlab_core::sim::disturbance::{Disturbance, Disturbances, Profile};
use quadlab_core::sim::sensors::imu::ImuConfig;
use quadlab_core::sim::sensors::sonar::SonarConfig;
use serde::Deserialize;
use toml::Spanned;

use crate::scenario::{Num, Scenario, Source, write_row_prefix};

/// The `model` name of the single-axis rig.
pub const RIG_MODEL: &str = "rig-single-axis";

/// PID gains of one axis (`[controller.roll]` …).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainsTable {
    kp: Spanned<f64>,
    ki: Option<Spanned<f64>>,
    kd: Option<Spanned<f64>>,
    tf: Option<Spanned<f64>>,
    b: Option<Spanned<f64>>,
    tr: Option<Spanned<f64>>,
    rate_kp: Option<Spanned<f64>>,
}

/// `[controller]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerTable {
    mode: Option<Spanned<String>>,
    period: Option<Spanned<f64>>,
    altitude_hold: Option<bool>,
    phase_margin: Option<Spanned<f64>>,
    integral_ratio: Option<Spanned<f64>>,
    roll_crossover: Option<Spanned<f64>>,
    pitch_crossover: Option<Spanned<f64>>,
    yaw_crossover: Option<Spanned<f64>>,
    altitude_crossover: Option<Spanned<f64>>,
    max_rate: Option<Spanned<f64>>,
    link_loss_at: Option<Spanned<f64>>,
    roll: Option<GainsTable>,
    pitch: Option<GainsTable>,
    yaw: Option<GainsTable>,
    altitude: Option<GainsTable>,
}

/// One `[[reference.steps]]` entry.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepTable {
    t: Spanned<f64>,
    roll_deg: Option<Spanned<f64>>,
    pitch_deg: Option<Spanned<f64>>,
    yaw_deg: Option<Spanned<f64>>,
    altitude: Option<Spanned<f64>>,
}

/// `[reference.square_wave]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SquareTable {
    target: Spanned<String>,
    amplitude: Spanned<f64>,
    period: Option<Spanned<f64>>,
    start: Option<Spanned<f64>>,
    base: Option<Spanned<f64>>,
    plus_motor: Option<Spanned<usize>>,
    minus_motor: Option<Spanned<usize>>,
}

/// `[reference]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceTable {
    roll_deg: Option<Spanned<f64>>,
    pitch_deg: Option<Spanned<f64>>,
    yaw_deg: Option<Spanned<f64>>,
    altitude: Option<Spanned<f64>>,
    steps: Option<Vec<StepTable>>,
    square_wave: Option<SquareTable>,
}

/// `[sensors]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorsTable {
    kind: Option<Spanned<String>>,
    seed: Option<u64>,
    estimator: Option<Spanned<String>>,
    alpha: Option<Spanned<f64>>,
    time_constant: Option<Spanned<f64>>,
    gyro_noise: Option<Spanned<f64>>,
    gyro_bias: Option<Spanned<[f64; 3]>>,
    gyro_bias_walk: Option<Spanned<f64>>,
    accel_noise: Option<Spanned<f64>>,
    sonar_noise: Option<Spanned<f64>>,
}

/// `[actuator]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorTable {
    thrust_csv: Option<Spanned<String>>,
    degree: Option<Spanned<usize>>,
    motor_lag: Option<Spanned<f64>>,
}

/// One `[[disturbance]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceTable {
    kind: Spanned<String>,
    t: Option<Spanned<f64>>,
    duration: Option<Spanned<f64>>,
    hold: Option<Spanned<f64>>,
    seed: Option<u64>,
    force: Option<Spanned<[f64; 3]>>,
    torque: Option<Spanned<[f64; 3]>>,
}

/// `[rig]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigTable {
    inertia: Option<Spanned<f64>>,
    viscous_friction: Option<Spanned<f64>>,
    coulomb_friction: Option<Spanned<f64>>,
    com_offset: Option<Spanned<f64>>,
    mass: Option<Spanned<f64>>,
}

/// The closed-loop tables of a scenario file.
pub struct Sections<'a> {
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

/// Validated closed-loop settings.
#[derive(Debug)]
pub struct ClosedSpec {
    /// Controller with the gains given in the file (others zero).
    pub base: ControllerConfig,
    /// Which axes (roll, pitch, yaw, altitude) have gains in the file.
    pub given: [bool; 4],
    /// Tuning targets per axis.
    pub specs: [TuneSpec; 4],
    /// Control period [s].
    pub period_s: f64,
    /// Plant steps per control tick.
    pub steps_per_tick: u32,
    /// Reference schedule.
    pub reference: Reference,
    /// Sensors.
    pub sensors: SensorMode,
    /// Estimator.
    pub estimator: Estimator,
    /// Disturbances.
    pub disturbances: Disturbances,
    /// Rig parameters (used with `model = "rig-single-axis"`).
    pub rig: RigParams,
    /// The Throttle2AV fit.
    pub fit: ThrustFit,
    /// Motor lag [s].
    pub motor_lag_s: Option<f64>,
    /// Link loss time [s].
    pub link_loss_at_s: Option<f64>,
}

fn at(src: &Source, span: &std::ops::Range<usize>) -> String {
    format!("(line {})", src.line_of(span.start))
}

/// Checks `v` against `ok`, else "key: must be RULE, got V (line N)".
fn checked(
    src: &Source,
    key: &str,
    v: &Spanned<f64>,
    ok: fn(f64) -> bool,
    rule: &str,
) -> Result<f64> {
    let x = *v.get_ref();
    if x.is_finite() && ok(x) {
        Ok(x)
    } else {
        bail!(
            "{}: {key}: must be {rule}, got {x} {}",
            src.name,
            at(src, &v.span())
        )
    }
}

fn opt(
    src: &Source,
    key: &str,
    v: &Option<Spanned<f64>>,
    default: f64,
    ok: fn(f64) -> bool,
    rule: &str,
) -> Result<f64> {
    match v {
        None => Ok(default),
        Some(v) => checked(src, key, v, ok, rule),
    }
}

fn positive(x: f64) -> bool {
    x > 0.0
}
fn non_negative(x: f64) -> bool {
    x >= 0.0
}
fn any(_: f64) -> bool {
    true
}

const AXES: [Axis; 4] = [Axis::Roll, Axis::Pitch, Axis::Yaw, Axis::Altitude];

impl ClosedSpec {
    /// Parses and validates the closed-loop tables.
    pub fn parse(
        src: &Source,
        s: &Sections,
        params: &VehicleParams,
        initial: &State,
        dt_s: f64,
    ) -> Result<ClosedSpec> {
        let c = s.controller;
        // Actuator first: the controller's limits depend on the curve.
        let (fit, motor_lag_s) = parse_actuator(src, s.actuator)?;
        let curve = fit.curve;
        let mut base = default_controller_config(params, &curve);
        if let Some(m) = &c.mode {
            base.mode = AttitudeMode::from_name(m.get_ref()).ok_or_else(|| {
                anyhow!(
                    "{}: controller.mode: must be \"angle\" or \"cascaded\", got '{}' {}",
                    src.name,
                    m.get_ref(),
                    at(src, &m.span())
                )
            })?;
        }
        let period_s = opt(src, "controller.period", &c.period, 0.01, positive, "> 0")?;
        let steps = (period_s / dt_s).round();
        if steps < 1.0 || ((steps * dt_s) - period_s).abs() > 1e-9 * period_s.max(1.0) {
            let span = c.period.as_ref().map(Spanned::span).unwrap_or(0..0);
            bail!(
                "{}: controller.period: must be a whole number of steps dt = {dt_s}, got {period_s} {}",
                src.name,
                at(src, &span)
            );
        }
        base.altitude_enabled = c.altitude_hold.unwrap_or(true);
        base.max_rate_rad_s = opt(
            src,
            "controller.max_rate",
            &c.max_rate,
            base.max_rate_rad_s,
            positive,
            "> 0",
        )?;
        let pm = opt(
            src,
            "controller.phase_margin",
            &c.phase_margin,
            60.0,
            |x| x > 0.0 && x < 90.0,
            "in (0, 90) deg",
        )?;
        let ratio = opt(
            src,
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
            specs[i].crossover_rad_s = opt(
                src,
                &key,
                w,
                specs[i].crossover_rad_s,
                positive,
                "> 0 rad/s",
            )?;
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
                kp: checked(src, &key("kp"), &t.kp, any, "finite")?,
                ki: opt(src, &key("ki"), &t.ki, 0.0, any, "finite")?,
                kd: opt(src, &key("kd"), &t.kd, 0.0, any, "finite")?,
                derivative_filter_s: opt(src, &key("tf"), &t.tf, 0.02, non_negative, ">= 0 s")?,
                setpoint_weight: opt(src, &key("b"), &t.b, 1.0, any, "finite")?,
                setpoint_filter_s: opt(src, &key("tr"), &t.tr, 0.0, non_negative, ">= 0 s")?,
            };
            let cascaded = base.mode == AttitudeMode::Cascaded && *axis != Axis::Altitude;
            match (i, cascaded) {
                (3, _) => base.altitude = g,
                (_, false) => base.angle[i] = g,
                (_, true) => {
                    base.rate[i] = g;
                    let Some(k) = &t.rate_kp else {
                        bail!(
                            "{}: {}: cascaded mode needs rate_kp (the angle P gain, 1/s)",
                            src.name,
                            key("kp")
                        );
                    };
                    base.angle_to_rate_kp[i] = checked(src, &key("rate_kp"), k, any, "finite")?;
                }
            }
        }
        let link_loss_at_s = match &c.link_loss_at {
            None => None,
            Some(v) => Some(checked(
                src,
                "controller.link_loss_at",
                v,
                non_negative,
                ">= 0 s",
            )?),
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

    /// The plant: the scenario's model, or the rig.
    pub fn plant(&self, scn: &Scenario) -> Plant {
        if scn.rig {
            Plant::Rig(RigModel {
                vehicle: scn.params,
                rig: self.rig,
            })
        } else {
            Plant::Free(scn.model.build(scn.params))
        }
    }

    /// The tuner's setup about the scenario's initial state (its position,
    /// yaw and hover).
    /// Coulomb pivot friction is left out: its slope at rest (τ_c / ω_c of
    /// the smoothed sign) is not a small-signal gain, and would make the
    /// tuner think the rig heavily damped.
    pub fn tune_setup(&self, scn: &Scenario) -> Result<TuneSetup> {
        let plant = match self.plant(scn) {
            Plant::Rig(mut r) => {
                r.rig.coulomb_friction_n_m = 0.0;
                Plant::Rig(r)
            }
            p => p,
        };
        let mut x0 = scn.initial;
        x0.velocity = Vector3::zeros();
        x0.body_rates = Vector3::zeros();
        x0.euler.x = 0.0;
        x0.euler.y = 0.0;
        let xv = plant.vector_from_state(&x0).map_err(|e| anyhow!("{e}"))?;
        TuneSetup::hover(
            &plant,
            &scn.params,
            self.fit.curve,
            &xv,
            self.period_s,
            self.motor_lag_s,
            self.base,
        )
        .map_err(|e| anyhow!("{e}"))
    }

    /// Tunes the axes whose gains the file does not give (`all`: every axis);
    /// on the rig only roll. Returns the controller and the tuning reports.
    pub fn tuned(&self, scn: &Scenario, all: bool) -> Result<(ControllerConfig, Vec<AxisTune>)> {
        // An open-loop (manual) square wave needs no controller.
        let manual = matches!(
            self.reference.square_wave,
            Some(SquareWave {
                target: SquareTarget::MotorPair { .. },
                ..
            })
        );
        if manual && !all {
            return Ok((self.base, Vec::new()));
        }
        let mut setup = self.tune_setup(scn)?;
        let mut reports = Vec::new();
        for (i, axis) in AXES.iter().enumerate() {
            if (self.given[i] && !all) || (scn.rig && *axis != Axis::Roll) {
                continue;
            }
            let (report, cfg) =
                tune_axis(&setup, *axis, &self.specs[i]).map_err(|e| anyhow!("{e}"))?;
            setup.base = cfg;
            reports.push(report);
        }
        Ok((setup.base, reports))
    }

    /// The closed-loop simulator with controller `controller`.
    pub fn simulator(&self, scn: &Scenario, controller: ControllerConfig) -> Result<ClosedLoop> {
        let config = ClosedLoopConfig {
            dt_s: scn.dt_s,
            integrator: scn.integrator,
            control_period_steps: self.steps_per_tick,
            motor_lag_s: self.motor_lag_s,
            sensors: self.sensors,
            disturbances: self.disturbances,
            link_loss_at_s: self.link_loss_at_s,
            ..ClosedLoopConfig::default()
        };
        let stab = StabilizerConfig {
            control_period_s: self.period_s,
            controller,
            supervisor: SupervisorConfig::default(),
        };
        ClosedLoop::new(
            self.plant(scn),
            scn.params,
            self.fit.curve,
            stab,
            self.estimator,
            self.reference,
            config,
            &scn.initial,
        )
        .map_err(|e| anyhow!("{e}"))
    }
}

fn parse_actuator(src: &Source, a: Option<&ActuatorTable>) -> Result<(ThrustFit, Option<f64>)> {
    let degree = match a.and_then(|a| a.degree.as_ref()) {
        None => DEFAULT_DEGREE,
        Some(d) => *d.get_ref(),
    };
    let fit = match a.and_then(|a| a.thrust_csv.as_ref()) {
        None => ThrustCurve::fit_csv(EXAMPLE_THRUST_CSV, degree)
            .map_err(|e| anyhow!("{}: actuator: {e}", src.name))?,
        Some(p) => {
            let dir = Path::new(src.name).parent().unwrap_or(Path::new("."));
            let path = dir.join(p.get_ref());
            let text = std::fs::read_to_string(&path).with_context(|| {
                format!(
                    "{}: actuator.thrust_csv: cannot read {} {}",
                    src.name,
                    path.display(),
                    at(src, &p.span())
                )
            })?;
            ThrustCurve::fit_csv(&text, degree).map_err(|e| {
                anyhow!("{}: actuator.thrust_csv: {}: {e}", src.name, path.display())
            })?
        }
    };
    let lag = match a.and_then(|a| a.motor_lag.as_ref()) {
        None => None,
        Some(v) => Some(checked(
            src,
            "actuator.motor_lag",
            v,
            non_negative,
            ">= 0 s (0 = no lag)",
        )?)
        .filter(|t| *t > 0.0),
    };
    Ok((fit, lag))
}

fn parse_reference(src: &Source, r: Option<&ReferenceTable>, initial: &State) -> Result<Reference> {
    let deg = |key: &str, v: &Option<Spanned<f64>>, d: f64| -> Result<f64> {
        Ok(opt(src, key, v, d.to_degrees(), any, "finite")?.to_radians())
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
        altitude_m: opt(
            src,
            "reference.altitude",
            &r.altitude,
            initial.position.z,
            any,
            "finite",
        )?,
        mode: FlightMode::Stabilize,
    });
    for (i, st) in r.steps.iter().flatten().enumerate() {
        let t = checked(
            src,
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
            bail!(
                "{}: reference.steps[{i}]: give exactly one of roll_deg, pitch_deg, yaw_deg, altitude {}",
                src.name,
                at(src, &st.t.span())
            );
        };
        let value = checked(
            src,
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
            bail!(
                "{}: reference.steps: at most {} steps {}",
                src.name,
                quadlab_core::flight::commander::MAX_STEPS,
                at(src, &st.t.span())
            );
        }
    }
    if let Some(sq) = &r.square_wave {
        let period = opt(
            src,
            "reference.square_wave.period",
            &sq.period,
            1.0,
            positive,
            "> 0 s",
        )?;
        let start = opt(
            src,
            "reference.square_wave.start",
            &sq.start,
            0.0,
            non_negative,
            ">= 0 s",
        )?;
        let amplitude = checked(
            src,
            "reference.square_wave.amplitude",
            &sq.amplitude,
            any,
            "finite",
        )?;
        let target = sq.target.get_ref().as_str();
        let (target, amplitude) = match target {
            "motors" => {
                let motor = |key: &str, v: &Option<Spanned<usize>>, d: usize| -> Result<usize> {
                    let m = v.as_ref().map_or(d, |v| *v.get_ref());
                    if !(1..=4).contains(&m) {
                        let span = v.as_ref().map(Spanned::span).unwrap_or(0..0);
                        bail!(
                            "{}: reference.square_wave.{key}: must be a motor number 1 to 4, got {m} {}",
                            src.name,
                            at(src, &span)
                        );
                    }
                    Ok(m - 1)
                };
                let base = opt(
                    src,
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
                None => bail!(
                    "{}: reference.square_wave.target: must be roll, pitch, yaw, altitude or motors, got '{name}' {}",
                    src.name,
                    at(src, &sq.target.span())
                ),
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
) -> Result<(SensorMode, Option<Estimator>)> {
    let Some(s) = s else {
        return Ok((SensorMode::Ideal, None));
    };
    let simulated = match s.kind.as_ref().map(|k| (k.get_ref().as_str(), k.span())) {
        None | Some(("ideal", _)) => false,
        Some(("simulated", _)) => true,
        Some((other, span)) => bail!(
            "{}: sensors.kind: must be \"ideal\" or \"simulated\", got '{other}' {}",
            src.name,
            at(src, &span)
        ),
    };
    let mut imu = ImuConfig::default();
    imu.gyro_noise_rad_s = opt(
        src,
        "sensors.gyro_noise",
        &s.gyro_noise,
        imu.gyro_noise_rad_s,
        non_negative,
        ">= 0 rad/s",
    )?;
    imu.gyro_bias_walk_rad_s_sqrt_s = opt(
        src,
        "sensors.gyro_bias_walk",
        &s.gyro_bias_walk,
        imu.gyro_bias_walk_rad_s_sqrt_s,
        non_negative,
        ">= 0 rad/s/sqrt(s)",
    )?;
    imu.accel_noise_m_s2 = opt(
        src,
        "sensors.accel_noise",
        &s.accel_noise,
        imu.accel_noise_m_s2,
        non_negative,
        ">= 0 m/s^2",
    )?;
    if let Some(b) = &s.gyro_bias {
        if !b.get_ref().iter().all(|v| v.is_finite()) {
            bail!(
                "{}: sensors.gyro_bias: must be finite {}",
                src.name,
                at(src, &b.span())
            );
        }
        imu.gyro_bias_rad_s = Vector3::from(*b.get_ref());
    }
    let mut sonar = SonarConfig::default();
    sonar.noise_m = opt(
        src,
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
        (Some(a), None) => checked(
            src,
            "sensors.alpha",
            a,
            |x| (0.0..1.0).contains(&x),
            "in [0, 1)",
        )?,
        (None, Some(t)) => alpha_from_time_constant(
            checked(src, "sensors.time_constant", t, positive, "> 0 s")?,
            0.01,
        ),
        (None, None) => DEFAULT_ALPHA,
        (Some(a), Some(_)) => bail!(
            "{}: sensors.alpha: give alpha or time_constant, not both {}",
            src.name,
            at(src, &a.span())
        ),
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
        Some((other, span)) => bail!(
            "{}: sensors.estimator: must be \"ideal\" or \"complementary\", got '{other}' {}",
            src.name,
            at(src, &span)
        ),
    };
    Ok((mode, estimator))
}

fn vec3(src: &Source, key: &str, v: &Option<Spanned<[f64; 3]>>) -> Result<Vector3<f64>> {
    match v {
        None => Ok(Vector3::zeros()),
        Some(v) if v.get_ref().iter().all(|x| x.is_finite()) => Ok(Vector3::from(*v.get_ref())),
        Some(v) => bail!("{}: {key}: must be finite {}", src.name, at(src, &v.span())),
    }
}

fn parse_disturbances(src: &Source, list: &[DisturbanceTable]) -> Result<Disturbances> {
    let mut out = Disturbances::none();
    for (i, d) in list.iter().enumerate() {
        let key = |k: &str| format!("disturbance[{i}].{k}");
        let t = opt(src, &key("t"), &d.t, 0.0, non_negative, ">= 0 s")?;
        let profile = match d.kind.get_ref().as_str() {
            "constant" => Profile::Constant,
            "step" => Profile::Step { t_s: t },
            "impulse" => Profile::Impulse {
                t_s: t,
                duration_s: opt(src, &key("duration"), &d.duration, 0.01, positive, "> 0 s")?,
            },
            "random" => Profile::Random {
                t_s: t,
                hold_s: opt(src, &key("hold"), &d.hold, 0.01, positive, "> 0 s")?,
                seed: d.seed.unwrap_or(1),
            },
            other => bail!(
                "{}: {}: must be constant, step, impulse or random, got '{other}' {}",
                src.name,
                key("kind"),
                at(src, &d.kind.span())
            ),
        };
        let dist = Disturbance {
            profile,
            force_in_world_n: vec3(src, &key("force"), &d.force)?,
            torque_in_body_n_m: vec3(src, &key("torque"), &d.torque)?,
        };
        if !out.add(dist) {
            bail!(
                "{}: disturbance: at most {} entries {}",
                src.name,
                quadlab_core::sim::disturbance::MAX_DISTURBANCES,
                at(src, &d.kind.span())
            );
        }
    }
    Ok(out)
}

fn parse_rig(src: &Source, r: Option<&RigTable>, params: &VehicleParams) -> Result<RigParams> {
    let d = RigParams::for_vehicle(params);
    let Some(r) = r else { return Ok(d) };
    Ok(RigParams {
        inertia_kg_m2: opt(
            src,
            "rig.inertia",
            &r.inertia,
            d.inertia_kg_m2,
            positive,
            "> 0 kg m^2",
        )?,
        viscous_friction_n_m_s: opt(
            src,
            "rig.viscous_friction",
            &r.viscous_friction,
            d.viscous_friction_n_m_s,
            non_negative,
            ">= 0 N m s",
        )?,
        coulomb_friction_n_m: opt(
            src,
            "rig.coulomb_friction",
            &r.coulomb_friction,
            d.coulomb_friction_n_m,
            non_negative,
            ">= 0 N m",
        )?,
        com_offset_m: opt(
            src,
            "rig.com_offset",
            &r.com_offset,
            d.com_offset_m,
            any,
            "finite",
        )?,
        mass_kg: opt(src, "rig.mass", &r.mass, d.mass_kg, positive, "> 0 kg")?,
        gravity_m_s2: d.gravity_m_s2,
    })
}

/// The closed-loop CSV header (open-loop columns, then the columns).
pub const HEADER: &str = "t,x,y,z,vx,vy,vz,phi,theta,psi,p,q,r,w1,w2,w3,w4,phi_ref,theta_ref,psi_ref,z_ref,phi_est,theta_est,psi_est,u1,u2,u3,u4";

/// Writes one closed-loop CSV row (the [`HEADER`] columns) of `sim` at
/// time `t_s`, with its newline. The browser's session writes its rows with
/// this too, so its export is the CLI's output byte for byte.
pub fn write_row(out: &mut dyn Write, t_s: f64, sim: &ClosedLoop) -> std::io::Result<()> {
    let s = sim.state();
    let stab = sim.stabilizer();
    let sp = stab.setpoint();
    let est = stab.estimate();
    let u = stab.commands().commands_pct;
    write_row_prefix(out, t_s, &s)?;
    writeln!(
        out,
        ",{},{},{},{},{},{},{},{},{},{},{}",
        Num(sp.euler_rad.x),
        Num(sp.euler_rad.y),
        Num(sp.euler_rad.z),
        Num(sp.altitude_m),
        Num(est.euler_rad.x),
        Num(est.euler_rad.y),
        Num(est.euler_rad.z),
        Num(u[0]),
        Num(u[1]),
        Num(u[2]),
        Num(u[3])
    )
}

/// Runs a closed-loop scenario, writing the CSV to `out` and a JSON summary
/// line (clamping and saturation counts) to stderr.
pub fn run(scn: &Scenario, spec: &ClosedSpec, out: &mut dyn Write) -> Result<()> {
    let (controller, _) = spec.tuned(scn, false)?;
    let mut sim = spec.simulator(scn, controller)?;
    writeln!(out, "{HEADER}").context("writing output")?;
    let mut result = Ok(());
    for n in 0..=scn.n_steps {
        write_row(out, scn.time_of_step(n), &sim).context("writing output")?;
        if n < scn.n_steps
            && let Err(e) = sim.step()
        {
            result = Err(anyhow!("{e}"));
            break;
        }
    }
    out.flush().context("writing output")?;
    let st = sim.stabilizer().stats();
    eprintln!(
        "{{\"clamped_commands\":{},\"saturated_ticks\":{},\"ticks\":{}}}",
        st.n_clamped_commands, st.n_saturated_ticks, st.n_ticks
    );
    result
}
