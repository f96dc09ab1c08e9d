//! Batch runs of one scenario over varied keys (`quadlab sweep`): a grid
//! (`controller.roll_crossover=4:8:0.5`) and/or Monte-Carlo draws
//! (`vehicle.mass=normal(0.468,0.02)`), one summary row per run with the
//! step metrics of the scenario's first reference step.
//!
//! A [`Plan`] is the base scenario's TOML tables plus the varied keys. Run
//! `i` is a pure function of the plan and `i`: its key values (grid point
//! and draws from a generator seeded by the plan's seed and `i`) are set
//! into the tables through the simulator page's override path
//! ([`crate::setup`]), and the text goes through the one scenario pipeline
//! ([`Scenario::parse`] → [`Run`]). So any order, any number of threads
//! and any slicing (`--shard`) give the same rows, bit for bit. The
//! threads are the caller's: nothing here is parallel or prints.

use quadlab_core::analysis::metrics::{StepMetrics, StepMetricsBuilder};
use quadlab_core::flight::commander::{Axis, ReferenceStep, axis_value};
use quadlab_core::model::state::State;
use quadlab_core::sim::rng::Rng;
use toml::{Table, Value};

use crate::error::{RunError, ScenarioError};
use crate::run::Run;
use crate::scenario::{Scenario, Source};
use crate::setup::set_in;

/// The most runs one sweep may have (grid points × `--runs`).
pub const MAX_RUNS: u64 = 1_000_000;

/// The most varied keys.
pub const MAX_KEYS: usize = 16;

/// Why a sweep specification was refused.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A `--set` or `--random` argument is malformed: the argument and why.
    #[error("{arg}: {message}")]
    Spec {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        message: String,
    },
    /// The sweep as a whole is refused (too many runs, no varied key, …).
    #[error("{0}")]
    Plan(String),
    /// The base scenario, or the scenario of the first run, is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
}

fn spec_error(arg: &str, message: impl Into<String>) -> SweepError {
    SweepError::Spec {
        arg: arg.to_string(),
        message: message.into(),
    }
}

/// How a Monte-Carlo key is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Distribution {
    /// `normal(mean,sd)`: Gaussian, `sd` > 0.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (> 0).
        sd: f64,
    },
    /// `uniform(lo,hi)`: uniform on `[lo, hi)`, `lo < hi`.
    Uniform {
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
}

impl Distribution {
    fn draw(self, rng: &mut Rng) -> f64 {
        match self {
            Distribution::Normal { mean, sd } => mean + sd * rng.normal(),
            Distribution::Uniform { lo, hi } => lo + (hi - lo) * rng.uniform(),
        }
    }
}

/// A dotted scenario key (`vehicle.mass`): its table path and its name.
#[derive(Clone, Debug, PartialEq)]
struct Key {
    dotted: String,
    path: Vec<String>,
    name: String,
}

impl Key {
    fn parse(arg: &str, dotted: &str) -> Result<Key, SweepError> {
        let dotted = dotted.trim();
        let parts: Vec<&str> = dotted.split('.').collect();
        let ok = |p: &&str| {
            !p.is_empty()
                && p.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        };
        if !parts.iter().all(ok) {
            return Err(spec_error(
                arg,
                format!(
                    "`{dotted}` is not a scenario key (dotted names such as vehicle.mass or controller.roll_crossover)"
                ),
            ));
        }
        let Some((name, path)) = parts.split_last() else {
            return Err(spec_error(arg, "empty key"));
        };
        Ok(Key {
            dotted: dotted.to_string(),
            path: path.iter().map(|s| s.to_string()).collect(),
            name: name.to_string(),
        })
    }
}

/// Splits `KEY=VALUE`.
fn split_arg(arg: &str) -> Result<(&str, &str), SweepError> {
    arg.split_once('=')
        .ok_or_else(|| spec_error(arg, "expected KEY=VALUE"))
}

fn finite(arg: &str, what: &str, text: &str) -> Result<f64, SweepError> {
    let x: f64 = text
        .trim()
        .parse()
        .map_err(|_| spec_error(arg, format!("{what}: `{}` is not a number", text.trim())))?;
    if !x.is_finite() {
        return Err(spec_error(arg, format!("{what}: must be finite, got {x}")));
    }
    Ok(x)
}

/// The values of a `--set` argument: `LO:HI:STEP` (inclusive of `HI` up to
/// rounding), `A,B,C`, or one value.
fn grid_values(arg: &str, text: &str) -> Result<Vec<f64>, SweepError> {
    let parts: Vec<&str> = text.split(':').collect();
    match parts.as_slice() {
        [lo, hi, step] => {
            let lo = finite(arg, "start", lo)?;
            let hi = finite(arg, "end", hi)?;
            let step = finite(arg, "step", step)?;
            if step <= 0.0 {
                return Err(spec_error(arg, format!("step: must be > 0, got {step}")));
            }
            if hi < lo {
                return Err(spec_error(
                    arg,
                    format!("end {hi} is below start {lo} (LO:HI:STEP)"),
                ));
            }
            // A relative 1e-9 so that 4:8:0.5 ends at 8 despite rounding.
            let n = ((hi - lo) / step * (1.0 + 1e-9)).floor() + 1.0;
            if !(n.is_finite() && n <= MAX_RUNS as f64) {
                return Err(spec_error(
                    arg,
                    format!("more than {MAX_RUNS} values ({lo} to {hi} by {step})"),
                ));
            }
            Ok((0..n as u64).map(|i| lo + i as f64 * step).collect())
        }
        [list] => {
            let values = list
                .split(',')
                .map(|v| finite(arg, "value", v))
                .collect::<Result<Vec<f64>, _>>()?;
            if values.len() as u64 > MAX_RUNS {
                return Err(spec_error(arg, format!("more than {MAX_RUNS} values")));
            }
            Ok(values)
        }
        _ => Err(spec_error(
            arg,
            "expected LO:HI:STEP, a comma-separated list or one number",
        )),
    }
}

fn distribution(arg: &str, text: &str) -> Result<Distribution, SweepError> {
    let text = text.trim();
    let usage = "expected normal(MEAN,SD) or uniform(LO,HI)";
    let (name, rest) = text.split_once('(').ok_or_else(|| spec_error(arg, usage))?;
    let inner = rest
        .strip_suffix(')')
        .ok_or_else(|| spec_error(arg, usage))?;
    let args: Vec<&str> = inner.split(',').collect();
    let [a, b] = args.as_slice() else {
        return Err(spec_error(arg, format!("{usage}: two numbers")));
    };
    match name.trim() {
        "normal" => {
            let mean = finite(arg, "mean", a)?;
            let sd = finite(arg, "sd", b)?;
            if sd <= 0.0 {
                return Err(spec_error(arg, format!("sd: must be > 0, got {sd}")));
            }
            Ok(Distribution::Normal { mean, sd })
        }
        "uniform" => {
            let lo = finite(arg, "lo", a)?;
            let hi = finite(arg, "hi", b)?;
            if lo >= hi {
                return Err(spec_error(arg, format!("lo {lo} must be below hi {hi}")));
            }
            Ok(Distribution::Uniform { lo, hi })
        }
        other => Err(spec_error(
            arg,
            format!("unknown distribution `{other}`, {usage}"),
        )),
    }
}

/// The step the metrics are taken of: the scenario's first reference step,
/// from the setpoint just before it to its value.
#[derive(Clone, Copy, Debug, PartialEq)]
struct MeasuredStep {
    step: ReferenceStep,
    from: f64,
}

fn measured_step(scn: &Scenario) -> Option<MeasuredStep> {
    let reference = &scn.closed.as_ref()?.reference;
    let step = reference.steps.iter().flatten().next().copied()?;
    let before = reference.setpoint((step.t_s - scn.dt_s).max(0.0));
    let from = if step.t_s > 0.0 {
        axis_value(&before, step.axis)
    } else {
        axis_value(&reference.initial, step.axis)
    };
    Some(MeasuredStep { step, from })
}

fn measured_value(s: &State, axis: Axis) -> f64 {
    match axis {
        Axis::Roll => s.euler.x,
        Axis::Pitch => s.euler.y,
        Axis::Yaw => s.euler.z,
        Axis::Altitude => s.position.z,
    }
}

/// How one run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Ran to its duration.
    Ok,
    /// Stopped early: diverged, hit the Euler singularity, or the model failed.
    Diverged,
    /// Could not start: its scenario is invalid or the auto-tuner failed.
    Invalid,
}

impl Status {
    /// `ok`, `diverged` or `invalid`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Diverged => "diverged",
            Status::Invalid => "invalid",
        }
    }
}

/// The summary of one run: one CSV row.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// The run's index in the whole sweep.
    pub run: u64,
    /// The varied keys' values, in [`Plan::keys`] order.
    pub values: Vec<f64>,
    /// How it ended.
    pub status: Status,
    /// Step metrics up to the end (or the stop); `None` if it did not start.
    pub metrics: Option<StepMetrics>,
    /// Time the run reached \[s\].
    pub end_s: f64,
    /// The error that stopped it (empty for `ok`).
    pub message: String,
}

/// A validated sweep: the base scenario and the varied keys.
#[derive(Clone, Debug)]
pub struct Plan {
    name: String,
    base: Table,
    grid: Vec<(Key, Vec<f64>)>,
    random: Vec<(Key, Distribution)>,
    runs_per_point: u64,
    seed: u64,
    total: u64,
}

impl Plan {
    /// A sweep of the scenario `text` (named `name` in messages) over the
    /// `--set` arguments `sets` (a grid, every combination, the first key
    /// slowest) and the `--random` arguments `randoms`, each grid point run
    /// `runs` times with fresh draws seeded by `seed`. Refuses malformed
    /// specs, more than [`MAX_RUNS`] runs, and a base scenario or first run
    /// that is invalid or has no closed-loop reference step to measure.
    pub fn new(
        name: &str,
        text: &str,
        sets: &[String],
        randoms: &[String],
        runs: u64,
        seed: u64,
    ) -> Result<Plan, SweepError> {
        let base_scn = Scenario::parse(&Source { name, text })?;
        if measured_step(&base_scn).is_none() {
            return Err(SweepError::Plan(format!(
                "{name}: a sweep needs a closed-loop scenario ([controller]) with a [[reference.steps]] step to measure"
            )));
        }
        let base: Table = toml::from_str(text).map_err(|e| {
            SweepError::Plan(format!("{name}: {}", e.message().trim().replace('\n', " ")))
        })?;
        if sets.is_empty() && randoms.is_empty() {
            return Err(SweepError::Plan(
                "nothing to vary: give --set KEY=LO:HI:STEP or --random KEY=normal(MEAN,SD)".into(),
            ));
        }
        if sets.len() + randoms.len() > MAX_KEYS {
            return Err(SweepError::Plan(format!(
                "at most {MAX_KEYS} varied keys, got {}",
                sets.len() + randoms.len()
            )));
        }
        if runs == 0 {
            return Err(SweepError::Plan("--runs: must be at least 1".into()));
        }
        let mut grid = Vec::new();
        let mut seen: Vec<String> = Vec::new();
        for arg in sets {
            let (k, v) = split_arg(arg)?;
            let key = Key::parse(arg, k)?;
            grid.push((key, grid_values(arg, v)?));
        }
        let mut random = Vec::new();
        for arg in randoms {
            let (k, v) = split_arg(arg)?;
            let key = Key::parse(arg, k)?;
            random.push((key, distribution(arg, v)?));
        }
        for key in grid.iter().map(|g| &g.0).chain(random.iter().map(|r| &r.0)) {
            if seen.contains(&key.dotted) {
                return Err(SweepError::Plan(format!(
                    "`{}` is varied twice",
                    key.dotted
                )));
            }
            seen.push(key.dotted.clone());
            check_settable(&base, key)?;
        }
        let mut total: u64 = runs;
        for (_, values) in &grid {
            total = total.saturating_mul(values.len() as u64);
        }
        if total > MAX_RUNS {
            return Err(SweepError::Plan(format!(
                "{total} runs is more than the limit of {MAX_RUNS}: a coarser grid, fewer --runs, or several sweeps"
            )));
        }
        let plan = Plan {
            name: name.to_string(),
            base,
            grid,
            random,
            runs_per_point: runs,
            seed,
            total,
        };
        // The first run's scenario must be valid: a bad key or value is
        // reported now, with the scenario's own message, not in every row.
        plan.scenario(0)?;
        Ok(plan)
    }

    /// Number of runs.
    pub fn len(&self) -> u64 {
        self.total
    }

    /// Whether the sweep has no run (never: at least one is required).
    pub fn is_empty(&self) -> bool {
        self.total == 0
    }

    /// The varied keys, grid keys first, in argument order.
    pub fn keys(&self) -> impl Iterator<Item = &str> {
        self.grid
            .iter()
            .map(|(k, _)| k.dotted.as_str())
            .chain(self.random.iter().map(|(k, _)| k.dotted.as_str()))
    }

    /// The varied keys' values of run `run` (`run` < [`Plan::len`]).
    pub fn values(&self, run: u64) -> Vec<f64> {
        let mut point = run / self.runs_per_point;
        let mut grid_values = vec![0.0; self.grid.len()];
        for (slot, (_, values)) in grid_values.iter_mut().zip(&self.grid).rev() {
            let n = values.len() as u64;
            *slot = values[(point % n) as usize];
            point /= n;
        }
        // Each run its own generator, from the seed and the run index only.
        let mut rng = Rng::new(self.seed ^ run.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        grid_values.extend(self.random.iter().map(|(_, d)| d.draw(&mut rng)));
        grid_values
    }

    /// The scenario file text of run `run`.
    pub fn scenario_text(&self, run: u64) -> Result<String, SweepError> {
        let mut t = self.base.clone();
        let keys = self
            .grid
            .iter()
            .map(|(k, _)| k)
            .chain(self.random.iter().map(|(k, _)| k));
        for (key, value) in keys.zip(self.values(run)) {
            let path: Vec<&str> = key.path.iter().map(String::as_str).collect();
            let v = typed_like(lookup(&self.base, key), value);
            set_in(&mut t, &path, &key.name, Some(v));
        }
        let mut out = format!("# QuadLab sweep: `{}`, run {run}.\n", self.name);
        out.push_str(
            &toml::to_string(&t).map_err(|e| SweepError::Plan(format!("writing TOML: {e}")))?,
        );
        Ok(out)
    }

    fn scenario(&self, run: u64) -> Result<Scenario, SweepError> {
        let text = self.scenario_text(run)?;
        let name = format!("{} (run {run})", self.name);
        Ok(Scenario::parse(&Source {
            name: &name,
            text: &text,
        })?)
    }

    /// Runs run `run` to its end and summarises it.
    pub fn run(&self, run: u64) -> Outcome {
        let values = self.values(run);
        let invalid = |message: String| Outcome {
            run,
            values: values.clone(),
            status: Status::Invalid,
            metrics: None,
            end_s: 0.0,
            message,
        };
        let scn = match self.scenario(run) {
            Ok(s) => s,
            Err(e) => return invalid(e.to_string()),
        };
        let Some(m) = measured_step(&scn) else {
            return invalid("no reference step to measure".into());
        };
        let mut r = match Run::start(scn) {
            Ok(r) => r,
            Err(e) => return invalid(e.to_string()),
        };
        let mut metrics = StepMetricsBuilder::new(m.step.t_s, m.from, m.step.value);
        metrics.push(r.time_s(), measured_value(&r.state(), m.step.axis));
        let mut stop: Option<RunError> = None;
        loop {
            match r.step() {
                Ok(true) => metrics.push(r.time_s(), measured_value(&r.state(), m.step.axis)),
                Ok(false) => break,
                Err(e) => {
                    stop = Some(e);
                    break;
                }
            }
        }
        Outcome {
            run,
            values,
            status: if stop.is_some() {
                Status::Diverged
            } else {
                Status::Ok
            },
            metrics: Some(metrics.finish()),
            end_s: r.time_s(),
            message: stop.map(|e| e.to_string()).unwrap_or_default(),
        }
    }

    /// The CSV header: `run`, the keys, then the summary columns.
    pub fn header(&self) -> String {
        let mut h = String::from("run");
        for k in self.keys() {
            h.push(',');
            h.push_str(k);
        }
        h.push_str(
            ",status,overshoot_pct,settling_time_s,rise_time_s,final_error_pct,end_s,message",
        );
        h
    }
}

/// One CSV row of `o`, in [`Plan::header`] order (no newline). Numbers in
/// Rust's shortest round-trip form; an undefined metric is empty.
pub fn row(o: &Outcome) -> String {
    use std::fmt::Write;
    let mut s = o.run.to_string();
    for v in &o.values {
        let _ = write!(s, ",{v}");
    }
    let _ = write!(s, ",{}", o.status.name());
    let opt = |x: Option<f64>| x.map(|x| x.to_string()).unwrap_or_default();
    match &o.metrics {
        Some(m) => {
            let _ = write!(
                s,
                ",{},{},{},{}",
                m.overshoot_pct,
                opt(m.settling_time_s),
                opt(m.rise_time_s),
                m.steady_state_error_pct
            );
        }
        None => s.push_str(",,,,"),
    }
    let _ = write!(s, ",{}", o.end_s);
    if o.message.is_empty() {
        s.push(',');
    } else {
        let one_line = o.message.replace(['\n', '\r'], " ").replace('"', "\"\"");
        let _ = write!(s, ",\"{one_line}\"");
    }
    s
}

/// The slice `[start, end)` of `0..total` that shard `index` (1-based) of
/// `count` runs: contiguous, in order, so the shards' rows concatenated are
/// the whole sweep's.
pub fn shard_range(total: u64, index: u64, count: u64) -> Result<(u64, u64), SweepError> {
    if count == 0 || index == 0 || index > count {
        return Err(SweepError::Plan(format!(
            "--shard {index}/{count}: expected I/N with 1 <= I <= N"
        )));
    }
    let at = |i: u64| (u128::from(total) * u128::from(i) / u128::from(count)) as u64;
    Ok((at(index - 1), at(index)))
}

/// Parses `I/N` of `--shard`.
pub fn parse_shard(text: &str) -> Result<(u64, u64), SweepError> {
    let bad = || SweepError::Plan(format!("--shard {text}: expected I/N, e.g. 3/8"));
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let i: u64 = i.trim().parse().map_err(|_| bad())?;
    let n: u64 = n.trim().parse().map_err(|_| bad())?;
    shard_range(0, i, n)?;
    Ok((i, n))
}

/// The base's value at `key`, if it has one.
fn lookup<'a>(base: &'a Table, key: &Key) -> Option<&'a Value> {
    let mut t = base;
    for p in &key.path {
        t = t.get(p)?.as_table()?;
    }
    t.get(&key.name)
}

/// `value` as an integer where the base holds an integer and `value` is
/// whole (`sensors.seed`), else as a float.
fn typed_like(existing: Option<&Value>, value: f64) -> Value {
    match existing {
        Some(Value::Integer(_)) if value.fract() == 0.0 && value.abs() < 9.0e15 => {
            Value::Integer(value as i64)
        }
        _ => Value::Float(value),
    }
}

/// Refuses a key whose path runs through a value that is not a table
/// (e.g. `reference.steps.t`: `steps` is an array of tables), or that names
/// a table or an array: the sweep sets one number.
fn check_settable(base: &Table, key: &Key) -> Result<(), SweepError> {
    let mut t = base;
    let mut walked = Vec::new();
    for p in &key.path {
        walked.push(p.as_str());
        match t.get(p) {
            None => return Ok(()),
            Some(Value::Table(inner)) => t = inner,
            Some(_) => {
                return Err(SweepError::Plan(format!(
                    "`{}`: `{}` is not a table; a sweep sets one number in a table",
                    key.dotted,
                    walked.join(".")
                )));
            }
        }
    }
    match t.get(&key.name) {
        Some(Value::Table(_) | Value::Array(_)) => Err(SweepError::Plan(format!(
            "`{}` is a table or an array; a sweep sets one number",
            key.dotted
        ))),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FIG8: &str = include_str!("../../examples/scenarios/fig8-roll-step.toml");

    fn plan(sets: &[&str], randoms: &[&str], runs: u64) -> Result<Plan, SweepError> {
        let s: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let r: Vec<String> = randoms.iter().map(|s| s.to_string()).collect();
        Plan::new("fig8.toml", &short(FIG8), &s, &r, runs, 1)
    }

    /// fig8 at 3 s (settled), so the tests run quickly.
    fn short(text: &str) -> String {
        text.replace("duration = 5.0", "duration = 3.0")
    }

    #[test]
    fn grid_is_every_combination_first_key_slowest() {
        let p = plan(
            &["controller.roll_crossover=4:8:0.5", "vehicle.mass=0.4,0.5"],
            &[],
            1,
        )
        .unwrap();
        assert_eq!(p.len(), 9 * 2);
        assert_eq!(p.values(0), [4.0, 0.4]);
        assert_eq!(p.values(1), [4.0, 0.5]);
        assert_eq!(p.values(17), [8.0, 0.5]);
        let text = p.scenario_text(3).unwrap();
        assert!(text.contains("roll_crossover = 4.5"), "{text}");
        assert!(text.contains("mass = 0.5"), "{text}");
    }

    #[test]
    fn draws_depend_on_seed_and_run_only_and_follow_the_distribution() {
        let p = plan(&[], &["vehicle.mass=normal(0.468,0.02)"], 2000).unwrap();
        let a: Vec<f64> = (0..2000).map(|i| p.values(i)[0]).collect();
        // In any order: the same values.
        let b: Vec<f64> = (0..2000).rev().map(|i| p.values(i)[0]).collect();
        assert!(a.iter().eq(b.iter().rev()));
        let mean = a.iter().sum::<f64>() / a.len() as f64;
        let sd = (a.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
        // 2000 draws: the mean within 5 standard errors (0.02/√2000 ≈ 4.5e-4),
        // the sd within 10 %.
        assert!((mean - 0.468).abs() < 2.3e-3, "{mean}");
        assert!((sd / 0.02 - 1.0).abs() < 0.1, "{sd}");
        let u = plan(&[], &["vehicle.mass=uniform(0.4,0.5)"], 500).unwrap();
        assert!((0..500).all(|i| (0.4..0.5).contains(&u.values(i)[0])));
    }

    #[test]
    fn a_run_is_measured_and_a_bad_run_is_a_row_not_an_abort() {
        let p = plan(&["controller.roll_crossover=6,400"], &[], 1).unwrap();
        let ok = p.run(0);
        assert_eq!(ok.status, Status::Ok, "{}", ok.message);
        let m = ok.metrics.unwrap();
        // fig8 rises in under a second and settles (2 % band) well before
        // the end, 2.5 s after the step.
        assert!(m.rise_time_s.is_some_and(|t| t < 1.0), "{m:?}");
        assert!(m.settling_time_s.is_some_and(|t| t < 2.0), "{m:?}");
        assert!(m.steady_state_error_pct.abs() < 2.0, "{m:?}");
        assert!(m.overshoot_pct < 30.0, "{m:?}");
        assert_eq!(ok.end_s, 3.0);
        let row_text = row(&ok);
        assert!(row_text.starts_with("0,6,ok,"), "{row_text}");
        assert_eq!(row_text.split(',').count(), p.header().split(',').count());
        // 400 rad/s at a 10 ms control period is above the Nyquist limit
        // (π / 0.01 s): the scenario refuses it, and the row says so.
        let bad = p.run(1);
        assert_eq!(bad.status, Status::Invalid);
        assert!(bad.message.contains("roll_crossover"), "{}", bad.message);
        assert!(row(&bad).ends_with('"'), "{}", row(&bad));
    }

    #[test]
    fn bad_specs_are_refused_with_clear_messages() {
        let err = |sets: &[&str], randoms: &[&str], runs: u64| {
            plan(sets, randoms, runs).unwrap_err().to_string()
        };
        assert_eq!(
            err(&["controller.roll_crossover=8:4:0.5"], &[], 1),
            "controller.roll_crossover=8:4:0.5: end 4 is below start 8 (LO:HI:STEP)"
        );
        assert_eq!(
            err(&["controller.roll_crossover=4:8:0"], &[], 1),
            "controller.roll_crossover=4:8:0: step: must be > 0, got 0"
        );
        assert!(err(&["vehicle.mass=nan"], &[], 1).contains("must be finite"));
        assert!(err(&["vehicle.mass=0:1:1e-9"], &[], 1).contains("more than 1000000"));
        assert!(
            err(&["vehicle.mass=0.4,0.5"], &[], 600_000).contains("more than the limit"),
            "{}",
            err(&["vehicle.mass=0.4,0.5"], &[], 600_000)
        );
        assert_eq!(
            err(&[], &["vehicle.mass=normal(0.468,-1)"], 10),
            "vehicle.mass=normal(0.468,-1): sd: must be > 0, got -1"
        );
        assert!(err(&[], &["vehicle.mass=gauss(1,2)"], 10).contains("unknown distribution"));
        assert!(err(&[], &["vehicle.mass=uniform(2,1)"], 10).contains("must be below"));
        assert!(err(&["vehicle.mass"], &[], 1).contains("expected KEY=VALUE"));
        assert!(err(&["vehicle..mass=1"], &[], 1).contains("not a scenario key"));
        // An unknown key: the scenario's own message names it.
        let e = err(&["vehicle.mas=0.5"], &[], 1);
        assert!(e.contains("mas"), "{e}");
        // A value the scenario refuses, in the first run: refused up front.
        let e = err(&["vehicle.mass=-1"], &[], 1);
        assert!(e.contains("mass"), "{e}");
        assert!(err(&["reference.steps.t=1"], &[], 1).contains("not a table"));
        assert!(err(&[], &[], 1).contains("nothing to vary"));
        assert!(
            err(&["vehicle.mass=0.5"], &["vehicle.mass=normal(1,1)"], 1).contains("varied twice")
        );
        assert!(err(&["vehicle.mass=0.5"], &[], 0).contains("--runs"));
        // Open loop: nothing to measure.
        let open = include_str!("../../examples/scenarios/hover-open-loop.toml");
        let e = Plan::new("hover.toml", open, &["vehicle.mass=0.5".into()], &[], 1, 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("closed-loop"), "{e}");
    }

    #[test]
    fn shards_cover_the_runs_once_in_order() {
        for (total, n) in [(10, 3), (3, 5), (10_000, 7), (0, 2)] {
            let mut next = 0;
            for i in 1..=n {
                let (a, b) = shard_range(total, i, n).unwrap();
                assert_eq!(a, next);
                next = b;
            }
            assert_eq!(next, total);
        }
        assert!(parse_shard("0/3").is_err());
        assert!(parse_shard("4/3").is_err());
        assert!(parse_shard("x").is_err());
        assert_eq!(parse_shard("2/3").unwrap(), (2, 3));
    }
}
