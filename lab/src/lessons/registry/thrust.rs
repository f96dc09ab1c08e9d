//! Thrust and actuators: rotor thrust, hover speed and drag (lesson 2),
//! rotor torques (lesson 3), the Throttle2AV fit (lesson 11) and the mixer
//! (lesson 12).

use nalgebra::Vector3;
use quadlab_core::flight::mixer::Mixer;
use quadlab_core::kinematics::rotation::{self, EulerTrig};
use quadlab_core::model::actuator::ThrustCurve;
use quadlab_core::model::newton_euler;
use quadlab_core::model::params::{LayoutPreset, VehicleParams, VehicleSpec};
use quadlab_core::sim::integrate::Integrator;
use quadlab_core::sim::{ModelKind, Simulator, hover_state};

use super::helpers::{
    arrow, check, column, default_params, frame, layout_params, plot, series, text, value,
    vehicle_params, view_ending_with,
};
use crate::lessons::error::ComputeError;
use crate::lessons::view::{DiagramAxes, Marker2d, ViewItem, WidgetInputs, WidgetView};

pub(super) fn rotor_thrust(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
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

pub(super) fn hover_speed(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let mut spec = VehicleSpec::with_default_values(LayoutPreset::PaperEq9);
    spec.mass_kg = i.number("mass")?;
    spec.thrust_coefficient = i.number("k")?;
    let p = VehicleParams::new(spec).map_err(ComputeError::core)?;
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

pub(super) fn linear_drag(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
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
                axes: DiagramAxes::WorldFromAbove,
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

pub(super) fn rotor_torques(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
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
            axes: DiagramAxes::BodyFromAbove,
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
// Lesson 11: Throttle2AV.

const FIT_COMMANDS: [f64; 6] = [0.0, 20.0, 40.0, 60.0, 80.0, 100.0];

/// The thrust-stand CSV of the six points, as an instructor would write it.
pub(super) fn points_csv(thrusts: &[f64; 6]) -> String {
    let mut csv = String::from("command_pct,thrust_n\n");
    for (u, t) in FIT_COMMANDS.iter().zip(thrusts) {
        csv.push_str(&format!("{u},{t}\n"));
    }
    csv
}

pub(super) fn throttle_fit(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let degree: usize = i
        .choice("degree")?
        .parse()
        .map_err(|_| ComputeError::Invalid("degree must be a whole number"))?;
    let thrusts = [
        i.number("t0")?,
        i.number("t20")?,
        i.number("t40")?,
        i.number("t60")?,
        i.number("t80")?,
        i.number("t100")?,
    ];
    let fit = ThrustCurve::fit_csv(&points_csv(&thrusts), degree).map_err(ComputeError::core)?;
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

pub(super) fn mixer(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let layout = i.choice("layout")?;
    let p = layout_params(layout)?;
    let mix = Mixer::new(&p, ThrustCurve::example()).map_err(ComputeError::core)?;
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
        axes: DiagramAxes::BodyFromAbove,
    });
    Ok(WidgetView { items })
}

/// Lesson 3: predict, then watch. One motor of a hovering vehicle speeds
/// up; the torque it makes and where the nose goes after a short flight.
pub(super) fn motor_tilt(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let p = layout_params(i.choice("layout")?)?;
    let motor: usize = i
        .choice("motor")?
        .parse()
        .map_err(|_| ComputeError::Invalid("motor must be 1, 2, 3 or 4"))?;
    let extra = i.number("extra")?;
    let duration = i.number("duration")?;
    let mut s0 = hover_state(&p, Vector3::zeros());
    let slot = s0
        .rotor_speeds
        .get_mut(motor.wrapping_sub(1))
        .ok_or(ComputeError::Invalid("motor must be 1, 2, 3 or 4"))?;
    *slot += extra;
    let tau = newton_euler::torque_in_body(&p, &s0.rotor_speeds);
    let mut sim = Simulator::new(ModelKind::NewtonEuler.build(p), Integrator::Rk4, 1e-3, &s0)
        .map_err(ComputeError::core)?;
    let n = (duration / 1e-3).round() as u64;
    let mut stopped = None;
    for _ in 0..n {
        if let Err(e) = sim.step() {
            stopped = Some(format!("the run stopped at t = {:.3} s: {e}", sim.time_s()));
            break;
        }
    }
    let end = sim.state();
    let r = rotation::world_from_body_eq1(&EulerTrig::new(&end.euler));
    // The body x axis (the nose) in the world: its z part says up or down.
    let nose_z = r[(2, 0)];
    let position = p
        .layout()
        .motors
        .get(motor - 1)
        .map_or([0.0; 2], |m| m.position_m);
    let verdict = if nose_z > 1e-6 {
        "the nose has risen (θ < 0 in lesson 1's convention)"
    } else if nose_z < -1e-6 {
        "the nose has dropped (θ > 0 in lesson 1's convention)"
    } else {
        "the nose has neither risen nor dropped"
    };
    let items = vec![
        ViewItem::Scene3d {
            label: format!(
                "the vehicle {duration:.2} s after motor {motor} sped up by {extra:.0} rad/s"
            ),
            euler_rad: [end.euler.x, end.euler.y, end.euler.z],
            frames: vec![frame("body", &r, [0.0; 3])],
        },
        text(format!(
            "Motor {motor} sits at x = {:.3} m, y = {:.3} m (x forward, y left).",
            position[0], position[1]
        )),
        value("torque τx (roll)", tau.x, "N m"),
        value("torque τy (pitch)", tau.y, "N m"),
        value("torque τz (yaw)", tau.z, "N m"),
        value("roll φ at the end", end.euler.x.to_degrees(), "deg"),
        value("pitch θ at the end", end.euler.y.to_degrees(), "deg"),
        value("yaw ψ at the end", end.euler.z.to_degrees(), "deg"),
        value("height of the nose tip, body x · world z", nose_z, "1"),
        text(format!("After {duration:.2} s {verdict}.")),
    ];
    Ok(view_ending_with(items, [stopped]))
}
