//! Frames and rotation: the rotation matrix of eq. (1) (lesson 1) and the
//! Euler-angle rates of eqs. (14) and (24) (lesson 6).

use nalgebra::{Matrix3, Vector3};
use quadlab_core::kinematics::euler_rates;
use quadlab_core::kinematics::rotation::{self, EulerTrig};

use super::helpers::{
    check, euler_from, frame, matrix3, max_abs, plot, rad_vec_to_deg, series, text, value,
};
use crate::lessons::error::ComputeError;
use crate::lessons::view::{ViewItem, WidgetInputs, WidgetView};

// Lessons 1–2.

pub(super) fn rotation_matrix(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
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

// ---------------------------------------------------------------------------
// Lesson 6: Euler-angle rates.

pub(super) fn euler_rates(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let e = euler_from(i, "phi", "theta", None)?;
    let w = Vector3::new(i.number("p")?, i.number("q")?, i.number("r")?).map(f64::to_radians);
    let t = EulerTrig::new(&e);
    let corrected = euler_rates::euler_rates_from_body_rates(&t, &w).map_err(ComputeError::core)?;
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
        let c = euler_rates::euler_rates_from_body_rates(&tt, &w).map_err(ComputeError::core)?;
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
