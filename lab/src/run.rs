//! One run of a [`Scenario`], stepped by its caller: `quadlab simulate`
//! drives it to the end, the browser's session one frame at a time. Open
//! loop it is the [`Simulator`] fed the scenario's rotor-speed inputs; closed
//! loop it is the [`ClosedLoop`], with the axes that have no gains
//! auto-tuned first. Its CSV is written by [`crate::csv`].

use quadlab_core::analysis::autotune::AxisTune;
use quadlab_core::model::state::State;
use quadlab_core::sim::Simulator;
use quadlab_core::sim::closed_loop::ClosedLoop;

use crate::error::RunError;
use crate::scenario::Scenario;

/// The stepping engine of a run.
#[allow(clippy::large_enum_variant)] // one per run, never moved in a loop
enum Engine {
    /// Open loop, with the index of the next input to apply.
    Open { sim: Simulator, next_input: usize },
    /// Closed loop.
    Closed(Box<ClosedLoop>),
}

/// What a closed-loop run reports besides its CSV: how often the
/// stabilizer clamped a motor command or saturated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Diagnostics {
    /// Motor commands clamped to 0–100 %, summed over ticks and motors.
    pub clamped_commands: u64,
    /// Control ticks with at least one command clamped.
    pub saturated_ticks: u64,
    /// Control ticks run.
    pub ticks: u64,
}

/// One run of a scenario at step `n` (time n·dt).
pub struct Run {
    scenario: Scenario,
    engine: Engine,
    n: u64,
    tuning: Vec<AxisTune>,
}

impl Run {
    /// Starts `scenario` at t = 0, tuning (closed loop) the axes whose gains
    /// the file does not give.
    pub fn start(scenario: Scenario) -> Result<Run, RunError> {
        let mut tuning = Vec::new();
        let engine = match &scenario.closed {
            Some(spec) => {
                let (controller, reports) = spec.tuned(&scenario, false)?;
                tuning = reports;
                Engine::Closed(Box::new(spec.simulator(&scenario, controller)?))
            }
            None => Engine::Open {
                sim: scenario.simulator()?,
                next_input: 1,
            },
        };
        Ok(Run {
            scenario,
            engine,
            n: 0,
            tuning,
        })
    }

    /// Advances one step of dt (open loop: then applies the input that
    /// starts at the new step). Returns `Ok(false)`, doing nothing, once the
    /// run is at its duration; on `Err` the run must not be stepped again.
    pub fn step(&mut self) -> Result<bool, RunError> {
        if self.done() {
            return Ok(false);
        }
        let n = self.n + 1;
        match &mut self.engine {
            Engine::Open { sim, next_input } => {
                sim.step()?;
                if let Some((step, w)) = self.scenario.inputs.get(*next_input)
                    && *step == n
                {
                    sim.set_rotor_speeds(*w)?;
                    *next_input += 1;
                }
            }
            Engine::Closed(sim) => sim.step()?,
        }
        self.n = n;
        Ok(true)
    }

    /// Whether the run reached its duration.
    pub fn done(&self) -> bool {
        self.n >= self.scenario.n_steps
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.n
    }

    /// Time [s] of the current step.
    pub fn time_s(&self) -> f64 {
        self.scenario.time_of_step(self.n)
    }

    /// The true state now.
    pub fn state(&self) -> State {
        match &self.engine {
            Engine::Open { sim, .. } => sim.state(),
            Engine::Closed(sim) => sim.state(),
        }
    }

    /// The scenario being run.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The closed loop, if the run is closed loop.
    pub fn closed_loop(&self) -> Option<&ClosedLoop> {
        match &self.engine {
            Engine::Closed(sim) => Some(sim),
            Engine::Open { .. } => None,
        }
    }

    /// The closed loop, to push it or move its reference.
    pub fn closed_loop_mut(&mut self) -> Option<&mut ClosedLoop> {
        match &mut self.engine {
            Engine::Closed(sim) => Some(sim),
            Engine::Open { .. } => None,
        }
    }

    /// The auto-tuner's reports for the axes it tuned (empty in open loop
    /// or when the scenario gives every gain).
    pub fn tuning(&self) -> &[AxisTune] {
        &self.tuning
    }

    /// The closed loop's clamping and saturation counts so far (`None` in
    /// open loop).
    pub fn diagnostics(&self) -> Option<Diagnostics> {
        let st = self.closed_loop()?.stabilizer().stats();
        Some(Diagnostics {
            clamped_commands: st.n_clamped_commands,
            saturated_ticks: st.n_saturated_ticks,
            ticks: st.n_ticks,
        })
    }
}
