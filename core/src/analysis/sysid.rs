//! System identification from a recorded run: the purpose of the firmware's
//! "square signal with 1 second period useful for system dynamics
//! identification" (§III.B).
//!
//! Both models are fitted by linear least squares (QR, [`crate::lsq`]) on
//! their exact zero-order-hold discretisations (ARX with a constant term,
//! which absorbs input and output offsets), then mapped to continuous time:
//!
//! - **first order plus delay**: `T ẏ + y = K u(t − L)`;
//!   `y_k = a y_{k−1} + b u_{k−1−d} + c` for each delay d up to a limit, the
//!   best residual wins; `T = −Δt / ln a`, `K = b / (1 − a)`, `L = d Δt`;
//! - **second order**: `ÿ + 2ζωn ẏ + ωn² y = K ωn² u`;
//!   `y_k = a₁ y_{k−1} + a₂ y_{k−2} + b₁ u_{k−1} + b₂ u_{k−2} + c`; the
//!   poles z of `z² − a₁ z − a₂` give s = ln z / Δt, so ωn = |s| and
//!   ζ = −Re s / |s|; `K = (b₁ + b₂) / (1 − a₁ − a₂)`.
//!
//! Fit quality is the normalised RMS error of the fitted model *simulated*
//! from the input alone (not the one-step prediction), NRMSE =
//! RMS(y − ŷ) / RMS(y − mean y), on any span of the data — e.g. a held-out
//! part of the run.

use crate::lsq::{LsqError, QrLeastSquares};
use crate::math;

/// Longest delay tried by the first-order fit, in samples.
pub const MAX_DELAY_SAMPLES: usize = 50;

/// Fewest samples an identification accepts.
pub const MIN_SAMPLES: usize = 20;

/// Why identification failed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SysIdError {
    /// Too few samples.
    #[error("identify: {n_samples} samples, need at least {needed}")]
    TooFewSamples {
        /// Samples given.
        n_samples: usize,
        /// Samples needed.
        needed: usize,
    },
    /// Input and output lengths differ.
    #[error("identify: input has {n_input} samples, output {n_output}")]
    LengthMismatch {
        /// Input length.
        n_input: usize,
        /// Output length.
        n_output: usize,
    },
    /// The input (or the output) does not vary: nothing to identify.
    #[error(
        "identify: the {signal} does not vary (no excitation); record a run with a square wave"
    )]
    NoExcitation {
        /// `"input"` or `"output"`.
        signal: &'static str,
    },
    /// The sample time is not finite and positive.
    #[error("identify: sample time must be > 0, got {dt_s}")]
    BadSampleTime {
        /// The sample time \[s\].
        dt_s: f64,
    },
    /// The least-squares problem failed.
    #[error("identify: {0}")]
    Fit(LsqError),
    /// The fitted discrete model has no continuous counterpart of this order
    /// (unstable or negative real poles).
    #[error(
        "identify: the fitted model is unstable or not of this order (pole {pole_re} + {pole_im} i)"
    )]
    NotIdentifiable {
        /// Real part of the offending discrete pole.
        pole_re: f64,
        /// Imaginary part.
        pole_im: f64,
    },
}

/// `T ẏ + y = K u(t − L)` around offsets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirstOrderPlusDelay {
    /// Static gain K (output unit per input unit).
    pub gain: f64,
    /// Time constant T \[s\].
    pub time_constant_s: f64,
    /// Delay L \[s\].
    pub delay_s: f64,
    /// Discrete coefficients (a, b, c) at the fit's sample time.
    pub arx: [f64; 3],
    /// Delay in samples.
    pub delay_samples: usize,
}

/// `ÿ + 2ζωn ẏ + ωn² y = K ωn² u` around offsets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondOrder {
    /// Static gain K.
    pub gain: f64,
    /// Natural frequency ωn [rad/s].
    pub natural_frequency_rad_s: f64,
    /// Damping ratio ζ.
    pub damping_ratio: f64,
    /// Discrete coefficients (a₁, a₂, b₁, b₂, c).
    pub arx: [f64; 5],
}

/// An identified model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Identified {
    /// First order plus delay.
    FirstOrder(FirstOrderPlusDelay),
    /// Second order.
    SecondOrder(SecondOrder),
}

fn check(u: &[f64], y: &[f64], dt_s: f64, needed: usize) -> Result<(), SysIdError> {
    if u.len() != y.len() {
        return Err(SysIdError::LengthMismatch {
            n_input: u.len(),
            n_output: y.len(),
        });
    }
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(SysIdError::BadSampleTime { dt_s });
    }
    if u.len() < needed {
        return Err(SysIdError::TooFewSamples {
            n_samples: u.len(),
            needed,
        });
    }
    for (signal, x) in [("input", u), ("output", y)] {
        let (lo, hi) = x
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        let scale = lo.abs().max(hi.abs()).max(1e-300);
        if hi - lo <= 1e-9 * scale || (hi - lo).is_nan() {
            return Err(SysIdError::NoExcitation { signal });
        }
    }
    Ok(())
}

/// Fits a first-order-plus-delay model to input `u` and output `y` sampled
/// every `dt_s` \[s\].
pub fn identify_first_order(
    u: &[f64],
    y: &[f64],
    dt_s: f64,
) -> Result<FirstOrderPlusDelay, SysIdError> {
    check(u, y, dt_s, MIN_SAMPLES)?;
    let max_d = MAX_DELAY_SAMPLES.min(u.len() / 4);
    let mut fits = [None; MAX_DELAY_SAMPLES + 1];
    for (d, slot) in fits.iter_mut().enumerate().take(max_d + 1) {
        let mut lsq = QrLeastSquares::new(3).map_err(SysIdError::Fit)?;
        for k in (1 + d)..y.len() {
            lsq.push(&[y[k - 1], u[k - 1 - d], 1.0], y[k]);
        }
        let Ok(sol) = lsq.solve() else { continue };
        // Compare residuals per row (later delays have fewer rows).
        let per_row = sol.residual_norm / math::sqrt(sol.n_rows as f64);
        let c = sol.coefficients;
        *slot = Some((per_row, [c[0], c[1], c[2]]));
    }
    // The smallest delay within 1 % of the best residual: a periodic input
    // (a square wave) fits as well delayed by half a period with the gain's
    // sign flipped, and the physical answer is the short one.
    let best = fits
        .iter()
        .flatten()
        .map(|(r, _)| *r)
        .fold(f64::INFINITY, f64::min);
    // Residuals at rounding level (exact data) are all equally good.
    let floor = 1e-9 * y.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let Some((d, (_, arx))) = fits
        .iter()
        .enumerate()
        .find_map(|(d, f)| f.filter(|(r, _)| *r <= best * 1.01 + floor).map(|f| (d, f)))
    else {
        return Err(SysIdError::Fit(LsqError::RankDeficient { column: 0 }));
    };
    let a = arx[0];
    if !(a > 0.0 && a < 1.0) {
        return Err(SysIdError::NotIdentifiable {
            pole_re: a,
            pole_im: 0.0,
        });
    }
    Ok(FirstOrderPlusDelay {
        gain: arx[1] / (1.0 - a),
        time_constant_s: -dt_s / libm::log(a),
        delay_s: d as f64 * dt_s,
        arx,
        delay_samples: d,
    })
}

/// Fits a second-order model to `u`, `y` sampled every `dt_s` \[s\].
pub fn identify_second_order(u: &[f64], y: &[f64], dt_s: f64) -> Result<SecondOrder, SysIdError> {
    check(u, y, dt_s, MIN_SAMPLES)?;
    let mut lsq = QrLeastSquares::new(5).map_err(SysIdError::Fit)?;
    for k in 2..y.len() {
        lsq.push(&[y[k - 1], y[k - 2], u[k - 1], u[k - 2], 1.0], y[k]);
    }
    let sol = lsq.solve().map_err(SysIdError::Fit)?;
    let c = sol.coefficients;
    let (a1, a2) = (c[0], c[1]);
    // z² − a1 z − a2 = 0.
    let disc = a1 * a1 + 4.0 * a2;
    let (wn, zeta) = if disc < 0.0 {
        let re = a1 / 2.0;
        let im = math::sqrt(-disc) / 2.0;
        let r = libm::hypot(re, im);
        if r >= 1.0 {
            return Err(SysIdError::NotIdentifiable {
                pole_re: re,
                pole_im: im,
            });
        }
        let s_re = libm::log(r) / dt_s;
        let s_im = libm::atan2(im, re) / dt_s;
        let wn = libm::hypot(s_re, s_im);
        (wn, -s_re / wn)
    } else {
        let sq = math::sqrt(disc);
        let (z1, z2) = ((a1 + sq) / 2.0, (a1 - sq) / 2.0);
        for z in [z1, z2] {
            if !(z > 0.0 && z < 1.0) {
                return Err(SysIdError::NotIdentifiable {
                    pole_re: z,
                    pole_im: 0.0,
                });
            }
        }
        let (s1, s2) = (libm::log(z1) / dt_s, libm::log(z2) / dt_s);
        let wn = math::sqrt(s1 * s2);
        (wn, -(s1 + s2) / (2.0 * wn))
    };
    Ok(SecondOrder {
        gain: (c[2] + c[3]) / (1.0 - a1 - a2),
        natural_frequency_rad_s: wn,
        damping_ratio: zeta,
        arx: [a1, a2, c[2], c[3], c[4]],
    })
}

impl Identified {
    /// Simulates the discrete model from the input `u` over `range`,
    /// starting from the measured outputs before it, and returns the NRMSE
    /// against `y` on that range (1 = no better than the mean, 0 = exact).
    pub fn nrmse(&self, u: &[f64], y: &[f64], range: core::ops::Range<usize>) -> f64 {
        let n = y.len().min(u.len());
        let start = range.start.max(2).min(n);
        let end = range.end.min(n);
        if end <= start + 1 {
            return f64::NAN;
        }
        let (mut y1, mut y2) = (y[start - 1], y[start - 2]);
        let mean = y[start..end].iter().sum::<f64>() / (end - start) as f64;
        let (mut se, mut st) = (0.0, 0.0);
        for k in start..end {
            let yk = match self {
                Identified::FirstOrder(m) => {
                    let d = m.delay_samples;
                    let uk = if k > d { u[k - 1 - d] } else { u[0] };
                    m.arx[0] * y1 + m.arx[1] * uk + m.arx[2]
                }
                Identified::SecondOrder(m) => {
                    let a = m.arx;
                    a[0] * y1 + a[1] * y2 + a[2] * u[k - 1] + a[3] * u[k - 2] + a[4]
                }
            };
            se += (y[k] - yk) * (y[k] - yk);
            st += (y[k] - mean) * (y[k] - mean);
            y2 = y1;
            y1 = yk;
        }
        if st > 0.0 {
            math::sqrt(se / st)
        } else {
            f64::INFINITY
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ZOH-sampled first-order system with delay, driven by a square wave.
    #[test]
    fn recovers_first_and_second_order_systems() {
        let dt = 0.01;
        let n = 1000;
        let mut u = [0.0; 1000];
        let mut y = [0.0; 1000];
        let (k, tau, d) = (2.0, 0.3_f64, 5);
        let a = (-dt / tau).exp();
        for i in 0..n {
            u[i] = if (i / 100) % 2 == 0 { 1.0 } else { -1.0 };
            if i > 0 {
                let ud = if i > d { u[i - 1 - d] } else { 0.0 };
                y[i] = a * y[i - 1] + k * (1.0 - a) * ud + 0.5 * (1.0 - a);
            }
        }
        let Ok(m) = identify_first_order(&u, &y, dt) else {
            panic!()
        };
        // Exact data: rounding-level errors.
        assert!(
            (m.gain - k).abs() < 1e-8 && (m.time_constant_s - tau).abs() < 1e-8,
            "{m:?}"
        );
        assert_eq!(m.delay_samples, d);
        assert!(Identified::FirstOrder(m).nrmse(&u, &y, 500..1000) < 1e-6);
        // Second order, ωn = 5, ζ = 0.3, exact ZOH recursion via fine Euler substeps.
        let (wn, z, g) = (5.0, 0.3, 0.7);
        let (mut x, mut v) = (0.0, 0.0);
        for i in 0..n {
            y[i] = x;
            for _ in 0..1000 {
                let acc = wn * wn * (g * u[i] - x) - 2.0 * z * wn * v;
                v += acc * dt / 1000.0;
                x += v * dt / 1000.0;
            }
        }
        let Ok(m) = identify_second_order(&u, &y, dt) else {
            panic!()
        };
        // Semi-implicit Euler with 1e-5 s substeps: ~1e-4 relative.
        assert!((m.natural_frequency_rad_s / wn - 1.0).abs() < 1e-3, "{m:?}");
        assert!((m.damping_ratio / z - 1.0).abs() < 1e-2, "{m:?}");
        assert!((m.gain / g - 1.0).abs() < 1e-3, "{m:?}");
    }

    #[test]
    fn clear_errors() {
        let u = [1.0; 50];
        let y = [0.5; 50];
        assert_eq!(
            identify_second_order(&u, &y, 0.01),
            Err(SysIdError::NoExcitation { signal: "input" })
        );
        assert_eq!(
            identify_first_order(&u[..5], &y[..5], 0.01),
            Err(SysIdError::TooFewSamples {
                n_samples: 5,
                needed: MIN_SAMPLES
            })
        );
        assert_eq!(
            identify_first_order(&u, &y[..10], 0.01),
            Err(SysIdError::LengthMismatch {
                n_input: 50,
                n_output: 10
            })
        );
        let mut u2 = [0.0; 50];
        u2[10] = 1.0;
        assert_eq!(
            identify_first_order(&u2, &y, 0.01),
            Err(SysIdError::NoExcitation { signal: "output" })
        );
        assert_eq!(
            identify_first_order(&u2, &y, 0.0),
            Err(SysIdError::BadSampleTime { dt_s: 0.0 })
        );
    }
}
