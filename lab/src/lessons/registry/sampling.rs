//! Lesson 22, sampling and calibration: the alias of a sampled sine and the
//! firmware's gyro calibration, both computed by the core
//! (`analysis::sampling`, `flight::calibration`); this file only adapts
//! units and arranges the results.

use nalgebra::Vector3;
use quadlab_core::analysis::sampling::{alias_of_sine, nyquist_frequency_hz, sine_at};
use quadlab_core::flight::calibration::{
    CalibrationConfig, CalibrationStatus, GyroCalibrator, apply_offsets,
    offset_standard_error_rad_s,
};
use quadlab_core::sim::sensors::imu::{Imu, ImuConfig};

use super::helpers::{check, plot, series, text, value};
use super::types::{ExerciseFn, ParamKind, Widget, WidgetParam};
use super::types::{num, q};
use crate::lessons::error::ComputeError;
use crate::lessons::view::{ParamValue, WidgetInputs, WidgetView};

/// The `aliasing` widget.
pub(super) const ALIASING: Widget = Widget {
    name: "aliasing",
    doc: "a sine of frequency f sampled every T: the samples, the held value the controller \
          sees, and the alias sine through the same samples (analysis::sampling::alias_of_sine)",
    params: &[
        num("frequency", 0.0, 300.0, "Hz", 95.0, "signal frequency f"),
        num("period", 1.0, 50.0, "ms", 10.0, "sample period T"),
    ],
    compute: aliasing,
};

/// The `gyro-calibration` widget.
pub(super) const GYRO_CALIBRATION: Widget = Widget {
    name: "gyro-calibration",
    doc: "the firmware's boot calibration on the simulated gyro of a still board: windows of N \
          samples averaged, a knock spoils a window, the offsets and what is left after \
          subtracting them (flight::calibration::GyroCalibrator::push)",
    params: &[
        num("samples", 10.0, 300.0, "1", 100.0, "samples per window N"),
        num(
            "offset",
            0.0,
            0.3,
            "rad/s",
            0.05,
            "true zero-rate offset of the x gyro",
        ),
        num("noise", 0.0, 0.05, "rad/s", 0.0037, "gyro white noise σ"),
        WidgetParam {
            name: "knock",
            kind: ParamKind::Choice(&["none", "first-window", "every-window"]),
            doc: "a 0.5 rad/s knock for 30 ms in the middle of a window",
            default: ParamValue::Choice("none"),
        },
    ],
    compute: gyro_calibration,
};

/// The sample period of Task 2 [s].
const TASK2_PERIOD_S: f64 = 0.01;

fn aliasing(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let f = i.number("frequency")?;
    let period_s = i.number("period")? / 1000.0;
    let (Some(alias), Some(nyquist)) = (alias_of_sine(f, period_s), nyquist_frequency_hz(period_s))
    else {
        return Err(ComputeError::Invalid(
            "the frequency must be ≥ 0 and the period > 0",
        ));
    };
    // 40 samples, drawn with 30 points per sample period (or 20 per cycle
    // of the signal, if that is finer), at most 4000 points.
    let window_s = 40.0 * period_s;
    let per_cycle = if f > 0.0 { window_s * f * 20.0 } else { 0.0 };
    let n = per_cycle.clamp(1200.0, 4000.0) as usize;
    let t: Vec<f64> = (0..=n).map(|k| window_s * k as f64 / n as f64).collect();
    let signal: Vec<f64> = t.iter().map(|t| sine_at(f, *t)).collect();
    let alias_line: Vec<f64> = t.iter().map(|t| alias.value_at(*t)).collect();
    // What the controller sees: the last sample, held until the next one.
    let held: Vec<f64> = t
        .iter()
        .map(|t| sine_at(f, (t / period_s).floor() * period_s))
        .collect();
    let sampling_hz = 2.0 * nyquist;
    let mut items = vec![
        value("sampling rate 1/T", sampling_hz, "Hz"),
        value("Nyquist frequency 1/(2T)", nyquist, "Hz"),
        value("alias frequency f_a", alias.frequency_hz, "Hz"),
        value("alias sign (−1: folded, upside down)", alias.sign, "1"),
        check(
            "Shannon: f below the Nyquist frequency",
            f < nyquist,
            format!("f = {f:.2} Hz, 1/(2T) = {nyquist:.2} Hz"),
        ),
        check(
            "Valvano: sampled more than ten times faster than f",
            sampling_hz > 10.0 * f,
            format!("1/T = {sampling_hz:.1} Hz, 10 f = {:.1} Hz", 10.0 * f),
        ),
        plot(
            "the signal, its samples held, and the alias through the same samples",
            "time",
            "s",
            "1",
            t,
            vec![
                series(format!("signal, {f:.2} Hz"), signal),
                series(format!("alias, {:.2} Hz", alias.frequency_hz), alias_line),
                series("samples, held for T", held),
            ],
        ),
    ];
    items.push(text(if f <= nyquist {
        format!("{f:.2} Hz is below 1/(2T) = {nyquist:.2} Hz: the samples are the signal's own.")
    } else {
        format!(
            "Sampled every {:.1} ms, {f:.2} Hz gives exactly the samples of a {:.2} Hz sine: \
             after sampling, no computation can tell them apart.",
            period_s * 1000.0,
            alias.frequency_hz
        )
    }));
    Ok(WidgetView { items })
}

/// The calibration run of the widget: the simulated gyro of a still board
/// sampled every 10 ms into the core's calibrator. Returns the x samples,
/// the final status, the windows used and the true offsets.
struct CalibrationRun {
    gyro_x: Vec<f64>,
    status: CalibrationStatus,
    windows: u8,
    true_offsets_rad_s: Vector3<f64>,
    last_sample: [f32; 3],
}

fn run_calibration(
    n_samples: u16,
    offset_rad_s: f64,
    noise_rad_s: f64,
    knock: &str,
) -> CalibrationRun {
    let config = CalibrationConfig {
        n_samples,
        ..CalibrationConfig::default()
    };
    let mut imu = Imu::new(
        ImuConfig {
            gyro_noise_rad_s: noise_rad_s,
            gyro_bias_rad_s: Vector3::new(offset_rad_s, -0.02, 0.01),
            ..ImuConfig::default()
        },
        7,
    );
    let mut cal = GyroCalibrator::new(config);
    let n = usize::from(n_samples.max(1));
    let max_samples = n * usize::from(config.max_attempts);
    let gravity = Vector3::new(0.0, 0.0, 9.81);
    let mut gyro_x = Vec::with_capacity(max_samples);
    let mut windows = 1;
    let mut last_sample = [0.0; 3];
    for k in 0..max_samples {
        let window = k / n;
        let in_window = k % n;
        let knocked = match knock {
            "first-window" => window == 0,
            "every-window" => true,
            _ => false,
        } && (n / 2..n / 2 + 3).contains(&in_window);
        let rate = Vector3::new(if knocked { 0.5 } else { 0.0 }, 0.0, 0.0);
        let s = imu.sample(&rate, &gravity, TASK2_PERIOD_S);
        let sample = [
            s.gyro_rad_s.x as f32,
            s.gyro_rad_s.y as f32,
            s.gyro_rad_s.z as f32,
        ];
        last_sample = sample;
        gyro_x.push(s.gyro_rad_s.x);
        match cal.push(sample) {
            CalibrationStatus::Retrying { attempt } => windows = attempt,
            CalibrationStatus::Done { .. } | CalibrationStatus::Failed => break,
            CalibrationStatus::Collecting { .. } => {}
        }
    }
    CalibrationRun {
        gyro_x,
        status: cal.status(),
        windows,
        true_offsets_rad_s: imu.gyro_bias_rad_s(),
        last_sample,
    }
}

fn gyro_calibration(i: &WidgetInputs) -> Result<WidgetView, ComputeError> {
    let n_samples = i.number("samples")?.round() as u16;
    let offset = i.number("offset")?;
    let noise = i.number("noise")?;
    let run = run_calibration(n_samples, offset, noise, i.choice("knock")?);
    let t: Vec<f64> = (0..run.gyro_x.len())
        .map(|k| (k + 1) as f64 * TASK2_PERIOD_S)
        .collect();
    let mut items = vec![
        value("windows of N samples used", f64::from(run.windows), "1"),
        value("time to calibrate", t.last().copied().unwrap_or(0.0), "s"),
    ];
    match run.status {
        CalibrationStatus::Done { offsets_rad_s } => {
            let left = apply_offsets(run.last_sample, offsets_rad_s);
            let est = f64::from(offsets_rad_s[0]);
            items.extend([
                value("offset found, x (mean of the window)", est, "rad/s"),
                value(
                    "true offset, x (at the end)",
                    run.true_offsets_rad_s.x,
                    "rad/s",
                ),
                value(
                    "error of the offset, x",
                    est - run.true_offsets_rad_s.x,
                    "rad/s",
                ),
                value(
                    "expected error σ/√N",
                    f64::from(offset_standard_error_rad_s(noise as f32, n_samples)),
                    "rad/s",
                ),
                value(
                    "last sample minus the offset, x",
                    f64::from(left[0]),
                    "rad/s",
                ),
                check(
                    "calibrated: every axis still within 0.1 rad/s",
                    true,
                    format!(
                        "offsets ({:.4}, {:.4}, {:.4}) rad/s",
                        offsets_rad_s[0], offsets_rad_s[1], offsets_rad_s[2]
                    ),
                ),
            ]);
            let mean = vec![est; t.len()];
            items.push(plot(
                "x gyro of the still board, every 10 ms, and the offset found",
                "time",
                "s",
                "rad/s",
                t,
                vec![series("x gyro", run.gyro_x), series("offset found", mean)],
            ));
        }
        _ => {
            items.push(check(
                "calibrated",
                false,
                format!(
                    "the board moved in all {} windows: fault, the motors stay at minimum",
                    run.windows
                ),
            ));
            items.push(plot(
                "x gyro of the knocked board, every 10 ms",
                "time",
                "s",
                "rad/s",
                t,
                vec![series("x gyro", run.gyro_x)],
            ));
        }
    }
    Ok(WidgetView { items })
}

/// The exercise on [`alias_of_sine`].
pub(super) const ALIAS_EXERCISE: ExerciseFn = ExerciseFn {
    name: "analysis::sampling::alias_of_sine",
    doc: "the alias of a sine of this frequency sampled at this period: its frequency, its sign \
          (−1: folded), and the Nyquist frequency",
    inputs: &[q("frequency", "Hz"), q("period", "s")],
    outputs: &[q("alias", "Hz"), q("sign", "1"), q("nyquist", "Hz")],
    eval: |x| match x {
        [f, period] => match (alias_of_sine(*f, *period), nyquist_frequency_hz(*period)) {
            (Some(a), Some(n)) => Ok(vec![a.frequency_hz, a.sign, n]),
            _ => Err(ComputeError::Invalid(
                "the frequency must be ≥ 0 and the period > 0",
            )),
        },
        _ => Err(ComputeError::Arity {
            expected: 2,
            got: x.len(),
        }),
    },
};

/// The exercise on [`GyroCalibrator::push`].
pub(super) const CALIBRATION_EXERCISE: ExerciseFn = ExerciseFn {
    name: "flight::calibration::GyroCalibrator::push",
    doc: "the firmware's calibration (default thresholds) fed a still board: offset on every \
          axis plus noise alternating +noise, −noise, and a bump added to x at the first sample \
          of the first window: the x offset found (0 if it fails), the windows used, and 1 if \
          done, 0 if failed",
    inputs: &[
        q("n_samples", "1"),
        q("offset", "rad/s"),
        q("noise", "rad/s"),
        q("bump", "rad/s"),
    ],
    outputs: &[q("offset_x", "rad/s"), q("windows", "1"), q("done", "1")],
    eval: |x| match x {
        [n, offset, noise, bump] => {
            if !(1.0..=1000.0).contains(n) || x.iter().any(|v| !v.is_finite()) {
                return Err(ComputeError::Invalid(
                    "n_samples must be 1–1000 and every input finite",
                ));
            }
            let n = n.round() as u16;
            let config = CalibrationConfig {
                n_samples: n,
                ..CalibrationConfig::default()
            };
            let mut cal = GyroCalibrator::new(config);
            let mut windows = 1.0;
            for k in 0..usize::from(n) * usize::from(config.max_attempts) {
                let sign = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
                let v = (offset + sign * noise) as f32;
                let bumped = if k == 0 { v + *bump as f32 } else { v };
                match cal.push([bumped, v, v]) {
                    CalibrationStatus::Done { offsets_rad_s } => {
                        return Ok(vec![f64::from(offsets_rad_s[0]), windows, 1.0]);
                    }
                    CalibrationStatus::Failed => return Ok(vec![0.0, windows, 0.0]),
                    CalibrationStatus::Retrying { attempt } => windows = f64::from(attempt),
                    CalibrationStatus::Collecting { .. } => {}
                }
            }
            Ok(vec![0.0, windows, 0.0])
        }
        _ => Err(ComputeError::Arity {
            expected: 4,
            got: x.len(),
        }),
    },
};
