//! Newton–Euler dynamics: translation (lesson 4), rotation (lesson 5), and
//! the integrators (lesson 10).

use nalgebra::Vector3;
use quadlab_core::analysis::accuracy::tumble_accuracy;
use quadlab_core::kinematics::rotation::{self, EulerTrig};
use quadlab_core::model::newton_euler;
use quadlab_core::model::state::State;
use quadlab_core::sim::integrate::Integrator;
use quadlab_core::sim::{ModelKind, Simulator, hover_state};

use super::helpers::{
    Traces3, arrow, check, default_params, euler_from, fmt_vec, frame, named, plot, run_sim,
    series, text, value, view_ending_with,
};
use crate::lessons::error::ComputeError;
use crate::lessons::view::{DiagramAxes, ViewItem, WidgetInputs, WidgetView};

// Lesson 4: translational dynamics.

pub(super) fn tilted_hover(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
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
        .map_err(ComputeError::core)?;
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
            axes: DiagramAxes::WorldXz,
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
    Ok(view_ending_with(items, [stopped]))
}

// ---------------------------------------------------------------------------
// Lesson 5: rotational dynamics.

pub(super) fn gyroscopic_coupling(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let p = default_params()?;
    let r0 = i.number("r")?;
    let tau = Vector3::new(i.number("torque_x")?, 0.0, 0.0);
    let duration = i.number("duration")?;
    let weight = p.mass_kg() * p.gravity_m_s2();
    let speeds = p
        .rotor_speeds_for(weight, &tau)
        .ok_or(ComputeError::Invalid(
            "this torque needs a negative rotor speed",
        ))?;
    let mut s0 = State::at_rest(Vector3::zeros(), 0.0);
    s0.rotor_speeds = speeds;
    s0.body_rates = Vector3::new(0.0, 0.0, r0);
    let mut sim = Simulator::new(ModelKind::NewtonEuler.build(p), Integrator::Rk4, 1e-3, &s0)
        .map_err(ComputeError::core)?;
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
    Ok(view_ending_with(items, [stopped]))
}

// ---------------------------------------------------------------------------
// Lesson 10: integrators.

/// One integrator's tumble, from the core's `tumble_accuracy`.
pub(super) struct TumbleRun {
    /// The attitude error [deg] against RK4 at dt/10, at every step.
    pub(super) errors_deg: Vec<f64>,
    /// The energy drift at the end [%].
    pub(super) drift_pct: f64,
    /// The last angles [rad].
    pub(super) last_rad: Vector3<f64>,
    /// Why it stopped early, if it did.
    pub(super) stopped: Option<String>,
}

/// The core's `tumble_accuracy` of `integrator` at step `dt_s`, in the
/// widget's units.
pub(super) fn integrator_error(
    integrator: Integrator,
    dt_s: f64,
    rate_rad_s: f64,
    duration_s: f64,
) -> Result<TumbleRun, ComputeError> {
    let p = default_params()?;
    let mut errors_deg = Vec::new();
    let a = tumble_accuracy(&p, integrator, dt_s, rate_rad_s, duration_s, |_, e| {
        errors_deg.push(e.to_degrees());
    })
    .map_err(ComputeError::core)?;
    Ok(TumbleRun {
        errors_deg,
        drift_pct: a.energy_drift * 100.0,
        last_rad: a.final_euler_rad,
        stopped: a.stopped.map(|e| format!("the run stopped: {e}")),
    })
}

pub(super) fn integrator_accuracy(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let dt = i.number("dt")? * 1e-3;
    let rate = i.number("rate")?;
    let duration = 2.0;
    let TumbleRun {
        errors_deg: err_euler,
        drift_pct: drift_euler,
        stopped: stop_euler,
        ..
    } = integrator_error(Integrator::Euler, dt, rate, duration)?;
    let TumbleRun {
        errors_deg: err_rk4,
        drift_pct: drift_rk4,
        stopped: stop_rk4,
        ..
    } = integrator_error(Integrator::Rk4, dt, rate, duration)?;
    let t: Vec<f64> = (0..err_euler.len().max(err_rk4.len()))
        .map(|k| k as f64 * dt)
        .collect();
    let worst = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(*x));
    let dts_ms = [2.0, 5.0, 10.0, 20.0, 50.0];
    let mut sweep_euler = Vec::new();
    let mut sweep_rk4 = Vec::new();
    for d in dts_ms {
        let e = integrator_error(Integrator::Euler, d * 1e-3, rate, duration)?;
        sweep_euler.push(worst(&e.errors_deg));
        let e = integrator_error(Integrator::Rk4, d * 1e-3, rate, duration)?;
        sweep_rk4.push(worst(&e.errors_deg));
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
    Ok(view_ending_with(
        items,
        [named("explicit Euler", stop_euler), named("RK4", stop_rk4)],
    ))
}

pub(super) fn yawing_hover(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let p = default_params()?;
    let yaw_rate = i.number("yaw_rate")?.to_radians();
    let duration = i.number("duration")?;
    let mut s0 = hover_state(&p, Vector3::zeros());
    s0.body_rates = Vector3::new(0.0, 0.0, yaw_rate);
    let run = |kind: ModelKind| -> Result<Traces3, ComputeError> {
        let mut sim = Simulator::new(kind.build(p), Integrator::Rk4, 1e-3, &s0)
            .map_err(ComputeError::core)?;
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
    let items = vec![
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
    Ok(view_ending_with(
        items,
        [named("corrected", stop_a), named("printed", stop_b)],
    ))
}
