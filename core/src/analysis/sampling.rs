//! Sampling a signal at a fixed period (lesson 22): the Nyquist frequency
//! and the alias of a sine. The paper samples its sensors every 10 ms
//! (Task 2, §III.B), "enough to respect Shannon's Theorem"; a sine faster
//! than half the sampling rate is not lost but shows up, in the samples, as
//! a slower sine: its alias.

use core::f64::consts::PI;

/// Half the sampling rate, 1 / (2 T) \[Hz\], for a sample period
/// `sample_period_s` \[s\] (`None` unless it is finite and > 0): the
/// highest frequency that the samples of a sine still represent (Shannon).
pub fn nyquist_frequency_hz(sample_period_s: f64) -> Option<f64> {
    (sample_period_s.is_finite() && sample_period_s > 0.0).then_some(0.5 / sample_period_s)
}

/// The sine sin(2π f t) of frequency `frequency_hz` \[Hz\] at `t_s` \[s\]
/// (the signal the samples are taken of).
pub fn sine_at(frequency_hz: f64, t_s: f64) -> f64 {
    libm::sin(2.0 * PI * frequency_hz * t_s)
}

/// The alias of a sine: the sine of lowest frequency, `sign` ·
/// sin(2π f_a t) with 0 ≤ f_a ≤ 1 / (2T), that passes through the same
/// samples as the original.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Alias {
    /// The alias frequency f_a \[Hz\], between 0 and the Nyquist frequency.
    pub frequency_hz: f64,
    /// +1, or −1 when the sine folds down from the upper half of a band
    /// (its samples are those of the alias turned upside down) \[1\].
    pub sign: f64,
}

impl Alias {
    /// The alias sine `sign` · sin(2π f_a t) at `t_s` \[s\].
    pub fn value_at(&self, t_s: f64) -> f64 {
        self.sign * sine_at(self.frequency_hz, t_s)
    }
}

/// The alias of the sine sin(2π f t), `signal_hz` = f ≥ 0 \[Hz\], sampled
/// every `sample_period_s` = T > 0 \[s\] (`None` if either is not finite or
/// out of range). With f_s = 1/T and r = f mod f_s: the samples
/// sin(2π f k T) equal sin(2π r k T), since f − r is a whole number of
/// f_s and 2π n f_s k T = 2π n k; for r ≤ f_s / 2 the alias is r itself,
/// and above it sin(2π r k T) = sin(2π k − 2π (f_s − r) k T) =
/// −sin(2π (f_s − r) k T), so f_a = f_s − r with the sign turned.
/// A sine below the Nyquist frequency is its own alias.
pub fn alias_of_sine(signal_hz: f64, sample_period_s: f64) -> Option<Alias> {
    let nyquist = nyquist_frequency_hz(sample_period_s)?;
    if !(signal_hz.is_finite() && signal_hz >= 0.0) {
        return None;
    }
    let fs = 2.0 * nyquist;
    // Reduce in units of f_s, so that f = 95 Hz at T = 10 ms is exact.
    let cycles = signal_hz * sample_period_s;
    let r = (cycles - libm::floor(cycles)) * fs;
    Some(if r <= nyquist {
        Alias {
            frequency_hz: r,
            sign: 1.0,
        }
    } else {
        Alias {
            frequency_hz: fs - r,
            sign: -1.0,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[track_caller]
    fn check(f_hz: f64, t_s: f64, alias_hz: f64, sign: f64) {
        let a = alias_of_sine(f_hz, t_s).unwrap();
        // 1e-9 Hz: the reduction f T − ⌊f T⌋ loses a few ulps of f T.
        assert!((a.frequency_hz - alias_hz).abs() < 1e-9, "{f_hz} Hz: {a:?}");
        assert_eq!(a.sign, sign, "{f_hz} Hz");
        // The definition: the same samples, at every k.
        for k in 0..200 {
            let t = k as f64 * t_s;
            // sin of arguments up to 2π·200·f T: rounding about 1e-12.
            assert!(
                (sine_at(f_hz, t) - a.value_at(t)).abs() < 1e-9,
                "{f_hz} Hz, k = {k}"
            );
        }
    }

    #[test]
    fn aliases_fold_into_the_nyquist_band() {
        assert_eq!(nyquist_frequency_hz(0.01), Some(50.0));
        // Below Nyquist a sine is its own alias.
        check(3.0, 0.01, 3.0, 1.0);
        // 95 Hz at 100 Hz: 5 Hz, upside down.
        check(95.0, 0.01, 5.0, -1.0);
        // 103 Hz: 3 Hz, same sign; 200 Hz: a constant.
        check(103.0, 0.01, 3.0, 1.0);
        check(200.0, 0.01, 0.0, 1.0);
        // The default vehicle's rotor at hover, 620 rad/s = 98.68 Hz.
        check(620.0 / (2.0 * PI), 0.01, 100.0 - 620.0 / (2.0 * PI), -1.0);
        // A slower sampler: 1 kHz sees 95 Hz as it is.
        check(95.0, 0.001, 95.0, 1.0);
    }

    #[test]
    fn bad_inputs_have_no_alias() {
        assert_eq!(alias_of_sine(10.0, 0.0), None);
        assert_eq!(alias_of_sine(10.0, -0.01), None);
        assert_eq!(alias_of_sine(-1.0, 0.01), None);
        assert_eq!(alias_of_sine(f64::NAN, 0.01), None);
        assert_eq!(nyquist_frequency_hz(f64::INFINITY), None);
    }
}
