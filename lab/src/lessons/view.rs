//! What a live widget shows: a platform-free view model.
//!
//! A widget's `compute` (in [`super::registry::WIDGETS`]) maps its parameter
//! values to a [`WidgetView`] by calling `quadlab-core`; the browser draws the
//! view generically (values with units, matrices with flagged entries,
//! checks, plots, 2D arrow diagrams, 3D poses), so no widget has a second
//! implementation in JavaScript and every widget is testable natively.

use super::error::ComputeError;

/// The value of one widget parameter.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// A number, in the parameter's unit.
    Number(f64),
    /// One of the parameter's choices.
    Choice(&'static str),
}

/// A widget's parameter values, every parameter present (defaults filled in),
/// in the order of the widget's `params`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct WidgetInputs {
    /// `(name, value)` per parameter.
    pub values: Vec<(&'static str, ParamValue)>,
}

impl WidgetInputs {
    /// The number named `name`, or `Err` naming it if it is missing or not a number.
    pub fn number(&self, name: &str) -> Result<f64, ComputeError> {
        match self.values.iter().find(|(n, _)| *n == name) {
            Some((_, ParamValue::Number(x))) => Ok(*x),
            Some(_) => Err(ComputeError::NotANumber(name.to_owned())),
            None => Err(ComputeError::MissingParam(name.to_owned())),
        }
    }

    /// The choice named `name`, or `Err` naming it if it is missing or not a choice.
    pub fn choice(&self, name: &str) -> Result<&'static str, ComputeError> {
        match self.values.iter().find(|(n, _)| *n == name) {
            Some((_, ParamValue::Choice(c))) => Ok(c),
            Some(_) => Err(ComputeError::NotAChoice(name.to_owned())),
            None => Err(ComputeError::MissingParam(name.to_owned())),
        }
    }
}

/// One line of a plot.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// y values, one per x value of the plot.
    pub y: Vec<f64>,
}

/// One arrow of a 2D diagram (diagram units; +x right, +y up).
#[derive(Clone, Debug, PartialEq)]
pub struct Arrow2d {
    /// Label drawn at the tip.
    pub label: String,
    /// Tail.
    pub from: [f64; 2],
    /// Tip.
    pub to: [f64; 2],
}

/// A labelled point of a 2D diagram (a motor, say).
#[derive(Clone, Debug, PartialEq)]
pub struct Marker2d {
    /// Label drawn next to it.
    pub label: String,
    /// Where it is.
    pub at: [f64; 2],
    /// Optional spin: `Some(true)` counter-clockwise seen from above,
    /// `Some(false)` clockwise, `None` no spin drawn.
    pub ccw: Option<bool>,
}

/// The coordinate axes a 2D diagram draws from its origin, coloured as in
/// the 3D view (x red, y green, z blue) and named.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DiagramAxes {
    /// No axes.
    None,
    /// The body frame seen from above: x forward (drawn right), y left
    /// (drawn up). For motor layouts.
    BodyFromAbove,
    /// The world frame seen from above: x drawn right, y drawn up.
    WorldFromAbove,
    /// The world x–z plane: x drawn right, z drawn up.
    WorldXz,
}

/// One coordinate frame of a 3D scene: `world_from_frame` as a rotation
/// (row-major 3×3) and an origin [m].
#[derive(Clone, Debug, PartialEq)]
pub struct Frame3d {
    /// Label.
    pub label: String,
    /// Rotation, row-major.
    pub rotation: [f64; 9],
    /// Origin [m].
    pub origin_m: [f64; 3],
}

/// One item of a widget's output.
#[derive(Clone, Debug, PartialEq)]
pub enum ViewItem {
    /// A number with its unit (`1` for a pure number).
    Value {
        /// What it is.
        label: String,
        /// The value.
        value: f64,
        /// Its unit.
        unit: &'static str,
    },
    /// A matrix; `flagged` marks entries to highlight (e.g. where the printed
    /// equation differs from the corrected one).
    Matrix {
        /// What it is.
        label: String,
        /// Number of rows.
        rows: usize,
        /// Number of columns.
        cols: usize,
        /// Entries, row-major (`rows × cols`).
        values: Vec<f64>,
        /// Highlighted entries, row-major; empty for none.
        flagged: Vec<bool>,
        /// Unit of the entries.
        unit: &'static str,
    },
    /// A pass/fail check, e.g. "RᵀR = I".
    Check {
        /// What is checked.
        label: String,
        /// Whether it holds.
        ok: bool,
        /// The measured figure behind it.
        detail: String,
    },
    /// A line plot; every series has one y per x.
    Plot {
        /// Title.
        label: String,
        /// x-axis name.
        x_label: String,
        /// x unit.
        x_unit: &'static str,
        /// y unit.
        y_unit: &'static str,
        /// x values.
        x: Vec<f64>,
        /// The lines.
        series: Vec<Series>,
    },
    /// A 2D diagram of arrows and markers (a motor layout, a torque vector).
    Diagram {
        /// Title.
        label: String,
        /// Unit of the coordinates.
        unit: &'static str,
        /// Arrows.
        arrows: Vec<Arrow2d>,
        /// Markers.
        markers: Vec<Marker2d>,
        /// The axes drawn from the origin.
        axes: DiagramAxes,
    },
    /// A 3D scene: the vehicle at an attitude, and extra frames (drawn by the
    /// shared wgpu renderer).
    Scene3d {
        /// Title.
        label: String,
        /// The vehicle's roll, pitch, yaw [rad].
        euler_rad: [f64; 3],
        /// Extra frames to draw (e.g. the DH chain's).
        frames: Vec<Frame3d>,
    },
    /// A sentence of explanation computed from the inputs.
    Text(String),
    /// A matrix with named rows and columns and a unit per entry (a linear
    /// model's A or B: entry (i, j) is ∂(row i)/∂(column j)).
    UnitMatrix(UnitMatrix),
    /// A Bode plot of a loop transfer function L(jω), margins marked.
    Bode(Bode),
}

/// A matrix whose entries have different units (see [`ViewItem::UnitMatrix`]).
#[derive(Clone, Debug, PartialEq)]
pub struct UnitMatrix {
    /// Title.
    pub label: String,
    /// Row names with their units, e.g. `ṗ [rad/s²]`.
    pub row_labels: Vec<String>,
    /// Column names with their units, e.g. `τx [N m]`.
    pub col_labels: Vec<String>,
    /// Entries, row-major (`rows × cols`).
    pub values: Vec<f64>,
    /// The unit of each entry, row-major (`1` for a pure number).
    pub units: Vec<String>,
}

/// A Bode plot (see [`ViewItem::Bode`]): magnitude and phase of L(jω)
/// against ω on a log axis, and the loop's margins.
#[derive(Clone, Debug, PartialEq)]
pub struct Bode {
    /// Title.
    pub label: String,
    /// Frequencies ω [rad/s], increasing and > 0.
    pub w_rad_s: Vec<f64>,
    /// |L(jω)| \[dB\], one per ω.
    pub magnitude_db: Vec<f64>,
    /// arg L(jω) \[deg\], unwrapped, one per ω.
    pub phase_deg: Vec<f64>,
    /// Gain crossover ωc [rad/s] (|L| = 0 dB), if any.
    pub crossover_rad_s: Option<f64>,
    /// Phase margin \[deg\] at ωc.
    pub phase_margin_deg: Option<f64>,
    /// Phase crossover ω180 [rad/s] (arg L = −180°), if any.
    pub phase_crossover_rad_s: Option<f64>,
    /// Gain margin \[dB\] at ω180.
    pub gain_margin_db: Option<f64>,
}

/// Everything a widget shows for one set of inputs.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct WidgetView {
    /// The items, top to bottom.
    pub items: Vec<ViewItem>,
}
