//! Pure layout of the lesson widgets' 2D diagrams, tested natively: the map
//! from diagram units to the drawing, and [`place_labels`], which puts each
//! label next to the point it names so that no two labels overlap, no label
//! covers a marker, and (with [`fit_view_box`]) none leaves the drawing.
//! Drawing units are SVG user units (y down), one CSS pixel at natural size.

/// An axis-aligned box in drawing units (y down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Left edge.
    pub x: f64,
    /// Top edge.
    pub y: f64,
    /// Width (≥ 0).
    pub w: f64,
    /// Height (≥ 0).
    pub h: f64,
}

impl Rect {
    /// The square of half-size `r` around `(x, y)` (a marker's box).
    pub fn around(x: f64, y: f64, r: f64) -> Rect {
        Rect {
            x: x - r,
            y: y - r,
            w: 2.0 * r,
            h: 2.0 * r,
        }
    }

    /// Right edge.
    pub fn right(&self) -> f64 {
        self.x + self.w
    }

    /// Bottom edge.
    pub fn bottom(&self) -> f64 {
        self.y + self.h
    }

    /// Whether the two boxes come closer than `gap` (overlap for `gap = 0`).
    pub fn near(&self, other: &Rect, gap: f64) -> bool {
        self.x < other.right() + gap
            && other.x < self.right() + gap
            && self.y < other.bottom() + gap
            && other.y < self.bottom() + gap
    }

    /// The area the two boxes share.
    pub fn overlap_area(&self, other: &Rect) -> f64 {
        let w = self.right().min(other.right()) - self.x.max(other.x);
        let h = self.bottom().min(other.bottom()) - self.y.max(other.y);
        w.max(0.0) * h.max(0.0)
    }

    /// Whether `inner` lies wholly inside `self`.
    pub fn contains(&self, inner: &Rect) -> bool {
        inner.x >= self.x
            && inner.y >= self.y
            && inner.right() <= self.right()
            && inner.bottom() <= self.bottom()
    }

    /// The smallest box holding both.
    pub fn union(&self, other: &Rect) -> Rect {
        let (x, y) = (self.x.min(other.x), self.y.min(other.y));
        Rect {
            x,
            y,
            w: self.right().max(other.right()) - x,
            h: self.bottom().max(other.bottom()) - y,
        }
    }

    /// `self` grown by `by` on every side.
    pub fn grown(&self, by: f64) -> Rect {
        Rect {
            x: self.x - by,
            y: self.y - by,
            w: self.w + 2.0 * by,
            h: self.h + 2.0 * by,
        }
    }

    /// The point of `self` nearest to `p`.
    pub fn nearest_point(&self, p: [f64; 2]) -> [f64; 2] {
        [
            p[0].clamp(self.x, self.right()),
            p[1].clamp(self.y, self.bottom()),
        ]
    }

    /// Whether the segment `a`–`b` passes through the box.
    pub fn crosses(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        // Liang–Barsky clipping of the segment against the box.
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-dx, a[0] - self.x),
            (dx, self.right() - a[0]),
            (-dy, a[1] - self.y),
            (dy, self.bottom() - a[1]),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return false;
                }
            } else {
                let t = q / p;
                if p < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        t0 < t1
    }
}

/// A label to place: the point it names, how far from that point its text
/// must stay (the radius of the marker or arrow head drawn there), and the
/// text's size, all in drawing units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LabelRequest {
    /// The point the label names.
    pub anchor: [f64; 2],
    /// Distance kept from the anchor (the radius of what is drawn there).
    pub clearance: f64,
    /// Text width.
    pub width: f64,
    /// Text height.
    pub height: f64,
}

/// Where a label went.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacedLabel {
    /// The label's box.
    pub rect: Rect,
    /// Whether it sits away from its anchor, so that a leader line must
    /// join them.
    pub leader: bool,
}

/// The gap kept between two labels, and between a label and a marker
/// \[drawing units\].
pub const LABEL_GAP: f64 = 3.0;

/// How many rings of candidate places further out [`place_labels`] tries
/// after the ring right beside the anchor.
const RINGS: usize = 8;

/// The eight places around an anchor, right first.
const DIRECTIONS: [(i8, i8); 8] = [
    (1, 0),
    (-1, 0),
    (0, -1),
    (0, 1),
    (1, -1),
    (1, 1),
    (-1, -1),
    (-1, 1),
];

/// The box of a `width × height` label at `distance` from `anchor` in
/// direction `(dx, dy)` (each −1, 0 or 1; y down).
fn candidate(anchor: [f64; 2], (dx, dy): (i8, i8), distance: f64, w: f64, h: f64) -> Rect {
    let x = match dx {
        1 => anchor[0] + distance,
        -1 => anchor[0] - distance - w,
        _ => anchor[0] - w / 2.0,
    };
    let y = match dy {
        1 => anchor[1] + distance,
        -1 => anchor[1] - distance - h,
        _ => anchor[1] - h / 2.0,
    };
    Rect { x, y, w, h }
}

/// Place `requests` in order, greedily: each label takes the cheapest of
/// the candidate places around its anchor (eight directions, the ring right
/// beside it and [`RINGS`] rings further out, these with a leader line)
/// that lies inside `bounds` and keeps [`LABEL_GAP`] from every label placed
/// before it and from every `obstacles` box (markers, arrow heads). A place
/// is cheaper close to its anchor, pointing away from the middle of
/// `bounds`, and crossing fewer of `lines` (the drawn segments). If no place
/// is free, the label takes the one that overlaps least, moved inside
/// `bounds`.
pub fn place_labels(
    requests: &[LabelRequest],
    obstacles: &[Rect],
    lines: &[([f64; 2], [f64; 2])],
    bounds: &Rect,
) -> Vec<PlacedLabel> {
    let middle = [bounds.x + bounds.w / 2.0, bounds.y + bounds.h / 2.0];
    let mut placed: Vec<PlacedLabel> = Vec::with_capacity(requests.len());
    for req in requests {
        let out = [req.anchor[0] - middle[0], req.anchor[1] - middle[1]];
        let out_len = out[0].hypot(out[1]);
        let outward = if out_len > 1e-9 {
            [out[0] / out_len, out[1] / out_len]
        } else {
            [1.0, 0.0]
        };
        let step = req.height.max(1.0);
        // (cost, overlap, rect, ring) of the best free place, and of the
        // least-overlapping one as the fallback.
        let mut best: Option<(f64, Rect, usize)> = None;
        let mut fallback: Option<(f64, f64, Rect, usize)> = None;
        for ring in 0..=RINGS {
            let distance = req.clearance + LABEL_GAP + ring as f64 * step;
            for (k, &(dx, dy)) in DIRECTIONS.iter().enumerate() {
                let rect = candidate(req.anchor, (dx, dy), distance, req.width, req.height);
                let norm = f64::from(dx).hypot(f64::from(dy));
                let along = (f64::from(dx) * outward[0] + f64::from(dy) * outward[1]) / norm;
                let crossings = lines.iter().filter(|(a, b)| rect.crosses(*a, *b)).count();
                let cost = ring as f64 * 10.0
                    + (1.0 - along) * 2.0
                    + crossings as f64 * 6.0
                    + k as f64 * 0.01;
                let overlap: f64 = placed
                    .iter()
                    .map(|p| p.rect.grown(LABEL_GAP / 2.0))
                    .chain(obstacles.iter().map(|o| o.grown(LABEL_GAP / 2.0)))
                    .map(|o| o.overlap_area(&rect.grown(LABEL_GAP / 2.0)))
                    .sum();
                if overlap == 0.0 && bounds.contains(&rect) {
                    if best.is_none_or(|(c, _, _)| cost < c) {
                        best = Some((cost, rect, ring));
                    }
                } else if fallback.is_none_or(|(o, c, _, _)| (overlap, cost) < (o, c)) {
                    fallback = Some((overlap, cost, rect, ring));
                }
            }
        }
        let (rect, ring) = match (best, fallback) {
            (Some((_, rect, ring)), _) => (rect, ring),
            (None, Some((_, _, rect, ring))) => (clamp_into(rect, bounds), ring),
            (None, None) => (
                candidate(req.anchor, (1, 0), req.clearance, req.width, req.height),
                0,
            ),
        };
        placed.push(PlacedLabel {
            rect,
            leader: ring > 0,
        });
    }
    placed
}

/// `rect` moved (not resized) to lie inside `bounds` where it fits.
fn clamp_into(rect: Rect, bounds: &Rect) -> Rect {
    let x = rect.x.min(bounds.right() - rect.w).max(bounds.x);
    let y = rect.y.min(bounds.bottom() - rect.h).max(bounds.y);
    Rect { x, y, ..rect }
}

/// The drawing's view box: the smallest box around `content` (the drawn
/// shapes' and the placed labels' boxes), grown by `padding`; a unit box
/// at the origin if there is no content.
pub fn fit_view_box(content: &[Rect], padding: f64) -> Rect {
    content
        .iter()
        .filter(|r| [r.x, r.y, r.w, r.h].iter().all(|v| v.is_finite()))
        .copied()
        .reduce(|a, b| a.union(&b))
        .map_or(
            Rect {
                x: 0.0,
                y: 0.0,
                w: 1.0,
                h: 1.0,
            },
            |r| r.grown(padding),
        )
}

/// The map from diagram units (+x right, +y up) to drawing units (y down)
/// that draws `points` `size` units across their larger span, keeping
/// angles (one scale for both axes). Non-finite points are ignored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiagramMap {
    scale: f64,
    centre: [f64; 2],
}

impl DiagramMap {
    /// The map that fits `points` into `size` units.
    pub fn fitting(points: &[[f64; 2]], size: f64) -> DiagramMap {
        let finite = points
            .iter()
            .filter(|p| p[0].is_finite() && p[1].is_finite());
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in finite {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if !(lo[0].is_finite() && lo[1].is_finite()) {
            return DiagramMap {
                scale: 1.0,
                centre: [0.0; 2],
            };
        }
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let scale = if span > 0.0 && (size / span).is_finite() {
            size / span
        } else {
            1.0
        };
        DiagramMap {
            scale,
            centre: [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0],
        }
    }

    /// Where `p` is drawn.
    pub fn drawing_from_diagram(&self, p: [f64; 2]) -> [f64; 2] {
        [
            (p[0] - self.centre[0]) * self.scale,
            -(p[1] - self.centre[1]) * self.scale,
        ]
    }

    /// Drawing units per diagram unit.
    pub fn scale(&self) -> f64 {
        self.scale
    }
}

/// A conservative width of `text` in drawing units at `font_size`, for when
/// the browser cannot measure it (a page not shown yet): wide characters
/// count more.
pub fn estimated_text_width(text: &str, font_size: f64) -> f64 {
    let ems: f64 = text
        .chars()
        .map(|c| match c {
            ' ' | '.' | ',' | ':' | ';' | '(' | ')' | 'i' | 'l' | 'j' | '|' | '!' | '\'' => 0.35,
            'm' | 'w' | 'M' | 'W' | '↺' | '↻' | '—' => 0.95,
            c if c.is_uppercase() => 0.72,
            _ => 0.62,
        })
        .sum();
    ems * font_size
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(anchor: [f64; 2], width: f64) -> LabelRequest {
        LabelRequest {
            anchor,
            clearance: 4.0,
            width,
            height: 16.0,
        }
    }

    const BOX: Rect = Rect {
        x: 0.0,
        y: 0.0,
        w: 400.0,
        h: 300.0,
    };

    #[track_caller]
    fn assert_apart_and_inside(placed: &[PlacedLabel], obstacles: &[Rect], bounds: &Rect) {
        for (i, a) in placed.iter().enumerate() {
            assert!(
                bounds.contains(&a.rect),
                "label {i} {:?} leaves {bounds:?}",
                a.rect
            );
            for (j, b) in placed.iter().enumerate().skip(i + 1) {
                assert!(
                    !a.rect.near(&b.rect, LABEL_GAP - 1e-9),
                    "labels {i} {:?} and {j} {:?} collide",
                    a.rect,
                    b.rect
                );
            }
            for o in obstacles {
                assert!(!a.rect.near(o, 0.0), "label {i} {:?} covers {o:?}", a.rect);
            }
        }
    }

    #[test]
    fn two_labels_at_the_same_point_are_separated_and_stay_inside() {
        // Lesson 03's two torque arrows at hover: both tips at the centre.
        let reqs = [
            request([200.0, 150.0], 150.0),
            request([200.0, 150.0], 160.0),
        ];
        let placed = place_labels(&reqs, &[], &[], &BOX);
        assert_eq!(placed.len(), 2);
        assert_apart_and_inside(&placed, &[], &BOX);
        // The first keeps the place right beside its anchor.
        assert!(!placed[0].leader);
    }

    #[test]
    fn a_label_at_the_right_edge_goes_left_instead_of_out() {
        let reqs = [request([390.0, 150.0], 120.0)];
        let placed = place_labels(&reqs, &[], &[], &BOX);
        assert_apart_and_inside(&placed, &[], &BOX);
        assert!(placed[0].rect.right() <= 390.0, "{:?}", placed[0].rect);
    }

    #[test]
    fn labels_keep_off_markers_and_prefer_not_to_cross_lines() {
        // A marker right of the anchor, and a line running left from it.
        let marker = Rect::around(230.0, 150.0, 10.0);
        let line = ([200.0, 150.0], [20.0, 150.0]);
        let reqs = [request([200.0, 150.0], 40.0)];
        let placed = place_labels(&reqs, &[marker], &[line], &BOX);
        assert_apart_and_inside(&placed, &[marker], &BOX);
        assert!(
            !placed[0].rect.crosses(line.0, line.1),
            "{:?}",
            placed[0].rect
        );
    }

    #[test]
    fn many_crowded_labels_all_find_free_places() {
        // Four motors' labels and two arrow labels near the middle, as in
        // lesson 03's layout diagram.
        let motors = [[320.0, 40.0], [80.0, 40.0], [80.0, 260.0], [320.0, 260.0]];
        let mut reqs: Vec<LabelRequest> = motors.iter().map(|&m| request(m, 130.0)).collect();
        reqs.push(request([205.0, 148.0], 110.0));
        reqs.push(request([210.0, 152.0], 160.0));
        let obstacles: Vec<Rect> = motors
            .iter()
            .map(|m| Rect::around(m[0], m[1], 10.0))
            .collect();
        let bounds = Rect {
            x: -200.0,
            y: -100.0,
            w: 800.0,
            h: 500.0,
        };
        let placed = place_labels(&reqs, &obstacles, &[], &bounds);
        assert_apart_and_inside(&placed, &obstacles, &bounds);
    }

    #[test]
    fn with_no_free_place_a_label_still_stays_inside() {
        let tiny = Rect {
            x: 0.0,
            y: 0.0,
            w: 100.0,
            h: 20.0,
        };
        let reqs = [request([50.0, 10.0], 90.0), request([50.0, 10.0], 90.0)];
        let placed = place_labels(&reqs, &[], &[], &tiny);
        for p in &placed {
            assert!(tiny.contains(&p.rect), "{:?}", p.rect);
        }
    }

    #[test]
    fn the_view_box_holds_everything_with_its_padding() {
        let a = Rect::around(0.0, 0.0, 10.0);
        let b = Rect {
            x: 30.0,
            y: -50.0,
            w: 100.0,
            h: 16.0,
        };
        let v = fit_view_box(&[a, b], 8.0);
        assert!(
            v.contains(&a.grown(8.0)) && v.contains(&b.grown(8.0)),
            "{v:?}"
        );
        assert_eq!(
            v,
            Rect {
                x: -18.0,
                y: -58.0,
                w: 156.0,
                h: 76.0
            }
        );
        assert_eq!(fit_view_box(&[], 8.0).w, 1.0);
    }

    #[test]
    fn the_map_keeps_angles_and_puts_up_on_top() {
        let m = DiagramMap::fitting(&[[-0.2, -0.1], [0.2, 0.1], [f64::NAN, 0.0]], 400.0);
        // Tolerance: a few ulps of the division and products.
        let close =
            |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9;
        assert!((m.scale() - 1000.0).abs() < 1e-9, "{}", m.scale());
        assert!(close(m.drawing_from_diagram([0.2, 0.1]), [200.0, -100.0]));
        assert!(close(m.drawing_from_diagram([0.0, 0.0]), [0.0, 0.0]));
        // One point only: no span, the identity scale, nothing infinite.
        let one = DiagramMap::fitting(&[[3.0, 4.0]], 400.0);
        assert_eq!(one.drawing_from_diagram([3.0, 4.0]), [0.0, 0.0]);
    }

    #[test]
    fn a_segment_through_a_box_crosses_it_and_one_beside_does_not() {
        let r = Rect {
            x: 10.0,
            y: 10.0,
            w: 10.0,
            h: 10.0,
        };
        assert!(r.crosses([0.0, 15.0], [30.0, 15.0]));
        assert!(r.crosses([15.0, 15.0], [15.0, 16.0]));
        assert!(!r.crosses([0.0, 0.0], [30.0, 5.0]));
        assert!(!r.crosses([0.0, 25.0], [30.0, 25.0]));
    }

    #[test]
    fn estimates_grow_with_the_text() {
        assert!(estimated_text_width("motor 4: 600 rad/s ↻", 13.0) > 100.0);
        assert!(estimated_text_width("x", 13.0) < estimated_text_width("x forward", 13.0));
    }
}
