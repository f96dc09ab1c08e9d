//! Issue 16 ("Lessons, second edition"): one test per fix, each failing on
//! the lesson text or code the issue found wrong.

use std::path::Path;

use super::registry::{exercise_fn, widget};
use super::test_support::{lesson, lessons, value_of, view};
use super::view::ViewItem;
use super::*;

/// The fenced blocks of `text` whose info string starts with `info`:
/// (info, body, offset).
fn blocks<'a>(text: &'a str, info: &str) -> Vec<(&'a str, &'a str, usize)> {
    let mut out = Vec::new();
    let mut rest = text;
    let mut base = 0;
    while let Some(i) = rest.find("```") {
        let after = &rest[i + 3..];
        let line_end = after.find('\n').unwrap_or(after.len());
        let info_line = &after[..line_end];
        let body_start = line_end + 1;
        let Some(close) = after.get(body_start..).and_then(|b| b.find("\n```")) else {
            break;
        };
        let body = &after[body_start..body_start + close + 1];
        if info_line.starts_with(info) {
            out.push((info_line, body, base + i));
        }
        let consumed = i + 3 + body_start + close + 4;
        base += consumed;
        rest = &rest[consumed..];
    }
    out
}

/// An exercise block, parsed.
#[derive(Debug)]
struct Exercise {
    function: String,
    inputs: Vec<(String, f64)>,
    answer: String,
    tolerance: f64,
    hint: String,
}

impl Exercise {
    /// The core's answer.
    fn answer(&self) -> f64 {
        let f = exercise_fn(&self.function).unwrap();
        let x: Vec<f64> = f
            .inputs
            .iter()
            .map(|q| {
                self.inputs
                    .iter()
                    .find(|(k, _)| k == q.name)
                    .map(|(_, v)| *v)
                    .unwrap()
            })
            .collect();
        let out = (f.eval)(&x).unwrap();
        let k = f
            .outputs
            .iter()
            .position(|q| q.name == self.answer)
            .unwrap();
        out[k]
    }

    fn accepts(&self, given: f64) -> bool {
        (given - self.answer()).abs() <= self.tolerance
    }
}

fn exercises(text: &str) -> Vec<Exercise> {
    blocks(text, "exercise")
        .into_iter()
        .map(|(_, body, _)| {
            let t: toml::Table = toml::from_str(body).unwrap();
            let num = |v: &toml::Value| v.as_float().or(v.as_integer().map(|i| i as f64)).unwrap();
            Exercise {
                function: t["function"].as_str().unwrap().to_owned(),
                inputs: t["inputs"]
                    .as_table()
                    .unwrap()
                    .iter()
                    .map(|(k, v)| (k.clone(), num(v)))
                    .collect(),
                answer: t["answer"].as_str().unwrap().to_owned(),
                tolerance: num(&t["tolerance"]),
                hint: t
                    .get("hint")
                    .and_then(|h| h.as_str())
                    .unwrap_or("")
                    .to_owned(),
            }
        })
        .collect()
}

fn texts(items: &[ViewItem]) -> String {
    items
        .iter()
        .filter_map(|i| match i {
            ViewItem::Text(t) => Some(t.as_str()),
            _ => None,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The sentences of `text` (split at ". " and blank lines) containing `needle`.
fn sentences_with<'a>(text: &'a str, needle: &str) -> Vec<&'a str> {
    text.split(". ")
        .flat_map(|s| s.split("\n\n"))
        .filter(|s| s.contains(needle))
        .collect()
}

/// Item 1: the front motor lifts the nose; the hint said "the nose goes down".
#[test]
fn item_1_front_motor_lifts_the_nose() {
    // paper-eq9: motor 2 at (+L, 0) is in front, motor 4 at (−L, 0) behind.
    let front = view("motor-tilt", &[("motor", "2")]);
    assert!(value_of(&front, "torque τy") < 0.0);
    assert!(value_of(&front, "pitch θ at the end") < 0.0);
    assert!(value_of(&front, "height of the nose tip") > 0.0);
    assert!(texts(&front).contains("the nose has risen"));
    assert!(front.iter().any(|i| matches!(i, ViewItem::Scene3d { .. })));
    let back = view("motor-tilt", &[("motor", "4")]);
    assert!(value_of(&back, "pitch θ at the end") > 0.0);
    assert!(texts(&back).contains("the nose has dropped"));
    // Plus layout: motor 1 at (+L, 0) in front.
    let plus = view("motor-tilt", &[("layout", "plus"), ("motor", "1")]);
    assert!(value_of(&plus, "height of the nose tip") > 0.0);
    let l03 = lesson("03-");
    assert!(l03.contains("```widget motor-tilt"));
    for e in exercises(&l03) {
        assert!(!e.hint.contains("nose goes down"), "{}", e.hint);
        if e.answer == "tau_y" {
            assert!(
                e.answer() < 0.0 && e.hint.contains("lifts the nose"),
                "{}",
                e.hint
            );
        }
    }
}

/// Item 2: lesson 16's numbers follow the inertia about the pivot.
#[test]
fn item_2_lesson_16_uses_the_inertia_about_the_pivot() {
    let v = view("square-wave-id", &[]);
    let truth = value_of(&v, "rig's ωn");
    let found = value_of(&v, "identified natural frequency");
    assert!((truth - 6.94).abs() < 0.005, "{truth}");
    assert!((found / truth - 1.0).abs() < 0.02, "{found} vs {truth}");
    assert!((value_of(&v, "rig's inertia about the pivot") - 9.536e-3).abs() < 1e-9);
    let l16 = lesson("16-");
    // The text quotes what the widget shows, to its digits.
    let zeta = value_of(&v, "identified damping ratio");
    let gain = value_of(&v, "identified gain");
    for (quoted, got, digits) in [
        ("6.89 against 6.94 rad/s", found, 2),
        ("0.0381 against", zeta, 4),
        ("0.0195 against 0.0196 rad/%", gain, 4),
    ] {
        assert!(l16.contains(quoted), "{quoted}");
        assert!(
            quoted.starts_with(&format!("{got:.digits$}")),
            "{quoted}: {got}"
        );
    }
    assert!(!l16.contains("4.856 \\times 10^{-3}$ kg m²):"));
    for e in exercises(&l16) {
        if e.answer == "natural_frequency" {
            assert!(e.accepts(6.94) && !e.accepts(9.72), "{e:?}");
        }
    }
    // The inverted rig falls "in about 0.6 s" from 5°.
    let inverted = view("rig-release", &[("com_offset", "-0.05")]);
    let text = texts(&inverted);
    assert!(text.contains("passes 90° at t = 0.6"), "{text}");
    assert!(l16.contains("With $d = -0.05$ m the rig falls past 90° in about 0.6 s"));
    let hanging = view("rig-release", &[]);
    assert!(texts(&hanging).contains("Open loop it is stable"));
    assert!(value_of(&hanging, "largest |φ|") <= 5.0 + 1e-9);
}

/// Item 3: lesson 7's angle exercise has one answer, in the standard range.
#[test]
fn item_3_lesson_07_asks_for_the_standard_range() {
    let l07 = lesson("07-");
    let angle = exercises(&l07)
        .into_iter()
        .find(|e| e.answer == "theta")
        .unwrap();
    assert!(angle.accepts(70.0), "{angle:?}");
    assert!(!angle.accepts(110.0), "{angle:?}");
    assert!(l07.contains("(170°, 70°, -150°)"));
}

/// Item 4: lesson 17's cut times are whole ticks; one tick off is wrong.
#[test]
fn item_4_lesson_17_counts_whole_ticks() {
    let l17 = lesson("17-");
    let ex = exercises(&l17);
    assert_eq!(ex.len(), 2);
    for e in &ex {
        let period = e
            .inputs
            .iter()
            .find(|(k, _)| k == "update_period")
            .unwrap()
            .1;
        let cut = e.answer();
        assert!(
            (cut / period - (cut / period).round()).abs() < 1e-9,
            "{cut}"
        );
        assert!((cut - 2.5).abs() < 1e-9, "{cut}");
        assert!(e.tolerance < period / 2.0 && e.tolerance < 0.005, "{e:?}");
        assert!(!e.accepts(cut - 0.01) && !e.accepts(cut + 0.01));
    }
}

/// Item 5: the paper's tasks, and the default link timeout.
#[test]
fn item_5_tasks_and_timeout_match_the_paper_and_the_core() {
    for (name, text) in lessons() {
        for s in sentences_with(&text, "Task 2") {
            let s = s.to_lowercase();
            for wrong in ["controller every", "pid", "runs the controller"] {
                assert!(
                    !s.contains(wrong) || s.contains("task 3"),
                    "{name}: Task 2 does not run the controller: {s}"
                );
            }
        }
    }
    let default = quadlab_core::flight::supervisor::SupervisorConfig::default().heartbeat_timeout_s;
    assert_eq!(default, 0.5);
    let w = widget("connection-check").unwrap();
    let timeout = w.params.iter().find(|p| p.name == "timeout").unwrap();
    assert_eq!(timeout.default, super::view::ParamValue::Number(default));
    let l17 = lesson("17-");
    assert!(l17.contains("by default 0.5 s, one Task-1 period"));
    assert!(!l17.contains("default: 1 s"));
    assert!(l17.contains("| Task 1 | 0.5 s |") && l17.contains("| Task 3 |"));
}

/// Item 6: the pivot is QuadLab's assumption, d < 0 is offered, and the
/// accelerometer's place is stated.
#[test]
fn item_6_the_pivot_is_an_assumption() {
    for prefix in ["15-", "16-", "17-"] {
        let text = lesson(prefix);
        assert!(text.contains("pivot"), "{prefix}");
        assert!(
            text.contains("QuadLab assumes")
                || text.contains("QuadLab\nassumes")
                || text.contains("a pivot is assumed"),
            "{prefix}: the pivot must be named an assumption"
        );
        assert!(
            !text.contains("The paper's single-axis rig swings"),
            "{prefix}"
        );
        assert!(
            !text.contains("on a pivot, as the\n> paper's is"),
            "{prefix}"
        );
    }
    let w = widget("rig-release").unwrap();
    let d = w.params.iter().find(|p| p.name == "com_offset").unwrap();
    assert!(matches!(d.kind, super::registry::ParamKind::Number { min, .. } if min < 0.0));
    assert!(lesson("15-").contains("pivot axis"));
}

/// Item 7: the smaller statements.
#[test]
fn item_7_smaller_statements_hold() {
    assert!(!lesson("05-").contains("like a\nspinning top"));
    assert!(!lesson("02-").contains("good to a few per cent"));
    // Lesson 9 says what the widget shows.
    let l09 = lesson("09-");
    let three = view("lagrange-drift", &[]);
    let printed = value_of(&three, "largest energy drift, printed");
    assert!((30.0..50.0).contains(&printed), "{printed}");
    assert!(value_of(&three, "largest energy drift, derived") < 1e-10);
    let ten = view("lagrange-drift", &[("duration", "10")]);
    assert!(value_of(&ten, "largest energy drift, printed") > 250.0);
    assert!(l09.contains("drifts by about 40 %") && l09.contains("passes 250 %"));
    assert!(!l09.contains("tens of per cent"));
    // Lesson 14 does not state lesson 13's answer; its widget shows Kp.
    let l14 = lesson("14-");
    assert!(!l14.contains("0.067") && !l14.contains("0.0668"));
    let kp13 = exercises(&lesson("13-"))
        .into_iter()
        .find(|e| e.answer == "kp")
        .unwrap()
        .answer();
    let d = view("disturbance-rejection", &[]);
    assert!((value_of(&d, "auto-tuned roll Kp") - kp13).abs() < 1e-12);
    // Lesson 15's tolerance rejects the rounded α.
    let alpha = exercises(&lesson("15-"))
        .into_iter()
        .find(|e| e.answer == "alpha")
        .unwrap();
    assert!(!alpha.accepts(0.99) && alpha.accepts(0.990099), "{alpha:?}");
    // Hints reason; they do not say "read it off" nor print the answer.
    for (name, text) in lessons() {
        for e in exercises(&text) {
            let h = e.hint.to_lowercase();
            assert!(
                !h.contains("read it") && !h.contains("read the peak"),
                "{name}: {h}"
            );
            let a = e.answer();
            // Only a figure precise enough to pass the check gives it away.
            for digits in 1..=6 {
                let shown = format!("{a:.digits$}");
                if a.abs() > 1e-9 && e.accepts(shown.parse().unwrap()) {
                    assert!(
                        !e.hint.contains(&format!("{shown} ")) && !e.hint.ends_with(&shown),
                        "{name}: the hint gives the answer {shown}: {}",
                        e.hint
                    );
                }
            }
        }
    }
    assert!(!lesson("07-").contains("hint = \"θ = q2 + 90°.\""));
    assert!(!lesson("15-").contains("hint = \"α = τ / (τ + Δt).\""));
}

/// Item 7: every "Try this" follows the widget it talks about (one of its
/// parameters or choices is named), or names "the widget below".
#[test]
fn item_7_try_this_names_its_widget() {
    let norm = |s: &str| {
        s.replace(['\\', '{', '}', '$', '`', '_'], "")
            .replace("°", " ")
            .to_lowercase()
    };
    for (name, text) in lessons() {
        let widgets = blocks(&text, "widget ");
        for (at, _) in text.match_indices("Try this:") {
            let para = &text[at..text[at..].find("\n\n").map_or(text.len(), |e| at + e)];
            let below = para.contains("widget below");
            let w = if below {
                widgets.iter().find(|(_, _, o)| *o > at)
            } else {
                widgets.iter().rev().find(|(_, _, o)| *o < at)
            };
            let Some((info, _, _)) = w else {
                panic!("{name}: a Try this with no widget: {para}")
            };
            let wname = info.trim_start_matches("widget ").trim();
            let def = widget(wname).unwrap();
            let words = norm(para);
            let named = def.params.iter().any(|p| {
                let mut names = vec![norm(p.name), norm(&p.name.replace('_', " "))];
                if let super::registry::ParamKind::Choice(cs) = p.kind {
                    names.extend(cs.iter().map(|c| norm(c)));
                }
                names.iter().any(|n| {
                    words
                        .split(|c: char| !c.is_alphanumeric() && c != ' ')
                        .any(|w| {
                            w.split(' ').any(|t| t == n)
                                || w.contains(&format!(" {n} "))
                                || w.trim() == n
                        })
                        || words.contains(&format!(" {n} "))
                })
            });
            assert!(
                named,
                "{name}: `Try this` names no parameter of `{wname}`: {para}"
            );
        }
    }
}

/// Item 8: lesson 17 is the guided experiment on the real panel.
#[test]
fn item_8_lesson_17_walks_the_device_page() {
    let l17 = lesson("17-");
    for step in [
        "(#/device)",
        "Virtual quadcopter",
        "**Connect.**",
        "**Arm.**",
        "**Manual.**",
        "**Single axis.**",
        "**Square wave.**",
        "**Record.**",
        "**Identify.**",
        "quadlab identify rec.csv",
        "lesson_17_guided_experiment_on_the_virtual_quadcopter",
        "What was tested without a board",
    ] {
        assert!(l17.contains(step), "lesson 17 lacks {step}");
    }
    // The test it cites exists.
    let it = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/it/virtual_quad.rs"),
    )
    .unwrap();
    assert!(it.contains("fn lesson_17_guided_experiment_on_the_virtual_quadcopter()"));
}

/// Item 9: the registry adapts; the core computes.
#[test]
fn item_9_no_physics_in_the_registry() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lessons/registry");
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_str().unwrap().to_owned();
        if name == "tests.rs" {
            continue;
        }
        let src = std::fs::read_to_string(&path).unwrap();
        for pattern in [
            "Supervisor::new(",
            "LinkEvents {",
            "let h = 1e-6",
            "mass_matrix_partials(",
            "(k / i).sqrt()",
            "0.5 * (prev_power + power)",
            "norm_squared()",
            "fn reference_tumble(",
        ] {
            assert!(
                !src.contains(pattern),
                "{name} computes physics: `{pattern}`"
            );
        }
    }
}

/// Item 10: the lessons that show the default vehicle's numbers say where
/// they come from, and point to the paper-rig estimate.
#[test]
fn item_10_numbers_say_where_they_come_from() {
    for (name, text) in lessons() {
        let shows = ["default vehicle", "0.468", "4.856", "2.98"]
            .iter()
            .any(|n| text.contains(n));
        if shows {
            assert!(
                text.contains("Luukkonen"),
                "{name}: no source of the numbers"
            );
            assert!(
                text.contains("`paper-rig`"),
                "{name}: no link to the paper-rig estimate"
            );
        }
    }
}

/// Tie lessons to the simulator: every lesson with a matching scenario
/// links to it, and every link opens a built-in scenario.
#[test]
fn lessons_link_their_scenarios() {
    // (scenario, lesson): which lesson each example scenario belongs to.
    const MATCHING: &[(&str, &str)] = &[
        ("hover-open-loop", "02-"),
        ("custom-motors", "03-"),
        ("roll-step", "05-"),
        ("pitch-to-singularity", "06-"),
        ("hover", "12-"),
        ("fig8-roll-step", "13-"),
        ("fig9-roll-step-perturbed", "14-"),
        ("rig-single-axis", "15-"),
        ("square-wave-identification", "16-"),
        ("rig-single-axis", "17-"),
        ("altitude-step", "20-"),
    ];
    for (scenario, prefix) in MATCHING {
        let text = lesson(prefix);
        let link = format!("(#/sim?v=1&scenario={scenario})");
        assert!(text.contains(&link), "lesson {prefix} does not link {link}");
    }
    for (name, _) in crate::setup::BUILTIN_SCENARIOS {
        assert!(
            MATCHING.iter().any(|(s, _)| s == name),
            "scenario {name} is not matched to a lesson"
        );
    }
    for (name, text) in lessons() {
        for (at, _) in text.match_indices("(#/sim?") {
            let q = &text[at + 7..text[at..].find(')').map_or(text.len(), |e| at + e)];
            assert!(check_sim_link(q).is_ok(), "{name}: {q}");
        }
    }
}

#[test]
fn sim_links_are_checked() {
    assert_eq!(
        check_sim_link("v=1&scenario=fig8-roll-step")
            .ok()
            .as_deref(),
        Some("fig8-roll-step")
    );
    assert!(check_sim_link("v=1&scenario=fig8-roll-step&roll_kp=0.2").is_ok());
    let bad = |q: &str| check_sim_link(q).unwrap_err().to_string();
    assert!(
        bad("v=1&scenario=no-such").contains("no-such")
            || bad("v=1&scenario=no-such").contains("built-in")
    );
    assert!(bad("v=1").contains("built-in scenario"));
    assert!(bad("v=2&scenario=hover").contains("version"));
    assert!(bad("v=1&scenario=hover&warp=9").contains("unknown field"));
    assert!(bad("v=1&scenario=custom").contains("file"));
    let diags = check_text(
        "01-x.md",
        "+++\ntitle = \"x\"\nsummary = \"x\"\norder = 1\nprerequisites = []\nequations = []\ncode = []\n+++\n\n[a](#/sim?v=1&scenario=nope) [b](#/sim) [c](#/sim?v=1&scenario=hover)\n",
        &BTreeSet::new(),
    );
    let shown: Vec<String> = diags.iter().map(ToString::to_string).collect();
    assert_eq!(shown.len(), 2, "{shown:?}");
    assert!(shown[0].contains("broken simulator link"), "{shown:?}");
    assert!(
        shown[1].contains("broken simulator link: write"),
        "{shown:?}"
    );
}
