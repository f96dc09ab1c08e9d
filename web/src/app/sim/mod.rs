//! The Simulator page (`#/sim`): the page's one frame loop
//! (`frame_loop`) steps a `quadlab_lab::session::Session` at its fixed dt
//! (through [`crate::live::LiveClock`]), records into the live plots,
//! hands the frame's scene to its 3D view and renders; and the page
//! wires the toolbar, the set-up panels, the permalink in the hash, the
//! keyboard and the exports. Nothing is computed here: the set-up, the run
//! and its CSV come from `quadlab-lab`, the physics from `quadlab-core`.

mod diagram;
mod panels;

use super::frame_loop::{self, Tick};
use super::plots::{self, PlotHost};
use super::view3d::{self, View3d, ViewConfig};
use super::{dom, router};
use crate::live::{LiveClock, SlowMeter};
use crate::plotview::TimeWindow;
use crate::render::{RotorLayout, SceneInput, thrust_arrow_scale_m_per_n};
use crate::route::Route;
use crate::simview::{self, KeyAction, PlotKind};
use quadlab_lab::session::Session;
use quadlab_lab::setup::Setup;
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;
use web_sys::{
    Document, Element, HtmlDialogElement, HtmlElement, HtmlInputElement, HtmlSelectElement,
    KeyboardEvent,
};

/// Wall-time budget of the physics steps in one frame [ms]: beyond it the
/// frame stops stepping (the clock drops the rest) so the page stays responsive.
const STEP_BUDGET_MS: f64 = 8.0;

/// The reference ghost shows once the attitude is this far off it [rad] (0.5°).
const GHOST_MIN_OFFSET_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;

/// How often the text readouts are refreshed [ms].
const TEXT_PERIOD_MS: f64 = 100.0;

/// The page's state, shared by the frame loop, the listeners and the test hooks.
pub(super) struct Page {
    doc: Document,
    setup: Setup,
    /// The running session; `None` when the set-up could not start (the
    /// banner says why).
    session: Option<Session>,
    /// Why the last start failed.
    start_error: Option<String>,
    /// The first run waits for the 3D view's first frame
    /// ([`Page::start_due`]): since when, `performance.now()` [ms].
    start_pending: Option<f64>,
    clock: LiveClock,
    window: TimeWindow,
    plots: Vec<plots::Plot>,
    fields: Vec<panels::FieldView>,
    last_frame_ms: Option<f64>,
    last_text_ms: f64,
    /// The plots need a redraw.
    dirty: bool,
    /// Whether the run fell behind real time recently (the "slowed" notice).
    slow: SlowMeter,
    /// The page was hidden (another tab): the next frame's gap is not
    /// counted as falling behind.
    was_hidden: bool,
    /// The 3D view, if the page has its canvas.
    view: Option<View3d>,
    /// The scene the view draws at the next frame.
    scene: SceneInput,
    /// Frames drawn (for the tests and the benchmark).
    frames: u64,
    /// Wall time of the last frames' work (physics, plots, text) [ms], a
    /// ring of [`WORK_SAMPLES`] for the benchmark.
    work_ms: Vec<f64>,
    /// Summed wall time of the frames' physics, scene hand-over, plots and
    /// text [ms], for the benchmark's breakdown.
    work_split_ms: [f64; 4],
}

/// The longest the first run waits for the 3D view's first frame [ms].
const START_WAIT_MS: f64 = 1500.0;

/// Frames whose work time [`Page::work_ms`] keeps.
const WORK_SAMPLES: usize = 600;

thread_local! {
    /// The page, for the test hooks.
    static PAGE: RefCell<Option<Rc<RefCell<Page>>>> = const { RefCell::new(None) };
}

/// Start the Simulator page, if the document has it.
pub fn start(document: &Document) {
    let (Some(plots_box), Some(panels_box)) = (
        document.get_element_by_id("sim-plots"),
        document.get_element_by_id("sim-panels"),
    ) else {
        return;
    };
    let (setup, messages) = initial_setup();
    let page = Rc::new(RefCell::new(Page {
        doc: document.clone(),
        setup,
        session: None,
        start_error: None,
        start_pending: Some(dom::now_ms()),
        clock: LiveClock::default(),
        window: TimeWindow::default(),
        plots: plots::build(document, &plots_box, "sim", &PlotKind::ALL),
        fields: panels::build(document, &panels_box),
        last_frame_ms: None,
        last_text_ms: f64::NEG_INFINITY,
        dirty: true,
        slow: SlowMeter::default(),
        was_hidden: false,
        view: View3d::new(document, ViewConfig::SIM),
        scene: view3d::hover_scene(),
        frames: 0,
        work_ms: Vec::with_capacity(WORK_SAMPLES),
        work_split_ms: [0.0; 4],
    }));
    PAGE.with(|p| *p.borrow_mut() = Some(page.clone()));
    {
        let mut p = page.borrow_mut();
        // At once, not at the first frame: the lesson widgets share its
        // device, also when the page opens on another route. The run itself
        // starts once the view shows its first frame (`Page::start_due`).
        if let Some(view) = &p.view {
            view.start();
        }
        p.update_text(true);
        p.refresh_fields();
        p.show_link_messages(&messages);
    }
    plots::install_input(&page);
    panels::install_input(&page);
    install_toolbar(&page);
    install_keys(&page);
    install_hash(&page);
    install_visibility(&page);
    run_loop(page);
}

/// The set-up of the page's hash, and what it rejected.
fn initial_setup() -> (Setup, Vec<String>) {
    let hash = dom::window()
        .and_then(|w| w.location().hash().ok())
        .unwrap_or_default();
    match simview::hash_query(&hash) {
        Some(query) => Setup::from_query(query),
        None => (Setup::default(), Vec::new()),
    }
}

impl Page {
    /// Start the set-up's run from t = 0 (reset, or after a change).
    fn restart(&mut self) {
        if self.start_pending.take().is_some() {
            dom::mark("quadlab-run-started");
        }
        match Session::start(&self.setup) {
            Ok(session) => self.install(session),
            Err(e) => {
                self.session = None;
                self.start_error = Some(e.to_string());
                self.update_text(true);
            }
        }
    }

    /// Whether the first run should start now. Starting it (the scenario's
    /// auto-tune, 70–90 ms measured in Chromium on 2026-12-24) before the
    /// 3D view's first frame put that time between navigation and the
    /// frame: it waits for the view's first frame, for its failure, for
    /// another route (no frame to wait for), or [`START_WAIT_MS`] at most.
    fn start_due(&self, tick: Tick) -> bool {
        let Some(since_ms) = self.start_pending else {
            return false;
        };
        tick == Tick::Away
            || self.view.as_ref().is_none_or(View3d::settled)
            || dom::now_ms() - since_ms >= START_WAIT_MS
    }

    /// Make `session` the live run.
    fn install(&mut self, session: Session) {
        self.session = Some(session);
        self.start_error = None;
        self.clock.clear();
        for plot in &mut self.plots {
            plot.clear();
        }
        self.record();
        self.slow.clear();
        if let Some(view) = &self.view {
            view.clear_trail();
        }
        if let Some(s) = &self.session {
            diagram::draw(&self.doc, s.layout());
            panels::show_tuning(&self.doc, s);
            for plot in &mut self.plots {
                plot.set_available(s.compared_model().is_some());
            }
        }
        self.dirty = true;
        self.update_text(true);
        self.show_scene();
    }

    /// Try setting field `key` to `text`: the set-up and a session must both
    /// accept it; otherwise nothing changes and the error is returned.
    fn apply(&mut self, key: &str, text: &str) -> Result<(), String> {
        let mut next = self.setup.clone();
        next.set(key, text).map_err(|e| e.to_string())?;
        let session = Session::start(&next).map_err(|e| e.to_string())?;
        self.setup = next;
        self.install(session);
        self.write_hash();
        self.refresh_fields();
        Ok(())
    }

    /// Replace the set-up as a whole (a loaded file or a pasted link).
    fn replace_setup(&mut self, setup: Setup) -> Result<(), String> {
        let session = Session::start(&setup).map_err(|e| e.to_string())?;
        self.setup = setup;
        self.install(session);
        self.write_hash();
        self.refresh_fields();
        Ok(())
    }

    fn refresh_fields(&self) {
        panels::refresh(&self.fields, &self.setup);
    }

    /// Put the set-up into the hash (`#/sim?…`) without a history entry.
    fn write_hash(&self) {
        let Some(window) = dom::window() else {
            return;
        };
        let hash = simview::sim_hash(&self.setup.to_query());
        if let Ok(history) = window.history() {
            let _ = history.replace_state_with_url(&JsValue::NULL, "", Some(&hash));
        }
    }

    /// Report what a permalink's loading rejected.
    fn show_link_messages(&self, messages: &[String]) {
        if messages.is_empty() {
            return;
        }
        let mut text = String::from("This link's set-up could not be loaded as it stands:");
        for m in messages {
            text.push_str("\n• ");
            text.push_str(m);
        }
        text.push_str(
            "\nThe rest comes from the link where it could be read, else from the defaults.",
        );
        notice(&self.doc, &text);
    }

    /// Record the session's current sample into the plots.
    fn record(&mut self) {
        let Some(session) = &self.session else {
            return;
        };
        let sample = session.sample();
        for plot in &mut self.plots {
            plot.push(&sample);
        }
    }

    /// Run up to `steps` physics steps within the wall-time budget; returns
    /// how many ran.
    fn step(&mut self, steps: u32, budget_ms: f64) -> u32 {
        let perf = dom::window().and_then(|w| w.performance());
        let t0 = perf.as_ref().map(|p| p.now()).unwrap_or(0.0);
        let mut ran = 0;
        while ran < steps {
            let Some(session) = &mut self.session else {
                break;
            };
            if !session.step() {
                break;
            }
            ran += 1;
            self.record();
            if ran % 32 == 0
                && let Some(p) = &perf
                && p.now() - t0 > budget_ms
            {
                break;
            }
        }
        if ran > 0 {
            self.dirty = true;
        }
        ran
    }

    /// The 3D view's scene of the live state: the vehicle, its rotors'
    /// thrust arrows (scaled so hover thrust is one arm long) and, in closed
    /// loop, the ghost of the reference attitude; drawn at the frame's end.
    fn show_scene(&mut self) {
        if let Some(s) = &self.session {
            let sample = s.sample();
            let mut scene = SceneInput::new(sample.state);
            scene.layout = RotorLayout::from(s.layout());
            let params = s.params();
            let hover_thrust_n = params.mass_kg() * params.gravity_m_s2() / 4.0;
            scene.thrust_arrow_m_per_n =
                thrust_arrow_scale_m_per_n(params.arm_length_m(), hover_thrust_n);
            scene.thrust_n = Some(sample.thrust_n);
            // The ghost only where it tells something: coinciding with the
            // body it would merely tint it.
            let e = sample.state.euler;
            let off_rad = (0..3)
                .map(|i| (e[i] - sample.euler_ref_rad[i]).abs())
                .fold(0.0, f64::max);
            if s.is_closed_loop() && off_rad > GHOST_MIN_OFFSET_RAD {
                scene.reference_euler_rad = Some(sample.euler_ref_rad);
            }
            self.scene = scene;
        }
    }

    /// One animation frame.
    fn frame(&mut self, time_ms: f64) {
        let perf = dom::window().and_then(|w| w.performance());
        let now = || perf.as_ref().map(|p| p.now()).unwrap_or(0.0);
        let frame_dt_s = self
            .last_frame_ms
            .map(|last| (time_ms - last) / 1000.0)
            .unwrap_or(0.0);
        self.last_frame_ms = Some(time_ms);
        let t0 = now();
        if let Some(dt_s) = self.session.as_ref().map(Session::dt_s) {
            let wanted = self.clock.advance(frame_dt_s, dt_s);
            let ran = self.step(wanted.steps, STEP_BUDGET_MS);
            let behind = f64::from(wanted.steps - ran) * dt_s + wanted.dropped_s;
            let counts = !self.clock.paused() && !self.was_hidden;
            self.slow
                .frame(frame_dt_s, self.clock.speed(), behind, counts);
        }
        self.was_hidden = false;
        let t1 = now();
        self.show_scene();
        let t2 = now();
        let text_due = time_ms - self.last_text_ms >= TEXT_PERIOD_MS;
        if self.dirty {
            plots::draw_all(&mut self.plots, &self.window);
            self.dirty = false;
        }
        if text_due {
            plots::update_readouts(&self.plots);
        }
        let t3 = now();
        self.frames += 1;
        if text_due {
            self.last_text_ms = time_ms;
            self.update_text(false);
        }
        let t4 = now();
        for (sum, d) in self
            .work_split_ms
            .iter_mut()
            .zip([t1 - t0, t2 - t1, t3 - t2, t4 - t3])
        {
            *sum += d;
        }
    }

    /// The clock, the readout, the banner and the measured step metrics.
    fn update_text(&mut self, force: bool) {
        let doc = &self.doc;
        let Some(session) = &self.session else {
            if self.start_pending.is_some() {
                dom::set_text(doc, "sim-clock", "t = – s (starting…)");
                banner(doc, None);
                return;
            }
            dom::set_text(doc, "sim-clock", "t = – s");
            let why = self.start_error.clone().unwrap_or_default();
            banner(
                doc,
                Some(&format!(
                    "This set-up cannot run: {why}\nChange the set-up, or pick a scenario."
                )),
            );
            return;
        };
        let mut clock = format!(
            "t = {} / {}",
            simview::fmt_unit(session.time_s(), 3, "s"),
            simview::fmt_unit(session.duration_s(), 1, "s")
        );
        if session.stop().is_some() {
            clock.push_str(" (stopped)");
        } else if session.done() {
            clock.push_str(" (done)");
        } else if self.clock.paused() {
            clock.push_str(" (paused)");
        } else if let Some(rate) = self.slow.slowed() {
            clock.push_str(&crate::live::slowed_notice(rate));
        }
        dom::set_text(doc, "sim-clock", &clock);
        let sample = session.sample();
        let deg = |x: f64| simview::fmt_unit(x.to_degrees(), 2, "°");
        let e = sample.state.euler;
        let cmp = sample.compare.map(|c| c.euler);
        for (i, name) in ["phi", "theta", "psi"].iter().enumerate() {
            dom::set_text(doc, &format!("sim-ro-{name}-true"), &deg(e[i]));
            dom::set_text(
                doc,
                &format!("sim-ro-{name}-est"),
                &deg(sample.euler_est_rad[i]),
            );
            dom::set_text(
                doc,
                &format!("sim-ro-{name}-ref"),
                &deg(sample.euler_ref_rad[i]),
            );
            dom::set_text(
                doc,
                &format!("sim-ro-{name}-cmp"),
                &cmp.map(|c| deg(c[i])).unwrap_or_else(|| "–".to_owned()),
            );
        }
        let mut extra = format!(
            "Model: {}. Altitude {} (reference {}). Thrust per rotor: {}.",
            simview::model_label(session.model().name()),
            simview::fmt_unit(sample.state.position.z, 3, "m"),
            simview::fmt_unit(sample.z_ref_m, 3, "m"),
            sample
                .thrust_n
                .iter()
                .map(|t| simview::fmt_unit(*t, 2, "N"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        if let (Some(kind), Some(r), Some(rm)) = (
            session.compared_model(),
            sample.residual_rad,
            sample.residual_m,
        ) {
            extra.push_str(&format!(
                " Compared with {}: residual {} in attitude, {} in position.",
                simview::model_label(kind.name()),
                simview::fmt_unit(r.to_degrees(), 6, "°"),
                simview::fmt_unit(rm, 6, "m")
            ));
        }
        dom::set_text(doc, "sim-readout-extra", &extra);
        let mut stop = None;
        if let Some(why) = session.stop() {
            stop = Some(format!(
                "The run stopped at t = {}: {why}\nThe plots keep the data up to that moment. Change the set-up, or press Reset (R).",
                simview::fmt_unit(session.time_s(), 3, "s")
            ));
        }
        if let Some(why) = session.compare_stop() {
            let line = format!(
                "The compared model ({}) stopped: {why}. The primary run goes on.",
                simview::model_label(session.compared_model().map(|k| k.name()).unwrap_or(""))
            );
            stop = Some(match stop {
                Some(s) => format!("{s}\n{line}"),
                None => line,
            });
        }
        banner(doc, stop.as_deref());
        if force || session.measured().is_some() {
            panels::show_measured(doc, session);
        }
    }

    fn set_paused(&mut self, paused: bool) {
        self.clock.set_paused(paused);
        if let Some(b) = self.doc.get_element_by_id("sim-pause") {
            b.set_text_content(Some(if paused { "Resume" } else { "Pause" }));
            let _ = b.set_attribute("aria-pressed", if paused { "true" } else { "false" });
        }
        self.update_text(false);
    }

    fn reset(&mut self) {
        self.restart();
    }

    fn nudge(&mut self, droll_rad: f64, dpitch_rad: f64) {
        if let Some(s) = &mut self.session
            && let Err(e) = s.nudge_reference(droll_rad, dpitch_rad)
        {
            notice(&self.doc, &e.to_string());
        }
    }

    fn push(&mut self) {
        let (torque_nm, duration_s) = self.setup.push();
        let result = match &mut self.session {
            Some(s) => s
                .push([torque_nm, 0.0, 0.0], duration_s)
                .map_err(|e| e.to_string()),
            None => Err("push: no run to push".to_owned()),
        };
        dom::set_text(
            &self.doc,
            "sim-push-error",
            result.as_ref().err().map(String::as_str).unwrap_or(""),
        );
    }

    fn auto_tune(&mut self) {
        let mut next = self.setup.clone();
        let mut result = Ok(());
        for axis in ["roll", "pitch", "yaw", "altitude"] {
            if let Err(e) = next.set(&format!("{axis}_kp"), "") {
                result = Err(e.to_string());
                break;
            }
        }
        let result = result.and_then(|()| self.replace_setup(next));
        dom::set_text(
            &self.doc,
            "sim-tune-error",
            result.as_ref().err().map(String::as_str).unwrap_or(""),
        );
    }
}

impl PlotHost for Page {
    fn plots_mut(&mut self) -> &mut [plots::Plot] {
        &mut self.plots
    }
    fn plots(&self) -> &[plots::Plot] {
        &self.plots
    }
    fn window_mut(&mut self) -> &mut TimeWindow {
        &mut self.window
    }
    fn mark_dirty(&mut self) {
        self.dirty = true;
    }
    fn span_changed(&self) {
        show_span(self);
    }
    fn document(&self) -> &Document {
        &self.doc
    }
    fn notice(&self, text: &str) {
        notice(&self.doc, text);
    }
}

/// Show (`Some`) or hide the notice line (link messages, load errors, …).
fn notice(doc: &Document, text: &str) {
    if let Some(el) = dom::by_id::<HtmlElement>(doc, "sim-notice") {
        el.set_text_content(Some(text));
        el.set_hidden(text.is_empty());
    }
}

/// Show (`Some`) or hide the divergence banner; only touches the DOM on change.
fn banner(doc: &Document, text: Option<&str>) {
    let Some(el) = dom::by_id::<HtmlElement>(doc, "sim-banner") else {
        return;
    };
    let text = text.unwrap_or("");
    if el.text_content().as_deref() != Some(text) {
        el.set_text_content(Some(text));
    }
    if el.hidden() != text.is_empty() {
        el.set_hidden(text.is_empty());
    }
}

/// The page's one frame loop: per animation frame while the simulator is
/// shown, [`Page::frame`] (step, record, plots, text), then the 3D view
/// draws the frame's scene.
fn run_loop(page: Rc<RefCell<Page>>) {
    frame_loop::run(Route::Sim, move |tick| {
        let Ok(mut p) = page.try_borrow_mut() else {
            return;
        };
        if p.start_due(tick) {
            p.restart();
        }
        match tick {
            Tick::Frame(time_ms) => {
                let perf = dom::window().and_then(|w| w.performance());
                let t0 = perf.as_ref().map(|p| p.now()).unwrap_or(0.0);
                p.frame(time_ms);
                if let Some(perf) = perf {
                    let work = perf.now() - t0;
                    let n = p.frames as usize;
                    if p.work_ms.len() < WORK_SAMPLES {
                        p.work_ms.push(work);
                    } else {
                        p.work_ms[n % WORK_SAMPLES] = work;
                    }
                }
                if let Some(view) = &p.view {
                    view.frame(&p.scene, time_ms);
                }
            }
            Tick::Away => {
                p.last_frame_ms = None;
                if let Some(view) = &p.view {
                    view.away();
                }
            }
        }
    });
}

/// A hidden tab gets no animation frames; the first frame after it comes
/// back spans the whole absence, which is not the page falling behind.
fn install_visibility(page: &Rc<RefCell<Page>>) {
    let doc = page.borrow().doc.clone();
    let page = page.clone();
    dom::listen(&doc, "visibilitychange", move |_: web_sys::Event| {
        if let Ok(mut p) = page.try_borrow_mut() {
            p.was_hidden = true;
        }
    });
}

/// Call `f` on the page when the element `id` is clicked.
fn on_click(page: &Rc<RefCell<Page>>, id: &str, f: impl Fn(&mut Page) + 'static) {
    let Some(el) = page.borrow().doc.get_element_by_id(id) else {
        return;
    };
    let page = page.clone();
    dom::listen(&el, "click", move |_: web_sys::Event| {
        if let Ok(mut p) = page.try_borrow_mut() {
            f(&mut p);
        }
    });
}

fn install_toolbar(page: &Rc<RefCell<Page>>) {
    on_click(page, "sim-pause", |p| {
        let paused = !p.clock.paused();
        p.set_paused(paused);
    });
    on_click(page, "sim-step", |p| {
        p.set_paused(true);
        p.clock.single_step();
    });
    on_click(page, "sim-reset", Page::reset);
    on_click(page, "sim-push", Page::push);
    on_click(page, "sim-tune", Page::auto_tune);
    on_click(page, "sim-zoom-in", |p| {
        p.window.zoom(0.5);
        p.dirty = true;
        show_span(p);
    });
    on_click(page, "sim-zoom-out", |p| {
        p.window.zoom(2.0);
        p.dirty = true;
        show_span(p);
    });
    on_click(page, "sim-csv", |p| {
        let Some(s) = &p.session else {
            notice(&p.doc, "There is no run to export.");
            return;
        };
        let name = format!("{}.csv", simview::file_stem(p.setup.scenario()));
        if let Err(e) = dom::download_text(&p.doc, &name, "text/csv", s.csv()) {
            notice(&p.doc, &format!("The CSV could not be saved: {e}"));
        }
    });
    on_click(page, "sim-save", |p| match p.setup.scenario_toml() {
        Ok(text) => {
            let name = format!("{}.toml", simview::file_stem(p.setup.scenario()));
            if let Err(e) = dom::download_text(&p.doc, &name, "application/toml", &text) {
                notice(&p.doc, &format!("The scenario could not be saved: {e}"));
            }
        }
        Err(e) => notice(&p.doc, &format!("The set-up is not a valid scenario: {e}")),
    });
    on_click(page, "sim-copy-link", |p| copy_link(&p.doc, &p.setup));
    on_click(page, "sim-keys", |p| show_keys(&p.doc));
    if let Some(select) = dom::by_id::<HtmlSelectElement>(&page.borrow().doc, "sim-speed") {
        let page = page.clone();
        let s2 = select.clone();
        dom::listen(&select, "change", move |_: web_sys::Event| {
            let speed: f64 = s2.value().parse().unwrap_or(1.0);
            if let Ok(mut p) = page.try_borrow_mut() {
                p.clock.set_speed(speed);
            }
        });
    }
    if let Some(input) = dom::by_id::<HtmlInputElement>(&page.borrow().doc, "sim-load") {
        let page = page.clone();
        let i2 = input.clone();
        dom::listen(&input, "change", move |_: web_sys::Event| {
            let Some(file) = i2.files().and_then(|f| f.get(0)) else {
                return;
            };
            let name = file.name();
            let page = page.clone();
            let i3 = i2.clone();
            wasm_bindgen_futures::spawn_local(async move {
                let text = wasm_bindgen_futures::JsFuture::from(file.text()).await;
                i3.set_value(""); // loading the same file again fires `change` again
                let Ok(mut p) = page.try_borrow_mut() else {
                    return;
                };
                let text = match text.ok().and_then(|t| t.as_string()) {
                    Some(t) => t,
                    None => {
                        notice(&p.doc, "The file could not be read as text.");
                        return;
                    }
                };
                let mut next = p.setup.clone();
                let result = next
                    .load_scenario_file(&name, &text)
                    .map_err(|e| e.to_string())
                    .and_then(|()| p.replace_setup(next));
                match result {
                    Ok(()) => notice(&p.doc, &format!("Loaded the scenario file “{name}”.")),
                    Err(e) => notice(
                        &p.doc,
                        &format!("The scenario file was not loaded (the set-up is unchanged): {e}"),
                    ),
                }
            });
        });
    }
}

fn show_span(p: &Page) {
    dom::set_text(
        &p.doc,
        "sim-span",
        &format!("window {}", simview::fmt_unit(p.window.span_s(), 1, "s")),
    );
}

fn show_keys(doc: &Document) {
    if let Some(dialog) = dom::by_id::<HtmlDialogElement>(doc, "sim-keys-dialog")
        && !dialog.open()
    {
        let _ = dialog.show_modal();
    }
}

/// Whether a key event belongs to a control rather than to the page: any key
/// while typing or choosing (or in the key list), and Space or Enter on a
/// button or link (which they activate).
fn in_control(e: &KeyboardEvent) -> bool {
    let Some(target) = e.target().and_then(|t| t.dyn_into::<Element>().ok()) else {
        return false;
    };
    if target.closest("dialog").ok().flatten().is_some() {
        return true;
    }
    match target.tag_name().to_ascii_lowercase().as_str() {
        "input" | "select" | "textarea" => true,
        "button" | "a" | "summary" => matches!(e.key().as_str(), " " | "Enter"),
        _ => false,
    }
}

fn install_keys(page: &Rc<RefCell<Page>>) {
    let doc = page.borrow().doc.clone();
    let page = page.clone();
    dom::listen(&doc, "keydown", move |e: KeyboardEvent| {
        if e.ctrl_key() || e.meta_key() || e.alt_key() || e.default_prevented() {
            return;
        }
        if router::current() != Route::Sim || in_control(&e) {
            return;
        }
        let Some(action) = simview::key_action(&e.key()) else {
            return;
        };
        let Ok(mut p) = page.try_borrow_mut() else {
            return;
        };
        e.prevent_default();
        match action {
            KeyAction::TogglePause => {
                let paused = !p.clock.paused();
                p.set_paused(paused);
            }
            KeyAction::Reset => p.reset(),
            KeyAction::Nudge {
                droll_rad,
                dpitch_rad,
            } => p.nudge(droll_rad, dpitch_rad),
            KeyAction::ShowKeys => show_keys(&p.doc),
        }
    });
}

/// Follow hash changes: a pasted link loads its set-up; the plain `#/sim`
/// (the header link) gets the current set-up's query back.
fn install_hash(page: &Rc<RefCell<Page>>) {
    let Some(window) = dom::window() else {
        return;
    };
    let page = page.clone();
    dom::listen(&window, "hashchange", move |_: web_sys::HashChangeEvent| {
        if router::current() != Route::Sim {
            return;
        }
        let hash = dom::window()
            .and_then(|w| w.location().hash().ok())
            .unwrap_or_default();
        let Ok(mut p) = page.try_borrow_mut() else {
            return;
        };
        match simview::hash_query(&hash) {
            Some(query) if query != p.setup.to_query() => {
                let (setup, messages) = Setup::from_query(query);
                if let Err(e) = p.replace_setup(setup) {
                    notice(&p.doc, &format!("This link's set-up cannot run: {e}"));
                    p.write_hash();
                } else {
                    notice(&p.doc, "");
                    p.show_link_messages(&messages);
                }
            }
            Some(_) => {}
            // The header link (`#/sim`): keep a changed set-up in the address.
            None if p.setup != Setup::default() => p.write_hash(),
            None => {}
        }
    });
}

/// Copy the page's address (with the set-up in the hash) to the clipboard;
/// where that fails, show it in a text field to copy by hand.
fn copy_link(doc: &Document, setup: &Setup) {
    let Some(window) = dom::window() else {
        return;
    };
    let location = window.location();
    let url = format!(
        "{}{}{}",
        location.origin().unwrap_or_default(),
        location.pathname().unwrap_or_default(),
        simview::sim_hash(&setup.to_query())
    );
    if let Some(input) = dom::by_id::<HtmlInputElement>(doc, "sim-link-text") {
        input.set_value(&url);
    }
    let show_fallback = |doc: &Document| {
        if let Some(p) = dom::by_id::<HtmlElement>(doc, "sim-link-fallback") {
            p.set_hidden(false);
        }
        if let Some(input) = dom::by_id::<HtmlInputElement>(doc, "sim-link-text") {
            let _ = input.focus();
            input.select();
        }
    };
    let clipboard = window.navigator().clipboard();
    // `navigator.clipboard` is undefined outside secure contexts.
    if JsValue::from(clipboard.clone()).is_undefined() {
        show_fallback(doc);
        notice(doc, "The clipboard is not available: copy the link below.");
        return;
    }
    let promise = clipboard.write_text(&url);
    let doc = doc.clone();
    wasm_bindgen_futures::spawn_local(async move {
        match wasm_bindgen_futures::JsFuture::from(promise).await {
            Ok(_) => notice(&doc, "Link copied: it opens this exact set-up."),
            Err(_) => {
                show_fallback(&doc);
                notice(
                    &doc,
                    "The browser refused the clipboard: copy the link below.",
                );
            }
        }
    });
}

/// The page, for a test hook.
fn page() -> Result<Rc<RefCell<Page>>, JsValue> {
    PAGE.with(|p| p.borrow().clone())
        .ok_or_else(|| JsValue::from_str("the simulator page is not running"))
}

/// Test and benchmark hook: pause and run the session synchronously until
/// its time reaches `t_s` [s] (or it ends or stops); returns the time [s].
#[wasm_bindgen]
pub fn sim_run_until(t_s: f64) -> Result<f64, JsValue> {
    let page = page()?;
    let mut p = page
        .try_borrow_mut()
        .map_err(|_| JsValue::from_str("the simulator is busy"))?;
    p.set_paused(true);
    while let Some(s) = &p.session {
        if s.time_s() >= t_s - 1e-12 || s.done() || s.stop().is_some() {
            break;
        }
        let left = ((t_s - s.time_s()) / s.dt_s()).ceil().clamp(1.0, 10_000.0);
        if p.step(left as u32, f64::INFINITY) == 0 {
            break;
        }
    }
    p.show_scene();
    p.update_text(true);
    Ok(p.session.as_ref().map(Session::time_s).unwrap_or(0.0))
}

/// Test hook: restart the run at t = 0, paused (`paused`) or running.
#[wasm_bindgen]
pub fn sim_reset(paused: bool) -> Result<(), JsValue> {
    let page = page()?;
    let mut p = page
        .try_borrow_mut()
        .map_err(|_| JsValue::from_str("the simulator is busy"))?;
    p.reset();
    p.set_paused(paused);
    Ok(())
}

/// Test hook: the simulator's state, `{t_s, paused, done, stopped,
/// compare_stopped, query, frames, speed, work_p95_ms, work_*_mean_ms}`
/// (`work_p95_ms`: the p95 wall time of the page's own work per frame over
/// the last 600 frames, physics, plots and text, without the 3D view [ms];
/// `work_physics_mean_ms`, `…_scene_…`, `…_plots_…`, `…_text_…`: the mean
/// per frame of each part since the page started [ms]; `plot_draws_full`,
/// `plot_draws_scrolled`: the plots' drawings so far, summed over them).
#[wasm_bindgen]
pub fn sim_status() -> Result<js_sys::Object, JsValue> {
    let page = page()?;
    let p = page
        .try_borrow()
        .map_err(|_| JsValue::from_str("the simulator is busy"))?;
    let out = js_sys::Object::new();
    let set = |k: &str, v: JsValue| js_sys::Reflect::set(&out, &JsValue::from_str(k), &v);
    let s = p.session.as_ref();
    set(
        "t_s",
        s.map(|s| JsValue::from_f64(s.time_s()))
            .unwrap_or(JsValue::NULL),
    )?;
    set("paused", JsValue::from_bool(p.clock.paused()))?;
    set("done", JsValue::from_bool(s.is_some_and(Session::done)))?;
    set(
        "stopped",
        s.and_then(|s| s.stop().map(JsValue::from_str))
            .unwrap_or(JsValue::NULL),
    )?;
    set(
        "compare_stopped",
        s.and_then(|s| s.compare_stop().map(JsValue::from_str))
            .unwrap_or(JsValue::NULL),
    )?;
    set("query", JsValue::from_str(&p.setup.to_query()))?;
    set("frames", JsValue::from_f64(p.frames as f64))?;
    set("speed", JsValue::from_f64(p.clock.speed()))?;
    let mut work = p.work_ms.clone();
    work.sort_by(f64::total_cmp);
    let p95 = work
        .get((work.len() * 95 / 100).min(work.len().saturating_sub(1)))
        .copied()
        .unwrap_or(0.0);
    set("work_p95_ms", JsValue::from_f64(p95))?;
    let frames = (p.frames.max(1)) as f64;
    for (name, sum) in ["physics", "scene", "plots", "text"]
        .iter()
        .zip(p.work_split_ms)
    {
        set(
            &format!("work_{name}_mean_ms"),
            JsValue::from_f64(sum / frames),
        )?;
    }
    let (full, scrolled) = p
        .plots
        .iter()
        .map(plots::Plot::redraws)
        .fold((0, 0), |a, r| (a.0 + u64::from(r.0), a.1 + u64::from(r.1)));
    set("plot_draws_full", JsValue::from_f64(full as f64))?;
    set("plot_draws_scrolled", JsValue::from_f64(scrolled as f64))?;
    Ok(out)
}

/// Test hook: the set-up's value of field `key`, as the panel shows it.
#[wasm_bindgen]
pub fn sim_get(key: &str) -> Result<String, JsValue> {
    let page = page()?;
    let p = page
        .try_borrow()
        .map_err(|_| JsValue::from_str("the simulator is busy"))?;
    Ok(p.setup.get(key))
}
