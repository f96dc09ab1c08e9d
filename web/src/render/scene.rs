//! What the renderer draws: the vehicle state plus the rotor geometry.

use quadlab_core::State;
use quadlab_core::state::N_MOTORS;

/// Spin direction of a rotor, seen from above (looking down the body −z axis).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spin {
    /// Clockwise seen from above: a negative rotation about body +z.
    Cw,
    /// Counter-clockwise seen from above: a positive rotation about body +z.
    Ccw,
}

impl Spin {
    /// +1 for [`Spin::Ccw`] (rotation about +z), −1 for [`Spin::Cw`].
    pub fn sign(self) -> f32 {
        match self {
            Self::Cw => -1.0,
            Self::Ccw => 1.0,
        }
    }
}

/// Where one rotor sits and which way it turns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorGeom {
    /// Rotor hub in the body x-y plane (x forward, y left) \[m\].
    pub position_in_body_m: [f32; 2],
    /// Spin direction seen from above.
    pub spin: Spin,
}

/// The four rotors, in motor order (index 0 is motor 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorLayout {
    /// One entry per motor, in motor order.
    pub rotors: [RotorGeom; N_MOTORS],
}

impl RotorLayout {
    /// Arm length of the default layout, hub to centre \[m\] (default: 0.225).
    pub const DEFAULT_ARM_LENGTH_M: f32 = 0.225;

    /// An X layout with arms at ±45° and ±135° from body +x, each `arm_length_m`
    /// long, numbered like `quadlab_core::LayoutPreset::X`: motor 1
    /// front-right, 2 front-left, 3 rear-left, 4 rear-right; motors 1 and 3
    /// CCW, 2 and 4 CW.
    pub fn x_layout(arm_length_m: f32) -> Self {
        let at = |deg: f32, spin| {
            let a = deg.to_radians();
            RotorGeom {
                position_in_body_m: [arm_length_m * a.cos(), arm_length_m * a.sin()],
                spin,
            }
        };
        Self {
            rotors: [
                at(-45.0, Spin::Ccw),
                at(45.0, Spin::Cw),
                at(135.0, Spin::Ccw),
                at(-135.0, Spin::Cw),
            ],
        }
    }
}

impl From<&quadlab_core::MotorLayout> for RotorLayout {
    /// The renderer's copy of a core motor layout (f64 → f32).
    fn from(layout: &quadlab_core::MotorLayout) -> Self {
        Self {
            rotors: layout.motors.map(|motor| RotorGeom {
                position_in_body_m: motor.position_m.map(|v| v as f32),
                spin: match motor.spin {
                    quadlab_core::Spin::Cw => Spin::Cw,
                    quadlab_core::Spin::Ccw => Spin::Ccw,
                },
            }),
        }
    }
}

impl Default for RotorLayout {
    /// [`RotorLayout::x_layout`] with [`RotorLayout::DEFAULT_ARM_LENGTH_M`].
    fn default() -> Self {
        Self::x_layout(Self::DEFAULT_ARM_LENGTH_M)
    }
}

/// Everything [`super::Renderer::update`] needs about the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneInput {
    /// The vehicle: position, attitude and rotor speeds are drawn.
    pub state: State,
    /// Rotor positions and spin directions.
    pub layout: RotorLayout,
}

impl SceneInput {
    /// `state` drawn with the default X layout.
    pub fn new(state: State) -> Self {
        Self {
            state,
            layout: RotorLayout::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadlab_core::{LayoutPreset, MotorLayout};

    #[test]
    fn default_layout_is_cores_x_preset() {
        let core_x = MotorLayout::preset(
            LayoutPreset::X,
            f64::from(RotorLayout::DEFAULT_ARM_LENGTH_M),
        );
        let from_core = RotorLayout::from(&core_x);
        let default = RotorLayout::default();
        for (a, b) in from_core.rotors.iter().zip(&default.rotors) {
            assert_eq!(a.spin, b.spin);
            for (p, q) in a.position_in_body_m.iter().zip(&b.position_in_body_m) {
                // L·cos 45° in f32 from two routes: a few ulp.
                assert!((p - q).abs() < 1e-6, "{a:?} vs {b:?}");
            }
        }
    }
}
