//! Browser tests of the widget drawers.

// Test code: a failed set-up or check should stop the test loudly.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use super::*;
use quadlab_lab::lessons::view::{Arrow2d, DiagramAxes, Frame3d, Marker2d, Series};
use wasm_bindgen_test::{wasm_bindgen_test, wasm_bindgen_test_configure};
use web_sys::HtmlElement;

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
            axes: DiagramAxes::BodyFromAbove,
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
        .query_selector("figure.view-plot svg[aria-label^='speed']")
        .unwrap()
        .unwrap();
    let label = plot.get_attribute("aria-label").unwrap();
    assert!(label.contains("v ends at 1.5 m/s"), "{label}");
    let svg = out
        .query_selector("figure.view-diagram svg[role='img']")
        .unwrap()
        .unwrap();
    assert!(svg.text_content().unwrap().contains("M1 ↺"));
    // Issue 16: the body axes are drawn, not only named in the caption.
    assert!(svg.text_content().unwrap().contains("body x (forward)"));
    // The matrix's caption is the figure's, above the table, and names it.
    let table = out.query_selector("table.view-matrix").unwrap().unwrap();
    let caption = doc
        .get_element_by_id(&table.get_attribute("aria-labelledby").unwrap())
        .unwrap();
    assert_eq!(caption.tag_name(), "FIGCAPTION");
    assert_eq!(caption.text_content().unwrap(), "R [dimensionless]");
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

/// Issue 16: lesson 03's labels "τ from Σ r × F" and "τ of eq. (9) as
/// printed" were drawn over each other (both tips at one point), and the
/// right motor's label ran off the drawing.
#[wasm_bindgen_test]
fn diagram_labels_neither_overlap_nor_leave_the_drawing() {
    let doc = document();
    let out = fresh(&doc);
    let arrow = |label: &str| Arrow2d {
        label: label.into(),
        from: [0.0, 0.0],
        to: [0.01, 0.0],
    };
    let marker = |label: &str, at: [f64; 2]| Marker2d {
        label: label.into(),
        at,
        ccw: Some(false),
    };
    let item = ViewItem::Diagram {
        label: "layout".into(),
        unit: "m",
        arrows: vec![arrow("τ from Σ r × F"), arrow("τ of eq. (9) as printed")],
        markers: vec![
            marker("motor 1: 600 rad/s", [0.25, 0.0]),
            marker("motor 2: 600 rad/s", [0.0, 0.25]),
            marker("motor 3: 600 rad/s", [-0.25, 0.0]),
            marker("motor 4: 600 rad/s", [0.0, -0.25]),
        ],
        axes: DiagramAxes::BodyFromAbove,
    };
    draw_item(&doc, &out, &item, &mut Vec::new());
    let svg = out.query_selector("svg").unwrap().unwrap();
    let frame = svg.get_bounding_client_rect();
    let texts = svg.query_selector_all("text").unwrap();
    assert_eq!(texts.length(), 8, "6 labels and 2 axis names");
    let boxes: Vec<web_sys::DomRect> = (0..texts.length())
        .map(|k| {
            texts
                .item(k)
                .unwrap()
                .dyn_into::<Element>()
                .unwrap()
                .get_bounding_client_rect()
        })
        .collect();
    // 1 px: the e2e check's tolerance (tests/e2e/layout.mjs).
    for (i, a) in boxes.iter().enumerate() {
        assert!(
            a.left() >= frame.left() - 1.0
                && a.right() <= frame.right() + 1.0
                && a.top() >= frame.top() - 1.0
                && a.bottom() <= frame.bottom() + 1.0,
            "label {i} leaves the drawing"
        );
        for (j, b) in boxes.iter().enumerate().skip(i + 1) {
            let w = a.right().min(b.right()) - a.left().max(b.left());
            let h = a.bottom().min(b.bottom()) - a.top().max(b.top());
            assert!(
                w <= 1.0 || h <= 1.0,
                "labels {i} and {j} overlap by {w} × {h}"
            );
        }
    }
    out.remove();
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
    let calls = js_sys::Reflect::get(&web_sys::window().unwrap(), &"__sceneCalls".into()).unwrap();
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
    js_sys::Reflect::delete_property(&web_sys::window().unwrap().into(), &"wasmBindings".into())
        .unwrap();
    out.remove();
}
