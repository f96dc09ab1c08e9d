//! The 3D scene drawer: the wgpu renderer through the main app, with a 2D
//! projection meanwhile or instead.

use super::{AXIS_COLOURS, INK};
use crate::app::dom;
use crate::app::dom::el;
use crate::widget_format::format_number;
use nalgebra::Vector3;
use quadlab_core::kinematics::rotation::{EulerTrig, world_from_body_eq1};
use quadlab_lab::lessons::view::Frame3d;
use wasm_bindgen::{JsCast, JsValue};
use web_sys::{CanvasRenderingContext2d, Document, Element, HtmlCanvasElement, HtmlElement};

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
pub(super) fn draw_scene(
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
            ctx.set_stroke_style_str(AXIS_COLOURS[a]);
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
