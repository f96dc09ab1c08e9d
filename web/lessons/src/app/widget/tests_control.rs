//! Browser tests of the Bode and unit-matrix drawers (lessons 18–21).

// Test code: a failed set-up or check should stop the test loudly.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use super::*;
use quadlab_lab::lessons::view::{Bode, UnitMatrix};
use wasm_bindgen_test::wasm_bindgen_test;

fn fresh(doc: &Document) -> Element {
    let out = doc.create_element("div").unwrap();
    doc.body().unwrap().append_child(&out).unwrap();
    out
}

fn document() -> Document {
    web_sys::window().unwrap().document().unwrap()
}

#[wasm_bindgen_test]
fn a_bode_plot_marks_and_labels_its_margins_with_units() {
    let doc = document();
    let out = fresh(&doc);
    let w: Vec<f64> = (0..50)
        .map(|k| 0.3 * 1000f64.powf(k as f64 / 49.0))
        .collect();
    let bode = Bode {
        label: "L".into(),
        magnitude_db: w.iter().map(|x| -40.0 * (x / 6.0).log10()).collect(),
        phase_deg: w.iter().map(|x| -150.0 - 2.0 * x).collect(),
        w_rad_s: w,
        crossover_rad_s: Some(6.0),
        phase_margin_deg: Some(18.0),
        phase_crossover_rad_s: Some(15.0),
        gain_margin_db: Some(15.9),
    };
    draw_item(&doc, &out, &ViewItem::Bode(bode), &mut Vec::new());
    let text = |sel: &str| {
        out.query_selector(sel)
            .unwrap()
            .unwrap_or_else(|| panic!("no {sel}"))
            .text_content()
            .unwrap()
    };
    assert_eq!(text(".bode-wc"), "ωc = 6 rad/s");
    assert_eq!(text(".bode-pm"), "PM = 18°");
    assert_eq!(text(".bode-w180"), "ω180 = 15 rad/s");
    assert_eq!(text(".bode-gm"), "GM = 15.9 dB");
    let svg = out.query_selector("svg[role='img']").unwrap().unwrap();
    let label = svg.get_attribute("aria-label").unwrap();
    assert!(
        label.contains("phase margin 18°") && label.contains("gain margin 15.9 dB"),
        "{label}"
    );
    assert!(text("figcaption").contains("ω from 0.3 to 300 rad/s"));
    out.remove();
}

#[wasm_bindgen_test]
fn a_unit_matrix_names_rows_columns_and_units() {
    let doc = document();
    let out = fresh(&doc);
    let m = UnitMatrix {
        label: "B".into(),
        row_labels: vec!["ṗ [rad/s²]".into(), "v̇z [m/s²]".into()],
        col_labels: vec!["T [N]".into(), "τx [N m]".into()],
        values: vec![0.0, 205.9, 2.137, 0.0],
        units: vec![
            "rad/(kg m)".into(),
            "rad/(kg m²)".into(),
            "1/kg".into(),
            "1/(kg m)".into(),
        ],
    };
    draw_item(&doc, &out, &ViewItem::UnitMatrix(m), &mut Vec::new());
    let table = out
        .query_selector("table.view-unit-matrix")
        .unwrap()
        .unwrap();
    let text = table.text_content().unwrap();
    assert!(text.starts_with('B'), "caption first: {text}");
    assert!(text.contains("205.9rad/(kg m²)"), "{text}");
    assert!(
        text.contains("τx [N m]") && text.contains("ṗ [rad/s²]"),
        "{text}"
    );
    assert_eq!(table.query_selector_all("td.zero").unwrap().length(), 2);
    assert_eq!(
        table
            .query_selector_all("th[scope='row']")
            .unwrap()
            .length(),
        2
    );
    out.remove();
}
