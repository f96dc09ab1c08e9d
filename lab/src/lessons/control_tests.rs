//! The control lessons (18–21, issue 16's "Teach" part): the widgets'
//! behaviour that the lessons' text relies on, and the authoring guide's
//! examples of the linearisation table and the Bode plot.

use std::path::Path;

use super::registry::exercise_fn;
use super::test_support::{value_of, view};
use super::view::{Bode, UnitMatrix, ViewItem};
use super::*;

fn bode_of(items: &[ViewItem]) -> Bode {
    items
        .iter()
        .find_map(|i| match i {
            ViewItem::Bode(b) => Some(b.clone()),
            _ => None,
        })
        .expect("a Bode plot")
}

fn tables(items: &[ViewItem]) -> Vec<UnitMatrix> {
    items
        .iter()
        .filter_map(|i| match i {
            ViewItem::UnitMatrix(m) => Some(m.clone()),
            _ => None,
        })
        .collect()
}

fn answer(function: &str, inputs: &[f64], output: &str) -> f64 {
    let f = exercise_fn(function).unwrap();
    let k = f.outputs.iter().position(|q| q.name == output).unwrap();
    (f.eval)(inputs).unwrap()[k]
}

#[test]
fn the_linearisation_table_shows_b_with_units_and_follows_the_inertia() {
    let items = view("linearisation", &[("show", "B")]);
    let b = &tables(&items)[0];
    assert_eq!((b.row_labels.len(), b.col_labels.len()), (12, 4));
    assert_eq!(b.row_labels[9], "ṗ [rad/s²]");
    assert_eq!(b.col_labels[1], "τx [N m]");
    // Row ṗ, column τx: 1/Ixx in rad/(kg m²); 1e-6 relative is the
    // Jacobian's central differences.
    let entry = b.values[9 * 4 + 1];
    assert!((entry - 1.0 / 4.856e-3).abs() < 1e-6 * entry, "{entry}");
    assert_eq!(b.units[9 * 4 + 1], "rad/(kg m²)");
    assert_eq!(b.units[5 * 4], "1/kg");
    // Exactly four non-zero entries: T → vz and each torque → one rate.
    assert_eq!(b.values.iter().filter(|v| **v != 0.0).count(), 4);
    let doubled = view("linearisation", &[("show", "B"), ("ixx", "9.712e-3")]);
    let entry2 = tables(&doubled)[0].values[9 * 4 + 1];
    assert!((entry2 - entry / 2.0).abs() < 1e-6 * entry, "{entry2}");
    // A: the ±g entries, in m/(s² rad).
    let a = &tables(&view("linearisation", &[("show", "A")]))[0];
    assert_eq!((a.row_labels.len(), a.col_labels.len()), (12, 12));
    assert!(
        (a.values[3 * 12 + 7] - 9.81).abs() < 1e-4,
        "{}",
        a.values[3 * 12 + 7]
    );
    assert!((a.values[4 * 12 + 6] + 9.81).abs() < 1e-4);
    assert_eq!(a.units[3 * 12 + 7], "m/(s² rad)");
    let both = view("linearisation", &[]);
    assert_eq!(tables(&both).len(), 2);
    assert_eq!(value_of(&both, "rank B"), 4.0);
    assert_eq!(value_of(&both, "rank [B AB"), 12.0);
    assert_eq!(value_of(&both, "dimension of the trim family"), 4.0);
}

#[test]
fn lesson_18_exercises_are_1_over_ixx_and_four_trims() {
    let f = "analysis::linear::controllability_rank";
    let b = answer(f, &[0.468, 7.5e-3, 4.856e-3, 8.801e-3], "b_roll");
    assert!((b - 133.33).abs() < 0.05, "{b}");
    assert_eq!(
        answer(f, &[0.468, 4.856e-3, 4.856e-3, 8.801e-3], "trim_dimension"),
        4.0
    );
    // Too heavy to hover on the example motors: refused, not extrapolated.
    assert!((exercise_fn(f).unwrap().eval)(&[3.0, 5e-3, 5e-3, 9e-3]).is_err());
}

#[test]
fn the_bode_margins_follow_the_gain_and_the_hold() {
    let base = view("bode", &[("kp", "0.1"), ("kd", "0.02"), ("period", "10")]);
    let b = bode_of(&base);
    assert_eq!(b.w_rad_s.len(), b.magnitude_db.len());
    let (wc, pm) = (b.crossover_rad_s.unwrap(), b.phase_margin_deg.unwrap());
    assert_eq!(value_of(&base, "crossover"), wc);
    assert_eq!(value_of(&base, "phase margin"), pm);
    assert!(b.gain_margin_db.unwrap() > 10.0, "{:?}", b.gain_margin_db);
    // More gain: a later crossover, less phase margin, less gain margin.
    let stiffer = bode_of(&view(
        "bode",
        &[("kp", "0.2"), ("kd", "0.02"), ("period", "10")],
    ));
    assert!(stiffer.crossover_rad_s.unwrap() > wc);
    assert!(stiffer.phase_margin_deg.unwrap() < pm - 3.0);
    assert!(stiffer.gain_margin_db.unwrap() < b.gain_margin_db.unwrap());
    // No hold: the PD's phase stays above −180°, no gain margin.
    let continuous = bode_of(&view("bode", &[("period", "0")]));
    assert_eq!(continuous.gain_margin_db, None);
    assert!(continuous.phase_margin_deg.unwrap() > pm);
    // ζ of the lesson's text.
    let zeta = value_of(&base, "PD damping ratio");
    assert!((zeta - 0.4538).abs() < 1e-3, "{zeta}");
    assert!(
        (answer(
            "analysis::loops::pd_damping_ratio",
            &[0.1, 0.02, 4.856e-3],
            "zeta"
        ) - zeta)
            .abs()
            < 1e-12
    );
    // The exercise's loop has no derivative filter.
    let unfiltered = bode_of(&view("bode", &[("tf", "0")]));
    let pm_ex = answer(
        "analysis::loops::AxisLoop::margins",
        &[0.1, 0.0, 0.02, 0.01, 0.0],
        "phase_margin",
    );
    assert!(
        (pm_ex - unfiltered.phase_margin_deg.unwrap()).abs() < 1e-9,
        "{pm_ex}"
    );
    assert!(
        unfiltered.phase_margin_deg.unwrap() > pm,
        "the filter costs phase"
    );
}

#[test]
fn the_autotune_steps_agree_with_tune_axis() {
    let items = view("autotune-steps", &[]);
    let kp = value_of(&items, "Kp");
    let tuned = answer("analysis::autotune::tune_axis", &[6.0, 60.0], "kp");
    assert!((kp - tuned).abs() < 1e-12, "{kp} vs {tuned}");
    // Step 1: near the bare double integrator; step 2: a lead of ~60°.
    let p_db = value_of(&items, "|P(jωc)|");
    let bare = value_of(&items, "|1/(Ixx ωc²)|");
    assert!((p_db - bare).abs() < 0.5, "{p_db} vs {bare}");
    let lead = value_of(&items, "required arg C");
    assert!((55.0..70.0).contains(&lead), "{lead}");
    let b = bode_of(&items);
    assert!((b.crossover_rad_s.unwrap() - 6.0).abs() < 0.05);
    assert!((b.phase_margin_deg.unwrap() - 60.0).abs() < 0.5);
}

#[test]
fn the_cascade_caps_the_roll_rate_and_its_outer_gain_is_near_the_crossover() {
    let items = view("cascade-step", &[("step", "30")]);
    let rates = items
        .iter()
        .find_map(|i| match i {
            ViewItem::Plot { label, series, .. } if label.starts_with("roll rate") => {
                Some(series.clone())
            }
            _ => None,
        })
        .unwrap();
    let peak = |k: usize| rates[k].y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // 4 rad/s = 229°/s is the cascade's largest rate request.
    assert!(peak(1) < 229.2, "cascade peak {}", peak(1));
    // The single loop's tuned prefilter slows its reference on purpose: the
    // cascade rises faster and turns faster.
    assert!(
        peak(0) < peak(1),
        "single {} vs cascade {}",
        peak(0),
        peak(1)
    );
    assert!(value_of(&items, "cascade: rise time") < value_of(&items, "single loop: rise time"));
    let k = answer("analysis::autotune::tune_axes", &[6.0], "angle_kp");
    assert!((4.0..7.0).contains(&k), "{k}");
    assert!(
        answer(
            "analysis::autotune::tune_axes",
            &[6.0],
            "outer_phase_margin"
        ) > 65.0
    );
}

#[test]
fn the_sonar_fed_altitude_loop_tracks_and_its_estimate_is_what_the_pid_sees() {
    let items = view("altitude-sonar", &[]);
    let plot = items
        .iter()
        .find_map(|i| match i {
            ViewItem::Plot { series, .. } => Some(series.clone()),
            _ => None,
        })
        .unwrap();
    let last = |k: usize| *plot[k].y.last().unwrap();
    // Both runs reach the 1.5 m reference within 2 cm after 5.5 s.
    assert!((last(0) - 1.5).abs() < 0.02, "sonar-fed {}", last(0));
    assert!((last(2) - 1.5).abs() < 0.02, "exact {}", last(2));
    // The estimate is not the truth.
    let gap = plot[0]
        .y
        .iter()
        .zip(&plot[1].y)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(gap > 1e-3, "{gap}");
    let range = answer(
        "sim::sensors::sonar::Sonar::sample",
        &[1.0, 20.0, 0.0],
        "range",
    );
    assert!((range - 1.065).abs() < 1e-9, "{range}");
}

#[test]
fn motor_lag_costs_about_atan_wc_tau_of_phase_and_shrinks_the_gain_margin() {
    let f = "sim::closed_loop::ClosedLoop::set_motor_lag";
    let lost = answer(f, &[0.03, 10.0], "phase_margin_lost");
    let expected = (6.0f64 * 0.03).atan().to_degrees();
    // The crossover moves a little with the lag: within 1° of atan(ωc τ).
    assert!((lost - expected).abs() < 1.0, "{lost} vs {expected}");
    // The margins shrink (GM 31 → 20 dB at 30 ms), but the 10° step's
    // overshoot, mostly the integral's, hardly moves (22.0 % → 21.8 %):
    // what lesson 21 says.
    let with = answer(f, &[0.03, 10.0], "overshoot");
    let without = answer(f, &[0.0, 10.0], "overshoot");
    assert!((with - without).abs() < 2.0, "{with} vs {without}");
    let pm50 = answer(f, &[0.05, 10.0], "phase_margin");
    assert!((pm50 - 43.3).abs() < 0.5, "{pm50}");
    // The tuner can allow for 30 ms at 6 rad/s (more derivative), not 80 ms.
    let items = view("motor-lag", &[("lag", "30")]);
    assert!(value_of(&items, "re-tuned: Kd") > value_of(&items, "lag-blind tuned Kd"));
    assert!(
        value_of(&items, "motors lagging: gain margin")
            < value_of(&items, "instant motors: gain margin") - 5.0
    );
    let slow = view("motor-lag", &[("lag", "80")]);
    assert!(
        slow.iter()
            .any(|i| matches!(i, ViewItem::Text(t) if t.contains("fails")))
    );
}

#[test]
fn readme_widget_examples_pass() {
    let lessons = Path::new(env!("CARGO_MANIFEST_DIR")).join("../lessons");
    let readme = std::fs::read_to_string(lessons.join("README.md")).unwrap();
    let mut examples = Vec::new();
    for (at, _) in readme.match_indices("<!-- example-lesson:") {
        let rest = &readme[at + "<!-- example-lesson:".len()..];
        let Some((name, body)) = rest.split_once(":start -->") else {
            continue;
        };
        // Only `<!-- example-lesson:NAME:start -->` (not the lesson example's
        // unnamed markers, nor an `:end` marker).
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_lowercase() || c == '-') {
            continue;
        }
        let end = format!("<!-- example-lesson:{name}:end -->");
        let (block, _) = body.split_once(&end).unwrap();
        let text = block
            .trim()
            .strip_prefix("`````markdown\n")
            .and_then(|s| s.strip_suffix("`````"))
            .unwrap();
        examples.push((name.to_owned(), text.to_owned()));
    }
    let names: Vec<&str> = examples.iter().map(|(n, _)| n.as_str()).collect();
    for kind in ["linearisation", "bode"] {
        assert!(
            names.contains(&kind),
            "no README example of `{kind}`: {names:?}"
        );
        let (_, text) = examples.iter().find(|(n, _)| n == kind).unwrap();
        assert!(text.contains(&format!("```widget {kind}\n")), "{kind}");
        assert!(text.contains("```exercise"), "{kind}");
    }
    for (name, text) in &examples {
        let dir =
            std::env::temp_dir().join(format!("quadlab-readme-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for entry in std::fs::read_dir(&lessons).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "md") {
                std::fs::copy(&path, dir.join(path.file_name().unwrap())).unwrap();
            }
        }
        std::fs::write(dir.join(format!("96-{name}.md")), text).unwrap();
        let diagnostics = check_dir(&dir).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let shown: Vec<String> = diagnostics.iter().map(ToString::to_string).collect();
        assert!(shown.is_empty(), "{name}: {}", shown.join("\n"));
    }
}
