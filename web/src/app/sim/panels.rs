//! The set-up panels, generated from `quadlab_lab::setup::FIELDS`: one
//! labelled control per field (units in the label), the error beside it, and
//! the auto-tune report next to the measured step metrics. Values are set as
//! text or form values, never as HTML.

use super::{Page, dom};
use crate::simview::{fmt_unit, model_label};
use quadlab_core::model::params::VehiclePreset;
use quadlab_core::sim::ModelKind;
use quadlab_lab::session::Session;
use quadlab_lab::setup::{BUILTIN_SCENARIOS, CUSTOM, FIELDS, Field, Group, Kind, Setup};
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::JsCast;
use web_sys::{Document, Element, HtmlInputElement, HtmlSelectElement};

/// The control of one field.
#[derive(Clone)]
enum Control {
    Input(HtmlInputElement),
    Select(HtmlSelectElement),
}

impl Control {
    fn value(&self) -> String {
        match self {
            Self::Input(i) => i.value(),
            Self::Select(s) => s.value(),
        }
    }

    fn element(&self) -> &Element {
        match self {
            Self::Input(i) => i,
            Self::Select(s) => s,
        }
    }
}

/// One field's control and its error line.
#[derive(Clone)]
pub struct FieldView {
    field: &'static Field,
    control: Control,
    error: Element,
}

const GROUPS: [(Group, &str, &str); 5] = [
    (Group::Run, "run", "Run: scenario and model"),
    (Group::Vehicle, "vehicle", "Vehicle parameters"),
    (Group::Controller, "controller", "Controller gains"),
    (
        Group::Sensors,
        "sensors",
        "Sensors and the complementary filter",
    ),
    (Group::Disturbances, "disturbances", "Disturbances"),
];

/// The (value, label) choices of a choice field.
fn choices(field: &Field) -> Vec<(String, String)> {
    match field.kind {
        Kind::Choice(names) => names
            .iter()
            .map(|n| ((*n).to_owned(), (*n).to_owned()))
            .collect(),
        Kind::Model { none } => {
            let mut v: Vec<_> = ModelKind::ALL
                .iter()
                .map(|k| (k.name().to_owned(), model_label(k.name())))
                .collect();
            if none {
                v.insert(0, ("none".to_owned(), "none".to_owned()));
            }
            v
        }
        Kind::Preset => VehiclePreset::ALL
            .iter()
            .map(|p| (p.name().to_owned(), p.name().to_owned()))
            .collect(),
        Kind::Scenario => BUILTIN_SCENARIOS
            .iter()
            .map(|(n, _)| ((*n).to_owned(), (*n).to_owned()))
            .collect(),
        Kind::Number | Kind::OptionalNumber | Kind::Integer => Vec::new(),
    }
}

fn label_text(field: &Field) -> String {
    match field.unit {
        "" => field.label.to_owned(),
        "1" => format!("{} (no unit)", field.label),
        unit => format!("{} [{unit}]", field.label),
    }
}

/// Build the panels into `container`.
pub fn build(doc: &Document, container: &Element) -> Vec<FieldView> {
    let mut views = Vec::new();
    for (group, slug, title) in GROUPS {
        let (Some(section), Some(h2), Some(grid)) = (
            dom::el(doc, "section", "", ""),
            dom::el(doc, "h2", "", ""),
            dom::el(doc, "div", "", ""),
        ) else {
            continue;
        };
        let _ = section.set_attribute("class", "panel");
        let _ = section.set_attribute("aria-labelledby", &format!("sim-group-{slug}"));
        h2.set_id(&format!("sim-group-{slug}"));
        h2.set_text_content(Some(title));
        let _ = grid.set_attribute("class", "sim-fields");
        for field in FIELDS.iter().filter(|f| f.group == group) {
            if let Some(view) = build_field(doc, &grid, field) {
                views.push(view);
            }
        }
        let _ = section.append_child(&h2);
        let _ = section.append_child(&grid);
        if group == Group::Disturbances
            && let (Some(button), Some(error)) =
                (dom::el(doc, "button", "", ""), dom::el(doc, "span", "", ""))
        {
            button.set_id("sim-push");
            let _ = button.set_attribute("type", "button");
            button.set_text_content(Some("Push now"));
            error.set_id("sim-push-error");
            let _ = error.set_attribute("class", "sim-field-error");
            let _ = error.set_attribute("role", "alert");
            let _ = section.append_child(&button);
            let _ = section.append_child(&error);
        }
        let _ = container.append_child(&section);
    }
    views
}

fn build_field(doc: &Document, grid: &Element, field: &'static Field) -> Option<FieldView> {
    let id = format!("sim-f-{}", field.key);
    let label = dom::el(doc, "label", "", "")?;
    let _ = label.set_attribute("for", &id);
    label.set_text_content(Some(&label_text(field)));
    let error = dom::el(doc, "span", "", "")?;
    error.set_id(&format!("sim-err-{}", field.key));
    let _ = error.set_attribute("class", "sim-field-error");
    let _ = error.set_attribute("aria-live", "polite");
    let options = choices(field);
    let control = if options.is_empty() {
        let input = dom::el(doc, "input", "", "")?
            .dyn_into::<HtmlInputElement>()
            .ok()?;
        input.set_type("text");
        let _ = input.set_attribute(
            "inputmode",
            if field.kind == Kind::Integer {
                "numeric"
            } else {
                "decimal"
            },
        );
        if field.kind == Kind::OptionalNumber {
            input.set_placeholder("auto");
        }
        input.set_autocomplete("off");
        Control::Input(input)
    } else {
        let select = dom::el(doc, "select", "", "")?
            .dyn_into::<HtmlSelectElement>()
            .ok()?;
        for (value, text) in options {
            let option = dom::el(doc, "option", "", "")?;
            let _ = option.set_attribute("value", &value);
            option.set_text_content(Some(&text));
            let _ = select.append_child(&option);
        }
        Control::Select(select)
    };
    let c = control.element();
    c.set_id(&id);
    let _ = c.set_attribute("name", field.key);
    let _ = c.set_attribute("aria-describedby", &error.id());
    let _ = grid.append_child(&label);
    let _ = grid.append_child(c);
    let _ = grid.append_child(&error);
    Some(FieldView {
        field,
        control,
        error,
    })
}

/// Apply a field when its control changes (Enter, leaving the field, or a
/// choice); an invalid value shows its error and changes nothing.
pub fn install_input(page: &Rc<RefCell<Page>>) {
    let views = page.borrow().fields.clone();
    for view in views {
        let page = page.clone();
        let v = view.clone();
        dom::listen(
            view.control.element(),
            "change",
            move |_: web_sys::Event| {
                let Ok(mut p) = page.try_borrow_mut() else {
                    return;
                };
                let text = v.control.value();
                match p.apply(v.field.key, &text) {
                    Ok(()) => show_error(&v, None),
                    Err(e) => show_error(&v, Some(&e)),
                }
            },
        );
    }
}

fn show_error(view: &FieldView, error: Option<&str>) {
    view.error.set_text_content(error);
    let c = view.control.element();
    let _ = match error {
        Some(_) => c.set_attribute("aria-invalid", "true"),
        None => c.remove_attribute("aria-invalid"),
    };
}

/// Show the set-up's values in every control and clear the errors.
pub fn refresh(views: &[FieldView], setup: &Setup) {
    let values = setup.values();
    for view in views {
        let value = values.get(view.field.key);
        match &view.control {
            Control::Input(i) => i.set_value(&value),
            Control::Select(s) => {
                if view.field.kind == Kind::Scenario {
                    sync_custom_option(s, setup.scenario() == CUSTOM);
                }
                s.set_value(&value);
            }
        }
        show_error(view, None);
    }
}

/// The scenario selector lists `custom` only while a loaded file is the base.
fn sync_custom_option(select: &HtmlSelectElement, custom: bool) {
    let present = (0..select.length()).any(|i| {
        select
            .item(i)
            .and_then(|o| o.get_attribute("value"))
            .as_deref()
            == Some(CUSTOM)
    });
    if custom && !present {
        if let Some(doc) = select.owner_document()
            && let Ok(option) = doc.create_element("option")
        {
            let _ = option.set_attribute("value", CUSTOM);
            option.set_text_content(Some("custom (the loaded file)"));
            let _ = select.append_child(&option);
        }
    } else if !custom && present {
        for i in (0..select.length()).rev() {
            if let Some(o) = select.item(i)
                && o.get_attribute("value").as_deref() == Some(CUSTOM)
            {
                o.remove();
            }
        }
    }
}

/// The tuning report of `session` (what auto-tune achieved and predicts),
/// with empty cells for the measured metrics, filled in by [`show_measured`].
pub fn show_tuning(doc: &Document, session: &Session) {
    let Some(report) = doc.get_element_by_id("sim-tune-report") else {
        return;
    };
    report.set_text_content(None);
    let tuning = session.tuning();
    if tuning.is_empty() {
        let p = dom::el(doc, "p", "", "");
        if let Some(p) = p {
            let _ = p.set_attribute("class", "sim-small");
            p.set_text_content(Some(if session.is_closed_loop() {
                "Every axis runs the gains given in the set-up (none was tuned). Press Auto-tune to tune them all."
            } else {
                "This scenario runs open loop: there is no controller to tune."
            }));
            let _ = report.append_child(&p);
        }
        return;
    }
    let Some(table) = dom::el(doc, "table", "", "") else {
        return;
    };
    let row = |cells: Vec<String>, header: bool| -> Option<Element> {
        let tr = dom::el(doc, "tr", "", "")?;
        for (i, text) in cells.into_iter().enumerate() {
            let td = dom::el(doc, if header || i == 0 { "th" } else { "td" }, "", "")?;
            if header {
                let _ = td.set_attribute("scope", "col");
            } else if i == 0 {
                let _ = td.set_attribute("scope", "row");
            }
            td.set_text_content(Some(&text));
            let _ = tr.append_child(&td);
        }
        Some(tr)
    };
    let mut head = vec!["metric".to_owned()];
    head.extend(tuning.iter().map(|t| t.axis.name().to_owned()));
    if let Some(tr) = row(head, true) {
        let _ = table.append_child(&tr);
    }
    type Metric = fn(&quadlab_core::analysis::autotune::AxisTune) -> String;
    let rows: [(&str, Metric); 6] = [
        ("crossover [rad/s]", |t| {
            fmt_unit(t.crossover_rad_s, 2, "rad/s")
        }),
        ("bandwidth [rad/s]", |t| {
            t.bandwidth_rad_s
                .map(|b| fmt_unit(b, 2, "rad/s"))
                .unwrap_or_else(|| "–".to_owned())
        }),
        ("phase margin [°]", |t| {
            fmt_unit(t.phase_margin_deg, 1, "°")
        }),
        ("gain margin [dB]", |t| {
            t.gain_margin_db
                .map(|g| fmt_unit(g, 1, "dB"))
                .unwrap_or_else(|| "∞ dB".to_owned())
        }),
        ("overshoot, predicted [%]", |t| {
            fmt_unit(t.predicted.overshoot_pct, 1, "%")
        }),
        ("settling 2 %, predicted [s]", |t| {
            t.predicted
                .settling_time_s
                .map(|s| fmt_unit(s, 3, "s"))
                .unwrap_or_else(|| "–".to_owned())
        }),
    ];
    for (name, metric) in rows {
        let mut cells = vec![name.to_owned()];
        cells.extend(tuning.iter().map(metric));
        if let Some(tr) = row(cells, false) {
            let _ = table.append_child(&tr);
        }
    }
    for (name, id) in [
        ("overshoot, measured [%]", "os"),
        ("settling 2 %, measured [s]", "ts"),
    ] {
        let mut cells = vec![name.to_owned()];
        cells.extend(tuning.iter().map(|_| "–".to_owned()));
        if let Some(tr) = row(cells, false) {
            let _ = tr.set_attribute("class", "sim-measured");
            // Ids for the measured cells: sim-meas-os-roll, …
            let cells = tr.children();
            for (k, t) in tuning.iter().enumerate() {
                if let Some(td) = cells.item(k as u32 + 1) {
                    td.set_id(&format!("sim-meas-{id}-{}", t.axis.name()));
                }
            }
            let _ = table.append_child(&tr);
        }
    }
    let _ = report.append_child(&table);
    if let Some(p) = dom::el(doc, "p", "", "") {
        let _ = p.set_attribute("class", "sim-small");
        p.set_text_content(Some(
            "Predicted: the linear closed loop of the tuned PID. Measured: the step in this run, once it has started.",
        ));
        let _ = report.append_child(&p);
    }
}

/// Fill the measured step metrics in the tuning report.
pub fn show_measured(doc: &Document, session: &Session) {
    let Some((axis, m)) = session.measured() else {
        return;
    };
    dom::set_text(
        doc,
        &format!("sim-meas-os-{}", axis.name()),
        &fmt_unit(m.overshoot_pct, 1, "%"),
    );
    dom::set_text(
        doc,
        &format!("sim-meas-ts-{}", axis.name()),
        &m.settling_time_s
            .map(|s| fmt_unit(s, 3, "s"))
            .unwrap_or_else(|| "not yet settled".to_owned()),
    );
}
