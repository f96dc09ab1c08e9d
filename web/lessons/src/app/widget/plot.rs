//! The line-plot drawer: an SVG with the axes' ranges and units, and one
//! labelled line per series (colour and dash pattern). Every text has its
//! own place, measured in the page: the range labels beside the axes, the
//! y unit above the y axis, the x name under the x axis and the legend
//! below that, wrapped into rows; so no text covers another or leaves the
//! drawing. The drawing takes its box's width up to its natural size.

use super::diagram::num;
use super::{COLOURS, DASHES, INK, svg_text, text_width};
use crate::app::dom::{el, svg};
use crate::app::lessons::append;
use crate::widget_format::{format_number, with_unit};
use quadlab_lab::lessons::view::Series;
use web_sys::{Document, Element};

/// Natural width of a plot \[user units = CSS px\].
const WIDTH: f64 = 720.0;
/// Height of the plot area \[user units\].
const PLOT_HEIGHT: f64 = 220.0;
/// Text size and the height of one line of text \[user units\].
const FONT_SIZE: f64 = 12.0;
const LINE: f64 = 18.0;
/// Length of a legend entry's line sample \[user units\].
const SAMPLE: f64 = 28.0;

/// Put text element `t` with its left end (`anchor` "start"), right end
/// ("end") or middle ("middle") at `x`, vertically centred on `y`.
fn place(t: &Option<Element>, x: f64, y: f64, anchor: &str) {
    if let Some(t) = t {
        let _ = t.set_attribute("x", &num(x));
        let _ = t.set_attribute("y", &num(y));
        let _ = t.set_attribute("text-anchor", anchor);
        let _ = t.set_attribute("dominant-baseline", "central");
    }
}

#[allow(clippy::too_many_arguments)]
pub(super) fn draw_plot(
    document: &Document,
    out: &Element,
    label: &str,
    x_label: &str,
    x_unit: &str,
    y_unit: &str,
    x: &[f64],
    series: &[Series],
) {
    let last: Vec<String> = series
        .iter()
        .map(|s| {
            format!(
                "{} ends at {}",
                s.label,
                with_unit(s.y.last().copied().unwrap_or(f64::NAN), y_unit)
            )
        })
        .collect();
    let description = format!(
        "{label}: {x_label} [{x_unit}] against [{y_unit}]; {}",
        last.join("; ")
    );
    let (Some(figure), Some(root)) = (
        el(document, "figure", "view-figure view-plot", ""),
        svg(
            document,
            "svg",
            &[
                ("role", "img".to_owned()),
                ("aria-label", description),
                ("font-family", "system-ui, sans-serif".to_owned()),
            ],
        ),
    ) else {
        return;
    };
    // In the page first, so that the texts can be measured.
    append(out, &Some(figure.clone()));
    append(&figure, &Some(root.clone()));
    append(&figure, &el(document, "figcaption", "", label));
    let background = svg(document, "rect", &[("fill", "#1b2028".to_owned())]);
    append(&root, &background);

    let finite = |v: &&f64| v.is_finite();
    let (x0, x1) = min_max(x.iter().filter(finite).copied());
    let (y0, y1) = min_max(
        series
            .iter()
            .flat_map(|s| s.y.iter())
            .filter(finite)
            .copied(),
    );
    let text = |content: &str| svg_text(document, &root, FONT_SIZE, content, INK);
    let y_top = text(&format_number(y1));
    let y_bottom = text(&format_number(y0));
    let y_name = text(&format!("[{y_unit}]"));
    let x_left = text(&format_number(x0));
    let x_right = text(&format_number(x1));
    let x_name = text(&format!("{x_label} [{x_unit}]"));
    let legend: Vec<Option<Element>> = series.iter().map(|s| text(&s.label)).collect();
    // Measured once everything is in (one layout).
    let (w_top, w_bottom, w_name, w_x_name) = (
        text_width(&y_top, FONT_SIZE),
        text_width(&y_bottom, FONT_SIZE),
        text_width(&y_name, FONT_SIZE),
        text_width(&x_name, FONT_SIZE),
    );
    let legend: Vec<(Option<Element>, f64)> = legend
        .into_iter()
        .map(|t| {
            let w = text_width(&t, FONT_SIZE);
            (t, w)
        })
        .collect();

    let widest_entry = legend
        .iter()
        .map(|(_, w)| SAMPLE + 6.0 + w)
        .fold(0.0f64, f64::max);
    let left = w_top.max(w_bottom) + 14.0;
    // Wide enough for the widest legend entry, the x name and the y unit.
    let width = WIDTH
        .max(left + widest_entry + 14.0)
        .max(left + w_x_name + 14.0)
        .max(left + 4.0 + w_name + 14.0);
    let right = width - 14.0;
    let (top, bottom) = (LINE + 8.0, LINE + 8.0 + PLOT_HEIGHT);
    let px = |v: f64| left + (v - x0) / (x1 - x0).max(f64::MIN_POSITIVE) * (right - left);
    let py = |v: f64| bottom - (v - y0) / (y1 - y0).max(f64::MIN_POSITIVE) * (bottom - top);

    append(
        &root,
        &svg(
            document,
            "polyline",
            &[
                (
                    "points",
                    format!(
                        "{},{} {},{} {},{}",
                        num(left),
                        num(top),
                        num(left),
                        num(bottom),
                        num(right),
                        num(bottom)
                    ),
                ),
                ("fill", "none".to_owned()),
                ("stroke", INK.to_owned()),
            ],
        ),
    );
    // The range labels beside the axes, the y unit over the y axis, the
    // x name under the x range.
    place(&y_top, left - 6.0, top, "end");
    place(&y_bottom, left - 6.0, bottom, "end");
    place(&y_name, left + 4.0, top - LINE / 2.0 - 2.0, "start");
    place(&x_left, left, bottom + LINE / 2.0 + 4.0, "start");
    place(&x_right, right, bottom + LINE / 2.0 + 4.0, "end");
    place(
        &x_name,
        (left + right) / 2.0,
        bottom + LINE * 1.5 + 4.0,
        "middle",
    );

    // The lines, each split where a value is not finite.
    for (k, s) in series.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let dash: Vec<String> = DASHES[k % DASHES.len()]
            .iter()
            .map(|d| format!("{d}"))
            .collect();
        let mut runs: Vec<Vec<String>> = vec![Vec::new()];
        for (xv, yv) in x.iter().zip(&s.y) {
            if xv.is_finite() && yv.is_finite() {
                if let Some(run) = runs.last_mut() {
                    run.push(format!("{},{}", num(px(*xv)), num(py(*yv))));
                }
            } else if runs.last().is_some_and(|r| !r.is_empty()) {
                runs.push(Vec::new());
            }
        }
        for run in runs.iter().filter(|r| !r.is_empty()) {
            append(&root, &series_line(document, &run.join(" "), colour, &dash));
        }
    }

    // The legend: the same dash pattern and the name, in rows under the axes.
    let (mut lx, mut ly) = (left, bottom + LINE * 2.5 + 10.0);
    for (k, (t, w)) in legend.iter().enumerate() {
        let entry = SAMPLE + 6.0 + w;
        if lx > left && lx + entry > right {
            lx = left;
            ly += LINE;
        }
        let colour = COLOURS[k % COLOURS.len()];
        let dash: Vec<String> = DASHES[k % DASHES.len()]
            .iter()
            .map(|d| format!("{d}"))
            .collect();
        let sample = format!("{},{} {},{}", num(lx), num(ly), num(lx + SAMPLE), num(ly));
        append(&root, &series_line(document, &sample, colour, &dash));
        place(t, lx + SAMPLE + 6.0, ly, "start");
        lx += entry + 18.0;
    }
    let height = if legend.is_empty() {
        bottom + LINE * 2.0 + 8.0
    } else {
        ly + LINE / 2.0 + 8.0
    };
    let _ = root.set_attribute("viewBox", &format!("0 0 {} {}", num(width), num(height)));
    let _ = root.set_attribute("width", &num(width));
    let _ = root.set_attribute("height", &num(height));
    // Natural size at most; narrower boxes scale it down (CSS width 100%).
    let _ = root.set_attribute("style", &format!("max-width: {}px", num(width)));
    if let Some(b) = &background {
        let _ = b.set_attribute("width", &num(width));
        let _ = b.set_attribute("height", &num(height));
    }
}

fn series_line(
    document: &Document,
    points: &str,
    colour: &str,
    dash: &[String],
) -> Option<Element> {
    let line = svg(
        document,
        "polyline",
        &[
            ("points", points.to_owned()),
            ("fill", "none".to_owned()),
            ("stroke", colour.to_owned()),
            ("stroke-width", "2".to_owned()),
        ],
    )?;
    if !dash.is_empty() {
        let _ = line.set_attribute("stroke-dasharray", &dash.join(" "));
    }
    Some(line)
}

fn min_max(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !(lo.is_finite() && hi.is_finite()) {
        (0.0, 1.0)
    } else if hi - lo < 1e-12 {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    }
}
