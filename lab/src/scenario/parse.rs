//! Reading a scenario file: its text with line numbers ([`Source`]) and the
//! TOML tables with the byte span of every value, not yet validated.

use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;

use crate::error::ScenarioError;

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

    /// Parses `T`, turning a TOML error into one naming the key and line.
    pub fn parse<T: for<'de> Deserialize<'de>>(&self) -> Result<T, ScenarioError> {
        toml::from_str(self.text).map_err(|e| {
            let message = e.message().trim().replace('\n', " ");
            let Some(span) = e.span() else {
                return self.error_without_line(None, message);
            };
            let key = self
                .key_at(span.start)
                .filter(|_| !message.starts_with("missing field"));
            ScenarioError {
                file: self.name.to_string(),
                key,
                line: Some(self.line_of(span.start)),
                message,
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
            message,
            source: None,
        }
    }

    /// The error "`key`: `message`" with no line (a value that is missing or
    /// comes from a default).
    pub fn error_without_line(&self, key: Option<&str>, message: String) -> ScenarioError {
        ScenarioError {
            file: self.name.to_string(),
            key: key.map(str::to_string),
            line: None,
            message,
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
            Err(self.error(key, &v.span(), format!("must be {rule}, got {x}")))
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
