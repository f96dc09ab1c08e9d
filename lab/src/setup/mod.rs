//! The simulator page's whole set-up — scenario, model, compared model,
//! vehicle, gains, sensors, disturbances, seed — as one value that lives in
//! the URL (the permalink) and becomes a scenario file.
//!
//! A [`Setup`] is a base scenario (one of [`BUILTIN_SCENARIOS`] or a loaded
//! file) plus field overrides. [`Setup::scenario_toml`] writes the scenario
//! the set-up runs: "Save scenario" downloads exactly that text, and
//! `quadlab simulate` on it gives the browser's CSV. Every change goes
//! through [`Setup::set`], which validates the field alone and then the whole
//! scenario (the core's checks, e.g. `ParamError`); on error the set-up is
//! unchanged, so the last valid value is kept.
//!
//! The permalink is a query string, `v=1&scenario=…&mass=…`, holding only
//! what differs from the defaults. [`Setup::from_query`] validates every
//! field and reports each one it rejected; an unknown version gives the
//! defaults and a message saying so.

use std::collections::BTreeMap;

use quadlab_core::model::params::{VehicleParams, VehiclePreset};
use quadlab_core::sim::ModelKind;
use toml::{Table, Value};

use crate::error::{ScenarioError, one_line};

mod builtin;
mod codec;

use crate::scenario::{Scenario, Source};
use codec::{base64url_decode, base64url_encode, decode, encode, sanitize};

/// Why a field, a loaded file or the set-up as a whole was refused.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// No field has this key.
    #[error("unknown field `{0}`")]
    UnknownField(String),
    /// The field's text is not acceptable on its own, or not in this
    /// scenario: `KEY: MESSAGE`.
    #[error("{key}: {message}")]
    Field {
        /// The field (or `scenario`).
        key: String,
        /// What is wrong.
        message: String,
    },
    /// The scenario the set-up writes is invalid: shown as the key and
    /// message of the scenario error, without file name and line (the
    /// file is generated; the key names the field).
    #[error("{}", .0.explain())]
    Scenario(ScenarioError),
    /// A loaded scenario file is invalid: shown with its name and line.
    #[error(transparent)]
    LoadedFile(ScenarioError),
    /// The set-up's tables could not be written as TOML.
    #[error("{0}")]
    Toml(#[from] toml::ser::Error),
}

fn field_error(key: &str, message: String) -> SetupError {
    SetupError::Field {
        key: key.to_string(),
        message,
    }
}

/// The permalink format version this build reads and writes.
pub const VERSION: u32 = 1;

pub use builtin::{BUILTIN_SCENARIOS, DEFAULT_SCENARIO};

/// The name of a set-up whose base is a loaded file.
pub const CUSTOM: &str = "custom";

/// Panel a field belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// Scenario, model, compared model, duration, seed.
    Run,
    /// Vehicle preset and parameters.
    Vehicle,
    /// PID gains and tuning targets.
    Controller,
    /// Sensors and the complementary filter.
    Sensors,
    /// Disturbances.
    Disturbances,
}

/// What text a field takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A finite number (the scenario checks its range).
    Number,
    /// A finite number, or empty for "auto-tuned".
    OptionalNumber,
    /// A whole number ≥ 0.
    Integer,
    /// One of these names.
    Choice(&'static [&'static str]),
    /// One of the model names, or `none`.
    Model {
        /// Whether `none` is allowed.
        none: bool,
    },
    /// A vehicle preset name.
    Preset,
    /// A built-in scenario name, or `custom`.
    Scenario,
}

/// One field of the set-up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Field {
    /// The key in the permalink and in [`Setup::set`].
    pub key: &'static str,
    /// Label for the panel.
    pub label: &'static str,
    /// Unit (`1` for a pure number, empty for text).
    pub unit: &'static str,
    /// Panel.
    pub group: Group,
    /// Accepted text.
    pub kind: Kind,
}

const fn f(
    key: &'static str,
    label: &'static str,
    unit: &'static str,
    group: Group,
    kind: Kind,
) -> Field {
    Field {
        key,
        label,
        unit,
        group,
        kind,
    }
}

/// Every field, in panel order. `scenario` comes first: setting it resets
/// the others.
pub const FIELDS: &[Field] = &[
    f("scenario", "Scenario", "", Group::Run, Kind::Scenario),
    f(
        "model",
        "Model",
        "",
        Group::Run,
        Kind::Model { none: false },
    ),
    f(
        "compare",
        "Compare with",
        "",
        Group::Run,
        Kind::Model { none: true },
    ),
    f("duration", "Duration", "s", Group::Run, Kind::Number),
    f("seed", "Random seed", "1", Group::Run, Kind::Integer),
    f("preset", "Vehicle preset", "", Group::Vehicle, Kind::Preset),
    f("mass", "Mass m", "kg", Group::Vehicle, Kind::Number),
    f(
        "arm_length",
        "Arm length L",
        "m",
        Group::Vehicle,
        Kind::Number,
    ),
    f(
        "thrust_coefficient",
        "Thrust coefficient k",
        "N s²",
        Group::Vehicle,
        Kind::Number,
    ),
    f(
        "torque_coefficient",
        "Drag-torque coefficient b",
        "N m s²",
        Group::Vehicle,
        Kind::Number,
    ),
    f(
        "linear_drag",
        "Linear drag k_d",
        "kg/s",
        Group::Vehicle,
        Kind::Number,
    ),
    f("ixx", "Inertia Ixx", "kg m²", Group::Vehicle, Kind::Number),
    f("iyy", "Inertia Iyy", "kg m²", Group::Vehicle, Kind::Number),
    f("izz", "Inertia Izz", "kg m²", Group::Vehicle, Kind::Number),
    f(
        "roll_kp",
        "Roll Kp",
        "N m/rad",
        Group::Controller,
        Kind::OptionalNumber,
    ),
    f(
        "roll_ki",
        "Roll Ki",
        "N m/(rad s)",
        Group::Controller,
        Kind::OptionalNumber,
    ),
    f(
        "roll_kd",
        "Roll Kd",
        "N m s/rad",
        Group::Controller,
        Kind::OptionalNumber,
    ),
    f(
        "pitch_kp",
        "Pitch Kp",
        "N m/rad",
        Group::Controller,
        Kind::OptionalNumber,
    ),
    f(
        "pitch_ki",
        "Pitch Ki",
        "N m/(rad s)",
        Group::Controller,
        Kind::OptionalNumber,
    ),
    f(
        "pitch_kd",
        "Pitch Kd",
        "N m s/rad",
        Group::Controller,
        Kind::OptionalNumber,
    ),
    f(
        "yaw_kp",
        "Yaw Kp",
        "N m/rad",
        Group::Controller,
        Kind::OptionalNumber,
    ),
    f(
        "yaw_ki",
        "Yaw Ki",
        "N m/(rad s)",
        Group::Controller,
        Kind::OptionalNumber,
    ),
    f(
        "yaw_kd",
        "Yaw Kd",
        "N m s/rad",
        Group::Controller,
        Kind::OptionalNumber,
    ),
    f(
        "altitude_kp",
        "Altitude Kp",
        "N/m",
        Group::Controller,
        Kind::OptionalNumber,
    ),
    f(
        "altitude_ki",
        "Altitude Ki",
        "N/(m s)",
        Group::Controller,
        Kind::OptionalNumber,
    ),
    f(
        "altitude_kd",
        "Altitude Kd",
        "N s/m",
        Group::Controller,
        Kind::OptionalNumber,
    ),
    f(
        "roll_crossover",
        "Tune: roll crossover",
        "rad/s",
        Group::Controller,
        Kind::OptionalNumber,
    ),
    f(
        "phase_margin",
        "Tune: phase margin",
        "deg",
        Group::Controller,
        Kind::OptionalNumber,
    ),
    f(
        "sensors",
        "Sensors",
        "",
        Group::Sensors,
        Kind::Choice(&["ideal", "simulated"]),
    ),
    f(
        "estimator",
        "Estimator",
        "",
        Group::Sensors,
        Kind::Choice(&["ideal", "complementary"]),
    ),
    f(
        "alpha",
        "Filter α",
        "1",
        Group::Sensors,
        Kind::OptionalNumber,
    ),
    f(
        "gyro_noise",
        "Gyro noise σ",
        "rad/s",
        Group::Sensors,
        Kind::OptionalNumber,
    ),
    f(
        "accel_noise",
        "Accelerometer noise σ",
        "m/s²",
        Group::Sensors,
        Kind::OptionalNumber,
    ),
    f(
        "random_torque",
        "Random torque σ (roll, pitch)",
        "N m",
        Group::Disturbances,
        Kind::OptionalNumber,
    ),
    f(
        "push_torque",
        "Push: roll torque",
        "N m",
        Group::Disturbances,
        Kind::Number,
    ),
    f(
        "push_duration",
        "Push: duration",
        "s",
        Group::Disturbances,
        Kind::Number,
    ),
];

/// Looks a field up by key.
pub fn field(key: &str) -> Option<&'static Field> {
    FIELDS.iter().find(|f| f.key == key)
}

/// Default push torque [N m] and duration [s] (the Fig. 9 kick).
const PUSH_DEFAULTS: [(&str, &str); 2] = [("push_torque", "0.05"), ("push_duration", "0.05")];

const AXES: [&str; 4] = ["roll", "pitch", "yaw", "altitude"];

/// The whole set-up of the simulator page.
#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    scenario: String,
    custom_text: Option<String>,
    overrides: BTreeMap<&'static str, String>,
}

impl Default for Setup {
    fn default() -> Self {
        Setup {
            scenario: DEFAULT_SCENARIO.to_string(),
            custom_text: None,
            overrides: BTreeMap::new(),
        }
    }
}

fn builtin(name: &str) -> Option<&'static str> {
    BUILTIN_SCENARIOS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
}

fn model_names(none: bool) -> Vec<&'static str> {
    let mut v: Vec<_> = ModelKind::ALL.iter().map(|k| k.name()).collect();
    if none {
        v.insert(0, "none");
    }
    v
}

/// Canonical text of `text` for `field`, or why it is not acceptable.
fn canonical(field: &Field, text: &str) -> Result<String, SetupError> {
    let t = text.trim();
    let number = |t: &str| -> Result<String, SetupError> {
        match t.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(format!("{x}")),
            Ok(x) => Err(field_error(
                field.key,
                format!("must be a finite number, got {x}"),
            )),
            Err(_) => Err(field_error(
                field.key,
                format!("must be a number, got '{t}'"),
            )),
        }
    };
    let one_of = |names: &[&str]| -> Result<String, SetupError> {
        if names.contains(&t) {
            Ok(t.to_string())
        } else {
            Err(field_error(
                field.key,
                format!("must be one of {}, got '{t}'", names.join(", ")),
            ))
        }
    };
    match field.kind {
        Kind::Number => number(t),
        Kind::OptionalNumber if t.is_empty() || t == "auto" => Ok(String::new()),
        Kind::OptionalNumber => number(t),
        Kind::Integer => t
            .parse::<u64>()
            .map(|n| n.to_string())
            .map_err(|_| field_error(field.key, format!("must be a whole number >= 0, got '{t}'"))),
        Kind::Choice(names) => one_of(names),
        Kind::Model { none } => one_of(&model_names(none)),
        Kind::Preset => {
            let names: Vec<_> = VehiclePreset::ALL.iter().map(|p| p.name()).collect();
            one_of(&names)
        }
        Kind::Scenario => {
            let mut names: Vec<_> = BUILTIN_SCENARIOS.iter().map(|(n, _)| *n).collect();
            names.push(CUSTOM);
            one_of(&names)
        }
    }
}

/// Sets (`Some`) or removes (`None`) `key` in the table at `path` below
/// `t`, creating tables on the way (and replacing a non-table in the way).
pub(crate) fn set_in(t: &mut Table, path: &[&str], key: &str, value: Option<Value>) {
    match path.split_first() {
        None => match value {
            Some(v) => {
                t.insert(key.into(), v);
            }
            None => {
                t.remove(key);
            }
        },
        Some((first, rest)) => {
            let entry = t
                .entry((*first).to_string())
                .or_insert_with(|| Value::Table(Table::new()));
            if !entry.is_table() {
                *entry = Value::Table(Table::new());
            }
            if let Value::Table(inner) = entry {
                set_in(inner, rest, key, value);
            }
        }
    }
}

fn num(text: &str) -> Value {
    match text.parse::<f64>() {
        Ok(x) => Value::Float(x),
        Err(_) => Value::String(text.to_string()),
    }
}

impl Setup {
    /// The base scenario's name (a built-in, or [`CUSTOM`]).
    pub fn scenario(&self) -> &str {
        &self.scenario
    }

    /// The base scenario's text.
    pub fn base_text(&self) -> &str {
        match &self.custom_text {
            Some(t) if self.scenario == CUSTOM => t,
            _ => builtin(&self.scenario).unwrap_or(BUILTIN_SCENARIOS[0].1),
        }
    }

    /// The overridden fields, `(key, canonical text)`.
    pub fn overrides(&self) -> impl Iterator<Item = (&'static str, &str)> {
        self.overrides.iter().map(|(k, v)| (*k, v.as_str()))
    }

    /// Whether the base scenario runs closed loop (has `[controller]`).
    pub fn is_closed_loop(&self) -> bool {
        toml::from_str::<Table>(self.base_text())
            .map(|t| t.contains_key("controller"))
            .unwrap_or(false)
    }

    /// Sets field `key` from `text`. Validates the field, then the whole
    /// scenario; on `Err` (the message names the field) nothing changes.
    /// Setting `scenario` clears every override.
    pub fn set(&mut self, key: &str, text: &str) -> Result<(), SetupError> {
        let field = field(key).ok_or_else(|| SetupError::UnknownField(key.to_string()))?;
        let value = canonical(field, text)?;
        let mut next = self.clone();
        if field.key == "scenario" {
            if value == CUSTOM && self.custom_text.is_none() {
                return Err(field_error(
                    "scenario",
                    "load a scenario file to use `custom`".to_string(),
                ));
            }
            next.scenario = value;
            next.overrides.clear();
        } else {
            let closed_only = matches!(
                field.group,
                Group::Controller | Group::Sensors | Group::Disturbances
            );
            if closed_only && !self.is_closed_loop() {
                return Err(field_error(
                    key,
                    format!(
                        "scenario `{}` runs open loop (no [controller]): it has no {}",
                        self.scenario,
                        match field.group {
                            Group::Controller => "controller",
                            Group::Sensors => "sensors",
                            _ => "disturbances",
                        }
                    ),
                ));
            }
            if let Some(axis) = key.strip_suffix("_ki").or_else(|| key.strip_suffix("_kd"))
                && !value.is_empty()
                && next.gain(axis, "kp").is_none()
            {
                return Err(field_error(
                    key,
                    format!(
                        "set {axis}_kp first (or press Auto-tune): an axis is either tuned or given"
                    ),
                ));
            }
            if let Some(axis) = key.strip_suffix("_kp")
                && value.is_empty()
            {
                next.overrides.remove(key);
                next.overrides.remove(format!("{axis}_ki").as_str());
                next.overrides.remove(format!("{axis}_kd").as_str());
                next.overrides.insert(field.key, String::new());
            } else {
                next.overrides.insert(field.key, value);
            }
        }
        next.scenario_toml()?;
        *self = next;
        Ok(())
    }

    /// Loads a scenario file as the base ("Load scenario…"). On `Err` (the
    /// parser's message, with the line) nothing changes.
    pub fn load_scenario_file(&mut self, name: &str, text: &str) -> Result<(), SetupError> {
        Scenario::parse(&Source { name, text }).map_err(SetupError::LoadedFile)?;
        let next = Setup {
            scenario: CUSTOM.to_string(),
            custom_text: Some(text.to_string()),
            overrides: BTreeMap::new(),
        };
        next.scenario_toml()?;
        *self = next;
        Ok(())
    }

    fn gain(&self, axis: &str, which: &str) -> Option<f64> {
        let base: Option<Table> = toml::from_str(self.base_text()).ok();
        gain_in(self, base.as_ref(), axis, which)
    }

    /// The text of field `key` as the panel shows it: the override, else the
    /// value in effect (from the base scenario and the vehicle preset);
    /// empty for an auto-tuned gain or an unset optional value. To read
    /// many fields, take [`Setup::values`] once.
    pub fn get(&self, key: &str) -> String {
        self.values().get(key)
    }

    /// Every field's value from one parse of the base scenario (and at most
    /// one of the whole scenario, for the vehicle's parameters).
    pub fn values(&self) -> Values<'_> {
        Values {
            setup: self,
            base: toml::from_str(self.base_text()).ok(),
            params: std::cell::OnceCell::new(),
        }
    }

    /// The scenario file this set-up runs (what "Save scenario" writes, and
    /// what `quadlab simulate` reproduces), or why it is invalid.
    pub fn scenario_toml(&self) -> Result<String, SetupError> {
        let name = if self.scenario == CUSTOM {
            "custom scenario"
        } else {
            self.scenario.as_str()
        };
        let mut t: Table = toml::from_str(self.base_text())
            .map_err(|e| field_error(name, e.message().trim().to_string()))?;
        if !self.overrides.is_empty() {
            self.apply(&mut t)?;
        }
        let text = if self.overrides.is_empty() {
            self.base_text().to_string()
        } else {
            let mut out = format!(
                "# QuadLab set-up: scenario `{}` with {} change(s) from the simulator page.\n",
                self.scenario,
                self.overrides.len()
            );
            out.push_str(&toml::to_string(&t)?);
            out
        };
        Scenario::parse(&Source {
            name: "setup",
            text: &text,
        })
        .map_err(SetupError::Scenario)?;
        Ok(text)
    }

    fn apply(&self, t: &mut Table) -> Result<(), SetupError> {
        let closed = t.contains_key("controller");
        let current_inertia = || -> Option<[f64; 3]> {
            let text = toml::to_string(&*t).ok()?;
            let mut probe: Table = toml::from_str(&text).ok()?;
            if let Some(Value::Table(v)) = probe.get_mut("vehicle") {
                v.remove("inertia");
            }
            // Preset override first, so the preset's inertia is used.
            if let Some(p) = self.overrides.get("preset") {
                set_in(
                    &mut probe,
                    &["vehicle"],
                    "preset",
                    Some(Value::String(p.clone())),
                );
            }
            let text = toml::to_string(&probe).ok()?;
            let s = Scenario::parse(&Source {
                name: "setup",
                text: &text,
            })
            .ok()?;
            let i = s.params.inertia_kg_m2();
            Some([i.x, i.y, i.z])
        };
        let base_inertia = t
            .get("vehicle")
            .and_then(|v| v.get("inertia"))
            .and_then(|v| v.as_array())
            .and_then(|a| {
                let x: Vec<f64> = a
                    .iter()
                    .filter_map(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
                    .collect();
                <[f64; 3]>::try_from(x).ok()
            })
            .or_else(current_inertia);
        let mut inertia = base_inertia;
        let mut seed: Option<u64> = None;
        for (key, value) in &self.overrides {
            let key = *key;
            match key {
                "model" => {
                    t.insert("model".into(), Value::String(value.clone()));
                }
                "compare" | "push_torque" | "push_duration" => {}
                "duration" => {
                    t.insert("duration".into(), num(value));
                }
                "seed" => seed = value.parse().ok(),
                "preset" => {
                    set_in(
                        t,
                        &["vehicle"],
                        "preset",
                        Some(Value::String(value.clone())),
                    );
                }
                "mass" | "arm_length" | "thrust_coefficient" | "torque_coefficient"
                | "linear_drag" => {
                    set_in(t, &["vehicle"], key, Some(num(value)));
                }
                "ixx" | "iyy" | "izz" => {
                    let i = usize::from(key == "iyy") + 2 * usize::from(key == "izz");
                    if let (Some(inertia), Ok(x)) = (inertia.as_mut(), value.parse::<f64>()) {
                        inertia[i] = x;
                    }
                }
                "roll_crossover" | "phase_margin" if closed => {
                    let v = (!value.is_empty()).then(|| num(value));
                    set_in(t, &["controller"], key, v);
                }
                "sensors" | "estimator" | "alpha" | "gyro_noise" | "accel_noise" if closed => {
                    let k = if key == "sensors" { "kind" } else { key };
                    let v = if value.is_empty() {
                        None
                    } else if key == "sensors" || key == "estimator" {
                        Some(Value::String(value.clone()))
                    } else {
                        Some(num(value))
                    };
                    set_in(t, &["sensors"], k, v);
                }
                "random_torque" if closed && !value.is_empty() => {
                    let sigma = value.parse::<f64>().unwrap_or(0.0);
                    let mut d = Table::new();
                    d.insert("kind".into(), Value::String("random".into()));
                    d.insert("t".into(), Value::Float(0.0));
                    d.insert("hold".into(), Value::Float(0.01));
                    d.insert(
                        "torque".into(),
                        Value::Array(vec![
                            Value::Float(sigma),
                            Value::Float(sigma),
                            Value::Float(0.0),
                        ]),
                    );
                    let list = t
                        .entry("disturbance".to_string())
                        .or_insert_with(|| Value::Array(Vec::new()));
                    if let Value::Array(a) = list {
                        a.push(Value::Table(d));
                    }
                }
                k if closed => {
                    let Some((axis, which)) = k.rsplit_once('_') else {
                        continue;
                    };
                    if !AXES.contains(&axis) {
                        continue;
                    }
                    if value.is_empty() {
                        if which == "kp" {
                            set_in(t, &["controller"], axis, None);
                        }
                        continue;
                    }
                    set_in(t, &["controller", axis], which, Some(num(value)));
                }
                _ => {}
            }
        }
        if inertia != base_inertia
            && let Some(i) = inertia
        {
            let v = Value::Array(i.iter().map(|x| Value::Float(*x)).collect());
            set_in(t, &["vehicle"], "inertia", Some(v));
        }
        if let Some(seed) = seed {
            if closed {
                set_in(t, &["sensors"], "seed", Some(Value::Integer(seed as i64)));
            }
            if let Some(Value::Array(list)) = t.get_mut("disturbance") {
                for (i, d) in list.iter_mut().enumerate() {
                    if let Value::Table(d) = d
                        && d.get("kind").and_then(Value::as_str) == Some("random")
                    {
                        d.insert("seed".into(), Value::Integer((seed + i as u64) as i64));
                    }
                }
            }
        }
        Ok(())
    }

    /// The compared model, if any.
    pub fn compare(&self) -> Option<ModelKind> {
        self.overrides
            .get("compare")
            .and_then(|m| ModelKind::from_name(m))
    }

    /// The push button's torque about body x [N m] and its duration [s].
    pub fn push(&self) -> (f64, f64) {
        let v = |k: &str| self.get(k).parse::<f64>().unwrap_or(0.0);
        (v("push_torque"), v("push_duration"))
    }

    /// The permalink query (`v=1&scenario=…&key=value…`): the version, the
    /// scenario, the loaded file (base64url) if custom, and the overrides.
    pub fn to_query(&self) -> String {
        let mut q = format!("v={VERSION}&scenario={}", encode(&self.scenario));
        if self.scenario == CUSTOM
            && let Some(t) = &self.custom_text
        {
            q.push_str("&file=");
            q.push_str(&base64url_encode(t.as_bytes()));
        }
        for (k, v) in &self.overrides {
            q.push('&');
            q.push_str(k);
            q.push('=');
            q.push_str(&encode(v));
        }
        q
    }

    /// Reads a permalink query. Returns the set-up and one message per
    /// rejected field (the rest is kept); an unknown or missing version
    /// gives the defaults and a message.
    pub fn from_query(query: &str) -> (Setup, Vec<String>) {
        let (setup, rejected) = Setup::from_query_unshortened(query);
        // A message is one short line, whatever the link echoes
        // (`roll_kp=` followed by 19 KB put all of it in the notice).
        let rejected = rejected.iter().map(|m| one_line(m)).collect();
        (setup, rejected)
    }

    fn from_query_unshortened(query: &str) -> (Setup, Vec<String>) {
        let mut setup = Setup::default();
        let mut rejected = Vec::new();
        let pairs: Vec<(String, String)> = query
            .trim_start_matches('?')
            .split('&')
            .filter(|p| !p.is_empty())
            .map(|p| {
                let (k, v) = p.split_once('=').unwrap_or((p, ""));
                (decode(k), decode(v))
            })
            .collect();
        if pairs.is_empty() {
            return (setup, rejected);
        }
        match pairs
            .iter()
            .find(|(k, _)| k == "v")
            .map(|(_, v)| v.as_str())
        {
            Some(v) if v == VERSION.to_string() => {}
            Some(v) => {
                rejected.push(format!(
                    "this link is version {v}, but this QuadLab reads version {VERSION} links: showing the default set-up"
                ));
                return (setup, rejected);
            }
            None => {
                rejected.push(format!(
                    "this link has no version (v={VERSION} expected): showing the default set-up"
                ));
                return (setup, rejected);
            }
        }
        let get = |key: &str| {
            pairs
                .iter()
                .find(|(k, _)| k == key)
                .map(|(_, v)| v.as_str())
        };
        if let Some(name) = get("scenario") {
            if name == CUSTOM {
                let file = get("file").map(base64url_decode);
                match file {
                    Some(Ok(bytes)) => match String::from_utf8(bytes) {
                        Ok(text) => {
                            if let Err(e) = setup.load_scenario_file("linked scenario", &text) {
                                rejected.push(format!("file: {e}"));
                            }
                        }
                        Err(_) => rejected.push("file: not UTF-8 text".to_string()),
                    },
                    Some(Err(e)) => rejected.push(format!("file: {e}")),
                    None => rejected.push("scenario: `custom` needs the file= field".to_string()),
                }
            } else if let Err(e) = setup.set("scenario", name) {
                rejected.push(e.to_string());
            }
        }
        // Presets and models before the numbers they set defaults for; kp
        // before ki/kd.
        let rank = |k: &str| match k {
            "model" | "preset" => 0,
            k if k.ends_with("_kp") => 1,
            _ => 2,
        };
        let mut rest: Vec<&(String, String)> = pairs
            .iter()
            .filter(|(k, _)| !matches!(k.as_str(), "v" | "scenario" | "file"))
            .collect();
        rest.sort_by_key(|(k, _)| rank(k));
        for (k, v) in rest {
            if field(k).is_none() {
                rejected.push(format!("unknown field `{}`", sanitize(k)));
                continue;
            }
            if let Err(e) = setup.set(k, v) {
                rejected.push(e.to_string());
            }
        }
        (setup, rejected)
    }
}

/// The set-up's field values, read from one parse ([`Setup::values`]).
pub struct Values<'a> {
    setup: &'a Setup,
    /// The base scenario's tables (`None` if it does not parse).
    base: Option<Table>,
    /// The vehicle's parameters in effect, parsed on first use.
    params: std::cell::OnceCell<Option<VehicleParams>>,
}

/// Gain `which` of `axis`: the override, else the base scenario's.
fn gain_in(setup: &Setup, base: Option<&Table>, axis: &str, which: &str) -> Option<f64> {
    let key = format!("{axis}_{which}");
    if let Some(v) = setup.overrides.get(key.as_str()) {
        return v.parse().ok();
    }
    let v = base?.get("controller")?.get(axis)?.get(which)?;
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

impl Values<'_> {
    fn at(&self, path: &[&str]) -> Option<String> {
        let (first, rest) = path.split_first()?;
        let mut v = self.base.as_ref()?.get(*first)?;
        for p in rest {
            v = v.get(*p)?;
        }
        Some(match v {
            Value::String(s) => s.clone(),
            Value::Integer(i) => i.to_string(),
            Value::Float(x) => format!("{x}"),
            Value::Boolean(b) => b.to_string(),
            other => other.to_string(),
        })
    }

    fn params(&self) -> Option<&VehicleParams> {
        self.params
            .get_or_init(|| {
                let toml = self.setup.scenario_toml().ok()?;
                Scenario::parse(&Source {
                    name: "setup",
                    text: &toml,
                })
                .ok()
                .map(|s| s.params)
            })
            .as_ref()
    }

    /// The text of field `key`, as [`Setup::get`] gives it.
    pub fn get(&self, key: &str) -> String {
        let setup = self.setup;
        if key == "scenario" {
            return setup.scenario.clone();
        }
        if let Some(v) = setup.overrides.get(key) {
            return v.clone();
        }
        if let Some((_, v)) = PUSH_DEFAULTS.iter().find(|(k, _)| *k == key) {
            return (*v).to_string();
        }
        if self.base.is_none() {
            return String::new();
        }
        let param = |f: fn(&VehicleParams) -> f64| {
            self.params()
                .map(|p| format!("{}", f(p)))
                .unwrap_or_default()
        };
        match key {
            "model" => self
                .at(&["model"])
                .unwrap_or_else(|| "newton-euler".to_string()),
            "compare" => "none".to_string(),
            "duration" => self.at(&["duration"]).unwrap_or_default(),
            "seed" => self
                .at(&["sensors", "seed"])
                .unwrap_or_else(|| "1".to_string()),
            "preset" => self
                .at(&["vehicle", "preset"])
                .unwrap_or_else(|| VehiclePreset::ALL[0].name().to_string()),
            "mass" => param(VehicleParams::mass_kg),
            "arm_length" => param(VehicleParams::arm_length_m),
            "thrust_coefficient" => param(VehicleParams::thrust_coefficient),
            "torque_coefficient" => param(VehicleParams::torque_coefficient),
            "linear_drag" => param(VehicleParams::linear_drag),
            "ixx" => param(|p| p.inertia_kg_m2()[0]),
            "iyy" => param(|p| p.inertia_kg_m2()[1]),
            "izz" => param(|p| p.inertia_kg_m2()[2]),
            "roll_crossover" | "phase_margin" => self.at(&["controller", key]).unwrap_or_default(),
            "sensors" => self
                .at(&["sensors", "kind"])
                .unwrap_or_else(|| "ideal".to_string()),
            "estimator" => self.at(&["sensors", "estimator"]).unwrap_or_else(|| {
                if self.at(&["sensors", "kind"]).as_deref() == Some("simulated") {
                    "complementary".to_string()
                } else {
                    "ideal".to_string()
                }
            }),
            "alpha" | "gyro_noise" | "accel_noise" => {
                self.at(&["sensors", key]).unwrap_or_default()
            }
            k => {
                for axis in AXES {
                    for which in ["kp", "ki", "kd"] {
                        if k == format!("{axis}_{which}") {
                            return gain_in(setup, self.base.as_ref(), axis, which)
                                .map(|x| format!("{x}"))
                                .unwrap_or_default();
                        }
                    }
                }
                String::new()
            }
        }
    }
}

#[cfg(test)]
mod tests;
