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

#[cfg(test)]
mod tests {
    use super::*;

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
