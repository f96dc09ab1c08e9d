//! The paper's models through `quadlab-core`'s public API, as the web app and
//! the firmware use them (issue 3).

use quadlab_core::nalgebra::Vector3;
use quadlab_core::sim::integrate::Integrator;
use quadlab_core::sim::{ModelKind, hover_state};
use quadlab_core::{LayoutPreset, MotorLayout, Simulator, Spin, VehicleParams, VehiclePreset};
use quadlab_web::render::{RotorLayout, Spin as DrawnSpin};

/// Every layout preset is what the 3D view draws: the renderer's copy of the
/// core layout (`RotorLayout::from`, which `SceneInput::layout` takes) puts
/// each rotor hub where the core puts the motor, one arm length from the
/// centre, with the motor's spin.
#[test]
fn layout_presets_are_what_the_renderer_draws() {
    let arm_length_m = 0.225;
    for preset in LayoutPreset::ALL {
        let layout = MotorLayout::preset(preset, arm_length_m);
        let drawn = RotorLayout::from(&layout);
        for (motor_idx, (m, rotor)) in layout.motors.iter().zip(drawn.rotors).enumerate() {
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
            // The renderer draws in f32: the hub within f32 rounding (~1e-8 m
            // at 0.225 m), the same spin.
            for axis in 0..2 {
                let gap = (f64::from(rotor.position_in_body_m[axis]) - m.position_m[axis]).abs();
                assert!(gap < 1e-7, "{} motor {motor_idx}: {gap}", preset.name());
            }
            let drawn_spin = match rotor.spin {
                DrawnSpin::Ccw => Spin::Ccw,
                DrawnSpin::Cw => Spin::Cw,
            };
            assert_eq!(drawn_spin, m.spin, "{} motor {motor_idx}", preset.name());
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
