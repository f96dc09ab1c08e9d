//! Live lesson widgets, mounted generically from the registry: one control
//! per parameter (slider + number field with its unit, or a select), and on
//! every change the widget's `compute` (which calls `quadlab-core`) and a
//! redraw of each `ViewItem`. All text goes in as text.

use super::dom;
use super::lessons::{append, el};
use crate::widget_format::{
    format_number, parse_number, position_of, slider_steps, value_at, with_unit,
};
use nalgebra::Vector3;
use quadlab_core::kinematics::rotation::{EulerTrig, world_from_body_eq1};
use quadlab_lab::lessons::registry::{self, ParamKind, Widget};
use quadlab_lab::lessons::render::parse_pairs;
use quadlab_lab::lessons::view::{Arrow2d, Frame3d, Marker2d, ParamValue, Series, ViewItem};
use std::rc::Rc;
use wasm_bindgen::{JsCast, JsValue};
use web_sys::{
    CanvasRenderingContext2d, Document, Element, Event, HtmlCanvasElement, HtmlElement,
    HtmlInputElement, HtmlSelectElement,
};

const SVG: &str = "http://www.w3.org/2000/svg";

/// One control: the parameter name and how to read its current value.
enum Control {
    Number(HtmlInputElement),
    Choice(HtmlSelectElement),
}

struct Mounted {
    widget: &'static Widget,
    controls: Vec<(&'static str, Control)>,
    output: Element,
    error: Element,
    document: Document,
}

/// Replace the static fallback of a `.widget` holder with live controls.
pub fn mount(document: &Document, holder: &Element) {
    let name = holder.get_attribute("data-widget").unwrap_or_default();
    let Some(widget) = registry::widget(&name) else {
        return;
    };
    let given = parse_pairs(&holder.get_attribute("data-params").unwrap_or_default());
    let refs: Vec<(&str, &str)> = given
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect();
    let (start, start_error) = match widget.inputs(&refs) {
        Ok(inputs) => (inputs, None),
        Err((_, e)) => (widget.inputs(&[]).unwrap_or_default(), Some(e)),
    };
    // The static fallback stays for print; CSS hides it on screen once mounted.
    let id = holder.id();
    let Some(controls_box) = el(document, "div", "widget-controls", "") else {
        return;
    };
    let mut controls = Vec::new();
    for param in widget.params {
        let value = start
            .values
            .iter()
            .find(|(n, _)| *n == param.name)
            .map_or(param.default.clone(), |(_, v)| v.clone());
        let field_id = format!("{id}-{}", param.name);
        let Some(row) = el(document, "div", "widget-param", "") else {
            continue;
        };
        match (param.kind, value) {
            (ParamKind::Number { min, max, unit }, value) => {
                let x = match value {
                    ParamValue::Number(x) => x,
                    ParamValue::Choice(_) => min,
                };
                append_label(
                    document,
                    &row,
                    &format!("{} ({}) [{unit}]", param.doc, param.name),
                    &field_id,
                );
                let slider = number_input(document, "range", &format!("{field_id}-slider"));
                let field = number_input(document, "number", &field_id);
                let (Some(slider), Some(field)) = (slider, field) else {
                    continue;
                };
                let steps = slider_steps(min, max);
                let _ = slider.set_attribute("min", "0");
                let _ = slider.set_attribute("max", &steps.to_string());
                let _ = slider.set_attribute("step", "1");
                let _ =
                    slider.set_attribute("aria-label", &format!("{} slider [{unit}]", param.doc));
                slider.set_value(&position_of(min, max, x).to_string());
                let _ = slider.set_attribute("aria-valuetext", &with_unit(x, unit));
                let _ = field.set_attribute("min", &format!("{min}"));
                let _ = field.set_attribute("max", &format!("{max}"));
                let _ = field.set_attribute("step", "any");
                field.set_value(&format!("{x}"));
                let _ = row.append_child(&slider);
                let _ = row.append_child(&field);
                append(&row, &el(document, "span", "unit", unit));
                // Slider → field (the field holds the value read by compute).
                let (s, f) = (slider.clone(), field.clone());
                dom::listen(&slider, "input", move |_: Event| {
                    let pos = s.value().parse::<u32>().unwrap_or(0);
                    let v = value_at(min, max, pos);
                    f.set_value(&format_number(v));
                    let _ = s.set_attribute("aria-valuetext", &with_unit(v, unit));
                });
                let (s, f) = (slider.clone(), field.clone());
                dom::listen(&field, "input", move |_: Event| {
                    if let Some(v) = parse_number(&f.value()) {
                        s.set_value(&position_of(min, max, v).to_string());
                        let _ = s.set_attribute("aria-valuetext", &with_unit(v, unit));
                    }
                });
                controls.push((param.name, Control::Number(field)));
                controls.push((param.name, Control::Number(slider)));
            }
            (ParamKind::Choice(choices), value) => {
                append_label(
                    document,
                    &row,
                    &format!("{} ({})", param.doc, param.name),
                    &field_id,
                );
                let Some(select) = document
                    .create_element("select")
                    .ok()
                    .and_then(|s| s.dyn_into::<HtmlSelectElement>().ok())
                else {
                    continue;
                };
                select.set_id(&field_id);
                let current = match value {
                    ParamValue::Choice(c) => c,
                    ParamValue::Number(_) => choices.first().copied().unwrap_or(""),
                };
                for choice in choices {
                    if let Some(o) = el(document, "option", "", choice) {
                        let _ = o.set_attribute("value", choice);
                        if *choice == current {
                            let _ = o.set_attribute("selected", "");
                        }
                        append(&select, &Some(o));
                    }
                }
                let _ = row.append_child(&select);
                controls.push((param.name, Control::Choice(select)));
            }
        }
        let _ = controls_box.append_child(&row);
    }
    let (Some(output), Some(error)) = (
        el(document, "div", "widget-output", ""),
        el(document, "p", "widget-error", ""),
    ) else {
        return;
    };
    let _ = output.set_attribute("aria-live", "polite");
    let _ = error.set_attribute("role", "alert");
    let _ = holder.append_child(&controls_box);
    let _ = holder.append_child(&error);
    let _ = holder.append_child(&output);
    let mounted = Rc::new(Mounted {
        widget,
        controls,
        output,
        error,
        document: document.clone(),
    });
    for (_, control) in &mounted.controls {
        let m = mounted.clone();
        let target: &web_sys::EventTarget = match control {
            Control::Number(i) => i,
            Control::Choice(s) => s,
        };
        dom::listen(target, "input", move |_: Event| recompute(&m));
        let m = mounted.clone();
        dom::listen(target, "change", move |_: Event| recompute(&m));
    }
    let _ = holder.class_list().add_1("mounted");
    recompute(&mounted);
    if let Some(e) = start_error {
        mounted.error.set_text_content(Some(&format!(
            "The lesson's starting values were not accepted: {e}"
        )));
    }
}

fn number_input(document: &Document, kind: &str, id: &str) -> Option<HtmlInputElement> {
    let input = document
        .create_element("input")
        .ok()?
        .dyn_into::<HtmlInputElement>()
        .ok()?;
    input.set_type(kind);
    input.set_id(id);
    Some(input)
}

fn recompute(m: &Mounted) {
    // Sliders only mirror their number field; read the fields and selects.
    let values: Vec<(&str, String)> = m
        .controls
        .iter()
        .filter_map(|(name, c)| match c {
            Control::Number(i) if i.type_() == "number" => {
                Some((*name, i.value().replace('−', "-")))
            }
            Control::Number(_) => None,
            Control::Choice(s) => Some((*name, s.value())),
        })
        .collect();
    let refs: Vec<(&str, &str)> = values.iter().map(|(k, v)| (*k, v.as_str())).collect();
    let view = m
        .widget
        .inputs(&refs)
        .map_err(|(_, e)| e)
        .and_then(|inputs| (m.widget.compute)(&inputs));
    match view {
        Ok(view) => {
            m.error.set_text_content(None);
            // The 3D scenes' figures stay (each canvas keeps its last 3D
            // picture until the next one is drawn, so nothing flickers).
            let mut scenes = scene_figures(&m.output);
            m.output.set_text_content(None);
            for item in &view.items {
                draw_item(&m.document, &m.output, item, &mut scenes);
            }
        }
        Err(e) => {
            // The last good output stays; the error says why it is stale.
            m.error
                .set_text_content(Some(&format!("Cannot compute: {e}")));
        }
    }
}

/// The 3D scenes' figures in `out`, last first (for `pop`).
fn scene_figures(out: &Element) -> Vec<Element> {
    let mut figures = Vec::new();
    if let Ok(list) = out.query_selector_all("figure.view-scene") {
        for k in 0..list.length() {
            if let Some(figure) = list.item(k).and_then(|n| n.dyn_into::<Element>().ok()) {
                figures.push(figure);
            }
        }
    }
    figures.reverse();
    figures
}

/// Draw one item into `out`; a 3D scene reuses the next of `scenes` (the
/// figures of the previous output, see [`scene_figures`]) if any.
fn draw_item(document: &Document, out: &Element, item: &ViewItem, scenes: &mut Vec<Element>) {
    match item {
        ViewItem::Value { label, value, unit } => {
            if let Some(p) = el(document, "p", "view-value", "") {
                append(
                    &p,
                    &el(document, "span", "view-label", &format!("{label}: ")),
                );
                append(&p, &el(document, "output", "", &with_unit(*value, unit)));
                append(out, &Some(p));
            }
        }
        ViewItem::Matrix {
            label,
            rows,
            cols,
            values,
            flagged,
            unit,
        } => draw_matrix(document, out, label, *rows, *cols, values, flagged, unit),
        ViewItem::Check { label, ok, detail } => {
            let (class, word) = if *ok {
                ("view-check ok", "✓ holds")
            } else {
                ("view-check fail", "✗ fails")
            };
            append(
                out,
                &el(document, "p", class, &format!("{word}: {label} ({detail})")),
            );
        }
        ViewItem::Plot {
            label,
            x_label,
            x_unit,
            y_unit,
            x,
            series,
        } => draw_plot(document, out, label, x_label, x_unit, y_unit, x, series),
        ViewItem::Diagram {
            label,
            unit,
            arrows,
            markers,
        } => draw_diagram(document, out, label, unit, arrows, markers),
        ViewItem::Scene3d {
            label,
            euler_rad,
            frames,
        } => draw_scene(document, out, label, euler_rad, frames, scenes.pop()),
        ViewItem::Text(text) => append(out, &el(document, "p", "view-text", text)),
    }
}

/// A `<label for=…>` with `text`, appended to `row`.
fn append_label(document: &Document, row: &Element, text: &str, for_id: &str) {
    let label = el(document, "label", "", text);
    if let Some(l) = &label {
        let _ = l.set_attribute("for", for_id);
    }
    append(row, &label);
}

#[allow(clippy::too_many_arguments)]
fn draw_matrix(
    document: &Document,
    out: &Element,
    label: &str,
    rows: usize,
    cols: usize,
    values: &[f64],
    flagged: &[bool],
    unit: &str,
) {
    let Some(table) = el(document, "table", "view-matrix", "") else {
        return;
    };
    let unit_text = if unit == "1" {
        "dimensionless".to_owned()
    } else {
        unit.to_owned()
    };
    append(
        &table,
        &el(document, "caption", "", &format!("{label} [{unit_text}]")),
    );
    let mut any_flag = false;
    for r in 0..rows {
        let Some(tr) = el(document, "tr", "", "") else {
            continue;
        };
        for c in 0..cols {
            let k = r * cols + c;
            let v = values.get(k).copied().unwrap_or(f64::NAN);
            let flag = flagged.get(k).copied().unwrap_or(false);
            any_flag |= flag;
            let text = if flag {
                format!("{} ‡", format_number(v))
            } else {
                format_number(v)
            };
            let td = el(document, "td", if flag { "flagged" } else { "" }, &text);
            if let (Some(td), true) = (&td, flag) {
                let _ = td.set_attribute("title", "differs from the corrected equation");
                append(td, &el(document, "span", "visually-hidden", " (differs)"));
            }
            append(&tr, &td);
        }
        append(&table, &Some(tr));
    }
    append(out, &Some(table));
    if any_flag {
        append(
            out,
            &el(
                document,
                "p",
                "view-note",
                "‡ marks the entries that differ from the corrected equation.",
            ),
        );
    }
}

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

const INK: &str = "#e6e9ee";
const COLOURS: [&str; 4] = ["#f0a030", "#4aa3ff", "#e6e9ee", "#c678dd"];
const DASHES: [&[f64]; 4] = [&[], &[6.0, 4.0], &[2.0, 3.0], &[10.0, 3.0, 2.0, 3.0]];

#[allow(clippy::too_many_arguments)]
fn draw_plot(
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

fn svg(document: &Document, tag: &str, attrs: &[(&str, String)]) -> Option<Element> {
    let e = document.create_element_ns(Some(SVG), tag).ok()?;
    for (k, v) in attrs {
        let _ = e.set_attribute(k, v);
    }
    Some(e)
}

fn draw_diagram(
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

/// A fixed oblique view of a 3D point [m] onto the canvas (x right-down,
/// y right-up, z up).
fn project(p: [f64; 3], scale: f64, cx: f64, cy: f64) -> (f64, f64) {
    (
        cx + scale * (p[0] * 0.8 - p[1] * 0.8),
        cy - scale * (p[2] + 0.35 * (p[0] + p[1])),
    )
}

/// A 3D scene's figure: the canvas, its caption and the note that says why
/// the 3D renderer did not draw it (hidden while it did).
#[derive(Clone)]
struct SceneFigure {
    figure: Element,
    canvas: HtmlCanvasElement,
    caption: Element,
    note: HtmlElement,
}

impl SceneFigure {
    const WIDTH: u32 = 320;
    const HEIGHT: u32 = 260;

    fn create(document: &Document) -> Option<Self> {
        let figure = el(document, "figure", "view-figure view-scene", "")?;
        let canvas = document
            .create_element("canvas")
            .ok()?
            .dyn_into::<HtmlCanvasElement>()
            .ok()?;
        canvas.set_width(Self::WIDTH);
        canvas.set_height(Self::HEIGHT);
        let _ = canvas.set_attribute("role", "img");
        let caption = el(document, "figcaption", "", "")?;
        let note = el(document, "p", "view-note", "")?
            .dyn_into::<HtmlElement>()
            .ok()?;
        note.set_hidden(true);
        let _ = figure.append_child(&canvas);
        let _ = figure.append_child(&caption);
        let _ = figure.append_child(&note);
        Some(Self {
            figure,
            canvas,
            caption,
            note,
        })
    }

    fn reuse(figure: Element) -> Option<Self> {
        let find = |selector: &str| figure.query_selector(selector).ok().flatten();
        Some(Self {
            canvas: find("canvas")?.dyn_into().ok()?,
            caption: find("figcaption")?,
            note: find(".view-note")?.dyn_into().ok()?,
            figure,
        })
    }

    fn describe(&self, text: &str) {
        let _ = self.canvas.set_attribute("aria-label", text);
        self.caption.set_text_content(Some(text));
    }

    fn renderer(&self) -> Option<String> {
        self.canvas.get_attribute("data-renderer")
    }
}

/// What a 3D scene shows, in words: for the 3D picture, and for the 2D
/// projection drawn until then or instead.
#[derive(Clone)]
struct SceneTexts {
    drawn: String,
    projection: String,
}

impl SceneTexts {
    fn new(label: &str, euler_rad: &[f64; 3], frames: &[Frame3d]) -> Self {
        let r = world_from_body(euler_rad);
        let deg = |x: f64| format_number(x.to_degrees());
        let pose = format!(
            "roll {}°, pitch {}°, yaw {}°; body x axis points to ({}, {}, {})",
            deg(euler_rad[0]),
            deg(euler_rad[1]),
            deg(euler_rad[2]),
            format_number(r[(0, 0)]),
            format_number(r[(1, 0)]),
            format_number(r[(2, 0)])
        );
        let listed: Vec<String> = frames
            .iter()
            .map(|f| {
                let [x, y, z] = f.origin_m.map(format_number);
                format!("{} at ({x}, {y}, {z}) m", f.label)
            })
            .collect();
        let frames_text = if listed.is_empty() {
            String::new()
        } else {
            format!("; frames: {}", listed.join(", "))
        };
        Self {
            drawn: format!(
                "{label} — the vehicle in 3D: {pose}{frames_text}. Axes x red, y green, z blue; \
                 the vehicle's own axes are 0.3 m long, the world frame's 1 m, and the grid \
                 lines on the ground are 0.5 m apart."
            ),
            projection: format!("{label} — a 2D projection of the 3D pose: {pose}{frames_text}"),
        }
    }
}

fn world_from_body(euler_rad: &[f64; 3]) -> nalgebra::Matrix3<f64> {
    world_from_body_eq1(&EulerTrig::new(&Vector3::new(
        euler_rad[0],
        euler_rad[1],
        euler_rad[2],
    )))
}

/// Draw a 3D scene: by the app's wgpu renderer (the Simulator's), through
/// `window.wasmBindings.scene_widget_render`, and meanwhile, or if that
/// fails, as a 2D projection with a note that says why. A figure reused
/// from the last output keeps its 3D picture until the new one is drawn.
fn draw_scene(
    document: &Document,
    out: &Element,
    label: &str,
    euler_rad: &[f64; 3],
    frames: &[Frame3d],
    reused: Option<Element>,
) {
    let Some(figure) = reused
        .and_then(SceneFigure::reuse)
        .or_else(|| SceneFigure::create(document))
    else {
        return;
    };
    let _ = out.append_child(&figure.figure);
    let texts = SceneTexts::new(label, euler_rad, frames);
    if figure.renderer().as_deref() == Some("wgpu") {
        figure.describe(&texts.drawn);
    } else {
        draw_projection(&figure.canvas, euler_rad, frames);
        figure.describe(&texts.projection);
    }
    request_3d(figure, *euler_rad, frames.to_vec(), texts);
}

/// Ask the app to draw the scene in 3D. Each request numbers itself in the
/// canvas's `data-scene-seq`; only the newest one's answer is applied, and
/// `aria-busy` is set until it comes. The result is recorded on the canvas:
/// `data-renderer` is "wgpu" (with `data-backend`) or "projection".
fn request_3d(figure: SceneFigure, euler_rad: [f64; 3], frames: Vec<Frame3d>, texts: SceneTexts) {
    let canvas = figure.canvas.clone();
    let seq = canvas
        .get_attribute("data-scene-seq")
        .and_then(|s| s.parse::<u32>().ok())
        .unwrap_or(0)
        .wrapping_add(1);
    let _ = canvas.set_attribute("data-scene-seq", &seq.to_string());
    let _ = canvas.set_attribute("aria-busy", "true");
    let promise = match call_scene_renderer(&canvas, &euler_rad, &frames) {
        Ok(promise) => promise,
        Err(why) => {
            let _ = canvas.remove_attribute("aria-busy");
            show_projection(&figure, &euler_rad, &frames, &texts, &why);
            return;
        }
    };
    wasm_bindgen_futures::spawn_local(async move {
        let result = wasm_bindgen_futures::JsFuture::from(promise).await;
        if canvas.get_attribute("data-scene-seq").as_deref() != Some(seq.to_string().as_str()) {
            return; // a newer request is on its way
        }
        let _ = canvas.remove_attribute("aria-busy");
        match result {
            Ok(done) => {
                let get = |k: &str| js_sys::Reflect::get(&done, &JsValue::from_str(k)).ok();
                if get("rendered").and_then(|v| v.as_bool()) != Some(true) {
                    return; // skipped: the canvas left the page
                }
                let backend = get("backend")
                    .and_then(|v| v.as_string())
                    .unwrap_or_default();
                let _ = canvas.set_attribute("data-renderer", "wgpu");
                let _ = canvas.set_attribute("data-backend", &backend);
                figure.describe(&texts.drawn);
                figure.note.set_text_content(None);
                figure.note.set_hidden(true);
            }
            Err(e) => show_projection(&figure, &euler_rad, &frames, &texts, &reason(&e)),
        }
    });
}

/// `window.wasmBindings.scene_widget_render(canvas, euler, frames)`, the
/// main app's export; frames flat, 12 numbers each (rotation row-major,
/// then the origin).
fn call_scene_renderer(
    canvas: &HtmlCanvasElement,
    euler_rad: &[f64; 3],
    frames: &[Frame3d],
) -> Result<js_sys::Promise, String> {
    let missing = || "the app's 3D renderer is not loaded".to_owned();
    let window = dom::window().ok_or_else(missing)?;
    let bindings = js_sys::Reflect::get(&window, &JsValue::from_str("wasmBindings"))
        .ok()
        .filter(JsValue::is_object)
        .ok_or_else(missing)?;
    let render = js_sys::Reflect::get(&bindings, &JsValue::from_str("scene_widget_render"))
        .ok()
        .and_then(|f| f.dyn_into::<js_sys::Function>().ok())
        .ok_or_else(missing)?;
    let flat: Vec<f64> = frames
        .iter()
        .flat_map(|f| f.rotation.iter().chain(&f.origin_m).copied())
        .collect();
    let result = render
        .call3(
            &bindings,
            canvas,
            &js_sys::Float64Array::from(&euler_rad[..]),
            &js_sys::Float64Array::from(flat.as_slice()),
        )
        .map_err(|e| reason(&e))?;
    Ok(js_sys::Promise::resolve(&result))
}

/// The message of a JS error (or the text of a thrown string).
fn reason(error: &JsValue) -> String {
    error
        .dyn_ref::<js_sys::Error>()
        .map(|e| String::from(e.message()))
        .or_else(|| error.as_string())
        .unwrap_or_else(|| "unknown error".to_owned())
}

/// Fall back to the 2D projection, and say why in the figure's note.
fn show_projection(
    figure: &SceneFigure,
    euler_rad: &[f64; 3],
    frames: &[Frame3d],
    texts: &SceneTexts,
    why: &str,
) {
    draw_projection(&figure.canvas, euler_rad, frames);
    let _ = figure.canvas.set_attribute("data-renderer", "projection");
    let _ = figure.canvas.remove_attribute("data-backend");
    figure.describe(&texts.projection);
    figure.note.set_text_content(Some(&format!(
        "Shown as a 2D projection: the 3D renderer could not draw it ({why})."
    )));
    figure.note.set_hidden(false);
}

/// The 2D projection of the scene onto `canvas` (fixed oblique view, each
/// frame labelled), the fallback of the 3D picture.
fn draw_projection(canvas: &HtmlCanvasElement, euler_rad: &[f64; 3], frames: &[Frame3d]) {
    let Some(ctx) = canvas
        .get_context("2d")
        .ok()
        .flatten()
        .and_then(|c| c.dyn_into::<CanvasRenderingContext2d>().ok())
    else {
        return;
    };
    let r = world_from_body(euler_rad);
    let body = Frame3d {
        label: "body".to_owned(),
        rotation: [
            r[(0, 0)],
            r[(0, 1)],
            r[(0, 2)],
            r[(1, 0)],
            r[(1, 1)],
            r[(1, 2)],
            r[(2, 0)],
            r[(2, 1)],
            r[(2, 2)],
        ],
        origin_m: [0.0; 3],
    };
    let (w, h) = (f64::from(canvas.width()), f64::from(canvas.height()));
    ctx.set_fill_style_str("#1b2028");
    ctx.fill_rect(0.0, 0.0, w, h);
    ctx.set_font("12px system-ui, sans-serif");
    let extent = frames
        .iter()
        .flat_map(|f| f.origin_m)
        .map(f64::abs)
        .fold(1.0f64, f64::max);
    let scale = 70.0 / extent;
    let (cx, cy) = (w / 2.0, h * 0.62);
    let axes = ["x", "y", "z"];
    let dash = [&[][..], &[6.0, 3.0][..], &[2.0, 2.0][..]];
    for (k, f) in std::iter::once(&body).chain(frames).enumerate() {
        for (a, name) in axes.iter().enumerate() {
            let dir = [f.rotation[a], f.rotation[3 + a], f.rotation[6 + a]];
            let tip = [
                f.origin_m[0] + dir[0] * extent * 0.6,
                f.origin_m[1] + dir[1] * extent * 0.6,
                f.origin_m[2] + dir[2] * extent * 0.6,
            ];
            let (x0, y0) = project(f.origin_m, scale, cx, cy);
            let (x1, y1) = project(tip, scale, cx, cy);
            let segments = js_sys::Array::new();
            for d in dash[a] {
                segments.push(&(*d).into());
            }
            let _ = ctx.set_line_dash(&segments);
            ctx.set_stroke_style_str(["#ff6b6b", "#7bd88f", "#4aa3ff"][a]);
            ctx.set_line_width(if k == 0 { 3.0 } else { 1.5 });
            ctx.begin_path();
            ctx.move_to(x0, y0);
            ctx.line_to(x1, y1);
            ctx.stroke();
            ctx.set_fill_style_str(INK);
            let _ = ctx.fill_text(
                &format!("{}{name}", if k == 0 { "" } else { &f.label }),
                x1 + 3.0,
                y1 - 3.0,
            );
        }
    }
    let _ = ctx.set_line_dash(&js_sys::Array::new());
    ctx.set_fill_style_str(INK);
    let _ = ctx.fill_text(
        "2D projection of the 3D pose (x solid, y dashed, z dotted)",
        6.0,
        h - 8.0,
    );
}

#[cfg(test)]
mod tests {
    // Test code: a failed set-up or check should stop the test loudly.
    #![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

    use super::*;
    use wasm_bindgen_test::{wasm_bindgen_test, wasm_bindgen_test_configure};

    wasm_bindgen_test_configure!(run_in_browser);

    fn document() -> Document {
        web_sys::window().unwrap().document().unwrap()
    }

    fn fresh(doc: &Document) -> Element {
        let out = doc.create_element("div").unwrap();
        doc.body().unwrap().append_child(&out).unwrap();
        out
    }

    #[wasm_bindgen_test]
    fn every_view_item_is_drawn_with_units_and_text() {
        let doc = document();
        let out = fresh(&doc);
        let items = [
            ViewItem::Value {
                label: "T".into(),
                value: 2.5,
                unit: "N",
            },
            ViewItem::Matrix {
                label: "R".into(),
                rows: 2,
                cols: 2,
                values: vec![1.0, 0.0, 0.0, -1.0],
                flagged: vec![false, false, false, true],
                unit: "1",
            },
            ViewItem::Check {
                label: "RᵀR = I".into(),
                ok: false,
                detail: "max 0.3".into(),
            },
            ViewItem::Plot {
                label: "speed".into(),
                x_label: "t".into(),
                x_unit: "s",
                y_unit: "m/s",
                x: vec![0.0, 1.0, 2.0],
                series: vec![Series {
                    label: "v".into(),
                    y: vec![3.0, 2.0, 1.5],
                }],
            },
            ViewItem::Diagram {
                label: "layout".into(),
                unit: "m",
                arrows: vec![Arrow2d {
                    label: "τ".into(),
                    from: [0.0, 0.0],
                    to: [0.2, 0.1],
                }],
                markers: vec![Marker2d {
                    label: "M1".into(),
                    at: [0.0, -0.2],
                    ccw: Some(true),
                }],
            },
            ViewItem::Scene3d {
                label: "pose".into(),
                euler_rad: [0.1, 0.2, 0.3],
                frames: vec![],
            },
            ViewItem::Text("hello <b>".into()),
        ];
        for item in &items {
            draw_item(&doc, &out, item, &mut Vec::new());
        }
        let text = out.text_content().unwrap();
        assert!(text.contains("T: 2.5 N"), "{text}");
        assert!(text.contains("R [dimensionless]"), "{text}");
        assert_eq!(out.query_selector_all("td.flagged").unwrap().length(), 1);
        assert!(text.contains("-1 ‡ (differs)"), "{text}");
        assert!(text.contains("✗ fails: RᵀR = I (max 0.3)"), "{text}");
        assert!(text.contains("hello <b>"), "text, not HTML: {text}");
        assert!(out.query_selector("b").unwrap().is_none());
        let plot = out
            .query_selector("canvas[aria-label^='speed']")
            .unwrap()
            .unwrap();
        let label = plot.get_attribute("aria-label").unwrap();
        assert!(label.contains("v ends at 1.5 m/s"), "{label}");
        let svg = out.query_selector("svg[role='img']").unwrap().unwrap();
        assert!(svg.text_content().unwrap().contains("M1 ↺"));
        let scene = out
            .query_selector("canvas[aria-label^='pose']")
            .unwrap()
            .unwrap();
        assert!(
            scene
                .get_attribute("aria-label")
                .unwrap()
                .contains("2D projection")
        );
        // The test page has no app, so no 3D renderer: the projection
        // stays, and the figure says why.
        assert_eq!(
            scene.get_attribute("data-renderer").as_deref(),
            Some("projection")
        );
        assert!(scene.get_attribute("aria-busy").is_none());
        let note = out
            .query_selector("figure.view-scene .view-note")
            .unwrap()
            .unwrap()
            .dyn_into::<HtmlElement>()
            .unwrap();
        assert!(!note.hidden());
        assert!(
            note.text_content()
                .unwrap()
                .contains("the app's 3D renderer is not loaded"),
            "{:?}",
            note.text_content()
        );
        out.remove();
    }

    #[wasm_bindgen_test]
    fn a_mounted_widget_recomputes_on_input_and_reports_bad_values() {
        let doc = document();
        let holder = fresh(&doc);
        holder.set_id("widget-test-0");
        holder
            .set_attribute("data-widget", "rotation-matrix")
            .unwrap();
        holder.set_attribute("data-params", "theta=20").unwrap();
        mount(&doc, &holder);
        assert!(holder.class_list().contains("mounted"));
        let output = || {
            holder
                .query_selector(".widget-output")
                .unwrap()
                .unwrap()
                .text_content()
                .unwrap()
        };
        let before = output();
        assert!(!before.is_empty());
        let scene = || {
            holder
                .query_selector("figure.view-scene canvas")
                .unwrap()
                .unwrap()
        };
        let canvas_before = scene();
        assert_eq!(
            canvas_before.get_attribute("data-scene-seq").as_deref(),
            Some("1")
        );
        let field: HtmlInputElement = doc
            .get_element_by_id("widget-test-0-theta")
            .unwrap()
            .dyn_into()
            .unwrap();
        assert_eq!(field.value(), "20");
        field.set_value("-45");
        field.dispatch_event(&Event::new("input").unwrap()).unwrap();
        let after = output();
        assert_ne!(after, before, "the output did not follow the input");
        // The scene's figure is kept (its canvas keeps its picture until
        // the next one), and asked to draw again.
        assert_eq!(scene(), canvas_before);
        assert_eq!(
            canvas_before.get_attribute("data-scene-seq").as_deref(),
            Some("2")
        );
        let error = || {
            holder
                .query_selector(".widget-error")
                .unwrap()
                .unwrap()
                .text_content()
                .unwrap_or_default()
        };
        assert_eq!(error(), "");
        field.set_value("400");
        field.dispatch_event(&Event::new("input").unwrap()).unwrap();
        assert!(error().contains("theta"), "{}", error());
        assert_eq!(output(), after, "the last good output stays");
        holder.remove();
    }

    /// Let the promises and their continuations run.
    async fn settle() {
        let promise = js_sys::Promise::new(&mut |resolve, _| {
            let _ = web_sys::window()
                .unwrap()
                .set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, 20);
        });
        wasm_bindgen_futures::JsFuture::from(promise).await.unwrap();
    }

    /// Put `body` in as the app's `scene_widget_render(c, e, f)`.
    fn stub_renderer(body: &str) {
        let render = js_sys::Function::new_with_args("c, e, f", body);
        let bindings = js_sys::Object::new();
        js_sys::Reflect::set(&bindings, &"scene_widget_render".into(), &render).unwrap();
        js_sys::Reflect::set(
            &web_sys::window().unwrap(),
            &"wasmBindings".into(),
            &bindings,
        )
        .unwrap();
    }

    #[wasm_bindgen_test]
    async fn a_scene_the_app_draws_says_so_and_a_failure_falls_back() {
        let doc = document();
        let out = fresh(&doc);
        stub_renderer(
            "window.__sceneCalls = (window.__sceneCalls || []).concat([[e.length, f.length, f[21]]]); \
             return Promise.resolve({ rendered: true, backend: 'Stub', width: c.width, height: c.height });",
        );
        let frame = |label: &str, x: f64| Frame3d {
            label: label.into(),
            rotation: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            origin_m: [x, 0.0, 0.0],
        };
        let item = ViewItem::Scene3d {
            label: "chain".into(),
            euler_rad: [0.0, 0.5, 0.0],
            frames: vec![frame("frame 0", 0.0), frame("frame 1", 0.25)],
        };
        draw_item(&doc, &out, &item, &mut Vec::new());
        let canvas = out
            .query_selector("figure.view-scene canvas")
            .unwrap()
            .unwrap();
        assert_eq!(canvas.get_attribute("aria-busy").as_deref(), Some("true"));
        settle().await;
        let calls =
            js_sys::Reflect::get(&web_sys::window().unwrap(), &"__sceneCalls".into()).unwrap();
        // Three angles; two frames of 12 numbers, the second's x origin 0.25.
        assert_eq!(js_sys::JSON::stringify(&calls).unwrap(), "[[3,24,0.25]]");
        assert_eq!(
            canvas.get_attribute("data-renderer").as_deref(),
            Some("wgpu")
        );
        assert_eq!(
            canvas.get_attribute("data-backend").as_deref(),
            Some("Stub")
        );
        assert!(canvas.get_attribute("aria-busy").is_none());
        let label = canvas.get_attribute("aria-label").unwrap();
        assert!(!label.contains("2D projection"), "{label}");
        assert!(label.contains("x red, y green, z blue"), "{label}");
        assert!(label.contains("frame 1 at (0.25, 0, 0) m"), "{label}");
        assert!(label.contains("pitch 28.65"), "{label}");

        // Redrawn (as on an input change) when the app's renderer fails.
        stub_renderer("return Promise.reject(new Error('no adapter here'));");
        let mut scenes = scene_figures(&out);
        out.set_text_content(None);
        draw_item(&doc, &out, &item, &mut scenes);
        let again = out
            .query_selector("figure.view-scene canvas")
            .unwrap()
            .unwrap();
        assert_eq!(again, canvas, "the figure was not reused");
        settle().await;
        assert_eq!(
            canvas.get_attribute("data-renderer").as_deref(),
            Some("projection")
        );
        assert!(canvas.get_attribute("data-backend").is_none());
        let label = canvas.get_attribute("aria-label").unwrap();
        assert!(label.contains("2D projection"), "{label}");
        let note = out
            .query_selector("figure.view-scene .view-note")
            .unwrap()
            .unwrap()
            .dyn_into::<HtmlElement>()
            .unwrap();
        assert!(!note.hidden());
        assert!(note.text_content().unwrap().contains("no adapter here"));
        js_sys::Reflect::delete_property(
            &web_sys::window().unwrap().into(),
            &"wasmBindings".into(),
        )
        .unwrap();
        out.remove();
    }
}
