//! What the renderer draws: the vehicle state, the rotor geometry and the
//! optional overlays (thrust arrows, the reference-attitude ghost, extra
//! coordinate frames).

use nalgebra::{Matrix3, Vector3};
use quadlab_core::State;
use quadlab_core::model::state::N_MOTORS;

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
///
/// The nalgebra (f64) side of the renderer: [`super::Renderer::update`]
/// turns it into glam (f32). Non-finite values never reach the GPU; see
/// [`super::Rejected`] for what was ignored.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneInput {
    /// The vehicle: position, attitude and rotor speeds are drawn.
    pub state: State,
    /// Rotor positions and spin directions.
    pub layout: RotorLayout,
    /// Thrust of each rotor, motor order \[N\] (default: `None`, no
    /// arrows). Each is drawn as an arrow along body +z from its rotor hub,
    /// [`SceneInput::thrust_arrow_m_per_n`] metres long per newton (at most
    /// [`SceneInput::MAX_THRUST_ARROW_M`]); negative thrust draws as none,
    /// a non-finite one hides that arrow.
    pub thrust_n: Option<[f64; N_MOTORS]>,
    /// Length of a thrust arrow per newton of thrust \[m/N\] (default:
    /// [`SceneInput::DEFAULT_THRUST_ARROW_M_PER_N`], so the default vehicle's
    /// hover thrust is one arm length). Use [`thrust_arrow_scale_m_per_n`]
    /// for another vehicle.
    pub thrust_arrow_m_per_n: f32,
    /// The reference attitude, ZYX Euler angles (roll φ, pitch θ, yaw ψ)
    /// \[rad\] (default: `None`, no ghost). Drawn as a translucent ghost of
    /// the body and arms at the vehicle's position.
    pub reference_euler_rad: Option<[f64; 3]>,
    /// Extra coordinate frames drawn as axis triads (x red, y green, z
    /// blue), e.g. the links of a Denavit–Hartenberg chain (default: none):
    /// `(world_from_frame, origin_in_world_m)`. The matrix's columns are
    /// the frame's x, y and z axes in the world frame; it need not be
    /// orthonormal (a wrong, printed matrix shows as skewed axes). At most
    /// [`super::MAX_FRAMES`] are drawn; non-finite ones are skipped.
    pub frames: Vec<(Matrix3<f64>, Vector3<f64>)>,
    /// Axis length of each extra frame \[m\] (default:
    /// [`SceneInput::DEFAULT_FRAME_AXIS_LENGTH_M`]).
    pub frame_axis_length_m: f32,
}

/// Thrust-arrow scale \[m/N\] that draws `hover_thrust_per_rotor_n` \[N\]
/// (m·g/4 for a quadcopter) as one `arm_length_m` \[m\]. Non-finite or
/// non-positive inputs give [`SceneInput::DEFAULT_THRUST_ARROW_M_PER_N`].
pub fn thrust_arrow_scale_m_per_n(arm_length_m: f64, hover_thrust_per_rotor_n: f64) -> f32 {
    let scale = arm_length_m / hover_thrust_per_rotor_n;
    if arm_length_m > 0.0 && hover_thrust_per_rotor_n > 0.0 && scale.is_finite() {
        scale as f32
    } else {
        SceneInput::DEFAULT_THRUST_ARROW_M_PER_N
    }
}

impl SceneInput {
    /// Thrust-arrow scale of the default vehicle \[m/N\] (default: 0.196):
    /// arm 0.225 m over the hover thrust per rotor 0.468 kg · 9.81 m/s² / 4
    /// = 1.148 N (`quadlab_core::VehicleSpec::with_default_values`).
    pub const DEFAULT_THRUST_ARROW_M_PER_N: f32 = 0.225 / (0.468 * 9.81 / 4.0);
    /// Longest drawn thrust arrow \[m\] (default: 1.0, about 4.4 arm
    /// lengths of the default vehicle).
    pub const MAX_THRUST_ARROW_M: f32 = 1.0;
    /// Default axis length of the extra frames \[m\] (default: 0.15).
    pub const DEFAULT_FRAME_AXIS_LENGTH_M: f32 = 0.15;

    /// `state` drawn with the default X layout, and no thrust arrows, no
    /// ghost and no extra frames.
    pub fn new(state: State) -> Self {
        Self {
            state,
            layout: RotorLayout::default(),
            thrust_n: None,
            thrust_arrow_m_per_n: Self::DEFAULT_THRUST_ARROW_M_PER_N,
            reference_euler_rad: None,
            frames: Vec::new(),
            frame_axis_length_m: Self::DEFAULT_FRAME_AXIS_LENGTH_M,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadlab_core::{LayoutPreset, MotorLayout, VehicleParams, VehicleSpec};

    #[test]
    fn default_arrow_scale_draws_hover_thrust_as_one_arm() {
        let spec = VehicleSpec::with_default_values(LayoutPreset::X);
        let params = VehicleParams::new(spec).expect("default vehicle");
        let hover_n = spec.mass_kg * spec.gravity_m_s2 / 4.0;
        // The rotors' own hover thrust, k ω², agrees with m g / 4.
        let omega = params.hover_rotor_speed_rad_s();
        assert!((spec.thrust_coefficient * omega * omega - hover_n).abs() < 1e-9);
        let scale = thrust_arrow_scale_m_per_n(spec.arm_length_m, hover_n);
        // f32 rounding of a constant expression only.
        assert!((scale - SceneInput::DEFAULT_THRUST_ARROW_M_PER_N).abs() < 1e-6);
        assert!((scale * hover_n as f32 - RotorLayout::DEFAULT_ARM_LENGTH_M).abs() < 1e-6);
        assert_eq!(
            thrust_arrow_scale_m_per_n(0.2, f64::NAN),
            SceneInput::DEFAULT_THRUST_ARROW_M_PER_N
        );
        assert_eq!(
            thrust_arrow_scale_m_per_n(0.2, 0.0),
            SceneInput::DEFAULT_THRUST_ARROW_M_PER_N
        );
    }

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
