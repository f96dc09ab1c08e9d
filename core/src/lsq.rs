//! Linear least squares by Householder QR (nalgebra), without allocation.
//!
//! Rows are pushed one at a time into a block; each full block is stacked
//! under the current triangular factor R and re-factorised with nalgebra's
//! `QR` (a "tall-skinny QR"), so any number of rows fits in fixed-size stack
//! memory. The normal equations AᵀA are never formed: their condition number
//! is the square of A's.

use nalgebra::SMatrix;

/// Largest number of unknowns.
pub const MAX_UNKNOWNS: usize = 6;
const COLS: usize = MAX_UNKNOWNS + 1;
const BLOCK: usize = 32;
const STACK: usize = COLS + BLOCK;

/// Why a least-squares problem has no unique solution.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum LsqError {
    /// More unknowns than [`MAX_UNKNOWNS`], or none.
    #[error("least squares: {n_unknowns} unknowns, expected 1 to {MAX_UNKNOWNS}")]
    BadSize {
        /// Requested number of unknowns.
        n_unknowns: usize,
    },
    /// Fewer rows than unknowns.
    #[error(
        "least squares: {n_rows} data rows for {n_unknowns} unknowns (need at least {n_unknowns})"
    )]
    TooFewRows {
        /// Rows given.
        n_rows: usize,
        /// Unknowns.
        n_unknowns: usize,
    },
    /// The regressor columns are (nearly) linearly dependent.
    #[error(
        "least squares: regressors are linearly dependent (column {column} carries no new information)"
    )]
    RankDeficient {
        /// Zero-based column index.
        column: usize,
    },
    /// A regressor or target is NaN or infinite.
    #[error("least squares: non-finite value in row {row}")]
    NotFinite {
        /// Zero-based row index.
        row: usize,
    },
}

/// An accumulating least-squares problem min ‖A c − y‖₂.
#[derive(Clone, Debug)]
pub struct QrLeastSquares {
    n_unknowns: usize,
    /// Upper-triangular factor of [A | y] so far (rows 0..COLS of `stack`).
    stack: SMatrix<f64, STACK, COLS>,
    n_block: usize,
    n_rows: usize,
    bad_row: Option<usize>,
}

/// A solved problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LsqSolution {
    /// The coefficients; entries past `n_unknowns` are 0.
    pub coefficients: [f64; MAX_UNKNOWNS],
    /// ‖A c − y‖₂, from the QR factor.
    pub residual_norm: f64,
    /// Number of rows.
    pub n_rows: usize,
}

impl QrLeastSquares {
    /// An empty problem with `n_unknowns` unknowns (1 to [`MAX_UNKNOWNS`]).
    pub fn new(n_unknowns: usize) -> Result<QrLeastSquares, LsqError> {
        if n_unknowns == 0 || n_unknowns > MAX_UNKNOWNS {
            return Err(LsqError::BadSize { n_unknowns });
        }
        Ok(QrLeastSquares {
            n_unknowns,
            stack: SMatrix::zeros(),
            n_block: 0,
            n_rows: 0,
            bad_row: None,
        })
    }

    /// Adds the row `regressors · c ≈ target`; `regressors` beyond
    /// `n_unknowns` are ignored, missing ones are 0.
    pub fn push(&mut self, regressors: &[f64], target: f64) {
        let row = COLS + self.n_block;
        let n = self.n_unknowns;
        for j in 0..COLS {
            self.stack[(row, j)] = 0.0;
        }
        for (j, v) in regressors.iter().take(n).enumerate() {
            self.stack[(row, j)] = *v;
        }
        self.stack[(row, n)] = target;
        if !(target.is_finite() && regressors.iter().take(n).all(|v| v.is_finite()))
            && self.bad_row.is_none()
        {
            self.bad_row = Some(self.n_rows);
        }
        self.n_rows += 1;
        self.n_block += 1;
        if self.n_block == BLOCK {
            self.fold();
        }
    }

    /// Re-factorises [R; block] into the new R (top rows) and clears the block.
    fn fold(&mut self) {
        if self.n_block == 0 {
            return;
        }
        let r = self.stack.qr().r();
        self.stack = SMatrix::zeros();
        self.stack.fixed_view_mut::<COLS, COLS>(0, 0).copy_from(&r);
        self.n_block = 0;
    }

    /// Number of rows pushed.
    pub fn n_rows(&self) -> usize {
        self.n_rows
    }

    /// Solves by back substitution on R.
    pub fn solve(&mut self) -> Result<LsqSolution, LsqError> {
        let n = self.n_unknowns;
        if let Some(row) = self.bad_row {
            return Err(LsqError::NotFinite { row });
        }
        if self.n_rows < n {
            return Err(LsqError::TooFewRows {
                n_rows: self.n_rows,
                n_unknowns: n,
            });
        }
        self.fold();
        let r = &self.stack;
        // Relative rank test: a diagonal entry tiny against the column norms.
        let scale = (0..n)
            .map(|j| r.fixed_view::<COLS, 1>(0, j).norm())
            .fold(0.0_f64, f64::max);
        let mut c = [0.0; MAX_UNKNOWNS];
        for i in (0..n).rev() {
            let d = r[(i, i)];
            let col_norm = r.fixed_view::<COLS, 1>(0, i).norm();
            if d.abs() <= 1e-10 * col_norm.max(1e-300) || scale == 0.0 {
                return Err(LsqError::RankDeficient { column: i });
            }
            let mut acc = r[(i, n)];
            for j in i + 1..n {
                acc -= r[(i, j)] * c[j];
            }
            c[i] = acc / d;
        }
        Ok(LsqSolution {
            coefficients: c,
            residual_norm: r[(n, n)].abs(),
            n_rows: self.n_rows,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_polynomial_over_many_blocks() {
        let mut lsq = match QrLeastSquares::new(3) {
            Ok(l) => l,
            Err(e) => panic!("{e}"),
        };
        for i in 0..100 {
            let x = i as f64 / 99.0;
            lsq.push(&[1.0, x, x * x], 0.5 - 2.0 * x + 3.0 * x * x);
        }
        let Ok(s) = lsq.solve() else { panic!("solve") };
        // Exact data, well-conditioned Vandermonde on [0, 1]: rounding only.
        for (got, want) in s.coefficients.iter().zip([0.5, -2.0, 3.0]) {
            assert!((got - want).abs() < 1e-10, "{got} vs {want}");
        }
        assert!(s.residual_norm < 1e-10);
    }

    #[test]
    fn residual_norm_is_the_least_squares_residual() {
        // Fit a constant to 0, 1, 2, 3: mean 1.5, residuals ±0.5, ±1.5 → √5.
        let Ok(mut lsq) = QrLeastSquares::new(1) else {
            panic!()
        };
        for y in [0.0, 1.0, 2.0, 3.0] {
            lsq.push(&[1.0], y);
        }
        let Ok(s) = lsq.solve() else { panic!() };
        assert!((s.coefficients[0] - 1.5).abs() < 1e-14);
        assert!((s.residual_norm - 5.0_f64.sqrt()).abs() < 1e-14);
    }

    #[test]
    fn errors() {
        assert_eq!(
            QrLeastSquares::new(7).err(),
            Some(LsqError::BadSize { n_unknowns: 7 })
        );
        let Ok(mut lsq) = QrLeastSquares::new(2) else {
            panic!()
        };
        lsq.push(&[1.0, 2.0], 1.0);
        assert_eq!(
            lsq.solve().err(),
            Some(LsqError::TooFewRows {
                n_rows: 1,
                n_unknowns: 2
            })
        );
        for _ in 0..5 {
            lsq.push(&[1.0, 2.0], 1.0);
        }
        assert_eq!(
            lsq.solve().err(),
            Some(LsqError::RankDeficient { column: 1 })
        );
        lsq.push(&[f64::NAN, 1.0], 0.0);
        assert_eq!(lsq.solve().err(), Some(LsqError::NotFinite { row: 6 }));
    }
}
