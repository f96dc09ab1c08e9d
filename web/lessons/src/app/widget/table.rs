//! The matrix drawer: a labelled table, flagged entries marked. The label
//! is the figure's caption above the table (a `<caption>` would be held to
//! the table's width and squeezed into a narrow column over a column
//! vector); the table names it through `aria-labelledby`.

use crate::app::dom::el;
use crate::app::lessons::append;
use crate::widget_format::format_number;
use std::sync::atomic::{AtomicU32, Ordering};
use web_sys::{Document, Element};

/// Numbers the tables' captions, for their ids.
static CAPTIONS: AtomicU32 = AtomicU32::new(0);

#[allow(clippy::too_many_arguments)]
pub(super) fn draw_matrix(
    document: &Document,
    out: &Element,
    label: &str,
    rows: usize,
    cols: usize,
    values: &[f64],
    flagged: &[bool],
    unit: &str,
) {
    let (Some(figure), Some(table)) = (
        el(document, "figure", "view-table", ""),
        el(document, "table", "view-matrix", ""),
    ) else {
        return;
    };
    let unit_text = if unit == "1" {
        "dimensionless".to_owned()
    } else {
        unit.to_owned()
    };
    let caption = el(
        document,
        "figcaption",
        "",
        &format!("{label} [{unit_text}]"),
    );
    if let Some(c) = &caption {
        let id = format!("view-table-{}", CAPTIONS.fetch_add(1, Ordering::Relaxed));
        c.set_id(&id);
        let _ = table.set_attribute("aria-labelledby", &id);
    }
    append(&figure, &caption);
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
    append(&figure, &Some(table));
    append(out, &Some(figure));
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
