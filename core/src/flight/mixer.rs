//! Control mixing (paper Fig. 6, "Control mixing – Command generating
//! bloc"): total thrust and body torques → four motor commands 0–100.
//!
//! The allocation matrix comes from the motor geometry
//! ([`VehicleParams::mixer`], Σ rᵢ × Fᵢ plus reaction torques, eqs. 5–9), so
//! the mixer works for every layout. Per-motor thrusts are
//! `Tᵢ = k · (mixer⁻¹ · [T, τx, τy, τz])ᵢ`, then each goes through the
//! inverse of the Throttle2AV curve.
//!
//! **Saturation policy: attitude first, then throttle.** Each motor can give
//! T(0) to T_max (the curve at 0 and 100 %). With `Tᵢ = s vᵢ + λ aᵢ` (v: the thrust
//! distribution of one newton of collective thrust, a: that of the
//! requested torques):
//! 1. the torque part is kept whole (λ = 1) if some collective s fits it
//!    inside [T(0), T_max] on every motor; otherwise λ is the largest value in
//!    [0, 1] for which one does (bisection), so roll, pitch and yaw shrink
//!    together and keep their direction;
//! 2. the collective s is the requested thrust, clamped to the range that
//!    keeps every motor inside [T(0), T_max] with that torque.
//!
//! So a vehicle at full or zero throttle still gets its attitude
//! corrections, at the cost of altitude. Motors whose unconstrained command
//! would have fallen outside 0–100 are counted in [`MotorCommands::n_clamped`].

use nalgebra::{Matrix4, Vector4};

use crate::flight::types::{Control, MotorCommands};
use crate::model::actuator::{MAX_COMMAND_PCT, ThrustCurve};
use crate::model::params::VehicleParams;
use crate::model::state::N_MOTORS;

/// Why a mixer cannot be built.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum MixerError {
    /// The allocation matrix cannot be inverted.
    #[error("mixer: allocation matrix is singular")]
    Singular,
    /// Some motor would need negative thrust for pure collective thrust.
    #[error("mixer: layout needs negative thrust on motor {motor_idx} to hover")]
    NegativeCollective {
        /// Zero-based motor index.
        motor_idx: usize,
    },
}

/// The control mixer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mixer {
    /// Rows: motors; columns: T, τx, τy, τz → motor thrust \[N\].
    thrust_from_wrench: Matrix4<f64>,
    curve: ThrustCurve,
}

impl Mixer {
    /// The mixer of `params`' layout with the Throttle2AV `curve`.
    pub fn new(params: &VehicleParams, curve: ThrustCurve) -> Result<Mixer, MixerError> {
        let inv = params.mixer().try_inverse().ok_or(MixerError::Singular)?;
        let thrust_from_wrench = inv * params.thrust_coefficient();
        for motor_idx in 0..N_MOTORS {
            let v = thrust_from_wrench[(motor_idx, 0)];
            if v.is_nan() || v <= 0.0 {
                return Err(MixerError::NegativeCollective { motor_idx });
            }
        }
        Ok(Mixer {
            thrust_from_wrench,
            curve,
        })
    }

    /// The Throttle2AV curve the mixer inverts.
    pub fn curve(&self) -> &ThrustCurve {
        &self.curve
    }

    /// Per-motor thrusts \[N\] for `control` without any saturation.
    pub fn unconstrained_thrusts_n(&self, control: &Control) -> [f64; N_MOTORS] {
        let w = Vector4::new(
            control.thrust_n,
            control.torque_in_body_n_m.x,
            control.torque_in_body_n_m.y,
            control.torque_in_body_n_m.z,
        );
        (self.thrust_from_wrench * w).into()
    }

    /// Mixes `control` into commands with the saturation policy of the module doc.
    pub fn mix(&self, control: &Control) -> MotorCommands {
        let t_max = self.curve.max_thrust_n();
        // The fitted curve may give a little thrust at command 0.
        let t_min = self.curve.thrust_n(0.0);
        let v: [f64; N_MOTORS] = self.thrust_from_wrench.column(0).into_owned().into();
        let torque = Vector4::new(
            0.0,
            control.torque_in_body_n_m.x,
            control.torque_in_body_n_m.y,
            control.torque_in_body_n_m.z,
        );
        let a: [f64; N_MOTORS] = (self.thrust_from_wrench * torque).into();
        let thrust = if control.thrust_n.is_finite() {
            control.thrust_n
        } else {
            0.0
        };
        let a = if a.iter().all(|x| x.is_finite()) {
            a
        } else {
            [0.0; N_MOTORS]
        };
        // Range of collective s that keeps every motor in [0, t_max] with λ a.
        let range = |lambda: f64| {
            let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
            for i in 0..N_MOTORS {
                lo = lo.max((t_min - lambda * a[i]) / v[i]);
                hi = hi.min((t_max - lambda * a[i]) / v[i]);
            }
            (lo, hi)
        };
        let mut lambda = 1.0;
        let (lo, hi) = range(1.0);
        let attitude_saturated = lo > hi;
        if attitude_saturated {
            let (mut good, mut bad) = (0.0, 1.0);
            for _ in 0..40 {
                let mid = 0.5 * (good + bad);
                let (l, h) = range(mid);
                if l <= h {
                    good = mid;
                } else {
                    bad = mid;
                }
            }
            lambda = good;
        }
        let (lo, hi) = range(lambda);
        let s = crate::math::clamp(thrust, lo, hi.max(lo));
        let mut out = MotorCommands {
            saturated: attitude_saturated || s != thrust,
            ..MotorCommands::default()
        };
        for i in 0..N_MOTORS {
            let raw = thrust * v[i] + a[i];
            if !(t_min..=t_max).contains(&raw) {
                out.n_clamped += 1;
            }
            let ti = crate::math::clamp(s * v[i] + lambda * a[i], t_min, t_max);
            out.commands_pct[i] =
                crate::math::clamp(self.curve.command_for_thrust(ti), 0.0, MAX_COMMAND_PCT);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::VehiclePreset;
    use nalgebra::Vector3;

    fn mixers() -> impl Iterator<Item = (VehiclePreset, VehicleParams, Mixer)> {
        VehiclePreset::ALL.into_iter().filter_map(|p| {
            let params = VehicleParams::new(p.spec()).ok()?;
            let mixer = Mixer::new(&params, ThrustCurve::example()).ok()?;
            Some((p, params, mixer))
        })
    }

    fn wrench_of(params: &VehicleParams, mixer: &Mixer, cmd: &MotorCommands) -> Vector4<f64> {
        let w2 = Vector4::from(
            cmd.commands_pct
                .map(|u| mixer.curve().thrust_n(u) / params.thrust_coefficient()),
        );
        params.mixer() * w2
    }

    #[test]
    fn unsaturated_mix_reproduces_thrust_and_torque_on_every_preset() {
        let mut n = 0;
        for (preset, params, mixer) in mixers() {
            let c = Control {
                thrust_n: 0.9 * 4.0 * mixer.curve().thrust_n(50.0),
                torque_in_body_n_m: Vector3::new(0.01, -0.02, 0.001),
            };
            let cmd = mixer.mix(&c);
            assert!(!cmd.saturated && cmd.n_clamped == 0, "{}", preset.name());
            let w = wrench_of(&params, &mixer, &cmd);
            // Newton inverse to ~1e-12 %: the wrench comes back to ~1e-12 N.
            assert!((w[0] - c.thrust_n).abs() < 1e-9, "{}: {w}", preset.name());
            assert!(
                (w.fixed_rows::<3>(1) - c.torque_in_body_n_m).norm() < 1e-9,
                "{}",
                preset.name()
            );
            n += 1;
        }
        assert_eq!(n, VehiclePreset::ALL.len());
    }

    #[test]
    fn saturation_keeps_attitude_first_then_throttle() {
        for (preset, params, mixer) in mixers() {
            let name = preset.name();
            // Full throttle request with a roll torque: attitude kept, thrust reduced.
            let roll = Vector3::new(0.05, 0.0, 0.0);
            let c = Control {
                thrust_n: 100.0,
                torque_in_body_n_m: roll,
            };
            let cmd = mixer.mix(&c);
            assert!(cmd.saturated && cmd.n_clamped > 0, "{name}");
            assert!(cmd.commands_pct.iter().all(|u| (0.0..=100.0).contains(u)));
            let w = wrench_of(&params, &mixer, &cmd);
            assert!((w.fixed_rows::<3>(1) - roll).norm() < 1e-9, "{name}: {w}");
            assert!(w[0] < 100.0);
            // Zero throttle with a torque: the torque is still produced.
            let c0 = Control {
                thrust_n: 0.0,
                torque_in_body_n_m: roll,
            };
            let w0 = wrench_of(&params, &mixer, &mixer.mix(&c0));
            assert!((w0.fixed_rows::<3>(1) - roll).norm() < 1e-9, "{name}");
            // An impossible torque is scaled down in proportion, direction kept.
            let huge = Vector3::new(10.0, -5.0, 0.0);
            let c2 = Control {
                thrust_n: 4.0,
                torque_in_body_n_m: huge,
            };
            let w2 = wrench_of(&params, &mixer, &mixer.mix(&c2));
            let got = w2.fixed_rows::<3>(1).into_owned();
            let scale = got.norm() / huge.norm();
            assert!(scale > 0.0 && scale < 1.0, "{name}");
            // Same direction: the cross product vanishes to rounding of the bisection.
            assert!(
                got.cross(&huge).norm() < 1e-6 * huge.norm() * got.norm(),
                "{name}"
            );
            // Non-finite input turns the motors off rather than propagating NaN.
            let bad = Control {
                thrust_n: f64::NAN,
                torque_in_body_n_m: Vector3::new(f64::NAN, 0.0, 0.0),
            };
            assert_eq!(mixer.mix(&bad).commands_pct, [0.0; 4]);
        }
    }
}
