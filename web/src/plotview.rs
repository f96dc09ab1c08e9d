//! The geometry of the simulator's live plots: the time window and its zoom,
//! "nice" axis ticks, the value range of the decimated columns, and the
//! pixel mapping. Pure and tested natively; `app::sim::plots` draws with it.

/// The shortest time window a plot zooms to [s] (default 0.2).
pub const MIN_SPAN_S: f64 = 0.2;
/// The longest time window a plot zooms to [s] (default 30, the ring's length).
pub const MAX_SPAN_S: f64 = 30.0;

/// The time axis of every plot: a span ending at the newest sample while
/// running; paused, the same span stays still for inspection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeWindow {
    span_s: f64,
}

impl Default for TimeWindow {
    /// A 5 s window.
    fn default() -> Self {
        Self { span_s: 5.0 }
    }
}

impl TimeWindow {
    /// The window's length [s].
    pub fn span_s(&self) -> f64 {
        self.span_s
    }

    /// Multiply the span by `factor` (> 1 zooms out), within
    /// [`MIN_SPAN_S`]–[`MAX_SPAN_S`]; a non-finite or non-positive factor is
    /// ignored.
    pub fn zoom(&mut self, factor: f64) {
        if factor.is_finite() && factor > 0.0 {
            self.span_s = (self.span_s * factor).clamp(MIN_SPAN_S, MAX_SPAN_S);
        }
    }

    /// The shown interval `(t0_s, t1_s)` when the newest sample is at
    /// `newest_s` [s]: the span ending there, but never before t = 0.
    pub fn range(&self, newest_s: f64) -> (f64, f64) {
        let t1 = if newest_s.is_finite() {
            newest_s.max(self.span_s)
        } else {
            self.span_s
        };
        (t1 - self.span_s, t1)
    }
}

/// A [`TimeWindow`] snapped to whole pixel columns: absolute column `k`
/// covers `[k·dt, (k+1)·dt)`, so a sample stays in the same column from
/// frame to frame and the plot can scroll its pixels instead of drawing
/// every column again.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColumnWindow {
    /// One past the newest column shown (absolute index).
    pub end_col: i64,
    /// The time of one column [s].
    pub dt_s: f64,
    /// The shown interval [s]: `(end_col − width)·dt` to `end_col·dt`.
    pub t0_s: f64,
    /// See [`ColumnWindow::t0_s`].
    pub t1_s: f64,
}

impl TimeWindow {
    /// The window of [`TimeWindow::range`] over `width` pixel columns,
    /// its end moved up to the next column boundary.
    pub fn columns(&self, newest_s: f64, width: usize) -> ColumnWindow {
        let width = width.max(1);
        let (_, t1) = self.range(newest_s);
        let dt_s = self.span_s / width as f64;
        // The relative tolerance keeps a newest sample that sits on a
        // boundary (t = k·dt, up to rounding) in column k − 1.
        let end = (t1 / dt_s - 1e-9).ceil();
        let end_col = if end.is_finite() {
            (end as i64).max(width as i64)
        } else {
            width as i64
        };
        let t1_s = end_col as f64 * dt_s;
        ColumnWindow {
            end_col,
            dt_s,
            t0_s: t1_s - self.span_s,
            t1_s,
        }
    }
}

/// How a plot brings its canvas up to date at a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Redraw {
    /// Nothing new to show.
    Nothing,
    /// Move the drawn columns left by this many and draw only the newest
    /// ones (0: the newest columns got more samples).
    Scroll(usize),
    /// Draw everything.
    Full,
}

/// What the plot draws now: `last_end_col` is the last drawing's
/// [`ColumnWindow::end_col`] if that drawing can be reused (same size, axes,
/// traces and no cursor), `end_col` this frame's, `new_data` whether samples
/// arrived since. Scrolling by half the width or more is not worth it.
pub fn redraw(last_end_col: Option<i64>, end_col: i64, width: usize, new_data: bool) -> Redraw {
    let Some(last) = last_end_col else {
        return Redraw::Full;
    };
    let moved = end_col - last;
    match usize::try_from(moved) {
        Ok(0) if !new_data => Redraw::Nothing,
        Ok(d) if d < width / 2 => Redraw::Scroll(d),
        _ => Redraw::Full,
    }
}

/// The value axis to draw: `shown` (the last drawing's) while `wanted`
/// (this frame's [`value_range`]) fits inside it and fills at least half
/// of it, so that the axis does not change, and the whole plot need not be
/// drawn again, at every frame; otherwise `wanted` widened by
/// [`RANGE_HEADROOM`] of its span on each side, so that a trace that keeps
/// growing (a drift, a climb) moves the axis now and then, not at every
/// frame.
pub fn steady_range(shown: Option<(f64, f64)>, wanted: (f64, f64)) -> (f64, f64) {
    match shown {
        Some((lo, hi))
            if wanted.0 >= lo && wanted.1 <= hi && (wanted.1 - wanted.0) >= 0.5 * (hi - lo) =>
        {
            (lo, hi)
        }
        _ => {
            let extra = RANGE_HEADROOM * (wanted.1 - wanted.0);
            (wanted.0 - extra, wanted.1 + extra)
        }
    }
}

/// See [`steady_range`].
pub const RANGE_HEADROOM: f64 = 0.1;

/// Ticks at 1, 2 or 5 × 10^k covering `[lo, hi]`, at most about `max_ticks`.
/// Empty for a non-finite or empty range.
pub fn nice_ticks(lo: f64, hi: f64, max_ticks: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo || max_ticks == 0 {
        return Vec::new();
    }
    let step = nice_step((hi - lo) / max_ticks as f64);
    // A relative tolerance so that 0.3 / 0.1 = 2.999… still ends at 0.3.
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// The 1-2-5 step at or above `raw` (> 0).
pub fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let m = if norm <= 1.0 {
        1.0
    } else if norm <= 2.0 {
        2.0
    } else if norm <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * mag
}

/// A tick label with as many decimals as the tick step needs.
pub fn tick_label(value: f64, step: f64) -> String {
    let decimals = if step.is_finite() && step > 0.0 && step < 1.0 {
        (-step.log10()).ceil().clamp(0.0, 6.0) as usize
    } else {
        0
    };
    let v = if value.abs() < step * 1e-6 {
        0.0
    } else {
        value
    };
    format!("{v:.decimals$}")
}

/// The value range covering every column's (min, max), padded by 5 % and at
/// least `min_span` wide (so a flat line sits mid-plot); `None` if no
/// column holds data.
pub fn value_range<'a>(
    columns: impl IntoIterator<Item = &'a Option<(f64, f64)>>,
    min_span: f64,
) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for (a, b) in columns.into_iter().flatten() {
        if a.is_finite() && b.is_finite() {
            lo = lo.min(*a);
            hi = hi.max(*b);
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    let min_span = if min_span.is_finite() && min_span > 0.0 {
        min_span
    } else {
        1e-9
    };
    if hi - lo < min_span {
        let mid = 0.5 * (hi + lo);
        lo = mid - 0.5 * min_span;
        hi = mid + 0.5 * min_span;
    }
    let pad = 0.05 * (hi - lo);
    Some((lo - pad, hi + pad))
}

/// A linear map from data values to pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    /// Data value at `px0`.
    pub v0: f64,
    /// Data value at `px1`.
    pub v1: f64,
    /// Pixel of `v0`.
    pub px0: f64,
    /// Pixel of `v1`.
    pub px1: f64,
}

impl Axis {
    /// The pixel of `v`.
    pub fn to_px(&self, v: f64) -> f64 {
        let span = self.v1 - self.v0;
        if span == 0.0 {
            return self.px0;
        }
        self.px0 + (v - self.v0) / span * (self.px1 - self.px0)
    }

    /// The value at pixel `px`.
    pub fn to_value(&self, px: f64) -> f64 {
        let span = self.px1 - self.px0;
        if span == 0.0 {
            return self.v0;
        }
        self.v0 + (px - self.px0) / span * (self.v1 - self.v0)
    }
}

/// Append `v` with one decimal (a path coordinate [px]) to `out`, with
/// integer formatting only: several times faster than `{:.1}` in wasm, and
/// the plots write one for every pixel column of every series each frame.
/// Values are clamped to ±10⁶ (far outside any plot, which clips them).
pub fn push_fixed1(out: &mut String, v: f64) {
    use std::fmt::Write as _;
    let v = if v.is_finite() { v } else { 0.0 };
    let tenths = (v.clamp(-1e6, 1e6) * 10.0).round() as i64;
    if tenths < 0 {
        out.push('-');
    }
    let a = tenths.unsigned_abs();
    let _ = write!(out, "{}", a / 10);
    out.push('.');
    out.push(char::from(b'0' + (a % 10) as u8));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_1_2_5() {
        assert_eq!(nice_ticks(0.0, 5.0, 5), vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(nice_ticks(-9.0, 11.0, 4), vec![-5.0, 0.0, 5.0, 10.0]);
        let t = nice_ticks(0.0, 0.3, 3);
        assert_eq!(t.len(), 4);
        assert!((t[1] - 0.1).abs() < 1e-12);
        assert!(nice_ticks(1.0, 1.0, 5).is_empty());
        assert!(nice_ticks(f64::NAN, 1.0, 5).is_empty());
        assert_eq!(nice_step(0.0), 1.0);
        assert_eq!(nice_step(3.0), 5.0);
        assert_eq!(nice_step(0.011), 0.02);
    }

    #[test]
    fn tick_labels_have_the_needed_decimals() {
        assert_eq!(tick_label(2.0, 1.0), "2");
        assert_eq!(tick_label(0.2, 0.1), "0.2");
        assert_eq!(tick_label(0.05, 0.05), "0.05");
        assert_eq!(tick_label(-1e-17, 0.1), "0.0");
    }

    #[test]
    fn value_range_pads_and_skips_gaps() {
        let cols = vec![None, Some((1.0, 2.0)), Some((0.0, 3.0)), None];
        let (lo, hi) = value_range(&cols, 0.1).expect("data");
        assert!((lo + 0.15).abs() < 1e-12 && (hi - 3.15).abs() < 1e-12);
        let flat = vec![Some((5.0, 5.0))];
        let (lo, hi) = value_range(&flat, 2.0).expect("data");
        assert!((lo - 3.9).abs() < 1e-12 && (hi - 6.1).abs() < 1e-12);
        assert_eq!(value_range(&[None, None], 1.0), None);
        assert_eq!(value_range(&[Some((f64::NAN, 1.0))], 1.0), None);
    }

    #[test]
    fn window_zooms_within_limits_and_starts_at_zero() {
        let mut w = TimeWindow::default();
        assert_eq!(w.range(1.0), (0.0, 5.0));
        assert_eq!(w.range(12.0), (7.0, 12.0));
        w.zoom(0.5);
        assert_eq!(w.span_s(), 2.5);
        w.zoom(1e6);
        assert_eq!(w.span_s(), MAX_SPAN_S);
        w.zoom(1e-9);
        assert_eq!(w.span_s(), MIN_SPAN_S);
        w.zoom(f64::NAN);
        assert_eq!(w.span_s(), MIN_SPAN_S);
    }

    #[test]
    fn fixed1_matches_the_formatter() {
        for v in [
            0.0, 0.04, 0.05, 1.25, 12.34, -0.04, -0.06, -3.45, 123.96, 1e9, -1e9,
        ] {
            let mut s = String::new();
            push_fixed1(&mut s, v);
            let expected = format!("{:.1}", v.clamp(-1e6, 1e6));
            // Ties round away from zero here, to even in `{:.1}`: compare as numbers.
            let (a, b): (f64, f64) = (
                s.parse().expect("a number"),
                expected.parse().expect("a number"),
            );
            assert!((a - b).abs() <= 0.1 + 1e-9, "{v}: {s} vs {expected}");
            assert!(!s.starts_with("-0.0") || v < 0.0, "{v}: {s}");
        }
        let mut s = String::new();
        push_fixed1(&mut s, f64::NAN);
        assert_eq!(s, "0.0");
    }

    #[test]
    fn column_windows_keep_a_sample_in_its_column_and_move_by_whole_columns() {
        let w = TimeWindow::default(); // 5 s
        let a = w.columns(1.0, 500); // before the window fills: 0–5 s
        assert_eq!(a.end_col, 500);
        assert!(a.t0_s.abs() < 1e-12 && (a.t1_s - 5.0).abs() < 1e-12);
        let b = w.columns(7.0049, 500); // dt = 10 ms
        assert_eq!(b.end_col, 701);
        assert!((b.t1_s - 7.01).abs() < 1e-9 && (b.t0_s - 2.01).abs() < 1e-9);
        // A sample on a boundary stays in the column before it.
        assert_eq!(w.columns(7.01, 500).end_col, 701);
        assert_eq!(w.columns(7.0101, 500).end_col, 702);
        // The same sample's column, counted from each window's start, moves
        // by exactly the columns the window moved.
        let t = 6.123;
        let col = |cw: ColumnWindow| ((t - cw.t0_s) / cw.dt_s).floor() as i64;
        let c = w.columns(7.4, 500);
        assert_eq!(col(b) - col(c), c.end_col - b.end_col);
        assert_eq!(w.columns(f64::NAN, 500).end_col, 500);
    }

    #[test]
    fn redraw_scrolls_small_moves_and_draws_everything_otherwise() {
        assert_eq!(redraw(None, 10, 400, true), Redraw::Full);
        assert_eq!(redraw(Some(10), 10, 400, false), Redraw::Nothing);
        assert_eq!(redraw(Some(10), 10, 400, true), Redraw::Scroll(0));
        assert_eq!(redraw(Some(10), 13, 400, true), Redraw::Scroll(3));
        assert_eq!(redraw(Some(10), 210, 400, true), Redraw::Full);
        // Time went back (a new run): everything.
        assert_eq!(redraw(Some(10), 9, 400, true), Redraw::Full);
    }

    #[test]
    fn the_value_axis_holds_while_the_data_fit_and_fill_half_of_it() {
        let near =
            |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12;
        assert!(near(steady_range(None, (0.0, 1.0)), (-0.1, 1.1)));
        assert_eq!(steady_range(Some((-1.0, 2.0)), (0.0, 1.6)), (-1.0, 2.0));
        // Outside it: the new range, with headroom.
        assert!(near(
            steady_range(Some((-1.0, 2.0)), (0.0, 2.5)),
            (-0.25, 2.75)
        ));
        // Far smaller: the new range.
        assert!(near(
            steady_range(Some((-1.0, 2.0)), (0.0, 1.0)),
            (-0.1, 1.1)
        ));
        // A trace growing a little at every frame moves the axis once.
        let mut shown = steady_range(None, (0.0, 1.0));
        let mut changes = 0;
        for k in 1..=10 {
            let next = steady_range(Some(shown), (0.0, 1.0 + 0.01 * f64::from(k)));
            changes += usize::from(next != shown);
            shown = next;
        }
        assert_eq!(changes, 0);
    }

    #[test]
    fn axis_maps_both_ways() {
        let a = Axis {
            v0: 0.0,
            v1: 10.0,
            px0: 100.0,
            px1: 0.0,
        };
        assert_eq!(a.to_px(5.0), 50.0);
        assert_eq!(a.to_value(25.0), 7.5);
    }
}
