//! The registries a lesson is checked against: the widgets (with their
//! parameters), the core functions a lesson may cite in `code`, and the
//! exercise functions that compute an exercise's answer through
//! `quadlab-core`.
//!
//! Each table is a plain `const` so that `lessons/README.md` can list it and a
//! reader can see, in one place, everything a lesson may name.

use nalgebra::{Matrix3, Vector3};
use quadlab_core::newton_euler::{self, EulerTrig};
use quadlab_core::params::{LayoutPreset, VehicleParams, VehicleSpec};

use super::view::{ParamValue, ViewItem, WidgetInputs, WidgetView};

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
    /// The value used when a widget block does not set the parameter.
    pub default: ParamValue,
}

/// A widget a lesson can embed with a ```` ```widget NAME ```` block.
#[derive(Clone, Copy, Debug)]
pub struct Widget {
    /// The name after `widget` in the fence's info string.
    pub name: &'static str,
    /// What the widget shows, and which core function it calls.
    pub doc: &'static str,
    /// Its parameters; every one is optional and has a default in the widget.
    pub params: &'static [WidgetParam],
    /// Computes what the widget shows for a full set of inputs (see
    /// [`Widget::inputs`]), through `quadlab-core`.
    pub compute: fn(&WidgetInputs) -> Result<WidgetView, String>,
}

impl Widget {
    /// Parses and validates `(key, value)` pairs as written in a widget
    /// block (or typed into a widget's controls) and fills in the defaults:
    /// every parameter present, in `params` order. `Err((i, message))` names
    /// the offending pair `given[i]`.
    pub fn inputs(&self, given: &[(&str, &str)]) -> Result<WidgetInputs, (usize, String)> {
        let mut values: Vec<(&'static str, ParamValue)> = self
            .params
            .iter()
            .map(|p| (p.name, p.default.clone()))
            .collect();
        for (i, (key, value)) in given.iter().enumerate() {
            let Some(slot) = self.params.iter().position(|p| p.name == *key) else {
                return Err((
                    i,
                    format!("unknown parameter `{key}` of widget `{}`", self.name),
                ));
            };
            let value = value.trim();
            let parsed = match self.params[slot].kind {
                ParamKind::Number { min, max, unit } => match value.parse::<f64>() {
                    Ok(v) if (min..=max).contains(&v) => ParamValue::Number(v),
                    _ => {
                        return Err((
                            i,
                            format!("`{key}` must be a number in {min}..={max} [{unit}]"),
                        ));
                    }
                },
                ParamKind::Choice(choices) => {
                    let unquoted = value.trim_matches('"');
                    match choices.iter().find(|c| **c == unquoted) {
                        Some(c) => ParamValue::Choice(c),
                        None => {
                            return Err((
                                i,
                                format!("`{key}` must be one of: {}", choices.join(", ")),
                            ));
                        }
                    }
                }
            };
            if let Some(v) = values.get_mut(slot) {
                v.1 = parsed;
            }
        }
        Ok(WidgetInputs { values })
    }
}

/// Placeholder `compute` until each widget has its own: shows the inputs,
/// each number in its parameter's unit.
fn show_inputs(inputs: &WidgetInputs) -> Result<WidgetView, String> {
    let unit_of = |name: &str| {
        WIDGETS
            .iter()
            .flat_map(|w| w.params)
            .find_map(|p| match p.kind {
                ParamKind::Number { unit, .. } if p.name == name => Some(unit),
                _ => None,
            })
            .unwrap_or("1")
    };
    let items = inputs
        .values
        .iter()
        .map(|(name, value)| match value {
            ParamValue::Number(x) => ViewItem::Value {
                label: (*name).to_owned(),
                value: *x,
                unit: unit_of(name),
            },
            ParamValue::Choice(c) => ViewItem::Text(format!("{name}: {c}")),
        })
        .collect();
    Ok(WidgetView { items })
}

const DEG: f64 = 180.0;
const VEHICLES: &[&str] = &["paper-eq9", "plus", "x", "paper-rig"];

/// Every widget a lesson may use.
pub const WIDGETS: &[Widget] = &[
    Widget {
        name: "rotation-matrix",
        doc: "φ, θ, ψ sliders turning the body frame; the matrix of eq. (1) live, \
              printed against corrected, with RᵀR − I (newton_euler::world_from_body_eq1)",
        params: &[
            WidgetParam {
                name: "phi",
                kind: ParamKind::Number {
                    min: -DEG,
                    max: DEG,
                    unit: "deg",
                },
                doc: "roll φ",
                default: ParamValue::Number(0.0),
            },
            WidgetParam {
                name: "theta",
                kind: ParamKind::Number {
                    min: -90.0,
                    max: 90.0,
                    unit: "deg",
                },
                doc: "pitch θ",
                default: ParamValue::Number(0.0),
            },
            WidgetParam {
                name: "psi",
                kind: ParamKind::Number {
                    min: -DEG,
                    max: DEG,
                    unit: "deg",
                },
                doc: "yaw ψ",
                default: ParamValue::Number(0.0),
            },
            WidgetParam {
                name: "show",
                kind: ParamKind::Choice(&["corrected", "printed", "both"]),
                doc: "which version(s) of eq. (1) to show",
                default: ParamValue::Choice("corrected"),
            },
        ],
        compute: show_inputs,
    },
    Widget {
        name: "rotor-thrust",
        doc: "rotor speed ω → thrust T = k ω² of one rotor and of all four, against the \
              weight m g of the vehicle (newton_euler::rotor_thrust_eq2)",
        params: &[
            WidgetParam {
                name: "omega",
                kind: ParamKind::Number {
                    min: 0.0,
                    max: 2000.0,
                    unit: "rad/s",
                },
                doc: "rotor speed ω",
                default: ParamValue::Number(620.0),
            },
            WidgetParam {
                name: "vehicle",
                kind: ParamKind::Choice(VEHICLES),
                doc: "the vehicle preset whose k, m and g are used",
                default: ParamValue::Choice("paper-eq9"),
            },
        ],
        compute: show_inputs,
    },
    Widget {
        name: "hover-speed",
        doc: "mass and thrust coefficient → the hover rotor speed √(m g / 4k) \
              (params::VehicleParams::hover_rotor_speed_rad_s)",
        params: &[
            WidgetParam {
                name: "mass",
                kind: ParamKind::Number {
                    min: 0.05,
                    max: 10.0,
                    unit: "kg",
                },
                doc: "vehicle mass m",
                default: ParamValue::Number(0.468),
            },
            WidgetParam {
                name: "k",
                kind: ParamKind::Number {
                    min: 1e-7,
                    max: 1e-3,
                    unit: "N s²",
                },
                doc: "thrust coefficient k",
                default: ParamValue::Number(2.98e-6),
            },
        ],
        compute: show_inputs,
    },
    Widget {
        name: "linear-drag",
        doc: "a velocity vector and k_d → the drag force −k_d v drawn against it \
              (newton_euler::linear_drag_in_world_eq4)",
        params: &[
            WidgetParam {
                name: "kd",
                kind: ParamKind::Number {
                    min: 0.0,
                    max: 5.0,
                    unit: "kg/s",
                },
                doc: "linear drag coefficient k_d",
                default: ParamValue::Number(0.25),
            },
            WidgetParam {
                name: "speed",
                kind: ParamKind::Number {
                    min: 0.0,
                    max: 20.0,
                    unit: "m/s",
                },
                doc: "initial speed |v|",
                default: ParamValue::Number(5.0),
            },
        ],
        compute: show_inputs,
    },
];

/// Looks a widget up by name.
pub fn widget(name: &str) -> Option<&'static Widget> {
    WIDGETS.iter().find(|w| w.name == name)
}

/// Builds the `CORE_FUNCTIONS` table from paths under `quadlab_core`, and
/// makes the compiler resolve each path, so that every listed name exists.
macro_rules! core_functions {
    ($( $first:ident $(:: $rest:ident)* ),* $(,)?) => {
        /// The core functions a lesson's `code` key may name, as paths under
        /// `quadlab_core` (e.g. `newton_euler::world_from_body_eq1`). The
        /// compiler resolves every one, so a listed name provably exists.
        pub const CORE_FUNCTIONS: &[&str] = &[
            $( concat!(stringify!($first) $(, "::", stringify!($rest))*) ),*
        ];
        const _: () = {
            $( let _ = quadlab_core::$first $(:: $rest)*; )*
        };
    };
}

core_functions!(
    newton_euler::EulerTrig::new,
    newton_euler::world_from_body_eq1,
    newton_euler::world_from_body_eq1_printed,
    newton_euler::rotor_thrust_eq2,
    newton_euler::thrust_in_body_eq3,
    newton_euler::thrust_in_body_dh_text_printed,
    newton_euler::linear_drag_in_world_eq4,
    newton_euler::yaw_torque_eq5_printed,
    newton_euler::yaw_torque_eq6,
    newton_euler::pitch_torque_eq7,
    newton_euler::roll_torque_eq8_printed,
    newton_euler::torque_in_body_eq9_printed,
    newton_euler::torque_in_body,
    newton_euler::acceleration_in_world_eq10,
    newton_euler::body_rates_derivative_eq13,
    newton_euler::body_rates_from_euler_rates_matrix_eq14_printed,
    newton_euler::body_rates_from_euler_rates_matrix,
    newton_euler::body_rates_from_euler_rates_eq14_printed,
    newton_euler::body_rates_from_euler_rates,
    newton_euler::euler_rates_eq24_printed,
    newton_euler::euler_rates_from_body_rates,
    newton_euler::Wrench::from_rotor_speeds,
    params::VehicleParams::new,
    params::VehicleParams::thrust_coefficient,
    params::VehicleParams::linear_drag,
    params::VehicleParams::mixer,
    params::VehicleParams::hover_rotor_speeds,
    params::VehicleParams::hover_rotor_speed_rad_s,
    params::VehicleSpec::with_default_values,
);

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
    /// The core function it evaluates, as in [`CORE_FUNCTIONS`].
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
    pub eval: fn(&[f64]) -> Result<Vec<f64>, String>,
}

const fn q(name: &'static str, unit: &'static str) -> Quantity {
    Quantity { name, unit }
}

const ANGLES: &[Quantity] = &[q("phi", "deg"), q("theta", "deg"), q("psi", "deg")];
const MATRIX_OUT: &[Quantity] = &[
    q("r11", "1"),
    q("r12", "1"),
    q("r13", "1"),
    q("r21", "1"),
    q("r22", "1"),
    q("r23", "1"),
    q("r31", "1"),
    q("r32", "1"),
    q("r33", "1"),
    q("det", "1"),
    q("orthogonality_error", "1"),
];

/// Every exercise function.
pub const EXERCISE_FUNCTIONS: &[ExerciseFn] = &[
    ExerciseFn {
        name: "newton_euler::world_from_body_eq1",
        doc: "entries of the corrected eq. (1), its determinant, and max |RᵀR − I|",
        inputs: ANGLES,
        outputs: MATRIX_OUT,
        eval: |x| {
            Ok(matrix_outputs(&newton_euler::world_from_body_eq1(&trig(
                x,
            )?)))
        },
    },
    ExerciseFn {
        name: "newton_euler::world_from_body_eq1_printed",
        doc: "entries of eq. (1) as printed, its determinant, and max |RᵀR − I|",
        inputs: ANGLES,
        outputs: MATRIX_OUT,
        eval: |x| {
            Ok(matrix_outputs(&newton_euler::world_from_body_eq1_printed(
                &trig(x)?,
            )))
        },
    },
    ExerciseFn {
        name: "newton_euler::rotor_thrust_eq2",
        doc: "thrust of one rotor, T = k ω²",
        inputs: &[q("k", "N s²"), q("omega", "rad/s")],
        outputs: &[q("thrust", "N")],
        eval: |x| match x {
            [k, omega] => Ok(vec![newton_euler::rotor_thrust_eq2(*k, *omega)]),
            _ => Err(arity(2, x.len())),
        },
    },
    ExerciseFn {
        name: "newton_euler::thrust_in_body_eq3",
        doc: "total thrust k Σ ωᵢ² along body +z, eq. (3)",
        inputs: &[
            q("k", "N s²"),
            q("omega1", "rad/s"),
            q("omega2", "rad/s"),
            q("omega3", "rad/s"),
            q("omega4", "rad/s"),
        ],
        outputs: &[q("thrust_z", "N")],
        eval: |x| match x {
            [k, w1, w2, w3, w4] => Ok(vec![
                newton_euler::thrust_in_body_eq3(*k, &[*w1, *w2, *w3, *w4]).z,
            ]),
            _ => Err(arity(5, x.len())),
        },
    },
    ExerciseFn {
        name: "newton_euler::linear_drag_in_world_eq4",
        doc: "linear drag force −k_d v, eq. (4)",
        inputs: &[
            q("kd", "kg/s"),
            q("vx", "m/s"),
            q("vy", "m/s"),
            q("vz", "m/s"),
        ],
        outputs: &[q("fx", "N"), q("fy", "N"), q("fz", "N")],
        eval: |x| match x {
            [kd, vx, vy, vz] => {
                let f = newton_euler::linear_drag_in_world_eq4(*kd, &Vector3::new(*vx, *vy, *vz));
                Ok(vec![f.x, f.y, f.z])
            }
            _ => Err(arity(4, x.len())),
        },
    },
    ExerciseFn {
        name: "params::VehicleParams::hover_rotor_speed_rad_s",
        doc: "hover rotor speed √(m g / 4k) of the default vehicle with this m, g and k",
        inputs: &[q("mass", "kg"), q("gravity", "m/s²"), q("k", "N s²")],
        outputs: &[q("omega", "rad/s")],
        eval: |x| match x {
            [mass, gravity, k] => {
                let mut spec = VehicleSpec::with_default_values(LayoutPreset::PaperEq9);
                spec.mass_kg = *mass;
                spec.gravity_m_s2 = *gravity;
                spec.thrust_coefficient = *k;
                let params = VehicleParams::new(spec).map_err(|e| e.to_string())?;
                Ok(vec![params.hover_rotor_speed_rad_s()])
            }
            _ => Err(arity(3, x.len())),
        },
    },
];

/// Looks an exercise function up by name.
pub fn exercise_fn(name: &str) -> Option<&'static ExerciseFn> {
    EXERCISE_FUNCTIONS.iter().find(|f| f.name == name)
}

fn arity(expected: usize, got: usize) -> String {
    format!("expected {expected} inputs, got {got}")
}

fn trig(x: &[f64]) -> Result<EulerTrig, String> {
    match x {
        [phi, theta, psi] => Ok(EulerTrig::new(&Vector3::new(
            phi.to_radians(),
            theta.to_radians(),
            psi.to_radians(),
        ))),
        _ => Err(arity(3, x.len())),
    }
}

fn matrix_outputs(r: &Matrix3<f64>) -> Vec<f64> {
    let mut out: Vec<f64> = (0..3)
        .flat_map(|row| (0..3).map(move |col| (row, col)))
        .map(|(row, col)| r[(row, col)])
        .collect();
    out.push(r.determinant());
    let gram_error = r.transpose() * r - Matrix3::identity();
    out.push(gram_error.amax());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_exercise_function_is_a_listed_core_function() {
        for f in EXERCISE_FUNCTIONS {
            assert!(CORE_FUNCTIONS.contains(&f.name), "{}", f.name);
        }
    }

    #[test]
    fn core_function_paths_are_written_without_spaces() {
        assert!(CORE_FUNCTIONS.contains(&"newton_euler::world_from_body_eq1"));
        assert!(CORE_FUNCTIONS.iter().all(|p| !p.contains(' ')));
    }

    #[test]
    fn printed_eq1_at_zero_angles_is_a_reflection() {
        let f = exercise_fn("newton_euler::world_from_body_eq1_printed").unwrap();
        let out = (f.eval)(&[0.0, 0.0, 0.0]).unwrap();
        // Exact: every entry is a product of sin 0 = 0 and cos 0 = 1.
        assert_eq!(out[4], -1.0, "r22");
        assert_eq!(out[9], -1.0, "det");
        // diag(1, −1, 1) is orthogonal but improper; away from zero it is not
        // orthogonal at all.
        assert_eq!(out[10], 0.0, "RᵀR − I at zero angles");
        let tilted = (f.eval)(&[30.0, 20.0, 10.0]).unwrap();
        assert!(tilted[10] > 0.1, "{}", tilted[10]);
    }

    #[test]
    fn hover_speed_of_the_default_vehicle() {
        let f = exercise_fn("params::VehicleParams::hover_rotor_speed_rad_s").unwrap();
        let out = (f.eval)(&[0.468, 9.81, 2.98e-6]).unwrap();
        // √(0.468 · 9.81 / (4 · 2.98e-6)) = 620.62…; 0.01 rad/s is rounding.
        assert!((out[0] - 620.6).abs() < 0.05, "{}", out[0]);
        assert!((f.eval)(&[-1.0, 9.81, 2.98e-6]).is_err());
    }
}
