//! The app's three areas, addressed by URL hash (`#/sim`, `#/lessons`,
//! `#/device`). Pure parsing, tested natively; the DOM side is in `app`.

/// One area of the app.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Route {
    /// The live simulator, `#/sim` (also the default).
    Sim,
    /// The lessons, `#/lessons` and `#/lessons/<slug>`.
    Lessons,
    /// The device panel (WebSerial and the virtual device), `#/device`.
    Device,
}

impl Route {
    /// Every route, in header order.
    pub const ALL: [Route; 3] = [Route::Sim, Route::Lessons, Route::Device];

    /// The hash segment naming this route (`sim`, `lessons`, `device`); it is
    /// also the `data-route` attribute of the route's section in `index.html`.
    pub fn slug(self) -> &'static str {
        match self {
            Route::Sim => "sim",
            Route::Lessons => "lessons",
            Route::Device => "device",
        }
    }

    /// The title shown in the header and in the document title.
    pub fn title(self) -> &'static str {
        match self {
            Route::Sim => "Simulator",
            Route::Lessons => "Lessons",
            Route::Device => "Device",
        }
    }

    /// Parse a location hash such as `#/lessons/frames`. An empty hash is the
    /// simulator; an unknown one is `Err` with the text that was not understood.
    pub fn from_hash(hash: &str) -> Result<Route, String> {
        let path = hash.trim_start_matches('#').trim_start_matches('/');
        let first = path.split(['/', '?']).next().unwrap_or("");
        if first.is_empty() {
            return Ok(Route::Sim);
        }
        Route::ALL
            .into_iter()
            .find(|r| r.slug() == first)
            .ok_or_else(|| first.to_owned())
    }
}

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

    #[track_caller]
    fn check(hash: &str, expected: Result<Route, &str>) {
        assert_eq!(
            Route::from_hash(hash),
            expected.map_err(str::to_owned),
            "{hash}"
        );
    }

    #[test]
    fn parses_hashes() {
        check("", Ok(Route::Sim));
        check("#", Ok(Route::Sim));
        check("#/", Ok(Route::Sim));
        check("#/sim", Ok(Route::Sim));
        check("#/lessons", Ok(Route::Lessons));
        check("#/lessons/frames-and-rotation", Ok(Route::Lessons));
        check("#/device", Ok(Route::Device));
        check("#/sim?v=1&m=ne", Ok(Route::Sim));
        check("#/nope", Err("nope"));
        check("#/<img src=x>", Err("<img src=x>"));
    }

    #[test]
    fn slugs_round_trip() {
        for r in Route::ALL {
            assert_eq!(Route::from_hash(&format!("#/{}", r.slug())), Ok(r));
        }
    }
}
