//! Actuators: the paper's Throttle2AV block (§IV, Fig. 7) and the motors.
//!
//! A motor command u ∈ [0, 100] (the 0–100 value of the paper's GUI and of
//! its Task 3) becomes a thrust through a polynomial T(u) fitted by least
//! squares to measured (command, thrust) points, "polynomial approximation
//! (in a least-squares sense) of points resulting from experimental
//! measuring" (§IV), and then a rotor speed through eq. (2), ω = √(T / k).
//!
//! The points come from a small CSV an instructor can replace; the shipped
//! example, `core/data/throttle2av.csv`, is **synthetic** (see its header).
//!
//! **Motor lag.** A real motor and propeller reach a new speed with a time
//! constant τ of some 20–80 ms. The paper ignores it: its s-function takes
//! the squared rotor speeds as inputs directly (§IV), which is fair when the
//! attitude loop's crossover (a few rad/s) is far below 1/τ (12–50 rad/s).
//! [`Motors`] models it as an optional first-order lag on ω, off by default.

use crate::lsq::{LsqError, QrLeastSquares};
use crate::math;
use crate::model::state::N_MOTORS;

/// Highest polynomial degree of a thrust curve.
pub const MAX_DEGREE: usize = 5;

/// Largest motor command \[%\].
pub const MAX_COMMAND_PCT: f64 = 100.0;

/// Largest thrust a thrust-CSV point may state \[N\]: 10 kN, far above any
/// quadcopter rotor (a large drone motor gives a few hundred newtons), and
/// low enough that the fit's sums of squares stay finite.
pub const MAX_THRUST_N: f64 = 1.0e4;

/// The shipped example data set (synthetic, see the file's header).
pub const EXAMPLE_THRUST_CSV: &str = include_str!("../../data/throttle2av.csv");

/// Default polynomial degree of the thrust fit (thrust grows about as the
/// square of the command).
pub const DEFAULT_DEGREE: usize = 2;

/// One measured point of a thrust stand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThrustPoint {
    /// Motor command \[%\], 0–100.
    pub command_pct: f64,
    /// Measured static thrust of one motor \[N\].
    pub thrust_n: f64,
}

/// Why a thrust data set or fit was rejected.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ActuatorError {
    /// A CSV line is not `command,thrust` with two numbers.
    #[error("line {line}: expected 'command_pct,thrust_n' (two numbers)")]
    CsvSyntax {
        /// 1-based line number.
        line: usize,
    },
    /// A command outside 0–100 or a thrust outside 0–[`MAX_THRUST_N`].
    #[error("line {line}: command must be in 0..=100 % and thrust in 0..={MAX_THRUST_N} N")]
    CsvRange {
        /// 1-based line number.
        line: usize,
    },
    /// Degree above [`MAX_DEGREE`].
    #[error("degree: must be 1 to {MAX_DEGREE}, got {degree}")]
    Degree {
        /// Requested degree.
        degree: usize,
    },
    /// Fewer points than a fit of this degree needs (degree + 2, so that a
    /// residual is left to judge the fit by).
    #[error("thrust fit: {n_points} points for degree {degree}, need at least {needed}")]
    TooFewPoints {
        /// Points given.
        n_points: usize,
        /// Degree.
        degree: usize,
        /// Points needed.
        needed: usize,
    },
    /// The least-squares problem failed (e.g. all commands equal).
    #[error("thrust fit: {0}")]
    Fit(LsqError),
    /// The fitted curve falls somewhere on 0–100, so it cannot be inverted.
    #[error("thrust fit: the fitted curve is not increasing near command {command_pct} %")]
    NotIncreasing {
        /// Where it decreases \[%\].
        command_pct: f64,
    },
    /// The fitted curve gives no thrust at full command.
    #[error("thrust fit: no thrust at command 100 %")]
    NoThrust,
}

/// Parses a thrust CSV: one `command_pct,thrust_n` pair per line; blank
/// lines, lines starting with `#` and one header line starting with a
/// letter are skipped. Yields each point or the first error.
pub fn parse_thrust_csv(
    text: &str,
) -> impl Iterator<Item = Result<ThrustPoint, ActuatorError>> + Clone + '_ {
    text.lines().enumerate().filter_map(|(idx, raw)| {
        let line = idx + 1;
        let t = raw.trim();
        if t.is_empty() || t.starts_with('#') || t.starts_with(|c: char| c.is_ascii_alphabetic()) {
            return None;
        }
        let mut parts = t.split(',').map(str::trim);
        let (Some(a), Some(b), None) = (parts.next(), parts.next(), parts.next()) else {
            return Some(Err(ActuatorError::CsvSyntax { line }));
        };
        let (Ok(command_pct), Ok(thrust_n)) = (a.parse::<f64>(), b.parse::<f64>()) else {
            return Some(Err(ActuatorError::CsvSyntax { line }));
        };
        if !((0.0..=MAX_COMMAND_PCT).contains(&command_pct)
            && (0.0..=MAX_THRUST_N).contains(&thrust_n))
        {
            return Some(Err(ActuatorError::CsvRange { line }));
        }
        Some(Ok(ThrustPoint {
            command_pct,
            thrust_n,
        }))
    })
}

/// A thrust curve T(u) = Σᵢ cᵢ xⁱ with x = u / 100, increasing on [0, 100].
/// The normalised x keeps the Vandermonde matrix well conditioned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThrustCurve {
    coefficients: [f64; MAX_DEGREE + 1],
    degree: usize,
    max_thrust_n: f64,
}

/// A fitted curve with its quality.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThrustFit {
    /// The curve.
    pub curve: ThrustCurve,
    /// Points used.
    pub n_points: usize,
    /// Coefficient of determination R² = 1 − SS_res / SS_tot.
    pub r_squared: f64,
    /// Root-mean-square residual \[N\].
    pub rms_residual_n: f64,
    /// Largest |residual| \[N\].
    pub max_abs_residual_n: f64,
}

impl ThrustCurve {
    /// A curve from coefficients c₀…c_d of x = u/100 \[N\]; checked to be
    /// increasing on [0, 100] with thrust at full command.
    pub fn new(coefficients: &[f64]) -> Result<ThrustCurve, ActuatorError> {
        let degree = coefficients.len().saturating_sub(1);
        if coefficients.is_empty() || degree > MAX_DEGREE {
            return Err(ActuatorError::Degree { degree });
        }
        let mut c = [0.0; MAX_DEGREE + 1];
        c[..coefficients.len()].copy_from_slice(coefficients);
        let mut curve = ThrustCurve {
            coefficients: c,
            degree,
            max_thrust_n: 0.0,
        };
        // Monotone on a fine grid (the inverse is found by bisection).
        let mut prev = curve.raw(0.0);
        for i in 1..=400 {
            let u = i as f64 * 0.25;
            let t = curve.raw(u);
            if !t.is_finite() || (t < prev && t > 0.0) {
                return Err(ActuatorError::NotIncreasing { command_pct: u });
            }
            prev = prev.max(t);
        }
        curve.max_thrust_n = curve.raw(MAX_COMMAND_PCT).max(0.0);
        if curve.max_thrust_n <= 0.0 {
            return Err(ActuatorError::NoThrust);
        }
        Ok(curve)
    }

    /// Least-squares fit of degree `degree` to `points` (nalgebra QR, see
    /// [`crate::lsq`]): at least degree + 2 points.
    pub fn fit(
        points: impl Iterator<Item = ThrustPoint> + Clone,
        degree: usize,
    ) -> Result<ThrustFit, ActuatorError> {
        if degree == 0 || degree > MAX_DEGREE {
            return Err(ActuatorError::Degree { degree });
        }
        let n_points = points.clone().count();
        let needed = degree + 2;
        if n_points < needed {
            return Err(ActuatorError::TooFewPoints {
                n_points,
                degree,
                needed,
            });
        }
        let mut lsq = QrLeastSquares::new(degree + 1).map_err(ActuatorError::Fit)?;
        let mut row = [0.0; MAX_DEGREE + 1];
        for p in points.clone() {
            let x = p.command_pct / MAX_COMMAND_PCT;
            let mut xi = 1.0;
            for r in row.iter_mut().take(degree + 1) {
                *r = xi;
                xi *= x;
            }
            lsq.push(&row[..degree + 1], p.thrust_n);
        }
        let sol = lsq.solve().map_err(ActuatorError::Fit)?;
        let curve = ThrustCurve::new(&sol.coefficients[..degree + 1])?;
        let mean = points.clone().map(|p| p.thrust_n).sum::<f64>() / n_points as f64;
        let (mut ss_res, mut ss_tot, mut max_abs) = (0.0, 0.0, 0.0_f64);
        for p in points {
            let r = p.thrust_n - curve.raw(p.command_pct);
            ss_res += r * r;
            ss_tot += (p.thrust_n - mean) * (p.thrust_n - mean);
            max_abs = max_abs.max(r.abs());
        }
        Ok(ThrustFit {
            curve,
            n_points,
            r_squared: if ss_tot > 0.0 {
                1.0 - ss_res / ss_tot
            } else {
                0.0
            },
            rms_residual_n: math::sqrt(ss_res / n_points as f64),
            max_abs_residual_n: max_abs,
        })
    }

    /// Parses `csv` ([`parse_thrust_csv`]) and fits degree `degree`.
    pub fn fit_csv(csv: &str, degree: usize) -> Result<ThrustFit, ActuatorError> {
        if let Some(Err(e)) = parse_thrust_csv(csv).find(Result::is_err) {
            return Err(e);
        }
        ThrustCurve::fit(parse_thrust_csv(csv).filter_map(Result::ok), degree)
    }

    /// Largest thrust a thrust-CSV point may state \[N\]: 10 kN, far above any
    /// quadcopter rotor (a large drone motor gives a few hundred newtons), and
    /// low enough that the fit's sums of squares stay finite.
    pub const MAX_THRUST_N: f64 = 1.0e4;

    /// The shipped example data set fitted with [`DEFAULT_DEGREE`]. A test
    /// proves this fit succeeds; should it ever fail, the exact model the
    /// data were generated from is returned instead.
    pub fn example() -> ThrustCurve {
        match ThrustCurve::fit_csv(EXAMPLE_THRUST_CSV, DEFAULT_DEGREE) {
            Ok(f) => f.curve,
            Err(_) => ThrustCurve {
                coefficients: [0.0, 0.4, 3.6, 0.0, 0.0, 0.0],
                degree: 2,
                max_thrust_n: 4.0,
            },
        }
    }

    /// Polynomial coefficients c₀…c_d of x = u/100 \[N\].
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients[..self.degree + 1]
    }

    /// Degree d.
    pub fn degree(&self) -> usize {
        self.degree
    }

    fn raw(&self, command_pct: f64) -> f64 {
        let x = command_pct / MAX_COMMAND_PCT;
        self.coefficients[..self.degree + 1]
            .iter()
            .rev()
            .fold(0.0, |acc, c| acc * x + c)
    }

    /// Thrust of one motor \[N\] at `command_pct` (clamped to 0–100), ≥ 0.
    #[inline]
    pub fn thrust_n(&self, command_pct: f64) -> f64 {
        self.raw(clamp_command(command_pct)).max(0.0)
    }

    /// Thrust at command 100 \[N\].
    pub fn max_thrust_n(&self) -> f64 {
        self.max_thrust_n
    }

    /// The command \[%\] giving `thrust_n` \[N\], saturated at 0 and 100:
    /// the quadratic formula for degree ≤ 2, polished (and for higher
    /// degrees found) by safeguarded Newton iteration on the increasing
    /// curve, a bisection step whenever Newton would leave the bracket.
    pub fn command_for_thrust(&self, thrust_n: f64) -> f64 {
        let t0 = self.raw(0.0).max(0.0);
        if thrust_n.is_nan() || thrust_n <= t0 {
            return 0.0;
        }
        if thrust_n >= self.max_thrust_n {
            return MAX_COMMAND_PCT;
        }
        let (mut lo, mut hi) = (0.0, MAX_COMMAND_PCT);
        let c = &self.coefficients;
        // Start from the closed-form root for degree ≤ 2 (the stable form of
        // the quadratic formula), else from the chord between the ends.
        let mut u = match self.degree {
            1 => MAX_COMMAND_PCT * (thrust_n - c[0]) / c[1],
            2 => {
                let d = thrust_n - c[0];
                let root = math::sqrt((c[1] * c[1] + 4.0 * c[2] * d).max(0.0));
                MAX_COMMAND_PCT * 2.0 * d / (c[1] + root)
            }
            _ => MAX_COMMAND_PCT * (thrust_n - t0) / (self.max_thrust_n - t0),
        };
        if !(u.is_finite() && (0.0..=MAX_COMMAND_PCT).contains(&u)) {
            u = MAX_COMMAND_PCT * (thrust_n - t0) / (self.max_thrust_n - t0);
        }
        for _ in 0..60 {
            let f = self.raw(u) - thrust_n;
            // Converged to rounding of the curve's value.
            if f.abs() <= 4.0 * f64::EPSILON * thrust_n {
                return u;
            }
            if f < 0.0 {
                lo = u;
            } else {
                hi = u;
            }
            let slope = self.slope_n_per_pct(u);
            let newton = u - f / slope;
            let next = if slope > 0.0 && newton >= lo && newton <= hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if (next - u).abs() < 1e-12 || hi - lo < 1e-12 {
                return next;
            }
            u = next;
        }
        u
    }

    /// dT/du \[N/%\] at `command_pct`.
    pub fn slope_n_per_pct(&self, command_pct: f64) -> f64 {
        let x = clamp_command(command_pct) / MAX_COMMAND_PCT;
        let mut d = 0.0;
        let mut xi = 1.0;
        for (i, c) in self
            .coefficients
            .iter()
            .enumerate()
            .take(self.degree + 1)
            .skip(1)
        {
            d += i as f64 * c * xi;
            xi *= x;
        }
        d / MAX_COMMAND_PCT
    }
}

/// `command_pct` clamped to [0, 100]; NaN becomes 0 (motors off).
#[inline]
pub fn clamp_command(command_pct: f64) -> f64 {
    if command_pct.is_nan() {
        0.0
    } else {
        crate::math::clamp(command_pct, 0.0, MAX_COMMAND_PCT)
    }
}

/// Rotor speed [rad/s] for a thrust \[N\], inverting eq. (2) T = k ω².
#[inline]
pub fn rotor_speed_for_thrust_eq2(thrust_coefficient: f64, thrust_n: f64) -> f64 {
    math::sqrt(thrust_n.max(0.0) / thrust_coefficient)
}

/// The Throttle2AV block with the motors: commands \[%\] → rotor speeds
/// [rad/s], with an optional first-order lag.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motors {
    curve: ThrustCurve,
    thrust_coefficient: f64,
    /// Motor time constant τ \[s\] (`None`, the default: no lag, as in the paper).
    lag_time_constant_s: Option<f64>,
    target_rad_s: [f64; N_MOTORS],
    rotor_speeds_rad_s: [f64; N_MOTORS],
}

impl Motors {
    /// Motors with `curve` and thrust coefficient k [N s²] (eq. 2), at rest;
    /// `lag_time_constant_s` τ \[s\] if `Some` and > 0.
    pub fn new(
        curve: ThrustCurve,
        thrust_coefficient: f64,
        lag_time_constant_s: Option<f64>,
    ) -> Motors {
        Motors {
            curve,
            thrust_coefficient,
            lag_time_constant_s: lag_time_constant_s.filter(|t| t.is_finite() && *t > 0.0),
            target_rad_s: [0.0; N_MOTORS],
            rotor_speeds_rad_s: [0.0; N_MOTORS],
        }
    }

    /// The thrust curve.
    pub fn curve(&self) -> &ThrustCurve {
        &self.curve
    }

    /// The lag time constant \[s\], if any.
    pub fn lag_time_constant_s(&self) -> Option<f64> {
        self.lag_time_constant_s
    }

    /// Rotor speed [rad/s] the Throttle2AV map gives for a command \[%\]:
    /// T(u), then eq. (2). A command of 0 (or less, or NaN) is a stopped
    /// motor, whatever small thrust the fitted curve has at 0.
    #[inline]
    pub fn rotor_speed_for_command(&self, command_pct: f64) -> f64 {
        if command_pct.is_nan() || command_pct <= 0.0 {
            return 0.0;
        }
        rotor_speed_for_thrust_eq2(self.thrust_coefficient, self.curve.thrust_n(command_pct))
    }

    /// Sets new commands \[%\] (clamped to 0–100). Without lag the rotors
    /// jump to the new speeds.
    pub fn set_commands(&mut self, commands_pct: &[f64; N_MOTORS]) {
        let mut target = [0.0; N_MOTORS];
        for (t, c) in target.iter_mut().zip(commands_pct) {
            *t = self.rotor_speed_for_command(*c);
        }
        self.target_rad_s = target;
        if self.lag_time_constant_s.is_none() {
            self.rotor_speeds_rad_s = self.target_rad_s;
        }
    }

    /// Sets the rotor speeds directly (e.g. to start at hover).
    pub fn set_rotor_speeds(&mut self, rotor_speeds_rad_s: [f64; N_MOTORS]) {
        self.rotor_speeds_rad_s = rotor_speeds_rad_s;
        self.target_rad_s = rotor_speeds_rad_s;
    }

    /// Advances the lag by `dt_s` \[s\] (exact discretisation of
    /// τ ω̇ = ω_target − ω with the target held) and returns the speeds.
    pub fn advance(&mut self, dt_s: f64) -> [f64; N_MOTORS] {
        if let Some(tau) = self.lag_time_constant_s {
            let a = 1.0 - libm::exp(-dt_s / tau);
            for (w, t) in self.rotor_speeds_rad_s.iter_mut().zip(self.target_rad_s) {
                *w += a * (t - *w);
            }
        }
        self.rotor_speeds_rad_s
    }

    /// Current rotor speeds [rad/s].
    pub fn rotor_speeds_rad_s(&self) -> [f64; N_MOTORS] {
        self.rotor_speeds_rad_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn example_data_fit_recovers_the_generating_model() {
        let Ok(fit) = ThrustCurve::fit_csv(EXAMPLE_THRUST_CSV, 2) else {
            panic!("fit")
        };
        assert_eq!(fit.n_points, 21);
        // Generated as 4.0 (0.1 x + 0.9 x²) + N(0, 0.01 N): with 21 points the
        // coefficient standard errors are about 0.01–0.03 N; allow 0.06 N.
        let c = fit.curve.coefficients();
        for (got, want) in c.iter().zip([0.0, 0.4, 3.6]) {
            assert!((got - want).abs() < 0.06, "{c:?}");
        }
        assert!(fit.r_squared > 0.999, "R² = {}", fit.r_squared);
        // Noise σ 0.01 N plus 0.5 mN rounding: RMS residual near 0.01.
        assert!(fit.rms_residual_n < 0.02 && fit.max_abs_residual_n < 0.05);
        assert_eq!(ThrustCurve::example(), fit.curve);
        // Degree 1 fits worse (the data are curved).
        let Ok(lin) = ThrustCurve::fit_csv(EXAMPLE_THRUST_CSV, 1) else {
            panic!("fit")
        };
        assert!(lin.r_squared < fit.r_squared && lin.rms_residual_n > 5.0 * fit.rms_residual_n);
    }

    #[test]
    fn inverse_saturation_and_eq2() {
        let curve = ThrustCurve::example();
        for u in [1.0, 20.0, 51.0, 99.5] {
            let t = curve.thrust_n(u);
            // Newton to 1e-12 %: the inverse is exact to ~1e-12 %.
            assert!((curve.command_for_thrust(t) - u).abs() < 1e-9);
        }
        assert_eq!(curve.command_for_thrust(-1.0), 0.0);
        assert_eq!(curve.command_for_thrust(1e3), 100.0);
        assert_eq!(curve.thrust_n(150.0), curve.max_thrust_n());
        assert_eq!(curve.thrust_n(f64::NAN), curve.thrust_n(0.0));
        let k = 2.98e-6;
        let m = Motors::new(curve, k, None);
        let w = m.rotor_speed_for_command(60.0);
        // Eq. (2): k ω² equals the curve's thrust, to rounding.
        assert!((k * w * w - curve.thrust_n(60.0)).abs() < 1e-12);
        let slope = curve.slope_n_per_pct(50.0);
        let fd = (curve.thrust_n(50.001) - curve.thrust_n(49.999)) / 0.002;
        // Central difference of a quadratic is exact up to rounding (~1e-9).
        assert!((slope - fd).abs() < 1e-8);
    }

    #[test]
    fn bad_data_gives_clear_errors() {
        assert_eq!(
            ThrustCurve::fit_csv("command_pct,thrust_n\n0,0\n50,1\n100,4\n", 2),
            Err(ActuatorError::TooFewPoints {
                n_points: 3,
                degree: 2,
                needed: 4
            })
        );
        assert_eq!(
            ThrustCurve::fit_csv("0,0\n50;1\n", 1),
            Err(ActuatorError::CsvSyntax { line: 2 })
        );
        assert_eq!(
            ThrustCurve::fit_csv("0,0\n150,1\n", 1),
            Err(ActuatorError::CsvRange { line: 2 })
        );
        // Found by `cargo xtask fuzz`: a finite but absurd thrust fitted a
        // curve whose inverse overflowed to an infinite command.
        assert_eq!(
            ThrustCurve::fit_csv("0,0\n40,1.0\n60,1e308\n100,4.1\n", 1),
            Err(ActuatorError::CsvRange { line: 3 })
        );
        assert_eq!(
            ThrustCurve::fit_csv("50,1\n50,1.1\n50,0.9\n", 1),
            Err(ActuatorError::Fit(LsqError::RankDeficient { column: 1 }))
        );
        assert_eq!(
            ThrustCurve::fit_csv("0,4\n50,2\n100,0.5\n", 1),
            Err(ActuatorError::NotIncreasing { command_pct: 0.25 })
        );
        assert_eq!(
            ThrustCurve::fit_csv(EXAMPLE_THRUST_CSV, 6),
            Err(ActuatorError::Degree { degree: 6 })
        );
    }

    #[test]
    fn lag_is_first_order_and_off_by_default() {
        let curve = ThrustCurve::example();
        let mut m = Motors::new(curve, 2.98e-6, None);
        m.set_commands(&[50.0; 4]);
        assert_eq!(m.rotor_speeds_rad_s(), [m.rotor_speed_for_command(50.0); 4]);
        let mut lag = Motors::new(curve, 2.98e-6, Some(0.05));
        lag.set_commands(&[50.0; 4]);
        let target = lag.rotor_speed_for_command(50.0);
        for _ in 0..50 {
            lag.advance(0.001);
        }
        // After one τ a first-order lag is at 1 − e⁻¹ of the step; exact
        // discretisation, so rounding only.
        let frac = lag.rotor_speeds_rad_s()[0] / target;
        assert!((frac - (1.0 - (-1.0_f64).exp())).abs() < 1e-12, "{frac}");
    }
}
