//! Whole-stack closed-loop runs (plant, motors, sensors, stabilizer) through
//! `quadlab-core`'s public API: the paper's Figs. 8 and 9, the auto-tuner's
//! predictions against the nonlinear runs, failsafe, the complementary
//! filter in the loop, and the rig's identification. Moved here from
//! `core/src/closed_loop.rs` so that the core keeps only its unit tests.

// Test code: a failed set-up or run should stop the test loudly, also in
// the helpers that are not `#[test]` functions themselves.
#![allow(clippy::panic)]

use quadlab_core::analysis::autotune::{AxisTune, TuneSetup, TuneSpec, tune_axes, tune_axis};
use quadlab_core::analysis::metrics::{StepMetrics, StepMetricsBuilder};
use quadlab_core::analysis::sysid::{Identified, identify_first_order, identify_second_order};
use quadlab_core::flight::commander::{Axis, Reference, ReferenceStep, SquareTarget, SquareWave};
use quadlab_core::flight::controller::{AttitudeMode, ControllerConfig};
use quadlab_core::flight::estimator::Estimator;
use quadlab_core::flight::estimator::complementary::ComplementaryFilter;
use quadlab_core::flight::stabilizer::{StabilizerConfig, default_controller_config};
use quadlab_core::flight::supervisor::{FailsafeReason, SupervisorConfig, SupervisorState};
use quadlab_core::flight::types::{FlightMode, Setpoint};
use quadlab_core::model::actuator::ThrustCurve;
use quadlab_core::model::newton_euler::Dynamics;
use quadlab_core::model::params::VehicleParams;
use quadlab_core::model::rig::{RigModel, RigParams};
use quadlab_core::nalgebra::Vector3;
use quadlab_core::sim::closed_loop::{
    ClosedLoop, ClosedLoopConfig, ClosedLoopError, Plant, SensorMode,
};
use quadlab_core::sim::disturbance::{Disturbance, Profile};
use quadlab_core::sim::sensors::imu::ImuConfig;
use quadlab_core::sim::sensors::sonar::SonarConfig;
use quadlab_core::sim::{ModelKind, hover_state};

fn tuned(mode: AttitudeMode) -> (ControllerConfig, [Option<AxisTune>; 4]) {
    let params = VehicleParams::default();
    let plant = Plant::Free(ModelKind::NewtonEuler.build(params));
    let x0 = hover_state(&params, Vector3::new(0.0, 0.0, 1.0));
    let curve = ThrustCurve::example();
    let mut base = default_controller_config(&params, &curve);
    base.mode = mode;
    let Ok(xv) = plant.vector_from_state(&x0) else {
        panic!()
    };
    let Ok(setup) = TuneSetup::hover(&plant, &params, curve, &xv, 0.01, None, base) else {
        panic!()
    };
    let mut out = [None; 4];
    let axes = Axis::ALL.map(|a| (a, TuneSpec::default_for(a)));
    match tune_axes(&setup, &axes, &mut out) {
        Ok(c) => (c, out),
        Err(e) => panic!("{e}"),
    }
}

struct Run {
    sim: ClosedLoop,
}

/// Hold level at 1 m, then step roll by [`STEP`] at t = 0.5 s.
fn roll_step_reference() -> Reference {
    let mut reference = Reference::hold(Setpoint {
        euler_rad: Vector3::zeros(),
        altitude_m: 1.0,
        mode: FlightMode::Stabilize,
    });
    reference.add_step(ReferenceStep {
        t_s: 0.5,
        axis: Axis::Roll,
        value: STEP,
    });
    reference
}

/// The paper's 10 ms control period with `controller`.
fn stabilizer_at_100_hz(controller: ControllerConfig) -> StabilizerConfig {
    StabilizerConfig {
        control_period_s: 0.01,
        controller,
        supervisor: SupervisorConfig::default(),
    }
}

fn run(cfg: ControllerConfig, estimator: Estimator, loop_cfg: ClosedLoopConfig) -> Run {
    let params = VehicleParams::default();
    let plant = Plant::Free(ModelKind::NewtonEuler.build(params));
    let x0 = hover_state(&params, Vector3::new(0.0, 0.0, 1.0));
    let reference = roll_step_reference();
    let stab = stabilizer_at_100_hz(cfg);
    match ClosedLoop::new(
        plant,
        params,
        ThrustCurve::example(),
        stab,
        estimator,
        reference,
        loop_cfg,
        &x0,
    ) {
        Ok(sim) => Run { sim },
        Err(e) => panic!("{e}"),
    }
}

const STEP: f64 = 10.0 * core::f64::consts::PI / 180.0;

/// Roll metrics for the step at 0.5 s, measured over windows.
fn roll_step(
    r: &mut Run,
    duration_s: f64,
    windows: &mut [(f64, StepMetricsBuilder)],
) -> StepMetrics {
    let mut m = StepMetricsBuilder::new(0.5, 0.0, STEP);
    while r.sim.time_s() < duration_s - 1e-9 {
        if let Err(e) = r.sim.step() {
            panic!("{e}")
        }
        let (t, phi) = (r.sim.time_s(), r.sim.state().euler.x);
        m.push(t, phi);
        for (end, w) in windows.iter_mut() {
            if t < *end {
                w.push(t, phi);
            }
        }
    }
    m.finish()
}

/// The paper's Fig. 8: a 10° roll step with auto-tuned PIDs. Acceptance:
/// overshoot ≤ 10 %, 2 % settling within the prediction and ≤ 3 s, final
/// error ≤ 2 % of the step.
#[test]
fn fig8_roll_step_meets_the_acceptance() {
    for mode in [AttitudeMode::Angle, AttitudeMode::Cascaded] {
        let (cfg, tunes) = tuned(mode);
        let Some(roll) = tunes[0] else { panic!() };
        let mut r = run(cfg, Estimator::Ideal, ClosedLoopConfig::default());
        let m = roll_step(&mut r, 5.5, &mut []);
        println!("{mode:?}: nonlinear {m:?}\n  tuned {roll:?}");
        let Some(settling) = m.settling_time_s else {
            panic!("{mode:?}: not settled")
        };
        let Some(predicted) = roll.predicted.settling_time_s else {
            panic!()
        };
        assert!(m.overshoot_pct <= 10.0, "{mode:?}: {m:?}");
        // The prediction is sampled at the 10 ms control ticks, the
        // nonlinear run at 1 ms: allow one tick.
        assert!(
            settling <= predicted + 0.01,
            "{mode:?}: {settling} vs {predicted}"
        );
        assert!(settling <= 3.0);
        assert!(m.steady_state_error_pct.abs() <= 2.0, "{mode:?}: {m:?}");
        // And the linear prediction agrees with the nonlinear run: the
        // 10° step is small, so overshoot within 1 point, settling within 5 %.
        // (The prediction samples at 10 ms ticks and can miss the peak of
        // the fast cascaded response by about a point: allow 1.5.)
        assert!(
            (m.overshoot_pct - roll.predicted.overshoot_pct).abs() < 1.5,
            "{mode:?}"
        );
        assert!((settling - predicted).abs() <= 0.05 * predicted + 0.01);
        assert_eq!(r.sim.stabilizer().stats().n_clamped_commands, 0);
    }
}

#[test]
fn tuned_loops_meet_their_targets_on_the_linear_model() {
    let (_, tunes) = tuned(AttitudeMode::Angle);
    for t in tunes.iter().flatten() {
        let spec = TuneSpec::default_for(t.axis);
        let name = t.axis.name();
        assert!(
            (t.crossover_rad_s / spec.crossover_rad_s - 1.0).abs() < 0.1,
            "{name}: {t:?}"
        );
        assert!(
            (t.phase_margin_deg / spec.phase_margin_deg - 1.0).abs() < 0.1,
            "{name}: {t:?}"
        );
        assert!(t.gain_margin_db.is_none_or(|g| g > 6.0), "{name}: {t:?}");
        assert!(
            t.bandwidth_rad_s.is_some_and(|b| b > spec.crossover_rad_s),
            "{name}"
        );
        assert!(
            t.predicted.overshoot_pct <= 5.0 && t.predicted.settling_time_s.is_some(),
            "{name}: {t:?}"
        );
    }
    // Cascaded: the outer crossover is met; the P outer loop has more
    // phase margin than asked.
    let (_, tunes) = tuned(AttitudeMode::Cascaded);
    for t in tunes.iter().flatten() {
        let spec = TuneSpec::default_for(t.axis);
        assert!(
            (t.crossover_rad_s / spec.crossover_rad_s - 1.0).abs() < 0.1,
            "{t:?}"
        );
        assert!(t.phase_margin_deg >= 0.9 * spec.phase_margin_deg, "{t:?}");
    }
}

/// The paper's Fig. 9: the same step with perturbed forces and torques.
#[test]
fn fig9_recovers_after_each_disturbance() {
    let (cfg, _) = tuned(AttitudeMode::Angle);
    let mut loop_cfg = ClosedLoopConfig::default();
    let x = Vector3::new(1.0, 0.0, 0.0);
    let y = Vector3::new(0.0, 1.0, 0.0);
    let ds = &mut loop_cfg.disturbances;
    // A torque kick, a lasting torque, and a lasting sideways gust.
    assert!(ds.add(Disturbance {
        profile: Profile::Impulse {
            t_s: 3.0,
            duration_s: 0.05
        },
        force_in_world_n: Vector3::zeros(),
        torque_in_body_n_m: x * 0.05
    }));
    assert!(ds.add(Disturbance {
        profile: Profile::Step { t_s: 9.0 },
        force_in_world_n: Vector3::zeros(),
        torque_in_body_n_m: x * -0.003
    }));
    assert!(ds.add(Disturbance {
        profile: Profile::Step { t_s: 15.0 },
        force_in_world_n: y * 0.5,
        torque_in_body_n_m: Vector3::zeros()
    }));
    let mut r = run(cfg, Estimator::Ideal, loop_cfg);
    let mut windows =
        [3.0, 9.0, 15.0].map(|t| (t + 6.0 - 1e-9, StepMetricsBuilder::new(t, 0.0, STEP)));
    let m = roll_step(&mut r, 21.0, &mut windows);
    for (end, w) in windows {
        let wm = w.finish();
        println!("window ending {end:.1}: {wm:?}");
        // Back inside the 2 % band before the next disturbance.
        assert!(
            wm.settling_time_s.is_some_and(|s| s < 6.0),
            "window ending {end}: {wm:?}"
        );
    }
    assert!(m.steady_state_error_pct.abs() <= 2.0, "{m:?}");
}

#[test]
fn unstable_gains_report_divergence_not_nan() {
    let (mut cfg, _) = tuned(AttitudeMode::Angle);
    cfg.angle[0].kp = -0.05;
    let mut r = run(cfg, Estimator::Ideal, ClosedLoopConfig::default());
    let mut err = None;
    for _ in 0..20_000 {
        if let Err(e) = r.sim.step() {
            err = Some(e);
            break;
        }
    }
    let Some(ClosedLoopError::Diverged {
        t_s,
        variable,
        value,
        limit,
    }) = err
    else {
        panic!("{err:?}")
    };
    assert_eq!(variable, "phi");
    assert!(value.is_finite() && value.abs() > limit, "{value} {limit}");
    assert!(t_s > 0.5 && t_s < 20.0);
    let s = r.sim.state();
    assert!(
        s.euler
            .iter()
            .chain(s.body_rates.iter())
            .all(|v| v.is_finite())
    );
}

#[test]
fn clamping_is_counted_and_failsafe_stops_the_motors() {
    // Huge gains: the mixer saturates and the unconstrained commands fall outside 0–100.
    let (mut cfg, _) = tuned(AttitudeMode::Angle);
    cfg.angle[0].kp *= 100.0;
    let mut r = run(cfg, Estimator::Ideal, ClosedLoopConfig::default());
    for _ in 0..700 {
        if r.sim.step().is_err() {
            break;
        }
    }
    let stats = *r.sim.stabilizer().stats();
    assert!(
        stats.n_clamped_commands > 0 && stats.n_saturated_ticks > 0,
        "{stats:?}"
    );
    assert!(
        r.sim
            .stabilizer()
            .commands()
            .commands_pct
            .iter()
            .all(|u| (0.0..=100.0).contains(u))
    );
    // Link lost at 1 s: failsafe 1 s later, motors 0.
    let (cfg, _) = tuned(AttitudeMode::Angle);
    let mut r = run(
        cfg,
        Estimator::Ideal,
        ClosedLoopConfig {
            link_loss_at_s: Some(1.0),
            ..Default::default()
        },
    );
    while r.sim.time_s() < 2.5 {
        if let Err(e) = r.sim.step() {
            panic!("{e}");
        }
    }
    assert_eq!(
        r.sim.stabilizer().supervisor_state(),
        SupervisorState::Failsafe(FailsafeReason::LinkLost)
    );
    assert_eq!(r.sim.stabilizer().commands().commands_pct, [0.0; 4]);
    assert_eq!(r.sim.motors().rotor_speeds_rad_s(), [0.0; 4]);
}

/// Runs `plant` through the 10° roll step (0.5 s) with simulated sensors
/// and the complementary filter of blend `alpha`; returns the RMS and
/// max of |φ_est − φ| \[rad\] after 0.5 s.
fn estimation_error(plant: Plant, cfg: ControllerConfig, alpha: f64, seed: u64) -> (f64, f64) {
    let params = VehicleParams::default();
    let x0 = hover_state(&params, Vector3::new(0.0, 0.0, 1.0));
    let reference = roll_step_reference();
    let stab = stabilizer_at_100_hz(cfg);
    let sensors = SensorMode::Simulated {
        imu: ImuConfig::default(),
        sonar: SonarConfig::default(),
        seed,
    };
    let est = Estimator::Complementary(ComplementaryFilter::new(alpha, 9.81));
    let loop_cfg = ClosedLoopConfig {
        sensors,
        ..Default::default()
    };
    let Ok(mut sim) = ClosedLoop::new(
        plant,
        params,
        ThrustCurve::example(),
        stab,
        est,
        reference,
        loop_cfg,
        &x0,
    ) else {
        panic!()
    };
    let (mut sum2, mut max, mut n) = (0.0, 0.0_f64, 0);
    while sim.time_s() < 5.5 {
        if let Err(e) = sim.step() {
            panic!("{e}")
        }
        if sim.n_steps() % 10 == 1 && sim.time_s() > 0.5 {
            let e = sim.stabilizer().estimate().euler_rad.x - sim.state().euler.x;
            sum2 += e * e;
            max = max.max(e.abs());
            n += 1;
        }
    }
    ((sum2 / n as f64).sqrt(), max)
}

/// The complementary filter's error in closed loop, quantified. On the
/// single-axis rig (where the paper used it) the accelerometer sees
/// gravity only and the filter is accurate. In free flight a quadcopter's
/// accelerometer reads mostly thrust (along body z) whatever the tilt —
/// only drag makes it sense a sideways acceleration — so the filter pulls
/// the estimate towards level while the vehicle holds a roll, and the
/// error is large: a known limit of accelerometer tilt on multirotors.
#[test]
fn complementary_filter_error_in_closed_loop_is_quantified() {
    let params = VehicleParams::default();
    let rig = RigModel {
        vehicle: params,
        rig: RigParams::for_vehicle(&params),
    };
    let (cfg, _) = tuned(AttitudeMode::Angle);
    let mut prev: Option<(f64, f64)> = None;
    for alpha in [0.9, 0.98, 0.995] {
        let (rms, max) = estimation_error(Plant::Rig(rig), cfg, alpha, 42);
        let (free_rms, free_max) = estimation_error(
            Plant::Free(ModelKind::NewtonEuler.build(params)),
            cfg,
            alpha,
            42,
        );
        println!(
            "alpha {alpha}: rig RMS {:.3} deg max {:.3} deg; free flight RMS {:.2} deg max {:.2} deg",
            rms.to_degrees(),
            max.to_degrees(),
            free_rms.to_degrees(),
            free_max.to_degrees()
        );
        if alpha == 0.98 {
            // Measured on the rig: RMS 0.1–0.2°, bounded by the noise and the bias·τ term.
            assert!(
                rms.to_degrees() < 0.5 && max.to_degrees() < 1.5,
                "{rms} {max}"
            );
            // Free flight: degrees of error (measured about 8° RMS).
            assert!(free_rms.to_degrees() > 2.0, "{free_rms}");
        }
        // The trade-off across α: trusting the gyro longer (larger τ)
        // lets the residual bias and its random walk build up (rig error
        // grows), but resists the misleading accelerometer (free-flight
        // error shrinks).
        if let Some((rig_prev, free_prev)) = prev {
            assert!(rms > rig_prev && free_rms < free_prev, "alpha {alpha}");
        }
        prev = Some((rms, free_rms));
    }
}

/// Records a square-wave run of the rig: (u3 − u1 \[%\], φ \[rad\], p [rad/s])
/// at every 10 ms tick for 20 s.
fn rig_square_wave(
    com_offset_m: f64,
    amplitude_pct: f64,
) -> ([f64; 2000], [f64; 2000], [f64; 2000], RigParams) {
    let params = VehicleParams::default();
    let rig = RigParams {
        com_offset_m,
        ..RigParams::for_vehicle(&params)
    };
    let plant = Plant::Rig(RigModel {
        vehicle: params,
        rig,
    });
    let mut reference = Reference::hold(Setpoint::default());
    reference.square_wave = Some(SquareWave {
        target: SquareTarget::MotorPair {
            plus: 2,
            minus: 0,
            base_pct: 50.0,
        },
        amplitude: amplitude_pct,
        period_s: 1.0,
        start_s: 0.0,
    });
    let curve = ThrustCurve::example();
    let stab = StabilizerConfig {
        control_period_s: 0.01,
        controller: default_controller_config(&params, &curve),
        supervisor: SupervisorConfig::default(),
    };
    let x0 = hover_state(&params, Vector3::zeros());
    let Ok(mut sim) = ClosedLoop::new(
        plant,
        params,
        curve,
        stab,
        Estimator::Ideal,
        reference,
        ClosedLoopConfig::default(),
        &x0,
    ) else {
        panic!()
    };
    let (mut u, mut phi, mut p) = ([0.0; 2000], [0.0; 2000], [0.0; 2000]);
    for k in 0..2000 {
        let c = sim.stabilizer().commands().commands_pct;
        u[k] = c[2] - c[0];
        phi[k] = sim.state().euler.x;
        p[k] = sim.state().body_rates.x;
        for _ in 0..10 {
            if let Err(e) = sim.step() {
                panic!("{e}")
            }
        }
    }
    (u, phi, p, rig)
}

/// Torque per % of (u3 − u1) at base 50 %: L dT/du (paper-eq9 layout,
/// τx = L (T3 − T1); exact for the quadratic curve, symmetric swing).
fn torque_per_pct() -> f64 {
    VehicleParams::default().arm_length_m() * ThrustCurve::example().slope_n_per_pct(50.0)
}

/// The square-wave identification: fitted parameters within 10 % of the
/// simulated truth; the NRMSE on the held-out last 6 s is reported.
#[test]
fn square_wave_identification_recovers_the_rig() {
    let (u, phi, _, rig) = rig_square_wave(0.1, 1.0);
    let fit_n = 1400;
    let Ok(m) = identify_second_order(&u[..fit_n], &phi[..fit_n], 0.01) else {
        panic!()
    };
    let k = rig.gravity_stiffness_n_m();
    // The inertia about the pivot, Ixx + m d² (parallel-axis theorem).
    let i = rig.com_inertia_kg_m2 + rig.mass_kg * 0.1 * 0.1;
    let wn = (k / i).sqrt();
    let zeta = rig.viscous_friction_n_m_s / (2.0 * (k * i).sqrt());
    let gain = torque_per_pct() / k;
    let nrmse = Identified::SecondOrder(m).nrmse(&u, &phi, fit_n..2000);
    println!("second order: {m:?}; truth wn {wn} zeta {zeta} gain {gain}; held-out NRMSE {nrmse}");
    assert!((m.natural_frequency_rad_s / wn - 1.0).abs() < 0.1);
    assert!((m.damping_ratio / zeta - 1.0).abs() < 0.1);
    assert!((m.gain / gain - 1.0).abs() < 0.1);
    // sin φ ≈ φ at a few degrees: the held-out prediction is close.
    assert!(nrmse < 0.1, "{nrmse}");
    // Without the offset the rate is first order: T = I/c, K = G/c.
    let (u, _, p, rig) = rig_square_wave(0.0, 0.2);
    let Ok(m) = identify_first_order(&u[..fit_n], &p[..fit_n], 0.01) else {
        panic!()
    };
    let tau = rig.com_inertia_kg_m2 / rig.viscous_friction_n_m_s;
    let gain = torque_per_pct() / rig.viscous_friction_n_m_s;
    let nrmse = Identified::FirstOrder(m).nrmse(&u, &p, fit_n..2000);
    println!("first order: {m:?}; truth T {tau} K {gain}; held-out NRMSE {nrmse}");
    assert!((m.time_constant_s / tau - 1.0).abs() < 0.1);
    assert!((m.gain / gain - 1.0).abs() < 0.1);
    assert!(m.delay_s <= 0.01);
    assert!(nrmse < 0.1, "{nrmse}");
}

/// With a motor lag the tuner includes it (first-order input lag in the
/// frequency response and the prediction), and the nonlinear run agrees.
#[test]
fn motor_lag_is_tuned_for_and_the_prediction_holds() {
    let params = VehicleParams::default();
    let plant = Plant::Free(ModelKind::NewtonEuler.build(params));
    let x0 = hover_state(&params, Vector3::new(0.0, 0.0, 1.0));
    let curve = ThrustCurve::example();
    let base = default_controller_config(&params, &curve);
    let Ok(xv) = plant.vector_from_state(&x0) else {
        panic!()
    };
    // 20 ms: a small motor. (At 50 ms and 6 rad/s the PID must add 78° of
    // lead; the design meets its margins but overshoots 34 %: lower the
    // crossover there. Prediction and nonlinear run agree either way.)
    let lag = Some(0.02);
    let Ok(setup) = TuneSetup::hover(&plant, &params, curve, &xv, 0.01, lag, base) else {
        panic!()
    };
    let mut out = [None; 4];
    let axes = Axis::ALL.map(|a| (a, TuneSpec::default_for(a)));
    let Ok(cfg) = tune_axes(&setup, &axes, &mut out) else {
        panic!()
    };
    let Some(roll) = out[0] else { panic!() };
    assert!((roll.phase_margin_deg - 60.0).abs() < 6.0, "{roll:?}");
    let mut r = run(
        cfg,
        Estimator::Ideal,
        ClosedLoopConfig {
            motor_lag_s: lag,
            ..Default::default()
        },
    );
    let m = roll_step(&mut r, 5.5, &mut []);
    let (Some(s), Some(p)) = (m.settling_time_s, roll.predicted.settling_time_s) else {
        panic!("{m:?}")
    };
    // Same tolerances as Fig. 8: one tick of sampling, 5 %.
    assert!((s - p).abs() <= 0.05 * p + 0.01, "{s} vs {p}");
    assert!(
        (m.overshoot_pct - roll.predicted.overshoot_pct).abs() < 1.0,
        "{m:?} {roll:?}"
    );
}

/// The rig (a stiff plant: its pendulum makes |L| dip below 1 at low
/// frequency) is tuned to its targets too.
#[test]
fn rig_roll_is_tuned_to_its_targets() {
    let params = VehicleParams::default();
    let rig = RigParams {
        com_offset_m: 0.02,
        ..RigParams::for_vehicle(&params)
    };
    let plant = Plant::Rig(RigModel {
        vehicle: params,
        rig,
    });
    let x0 = hover_state(&params, Vector3::zeros());
    let curve = ThrustCurve::example();
    let base = default_controller_config(&params, &curve);
    let Ok(xv) = plant.vector_from_state(&x0) else {
        panic!()
    };
    let Ok(setup) = TuneSetup::hover(&plant, &params, curve, &xv, 0.01, None, base) else {
        panic!()
    };
    let spec = TuneSpec::default_for(Axis::Roll);
    let Ok((t, _)) = tune_axis(&setup, Axis::Roll, &spec) else {
        panic!()
    };
    assert!(
        (t.crossover_rad_s / spec.crossover_rad_s - 1.0).abs() < 0.1,
        "{t:?}"
    );
    assert!(
        (t.phase_margin_deg / spec.phase_margin_deg - 1.0).abs() < 0.1,
        "{t:?}"
    );
    // Pitch has no dynamics on the rig: a clear error, not a NaN gain.
    let pitch = tune_axis(&setup, Axis::Pitch, &TuneSpec::default_for(Axis::Pitch));
    assert!(pitch.is_err(), "{pitch:?}");
}

/// Hover with the simulated IMU and HC-SR04 through the complementary
/// filter's altitude blend: from 0.8 m up to the 1 m reference.
#[test]
fn hover_with_simulated_sensors_holds_altitude() {
    let params = VehicleParams::default();
    let plant = Plant::Free(ModelKind::NewtonEuler.build(params));
    let x0 = hover_state(&params, Vector3::new(0.0, 0.0, 0.8));
    let (cfg, _) = tuned(AttitudeMode::Angle);
    let reference = Reference::hold(Setpoint {
        euler_rad: Vector3::zeros(),
        altitude_m: 1.0,
        mode: FlightMode::Stabilize,
    });
    let stab = stabilizer_at_100_hz(cfg);
    let sensors = SensorMode::Simulated {
        imu: ImuConfig::default(),
        sonar: SonarConfig::default(),
        seed: 7,
    };
    let est = Estimator::Complementary(ComplementaryFilter::new(0.98, 9.81));
    let Ok(mut sim) = ClosedLoop::new(
        plant,
        params,
        ThrustCurve::example(),
        stab,
        est,
        reference,
        ClosedLoopConfig {
            sensors,
            ..Default::default()
        },
        &x0,
    ) else {
        panic!()
    };
    while sim.time_s() < 8.0 {
        if let Err(e) = sim.step() {
            panic!("{e}")
        }
    }
    let s = sim.state();
    // Sonar noise 3 mm, 3 mm steps, bias drift: within 2 cm and 1°.
    assert!((s.position.z - 1.0).abs() < 0.02, "{}", s.position.z);
    assert!(
        s.euler.x.abs() < 0.0175 && s.euler.y.abs() < 0.0175,
        "{:?}",
        s.euler
    );
}
