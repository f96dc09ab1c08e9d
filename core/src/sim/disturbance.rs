//! Force and torque perturbations, as in the paper's Fig. 9 ("a system with
//! forces and torques perturbed"): constant, step, impulse (a short
//! rectangular pulse), or random with an explicit seed.
//!
//! Forces are given in the earth frame \[N\], torques in the body frame [N m].
//! The simulator holds each value over one integration step.

use nalgebra::Vector3;

use crate::sim::rng::Rng;

/// Most disturbances a run holds.
pub const MAX_DISTURBANCES: usize = 4;

/// The time profile of a disturbance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Profile {
    /// Always on.
    Constant,
    /// On from `t_s` \[s\].
    Step {
        /// Start \[s\].
        t_s: f64,
    },
    /// On during [`t_s`, `t_s + duration_s`): a pulse whose impulse is the
    /// amplitude times `duration_s`.
    Impulse {
        /// Start \[s\].
        t_s: f64,
        /// Length \[s\].
        duration_s: f64,
    },
    /// Gaussian with σ = the amplitude on each axis, a new draw every
    /// `hold_s` \[s\], from `t_s` on.
    Random {
        /// Start \[s\].
        t_s: f64,
        /// Time between draws \[s\].
        hold_s: f64,
        /// Seed of the draws.
        seed: u64,
    },
}

/// One disturbance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disturbance {
    /// Time profile.
    pub profile: Profile,
    /// Force amplitude in the earth frame \[N\].
    pub force_in_world_n: Vector3<f64>,
    /// Torque amplitude in the body frame [N m].
    pub torque_in_body_n_m: Vector3<f64>,
}

/// A running disturbance with its random state.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Active {
    d: Disturbance,
    rng: Rng,
    draw_idx: Option<u64>,
    draw_force: Vector3<f64>,
    draw_torque: Vector3<f64>,
}

/// Up to [`MAX_DISTURBANCES`] disturbances, summed.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Disturbances {
    active: [Option<Active>; MAX_DISTURBANCES],
}

impl Disturbances {
    /// No disturbance.
    pub fn none() -> Disturbances {
        Disturbances::default()
    }

    /// Adds `d`; `false` if all slots are taken.
    pub fn add(&mut self, d: Disturbance) -> bool {
        let seed = match d.profile {
            Profile::Random { seed, .. } => seed,
            _ => 0,
        };
        match self.active.iter_mut().find(|a| a.is_none()) {
            Some(slot) => {
                *slot = Some(Active {
                    d,
                    rng: Rng::new(seed),
                    draw_idx: None,
                    draw_force: Vector3::zeros(),
                    draw_torque: Vector3::zeros(),
                });
                true
            }
            None => false,
        }
    }

    /// The disturbances.
    pub fn iter(&self) -> impl Iterator<Item = &Disturbance> {
        self.active.iter().flatten().map(|a| &a.d)
    }

    /// Total (force in world \[N\], torque in body [N m]) at `t_s` \[s\].
    pub fn at(&mut self, t_s: f64) -> (Vector3<f64>, Vector3<f64>) {
        let mut f = Vector3::zeros();
        let mut tau = Vector3::zeros();
        for a in self.active.iter_mut().flatten() {
            let d = a.d;
            let on = |scale: f64| (d.force_in_world_n * scale, d.torque_in_body_n_m * scale);
            let (df, dt) = match d.profile {
                Profile::Constant => on(1.0),
                Profile::Step { t_s: t0 } => on(if t_s >= t0 { 1.0 } else { 0.0 }),
                Profile::Impulse {
                    t_s: t0,
                    duration_s,
                } => on(if t_s >= t0 && t_s < t0 + duration_s {
                    1.0
                } else {
                    0.0
                }),
                Profile::Random {
                    t_s: t0, hold_s, ..
                } => {
                    if t_s < t0 {
                        on(0.0)
                    } else {
                        // Draw k covers [t0 + k hold, t0 + (k+1) hold).
                        let idx = libm::floor((t_s - t0) / hold_s.max(1e-6) + 1e-9) as u64;
                        if a.draw_idx != Some(idx) {
                            a.draw_idx = Some(idx);
                            for i in 0..3 {
                                a.draw_force[i] = d.force_in_world_n[i] * a.rng.normal();
                                a.draw_torque[i] = d.torque_in_body_n_m[i] * a.rng.normal();
                            }
                        }
                        (a.draw_force, a.draw_torque)
                    }
                }
            };
            f += df;
            tau += dt;
        }
        (f, tau)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles() {
        let x = Vector3::new(1.0, 0.0, 0.0);
        let mut ds = Disturbances::none();
        assert!(ds.add(Disturbance {
            profile: Profile::Step { t_s: 1.0 },
            force_in_world_n: x,
            torque_in_body_n_m: Vector3::zeros()
        }));
        assert!(ds.add(Disturbance {
            profile: Profile::Impulse {
                t_s: 2.0,
                duration_s: 0.05
            },
            force_in_world_n: Vector3::zeros(),
            torque_in_body_n_m: x * 0.1,
        }));
        assert_eq!(ds.at(0.5), (Vector3::zeros(), Vector3::zeros()));
        assert_eq!(ds.at(1.5), (x, Vector3::zeros()));
        assert_eq!(ds.at(2.01), (x, x * 0.1));
        assert_eq!(ds.at(2.06), (x, Vector3::zeros()));
        // Random: reproducible from its seed, held between draws, σ on average.
        let rnd = Disturbance {
            profile: Profile::Random {
                t_s: 0.0,
                hold_s: 0.01,
                seed: 5,
            },
            force_in_world_n: Vector3::zeros(),
            torque_in_body_n_m: Vector3::new(0.01, 0.0, 0.0),
        };
        let mut a = Disturbances::none();
        let mut b = Disturbances::none();
        a.add(rnd);
        b.add(rnd);
        let mut sum2 = 0.0;
        let n = 10_000;
        for i in 0..n {
            let t = i as f64 * 0.01;
            let ta = a.at(t).1;
            assert_eq!(ta, b.at(t).1);
            assert_eq!(ta, a.at(t + 0.005).1);
            sum2 += ta.x * ta.x;
        }
        // RMS ≈ σ = 0.01 N m; relative standard error 1/√(2n) = 0.7 %; allow 5 %.
        let rms = (sum2 / n as f64).sqrt();
        assert!((rms - 0.01).abs() < 5e-4, "{rms}");
    }
}
