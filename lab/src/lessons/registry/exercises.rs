//! The exercise table: every function an exercise's answer may come from.

use nalgebra::{Matrix3, Vector3};
use quadlab_core::analysis::autotune::{TuneSpec, tune_axis};
use quadlab_core::analysis::sysid::Identified;
use quadlab_core::flight::commander::Axis;
use quadlab_core::flight::estimator::complementary;
use quadlab_core::flight::mixer::Mixer;
use quadlab_core::flight::supervisor::{self, SupervisorConfig};
use quadlab_core::kinematics::dh;
use quadlab_core::kinematics::euler_rates;
use quadlab_core::kinematics::rotation::{self, EulerTrig};
use quadlab_core::model::actuator::ThrustCurve;
use quadlab_core::model::lagrange;
use quadlab_core::model::newton_euler;
use quadlab_core::model::params::{LayoutPreset, VehicleParams, VehicleSpec};
use quadlab_core::model::rig::RigParams;
use quadlab_core::sim::integrate::Integrator;

use super::control::{disturbed_hover, flight, roll_step, with_roll_gains};
use super::dynamics::integrator_error;
use super::estimation::{identify, rig_params, rig_record};
use super::helpers::{default_params, layout_params, rad_vec_to_deg, row_major};
use super::lagrange::min_eigenvalue_of_symmetric_part;
use super::linear::linear_model_outputs;
use super::loops::{cascaded_tune, lagged_roll_step, pd_figures, roll_margins, sonar_range};
use super::thrust::points_csv;
use super::types::q;
use super::types::{ExerciseFn, Quantity};
use crate::lessons::error::ComputeError;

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

fn layout_from_code(code: f64) -> Result<VehicleParams, ComputeError> {
    let name = match code {
        1.0 => "paper-eq9",
        2.0 => "plus",
        3.0 => "x",
        _ => {
            return Err(ComputeError::LayoutCode(code));
        }
    };
    layout_params(name)
}

fn speeds4(x: &[f64]) -> Result<[f64; 4], ComputeError> {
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

/// The supervisor alone (the core's `link_loss_cut_time_s`): the time [s]
/// it forces the motors to 0.
fn supervisor_cut_time(
    link_loss_s: f64,
    timeout_s: f64,
    update_period_s: f64,
) -> Result<f64, ComputeError> {
    // Bounded work: at most (3600 + 60) s / 1 ms ≈ 3.7e6 updates
    // (a link loss at 1e308 s ran for minutes).
    if !(timeout_s.is_finite()
        && timeout_s > 0.0
        && timeout_s <= 60.0
        && link_loss_s.is_finite()
        && (0.0..=3600.0).contains(&link_loss_s)
        && (1e-3..=1.0).contains(&update_period_s))
    {
        return Err(ComputeError::Invalid(
            "link_loss must be in 0..=3600 s, heartbeat_timeout in (0, 60] s and \
             update_period in 0.001..=1 s",
        ));
    }
    let config = SupervisorConfig {
        heartbeat_timeout_s: timeout_s,
        ..SupervisorConfig::default()
    };
    supervisor::link_loss_cut_time_s(config, link_loss_s, update_period_s)
        .ok_or(ComputeError::Invalid("the supervisor never tripped"))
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
                let params = VehicleParams::new(spec).map_err(ComputeError::core)?;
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
                    return Err(ComputeError::Invalid("mass must be > 0"));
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
                    return Err(ComputeError::Invalid("inertias must be > 0"));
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
                .map_err(ComputeError::core)?;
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
        name: "kinematics::dh::zyx_of_table1_in_standard_range",
        doc: "the ZYX angles of R_chain · Ry(+90°) extracted from the matrix in the standard \
              range |θ| ≤ 90° (θ = −asin r31, φ = atan2(r32, r33), ψ = atan2(r21, r11))",
        inputs: JOINTS,
        outputs: &[q("phi", "deg"), q("theta", "deg"), q("psi", "deg")],
        eval: |x| {
            let e = dh::zyx_of_table1_in_standard_range(&joints(x)?);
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
                    _ => {
                        return Err(ComputeError::Invalid(
                            "integrator must be 1 (explicit Euler) or 4 (RK4)",
                        ));
                    }
                };
                if !(*dt >= 1e-4 && *dt <= 0.1 && *duration > 0.0 && *duration <= 10.0) {
                    return Err(ComputeError::Invalid(
                        "dt must be in 1e-4..=0.1 s and duration in (0, 10] s",
                    ));
                }
                let run = integrator_error(integrator, *dt, *rate, *duration)?;
                let worst = run.errors_deg.iter().fold(0.0_f64, |m, e| m.max(*e));
                let d = rad_vec_to_deg(&run.last_rad);
                Ok(vec![d.x, d.y, d.z, worst, run.drift_pct])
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
                    return Err(ComputeError::Invalid("degree must be 1, 2, 3 or 4"));
                }
                let csv = points_csv(&[*t0, *t20, *t40, *t60, *t80, *t100]);
                let fit =
                    ThrustCurve::fit_csv(&csv, *degree as usize).map_err(ComputeError::core)?;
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
                let mix = Mixer::new(&p, ThrustCurve::example()).map_err(ComputeError::core)?;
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
                let (t, _) = tune_axis(&setup, Axis::Roll, &spec).map_err(ComputeError::core)?;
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
                    return Err(ComputeError::Stopped(why));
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
                    return Err(ComputeError::Invalid("pulse and ki_scale must be ≥ 0"));
                }
                let f = flight()?;
                let mut c = f.tuned;
                c.angle[0].ki *= *ki_scale;
                let p = if *pulse > 0.0 { Some(*pulse) } else { None };
                let (_, roll, stopped) = disturbed_hover(&f, c, *torque, p)?;
                if let Some(why) = stopped {
                    return Err(ComputeError::Stopped(why));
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
            [_, _] => Err(ComputeError::Invalid("alpha must be in [0, 1) and dt > 0")),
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
            [_, _] => Err(ComputeError::Invalid("tau must be ≥ 0 and dt > 0")),
            _ => Err(arity(2, x.len())),
        },
    },
    super::sampling::ALIAS_EXERCISE,
    super::sampling::CALIBRATION_EXERCISE,
    super::figures::FIGURE_METRICS_EXERCISE,
    super::lagrange_steps::EULER_LAGRANGE_EXERCISE,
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
                    return Err(ComputeError::Invalid("amplitude must be in (0, 10] %"));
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
                    _ => Err(ComputeError::Invalid("not a second-order model")),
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
                rig.validate().map_err(ComputeError::core)?;
                Ok(vec![rig.gravity_stiffness_n_m()])
            }
            _ => Err(arity(3, x.len())),
        },
    },
    ExerciseFn {
        name: "flight::supervisor::link_loss_cut_time_s",
        doc: "the supervisor updated every update_period on a whole tick count, armed at \
              t = 0, heartbeats at every update before link_loss: the time it cuts the motors",
        inputs: &[
            q("link_loss", "s"),
            q("heartbeat_timeout", "s"),
            q("update_period", "s"),
        ],
        outputs: &[q("motors_cut_at", "s")],
        eval: |x| match x {
            [loss, timeout, period] => Ok(vec![supervisor_cut_time(*loss, *timeout, *period)?]),
            _ => Err(arity(3, x.len())),
        },
    },
    ExerciseFn {
        name: "analysis::linear::controllability_rank",
        doc: "the default vehicle with this mass and inertia linearised about hover: \
              ∂ṗ/∂τx, ∂v̇x/∂θ, ∂v̇y/∂φ, ∂v̇z/∂T, the rank of B, of [B AB … A¹¹B] and the \
              dimension of the trim family",
        inputs: &[
            q("mass", "kg"),
            q("ixx", "kg m²"),
            q("iyy", "kg m²"),
            q("izz", "kg m²"),
        ],
        outputs: &[
            q("b_roll", "rad/(kg m²)"),
            q("a_vx_theta", "m/(s² rad)"),
            q("a_vy_phi", "m/(s² rad)"),
            q("b_vz_thrust", "1/kg"),
            q("input_rank", "1"),
            q("controllability_rank", "1"),
            q("trim_dimension", "1"),
        ],
        eval: linear_model_outputs,
    },
    ExerciseFn {
        name: "analysis::loops::pd_damping_ratio",
        doc: "the PD loop's damping ratio ζ = Kd / (2√(Kp Ixx)) and natural frequency \
              ωn = √(Kp / Ixx)",
        inputs: &[q("kp", "N m/rad"), q("kd", "N m s/rad"), q("ixx", "kg m²")],
        outputs: &[q("zeta", "1"), q("natural_frequency", "rad/s")],
        eval: pd_figures,
    },
    ExerciseFn {
        name: "analysis::loops::AxisLoop::margins",
        doc: "the default vehicle's roll loop with this PID (no derivative filter), the hold \
              of period T as a delay T/2 and a motor lag τ (0: none): crossover, phase \
              margin, phase crossover and gain margin between 0.3 and 300 rad/s",
        inputs: &[
            q("kp", "N m/rad"),
            q("ki", "N m/(rad s)"),
            q("kd", "N m s/rad"),
            q("period", "s"),
            q("lag", "s"),
        ],
        outputs: &[
            q("crossover", "rad/s"),
            q("phase_margin", "deg"),
            q("phase_crossover", "rad/s"),
            q("gain_margin", "dB"),
        ],
        eval: roll_margins,
    },
    ExerciseFn {
        name: "analysis::autotune::tune_axes",
        doc: "every axis of the default vehicle auto-tuned in cascaded mode, roll for this \
              crossover: the outer angle gain, the inner rate Kp and Ki, the outer loop's \
              phase margin and the predicted overshoot",
        inputs: &[q("crossover", "rad/s")],
        outputs: &[
            q("angle_kp", "1/s"),
            q("rate_kp", "N m s/rad"),
            q("rate_ki", "N m/rad"),
            q("outer_phase_margin", "deg"),
            q("predicted_overshoot", "%"),
        ],
        eval: cascaded_tune,
    },
    ExerciseFn {
        name: "sim::sensors::sonar::Sonar::sample",
        doc: "the noise-free HC-SR04 reading (quantized to 3 mm) at this height over flat \
              ground and this roll and pitch",
        inputs: &[q("altitude", "m"), q("phi", "deg"), q("theta", "deg")],
        outputs: &[q("range", "m")],
        eval: sonar_range,
    },
    ExerciseFn {
        name: "sim::closed_loop::ClosedLoop::set_motor_lag",
        doc: "the auto-tuned (lag-free) roll gains flown for a roll step at t = 0.5 s with a \
              first-order motor lag: overshoot, the phase margin with the lag and the \
              phase margin lost to it",
        inputs: &[q("lag", "s"), q("step", "deg")],
        outputs: &[
            q("overshoot", "%"),
            q("phase_margin", "deg"),
            q("phase_margin_lost", "deg"),
        ],
        eval: lagged_roll_step,
    },
];

fn arity(expected: usize, got: usize) -> ComputeError {
    ComputeError::Arity { expected, got }
}

fn trig(x: &[f64]) -> Result<EulerTrig, ComputeError> {
    match x {
        [phi, theta, psi] => Ok(EulerTrig::new(&Vector3::new(
            phi.to_radians(),
            theta.to_radians(),
            psi.to_radians(),
        ))),
        _ => Err(arity(3, x.len())),
    }
}

fn joints(x: &[f64]) -> Result<Vector3<f64>, ComputeError> {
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
