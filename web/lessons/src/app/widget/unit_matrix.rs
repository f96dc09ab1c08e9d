//! The drawer of a matrix with a unit per entry (a linear model's A or B):
//! a table with its caption above, row and column headers naming each
//! variable with its unit, each non-zero entry with its own unit under it,
//! and zeros as a quiet "·". It scrolls sideways rather than squeeze.

use crate::app::dom::el;
use crate::app::lessons::append;
use crate::widget_format::format_number;
use quadlab_lab::lessons::view::UnitMatrix;
use web_sys::{Document, Element};

pub(super) fn draw_unit_matrix(document: &Document, out: &Element, m: &UnitMatrix) {
    let cols = m.col_labels.len();
    let (Some(scroll), Some(table)) = (
        el(document, "div", "view-scroll", ""),
        el(document, "table", "view-matrix view-unit-matrix", ""),
    ) else {
        return;
    };
    append(&table, &el(document, "caption", "", &m.label));
    let Some(head) = el(document, "tr", "", "") else {
        return;
    };
    append(&head, &el(document, "th", "", "∂ row / ∂ column"));
    for c in &m.col_labels {
        let th = el(document, "th", "", c);
        if let Some(th) = &th {
            let _ = th.set_attribute("scope", "col");
        }
        append(&head, &th);
    }
    append(&table, &Some(head));
    for (r, row_label) in m.row_labels.iter().enumerate() {
        let Some(tr) = el(document, "tr", "", "") else {
            continue;
        };
        let th = el(document, "th", "", row_label);
        if let Some(th) = &th {
            let _ = th.set_attribute("scope", "row");
        }
        append(&tr, &th);
        for c in 0..cols {
            let k = r * cols + c;
            let v = m.values.get(k).copied().unwrap_or(f64::NAN);
            let unit = m.units.get(k).map(String::as_str).unwrap_or("");
            let td = if v == 0.0 {
                let td = el(document, "td", "zero", "·");
                if let Some(td) = &td {
                    append(td, &el(document, "span", "visually-hidden", " (0)"));
                }
                td
            } else {
                let td = el(document, "td", "", &format_number(v));
                if let Some(td) = &td {
                    let shown = if unit == "1" { "" } else { unit };
                    append(td, &el(document, "span", "entry-unit", shown));
                }
                td
            };
            if let Some(td) = &td {
                let _ = td.set_attribute(
                    "title",
                    &format!(
                        "{} / {}: {} {unit}",
                        row_label,
                        m.col_labels.get(c).map(String::as_str).unwrap_or(""),
                        format_number(v)
                    ),
                );
            }
            append(&tr, &td);
        }
        append(&table, &Some(tr));
    }
    append(&scroll, &Some(table));
    append(out, &Some(scroll));
}
