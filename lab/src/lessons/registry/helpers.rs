//! View helpers shared by the widgets: arranging core results for
//! display (no physics here), and the short-run driver.

use nalgebra::{Matrix3, Vector3};
use quadlab_core::analysis::metrics::StepMetrics;
use quadlab_core::model::params::{LayoutPreset, VehicleParams, VehiclePreset, VehicleSpec};
use quadlab_core::sim::Simulator;

use crate::lessons::error::ComputeError;
use crate::lessons::view::{Arrow2d, Frame3d, Series, ViewItem, WidgetInputs, WidgetView};

/// Why a run stopped early (`None`: it ran to the end).
pub(super) type Stopped = Option<String>;
/// Three sampled series: time and two traces, or three traces.
pub(super) type Trace3 = (Vec<f64>, Vec<f64>, Vec<f64>);
/// Three sampled series and why the run stopped early.
pub(super) type Traces3 = (Vec<f64>, Vec<f64>, Vec<f64>, Stopped);

// ---------------------------------------------------------------------------
// View helpers (arranging core results; no physics here).

pub(super) fn value(label: impl Into<String>, value: f64, unit: &'static str) -> ViewItem {
    ViewItem::Value {
        label: label.into(),
        value,
        unit,
    }
}

pub(super) fn check(label: impl Into<String>, ok: bool, detail: String) -> ViewItem {
    ViewItem::Check {
        label: label.into(),
        ok,
        detail,
    }
}

/// The view of `items`, ending with one line of text per run that stopped
/// early (the `None`s of `stopped` add nothing), in the order given.
pub(super) fn view_ending_with(
    mut items: Vec<ViewItem>,
    stopped: impl IntoIterator<Item = Stopped>,
) -> WidgetView {
    items.extend(stopped.into_iter().flatten().map(text));
    WidgetView { items }
}

/// Why the run called `run` (e.g. "corrected" or "printed", when a widget
/// compares the corrected equations with the printed ones) stopped early,
/// as "run: why".
pub(super) fn named(run: &str, stopped: Stopped) -> Stopped {
    stopped.map(|why| format!("{run}: {why}"))
}

pub(super) fn text(s: impl Into<String>) -> ViewItem {
    ViewItem::Text(s.into())
}

pub(super) fn series(label: impl Into<String>, y: Vec<f64>) -> Series {
    Series {
        label: label.into(),
        y,
    }
}

pub(super) fn plot(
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

pub(super) fn row_major(m: &Matrix3<f64>) -> Vec<f64> {
    (0..3)
        .flat_map(|r| (0..3).map(move |c| m[(r, c)]))
        .collect()
}

pub(super) fn matrix3(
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

pub(super) fn column(
    label: impl Into<String>,
    v: &[f64],
    flagged: Vec<bool>,
    unit: &'static str,
) -> ViewItem {
    ViewItem::Matrix {
        label: label.into(),
        rows: v.len(),
        cols: 1,
        values: v.to_vec(),
        flagged,
        unit,
    }
}

pub(super) fn frame(
    label: impl Into<String>,
    rotation: &Matrix3<f64>,
    origin_m: [f64; 3],
) -> Frame3d {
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

pub(super) fn arrow(label: impl Into<String>, from: [f64; 2], to: [f64; 2]) -> Arrow2d {
    Arrow2d {
        label: label.into(),
        from,
        to,
    }
}

pub(super) fn fmt_vec(v: &Vector3<f64>, unit: &str) -> String {
    format!("({:.4}, {:.4}, {:.4}) {unit}", v.x, v.y, v.z)
}

/// (φ, θ, ψ) [rad] from three degree-valued inputs (ψ = 0 when `psi` is `None`).
pub(super) fn euler_from(
    i: &WidgetInputs,
    phi: &str,
    theta: &str,
    psi: Option<&str>,
) -> Result<Vector3<f64>, ComputeError> {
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

pub(super) fn rad_vec_to_deg(v: &Vector3<f64>) -> Vector3<f64> {
    v.map(f64::to_degrees)
}

pub(super) fn layout_params(name: &str) -> Result<VehicleParams, ComputeError> {
    let preset = LayoutPreset::from_name(name)
        .ok_or_else(|| ComputeError::UnknownLayout(name.to_owned()))?;
    VehicleParams::new(VehicleSpec::with_default_values(preset)).map_err(ComputeError::core)
}

pub(super) fn vehicle_params(name: &str) -> Result<VehicleParams, ComputeError> {
    let preset = VehiclePreset::from_name(name)
        .ok_or_else(|| ComputeError::UnknownVehicle(name.to_owned()))?;
    VehicleParams::new(preset.spec()).map_err(ComputeError::core)
}

pub(super) fn default_params() -> Result<VehicleParams, ComputeError> {
    VehicleParams::new(VehiclePreset::PaperEq9.spec()).map_err(ComputeError::core)
}

pub(super) fn max_abs(m: &Matrix3<f64>) -> f64 {
    m.amax()
}

/// Runs `sim` for `duration_s`, calling `sample` every `every` steps
/// (and at t = 0); returns why it stopped early, if it did.
pub(super) fn run_sim(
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

/// A step response's overshoot, rise time and 2 % settling time as view
/// items, each labelled `name: …`; `unsettled` is shown when the run ends
/// outside the band (e.g. "not settled within 2 % after 2.5 s").
pub(super) fn step_metric_items(name: &str, m: &StepMetrics, unsettled: &str) -> Vec<ViewItem> {
    let mut items = vec![value(format!("{name}: overshoot"), m.overshoot_pct, "%")];
    match m.rise_time_s {
        Some(t) => items.push(value(format!("{name}: rise time 10 → 90 %"), t, "s")),
        None => items.push(text(format!("{name}: never reached 90 % of the step"))),
    }
    match m.settling_time_s {
        Some(t) => items.push(value(
            format!("{name}: 2 % settling time (last exit from the band)"),
            t,
            "s",
        )),
        None => items.push(text(format!("{name}: {unsettled}"))),
    }
    items
}
