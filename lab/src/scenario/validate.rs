//! Validating a scenario file's tables into a [`Scenario`]: the vehicle
//! (through the core's [`VehicleParams::new`]), the run, the open-loop
//! inputs and the initial state; the closed-loop tables go to
//! `validate_closed`.

use nalgebra::Vector3;
use quadlab_core::model::params::{
    Motor, MotorLayout, ParamError, Spin, VehicleParams, VehiclePreset, VehicleSpec,
};
use quadlab_core::model::state::{N_MOTORS, State};
use quadlab_core::sim::integrate::Integrator;
use quadlab_core::sim::{MAX_ABS_PITCH_RAD, ModelKind};
use toml::Spanned;

use super::parse::{Exact, ScenarioFile, Source, VehicleFile, VehicleTable};
use super::validate_closed::{Sections, closed_spec};
use super::{RIG_MODEL, Scenario};
use crate::error::ScenarioError;

/// The most steps a scenario may ask for: 1e8 (about half a minute of
/// Newton–Euler RK4 on one core, a few minutes closed loop), where 1e9 would
/// have run for some 40 minutes.
pub const MAX_STEPS: u64 = 100_000_000;

impl VehicleFile {
    /// The validated vehicle.
    pub fn params(&self, src: &Source) -> Result<VehicleParams, ScenarioError> {
        vehicle_params(
            src,
            self.vehicle.as_ref().unwrap_or(&VehicleTable::default()),
        )
    }
}

/// Builds and validates the vehicle of a `[vehicle]` table.
fn vehicle_params(src: &Source, v: &VehicleTable) -> Result<VehicleParams, ScenarioError> {
    let preset = match &v.preset {
        None => VehiclePreset::PaperEq9,
        Some(p) => VehiclePreset::from_name(p.get_ref()).ok_or_else(|| {
            let names: Vec<_> = VehiclePreset::ALL.iter().map(|p| p.name()).collect();
            src.error(
                "vehicle.preset",
                &p.span(),
                format!(
                    "unknown preset '{}', expected one of {}",
                    p.get_ref(),
                    names.join(", ")
                ),
            )
        })?,
    };
    let mut spec: VehicleSpec = preset.spec();
    let set = |slot: &mut f64, value: &Option<Spanned<f64>>| {
        if let Some(v) = value {
            *slot = *v.get_ref();
        }
    };
    set(&mut spec.mass_kg, &v.mass);
    set(&mut spec.gravity_m_s2, &v.gravity);
    set(&mut spec.arm_length_m, &v.arm_length);
    set(&mut spec.thrust_coefficient, &v.thrust_coefficient);
    set(&mut spec.torque_coefficient, &v.torque_coefficient);
    set(&mut spec.linear_drag, &v.linear_drag);
    if let Some(i) = &v.inertia {
        spec.inertia_kg_m2 = i.get_ref().0;
    }
    spec.layout = MotorLayout::preset(preset.layout(), spec.arm_length_m);
    if let Some(motors) = &v.motors {
        let list = motors.get_ref();
        if list.len() != N_MOTORS {
            return Err(src.error(
                "vehicle.motors",
                &motors.span(),
                format!(
                    "need exactly {N_MOTORS} [[vehicle.motors]] tables, got {}",
                    list.len()
                ),
            ));
        }
        for (slot, m) in spec.layout.motors.iter_mut().zip(list) {
            let spin = Spin::from_name(m.spin.get_ref()).ok_or_else(|| {
                src.error(
                    "vehicle.motors.spin",
                    &m.spin.span(),
                    format!("must be \"ccw\" or \"cw\", got '{}'", m.spin.get_ref()),
                )
            })?;
            *slot = Motor {
                position_m: m.position.get_ref().0,
                spin,
            };
        }
    }
    VehicleParams::new(spec).map_err(|e| {
        let span = match e {
            ParamError::MotorPosition { motor_idx } => v
                .motors
                .as_ref()
                .and_then(|m| m.get_ref().get(motor_idx))
                .map(|m| m.position.span()),
            ParamError::SingularLayout => v.motors.as_ref().map(Spanned::span),
            _ => match e.field() {
                "mass" => v.mass.as_ref().map(Spanned::span),
                "gravity" => v.gravity.as_ref().map(Spanned::span),
                "arm_length" => v.arm_length.as_ref().map(Spanned::span),
                "thrust_coefficient" => v.thrust_coefficient.as_ref().map(Spanned::span),
                "torque_coefficient" => v.torque_coefficient.as_ref().map(Spanned::span),
                "linear_drag" => v.linear_drag.as_ref().map(Spanned::span),
                _ => v.inertia.as_ref().map(Spanned::span),
            },
        };
        // `ParamError` shows as "FIELD: RULE"; the key is `vehicle.FIELD`.
        let key = format!("vehicle.{}", e.field());
        let full = e.to_string();
        let rule = full
            .strip_prefix(e.field())
            .and_then(|r| r.strip_prefix(": "))
            .unwrap_or(&full)
            .to_string();
        match span {
            Some(span) => src.error(&key, &span, rule),
            None => src.error_without_line(
                Some(&key),
                format!("{rule} (from preset '{}')", preset.name()),
            ),
        }
    })
}

fn finite3(
    src: &Source,
    key: &str,
    v: &Option<Spanned<Exact<3>>>,
) -> Result<Vector3<f64>, ScenarioError> {
    let Some(v) = v else {
        return Ok(Vector3::zeros());
    };
    for (i, x) in v.get_ref().iter().enumerate() {
        if !x.is_finite() {
            return Err(src.error(
                &format!("initial.{key}[{i}]"),
                &v.span(),
                format!("must be finite, got {x}"),
            ));
        }
    }
    Ok(Vector3::from(v.get_ref().0))
}

impl Scenario {
    /// Parses and validates a scenario file.
    pub fn parse(src: &Source) -> Result<Scenario, ScenarioError> {
        let file: ScenarioFile = src.parse()?;
        validate(src, file)
    }
}

fn validate(src: &Source, file: ScenarioFile) -> Result<Scenario, ScenarioError> {
    let rig = file
        .model
        .as_ref()
        .is_some_and(|m| m.get_ref() == RIG_MODEL);
    let model = match &file.model {
        None => ModelKind::NewtonEuler,
        Some(_) if rig => ModelKind::NewtonEuler,
        Some(m) => ModelKind::from_name(m.get_ref()).ok_or_else(|| {
            let mut names: Vec<_> = ModelKind::ALL.iter().map(|k| k.name()).collect();
            names.push(RIG_MODEL);
            src.error(
                "model",
                &m.span(),
                format!(
                    "unknown model '{}', expected one of {}",
                    m.get_ref(),
                    names.join(", ")
                ),
            )
        })?,
    };
    let integrator = match &file.integrator {
        None => Integrator::Rk4,
        Some(i) => Integrator::from_name(i.get_ref()).ok_or_else(|| {
            src.error(
                "integrator",
                &i.span(),
                format!(
                    "unknown integrator '{}', expected rk4 or euler",
                    i.get_ref()
                ),
            )
        })?,
    };
    let dt_s = *file.dt.get_ref();
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(src.error("dt", &file.dt.span(), format!("must be > 0, got {dt_s}")));
    }
    let duration = *file.duration.get_ref();
    if !(duration.is_finite() && duration >= 0.0) || duration / dt_s > MAX_STEPS as f64 {
        return Err(src.error(
            "duration",
            &file.duration.span(),
            format!(
                "must be >= 0 and at most {MAX_STEPS} steps of dt = {dt_s} s, got {duration} s \
                 ({:.3e} steps)",
                duration / dt_s
            ),
        ));
    }
    let n_steps = (duration / dt_s).round() as u64;
    let params = vehicle_params(
        src,
        file.vehicle.as_ref().unwrap_or(&VehicleTable::default()),
    )?;

    let closed_loop = file.controller.is_some();
    let empty = Vec::new();
    let entries = match (&file.inputs, closed_loop) {
        (Some(i), false) => i.get_ref(),
        (None, true) => &empty,
        (Some(i), true) => {
            return Err(src.error(
                "inputs",
                &i.span(),
                "give [[inputs]] (open loop) or a [controller] table (closed loop), not both"
                    .to_string(),
            ));
        }
        (None, false) => {
            return Err(src.error_without_line(
                Some("inputs"),
                "need [[inputs]] entries (open loop) or a [controller] table (closed loop)"
                    .to_string(),
            ));
        }
    };
    if entries.is_empty() && !closed_loop {
        let span = file.inputs.as_ref().map(Spanned::span);
        return Err(src.error_or_default(
            "inputs",
            span,
            "need at least one [[inputs]] entry".to_string(),
        ));
    }
    if rig && !closed_loop {
        let span = file.model.as_ref().map(Spanned::span);
        return Err(src.error_or_default(
            "model",
            span,
            format!("\"{RIG_MODEL}\" runs closed loop only: add a [controller] table"),
        ));
    }
    let mut inputs: Vec<(u64, [f64; N_MOTORS])> = Vec::with_capacity(entries.len());
    for (idx, e) in entries.iter().enumerate() {
        let t = *e.t.get_ref();
        let t_key = format!("inputs[{idx}].t");
        if !(t.is_finite() && t >= 0.0) {
            return Err(src.error(&t_key, &e.t.span(), format!("must be >= 0, got {t}")));
        }
        let step = (t / dt_s).round() as u64;
        if idx == 0 && step != 0 {
            return Err(src.error(
                &t_key,
                &e.t.span(),
                format!("the first input must start at t = 0, got {t}"),
            ));
        }
        if let Some((prev, _)) = inputs.last()
            && step <= *prev
            && idx > 0
        {
            return Err(src.error(
                &t_key,
                &e.t.span(),
                format!("must come at least one step (dt) after the previous entry, got {t}"),
            ));
        }
        let w = e.rotor_speeds.get_ref().0;
        for (m, wi) in w.iter().enumerate() {
            if !(wi.is_finite() && *wi >= 0.0) {
                return Err(src.error(
                    &format!("inputs[{idx}].rotor_speeds[{m}]"),
                    &e.rotor_speeds.span(),
                    format!("must be finite and >= 0, got {wi}"),
                ));
            }
        }
        inputs.push((step, w));
    }

    let init = file.initial.unwrap_or_default();
    let euler = finite3(src, "euler", &init.euler)?;
    if euler.y.abs() >= MAX_ABS_PITCH_RAD {
        let span = init.euler.as_ref().map(Spanned::span);
        return Err(src.error_or_default(
            "initial.euler[1]",
            span,
            format!(
                "|theta| must be < {:.1} deg (ZYX singularity), got {}",
                MAX_ABS_PITCH_RAD.to_degrees(),
                euler.y
            ),
        ));
    }
    let initial = State {
        position: finite3(src, "position", &init.position)?,
        velocity: finite3(src, "velocity", &init.velocity)?,
        euler,
        body_rates: finite3(src, "body_rates", &init.body_rates)?,
        rotor_speeds: inputs
            .first()
            .map(|i| i.1)
            .or_else(|| params.hover_rotor_speeds())
            .unwrap_or([params.hover_rotor_speed_rad_s(); N_MOTORS]),
    };
    let closed = match &file.controller {
        None => None,
        Some(c) => Some(closed_spec(
            src,
            &Sections {
                controller: c,
                reference: file.reference.as_ref(),
                sensors: file.sensors.as_ref(),
                actuator: file.actuator.as_ref(),
                disturbance: file.disturbance.as_deref().unwrap_or(&[]),
                rig: file.rig.as_ref(),
            },
            &params,
            &initial,
            dt_s,
        )?),
    };
    Ok(Scenario {
        model,
        integrator,
        dt_s,
        n_steps,
        params,
        initial,
        inputs,
        closed,
        rig,
    })
}
