//! What the Simulator page shows, independent of the DOM: the live plots
//! (series, units, how each value comes from a session sample), the labels
//! of models and choices, the keyboard map, the permalink in the hash, and
//! number formatting with units. Pure and tested natively; `app::sim` wires
//! it to the page.

use quadlab_lab::session::Sample;

/// One series of a plot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Series {
    /// Legend and readout name (e.g. "φ").
    pub name: &'static str,
    /// CSS colour of the line (colour-blind-safe palette, Okabe–Ito).
    pub colour: &'static str,
    /// Dashed (references) or solid.
    pub dashed: bool,
}

/// Which live plot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotKind {
    /// Roll, pitch, yaw with the roll and pitch references and the roll estimate [°].
    Angles,
    /// Body rates p, q, r [°/s].
    Rates,
    /// Motor commands 0–100 [%].
    Commands,
    /// Rotor speeds ω₁…ω₄ [rad/s].
    RotorSpeeds,
    /// Altitude and its reference [m].
    Altitude,
    /// The attitude residual between the two models, max |Δφ|, |Δθ|, |Δψ| [°].
    Residual,
}

/// The Okabe–Ito palette.
const ORANGE: &str = "#e69f00";
const SKY: &str = "#56b4e9";
const GREEN: &str = "#009e73";
const YELLOW: &str = "#f0e442";
const BLUE: &str = "#0072b2";
const VERMILION: &str = "#d55e00";
const PURPLE: &str = "#cc79a7";

const fn s(name: &'static str, colour: &'static str, dashed: bool) -> Series {
    Series {
        name,
        colour,
        dashed,
    }
}

const ANGLES: [Series; 6] = [
    s("φ", ORANGE, false),
    s("θ", SKY, false),
    s("ψ", GREEN, false),
    s("φ ref", ORANGE, true),
    s("θ ref", SKY, true),
    s("φ est", PURPLE, false),
];
const RATES: [Series; 3] = [
    s("p", ORANGE, false),
    s("q", SKY, false),
    s("r", GREEN, false),
];
const MOTORS: [Series; 4] = [
    s("1", ORANGE, false),
    s("2", SKY, false),
    s("3", GREEN, false),
    s("4", YELLOW, false),
];
const ALTITUDE: [Series; 2] = [s("z", BLUE, false), s("z ref", BLUE, true)];
const RESIDUAL: [Series; 1] = [s("max |Δ angle|", VERMILION, false)];

impl PlotKind {
    /// Every plot, in page order.
    pub const ALL: [PlotKind; 6] = [
        PlotKind::Angles,
        PlotKind::Rates,
        PlotKind::Commands,
        PlotKind::RotorSpeeds,
        PlotKind::Altitude,
        PlotKind::Residual,
    ];

    /// Short id used in element ids (`sim-plot-angles`).
    pub fn id(self) -> &'static str {
        match self {
            Self::Angles => "angles",
            Self::Rates => "rates",
            Self::Commands => "commands",
            Self::RotorSpeeds => "rotors",
            Self::Altitude => "altitude",
            Self::Residual => "residual",
        }
    }

    /// The plot's title.
    pub fn title(self) -> &'static str {
        match self {
            Self::Angles => "Attitude vs reference",
            Self::Rates => "Body rates",
            Self::Commands => "Motor commands",
            Self::RotorSpeeds => "Rotor speeds",
            Self::Altitude => "Altitude",
            Self::Residual => "Model residual (primary vs compared)",
        }
    }

    /// The unit of every series of the plot.
    pub fn unit(self) -> &'static str {
        match self {
            Self::Angles | Self::Residual => "°",
            Self::Rates => "°/s",
            Self::Commands => "%",
            Self::RotorSpeeds => "rad/s",
            Self::Altitude => "m",
        }
    }

    /// The series, in value order.
    pub fn series(self) -> &'static [Series] {
        match self {
            Self::Angles => &ANGLES,
            Self::Rates => &RATES,
            Self::Commands | Self::RotorSpeeds => &MOTORS,
            Self::Altitude => &ALTITUDE,
            Self::Residual => &RESIDUAL,
        }
    }

    /// A fixed value range, if the plot has one (commands: 0–100 %).
    pub fn fixed_range(self) -> Option<(f64, f64)> {
        match self {
            Self::Commands => Some((0.0, 100.0)),
            _ => None,
        }
    }

    /// The smallest value range the axis shows (so that a flat line is not
    /// blown up into noise), in the plot's unit.
    pub fn min_span(self) -> f64 {
        match self {
            Self::Angles => 2.0,
            Self::Rates => 5.0,
            Self::Commands => 10.0,
            Self::RotorSpeeds => 20.0,
            Self::Altitude => 0.1,
            Self::Residual => 1e-6,
        }
    }

    /// Decimals of the hover readout.
    pub fn decimals(self) -> usize {
        match self {
            Self::Angles | Self::Rates | Self::Commands => 2,
            Self::RotorSpeeds => 1,
            Self::Altitude => 3,
            Self::Residual => 6,
        }
    }

    /// The plot's values at `sample`, in [`PlotKind::series`] order and the
    /// plot's unit; `None` when the plot does not apply (no compared model).
    pub fn values(self, sample: &Sample) -> Option<Vec<f64>> {
        let deg = f64::to_degrees;
        let st = &sample.state;
        Some(match self {
            Self::Angles => vec![
                deg(st.euler.x),
                deg(st.euler.y),
                deg(st.euler.z),
                deg(sample.euler_ref_rad[0]),
                deg(sample.euler_ref_rad[1]),
                deg(sample.euler_est_rad[0]),
            ],
            Self::Rates => vec![
                deg(st.body_rates.x),
                deg(st.body_rates.y),
                deg(st.body_rates.z),
            ],
            Self::Commands => sample.commands_pct.to_vec(),
            Self::RotorSpeeds => st.rotor_speeds.to_vec(),
            Self::Altitude => vec![st.position.z, sample.z_ref_m],
            Self::Residual => vec![deg(sample.residual_rad?)],
        })
    }
}

/// The label a selector shows for a model name (`quadlab_core::sim::ModelKind::name`).
pub fn model_label(name: &str) -> String {
    match name {
        "newton-euler" => "Newton–Euler".to_owned(),
        "newton-euler-printed" => "Newton–Euler as printed in the paper".to_owned(),
        "lagrange" => "Lagrange (corrected)".to_owned(),
        "lagrange-printed" => "Lagrange as printed in the paper".to_owned(),
        "none" => "none".to_owned(),
        other => other.to_owned(),
    }
}

/// A number with its unit, e.g. `fmt_unit(1.23456, 2, "m")` = "1.23 m";
/// "–" for a value that is not finite.
pub fn fmt_unit(value: f64, decimals: usize, unit: &str) -> String {
    if !value.is_finite() {
        return "–".to_owned();
    }
    let v = if value == 0.0 { 0.0 } else { value }; // no "-0.00"
    let text = format!("{v:.decimals$}");
    let text = if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        text.trim_start_matches('-').to_owned()
    } else {
        text
    };
    match unit {
        "" => text,
        "°" | "%" => format!("{text}{unit}"),
        _ => format!("{text} {unit}"),
    }
}

/// What a key does on the Simulator page.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KeyAction {
    /// Pause or resume.
    TogglePause,
    /// Restart the run.
    Reset,
    /// Change the roll and pitch references by these amounts [rad].
    Nudge {
        /// Roll change [rad].
        droll_rad: f64,
        /// Pitch change [rad].
        dpitch_rad: f64,
    },
    /// Show the key list.
    ShowKeys,
}

/// One arrow-key nudge of the reference [rad] (1°).
pub const NUDGE_RAD: f64 = std::f64::consts::PI / 180.0;

/// The action of `key` (a `KeyboardEvent.key`), if any. Right rolls right
/// (positive φ), Up pitches the nose down (negative θ, like a stick).
pub fn key_action(key: &str) -> Option<KeyAction> {
    let nudge = |droll_rad, dpitch_rad| KeyAction::Nudge {
        droll_rad,
        dpitch_rad,
    };
    Some(match key {
        " " | "Spacebar" => KeyAction::TogglePause,
        "r" | "R" => KeyAction::Reset,
        "?" => KeyAction::ShowKeys,
        "ArrowRight" => nudge(NUDGE_RAD, 0.0),
        "ArrowLeft" => nudge(-NUDGE_RAD, 0.0),
        "ArrowUp" => nudge(0.0, -NUDGE_RAD),
        "ArrowDown" => nudge(0.0, NUDGE_RAD),
        _ => return None,
    })
}

/// The permalink query of a `#/sim?…` hash (`None` without a `?` or on
/// another page).
pub fn hash_query(hash: &str) -> Option<&str> {
    let path = hash.trim_start_matches('#').trim_start_matches('/');
    let rest = path.strip_prefix("sim")?;
    let query = rest.strip_prefix('?')?;
    (!query.is_empty()).then_some(query)
}

/// The hash that holds `query`: `#/sim?QUERY`.
pub fn sim_hash(query: &str) -> String {
    format!("#/sim?{query}")
}

/// A file name from a scenario name: letters, digits, `-` and `_` only.
pub fn file_stem(name: &str) -> String {
    let stem: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .take(60)
        .collect();
    if stem.is_empty() {
        "quadlab".to_owned()
    } else {
        stem
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadlab_lab::session::Session;
    use quadlab_lab::setup::Setup;

    #[test]
    fn every_plot_has_one_value_per_series() {
        let mut setup = Setup::default();
        setup.set("compare", "lagrange").expect("a model name");
        let mut session = Session::start(&setup).expect("the default set-up runs");
        for _ in 0..700 {
            session.step();
        }
        let sample = session.sample();
        for plot in PlotKind::ALL {
            let v = plot.values(&sample).expect("compare is on");
            assert_eq!(v.len(), plot.series().len(), "{plot:?}");
            assert!(v.iter().all(|x| x.is_finite()), "{plot:?}: {v:?}");
        }
        // After the 10° roll step at 0.5 s the roll reference is 10° (in degrees).
        let angles = PlotKind::Angles.values(&sample).expect("angles");
        assert!((angles[3] - 10.0).abs() < 1e-9, "{angles:?}");
        assert!(angles[0] > 1.0, "the vehicle rolls: {angles:?}");
    }

    #[test]
    fn residual_needs_a_compared_model() {
        let session = Session::start(&Setup::default()).expect("runs");
        assert_eq!(PlotKind::Residual.values(&session.sample()), None);
    }

    #[test]
    fn numbers_have_units() {
        assert_eq!(fmt_unit(1.23456, 2, "m"), "1.23 m");
        assert_eq!(fmt_unit(-0.0001, 2, "°"), "0.00°");
        assert_eq!(fmt_unit(12.5, 1, "%"), "12.5%");
        assert_eq!(fmt_unit(f64::NAN, 2, "m"), "–");
        assert_eq!(fmt_unit(-3.0, 0, "rad/s"), "-3 rad/s");
    }

    #[test]
    fn keys() {
        assert_eq!(key_action(" "), Some(KeyAction::TogglePause));
        assert_eq!(key_action("R"), Some(KeyAction::Reset));
        assert_eq!(key_action("?"), Some(KeyAction::ShowKeys));
        assert_eq!(
            key_action("ArrowRight"),
            Some(KeyAction::Nudge {
                droll_rad: NUDGE_RAD,
                dpitch_rad: 0.0
            })
        );
        assert_eq!(key_action("x"), None);
    }

    #[test]
    fn hash_queries() {
        assert_eq!(
            hash_query("#/sim?v=1&model=lagrange"),
            Some("v=1&model=lagrange")
        );
        assert_eq!(hash_query("#/sim"), None);
        assert_eq!(hash_query("#/sim?"), None);
        assert_eq!(hash_query("#/lessons?v=1"), None);
        assert_eq!(hash_query("#/simulator?v=1"), None);
        assert_eq!(sim_hash("v=1"), "#/sim?v=1");
    }

    #[test]
    fn labels_and_file_names() {
        assert_eq!(
            model_label("lagrange-printed"),
            "Lagrange as printed in the paper"
        );
        assert_eq!(file_stem("fig8-roll-step"), "fig8-roll-step");
        assert_eq!(file_stem("../<x>"), "----x-");
        assert_eq!(file_stem(""), "quadlab");
    }
}
