//! Step-response metrics for any trace: rise time (10 % → 90 %), overshoot,
//! 2 % settling time and steady-state error, computed on the fly (no
//! buffer, no allocation) as samples are pushed.

/// Metrics of one step response. Times are measured from the step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepMetrics {
    /// 10 % → 90 % rise time \[s\] (`None` if 90 % was never reached).
    pub rise_time_s: Option<f64>,
    /// Overshoot beyond the target, in % of the step size (≥ 0).
    pub overshoot_pct: f64,
    /// Time after which the output stays within 2 % of the step size of the
    /// target \[s\] (`None` if it is outside at the end).
    pub settling_time_s: Option<f64>,
    /// Final output minus target, in % of the step size (signed).
    pub steady_state_error_pct: f64,
}

/// Accumulates a step response.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepMetricsBuilder {
    t_step_s: f64,
    y0: f64,
    target: f64,
    band_fraction: f64,
    t10: Option<f64>,
    t90: Option<f64>,
    peak_excess: f64,
    last_outside_s: Option<f64>,
    last_y: f64,
    any: bool,
}

impl StepMetricsBuilder {
    /// A step at `t_step_s` \[s\] from `y0` to `target` with the 2 % band.
    pub fn new(t_step_s: f64, y0: f64, target: f64) -> StepMetricsBuilder {
        StepMetricsBuilder {
            t_step_s,
            y0,
            target,
            band_fraction: 0.02,
            t10: None,
            t90: None,
            peak_excess: 0.0,
            last_outside_s: None,
            last_y: y0,
            any: false,
        }
    }

    /// Adds the sample `y` at `t_s` \[s\]; samples before the step are ignored.
    pub fn push(&mut self, t_s: f64, y: f64) {
        if t_s < self.t_step_s {
            return;
        }
        let size = self.target - self.y0;
        if size == 0.0 {
            return;
        }
        self.any = true;
        let frac = (y - self.y0) / size;
        if self.t10.is_none() && frac >= 0.1 {
            self.t10 = Some(t_s);
        }
        if self.t90.is_none() && frac >= 0.9 {
            self.t90 = Some(t_s);
        }
        self.peak_excess = self.peak_excess.max(frac - 1.0);
        if (frac - 1.0).abs() > self.band_fraction || !y.is_finite() {
            self.last_outside_s = Some(t_s);
        }
        self.last_y = y;
    }

    /// The metrics so far.
    pub fn finish(&self) -> StepMetrics {
        let size = self.target - self.y0;
        let rel = |y: f64| {
            if size != 0.0 {
                (y - self.target) / size * 100.0
            } else {
                0.0
            }
        };
        StepMetrics {
            rise_time_s: match (self.t10, self.t90) {
                (Some(a), Some(b)) => Some(b - a),
                _ => None,
            },
            overshoot_pct: self.peak_excess.max(0.0) * 100.0,
            settling_time_s: match self.last_outside_s {
                None if self.any => Some(0.0),
                None => None,
                Some(t)
                    if self.any
                        && (self.last_y - self.target).abs() <= self.band_fraction * size.abs() =>
                {
                    Some(t - self.t_step_s)
                }
                Some(_) => None,
            },
            steady_state_error_pct: rel(self.last_y),
        }
    }
}

/// Metrics of the trace `(t, y)` for a step at `t_step_s` from `y0` to `target`.
pub fn step_metrics(
    samples: impl Iterator<Item = (f64, f64)>,
    t_step_s: f64,
    y0: f64,
    target: f64,
) -> StepMetrics {
    let mut b = StepMetricsBuilder::new(t_step_s, y0, target);
    for (t, y) in samples {
        b.push(t, y);
    }
    b.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_and_second_order_responses() {
        // First order, τ = 1 s: rise 10→90 % = τ ln 9 = 2.197 s, settling
        // (2 %) = τ ln 50 = 3.912 s, no overshoot.
        let dt = 1e-3;
        let m = step_metrics(
            (0..10_000).map(|i| {
                let t = i as f64 * dt;
                (
                    t,
                    if t < 1.0 {
                        0.0
                    } else {
                        2.0 * (1.0 - (-(t - 1.0)).exp())
                    },
                )
            }),
            1.0,
            0.0,
            2.0,
        );
        // Sampling at 1 ms: each time within one sample.
        assert!((m.rise_time_s.unwrap_or(0.0) - 9f64.ln()).abs() < 2e-3);
        assert!((m.settling_time_s.unwrap_or(0.0) - 50f64.ln()).abs() < 2e-3);
        assert_eq!(m.overshoot_pct, 0.0);
        // Last sample at t = 9.999 s: error −100 e^{−8.999} % = −0.0123 %.
        assert!((m.steady_state_error_pct + 100.0 * (-8.999_f64).exp()).abs() < 1e-6);
        // Second order ζ = 0.5: overshoot e^{−πζ/√(1−ζ²)} = 16.3 %.
        let (z, wn) = (0.5_f64, 2.0_f64);
        let wd = wn * (1.0 - z * z).sqrt();
        let m = step_metrics(
            (0..20_000).map(|i| {
                let t = i as f64 * dt;
                let y = 1.0
                    - (-z * wn * t).exp()
                        * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin());
                (t, y)
            }),
            0.0,
            0.0,
            1.0,
        );
        assert!(
            (m.overshoot_pct - 16.30).abs() < 0.05,
            "{}",
            m.overshoot_pct
        );
        // A trace that ends outside the band has not settled.
        let m = step_metrics([(0.0, 0.0), (1.0, 0.5)].into_iter(), 0.0, 0.0, 1.0);
        assert_eq!(m.settling_time_s, None);
        assert_eq!(m.rise_time_s, None);
    }
}
