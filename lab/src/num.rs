//! How numbers are written: in CSVs ([`Num`], round-trip) and in messages
//! ([`Short`], 6 significant digits).

/// Shortest round-trip decimal; exponent form for very small or large magnitudes.
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || (1e-4..1e15).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

/// [`Num`] rounded to 6 significant digits, for a value a message shows
/// (`0.019`, not `0.018999999999999906`).
pub struct Short(pub f64);

impl std::fmt::Display for Short {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() {
            return write!(f, "{}", Num(x));
        }
        let rounded = format!("{x:.5e}").parse::<f64>().unwrap_or(x);
        write!(f, "{}", Num(rounded))
    }
}
