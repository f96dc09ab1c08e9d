//! Euler–Lagrange: energy (lesson 8) and the mass and Coriolis matrices
//! (lesson 9).

use nalgebra::{Matrix3, Vector3};
use quadlab_core::analysis::energy::energy_audit;
use quadlab_core::analysis::lagrange_checks;
use quadlab_core::kinematics::euler_rates;
use quadlab_core::model::lagrange;
use quadlab_core::model::state::State;
use quadlab_core::sim::integrate::Integrator;
use quadlab_core::sim::{ModelKind, Simulator};

use super::helpers::{
    Traces3, check, default_params, euler_from, matrix3, named, plot, row_major, run_sim, series,
    value, view_ending_with,
};
use crate::lessons::error::ComputeError;
use crate::lessons::view::{ViewItem, WidgetInputs, WidgetView};

// Lesson 8: energy.

fn eta_dot_of(sim: &Simulator) -> Vector3<f64> {
    let x = sim.state_vector();
    Vector3::new(x[9], x[10], x[11])
}

pub(super) fn energy_trajectory(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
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
        .map_err(ComputeError::core)?;
    let (mut ts, mut kt, mut us, mut kr, mut total, mut drag_work) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    let audit = energy_audit(&mut sim, &p, duration, 10, |t, e, work| {
        ts.push(t);
        kt.push(e.translational_j);
        us.push(e.potential_j);
        kr.push(e.rotational_j);
        total.push(e.total_j());
        drag_work.push(e.total_j() + work);
    });
    let stopped = audit
        .stopped
        .map(|e| format!("the run stopped at t = {:.3} s: {e}", audit.last_time_s));
    let (e0, e_end) = (audit.initial.total_j(), audit.last.total_j());
    let (r0, c) = (audit.initial.rotational_j, audit.last.rotational_j);
    let work = audit.drag_work_j;
    let lost = e0 - e_end;
    let items = vec![
        value("energy at t = 0", e0, "J"),
        value(
            format!("energy at t = {:.2} s", audit.last_time_s),
            e_end,
            "J",
        ),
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
    Ok(view_ending_with(items, [stopped]))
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

pub(super) fn min_eigenvalue_of_symmetric_part(m: &Matrix3<f64>) -> f64 {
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
    let skew_err = lagrange_checks::skew_symmetry_error(m_dot, c);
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

pub(super) fn mass_coriolis(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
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
    let m_dot = lagrange_checks::mass_matrix_rate(&inertia, &eta, &eta_dot);
    let printed_model = lagrange::LagrangePrinted { params: p };
    let (mm, l) = (printed_model.motor_mass_kg(), p.arm_length_m());
    let mp = lagrange::mass_matrix_eq22_printed(mm, l, &eta);
    let cp = lagrange::coriolis_matrix_eq23_printed(mm, l, &eta, &eta_dot);
    // Ṁ of the printed M along η̇ (the core's central difference).
    let mp_dot = lagrange_checks::mass_matrix_eq22_printed_rate(mm, l, &eta, &eta_dot);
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

pub(super) fn lagrange_drift(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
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
    let run = |kind: ModelKind| -> Result<Traces3, ComputeError> {
        let mut sim = Simulator::new(kind.build(p), Integrator::Rk4, 1e-3, &s0)
            .map_err(ComputeError::core)?;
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
    let items = vec![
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
    Ok(view_ending_with(
        items,
        [named("derived", stop_a), named("printed", stop_b)],
    ))
}
