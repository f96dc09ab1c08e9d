//! The line-plot drawer: a canvas with the axes' ranges and units, and one
//! labelled line per series (colour and dash pattern).

use super::{COLOURS, DASHES, INK};
use crate::app::dom::el;
use crate::app::lessons::append;
use crate::widget_format::{format_number, with_unit};
use quadlab_lab::lessons::view::Series;
use wasm_bindgen::JsCast;
use web_sys::{CanvasRenderingContext2d, Document, Element, HtmlCanvasElement};

fn canvas(
    document: &Document,
    out: &Element,
    label: &str,
    width: u32,
    height: u32,
) -> Option<CanvasRenderingContext2d> {
    let figure = el(document, "figure", "view-figure", "")?;
    let canvas = document
        .create_element("canvas")
        .ok()?
        .dyn_into::<HtmlCanvasElement>()
        .ok()?;
    canvas.set_width(width);
    canvas.set_height(height);
    let _ = canvas.set_attribute("role", "img");
    let _ = canvas.set_attribute("aria-label", label);
    let _ = figure.append_child(&canvas);
    append(&figure, &el(document, "figcaption", "", label));
    let _ = out.append_child(&figure);
    canvas
        .get_context("2d")
        .ok()??
        .dyn_into::<CanvasRenderingContext2d>()
        .ok()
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
    let (w, h) = (520.0, 260.0);
    let Some(ctx) = canvas(document, out, &description, w as u32, h as u32) else {
        return;
    };
    let finite = |v: &&f64| v.is_finite();
    let (x0, x1) = min_max(x.iter().filter(finite).copied());
    let (y0, y1) = min_max(
        series
            .iter()
            .flat_map(|s| s.y.iter())
            .filter(finite)
            .copied(),
    );
    let (left, right, top, bottom) = (64.0, w - 12.0, 12.0, h - 40.0);
    let px = |v: f64| left + (v - x0) / (x1 - x0).max(f64::MIN_POSITIVE) * (right - left);
    let py = |v: f64| bottom - (v - y0) / (y1 - y0).max(f64::MIN_POSITIVE) * (bottom - top);
    ctx.set_fill_style_str("#1b2028");
    ctx.fill_rect(0.0, 0.0, w, h);
    ctx.set_stroke_style_str(INK);
    ctx.set_fill_style_str(INK);
    ctx.set_line_width(1.0);
    ctx.set_font("12px system-ui, sans-serif");
    ctx.begin_path();
    ctx.move_to(left, top);
    ctx.line_to(left, bottom);
    ctx.line_to(right, bottom);
    ctx.stroke();
    let _ = ctx.fill_text(&format_number(y1), 4.0, top + 10.0);
    let _ = ctx.fill_text(&format_number(y0), 4.0, bottom);
    let _ = ctx.fill_text(&format!("[{y_unit}]"), 4.0, (top + bottom) / 2.0);
    let _ = ctx.fill_text(&format_number(x0), left, bottom + 14.0);
    let _ = ctx.fill_text(&format_number(x1), right - 40.0, bottom + 14.0);
    let _ = ctx.fill_text(
        &format!("{x_label} [{x_unit}]"),
        (left + right) / 2.0 - 40.0,
        bottom + 30.0,
    );
    for (k, s) in series.iter().enumerate() {
        let dash = js_sys::Array::new();
        for d in DASHES[k % DASHES.len()] {
            dash.push(&(*d).into());
        }
        let _ = ctx.set_line_dash(&dash);
        ctx.set_stroke_style_str(COLOURS[k % COLOURS.len()]);
        ctx.set_line_width(2.0);
        ctx.begin_path();
        let mut started = false;
        for (xv, yv) in x.iter().zip(&s.y) {
            if !(xv.is_finite() && yv.is_finite()) {
                started = false;
                continue;
            }
            if started {
                ctx.line_to(px(*xv), py(*yv));
            } else {
                ctx.move_to(px(*xv), py(*yv));
                started = true;
            }
        }
        ctx.stroke();
        // Legend: the same dash pattern, and the name in text.
        let ly = top + 14.0 + 16.0 * k as f64;
        ctx.begin_path();
        ctx.move_to(right - 150.0, ly - 4.0);
        ctx.line_to(right - 120.0, ly - 4.0);
        ctx.stroke();
        ctx.set_fill_style_str(INK);
        let _ = ctx.fill_text(&s.label, right - 114.0, ly);
    }
    let _ = ctx.set_line_dash(&js_sys::Array::new());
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
