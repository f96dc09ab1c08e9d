//! Scenario files (`docs/scenarios.md`): parsing with line numbers, and the
//! open-loop run that writes CSV.

use std::io::Write;
use std::ops::Range;

use anyhow::{Context, Result, anyhow, bail};
use nalgebra::Vector3;
use quadlab_core::model::params::{
    LayoutPreset, Motor, MotorLayout, ParamError, Spin, VehicleParams, VehiclePreset, VehicleSpec,
};
use quadlab_core::model::state::{N_MOTORS, State};
use quadlab_core::sim::integrate::Integrator;
use quadlab_core::sim::{MAX_ABS_PITCH_RAD, ModelKind, Simulator};
use serde::Deserialize;
use toml::Spanned;

/// A scenario file's text with its name, to turn byte spans into lines.
pub struct Source<'a> {
    /// File name shown in messages.
    pub name: &'a str,
    /// File contents.
    pub text: &'a str,
}

impl Source<'_> {
    /// 1-based line of byte `offset`.
    pub fn line_of(&self, offset: usize) -> usize {
        self.text.as_bytes()[..offset.min(self.text.len())]
            .iter()
            .filter(|b| **b == b'\n')
            .count()
            + 1
    }

    fn at(&self, span: &Range<usize>) -> String {
        format!("(line {})", self.line_of(span.start))
    }

    /// The dotted key (`vehicle.mass`, `inputs.t`) whose `key = value` line
    /// holds byte `offset`, from the table header above it; `None` if that
    /// line has no key.
    pub fn key_at(&self, offset: usize) -> Option<String> {
        let line_idx = self.line_of(offset) - 1;
        let mut table = String::new();
        for line in self.text.lines().take(line_idx) {
            let t = line.trim();
            if t.starts_with('[') {
                table = t.trim_matches(|c| c == '[' || c == ']').trim().to_string();
            }
        }
        let line = self.text.lines().nth(line_idx)?;
        let (key, _) = line.split_once('=')?;
        let key = key.trim();
        if key.is_empty()
            || !key
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
        {
            return None;
        }
        Some(if table.is_empty() {
            key.to_string()
        } else {
            format!("{table}.{key}")
        })
    }

    /// Parses `T`, turning a TOML error into one line naming the key and line.
    pub fn parse<T: for<'de> Deserialize<'de>>(&self) -> Result<T> {
        toml::from_str(self.text).map_err(|e| {
            let msg = e.message().trim().replace('\n', " ");
            let Some(span) = e.span() else {
                return anyhow!("{}: {msg}", self.name);
            };
            match self
                .key_at(span.start)
                .filter(|_| !msg.starts_with("missing field"))
            {
                Some(key) => anyhow!("{}: {key}: {msg} {}", self.name, self.at(&span)),
                None => anyhow!("{}: {msg} {}", self.name, self.at(&span)),
            }
        })
    }
}

/// The `[vehicle]` table.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleTable {
    preset: Option<Spanned<String>>,
    mass: Option<Spanned<f64>>,
    gravity: Option<Spanned<f64>>,
    arm_length: Option<Spanned<f64>>,
    thrust_coefficient: Option<Spanned<f64>>,
    torque_coefficient: Option<Spanned<f64>>,
    linear_drag: Option<Spanned<f64>>,
    inertia: Option<Spanned<[f64; 3]>>,
    motors: Option<Spanned<Vec<MotorTable>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MotorTable {
    position: Spanned<[f64; 2]>,
    spin: Spanned<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct InitialTable {
    position: Option<Spanned<[f64; 3]>>,
    velocity: Option<Spanned<[f64; 3]>>,
    euler: Option<Spanned<[f64; 3]>>,
    body_rates: Option<Spanned<[f64; 3]>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct InputEntry {
    t: Spanned<f64>,
    rotor_speeds: Spanned<[f64; 4]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    model: Option<Spanned<String>>,
    dt: Spanned<f64>,
    duration: Spanned<f64>,
    integrator: Option<Spanned<String>>,
    vehicle: Option<VehicleTable>,
    initial: Option<InitialTable>,
    inputs: Option<Spanned<Vec<InputEntry>>>,
    controller: Option<crate::closed::ControllerTable>,
    reference: Option<crate::closed::ReferenceTable>,
    sensors: Option<crate::closed::SensorsTable>,
    actuator: Option<crate::closed::ActuatorTable>,
    disturbance: Option<Vec<crate::closed::DisturbanceTable>>,
    rig: Option<crate::closed::RigTable>,
    /// Written by `quadlab identify --write`; not used by `simulate`.
    #[allow(dead_code)]
    identified: Option<toml::Table>,
}

/// A file holding (at least) a `[vehicle]` table, for `quadlab lagrange`.
#[derive(Debug, Deserialize)]
pub struct VehicleFile {
    vehicle: Option<VehicleTable>,
}

impl VehicleFile {
    /// The validated vehicle.
    pub fn params(&self, src: &Source) -> Result<VehicleParams> {
        vehicle_params(
            src,
            self.vehicle.as_ref().unwrap_or(&VehicleTable::default()),
        )
    }
}

/// Builds and validates the vehicle of a `[vehicle]` table.
pub fn vehicle_params(src: &Source, v: &VehicleTable) -> Result<VehicleParams> {
    let preset = match &v.preset {
        None => VehiclePreset::PaperEq9,
        Some(p) => VehiclePreset::from_name(p.get_ref()).ok_or_else(|| {
            let names: Vec<_> = VehiclePreset::ALL.iter().map(|p| p.name()).collect();
            anyhow!(
                "{}: vehicle.preset: unknown preset '{}', expected one of {} {}",
                src.name,
                p.get_ref(),
                names.join(", "),
                src.at(&p.span())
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
        spec.inertia_kg_m2 = *i.get_ref();
    }
    spec.layout = MotorLayout::preset(preset.layout(), spec.arm_length_m);
    if let Some(motors) = &v.motors {
        let list = motors.get_ref();
        if list.len() != N_MOTORS {
            bail!(
                "{}: vehicle.motors: need exactly {N_MOTORS} [[vehicle.motors]] tables, got {} {}",
                src.name,
                list.len(),
                src.at(&motors.span())
            );
        }
        for (slot, m) in spec.layout.motors.iter_mut().zip(list) {
            let spin = Spin::from_name(m.spin.get_ref()).ok_or_else(|| {
                anyhow!(
                    "{}: vehicle.motors.spin: must be \"ccw\" or \"cw\", got '{}' {}",
                    src.name,
                    m.spin.get_ref(),
                    src.at(&m.spin.span())
                )
            })?;
            *slot = Motor {
                position_m: *m.position.get_ref(),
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
        match span {
            Some(span) => anyhow!("{}: vehicle.{e} {}", src.name, src.at(&span)),
            None => anyhow!(
                "{}: vehicle.{e} (from preset '{}')",
                src.name,
                preset.name()
            ),
        }
    })
}

/// A parsed, validated scenario.
#[derive(Debug)]
pub struct Scenario {
    /// The model.
    pub model: ModelKind,
    /// The integrator.
    pub integrator: Integrator,
    /// Step [s].
    pub dt_s: f64,
    /// Number of steps: round(duration / dt).
    pub n_steps: u64,
    /// The vehicle.
    pub params: VehicleParams,
    /// Initial state (rotor speeds from the first input).
    pub initial: State,
    /// `(step index, rotor speeds)`: the speeds hold from that step on
    /// (open loop; empty in closed loop).
    pub inputs: Vec<(u64, [f64; N_MOTORS])>,
    /// The closed-loop settings, if the scenario has a `[controller]` table.
    pub closed: Option<crate::closed::ClosedSpec>,
    /// `model = "rig-single-axis"`: the single-axis rig (closed loop only).
    pub rig: bool,
}

fn finite3(src: &Source, key: &str, v: &Option<Spanned<[f64; 3]>>) -> Result<Vector3<f64>> {
    let Some(v) = v else {
        return Ok(Vector3::zeros());
    };
    for (i, x) in v.get_ref().iter().enumerate() {
        if !x.is_finite() {
            bail!(
                "{}: initial.{key}[{i}]: must be finite, got {x} {}",
                src.name,
                src.at(&v.span())
            );
        }
    }
    Ok(Vector3::from(*v.get_ref()))
}

impl Scenario {
    /// Parses and validates a scenario file.
    pub fn parse(src: &Source) -> Result<Scenario> {
        let file: ScenarioFile = src.parse()?;
        let rig = file
            .model
            .as_ref()
            .is_some_and(|m| m.get_ref() == crate::closed::RIG_MODEL);
        let model = match &file.model {
            None => ModelKind::NewtonEuler,
            Some(_) if rig => ModelKind::NewtonEuler,
            Some(m) => ModelKind::from_name(m.get_ref()).ok_or_else(|| {
                let mut names: Vec<_> = ModelKind::ALL.iter().map(|k| k.name()).collect();
                names.push(crate::closed::RIG_MODEL);
                anyhow!(
                    "{}: model: unknown model '{}', expected one of {} {}",
                    src.name,
                    m.get_ref(),
                    names.join(", "),
                    src.at(&m.span())
                )
            })?,
        };
        let integrator = match &file.integrator {
            None => Integrator::Rk4,
            Some(i) => Integrator::from_name(i.get_ref()).ok_or_else(|| {
                anyhow!(
                    "{}: integrator: unknown integrator '{}', expected rk4 or euler {}",
                    src.name,
                    i.get_ref(),
                    src.at(&i.span())
                )
            })?,
        };
        let dt_s = *file.dt.get_ref();
        if !(dt_s.is_finite() && dt_s > 0.0) {
            bail!(
                "{}: dt: must be > 0, got {dt_s} {}",
                src.name,
                src.at(&file.dt.span())
            );
        }
        let duration = *file.duration.get_ref();
        if !(duration.is_finite() && duration >= 0.0) || duration / dt_s > 1e9 {
            bail!(
                "{}: duration: must be >= 0 and at most 1e9 steps, got {duration} {}",
                src.name,
                src.at(&file.duration.span())
            );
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
            (Some(i), true) => bail!(
                "{}: inputs: give [[inputs]] (open loop) or a [controller] table (closed loop), not both {}",
                src.name,
                src.at(&i.span())
            ),
            (None, false) => bail!(
                "{}: inputs: need [[inputs]] entries (open loop) or a [controller] table (closed loop)",
                src.name
            ),
        };
        if entries.is_empty() && !closed_loop {
            let span = file.inputs.as_ref().map(Spanned::span).unwrap_or(0..0);
            bail!(
                "{}: inputs: need at least one [[inputs]] entry {}",
                src.name,
                src.at(&span)
            );
        }
        if rig && !closed_loop {
            let span = file.model.as_ref().map(Spanned::span).unwrap_or(0..0);
            bail!(
                "{}: model: \"{}\" runs closed loop only: add a [controller] table {}",
                src.name,
                crate::closed::RIG_MODEL,
                src.at(&span)
            );
        }
        let mut inputs: Vec<(u64, [f64; N_MOTORS])> = Vec::with_capacity(entries.len());
        for (idx, e) in entries.iter().enumerate() {
            let t = *e.t.get_ref();
            if !(t.is_finite() && t >= 0.0) {
                bail!(
                    "{}: inputs[{idx}].t: must be >= 0, got {t} {}",
                    src.name,
                    src.at(&e.t.span())
                );
            }
            let step = (t / dt_s).round() as u64;
            if idx == 0 && step != 0 {
                bail!(
                    "{}: inputs[0].t: the first input must start at t = 0, got {t} {}",
                    src.name,
                    src.at(&e.t.span())
                );
            }
            if let Some((prev, _)) = inputs.last()
                && step <= *prev
                && idx > 0
            {
                bail!(
                    "{}: inputs[{idx}].t: must come at least one step (dt) after the previous entry, got {t} {}",
                    src.name,
                    src.at(&e.t.span())
                );
            }
            let w = *e.rotor_speeds.get_ref();
            for (m, wi) in w.iter().enumerate() {
                if !(wi.is_finite() && *wi >= 0.0) {
                    bail!(
                        "{}: inputs[{idx}].rotor_speeds[{m}]: must be finite and >= 0, got {wi} {}",
                        src.name,
                        src.at(&e.rotor_speeds.span())
                    );
                }
            }
            inputs.push((step, w));
        }

        let init = file.initial.unwrap_or_default();
        let euler = finite3(src, "euler", &init.euler)?;
        if euler.y.abs() >= MAX_ABS_PITCH_RAD {
            let span = init.euler.as_ref().map(Spanned::span).unwrap_or(0..0);
            bail!(
                "{}: initial.euler[1]: |theta| must be < {:.1} deg (ZYX singularity), got {} {}",
                src.name,
                MAX_ABS_PITCH_RAD.to_degrees(),
                euler.y,
                src.at(&span)
            );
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
            Some(c) => Some(crate::closed::ClosedSpec::parse(
                src,
                &crate::closed::Sections {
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

    /// The simulator at t = 0.
    pub fn simulator(&self) -> Result<Simulator> {
        Simulator::new(
            self.model.build(self.params),
            self.integrator,
            self.dt_s,
            &self.initial,
        )
        .map_err(|e| anyhow!("{e}"))
    }

    /// t = n·dt [s], computed as n / (1/dt) when 1/dt is a whole number (as
    /// for dt = 0.001), so that the CSV shows 0.009 rather than 0.009000000000000001.
    pub fn time_of_step(&self, n: u64) -> f64 {
        let rate = 1.0 / self.dt_s;
        if (rate - rate.round()).abs() < 1e-9 * rate {
            n as f64 / rate.round()
        } else {
            n as f64 * self.dt_s
        }
    }

    /// Runs the scenario, writing CSV to `out`. Rows already written stay
    /// written if the run stops early; the error names time and variable.
    pub fn run(&self, out: &mut dyn Write) -> Result<()> {
        if let Some(closed) = &self.closed {
            return crate::closed::run(self, closed, out);
        }
        let mut sim = self.simulator()?;
        writeln!(out, "t,x,y,z,vx,vy,vz,phi,theta,psi,p,q,r,w1,w2,w3,w4")
            .context("writing output")?;
        let mut next_input = 1;
        for n in 0..=self.n_steps {
            if let Some((step, w)) = self.inputs.get(next_input)
                && *step == n
            {
                sim.set_rotor_speeds(*w).map_err(|e| anyhow!("{e}"))?;
                next_input += 1;
            }
            write_row(out, self.time_of_step(n), &sim.state()).context("writing output")?;
            if n < self.n_steps {
                sim.step().map_err(|e| anyhow!("{e}"))?;
            }
        }
        out.flush().context("writing output")?;
        Ok(())
    }
}

/// Shortest round-trip decimal; exponent form for very small or large magnitudes.
#[allow(missing_docs)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || (1e-4..1e15).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

/// Writes the open-loop columns `t,x,…,w4` of `s` (no newline).
pub fn write_row_prefix(out: &mut dyn Write, t: f64, s: &State) -> std::io::Result<()> {
    write!(out, "{}", Num(t))?;
    for v in [s.position, s.velocity, s.euler, s.body_rates] {
        write!(out, ",{},{},{}", Num(v.x), Num(v.y), Num(v.z))?;
    }
    let [w1, w2, w3, w4] = s.rotor_speeds.map(Num);
    write!(out, ",{w1},{w2},{w3},{w4}")
}

/// Writes one open-loop CSV row `t,x,…,w4` of `s`, with its newline.
pub fn write_row(out: &mut dyn Write, t: f64, s: &State) -> std::io::Result<()> {
    write!(out, "{}", Num(t))?;
    for v in [s.position, s.velocity, s.euler, s.body_rates] {
        write!(out, ",{},{},{}", Num(v.x), Num(v.y), Num(v.z))?;
    }
    let [w1, w2, w3, w4] = s.rotor_speeds.map(Num);
    writeln!(out, ",{w1},{w2},{w3},{w4}")
}

/// Layout names, for help texts.
pub fn layout_names() -> String {
    LayoutPreset::ALL
        .iter()
        .map(|p| p.name())
        .collect::<Vec<_>>()
        .join(", ")
}
