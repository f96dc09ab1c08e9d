//! Pure helpers of the live lesson widgets: number formatting with units and
//! the mapping between a parameter's range and its slider. Tested natively.

/// `x` with about four significant digits, in plain or scientific notation.
pub fn format_number(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".to_owned();
    }
    let magnitude = x.abs();
    if !(1e-3..1e5).contains(&magnitude) {
        return format!("{x:.3e}");
    }
    let decimals = (3 - magnitude.log10().floor() as i32).clamp(0, 6) as usize;
    let text = format!("{x:.decimals$}");
    let text = if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        text
    };
    if text == "-0" { "0".to_owned() } else { text }
}

/// A value with its unit; a pure number (`1`) says so.
pub fn with_unit(x: f64, unit: &str) -> String {
    match unit {
        "1" | "" => format!("{} (dimensionless)", format_number(x)),
        "deg" => format!("{}°", format_number(x)),
        unit => format!("{} {unit}", format_number(x)),
    }
}

/// How many slider steps a range gets: one per unit for whole-number spans
/// of 50 to 2000 (degrees, rad/s), else 1000.
pub fn slider_steps(min: f64, max: f64) -> u32 {
    let span = max - min;
    if span.fract() == 0.0 && (50.0..=2000.0).contains(&span) {
        span as u32
    } else {
        1000
    }
}

/// The value at slider position `pos` of `steps`.
pub fn value_at(min: f64, max: f64, pos: u32) -> f64 {
    let steps = slider_steps(min, max);
    min + (max - min) * f64::from(pos.min(steps)) / f64::from(steps)
}

/// The slider position nearest to `value` (clamped to the range).
pub fn position_of(min: f64, max: f64, value: f64) -> u32 {
    let steps = slider_steps(min, max);
    if max <= min || !value.is_finite() {
        return 0;
    }
    let t = ((value - min) / (max - min)).clamp(0.0, 1.0);
    (t * f64::from(steps)).round() as u32
}

/// Parses a number as a student or a widget field may type it: spaces
/// trimmed, `−` (U+2212) as minus, a single `,` as the decimal point.
pub fn parse_number(text: &str) -> Option<f64> {
    let t = text.trim().replace('−', "-");
    let t = if t.matches(',').count() == 1 && !t.contains('.') {
        t.replace(',', ".")
    } else {
        t
    };
    t.parse::<f64>().ok().filter(|x| x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_numbers() {
        assert_eq!(format_number(0.0), "0");
        assert_eq!(format_number(1.0), "1");
        assert_eq!(format_number(0.866_025_4), "0.866");
        assert_eq!(format_number(620.618), "620.6");
        assert_eq!(format_number(-12.5), "-12.5");
        assert_eq!(format_number(2.98e-6), "2.980e-6");
        assert_eq!(format_number(-0.00001), "-1.000e-5");
        assert_eq!(with_unit(3.0, "N"), "3 N");
        assert_eq!(with_unit(30.0, "deg"), "30°");
        assert_eq!(with_unit(0.5, "1"), "0.5 (dimensionless)");
    }

    #[test]
    fn sliders_map_ranges() {
        assert_eq!(slider_steps(-180.0, 180.0), 360);
        assert_eq!(slider_steps(0.0, 5.0), 1000);
        assert_eq!(value_at(-180.0, 180.0, 190), 10.0);
        assert_eq!(position_of(-180.0, 180.0, 10.0), 190);
        assert_eq!(position_of(0.0, 5.0, 99.0), 1000);
        assert_eq!(position_of(0.0, 5.0, f64::NAN), 0);
        let p = position_of(1e-7, 1e-3, 2.98e-6);
        assert!((value_at(1e-7, 1e-3, p) - 2.98e-6).abs() < 1e-6);
    }

    #[test]
    fn parses_typed_numbers() {
        assert_eq!(parse_number(" 0.25 "), Some(0.25));
        assert_eq!(parse_number("−1.5"), Some(-1.5));
        assert_eq!(parse_number("0,5"), Some(0.5));
        assert_eq!(parse_number("1e3"), Some(1000.0));
        assert_eq!(parse_number("abc"), None);
        assert_eq!(parse_number("NaN"), None);
        assert_eq!(parse_number(""), None);
    }
}
