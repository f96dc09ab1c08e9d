//! Live lesson widgets, mounted generically from the registry: one control
//! per parameter (slider + number field with its unit, or a select), and on
//! every change the widget's `compute` (which calls `quadlab-core`) and a
//! redraw of each `ViewItem`. All text goes in as text.

use super::dom;
use super::dom::el;
use super::lessons::append;
use crate::diagram_layout::estimated_text_width;
use crate::widget_format::{
    format_number, parse_number, position_of, slider_steps, value_at, with_unit,
};
use quadlab_lab::lessons::registry::{self, ParamKind, Widget};
use quadlab_lab::lessons::render::parse_pairs;
use quadlab_lab::lessons::view::{ParamValue, ViewItem};
use std::rc::Rc;
use wasm_bindgen::JsCast;
use web_sys::{
    Document, Element, Event, HtmlInputElement, HtmlSelectElement, SvgTextContentElement,
};

mod bode;
mod diagram;
mod plot;
mod scene;
mod table;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_control;
mod unit_matrix;

use bode::draw_bode;
use diagram::draw_diagram;
use plot::draw_plot;
use scene::draw_scene;
use table::draw_matrix;
use unit_matrix::draw_unit_matrix;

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
            axes,
        } => draw_diagram(document, out, label, unit, arrows, markers, *axes),
        ViewItem::Scene3d {
            label,
            euler_rad,
            frames,
        } => draw_scene(document, out, label, euler_rad, frames, scenes.pop()),
        ViewItem::Text(text) => append(out, &el(document, "p", "view-text", text)),
        ViewItem::UnitMatrix(m) => draw_unit_matrix(document, out, m),
        ViewItem::Bode(b) => draw_bode(document, out, b),
    }
}

/// A `<label for=…>` with `text`, appended to `row`.
pub(super) fn append_label(document: &Document, row: &Element, text: &str, for_id: &str) {
    let label = el(document, "label", "", text);
    if let Some(l) = &label {
        let _ = l.set_attribute("for", for_id);
    }
    append(row, &label);
}

/// A text element of `font_size` with `content` (placed by the caller),
/// appended to `parent`.
pub(super) fn svg_text(
    document: &Document,
    parent: &Element,
    font_size: f64,
    content: &str,
    colour: &str,
) -> Option<Element> {
    let t = dom::svg(
        document,
        "text",
        &[
            ("fill", colour.to_owned()),
            ("font-size", format!("{font_size}")),
        ],
    )?;
    t.set_text_content(Some(content));
    let _ = parent.append_child(&t);
    Some(t)
}

/// The width of text element `t` (of `font_size`) in user units as the page
/// measures it, plus 2; an estimate if the page cannot measure it yet (e.g.
/// while hidden). Measure after appending every text, so that the page lays
/// out once.
pub(super) fn text_width(t: &Option<Element>, font_size: f64) -> f64 {
    let content = t
        .as_ref()
        .and_then(|t| t.text_content())
        .unwrap_or_default();
    let measured = t
        .as_ref()
        .and_then(|t| t.dyn_ref::<SvgTextContentElement>())
        .map_or(0.0, |t| f64::from(t.get_computed_text_length()));
    let width = if measured.is_finite() && measured > 0.0 {
        measured
    } else {
        estimated_text_width(&content, font_size)
    };
    width + 2.0
}

/// Ink of axes and labels.
pub(super) const INK: &str = "#e6e9ee";
/// The axis colours x, y, z: the 3D view's (`web/src/render/mesh.rs`
/// `colour::X`, `Y`, `Z`, linear RGB there) in sRGB.
pub(super) const AXIS_COLOURS: [&str; 3] = ["#ff3f3f", "#3fe73f", "#597cff"];
/// The series colours, in order.
pub(super) const COLOURS: [&str; 4] = ["#f0a030", "#4aa3ff", "#e6e9ee", "#c678dd"];
/// The series dash patterns, in order (told apart without colour).
pub(super) const DASHES: [&[f64]; 4] = [&[], &[6.0, 4.0], &[2.0, 3.0], &[10.0, 3.0, 2.0, 3.0]];
