//! The Device page's live telemetry: the Simulator's plot component
//! (attitude and reference, body rates, motor commands, height) and the
//! same wgpu 3D view, showing the measured attitude. What they draw of a
//! telemetry frame is `devview` (pure, tested natively); this is the glue.
//!
//! With "Mirror to a virtual twin" ticked, the plots overlay the twin's
//! trace (its roll, roll rate, motor commands and height, labelled "twin"
//! in each plot's legend) on the board's time axis (`devtwin::OverlayClock`).
//!
//! The page has one frame loop (`frame_loop`): per animation frame while
//! `#/device` is shown it draws the plots that got telemetry since the last
//! frame and hands the newest frame's scene to the 3D view, which renders.
//! The link itself is polled on the page's timer, so that heartbeats go on
//! when another page or tab is shown and no animation frames come.

use super::super::frame_loop::{self, Tick};
use super::super::plots::{self, Plot, PlotHost};
use super::super::view3d::{self, View3d, ViewConfig};
use super::{HookObject, Page, dom, twin};
use crate::devtwin::{self, OverlayClock};
use crate::devview;
use crate::plotview::TimeWindow;
use crate::render::SceneInput;
use crate::route::Route;
use quadlab_core::flight::protocol::Telemetry;
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::prelude::*;
use web_sys::{Document, Element};

/// The Device page's 3D view (`#device-view3d`).
const VIEW: ViewConfig = ViewConfig {
    figure_id: "device-view3d",
    canvas_id: "device-view3d-canvas",
    message_id: "device-view3d-message",
    follow_id: None,
    persist: false,
    primary: false,
};

/// How often the plots' readouts are refreshed [ms].
const READOUT_PERIOD_MS: f64 = 100.0;

/// The live display's state, a part of the Device page.
pub(super) struct Live {
    plots: Vec<Plot>,
    window: TimeWindow,
    view: Option<View3d>,
    scene: SceneInput,
    /// New telemetry since the last drawing.
    dirty: bool,
    last_readout_ms: f64,
    /// Where the twin's samples go on the board's time axis.
    twin_clock: OverlayClock,
    /// The twin the overlay is of ([`twin::Mirror::generation`]) and how
    /// many of its samples it took.
    twin_seen: (u64, u64),
}

impl Live {
    /// Build the live display's DOM at the end of `root` (`#device-app`).
    pub(super) fn build(doc: &Document, root: &Element) -> Live {
        let (plots, view) = build_dom(doc, root).unwrap_or_default();
        Live {
            plots,
            window: TimeWindow::default(),
            view,
            scene: view3d::hover_scene(),
            dirty: true,
            last_readout_ms: f64::NEG_INFINITY,
            twin_clock: OverlayClock::default(),
            twin_seen: (0, 0),
        }
    }

    /// Record one telemetry frame of the board, received at page time
    /// `now_s` [s] (the page calls this per frame received).
    pub(super) fn push(&mut self, now_s: f64, t: &Telemetry) {
        let t_s = devview::telemetry_time_s(t);
        for plot in &mut self.plots {
            if let Some(values) = devview::plot_values(plot.kind(), t) {
                plot.push_values(t_s, &values);
            }
        }
        self.twin_clock.anchor(now_s, t_s);
        self.scene = devview::live_scene(t);
        self.dirty = true;
    }

    /// Take the twin's new samples into the plots' overlays, and show the
    /// overlays while the twin is on.
    fn take_twin(&mut self, mirror: &twin::Mirror) {
        let generation = mirror.generation();
        if self.twin_seen.0 != generation {
            for plot in &mut self.plots {
                plot.clear_overlay();
            }
            self.twin_clock.reset();
            self.twin_seen = (generation, 0);
            self.dirty = true;
        }
        if let Some(trace) = mirror.trace() {
            for s in trace.since(self.twin_seen.1) {
                let Some(t_s) = self.twin_clock.board_time_s(s.received_s) else {
                    continue;
                };
                for plot in &mut self.plots {
                    if let Some(values) = devtwin::overlay_values(plot.kind(), &s.telemetry) {
                        plot.push_overlay(t_s, &values);
                    }
                }
                self.dirty = true;
            }
            self.twin_seen.1 = trace.total();
        }
        let shown = mirror.overlaid();
        for plot in &mut self.plots {
            if plot.show_overlay(shown) {
                self.dirty = true;
            }
        }
    }

    /// One animation frame of the page: the plots, then the 3D view.
    fn frame(&mut self, time_ms: f64) {
        if self.dirty {
            plots::draw_all(&mut self.plots, &self.window);
            self.dirty = false;
        }
        if time_ms - self.last_readout_ms >= READOUT_PERIOD_MS {
            self.last_readout_ms = time_ms;
            plots::update_readouts(&self.plots);
        }
        if let Some(view) = &self.view {
            view.frame(&self.scene, time_ms);
        }
    }
}

/// The "Live telemetry" group: the 3D view's figure, then the plots.
fn build_dom(doc: &Document, root: &Element) -> Option<(Vec<Plot>, Option<View3d>)> {
    let group = dom::el(doc, "fieldset", "panel device-group device-live", "")?;
    let legend = dom::el(doc, "legend", "", "Live telemetry")?;
    let _ = group.append_child(&legend);
    let _ = root.append_child(&group);
    let figure = dom::el(doc, "figure", "view3d", "")?;
    figure.set_id(VIEW.figure_id);
    let canvas = dom::el(doc, "canvas", "", "")?;
    canvas.set_id(VIEW.canvas_id);
    let _ = canvas.set_attribute("tabindex", "0");
    let _ = canvas.set_attribute(
        "aria-label",
        "3D view of the vehicle's measured attitude. Drag or use the arrow keys to orbit, Shift with drag or arrows to pan, the wheel or + and − to zoom, Home to reset.",
    );
    let message = dom::el(doc, "div", "view3d-message", "Starting the 3D view…")?;
    message.set_id(VIEW.message_id);
    let _ = message.set_attribute("role", "status");
    let caption = dom::el(
        doc,
        "figcaption",
        "",
        "The measured (filtered) attitude from telemetry; pale blue ghost: the roll reference, while a reference is held and the vehicle is more than 0.5° off it.",
    )?;
    let _ = figure.append_child(&canvas);
    let _ = figure.append_child(&message);
    let _ = figure.append_child(&caption);
    let _ = group.append_child(&figure);
    let container = dom::el(doc, "div", "sim-plots", "")?;
    container.set_id("device-plots");
    let _ = group.append_child(&container);
    let mut plots = plots::build(doc, &container, "device", &devview::plot_kinds());
    for plot in &mut plots {
        let kind = plot.kind();
        let series = devtwin::overlay_series(kind);
        if !series.is_empty() {
            plot.add_overlay(doc, series, &format!("device-legend-twin-{}", kind.id()));
        }
    }
    Some((plots, View3d::new(doc, VIEW)))
}

/// The twin's news into the plots (the page calls this after each poll of
/// the twin, and when its checkbox changes).
pub(super) fn feed_twin(p: &mut Page) {
    let Page { live, twin, .. } = p;
    live.take_twin(twin);
}

impl PlotHost for Page {
    fn plots_mut(&mut self) -> &mut [Plot] {
        &mut self.live.plots
    }
    fn plots(&self) -> &[Plot] {
        &self.live.plots
    }
    fn window_mut(&mut self) -> &mut TimeWindow {
        &mut self.live.window
    }
    fn mark_dirty(&mut self) {
        self.live.dirty = true;
    }
    fn document(&self) -> &Document {
        &self.doc
    }
    fn notice(&self, text: &str) {
        self.say(text);
    }
}

/// Wire the plots' input and run the page's frame loop.
pub(super) fn start(page: &Rc<RefCell<Page>>) {
    plots::install_input(page);
    let page = page.clone();
    frame_loop::run(Route::Device, move |tick| {
        let Ok(mut p) = page.try_borrow_mut() else {
            return;
        };
        match tick {
            Tick::Frame(time_ms) => p.live.frame(time_ms),
            Tick::Away => {
                if let Some(view) = &p.live.view {
                    view.away();
                }
            }
        }
    });
}

/// Test hook: what the live display holds, per plot (`angles`, `rates`,
/// `commands`, `altitude`): `samples` of the board, `overlay` samples of
/// the twin, `overlay_drawn` (pixel columns the twin's series covered in
/// the last drawing, 0 while hidden); and `overlay_shown`.
#[wasm_bindgen]
pub fn device_live_status() -> Result<js_sys::Object, JsValue> {
    super::with_page(|p| {
        let (samples, overlay, drawn) = (HookObject::new(), HookObject::new(), HookObject::new());
        for plot in &p.live.plots {
            let id = plot.kind().id();
            samples.set(id, plot.len() as f64);
            overlay.set(id, plot.overlay_len() as f64);
            drawn.set(id, plot.overlay_drawn() as f64);
        }
        let out = HookObject::new();
        out.set("samples", js_sys::Object::from(samples));
        out.set("overlay", js_sys::Object::from(overlay));
        out.set("overlay_drawn", js_sys::Object::from(drawn));
        out.set("overlay_shown", p.twin.overlaid());
        Ok(out.into())
    })
}
