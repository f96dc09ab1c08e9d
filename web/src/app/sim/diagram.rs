//! The motor layout diagram: the run's motors seen from above, nose up, with
//! their numbers and spin arrows. SVG built with DOM calls (never markup
//! from data).

use crate::app::dom::svg;
use quadlab_core::{MotorLayout, Spin};
use web_sys::{Document, Element};

/// The drawing's half-width [SVG units].
const HALF: f64 = 100.0;
/// Radius of a rotor disc [SVG units].
const ROTOR_R: f64 = 20.0;

/// Screen position (SVG, y down) of a body point: x forward is up, y left is left.
fn to_svg(position_m: [f64; 2], scale: f64) -> (f64, f64) {
    (-position_m[1] * scale, -position_m[0] * scale)
}

/// Draw `layout` into `#sim-motor-diagram`.
pub fn draw(doc: &Document, layout: &MotorLayout) {
    let Some(container) = doc.get_element_by_id("sim-motor-diagram") else {
        return;
    };
    container.set_text_content(None);
    let reach = layout
        .motors
        .iter()
        .map(|m| m.position_m[0].hypot(m.position_m[1]))
        .fold(0.0, f64::max);
    let scale = if reach > 0.0 {
        (HALF - ROTOR_R - 8.0) / reach
    } else {
        1.0
    };
    let description = layout
        .motors
        .iter()
        .enumerate()
        .map(|(i, m)| {
            format!(
                "motor {} at x = {:.3} m, y = {:.3} m, {}",
                i + 1,
                m.position_m[0],
                m.position_m[1],
                match m.spin {
                    Spin::Cw => "clockwise",
                    Spin::Ccw => "counter-clockwise",
                }
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let Some(root) = svg(
        doc,
        "svg",
        &[
            (
                "viewBox",
                format!("{} {} {} {}", -HALF, -HALF, 2.0 * HALF, 2.0 * HALF),
            ),
            ("role", "img".to_owned()),
            (
                "aria-label",
                format!("Motor layout seen from above, nose up: {description}"),
            ),
        ],
    ) else {
        return;
    };
    // Nose marker.
    if let Some(nose) = svg(
        doc,
        "path",
        &[
            ("d", format!("M 0 {} l -7 12 l 14 0 z", -HALF + 2.0)),
            ("fill", "#f0a030".to_owned()),
        ],
    ) {
        let _ = root.append_child(&nose);
    }
    if let Some(label) = svg(
        doc,
        "text",
        &[
            ("x", "12".to_owned()),
            ("y", format!("{}", -HALF + 13.0)),
            ("fill", "#9aa5b1".to_owned()),
            ("font-size", "10".to_owned()),
        ],
    ) {
        label.set_text_content(Some("front (+x)"));
        let _ = root.append_child(&label);
    }
    for (i, motor) in layout.motors.iter().enumerate() {
        let (cx, cy) = to_svg(motor.position_m, scale);
        if let Some(arm) = svg(
            doc,
            "line",
            &[
                ("x1", "0".to_owned()),
                ("y1", "0".to_owned()),
                ("x2", format!("{cx:.2}")),
                ("y2", format!("{cy:.2}")),
                ("stroke", "#9aa5b1".to_owned()),
                ("stroke-width", "5".to_owned()),
            ],
        ) {
            let _ = root.append_child(&arm);
        }
        let (fill, text_fill) = match motor.spin {
            Spin::Cw => ("#2a4a7a", "#e6e9ee"),
            Spin::Ccw => ("#e9e1c8", "#10151b"),
        };
        if let Some(disc) = svg(
            doc,
            "circle",
            &[
                ("cx", format!("{cx:.2}")),
                ("cy", format!("{cy:.2}")),
                ("r", format!("{ROTOR_R}")),
                ("fill", fill.to_owned()),
                ("stroke", "#10151b".to_owned()),
            ],
        ) {
            let _ = root.append_child(&disc);
        }
        if let Some(number) = svg(
            doc,
            "text",
            &[
                ("x", format!("{cx:.2}")),
                ("y", format!("{:.2}", cy + 5.0)),
                ("text-anchor", "middle".to_owned()),
                ("font-size", "15".to_owned()),
                ("font-weight", "700".to_owned()),
                ("fill", text_fill.to_owned()),
            ],
        ) {
            number.set_text_content(Some(&format!("{}", i + 1)));
            let _ = root.append_child(&number);
        }
        if let Some(arrow) = spin_arrow(doc, cx, cy, motor.spin) {
            let _ = root.append_child(&arrow);
        }
    }
    if let Some(body) = svg(
        doc,
        "circle",
        &[
            ("cx", "0".to_owned()),
            ("cy", "0".to_owned()),
            ("r", "10".to_owned()),
            ("fill", "#f0a030".to_owned()),
        ],
    ) {
        let _ = root.append_child(&body);
    }
    let _ = container.append_child(&root);
}

/// A 270° arc around a rotor with an arrowhead in the spin direction.
fn spin_arrow(doc: &Document, cx: f64, cy: f64, spin: Spin) -> Option<Element> {
    let r = ROTOR_R + 6.0;
    // Screen angles, counter-clockwise positive as seen (SVG y is down, so
    // a point is (cx + r cos a, cy − r sin a)).
    let dir = match spin {
        Spin::Ccw => 1.0,
        Spin::Cw => -1.0,
    };
    let a0 = std::f64::consts::FRAC_PI_4;
    let sweep = 1.5 * std::f64::consts::PI * dir;
    let n = 24;
    let mut d = String::new();
    for k in 0..=n {
        let a = a0 + sweep * f64::from(k) / f64::from(n);
        let (x, y) = (cx + r * a.cos(), cy - r * a.sin());
        d.push_str(&format!(
            "{} {x:.2} {y:.2} ",
            if k == 0 { "M" } else { "L" }
        ));
    }
    let end = a0 + sweep;
    let (ex, ey) = (cx + r * end.cos(), cy - r * end.sin());
    // Tangent in the direction of travel (screen coordinates, y down).
    let (tx, ty) = (-end.sin() * dir, -end.cos() * dir);
    let (nx, ny) = (-ty, tx);
    let head = format!(
        "M {:.2} {:.2} L {:.2} {:.2} L {:.2} {:.2} Z",
        ex + tx * 7.0,
        ey + ty * 7.0,
        ex + nx * 4.5,
        ey + ny * 4.5,
        ex - nx * 4.5,
        ey - ny * 4.5
    );
    let g = svg(doc, "g", &[])?;
    let path = svg(
        doc,
        "path",
        &[
            ("d", d),
            ("fill", "none".to_owned()),
            ("stroke", "#56b4e9".to_owned()),
            ("stroke-width", "2".to_owned()),
        ],
    )?;
    let tip = svg(doc, "path", &[("d", head), ("fill", "#56b4e9".to_owned())])?;
    let _ = g.append_child(&path);
    let _ = g.append_child(&tip);
    Some(g)
}
