//! The paper's models through `quadlab-core`'s public API, as the web app and
//! the firmware use them (issue 3).

use quadlab_core::nalgebra::Vector3;
use quadlab_core::sim::integrate::Integrator;
use quadlab_core::sim::{ModelKind, hover_state};
use quadlab_core::{LayoutPreset, MotorLayout, Simulator, Spin, VehicleParams, VehiclePreset};

#[test]
fn core_has_no_platform_dependencies() {
    let manifest = include_str!("../../core/Cargo.toml");
    let deps = manifest.split("[dependencies]").nth(1).unwrap_or("");
    let deps = deps.split("\n[").next().unwrap_or("");
    for forbidden in ["web-sys", "wgpu", "embassy", "wasm-bindgen", "js-sys"] {
        assert!(
            !deps.contains(forbidden),
            "quadlab-core depends on {forbidden}"
        );
    }
}

#[test]
fn layout_presets_are_what_the_renderer_draws() {
    let arm_length_m = 0.225;
    for preset in LayoutPreset::ALL {
        let layout = MotorLayout::preset(preset, arm_length_m);
        for (motor_idx, m) in layout.motors.iter().enumerate() {
            let r = m.position_m[0].hypot(m.position_m[1]);
            // Hub distance = arm length, up to the rounding of L/√2 for `x`.
            assert!(
                (r - arm_length_m).abs() < 1e-15,
                "{} motor {motor_idx}: r = {r}",
                preset.name()
            );
            let expected = if motor_idx % 2 == 0 {
                Spin::Ccw
            } else {
                Spin::Cw
            };
            assert_eq!(m.spin, expected, "{} motor {motor_idx}", preset.name());
        }
        assert_eq!(LayoutPreset::from_name(preset.name()), Some(preset));
    }
    // The default vehicle is the paper-eq9 layout of the default set.
    let p = VehicleParams::default();
    assert_eq!(
        *p.layout(),
        MotorLayout::preset(LayoutPreset::PaperEq9, p.arm_length_m())
    );
    assert!((p.hover_rotor_speed_rad_s() - 620.61).abs() < 0.01);
}

#[test]
fn every_model_hovers_every_preset() {
    for preset in VehiclePreset::ALL {
        let params = VehicleParams::new(preset.spec());
        assert!(params.is_ok(), "{} invalid: {params:?}", preset.name());
        let Ok(params) = params else { continue };
        for kind in ModelKind::ALL {
            let s0 = hover_state(&params, Vector3::new(0.0, 0.0, 1.0));
            let sim = Simulator::new(kind.build(params), Integrator::Rk4, 1e-3, &s0);
            assert!(sim.is_ok(), "{} {}: {sim:?}", preset.name(), kind.name());
            let Ok(mut sim) = sim else { continue };
            for _ in 0..1000 {
                assert!(sim.step().is_ok(), "{} {}", preset.name(), kind.name());
            }
            let s = sim.state();
            // Hover is an exact equilibrium: only rounding (1e-16 relative) accumulates.
            assert!(
                (s.position - s0.position).amax() < 1e-12,
                "{} {}: {s:?}",
                preset.name(),
                kind.name()
            );
            assert!(s.euler.amax() < 1e-12 && s.body_rates.amax() < 1e-12);
        }
    }
}

/// `step()` cannot allocate: quadlab-core never names the `alloc` crate or
/// its types, and builds for thumbv7em-none-eabihf with no allocator at all
/// (CI stage `core-thumbv7em`), where a hidden `alloc` use would not link.
#[test]
fn core_sources_do_not_use_alloc() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../core/src");
    assert!(root.is_dir(), "cannot read {}", root.display());
    // Every .rs file under core/src, subfolders (controller/, sensors/, …) included.
    let mut sources = Vec::new();
    let mut dirs = vec![root.clone()];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            let path = entry.path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let text = std::fs::read_to_string(&path).unwrap_or_default();
                let name = path
                    .strip_prefix(&root)
                    .map(|p| p.to_string_lossy().to_string())
                    .unwrap_or_default();
                sources.push((name, text));
            }
        }
    }
    assert!(
        sources.iter().any(|(n, _)| n.starts_with("controller/")),
        "the walk missed the subfolders"
    );
    assert!(
        sources.len() >= 9,
        "only {} files in core/src",
        sources.len()
    );
    for (name, text) in sources {
        for (line_idx, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for forbidden in [
                "extern crate alloc",
                "alloc::",
                "Vec<",
                "vec!",
                "Box<",
                "String",
                "format!",
                "DMatrix",
                "DVector",
            ] {
                assert!(
                    !code.contains(forbidden),
                    "core/src/{name}:{}: uses {forbidden}",
                    line_idx + 1
                );
            }
        }
    }
}
