//! One live run of a [`Setup`], stepped by the caller (the browser's frame
//! loop), recording the `quadlab simulate` CSV as it goes.
//!
//! A session is the scenario's run split into single steps: the open-loop
//! [`Simulator`] or the closed-loop
//! [`ClosedLoop`](quadlab_core::sim::closed_loop::ClosedLoop) (auto-tuning the axes
//! without gains exactly as the CLI does), plus optionally a second model in
//! lockstep. Its [`Session::csv`] is byte for byte what `quadlab simulate`
//! writes for [`Setup::scenario_toml`] — unless the user pushed the vehicle
//! or nudged the reference, which the CSV then reflects.
//!
//! The compared model is driven open loop by the primary's rotor speeds
//! (the same inputs, step by step), so the residual shows the models'
//! difference and not a second controller's reaction. Disturbance forces and
//! torques act on the primary only.

use quadlab_core::analysis::autotune::AxisTune;
use quadlab_core::analysis::metrics::{StepMetrics, StepMetricsBuilder};
use quadlab_core::flight::commander::{Axis, Reference};
use quadlab_core::model::params::{MotorLayout, VehicleParams};
use quadlab_core::model::state::{N_MOTORS, State};
use quadlab_core::sim::disturbance::{Disturbance, Profile};
use quadlab_core::sim::{ModelKind, SimError, Simulator};

use crate::error::{RunError, ScenarioError};
use crate::run::Run;
use crate::scenario::{Scenario, Source};
use crate::setup::Setup;

/// Why a session could not start, or a change to it was refused.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// The set-up's scenario is invalid (the message names the field).
    #[error(transparent)]
    Setup(#[from] crate::setup::SetupError),
    /// The scenario file is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The run could not start (tuning or the simulator refused).
    #[error(transparent)]
    Run(#[from] RunError),
    /// A compared model on the rig.
    #[error("compare: the single-axis rig has one model; compare needs a free vehicle")]
    CompareOnRig,
    /// The compared model refused to start.
    #[error("compare: {0}")]
    Compare(Box<SimError>),
    /// A push with a non-finite torque or a non-positive duration.
    #[error(
        "push: torque must be finite and duration > 0 s, got {torque_body_nm:?} N m for {duration_s} s"
    )]
    InvalidPush {
        /// The torque asked for [N m].
        torque_body_nm: [f64; 3],
        /// The duration asked for [s].
        duration_s: f64,
    },
    /// A push in open loop.
    #[error("push: this scenario runs open loop; pushes need the closed loop")]
    PushOpenLoop,
    /// No room left for another disturbance.
    #[error("push: too many disturbances in this run already (reset to push again)")]
    TooManyPushes,
    /// A non-finite nudge.
    #[error("nudge: the change must be finite")]
    InvalidNudge,
    /// A nudge in open loop.
    #[error("nudge: this scenario runs open loop; it has no reference")]
    NudgeOpenLoop,
}

/// What the page draws at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time [s].
    pub t_s: f64,
    /// The true state.
    pub state: State,
    /// Reference roll, pitch, yaw [rad] (the state's own angles in open loop).
    pub euler_ref_rad: [f64; 3],
    /// Reference altitude [m].
    pub z_ref_m: f64,
    /// The estimator's roll, pitch, yaw [rad] (the true ones in open loop).
    pub euler_est_rad: [f64; 3],
    /// Motor commands [%] (0–100; zero in open loop).
    pub commands_pct: [f64; N_MOTORS],
    /// Thrust of each rotor, k ω² [N].
    pub thrust_n: [f64; N_MOTORS],
    /// The compared model's state, while it runs.
    pub compare: Option<State>,
    /// max |Δφ|, |Δθ|, |Δψ| between the two models [rad].
    pub residual_rad: Option<f64>,
    /// |Δposition| between the two models [m].
    pub residual_m: Option<f64>,
}

/// A roll, pitch, yaw or altitude step to measure.
struct StepWatch {
    axis: Axis,
    t_step_s: f64,
    builder: StepMetricsBuilder,
}

/// One live run.
pub struct Session {
    run: Run,
    csv: Vec<u8>,
    stop: Option<String>,
    compare: Option<(ModelKind, Simulator)>,
    compare_stop: Option<String>,
    watch: Option<StepWatch>,
    edited: bool,
}

fn axis_value(s: &State, axis: Axis) -> f64 {
    match axis {
        Axis::Roll => s.euler.x,
        Axis::Pitch => s.euler.y,
        Axis::Yaw => s.euler.z,
        Axis::Altitude => s.position.z,
    }
}

impl Session {
    /// Starts the run of `setup` at t = 0, tuning the axes that have no gains.
    pub fn start(setup: &Setup) -> Result<Session, SessionError> {
        let text = setup.scenario_toml()?;
        let mut session = Session::from_scenario_text(setup.scenario(), &text)?;
        if let Some(kind) = setup.compare() {
            session.compare_with(kind)?;
        }
        Ok(session)
    }

    /// Starts the run of a scenario file's text.
    pub fn from_scenario_text(name: &str, text: &str) -> Result<Session, SessionError> {
        let run = Run::start(Scenario::parse(&Source { name, text })?)?;
        let mut csv = Vec::new();
        // Writing to a `Vec` cannot fail.
        let _ = crate::csv::write_header(&mut csv, &run);
        let _ = crate::csv::write_row(&mut csv, &run);
        let watch = run
            .scenario()
            .closed
            .as_ref()
            .and_then(|spec| spec.reference.steps.iter().flatten().next())
            .map(|step| StepWatch {
                axis: step.axis,
                t_step_s: step.t_s,
                builder: StepMetricsBuilder::new(
                    step.t_s,
                    axis_value(&run.state(), step.axis),
                    step.value,
                ),
            });
        Ok(Session {
            run,
            csv,
            stop: None,
            compare: None,
            compare_stop: None,
            watch,
            edited: false,
        })
    }

    /// Runs `kind` in lockstep from now on (from the scenario's initial
    /// state if called at t = 0), driven by the primary's rotor speeds.
    pub fn compare_with(&mut self, kind: ModelKind) -> Result<(), SessionError> {
        let scenario = self.run.scenario();
        if scenario.rig {
            return Err(SessionError::CompareOnRig);
        }
        let sim = Simulator::new(
            kind.build(scenario.params),
            scenario.integrator,
            scenario.dt_s,
            &self.state(),
        )
        .map_err(|e| SessionError::Compare(Box::new(e)))?;
        self.compare = Some((kind, sim));
        self.compare_stop = None;
        Ok(())
    }

    /// The compared model, if any.
    pub fn compared_model(&self) -> Option<ModelKind> {
        self.compare.as_ref().map(|(k, _)| *k)
    }

    /// Why the compared model stopped (it diverged or hit the singularity),
    /// if it did; the primary run goes on.
    pub fn compare_stop(&self) -> Option<&str> {
        self.compare_stop.as_deref()
    }

    /// Advances one step of dt and records its CSV row. Returns `false` (and
    /// does nothing) once the run is done or stopped.
    pub fn step(&mut self) -> bool {
        if self.done() || self.stop.is_some() {
            return false;
        }
        // The rotor speeds in effect during this step (set at the last
        // control tick or input switch), which the compared model gets too.
        let rotor_speeds = self.state().rotor_speeds;
        if let Err(e) = self.run.step() {
            self.stop = Some(e.to_string());
            return false;
        }
        let _ = crate::csv::write_row(&mut self.csv, &self.run);
        let t = self.run.time_s();
        let state = self.state();
        if let Some(w) = &mut self.watch
            && t >= w.t_step_s
        {
            w.builder.push(t, axis_value(&state, w.axis));
        }
        if let Some((_, sim)) = &mut self.compare {
            let r = match sim.set_rotor_speeds(rotor_speeds) {
                Ok(()) => sim.step().map_err(|e| e.to_string()),
                Err(e) => Err(e.to_string()),
            };
            if let Err(e) = r {
                self.compare_stop = Some(e);
                self.compare = None;
            }
        }
        true
    }

    /// Whether the run reached its duration.
    pub fn done(&self) -> bool {
        self.run.done()
    }

    /// Why the run stopped early (divergence or singularity: time, variable,
    /// last good state), if it did.
    pub fn stop(&self) -> Option<&str> {
        self.stop.as_deref()
    }

    /// Time [s].
    pub fn time_s(&self) -> f64 {
        self.run.time_s()
    }

    /// Step [s].
    pub fn dt_s(&self) -> f64 {
        self.run.scenario().dt_s
    }

    /// Duration [s].
    pub fn duration_s(&self) -> f64 {
        let scenario = self.run.scenario();
        scenario.time_of_step(scenario.n_steps)
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.run.steps()
    }

    /// The true state now.
    pub fn state(&self) -> State {
        self.run.state()
    }

    /// The vehicle.
    pub fn params(&self) -> &VehicleParams {
        &self.run.scenario().params
    }

    /// The motor layout (positions [m], spins), for the diagram and the 3D view.
    pub fn layout(&self) -> &MotorLayout {
        self.run.scenario().params.layout()
    }

    /// Whether the run is closed loop.
    pub fn is_closed_loop(&self) -> bool {
        self.run.closed_loop().is_some()
    }

    /// Whether this is the single-axis rig.
    pub fn is_rig(&self) -> bool {
        self.run.scenario().rig
    }

    /// The model.
    pub fn model(&self) -> ModelKind {
        self.run.scenario().model
    }

    /// What the page draws now.
    pub fn sample(&self) -> Sample {
        let state = self.state();
        let k = self.run.scenario().params.thrust_coefficient();
        let thrust_n = state.rotor_speeds.map(|w| k * w * w);
        let e = [state.euler.x, state.euler.y, state.euler.z];
        let (euler_ref_rad, z_ref_m, euler_est_rad, commands_pct) = match self.run.closed_loop() {
            Some(sim) => {
                let st = sim.stabilizer();
                let sp = st.setpoint();
                let est = st.estimate();
                (
                    [sp.euler_rad.x, sp.euler_rad.y, sp.euler_rad.z],
                    sp.altitude_m,
                    [est.euler_rad.x, est.euler_rad.y, est.euler_rad.z],
                    st.commands().commands_pct,
                )
            }
            None => (e, state.position.z, e, [0.0; N_MOTORS]),
        };
        let compare = self.compare.as_ref().map(|(_, s)| s.state());
        let residual_rad = compare.map(|c| (c.euler - state.euler).amax());
        let residual_m = compare.map(|c| (c.position - state.position).norm());
        Sample {
            t_s: self.time_s(),
            state,
            euler_ref_rad,
            z_ref_m,
            euler_est_rad,
            commands_pct,
            thrust_n,
            compare,
            residual_rad,
            residual_m,
        }
    }

    /// The CSV so far: the `quadlab simulate` header and one row per step.
    pub fn csv(&self) -> &str {
        std::str::from_utf8(&self.csv).unwrap_or("")
    }

    /// Whether a push or a nudge changed the run (so the CSV no longer
    /// matches `quadlab simulate` on the scenario).
    pub fn edited(&self) -> bool {
        self.edited
    }

    /// The auto-tuner's reports for the axes it tuned (empty in open loop
    /// or when the scenario gives every gain).
    pub fn tuning(&self) -> &[AxisTune] {
        self.run.tuning()
    }

    /// The measured metrics of the scenario's first reference step, once the
    /// run is past it: `(axis, metrics)`.
    pub fn measured(&self) -> Option<(Axis, StepMetrics)> {
        let w = self.watch.as_ref()?;
        (self.time_s() > w.t_step_s).then(|| (w.axis, w.builder.finish()))
    }

    /// Pushes the vehicle: a body torque [N m] for `duration_s` [s] from now
    /// (closed loop only). `Err` says why not.
    pub fn push(&mut self, torque_body_nm: [f64; 3], duration_s: f64) -> Result<(), SessionError> {
        if !(duration_s.is_finite() && duration_s > 0.0)
            || torque_body_nm.iter().any(|x| !x.is_finite())
        {
            return Err(SessionError::InvalidPush {
                torque_body_nm,
                duration_s,
            });
        }
        let t_s = self.time_s();
        let Some(sim) = self.run.closed_loop_mut() else {
            return Err(SessionError::PushOpenLoop);
        };
        let added = sim.disturbances_mut().add(Disturbance {
            profile: Profile::Impulse { t_s, duration_s },
            force_in_world_n: nalgebra::Vector3::zeros(),
            torque_in_body_n_m: nalgebra::Vector3::from(torque_body_nm),
        });
        if !added {
            return Err(SessionError::TooManyPushes);
        }
        self.edited = true;
        Ok(())
    }

    /// Moves the roll and pitch reference by the given angles [rad] from now
    /// on (closed-loop angle references; later scheduled steps are dropped).
    pub fn nudge_reference(&mut self, droll_rad: f64, dpitch_rad: f64) -> Result<(), SessionError> {
        if !(droll_rad.is_finite() && dpitch_rad.is_finite()) {
            return Err(SessionError::InvalidNudge);
        }
        let Some(sim) = self.run.closed_loop_mut() else {
            return Err(SessionError::NudgeOpenLoop);
        };
        let mut sp = *sim.stabilizer().setpoint();
        let limit = 30f64.to_radians();
        sp.euler_rad.x = (sp.euler_rad.x + droll_rad).clamp(-limit, limit);
        sp.euler_rad.y = (sp.euler_rad.y + dpitch_rad).clamp(-limit, limit);
        sim.set_reference(Reference::hold(sp));
        self.watch = None;
        self.edited = true;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::setup::BUILTIN_SCENARIOS;

    /// What `quadlab simulate` writes: the CSV and the error, if any.
    fn cli_csv(name: &str, text: &str) -> (String, Option<String>) {
        let scn = Scenario::parse(&Source { name, text }).unwrap();
        let mut run = Run::start(scn).unwrap();
        let mut out = Vec::new();
        let r = crate::csv::write_run(&mut out, &mut run);
        (
            String::from_utf8(out).unwrap(),
            r.err().map(|e| e.to_string()),
        )
    }

    fn run_to_end(s: &mut Session) {
        while s.step() {}
    }

    #[test]
    fn session_csv_is_the_cli_csv_for_every_builtin_scenario() {
        for (name, text) in BUILTIN_SCENARIOS {
            // Keep the long ones short: the equality is per row.
            let text = text
                .replace("duration = 21.0", "duration = 4.0")
                .replace("duration = 20.0", "duration = 3.0");
            let (expected, cli_err) = cli_csv(name, &text);
            let mut s = Session::from_scenario_text(name, &text).unwrap();
            run_to_end(&mut s);
            assert_eq!(
                s.stop().is_some(),
                cli_err.is_some(),
                "{name}: {:?}",
                s.stop()
            );
            assert!(s.csv() == expected, "{name}: CSV differs");
        }
    }

    #[test]
    fn fig8_from_the_default_setup_matches_and_measures_the_step() {
        let setup = Setup::default();
        let mut s = Session::start(&setup).unwrap();
        assert_eq!(s.tuning().len(), 4);
        assert!(s.measured().is_none());
        run_to_end(&mut s);
        assert!(s.done() && s.stop().is_none());
        let (expected, _) = cli_csv("fig8", &setup.scenario_toml().unwrap());
        assert!(s.csv() == expected);
        let (axis, m) = s.measured().unwrap();
        assert_eq!(axis, Axis::Roll);
        assert!(
            m.overshoot_pct < 5.0 && m.settling_time_s.is_some(),
            "{m:?}"
        );
        assert!(!s.step(), "stepping past the end does nothing");
    }

    #[test]
    fn a_diverging_run_stops_with_the_reason_and_no_nan_rows() {
        let mut setup = Setup::default();
        setup.set("roll_kp", "-5").unwrap();
        let mut s = Session::start(&setup).unwrap();
        run_to_end(&mut s);
        let why = s.stop().unwrap();
        assert!(why.contains("t ="), "{why}");
        assert!(!s.csv().contains("NaN") && !s.csv().contains("inf"));
        let sample = s.sample();
        assert!(sample.state.first_non_finite().is_none());
    }

    #[test]
    fn the_printed_lagrange_model_drifts_from_newton_euler_and_the_corrected_does_not() {
        let mut residual = Vec::new();
        for kind in [ModelKind::Lagrange, ModelKind::LagrangePrinted] {
            let mut setup = Setup::default();
            setup.set("compare", kind.name()).unwrap();
            let mut s = Session::start(&setup).unwrap();
            assert_eq!(s.compared_model(), Some(kind));
            for _ in 0..2000 {
                s.step();
            }
            residual.push(s.sample().residual_rad.unwrap_or(f64::INFINITY));
        }
        assert!(residual[0] < 1e-6, "corrected: {residual:?}");
        assert!(residual[1] > 1e-3, "printed: {residual:?}");
    }

    #[test]
    fn push_and_nudge_change_the_run_and_are_flagged() {
        let mut base = Session::start(&Setup::default()).unwrap();
        let mut pushed = Session::start(&Setup::default()).unwrap();
        for _ in 0..100 {
            base.step();
            pushed.step();
        }
        pushed.push([0.05, 0.0, 0.0], 0.05).unwrap();
        assert!(pushed.push([f64::NAN, 0.0, 0.0], 0.05).is_err());
        for _ in 0..100 {
            base.step();
            pushed.step();
        }
        assert!(pushed.edited() && !base.edited());
        assert!((pushed.state().euler.x - base.state().euler.x).abs() > 1e-3);
        pushed.nudge_reference(0.1, 0.0).unwrap();
        for _ in 0..10 {
            pushed.step();
        }
        assert!((pushed.sample().euler_ref_rad[0] - 0.1).abs() < 1e-12);
        let mut open = Setup::default();
        open.set("scenario", "hover-open-loop").unwrap();
        let mut s = Session::start(&open).unwrap();
        assert!(s.push([0.1, 0.0, 0.0], 0.1).is_err());
        assert!(s.nudge_reference(0.1, 0.0).is_err());
    }
}
