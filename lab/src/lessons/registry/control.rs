//! The flight stack: PID steps, disturbance rejection and the supervisor's
//! connection check (lessons 13–17).

use std::sync::OnceLock;

use nalgebra::Vector3;
use quadlab_core::analysis::autotune::{TuneSetup, TuneSpec, tune_axes, tune_axis};
use quadlab_core::analysis::metrics::{StepMetrics, StepMetricsBuilder};
use quadlab_core::flight::commander::{Axis, Reference, ReferenceStep};
use quadlab_core::flight::controller::ControllerConfig;
use quadlab_core::flight::controller::pid::PidGains;
use quadlab_core::flight::estimator::Estimator;
use quadlab_core::flight::stabilizer::{StabilizerConfig, default_controller_config};
use quadlab_core::flight::supervisor::{SupervisorConfig, SupervisorState};
use quadlab_core::flight::types::{FlightMode, Setpoint};
use quadlab_core::model::actuator::ThrustCurve;
use quadlab_core::model::newton_euler::Dynamics;
use quadlab_core::model::params::VehicleParams;
use quadlab_core::model::state::State;
use quadlab_core::sim::closed_loop::{ClosedLoop, ClosedLoopConfig, Plant};
use quadlab_core::sim::disturbance::{Disturbance, Disturbances, Profile};
use quadlab_core::sim::{ModelKind, hover_state};

use super::helpers::{
    Stopped, default_params, plot, series, step_metric_items, text, value, view_ending_with,
};
use crate::lessons::error::ComputeError;
use crate::lessons::view::{WidgetInputs, WidgetView};

// Lessons 13–17: the flight stack.

/// The default vehicle hovering at 1 m with every axis auto-tuned; tuned
/// once and kept, since it does not depend on any widget input.
#[derive(Clone, Copy, Debug)]
pub(super) struct Flight {
    params: VehicleParams,
    plant: Plant,
    x0: State,
    pub(super) setup: TuneSetup,
    pub(super) tuned: ControllerConfig,
}

pub(super) fn flight() -> Result<Flight, ComputeError> {
    static FLIGHT: OnceLock<Result<Flight, ComputeError>> = OnceLock::new();
    FLIGHT
        .get_or_init(|| {
            let params = default_params()?;
            let plant = Plant::Free(ModelKind::NewtonEuler.build(params));
            let x0 = hover_state(&params, Vector3::new(0.0, 0.0, 1.0));
            let curve = ThrustCurve::example();
            let base = default_controller_config(&params, &curve);
            let xv = plant.vector_from_state(&x0).map_err(ComputeError::core)?;
            let setup = TuneSetup::hover(&plant, &params, curve, &xv, 0.01, None, base)
                .map_err(ComputeError::core)?;
            let mut reports = [None; 4];
            let tuned = tune_axes(
                &setup,
                &Axis::ALL.map(|a| (a, TuneSpec::default_for(a))),
                &mut reports,
            )
            .map_err(ComputeError::core)?;
            Ok(Flight {
                params,
                plant,
                x0,
                setup,
                tuned,
            })
        })
        .clone()
}

fn hover_reference(f: &Flight) -> Reference {
    Reference::hold(Setpoint {
        euler_rad: Vector3::zeros(),
        altitude_m: f.x0.position.z,
        mode: FlightMode::Stabilize,
    })
}

/// Runs the closed loop for `duration_s`, calling `tick` at every control
/// tick (t = 0 included); returns why it stopped early, if it did.
pub(super) fn fly(
    mut sim: ClosedLoop,
    duration_s: f64,
    mut tick: impl FnMut(&ClosedLoop),
) -> Option<String> {
    let per_tick = u64::from(sim.config().control_period_steps);
    let n = (duration_s / sim.dt_s()).round() as u64;
    tick(&sim);
    for k in 1..=n {
        if let Err(e) = sim.step() {
            return Some(format!("the run stopped at t = {:.3} s: {e}", sim.time_s()));
        }
        if k % per_tick == 0 {
            tick(&sim);
        }
    }
    None
}

fn closed_loop(
    f: &Flight,
    controller: ControllerConfig,
    supervisor: SupervisorConfig,
    reference: Reference,
    config: ClosedLoopConfig,
) -> Result<ClosedLoop, ComputeError> {
    ClosedLoop::new(
        f.plant,
        f.params,
        ThrustCurve::example(),
        StabilizerConfig {
            control_period_s: 0.01,
            controller,
            supervisor,
        },
        Estimator::Ideal,
        reference,
        config,
        &f.x0,
    )
    .map_err(ComputeError::core)
}

/// A roll step of `step_rad` at t = 0.5 s flown for 3 s with `controller`:
/// (t, roll [deg]) at each tick, the step metrics, and why it stopped early.
pub(super) fn roll_step(
    f: &Flight,
    controller: ControllerConfig,
    step_rad: f64,
) -> Result<(Vec<f64>, Vec<f64>, StepMetrics, Stopped), ComputeError> {
    let mut reference = hover_reference(f);
    reference.add_step(ReferenceStep {
        t_s: 0.5,
        axis: Axis::Roll,
        value: step_rad,
    });
    let sim = closed_loop(
        f,
        controller,
        SupervisorConfig::default(),
        reference,
        ClosedLoopConfig::default(),
    )?;
    let mut metrics = StepMetricsBuilder::new(0.5, 0.0, step_rad);
    let (mut t, mut roll) = (vec![], vec![]);
    let stopped = fly(sim, 3.0, |s| {
        let phi = s.state().euler.x;
        metrics.push(s.time_s(), phi);
        t.push(s.time_s());
        roll.push(phi.to_degrees());
    });
    Ok((t, roll, metrics.finish(), stopped))
}

pub(super) fn with_roll_gains(
    base: &ControllerConfig,
    kp: f64,
    ki: f64,
    kd: f64,
) -> ControllerConfig {
    let mut c = *base;
    c.angle[0] = PidGains {
        kp,
        ki,
        kd,
        ..PidGains::default()
    };
    c
}

pub(super) fn pid_step(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let f = flight()?;
    let step = i.number("step")?.to_radians();
    let mut spec = TuneSpec::default_for(Axis::Roll);
    spec.crossover_rad_s = i.number("crossover")?;
    let mut setup = f.setup;
    setup.base = f.tuned;
    let (report, tuned) = tune_axis(&setup, Axis::Roll, &spec).map_err(ComputeError::core)?;
    let mine = with_roll_gains(&f.tuned, i.number("kp")?, i.number("ki")?, i.number("kd")?);
    let (t, roll_mine, m_mine, stop_mine) = roll_step(&f, mine, step)?;
    let (_, roll_tuned, m_tuned, stop_tuned) = roll_step(&f, tuned, step)?;
    let reference: Vec<f64> = t
        .iter()
        .map(|s| if *s >= 0.5 { step.to_degrees() } else { 0.0 })
        .collect();
    let g = report.gains;
    let mut items = vec![plot(
        "roll step: your gains against the auto-tuned ones",
        "time",
        "s",
        "deg",
        t,
        vec![
            series("your gains", roll_mine),
            series("auto-tuned", roll_tuned),
            series("reference", reference),
        ],
    )];
    items.extend(step_metric_items(
        "your gains",
        &m_mine,
        "not settled within 2 % after 2.5 s",
    ));
    items.extend(step_metric_items(
        "auto-tuned",
        &m_tuned,
        "not settled within 2 % after 2.5 s",
    ));
    items.extend([
        value("auto-tuned Kp", g.kp, "N m/rad"),
        value("auto-tuned Ki", g.ki, "N m/(rad s)"),
        value("auto-tuned Kd", g.kd, "N m s/rad"),
        value("achieved crossover", report.crossover_rad_s, "rad/s"),
        value("achieved phase margin", report.phase_margin_deg, "deg"),
    ]);
    if let Some(gm) = report.gain_margin_db {
        items.push(value("gain margin", gm, "dB"));
    }
    Ok(view_ending_with(items, [stop_mine, stop_tuned]))
}

/// Roll [deg] at each tick over 4 s of hover with a roll-torque disturbance
/// at t = 1 s (`duration_s` of 0: a step), for `controller`.
pub(super) fn disturbed_hover(
    f: &Flight,
    controller: ControllerConfig,
    torque_n_m: f64,
    pulse_s: Option<f64>,
) -> Result<(Vec<f64>, Vec<f64>, Stopped), ComputeError> {
    let mut disturbances = Disturbances::none();
    disturbances.add(Disturbance {
        profile: match pulse_s {
            Some(duration_s) => Profile::Impulse {
                t_s: 1.0,
                duration_s,
            },
            None => Profile::Step { t_s: 1.0 },
        },
        force_in_world_n: Vector3::zeros(),
        torque_in_body_n_m: Vector3::new(torque_n_m, 0.0, 0.0),
    });
    let config = ClosedLoopConfig {
        disturbances,
        ..ClosedLoopConfig::default()
    };
    let sim = closed_loop(
        f,
        controller,
        SupervisorConfig::default(),
        hover_reference(f),
        config,
    )?;
    let (mut t, mut roll) = (vec![], vec![]);
    let stopped = fly(sim, 4.0, |s| {
        t.push(s.time_s());
        roll.push(s.state().euler.x.to_degrees());
    });
    Ok((t, roll, stopped))
}

pub(super) fn disturbance_rejection(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let f = flight()?;
    let torque = i.number("torque")?;
    let pulse = match i.choice("kind")? {
        "impulse" => Some(0.1),
        _ => None,
    };
    let mut no_integral = f.tuned;
    no_integral.angle[0].ki = 0.0;
    let (t, with_i, stop_a) = disturbed_hover(&f, f.tuned, torque, pulse)?;
    let (_, without_i, stop_b) = disturbed_hover(&f, no_integral, torque, pulse)?;
    let peak = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let last = |v: &[f64]| v.last().copied().unwrap_or(0.0);
    let items = vec![
        plot(
            "roll under the disturbance torque (from t = 1 s)",
            "time",
            "s",
            "deg",
            t,
            vec![
                series("auto-tuned PID", with_i.clone()),
                series("same, Ki = 0", without_i.clone()),
            ],
        ),
        value("auto-tuned roll Kp", f.tuned.angle[0].kp, "N m/rad"),
        value("auto-tuned roll Ki", f.tuned.angle[0].ki, "N m/(rad s)"),
        value("largest roll deviation, PID", peak(&with_i), "deg"),
        value("largest roll deviation, Ki = 0", peak(&without_i), "deg"),
        value("roll at t = 4 s, PID", last(&with_i), "deg"),
        value("roll at t = 4 s, Ki = 0", last(&without_i), "deg"),
        value(
            "roll-torque limit of the controller",
            f.tuned.max_torque_n_m[0],
            "N m",
        ),
    ];
    Ok(view_ending_with(items, [stop_a, stop_b]))
}

pub(super) fn connection_check(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let f = flight()?;
    let loss = i.number("link_loss")?;
    let timeout = i.number("timeout")?;
    let supervisor = SupervisorConfig {
        heartbeat_timeout_s: timeout,
        ..SupervisorConfig::default()
    };
    let config = ClosedLoopConfig {
        link_loss_at_s: Some(loss),
        ..ClosedLoopConfig::default()
    };
    let sim = closed_loop(&f, f.tuned, supervisor, hover_reference(&f), config)?;
    let (mut t, mut command, mut allowed, mut altitude) = (vec![], vec![], vec![], vec![]);
    let mut cut_at = None;
    let stopped = fly(sim, loss + timeout + 1.5, |s| {
        let st = s.stabilizer();
        let armed = st.supervisor_state() == SupervisorState::Armed;
        if cut_at.is_none() && matches!(st.supervisor_state(), SupervisorState::Failsafe(_)) {
            cut_at = Some(s.time_s());
        }
        t.push(s.time_s());
        command.push(st.commands().commands_pct.iter().sum::<f64>() / 4.0);
        allowed.push(if armed { 100.0 } else { 0.0 });
        altitude.push(s.state().position.z);
    });
    let mut items = vec![];
    match cut_at {
        Some(at) => {
            items.push(value("motors cut at", at, "s"));
            items.push(value("after the heartbeats stopped", at - loss, "s"));
        }
        None => items.push(text("the supervisor never cut the motors in this run")),
    }
    items.extend([
        value(
            "altitude at the end (the model has no ground)",
            altitude.last().copied().unwrap_or(0.0),
            "m",
        ),
        plot(
            "motor commands and the supervisor",
            "time",
            "s",
            "%",
            t.clone(),
            vec![
                series("mean motor command", command),
                series("motors allowed (100 = yes)", allowed),
            ],
        ),
        plot("altitude", "time", "s", "m", t, vec![series("z", altitude)]),
        text(format!(
            "Heartbeats stop at {loss:.2} s; the supervisor, checked every 10 ms tick here, \
             trips when none has arrived for more than {timeout:.2} s and forces every \
             command to 0 until a disarm."
        )),
    ]);
    Ok(view_ending_with(items, [stopped]))
}
