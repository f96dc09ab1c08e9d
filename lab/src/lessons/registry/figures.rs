//! Lesson 23, the paper's Fig. 8 and Fig. 9: the built-in scenarios
//! `fig8-roll-step` and `fig9-roll-step-perturbed` run exactly as the
//! Simulator runs them (the Simulator page's own set-up, scenario parser
//! and run), with the tuner's crossover and phase margin set as in its
//! panel; the step metrics are the core's (`analysis::metrics`).

use quadlab_core::analysis::metrics::{StepMetrics, StepMetricsBuilder};

use super::helpers::{plot, series, step_metric_items, text, value};
use super::types::{ExerciseFn, Widget};
use super::types::{num, q};
use crate::lessons::error::ComputeError;
use crate::lessons::view::{WidgetInputs, WidgetView};
use crate::run::Run;
use crate::scenario::{Scenario, Source};
use crate::setup::Setup;

/// The `fig8-fig9` widget.
pub(super) const FIG8_FIG9: Widget = Widget {
    name: "fig8-fig9",
    doc: "the built-in scenarios of the paper's Fig. 8 (10° roll step) and Fig. 9 (the same with \
          forces and torques perturbed), run as the Simulator runs them with the tuner's \
          crossover and phase margin: roll against time and the step metrics \
          (analysis::metrics::StepMetricsBuilder::finish)",
    params: &[
        num(
            "crossover",
            2.0,
            12.0,
            "rad/s",
            6.0,
            "the tuner's roll crossover ωc",
        ),
        num(
            "phase_margin",
            30.0,
            80.0,
            "deg",
            60.0,
            "the tuner's phase margin",
        ),
    ],
    compute: fig8_fig9,
};

/// When both scenarios step the roll reference [s], and by how much [deg].
const T_STEP_S: f64 = 0.5;
const STEP_DEG: f64 = 10.0;
/// Fig. 9's first perturbation, the torque kick [s].
const T_KICK_S: f64 = 3.0;

/// One run of a figure's scenario, sampled every 10 ms.
struct FigureRun {
    t: Vec<f64>,
    roll_deg: Vec<f64>,
    metrics: StepMetrics,
    /// The link that opens the same set-up in the Simulator.
    query: String,
}

fn run_figure(
    scenario: &str,
    crossover_rad_s: f64,
    phase_margin_deg: f64,
) -> Result<FigureRun, ComputeError> {
    let (mut setup, rejected) = Setup::from_query(&format!("v=1&scenario={scenario}"));
    if let Some(why) = rejected.first() {
        return Err(ComputeError::Core(why.clone()));
    }
    for (key, v) in [
        ("roll_crossover", crossover_rad_s),
        ("phase_margin", phase_margin_deg),
    ] {
        setup.set(key, &v.to_string()).map_err(ComputeError::core)?;
    }
    let toml = setup.scenario_toml().map_err(ComputeError::core)?;
    let scn = Scenario::parse(&Source {
        name: scenario,
        text: &toml,
    })
    .map_err(ComputeError::core)?;
    let mut run = Run::start(scn).map_err(ComputeError::core)?;
    let target = STEP_DEG.to_radians();
    let mut metrics = StepMetricsBuilder::new(T_STEP_S, 0.0, target);
    let (mut t, mut roll_deg) = (vec![], vec![]);
    let every = (0.01 / run.scenario().dt_s).round().max(1.0) as u64;
    loop {
        if run.steps() % every == 0 {
            let phi = run.state().euler.x;
            metrics.push(run.time_s(), phi);
            t.push(run.time_s());
            roll_deg.push(phi.to_degrees());
        }
        match run.step() {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => {
                return Err(ComputeError::Stopped(format!(
                    "{scenario} stopped at t = {:.3} s: {e}",
                    run.time_s()
                )));
            }
        }
    }
    Ok(FigureRun {
        t,
        roll_deg,
        metrics: metrics.finish(),
        query: setup.to_query(),
    })
}

fn fig8_fig9(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let wc = i.number("crossover")?;
    let pm = i.number("phase_margin")?;
    let fig8 = run_figure("fig8-roll-step", wc, pm)?;
    let fig9 = run_figure("fig9-roll-step-perturbed", wc, pm)?;
    let reference: Vec<f64> = fig9
        .t
        .iter()
        .map(|t| if *t >= T_STEP_S { STEP_DEG } else { 0.0 })
        .collect();
    // Fig. 8 is 5 s long; on Fig. 9's time axis it holds its last value.
    let last8 = fig8.roll_deg.last().copied().unwrap_or(0.0);
    let mut roll8 = fig8.roll_deg.clone();
    roll8.resize(fig9.t.len(), last8);
    let worst_after_kick = fig9
        .t
        .iter()
        .zip(&fig9.roll_deg)
        .filter(|(t, _)| **t >= T_KICK_S)
        .fold(0.0_f64, |m, (_, r)| m.max((r - STEP_DEG).abs()));
    let mut items = vec![plot(
        "roll: Fig. 8 (no perturbation, 5 s) and Fig. 9 (kick at 3 s, torque from 9 s, \
         gust from 15 s, random torque throughout)",
        "time",
        "s",
        "deg",
        fig9.t.clone(),
        vec![
            series("Fig. 8 set-up", roll8),
            series("Fig. 9 set-up", fig9.roll_deg.clone()),
            series("reference", reference),
        ],
    )];
    items.extend(step_metric_items(
        "Fig. 8",
        &fig8.metrics,
        "outside the 2 % band at the end",
    ));
    items.extend(step_metric_items(
        "Fig. 9",
        &fig9.metrics,
        "outside the 2 % band at the end",
    ));
    items.push(value(
        "Fig. 9: largest deviation from 10° after the kick at 3 s",
        worst_after_kick,
        "deg",
    ));
    items.push(text(format!(
        "In the Simulator: #/sim?{} and #/sim?{}",
        fig8.query, fig9.query
    )));
    Ok(WidgetView { items })
}

/// The exercise on the Fig. 8 / Fig. 9 step metrics.
pub(super) const FIGURE_METRICS_EXERCISE: ExerciseFn = ExerciseFn {
    name: "analysis::metrics::StepMetricsBuilder::finish",
    doc: "the step metrics of the roll in the built-in scenario fig8-roll-step (perturbed = 0) \
          or fig9-roll-step-perturbed (perturbed = 1), tuned for this crossover and phase \
          margin: overshoot, rise time, 2 % settling time (last exit from the band) and the \
          error at the end",
    inputs: &[
        q("crossover", "rad/s"),
        q("phase_margin", "deg"),
        q("perturbed", "1"),
    ],
    outputs: &[
        q("overshoot", "%"),
        q("rise_time", "s"),
        q("settling_time", "s"),
        q("final_error", "%"),
    ],
    eval: |x| match x {
        [wc, pm, perturbed] => {
            let scenario = if *perturbed == 0.0 {
                "fig8-roll-step"
            } else if *perturbed == 1.0 {
                "fig9-roll-step-perturbed"
            } else {
                return Err(ComputeError::Invalid("perturbed must be 0 or 1"));
            };
            let m = run_figure(scenario, *wc, *pm)?.metrics;
            Ok(vec![
                m.overshoot_pct,
                m.rise_time_s.unwrap_or(f64::NAN),
                m.settling_time_s.unwrap_or(f64::NAN),
                m.steady_state_error_pct,
            ])
        }
        _ => Err(ComputeError::Arity {
            expected: 3,
            got: x.len(),
        }),
    },
};
