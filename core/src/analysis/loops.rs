//! Loop analysis of one attitude axis: the loop transfer function
//!
//! `L(jω) = C(jω) · 1/(I (jω)²) · e^{−jωT/2} · 1/(1 + jωτ)`
//!
//! of the angle PID `C(s) = Kp + Ki/s + Kd s/(1 + Tf s)` (rad → N m) on the
//! hovering axis, a double integrator of inertia I \[kg m²\], with the
//! zero-order hold of the control period T \[s\] (its first-order
//! approximation, a delay of half a period) and an optional first-order
//! motor lag τ \[s\]. [`loop_margins`] finds the gain crossover, phase and
//! gain margins and the closed-loop bandwidth of any L (the auto-tuner's
//! report uses it, on the full linearised plant); [`bode_into`] samples
//! magnitude and phase for a Bode plot; [`pd_damping_ratio`] and
//! [`pd_natural_frequency_rad_s`] are the PD loop's second-order figures.

use nalgebra::Complex;

use crate::flight::controller::pid::PidGains;

/// A complex number.
pub type C64 = Complex<f64>;

/// |z| (num-complex's `norm` needs `std`).
pub fn cabs(z: C64) -> f64 {
    libm::hypot(z.re, z.im)
}

/// arg z \[rad\] in (−π, π].
pub fn carg(z: C64) -> f64 {
    libm::atan2(z.im, z.re)
}

/// Natural frequency ωn = √(Kp / I) \[rad/s\] of the PD loop
/// I φ̈ + Kd φ̇ + Kp φ = Kp φ_ref (Kp \[N m/rad\], I \[kg m²\]).
pub fn pd_natural_frequency_rad_s(kp_n_m_per_rad: f64, inertia_kg_m2: f64) -> f64 {
    libm::sqrt(kp_n_m_per_rad / inertia_kg_m2)
}

/// Damping ratio ζ = Kd / (2 √(Kp I)) (dimensionless) of the PD loop
/// I φ̈ + Kd φ̇ + Kp φ = Kp φ_ref (Kp \[N m/rad\], Kd \[N m s/rad\], I \[kg m²\]).
pub fn pd_damping_ratio(kp_n_m_per_rad: f64, kd_n_m_s_per_rad: f64, inertia_kg_m2: f64) -> f64 {
    kd_n_m_s_per_rad / (2.0 * libm::sqrt(kp_n_m_per_rad * inertia_kg_m2))
}

/// C(jω) of the PID `g`: Kp + Ki/(jω) + Kd jω/(1 + jω Tf), at `w_rad_s` > 0.
pub fn pid_response(g: &PidGains, w_rad_s: f64) -> C64 {
    let jw = C64::new(0.0, w_rad_s);
    let one = C64::new(1.0, 0.0);
    C64::new(g.kp, 0.0) + C64::new(g.ki, 0.0) / jw + jw * g.kd / (one + jw * g.derivative_filter_s)
}

/// The zero-order hold of period `period_s` \[s\] as a delay of half a
/// period, e^{−jωT/2} (1 for a period of 0).
pub fn hold_delay_response(period_s: f64, w_rad_s: f64) -> C64 {
    let (s, c) = libm::sincos(-w_rad_s * period_s / 2.0);
    C64::new(c, s)
}

/// A first-order motor lag 1/(1 + jωτ) of time constant `lag_s` \[s\]
/// (1 for `None`).
pub fn motor_lag_response(lag_s: Option<f64>, w_rad_s: f64) -> C64 {
    match lag_s {
        Some(tau) => C64::new(1.0, 0.0) / C64::new(1.0, w_rad_s * tau),
        None => C64::new(1.0, 0.0),
    }
}

/// One attitude axis at hover, for loop analysis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisLoop {
    /// The angle PID (rad → N m).
    pub gains: PidGains,
    /// Inertia about the axis I \[kg m²\].
    pub inertia_kg_m2: f64,
    /// Control period T \[s\] (0: no hold).
    pub control_period_s: f64,
    /// Motor lag τ \[s\], if modelled.
    pub motor_lag_s: Option<f64>,
}

impl AxisLoop {
    /// L(jω) = C(jω) · 1/(I (jω)²) · e^{−jωT/2} · 1/(1 + jωτ), at `w_rad_s` > 0.
    pub fn response(&self, w_rad_s: f64) -> C64 {
        let plant = C64::new(-1.0 / (self.inertia_kg_m2 * w_rad_s * w_rad_s), 0.0);
        pid_response(&self.gains, w_rad_s)
            * plant
            * hold_delay_response(self.control_period_s, w_rad_s)
            * motor_lag_response(self.motor_lag_s, w_rad_s)
    }

    /// [`loop_margins`] of [`AxisLoop::response`] over `w_lo..=w_hi`
    /// [rad/s], the crossover nearest `w_target` [rad/s] counting.
    pub fn margins(&self, w_lo: f64, w_hi: f64, w_target: f64) -> LoopMargins {
        loop_margins(|w| self.response(w), w_lo, w_hi, w_target)
    }
}

/// The margins of a loop L(jω).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopMargins {
    /// Gain crossover ωc (|L| = 1) [rad/s]; with several, the one nearest
    /// the target; `None` if |L| never falls through 1 in the band.
    pub crossover_rad_s: Option<f64>,
    /// Phase margin 180° + arg L(jωc) \[deg\], in (−180, 180].
    pub phase_margin_deg: Option<f64>,
    /// Phase crossover ω180 (arg L = −180°) above ωc with the smallest gain
    /// margin [rad/s].
    pub phase_crossover_rad_s: Option<f64>,
    /// Gain margin −20 log10 |L(jω180)| \[dB\]: how much more gain makes
    /// the loop unstable.
    pub gain_margin_db: Option<f64>,
    /// Closed-loop −3 dB bandwidth of L/(1 + L) [rad/s].
    pub bandwidth_rad_s: Option<f64>,
}

/// Number of frequencies of the margin scan.
const N_SCAN: usize = 300;

/// Bisection on log ω between `a` and `b` (a < b) for the change of `side`.
fn bisect(mut a: f64, mut b: f64, side: impl Fn(f64) -> bool) -> f64 {
    let at_a = side(a);
    for _ in 0..50 {
        let m = libm::sqrt(a * b);
        if side(m) == at_a { a = m } else { b = m }
    }
    libm::sqrt(a * b)
}

/// The margins of `l` scanned over 300 log-spaced frequencies in
/// `w_lo..=w_hi` [rad/s], each crossing refined by bisection. With several
/// gain crossovers (a stiff plant such as the rig's pendulum can dip |L|
/// below 1 at low frequency) the one nearest `w_target` counts.
pub fn loop_margins(l: impl Fn(f64) -> C64, w_lo: f64, w_hi: f64, w_target: f64) -> LoopMargins {
    let ratio = libm::pow(w_hi / w_lo, 1.0 / (N_SCAN - 1) as f64);
    let at = |k: usize| w_lo * libm::pow(ratio, k as f64);
    let closed = |x: C64| cabs(x / (C64::new(1.0, 0.0) + x));
    let log_dist = |w: f64| libm::fabs(libm::log(w / w_target));
    let mut crossover: Option<f64> = None;
    let mut bandwidth = None;
    let mut l_prev = l(w_lo);
    let mut cl_prev = closed(l_prev);
    for k in 1..N_SCAN {
        let (w_prev, w) = (at(k - 1), at(k));
        let lw = l(w);
        if cabs(l_prev) >= 1.0 && cabs(lw) < 1.0 {
            let wc = bisect(w_prev, w, |m| cabs(l(m)) >= 1.0);
            if crossover.is_none_or(|c| log_dist(wc) < log_dist(c)) {
                crossover = Some(wc);
            }
        }
        let cl = closed(lw);
        if bandwidth.is_none()
            && cl_prev >= core::f64::consts::FRAC_1_SQRT_2
            && cl < core::f64::consts::FRAC_1_SQRT_2
        {
            bandwidth = Some(w);
        }
        cl_prev = cl;
        l_prev = lw;
    }
    // Gain margin: crossings of −180° (Im L changes sign with Re L < 0)
    // above the crossover.
    let mut gm: Option<(f64, f64)> = None;
    if let Some(wc) = crossover {
        let mut l_prev = l(w_lo);
        for k in 1..N_SCAN {
            let (w_prev, w) = (at(k - 1), at(k));
            let lw = l(w);
            if w > wc && l_prev.im.signum() != lw.im.signum() && lw.re < 0.0 {
                let w180 = bisect(w_prev, w, |m| l(m).im >= 0.0);
                let g = -20.0 * libm::log10(cabs(l(w180)));
                if gm.is_none_or(|(_, best)| g < best) {
                    gm = Some((w180, g));
                }
            }
            l_prev = lw;
        }
    }
    let phase_margin_deg = crossover.map(|wc| {
        let pm = 180.0 + carg(l(wc)).to_degrees();
        if pm > 180.0 { pm - 360.0 } else { pm }
    });
    LoopMargins {
        crossover_rad_s: crossover,
        phase_margin_deg,
        phase_crossover_rad_s: gm.map(|(w, _)| w),
        gain_margin_db: gm.map(|(_, g)| g),
        bandwidth_rad_s: bandwidth,
    }
}

/// Samples `l` at `w.len()` log-spaced frequencies from `w_lo` to `w_hi`
/// [rad/s] into `w`, its magnitude \[dB\] into `magnitude_db` and its phase
/// \[deg\] into `phase_deg`, the phase unwrapped (no jumps of 360°) and
/// starting in (−360°, 0°]. Fills the shortest of the three slices.
pub fn bode_into(
    l: impl Fn(f64) -> C64,
    w_lo: f64,
    w_hi: f64,
    w: &mut [f64],
    magnitude_db: &mut [f64],
    phase_deg: &mut [f64],
) {
    let n = w.len().min(magnitude_db.len()).min(phase_deg.len());
    let ratio = if n > 1 {
        libm::pow(w_hi / w_lo, 1.0 / (n - 1) as f64)
    } else {
        1.0
    };
    let mut prev: Option<f64> = None;
    for k in 0..n {
        let wk = w_lo * libm::pow(ratio, k as f64);
        let lk = l(wk);
        let mut phase = carg(lk).to_degrees();
        match prev {
            None => {
                if phase > 0.0 {
                    phase -= 360.0;
                }
            }
            Some(p) => {
                while phase - p > 180.0 {
                    phase -= 360.0;
                }
                while phase - p < -180.0 {
                    phase += 360.0;
                }
            }
        }
        prev = Some(phase);
        w[k] = wk;
        magnitude_db[k] = 20.0 * libm::log10(cabs(lk));
        phase_deg[k] = phase;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pd(kp: f64, kd: f64) -> PidGains {
        PidGains {
            kp,
            ki: 0.0,
            kd,
            derivative_filter_s: 0.0,
            setpoint_weight: 1.0,
            setpoint_filter_s: 0.0,
        }
    }

    #[test]
    fn pd_figures() {
        // Kd = 2 √(Kp I) is critical damping.
        let (kp, i) = (0.1f64, 4.9e-3f64);
        let kd = 2.0 * (kp * i).sqrt();
        assert!((pd_damping_ratio(kp, kd, i) - 1.0).abs() < 1e-12);
        assert!((pd_natural_frequency_rad_s(kp, i) - (kp / i).sqrt()).abs() < 1e-12);
    }

    /// A PD on 1/(I s²) without delay: |L| = 1 where Kp² + (Kd ω)² = (I ω²)²,
    /// and the phase margin is atan(Kd ω / Kp); no phase crossover (the
    /// phase stays above −180°), so no gain margin.
    #[test]
    fn pd_on_a_double_integrator_has_the_textbook_margins() {
        let axis = AxisLoop {
            gains: pd(0.1, 0.02),
            inertia_kg_m2: 4.856e-3,
            control_period_s: 0.0,
            motor_lag_s: None,
        };
        let m = loop_margins(|w| axis.response(w), 0.1, 300.0, 6.0);
        let wc = m.crossover_rad_s.unwrap();
        let i = 4.856e-3;
        // Bisection to 50 halvings of a 2 % log step: far below 1e-9.
        let residual = 0.1f64.powi(2) + (0.02 * wc).powi(2) - (i * wc * wc).powi(2);
        assert!(residual.abs() < 1e-9, "{residual}");
        let pm = (0.02 * wc / 0.1).atan().to_degrees();
        assert!((m.phase_margin_deg.unwrap() - pm).abs() < 1e-6);
        assert_eq!(m.gain_margin_db, None);
        // The hold's delay costs ωc T/2 of phase and brings a gain margin.
        let held = AxisLoop {
            control_period_s: 0.01,
            ..axis
        };
        let h = loop_margins(|w| held.response(w), 0.1, 300.0, 6.0);
        let lost = m.phase_margin_deg.unwrap() - h.phase_margin_deg.unwrap();
        assert!((lost - (wc * 0.005).to_degrees()).abs() < 1e-6, "{lost}");
        // The unfiltered PD leads by almost 90° until ωT/2 takes it back,
        // near the Nyquist frequency π/T = 314 rad/s: no crossing below 300.
        assert_eq!(h.gain_margin_db, None);
        // With the flight code's 20 ms derivative filter the lead fades above
        // 1/Tf and the phase crosses −180° well inside the band.
        let held = AxisLoop {
            gains: PidGains {
                derivative_filter_s: 0.02,
                ..held.gains
            },
            ..held
        };
        let h = loop_margins(|w| held.response(w), 0.1, 300.0, 6.0);
        let w180 = h.phase_crossover_rad_s.unwrap();
        assert!((50.0..150.0).contains(&w180), "{w180}");
        assert!((carg(held.response(w180)).abs() - core::f64::consts::PI).abs() < 1e-9);
        assert!(h.gain_margin_db.unwrap() > 20.0, "{:?}", h.gain_margin_db);
        // A 30 ms motor lag costs atan(ωc τ) more near the same crossover.
        let lagged = AxisLoop {
            motor_lag_s: Some(0.03),
            ..held
        };
        let g = loop_margins(|w| lagged.response(w), 0.1, 300.0, 6.0);
        assert!(g.phase_margin_deg.unwrap() < h.phase_margin_deg.unwrap() - 5.0);
    }

    #[test]
    fn bode_phase_is_unwrapped() {
        let axis = AxisLoop {
            gains: pd(0.1, 0.02),
            inertia_kg_m2: 4.856e-3,
            control_period_s: 0.01,
            motor_lag_s: Some(0.05),
        };
        let (mut w, mut db, mut deg) = ([0.0; 200], [0.0; 200], [0.0; 200]);
        bode_into(|x| axis.response(x), 0.1, 600.0, &mut w, &mut db, &mut deg);
        assert!((w[0] - 0.1).abs() < 1e-12 && (w[199] - 600.0).abs() < 1e-9);
        assert!(deg.windows(2).all(|p| (p[1] - p[0]).abs() < 90.0));
        // Low frequency: the double integrator's −180°; high: far below −180°.
        assert!((deg[0] + 180.0).abs() < 5.0, "{}", deg[0]);
        assert!(deg[199] < -270.0, "{}", deg[199]);
        assert!(db[0] > 40.0 && db[199] < -40.0);
    }
}
