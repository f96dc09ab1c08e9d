//! The live plots' data: a fixed-capacity ring buffer of samples and the
//! min/max decimation that turns any time window into one (min, max) pair
//! per pixel column, so a plot draws in O(width) however many samples it
//! holds, and a one-sample spike is never lost between columns.

/// Min and max of one series in one pixel column.
pub type Span = (f64, f64);

/// A ring buffer of `(t, values[k])` samples, oldest overwritten first.
/// Non-finite values are kept as gaps (they never reach the min/max).
#[derive(Clone, Debug)]
pub struct Ring {
    capacity: usize,
    series: usize,
    t: Vec<f64>,
    v: Vec<f64>,
    head: usize,
    len: usize,
}

impl Ring {
    /// A ring of `capacity` samples (at least 1) of `series` values each.
    pub fn new(capacity: usize, series: usize) -> Ring {
        let capacity = capacity.max(1);
        Ring {
            capacity,
            series,
            t: vec![0.0; capacity],
            v: vec![f64::NAN; capacity * series],
            head: 0,
            len: 0,
        }
    }

    /// Number of series.
    pub fn series(&self) -> usize {
        self.series
    }

    /// Samples held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether it holds no sample.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Forgets every sample.
    pub fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }

    /// Appends a sample at `t_s` (times must not decrease; an earlier time
    /// clears the ring first, as after a reset). Missing values are gaps.
    pub fn push(&mut self, t_s: f64, values: &[f64]) {
        if !t_s.is_finite() {
            return;
        }
        if let Some((last, _)) = self.last()
            && t_s < last
        {
            self.clear();
        }
        let slot = (self.head + self.len) % self.capacity;
        self.t[slot] = t_s;
        for k in 0..self.series {
            let x = values.get(k).copied().unwrap_or(f64::NAN);
            self.v[slot * self.series + k] = if x.is_finite() { x } else { f64::NAN };
        }
        if self.len < self.capacity {
            self.len += 1;
        } else {
            self.head = (self.head + 1) % self.capacity;
        }
    }

    fn slot(&self, i: usize) -> usize {
        (self.head + i) % self.capacity
    }

    fn value(&self, i: usize, k: usize) -> f64 {
        self.v[self.slot(i) * self.series + k]
    }

    fn time(&self, i: usize) -> f64 {
        self.t[self.slot(i)]
    }

    /// The oldest and newest times, if any.
    pub fn time_range(&self) -> Option<(f64, f64)> {
        (self.len > 0).then(|| (self.time(0), self.time(self.len - 1)))
    }

    /// The newest sample.
    pub fn last(&self) -> Option<(f64, Vec<f64>)> {
        let i = self.len.checked_sub(1)?;
        Some((
            self.time(i),
            (0..self.series).map(|k| self.value(i, k)).collect(),
        ))
    }

    /// Index of the first sample with t ≥ `t_s`.
    fn lower_bound(&self, t_s: f64) -> usize {
        let (mut lo, mut hi) = (0, self.len);
        while lo < hi {
            let mid = (lo + hi) / 2;
            if self.time(mid) < t_s {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// The sample nearest `t_s` (the hover readout).
    pub fn at(&self, t_s: f64) -> Option<(f64, Vec<f64>)> {
        if self.len == 0 || !t_s.is_finite() {
            return None;
        }
        let i = self.lower_bound(t_s).min(self.len - 1);
        let i = if i > 0 && (t_s - self.time(i - 1)).abs() < (self.time(i) - t_s).abs() {
            i - 1
        } else {
            i
        };
        Some((
            self.time(i),
            (0..self.series).map(|k| self.value(i, k)).collect(),
        ))
    }

    /// Min/max decimation of `[t0_s, t1_s]` into `width` pixel columns:
    /// `out[k][c]` is series k's (min, max) in column c, `None` where the
    /// column holds no finite sample.
    pub fn columns(&self, t0_s: f64, t1_s: f64, width: usize) -> Vec<Vec<Option<Span>>> {
        let mut out = vec![vec![None; width]; self.series];
        if width == 0 || self.len == 0 || t1_s <= t0_s || !t0_s.is_finite() || !t1_s.is_finite() {
            return out;
        }
        let scale = width as f64 / (t1_s - t0_s);
        let start = self.lower_bound(t0_s);
        for i in start..self.len {
            let t = self.time(i);
            if t > t1_s {
                break;
            }
            let c = (((t - t0_s) * scale) as usize).min(width - 1);
            for (k, col) in out.iter_mut().enumerate() {
                let x = self.value(i, k);
                if x.is_nan() {
                    continue;
                }
                col[c] = Some(match col[c] {
                    None => (x, x),
                    Some((lo, hi)) => (lo.min(x), hi.max(x)),
                });
            }
        }
        out
    }

    /// The finite min and max over every series in `[t0_s, t1_s]`, for the y
    /// axis.
    pub fn y_range(&self, t0_s: f64, t1_s: f64) -> Option<Span> {
        let mut r: Option<Span> = None;
        for i in self.lower_bound(t0_s)..self.len {
            if self.time(i) > t1_s {
                break;
            }
            for k in 0..self.series {
                let x = self.value(i, k);
                if x.is_nan() {
                    continue;
                }
                r = Some(match r {
                    None => (x, x),
                    Some((lo, hi)) => (lo.min(x), hi.max(x)),
                });
            }
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_every_spike_and_each_column_is_its_samples_min_max() {
        let mut r = Ring::new(10_000, 2);
        for i in 0..10_000 {
            let t = i as f64 * 1e-3;
            let spike = if i == 4321 { 100.0 } else { 0.0 };
            r.push(t, &[(t * 3.0).sin() + spike, -t]);
        }
        let cols = r.columns(0.0, 10.0, 200);
        assert_eq!(cols.len(), 2);
        assert_eq!(cols[0].len(), 200);
        // 4321 ms falls in column 86 (50 ms per column).
        let spike = (4.321f64 * 3.0).sin() + 100.0;
        assert_eq!(cols[0][86].map(|c| c.1), Some(spike));
        assert!(
            cols[0]
                .iter()
                .enumerate()
                .all(|(c, s)| c == 86 || s.unwrap().1 < 1.01)
        );
        // Brute force one column.
        let (lo, hi) = (0..10_000)
            .filter(|i| (i / 50) == 10)
            .map(|i| -(i as f64 * 1e-3))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
        assert_eq!(cols[1][10], Some((lo, hi)));
    }

    #[test]
    fn the_ring_overwrites_the_oldest_and_gaps_stay_gaps() {
        let mut r = Ring::new(100, 1);
        for i in 0..250 {
            let x = if i == 240 { f64::NAN } else { i as f64 };
            r.push(i as f64, &[x]);
        }
        assert_eq!(r.len(), 100);
        assert_eq!(r.time_range(), Some((150.0, 249.0)));
        assert_eq!(r.at(151.4).unwrap().0, 151.0);
        assert!(r.at(240.0).unwrap().1[0].is_nan());
        assert_eq!(r.y_range(0.0, 1e9), Some((150.0, 249.0)));
        let cols = r.columns(240.0, 241.0, 1);
        assert_eq!(cols[0][0], Some((241.0, 241.0)));
        // An earlier time (a reset) starts over.
        r.push(0.0, &[1.0]);
        assert_eq!(r.len(), 1);
        assert!(r.columns(0.0, 0.0, 10)[0].iter().all(Option::is_none));
    }
}
