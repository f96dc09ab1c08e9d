//! What `#/lessons…` addresses. Pure parsing, tested natively; the main
//! app's router (`quadlab-web`) only shows the `#/lessons` section, and this
//! module's page follows the rest of the hash itself.

/// What `#/lessons…` addresses.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LessonsPage {
    /// `#/lessons`: the list.
    List,
    /// `#/lessons/<slug>` or `#/lessons/<slug>#<anchor>`: one lesson, and
    /// optionally the heading to scroll to.
    Lesson {
        /// The lesson's slug (not yet checked against the lessons).
        slug: String,
        /// A heading `id` in the lesson.
        anchor: Option<String>,
    },
}

impl LessonsPage {
    /// The lessons page a hash addresses; `None` if it is not `#/lessons…`.
    pub fn from_hash(hash: &str) -> Option<LessonsPage> {
        let path = hash.trim_start_matches('#').trim_start_matches('/');
        let rest = path.strip_prefix("lessons")?;
        if !(rest.is_empty() || rest.starts_with(['/', '?', '#'])) {
            return None;
        }
        let rest = rest.trim_start_matches('/');
        let (slug, anchor) = match rest.split_once('#') {
            Some((s, a)) => (s, Some(a)),
            None => (rest, None),
        };
        let slug = slug.split(['?', '/']).next().unwrap_or("");
        if slug.is_empty() {
            return Some(LessonsPage::List);
        }
        Some(LessonsPage::Lesson {
            slug: slug.to_owned(),
            anchor: anchor.filter(|a| !a.is_empty()).map(str::to_owned),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_lessons_pages() {
        let lesson = |s: &str, a: Option<&str>| {
            Some(LessonsPage::Lesson {
                slug: s.to_owned(),
                anchor: a.map(str::to_owned),
            })
        };
        assert_eq!(LessonsPage::from_hash("#/lessons"), Some(LessonsPage::List));
        assert_eq!(
            LessonsPage::from_hash("#/lessons/"),
            Some(LessonsPage::List)
        );
        assert_eq!(
            LessonsPage::from_hash("#/lessons/frames"),
            lesson("frames", None)
        );
        assert_eq!(
            LessonsPage::from_hash("#/lessons/frames#sec-play-first"),
            lesson("frames", Some("sec-play-first"))
        );
        assert_eq!(LessonsPage::from_hash("#/lessons/<b>"), lesson("<b>", None));
        assert_eq!(LessonsPage::from_hash("#/lessonsx"), None);
        assert_eq!(LessonsPage::from_hash("#/sim"), None);
    }
}
