//! The registry's types: widget parameters, widgets, exercise functions
//! (the tables of its child modules are made of these).

use crate::lessons::error::ComputeError;
use crate::lessons::view::{ParamValue, WidgetInputs, WidgetView};

/// What values a widget parameter accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamKind {
    /// A number in `min..=max`, in `unit`.
    Number {
        /// Smallest accepted value.
        min: f64,
        /// Largest accepted value.
        max: f64,
        /// Unit of the value, e.g. `deg`.
        unit: &'static str,
    },
    /// One of a fixed set of strings.
    Choice(&'static [&'static str]),
}

/// One parameter of a widget.
#[derive(Clone, Debug, PartialEq)]
pub struct WidgetParam {
    /// The key written in the widget block.
    pub name: &'static str,
    /// The accepted values.
    pub kind: ParamKind,
    /// What the parameter sets (its initial value in the widget).
    pub doc: &'static str,
    /// The value the widget starts with when the block does not set it (for a
    /// choice, the first option unless stated).
    pub default: ParamValue,
}

impl WidgetParam {
    /// Parses `text` (a number in the parameter's unit, or a choice by name,
    /// optionally quoted) and checks it against the range; the error is the
    /// checker's message.
    pub fn parse(&self, text: &str) -> Result<ParamValue, ComputeError> {
        let text = text.trim();
        match self.kind {
            ParamKind::Number { min, max, unit } => match text.parse::<f64>() {
                Ok(v) if (min..=max).contains(&v) => Ok(ParamValue::Number(v)),
                _ => Err(ComputeError::OutOfRange {
                    name: self.name,
                    min,
                    max,
                    unit,
                }),
            },
            ParamKind::Choice(choices) => {
                let unquoted = text.trim_matches('"');
                choices
                    .iter()
                    .find(|c| **c == unquoted)
                    .map(|c| ParamValue::Choice(c))
                    .ok_or(ComputeError::NotOneOf {
                        name: self.name,
                        choices,
                    })
            }
        }
    }
}

/// Maps a widget's parameter values to what it shows, through the core.
pub type ComputeFn = fn(&WidgetInputs) -> Result<WidgetView, ComputeError>;

/// A widget a lesson can embed with a ```` ```widget NAME ```` block.
#[derive(Clone, Copy, Debug)]
pub struct Widget {
    /// The name after `widget` in the fence's info string.
    pub name: &'static str,
    /// What the widget shows, and which core function it calls.
    pub doc: &'static str,
    /// Its parameters; every one is optional and has a default.
    pub params: &'static [WidgetParam],
    /// Maps parameter values (all present, see [`Widget::inputs`]) to the
    /// view, by calling `quadlab-core`; `Err` says why it cannot.
    pub compute: ComputeFn,
}

impl Widget {
    /// The parameter named `name`.
    pub fn param(&self, name: &str) -> Option<&'static WidgetParam> {
        self.params.iter().find(|p| p.name == name)
    }

    /// Parses the `key = value` text of a widget block (or of the page's
    /// form): numbers in the parameter's unit, choices by name. Every value
    /// is checked against its [`ParamKind`]; parameters not given take their
    /// default. The error is the index into `given` of the first bad pair and
    /// the checker's message for it.
    pub fn inputs(&self, given: &[(&str, &str)]) -> Result<WidgetInputs, (usize, ComputeError)> {
        let mut values: Vec<(&'static str, ParamValue)> = self
            .params
            .iter()
            .map(|p| (p.name, p.default.clone()))
            .collect();
        for (idx, (key, text)) in given.iter().enumerate() {
            let key = key.trim();
            let Some(slot) = self.params.iter().position(|p| p.name == key) else {
                let known = self.params.iter().map(|p| p.name).collect();
                return Err((
                    idx,
                    ComputeError::UnknownParam {
                        key: key.to_owned(),
                        widget: self.name,
                        known,
                    },
                ));
            };
            let value = self.params[slot].parse(text).map_err(|m| (idx, m))?;
            values[slot].1 = value;
        }
        Ok(WidgetInputs { values })
    }

    /// The view for the default values.
    pub fn compute_defaults(&self) -> Result<WidgetView, ComputeError> {
        self.inputs(&[])
            .map_err(|(_, m)| m)
            .and_then(|inputs| (self.compute)(&inputs))
    }
}

/// A named quantity: an exercise input or output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantity {
    /// The key (input) or `answer` value (output).
    pub name: &'static str,
    /// Its unit (`1` for a pure number).
    pub unit: &'static str,
}

/// A function that computes exercise answers through `quadlab-core`.
#[derive(Clone, Copy, Debug)]
pub struct ExerciseFn {
    /// The core function it evaluates, as in [`CORE_FUNCTIONS`](super::CORE_FUNCTIONS).
    pub name: &'static str,
    /// What it computes.
    pub doc: &'static str,
    /// Its inputs, all required, in the order `eval` takes them.
    pub inputs: &'static [Quantity],
    /// Its outputs, in the order `eval` returns them; an exercise's `answer`
    /// names one.
    pub outputs: &'static [Quantity],
    /// Evaluates the core function: inputs in `inputs` order, outputs in
    /// `outputs` order, or why the inputs are invalid.
    pub eval: fn(&[f64]) -> Result<Vec<f64>, ComputeError>,
}

/// A number input of a widget: its range and unit, its default, its doc.
pub(crate) const fn num(
    name: &'static str,
    min: f64,
    max: f64,
    unit: &'static str,
    default: f64,
    doc: &'static str,
) -> WidgetParam {
    WidgetParam {
        name,
        kind: ParamKind::Number { min, max, unit },
        doc,
        default: ParamValue::Number(default),
    }
}

/// A choice input of a widget; the first choice is the default.
pub(crate) const fn choice(
    name: &'static str,
    choices: &'static [&'static str],
    doc: &'static str,
) -> WidgetParam {
    WidgetParam {
        name,
        kind: ParamKind::Choice(choices),
        doc,
        default: ParamValue::Choice(choices[0]),
    }
}

/// An exercise input or answer: its name and unit.
pub(crate) const fn q(name: &'static str, unit: &'static str) -> Quantity {
    Quantity { name, unit }
}
