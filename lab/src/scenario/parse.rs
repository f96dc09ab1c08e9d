//! Reading a scenario file: its text with line numbers ([`Source`]) and the
//! TOML tables with the byte span of every value, not yet validated.

use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;

use crate::error::{ScenarioError, one_line};
use crate::num::Num;

/// The dotted name of the table a header line opens (`[controller.roll]`,
/// `[[inputs]]`, a comment after it ignored), or `None` if `line` is no
/// header.
fn table_header(line: &str) -> Option<String> {
    let t = line.trim_start();
    let inner = t.strip_prefix("[[").or_else(|| t.strip_prefix('['))?;
    let (name, _) = inner.split_once(']')?;
    Some(name.split('.').map(str::trim).collect::<Vec<_>>().join("."))
}

/// A TOML array of exactly `N` numbers. serde's `[f64; N]` takes the first
/// `N` elements of a longer array and ignores the rest, whatever their type
/// (`rotor_speeds = [620.6, 620.6, 620.6, 620.6, nan]` passed); this refuses
/// any other length with "expected an array of length N".
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exact<const N: usize>(pub [f64; N]);

impl<const N: usize> std::ops::Deref for Exact<N> {
    type Target = [f64; N];
    fn deref(&self) -> &[f64; N] {
        &self.0
    }
}

impl<'de, const N: usize> Deserialize<'de> for Exact<N> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<const N: usize>;
        impl<'de, const N: usize> serde::de::Visitor<'de> for V<N> {
            type Value = Exact<N>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "an array of length {N}")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Exact<N>, A::Error> {
                let mut out = [0.0; N];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
                }
                let mut extra = 0usize;
                while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    extra += 1;
                }
                if extra > 0 {
                    return Err(serde::de::Error::invalid_length(N + extra, &self));
                }
                Ok(Exact(out))
            }
        }
        d.deserialize_seq(V::<N>)
    }
}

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

    /// The dotted key (`vehicle.mass`, `inputs.t`) whose `key = value` line
    /// holds byte `offset`, from the table header above it; `None` if that
    /// line has no key.
    pub fn key_at(&self, offset: usize) -> Option<String> {
        let line_idx = self.line_of(offset) - 1;
        let table = self.table_above(line_idx);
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

    /// The dotted name of the table whose header is on line `line_idx`
    /// (0-based) or the nearest line above it; empty at the top level.
    fn table_above(&self, line_idx: usize) -> String {
        let mut table = String::new();
        for line in self.text.lines().take(line_idx + 1) {
            if let Some(name) = table_header(line) {
                table = name;
            }
        }
        table
    }

    /// The table whose header is on the line of byte `offset`, if that line
    /// is a header (`[controller.roll]` → `controller.roll`).
    fn header_at(&self, offset: usize) -> Option<String> {
        table_header(self.text.lines().nth(self.line_of(offset) - 1)?)
    }

    /// Parses `T`, turning a TOML error into one naming the key and line.
    pub fn parse<T: for<'de> Deserialize<'de>>(&self) -> Result<T, ScenarioError> {
        toml::from_str(self.text).map_err(|e| {
            let message = e.message().trim();
            let Some(span) = e.span() else {
                return self.error_without_line(None, message.to_string());
            };
            // A missing field is reported at its table: name the table.
            let key = if message.starts_with("missing field") {
                self.header_at(span.start)
            } else {
                self.key_at(span.start)
            };
            ScenarioError {
                file: self.name.to_string(),
                key,
                line: Some(self.line_of(span.start)),
                is_default: false,
                message: one_line(message),
                source: None,
            }
        })
    }

    /// The error "`key`: `message` (line of `span`)".
    pub fn error(&self, key: &str, span: &Range<usize>, message: String) -> ScenarioError {
        ScenarioError {
            file: self.name.to_string(),
            key: Some(key.to_string()),
            line: Some(self.line_of(span.start)),
            is_default: false,
            message: one_line(&message),
            source: None,
        }
    }

    /// [`Source::error`] for a value that may be absent from the file:
    /// "`key`: `message` (default)" when `span` is `None`.
    pub fn error_or_default(
        &self,
        key: &str,
        span: Option<Range<usize>>,
        message: String,
    ) -> ScenarioError {
        match span {
            Some(span) => self.error(key, &span, message),
            None => ScenarioError {
                is_default: true,
                ..self.error_without_line(Some(key), message)
            },
        }
    }

    /// The error "`key`: `message`" with no line (a value that is missing or
    /// comes from a default).
    pub fn error_without_line(&self, key: Option<&str>, message: String) -> ScenarioError {
        ScenarioError {
            file: self.name.to_string(),
            key: key.map(str::to_string),
            line: None,
            is_default: false,
            message: one_line(&message),
            source: None,
        }
    }

    /// Checks `v` against `ok`, else "key: must be RULE, got V (line N)".
    pub(crate) fn checked(
        &self,
        key: &str,
        v: &Spanned<f64>,
        ok: fn(f64) -> bool,
        rule: &str,
    ) -> Result<f64, ScenarioError> {
        let x = *v.get_ref();
        if x.is_finite() && ok(x) {
            Ok(x)
        } else {
            Err(self.error(key, &v.span(), format!("must be {rule}, got {}", Num(x))))
        }
    }

    /// [`Source::checked`] for an optional value, `default` when absent.
    pub(crate) fn opt(
        &self,
        key: &str,
        v: &Option<Spanned<f64>>,
        default: f64,
        ok: fn(f64) -> bool,
        rule: &str,
    ) -> Result<f64, ScenarioError> {
        match v {
            None => Ok(default),
            Some(v) => self.checked(key, v, ok, rule),
        }
    }
}

/// Whether `x > 0`.
pub(crate) fn positive(x: f64) -> bool {
    x > 0.0
}
/// Whether `x >= 0`.
pub(crate) fn non_negative(x: f64) -> bool {
    x >= 0.0
}
/// Any finite value.
pub(crate) fn any(_: f64) -> bool {
    true
}

/// The `[vehicle]` table.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct VehicleTable {
    pub(super) preset: Option<Spanned<String>>,
    pub(super) mass: Option<Spanned<f64>>,
    pub(super) gravity: Option<Spanned<f64>>,
    pub(super) arm_length: Option<Spanned<f64>>,
    pub(super) thrust_coefficient: Option<Spanned<f64>>,
    pub(super) torque_coefficient: Option<Spanned<f64>>,
    pub(super) linear_drag: Option<Spanned<f64>>,
    pub(super) inertia: Option<Spanned<Exact<3>>>,
    pub(super) motors: Option<Spanned<Vec<MotorTable>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MotorTable {
    pub(super) position: Spanned<Exact<2>>,
    pub(super) spin: Spanned<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct InitialTable {
    pub(super) position: Option<Spanned<Exact<3>>>,
    pub(super) velocity: Option<Spanned<Exact<3>>>,
    pub(super) euler: Option<Spanned<Exact<3>>>,
    pub(super) body_rates: Option<Spanned<Exact<3>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct InputEntry {
    pub(super) t: Spanned<f64>,
    pub(super) rotor_speeds: Spanned<Exact<4>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ScenarioFile {
    pub(super) model: Option<Spanned<String>>,
    pub(super) dt: Spanned<f64>,
    pub(super) duration: Spanned<f64>,
    pub(super) integrator: Option<Spanned<String>>,
    pub(super) vehicle: Option<VehicleTable>,
    pub(super) initial: Option<InitialTable>,
    pub(super) inputs: Option<Spanned<Vec<InputEntry>>>,
    pub(super) controller: Option<ControllerTable>,
    pub(super) reference: Option<ReferenceTable>,
    pub(super) sensors: Option<SensorsTable>,
    pub(super) actuator: Option<ActuatorTable>,
    pub(super) disturbance: Option<Vec<DisturbanceTable>>,
    pub(super) rig: Option<RigTable>,
    /// Written by `quadlab identify --write`; not used by `simulate`.
    #[allow(dead_code)]
    pub(super) identified: Option<toml::Table>,
}

/// A file holding (at least) a `[vehicle]` table, for `quadlab lagrange`.
#[derive(Debug, Deserialize)]
pub struct VehicleFile {
    pub(super) vehicle: Option<VehicleTable>,
}

/// PID gains of one axis (`[controller.roll]` …).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct GainsTable {
    pub(super) kp: Spanned<f64>,
    pub(super) ki: Option<Spanned<f64>>,
    pub(super) kd: Option<Spanned<f64>>,
    pub(super) tf: Option<Spanned<f64>>,
    pub(super) b: Option<Spanned<f64>>,
    pub(super) tr: Option<Spanned<f64>>,
    pub(super) rate_kp: Option<Spanned<f64>>,
}

/// `[controller]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ControllerTable {
    pub(super) mode: Option<Spanned<String>>,
    pub(super) period: Option<Spanned<f64>>,
    pub(super) altitude_hold: Option<bool>,
    pub(super) phase_margin: Option<Spanned<f64>>,
    pub(super) integral_ratio: Option<Spanned<f64>>,
    pub(super) roll_crossover: Option<Spanned<f64>>,
    pub(super) pitch_crossover: Option<Spanned<f64>>,
    pub(super) yaw_crossover: Option<Spanned<f64>>,
    pub(super) altitude_crossover: Option<Spanned<f64>>,
    pub(super) max_rate: Option<Spanned<f64>>,
    pub(super) link_loss_at: Option<Spanned<f64>>,
    pub(super) roll: Option<GainsTable>,
    pub(super) pitch: Option<GainsTable>,
    pub(super) yaw: Option<GainsTable>,
    pub(super) altitude: Option<GainsTable>,
}

/// One `[[reference.steps]]` entry.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StepTable {
    pub(super) t: Spanned<f64>,
    pub(super) roll_deg: Option<Spanned<f64>>,
    pub(super) pitch_deg: Option<Spanned<f64>>,
    pub(super) yaw_deg: Option<Spanned<f64>>,
    pub(super) altitude: Option<Spanned<f64>>,
}

/// `[reference.square_wave]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SquareTable {
    pub(super) target: Spanned<String>,
    pub(super) amplitude: Spanned<f64>,
    pub(super) period: Option<Spanned<f64>>,
    pub(super) start: Option<Spanned<f64>>,
    pub(super) base: Option<Spanned<f64>>,
    pub(super) plus_motor: Option<Spanned<usize>>,
    pub(super) minus_motor: Option<Spanned<usize>>,
}

/// `[reference]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ReferenceTable {
    pub(super) roll_deg: Option<Spanned<f64>>,
    pub(super) pitch_deg: Option<Spanned<f64>>,
    pub(super) yaw_deg: Option<Spanned<f64>>,
    pub(super) altitude: Option<Spanned<f64>>,
    pub(super) steps: Option<Vec<StepTable>>,
    pub(super) square_wave: Option<SquareTable>,
}

/// `[sensors]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SensorsTable {
    pub(super) kind: Option<Spanned<String>>,
    pub(super) seed: Option<u64>,
    pub(super) estimator: Option<Spanned<String>>,
    pub(super) alpha: Option<Spanned<f64>>,
    pub(super) time_constant: Option<Spanned<f64>>,
    pub(super) gyro_noise: Option<Spanned<f64>>,
    pub(super) gyro_bias: Option<Spanned<Exact<3>>>,
    pub(super) gyro_bias_walk: Option<Spanned<f64>>,
    pub(super) accel_noise: Option<Spanned<f64>>,
    pub(super) sonar_noise: Option<Spanned<f64>>,
}

/// `[actuator]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ActuatorTable {
    pub(super) thrust_csv: Option<Spanned<String>>,
    pub(super) degree: Option<Spanned<usize>>,
    pub(super) motor_lag: Option<Spanned<f64>>,
}

/// One `[[disturbance]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DisturbanceTable {
    pub(super) kind: Spanned<String>,
    pub(super) t: Option<Spanned<f64>>,
    pub(super) duration: Option<Spanned<f64>>,
    pub(super) hold: Option<Spanned<f64>>,
    pub(super) seed: Option<u64>,
    pub(super) force: Option<Spanned<Exact<3>>>,
    pub(super) torque: Option<Spanned<Exact<3>>>,
}

/// `[rig]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RigTable {
    pub(super) inertia: Option<Spanned<f64>>,
    pub(super) viscous_friction: Option<Spanned<f64>>,
    pub(super) coulomb_friction: Option<Spanned<f64>>,
    pub(super) com_offset: Option<Spanned<f64>>,
    pub(super) mass: Option<Spanned<f64>>,
}
