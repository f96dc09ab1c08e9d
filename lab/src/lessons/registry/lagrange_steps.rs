//! Lesson 24, the steps from eq. (18) to eq. (19): each step's value at
//! one point of a trajectory, for the derived M and C and for eqs.
//! (22)–(23) as printed, computed by the core
//! (`analysis::lagrange_checks::euler_lagrange_steps`); this file only
//! converts degrees and arranges the results.

use nalgebra::{Matrix3, Vector3};
use quadlab_core::analysis::lagrange_checks::{EulerLagrangeSteps, euler_lagrange_steps};
use quadlab_core::model::lagrange::{
    LagrangePrinted, coriolis_matrix, coriolis_matrix_eq23_printed, mass_matrix,
    mass_matrix_eq22_printed,
};

use super::helpers::{check, default_params, text, value};
use super::types::{ExerciseFn, ParamKind, Widget, WidgetParam};
use super::types::{num, q};
use crate::lessons::error::ComputeError;
use crate::lessons::view::{ParamValue, ViewItem, WidgetInputs, WidgetView};

/// The `euler-lagrange-steps` widget.
pub(super) const EULER_LAGRANGE_STEPS: Widget = Widget {
    name: "euler-lagrange-steps",
    doc: "one point of a trajectory (angles, rates, a roll acceleration) → each step from eq. \
          (18) to eq. (19) as a number, and eq. (19) against eq. (18) differentiated from L \
          alone, for the derived M and C or eqs. (22)–(23) as printed \
          (analysis::lagrange_checks::euler_lagrange_steps)",
    params: &[
        WidgetParam {
            name: "matrices",
            kind: ParamKind::Choice(&["derived", "printed"]),
            doc: "M and C: derived (Wᵀ I W, Christoffel) or eqs. (22)–(23) as printed",
            default: ParamValue::Choice("derived"),
        },
        num("phi", -180.0, 180.0, "deg", 0.0, "roll φ"),
        num("theta", -80.0, 80.0, "deg", 30.0, "pitch θ"),
        num("phi_rate", -360.0, 360.0, "deg/s", 0.0, "roll rate φ̇"),
        num("theta_rate", -360.0, 360.0, "deg/s", 0.0, "pitch rate θ̇"),
        num("psi_rate", -360.0, 360.0, "deg/s", 114.6, "yaw rate ψ̇"),
        num(
            "phi_accel",
            -2000.0,
            2000.0,
            "deg/s²",
            0.0,
            "roll acceleration φ̈",
        ),
    ],
    compute: euler_lagrange_steps_widget,
};

fn row(label: &str, v: &Vector3<f64>, unit: &'static str) -> ViewItem {
    ViewItem::Matrix {
        label: label.to_owned(),
        rows: 1,
        cols: 3,
        values: vec![v.x, v.y, v.z],
        flagged: vec![],
        unit,
    }
}

/// The derived steps for inertia `i` [kg m²].
fn derived_steps(
    i: &Vector3<f64>,
    eta: &Vector3<f64>,
    eta_dot: &Vector3<f64>,
    eta_ddot: &Vector3<f64>,
) -> EulerLagrangeSteps {
    euler_lagrange_steps(
        &|q: &Vector3<f64>| mass_matrix(i, q),
        &|q: &Vector3<f64>, qd: &Vector3<f64>| coriolis_matrix(i, q, qd),
        eta,
        eta_dot,
        eta_ddot,
    )
}

fn euler_lagrange_steps_widget(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let params = default_params()?;
    let inertia = params.inertia_kg_m2();
    let eta = Vector3::new(i.number("phi")?, i.number("theta")?, 0.0).map(f64::to_radians);
    let eta_dot = Vector3::new(
        i.number("phi_rate")?,
        i.number("theta_rate")?,
        i.number("psi_rate")?,
    )
    .map(f64::to_radians);
    let eta_ddot = Vector3::new(i.number("phi_accel")?.to_radians(), 0.0, 0.0);
    let printed = i.choice("matrices")? == "printed";
    let printed_model = LagrangePrinted { params };
    let (mm, l) = (printed_model.motor_mass_kg(), params.arm_length_m());
    let (s, m): (EulerLagrangeSteps, Matrix3<f64>) = if printed {
        (
            euler_lagrange_steps(
                &|q: &Vector3<f64>| mass_matrix_eq22_printed(mm, l, q),
                &|q: &Vector3<f64>, qd: &Vector3<f64>| coriolis_matrix_eq23_printed(mm, l, q, qd),
                &eta,
                &eta_dot,
                &eta_ddot,
            ),
            mass_matrix_eq22_printed(mm, l, &eta),
        )
    } else {
        (
            derived_steps(&inertia, &eta, &eta_dot, &eta_ddot),
            mass_matrix(&inertia, &eta),
        )
    };
    let residual = s.residual_n_m();
    let scale = s.eq18_lhs_from_lagrangian.amax().max(1e-6);
    let asymmetry = (m - m.transpose()).amax();
    let items = vec![
        text(if printed {
            "M of eq. (22) and C of eq. (23) as printed (point motors of mass m/4 at L); \
             columns φ, θ, ψ."
        } else {
            "The derived M = Wᵀ I W and the Christoffel C of the default vehicle; columns φ, θ, ψ."
        }),
        value(
            "max |M − Mᵀ| (step 1 needs M symmetric)",
            asymmetry,
            "kg m²",
        ),
        row("step 1: ∂L/∂η̇ = M η̇", &s.momentum, "N m s"),
        row("step 2: d/dt ∂L/∂η̇ = M η̈ + Ṁ η̇", &s.momentum_rate, "N m"),
        row(
            "step 3: ∂L/∂η = ½ η̇ᵀ (∂M/∂η) η̇",
            &s.lagrangian_gradient,
            "N m",
        ),
        row("step 4: eq. (18), step 2 − step 3", &s.eq18_lhs, "N m"),
        row("eq. (19): M η̈ + C η̇", &s.eq19_lhs, "N m"),
        row(
            "eq. (18) from L alone (numerical derivatives)",
            &s.eq18_lhs_from_lagrangian,
            "N m",
        ),
        check(
            "eq. (19) with this C follows from eq. (18)",
            residual <= 1e-6 * scale.max(1.0) + 1e-9,
            format!("max |eq. (19) − eq. (18)| = {residual:.3e} N m"),
        ),
    ];
    Ok(WidgetView { items })
}

/// The exercise on [`euler_lagrange_steps`] with the derived M and C.
pub(super) const EULER_LAGRANGE_EXERCISE: ExerciseFn = ExerciseFn {
    name: "analysis::lagrange_checks::euler_lagrange_steps",
    doc: "the steps from eq. (18) to eq. (19) at one point of a trajectory, derived M = Wᵀ I W \
          and Christoffel C: the generalized torque M η̈ + C η̇ it needs, the momentum ∂L/∂η̇, \
          and the residual max |eq. (19) − eq. (18) from L alone|",
    inputs: &[
        q("ixx", "kg m²"),
        q("iyy", "kg m²"),
        q("izz", "kg m²"),
        q("phi", "deg"),
        q("theta", "deg"),
        q("phi_dot", "rad/s"),
        q("theta_dot", "rad/s"),
        q("psi_dot", "rad/s"),
        q("phi_ddot", "rad/s²"),
        q("theta_ddot", "rad/s²"),
        q("psi_ddot", "rad/s²"),
    ],
    outputs: &[
        q("tau_phi", "N m"),
        q("tau_theta", "N m"),
        q("tau_psi", "N m"),
        q("momentum_phi", "N m s"),
        q("momentum_theta", "N m s"),
        q("momentum_psi", "N m s"),
        q("residual", "N m"),
    ],
    eval: |x| match x {
        [ixx, iyy, izz, phi, theta, rates @ ..] if rates.len() == 6 => {
            if x.iter().any(|v| !v.is_finite()) || [ixx, iyy, izz].iter().any(|v| **v <= 0.0) {
                return Err(ComputeError::Invalid(
                    "the inertias must be > 0 and every input finite",
                ));
            }
            let i = Vector3::new(*ixx, *iyy, *izz);
            let eta = Vector3::new(phi.to_radians(), theta.to_radians(), 0.0);
            let eta_dot = Vector3::new(rates[0], rates[1], rates[2]);
            let eta_ddot = Vector3::new(rates[3], rates[4], rates[5]);
            let s = derived_steps(&i, &eta, &eta_dot, &eta_ddot);
            Ok(vec![
                s.eq19_lhs.x,
                s.eq19_lhs.y,
                s.eq19_lhs.z,
                s.momentum.x,
                s.momentum.y,
                s.momentum.z,
                s.residual_n_m(),
            ])
        }
        _ => Err(ComputeError::Arity {
            expected: 11,
            got: x.len(),
        }),
    },
};
