//! Denavit–Hartenberg (lesson 7).

use nalgebra::{Matrix3, Rotation3, Vector3};
use quadlab_core::kinematics::dh::{self, DhLink, DhTable, JointKind};
use quadlab_core::kinematics::rotation::{self, EulerTrig};

use super::helpers::{check, frame, matrix3, rad_vec_to_deg, row_major, value};
use crate::lessons::error::ComputeError;
use crate::lessons::view::{ViewItem, WidgetInputs, WidgetView};

// Lesson 7: Denavit–Hartenberg.

fn ry(angle_rad: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Vector3::y_axis(), angle_rad).into_inner()
}

pub(super) fn dh_chain(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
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
    let table = DhTable::new(&links).map_err(ComputeError::core)?;
    let frames = table
        .forward_kinematics(q.as_slice())
        .map_err(ComputeError::core)?;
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
