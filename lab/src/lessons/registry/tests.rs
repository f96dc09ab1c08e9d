//! Unit tests of the registries.

use super::*;
use crate::lessons::view::{DiagramAxes, ParamValue, ViewItem, WidgetView};

#[test]
fn every_exercise_function_is_a_listed_core_function() {
    for f in EXERCISE_FUNCTIONS {
        assert!(CORE_FUNCTIONS.contains(&f.name), "{}", f.name);
    }
    let mut names: Vec<&str> = EXERCISE_FUNCTIONS.iter().map(|f| f.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(
        names.len(),
        EXERCISE_FUNCTIONS.len(),
        "duplicate exercise names"
    );
}

#[test]
fn core_function_paths_are_written_without_spaces() {
    assert!(CORE_FUNCTIONS.contains(&"kinematics::rotation::world_from_body_eq1"));
    assert!(CORE_FUNCTIONS.iter().all(|p| !p.contains(' ')));
}

#[test]
fn printed_eq1_at_zero_angles_is_a_reflection() {
    let f = exercise_fn("kinematics::rotation::world_from_body_eq1_printed").unwrap();
    let out = (f.eval)(&[0.0, 0.0, 0.0]).unwrap();
    // Exact: every entry is a product of sin 0 = 0 and cos 0 = 1.
    assert_eq!(out[4], -1.0, "r22");
    assert_eq!(out[9], -1.0, "det");
    // diag(1, −1, 1) is orthogonal but improper; away from zero it is not
    // orthogonal at all.
    assert_eq!(out[10], 0.0, "RᵀR − I at zero angles");
    let tilted = (f.eval)(&[30.0, 20.0, 10.0]).unwrap();
    assert!(tilted[10] > 0.1, "{}", tilted[10]);
}

#[test]
fn hover_speed_of_the_default_vehicle() {
    let f = exercise_fn("model::params::VehicleParams::hover_rotor_speed_rad_s").unwrap();
    let out = (f.eval)(&[0.468, 9.81, 2.98e-6]).unwrap();
    // √(0.468 · 9.81 / (4 · 2.98e-6)) = 620.62…; 0.01 rad/s is rounding.
    assert!((out[0] - 620.6).abs() < 0.05, "{}", out[0]);
    assert!((f.eval)(&[-1.0, 9.81, 2.98e-6]).is_err());
}

/// Every number a view holds.
fn numbers(view: &WidgetView) -> Vec<f64> {
    let mut out = Vec::new();
    for item in &view.items {
        match item {
            ViewItem::Value { value, .. } => out.push(*value),
            ViewItem::Matrix {
                rows,
                cols,
                values,
                flagged,
                ..
            } => {
                assert_eq!(values.len(), rows * cols);
                assert!(flagged.is_empty() || flagged.len() == values.len());
                out.extend(values);
            }
            ViewItem::Plot { x, series, .. } => {
                assert!(!x.is_empty(), "an empty plot");
                for s in series {
                    assert_eq!(s.y.len(), x.len(), "series {}", s.label);
                    out.extend(&s.y);
                }
                out.extend(x);
            }
            ViewItem::Diagram {
                arrows, markers, ..
            } => {
                for a in arrows {
                    out.extend(a.from.iter().chain(&a.to));
                }
                for m in markers {
                    out.extend(&m.at);
                }
            }
            ViewItem::Scene3d {
                euler_rad, frames, ..
            } => {
                out.extend(euler_rad);
                for f in frames {
                    out.extend(f.rotation.iter().chain(&f.origin_m));
                }
            }
            ViewItem::Check { .. } | ViewItem::Text(_) => {}
            ViewItem::UnitMatrix(m) => {
                assert_eq!(m.values.len(), m.row_labels.len() * m.col_labels.len());
                assert_eq!(m.units.len(), m.values.len());
                out.extend(&m.values);
            }
            ViewItem::Bode(b) => {
                assert!(!b.w_rad_s.is_empty(), "an empty Bode plot");
                assert_eq!(b.magnitude_db.len(), b.w_rad_s.len());
                assert_eq!(b.phase_deg.len(), b.w_rad_s.len());
                out.extend(b.w_rad_s.iter().chain(&b.magnitude_db).chain(&b.phase_deg));
                out.extend(
                    [
                        b.crossover_rad_s,
                        b.phase_margin_deg,
                        b.phase_crossover_rad_s,
                        b.gain_margin_db,
                    ]
                    .into_iter()
                    .flatten(),
                );
            }
        }
    }
    out
}

#[test]
fn every_widget_computes_a_finite_view_from_its_defaults() {
    for w in WIDGETS {
        let view = w
            .compute_defaults()
            .unwrap_or_else(|e| panic!("{}: {e}", w.name));
        assert!(!view.items.is_empty(), "{}: empty view", w.name);
        let n = numbers(&view);
        assert!(!n.is_empty(), "{}: no numbers", w.name);
        assert!(
            n.iter().all(|v| v.is_finite()),
            "{}: non-finite number",
            w.name
        );
        assert!(
            view.items
                .iter()
                .all(|i| !matches!(i, ViewItem::Text(t) if t.contains("stopped"))),
            "{}: the default run stopped early",
            w.name
        );
    }
}

/// Issue 16: the motor-layout diagrams said "x forward, y left" only in
/// their caption. Every diagram of motors (markers with a spin) draws the
/// body axes.
#[test]
fn every_motor_layout_diagram_draws_the_body_axes() {
    let mut layouts = 0;
    for w in WIDGETS {
        let view = w
            .compute_defaults()
            .unwrap_or_else(|e| panic!("{}: {e}", w.name));
        for item in &view.items {
            if let ViewItem::Diagram { markers, axes, .. } = item
                && markers.iter().any(|m| m.ccw.is_some())
            {
                layouts += 1;
                assert_eq!(*axes, DiagramAxes::BodyFromAbove, "{}", w.name);
            }
        }
    }
    // rotor-torques and mixer today.
    assert!(layouts >= 2, "only {layouts} layout diagrams");
}

#[test]
fn defaults_are_in_range_and_choices_default_to_the_first() {
    for w in WIDGETS {
        for p in w.params {
            match (&p.kind, &p.default) {
                (ParamKind::Number { min, max, .. }, ParamValue::Number(v)) => {
                    assert!((min..=max).contains(&v), "{}.{}", w.name, p.name);
                }
                (ParamKind::Choice(c), ParamValue::Choice(v)) => {
                    assert_eq!(c.first(), Some(v), "{}.{}", w.name, p.name);
                }
                _ => panic!("{}.{}: default of the wrong kind", w.name, p.name),
            }
        }
    }
}

#[test]
fn moving_any_number_or_choice_changes_the_view() {
    for w in WIDGETS {
        let base = w.compute_defaults().unwrap();
        for p in w.params {
            let moved = match (&p.kind, &p.default) {
                (ParamKind::Number { min, max, .. }, ParamValue::Number(v)) => {
                    let span = max - min;
                    let down = v - 0.02 * span;
                    let up = v + 0.02 * span;
                    // Down if that stays in range and is physical; else up
                    // (a near-flat body's Ixx cannot go down: the
                    // principal moments must satisfy the triangle
                    // inequality, which the widget reports as an error).
                    let down_ok = down >= *min && {
                        let inputs = w.inputs(&[(p.name, &format!("{down}"))]).unwrap();
                        match (w.compute)(&inputs) {
                            Ok(_) => true,
                            Err(e) => {
                                let e = e.to_string();
                                assert!(
                                    !e.contains('\n') && e.contains("triangle inequality"),
                                    "{}.{} = {down}: {e}",
                                    w.name,
                                    p.name
                                );
                                false
                            }
                        }
                    };
                    vec![format!("{}", if down_ok { down } else { up })]
                }
                (ParamKind::Choice(c), _) => c.iter().skip(1).map(|s| s.to_string()).collect(),
                _ => unreachable!(),
            };
            for text in moved {
                let inputs = w.inputs(&[(p.name, &text)]).unwrap();
                let view = (w.compute)(&inputs)
                    .unwrap_or_else(|e| panic!("{}.{} = {text}: {e}", w.name, p.name));
                assert!(
                    numbers(&view).iter().all(|v| v.is_finite()),
                    "{}.{} = {text}: non-finite",
                    w.name,
                    p.name
                );
                assert_ne!(view, base, "{}.{} = {text} changed nothing", w.name, p.name);
            }
        }
    }
}

#[test]
fn inputs_parse_fill_defaults_and_reject_bad_values() {
    let w = widget("rotation-matrix").unwrap();
    let i = w.inputs(&[("theta", "20"), ("show", "\"both\"")]).unwrap();
    assert_eq!(i.number("theta"), Ok(20.0));
    assert_eq!(i.number("phi"), Ok(0.0));
    assert_eq!(i.choice("show"), Ok("both"));
    assert_eq!(i.values.len(), w.params.len());
    // The checker shows the error's text: compare that.
    let inputs = |given: &[(&str, &str)]| w.inputs(given).map_err(|(idx, e)| (idx, e.to_string()));
    assert_eq!(
        inputs(&[("phi", "1"), ("theta", "120")]),
        Err((1, "`theta` must be a number in -90..=90 [deg]".to_string()))
    );
    assert_eq!(
        inputs(&[("theta", "NaN")]),
        Err((0, "`theta` must be a number in -90..=90 [deg]".to_string()))
    );
    assert_eq!(
        inputs(&[("show", "sideways")]),
        Err((
            0,
            "`show` must be one of: corrected, printed, both".to_string()
        ))
    );
    assert_eq!(
        inputs(&[("gamma", "3")]),
        Err((
            0,
            "unknown parameter `gamma` of widget `rotation-matrix` (known: phi, theta, psi, show)"
                .to_string()
        ))
    );
}

#[test]
fn rotation_widget_flags_the_printed_entries_and_fails_its_checks() {
    let w = widget("rotation-matrix").unwrap();
    let inputs = w.inputs(&[
        ("phi", "30"),
        ("theta", "20"),
        ("psi", "10"),
        ("show", "printed"),
    ]);
    let view = (w.compute)(&inputs.unwrap()).unwrap();
    let checks: Vec<bool> = view
        .items
        .iter()
        .filter_map(|i| match i {
            ViewItem::Check { ok, .. } => Some(*ok),
            _ => None,
        })
        .collect();
    assert_eq!(
        checks,
        [false, false],
        "printed eq. (1) is neither orthogonal nor det 1 here"
    );
}

#[test]
fn torque_widget_agrees_with_eq9_only_for_its_layout() {
    let w = widget("rotor-torques").unwrap();
    let ok_for = |layout: &str| {
        let view = (w.compute)(&w.inputs(&[("layout", layout)]).unwrap()).unwrap();
        view.items.iter().find_map(|i| match i {
            ViewItem::Check { ok, .. } => Some(*ok),
            _ => None,
        })
    };
    assert_eq!(ok_for("paper-eq9"), Some(true));
    assert_eq!(ok_for("plus"), Some(false));
}

#[test]
fn exercise_answers_match_hand_calculations() {
    let eval = |name: &str, x: &[f64]| (exercise_fn(name).unwrap().eval)(x).unwrap();
    // Plus layout, motor 1 at (+L, 0) faster: τy = −L k (ω1² − ω3²).
    let tau = eval(
        "model::newton_euler::torque_in_body",
        &[2.0, 650.0, 600.0, 600.0, 600.0],
    );
    let expected = -0.225 * 2.98e-6 * (650.0_f64.powi(2) - 600.0_f64.powi(2));
    assert!(
        (tau[1] - expected).abs() < 1e-12 && tau[0].abs() < 1e-12,
        "{tau:?}"
    );
    // Complementary filter: α = 0.98 at 10 ms is τ = 0.49 s.
    let tau = eval(
        "flight::estimator::complementary::time_constant_from_alpha",
        &[0.98, 0.01],
    );
    assert!((tau[0] - 0.49).abs() < 1e-12);
    // Link lost at 2 s, timeout 1 s: last heartbeat at 1.99 s, cut at the
    // first 10 ms tick more than 1 s later: 3.00 s exactly (issue 16, item
    // 4: it said 2.99 s, as 2.99 − 1.99 rounds to just above 1 s).
    let cut = eval(
        "flight::supervisor::link_loss_cut_time_s",
        &[2.0, 1.0, 0.01],
    );
    assert!((cut[0] - 3.0).abs() < 1e-9, "{cut:?}");
    // Hover thrust m g / 4 = 1.148 N needs about half command on the example curve.
    let u = eval(
        "model::actuator::ThrustCurve::command_for_thrust",
        &[1.1478],
    );
    assert!((45.0..60.0).contains(&u[0]), "{u:?}");
    // The printed M is not symmetric; the derived one is.
    let m = eval(
        "model::lagrange::mass_matrix",
        &[4.856e-3, 4.856e-3, 8.801e-3, 20.0, 30.0, 40.0],
    );
    assert!(m[10] < 1e-15 && m[11] > 0.0, "{m:?}");
    let mp = eval(
        "model::lagrange::mass_matrix_eq22_printed",
        &[0.117, 0.225, 20.0, 30.0, 40.0],
    );
    assert!(mp[10] > 1e-3, "{mp:?}");
    // Explicit Euler at 10 ms is much worse than RK4 at 10 ms.
    let e1 = eval("sim::Simulator::step", &[1.0, 0.01, 2.0, 3.0]);
    let e4 = eval("sim::Simulator::step", &[4.0, 0.01, 2.0, 3.0]);
    assert!(e1[3] > 100.0 * e4[3], "{e1:?} {e4:?}");
    assert!(
        exercise_fn("sim::Simulator::step").map(|f| (f.eval)(&[2.0, 0.01, 2.0, 3.0]).is_err())
            == Some(true)
    );
}

/// Issue 14, item 3: a link-loss time of 1e308 s made this exercise loop for
/// minutes; its inputs now have a range that bounds the work.
#[test]
fn issue_14_3_supervisor_exercise_refuses_unbounded_times() {
    let Some(f) = exercise_fn("flight::supervisor::link_loss_cut_time_s") else {
        panic!("the supervisor exercise is missing");
    };
    for (loss, timeout) in [
        (1e308, 0.5),
        (1e7, 0.5),
        (3601.0, 0.5),
        (1.0, 61.0),
        (-1.0, 0.5),
    ] {
        let got = (f.eval)(&[loss, timeout, 0.01]);
        assert!(
            matches!(&got, Err(e) if e.to_string().contains("0..=3600 s")),
            "link_loss {loss}, timeout {timeout}: {got:?}"
        );
    }
    let cut = (f.eval)(&[1.0, 0.5, 0.01]).unwrap_or_default();
    assert!(
        (cut.first().copied().unwrap_or(0.0) - 1.5).abs() <= 1e-9,
        "{cut:?}"
    );
}
