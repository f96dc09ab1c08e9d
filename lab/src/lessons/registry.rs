//! The registries a lesson is checked against: the widgets (with their
//! parameters, defaults and the `compute` that turns parameter values into a
//! [`WidgetView`] through `quadlab-core`), the core functions a lesson may
//! cite in `code`, and the exercise functions that compute an exercise's
//! answer through `quadlab-core`.
//!
//! Each table is a plain `const` so that `lessons/README.md` can list it and a
//! reader can see, in one place, everything a lesson may name. No widget or
//! exercise re-implements physics: each calls the core and only converts
//! units (degrees to radians) or arranges the results for display.

use std::sync::OnceLock;

use nalgebra::{Matrix3, Rotation3, Vector3};
use quadlab_core::analysis::autotune::{TuneSetup, TuneSpec, tune_axes, tune_axis};
use quadlab_core::analysis::metrics::{StepMetrics, StepMetricsBuilder};
use quadlab_core::analysis::sysid::{Identified, identify_first_order, identify_second_order};
use quadlab_core::flight::commander::{Axis, Reference, ReferenceStep, SquareTarget, SquareWave};
use quadlab_core::flight::controller::ControllerConfig;
use quadlab_core::flight::controller::pid::PidGains;
use quadlab_core::flight::estimator::Estimator;
use quadlab_core::flight::estimator::complementary::{self, ComplementaryFilter};
use quadlab_core::flight::mixer::Mixer;
use quadlab_core::flight::stabilizer::{StabilizerConfig, default_controller_config};
use quadlab_core::flight::supervisor::{LinkEvents, Supervisor, SupervisorConfig, SupervisorState};
use quadlab_core::flight::types::{FlightMode, Setpoint};
use quadlab_core::kinematics::dh::{self, DhLink, DhTable, JointKind};
use quadlab_core::kinematics::euler_rates;
use quadlab_core::kinematics::rotation::{self, EulerTrig};
use quadlab_core::model::actuator::ThrustCurve;
use quadlab_core::model::lagrange;
use quadlab_core::model::newton_euler::{self, Dynamics};
use quadlab_core::model::params::{LayoutPreset, VehicleParams, VehiclePreset, VehicleSpec};
use quadlab_core::model::rig::{RigModel, RigParams};
use quadlab_core::model::state::State;
use quadlab_core::sim::closed_loop::{ClosedLoop, ClosedLoopConfig, Plant, SensorMode};
use quadlab_core::sim::disturbance::{Disturbance, Disturbances, Profile};
use quadlab_core::sim::integrate::Integrator;
use quadlab_core::sim::sensors::imu::ImuConfig;
use quadlab_core::sim::sensors::sonar::SonarConfig;
use quadlab_core::sim::{ModelKind, Simulator, hover_state};

use super::view::{
    Arrow2d, Frame3d, Marker2d, ParamValue, Series, ViewItem, WidgetInputs, WidgetView,
};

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
    pub fn parse(&self, text: &str) -> Result<ParamValue, String> {
        let text = text.trim();
        match self.kind {
            ParamKind::Number { min, max, unit } => match text.parse::<f64>() {
                Ok(v) if (min..=max).contains(&v) => Ok(ParamValue::Number(v)),
                _ => Err(format!(
                    "`{}` must be a number in {min}..={max} [{unit}]",
                    self.name
                )),
            },
            ParamKind::Choice(choices) => {
                let unquoted = text.trim_matches('"');
                choices
                    .iter()
                    .find(|c| **c == unquoted)
                    .map(|c| ParamValue::Choice(c))
                    .ok_or_else(|| {
                        format!("`{}` must be one of: {}", self.name, choices.join(", "))
                    })
            }
        }
    }
}

/// Maps a widget's parameter values to what it shows, through the core.
pub type ComputeFn = fn(&WidgetInputs) -> Result<WidgetView, String>;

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
    pub fn inputs(&self, given: &[(&str, &str)]) -> Result<WidgetInputs, (usize, String)> {
        let mut values: Vec<(&'static str, ParamValue)> = self
            .params
            .iter()
            .map(|p| (p.name, p.default.clone()))
            .collect();
        for (idx, (key, text)) in given.iter().enumerate() {
            let key = key.trim();
            let Some(slot) = self.params.iter().position(|p| p.name == key) else {
                let known: Vec<&str> = self.params.iter().map(|p| p.name).collect();
                return Err((
                    idx,
                    format!(
                        "unknown parameter `{key}` of widget `{}` (known: {})",
                        self.name,
                        known.join(", ")
                    ),
                ));
            };
            let value = self.params[slot].parse(text).map_err(|m| (idx, m))?;
            values[slot].1 = value;
        }
        Ok(WidgetInputs { values })
    }

    /// The view for the default values.
    pub fn compute_defaults(&self) -> Result<WidgetView, String> {
        self.inputs(&[])
            .map_err(|(_, m)| m)
            .and_then(|inputs| (self.compute)(&inputs))
    }
}

const fn num(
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

const fn choice(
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

const DEG: f64 = 180.0;
const VEHICLES: &[&str] = &["paper-eq9", "plus", "x", "paper-rig"];
const LAYOUTS: &[&str] = &["paper-eq9", "plus", "x"];

/// Every widget a lesson may use.
pub const WIDGETS: &[Widget] = &[
    Widget {
        name: "rotation-matrix",
        doc: "φ, θ, ψ sliders turning the body frame; the matrix of eq. (1) live, \
              printed against corrected, with RᵀR − I (kinematics::rotation::world_from_body_eq1)",
        params: &[
            num("phi", -DEG, DEG, "deg", 0.0, "roll φ"),
            num("theta", -90.0, 90.0, "deg", 0.0, "pitch θ"),
            num("psi", -DEG, DEG, "deg", 0.0, "yaw ψ"),
            choice(
                "show",
                &["corrected", "printed", "both"],
                "which version(s) of eq. (1) to show",
            ),
        ],
        compute: rotation_matrix,
    },
    Widget {
        name: "rotor-thrust",
        doc: "rotor speed ω → thrust T = k ω² of one rotor and of all four, against the \
              weight m g of the vehicle (model::newton_euler::rotor_thrust_eq2)",
        params: &[
            num("omega", 0.0, 2000.0, "rad/s", 620.0, "rotor speed ω"),
            choice(
                "vehicle",
                VEHICLES,
                "the vehicle preset whose k, m and g are used",
            ),
        ],
        compute: rotor_thrust,
    },
    Widget {
        name: "hover-speed",
        doc: "mass and thrust coefficient → the hover rotor speed √(m g / 4k) \
              (model::params::VehicleParams::hover_rotor_speed_rad_s)",
        params: &[
            num("mass", 0.05, 10.0, "kg", 0.468, "vehicle mass m"),
            num("k", 1e-7, 1e-3, "N s²", 2.98e-6, "thrust coefficient k"),
        ],
        compute: hover_speed,
    },
    Widget {
        name: "linear-drag",
        doc: "a velocity vector and k_d → the drag force −k_d v drawn against it \
              (model::newton_euler::linear_drag_in_world_eq4)",
        params: &[
            num("kd", 0.0, 5.0, "kg/s", 0.25, "linear drag coefficient k_d"),
            num("speed", 0.0, 20.0, "m/s", 4.0, "initial speed |v|"),
        ],
        compute: linear_drag,
    },
    Widget {
        name: "rotor-torques",
        doc: "motor layout and four rotor speeds → the body torque from Σ r × F drawn on the \
              frame, against eq. (9) as printed (model::newton_euler::torque_in_body)",
        params: &[
            choice("layout", LAYOUTS, "motor layout preset"),
            num("omega1", 0.0, 1000.0, "rad/s", 650.0, "speed of motor 1"),
            num("omega2", 0.0, 1000.0, "rad/s", 600.0, "speed of motor 2"),
            num("omega3", 0.0, 1000.0, "rad/s", 600.0, "speed of motor 3"),
            num("omega4", 0.0, 1000.0, "rad/s", 600.0, "speed of motor 4"),
        ],
        compute: rotor_torques,
    },
    Widget {
        name: "tilted-hover",
        doc: "the default vehicle at hover rotor speeds but tilted: thrust decomposed by R \
              (eq. 10) and the drift of a short simulation (model::newton_euler::acceleration_in_world_eq10)",
        params: &[
            num("phi", -45.0, 45.0, "deg", 0.0, "roll φ"),
            num("theta", -45.0, 45.0, "deg", 10.0, "pitch θ"),
            num("duration", 0.5, 5.0, "s", 2.0, "simulated time"),
        ],
        compute: tilted_hover,
    },
    Widget {
        name: "gyroscopic-coupling",
        doc: "spin about body z plus a constant torque about x → body rates p, q, r over time \
              from a Newton–Euler simulation (model::newton_euler::body_rates_derivative_eq13)",
        params: &[
            num("r", 0.0, 30.0, "rad/s", 10.0, "initial spin r about body z"),
            num(
                "torque_x",
                0.0,
                0.1,
                "N m",
                0.01,
                "constant torque τ_x about body x",
            ),
            num("duration", 0.5, 5.0, "s", 2.0, "simulated time"),
        ],
        compute: gyroscopic_coupling,
    },
    Widget {
        name: "euler-rates",
        doc: "body rates p, q, r at an attitude → the Euler-angle rates by eq. (24) corrected \
              (W⁻¹ ω) and as printed (W ω), with W of eq. (14) and the blow-up near θ = 90° \
              (kinematics::euler_rates::euler_rates_from_body_rates)",
        params: &[
            num("phi", -DEG, DEG, "deg", 0.0, "roll φ"),
            num("theta", -89.9, 89.9, "deg", 30.0, "pitch θ"),
            num("p", -360.0, 360.0, "deg/s", 0.0, "body rate p"),
            num("q", -360.0, 360.0, "deg/s", 0.0, "body rate q"),
            num("r", -360.0, 360.0, "deg/s", 30.0, "body rate r"),
        ],
        compute: euler_rates,
    },
    Widget {
        name: "dh-chain",
        doc: "Table 1 with editable joint angles and twists → every DH frame, the chain's \
              rotation against eq. (15) printed and corrected and against ZYX \
              (kinematics::dh::DhTable::forward_kinematics)",
        params: &[
            num("q1", -DEG, DEG, "deg", 30.0, "joint 1 angle q1"),
            num("q2", -DEG, DEG, "deg", 20.0, "joint 2 angle q2"),
            num("q3", -DEG, DEG, "deg", 10.0, "joint 3 angle q3"),
            num("alpha1", -DEG, DEG, "deg", -90.0, "twist α of link 1"),
            num("alpha2", -DEG, DEG, "deg", 90.0, "twist α of link 2"),
            num("alpha3", -DEG, DEG, "deg", 0.0, "twist α of link 3"),
        ],
        compute: dh_chain,
    },
    Widget {
        name: "energy-trajectory",
        doc: "the default vehicle thrown upwards, rotors off, spinning: translational and \
              rotational kinetic energy, potential energy and their sum along the trajectory of \
              the corrected Euler–Lagrange model, against the work of drag \
              (model::lagrange::kinetic_energy)",
        params: &[
            num("vz", 0.0, 10.0, "m/s", 4.0, "initial upward speed"),
            num(
                "roll_rate",
                0.0,
                720.0,
                "deg/s",
                180.0,
                "initial roll rate φ̇",
            ),
            num("duration", 0.5, 3.0, "s", 1.5, "simulated time"),
        ],
        compute: energy_trajectory,
    },
    Widget {
        name: "mass-coriolis",
        doc: "M(η) and C(η, η̇) derived (WᵀIW and Christoffel symbols) against eqs. (22)–(23) \
              as printed, with live symmetry, positive-definiteness and Ṁ − 2C skew checks \
              (model::lagrange::mass_matrix)",
        params: &[
            num("phi", -DEG, DEG, "deg", 20.0, "roll φ"),
            num("theta", -89.0, 89.0, "deg", 30.0, "pitch θ"),
            num("psi", -DEG, DEG, "deg", 40.0, "yaw ψ"),
            num("phi_rate", -360.0, 360.0, "deg/s", 30.0, "roll rate φ̇"),
            num("theta_rate", -360.0, 360.0, "deg/s", -20.0, "pitch rate θ̇"),
            num("psi_rate", -360.0, 360.0, "deg/s", 45.0, "yaw rate ψ̇"),
        ],
        compute: mass_coriolis,
    },
    Widget {
        name: "lagrange-drift",
        doc: "a torque-free tumble simulated with the derived and with the printed M and C: \
              roll angle and kinetic-energy drift over time (model::lagrange::coriolis_matrix_eq23_printed)",
        params: &[
            num(
                "phi_rate",
                -360.0,
                360.0,
                "deg/s",
                30.0,
                "initial roll rate φ̇",
            ),
            num(
                "theta_rate",
                -360.0,
                360.0,
                "deg/s",
                20.0,
                "initial pitch rate θ̇",
            ),
            num(
                "psi_rate",
                -360.0,
                360.0,
                "deg/s",
                60.0,
                "initial yaw rate ψ̇",
            ),
            num("duration", 1.0, 10.0, "s", 3.0, "simulated time"),
        ],
        compute: lagrange_drift,
    },
    Widget {
        name: "integrator-accuracy",
        doc: "a torque-free tumble of the model of eq. (24) with explicit Euler and RK4 at step \
              dt, against a reference at dt/10: attitude error over time and against dt \
              (sim::Simulator::step)",
        params: &[
            num("dt", 1.0, 50.0, "ms", 10.0, "integration step dt"),
            num(
                "rate",
                0.5,
                10.0,
                "rad/s",
                3.0,
                "spin rate |ω| of the tumble",
            ),
        ],
        compute: integrator_accuracy,
    },
    Widget {
        name: "yawing-hover",
        doc: "a level vehicle hovering while it yaws, simulated with eq. (24) corrected and as \
              printed (printed R, η̇ = W ω, torque of eq. 9): how far each drifts \
              (sim::Simulator::step)",
        params: &[
            num("yaw_rate", 0.0, 360.0, "deg/s", 57.3, "initial yaw rate r"),
            num("duration", 0.5, 5.0, "s", 2.0, "simulated time"),
        ],
        compute: yawing_hover,
    },
    Widget {
        name: "throttle-fit",
        doc: "six editable thrust-stand points and a polynomial degree → the Throttle2AV least \
              squares fit, its residuals and the hover command (model::actuator::ThrustCurve::fit_csv)",
        params: &[
            choice("degree", &["2", "1", "3", "4"], "polynomial degree of T(u)"),
            num("t0", 0.0, 0.5, "N", 0.008, "thrust measured at 0 %"),
            num("t20", 0.0, 1.0, "N", 0.239, "thrust measured at 20 %"),
            num("t40", 0.0, 2.0, "N", 0.735, "thrust measured at 40 %"),
            num("t60", 0.0, 3.0, "N", 1.534, "thrust measured at 60 %"),
            num("t80", 0.0, 4.0, "N", 2.628, "thrust measured at 80 %"),
            num("t100", 0.0, 6.0, "N", 4.018, "thrust measured at 100 %"),
        ],
        compute: throttle_fit,
    },
    Widget {
        name: "mixer",
        doc: "a layout and a requested thrust and torque → the allocation matrix and the four \
              motor commands 0–100 %, with saturation (flight::mixer::Mixer::mix)",
        params: &[
            choice("layout", LAYOUTS, "motor layout preset"),
            num("thrust", 0.0, 16.0, "N", 4.591, "requested total thrust T"),
            num("tau_x", -0.3, 0.3, "N m", 0.05, "requested roll torque τ_x"),
            num("tau_y", -0.3, 0.3, "N m", 0.0, "requested pitch torque τ_y"),
            num("tau_z", -0.02, 0.02, "N m", 0.0, "requested yaw torque τ_z"),
        ],
        compute: mixer,
    },
    Widget {
        name: "pid-step",
        doc: "roll PID gains → the closed-loop roll step of the default vehicle, against the \
              auto-tuned gains for a target crossover (analysis::autotune::tune_axis)",
        params: &[
            num("kp", 0.0, 0.5, "N m/rad", 0.1, "proportional gain Kp"),
            num("ki", 0.0, 0.5, "N m/(rad s)", 0.05, "integral gain Ki"),
            num("kd", 0.0, 0.1, "N m s/rad", 0.02, "derivative gain Kd"),
            num("step", 1.0, 30.0, "deg", 10.0, "roll step size"),
            num(
                "crossover",
                2.0,
                15.0,
                "rad/s",
                6.0,
                "the tuner's target crossover ωc",
            ),
        ],
        compute: pid_step,
    },
    Widget {
        name: "disturbance-rejection",
        doc: "a roll-torque disturbance (step or 0.1 s pulse at t = 1 s) on the hovering, \
              auto-tuned vehicle, with and without integral action \
              (sim::disturbance::Disturbances::add)",
        params: &[
            choice("kind", &["step", "impulse"], "disturbance profile"),
            num(
                "torque",
                0.0,
                0.05,
                "N m",
                0.005,
                "disturbance torque about body x",
            ),
        ],
        compute: disturbance_rejection,
    },
    Widget {
        name: "complementary-filter",
        doc: "the single-axis rig swinging under a motor square wave; its simulated noisy, biased \
              IMU fused by the complementary filter with α, against the truth, gyro only and \
              accelerometer only (flight::estimator::complementary::ComplementaryFilter::update)",
        params: &[
            num("alpha", 0.0, 0.999, "1", 0.98, "blend factor α"),
            num("bias", 0.0, 0.05, "rad/s", 0.002, "gyro bias"),
            num(
                "accel_noise",
                0.0,
                3.0,
                "m/s²",
                0.5,
                "accelerometer noise σ (motor vibration; a still board: 0.02)",
            ),
        ],
        compute: complementary_filter,
    },
    Widget {
        name: "square-wave-id",
        doc: "the firmware's 1 s square wave on motors 3 and 1 of the single-axis rig → \
              identified model (least squares on the recorded run) against the rig's truth \
              (analysis::sysid::identify_second_order)",
        params: &[
            num(
                "amplitude",
                0.5,
                5.0,
                "%",
                1.0,
                "square-wave amplitude on each motor",
            ),
            num(
                "com_offset",
                0.02,
                0.3,
                "m",
                0.1,
                "centre of mass below the pivot d",
            ),
            num(
                "friction",
                0.0,
                0.02,
                "N m s",
                0.005,
                "viscous pivot friction c",
            ),
            choice(
                "order",
                &["2", "1"],
                "model order: 2 (roll angle) or 1 with delay (roll rate)",
            ),
        ],
        compute: square_wave_id,
    },
    Widget {
        name: "connection-check",
        doc: "the hovering vehicle loses its link: the supervisor's heartbeat timeout cuts the \
              motors, and the vehicle falls (flight::supervisor::Supervisor::update)",
        params: &[
            num("link_loss", 0.5, 4.0, "s", 2.0, "time the heartbeats stop"),
            num("timeout", 0.2, 2.0, "s", 1.0, "heartbeat timeout"),
        ],
        compute: connection_check,
    },
];

/// Looks a widget up by name.
pub fn widget(name: &str) -> Option<&'static Widget> {
    WIDGETS.iter().find(|w| w.name == name)
}

/// Why a run stopped early (`None`: it ran to the end).
type Stopped = Option<String>;
/// Three sampled series: time and two traces, or three traces.
type Trace3 = (Vec<f64>, Vec<f64>, Vec<f64>);
/// Three sampled series and why the run stopped early.
type Traces3 = (Vec<f64>, Vec<f64>, Vec<f64>, Stopped);

// ---------------------------------------------------------------------------
// View helpers (arranging core results; no physics here).

fn value(label: impl Into<String>, value: f64, unit: &'static str) -> ViewItem {
    ViewItem::Value {
        label: label.into(),
        value,
        unit,
    }
}

fn check(label: impl Into<String>, ok: bool, detail: String) -> ViewItem {
    ViewItem::Check {
        label: label.into(),
        ok,
        detail,
    }
}

/// The view of `items`, with the reason a short simulation stopped early
/// (if it did) as a last line of text.
fn view_ending_with(mut items: Vec<ViewItem>, stopped: Option<String>) -> WidgetView {
    if let Some(why) = stopped {
        items.push(text(why));
    }
    WidgetView { items }
}

fn text(s: impl Into<String>) -> ViewItem {
    ViewItem::Text(s.into())
}

fn series(label: impl Into<String>, y: Vec<f64>) -> Series {
    Series {
        label: label.into(),
        y,
    }
}

fn plot(
    label: impl Into<String>,
    x_label: impl Into<String>,
    x_unit: &'static str,
    y_unit: &'static str,
    x: Vec<f64>,
    lines: Vec<Series>,
) -> ViewItem {
    // Every series has one y per x: cut all to the shortest.
    let n = lines.iter().map(|s| s.y.len()).fold(x.len(), usize::min);
    let mut x = x;
    x.truncate(n);
    let lines = lines
        .into_iter()
        .map(|mut s| {
            s.y.truncate(n);
            s
        })
        .collect();
    ViewItem::Plot {
        label: label.into(),
        x_label: x_label.into(),
        x_unit,
        y_unit,
        x,
        series: lines,
    }
}

fn row_major(m: &Matrix3<f64>) -> Vec<f64> {
    (0..3)
        .flat_map(|r| (0..3).map(move |c| m[(r, c)]))
        .collect()
}

fn matrix3(
    label: impl Into<String>,
    m: &Matrix3<f64>,
    flagged: Vec<bool>,
    unit: &'static str,
) -> ViewItem {
    ViewItem::Matrix {
        label: label.into(),
        rows: 3,
        cols: 3,
        values: row_major(m),
        flagged,
        unit,
    }
}

fn column(label: impl Into<String>, v: &[f64], flagged: Vec<bool>, unit: &'static str) -> ViewItem {
    ViewItem::Matrix {
        label: label.into(),
        rows: v.len(),
        cols: 1,
        values: v.to_vec(),
        flagged,
        unit,
    }
}

fn frame(label: impl Into<String>, rotation: &Matrix3<f64>, origin_m: [f64; 3]) -> Frame3d {
    let mut r = [0.0; 9];
    for (slot, v) in r.iter_mut().zip(row_major(rotation)) {
        *slot = v;
    }
    Frame3d {
        label: label.into(),
        rotation: r,
        origin_m,
    }
}

fn arrow(label: impl Into<String>, from: [f64; 2], to: [f64; 2]) -> Arrow2d {
    Arrow2d {
        label: label.into(),
        from,
        to,
    }
}

fn fmt_vec(v: &Vector3<f64>, unit: &str) -> String {
    format!("({:.4}, {:.4}, {:.4}) {unit}", v.x, v.y, v.z)
}

/// (φ, θ, ψ) [rad] from three degree-valued inputs (ψ = 0 when `psi` is `None`).
fn euler_from(
    i: &WidgetInputs,
    phi: &str,
    theta: &str,
    psi: Option<&str>,
) -> Result<Vector3<f64>, String> {
    let psi = match psi {
        Some(name) => i.number(name)?,
        None => 0.0,
    };
    Ok(Vector3::new(
        i.number(phi)?.to_radians(),
        i.number(theta)?.to_radians(),
        psi.to_radians(),
    ))
}

fn rad_vec_to_deg(v: &Vector3<f64>) -> Vector3<f64> {
    v.map(f64::to_degrees)
}

fn layout_params(name: &str) -> Result<VehicleParams, String> {
    let preset = LayoutPreset::from_name(name).ok_or_else(|| format!("unknown layout `{name}`"))?;
    VehicleParams::new(VehicleSpec::with_default_values(preset)).map_err(|e| e.to_string())
}

fn vehicle_params(name: &str) -> Result<VehicleParams, String> {
    let preset =
        VehiclePreset::from_name(name).ok_or_else(|| format!("unknown vehicle `{name}`"))?;
    VehicleParams::new(preset.spec()).map_err(|e| e.to_string())
}

fn default_params() -> Result<VehicleParams, String> {
    VehicleParams::new(VehiclePreset::PaperEq9.spec()).map_err(|e| e.to_string())
}

fn max_abs(m: &Matrix3<f64>) -> f64 {
    m.amax()
}

// ---------------------------------------------------------------------------
// Lessons 1–2.

fn rotation_matrix(i: &WidgetInputs) -> Result<WidgetView, String> {
    let e = euler_from(i, "phi", "theta", Some("psi"))?;
    let t = EulerTrig::new(&e);
    let corrected = rotation::world_from_body_eq1(&t);
    let printed = rotation::world_from_body_eq1_printed(&t);
    // The two entries the paper prints wrong: (1,3) and (2,2).
    let wrong: Vec<bool> = (0..9).map(|k| k == 2 || k == 4).collect();
    let mut items = vec![ViewItem::Scene3d {
        label: "the body frame (drawn with the corrected R) inside the world frame".into(),
        euler_rad: [e.x, e.y, e.z],
        frames: vec![frame("body", &corrected, [0.0; 3])],
    }];
    let show = i.choice("show")?;
    let versions: Vec<(&str, &Matrix3<f64>)> = match show {
        "corrected" => vec![("corrected", &corrected)],
        "printed" => vec![("printed", &printed)],
        _ => vec![("corrected", &corrected), ("printed", &printed)],
    };
    for (name, r) in versions {
        let gram = r.transpose() * r - Matrix3::identity();
        let err = max_abs(&gram);
        let det = r.determinant();
        items.push(matrix3(
            format!("R, eq. (1) {name} (entries (1,3) and (2,2) marked: printed wrong)"),
            r,
            wrong.clone(),
            "1",
        ));
        items.push(check(
            format!("{name}: RᵀR = I"),
            err < 1e-9,
            format!("max |RᵀR − I| = {err:.3e}"),
        ));
        items.push(check(
            format!("{name}: det R = +1"),
            (det - 1.0).abs() < 1e-9,
            format!("det R = {det:.6}"),
        ));
    }
    items.push(text(format!(
        "The third column, ({:.3}, {:.3}, {:.3}), is where the thrust points in the world.",
        corrected[(0, 2)],
        corrected[(1, 2)],
        corrected[(2, 2)]
    )));
    Ok(WidgetView { items })
}

fn rotor_thrust(i: &WidgetInputs) -> Result<WidgetView, String> {
    let p = vehicle_params(i.choice("vehicle")?)?;
    let omega = i.number("omega")?;
    let k = p.thrust_coefficient();
    let one = newton_euler::rotor_thrust_eq2(k, omega);
    let four = newton_euler::thrust_in_body_eq3(k, &[omega; 4]).z;
    let weight = p.mass_kg() * p.gravity_m_s2();
    let omegas: Vec<f64> = (0..=40).map(|j| f64::from(j) * 50.0).collect();
    let total: Vec<f64> = omegas
        .iter()
        .map(|w| newton_euler::thrust_in_body_eq3(k, &[*w; 4]).z)
        .collect();
    let vehicle = i.choice("vehicle")?;
    let items = vec![
        text(format!(
            "vehicle `{vehicle}`: m = {:.3} kg, k = {:.3e} N s², arm L = {:.3} m",
            p.mass_kg(),
            k,
            p.arm_length_m()
        )),
        value("thrust of one rotor, T = k ω²", one, "N"),
        value("thrust of four rotors, k Σ ωᵢ²", four, "N"),
        value("weight m g", weight, "N"),
        value(
            "hover speed √(m g / 4k)",
            p.hover_rotor_speed_rad_s(),
            "rad/s",
        ),
        check(
            "four rotors lift the vehicle (4 k ω² ≥ m g)",
            four >= weight,
            format!("4 k ω² − m g = {:.3} N", four - weight),
        ),
        plot(
            "total thrust of four equal rotors against rotor speed",
            "rotor speed ω",
            "rad/s",
            "N",
            omegas.clone(),
            vec![
                series("4 k ω²", total),
                series("weight m g", vec![weight; omegas.len()]),
            ],
        ),
    ];
    Ok(WidgetView { items })
}

fn hover_speed(i: &WidgetInputs) -> Result<WidgetView, String> {
    let mut spec = VehicleSpec::with_default_values(LayoutPreset::PaperEq9);
    spec.mass_kg = i.number("mass")?;
    spec.thrust_coefficient = i.number("k")?;
    let p = VehicleParams::new(spec).map_err(|e| e.to_string())?;
    let w = p.hover_rotor_speed_rad_s();
    let per_rotor = newton_euler::rotor_thrust_eq2(p.thrust_coefficient(), w);
    Ok(WidgetView {
        items: vec![
            value("hover rotor speed ω_h", w, "rad/s"),
            value(
                "the same in revolutions per minute",
                w * 60.0 / core::f64::consts::TAU,
                "rpm",
            ),
            value("thrust per rotor at ω_h", per_rotor, "N"),
            value("weight m g", p.mass_kg() * p.gravity_m_s2(), "N"),
        ],
    })
}

fn linear_drag(i: &WidgetInputs) -> Result<WidgetView, String> {
    let kd = i.number("kd")?;
    let speed = i.number("speed")?;
    let (s, c) = 30f64.to_radians().sin_cos();
    let v = Vector3::new(speed * c, speed * s, 0.0);
    let f = newton_euler::linear_drag_in_world_eq4(kd, &v);
    Ok(WidgetView {
        items: vec![
            ViewItem::Diagram {
                label: "velocity (m/s) and drag force (N), seen from above".into(),
                unit: "m/s or N",
                arrows: vec![
                    arrow("velocity v", [0.0, 0.0], [v.x, v.y]),
                    arrow("drag F_D = −k_d v", [0.0, 0.0], [f.x, f.y]),
                ],
                markers: vec![],
            },
            value("drag force F_x", f.x, "N"),
            value("drag force F_y", f.y, "N"),
            value("|F_D|", f.norm(), "N"),
            value("power taken by drag, −F_D · v", -f.dot(&v), "W"),
        ],
    })
}

// ---------------------------------------------------------------------------
// Lesson 3: torques.

fn rotor_torques(i: &WidgetInputs) -> Result<WidgetView, String> {
    let layout = i.choice("layout")?;
    let p = layout_params(layout)?;
    let w = [
        i.number("omega1")?,
        i.number("omega2")?,
        i.number("omega3")?,
        i.number("omega4")?,
    ];
    let (l, k, b) = (
        p.arm_length_m(),
        p.thrust_coefficient(),
        p.torque_coefficient(),
    );
    let tau = newton_euler::torque_in_body(&p, &w);
    let printed = newton_euler::torque_in_body_eq9_printed(l, k, b, &w);
    let diff = tau - printed;
    let scale_ref = tau.norm().max(printed.norm()).max(1e-12);
    let differs: Vec<bool> = diff
        .iter()
        .map(|d| d.abs() > 1e-9 * scale_ref.max(1.0))
        .collect();
    let matches = differs.iter().all(|d| !d);
    let xy_max = tau.xy().norm().max(printed.xy().norm()).max(1e-12);
    let s = 0.8 * l / xy_max;
    let markers = p
        .layout()
        .motors
        .iter()
        .zip(w)
        .enumerate()
        .map(|(idx, (m, wi))| Marker2d {
            label: format!("motor {}: {wi:.0} rad/s", idx + 1),
            at: m.position_m,
            ccw: Some(m.spin == quadlab_core::model::params::Spin::Ccw),
        })
        .collect();
    let items = vec![
        ViewItem::Diagram {
            label: format!(
                "layout `{layout}` from above (x forward, y left); arrows: the torque's x–y part, \
                 scaled so the longer one is 0.8 L"
            ),
            unit: "m",
            arrows: vec![
                arrow("τ from Σ r × F", [0.0, 0.0], [tau.x * s, tau.y * s]),
                arrow(
                    "τ of eq. (9) as printed",
                    [0.0, 0.0],
                    [printed.x * s, printed.y * s],
                ),
            ],
            markers,
        },
        column(
            "τ = Σ rᵢ × Fᵢ + reaction torques (τx, τy, τz)",
            tau.as_slice(),
            vec![],
            "N m",
        ),
        column(
            "τ of eq. (9) as printed (rows that disagree marked)",
            printed.as_slice(),
            differs,
            "N m",
        ),
        check(
            format!("eq. (9) as printed equals Σ r × F for layout `{layout}`"),
            matches,
            format!("largest difference {:.3e} N m", diff.amax()),
        ),
        value(
            "total thrust k Σ ωᵢ²",
            newton_euler::thrust_in_body_eq3(k, &w).z,
            "N",
        ),
    ];
    Ok(WidgetView { items })
}

// ---------------------------------------------------------------------------
// Lesson 4: translational dynamics.

/// Runs `sim` for `duration_s`, calling `sample` every `every` steps
/// (and at t = 0); returns why it stopped early, if it did.
fn run_sim(
    sim: &mut Simulator,
    duration_s: f64,
    every: u64,
    mut sample: impl FnMut(&Simulator),
) -> Option<String> {
    let n = (duration_s / sim.dt_s()).round() as u64;
    sample(sim);
    for k in 1..=n {
        if let Err(e) = sim.step() {
            return Some(format!("the run stopped at t = {:.3} s: {e}", sim.time_s()));
        }
        if k % every == 0 {
            sample(sim);
        }
    }
    None
}

fn tilted_hover(i: &WidgetInputs) -> Result<WidgetView, String> {
    let p = default_params()?;
    let e = euler_from(i, "phi", "theta", None)?;
    let duration = i.number("duration")?;
    let mut s0 = hover_state(&p, Vector3::zeros());
    s0.euler = e;
    let r = rotation::world_from_body_eq1(&EulerTrig::new(&e));
    let thrust_body = newton_euler::thrust_in_body_eq3(p.thrust_coefficient(), &s0.rotor_speeds);
    let thrust_world = r * thrust_body;
    let a0 = newton_euler::acceleration_in_world_eq10(
        p.mass_kg(),
        p.gravity_m_s2(),
        &r,
        &thrust_body,
        &Vector3::zeros(),
    );
    let mut sim = Simulator::new(ModelKind::NewtonEuler.build(p), Integrator::Rk4, 1e-3, &s0)
        .map_err(|e| e.to_string())?;
    let (mut t, mut x, mut y, mut z) = (vec![], vec![], vec![], vec![]);
    let stopped = run_sim(&mut sim, duration, 20, |s| {
        let st = s.state();
        t.push(s.time_s());
        x.push(st.position.x);
        y.push(st.position.y);
        z.push(st.position.z);
    });
    let end = sim.state();
    let weight = p.mass_kg() * p.gravity_m_s2();
    let items = vec![
        ViewItem::Scene3d {
            label: "the vehicle at its tilt (rotor speeds at hover)".into(),
            euler_rad: [e.x, e.y, e.z],
            frames: vec![frame("body", &r, [0.0; 3])],
        },
        ViewItem::Diagram {
            label: "thrust R T_B decomposed in the world x–z plane, and the weight".into(),
            unit: "N",
            arrows: vec![
                arrow("thrust R T_B", [0.0, 0.0], [thrust_world.x, thrust_world.z]),
                arrow("vertical part", [0.0, 0.0], [0.0, thrust_world.z]),
                arrow("horizontal part", [0.0, 0.0], [thrust_world.x, 0.0]),
                arrow("weight −m g", [0.0, 0.0], [0.0, -weight]),
            ],
            markers: vec![],
        },
        value("thrust in the world, x", thrust_world.x, "N"),
        value("thrust in the world, y", thrust_world.y, "N"),
        value("thrust in the world, z", thrust_world.z, "N"),
        value("acceleration at t = 0, ẍ", a0.x, "m/s²"),
        value("acceleration at t = 0, ÿ", a0.y, "m/s²"),
        value("acceleration at t = 0, z̈", a0.z, "m/s²"),
        value(
            format!("horizontal drift after {:.2} s", sim.time_s()),
            end.position.xy().norm(),
            "m",
        ),
        value(
            format!("height change after {:.2} s", sim.time_s()),
            end.position.z,
            "m",
        ),
        plot(
            "position of the tilted vehicle (rotor speeds held at hover)",
            "time",
            "s",
            "m",
            t,
            vec![series("x", x), series("y", y), series("z", z)],
        ),
    ];
    Ok(view_ending_with(items, stopped))
}

// ---------------------------------------------------------------------------
// Lesson 5: rotational dynamics.

fn gyroscopic_coupling(i: &WidgetInputs) -> Result<WidgetView, String> {
    let p = default_params()?;
    let r0 = i.number("r")?;
    let tau = Vector3::new(i.number("torque_x")?, 0.0, 0.0);
    let duration = i.number("duration")?;
    let weight = p.mass_kg() * p.gravity_m_s2();
    let speeds = p
        .rotor_speeds_for(weight, &tau)
        .ok_or("this torque needs a negative rotor speed")?;
    let mut s0 = State::at_rest(Vector3::zeros(), 0.0);
    s0.rotor_speeds = speeds;
    s0.body_rates = Vector3::new(0.0, 0.0, r0);
    let mut sim = Simulator::new(ModelKind::NewtonEuler.build(p), Integrator::Rk4, 1e-3, &s0)
        .map_err(|e| e.to_string())?;
    let (mut t, mut ps, mut qs, mut rs) = (vec![], vec![], vec![], vec![]);
    let stopped = run_sim(&mut sim, duration, 10, |s| {
        let w = s.state().body_rates;
        t.push(s.time_s());
        ps.push(w.x);
        qs.push(w.y);
        rs.push(w.z);
    });
    let end = sim.state();
    let inertia = p.inertia_kg_m2();
    // −ω × Iω, the gyroscopic torque, from eq. (13) with τ = 0: I ω̇.
    let gyro = inertia.component_mul(&newton_euler::body_rates_derivative_eq13(
        &inertia,
        &end.body_rates,
        &Vector3::zeros(),
    ));
    let peak = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let items = vec![
        value("largest |p|", peak(&ps), "rad/s"),
        value("largest |q|", peak(&qs), "rad/s"),
        value(
            format!("roll φ at t = {:.2} s", sim.time_s()),
            end.euler.x.to_degrees(),
            "deg",
        ),
        value(
            format!("pitch θ at t = {:.2} s", sim.time_s()),
            end.euler.y.to_degrees(),
            "deg",
        ),
        text(format!(
            "gyroscopic torque −ω × Iω at the end: {}",
            fmt_vec(&gyro, "N m")
        )),
        plot(
            "body rates under a constant torque about x",
            "time",
            "s",
            "rad/s",
            t,
            vec![series("p", ps), series("q", qs), series("r", rs)],
        ),
    ];
    Ok(view_ending_with(items, stopped))
}

// ---------------------------------------------------------------------------
// Lesson 6: Euler-angle rates.

fn euler_rates(i: &WidgetInputs) -> Result<WidgetView, String> {
    let e = euler_from(i, "phi", "theta", None)?;
    let w = Vector3::new(i.number("p")?, i.number("q")?, i.number("r")?).map(f64::to_radians);
    let t = EulerTrig::new(&e);
    let corrected = euler_rates::euler_rates_from_body_rates(&t, &w).map_err(|e| e.to_string())?;
    let printed = euler_rates::euler_rates_eq24_printed(&t, &w);
    let w_matrix = euler_rates::body_rates_from_euler_rates_matrix(&t);
    let w_printed = euler_rates::body_rates_from_euler_rates_matrix_eq14_printed(&t);
    let sign_entry: Vec<bool> = (0..9).map(|k| k == 2).collect();
    let back = w_matrix * corrected;
    let back_printed = w_matrix * printed;
    let thetas: Vec<f64> = (0..=44).map(|j| f64::from(j) * 2.0).collect();
    let mut psi_dot = Vec::new();
    let mut psi_dot_printed = Vec::new();
    for th in &thetas {
        let tt = EulerTrig::new(&Vector3::new(e.x, th.to_radians(), 0.0));
        let c = euler_rates::euler_rates_from_body_rates(&tt, &w).map_err(|e| e.to_string())?;
        psi_dot.push(c.z.to_degrees());
        psi_dot_printed.push(
            euler_rates::euler_rates_eq24_printed(&tt, &w)
                .z
                .to_degrees(),
        );
    }
    let cd = rad_vec_to_deg(&corrected);
    let pd = rad_vec_to_deg(&printed);
    let items = vec![
        ViewItem::Scene3d {
            label: "the vehicle at this roll and pitch".into(),
            euler_rad: [e.x, e.y, e.z],
            frames: vec![frame("body", &rotation::world_from_body_eq1(&t), [0.0; 3])],
        },
        value("φ̇ corrected (W⁻¹ ω)", cd.x, "deg/s"),
        value("θ̇ corrected", cd.y, "deg/s"),
        value("ψ̇ corrected", cd.z, "deg/s"),
        value("φ̇ as printed (W ω)", pd.x, "deg/s"),
        value("θ̇ as printed", pd.y, "deg/s"),
        value("ψ̇ as printed", pd.z, "deg/s"),
        value(
            "1 / cos θ, the factor that blows up at 90°",
            1.0 / t.c_theta,
            "1",
        ),
        matrix3(
            "W of eq. (14), corrected (entry (1,3) = −sin θ marked)",
            &w_matrix,
            sign_entry.clone(),
            "1",
        ),
        matrix3(
            "W of eq. (14) as printed (entry (1,3) = +sin θ marked)",
            &w_printed,
            sign_entry,
            "1",
        ),
        check(
            "corrected: W η̇ gives back ω",
            (back - w).amax() < 1e-9,
            format!("max |W η̇ − ω| = {:.3e} rad/s", (back - w).amax()),
        ),
        check(
            "printed: W η̇ gives back ω",
            (back_printed - w).amax() < 1e-9,
            format!("max |W η̇ − ω| = {:.3e} rad/s", (back_printed - w).amax()),
        ),
        plot(
            "ψ̇ for these body rates as the pitch approaches 90°",
            "pitch θ",
            "deg",
            "deg/s",
            thetas,
            vec![
                series("ψ̇ corrected", psi_dot),
                series("ψ̇ as printed", psi_dot_printed),
            ],
        ),
    ];
    Ok(WidgetView { items })
}

// ---------------------------------------------------------------------------
// Lesson 7: Denavit–Hartenberg.

fn ry(angle_rad: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Vector3::y_axis(), angle_rad).into_inner()
}

fn dh_chain(i: &WidgetInputs) -> Result<WidgetView, String> {
    let q = Vector3::new(i.number("q1")?, i.number("q2")?, i.number("q3")?).map(f64::to_radians);
    let alphas = [
        i.number("alpha1")?.to_radians(),
        i.number("alpha2")?.to_radians(),
        i.number("alpha3")?.to_radians(),
    ];
    let links = alphas.map(|alpha_rad| DhLink {
        d_m: 0.0,
        a_m: 0.0,
        theta_rad: 0.0,
        alpha_rad,
        joint: JointKind::Revolute,
    });
    let table = DhTable::new(&links).map_err(|e| e.to_string())?;
    let frames = table
        .forward_kinematics(q.as_slice())
        .map_err(|e| e.to_string())?;
    let chain = frames.base_from_tool().rotation.into_inner();
    let zyz = dh::table1_rotation_eq15(&q);
    let printed = dh::table1_rotation_eq15_printed(&q);
    let literal = rotation::world_from_body_eq1(&EulerTrig::new(&Vector3::new(q.y, q.x, q.z)));
    let zyx = dh::zyx_equivalent_of_table1(&q);
    let via_zyx =
        rotation::world_from_body_eq1(&EulerTrig::new(&zyx)) * ry(-core::f64::consts::FRAC_PI_2);
    let differs = |m: &Matrix3<f64>| -> Vec<bool> {
        row_major(&(m - chain))
            .iter()
            .map(|d| d.abs() > 1e-9)
            .collect()
    };
    let gram = printed.transpose() * printed - Matrix3::identity();
    let scene_frames = frames
        .frames()
        .iter()
        .enumerate()
        .map(|(idx, f)| {
            let o = f.translation.vector;
            let label = if idx == 0 {
                "frame 0 (base)".to_string()
            } else {
                format!("frame {idx}")
            };
            frame(
                label,
                &f.rotation.into_inner(),
                [o.x + 0.25 * idx as f64, o.y, o.z],
            )
        })
        .collect();
    let zd = rad_vec_to_deg(&zyx);
    let items = vec![
        ViewItem::Scene3d {
            label: "the DH frames 0–3 (d = a = 0, so they share one origin: drawn 0.25 m apart \
                    along x); the vehicle turned by R_chain · Ry(90°)"
                .into(),
            euler_rad: [zyx.x, zyx.y, zyx.z],
            frames: scene_frames,
        },
        matrix3(
            "R_chain, the product of the three link rotations",
            &chain,
            vec![],
            "1",
        ),
        matrix3(
            "eq. (15) corrected, Rz(q1) Ry(q2) Rz(q3) (entries unlike R_chain marked)",
            &zyz,
            differs(&zyz),
            "1",
        ),
        matrix3(
            "eq. (15) as printed (entries unlike R_chain marked)",
            &printed,
            differs(&printed),
            "1",
        ),
        check(
            "R_chain = eq. (15) corrected (ZYZ)",
            (zyz - chain).amax() < 1e-9,
            format!("max difference {:.3e}", (zyz - chain).amax()),
        ),
        check(
            "eq. (15) as printed is a rotation (RᵀR = I)",
            gram.amax() < 1e-9,
            format!("max |RᵀR − I| = {:.3e}", gram.amax()),
        ),
        check(
            "R_chain = R_zyx(φ = q2, θ = q1, ψ = q3), the labels read literally",
            (literal - chain).amax() < 1e-9,
            format!("max difference {:.3e}", (literal - chain).amax()),
        ),
        check(
            "R_chain = R_zyx(φ = −q3, θ = q2 + 90°, ψ = q1) · Ry(−90°)",
            (via_zyx - chain).amax() < 1e-9,
            format!("max difference {:.3e}", (via_zyx - chain).amax()),
        ),
        value("equivalent roll φ = −q3", zd.x, "deg"),
        value("equivalent pitch θ = q2 + 90°", zd.y, "deg"),
        value("equivalent yaw ψ = q1", zd.z, "deg"),
    ];
    Ok(WidgetView { items })
}

// ---------------------------------------------------------------------------
// Lesson 8: energy.

fn eta_dot_of(sim: &Simulator) -> Vector3<f64> {
    let x = sim.state_vector();
    Vector3::new(x[9], x[10], x[11])
}

fn energy_trajectory(i: &WidgetInputs) -> Result<WidgetView, String> {
    let p = default_params()?;
    let vz = i.number("vz")?;
    let roll_rate = i.number("roll_rate")?.to_radians();
    let duration = i.number("duration")?;
    let mut s0 = State::at_rest(Vector3::zeros(), 0.0);
    s0.velocity = Vector3::new(0.0, 0.0, vz);
    s0.body_rates =
        euler_rates::body_rates_from_euler_rates(&s0.euler, &Vector3::new(roll_rate, 0.0, 0.0));
    let dt = 1e-3;
    let mut sim = Simulator::new(ModelKind::Lagrange.build(p), Integrator::Rk4, dt, &s0)
        .map_err(|e| e.to_string())?;
    let (m, g, kd) = (p.mass_kg(), p.gravity_m_s2(), p.linear_drag());
    let inertia = p.inertia_kg_m2();
    let energies = |s: &Simulator| {
        let st = s.state();
        let k_trans = 0.5 * m * st.velocity.norm_squared();
        let u = m * g * st.position.z;
        let k_rot =
            lagrange::kinetic_energy(&lagrange::mass_matrix(&inertia, &st.euler), &eta_dot_of(s));
        (k_trans, u, k_rot)
    };
    let (t0, u0, r0) = energies(&sim);
    let e0 = t0 + u0 + r0;
    let (mut ts, mut kt, mut us, mut kr, mut total, mut drag_work) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    let mut work = 0.0;
    let mut prev_power = kd * s0.velocity.norm_squared();
    let n = (duration / dt).round() as u64;
    let mut stopped = None;
    for k in 0..=n {
        if k > 0 {
            if let Err(e) = sim.step() {
                stopped = Some(format!("the run stopped at t = {:.3} s: {e}", sim.time_s()));
                break;
            }
            // Power taken by drag, F_D · v = −k_d |v|², by the trapezoid rule.
            let power = kd * sim.state().velocity.norm_squared();
            work += 0.5 * (prev_power + power) * dt;
            prev_power = power;
        }
        if k % 10 == 0 {
            let (a, b, c) = energies(&sim);
            ts.push(sim.time_s());
            kt.push(a);
            us.push(b);
            kr.push(c);
            total.push(a + b + c);
            drag_work.push(a + b + c + work);
        }
    }
    let (a, b, c) = energies(&sim);
    let e_end = a + b + c;
    let lost = e0 - e_end;
    let items = vec![
        value("energy at t = 0", e0, "J"),
        value(format!("energy at t = {:.2} s", sim.time_s()), e_end, "J"),
        value("energy lost, E(0) − E(t)", lost, "J"),
        value("work done against drag, ∫ k_d |v|² dt", work, "J"),
        check(
            "the energy lost is the work done against drag",
            (lost - work).abs() <= 1e-3 * work.abs().max(1e-3),
            format!("difference {:.3e} J", lost - work),
        ),
        check(
            "the rotational energy ½ η̇ᵀ M η̇ stays constant (no torque)",
            (c - r0).abs() <= 1e-9 * r0.max(1e-9),
            format!("change {:.3e} J", c - r0),
        ),
        plot(
            "energies along the trajectory (corrected Euler–Lagrange model)",
            "time",
            "s",
            "J",
            ts,
            vec![
                series("kinetic, translation ½ m |v|²", kt),
                series("potential m g z", us),
                series("kinetic, rotation ½ η̇ᵀ M η̇", kr),
                series("total E", total),
                series("E + work against drag", drag_work),
            ],
        ),
    ];
    Ok(view_ending_with(items, stopped))
}

// ---------------------------------------------------------------------------
// Lesson 9: mass and Coriolis matrices.

fn asymmetric(m: &Matrix3<f64>) -> Vec<bool> {
    let d = m - m.transpose();
    row_major(&d)
        .iter()
        .map(|x| x.abs() > 1e-12 * m.amax().max(1e-30))
        .collect()
}

fn min_eigenvalue_of_symmetric_part(m: &Matrix3<f64>) -> f64 {
    let sym = (m + m.transpose()) * 0.5;
    sym.symmetric_eigenvalues().min()
}

fn matrix_checks(
    name: &str,
    m: &Matrix3<f64>,
    m_dot: &Matrix3<f64>,
    c: &Matrix3<f64>,
) -> Vec<ViewItem> {
    let scale = m.amax().max(1e-30);
    let asym = (m - m.transpose()).amax();
    let min_eig = min_eigenvalue_of_symmetric_part(m);
    let n = m_dot - c * 2.0;
    let skew_err = (n + n.transpose()).amax();
    let rate_scale = m_dot.amax().max(c.amax()).max(1e-30);
    vec![
        check(
            format!("{name}: M is symmetric"),
            asym <= 1e-12 * scale,
            format!("max |M − Mᵀ| = {asym:.3e} kg m²"),
        ),
        check(
            format!("{name}: M is positive definite (η̇ᵀ M η̇ > 0)"),
            min_eig > 0.0,
            format!("smallest eigenvalue of (M + Mᵀ)/2 = {min_eig:.3e} kg m²"),
        ),
        check(
            format!("{name}: Ṁ − 2C is skew-symmetric"),
            skew_err <= 1e-6 * rate_scale,
            format!("max |N + Nᵀ| with N = Ṁ − 2C: {skew_err:.3e} kg m²/s"),
        ),
    ]
}

fn mass_coriolis(i: &WidgetInputs) -> Result<WidgetView, String> {
    let p = default_params()?;
    let eta = euler_from(i, "phi", "theta", Some("psi"))?;
    let eta_dot = Vector3::new(
        i.number("phi_rate")?,
        i.number("theta_rate")?,
        i.number("psi_rate")?,
    )
    .map(f64::to_radians);
    let inertia = p.inertia_kg_m2();
    let m = lagrange::mass_matrix(&inertia, &eta);
    let c = lagrange::coriolis_matrix(&inertia, &eta, &eta_dot);
    let dm = lagrange::mass_matrix_partials(&inertia, &eta);
    let m_dot = dm[0] * eta_dot.x + dm[1] * eta_dot.y + dm[2] * eta_dot.z;
    let printed_model = lagrange::LagrangePrinted { params: p };
    let (mm, l) = (printed_model.motor_mass_kg(), p.arm_length_m());
    let mp = lagrange::mass_matrix_eq22_printed(mm, l, &eta);
    let cp = lagrange::coriolis_matrix_eq23_printed(mm, l, &eta, &eta_dot);
    // Ṁ of the printed M along η̇, by a central difference of the core's M.
    let h = 1e-6;
    let mp_dot = (lagrange::mass_matrix_eq22_printed(mm, l, &(eta + eta_dot * h))
        - lagrange::mass_matrix_eq22_printed(mm, l, &(eta - eta_dot * h)))
        / (2.0 * h);
    let mut items = vec![
        matrix3("M(η) = Wᵀ I W, derived", &m, asymmetric(&m), "kg m²"),
        matrix3(
            "C(η, η̇), derived (Christoffel symbols)",
            &c,
            vec![],
            "kg m²/s",
        ),
    ];
    items.extend(matrix_checks("derived", &m, &m_dot, &c));
    items.push(matrix3(
        "M of eq. (22) as printed (entries unlike their mirror marked)",
        &mp,
        asymmetric(&mp),
        "kg m²",
    ));
    items.push(matrix3("C of eq. (23) as printed", &cp, vec![], "kg m²/s"));
    items.extend(matrix_checks("printed", &mp, &mp_dot, &cp));
    items.push(value(
        "rotational energy ½ η̇ᵀ M η̇, derived",
        lagrange::kinetic_energy(&m, &eta_dot),
        "J",
    ));
    items.push(value(
        "the same with the printed M",
        lagrange::kinetic_energy(&mp, &eta_dot),
        "J",
    ));
    Ok(WidgetView { items })
}

fn lagrange_drift(i: &WidgetInputs) -> Result<WidgetView, String> {
    let p = default_params()?;
    let eta_dot0 = Vector3::new(
        i.number("phi_rate")?,
        i.number("theta_rate")?,
        i.number("psi_rate")?,
    )
    .map(f64::to_radians);
    let duration = i.number("duration")?;
    let mut s0 = State::at_rest(Vector3::zeros(), 0.0);
    s0.euler = Vector3::new(0.1, -0.2, 0.3);
    s0.body_rates = euler_rates::body_rates_from_euler_rates(&s0.euler, &eta_dot0);
    let printed_model = lagrange::LagrangePrinted { params: p };
    let (mm, l) = (printed_model.motor_mass_kg(), p.arm_length_m());
    let inertia = p.inertia_kg_m2();
    let run = |kind: ModelKind| -> Result<Traces3, String> {
        let mut sim =
            Simulator::new(kind.build(p), Integrator::Rk4, 1e-3, &s0).map_err(|e| e.to_string())?;
        let energy = |s: &Simulator| {
            let eta = s.state().euler;
            let m = match kind {
                ModelKind::LagrangePrinted => lagrange::mass_matrix_eq22_printed(mm, l, &eta),
                _ => lagrange::mass_matrix(&inertia, &eta),
            };
            lagrange::kinetic_energy(&m, &eta_dot_of(s))
        };
        let e0 = energy(&sim);
        let (mut t, mut roll, mut drift) = (vec![], vec![], vec![]);
        let stopped = run_sim(&mut sim, duration, 20, |s| {
            t.push(s.time_s());
            roll.push(s.state().euler.x.to_degrees());
            drift.push((energy(s) - e0) / e0.abs().max(1e-30) * 100.0);
        });
        Ok((t, roll, drift, stopped))
    };
    let (t, roll, drift, stop_a) = run(ModelKind::Lagrange)?;
    let (_, roll_p, drift_p, stop_b) = run(ModelKind::LagrangePrinted)?;
    let last = |v: &[f64]| v.last().copied().unwrap_or(0.0);
    let worst = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let mut items = vec![
        value("largest energy drift, derived M and C", worst(&drift), "%"),
        value(
            "largest energy drift, printed M and C",
            worst(&drift_p),
            "%",
        ),
        value("final roll, derived", last(&roll), "deg"),
        value("final roll, printed", last(&roll_p), "deg"),
        plot(
            "roll angle of the torque-free tumble",
            "time",
            "s",
            "deg",
            t.clone(),
            vec![series("derived M, C", roll), series("printed M, C", roll_p)],
        ),
        plot(
            "drift of each model's own kinetic energy ½ η̇ᵀ M η̇",
            "time",
            "s",
            "%",
            t,
            vec![
                series("derived M, C", drift),
                series("printed M, C", drift_p),
            ],
        ),
    ];
    for why in [
        stop_a.map(|w| format!("derived: {w}")),
        stop_b.map(|w| format!("printed: {w}")),
    ]
    .into_iter()
    .flatten()
    {
        items.push(text(why));
    }
    Ok(WidgetView { items })
}

// ---------------------------------------------------------------------------
// Lesson 10: integrators.

/// Euler angles [rad] of a torque-free tumble at every `every`-th step of
/// `dt_s` for 2 s, with its kinetic energy ½ωᵀIω; stops early on an error.
fn tumble(
    integrator: Integrator,
    dt_s: f64,
    every: u64,
    rate_rad_s: f64,
    duration_s: f64,
) -> Result<(Vec<Vector3<f64>>, Vec<f64>), String> {
    let p = default_params()?;
    let mut s0 = hover_state(&p, Vector3::zeros());
    s0.body_rates = Vector3::new(0.3, -0.2, 1.0).normalize() * rate_rad_s;
    let model = ModelKind::NewtonEuler.build(p);
    let mut sim = Simulator::new(model, integrator, dt_s, &s0).map_err(|e| e.to_string())?;
    let inertia = Matrix3::from_diagonal(&p.inertia_kg_m2());
    let (mut angles, mut energy) = (vec![], vec![]);
    let _ = run_sim(&mut sim, duration_s, every, |s| {
        let st = s.state();
        angles.push(st.euler);
        energy.push(lagrange::kinetic_energy(&inertia, &st.body_rates));
    });
    Ok((angles, energy))
}

/// The reference tumble for step `dt_s`: RK4 at dt/10, sampled every dt.
fn reference_tumble(
    dt_s: f64,
    rate_rad_s: f64,
    duration_s: f64,
) -> Result<Vec<Vector3<f64>>, String> {
    Ok(tumble(Integrator::Rk4, dt_s / 10.0, 10, rate_rad_s, duration_s)?.0)
}

/// Attitude error [deg] of `integrator` at step `dt_s` against `reference`
/// (from [`reference_tumble`]) per step, the relative energy drift [%] at
/// the end, and the last angles [rad].
fn integrator_error(
    integrator: Integrator,
    dt_s: f64,
    rate_rad_s: f64,
    duration_s: f64,
    reference: &[Vector3<f64>],
) -> Result<(Vec<f64>, f64, Vector3<f64>), String> {
    let (coarse, energy) = tumble(integrator, dt_s, 1, rate_rad_s, duration_s)?;
    let err: Vec<f64> = coarse
        .iter()
        .zip(reference)
        .map(|(a, b)| (a - b).amax().to_degrees())
        .collect();
    let e0 = energy.first().copied().unwrap_or(0.0);
    let drift = energy
        .last()
        .map_or(0.0, |e| (e - e0) / e0.abs().max(1e-30) * 100.0);
    let last = coarse.last().copied().unwrap_or_else(Vector3::zeros);
    Ok((err, drift, last))
}

fn integrator_accuracy(i: &WidgetInputs) -> Result<WidgetView, String> {
    let dt = i.number("dt")? * 1e-3;
    let rate = i.number("rate")?;
    let duration = 2.0;
    let reference = reference_tumble(dt, rate, duration)?;
    let (err_euler, drift_euler, _) =
        integrator_error(Integrator::Euler, dt, rate, duration, &reference)?;
    let (err_rk4, drift_rk4, _) =
        integrator_error(Integrator::Rk4, dt, rate, duration, &reference)?;
    let t: Vec<f64> = (0..err_euler.len().max(err_rk4.len()))
        .map(|k| k as f64 * dt)
        .collect();
    let worst = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(*x));
    let dts_ms = [2.0, 5.0, 10.0, 20.0, 50.0];
    let mut sweep_euler = Vec::new();
    let mut sweep_rk4 = Vec::new();
    for d in dts_ms {
        let r = reference_tumble(d * 1e-3, rate, duration)?;
        let e = integrator_error(Integrator::Euler, d * 1e-3, rate, duration, &r)?;
        sweep_euler.push(worst(&e.0));
        let e = integrator_error(Integrator::Rk4, d * 1e-3, rate, duration, &r)?;
        sweep_rk4.push(worst(&e.0));
    }
    let items = vec![
        value(
            "largest attitude error, explicit Euler",
            worst(&err_euler),
            "deg",
        ),
        value("largest attitude error, RK4", worst(&err_rk4), "deg"),
        value(
            "kinetic-energy drift after 2 s, explicit Euler",
            drift_euler,
            "%",
        ),
        value("kinetic-energy drift after 2 s, RK4", drift_rk4, "%"),
        plot(
            format!(
                "attitude error against RK4 at dt/10, dt = {:.1} ms",
                dt * 1e3
            ),
            "time",
            "s",
            "deg",
            t,
            vec![series("explicit Euler", err_euler), series("RK4", err_rk4)],
        ),
        plot(
            "largest attitude error over 2 s against the step",
            "step dt",
            "ms",
            "deg",
            dts_ms.to_vec(),
            vec![
                series("explicit Euler", sweep_euler),
                series("RK4", sweep_rk4),
            ],
        ),
    ];
    Ok(WidgetView { items })
}

fn yawing_hover(i: &WidgetInputs) -> Result<WidgetView, String> {
    let p = default_params()?;
    let yaw_rate = i.number("yaw_rate")?.to_radians();
    let duration = i.number("duration")?;
    let mut s0 = hover_state(&p, Vector3::zeros());
    s0.body_rates = Vector3::new(0.0, 0.0, yaw_rate);
    let run = |kind: ModelKind| -> Result<Traces3, String> {
        let mut sim =
            Simulator::new(kind.build(p), Integrator::Rk4, 1e-3, &s0).map_err(|e| e.to_string())?;
        let (mut t, mut drift, mut height) = (vec![], vec![], vec![]);
        let stopped = run_sim(&mut sim, duration, 20, |s| {
            let st = s.state();
            t.push(s.time_s());
            drift.push(st.position.xy().norm());
            height.push(st.position.z);
        });
        Ok((t, drift, height, stopped))
    };
    let (t, drift, height, stop_a) = run(ModelKind::NewtonEuler)?;
    let (_, drift_p, height_p, stop_b) = run(ModelKind::NewtonEulerPrinted)?;
    let last = |v: &[f64]| v.last().copied().unwrap_or(0.0);
    let mut items = vec![
        value("horizontal drift, corrected eq. (24)", last(&drift), "m"),
        value("horizontal drift, eq. (24) as printed", last(&drift_p), "m"),
        value("height change, corrected", last(&height), "m"),
        value("height change, as printed", last(&height_p), "m"),
        check(
            "corrected: the yawing hover stays in place (drift < 1 mm)",
            last(&drift) < 1e-3,
            format!("drift {:.3e} m", last(&drift)),
        ),
        check(
            "printed: the yawing hover stays in place (drift < 1 mm)",
            last(&drift_p) < 1e-3,
            format!("drift {:.3e} m", last(&drift_p)),
        ),
        plot(
            "horizontal distance from the start of a level, yawing hover",
            "time",
            "s",
            "m",
            t,
            vec![
                series("corrected eq. (24)", drift),
                series("eq. (24) as printed", drift_p),
            ],
        ),
    ];
    for why in [
        stop_a.map(|w| format!("corrected: {w}")),
        stop_b.map(|w| format!("printed: {w}")),
    ]
    .into_iter()
    .flatten()
    {
        items.push(text(why));
    }
    Ok(WidgetView { items })
}

// ---------------------------------------------------------------------------
// Lesson 11: Throttle2AV.

const FIT_COMMANDS: [f64; 6] = [0.0, 20.0, 40.0, 60.0, 80.0, 100.0];

/// The thrust-stand CSV of the six points, as an instructor would write it.
fn points_csv(thrusts: &[f64; 6]) -> String {
    let mut csv = String::from("command_pct,thrust_n\n");
    for (u, t) in FIT_COMMANDS.iter().zip(thrusts) {
        csv.push_str(&format!("{u},{t}\n"));
    }
    csv
}

fn throttle_fit(i: &WidgetInputs) -> Result<WidgetView, String> {
    let degree: usize = i
        .choice("degree")?
        .parse()
        .map_err(|_| "degree must be a whole number".to_string())?;
    let thrusts = [
        i.number("t0")?,
        i.number("t20")?,
        i.number("t40")?,
        i.number("t60")?,
        i.number("t80")?,
        i.number("t100")?,
    ];
    let fit = ThrustCurve::fit_csv(&points_csv(&thrusts), degree).map_err(|e| e.to_string())?;
    let curve = fit.curve;
    let mut items: Vec<ViewItem> = curve
        .coefficients()
        .iter()
        .enumerate()
        .map(|(k, c)| value(format!("c{k} (coefficient of x^{k}, x = u / 100)"), *c, "N"))
        .collect();
    let p = default_params()?;
    let hover_thrust = p.mass_kg() * p.gravity_m_s2() / 4.0;
    items.extend([
        value(
            "R², share of the variation the fit explains",
            fit.r_squared,
            "1",
        ),
        value("RMS residual", fit.rms_residual_n, "N"),
        value("largest |residual|", fit.max_abs_residual_n, "N"),
        value(
            "command for the default vehicle's hover thrust m g / 4 per motor",
            curve.command_for_thrust(hover_thrust),
            "%",
        ),
    ]);
    let fine: Vec<f64> = (0..=20).map(|k| f64::from(k) * 5.0).collect();
    items.push(plot(
        format!("fitted thrust curve T(u), degree {degree}"),
        "command u",
        "%",
        "N",
        fine.clone(),
        vec![series(
            "T(u)",
            fine.iter().map(|u| curve.thrust_n(*u)).collect(),
        )],
    ));
    let fitted: Vec<f64> = FIT_COMMANDS.iter().map(|u| curve.thrust_n(*u)).collect();
    items.push(plot(
        "measured points against the fit",
        "command u",
        "%",
        "N",
        FIT_COMMANDS.to_vec(),
        vec![
            series("measured", thrusts.to_vec()),
            series("fit", fitted.clone()),
            series(
                "residual (measured − fit)",
                thrusts.iter().zip(&fitted).map(|(a, b)| a - b).collect(),
            ),
        ],
    ));
    Ok(WidgetView { items })
}

// ---------------------------------------------------------------------------
// Lesson 12: mixing.

fn mixer(i: &WidgetInputs) -> Result<WidgetView, String> {
    let layout = i.choice("layout")?;
    let p = layout_params(layout)?;
    let mix = Mixer::new(&p, ThrustCurve::example()).map_err(|e| e.to_string())?;
    let control = quadlab_core::flight::types::Control {
        thrust_n: i.number("thrust")?,
        torque_in_body_n_m: Vector3::new(
            i.number("tau_x")?,
            i.number("tau_y")?,
            i.number("tau_z")?,
        ),
    };
    let commands = mix.mix(&control);
    let wanted = mix.unconstrained_thrusts_n(&control);
    let a = p.mixer();
    let mut items = vec![ViewItem::Matrix {
        label: "allocation matrix: [T, τx, τy, τz] = A [ω₁², ω₂², ω₃², ω₄²] (row 1 in N s², \
                rows 2–4 in N m s²)"
            .into(),
        rows: 4,
        cols: 4,
        values: (0..4)
            .flat_map(|r| (0..4).map(move |c| a[(r, c)]))
            .collect(),
        flagged: vec![],
        unit: "N s² or N m s²",
    }];
    for (k, (u, t)) in commands.commands_pct.iter().zip(wanted).enumerate() {
        items.push(value(format!("motor {} command", k + 1), *u, "%"));
        items.push(value(
            format!("motor {} thrust asked before limits", k + 1),
            t,
            "N",
        ));
    }
    items.push(check(
        "every motor inside 0–100 % without cutting the request",
        !commands.saturated && commands.n_clamped == 0,
        format!(
            "{} command(s) clamped; saturation policy {}",
            commands.n_clamped,
            if commands.saturated {
                "cut the request"
            } else {
                "not needed"
            }
        ),
    ));
    items.push(ViewItem::Diagram {
        label: format!("layout `{layout}` from above (x forward, y left), with each command"),
        unit: "m",
        arrows: vec![],
        markers: p
            .layout()
            .motors
            .iter()
            .zip(commands.commands_pct)
            .enumerate()
            .map(|(k, (m, u))| Marker2d {
                label: format!("motor {}: {u:.1} %", k + 1),
                at: m.position_m,
                ccw: Some(m.spin == quadlab_core::model::params::Spin::Ccw),
            })
            .collect(),
    });
    Ok(WidgetView { items })
}

// ---------------------------------------------------------------------------
// Lessons 13–17: the flight stack.

/// The default vehicle hovering at 1 m with every axis auto-tuned; tuned
/// once and kept, since it does not depend on any widget input.
#[derive(Clone, Copy, Debug)]
struct Flight {
    params: VehicleParams,
    plant: Plant,
    x0: State,
    setup: TuneSetup,
    tuned: ControllerConfig,
}

fn flight() -> Result<Flight, String> {
    static FLIGHT: OnceLock<Result<Flight, String>> = OnceLock::new();
    FLIGHT
        .get_or_init(|| {
            let params = default_params()?;
            let plant = Plant::Free(ModelKind::NewtonEuler.build(params));
            let x0 = hover_state(&params, Vector3::new(0.0, 0.0, 1.0));
            let curve = ThrustCurve::example();
            let base = default_controller_config(&params, &curve);
            let xv = plant.vector_from_state(&x0).map_err(|e| e.to_string())?;
            let setup = TuneSetup::hover(&plant, &params, curve, &xv, 0.01, None, base)
                .map_err(|e| e.to_string())?;
            let mut reports = [None; 4];
            let tuned = tune_axes(
                &setup,
                &Axis::ALL.map(|a| (a, TuneSpec::default_for(a))),
                &mut reports,
            )
            .map_err(|e| e.to_string())?;
            Ok(Flight {
                params,
                plant,
                x0,
                setup,
                tuned,
            })
        })
        .clone()
}

fn hover_reference(f: &Flight) -> Reference {
    Reference::hold(Setpoint {
        euler_rad: Vector3::zeros(),
        altitude_m: f.x0.position.z,
        mode: FlightMode::Stabilize,
    })
}

/// Runs the closed loop for `duration_s`, calling `tick` at every control
/// tick (t = 0 included); returns why it stopped early, if it did.
fn fly(mut sim: ClosedLoop, duration_s: f64, mut tick: impl FnMut(&ClosedLoop)) -> Option<String> {
    let per_tick = u64::from(sim.config().control_period_steps);
    let n = (duration_s / sim.dt_s()).round() as u64;
    tick(&sim);
    for k in 1..=n {
        if let Err(e) = sim.step() {
            return Some(format!("the run stopped at t = {:.3} s: {e}", sim.time_s()));
        }
        if k % per_tick == 0 {
            tick(&sim);
        }
    }
    None
}

fn closed_loop(
    f: &Flight,
    controller: ControllerConfig,
    supervisor: SupervisorConfig,
    reference: Reference,
    config: ClosedLoopConfig,
) -> Result<ClosedLoop, String> {
    ClosedLoop::new(
        f.plant,
        f.params,
        ThrustCurve::example(),
        StabilizerConfig {
            control_period_s: 0.01,
            controller,
            supervisor,
        },
        Estimator::Ideal,
        reference,
        config,
        &f.x0,
    )
    .map_err(|e| e.to_string())
}

/// A roll step of `step_rad` at t = 0.5 s flown for 3 s with `controller`:
/// (t, roll [deg]) at each tick, the step metrics, and why it stopped early.
fn roll_step(
    f: &Flight,
    controller: ControllerConfig,
    step_rad: f64,
) -> Result<(Vec<f64>, Vec<f64>, StepMetrics, Stopped), String> {
    let mut reference = hover_reference(f);
    reference.add_step(ReferenceStep {
        t_s: 0.5,
        axis: Axis::Roll,
        value: step_rad,
    });
    let sim = closed_loop(
        f,
        controller,
        SupervisorConfig::default(),
        reference,
        ClosedLoopConfig::default(),
    )?;
    let mut metrics = StepMetricsBuilder::new(0.5, 0.0, step_rad);
    let (mut t, mut roll) = (vec![], vec![]);
    let stopped = fly(sim, 3.0, |s| {
        let phi = s.state().euler.x;
        metrics.push(s.time_s(), phi);
        t.push(s.time_s());
        roll.push(phi.to_degrees());
    });
    Ok((t, roll, metrics.finish(), stopped))
}

fn with_roll_gains(base: &ControllerConfig, kp: f64, ki: f64, kd: f64) -> ControllerConfig {
    let mut c = *base;
    c.angle[0] = PidGains {
        kp,
        ki,
        kd,
        ..PidGains::default()
    };
    c
}

fn metric_items(name: &str, m: &StepMetrics) -> Vec<ViewItem> {
    let mut items = vec![value(format!("{name}: overshoot"), m.overshoot_pct, "%")];
    match m.rise_time_s {
        Some(t) => items.push(value(format!("{name}: rise time 10 → 90 %"), t, "s")),
        None => items.push(text(format!("{name}: never reached 90 % of the step"))),
    }
    match m.settling_time_s {
        Some(t) => items.push(value(format!("{name}: 2 % settling time"), t, "s")),
        None => items.push(text(format!("{name}: not settled within 2 % after 2.5 s"))),
    }
    items
}

fn pid_step(i: &WidgetInputs) -> Result<WidgetView, String> {
    let f = flight()?;
    let step = i.number("step")?.to_radians();
    let mut spec = TuneSpec::default_for(Axis::Roll);
    spec.crossover_rad_s = i.number("crossover")?;
    let mut setup = f.setup;
    setup.base = f.tuned;
    let (report, tuned) = tune_axis(&setup, Axis::Roll, &spec).map_err(|e| e.to_string())?;
    let mine = with_roll_gains(&f.tuned, i.number("kp")?, i.number("ki")?, i.number("kd")?);
    let (t, roll_mine, m_mine, stop_mine) = roll_step(&f, mine, step)?;
    let (_, roll_tuned, m_tuned, stop_tuned) = roll_step(&f, tuned, step)?;
    let reference: Vec<f64> = t
        .iter()
        .map(|s| if *s >= 0.5 { step.to_degrees() } else { 0.0 })
        .collect();
    let g = report.gains;
    let mut items = vec![plot(
        "roll step: your gains against the auto-tuned ones",
        "time",
        "s",
        "deg",
        t,
        vec![
            series("your gains", roll_mine),
            series("auto-tuned", roll_tuned),
            series("reference", reference),
        ],
    )];
    items.extend(metric_items("your gains", &m_mine));
    items.extend(metric_items("auto-tuned", &m_tuned));
    items.extend([
        value("auto-tuned Kp", g.kp, "N m/rad"),
        value("auto-tuned Ki", g.ki, "N m/(rad s)"),
        value("auto-tuned Kd", g.kd, "N m s/rad"),
        value("achieved crossover", report.crossover_rad_s, "rad/s"),
        value("achieved phase margin", report.phase_margin_deg, "deg"),
    ]);
    if let Some(gm) = report.gain_margin_db {
        items.push(value("gain margin", gm, "dB"));
    }
    for why in [stop_mine, stop_tuned].into_iter().flatten() {
        items.push(text(why));
    }
    Ok(WidgetView { items })
}

/// Roll [deg] at each tick over 4 s of hover with a roll-torque disturbance
/// at t = 1 s (`duration_s` of 0: a step), for `controller`.
fn disturbed_hover(
    f: &Flight,
    controller: ControllerConfig,
    torque_n_m: f64,
    pulse_s: Option<f64>,
) -> Result<(Vec<f64>, Vec<f64>, Stopped), String> {
    let mut disturbances = Disturbances::none();
    disturbances.add(Disturbance {
        profile: match pulse_s {
            Some(duration_s) => Profile::Impulse {
                t_s: 1.0,
                duration_s,
            },
            None => Profile::Step { t_s: 1.0 },
        },
        force_in_world_n: Vector3::zeros(),
        torque_in_body_n_m: Vector3::new(torque_n_m, 0.0, 0.0),
    });
    let config = ClosedLoopConfig {
        disturbances,
        ..ClosedLoopConfig::default()
    };
    let sim = closed_loop(
        f,
        controller,
        SupervisorConfig::default(),
        hover_reference(f),
        config,
    )?;
    let (mut t, mut roll) = (vec![], vec![]);
    let stopped = fly(sim, 4.0, |s| {
        t.push(s.time_s());
        roll.push(s.state().euler.x.to_degrees());
    });
    Ok((t, roll, stopped))
}

fn disturbance_rejection(i: &WidgetInputs) -> Result<WidgetView, String> {
    let f = flight()?;
    let torque = i.number("torque")?;
    let pulse = match i.choice("kind")? {
        "impulse" => Some(0.1),
        _ => None,
    };
    let mut no_integral = f.tuned;
    no_integral.angle[0].ki = 0.0;
    let (t, with_i, stop_a) = disturbed_hover(&f, f.tuned, torque, pulse)?;
    let (_, without_i, stop_b) = disturbed_hover(&f, no_integral, torque, pulse)?;
    let peak = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let last = |v: &[f64]| v.last().copied().unwrap_or(0.0);
    let mut items = vec![
        plot(
            "roll under the disturbance torque (from t = 1 s)",
            "time",
            "s",
            "deg",
            t,
            vec![
                series("auto-tuned PID", with_i.clone()),
                series("same, Ki = 0", without_i.clone()),
            ],
        ),
        value("largest roll deviation, PID", peak(&with_i), "deg"),
        value("largest roll deviation, Ki = 0", peak(&without_i), "deg"),
        value("roll at t = 4 s, PID", last(&with_i), "deg"),
        value("roll at t = 4 s, Ki = 0", last(&without_i), "deg"),
        value(
            "roll-torque limit of the controller",
            f.tuned.max_torque_n_m[0],
            "N m",
        ),
    ];
    for why in [stop_a, stop_b].into_iter().flatten() {
        items.push(text(why));
    }
    Ok(WidgetView { items })
}

/// The single-axis rig of `examples/scenarios/square-wave-identification.toml`:
/// open loop, motors 3 and 1 swinging ± `amplitude_pct` around 50 % with a
/// 1 s period, a simulated IMU and the complementary filter.
fn rig_run(
    amplitude_pct: f64,
    rig: RigParams,
    imu: ImuConfig,
    alpha: f64,
) -> Result<ClosedLoop, String> {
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
    .map_err(|e| e.to_string())
}

fn rig_params(com_offset_m: f64, friction_n_m_s: f64) -> Result<RigParams, String> {
    let mut rig = RigParams::for_vehicle(&default_params()?);
    rig.com_offset_m = com_offset_m;
    rig.viscous_friction_n_m_s = friction_n_m_s;
    rig.validate().map_err(|e| e.to_string())?;
    Ok(rig)
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    if n == 0 { 0.0 } else { (s / n as f64).sqrt() }
}

fn complementary_filter(i: &WidgetInputs) -> Result<WidgetView, String> {
    let alpha = i.number("alpha")?;
    let bias = i.number("bias")?;
    let accel_noise = i.number("accel_noise")?;
    let defaults = ImuConfig::default();
    let imu = ImuConfig {
        accel_noise_m_s2: accel_noise,
        gyro_bias_rad_s: Vector3::new(bias, bias, bias),
        ..defaults
    };
    let rig = rig_params(0.1, 5e-3)?;
    let duration = 6.0;
    let estimate_of = |a: f64| -> Result<Trace3, String> {
        let sim = rig_run(5.0, rig, imu, a)?;
        let (mut t, mut truth, mut est) = (vec![], vec![], vec![]);
        if let Some(why) = fly(sim, duration, |s| {
            t.push(s.time_s());
            truth.push(s.state().euler.x.to_degrees());
            est.push(s.stabilizer().estimate().euler_rad.x.to_degrees());
        }) {
            return Err(why);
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
fn rig_record(
    amplitude_pct: f64,
    rig: RigParams,
    rate: bool,
    duration_s: f64,
) -> Result<Trace3, String> {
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
        return Err(why);
    }
    Ok((t, u, y))
}

/// What identification found: (model, NRMSE on the held-out last 30 %).
fn identify(u: &[f64], y: &[f64], order: usize) -> Result<(Identified, f64), String> {
    let n_fit = u.len() * 7 / 10;
    let dt = 0.01;
    let model = match order {
        1 => Identified::FirstOrder(
            identify_first_order(&u[..n_fit], &y[..n_fit], dt).map_err(|e| e.to_string())?,
        ),
        _ => Identified::SecondOrder(
            identify_second_order(&u[..n_fit], &y[..n_fit], dt).map_err(|e| e.to_string())?,
        ),
    };
    let nrmse = model.nrmse(u, y, n_fit..u.len());
    Ok((model, nrmse))
}

/// The rig's small-angle truth: (ωn [rad/s], ζ, gain [rad per % of u3 − u1]).
fn rig_truth(rig: &RigParams) -> Result<(f64, f64, f64), String> {
    let p = default_params()?;
    let k = rig.gravity_stiffness_n_m();
    let i = rig.inertia_kg_m2;
    let slope = ThrustCurve::example().slope_n_per_pct(50.0);
    Ok((
        (k / i).sqrt(),
        rig.viscous_friction_n_m_s / (2.0 * (k * i).sqrt()),
        p.arm_length_m() * slope / k,
    ))
}

fn square_wave_id(i: &WidgetInputs) -> Result<WidgetView, String> {
    let amplitude = i.number("amplitude")?;
    let rig = rig_params(i.number("com_offset")?, i.number("friction")?)?;
    let order: usize = i
        .choice("order")?
        .parse()
        .map_err(|_| "order must be 1 or 2".to_string())?;
    let (t, u, y) = rig_record(amplitude, rig, order == 1, 20.0)?;
    let (model, nrmse) = identify(&u, &y, order)?;
    let (wn, zeta, gain) = rig_truth(&rig)?;
    let mut items = Vec::new();
    match model {
        Identified::SecondOrder(m) => items.extend([
            value(
                "identified natural frequency ωn",
                m.natural_frequency_rad_s,
                "rad/s",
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

fn connection_check(i: &WidgetInputs) -> Result<WidgetView, String> {
    let f = flight()?;
    let loss = i.number("link_loss")?;
    let timeout = i.number("timeout")?;
    let supervisor = SupervisorConfig {
        heartbeat_timeout_s: timeout,
        ..SupervisorConfig::default()
    };
    let config = ClosedLoopConfig {
        link_loss_at_s: Some(loss),
        ..ClosedLoopConfig::default()
    };
    let sim = closed_loop(&f, f.tuned, supervisor, hover_reference(&f), config)?;
    let (mut t, mut command, mut allowed, mut altitude) = (vec![], vec![], vec![], vec![]);
    let mut cut_at = None;
    let stopped = fly(sim, loss + timeout + 1.5, |s| {
        let st = s.stabilizer();
        let armed = st.supervisor_state() == SupervisorState::Armed;
        if cut_at.is_none() && matches!(st.supervisor_state(), SupervisorState::Failsafe(_)) {
            cut_at = Some(s.time_s());
        }
        t.push(s.time_s());
        command.push(st.commands().commands_pct.iter().sum::<f64>() / 4.0);
        allowed.push(if armed { 100.0 } else { 0.0 });
        altitude.push(s.state().position.z);
    });
    let mut items = vec![];
    match cut_at {
        Some(at) => {
            items.push(value("motors cut at", at, "s"));
            items.push(value("after the heartbeats stopped", at - loss, "s"));
        }
        None => items.push(text("the supervisor never cut the motors in this run")),
    }
    items.extend([
        value(
            "altitude at the end (the model has no ground)",
            altitude.last().copied().unwrap_or(0.0),
            "m",
        ),
        plot(
            "motor commands and the supervisor",
            "time",
            "s",
            "%",
            t.clone(),
            vec![
                series("mean motor command", command),
                series("motors allowed (100 = yes)", allowed),
            ],
        ),
        plot("altitude", "time", "s", "m", t, vec![series("z", altitude)]),
        text(format!(
            "Heartbeats stop at {loss:.2} s; the supervisor, checked every 10 ms tick here, \
             trips when none has arrived for more than {timeout:.2} s and forces every \
             command to 0 until a disarm."
        )),
    ]);
    Ok(view_ending_with(items, stopped))
}

/// Builds the `CORE_FUNCTIONS` table from paths under `quadlab_core`, and
/// makes the compiler resolve each path, so that every listed name exists.
macro_rules! core_functions {
    ($( $first:ident $(:: $rest:ident)* ),* $(,)?) => {
        /// The core functions a lesson's `code` key may name, as paths under
        /// `quadlab_core` (e.g. `kinematics::rotation::world_from_body_eq1`). The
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
    kinematics::rotation::EulerTrig::new,
    kinematics::rotation::world_from_body_eq1,
    kinematics::rotation::world_from_body_eq1_printed,
    model::newton_euler::rotor_thrust_eq2,
    model::newton_euler::thrust_in_body_eq3,
    model::newton_euler::thrust_in_body_dh_text_printed,
    model::newton_euler::linear_drag_in_world_eq4,
    model::newton_euler::yaw_torque_eq5_printed,
    model::newton_euler::yaw_torque_eq6,
    model::newton_euler::pitch_torque_eq7,
    model::newton_euler::roll_torque_eq8_printed,
    model::newton_euler::torque_in_body_eq9_printed,
    model::newton_euler::torque_in_body,
    model::newton_euler::acceleration_in_world_eq10,
    model::newton_euler::body_rates_derivative_eq13,
    kinematics::euler_rates::body_rates_from_euler_rates_matrix_eq14_printed,
    kinematics::euler_rates::body_rates_from_euler_rates_matrix,
    kinematics::euler_rates::body_rates_from_euler_rates_eq14_printed,
    kinematics::euler_rates::body_rates_from_euler_rates,
    kinematics::euler_rates::euler_rates_eq24_printed,
    kinematics::euler_rates::euler_rates_from_body_rates,
    model::newton_euler::Wrench::from_rotor_speeds,
    model::newton_euler::Wrench::from_rotor_speeds_printed,
    model::newton_euler::NewtonEuler::new,
    model::params::VehicleParams::new,
    model::params::VehicleParams::thrust_coefficient,
    model::params::VehicleParams::linear_drag,
    model::params::VehicleParams::mixer,
    model::params::VehicleParams::rotor_speeds_for,
    model::params::VehicleParams::hover_rotor_speeds,
    model::params::VehicleParams::hover_rotor_speed_rad_s,
    model::params::VehicleSpec::with_default_values,
    model::params::MotorLayout::preset,
    kinematics::dh::DhTable::paper_table1,
    kinematics::dh::DhTable::forward_kinematics,
    kinematics::dh::link_transform,
    kinematics::dh::table1_rotation_eq15_printed,
    kinematics::dh::table1_rotation_eq15_as_products,
    kinematics::dh::table1_rotation_eq15,
    kinematics::dh::zyx_equivalent_of_table1,
    kinematics::dh::table1_joints_for_zyx,
    model::lagrange::mass_matrix_eq22_printed,
    model::lagrange::coriolis_matrix_eq23_printed,
    model::lagrange::mass_matrix,
    model::lagrange::mass_matrix_partials,
    model::lagrange::coriolis_matrix,
    model::lagrange::generalized_torque,
    model::lagrange::kinetic_energy,
    sim::Simulator::new,
    sim::Simulator::step,
    sim::hover_state,
    model::actuator::ThrustCurve::fit_csv,
    model::actuator::ThrustCurve::thrust_n,
    model::actuator::ThrustCurve::command_for_thrust,
    model::actuator::rotor_speed_for_thrust_eq2,
    model::actuator::Motors::set_commands,
    flight::mixer::Mixer::new,
    flight::mixer::Mixer::mix,
    flight::controller::pid::Pid::update,
    flight::controller::Controller::update,
    analysis::autotune::tune_axis,
    analysis::autotune::tune_axes,
    analysis::autotune::predicted_step,
    analysis::metrics::StepMetricsBuilder::push,
    sim::closed_loop::ClosedLoop::new,
    sim::closed_loop::ClosedLoop::step,
    sim::disturbance::Disturbances::add,
    sim::disturbance::Disturbances::at,
    flight::estimator::complementary::ComplementaryFilter::update,
    flight::estimator::complementary::ComplementaryFilter::tilt_from_accel,
    flight::estimator::complementary::time_constant_from_alpha,
    flight::estimator::complementary::alpha_from_time_constant,
    sim::sensors::imu::Imu::sample,
    flight::commander::SquareWave::sign,
    analysis::sysid::identify_first_order,
    analysis::sysid::identify_second_order,
    analysis::sysid::Identified::nrmse,
    model::rig::RigParams::gravity_stiffness_n_m,
    flight::supervisor::Supervisor::update,
    flight::stabilizer::Stabilizer::step,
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
const JOINTS: &[Quantity] = &[q("q1", "deg"), q("q2", "deg"), q("q3", "deg")];
const OMEGAS: &[Quantity] = &[
    q("omega1", "rad/s"),
    q("omega2", "rad/s"),
    q("omega3", "rad/s"),
    q("omega4", "rad/s"),
];
const LAYOUT_OMEGAS: &[Quantity] = &[
    q("layout", "1"),
    q("omega1", "rad/s"),
    q("omega2", "rad/s"),
    q("omega3", "rad/s"),
    q("omega4", "rad/s"),
];
const TORQUE_OUT: &[Quantity] = &[q("tau_x", "N m"), q("tau_y", "N m"), q("tau_z", "N m")];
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
const MASS_OUT: &[Quantity] = &[
    q("m11", "kg m²"),
    q("m12", "kg m²"),
    q("m13", "kg m²"),
    q("m21", "kg m²"),
    q("m22", "kg m²"),
    q("m23", "kg m²"),
    q("m31", "kg m²"),
    q("m32", "kg m²"),
    q("m33", "kg m²"),
    q("det", "kg³ m⁶"),
    q("asymmetry", "kg m²"),
    q("min_eigenvalue", "kg m²"),
];
const BODY_RATES_IN: &[Quantity] = &[
    q("phi", "deg"),
    q("theta", "deg"),
    q("psi", "deg"),
    q("p", "rad/s"),
    q("q", "rad/s"),
    q("r", "rad/s"),
];
const EULER_RATES_OUT: &[Quantity] = &[
    q("phi_dot", "rad/s"),
    q("theta_dot", "rad/s"),
    q("psi_dot", "rad/s"),
];
const THRUST_POINTS_IN: &[Quantity] = &[
    q("degree", "1"),
    q("t0", "N"),
    q("t20", "N"),
    q("t40", "N"),
    q("t60", "N"),
    q("t80", "N"),
    q("t100", "N"),
];

fn layout_from_code(code: f64) -> Result<VehicleParams, String> {
    let name = match code {
        1.0 => "paper-eq9",
        2.0 => "plus",
        3.0 => "x",
        _ => {
            return Err(format!(
                "layout must be 1 (paper-eq9), 2 (plus) or 3 (x), got {code}"
            ));
        }
    };
    layout_params(name)
}

fn speeds4(x: &[f64]) -> Result<[f64; 4], String> {
    match x {
        [a, b, c, d] => Ok([*a, *b, *c, *d]),
        _ => Err(arity(4, x.len())),
    }
}

fn mass_outputs(m: &Matrix3<f64>) -> Vec<f64> {
    let mut out = row_major(m);
    out.push(m.determinant());
    out.push((m - m.transpose()).amax());
    out.push(min_eigenvalue_of_symmetric_part(m));
    out
}

/// The supervisor alone, updated every 10 ms with heartbeats until
/// `link_loss_s`: the time [s] it forces the motors to 0.
fn supervisor_cut_time(link_loss_s: f64, timeout_s: f64) -> Result<f64, String> {
    if !(timeout_s.is_finite() && timeout_s > 0.0 && link_loss_s.is_finite() && link_loss_s >= 0.0)
    {
        return Err("link_loss must be ≥ 0 s and heartbeat_timeout > 0 s".into());
    }
    let mut s = Supervisor::new(SupervisorConfig {
        heartbeat_timeout_s: timeout_s,
        ..SupervisorConfig::default()
    });
    let horizon = link_loss_s + timeout_s + 1.0;
    let n = (horizon / 0.01).ceil() as u64;
    for k in 0..=n {
        let t = k as f64 * 0.01;
        let events = LinkEvents {
            heartbeat: t < link_loss_s,
            arm: k == 0,
            disarm: false,
        };
        s.update(t, &events, true);
        if matches!(s.state(), SupervisorState::Failsafe(_)) {
            return Ok(t);
        }
    }
    Err("the supervisor never tripped".into())
}

/// Every exercise function.
pub const EXERCISE_FUNCTIONS: &[ExerciseFn] = &[
    ExerciseFn {
        name: "kinematics::rotation::world_from_body_eq1",
        doc: "entries of the corrected eq. (1), its determinant, and max |RᵀR − I|",
        inputs: ANGLES,
        outputs: MATRIX_OUT,
        eval: |x| Ok(matrix_outputs(&rotation::world_from_body_eq1(&trig(x)?))),
    },
    ExerciseFn {
        name: "kinematics::rotation::world_from_body_eq1_printed",
        doc: "entries of eq. (1) as printed, its determinant, and max |RᵀR − I|",
        inputs: ANGLES,
        outputs: MATRIX_OUT,
        eval: |x| {
            Ok(matrix_outputs(&rotation::world_from_body_eq1_printed(
                &trig(x)?,
            )))
        },
    },
    ExerciseFn {
        name: "model::newton_euler::rotor_thrust_eq2",
        doc: "thrust of one rotor, T = k ω²",
        inputs: &[q("k", "N s²"), q("omega", "rad/s")],
        outputs: &[q("thrust", "N")],
        eval: |x| match x {
            [k, omega] => Ok(vec![newton_euler::rotor_thrust_eq2(*k, *omega)]),
            _ => Err(arity(2, x.len())),
        },
    },
    ExerciseFn {
        name: "model::newton_euler::thrust_in_body_eq3",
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
        name: "model::newton_euler::linear_drag_in_world_eq4",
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
        name: "model::params::VehicleParams::hover_rotor_speed_rad_s",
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
    ExerciseFn {
        name: "model::newton_euler::torque_in_body",
        doc: "body torque Σ rᵢ × Fᵢ + reaction torques of the default vehicle with layout \
              1 (paper-eq9), 2 (plus) or 3 (x)",
        inputs: LAYOUT_OMEGAS,
        outputs: TORQUE_OUT,
        eval: |x| match x {
            [layout, rest @ ..] => {
                let p = layout_from_code(*layout)?;
                let tau = newton_euler::torque_in_body(&p, &speeds4(rest)?);
                Ok(vec![tau.x, tau.y, tau.z])
            }
            _ => Err(arity(5, x.len())),
        },
    },
    ExerciseFn {
        name: "model::newton_euler::torque_in_body_eq9_printed",
        doc: "body torque of eq. (9) as printed, with the default L, k and b",
        inputs: OMEGAS,
        outputs: TORQUE_OUT,
        eval: |x| {
            let p = default_params()?;
            let tau = newton_euler::torque_in_body_eq9_printed(
                p.arm_length_m(),
                p.thrust_coefficient(),
                p.torque_coefficient(),
                &speeds4(x)?,
            );
            Ok(vec![tau.x, tau.y, tau.z])
        },
    },
    ExerciseFn {
        name: "model::newton_euler::acceleration_in_world_eq10",
        doc: "acceleration of eq. (10) at rest (no drag) for a total thrust along body +z",
        inputs: &[
            q("mass", "kg"),
            q("gravity", "m/s²"),
            q("phi", "deg"),
            q("theta", "deg"),
            q("psi", "deg"),
            q("thrust", "N"),
        ],
        outputs: &[q("ax", "m/s²"), q("ay", "m/s²"), q("az", "m/s²")],
        eval: |x| match x {
            [mass, gravity, angles @ .., thrust] if angles.len() == 3 => {
                if mass.is_nan() || *mass <= 0.0 {
                    return Err("mass must be > 0".into());
                }
                let r = rotation::world_from_body_eq1(&trig(angles)?);
                let a = newton_euler::acceleration_in_world_eq10(
                    *mass,
                    *gravity,
                    &r,
                    &Vector3::new(0.0, 0.0, *thrust),
                    &Vector3::zeros(),
                );
                Ok(vec![a.x, a.y, a.z])
            }
            _ => Err(arity(6, x.len())),
        },
    },
    ExerciseFn {
        name: "model::newton_euler::body_rates_derivative_eq13",
        doc: "ω̇ = I⁻¹(τ − ω × Iω), eq. (13)",
        inputs: &[
            q("ixx", "kg m²"),
            q("iyy", "kg m²"),
            q("izz", "kg m²"),
            q("p", "rad/s"),
            q("q", "rad/s"),
            q("r", "rad/s"),
            q("tau_x", "N m"),
            q("tau_y", "N m"),
            q("tau_z", "N m"),
        ],
        outputs: &[
            q("p_dot", "rad/s²"),
            q("q_dot", "rad/s²"),
            q("r_dot", "rad/s²"),
        ],
        eval: |x| match x {
            [ixx, iyy, izz, p, qq, r, tx, ty, tz] => {
                if !(*ixx > 0.0 && *iyy > 0.0 && *izz > 0.0) {
                    return Err("inertias must be > 0".into());
                }
                let d = newton_euler::body_rates_derivative_eq13(
                    &Vector3::new(*ixx, *iyy, *izz),
                    &Vector3::new(*p, *qq, *r),
                    &Vector3::new(*tx, *ty, *tz),
                );
                Ok(vec![d.x, d.y, d.z])
            }
            _ => Err(arity(9, x.len())),
        },
    },
    ExerciseFn {
        name: "kinematics::euler_rates::euler_rates_from_body_rates",
        doc: "Euler-angle rates η̇ = W⁻¹ ω, eq. (24) corrected",
        inputs: BODY_RATES_IN,
        outputs: EULER_RATES_OUT,
        eval: |x| match x {
            [angles @ .., p, qq, r] if angles.len() == 3 => {
                let d = euler_rates::euler_rates_from_body_rates(
                    &trig(angles)?,
                    &Vector3::new(*p, *qq, *r),
                )
                .map_err(|e| e.to_string())?;
                Ok(vec![d.x, d.y, d.z])
            }
            _ => Err(arity(6, x.len())),
        },
    },
    ExerciseFn {
        name: "kinematics::euler_rates::euler_rates_eq24_printed",
        doc: "Euler-angle rates as eq. (24) prints them, η̇ = W ω",
        inputs: BODY_RATES_IN,
        outputs: EULER_RATES_OUT,
        eval: |x| match x {
            [angles @ .., p, qq, r] if angles.len() == 3 => {
                let d = euler_rates::euler_rates_eq24_printed(
                    &trig(angles)?,
                    &Vector3::new(*p, *qq, *r),
                );
                Ok(vec![d.x, d.y, d.z])
            }
            _ => Err(arity(6, x.len())),
        },
    },
    ExerciseFn {
        name: "kinematics::dh::table1_rotation_eq15",
        doc: "entries of the rotation Table 1 computes, Rz(q1) Ry(q2) Rz(q3) (eq. 15 corrected)",
        inputs: JOINTS,
        outputs: MATRIX_OUT,
        eval: |x| Ok(matrix_outputs(&dh::table1_rotation_eq15(&joints(x)?))),
    },
    ExerciseFn {
        name: "kinematics::dh::table1_rotation_eq15_printed",
        doc: "entries of eq. (15) as printed (sums where products belong)",
        inputs: JOINTS,
        outputs: MATRIX_OUT,
        eval: |x| {
            Ok(matrix_outputs(&dh::table1_rotation_eq15_printed(&joints(
                x,
            )?)))
        },
    },
    ExerciseFn {
        name: "kinematics::dh::zyx_equivalent_of_table1",
        doc: "the ZYX angles with R_chain = R_zyx(φ, θ, ψ) · Ry(−90°)",
        inputs: JOINTS,
        outputs: &[q("phi", "deg"), q("theta", "deg"), q("psi", "deg")],
        eval: |x| {
            let e = dh::zyx_equivalent_of_table1(&joints(x)?);
            Ok(vec![e.x.to_degrees(), e.y.to_degrees(), e.z.to_degrees()])
        },
    },
    ExerciseFn {
        name: "model::lagrange::kinetic_energy",
        doc: "rotational kinetic energy ½ η̇ᵀ M η̇ with the derived M = Wᵀ I W",
        inputs: &[
            q("ixx", "kg m²"),
            q("iyy", "kg m²"),
            q("izz", "kg m²"),
            q("phi", "deg"),
            q("theta", "deg"),
            q("psi", "deg"),
            q("phi_dot", "rad/s"),
            q("theta_dot", "rad/s"),
            q("psi_dot", "rad/s"),
        ],
        outputs: &[q("energy", "J")],
        eval: |x| match x {
            [ixx, iyy, izz, phi, theta, psi, a, b, c] => {
                let eta = Vector3::new(*phi, *theta, *psi).map(f64::to_radians);
                let m = lagrange::mass_matrix(&Vector3::new(*ixx, *iyy, *izz), &eta);
                Ok(vec![lagrange::kinetic_energy(
                    &m,
                    &Vector3::new(*a, *b, *c),
                )])
            }
            _ => Err(arity(9, x.len())),
        },
    },
    ExerciseFn {
        name: "model::lagrange::mass_matrix",
        doc: "entries of the derived M(η) = Wᵀ I W, its determinant, max |M − Mᵀ| and the \
              smallest eigenvalue of its symmetric part",
        inputs: &[
            q("ixx", "kg m²"),
            q("iyy", "kg m²"),
            q("izz", "kg m²"),
            q("phi", "deg"),
            q("theta", "deg"),
            q("psi", "deg"),
        ],
        outputs: MASS_OUT,
        eval: |x| match x {
            [ixx, iyy, izz, phi, theta, psi] => {
                let eta = Vector3::new(*phi, *theta, *psi).map(f64::to_radians);
                Ok(mass_outputs(&lagrange::mass_matrix(
                    &Vector3::new(*ixx, *iyy, *izz),
                    &eta,
                )))
            }
            _ => Err(arity(6, x.len())),
        },
    },
    ExerciseFn {
        name: "model::lagrange::mass_matrix_eq22_printed",
        doc: "the same for M of eq. (22) as printed, point motors of mass motor_mass at arm_length",
        inputs: &[
            q("motor_mass", "kg"),
            q("arm_length", "m"),
            q("phi", "deg"),
            q("theta", "deg"),
            q("psi", "deg"),
        ],
        outputs: MASS_OUT,
        eval: |x| match x {
            [mm, l, phi, theta, psi] => {
                let eta = Vector3::new(*phi, *theta, *psi).map(f64::to_radians);
                Ok(mass_outputs(&lagrange::mass_matrix_eq22_printed(
                    *mm, *l, &eta,
                )))
            }
            _ => Err(arity(5, x.len())),
        },
    },
    ExerciseFn {
        name: "sim::Simulator::step",
        doc: "a torque-free tumble of the default vehicle (ω along (0.3, −0.2, 1) of size rate) \
              with integrator 1 (explicit Euler) or 4 (RK4) at step dt for duration: the final \
              angles, the largest attitude error against RK4 at dt/10, the energy drift",
        inputs: &[
            q("integrator", "1"),
            q("dt", "s"),
            q("duration", "s"),
            q("rate", "rad/s"),
        ],
        outputs: &[
            q("phi", "deg"),
            q("theta", "deg"),
            q("psi", "deg"),
            q("attitude_error", "deg"),
            q("energy_drift", "%"),
        ],
        eval: |x| match x {
            [integrator, dt, duration, rate] => {
                let integrator = match *integrator {
                    1.0 => Integrator::Euler,
                    4.0 => Integrator::Rk4,
                    _ => return Err("integrator must be 1 (explicit Euler) or 4 (RK4)".into()),
                };
                if !(*dt >= 1e-4 && *dt <= 0.1 && *duration > 0.0 && *duration <= 10.0) {
                    return Err("dt must be in 1e-4..=0.1 s and duration in (0, 10] s".into());
                }
                let reference = reference_tumble(*dt, *rate, *duration)?;
                let (err, drift, last) =
                    integrator_error(integrator, *dt, *rate, *duration, &reference)?;
                let worst = err.iter().fold(0.0_f64, |m, e| m.max(*e));
                let d = rad_vec_to_deg(&last);
                Ok(vec![d.x, d.y, d.z, worst, drift])
            }
            _ => Err(arity(4, x.len())),
        },
    },
    ExerciseFn {
        name: "model::actuator::ThrustCurve::fit_csv",
        doc: "least-squares Throttle2AV fit of the six points (0, 20, …, 100 %) with this degree: \
              coefficients c0…c4 of x = u/100 (0 above the degree), R², RMS and largest residual",
        inputs: THRUST_POINTS_IN,
        outputs: &[
            q("c0", "N"),
            q("c1", "N"),
            q("c2", "N"),
            q("c3", "N"),
            q("c4", "N"),
            q("r_squared", "1"),
            q("rms_residual", "N"),
            q("max_residual", "N"),
        ],
        eval: |x| match x {
            [degree, t0, t20, t40, t60, t80, t100] => {
                if degree.fract() != 0.0 || !(1.0..=4.0).contains(degree) {
                    return Err("degree must be 1, 2, 3 or 4".into());
                }
                let csv = points_csv(&[*t0, *t20, *t40, *t60, *t80, *t100]);
                let fit =
                    ThrustCurve::fit_csv(&csv, *degree as usize).map_err(|e| e.to_string())?;
                let mut out = [0.0; 5];
                for (o, c) in out.iter_mut().zip(fit.curve.coefficients()) {
                    *o = *c;
                }
                let mut v = out.to_vec();
                v.extend([fit.r_squared, fit.rms_residual_n, fit.max_abs_residual_n]);
                Ok(v)
            }
            _ => Err(arity(7, x.len())),
        },
    },
    ExerciseFn {
        name: "model::actuator::ThrustCurve::command_for_thrust",
        doc: "the command that gives this thrust on the shipped example curve",
        inputs: &[q("thrust", "N")],
        outputs: &[q("command", "%")],
        eval: |x| match x {
            [t] => Ok(vec![ThrustCurve::example().command_for_thrust(*t)]),
            _ => Err(arity(1, x.len())),
        },
    },
    ExerciseFn {
        name: "flight::mixer::Mixer::mix",
        doc: "motor commands for a thrust and torque request, default vehicle with layout \
              1 (paper-eq9), 2 (plus) or 3 (x) and the example thrust curve",
        inputs: &[
            q("layout", "1"),
            q("thrust", "N"),
            q("tau_x", "N m"),
            q("tau_y", "N m"),
            q("tau_z", "N m"),
        ],
        outputs: &[
            q("u1", "%"),
            q("u2", "%"),
            q("u3", "%"),
            q("u4", "%"),
            q("n_clamped", "1"),
        ],
        eval: |x| match x {
            [layout, thrust, tx, ty, tz] => {
                let p = layout_from_code(*layout)?;
                let mix = Mixer::new(&p, ThrustCurve::example()).map_err(|e| e.to_string())?;
                let c = mix.mix(&quadlab_core::flight::types::Control {
                    thrust_n: *thrust,
                    torque_in_body_n_m: Vector3::new(*tx, *ty, *tz),
                });
                let mut v = c.commands_pct.to_vec();
                v.push(f64::from(c.n_clamped));
                Ok(v)
            }
            _ => Err(arity(5, x.len())),
        },
    },
    ExerciseFn {
        name: "analysis::autotune::tune_axis",
        doc: "auto-tune of the default vehicle's roll PID for a crossover and phase margin: \
              gains, achieved margins and the predicted overshoot",
        inputs: &[q("crossover", "rad/s"), q("phase_margin", "deg")],
        outputs: &[
            q("kp", "N m/rad"),
            q("ki", "N m/(rad s)"),
            q("kd", "N m s/rad"),
            q("achieved_crossover", "rad/s"),
            q("achieved_phase_margin", "deg"),
            q("overshoot", "%"),
        ],
        eval: |x| match x {
            [wc, pm] => {
                let f = flight()?;
                let mut spec = TuneSpec::default_for(Axis::Roll);
                spec.crossover_rad_s = *wc;
                spec.phase_margin_deg = *pm;
                let mut setup = f.setup;
                setup.base = f.tuned;
                let (t, _) = tune_axis(&setup, Axis::Roll, &spec).map_err(|e| e.to_string())?;
                Ok(vec![
                    t.gains.kp,
                    t.gains.ki,
                    t.gains.kd,
                    t.crossover_rad_s,
                    t.phase_margin_deg,
                    t.predicted.overshoot_pct,
                ])
            }
            _ => Err(arity(2, x.len())),
        },
    },
    ExerciseFn {
        name: "sim::closed_loop::ClosedLoop::step",
        doc: "a roll step at t = 0.5 s of the hovering default vehicle flown for 3 s with these \
              roll gains (other axes auto-tuned): overshoot, rise and settling time, final roll",
        inputs: &[
            q("kp", "N m/rad"),
            q("ki", "N m/(rad s)"),
            q("kd", "N m s/rad"),
            q("step", "deg"),
        ],
        outputs: &[
            q("overshoot", "%"),
            q("rise_time", "s"),
            q("settling_time", "s"),
            q("final_roll", "deg"),
        ],
        eval: |x| match x {
            [kp, ki, kd, step] => {
                let f = flight()?;
                let c = with_roll_gains(&f.tuned, *kp, *ki, *kd);
                let (_, roll, m, stopped) = roll_step(&f, c, step.to_radians())?;
                if let Some(why) = stopped {
                    return Err(why);
                }
                Ok(vec![
                    m.overshoot_pct,
                    m.rise_time_s.unwrap_or(f64::NAN),
                    m.settling_time_s.unwrap_or(f64::NAN),
                    roll.last().copied().unwrap_or(f64::NAN),
                ])
            }
            _ => Err(arity(4, x.len())),
        },
    },
    ExerciseFn {
        name: "sim::disturbance::Disturbances::add",
        doc: "a roll-torque disturbance from t = 1 s (pulse of this length, or a step if 0) on \
              the hovering auto-tuned vehicle, with the roll Ki scaled by ki_scale: largest and \
              final roll over 4 s",
        inputs: &[q("torque", "N m"), q("pulse", "s"), q("ki_scale", "1")],
        outputs: &[q("peak_roll", "deg"), q("final_roll", "deg")],
        eval: |x| match x {
            [torque, pulse, ki_scale] => {
                if !(*pulse >= 0.0 && *ki_scale >= 0.0) {
                    return Err("pulse and ki_scale must be ≥ 0".into());
                }
                let f = flight()?;
                let mut c = f.tuned;
                c.angle[0].ki *= *ki_scale;
                let p = if *pulse > 0.0 { Some(*pulse) } else { None };
                let (_, roll, stopped) = disturbed_hover(&f, c, *torque, p)?;
                if let Some(why) = stopped {
                    return Err(why);
                }
                let peak = roll.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                Ok(vec![peak, roll.last().copied().unwrap_or(f64::NAN)])
            }
            _ => Err(arity(3, x.len())),
        },
    },
    ExerciseFn {
        name: "flight::estimator::complementary::time_constant_from_alpha",
        doc: "the complementary filter's time constant τ = α Δt / (1 − α)",
        inputs: &[q("alpha", "1"), q("dt", "s")],
        outputs: &[q("tau", "s")],
        eval: |x| match x {
            [alpha, dt] if (0.0..1.0).contains(alpha) && *dt > 0.0 => {
                Ok(vec![complementary::time_constant_from_alpha(*alpha, *dt)])
            }
            [_, _] => Err("alpha must be in [0, 1) and dt > 0".into()),
            _ => Err(arity(2, x.len())),
        },
    },
    ExerciseFn {
        name: "flight::estimator::complementary::alpha_from_time_constant",
        doc: "the blend factor α = τ / (τ + Δt) for a time constant",
        inputs: &[q("tau", "s"), q("dt", "s")],
        outputs: &[q("alpha", "1")],
        eval: |x| match x {
            [tau, dt] if *tau >= 0.0 && *dt > 0.0 => {
                Ok(vec![complementary::alpha_from_time_constant(*tau, *dt)])
            }
            [_, _] => Err("tau must be ≥ 0 and dt > 0".into()),
            _ => Err(arity(2, x.len())),
        },
    },
    ExerciseFn {
        name: "analysis::sysid::identify_second_order",
        doc: "20 s of the rig's square-wave run (amplitude on motors 3 and 1, centre of mass \
              com_offset below the pivot, viscous friction), identified as a second-order \
              model of the estimated roll on the first 70 %",
        inputs: &[
            q("amplitude", "%"),
            q("com_offset", "m"),
            q("friction", "N m s"),
        ],
        outputs: &[
            q("natural_frequency", "rad/s"),
            q("damping_ratio", "1"),
            q("gain", "rad/%"),
            q("nrmse", "1"),
        ],
        eval: |x| match x {
            [amplitude, d, c] => {
                if !(*amplitude > 0.0 && *amplitude <= 10.0) {
                    return Err("amplitude must be in (0, 10] %".into());
                }
                let rig = rig_params(*d, *c)?;
                let (_, u, y) = rig_record(*amplitude, rig, false, 20.0)?;
                match identify(&u, &y, 2)? {
                    (Identified::SecondOrder(m), nrmse) => Ok(vec![
                        m.natural_frequency_rad_s,
                        m.damping_ratio,
                        m.gain,
                        nrmse,
                    ]),
                    _ => Err("not a second-order model".into()),
                }
            }
            _ => Err(arity(3, x.len())),
        },
    },
    ExerciseFn {
        name: "model::rig::RigParams::gravity_stiffness_n_m",
        doc: "the rig's gravity stiffness m g d",
        inputs: &[q("mass", "kg"), q("gravity", "m/s²"), q("com_offset", "m")],
        outputs: &[q("stiffness", "N m/rad")],
        eval: |x| match x {
            [mass, gravity, d] => {
                let mut rig = RigParams::for_vehicle(&default_params()?);
                rig.mass_kg = *mass;
                rig.gravity_m_s2 = *gravity;
                rig.com_offset_m = *d;
                rig.validate().map_err(|e| e.to_string())?;
                Ok(vec![rig.gravity_stiffness_n_m()])
            }
            _ => Err(arity(3, x.len())),
        },
    },
    ExerciseFn {
        name: "flight::supervisor::Supervisor::update",
        doc: "the supervisor updated every 10 ms, armed at t = 0, heartbeats until link_loss: \
              the time it cuts the motors",
        inputs: &[q("link_loss", "s"), q("heartbeat_timeout", "s")],
        outputs: &[q("motors_cut_at", "s")],
        eval: |x| match x {
            [loss, timeout] => Ok(vec![supervisor_cut_time(*loss, *timeout)?]),
            _ => Err(arity(2, x.len())),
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

fn joints(x: &[f64]) -> Result<Vector3<f64>, String> {
    match x {
        [a, b, c] => Ok(Vector3::new(*a, *b, *c).map(f64::to_radians)),
        _ => Err(arity(3, x.len())),
    }
}

fn matrix_outputs(r: &Matrix3<f64>) -> Vec<f64> {
    let mut out = row_major(r);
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
        let mut names: Vec<&str> = EXERCISE_FUNCTIONS.iter().map(|f| f.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(
            names.len(),
            EXERCISE_FUNCTIONS.len(),
            "duplicate exercise names"
        );
    }

    #[test]
    fn core_function_paths_are_written_without_spaces() {
        assert!(CORE_FUNCTIONS.contains(&"kinematics::rotation::world_from_body_eq1"));
        assert!(CORE_FUNCTIONS.iter().all(|p| !p.contains(' ')));
    }

    #[test]
    fn printed_eq1_at_zero_angles_is_a_reflection() {
        let f = exercise_fn("kinematics::rotation::world_from_body_eq1_printed").unwrap();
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
        let f = exercise_fn("model::params::VehicleParams::hover_rotor_speed_rad_s").unwrap();
        let out = (f.eval)(&[0.468, 9.81, 2.98e-6]).unwrap();
        // √(0.468 · 9.81 / (4 · 2.98e-6)) = 620.62…; 0.01 rad/s is rounding.
        assert!((out[0] - 620.6).abs() < 0.05, "{}", out[0]);
        assert!((f.eval)(&[-1.0, 9.81, 2.98e-6]).is_err());
    }

    /// Every number a view holds.
    fn numbers(view: &WidgetView) -> Vec<f64> {
        let mut out = Vec::new();
        for item in &view.items {
            match item {
                ViewItem::Value { value, .. } => out.push(*value),
                ViewItem::Matrix {
                    rows,
                    cols,
                    values,
                    flagged,
                    ..
                } => {
                    assert_eq!(values.len(), rows * cols);
                    assert!(flagged.is_empty() || flagged.len() == values.len());
                    out.extend(values);
                }
                ViewItem::Plot { x, series, .. } => {
                    assert!(!x.is_empty(), "an empty plot");
                    for s in series {
                        assert_eq!(s.y.len(), x.len(), "series {}", s.label);
                        out.extend(&s.y);
                    }
                    out.extend(x);
                }
                ViewItem::Diagram {
                    arrows, markers, ..
                } => {
                    for a in arrows {
                        out.extend(a.from.iter().chain(&a.to));
                    }
                    for m in markers {
                        out.extend(&m.at);
                    }
                }
                ViewItem::Scene3d {
                    euler_rad, frames, ..
                } => {
                    out.extend(euler_rad);
                    for f in frames {
                        out.extend(f.rotation.iter().chain(&f.origin_m));
                    }
                }
                ViewItem::Check { .. } | ViewItem::Text(_) => {}
            }
        }
        out
    }

    #[test]
    fn every_widget_computes_a_finite_view_from_its_defaults() {
        for w in WIDGETS {
            let view = w
                .compute_defaults()
                .unwrap_or_else(|e| panic!("{}: {e}", w.name));
            assert!(!view.items.is_empty(), "{}: empty view", w.name);
            let n = numbers(&view);
            assert!(!n.is_empty(), "{}: no numbers", w.name);
            assert!(
                n.iter().all(|v| v.is_finite()),
                "{}: non-finite number",
                w.name
            );
            assert!(
                view.items
                    .iter()
                    .all(|i| !matches!(i, ViewItem::Text(t) if t.contains("stopped"))),
                "{}: the default run stopped early",
                w.name
            );
        }
    }

    #[test]
    fn defaults_are_in_range_and_choices_default_to_the_first() {
        for w in WIDGETS {
            for p in w.params {
                match (&p.kind, &p.default) {
                    (ParamKind::Number { min, max, .. }, ParamValue::Number(v)) => {
                        assert!((min..=max).contains(&v), "{}.{}", w.name, p.name);
                    }
                    (ParamKind::Choice(c), ParamValue::Choice(v)) => {
                        assert_eq!(c.first(), Some(v), "{}.{}", w.name, p.name);
                    }
                    _ => panic!("{}.{}: default of the wrong kind", w.name, p.name),
                }
            }
        }
    }

    #[test]
    fn moving_any_number_or_choice_changes_the_view() {
        for w in WIDGETS {
            let base = w.compute_defaults().unwrap();
            for p in w.params {
                let moved = match (&p.kind, &p.default) {
                    (ParamKind::Number { min, max, .. }, ParamValue::Number(v)) => {
                        let span = max - min;
                        let down = v - 0.02 * span;
                        let x = if down >= *min { down } else { v + 0.02 * span };
                        vec![format!("{x}")]
                    }
                    (ParamKind::Choice(c), _) => c.iter().skip(1).map(|s| s.to_string()).collect(),
                    _ => unreachable!(),
                };
                for text in moved {
                    let inputs = w.inputs(&[(p.name, &text)]).unwrap();
                    let view = (w.compute)(&inputs)
                        .unwrap_or_else(|e| panic!("{}.{} = {text}: {e}", w.name, p.name));
                    assert!(
                        numbers(&view).iter().all(|v| v.is_finite()),
                        "{}.{} = {text}: non-finite",
                        w.name,
                        p.name
                    );
                    assert_ne!(view, base, "{}.{} = {text} changed nothing", w.name, p.name);
                }
            }
        }
    }

    #[test]
    fn inputs_parse_fill_defaults_and_reject_bad_values() {
        let w = widget("rotation-matrix").unwrap();
        let i = w.inputs(&[("theta", "20"), ("show", "\"both\"")]).unwrap();
        assert_eq!(i.number("theta"), Ok(20.0));
        assert_eq!(i.number("phi"), Ok(0.0));
        assert_eq!(i.choice("show"), Ok("both"));
        assert_eq!(i.values.len(), w.params.len());
        assert_eq!(
            w.inputs(&[("phi", "1"), ("theta", "120")]),
            Err((1, "`theta` must be a number in -90..=90 [deg]".to_string()))
        );
        assert_eq!(
            w.inputs(&[("theta", "NaN")]),
            Err((0, "`theta` must be a number in -90..=90 [deg]".to_string()))
        );
        assert_eq!(
            w.inputs(&[("show", "sideways")]),
            Err((
                0,
                "`show` must be one of: corrected, printed, both".to_string()
            ))
        );
        assert_eq!(
            w.inputs(&[("gamma", "3")]),
            Err((
                0,
                "unknown parameter `gamma` of widget `rotation-matrix` (known: phi, theta, psi, show)"
                    .to_string()
            ))
        );
    }

    #[test]
    fn rotation_widget_flags_the_printed_entries_and_fails_its_checks() {
        let w = widget("rotation-matrix").unwrap();
        let inputs = w.inputs(&[
            ("phi", "30"),
            ("theta", "20"),
            ("psi", "10"),
            ("show", "printed"),
        ]);
        let view = (w.compute)(&inputs.unwrap()).unwrap();
        let checks: Vec<bool> = view
            .items
            .iter()
            .filter_map(|i| match i {
                ViewItem::Check { ok, .. } => Some(*ok),
                _ => None,
            })
            .collect();
        assert_eq!(
            checks,
            [false, false],
            "printed eq. (1) is neither orthogonal nor det 1 here"
        );
    }

    #[test]
    fn torque_widget_agrees_with_eq9_only_for_its_layout() {
        let w = widget("rotor-torques").unwrap();
        let ok_for = |layout: &str| {
            let view = (w.compute)(&w.inputs(&[("layout", layout)]).unwrap()).unwrap();
            view.items.iter().find_map(|i| match i {
                ViewItem::Check { ok, .. } => Some(*ok),
                _ => None,
            })
        };
        assert_eq!(ok_for("paper-eq9"), Some(true));
        assert_eq!(ok_for("plus"), Some(false));
    }

    #[test]
    fn exercise_answers_match_hand_calculations() {
        let eval = |name: &str, x: &[f64]| (exercise_fn(name).unwrap().eval)(x).unwrap();
        // Plus layout, motor 1 at (+L, 0) faster: τy = −L k (ω1² − ω3²).
        let tau = eval(
            "model::newton_euler::torque_in_body",
            &[2.0, 650.0, 600.0, 600.0, 600.0],
        );
        let expected = -0.225 * 2.98e-6 * (650.0_f64.powi(2) - 600.0_f64.powi(2));
        assert!(
            (tau[1] - expected).abs() < 1e-12 && tau[0].abs() < 1e-12,
            "{tau:?}"
        );
        // Complementary filter: α = 0.98 at 10 ms is τ = 0.49 s.
        let tau = eval(
            "flight::estimator::complementary::time_constant_from_alpha",
            &[0.98, 0.01],
        );
        assert!((tau[0] - 0.49).abs() < 1e-12);
        // Link lost at 2 s, timeout 1 s: last heartbeat at 1.99 s, cut at the
        // first 10 ms tick more than 1 s later.
        let cut = eval("flight::supervisor::Supervisor::update", &[2.0, 1.0]);
        assert!((cut[0] - 3.0).abs() < 0.0101, "{cut:?}");
        // Hover thrust m g / 4 = 1.148 N needs about half command on the example curve.
        let u = eval(
            "model::actuator::ThrustCurve::command_for_thrust",
            &[1.1478],
        );
        assert!((45.0..60.0).contains(&u[0]), "{u:?}");
        // The printed M is not symmetric; the derived one is.
        let m = eval(
            "model::lagrange::mass_matrix",
            &[4.856e-3, 4.856e-3, 8.801e-3, 20.0, 30.0, 40.0],
        );
        assert!(m[10] < 1e-15 && m[11] > 0.0, "{m:?}");
        let mp = eval(
            "model::lagrange::mass_matrix_eq22_printed",
            &[0.117, 0.225, 20.0, 30.0, 40.0],
        );
        assert!(mp[10] > 1e-3, "{mp:?}");
        // Explicit Euler at 10 ms is much worse than RK4 at 10 ms.
        let e1 = eval("sim::Simulator::step", &[1.0, 0.01, 2.0, 3.0]);
        let e4 = eval("sim::Simulator::step", &[4.0, 0.01, 2.0, 3.0]);
        assert!(e1[3] > 100.0 * e4[3], "{e1:?} {e4:?}");
        assert!(
            exercise_fn("sim::Simulator::step").map(|f| (f.eval)(&[2.0, 0.01, 2.0, 3.0]).is_err())
                == Some(true)
        );
    }
}
