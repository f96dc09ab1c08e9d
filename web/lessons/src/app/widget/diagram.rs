//! The 2D diagram drawer: arrows, markers and the frame's axes in SVG. The
//! labels are measured in the page and placed by the pure
//! [`place_labels`] (no two overlap, none covers a marker, far ones get a
//! leader line); the view box is fitted around everything drawn, and the
//! drawing takes its box's width up to its natural size.

use super::{AXIS_COLOURS, COLOURS, INK, svg_text, text_width};
use crate::app::dom::{el, svg};
use crate::app::lessons::append;
use crate::diagram_layout::{DiagramMap, LabelRequest, Rect, fit_view_box, place_labels};
use crate::widget_format::format_number;
use quadlab_lab::lessons::view::{Arrow2d, DiagramAxes, Marker2d};
use web_sys::{Document, Element};

/// The span of the drawn geometry at natural size \[drawing units = CSS px\].
const GEOMETRY_SIZE: f64 = 360.0;
/// Label font size \[drawing units\].
const FONT_SIZE: f64 = 13.0;
/// Label box height \[drawing units\].
const LABEL_HEIGHT: f64 = FONT_SIZE * 1.3;
/// Radius of a marker's circle and of an arrow's tip \[drawing units\].
const MARKER_RADIUS: f64 = 10.0;
const TIP_RADIUS: f64 = 4.0;
/// Length of an axis' arrow head \[drawing units\].
const HEAD: f64 = 9.0;

/// The axes `axes` names: (label, direction in diagram units, colour).
fn axis_lines(axes: DiagramAxes) -> Vec<(&'static str, [f64; 2], &'static str)> {
    let [x, y, z] = AXIS_COLOURS;
    match axes {
        DiagramAxes::None => vec![],
        DiagramAxes::BodyFromAbove => vec![
            ("body x (forward)", [1.0, 0.0], x),
            ("body y (left)", [0.0, 1.0], y),
        ],
        DiagramAxes::WorldFromAbove => {
            vec![("world x", [1.0, 0.0], x), ("world y", [0.0, 1.0], y)]
        }
        DiagramAxes::WorldXz => vec![("world x", [1.0, 0.0], x), ("world z", [0.0, 1.0], z)],
    }
}

pub(super) fn num(v: f64) -> String {
    format!("{v:.2}")
}

fn line(
    document: &Document,
    a: [f64; 2],
    b: [f64; 2],
    colour: &str,
    width: f64,
) -> Option<Element> {
    svg(
        document,
        "line",
        &[
            ("x1", num(a[0])),
            ("y1", num(a[1])),
            ("x2", num(b[0])),
            ("y2", num(b[1])),
            ("stroke", colour.to_owned()),
            ("stroke-width", format!("{width}")),
        ],
    )
}

fn circle(document: &Document, c: [f64; 2], r: f64, fill: &str, stroke: &str) -> Option<Element> {
    svg(
        document,
        "circle",
        &[
            ("cx", num(c[0])),
            ("cy", num(c[1])),
            ("r", format!("{r}")),
            ("fill", fill.to_owned()),
            ("stroke", stroke.to_owned()),
        ],
    )
}

pub(super) fn draw_diagram(
    document: &Document,
    out: &Element,
    label: &str,
    unit: &str,
    arrows: &[Arrow2d],
    markers: &[Marker2d],
    axes: DiagramAxes,
) {
    let finite = |p: &[f64; 2]| p[0].is_finite() && p[1].is_finite();
    let arrows: Vec<&Arrow2d> = arrows
        .iter()
        .filter(|a| finite(&a.from) && finite(&a.to))
        .collect();
    let markers: Vec<&Marker2d> = markers.iter().filter(|m| finite(&m.at)).collect();
    let mut points: Vec<[f64; 2]> = arrows
        .iter()
        .flat_map(|a| [a.from, a.to])
        .chain(markers.iter().map(|m| m.at))
        .chain([[0.0, 0.0]])
        .collect();
    // The axes are half as long as the farthest point is from the origin.
    let reach = points
        .iter()
        .map(|p| p[0].hypot(p[1]))
        .fold(0.0f64, f64::max);
    let axis_length = if reach > 0.0 { reach * 0.5 } else { 1.0 };
    let axis_lines = axis_lines(axes);
    points.extend(
        axis_lines
            .iter()
            .map(|(_, d, _)| [d[0] * axis_length, d[1] * axis_length]),
    );
    let map = DiagramMap::fitting(&points, GEOMETRY_SIZE);
    let at = |p: [f64; 2]| map.drawing_from_diagram(p);

    let description: Vec<String> = arrows
        .iter()
        .map(|a| {
            format!(
                "{} from ({}, {}) to ({}, {}) {unit}",
                a.label,
                format_number(a.from[0]),
                format_number(a.from[1]),
                format_number(a.to[0]),
                format_number(a.to[1])
            )
        })
        .chain(
            axis_lines
                .iter()
                .map(|(name, _, _)| format!("axis {name} drawn")),
        )
        .collect();
    let (Some(figure), Some(root)) = (
        el(document, "figure", "view-figure view-diagram", ""),
        svg(
            document,
            "svg",
            &[
                ("role", "img".to_owned()),
                ("aria-label", format!("{label}: {}", description.join("; "))),
                ("font-family", "system-ui, sans-serif".to_owned()),
            ],
        ),
    ) else {
        return;
    };
    // In the page first, so that the labels can be measured.
    append(out, &Some(figure.clone()));
    append(&figure, &Some(root.clone()));
    let background = svg(document, "rect", &[("fill", "#1b2028".to_owned())]);
    append(&root, &background);

    // Shapes, and the boxes the labels must keep off.
    let mut shapes: Vec<Rect> = Vec::new();
    let mut obstacles: Vec<Rect> = Vec::new();
    let mut lines: Vec<([f64; 2], [f64; 2])> = Vec::new();
    let mut anchors: Vec<([f64; 2], f64)> = Vec::new();
    let mut texts: Vec<Option<Element>> = Vec::new();
    let o = at([0.0, 0.0]);
    let mut axis_texts = Vec::new();
    for (name, dir, colour) in &axis_lines {
        let tip = at([dir[0] * axis_length, dir[1] * axis_length]);
        let len = (tip[0] - o[0]).hypot(tip[1] - o[1]).max(1e-9);
        let (ux, uy) = ((tip[0] - o[0]) / len, (tip[1] - o[1]) / len);
        let base = [tip[0] - ux * HEAD, tip[1] - uy * HEAD];
        append(&root, &line(document, o, base, colour, 1.5));
        let head = format!(
            "{},{} {},{} {},{}",
            num(tip[0]),
            num(tip[1]),
            num(base[0] - uy * HEAD * 0.45),
            num(base[1] + ux * HEAD * 0.45),
            num(base[0] + uy * HEAD * 0.45),
            num(base[1] - ux * HEAD * 0.45),
        );
        append(
            &root,
            &svg(
                document,
                "polygon",
                &[("points", head), ("fill", (*colour).to_owned())],
            ),
        );
        let head_box = Rect::around(tip[0], tip[1], HEAD * 0.5);
        shapes.push(head_box);
        shapes.push(Rect::around(o[0], o[1], 1.0));
        obstacles.push(head_box);
        lines.push((o, tip));
        axis_texts.push((*name, *colour, tip));
    }
    for (k, a) in arrows.iter().enumerate() {
        let (from, to) = (at(a.from), at(a.to));
        let colour = COLOURS[k % COLOURS.len()];
        append(&root, &line(document, from, to, colour, 2.0));
        // Arrow head: a small disc at the tip (shape, not colour, marks it).
        append(&root, &circle(document, to, TIP_RADIUS, colour, "none"));
        let tip_box = Rect::around(to[0], to[1], TIP_RADIUS);
        shapes.push(tip_box);
        shapes.push(Rect::around(from[0], from[1], 1.0));
        obstacles.push(tip_box);
        lines.push((from, to));
    }
    for m in &markers {
        let c = at(m.at);
        append(&root, &circle(document, c, MARKER_RADIUS, "none", INK));
        let marker_box = Rect::around(c[0], c[1], MARKER_RADIUS);
        shapes.push(marker_box);
        obstacles.push(marker_box);
    }
    // Leader lines go under the labels: they are inserted before this.
    let labels_start = svg(document, "g", &[]);
    append(&root, &labels_start);
    // Markers first (fixed at the drawing's edge, the most constrained),
    // then the arrows' tips, then the axes.
    for m in &markers {
        let spin = match m.ccw {
            Some(true) => " ↺",
            Some(false) => " ↻",
            None => "",
        };
        texts.push(svg_text(
            document,
            &root,
            FONT_SIZE,
            &format!("{}{spin}", m.label),
            INK,
        ));
        anchors.push((at(m.at), MARKER_RADIUS));
    }
    for a in &arrows {
        texts.push(svg_text(document, &root, FONT_SIZE, &a.label, INK));
        anchors.push((at(a.to), TIP_RADIUS));
    }
    for (name, colour, tip) in &axis_texts {
        texts.push(svg_text(document, &root, FONT_SIZE, name, colour));
        anchors.push((*tip, HEAD * 0.5));
    }
    let requests: Vec<LabelRequest> = texts
        .iter()
        .zip(&anchors)
        .map(|(t, &(anchor, clearance))| LabelRequest {
            anchor,
            clearance,
            width: text_width(t, FONT_SIZE),
            height: LABEL_HEIGHT,
        })
        .collect();
    let geometry = fit_view_box(&shapes, 0.0);
    let widest = requests.iter().map(|r| r.width).fold(0.0f64, f64::max);
    let bounds = Rect {
        x: geometry.x - widest - 3.0 * LABEL_HEIGHT,
        y: geometry.y - 6.0 * LABEL_HEIGHT,
        w: geometry.w + 2.0 * widest + 6.0 * LABEL_HEIGHT,
        h: geometry.h + 12.0 * LABEL_HEIGHT,
    };
    let placed = place_labels(&requests, &obstacles, &lines, &bounds);
    for ((t, p), req) in texts.iter().zip(&placed).zip(&requests) {
        if let Some(t) = t {
            let _ = t.set_attribute("x", &num(p.rect.x + 1.0));
            let _ = t.set_attribute("y", &num(p.rect.y + p.rect.h / 2.0));
            let _ = t.set_attribute("dominant-baseline", "central");
        }
        if p.leader {
            let end = p.rect.nearest_point(req.anchor);
            let (dx, dy) = (end[0] - req.anchor[0], end[1] - req.anchor[1]);
            let d = dx.hypot(dy).max(1e-9);
            let start = [
                req.anchor[0] + dx / d * req.clearance,
                req.anchor[1] + dy / d * req.clearance,
            ];
            if let (Some(leader), Some(before)) =
                (line(document, start, end, "#7d8894", 1.0), &labels_start)
            {
                let before: &web_sys::Node = before;
                let _ = root.insert_before(&leader, Some(before));
            }
        }
        shapes.push(p.rect);
    }
    let view = fit_view_box(&shapes, 8.0);
    let _ = root.set_attribute(
        "viewBox",
        &format!(
            "{} {} {} {}",
            num(view.x),
            num(view.y),
            num(view.w),
            num(view.h)
        ),
    );
    let _ = root.set_attribute("width", &num(view.w));
    let _ = root.set_attribute("height", &num(view.h));
    // Natural size at most; narrower boxes scale it down (CSS width 100%).
    let _ = root.set_attribute("style", &format!("max-width: {}px", num(view.w)));
    if let Some(b) = &background {
        for (k, v) in [
            ("x", view.x),
            ("y", view.y),
            ("width", view.w),
            ("height", view.h),
        ] {
            let _ = b.set_attribute(k, &num(v));
        }
    }
    let axes_note = match axes {
        DiagramAxes::None => "",
        _ => "; axes x red, y green, z blue as in the 3D view",
    };
    append(
        &figure,
        &el(
            document,
            "figcaption",
            "",
            &format!(
                "{label} (coordinates in {unit}; ↺ counter-clockwise, ↻ clockwise seen from above{axes_note})"
            ),
        ),
    );
}
