//! The 2D diagram drawer: arrows and markers in SVG.

use super::{COLOURS, INK};
use crate::app::dom::{el, svg};
use crate::app::lessons::append;
use crate::widget_format::format_number;
use quadlab_lab::lessons::view::{Arrow2d, Marker2d};
use web_sys::{Document, Element};

pub(super) fn draw_diagram(
    document: &Document,
    out: &Element,
    label: &str,
    unit: &str,
    arrows: &[Arrow2d],
    markers: &[Marker2d],
) {
    let points = arrows
        .iter()
        .flat_map(|a| [a.from, a.to])
        .chain(markers.iter().map(|m| m.at));
    let extent = points
        .flat_map(|p| [p[0].abs(), p[1].abs()])
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        .max(1e-9)
        * 1.25;
    let size = 280.0;
    let map = |p: [f64; 2]| {
        (
            size / 2.0 + p[0] / extent * size / 2.0,
            size / 2.0 - p[1] / extent * size / 2.0,
        )
    };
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
        .collect();
    let Some(figure) = el(document, "figure", "view-figure", "") else {
        return;
    };
    let Some(root) = svg(
        document,
        "svg",
        &[
            ("viewBox", format!("0 0 {size} {size}")),
            ("width", format!("{size}")),
            ("height", format!("{size}")),
            ("role", "img".to_owned()),
            ("aria-label", format!("{label}: {}", description.join("; "))),
        ],
    ) else {
        return;
    };
    append(
        &root,
        &svg(
            document,
            "rect",
            &[
                ("width", format!("{size}")),
                ("height", format!("{size}")),
                ("fill", "#1b2028".to_owned()),
            ],
        ),
    );
    for (k, a) in arrows.iter().enumerate() {
        let ((x0, y0), (x1, y1)) = (map(a.from), map(a.to));
        let colour = COLOURS[k % COLOURS.len()];
        append(
            &root,
            &svg(
                document,
                "line",
                &[
                    ("x1", format!("{x0}")),
                    ("y1", format!("{y0}")),
                    ("x2", format!("{x1}")),
                    ("y2", format!("{y1}")),
                    ("stroke", colour.to_owned()),
                    ("stroke-width", "2".to_owned()),
                ],
            ),
        );
        // Arrow head: a small circle at the tip (shape, not colour, marks it).
        append(
            &root,
            &svg(
                document,
                "circle",
                &[
                    ("cx", format!("{x1}")),
                    ("cy", format!("{y1}")),
                    ("r", "4".to_owned()),
                    ("fill", colour.to_owned()),
                ],
            ),
        );
        if let Some(t) = svg(
            document,
            "text",
            &[
                ("x", format!("{}", x1 + 6.0)),
                ("y", format!("{}", y1 - 6.0)),
                ("fill", INK.to_owned()),
                ("font-size", "12".to_owned()),
            ],
        ) {
            t.set_text_content(Some(&a.label));
            append(&root, &Some(t));
        }
    }
    for m in markers {
        let (x, y) = map(m.at);
        append(
            &root,
            &svg(
                document,
                "circle",
                &[
                    ("cx", format!("{x}")),
                    ("cy", format!("{y}")),
                    ("r", "10".to_owned()),
                    ("fill", "none".to_owned()),
                    ("stroke", INK.to_owned()),
                ],
            ),
        );
        let spin = match m.ccw {
            Some(true) => " ↺",
            Some(false) => " ↻",
            None => "",
        };
        if let Some(t) = svg(
            document,
            "text",
            &[
                ("x", format!("{}", x + 12.0)),
                ("y", format!("{}", y + 4.0)),
                ("fill", INK.to_owned()),
                ("font-size", "12".to_owned()),
            ],
        ) {
            t.set_text_content(Some(&format!("{}{spin}", m.label)));
            append(&root, &Some(t));
        }
    }
    append(&figure, &Some(root));
    append(
        &figure,
        &el(
            document,
            "figcaption",
            "",
            &format!(
                "{label} (coordinates in {unit}; ↺ counter-clockwise, ↻ clockwise seen from above)"
            ),
        ),
    );
    append(out, &Some(figure));
}
