//! Loop analysis, the cascade, the altitude loop and motor lag (lessons
//! 19–21): Bode plots and margins from `analysis::loops`, the auto-tuner's
//! steps from `analysis::autotune`, and closed-loop runs of the full
//! simulator.

use nalgebra::Vector3;
use quadlab_core::analysis::autotune::{
    AxisTune, TuneSetup, TuneSpec, controller_at_crossover, tune_axes, tune_axis,
};
use quadlab_core::analysis::loops::{
    AxisLoop, C64, LoopMargins, bode_into, cabs, carg, loop_margins, pd_damping_ratio,
    pd_natural_frequency_rad_s,
};
use quadlab_core::analysis::metrics::{StepMetrics, StepMetricsBuilder};
use quadlab_core::flight::commander::{Axis, Reference, ReferenceStep};
use quadlab_core::flight::controller::pid::PidGains;
use quadlab_core::flight::controller::{AttitudeMode, ControllerConfig};
use quadlab_core::flight::estimator::Estimator;
use quadlab_core::flight::estimator::complementary::{ComplementaryFilter, DEFAULT_ALPHA};
use quadlab_core::flight::stabilizer::StabilizerConfig;
use quadlab_core::flight::supervisor::SupervisorConfig;
use quadlab_core::flight::types::{FlightMode, Setpoint};
use quadlab_core::model::actuator::ThrustCurve;
use quadlab_core::model::params::VehicleParams;
use quadlab_core::model::state::State;
use quadlab_core::sim::closed_loop::{ClosedLoop, ClosedLoopConfig, Plant, SensorMode};
use quadlab_core::sim::sensors::imu::ImuConfig;
use quadlab_core::sim::sensors::sonar::{Sonar, SonarConfig};
use quadlab_core::sim::{ModelKind, hover_state};

use super::control::{flight, fly};
use super::helpers::{
    Stopped, default_params, named, plot, series, step_metric_items, text, value, view_ending_with,
};
use crate::lessons::error::ComputeError;
use crate::lessons::view::{Bode, ViewItem, WidgetInputs, WidgetView};

/// The default vehicle hovering at 1 m with every axis auto-tuned (the
/// flight stack lessons' `flight`), with its plant and start state.
#[derive(Clone, Copy)]
struct Flight {
    params: VehicleParams,
    plant: Plant,
    x0: State,
    setup: TuneSetup,
    tuned: ControllerConfig,
}

fn base() -> Result<Flight, ComputeError> {
    let f = flight()?;
    let params = default_params()?;
    Ok(Flight {
        params,
        plant: Plant::Free(ModelKind::NewtonEuler.build(params)),
        x0: hover_state(&params, Vector3::new(0.0, 0.0, 1.0)),
        setup: f.setup,
        tuned: f.tuned,
    })
}

/// Points of a Bode plot.
const N_BODE: usize = 200;
/// Band of the Bode plots and margin scans [rad/s].
const W_LO: f64 = 0.3;
const W_HI: f64 = 300.0;

fn bode_item(label: &str, l: impl Fn(f64) -> C64, m: &LoopMargins) -> ViewItem {
    let (mut w, mut db, mut deg) = ([0.0; N_BODE], [0.0; N_BODE], [0.0; N_BODE]);
    bode_into(&l, W_LO, W_HI, &mut w, &mut db, &mut deg);
    ViewItem::Bode(Bode {
        label: label.to_owned(),
        w_rad_s: w.to_vec(),
        magnitude_db: db.to_vec(),
        phase_deg: deg.to_vec(),
        crossover_rad_s: m.crossover_rad_s,
        phase_margin_deg: m.phase_margin_deg,
        phase_crossover_rad_s: m.phase_crossover_rad_s,
        gain_margin_db: m.gain_margin_db,
    })
}

fn margin_items(prefix: &str, m: &LoopMargins) -> Vec<ViewItem> {
    let mut items = Vec::new();
    match (m.crossover_rad_s, m.phase_margin_deg) {
        (Some(wc), Some(pm)) => {
            items.push(value(format!("{prefix}crossover ωc"), wc, "rad/s"));
            items.push(value(format!("{prefix}phase margin"), pm, "deg"));
        }
        _ => items.push(text(format!(
            "{prefix}|L| does not fall through 0 dB between {W_LO} and {W_HI} rad/s: no crossover"
        ))),
    }
    match (m.phase_crossover_rad_s, m.gain_margin_db) {
        (Some(w180), Some(gm)) => {
            items.push(value(
                format!("{prefix}phase crossover ω180"),
                w180,
                "rad/s",
            ));
            items.push(value(format!("{prefix}gain margin"), gm, "dB"));
        }
        _ => items.push(text(format!(
            "{prefix}the phase does not cross −180° above ωc in the band: no gain margin"
        ))),
    }
    items
}

/// A PID with these gains and derivative filter `tf_s` \[s\].
fn manual_pid(kp: f64, ki: f64, kd: f64, tf_s: f64) -> PidGains {
    PidGains {
        kp,
        ki,
        kd,
        derivative_filter_s: tf_s,
        ..PidGains::default()
    }
}

/// Seconds from milliseconds; 0 ms is no lag.
fn lag_from_ms(ms: f64) -> Option<f64> {
    (ms > 0.0).then_some(ms / 1000.0)
}

fn roll_inertia() -> Result<f64, ComputeError> {
    Ok(default_params()?.inertia_kg_m2().x)
}

/// The roll loop of the default vehicle with a manual PID.
fn roll_loop(gains: PidGains, period_s: f64, lag_s: Option<f64>) -> Result<AxisLoop, ComputeError> {
    Ok(AxisLoop {
        gains,
        inertia_kg_m2: roll_inertia()?,
        control_period_s: period_s,
        motor_lag_s: lag_s,
    })
}

pub(super) fn bode(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let (kp, ki, kd) = (i.number("kp")?, i.number("ki")?, i.number("kd")?);
    let period_s = i.number("period")? / 1000.0;
    let gains = manual_pid(kp, ki, kd, i.number("tf")? / 1000.0);
    let axis = roll_loop(gains, period_s, lag_from_ms(i.number("lag")?))?;
    let l = |w: f64| axis.response(w);
    let m = loop_margins(l, W_LO, W_HI, 6.0);
    let mut items = vec![bode_item(
        "roll loop L(jω) = C(jω) · 1/(Ixx (jω)²) · e^(−jωT/2) · 1/(1 + jωτ), C = Kp + Ki/(jω) + Kd jω/(1 + jω Tf)",
        l,
        &m,
    )];
    items.extend(margin_items("", &m));
    items.push(value(
        "Ixx of the default vehicle",
        axis.inertia_kg_m2,
        "kg m²",
    ));
    if kp > 0.0 {
        items.push(value(
            "PD damping ratio ζ = Kd / (2√(Kp Ixx)) (no filter, no hold)",
            pd_damping_ratio(kp, kd, axis.inertia_kg_m2),
            "1",
        ));
        items.push(value(
            "PD natural frequency ωn = √(Kp / Ixx)",
            pd_natural_frequency_rad_s(kp, axis.inertia_kg_m2),
            "rad/s",
        ));
    }
    if period_s > 0.0 {
        items.push(value(
            "Nyquist frequency π/T (the delay model holds well below it)",
            core::f64::consts::PI / period_s,
            "rad/s",
        ));
    }
    Ok(WidgetView { items })
}

/// The default vehicle's tuning setup (angle mode, tuned for every other
/// axis) with an optional motor lag in the model.
fn setup_with_lag(f: &Flight, lag_s: Option<f64>) -> TuneSetup {
    TuneSetup {
        motor_lag_s: lag_s,
        base: f.tuned,
        ..f.setup
    }
}

pub(super) fn autotune_steps(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let f = base()?;
    let setup = setup_with_lag(&f, None);
    let wc = i.number("crossover")?;
    let pm = i.number("phase_margin")?;
    let spec = TuneSpec {
        crossover_rad_s: wc,
        phase_margin_deg: pm,
        ..TuneSpec::default_for(Axis::Roll)
    };
    let p = setup.plant_response(1, 6, wc);
    let c = controller_at_crossover(p, pm);
    let ixx = roll_inertia()?;
    let mut items = vec![
        text(
            "Step 1: the plant at the target crossover, from the linearised model (motors, mixer and the hold's delay).",
        ),
        value("|P(jωc)|", 20.0 * cabs(p).log10(), "dB"),
        value(
            "arg P(jωc) (below −180°: the hold's delay)",
            unwrapped_below_zero(carg(p).to_degrees()),
            "deg",
        ),
        value(
            "|1/(Ixx ωc²)|, the bare double integrator",
            20.0 * (1.0 / (ixx * wc * wc)).log10(),
            "dB",
        ),
        text("Step 2: the controller must give L = C P = 1 at an angle of −180° + PM there."),
        value("required |C(jωc)|", cabs(c), "N m/rad"),
        value(
            "required arg C(jωc) (phase lead)",
            carg(c).to_degrees(),
            "deg",
        ),
    ];
    match tune_axis(&setup, Axis::Roll, &spec) {
        Ok((report, _)) => {
            let g = report.gains;
            items.extend([
                text("Step 3: Kp (1 − jρ) + Kd jωc/(1 + jωc Tf) = C(jωc), with Ki = ρ Kp ωc (ρ = 0.1) and Tf = 1/(10 ωc): two real equations."),
                value("Kp", g.kp, "N m/rad"),
                value("Ki", g.ki, "N m/(rad s)"),
                value("Kd", g.kd, "N m s/rad"),
                value("derivative filter Tf", g.derivative_filter_s, "s"),
                text("Step 4: the margins achieved on the whole loop (scanned, not assumed)."),
            ]);
            let l = |w: f64| setup.loop_response(Axis::Roll, &g, w);
            let m = loop_margins(l, W_LO, W_HI, wc);
            items.push(bode_item(
                "the tuned roll loop L(jω) on the linearised plant",
                l,
                &m,
            ));
            items.extend(margin_items("", &m));
            items.extend(step5(&report));
        }
        Err(e) => items.push(text(format!("Step 3 fails: {e}"))),
    }
    Ok(WidgetView { items })
}

/// A phase \[deg\] in (−360, 0]: the plant's phase lag shown as a lag.
fn unwrapped_below_zero(deg: f64) -> f64 {
    if deg > 0.0 { deg - 360.0 } else { deg }
}

fn step5(report: &AxisTune) -> Vec<ViewItem> {
    let g = report.gains;
    let mut items = vec![
        text(
            "Step 5: the reference prefilter Tr and setpoint weight b picked from a few values for the fastest predicted settling with ≤ 5 % overshoot (the linear loop simulated with the stabilizer's own controller at 10 ms).",
        ),
        value("prefilter Tr", g.setpoint_filter_s, "s"),
        value("setpoint weight b", g.setpoint_weight, "1"),
        value("predicted overshoot", report.predicted.overshoot_pct, "%"),
    ];
    match report.predicted.settling_time_s {
        Some(t) => items.push(value("predicted 2 % settling time", t, "s")),
        None => items.push(text("predicted: not settled within the horizon")),
    }
    items
}

// ---------------------------------------------------------------------------
// Closed-loop runs.

#[allow(clippy::too_many_arguments)]
fn run(
    f: &Flight,
    controller: ControllerConfig,
    estimator: Estimator,
    sensors: SensorMode,
    motor_lag_s: Option<f64>,
    step: ReferenceStep,
    duration_s: f64,
    mut tick: impl FnMut(&ClosedLoop),
) -> Result<Stopped, ComputeError> {
    let mut reference = Reference::hold(Setpoint {
        euler_rad: Vector3::zeros(),
        altitude_m: f.x0.position.z,
        mode: FlightMode::Stabilize,
    });
    reference.add_step(step);
    let sim = ClosedLoop::new(
        f.plant,
        f.params,
        ThrustCurve::example(),
        StabilizerConfig {
            control_period_s: 0.01,
            controller,
            supervisor: SupervisorConfig::default(),
        },
        estimator,
        reference,
        ClosedLoopConfig {
            motor_lag_s,
            sensors,
            ..ClosedLoopConfig::default()
        },
        &f.x0,
    )
    .map_err(ComputeError::core)?;
    Ok(fly(sim, duration_s, |s| tick(s)))
}

/// A roll step of `step_rad` at 0.5 s, 3 s: (t, roll [deg], p [deg/s]),
/// metrics, why it stopped.
type RollRun = (Vec<f64>, Vec<f64>, Vec<f64>, StepMetrics, Stopped);

fn roll_run(
    f: &Flight,
    controller: ControllerConfig,
    motor_lag_s: Option<f64>,
    step_rad: f64,
) -> Result<RollRun, ComputeError> {
    let mut metrics = StepMetricsBuilder::new(0.5, 0.0, step_rad);
    let (mut t, mut roll, mut rate) = (vec![], vec![], vec![]);
    let stopped = run(
        f,
        controller,
        Estimator::Ideal,
        SensorMode::Ideal,
        motor_lag_s,
        ReferenceStep {
            t_s: 0.5,
            axis: Axis::Roll,
            value: step_rad,
        },
        3.0,
        |s| {
            let st = s.state();
            metrics.push(s.time_s(), st.euler.x);
            t.push(s.time_s());
            roll.push(st.euler.x.to_degrees());
            rate.push(st.body_rates.x.to_degrees());
        },
    )?;
    Ok((t, roll, rate, metrics.finish(), stopped))
}

/// Every axis of the default vehicle tuned in `mode`, the roll axis for
/// crossover `wc` [rad/s]; the roll report too.
fn tuned_in(
    f: &Flight,
    mode: AttitudeMode,
    wc: f64,
) -> Result<(ControllerConfig, AxisTune), ComputeError> {
    let mut setup = f.setup;
    setup.base.mode = mode;
    let specs = Axis::ALL.map(|a| {
        let mut s = TuneSpec::default_for(a);
        if a == Axis::Roll {
            s.crossover_rad_s = wc;
        }
        (a, s)
    });
    let mut reports = [None; 4];
    let config = tune_axes(&setup, &specs, &mut reports).map_err(ComputeError::core)?;
    let roll = reports[0].ok_or(ComputeError::Invalid("the roll axis was not tuned"))?;
    Ok((config, roll))
}

pub(super) fn cascade_step(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let f = base()?;
    let step = i.number("step")?.to_radians();
    let wc = i.number("crossover")?;
    let (single, single_report) = tuned_in(&f, AttitudeMode::Angle, wc)?;
    let (cascade, cascade_report) = tuned_in(&f, AttitudeMode::Cascaded, wc)?;
    let (t, roll_a, rate_a, m_a, stop_a) = roll_run(&f, single, None, step)?;
    let (_, roll_c, rate_c, m_c, stop_c) = roll_run(&f, cascade, None, step)?;
    let reference: Vec<f64> = t
        .iter()
        .map(|s| if *s >= 0.5 { step.to_degrees() } else { 0.0 })
        .collect();
    let g = single_report.gains;
    let r = cascade_report.gains;
    let mut items = vec![
        plot(
            "roll step: one angle PID against the cascade (angle P → rate PID)",
            "time",
            "s",
            "deg",
            t.clone(),
            vec![
                series("single loop", roll_a),
                series("cascade", roll_c),
                series("reference", reference),
            ],
        ),
        plot(
            "roll rate p during the step",
            "time",
            "s",
            "deg/s",
            t,
            vec![series("single loop", rate_a), series("cascade", rate_c)],
        ),
    ];
    items.extend(step_metric_items(
        "single loop",
        &m_a,
        "not settled within 2 %",
    ));
    items.extend(step_metric_items("cascade", &m_c, "not settled within 2 %"));
    items.extend([
        value("single loop: angle Kp", g.kp, "N m/rad"),
        value("single loop: angle Kd", g.kd, "N m s/rad"),
        value("single loop: phase margin", single_report.phase_margin_deg, "deg"),
        value(
            "cascade: outer angle gain Kθ (rad → rad/s)",
            cascade_report.angle_to_rate_kp.unwrap_or(f64::NAN),
            "1/s",
        ),
        value("cascade: inner rate Kp", r.kp, "N m s/rad"),
        value("cascade: inner rate Ki", r.ki, "N m/rad"),
        value("cascade: outer loop's phase margin", cascade_report.phase_margin_deg, "deg"),
        text(format!(
            "The inner rate loop is tuned to cross over at 4 × {wc:.1} = {:.1} rad/s, the outer angle loop at {wc:.1} rad/s.",
            4.0 * wc
        )),
    ]);
    Ok(view_ending_with(
        items,
        [named("single loop", stop_a), named("cascade", stop_c)],
    ))
}

/// Length of the altitude runs \[s\] (the tuned loop crosses over at 3 rad/s).
const ALTITUDE_RUN_S: f64 = 6.0;

pub(super) fn altitude_sonar(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let f = base()?;
    let step_m = i.number("step")?;
    let sonar = SonarConfig {
        noise_m: i.number("noise")? / 1000.0,
        cycle_s: i.number("cycle")? / 1000.0,
        ..SonarConfig::default()
    };
    let z0 = f.x0.position.z;
    let step = ReferenceStep {
        t_s: 0.5,
        axis: Axis::Altitude,
        value: z0 + step_m,
    };
    let filter = ComplementaryFilter::new(DEFAULT_ALPHA, f.params.gravity_m_s2());
    let (mut t, mut z_sonar, mut z_est, mut z_ideal) = (vec![], vec![], vec![], vec![]);
    let mut m_sonar = StepMetricsBuilder::new(0.5, z0, z0 + step_m);
    let mut m_ideal = StepMetricsBuilder::new(0.5, z0, z0 + step_m);
    let stop_s = run(
        &f,
        f.tuned,
        Estimator::Complementary(filter),
        SensorMode::Simulated {
            imu: ImuConfig::default(),
            sonar,
            seed: 7,
        },
        None,
        step,
        ALTITUDE_RUN_S,
        |s| {
            t.push(s.time_s());
            z_sonar.push(s.state().position.z);
            z_est.push(s.stabilizer().estimate().altitude_m);
            m_sonar.push(s.time_s(), s.state().position.z);
        },
    )?;
    let stop_i = run(
        &f,
        f.tuned,
        Estimator::Ideal,
        SensorMode::Ideal,
        None,
        step,
        ALTITUDE_RUN_S,
        |s| {
            z_ideal.push(s.state().position.z);
            m_ideal.push(s.time_s(), s.state().position.z);
        },
    )?;
    let reference: Vec<f64> = t
        .iter()
        .map(|s| if *s >= 0.5 { z0 + step_m } else { z0 })
        .collect();
    let g = f.tuned.altitude;
    let mut items = vec![plot(
        "altitude step: HC-SR04 and IMU through the complementary filter, against exact sensing",
        "time",
        "s",
        "m",
        t,
        vec![
            series("true z, sonar-fed", z_sonar),
            series("estimated z (what the PID sees)", z_est),
            series("true z, exact sensing", z_ideal),
            series("reference", reference),
        ],
    )];
    items.extend(step_metric_items(
        "sonar-fed",
        &m_sonar.finish(),
        "not settled within 2 %",
    ));
    items.extend(step_metric_items(
        "exact sensing",
        &m_ideal.finish(),
        "not settled within 2 %",
    ));
    items.extend([
        value("altitude Kp", g.kp, "N/m"),
        value("altitude Ki", g.ki, "N/(m s)"),
        value("altitude Kd", g.kd, "N s/m"),
        value(
            "echoes per second (one per cycle)",
            1.0 / sonar.cycle_s,
            "1/s",
        ),
    ]);
    Ok(view_ending_with(
        items,
        [named("sonar-fed", stop_s), named("exact sensing", stop_i)],
    ))
}

/// The roll margins of the auto-tuned (lag-free) gains on the plant with
/// and without a motor lag `lag_s`.
fn lag_margins(f: &Flight, lag_s: Option<f64>) -> (LoopMargins, LoopMargins) {
    let g = f.tuned.angle[0];
    let without = setup_with_lag(f, None);
    let with = setup_with_lag(f, lag_s);
    (
        loop_margins(
            |w| without.loop_response(Axis::Roll, &g, w),
            W_LO,
            W_HI,
            6.0,
        ),
        loop_margins(|w| with.loop_response(Axis::Roll, &g, w), W_LO, W_HI, 6.0),
    )
}

/// The auto-tuned controller with its roll reference shaping removed
/// (setpoint weight 1, no prefilter), so that a step shows the loop's own
/// damping, as the disturbance would.
fn plain_roll(f: &Flight) -> ControllerConfig {
    let mut c = f.tuned;
    c.angle[0].setpoint_weight = 1.0;
    c.angle[0].setpoint_filter_s = 0.0;
    c
}

pub(super) fn motor_lag(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let f = base()?;
    let lag_s = lag_from_ms(i.number("lag")?);
    let step = i.number("step")?.to_radians();
    let plain = plain_roll(&f);
    let (t, roll_0, _, m_0, stop_0) = roll_run(&f, plain, None, step)?;
    let (_, roll_l, _, m_l, stop_l) = roll_run(&f, plain, lag_s, step)?;
    let (before, after) = lag_margins(&f, lag_s);
    let reference: Vec<f64> = t
        .iter()
        .map(|s| if *s >= 0.5 { step.to_degrees() } else { 0.0 })
        .collect();
    let mut items = vec![plot(
        "roll step, tuned gains without reference shaping, with first-order motor lag",
        "time",
        "s",
        "deg",
        t,
        vec![
            series("instant motors", roll_0),
            series("motors lagging", roll_l),
            series("reference", reference),
        ],
    )];
    items.extend(step_metric_items(
        "instant motors",
        &m_0,
        "not settled within 2 %",
    ));
    items.extend(step_metric_items(
        "motors lagging",
        &m_l,
        "not settled within 2 %",
    ));
    items.extend(margin_items("instant motors: ", &before));
    items.extend(margin_items("motors lagging: ", &after));
    if let (Some(a), Some(b)) = (before.phase_margin_deg, after.phase_margin_deg) {
        items.push(value("phase margin lost to the lag", a - b, "deg"));
    }
    match lag_s {
        Some(_) => match tune_axis(
            &setup_with_lag(&f, lag_s),
            Axis::Roll,
            &TuneSpec::default_for(Axis::Roll),
        ) {
            Ok((r, _)) => items.extend([
                value(
                    "re-tuned with the lag in the model: Kp",
                    r.gains.kp,
                    "N m/rad",
                ),
                value("re-tuned: Kd", r.gains.kd, "N m s/rad"),
                value("re-tuned: phase margin", r.phase_margin_deg, "deg"),
            ]),
            Err(e) => items.push(text(format!(
                "Re-tuning with the lag in the model fails: {e}"
            ))),
        },
        None => items.push(text("No lag: the tuned loop as lesson 19 analysed it.")),
    }
    items.push(value(
        "lag-blind tuned Kd",
        f.tuned.angle[0].kd,
        "N m s/rad",
    ));
    Ok(view_ending_with(
        items,
        [named("instant motors", stop_0), named("lagging", stop_l)],
    ))
}

// ---------------------------------------------------------------------------
// Exercise functions.

fn arity(expected: usize, got: usize) -> ComputeError {
    ComputeError::Arity { expected, got }
}

pub(super) fn pd_figures(x: &[f64]) -> Result<Vec<f64>, ComputeError> {
    match x {
        [kp, kd, ixx] if *kp > 0.0 && *kd >= 0.0 && *ixx > 0.0 => Ok(vec![
            pd_damping_ratio(*kp, *kd, *ixx),
            pd_natural_frequency_rad_s(*kp, *ixx),
        ]),
        [_, _, _] => Err(ComputeError::Invalid("kp and ixx must be > 0, kd ≥ 0")),
        _ => Err(arity(3, x.len())),
    }
}

pub(super) fn roll_margins(x: &[f64]) -> Result<Vec<f64>, ComputeError> {
    match x {
        [kp, ki, kd, period, lag] => {
            if !(*kp > 0.0 && *ki >= 0.0 && *kd >= 0.0 && *period >= 0.0 && *lag >= 0.0) {
                return Err(ComputeError::Invalid(
                    "kp must be > 0; ki, kd, period and lag ≥ 0",
                ));
            }
            let gains = manual_pid(*kp, *ki, *kd, 0.0);
            let axis = roll_loop(gains, *period, (*lag > 0.0).then_some(*lag))?;
            let m = axis.margins(W_LO, W_HI, 6.0);
            Ok([
                m.crossover_rad_s,
                m.phase_margin_deg,
                m.phase_crossover_rad_s,
                m.gain_margin_db,
            ]
            .map(|v| v.unwrap_or(f64::NAN))
            .to_vec())
        }
        _ => Err(arity(5, x.len())),
    }
}

pub(super) fn cascaded_tune(x: &[f64]) -> Result<Vec<f64>, ComputeError> {
    match x {
        [wc] => {
            let f = base()?;
            let (_, r) = tuned_in(&f, AttitudeMode::Cascaded, *wc)?;
            Ok(vec![
                r.angle_to_rate_kp.unwrap_or(f64::NAN),
                r.gains.kp,
                r.gains.ki,
                r.phase_margin_deg,
                r.predicted.overshoot_pct,
            ])
        }
        _ => Err(arity(1, x.len())),
    }
}

pub(super) fn sonar_range(x: &[f64]) -> Result<Vec<f64>, ComputeError> {
    match x {
        [altitude, phi, theta] => {
            let mut sonar = Sonar::new(
                SonarConfig {
                    noise_m: 0.0,
                    ..SonarConfig::default()
                },
                0,
            );
            let (cp, ct) = (phi.to_radians().cos(), theta.to_radians().cos());
            sonar
                .sample(0.0, *altitude, cp, ct)
                .map(|r| vec![r])
                .ok_or(ComputeError::Invalid(
                    "no echo: the slant range is outside 0.02–4 m or the sonar points up",
                ))
        }
        _ => Err(arity(3, x.len())),
    }
}

pub(super) fn lagged_roll_step(x: &[f64]) -> Result<Vec<f64>, ComputeError> {
    match x {
        [lag, step] => {
            if !(*lag >= 0.0 && *lag <= 0.2 && *step > 0.0 && *step <= 30.0) {
                return Err(ComputeError::Invalid(
                    "lag must be in 0–0.2 s and step in (0, 30] deg",
                ));
            }
            let f = base()?;
            let lag_s = (*lag > 0.0).then_some(*lag);
            let (_, _, _, m, stopped) = roll_run(&f, plain_roll(&f), lag_s, step.to_radians())?;
            if let Some(why) = stopped {
                return Err(ComputeError::Stopped(why));
            }
            let (before, after) = lag_margins(&f, lag_s);
            let pm = after.phase_margin_deg.unwrap_or(f64::NAN);
            Ok(vec![
                m.overshoot_pct,
                pm,
                before.phase_margin_deg.unwrap_or(f64::NAN) - pm,
            ])
        }
        _ => Err(arity(2, x.len())),
    }
}
