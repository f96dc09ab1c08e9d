//! The built-in lessons, rendered from `lessons/*.md` at build time by
//! `web/lessons/build.rs` (the same renderer as the preview and the static pages).

use quadlab_lab::lessons::render::{self, LessonIndex, LinkStyle};

/// One built-in lesson: its front matter, its HTML and its exercises.
#[derive(Debug)]
pub struct BuiltLesson {
    /// The address: `#/lessons/<slug>`.
    pub slug: &'static str,
    /// Title.
    pub title: &'static str,
    /// One or two sentences for the list.
    pub summary: &'static str,
    /// Position in the list.
    pub order: u32,
    /// Slugs of the lessons to read first.
    pub prerequisites: &'static [&'static str],
    /// The paper's equations it covers.
    pub equations: &'static [i64],
    /// The body, as safe HTML with MathML.
    pub html: &'static str,
    /// Its exercises, in order (the `data-index` of their forms).
    pub exercises: &'static [BuiltExercise],
}

/// One exercise of a built-in lesson.
#[derive(Debug)]
pub struct BuiltExercise {
    /// The exercise function.
    pub function: &'static str,
    /// Its inputs, in their units.
    pub inputs: &'static [(&'static str, f64)],
    /// The output the student gives.
    pub answer: &'static str,
    /// Accepted |given − computed|, in the answer's unit.
    pub tolerance: f64,
}

// The generated table holds the lessons' input values as written (e.g. an
// angular rate of 3.1416 rad/s), which are data, not approximations of π.
// A course without exercises (`cargo xtask dist --lessons DIR`) names no
// `BuiltExercise`.
#[allow(clippy::approx_constant)]
mod generated {
    #[allow(unused_imports)]
    use super::{BuiltExercise, BuiltLesson};
    include!(concat!(env!("OUT_DIR"), "/lessons.rs"));
}
pub use generated::LESSONS;

/// The built-in lesson with this slug.
pub fn lesson(slug: &str) -> Option<&'static BuiltLesson> {
    LESSONS.iter().find(|l| l.slug == slug)
}

/// What a previewed lesson may link to: the built-in lessons.
pub fn index() -> LessonIndex {
    LessonIndex {
        lessons: LESSONS
            .iter()
            .map(|l| (l.slug.to_owned(), l.equations.to_vec()))
            .collect(),
        links: LinkStyle::App,
    }
}

/// The core's answer to exercise `index` of lesson `slug`.
pub fn exercise_answer(slug: &str, index: usize) -> Result<f64, String> {
    let lesson = lesson(slug).ok_or_else(|| format!("no lesson `{slug}`"))?;
    let ex = lesson
        .exercises
        .get(index)
        .ok_or_else(|| format!("lesson `{slug}` has no exercise {index}"))?;
    let inputs: Vec<(String, f64)> = ex
        .inputs
        .iter()
        .map(|(k, v)| ((*k).to_owned(), *v))
        .collect();
    render::exercise_answer(ex.function, &inputs, ex.answer).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lessons_are_built_in_in_order() {
        assert!(LESSONS.len() >= 2);
        assert_eq!(LESSONS[0].slug, "frames-and-rotation");
        assert!(LESSONS.windows(2).all(|w| w[0].order < w[1].order));
        for l in LESSONS {
            assert!(l.html.contains("<math"), "{}", l.slug);
            assert!(!l.title.is_empty());
        }
    }

    #[test]
    fn exercise_answers_come_from_the_core() {
        let l = lesson("frames-and-rotation").unwrap();
        assert!(!l.exercises.is_empty());
        for (i, _) in l.exercises.iter().enumerate() {
            assert!(exercise_answer(l.slug, i).unwrap().is_finite());
        }
        assert!(exercise_answer(l.slug, 99).is_err());
        assert!(exercise_answer("nope", 0).is_err());
    }
}
