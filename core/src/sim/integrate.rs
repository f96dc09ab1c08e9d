//! Integrators: fixed-step RK4 and explicit Euler, and adaptive
//! Dormand–Prince 5(4) as the high-accuracy reference.
//!
//! The rotor speeds are held over a step, so the [`Wrench`] is computed once
//! per step and every stage re-evaluates the full right-hand side with it.
//! Nothing here allocates.

use crate::math;
use crate::model::newton_euler::{Dynamics, ModelError, StateVector, Wrench};

/// Fixed-step integrators for [`crate::sim::Simulator`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Classical 4th-order Runge–Kutta (default).
    Rk4,
    /// Explicit (forward) Euler, first order: for the integrator lesson.
    Euler,
}

impl Integrator {
    /// `"rk4"` or `"euler"`.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Rk4 => "rk4",
            Integrator::Euler => "euler",
        }
    }

    /// Parses `"rk4"` or `"euler"`.
    pub fn from_name(name: &str) -> Option<Integrator> {
        match name {
            "rk4" => Some(Integrator::Rk4),
            "euler" => Some(Integrator::Euler),
            _ => None,
        }
    }

    /// One step of `dt_s` \[s\] from `x` under the constant `wrench`.
    #[inline]
    pub fn step<D: Dynamics>(
        self,
        model: &D,
        x: &StateVector,
        wrench: &Wrench,
        dt_s: f64,
    ) -> Result<StateVector, ModelError> {
        match self {
            Integrator::Rk4 => rk4_step(model, x, wrench, dt_s),
            Integrator::Euler => euler_step(model, x, wrench, dt_s),
        }
    }
}

/// One classical RK4 step of `dt_s` \[s\].
#[inline]
pub fn rk4_step<D: Dynamics>(
    model: &D,
    x: &StateVector,
    wrench: &Wrench,
    dt_s: f64,
) -> Result<StateVector, ModelError> {
    let h = dt_s;
    let k1 = model.derivative(x, wrench)?;
    let k2 = model.derivative(&(x + k1 * (0.5 * h)), wrench)?;
    let k3 = model.derivative(&(x + k2 * (0.5 * h)), wrench)?;
    let k4 = model.derivative(&(x + k3 * h), wrench)?;
    Ok(x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0))
}

/// One explicit Euler step of `dt_s` \[s\].
#[inline]
pub fn euler_step<D: Dynamics>(
    model: &D,
    x: &StateVector,
    wrench: &Wrench,
    dt_s: f64,
) -> Result<StateVector, ModelError> {
    Ok(x + model.derivative(x, wrench)? * dt_s)
}

/// Why the adaptive integrator gave up.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SolverError {
    /// The model failed to evaluate.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The step size fell below `h_min_s` at time `t_s` (stiff or diverging).
    #[error("step size underflow at t = {t_s} s")]
    StepSizeUnderflow {
        /// Time since the start of the interval \[s\].
        t_s: f64,
    },
    /// More than `max_steps` steps were needed.
    #[error("more than {max_steps} steps")]
    TooManySteps {
        /// The limit.
        max_steps: u32,
    },
}

/// Adaptive Dormand–Prince 5(4) (the pair of MATLAB's `ode45`), local
/// extrapolation, error per component `atol + rtol·max(|x|, |x_new|)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dp45 {
    /// Relative tolerance (default: `1e-12`).
    pub rtol: f64,
    /// Absolute tolerance (default: `1e-14`).
    pub atol: f64,
    /// First trial step \[s\] (default: `1e-4`).
    pub h_initial_s: f64,
    /// Smallest allowed step \[s\] (default: `1e-12`).
    pub h_min_s: f64,
    /// Most steps per call (default: `10_000_000`).
    pub max_steps: u32,
}

impl Default for Dp45 {
    fn default() -> Self {
        Dp45 {
            rtol: 1e-12,
            atol: 1e-14,
            h_initial_s: 1e-4,
            h_min_s: 1e-12,
            max_steps: 10_000_000,
        }
    }
}

/// Statistics of one [`Dp45::integrate`] call.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Dp45Stats {
    /// Accepted steps.
    pub accepted: u32,
    /// Rejected steps.
    pub rejected: u32,
}

// Dormand & Prince (1980), Butcher tableau.
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// E = b(5th) − b(4th).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

impl Dp45 {
    /// Integrates from `x` over `duration_s` \[s\] under the constant `wrench`,
    /// landing exactly on the end time.
    pub fn integrate<D: Dynamics>(
        &self,
        model: &D,
        x: &StateVector,
        wrench: &Wrench,
        duration_s: f64,
    ) -> Result<(StateVector, Dp45Stats), SolverError> {
        let mut stats = Dp45Stats::default();
        let mut t = 0.0;
        let mut x = *x;
        let mut h = self.h_initial_s.min(duration_s);
        let mut k1 = model.derivative(&x, wrench)?;
        while t < duration_s {
            if stats.accepted + stats.rejected >= self.max_steps {
                return Err(SolverError::TooManySteps {
                    max_steps: self.max_steps,
                });
            }
            let last = t + h >= duration_s;
            if last {
                h = duration_s - t;
            }
            let k2 = model.derivative(&(x + k1 * (h * A21)), wrench)?;
            let k3 = model.derivative(&(x + (k1 * A31 + k2 * A32) * h), wrench)?;
            let k4 = model.derivative(&(x + (k1 * A41 + k2 * A42 + k3 * A43) * h), wrench)?;
            let k5 = model.derivative(
                &(x + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h),
                wrench,
            )?;
            let k6 = model.derivative(
                &(x + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h),
                wrench,
            )?;
            let x_new = x + (k1 * B1 + k3 * B3 + k4 * B4 + k5 * B5 + k6 * B6) * h;
            let k7 = model.derivative(&x_new, wrench)?;
            let err_vec = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
            let mut sum = 0.0;
            for i in 0..x.len() {
                let scale = self.atol + self.rtol * x[i].abs().max(x_new[i].abs());
                let e = err_vec[i] / scale;
                sum += e * e;
            }
            let err = math::sqrt(sum / x.len() as f64);
            if !err.is_finite() {
                return Err(SolverError::StepSizeUnderflow { t_s: t });
            }
            if err <= 1.0 {
                t = if last { duration_s } else { t + h };
                x = x_new;
                k1 = k7; // FSAL
                stats.accepted += 1;
            } else {
                stats.rejected += 1;
            }
            let factor = if err == 0.0 {
                5.0
            } else {
                crate::math::clamp(0.9 * libm::pow(err, -0.2), 0.2, 5.0)
            };
            h *= factor;
            if h < self.h_min_s && t < duration_s {
                return Err(SolverError::StepSizeUnderflow { t_s: t });
            }
        }
        Ok((x, stats))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::newton_euler::NewtonEuler;
    use crate::model::params::VehicleParams;
    use crate::sim::{Model, Simulator, hover_state};
    use crate::testutil::Rng;
    use nalgebra::Vector3;

    /// Random piecewise-constant rotor speeds, hover ±3 %, switching every 0.1 s.
    fn random_inputs(seed: u64, hover: f64) -> [[f64; 4]; 20] {
        let mut rng = Rng::new(seed);
        [[0.0; 4]; 20].map(|_| [0; 4].map(|_| hover * rng.range(0.97, 1.03)))
    }

    #[test]
    fn rk4_at_1ms_matches_dp45_reference_over_2_s() {
        let p = VehicleParams::default();
        let model = NewtonEuler::new(p);
        let inputs = random_inputs(30, p.hover_rotor_speed_rad_s());
        let mut s0 = hover_state(&p, Vector3::zeros());
        s0.body_rates = Vector3::new(0.2, -0.1, 0.3);
        let Ok(mut sim) = Simulator::new(Model::NewtonEuler(model), Integrator::Rk4, 1e-3, &s0)
        else {
            panic!("start")
        };
        let Ok(mut x_ref) = model.vector_from_state(&s0) else {
            panic!("vector")
        };
        let dp = Dp45 {
            rtol: 1e-12,
            ..Dp45::default()
        };
        let (mut worst_pos, mut worst_ang) = (0.0_f64, 0.0_f64);
        for w in inputs {
            assert!(sim.set_rotor_speeds(w).is_ok());
            for _ in 0..100 {
                assert!(sim.step().is_ok());
            }
            let Ok((x, _)) = dp.integrate(&model, &x_ref, &model.wrench(&w), 0.1) else {
                panic!("dp45")
            };
            x_ref = x;
            let d = sim.state_vector() - x_ref;
            worst_pos = worst_pos.max(d.fixed_rows::<3>(0).amax());
            worst_ang = worst_ang.max(d.fixed_rows::<3>(6).amax());
        }
        eprintln!(
            "RK4 dt=1ms vs DP45 rtol=1e-12 over 2 s: position {worst_pos:e} m, angles {worst_ang:e} rad"
        );
        // Issue 3: ≤ 1e-8 m and ≤ 1e-9 rad.
        assert!(worst_pos < 1e-8, "position error {worst_pos}");
        assert!(worst_ang < 1e-9, "angle error {worst_ang}");
        // The test is not vacuous: the vehicle really moved and turned.
        assert!(sim.state().euler.amax() > 0.05 && sim.state().position.amax() > 0.01);
    }

    #[test]
    fn euler_is_first_order_and_rk4_fourth_order() {
        // Error at t = 0.5 s against DP45, for dt and dt/2: ratio 2 for Euler, 16 for RK4.
        let p = VehicleParams::default();
        let model = NewtonEuler::new(p);
        let hover = p.hover_rotor_speed_rad_s();
        let w = [hover * 1.02, hover * 0.99, hover, hover * 1.01];
        let mut s0 = hover_state(&p, Vector3::zeros());
        s0.body_rates = Vector3::new(0.5, -0.3, 0.8);
        let Ok(x0) = model.vector_from_state(&s0) else {
            panic!("vector")
        };
        let Ok((x_ref, _)) = Dp45::default().integrate(&model, &x0, &model.wrench(&w), 0.5) else {
            panic!("dp45")
        };
        let err = |integrator: Integrator, n: usize| {
            let mut x = x0;
            for _ in 0..n {
                let Ok(next) = integrator.step(&model, &x, &model.wrench(&w), 0.5 / n as f64)
                else {
                    panic!("step")
                };
                x = next;
            }
            (x - x_ref).amax()
        };
        let euler_ratio = err(Integrator::Euler, 500) / err(Integrator::Euler, 1000);
        let rk4_ratio = err(Integrator::Rk4, 50) / err(Integrator::Rk4, 100);
        assert!((euler_ratio - 2.0).abs() < 0.1, "euler ratio {euler_ratio}");
        assert!((rk4_ratio - 16.0).abs() < 1.5, "rk4 ratio {rk4_ratio}");
    }

    #[test]
    fn hover_is_an_equilibrium_to_1e_12() {
        for integrator in [Integrator::Rk4, Integrator::Euler] {
            for preset in crate::model::params::VehiclePreset::ALL {
                let Ok(p) = VehicleParams::new(preset.spec()) else {
                    panic!("preset")
                };
                let s0 = hover_state(&p, Vector3::new(1.0, -2.0, 3.0));
                let Ok(mut sim) = Simulator::new(
                    Model::NewtonEuler(NewtonEuler::new(p)),
                    integrator,
                    1e-3,
                    &s0,
                ) else {
                    panic!("start")
                };
                let x0 = *sim.state_vector();
                for _ in 0..2000 {
                    assert!(sim.step().is_ok());
                }
                let drift = (sim.state_vector() - x0).amax();
                assert!(
                    drift < 1e-12,
                    "{} {}: drift {drift}",
                    preset.name(),
                    integrator.name()
                );
            }
        }
    }
}
