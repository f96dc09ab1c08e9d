//! The CSV of a run (`docs/scenarios.md`): one header per kind of run and one
//! row writer, shared by `quadlab simulate` and the browser's session, so the
//! browser's export is the CLI's output byte for byte.

use std::io::Write;

use crate::error::RunError;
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

/// Shortest round-trip decimal; exponent form for very small or large magnitudes.
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || (1e-4..1e15).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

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
