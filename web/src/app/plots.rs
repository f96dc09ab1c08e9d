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
use quadlab_lab::plot::{Ring, Span};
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

/// How far a time label reaches either side of its tick [CSS px] (the
/// widest, e.g. "1234.5", is about 32 px at 11 px; "t [s]" about 22 px).
const LABEL_REACH: f64 = 40.0;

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
    /// What the canvas shows, if the next frame may scroll it.
    drawn: Option<Drawn>,
    /// Whether the pointer was over the plot at the last drawing.
    hovered_last: bool,
    /// Drawings so far: in full, and by scrolling.
    redraws: (u32, u32),
    /// The min/max columns of the plot's own ring.
    cache: ColumnCache,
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
    /// The min/max columns of its ring.
    cache: ColumnCache,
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
        drawn: None,
        hovered_last: false,
        redraws: (0, 0),
        cache: ColumnCache::default(),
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

/// Per series, the dash phase [px] on arrival at each of the newest
/// columns of a drawing, by absolute column index: where the next frame's
/// stroke, which starts a few columns back, picks the dashes up.
type Phases = Vec<(i64, f64)>;

/// Columns of [`Phases`] kept per series (the next frame starts at most
/// [`SEAM_COLUMNS`] + [`JOIN_COLUMNS`] columns before the last end).
const PHASES_KEPT: usize = 32;

/// Columns drawn again to the left of the newest at a scroll, so that the
/// seam between the kept pixels and the new ones carries no anti-aliasing
/// difference.
const SEAM_COLUMNS: usize = 3;

/// Columns of the trace stroked to the left of the region drawn again, so
/// that every segment and line join (miter spikes included) reaching into
/// it is drawn.
const JOIN_COLUMNS: usize = 10;

/// A path coordinate as the canvas reads it (one decimal, as
/// [`plotview::push_fixed1`] writes it), for the dash length.
fn as_written(v: f64) -> f64 {
    let v = if v.is_finite() { v } else { 0.0 };
    (v.clamp(-1e6, 1e6) * 10.0).round() / 10.0
}

/// Stroke `series` from their min/max `columns` (one per pixel column
/// from `x0` [CSS px]) on the value axis `vy`, from column `from` on: one
/// SVG path per series, one vertical min–max stroke per column, joined.
/// `abs0` is the absolute index of column 0 ([`plotview::ColumnWindow`]);
/// a dashed series continues the dashes of `last` (the previous drawing's
/// [`Phases`]) at column `from`. Returns this drawing's [`Phases`].
fn stroke_columns(
    ctx: &CanvasRenderingContext2d,
    series: &[Series],
    columns: &[Vec<Option<(f64, f64)>>],
    geometry: (f64, &Axis),
    from: usize,
    abs0: i64,
    last: Option<&[Phases]>,
) -> Vec<Phases> {
    let (x0, vy) = geometry;
    let dash = js_sys::Array::of2(&JsValue::from_f64(5.0), &JsValue::from_f64(4.0));
    let mut out = Vec::with_capacity(series.len());
    for (i, (series, cols)) in series.iter().zip(columns).enumerate() {
        ctx.set_stroke_style_str(series.colour);
        let start = abs0 + from as i64;
        let offset = if series.dashed {
            last.and_then(|p| p.get(i))
                .and_then(|p| p.iter().find(|(k, _)| *k == start))
                .map_or(0.0, |(_, phase)| *phase)
        } else {
            0.0
        };
        let _ = if series.dashed {
            ctx.set_line_dash(&dash)
        } else {
            ctx.set_line_dash(&js_sys::Array::new())
        };
        ctx.set_line_dash_offset(offset);
        // One SVG path string per series: one call into the canvas
        // instead of two per pixel column.
        let mut d = String::with_capacity(cols.len().saturating_sub(from) * 24);
        let mut pen: Option<(f64, f64)> = None;
        let mut phase = offset;
        let mut phases = Phases::new();
        let keep_from = cols.len().saturating_sub(PHASES_KEPT);
        for (c, span) in cols.iter().enumerate().skip(from) {
            let Some((lo, hi)) = span else {
                pen = None;
                continue;
            };
            let x = x0 + c as f64 + 0.5;
            let (ylo, yhi) = (vy.to_px(*lo), vy.to_px(*hi));
            let (xw, ylow) = (as_written(x), as_written(ylo));
            match pen {
                Some((px, py)) => {
                    phase += (xw - px).hypot(ylow - py);
                    d.push('L');
                }
                // Each subpath starts its dashes at the stroke's offset.
                None => {
                    phase = offset;
                    d.push('M');
                }
            }
            if c >= keep_from {
                phases.push((abs0 + c as i64, phase));
            }
            plotview::push_fixed1(&mut d, x);
            d.push(' ');
            plotview::push_fixed1(&mut d, ylo);
            pen = Some((xw, ylow));
            if (yhi - ylo).abs() >= 0.05 {
                d.push('V');
                plotview::push_fixed1(&mut d, yhi);
                let yhiw = as_written(yhi);
                phase += (yhiw - ylow).abs();
                pen = Some((xw, yhiw));
            }
        }
        if let Ok(path) = web_sys::Path2d::new_with_path_string(&d) {
            ctx.stroke_with_path(&path);
        }
        out.push(phases);
    }
    out
}

/// What a plot's canvas shows, so that the next frame can scroll it
/// instead of drawing every column again.
struct Drawn {
    /// Size, axes and traces: anything else changed, the plot is drawn
    /// again in full.
    layout: Layout,
    /// Its [`plotview::ColumnWindow::end_col`].
    end_col: i64,
    /// The samples held then (own, overlay): a change is new data.
    data: (DataStamp, DataStamp),
    /// The dash phases of its own series, then of its overlay's.
    phases: (Vec<Phases>, Vec<Phases>),
}

/// See [`Drawn::layout`].
#[derive(Clone, Copy, Debug, PartialEq)]
struct Layout {
    canvas_px: (u32, u32),
    css_size: (f64, f64),
    dpr: f64,
    span_s: f64,
    range: (f64, f64),
    overlay_shown: bool,
}

/// A ring's sample count and newest time.
type DataStamp = (usize, Option<(f64, f64)>);

/// A ring's min/max columns over a [`plotview::ColumnWindow`], kept from
/// frame to frame: a frame computes again only the columns that can hold
/// samples that arrived since (from the column of the newest one it had
/// seen), and shifts the rest, instead of going over every sample of the
/// window for every plot at every frame.
#[derive(Default)]
struct ColumnCache {
    /// The columns' width and time step (bits) when computed.
    key: Option<(usize, u64)>,
    end_col: i64,
    newest_s: Option<f64>,
    columns: Vec<Vec<Option<Span>>>,
}

impl ColumnCache {
    /// The columns of `ring` over `cw` (`width` of them per series).
    fn update(
        &mut self,
        ring: &Ring,
        cw: &plotview::ColumnWindow,
        width: usize,
    ) -> &[Vec<Option<Span>>] {
        let key = Some((width, cw.dt_s.to_bits()));
        let newest_s = ring.time_range().map(|(_, t)| t);
        let moved = cw.end_col - self.end_col;
        let reusable = self.key == key
            && (0..width as i64).contains(&moved)
            && matches!((self.newest_s, newest_s), (Some(a), Some(b)) if b >= a)
            && self.columns.len() == ring.series();
        match (reusable, self.newest_s) {
            (true, Some(seen_s)) => {
                let d = moved as usize;
                // One column more than the newest sample's: its column by
                // t / dt and by the ring's binning from the window's start
                // can differ by one at a boundary (rounding).
                let first = ((seen_s / cw.dt_s).floor() as i64 - 1)
                    .clamp(cw.end_col - width as i64, cw.end_col);
                let n = (cw.end_col - first) as usize;
                let fresh = ring.columns(first as f64 * cw.dt_s, cw.t1_s, n);
                for (col, new) in self.columns.iter_mut().zip(fresh) {
                    col.drain(..d.min(col.len()));
                    col.resize(width, None);
                    if let Some(tail) = col.get_mut(width - n..) {
                        tail.copy_from_slice(new.get(..n).unwrap_or(&[]));
                    }
                }
            }
            _ => self.columns = ring.columns(cw.t0_s, cw.t1_s, width),
        }
        self.key = key;
        self.end_col = cw.end_col;
        self.newest_s = newest_s;
        &self.columns
    }

    /// Forget the columns (the ring was cleared).
    fn clear(&mut self) {
        self.key = None;
    }
}

impl Plot {
    /// Forget the data (a new run).
    pub fn clear(&mut self) {
        self.ring.clear();
        self.cache.clear();
        self.drawn = None;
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
            cache: ColumnCache::default(),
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
            o.cache.clear();
        }
        self.drawn = None;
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

    /// Drawings so far: (in full, by scrolling).
    pub fn redraws(&self) -> (u32, u32) {
        self.redraws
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
        self.drawn = None;
        self.available = self.kind != PlotKind::Residual || compare;
        self.figure.set_hidden(!self.available);
    }

    /// Draw the window `window` ending at the newest sample: in full when
    /// the size, the axes, the traces or the cursor changed, otherwise by
    /// scrolling the drawn columns and drawing only the newest
    /// ([`plotview::redraw`]).
    pub fn draw(&mut self, window: &TimeWindow) {
        if !self.available {
            return;
        }
        // The caches lent to the drawing, so that it reads their columns
        // in place while it updates the plot's other fields.
        let mut cache = std::mem::take(&mut self.cache);
        let mut overlay_cache = self.overlay.as_mut().map(|o| std::mem::take(&mut o.cache));
        self.draw_with(window, &mut cache, overlay_cache.as_mut());
        self.cache = cache;
        if let (Some(o), Some(c)) = (&mut self.overlay, overlay_cache) {
            o.cache = c;
        }
    }

    /// [`Plot::draw`] with the plot's column caches (own, overlay's).
    fn draw_with(
        &mut self,
        window: &TimeWindow,
        cache: &mut ColumnCache,
        overlay_cache: Option<&mut ColumnCache>,
    ) {
        let Some(ctx) = self.ctx.clone() else {
            return;
        };
        let dpr = dom::window().map(|w| w.device_pixel_ratio()).unwrap_or(1.0);
        let (w_css, h_css) = self.css_size;
        let (w_px, h_px) = ((w_css * dpr).round() as u32, (h_css * dpr).round() as u32);
        let mut resized = false;
        if self.canvas.width() != w_px || self.canvas.height() != h_px {
            // A new size clears the canvas.
            self.canvas.set_width(w_px);
            self.canvas.set_height(h_px);
            resized = true;
        }
        let _ = ctx.set_transform(dpr, 0.0, 0.0, dpr, 0.0, 0.0);
        let (ml, mr, mt, mb) = MARGIN;
        let (x0, x1, y0, y1) = (
            ml,
            (w_css - mr).max(ml + 1.0),
            mt,
            (h_css - mb).max(mt + 1.0),
        );
        let newest = self.ring.time_range().map(|(_, t1)| t1).unwrap_or(0.0);
        let width = (x1 - x0).round().max(1.0) as usize;
        let cw = window.columns(newest, width);
        let (t0, t1) = (cw.t0_s, cw.t1_s);
        let columns = cache.update(&self.ring, &cw, width);
        let overlay_columns = match (&self.overlay, overlay_cache) {
            (Some(o), Some(c)) if o.shown => c.update(&o.ring, &cw, width),
            _ => &[],
        };
        let wanted = plotview::value_range(
            columns.iter().chain(overlay_columns).flatten(),
            self.kind.min_span(),
        )
        .unwrap_or((-1.0, 1.0));
        let (v0, v1) = self.kind.fixed_range().unwrap_or_else(|| {
            plotview::steady_range(self.drawn.as_ref().map(|d| d.layout.range), wanted)
        });
        let layout = Layout {
            canvas_px: (w_px, h_px),
            css_size: (w_css, h_css),
            dpr,
            span_s: window.span_s(),
            range: (v0, v1),
            overlay_shown: self.shown_overlay().is_some(),
        };
        let data = (
            (self.ring.len(), self.ring.time_range()),
            self.shown_overlay()
                .map_or((0, None), |o| (o.ring.len(), o.ring.time_range())),
        );
        let hovered = self.hover_x_css.is_some();
        // Whole device pixels per column (an integer ratio), so that a
        // scroll moves the pixels exactly.
        let scrollable = dpr.fract() == 0.0 && (x1 - x0) == width as f64;
        let last = self.drawn.take().filter(|d| {
            !resized && !hovered && !self.hovered_last && scrollable && d.layout == layout
        });
        let plan = plotview::redraw(
            last.as_ref().map(|d| d.end_col),
            cw.end_col,
            width,
            last.as_ref().is_none_or(|d| d.data != data),
        );
        self.hovered_last = hovered;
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
        if let Some(o) = &mut self.overlay {
            o.drawn_columns = if o.shown {
                overlay_columns
                    .iter()
                    .flatten()
                    .filter(|c| c.is_some())
                    .count()
            } else {
                0
            };
        }
        let abs0 = cw.end_col - width as i64;
        let (from, last_phases, strip_redrawn) = match plan {
            plotview::Redraw::Nothing => {
                self.drawn = last;
                return;
            }
            plotview::Redraw::Full => {
                self.redraws.0 = self.redraws.0.saturating_add(1);
                ctx.set_fill_style_str(BACKGROUND);
                ctx.fill_rect(0.0, 0.0, w_css, h_css);
                (0, None, None)
            }
            plotview::Redraw::Scroll(d) => {
                self.redraws.1 = self.redraws.1.saturating_add(1);
                // Move the plot area's columns and the time labels below
                // them left by `d`, in one copy (a canvas drawn onto itself
                // is copied first), then draw again from the column of the
                // newest sample drawn last time (before the window fills,
                // new samples land left of its end).
                if d > 0 {
                    let keep = w_css - x0 - d as f64;
                    let _ = ctx
                        .draw_image_with_html_canvas_element_and_sw_and_sh_and_dx_and_dy_and_dw_and_dh(
                            &self.canvas,
                            (x0 + d as f64) * dpr,
                            y0 * dpr,
                            keep * dpr,
                            (h_css - y0) * dpr,
                            x0,
                            y0,
                            keep,
                            h_css - y0,
                        );
                }
                let newest_col =
                    |stamp: &DataStamp| stamp.1.map(|(_, t)| (t / cw.dt_s).floor() as i64);
                let first_new = last
                    .as_ref()
                    .and_then(|l| {
                        [newest_col(&l.data.0), newest_col(&l.data.1)]
                            .into_iter()
                            .flatten()
                            .min()
                    })
                    .unwrap_or(cw.end_col)
                    .min(cw.end_col - d as i64);
                let from = usize::try_from(first_new - abs0 - SEAM_COLUMNS as i64).unwrap_or(0);
                ctx.set_fill_style_str(BACKGROUND);
                ctx.fill_rect(x0 + from as f64, y0, x1 - x0 - from as f64, y1 - y0);
                // The time labels' strip, below the plot area: the moved
                // labels stay, except within a label's reach of its ends,
                // where labels leave (left), arrive and the "t [s]" sits
                // (right).
                let strip = (
                    x0 + LABEL_REACH,
                    (x0 + from as f64).min(x1 - d as f64) - LABEL_REACH,
                );
                ctx.fill_rect(0.0, y1 + 1.0, strip.0, h_css - y1 - 1.0);
                ctx.fill_rect(strip.1, y1 + 1.0, w_css - strip.1, h_css - y1 - 1.0);
                (from, last.map(|l| l.phases), Some(strip))
            }
        };
        let full = from == 0 && last_phases.is_none();
        let region_x = x0 + from as f64;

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
        // The grid as one path (one call into the canvas, not one per line),
        // over the region drawn.
        let mut grid = String::new();
        for v in &v_ticks {
            let y = vy.to_px(*v).round() + 0.5;
            let _ = write!(grid, "M{region_x:.1} {y:.1}H{x1:.1}");
        }
        for t in &t_ticks {
            let x = tx.to_px(*t).round() + 0.5;
            if x >= region_x - 1.0 {
                let _ = write!(grid, "M{x:.1} {y0:.1}V{y1:.1}");
            }
        }
        ctx.save();
        ctx.begin_path();
        ctx.rect(region_x, 0.0, x1 - region_x, y1);
        ctx.clip();
        if let Ok(path) = web_sys::Path2d::new_with_path_string(&grid) {
            ctx.stroke_with_path(&path);
        }
        ctx.restore();
        if full {
            ctx.set_text_align("right");
            ctx.set_text_baseline("middle");
            for v in &v_ticks {
                let y = vy.to_px(*v).round() + 0.5;
                let _ = ctx.fill_text(&plotview::tick_label(*v, v_step), x0 - 4.0, y);
            }
            ctx.set_text_align("left");
            ctx.set_text_baseline("top");
            let _ = ctx.fill_text(&format!("[{}]", self.kind.unit()), 4.0, 2.0);
        }
        ctx.set_text_align("center");
        ctx.set_text_baseline("top");
        ctx.save();
        if let Some((left, right)) = strip_redrawn {
            // Only the strip's cleared ends: a label drawn again over its
            // moved copy would double its anti-aliased edges.
            ctx.begin_path();
            ctx.rect(0.0, y1 + 1.0, left, h_css - y1 - 1.0);
            ctx.rect(right, y1 + 1.0, w_css - right, h_css - y1 - 1.0);
            ctx.clip();
        }
        for t in &t_ticks {
            let x = tx.to_px(*t).round() + 0.5;
            let reaches = strip_redrawn
                .is_none_or(|(left, right)| x - LABEL_REACH < left || x + LABEL_REACH > right);
            if reaches {
                let _ = ctx.fill_text(&plotview::tick_label(*t, t_step), x, y1 + 3.0);
            }
        }
        ctx.set_text_align("right");
        let _ = ctx.fill_text("t [s]", w_css - 2.0, y1 + 3.0);
        ctx.restore();

        // The series: one vertical min–max stroke per column, joined.
        ctx.save();
        ctx.begin_path();
        ctx.rect(region_x, y0, x1 - region_x, y1 - y0);
        ctx.clip();
        ctx.set_line_width(1.5);
        let stroke_from = from.saturating_sub(JOIN_COLUMNS);
        let own = stroke_columns(
            &ctx,
            self.kind.series(),
            columns,
            (x0, &vy),
            stroke_from,
            abs0,
            last_phases.as_ref().map(|p| p.0.as_slice()),
        );
        let overlay = match &self.overlay {
            Some(o) if o.shown => stroke_columns(
                &ctx,
                o.series,
                overlay_columns,
                (x0, &vy),
                stroke_from,
                abs0,
                last_phases.as_ref().map(|p| p.1.as_slice()),
            ),
            _ => Vec::new(),
        };
        ctx.restore();

        // Hover cursor (a plot with the pointer over it is drawn in full
        // at every frame, and once more after the pointer leaves).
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
        self.drawn = Some(Drawn {
            layout,
            end_col: cw.end_col,
            data,
            phases: (own, overlay),
        });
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

#[cfg(test)]
mod tests {
    // Test code: a failed check should stop the test loudly.
    #![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

    use super::*;
    use wasm_bindgen_test::{wasm_bindgen_test, wasm_bindgen_test_configure};

    wasm_bindgen_test_configure!(run_in_browser);

    /// A plot of `kind` in a fixed-size box of the test page.
    fn plot(kind: PlotKind, id: &str) -> Plot {
        let doc = dom::document().expect("a document");
        let body = doc.body().expect("a body");
        let container = doc.create_element("div").expect("a div");
        container.set_id(id);
        body.append_child(&container).expect("appended");
        let plot = build_one(&doc, &container, id, kind).expect("a plot");
        plot.canvas
            .set_attribute("style", "display:block;width:600px;height:160px")
            .expect("styled");
        plot
    }

    fn pixels(plot: &Plot) -> Vec<u8> {
        let ctx = plot.ctx.as_ref().expect("a 2D context");
        let (w, h) = (plot.canvas.width(), plot.canvas.height());
        ctx.get_image_data(0, 0, w as i32, h as i32)
            .expect("image data")
            .data()
            .0
    }

    /// Motor commands [%] at `t_s`: four waves of different periods, one
    /// with steps (the plot's range is fixed, 0–100 %).
    fn commands(t_s: f64) -> [f64; 4] {
        let step = if (t_s * 1.3).fract() < 0.5 {
            70.0
        } else {
            30.0
        };
        [
            50.0 + 30.0 * (2.0 * t_s).sin(),
            50.0 + 10.0 * (13.0 * t_s).sin(),
            step,
            20.0 + 5.0 * (t_s * 40.0).sin(),
        ]
    }

    /// Pixels (RGBA) that differ by more than 40 in a channel.
    fn differing(a: &[u8], b: &[u8]) -> usize {
        a.chunks(4)
            .zip(b.chunks(4))
            .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > 40))
            .count()
    }

    /// How many pixels of two equal-sized drawings differ, how many of
    /// those are in the time labels' strip below the plot area, and how
    /// many the full one traced (neither background nor grid).
    fn compare(scrolled: &Plot, full: &Plot) -> (usize, usize, usize) {
        let (a, b) = (pixels(scrolled), pixels(full));
        assert_eq!(a.len(), b.len());
        assert!(a.len() >= 600 * 160 * 4);
        // The test page's device pixel ratio is 1: the strip is the
        // bottom margin's rows below the plot area's last one.
        let (w, h) = (full.canvas.width() as usize, full.canvas.height() as usize);
        let strip = (h - (MARGIN.3 as usize - 1)) * w * 4;
        let traced = b
            .chunks(4)
            .filter(|p| p[0] > 0x30 || p[1] > 0x40 || p[2] > 0x50)
            .count();
        (
            differing(&a, &b),
            differing(&a[strip..], &b[strip..]),
            traced,
        )
    }

    /// A plot drawn once, in full, from the samples up to `n`.
    fn drawn_in_full(n: u32, id: &str, window: &TimeWindow) -> Plot {
        let mut full = plot(PlotKind::Commands, id);
        full.measure();
        for i in 0..n {
            let t = f64::from(i) * 1e-3;
            full.push_values(t, &commands(t));
        }
        full.draw(window);
        assert_eq!(full.redraws(), (1, 0));
        full
    }

    /// Pixels of the time labels' strip that may differ between a scrolled
    /// and a full drawing.
    const STRIP_DIFFER_MAX: usize = 10;

    #[wasm_bindgen_test]
    fn a_plot_drawn_by_scrolling_shows_what_one_drawn_in_full_shows() {
        let window = TimeWindow::default();
        let mut scrolled = plot(PlotKind::Commands, "test-scrolled");
        scrolled.measure();
        // 8 s at 1 kHz, drawn at 60 frames per second of simulated time,
        // and compared with a plot drawn in full at some of those frames
        // (the time labels move across the strip below the plot).
        let mut next_frame_s = 0.0;
        let mut frames = 0;
        let mut compared = 0;
        for i in 0..8000 {
            let t = f64::from(i) * 1e-3;
            scrolled.push_values(t, &commands(t));
            if t >= next_frame_s {
                scrolled.draw(&window);
                next_frame_s += 1.0 / 60.0;
                frames += 1;
                if frames % 37 == 0 {
                    let full = drawn_in_full(i + 1, &format!("test-full-{frames}"), &window);
                    let (differ, in_strip, traced) = compare(&scrolled, &full);
                    // A scroll that moved the pixels by a column too many
                    // or too few would differ along every trace (thousands
                    // of pixels); a time label left behind or drawn twice,
                    // by tens in the strip (measured: 24–42).
                    assert!(traced > 1000, "frame {frames}: {traced} traced pixels");
                    assert!(
                        differ * 100 < traced + 2000,
                        "frame {frames}: {differ} of {traced} drawn pixels differ between the scrolled and the full drawing"
                    );
                    assert!(
                        in_strip <= STRIP_DIFFER_MAX,
                        "frame {frames}: {in_strip} pixels of the time labels differ between the scrolled and the full drawing"
                    );
                    compared += 1;
                    full.figure.remove();
                }
            }
        }
        scrolled.draw(&window);
        let full = drawn_in_full(8000, "test-full", &window);
        let (full_draws, scrolls) = scrolled.redraws();
        assert!(
            scrolls > 400 && full_draws <= 2,
            "{full_draws} full drawings, {scrolls} by scrolling"
        );
        assert!(compared >= 12, "{compared} comparisons");
        let (differ, in_strip, traced) = compare(&scrolled, &full);
        assert!(traced > 2000, "{traced} traced pixels");
        assert!(
            in_strip <= STRIP_DIFFER_MAX,
            "{in_strip} pixels of the time labels differ"
        );
        assert!(
            differ * 200 < traced,
            "{differ} of {traced} drawn pixels differ between the scrolled and the full drawing"
        );
        // Nothing new: nothing drawn.
        scrolled.draw(&window);
        assert_eq!(scrolled.redraws(), (full_draws, scrolls));
    }
}
