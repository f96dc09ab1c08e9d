//! The Bode plot drawer: magnitude \[dB\] over phase \[deg\] against ω
//! [rad/s] on a log axis, in SVG, with the gain crossover ωc, the phase
//! crossover ω180 and the phase and gain margins marked and labelled.
//!
//! Labels never collide: ωc is named in a row above the magnitude panel,
//! ω180 in a row between the panels, the margins beside their own marker
//! inside their own panel, and every label is anchored so that it stays
//! inside the drawing.

use super::{COLOURS, INK};
use crate::app::dom::{el, svg};
use crate::app::lessons::append;
use crate::widget_format::format_number;
use quadlab_lab::lessons::view::Bode;
use web_sys::{Document, Element};

const W: f64 = 640.0;
const LEFT: f64 = 70.0;
const RIGHT: f64 = W - 20.0;
/// Row of the ωc label, then the magnitude panel.
const MAG_TOP: f64 = 30.0;
const MAG_BOTTOM: f64 = 190.0;
/// Row of the ω180 label, then the phase panel.
const PHASE_TOP: f64 = 222.0;
const PHASE_BOTTOM: f64 = 382.0;
const H: f64 = 422.0;
const GRID: &str = "#2a323c";
const MARK: &str = "#4aa3ff";

struct Axis {
    lo: f64,
    hi: f64,
    top: f64,
    bottom: f64,
}

impl Axis {
    fn y(&self, v: f64) -> f64 {
        let v = v.clamp(self.lo, self.hi);
        self.bottom - (v - self.lo) / (self.hi - self.lo) * (self.bottom - self.top)
    }
}

/// A range covering `values` (and `must`), on multiples of `step`, at most
/// `limit` away from 0.
fn range(values: &[f64], must: f64, step: f64, limit: f64) -> (f64, f64) {
    let (lo, hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((must, must), |(a, b), v| (a.min(*v), b.max(*v)));
    let lo = (lo.max(-limit) / step).floor() * step;
    let hi = (hi.min(limit) / step).ceil() * step;
    if hi - lo < step {
        (lo, lo + step)
    } else {
        (lo, hi)
    }
}

fn line(
    document: &Document,
    root: &Element,
    from: (f64, f64),
    to: (f64, f64),
    stroke: &str,
    dash: &str,
) {
    let mut attrs = vec![
        ("x1", format!("{:.1}", from.0)),
        ("y1", format!("{:.1}", from.1)),
        ("x2", format!("{:.1}", to.0)),
        ("y2", format!("{:.1}", to.1)),
        ("stroke", stroke.to_owned()),
        ("stroke-width", "1.5".to_owned()),
    ];
    if !dash.is_empty() {
        attrs.push(("stroke-dasharray", dash.to_owned()));
    }
    append(root, &svg(document, "line", &attrs));
}

/// A text at `(x, y)`, anchored so that it stays inside [4, W − 4] for an
/// estimated 7 px per character; `class` names it for tests.
fn label(document: &Document, root: &Element, x: f64, y: f64, text: &str, class: &str) {
    let width = 7.0 * text.chars().count() as f64;
    let (x, anchor) = if x + width / 2.0 > W - 4.0 {
        (W - 4.0, "end")
    } else if x - width / 2.0 < 4.0 {
        (4.0, "start")
    } else {
        (x, "middle")
    };
    if let Some(t) = svg(
        document,
        "text",
        &[
            ("x", format!("{x:.1}")),
            ("y", format!("{y:.1}")),
            ("fill", INK.to_owned()),
            ("font-size", "12".to_owned()),
            ("text-anchor", anchor.to_owned()),
            ("class", class.to_owned()),
        ],
    ) {
        t.set_text_content(Some(text));
        append(root, &Some(t));
    }
}

/// A text beside a marker at `x`: to its right, or to its left near the right edge.
fn beside(document: &Document, root: &Element, x: f64, y: f64, text: &str, class: &str) {
    let width = 7.0 * text.chars().count() as f64;
    let (x, anchor) = if x + 6.0 + width > W - 4.0 {
        (x - 6.0, "end")
    } else {
        (x + 6.0, "start")
    };
    if let Some(t) = svg(
        document,
        "text",
        &[
            ("x", format!("{x:.1}")),
            ("y", format!("{y:.1}")),
            ("fill", INK.to_owned()),
            ("font-size", "12".to_owned()),
            ("text-anchor", anchor.to_owned()),
            ("class", class.to_owned()),
        ],
    ) {
        t.set_text_content(Some(text));
        append(root, &Some(t));
    }
}

fn path(document: &Document, root: &Element, points: &[(f64, f64)], colour: &str) {
    let d: Vec<String> = points
        .iter()
        .enumerate()
        .map(|(k, (x, y))| format!("{}{x:.1},{y:.1}", if k == 0 { "M" } else { "L" }))
        .collect();
    append(
        root,
        &svg(
            document,
            "path",
            &[
                ("d", d.join(" ")),
                ("fill", "none".to_owned()),
                ("stroke", colour.to_owned()),
                ("stroke-width", "2".to_owned()),
            ],
        ),
    );
}

/// Value of `ys` at `x` on the log-ω grid `ws` (linear in log ω).
fn at(ws: &[f64], ys: &[f64], x: f64) -> f64 {
    for k in 1..ws.len().min(ys.len()) {
        if ws[k] >= x {
            let f = (x / ws[k - 1]).ln() / (ws[k] / ws[k - 1]).ln();
            return ys[k - 1] + f * (ys[k] - ys[k - 1]);
        }
    }
    ys.last().copied().unwrap_or(f64::NAN)
}

fn describe(b: &Bode) -> String {
    let mut parts = vec![format!(
        "{}: magnitude in dB and phase in degrees against ω from {} to {} rad/s (log axis)",
        b.label,
        format_number(b.w_rad_s.first().copied().unwrap_or(f64::NAN)),
        format_number(b.w_rad_s.last().copied().unwrap_or(f64::NAN)),
    )];
    match (b.crossover_rad_s, b.phase_margin_deg) {
        (Some(wc), Some(pm)) => parts.push(format!(
            "gain crossover ωc = {} rad/s, phase margin {}°",
            format_number(wc),
            format_number(pm)
        )),
        _ => parts.push("no gain crossover in the band".to_owned()),
    }
    match (b.phase_crossover_rad_s, b.gain_margin_db) {
        (Some(w), Some(gm)) => parts.push(format!(
            "phase crossover ω180 = {} rad/s, gain margin {} dB",
            format_number(w),
            format_number(gm)
        )),
        _ => parts.push("no phase crossover above ωc in the band".to_owned()),
    }
    parts.join("; ")
}

pub(super) fn draw_bode(document: &Document, out: &Element, b: &Bode) {
    let (Some(&w_lo), Some(&w_hi)) = (b.w_rad_s.first(), b.w_rad_s.last()) else {
        return;
    };
    if !(w_lo > 0.0 && w_hi > w_lo) {
        return;
    }
    let description = describe(b);
    let Some(figure) = el(document, "figure", "view-figure view-bode", "") else {
        return;
    };
    let Some(root) = svg(
        document,
        "svg",
        &[
            ("viewBox", format!("0 0 {W} {H}")),
            ("width", format!("{W}")),
            ("height", format!("{H}")),
            ("role", "img".to_owned()),
            ("aria-label", description.clone()),
        ],
    ) else {
        return;
    };
    append(
        &root,
        &svg(
            document,
            "rect",
            &[
                ("width", format!("{W}")),
                ("height", format!("{H}")),
                ("fill", "#1b2028".to_owned()),
            ],
        ),
    );
    let x_of = |w: f64| LEFT + (w / w_lo).ln() / (w_hi / w_lo).ln() * (RIGHT - LEFT);
    let (m_lo, m_hi) = range(&b.magnitude_db, 0.0, 20.0, 100.0);
    let (p_lo, p_hi) = range(&b.phase_deg, -180.0, 90.0, 720.0);
    let mag = Axis {
        lo: m_lo,
        hi: m_hi,
        top: MAG_TOP,
        bottom: MAG_BOTTOM,
    };
    let phase = Axis {
        lo: p_lo,
        hi: p_hi,
        top: PHASE_TOP,
        bottom: PHASE_BOTTOM,
    };
    // Grid, ticks and axis names.
    for (axis, step, unit) in [(&mag, 20.0, "dB"), (&phase, 90.0, "°")] {
        let mut v = axis.lo;
        while v <= axis.hi + 1e-9 {
            let y = axis.y(v);
            line(document, &root, (LEFT, y), (RIGHT, y), GRID, "");
            label(
                document,
                &root,
                LEFT - 30.0,
                y + 4.0,
                &format!("{v:.0}{unit}"),
                "bode-tick",
            );
            v += step;
        }
        line(
            document,
            &root,
            (LEFT, axis.top),
            (LEFT, axis.bottom),
            INK,
            "",
        );
    }
    let mut decade = 10f64.powf(w_lo.log10().ceil());
    while decade <= w_hi * (1.0 + 1e-9) {
        let x = x_of(decade);
        line(document, &root, (x, MAG_TOP), (x, MAG_BOTTOM), GRID, "");
        line(document, &root, (x, PHASE_TOP), (x, PHASE_BOTTOM), GRID, "");
        label(
            document,
            &root,
            x,
            PHASE_BOTTOM + 16.0,
            &format_number(decade),
            "bode-tick",
        );
        decade *= 10.0;
    }
    label(
        document,
        &root,
        (LEFT + RIGHT) / 2.0,
        H - 6.0,
        "ω [rad/s] (log axis)",
        "bode-axis",
    );
    for (axis, name) in [(&mag, "|L| [dB]"), (&phase, "arg L [deg]")] {
        if let Some(t) = svg(
            document,
            "text",
            &[
                ("x", "0".to_owned()),
                ("y", "0".to_owned()),
                ("fill", INK.to_owned()),
                ("font-size", "12".to_owned()),
                ("text-anchor", "middle".to_owned()),
                ("class", "bode-axis".to_owned()),
                (
                    "transform",
                    format!(
                        "translate(14 {:.1}) rotate(-90)",
                        (axis.top + axis.bottom) / 2.0
                    ),
                ),
            ],
        ) {
            t.set_text_content(Some(name));
            append(&root, &Some(t));
        }
    }
    // The references: 0 dB and −180°.
    line(
        document,
        &root,
        (LEFT, mag.y(0.0)),
        (RIGHT, mag.y(0.0)),
        INK,
        "5 4",
    );
    line(
        document,
        &root,
        (LEFT, phase.y(-180.0)),
        (RIGHT, phase.y(-180.0)),
        INK,
        "5 4",
    );
    // The curves.
    let mag_points: Vec<(f64, f64)> = b
        .w_rad_s
        .iter()
        .zip(&b.magnitude_db)
        .filter(|(w, v)| w.is_finite() && v.is_finite())
        .map(|(w, v)| (x_of(*w), mag.y(*v)))
        .collect();
    let phase_points: Vec<(f64, f64)> = b
        .w_rad_s
        .iter()
        .zip(&b.phase_deg)
        .filter(|(w, v)| w.is_finite() && v.is_finite())
        .map(|(w, v)| (x_of(*w), phase.y(*v)))
        .collect();
    path(document, &root, &mag_points, COLOURS[0]);
    path(document, &root, &phase_points, COLOURS[0]);
    // Crossover and phase margin.
    let in_band = |w: f64| w >= w_lo && w <= w_hi;
    if let (Some(wc), Some(pm)) = (b.crossover_rad_s, b.phase_margin_deg)
        && in_band(wc)
    {
        let x = x_of(wc);
        line(
            document,
            &root,
            (x, MAG_TOP),
            (x, PHASE_BOTTOM),
            MARK,
            "2 3",
        );
        label(
            document,
            &root,
            x,
            MAG_TOP - 10.0,
            &format!("ωc = {} rad/s", format_number(wc)),
            "bode-wc",
        );
        let y_curve = phase.y(-180.0 + pm);
        let y_ref = phase.y(-180.0);
        line(document, &root, (x, y_ref), (x, y_curve), COLOURS[1], "");
        beside(
            document,
            &root,
            x,
            (y_ref + y_curve) / 2.0 + 4.0,
            &format!("PM = {}°", format_number(pm)),
            "bode-pm",
        );
    }
    if let (Some(w180), Some(gm)) = (b.phase_crossover_rad_s, b.gain_margin_db)
        && in_band(w180)
    {
        let x = x_of(w180);
        line(
            document,
            &root,
            (x, MAG_TOP),
            (x, PHASE_BOTTOM),
            MARK,
            "2 3",
        );
        label(
            document,
            &root,
            x,
            PHASE_TOP - 10.0,
            &format!("ω180 = {} rad/s", format_number(w180)),
            "bode-w180",
        );
        let y_curve = mag.y(at(&b.w_rad_s, &b.magnitude_db, w180));
        let y_ref = mag.y(0.0);
        line(document, &root, (x, y_ref), (x, y_curve), COLOURS[1], "");
        beside(
            document,
            &root,
            x,
            (y_ref + y_curve) / 2.0 + 4.0,
            &format!("GM = {} dB", format_number(gm)),
            "bode-gm",
        );
    }
    append(&figure, &Some(root));
    append(&figure, &el(document, "figcaption", "", &description));
    append(out, &Some(figure));
}
