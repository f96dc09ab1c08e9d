//! The checker against fixtures (`lab/tests/fixtures/lessons-*`) and against
//! the real `lessons/` folder.

use std::path::{Path, PathBuf};

use super::*;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

/// Runs what `quadlab lessons check DIR` runs: (succeeded, output).
fn run_check(dir: &Path) -> (bool, String) {
    let mut out = Vec::new();
    let ok = check_command(dir, &mut out).is_ok();
    (ok, String::from_utf8(out).unwrap())
}

#[test]
fn broken_fixtures_give_exactly_these_diagnostics() {
    let dir = fixture("lessons-broken");
    let (ok, out) = run_check(&dir);
    assert!(!ok, "the broken fixtures passed:\n{out}");
    let prefix = format!("{}/", dir.display());
    let got: Vec<&str> = out
        .lines()
        .map(|l| l.strip_prefix(&prefix).unwrap_or(l))
        .collect();
    let known_fns = registry::EXERCISE_FUNCTIONS
        .iter()
        .map(|f| f.name)
        .collect::<Vec<_>>()
        .join(", ");
    let unknown_fn = format!(
        "04-exercises.md:11:12: unknown exercise function `model::newton_euler::no_such_function` (known: {known_fns})"
    );
    let known_widgets = registry::WIDGETS
        .iter()
        .map(|w| w.name)
        .collect::<Vec<_>>()
        .join(", ");
    assert!(known_widgets.starts_with("rotation-matrix, rotor-thrust, hover-speed, linear-drag, "));
    let unknown_widget =
        format!("01-widgets.md:10:11: unknown widget `spinning-top` (known: {known_widgets})");
    let expected = [
        unknown_widget.as_str(),
        "01-widgets.md:16:1: unknown parameter `gamma` of widget `rotation-matrix` (known: phi, theta, psi, show)",
        "01-widgets.md:17:9: `theta` must be a number in -90..=90 [deg]",
        "01-widgets.md:18:8: `show` must be one of: corrected, printed, both",
        "01-widgets.md:24:1: widget `throttle-fit` failed: thrust fit: the fitted curve is not increasing near command 0.25 %",
        "02-math-and-links.md:5:18: unknown prerequisite lesson `no-such-lesson`",
        "02-math-and-links.md:6:14: equation 0 is outside 1–24",
        "02-math-and-links.md:6:20: equation 25 is outside 1–24",
        "02-math-and-links.md:7:9: unknown core function `model::newton_euler::world_from_body_eq99`",
        "02-math-and-links.md:10:33: bad LaTeX: Unknown command \"\\foo\".",
        "02-math-and-links.md:12:14: broken link: no lesson `nowhere`",
        "02-math-and-links.md:12:36: broken link: `eq:25` is not an equation 1–24",
        "02-math-and-links.md:14:5: unknown callout `[!warning]` (known: erratum, note)",
        "03-missing-keys.md:1:1: missing front-matter key `code`",
        "03-missing-keys.md:1:1: missing front-matter key `equations`",
        "03-missing-keys.md:1:1: missing front-matter key `prerequisites`",
        "03-missing-keys.md:1:1: missing front-matter key `summary`",
        unknown_fn.as_str(),
        "04-exercises.md:17:4: exercise is missing input `omega` [rad/s]",
        "04-exercises.md:19:25: `model::newton_euler::rotor_thrust_eq2` takes no input `speed`",
        "04-exercises.md:20:10: `model::newton_euler::rotor_thrust_eq2` has no output `power` (known: thrust)",
        "04-exercises.md:21:13: tolerance must be a finite number > 0",
        "05-no-front-matter.md:1:1: missing front matter: the file must start with a `+++` line",
        "06-bad-values.md:4:9: front matter: invalid type: string \"first\", expected u32",
        "06-bad-values.md:14:5: bad LaTeX: Unknown command \"\\nope\".",
        "07-widgets.md:1:1: slug `widgets` is also the slug of 01-widgets.md",
        "07-widgets.md:4:9: order 1 is also the order of 01-widgets.md",
        "Notes.md:1:1: file name must be NN-slug.md (slug: a-z, 0-9, -)",
        "Notes.md:1:1: front matter is not closed by a `+++` line",
    ];
    assert_eq!(got, expected);
}

#[test]
fn good_fixture_passes_silently() {
    let (ok, out) = run_check(&fixture("lessons-good"));
    assert!(ok, "{out}");
    assert_eq!(out, "");
}

#[test]
fn the_real_lessons_pass() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../lessons");
    let diagnostics = check_dir(&dir).unwrap();
    let shown: Vec<String> = diagnostics.iter().map(ToString::to_string).collect();
    assert!(shown.is_empty(), "{}", shown.join("\n"));
    // Guard against checking an empty folder: the 17 lessons are there.
    let n_lessons = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| slug_of(n).is_some())
        .count();
    assert!(n_lessons >= 17, "{n_lessons} lessons");
}

/// Acceptance (issue 6): the union of the `equations` keys of `lessons/`
/// covers the paper's equations 1–24, and the lessons are the 17 of the
/// issue, in order. Issue 16: Table 1, the Throttle2AV fit, Fig. 6, 8 and 9
/// and the three firmware tasks appear in some lesson's front matter or body.
#[test]
fn the_real_lessons_cover_every_equation() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../lessons");
    let mut covered = BTreeSet::new();
    let mut orders = Vec::new();
    let mut bodies = String::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_str().unwrap().to_owned();
        if slug_of(&name).is_none() {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        bodies.push_str(&text);
        let fm = text
            .strip_prefix("+++\n")
            .and_then(|rest| rest.split_once("\n+++"))
            .map(|(fm, _)| fm)
            .unwrap();
        let parsed: FrontMatter = toml::from_str(fm).unwrap();
        covered.extend(parsed.equations.unwrap().iter().map(|e| *e.get_ref()));
        orders.push(*parsed.order.unwrap().get_ref());
    }
    let missing: Vec<i64> = EQUATIONS.filter(|e| !covered.contains(e)).collect();
    assert!(missing.is_empty(), "no lesson covers equations {missing:?}");
    // Issue 16: the paper's other results appear in some lesson too.
    let topics = [
        "Table 1",
        "Throttle2AV",
        "Fig. 6",
        "Fig. 8",
        "Fig. 9",
        "Task 1",
        "Task 2",
        "Task 3",
    ];
    let absent: Vec<&str> = topics.into_iter().filter(|t| !bodies.contains(t)).collect();
    assert!(absent.is_empty(), "no lesson covers {absent:?}");
    // Issue 16 adds lessons 18–24 (written in parallel, so any of them may
    // be missing here): the first 17 are there, none twice, none past 24.
    orders.sort_unstable();
    // Lessons 1–17 of issue 6, then the later ones: no gaps in `order`.
    assert_eq!(orders, (1..=orders.len() as u32).collect::<Vec<u32>>());
}

/// The shape of `shared/LESSONS.md` in every real lesson: a question first,
/// a widget to play with before the equations, at least one exercise, a
/// summary, and a link back to lesson 1's conventions (from lesson 2 on).
#[test]
fn the_real_lessons_have_the_shape_of_a_good_lesson() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../lessons");
    let mut problems = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_str().unwrap().to_owned();
        let Some(slug) = slug_of(&name) else { continue };
        let text = std::fs::read_to_string(&path).unwrap();
        let at = |needle: &str| text.find(needle);
        let question = at("**The question.**");
        let widget = at("```widget ");
        let equations = at("$$");
        for (what, ok) in [
            ("a question", question.is_some()),
            ("a widget", widget.is_some()),
            ("an exercise", at("```exercise").is_some()),
            ("a summary", at("## Summary").is_some()),
            (
                "the widget before the first display equation",
                matches!((widget, equations), (Some(w), Some(e)) if w < e) || equations.is_none(),
            ),
            (
                "a link to lesson 1",
                slug == "frames-and-rotation" || text.contains("(lesson:frames-and-rotation)"),
            ),
        ] {
            if !ok {
                problems.push(format!("{name}: no {what}"));
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn slugs_come_from_nn_slug_names() {
    assert_eq!(
        slug_of("01-frames-and-rotation.md"),
        Some("frames-and-rotation")
    );
    assert_eq!(slug_of("1-frames.md"), None);
    assert_eq!(slug_of("01-Frames.md"), None);
    assert_eq!(slug_of("01-frames.txt"), None);
}

#[test]
fn positions_count_characters_not_bytes() {
    let path = Path::new("x.md");
    let mut report = Report {
        path,
        text: "ab\nφθ$x",
        out: Vec::new(),
    };
    // "φθ" is 4 bytes but 2 characters: `$` is at column 3.
    report.at("ab\nφθ".len(), "here");
    assert_eq!(report.out[0].to_string(), "x.md:2:3: here");
}

#[test]
fn readme_example_passes() {
    let lessons = Path::new(env!("CARGO_MANIFEST_DIR")).join("../lessons");
    let readme = std::fs::read_to_string(lessons.join("README.md")).unwrap();
    let (_, after) = readme.split_once("<!-- example-lesson:start -->").unwrap();
    let (block, _) = after.split_once("<!-- example-lesson:end -->").unwrap();
    let example = block
        .trim()
        .strip_prefix("`````markdown\n")
        .and_then(|s| s.strip_suffix("`````"))
        .unwrap();
    // The example links to the real lessons, so check it beside copies of them.
    let dir = std::env::temp_dir().join(format!("quadlab-readme-example-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for entry in std::fs::read_dir(&lessons).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "md") {
            std::fs::copy(&path, dir.join(path.file_name().unwrap())).unwrap();
        }
    }
    std::fs::write(dir.join("99-tilt-and-lift.md"), example).unwrap();
    let diagnostics = check_dir(&dir).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let shown: Vec<String> = diagnostics.iter().map(ToString::to_string).collect();
    assert!(shown.is_empty(), "{}", shown.join("\n"));
    assert!(example.contains("```exercise") && example.contains("```widget"));
}

#[test]
fn readme_lists_every_widget_parameter_and_exercise_function() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../lessons/README.md"))
            .unwrap();
    let mut missing = Vec::new();
    for widget in registry::WIDGETS {
        missing.extend(
            std::iter::once(widget.name)
                .chain(widget.params.iter().map(|p| p.name))
                .filter(|name| !readme.contains(&format!("`{name}`"))),
        );
    }
    for function in registry::EXERCISE_FUNCTIONS {
        let names = std::iter::once(function.name)
            .chain(function.inputs.iter().map(|q| q.name))
            .chain(function.outputs.iter().map(|q| q.name))
            .filter(|name| !readme.contains(name));
        missing.extend(names);
    }
    assert!(
        missing.is_empty(),
        "lessons/README.md does not list {missing:?}"
    );
}
