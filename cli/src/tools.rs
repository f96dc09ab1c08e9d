//! `quadlab tune`, `quadlab identify` and the closed-loop benchmarks.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{Result, anyhow, bail};
use quadlab_core::analysis::autotune::AxisTune;
use quadlab_core::analysis::metrics::StepMetrics;
use quadlab_core::analysis::sysid::{Identified, identify_first_order, identify_second_order};
use quadlab_core::flight::commander::Axis;
use quadlab_core::flight::controller::AttitudeMode;
use serde_json::{Value, json};

use crate::csv;
use crate::read;
use crate::scenario::{Scenario, Source};

fn metrics_json(m: &StepMetrics) -> Value {
    json!({
        "rise_time_s": m.rise_time_s,
        "overshoot_pct": m.overshoot_pct,
        "settling_time_s": m.settling_time_s,
        "steady_state_error_pct": m.steady_state_error_pct,
    })
}

fn tune_json(t: &AxisTune) -> Value {
    let g = t.gains;
    json!({
        "axis": t.axis.name(),
        "kp": g.kp, "ki": g.ki, "kd": g.kd, "tf": g.derivative_filter_s, "b": g.setpoint_weight, "tr": g.setpoint_filter_s,
        "rate_kp": t.angle_to_rate_kp,
        "crossover_rad_s": t.crossover_rad_s,
        "phase_margin_deg": t.phase_margin_deg,
        "gain_margin_db": t.gain_margin_db,
        "bandwidth_rad_s": t.bandwidth_rad_s,
        "predicted": metrics_json(&t.predicted),
        "settling_from_bandwidth_s": t.settling_from_bandwidth_s,
    })
}

/// Sets `key = value` lines of `[table]` in TOML `text`, keeping everything
/// else (comments, order); appends the table or keys where missing.
pub fn set_table(text: &str, table: &str, entries: &[(&str, String)]) -> String {
    let header = format!("[{table}]");
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let start = lines
        .iter()
        .position(|l| l.split('#').next().unwrap_or("").trim() == header);
    let Some(start) = start else {
        let mut out = text.trim_end().to_string();
        out.push_str(&format!("\n\n{header}\n"));
        for (k, v) in entries {
            out.push_str(&format!("{k} = {v}\n"));
        }
        return out;
    };
    let end = lines[start + 1..]
        .iter()
        .position(|l| l.trim_start().starts_with('['))
        .map_or(lines.len(), |i| start + 1 + i);
    let mut insert_at = start + 1;
    for (i, l) in lines.iter().enumerate().take(end).skip(start + 1) {
        if !l.trim().is_empty() && !l.trim_start().starts_with('#') {
            insert_at = i + 1;
        }
    }
    let mut missing = Vec::new();
    for (k, v) in entries {
        let found = (start + 1..end).find(|&i| {
            lines[i]
                .split('=')
                .next()
                .is_some_and(|lhs| lhs.trim() == *k)
        });
        match found {
            Some(i) => lines[i] = format!("{k} = {v}"),
            None => missing.push(format!("{k} = {v}")),
        }
    }
    for (n, l) in missing.into_iter().enumerate() {
        lines.insert(insert_at + n, l);
    }
    let mut out = lines.join("\n");
    out.push('\n');
    out
}

/// `quadlab tune SCENARIO [--write]`.
pub fn tune(path: &Path, write: bool, out: &mut dyn Write) -> Result<()> {
    let text = read(path)?;
    let name = path.display().to_string();
    let scn = Scenario::parse(&Source {
        name: &name,
        text: &text,
    })?;
    let Some(spec) = &scn.closed else {
        bail!("{name}: controller: `quadlab tune` needs a [controller] table");
    };
    let (config, reports) = spec.tuned(&scn, true)?;
    let axes: Vec<Value> = reports.iter().map(tune_json).collect();
    writeln!(
        out,
        "{}",
        json!({"mode": config.mode.name(), "control_period_s": spec.period_s, "axes": axes})
    )?;
    if write {
        let mut new_text = text.clone();
        for r in &reports {
            let g = r.gains;
            let mut entries = vec![
                ("kp", format!("{}", g.kp)),
                ("ki", format!("{}", g.ki)),
                ("kd", format!("{}", g.kd)),
                ("tf", format!("{}", g.derivative_filter_s)),
                ("b", format!("{}", g.setpoint_weight)),
                ("tr", format!("{}", g.setpoint_filter_s)),
            ];
            if config.mode == AttitudeMode::Cascaded
                && r.axis != Axis::Altitude
                && let Some(k) = r.angle_to_rate_kp
            {
                entries.push(("rate_kp", format!("{k}")));
            }
            new_text = set_table(
                &new_text,
                &format!("controller.{}", r.axis.name()),
                &entries,
            );
        }
        // The result must still parse.
        Scenario::parse(&Source {
            name: &name,
            text: &new_text,
        })?;
        std::fs::write(path, new_text).map_err(|e| anyhow!("cannot write {name}: {e}"))?;
    }
    Ok(())
}

/// Options of `quadlab identify`.
pub struct IdentifyArgs<'a> {
    /// 1 or 2.
    pub order: u8,
    /// Input column or `A-B`.
    pub input: &'a str,
    /// Output column.
    pub output: &'a str,
    /// Fit sample time [s].
    pub sample_time_s: f64,
    /// Held-out fraction at the end.
    pub holdout: f64,
    /// Scenario to write the result into.
    pub write: Option<&'a Path>,
}

/// `quadlab identify RUN.csv`.
pub fn identify(path: &Path, args: &IdentifyArgs, out: &mut dyn Write) -> Result<()> {
    let text = quadlab_lab::read_csv(path)?;
    let name = path.display().to_string();
    if !(args.order == 1 || args.order == 2) {
        bail!("--order: must be 1 or 2, got {}", args.order);
    }
    if !(args.holdout >= 0.0 && args.holdout < 0.9) {
        bail!("--holdout: must be in [0, 0.9), got {}", args.holdout);
    }
    if !(args.sample_time_s.is_finite() && args.sample_time_s > 0.0) {
        bail!("--sample-time: must be > 0, got {}", args.sample_time_s);
    }
    let cols = csv::columns(&name, &text, &["t", args.input, args.output])?;
    let (t, u_all, y_all) = (&cols.values[0], &cols.values[1], &cols.values[2]);
    if t.len() < 2 {
        bail!(
            "{name}: {} data rows, need at least {}",
            t.len(),
            quadlab_core::analysis::sysid::MIN_SAMPLES
        );
    }
    let dt_row = csv::even_time_step(&name, t, &cols.lines)?;
    let every = (args.sample_time_s / dt_row).round().max(1.0) as usize;
    let dt = every as f64 * dt_row;
    let u: Vec<f64> = u_all.iter().step_by(every).copied().collect();
    let y: Vec<f64> = y_all.iter().step_by(every).copied().collect();
    let min = quadlab_core::analysis::sysid::MIN_SAMPLES;
    if u.len() < min {
        bail!("{name}: identify: {} samples, need at least {min}", u.len());
    }
    let n_fit = ((1.0 - args.holdout) * u.len() as f64).round() as usize;
    let model = match args.order {
        1 => Identified::FirstOrder(
            identify_first_order(&u[..n_fit], &y[..n_fit], dt)
                .map_err(|e| anyhow!("{name}: {e}"))?,
        ),
        _ => Identified::SecondOrder(
            identify_second_order(&u[..n_fit], &y[..n_fit], dt)
                .map_err(|e| anyhow!("{name}: {e}"))?,
        ),
    };
    let nrmse_fit = model.nrmse(&u, &y, 2..n_fit);
    let nrmse_holdout = if n_fit + 2 < u.len() {
        Some(model.nrmse(&u, &y, n_fit..u.len()))
    } else {
        None
    };
    let (model_json, entries) = match model {
        Identified::FirstOrder(m) => (
            json!({"type": "first-order-plus-delay", "gain": m.gain, "time_constant_s": m.time_constant_s, "delay_s": m.delay_s}),
            vec![
                ("order", "1".to_string()),
                ("gain", format!("{}", m.gain)),
                ("time_constant", format!("{}", m.time_constant_s)),
                ("delay", format!("{}", m.delay_s)),
            ],
        ),
        Identified::SecondOrder(m) => (
            json!({"type": "second-order", "gain": m.gain, "natural_frequency_rad_s": m.natural_frequency_rad_s, "damping_ratio": m.damping_ratio}),
            vec![
                ("order", "2".to_string()),
                ("gain", format!("{}", m.gain)),
                (
                    "natural_frequency",
                    format!("{}", m.natural_frequency_rad_s),
                ),
                ("damping_ratio", format!("{}", m.damping_ratio)),
            ],
        ),
    };
    writeln!(
        out,
        "{}",
        json!({
            "input": args.input, "output": args.output, "sample_time_s": dt,
            "model": model_json,
            "fit": {"n_fit": n_fit, "n_holdout": u.len() - n_fit, "nrmse_fit": nrmse_fit, "nrmse_holdout": nrmse_holdout},
        })
    )?;
    if let Some(target) = args.write {
        let text = read(target)?;
        let tname = target.display().to_string();
        let mut entries = entries;
        entries.push(("input", format!("\"{}\"", args.input)));
        entries.push(("output", format!("\"{}\"", args.output)));
        entries.push((
            "nrmse_holdout",
            format!("{}", nrmse_holdout.unwrap_or(f64::NAN)),
        ));
        let new_text = set_table(&text, "identified", &entries);
        Scenario::parse(&Source {
            name: &tname,
            text: &new_text,
        })?;
        std::fs::write(target, new_text).map_err(|e| anyhow!("cannot write {tname}: {e}"))?;
    }
    Ok(())
}

/// Closed-loop benchmarks ([`quadlab_core::bench::flight`], the Fig. 8 setup):
/// one auto-tune of all four axes, and the 5 s roll step at dt = 1 ms (time
/// for 10 000 runs, extrapolated from as many as fit in `seconds`).
pub fn bench_closed_loop(seconds: f64, only: &str, out: &mut dyn Write) -> Result<()> {
    use quadlab_core::bench::flight::{
        ROLL_STEP_STEPS, autotune_all_axes, roll_step_simulator, run_roll_step,
    };
    let wanted = |n: &str| n.starts_with(only);
    if !(wanted("autotune") || wanted("closed-loop")) {
        return Ok(());
    }
    let start = Instant::now();
    let mut n_tunes = 0u32;
    let mut config = None;
    // (Tuned once at least: the closed loop needs the gains.)
    while n_tunes == 0 || (wanted("autotune") && start.elapsed().as_secs_f64() < seconds.min(0.5)) {
        config = Some(std::hint::black_box(
            autotune_all_axes().map_err(|e| anyhow!("{e}"))?,
        ));
        n_tunes += 1;
    }
    let tune_s = start.elapsed().as_secs_f64() / f64::from(n_tunes);
    let Some(config) = config else {
        bail!("no tune")
    };
    let fresh = roll_step_simulator(config).map_err(|e| anyhow!("{e}"))?;
    let start = Instant::now();
    let mut runs = 0u32;
    while runs == 0 || (wanted("closed-loop") && start.elapsed().as_secs_f64() < seconds) {
        std::hint::black_box(run_roll_step(&fresh).map_err(|e| anyhow!("{e}"))?);
        runs += 1;
    }
    let per_run = start.elapsed().as_secs_f64() / f64::from(runs);
    if wanted("autotune") {
        writeln!(
            out,
            "{}",
            json!({"name": "autotune-4-axes", "value": tune_s * 1e3, "unit": "ms"})
        )?;
    }
    if !wanted("closed-loop") {
        return Ok(());
    }
    writeln!(
        out,
        "{}",
        json!({"name": "closed-loop-rk4", "steps_per_second": (f64::from(ROLL_STEP_STEPS) / per_run).round() as u64})
    )?;
    writeln!(
        out,
        "{}",
        json!({"name": "closed-loop-10000-roll-steps-5s", "value": per_run * 1e4, "unit": "s"})
    )?;
    Ok(())
}
