//! Simulation: what runs a model forward in time.
//!
//! This module is the fixed-step open-loop [`Simulator`]: a model, an
//! integrator, and the checks that stop a run at the Euler-angle singularity
//! or on divergence, so no NaN is ever propagated. `step()` does not
//! allocate. Around it: the integrators ([`integrate`]: RK4, explicit Euler,
//! Dormand–Prince 5(4)), the closed-loop simulator that flies the
//! [`crate::flight`] stack ([`closed_loop`]), external forces and torques
//! ([`disturbance`]), the simulated IMU and HC-SR04 ([`sensors`]), and the
//! seeded random numbers they draw from ([`rng`]).
// The errors carry the last good state so the message can name it; they are
// rare (a run ends on one) and `no_std` has no `Box`, so their size is fine.
#![allow(clippy::result_large_err)]

pub mod closed_loop;
pub mod disturbance;
pub mod integrate;
pub mod plant_sim;
pub mod rng;
pub mod sensors;

use core::fmt;

use nalgebra::Vector3;

use crate::model::lagrange::{Lagrange, LagrangePrinted};
use crate::model::newton_euler::{
    Dynamics, Equations, ModelError, NewtonEuler, StateVector, Wrench,
};
use crate::model::params::VehicleParams;
use crate::model::state::{N_MOTORS, State};
use crate::sim::integrate::Integrator;

/// Largest |θ| \[rad\] a run may reach: 89.5°. Beyond, ZYX Euler angles are
/// too close to gimbal lock (θ = ±90°) to be trusted, and the run stops.
pub const MAX_ABS_PITCH_RAD: f64 = 89.5 * core::f64::consts::PI / 180.0;

/// Any state variable beyond this magnitude counts as diverged.
pub const DIVERGENCE_LIMIT: f64 = 1e9;

/// Which model a [`Simulator`] runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Model {
    /// Newton–Euler, eq. (24) corrected (or as printed).
    NewtonEuler(NewtonEuler),
    /// The corrected Euler–Lagrange model.
    Lagrange(Lagrange),
    /// Euler–Lagrange with the printed M (22) and C (23).
    LagrangePrinted(LagrangePrinted),
}

/// Names of the models, as used by the `model` key of scenario files.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelKind {
    /// `"newton-euler"`.
    NewtonEuler,
    /// `"newton-euler-printed"`: eq. (24) exactly as printed.
    NewtonEulerPrinted,
    /// `"lagrange"`: the corrected Euler–Lagrange model.
    Lagrange,
    /// `"lagrange-printed"`: printed M (22) and C (23).
    LagrangePrinted,
}

impl ModelKind {
    /// Every model kind.
    pub const ALL: [ModelKind; 4] = [
        ModelKind::NewtonEuler,
        ModelKind::NewtonEulerPrinted,
        ModelKind::Lagrange,
        ModelKind::LagrangePrinted,
    ];

    /// The scenario-file name.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::NewtonEuler => "newton-euler",
            ModelKind::NewtonEulerPrinted => "newton-euler-printed",
            ModelKind::Lagrange => "lagrange",
            ModelKind::LagrangePrinted => "lagrange-printed",
        }
    }

    /// Parses a name given by [`ModelKind::name`].
    pub fn from_name(name: &str) -> Option<ModelKind> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The model of this kind for `params`.
    pub fn build(self, params: VehicleParams) -> Model {
        match self {
            ModelKind::NewtonEuler => Model::NewtonEuler(NewtonEuler::new(params)),
            ModelKind::NewtonEulerPrinted => Model::NewtonEuler(NewtonEuler {
                params,
                equations: Equations::Printed,
            }),
            ModelKind::Lagrange => Model::Lagrange(Lagrange { params }),
            ModelKind::LagrangePrinted => Model::LagrangePrinted(LagrangePrinted { params }),
        }
    }
}

/// Why a run stopped or could not start.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    /// `dt` is not finite and > 0.
    #[error("dt: must be finite and > 0, got {dt_s}")]
    InvalidTimeStep {
        /// The step \[s\].
        dt_s: f64,
    },
    /// A rotor speed is negative or not finite.
    #[error("rotor_speeds[{motor_idx}]: must be finite and >= 0, got {value}")]
    InvalidRotorSpeed {
        /// Zero-based motor index.
        motor_idx: usize,
        /// The value [rad/s].
        value: f64,
    },
    /// An initial state variable is not finite.
    #[error("initial state: {variable} must be finite, got {value}")]
    InvalidInitialState {
        /// Variable name (`"x"`, …, `"r"`).
        variable: &'static str,
        /// The value.
        value: f64,
    },
    /// |θ| reached [`MAX_ABS_PITCH_RAD`].
    #[error(
        "Euler-angle singularity at t = {t_s:.6} s: |theta| = {:.3} deg >= {:.1} deg (ZYX angles lock at 90 deg); last good state: {}",
        theta_rad.abs().to_degrees(), MAX_ABS_PITCH_RAD.to_degrees(), StateDisplay(state)
    )]
    EulerSingularity {
        /// Time of the step that reached it \[s\].
        t_s: f64,
        /// θ of the rejected step \[rad\].
        theta_rad: f64,
        /// The last state before it.
        state: State,
    },
    /// A variable became non-finite or larger than [`DIVERGENCE_LIMIT`].
    #[error(
        "simulation diverged at t = {t_s:.6} s: {variable} = {value}; last good state: {}",
        StateDisplay(state)
    )]
    Diverged {
        /// Time of the step that diverged \[s\].
        t_s: f64,
        /// Variable name (`"x"`, …, `"r"`, or `"phi_dot"` … for Lagrange models).
        variable: &'static str,
        /// Its value.
        value: f64,
        /// The last state before it.
        state: State,
    },
    /// The model refused to evaluate (singular mass matrix, …).
    #[error(
        "model failed at t = {t_s:.6} s: {source}; last good state: {}",
        StateDisplay(state)
    )]
    Model {
        /// Time of the step \[s\].
        t_s: f64,
        /// The model's error.
        source: ModelError,
        /// The last state before it.
        state: State,
    },
}

/// Formats a [`State`] on one line.
pub struct StateDisplay<'a>(pub &'a State);

impl fmt::Display for StateDisplay<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = self.0;
        write!(
            f,
            "position = [{}, {}, {}] m, velocity = [{}, {}, {}] m/s, euler = [{}, {}, {}] rad, body_rates = [{}, {}, {}] rad/s",
            s.position.x,
            s.position.y,
            s.position.z,
            s.velocity.x,
            s.velocity.y,
            s.velocity.z,
            s.euler.x,
            s.euler.y,
            s.euler.z,
            s.body_rates.x,
            s.body_rates.y,
            s.body_rates.z
        )
    }
}

const NE_NAMES: [&str; 12] = crate::model::state::VARIABLE_NAMES;
const EL_NAMES: [&str; 12] = [
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "phi",
    "theta",
    "psi",
    "phi_dot",
    "theta_dot",
    "psi_dot",
];

impl Model {
    fn derivative(&self, x: &StateVector, w: &Wrench) -> Result<StateVector, ModelError> {
        match self {
            Model::NewtonEuler(m) => m.derivative(x, w),
            Model::Lagrange(m) => m.derivative(x, w),
            Model::LagrangePrinted(m) => m.derivative(x, w),
        }
    }

    /// The model's wrench for these rotor speeds.
    pub fn wrench(&self, rotor_speeds: &[f64; N_MOTORS]) -> Wrench {
        match self {
            Model::NewtonEuler(m) => m.wrench(rotor_speeds),
            Model::Lagrange(m) => m.wrench(rotor_speeds),
            Model::LagrangePrinted(m) => m.wrench(rotor_speeds),
        }
    }

    fn vector_from_state(&self, s: &State) -> Result<StateVector, ModelError> {
        match self {
            Model::NewtonEuler(m) => m.vector_from_state(s),
            Model::Lagrange(m) => m.vector_from_state(s),
            Model::LagrangePrinted(m) => m.vector_from_state(s),
        }
    }

    fn state_from_vector(&self, x: &StateVector, w: &[f64; N_MOTORS]) -> State {
        match self {
            Model::NewtonEuler(m) => m.state_from_vector(x, w),
            Model::Lagrange(m) => m.state_from_vector(x, w),
            Model::LagrangePrinted(m) => m.state_from_vector(x, w),
        }
    }

    fn variable_names(&self) -> &'static [&'static str; 12] {
        match self {
            Model::NewtonEuler(_) => &NE_NAMES,
            Model::Lagrange(_) | Model::LagrangePrinted(_) => &EL_NAMES,
        }
    }
}

impl Dynamics for Model {
    fn derivative(&self, x: &StateVector, wrench: &Wrench) -> Result<StateVector, ModelError> {
        Model::derivative(self, x, wrench)
    }
    fn wrench(&self, rotor_speeds: &[f64; N_MOTORS]) -> Wrench {
        Model::wrench(self, rotor_speeds)
    }
    fn vector_from_state(&self, state: &State) -> Result<StateVector, ModelError> {
        Model::vector_from_state(self, state)
    }
    fn state_from_vector(&self, x: &StateVector, rotor_speeds: &[f64; N_MOTORS]) -> State {
        Model::state_from_vector(self, x, rotor_speeds)
    }
}

/// A fixed-step run: row n of its output is the state at t = n·dt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Simulator {
    model: Model,
    integrator: Integrator,
    dt_s: f64,
    n_steps: u64,
    x: StateVector,
    rotor_speeds: [f64; N_MOTORS],
    wrench: Wrench,
}

impl Simulator {
    /// A run of `model` with `integrator` and step `dt_s` \[s\] from `initial`
    /// (its `rotor_speeds` are the first inputs).
    pub fn new(
        model: Model,
        integrator: Integrator,
        dt_s: f64,
        initial: &State,
    ) -> Result<Simulator, SimError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(SimError::InvalidTimeStep { dt_s });
        }
        if let Some((variable, value)) = initial.first_non_finite() {
            return Err(SimError::InvalidInitialState { variable, value });
        }
        if initial.euler.y.abs() >= MAX_ABS_PITCH_RAD {
            return Err(SimError::EulerSingularity {
                t_s: 0.0,
                theta_rad: initial.euler.y,
                state: *initial,
            });
        }
        let x = model
            .vector_from_state(initial)
            .map_err(|source| SimError::Model {
                t_s: 0.0,
                source,
                state: *initial,
            })?;
        let mut sim = Simulator {
            model,
            integrator,
            dt_s,
            n_steps: 0,
            x,
            rotor_speeds: [0.0; N_MOTORS],
            wrench: model.wrench(&[0.0; N_MOTORS]),
        };
        sim.set_rotor_speeds(initial.rotor_speeds)?;
        Ok(sim)
    }

    /// Sets the rotor speeds [rad/s] held from now on.
    pub fn set_rotor_speeds(&mut self, rotor_speeds: [f64; N_MOTORS]) -> Result<(), SimError> {
        for (motor_idx, value) in rotor_speeds.iter().enumerate() {
            if !(value.is_finite() && *value >= 0.0) {
                return Err(SimError::InvalidRotorSpeed {
                    motor_idx,
                    value: *value,
                });
            }
        }
        self.rotor_speeds = rotor_speeds;
        self.wrench = self.model.wrench(&rotor_speeds);
        Ok(())
    }

    /// Advances one step of `dt`. On error the state is left at the last
    /// good step.
    #[inline]
    pub fn step(&mut self) -> Result<(), SimError> {
        let t_s = (self.n_steps + 1) as f64 * self.dt_s;
        // Dispatch on the model once per step, not once per stage: each
        // integrator is then compiled for the concrete model, with its
        // derivative inlined (the same arithmetic, bit for bit).
        let (x, w, dt) = (&self.x, &self.wrench, self.dt_s);
        let stepped = match &self.model {
            Model::NewtonEuler(m) => self.integrator.step(m, x, w, dt),
            Model::Lagrange(m) => self.integrator.step(m, x, w, dt),
            Model::LagrangePrinted(m) => self.integrator.step(m, x, w, dt),
        };
        let next = match stepped {
            Ok(next) => next,
            Err(ModelError::EulerSingularity { theta_rad }) => {
                return Err(SimError::EulerSingularity {
                    t_s,
                    theta_rad,
                    state: self.state(),
                });
            }
            Err(source) => {
                return Err(SimError::Model {
                    t_s,
                    source,
                    state: self.state(),
                });
            }
        };
        // One branch-free pass in the common case: |v| <= limit is false
        // for NaN and ±inf too; only a failed step looks for the variable.
        let in_range = next
            .iter()
            .fold(true, |ok, v| ok & (v.abs() <= DIVERGENCE_LIMIT));
        for (i, v) in next.iter().enumerate().filter(|_| !in_range) {
            if !v.is_finite() || v.abs() > DIVERGENCE_LIMIT {
                let variable = self.model.variable_names()[i];
                return Err(SimError::Diverged {
                    t_s,
                    variable,
                    value: *v,
                    state: self.state(),
                });
            }
        }
        if next[7].abs() >= MAX_ABS_PITCH_RAD {
            return Err(SimError::EulerSingularity {
                t_s,
                theta_rad: next[7],
                state: self.state(),
            });
        }
        self.x = next;
        self.n_steps += 1;
        Ok(())
    }

    /// The current state.
    pub fn state(&self) -> State {
        self.model.state_from_vector(&self.x, &self.rotor_speeds)
    }

    /// The raw state vector of the model.
    pub fn state_vector(&self) -> &StateVector {
        &self.x
    }

    /// Time t = n·dt \[s\] of the current state.
    pub fn time_s(&self) -> f64 {
        self.n_steps as f64 * self.dt_s
    }

    /// Steps taken.
    pub fn n_steps(&self) -> u64 {
        self.n_steps
    }

    /// The step \[s\].
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }
}

/// Level, still vehicle at `position` \[m\] with the rotor speeds that hover it.
pub fn hover_state(params: &VehicleParams, position: Vector3<f64>) -> State {
    let mut s = State::at_rest(position, params.hover_rotor_speed_rad_s());
    if let Some(w) = params.hover_rotor_speeds() {
        s.rotor_speeds = w;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pitching_run(kind: ModelKind) -> (Simulator, SimError) {
        let p = VehicleParams::default();
        let hover = p.hover_rotor_speed_rad_s();
        let mut s0 = hover_state(&p, Vector3::zeros());
        // paper-eq9 layout: motor 4 at (−L, 0) faster pitches nose-up (+τy).
        s0.rotor_speeds = [hover, hover, hover, hover * 1.2];
        let Ok(mut sim) = Simulator::new(kind.build(p), Integrator::Rk4, 1e-3, &s0) else {
            panic!("start")
        };
        for _ in 0..100_000 {
            if let Err(e) = sim.step() {
                return (sim, e);
            }
        }
        panic!("no singularity reached")
    }

    #[test]
    fn singularity_stops_the_run_naming_time_and_state() {
        for kind in [ModelKind::NewtonEuler, ModelKind::Lagrange] {
            let (sim, err) = pitching_run(kind);
            let SimError::EulerSingularity {
                t_s,
                theta_rad,
                state,
            } = err
            else {
                panic!("{kind:?}: {err}")
            };
            // The failing step is the one after the last good one.
            assert!((t_s - sim.time_s() - sim.dt_s()).abs() < 1e-12);
            assert!(
                theta_rad.abs() >= MAX_ABS_PITCH_RAD
                    || !theta_rad.is_finite()
                    || theta_rad.abs() > 1.5
            );
            assert!(state.euler.y.abs() < MAX_ABS_PITCH_RAD);
            let msg = err.to_string();
            assert!(msg.starts_with("Euler-angle singularity at t = "), "{msg}");
            assert!(msg.contains("theta") && msg.contains("body_rates"), "{msg}");
            // Nothing non-finite got into the state.
            assert!(sim.state_vector().iter().all(|v| v.is_finite()));
        }
    }

    #[test]
    fn bad_inputs_are_rejected() {
        let p = VehicleParams::default();
        let s0 = hover_state(&p, Vector3::zeros());
        let m = ModelKind::NewtonEuler.build(p);
        assert_eq!(
            Simulator::new(m, Integrator::Rk4, 0.0, &s0).err(),
            Some(SimError::InvalidTimeStep { dt_s: 0.0 })
        );
        let Ok(mut sim) = Simulator::new(m, Integrator::Rk4, 1e-3, &s0) else {
            panic!("start")
        };
        assert_eq!(
            sim.set_rotor_speeds([1.0, -1.0, 1.0, 1.0]).err(),
            Some(SimError::InvalidRotorSpeed {
                motor_idx: 1,
                value: -1.0
            })
        );
        let mut bad = s0;
        bad.velocity.y = f64::NAN;
        assert!(matches!(
            Simulator::new(m, Integrator::Rk4, 1e-3, &bad).err(),
            Some(SimError::InvalidInitialState { variable: "vy", .. })
        ));
    }

    #[test]
    fn divergence_names_the_variable() {
        // Explicit Euler with a huge step on a spinning body blows up.
        let p = VehicleParams::default();
        let mut s0 = hover_state(&p, Vector3::zeros());
        s0.body_rates = Vector3::new(0.0, 0.0, 1e8);
        let Ok(mut sim) = Simulator::new(
            ModelKind::NewtonEuler.build(p),
            Integrator::Euler,
            10.0,
            &s0,
        ) else {
            panic!("start")
        };
        let err = (0..1000).find_map(|_| sim.step().err());
        let Some(SimError::Diverged { variable, .. }) = err else {
            panic!("{err:?}")
        };
        assert!(NE_NAMES.contains(&variable));
        assert!(sim.state_vector().iter().all(|v| v.is_finite()));
    }
}
