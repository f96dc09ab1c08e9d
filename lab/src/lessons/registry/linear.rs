//! The linear model about hover (lesson 18): the core's `linearize` (the
//! auto-tuner's Jacobians) for a vehicle of the reader's mass and inertia,
//! shown as A and B with a unit per entry, and its ranks from
//! `analysis::linear`.

use nalgebra::Vector3;
use quadlab_core::analysis::autotune::{Linearization, linearize};
use quadlab_core::analysis::linear;
use quadlab_core::model::actuator::ThrustCurve;
use quadlab_core::model::newton_euler::{Dynamics, NewtonEuler};
use quadlab_core::model::params::{VehicleParams, VehiclePreset};
use quadlab_core::sim::hover_state;

use super::helpers::{check, text, value};
use crate::lessons::error::ComputeError;
use crate::lessons::view::{UnitMatrix, ViewItem, WidgetInputs, WidgetView};

/// What a state or input is measured in, for the units of A and B.
#[derive(Clone, Copy, PartialEq)]
enum Dim {
    Length,
    Speed,
    Acceleration,
    Angle,
    Rate,
    AngularAcceleration,
    Force,
    Torque,
}

const STATES: [(&str, Dim); 12] = [
    ("x", Dim::Length),
    ("y", Dim::Length),
    ("z", Dim::Length),
    ("vx", Dim::Speed),
    ("vy", Dim::Speed),
    ("vz", Dim::Speed),
    ("φ", Dim::Angle),
    ("θ", Dim::Angle),
    ("ψ", Dim::Angle),
    ("p", Dim::Rate),
    ("q", Dim::Rate),
    ("r", Dim::Rate),
];

const DERIVATIVES: [(&str, Dim); 12] = [
    ("ẋ", Dim::Speed),
    ("ẏ", Dim::Speed),
    ("ż", Dim::Speed),
    ("v̇x", Dim::Acceleration),
    ("v̇y", Dim::Acceleration),
    ("v̇z", Dim::Acceleration),
    ("φ̇", Dim::Rate),
    ("θ̇", Dim::Rate),
    ("ψ̇", Dim::Rate),
    ("ṗ", Dim::AngularAcceleration),
    ("q̇", Dim::AngularAcceleration),
    ("ṙ", Dim::AngularAcceleration),
];

const INPUTS: [(&str, Dim); 4] = [
    ("T", Dim::Force),
    ("τx", Dim::Torque),
    ("τy", Dim::Torque),
    ("τz", Dim::Torque),
];

fn unit_of(d: Dim) -> &'static str {
    match d {
        Dim::Length => "m",
        Dim::Speed => "m/s",
        Dim::Acceleration => "m/s²",
        Dim::Angle => "rad",
        Dim::Rate => "rad/s",
        Dim::AngularAcceleration => "rad/s²",
        Dim::Force => "N",
        Dim::Torque => "N m",
    }
}

/// The unit of ∂(row)/∂(column), simplified (N = kg m/s²).
fn ratio_unit(row: Dim, col: Dim) -> &'static str {
    use Dim::*;
    match (row, col) {
        (Speed, Length) | (Acceleration, Speed) | (Rate, Angle) | (AngularAcceleration, Rate) => {
            "1/s"
        }
        (Speed, Speed) | (Rate, Rate) => "1",
        (Speed, Angle) | (Acceleration, Rate) => "m/(s rad)",
        (Speed, Rate) => "m/rad",
        (Acceleration, Length) | (AngularAcceleration, Angle) => "1/s²",
        (Acceleration, Angle) => "m/(s² rad)",
        (Rate, Length) | (AngularAcceleration, Speed) => "rad/(m s)",
        (Rate, Speed) => "rad/m",
        (AngularAcceleration, Length) => "rad/(m s²)",
        (Speed, Force) => "s/kg",
        (Speed, Torque) => "s/(kg m)",
        (Acceleration, Force) => "1/kg",
        (Acceleration, Torque) => "1/(kg m)",
        (Rate, Force) => "rad s/(kg m)",
        (Rate, Torque) => "rad s/(kg m²)",
        (AngularAcceleration, Force) => "rad/(kg m)",
        (AngularAcceleration, Torque) => "rad/(kg m²)",
        _ => "?",
    }
}

fn labelled(names: &[(&str, Dim)]) -> Vec<String> {
    names
        .iter()
        .map(|(n, d)| format!("{n} [{}]", unit_of(*d)))
        .collect()
}

fn unit_matrix<const C: usize>(
    label: &str,
    values: impl Fn(usize, usize) -> f64,
    cols: &[(&str, Dim); C],
) -> ViewItem {
    let mut v = Vec::with_capacity(12 * C);
    let mut units = Vec::with_capacity(12 * C);
    for (i, (_, row)) in DERIVATIVES.iter().enumerate() {
        for (j, (_, col)) in cols.iter().enumerate() {
            // Central differences leave ~1e-9 where the model has an exact 0.
            let x = values(i, j);
            v.push(if x.abs() < 1e-7 { 0.0 } else { x });
            units.push(ratio_unit(*row, *col).to_owned());
        }
    }
    ViewItem::UnitMatrix(UnitMatrix {
        label: label.to_owned(),
        row_labels: labelled(&DERIVATIVES),
        col_labels: labelled(cols),
        values: v,
        units,
    })
}

/// The default vehicle with mass `mass_kg` and principal inertias, hovering
/// at 1 m, and its linear model.
pub(super) fn hover_model(
    mass_kg: f64,
    inertia_kg_m2: [f64; 3],
) -> Result<(VehicleParams, Linearization), ComputeError> {
    let mut spec = VehiclePreset::PaperEq9.spec();
    spec.mass_kg = mass_kg;
    spec.inertia_kg_m2 = inertia_kg_m2;
    let params = VehicleParams::new(spec).map_err(ComputeError::core)?;
    let curve = ThrustCurve::example();
    if params.mass_kg() * params.gravity_m_s2() > 0.9 * curve.max_thrust_n() * 4.0 {
        return Err(ComputeError::Invalid(
            "this vehicle is too heavy to hover below 90 % of the example motors' thrust",
        ));
    }
    let plant = NewtonEuler::new(params);
    let x0 = plant
        .vector_from_state(&hover_state(&params, Vector3::new(0.0, 0.0, 1.0)))
        .map_err(ComputeError::core)?;
    let lin = linearize(&plant, &params, curve, &x0).map_err(ComputeError::core)?;
    Ok((params, lin))
}

pub(super) fn linearisation(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let inertia = [i.number("ixx")?, i.number("iyy")?, i.number("izz")?];
    let (params, lin) = hover_model(i.number("mass")?, inertia)?;
    let show = i.choice("show")?;
    let mut items = vec![
        value("trim: hover thrust T₀ = m g", lin.u0[0], "N"),
        value(
            "trim: each rotor's speed ω₀ = √(m g / 4k)",
            params.hover_rotor_speed_rad_s(),
            "rad/s",
        ),
    ];
    if show != "A" {
        items.push(unit_matrix(
            "B = ∂ẋ/∂u at hover (entries · are 0)",
            |r, c| lin.b[(r, c)],
            &INPUTS,
        ));
    }
    if show != "B" {
        items.push(unit_matrix(
            "A = ∂ẋ/∂x at hover (entries · are 0)",
            |r, c| lin.a[(r, c)],
            &STATES,
        ));
    }
    let input_rank = linear::input_rank(&lin);
    let reach = linear::controllability_rank(&lin);
    let trims = linear::trim_family_dimension(&lin);
    items.extend([
        value("roll chain: ∂ṗ/∂τx = 1/Ixx", lin.b[(9, 1)], "rad/(kg m²)"),
        value("pitch to forward: ∂v̇x/∂θ", lin.a[(3, 7)], "m/(s² rad)"),
        value("roll to sideways: ∂v̇y/∂φ", lin.a[(4, 6)], "m/(s² rad)"),
        value("climb: ∂v̇z/∂T = 1/m", lin.b[(5, 0)], "1/kg"),
        value(
            "rank B (directions the inputs push directly)",
            input_rank as f64,
            "1",
        ),
        value("rank [B AB … A¹¹B]", reach as f64, "1"),
        value(
            "dimension of the trim family (16 − rank [A B])",
            trims as f64,
            "1",
        ),
        check(
            "controllable: rank [B AB … A¹¹B] = 12",
            reach == 12,
            format!("rank {reach}"),
        ),
        text(format!(
            "Four inputs push only {input_rank} of the 12 directions directly (vz, p, q, r); \
             x and y are reached through a tilt, two integrations further down the chain \
             τx → p → φ → vy → y. Still of rank {reach}: every state can be steered. \
             But only {trims} coordinates can be held at chosen values (x, y, z, ψ): a held \
             roll or pitch would accelerate the vehicle sideways."
        )),
    ]);
    Ok(WidgetView { items })
}

/// Exercise: the hover model's entries and ranks for this mass and inertia.
pub(super) fn linear_model_outputs(x: &[f64]) -> Result<Vec<f64>, ComputeError> {
    match x {
        [mass, ixx, iyy, izz] => {
            let (_, lin) = hover_model(*mass, [*ixx, *iyy, *izz])?;
            Ok(vec![
                lin.b[(9, 1)],
                lin.a[(3, 7)],
                lin.a[(4, 6)],
                lin.b[(5, 0)],
                linear::input_rank(&lin) as f64,
                linear::controllability_rank(&lin) as f64,
                linear::trim_family_dimension(&lin) as f64,
            ])
        }
        _ => Err(ComputeError::Arity {
            expected: 4,
            got: x.len(),
        }),
    }
}
