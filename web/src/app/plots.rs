//! The live plots, one component for the Simulator and the Device page:
//! one canvas per `simview::PlotKind`, fed from a
//! `quadlab_lab::plot::Ring` and drawn with min/max decimation per pixel
//! column, axes with units, a hover readout, time-axis zoom (wheel) and PNG
//! export (`canvas.toBlob`). A page builds its plots with its own element
//! id prefix and kinds ([`build`]) and lends them to the input handlers
//! through [`PlotHost`].

use super::dom;
use crate::plotview::{self, Axis, TimeWindow};
use crate::simview::{PlotKind, Series, fmt_unit};
use quadlab_lab::plot::Ring;
use quadlab_lab::session::Sample;
use std::cell::RefCell;
use std::fmt::Write as _;
use std::rc::Rc;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;
use web_sys::{
    CanvasRenderingContext2d, Document, Element, HtmlCanvasElement, HtmlElement, MouseEvent,
    WheelEvent,
};

/// Samples each plot keeps: 30 s at dt = 1 ms ([`plotview::MAX_SPAN_S`]).
const RING_CAPACITY: usize = 30_000;

/// Plot margins [CSS px]: left (y labels), right, top, bottom (t labels).
const MARGIN: (f64, f64, f64, f64) = (52.0, 8.0, 8.0, 20.0);

/// The readout shows an overlay sample only this near the readout's time [s].
const READOUT_MATCH_S: f64 = 0.1;

const BACKGROUND: &str = "#10151b";
const GRID: &str = "#26303b";
const LABEL: &str = "#9aa5b1";

/// One live plot.
pub struct Plot {
    kind: PlotKind,
    figure: HtmlElement,
    canvas: HtmlCanvasElement,
    ctx: Option<CanvasRenderingContext2d>,
    readout: Element,
    ring: Ring,
    /// Whether the plot applies to the current run (the residual needs a
    /// compared model).
    available: bool,
    /// The pointer's x over the canvas [CSS px], while it hovers.
    hover_x_css: Option<f64>,
    /// The time axis of the last drawing, for the hover readout.
    time_axis: Option<Axis>,
    /// The canvas's CSS size [CSS px], read by [`Plot::measure`] before any
    /// plot draws (reading layout between DOM writes would force a reflow
    /// per plot).
    css_size: (f64, f64),
    /// The time under the pointer at the last drawing [s].
    hover_t: Option<f64>,
    /// A second trace drawn over the plot's own (the Device page's virtual
    /// twin), if the page added one.
    overlay: Option<Overlay>,
}

/// A plot's second trace: its own series, samples and legend entries, on
/// the plot's axes.
struct Overlay {
    series: &'static [Series],
    ring: Ring,
    /// The legend entries (one span, hidden while the overlay is).
    legend: Element,
    shown: bool,
    /// Pixel columns with overlay data in the last drawing, summed over
    /// its series.
    drawn_columns: usize,
}

/// A page that owns plots, as the plots' input handlers (hover, wheel
/// zoom, PNG export) need it.
pub trait PlotHost {
    /// The page's plots, in the order [`build`] returned them.
    fn plots_mut(&mut self) -> &mut [Plot];
    /// The page's plots, read-only.
    fn plots(&self) -> &[Plot];
    /// The time window every plot shows.
    fn window_mut(&mut self) -> &mut TimeWindow;
    /// The plots need drawing at the next frame.
    fn mark_dirty(&mut self);
    /// The window's span changed (e.g. show it).
    fn span_changed(&self) {}
    /// The page's document.
    fn document(&self) -> &Document;
    /// Tell the user something went wrong (a PNG that could not be saved).
    fn notice(&self, text: &str);
}

/// Build a plot of each of `kinds` into `container`; element ids start with
/// `prefix` (`{prefix}-plot-angles`, `{prefix}-canvas-angles`,
/// `{prefix}-readout-angles`).
pub fn build(doc: &Document, container: &Element, prefix: &str, kinds: &[PlotKind]) -> Vec<Plot> {
    kinds
        .iter()
        .filter_map(|kind| build_one(doc, container, prefix, *kind))
        .collect()
}

fn build_one(doc: &Document, container: &Element, prefix: &str, kind: PlotKind) -> Option<Plot> {
    let figure = dom::el(doc, "figure", "", "")?
        .dyn_into::<HtmlElement>()
        .ok()?;
    figure.set_id(&format!("{prefix}-plot-{}", kind.id()));
    let _ = figure.set_attribute("class", "sim-plot");
    let caption = dom::el(doc, "figcaption", "", "")?;
    let title = dom::el(doc, "strong", "", "")?;
    title.set_text_content(Some(&format!("{} [{}]", kind.title(), kind.unit())));
    let _ = caption.append_child(&title);
    let legend = dom::el(doc, "span", "", "")?;
    let _ = legend.set_attribute("class", "sim-legend");
    for s in kind.series() {
        let item = legend_item(doc, s)?;
        let _ = legend.append_child(&item);
    }
    let _ = caption.append_child(&legend);
    let png = dom::el(doc, "button", "", "")?;
    let _ = png.set_attribute("type", "button");
    let _ = png.set_attribute("class", "sim-png");
    let _ = png.set_attribute(
        "aria-label",
        &format!("Save the {} plot as PNG", kind.title()),
    );
    png.set_text_content(Some("PNG"));
    let _ = caption.append_child(&png);
    let canvas = dom::el(doc, "canvas", "", "")?
        .dyn_into::<HtmlCanvasElement>()
        .ok()?;
    canvas.set_id(&format!("{prefix}-canvas-{}", kind.id()));
    let _ = canvas.set_attribute(
        "aria-label",
        &format!("{} plot; its values are read out below it", kind.title()),
    );
    let _ = canvas.set_attribute("role", "img");
    let readout = dom::el(doc, "output", "", "")?;
    readout.set_id(&format!("{prefix}-readout-{}", kind.id()));
    let _ = figure.append_child(&caption);
    let _ = figure.append_child(&canvas);
    let _ = figure.append_child(&readout);
    let _ = container.append_child(&figure);
    // A CPU-backed canvas (`willReadFrequently`): on SwiftShader the GPU
    // canvas competes with the 3D view for the same emulated GPU; measured
    // side by side at 1280×720 the CPU canvas gave 226 vs 142 frames in 4 s
    // on WebGL2 and 240 vs 214 on WebGPU.
    let options = js_sys::Object::new();
    let _ = js_sys::Reflect::set(
        &options,
        &JsValue::from_str("willReadFrequently"),
        &JsValue::TRUE,
    );
    let ctx = canvas
        .get_context_with_context_options("2d", &options)
        .ok()
        .flatten()
        .and_then(|c| c.dyn_into::<CanvasRenderingContext2d>().ok());
    if ctx.is_none() {
        readout.set_text_content(Some("This browser cannot draw plots (no 2D canvas)."));
    }
    Some(Plot {
        kind,
        figure,
        canvas,
        ctx,
        readout,
        ring: Ring::new(RING_CAPACITY, kind.series().len()),
        available: true,
        hover_x_css: None,
        time_axis: None,
        css_size: (1.0, 1.0),
        hover_t: None,
        overlay: None,
    })
}

/// The legend entry of one series: its line style and name, in its colour.
fn legend_item(doc: &Document, series: &Series) -> Option<Element> {
    let item = dom::el(doc, "span", "", "")?;
    let _ = item.set_attribute("style", &format!("color: {}", series.colour));
    item.set_text_content(Some(&format!(
        "{} {}",
        if series.dashed { "┄" } else { "━" },
        series.name
    )));
    Some(item)
}

/// Draw every plot of a page for one animation frame: all layout reads
/// first, then the canvases, then the hovered plots' readouts (no forced
/// reflow between plots).
pub fn draw_all(plots: &mut [Plot], window: &TimeWindow) {
    for plot in plots.iter_mut() {
        plot.measure();
    }
    for plot in plots.iter_mut() {
        plot.draw(window);
    }
    for plot in plots.iter().filter(|p| p.hovered()) {
        plot.update_readout();
    }
}

/// Refresh every plot's readout (the page's periodic text update).
pub fn update_readouts(plots: &[Plot]) {
    for plot in plots {
        plot.update_readout();
    }
}

/// Stroke `series` from their min/max `columns` (one per pixel column
/// from `x0` [CSS px]) on the value axis `vy`: one SVG path per series, one
/// vertical min–max stroke per column, joined. Returns the columns that
/// held data.
fn stroke_columns(
    ctx: &CanvasRenderingContext2d,
    series: &[Series],
    columns: &[Vec<Option<(f64, f64)>>],
    x0: f64,
    vy: &Axis,
) -> usize {
    let dash = js_sys::Array::of2(&JsValue::from_f64(5.0), &JsValue::from_f64(4.0));
    let mut drawn = 0;
    for (series, cols) in series.iter().zip(columns) {
        ctx.set_stroke_style_str(series.colour);
        let _ = if series.dashed {
            ctx.set_line_dash(&dash)
        } else {
            ctx.set_line_dash(&js_sys::Array::new())
        };
        // One SVG path string per series: one call into the canvas
        // instead of two per pixel column.
        let mut d = String::with_capacity(cols.len() * 24);
        let mut drawing = false;
        for (c, span) in cols.iter().enumerate() {
            let Some((lo, hi)) = span else {
                drawing = false;
                continue;
            };
            drawn += 1;
            let x = x0 + c as f64 + 0.5;
            let (ylo, yhi) = (vy.to_px(*lo), vy.to_px(*hi));
            d.push(if drawing { 'L' } else { 'M' });
            plotview::push_fixed1(&mut d, x);
            d.push(' ');
            plotview::push_fixed1(&mut d, ylo);
            drawing = true;
            if (yhi - ylo).abs() >= 0.05 {
                d.push('V');
                plotview::push_fixed1(&mut d, yhi);
            }
        }
        if let Ok(path) = web_sys::Path2d::new_with_path_string(&d) {
            ctx.stroke_with_path(&path);
        }
    }
    drawn
}

impl Plot {
    /// Forget the data (a new run).
    pub fn clear(&mut self) {
        self.ring.clear();
    }

    /// Record the plot's values at `sample` (non-finite values become gaps).
    pub fn push(&mut self, sample: &Sample) {
        if !self.available {
            return;
        }
        if let Some(values) = self.kind.values(sample) {
            self.ring.push(sample.t_s, &values);
        }
    }

    /// Record `values` at `t_s` [s], in [`PlotKind::series`] order and the
    /// plot's unit (non-finite values become gaps; an earlier time than
    /// the newest clears the plot first).
    pub fn push_values(&mut self, t_s: f64, values: &[f64]) {
        if self.available {
            self.ring.push(t_s, values);
        }
    }

    /// Give the plot a second trace of `series` (values in the plot's
    /// unit), hidden until [`Plot::show_overlay`]; its legend entries go
    /// after the plot's own, in a span with id `legend_id`.
    pub fn add_overlay(&mut self, doc: &Document, series: &'static [Series], legend_id: &str) {
        let Some(legend) = dom::el(doc, "span", "sim-legend-overlay", "") else {
            return;
        };
        legend.set_id(legend_id);
        for s in series {
            if let Some(item) = legend_item(doc, s) {
                let _ = legend.append_child(&item);
            }
        }
        if let Ok(Some(own)) = self.figure.query_selector(".sim-legend") {
            let _ = own.append_child(&legend);
        }
        let _ = legend.set_attribute("hidden", "");
        self.overlay = Some(Overlay {
            series,
            ring: Ring::new(RING_CAPACITY, series.len()),
            legend,
            shown: false,
            drawn_columns: 0,
        });
    }

    /// Record overlay `values` at `t_s` [s] on the plot's time axis (as
    /// [`Plot::push_values`]).
    pub fn push_overlay(&mut self, t_s: f64, values: &[f64]) {
        if let Some(o) = &mut self.overlay {
            o.ring.push(t_s, values);
        }
    }

    /// Forget the overlay's data.
    pub fn clear_overlay(&mut self) {
        if let Some(o) = &mut self.overlay {
            o.ring.clear();
        }
    }

    /// Show or hide the overlay and its legend entries; whether that
    /// changed anything.
    pub fn show_overlay(&mut self, shown: bool) -> bool {
        let Some(o) = &mut self.overlay else {
            return false;
        };
        if o.shown == shown {
            return false;
        }
        o.shown = shown;
        if shown {
            let _ = o.legend.remove_attribute("hidden");
        } else {
            let _ = o.legend.set_attribute("hidden", "");
            o.drawn_columns = 0;
        }
        true
    }

    /// Overlay samples held.
    pub fn overlay_len(&self) -> usize {
        self.overlay.as_ref().map_or(0, |o| o.ring.len())
    }

    /// Pixel columns that showed overlay data in the last drawing, summed
    /// over its series (0 while it is hidden).
    pub fn overlay_drawn(&self) -> usize {
        self.overlay.as_ref().map_or(0, |o| o.drawn_columns)
    }

    /// The shown overlay, if any.
    fn shown_overlay(&self) -> Option<&Overlay> {
        self.overlay.as_ref().filter(|o| o.shown)
    }

    /// The plot's kind.
    pub fn kind(&self) -> PlotKind {
        self.kind
    }

    /// Samples held.
    pub fn len(&self) -> usize {
        self.ring.len()
    }

    /// Show or hide a plot that needs a compared model.
    pub fn set_available(&mut self, compare: bool) {
        self.available = self.kind != PlotKind::Residual || compare;
        self.figure.set_hidden(!self.available);
    }

    /// Draw the window `window` ending at the newest sample, and the readout.
    pub fn draw(&mut self, window: &TimeWindow) {
        if !self.available {
            return;
        }
        let Some(ctx) = &self.ctx else {
            return;
        };
        let dpr = dom::window().map(|w| w.device_pixel_ratio()).unwrap_or(1.0);
        let (w_css, h_css) = self.css_size;
        let (w_px, h_px) = ((w_css * dpr).round() as u32, (h_css * dpr).round() as u32);
        if self.canvas.width() != w_px || self.canvas.height() != h_px {
            self.canvas.set_width(w_px);
            self.canvas.set_height(h_px);
        }
        let _ = ctx.set_transform(dpr, 0.0, 0.0, dpr, 0.0, 0.0);
        ctx.set_fill_style_str(BACKGROUND);
        ctx.fill_rect(0.0, 0.0, w_css, h_css);
        let (ml, mr, mt, mb) = MARGIN;
        let (x0, x1, y0, y1) = (
            ml,
            (w_css - mr).max(ml + 1.0),
            mt,
            (h_css - mb).max(mt + 1.0),
        );
        let newest = self.ring.time_range().map(|(_, t1)| t1).unwrap_or(0.0);
        let (t0, t1) = window.range(newest);
        let width = (x1 - x0).round().max(1.0) as usize;
        let columns = self.ring.columns(t0, t1, width);
        let overlay_columns = self
            .shown_overlay()
            .map(|o| o.ring.columns(t0, t1, width))
            .unwrap_or_default();
        let (v0, v1) = self
            .kind
            .fixed_range()
            .or_else(|| {
                plotview::value_range(
                    columns.iter().chain(&overlay_columns).flatten(),
                    self.kind.min_span(),
                )
            })
            .unwrap_or((-1.0, 1.0));
        let tx = Axis {
            v0: t0,
            v1: t1,
            px0: x0,
            px1: x1,
        };
        let vy = Axis {
            v0,
            v1,
            px0: y1,
            px1: y0,
        };
        self.time_axis = Some(tx);

        // Grid and tick labels.
        ctx.set_line_width(1.0);
        ctx.set_font("11px system-ui, sans-serif");
        ctx.set_fill_style_str(LABEL);
        ctx.set_stroke_style_str(GRID);
        let _ = ctx.set_line_dash(&js_sys::Array::new());
        let v_ticks = plotview::nice_ticks(v0, v1, 4);
        let v_step = plotview::nice_step((v1 - v0) / 4.0);
        let t_ticks = plotview::nice_ticks(t0, t1, 6);
        let t_step = plotview::nice_step((t1 - t0) / 6.0);
        // The grid as one path (one call into the canvas, not one per line).
        let mut grid = String::new();
        for v in &v_ticks {
            let y = vy.to_px(*v).round() + 0.5;
            let _ = write!(grid, "M{x0:.1} {y:.1}H{x1:.1}");
        }
        for t in &t_ticks {
            let x = tx.to_px(*t).round() + 0.5;
            let _ = write!(grid, "M{x:.1} {y0:.1}V{y1:.1}");
        }
        if let Ok(path) = web_sys::Path2d::new_with_path_string(&grid) {
            ctx.stroke_with_path(&path);
        }
        ctx.set_text_align("right");
        ctx.set_text_baseline("middle");
        for v in &v_ticks {
            let y = vy.to_px(*v).round() + 0.5;
            let _ = ctx.fill_text(&plotview::tick_label(*v, v_step), x0 - 4.0, y);
        }
        ctx.set_text_align("center");
        ctx.set_text_baseline("top");
        for t in &t_ticks {
            let x = tx.to_px(*t).round() + 0.5;
            let _ = ctx.fill_text(&plotview::tick_label(*t, t_step), x, y1 + 3.0);
        }
        ctx.set_text_align("left");
        ctx.set_text_baseline("top");
        let _ = ctx.fill_text(&format!("[{}]", self.kind.unit()), 4.0, 2.0);
        ctx.set_text_align("right");
        let _ = ctx.fill_text("t [s]", w_css - 2.0, y1 + 3.0);

        // The series: one vertical min–max stroke per column, joined.
        ctx.save();
        ctx.begin_path();
        ctx.rect(x0, y0, x1 - x0, y1 - y0);
        ctx.clip();
        ctx.set_line_width(1.5);
        stroke_columns(ctx, self.kind.series(), &columns, x0, &vy);
        if let Some(o) = &mut self.overlay {
            o.drawn_columns = if o.shown {
                stroke_columns(ctx, o.series, &overlay_columns, x0, &vy)
            } else {
                0
            };
        }
        ctx.restore();

        // Hover cursor and readout.
        let hover_t = self
            .hover_x_css
            .filter(|x| *x >= x0 && *x <= x1)
            .map(|x| tx.to_value(x));
        if let Some(t) = hover_t {
            let x = tx.to_px(t).round() + 0.5;
            ctx.set_stroke_style_str("#e6e9ee");
            ctx.set_line_width(1.0);
            let _ = ctx.set_line_dash(&js_sys::Array::new());
            ctx.begin_path();
            ctx.move_to(x, y0);
            ctx.line_to(x, y1);
            ctx.stroke();
        }
        self.hover_t = hover_t;
    }

    /// Read the canvas's layout size (call for every plot before drawing any).
    pub fn measure(&mut self) {
        self.css_size = (
            f64::from(self.canvas.client_width()).max(1.0),
            f64::from(self.canvas.client_height()).max(1.0),
        );
    }

    /// Whether the pointer is over the plot.
    pub fn hovered(&self) -> bool {
        self.hover_x_css.is_some()
    }

    /// "t = 1.234 s · φ 9.87° · …" at the hovered time, else at the newest sample.
    pub fn update_readout(&self) {
        if !self.available {
            return;
        }
        let (prefix, found) = match self.hover_t {
            Some(t) => ("at", self.ring.at(t)),
            None => ("now", self.ring.last()),
        };
        let text = match found {
            Some((t, values)) => {
                let mut s = format!("{prefix} t = {}", fmt_unit(t, 3, "s"));
                let overlay = self
                    .shown_overlay()
                    .and_then(|o| o.ring.at(t).map(|at| (o.series, at)))
                    .filter(|(_, (t_twin, _))| (t_twin - t).abs() <= READOUT_MATCH_S)
                    .map(|(series, (_, values))| (series, values));
                let own = self.kind.series().iter().zip(values);
                let twin = overlay
                    .iter()
                    .flat_map(|(series, values)| series.iter().zip(values.iter().copied()));
                for (series, v) in own.chain(twin) {
                    s.push_str(&format!(
                        " · {} {}",
                        series.name,
                        fmt_unit(v, self.kind.decimals(), self.kind.unit())
                    ));
                }
                s
            }
            None => "no data yet".to_owned(),
        };
        if self.readout.text_content().as_deref() != Some(text.as_str()) {
            self.readout.set_text_content(Some(&text));
        }
    }

    /// Save the plot as a PNG file.
    fn save_png<P: PlotHost + 'static>(&self, page: &Rc<RefCell<P>>) {
        let name = format!("quadlab-{}.png", self.kind.id());
        let page = page.clone();
        let callback = Closure::once_into_js(move |blob: JsValue| {
            let Ok(p) = page.try_borrow() else {
                return;
            };
            let result = blob
                .dyn_into::<web_sys::Blob>()
                .map_err(|_| "the browser produced no image".to_owned())
                .and_then(|b| dom::download_blob(p.document(), &name, &b));
            if let Err(e) = result {
                p.notice(&format!("The plot could not be saved: {e}"));
            }
        });
        if let Ok(f) = callback.dyn_into::<js_sys::Function>()
            && self.canvas.to_blob(&f).is_err()
        {
            dom::warn("QuadLab: canvas.toBlob failed");
        }
    }
}

/// Hover, zoom and PNG export on every plot.
pub fn install_input<P: PlotHost + 'static>(page: &Rc<RefCell<P>>) {
    let targets: Vec<(usize, HtmlCanvasElement, HtmlElement)> = page
        .borrow()
        .plots()
        .iter()
        .enumerate()
        .map(|(i, p)| (i, p.canvas.clone(), p.figure.clone()))
        .collect();
    for (i, canvas, figure) in targets {
        {
            let page = page.clone();
            dom::listen(&canvas, "mousemove", move |e: MouseEvent| {
                if let Ok(mut p) = page.try_borrow_mut() {
                    if let Some(plot) = p.plots_mut().get_mut(i) {
                        plot.hover_x_css = Some(e.offset_x());
                    }
                    p.mark_dirty();
                }
            });
        }
        {
            let page = page.clone();
            dom::listen(&canvas, "mouseleave", move |_: MouseEvent| {
                if let Ok(mut p) = page.try_borrow_mut() {
                    if let Some(plot) = p.plots_mut().get_mut(i) {
                        plot.hover_x_css = None;
                    }
                    p.mark_dirty();
                }
            });
        }
        {
            let page = page.clone();
            dom::listen(&canvas, "wheel", move |e: WheelEvent| {
                e.prevent_default();
                if let Ok(mut p) = page.try_borrow_mut() {
                    // One notch (~100 px) zooms the time axis by about 20 %.
                    p.window_mut().zoom((e.delta_y() * 0.002).exp());
                    p.mark_dirty();
                    p.span_changed();
                }
            });
        }
        if let Ok(Some(button)) = figure.query_selector(".sim-png") {
            let page = page.clone();
            dom::listen(&button, "click", move |_: web_sys::Event| {
                if let Ok(p) = page.try_borrow()
                    && let Some(plot) = p.plots().get(i)
                {
                    plot.save_png(&page);
                }
            });
        }
    }
}
