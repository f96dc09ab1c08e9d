//! The CSV of a run (`docs/scenarios.md`): one header per kind of run and one
//! row writer, shared by `quadlab simulate` and the browser's session, so the
//! browser's export is the CLI's output byte for byte.

use std::io::Write;

pub use crate::num::{Num, Short};

use crate::error::{RunError, one_line};
use crate::run::Run;

/// The open-loop columns, the start of every header.
macro_rules! open_loop_columns {
    () => {
        "t,x,y,z,vx,vy,vz,phi,theta,psi,p,q,r,w1,w2,w3,w4"
    };
}

/// The CSV header of an open-loop run.
pub const OPEN_LOOP_HEADER: &str = open_loop_columns!();

/// The CSV header of a closed-loop run: the open-loop columns, then the
/// reference, the estimate and the motor commands.
pub const CLOSED_LOOP_HEADER: &str = concat!(
    open_loop_columns!(),
    ",phi_ref,theta_ref,psi_ref,z_ref,phi_est,theta_est,psi_est,u1,u2,u3,u4"
);

/// The header of `run`'s CSV, with its newline.
pub fn write_header(out: &mut dyn Write, run: &Run) -> std::io::Result<()> {
    let header = if run.closed_loop().is_some() {
        CLOSED_LOOP_HEADER
    } else {
        OPEN_LOOP_HEADER
    };
    writeln!(out, "{header}")
}

/// The row of `run` now (its time and state; in closed loop also the
/// reference, the estimate and the commands), with its newline.
pub fn write_row(out: &mut dyn Write, run: &Run) -> std::io::Result<()> {
    let s = run.state();
    write!(out, "{}", Num(run.time_s()))?;
    for v in [s.position, s.velocity, s.euler, s.body_rates] {
        write!(out, ",{},{},{}", Num(v.x), Num(v.y), Num(v.z))?;
    }
    let [w1, w2, w3, w4] = s.rotor_speeds.map(Num);
    write!(out, ",{w1},{w2},{w3},{w4}")?;
    let Some(sim) = run.closed_loop() else {
        return writeln!(out);
    };
    let stab = sim.stabilizer();
    let sp = stab.setpoint();
    let est = stab.estimate();
    let u = stab.commands().commands_pct;
    writeln!(
        out,
        ",{},{},{},{},{},{},{},{},{},{},{}",
        Num(sp.euler_rad.x),
        Num(sp.euler_rad.y),
        Num(sp.euler_rad.z),
        Num(sp.altitude_m),
        Num(est.euler_rad.x),
        Num(est.euler_rad.y),
        Num(est.euler_rad.z),
        Num(u[0]),
        Num(u[1]),
        Num(u[2]),
        Num(u[3])
    )
}

/// Why [`write_run`] stopped.
#[derive(Debug, thiserror::Error)]
pub enum WriteRunError {
    /// Writing failed.
    #[error("writing output")]
    Write(#[source] std::io::Error),
    /// A step failed (divergence or singularity); the rows before it stay
    /// written.
    #[error(transparent)]
    Run(#[from] RunError),
}

/// Writes the CSV of `run` from its current step to its end: the header,
/// the current row, then one row per step (what `quadlab simulate` writes).
/// Does not flush.
pub fn write_run(out: &mut dyn Write, run: &mut Run) -> Result<(), WriteRunError> {
    write_run_observed(out, run, |_| {})
}

/// [`write_run`], calling `on_step(n)` after each step `n` (1-based), so a
/// caller can show progress on a long run.
pub fn write_run_observed(
    out: &mut dyn Write,
    run: &mut Run,
    mut on_step: impl FnMut(u64),
) -> Result<(), WriteRunError> {
    write_header(out, run).map_err(WriteRunError::Write)?;
    write_row(out, run).map_err(WriteRunError::Write)?;
    let mut n = 0u64;
    while run.step()? {
        write_row(out, run).map_err(WriteRunError::Write)?;
        n += 1;
        on_step(n);
    }
    Ok(())
}

/// A CSV that `quadlab identify` cannot use: the file, the line and what is
/// wrong, one line.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct CsvError(pub String);

macro_rules! csv_error {
    ($($arg:tt)*) => { CsvError(format!($($arg)*)) };
}

/// The columns of a CSV with a header ([`columns`]), and the 1-based file
/// line of each row.
pub struct Columns {
    /// One vector per wanted column, one value per row.
    pub values: Vec<Vec<f64>>,
    /// The 1-based file line of each row.
    pub lines: Vec<usize>,
}

/// Reads columns of a CSV with a header; `A-B` gives a difference. Blank
/// lines and `#` comments are skipped; every value must be a finite number
/// (`nan`, `inf` and `1e999` are refused with their line and column).
pub fn columns(name: &str, text: &str, wanted: &[&str]) -> Result<Columns, CsvError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let Some((_, header)) = lines.next() else {
        return Err(csv_error!("{name}: empty file"));
    };
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let index = |c: &str| {
        cols.iter().position(|h| *h == c).ok_or_else(|| {
            CsvError(format!(
                "{name}: no column '{}' (columns: {})",
                one_line(c),
                one_line(&cols.join(","))
            ))
        })
    };
    let mut picks = Vec::new();
    for w in wanted {
        let pick = match w.split_once('-') {
            Some((a, b)) if !a.is_empty() && index(w).is_err() => (index(a)?, Some(index(b)?)),
            _ => (index(w)?, None),
        };
        picks.push(pick);
    }
    let mut out = Columns {
        values: vec![Vec::new(); wanted.len()],
        lines: Vec::new(),
    };
    for (line_idx, line) in lines {
        let vals: Vec<&str> = line.split(',').map(str::trim).collect();
        let get = |i: usize| -> Result<f64, CsvError> {
            let at = || {
                format!(
                    "{name}: line {}: column {} ({})",
                    line_idx + 1,
                    i + 1,
                    cols[i]
                )
            };
            let Some(text) = vals.get(i) else {
                return Err(csv_error!("{}: missing", at()));
            };
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(csv_error!(
                    "{}: must be a finite number, got '{}'",
                    at(),
                    one_line(text)
                )),
                Err(_) => Err(csv_error!(
                    "{}: is not a number: '{}'",
                    at(),
                    one_line(text)
                )),
            }
        };
        for (o, (a, b)) in out.values.iter_mut().zip(&picks) {
            let v = get(*a)? - b.map(get).transpose()?.unwrap_or(0.0);
            o.push(v);
        }
        out.lines.push(line_idx + 1);
    }
    Ok(out)
}

/// The largest jump of a row's time step from the median step: a recording
/// with a gap (or a stray `t = 1e308` at its end) is not evenly sampled, and
/// the fit would take it to be.
pub const MAX_STEP_RATIO: f64 = 1.5;

/// The mean time step of `t` \[s\] after checking that it strictly increases
/// and is evenly spaced (each step within [`MAX_STEP_RATIO`] of the median),
/// naming the first row that is not.
pub fn even_time_step(name: &str, t: &[f64], lines: &[usize]) -> Result<f64, CsvError> {
    let steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    for (i, step) in steps.iter().enumerate() {
        if step.is_nan() || *step <= 0.0 {
            return Err(csv_error!(
                "{name}: line {}: t = {} does not increase (line {}: t = {}); \
                 the t column must strictly increase",
                lines[i + 1],
                Short(t[i + 1]),
                lines[i],
                Short(t[i])
            ));
        }
    }
    let mut sorted = steps.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    for (i, step) in steps.iter().enumerate() {
        if !step.is_finite() || *step > MAX_STEP_RATIO * median || *step < median / MAX_STEP_RATIO {
            return Err(csv_error!(
                "{name}: line {}: t = {} is {} s after the row before, but the rows are {} s \
                 apart; identify needs evenly spaced rows",
                lines[i + 1],
                Short(t[i + 1]),
                Short(*step),
                Short(median)
            ));
        }
    }
    Ok((t[t.len() - 1] - t[0]) / (t.len() - 1) as f64)
}
