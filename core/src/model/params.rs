//! Vehicle parameters (paper eqs. 2, 4, 5, 12) and the motor layout.
//!
//! [`VehicleParams::new`] validates once, so nothing downstream checks again.
//! The torques are never hard-coded per layout: the constructor derives the
//! *mixer* (rotor speeds squared → thrust and body torques) from Σ rᵢ × Fᵢ
//! plus each rotor's reaction torque.

use nalgebra::{Matrix4, Vector3, Vector4};

use crate::math;
use crate::model::state::N_MOTORS;

/// Direction a rotor spins, seen from above (looking down the body −z axis).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spin {
    /// Counter-clockwise seen from above: the rotor's angular velocity is +z,
    /// so the drag reaction on the body is −b ω² about z.
    Ccw,
    /// Clockwise seen from above: reaction torque +b ω² about body z. The
    /// paper (text under eq. 5) calls clockwise positive.
    Cw,
}

impl Spin {
    /// Sign of the reaction torque about body z: −1 for ccw, +1 for cw.
    pub fn reaction_sign(self) -> f64 {
        match self {
            Spin::Ccw => -1.0,
            Spin::Cw => 1.0,
        }
    }

    /// `"ccw"` or `"cw"`, the names used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Spin::Ccw => "ccw",
            Spin::Cw => "cw",
        }
    }

    /// Parses `"ccw"` or `"cw"`.
    pub fn from_name(name: &str) -> Option<Spin> {
        match name {
            "ccw" => Some(Spin::Ccw),
            "cw" => Some(Spin::Cw),
            _ => None,
        }
    }
}

/// One motor: where it sits and which way it spins.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motor {
    /// Rotor hub position in the body x–y plane `[x, y]` \[m\] (x forward, y left).
    pub position_m: [f64; 2],
    /// Spin direction seen from above.
    pub spin: Spin,
}

/// The four motors, in motor order (motor 1 is index 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorLayout {
    /// Motors 1…4.
    pub motors: [Motor; N_MOTORS],
}

/// Named motor layouts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LayoutPreset {
    /// The layout for which the paper's eq. (9) is exactly Σ r × F:
    /// motor 1 at (0, −L), 2 at (L, 0), 3 at (0, L), 4 at (−L, 0);
    /// motors 1, 3 ccw and 2, 4 cw (the signs of eq. 6).
    PaperEq9,
    /// The layout the paper's text states (above eqs. 7 and 8): motors 1 and 3
    /// on the body X axis, 2 and 4 on Y: 1 at (L, 0), 2 at (0, L), 3 at (−L, 0),
    /// 4 at (0, −L); motors 1, 3 ccw, 2, 4 cw.
    Plus,
    /// The common X configuration, arms at ±45°: 1 front-right, 2 front-left,
    /// 3 rear-left, 4 rear-right, each at distance L from the centre;
    /// motors 1, 3 ccw, 2, 4 cw (diagonal pairs spin alike).
    X,
}

impl LayoutPreset {
    /// Every layout preset.
    pub const ALL: [LayoutPreset; 3] =
        [LayoutPreset::PaperEq9, LayoutPreset::Plus, LayoutPreset::X];

    /// `"paper-eq9"`, `"plus"` or `"x"`.
    pub fn name(self) -> &'static str {
        match self {
            LayoutPreset::PaperEq9 => "paper-eq9",
            LayoutPreset::Plus => "plus",
            LayoutPreset::X => "x",
        }
    }

    /// Parses a name given by [`LayoutPreset::name`].
    pub fn from_name(name: &str) -> Option<LayoutPreset> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }
}

impl MotorLayout {
    /// The layout of `preset` with arm length `arm_length_m` \[m\] (hub distance
    /// from the centre of mass).
    pub fn preset(preset: LayoutPreset, arm_length_m: f64) -> MotorLayout {
        let l = arm_length_m;
        let m = |x: f64, y: f64, spin: Spin| Motor {
            position_m: [x, y],
            spin,
        };
        let motors = match preset {
            LayoutPreset::PaperEq9 => [
                m(0.0, -l, Spin::Ccw),
                m(l, 0.0, Spin::Cw),
                m(0.0, l, Spin::Ccw),
                m(-l, 0.0, Spin::Cw),
            ],
            LayoutPreset::Plus => [
                m(l, 0.0, Spin::Ccw),
                m(0.0, l, Spin::Cw),
                m(-l, 0.0, Spin::Ccw),
                m(0.0, -l, Spin::Cw),
            ],
            LayoutPreset::X => {
                let d = l * core::f64::consts::FRAC_1_SQRT_2;
                [
                    m(d, -d, Spin::Ccw),
                    m(d, d, Spin::Cw),
                    m(-d, d, Spin::Ccw),
                    m(-d, -d, Spin::Cw),
                ]
            }
        };
        MotorLayout { motors }
    }
}

/// Why a set of vehicle parameters was rejected. `field` is the scenario-file
/// key of the offending value (e.g. `"mass"`, `"inertia[2]"`, `"motors[1].position"`).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// A value is NaN or infinite.
    #[error("{field}: must be finite, got {value}")]
    NotFinite {
        /// Offending key.
        field: &'static str,
        /// Offending value.
        value: f64,
    },
    /// A value that must be strictly positive is zero or negative.
    #[error("{field}: must be > 0, got {value}")]
    NotPositive {
        /// Offending key.
        field: &'static str,
        /// Offending value.
        value: f64,
    },
    /// The principal inertias break the triangle inequality
    /// (each must be ≤ the sum of the other two for a real body).
    #[error(
        "inertia: principal moments must satisfy the triangle inequality, got [{ixx}, {iyy}, {izz}]"
    )]
    InertiaTriangle {
        /// Ixx [kg m²].
        ixx: f64,
        /// Iyy [kg m²].
        iyy: f64,
        /// Izz [kg m²].
        izz: f64,
    },
    /// A motor sits at the centre of mass, or coordinates are not finite.
    #[error("motors[{motor_idx}].position: must be finite and away from the centre of mass")]
    MotorPosition {
        /// Zero-based motor index.
        motor_idx: usize,
    },
    /// The layout cannot produce independent thrust, roll, pitch and yaw
    /// (its mixer matrix is singular).
    #[error(
        "motors: layout cannot control thrust, roll, pitch and yaw independently (singular mixer)"
    )]
    SingularLayout,
}

impl ParamError {
    /// Scenario-file key of the offending value, relative to the `[vehicle]`
    /// table: `"mass"`, `"inertia[2]"`, `"motors[1].position"`, `"inertia"`, `"motors"`.
    pub fn field(&self) -> &'static str {
        match self {
            ParamError::NotFinite { field, .. } | ParamError::NotPositive { field, .. } => field,
            ParamError::InertiaTriangle { .. } => "inertia",
            ParamError::MotorPosition { motor_idx } => {
                MOTOR_FIELDS.get(*motor_idx).copied().unwrap_or("motors")
            }
            ParamError::SingularLayout => "motors",
        }
    }
}

/// Unvalidated vehicle description: give it to [`VehicleParams::new`].
/// Every field is SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleSpec {
    /// Total mass m \[kg\] (eq. 10).
    pub mass_kg: f64,
    /// Gravitational acceleration g [m/s²] (eq. 10).
    pub gravity_m_s2: f64,
    /// Arm length L \[m\]: centre of mass to rotor hub (eqs. 7–9).
    pub arm_length_m: f64,
    /// Thrust coefficient k [N s²/rad²] in T = k ω² (eq. 2).
    pub thrust_coefficient: f64,
    /// Drag-torque coefficient b [N m s²/rad²] in τ = b ω² (eq. 5).
    pub torque_coefficient: f64,
    /// Linear drag coefficient k_d [kg/s] in F_D = −k_d v (eq. 4).
    pub linear_drag: f64,
    /// Principal inertias [Ixx, Iyy, Izz] [kg m²] (eq. 12).
    pub inertia_kg_m2: [f64; 3],
    /// Motor positions and spins.
    pub layout: MotorLayout,
}

/// Named vehicle presets, as used by the `preset` key of scenario files.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VehiclePreset {
    /// Default parameters with the [`LayoutPreset::PaperEq9`] layout (the default preset).
    PaperEq9,
    /// Default parameters with the [`LayoutPreset::Plus`] layout.
    Plus,
    /// Default parameters with the [`LayoutPreset::X`] layout.
    X,
    /// Estimated parameters of the paper's rig (see [`VehicleSpec::paper_rig`]).
    PaperRig,
}

impl VehiclePreset {
    /// Every vehicle preset.
    pub const ALL: [VehiclePreset; 4] = [
        VehiclePreset::PaperEq9,
        VehiclePreset::Plus,
        VehiclePreset::X,
        VehiclePreset::PaperRig,
    ];

    /// `"paper-eq9"`, `"plus"`, `"x"` or `"paper-rig"`.
    pub fn name(self) -> &'static str {
        match self {
            VehiclePreset::PaperEq9 => "paper-eq9",
            VehiclePreset::Plus => "plus",
            VehiclePreset::X => "x",
            VehiclePreset::PaperRig => "paper-rig",
        }
    }

    /// Parses a name given by [`VehiclePreset::name`].
    pub fn from_name(name: &str) -> Option<VehiclePreset> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The layout preset this vehicle preset uses (`paper-rig`: plus, as the text states).
    pub fn layout(self) -> LayoutPreset {
        match self {
            VehiclePreset::PaperEq9 => LayoutPreset::PaperEq9,
            VehiclePreset::Plus | VehiclePreset::PaperRig => LayoutPreset::Plus,
            VehiclePreset::X => LayoutPreset::X,
        }
    }

    /// The preset's specification.
    pub fn spec(self) -> VehicleSpec {
        match self {
            VehiclePreset::PaperEq9 => VehicleSpec::with_default_values(LayoutPreset::PaperEq9),
            VehiclePreset::Plus => VehicleSpec::with_default_values(LayoutPreset::Plus),
            VehiclePreset::X => VehicleSpec::with_default_values(LayoutPreset::X),
            VehiclePreset::PaperRig => VehicleSpec::paper_rig(),
        }
    }
}

/// Roxxy 2827-34 velocity constant [rpm/V] (manufacturer data sheet; estimated, not measured on the rig).
pub const ROXXY_2827_34_KV_RPM_PER_V: f64 = 760.0;
/// Nominal voltage of a 3S LiPo \[V\] (estimated: the paper does not state the battery).
pub const PAPER_RIG_BATTERY_V: f64 = 11.1;
/// Propeller diameter of a 12×4.5 prop \[m\] (12 in).
pub const PAPER_RIG_PROP_DIAMETER_M: f64 = 12.0 * 0.0254;
/// Thrust per motor the paper claims at full speed \[N\] ("almost 70 Newtons", §III.A).
pub const PAPER_RIG_CLAIMED_THRUST_N: f64 = 70.0;
/// Sea-level air density [kg/m³] (ISA).
pub const AIR_DENSITY_KG_M3: f64 = 1.225;

impl VehicleSpec {
    /// The default parameter set, from T. Luukkonen, *Modelling and control of
    /// quadcopter*, Aalto University (2011), Table 1, who takes them from
    /// S. Bresciani, *Modelling, identification and control of a quadrotor
    /// helicopter*, Lund University (2008):
    /// m = 0.468 kg, g = 9.81 m/s², L = 0.225 m, k = 2.98e-6 N s²,
    /// b = 1.14e-7 N m s², k_d = 0.25 kg/s, I = diag(4.856e-3, 4.856e-3, 8.801e-3) kg m².
    /// Hover speed ≈ 620.6 rad/s.
    pub fn with_default_values(layout: LayoutPreset) -> VehicleSpec {
        let arm_length_m = 0.225;
        VehicleSpec {
            mass_kg: 0.468,
            gravity_m_s2: 9.81,
            arm_length_m,
            thrust_coefficient: 2.98e-6,
            torque_coefficient: 1.14e-7,
            linear_drag: 0.25,
            inertia_kg_m2: [4.856e-3, 4.856e-3, 8.801e-3],
            layout: MotorLayout::preset(layout, arm_length_m),
        }
    }

    /// The paper's rig (§III.A: Roxxy 2827-34 motors, 12×4.5 props, STM32F3
    /// Discovery), plus layout as the text states. **Every value is estimated**
    /// — the paper gives none:
    /// - mass 1.2 kg (estimated: 4 × 68 g motors, ESCs, 3S 2200 mAh pack, frame, boards);
    /// - L = 0.25 m (estimated: the least arm that clears 12 in props);
    /// - k = C_T ρ D⁴ / (4π²) with C_T ≈ 0.10 (estimated, typical 12×4.5 static
    ///   thrust coefficient) → 2.68e-5 N s²;
    /// - b = C_Q ρ D⁵ / (4π²) with C_Q ≈ 0.0072 (estimated, C_P ≈ 0.045 / 2π) → 5.9e-7 N m s²;
    /// - k_d = 0.25 kg/s (estimated, same as the default set);
    /// - I = diag(0.012, 0.012, 0.022) kg m² (estimated: 80 g motor+prop point
    ///   masses at L plus a 0.002 kg m² centre body).
    ///
    /// The claim of "almost 70 N" per motor is not credible: see
    /// [`paper_rig_max_thrust_n`] (about 21 N even at the no-load speed) and
    /// [`ideal_hover_power_w`] (70 N needs > 1 kW of ideal induced power from a
    /// motor of a few hundred watts). "Almost 700 gf" (≈ 6.9 N) fits.
    pub fn paper_rig() -> VehicleSpec {
        let arm_length_m = 0.25;
        let d = PAPER_RIG_PROP_DIAMETER_M;
        let d4 = d * d * d * d;
        let four_pi2 = 4.0 * core::f64::consts::PI * core::f64::consts::PI;
        VehicleSpec {
            mass_kg: 1.2,
            gravity_m_s2: 9.81,
            arm_length_m,
            thrust_coefficient: 0.10 * AIR_DENSITY_KG_M3 * d4 / four_pi2,
            torque_coefficient: 0.0072 * AIR_DENSITY_KG_M3 * d4 * d / four_pi2,
            linear_drag: 0.25,
            inertia_kg_m2: [0.012, 0.012, 0.022],
            layout: MotorLayout::preset(LayoutPreset::Plus, arm_length_m),
        }
    }
}

/// Upper bound of the paper rig's rotor speed [rad/s]: the no-load speed
/// Kv · V of the Roxxy 2827-34 on 3S (estimated; under load it is lower).
pub fn paper_rig_max_rotor_speed_rad_s() -> f64 {
    ROXXY_2827_34_KV_RPM_PER_V * PAPER_RIG_BATTERY_V * 2.0 * core::f64::consts::PI / 60.0
}

/// Upper bound of the paper rig's thrust per motor \[N\]: k ω_max² at the
/// no-load speed (estimated, ≈ 21 N; the paper claims 70 N).
pub fn paper_rig_max_thrust_n() -> f64 {
    let w = paper_rig_max_rotor_speed_rad_s();
    VehicleSpec::paper_rig().thrust_coefficient * w * w
}

/// Ideal (momentum-theory) induced power \[W\] a rotor of diameter
/// `diameter_m` \[m\] needs to make `thrust_n` \[N\] in still air of density
/// `air_density_kg_m3`: P = T^{3/2} / √(2 ρ A). Real rotors need about
/// 1.5× more (figure of merit ≈ 0.6–0.7).
pub fn ideal_hover_power_w(thrust_n: f64, diameter_m: f64, air_density_kg_m3: f64) -> f64 {
    let area = core::f64::consts::PI * diameter_m * diameter_m / 4.0;
    thrust_n * math::sqrt(thrust_n) / math::sqrt(2.0 * air_density_kg_m3 * area)
}

/// Validated vehicle parameters. Build with [`VehicleParams::new`], or take
/// [`VehicleParams::default`] (the default set with the `paper-eq9` layout).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleParams {
    spec: VehicleSpec,
    /// Rows: total thrust \[N\], τx, τy, τz [N m]; columns: ω₁² … ω₄².
    mixer: Matrix4<f64>,
    mixer_inverse: Matrix4<f64>,
}

const INERTIA_FIELDS: [&str; 3] = ["inertia[0]", "inertia[1]", "inertia[2]"];
const MOTOR_FIELDS: [&str; 4] = [
    "motors[0].position",
    "motors[1].position",
    "motors[2].position",
    "motors[3].position",
];

fn positive(field: &'static str, value: f64) -> Result<f64, ParamError> {
    if !value.is_finite() {
        Err(ParamError::NotFinite { field, value })
    } else if value <= 0.0 {
        Err(ParamError::NotPositive { field, value })
    } else {
        Ok(value)
    }
}

impl VehicleParams {
    /// Validates `spec`: every scalar finite and > 0, inertias obeying the
    /// triangle inequality, every motor finite and off-centre, and a mixer
    /// that can command thrust, roll, pitch and yaw independently.
    pub fn new(spec: VehicleSpec) -> Result<VehicleParams, ParamError> {
        positive("mass", spec.mass_kg)?;
        positive("gravity", spec.gravity_m_s2)?;
        positive("arm_length", spec.arm_length_m)?;
        positive("thrust_coefficient", spec.thrust_coefficient)?;
        positive("torque_coefficient", spec.torque_coefficient)?;
        positive("linear_drag", spec.linear_drag)?;
        for (field, value) in INERTIA_FIELDS.iter().zip(spec.inertia_kg_m2) {
            positive(field, value)?;
        }
        let [ixx, iyy, izz] = spec.inertia_kg_m2;
        if ixx > iyy + izz || iyy > ixx + izz || izz > ixx + iyy {
            return Err(ParamError::InertiaTriangle { ixx, iyy, izz });
        }
        for (motor_idx, motor) in spec.layout.motors.iter().enumerate() {
            let [x, y] = motor.position_m;
            if !x.is_finite() || !y.is_finite() || x * x + y * y == 0.0 {
                return Err(ParamError::MotorPosition { motor_idx });
            }
        }
        let mixer = mixer_from_layout(&spec);
        // Hadamard: |det| ≤ Π ‖rowᵢ‖, with equality for orthogonal rows. A
        // tiny ratio means (nearly) dependent rows, whatever the units.
        let row_norms: f64 = (0..4).map(|i| mixer.row(i).norm()).product();
        let det = mixer.determinant();
        if !det.is_finite() || det.abs() <= 1e-9 * row_norms {
            return Err(ParamError::SingularLayout);
        }
        let mixer_inverse = mixer.try_inverse().ok_or(ParamError::SingularLayout)?;
        if !mixer_inverse.iter().all(|v| v.is_finite()) {
            return Err(ParamError::SingularLayout);
        }
        Ok(VehicleParams {
            spec,
            mixer,
            mixer_inverse,
        })
    }

    /// The validated specification.
    pub fn spec(&self) -> &VehicleSpec {
        &self.spec
    }
    /// Mass m \[kg\].
    pub fn mass_kg(&self) -> f64 {
        self.spec.mass_kg
    }
    /// Gravity g [m/s²].
    pub fn gravity_m_s2(&self) -> f64 {
        self.spec.gravity_m_s2
    }
    /// Arm length L \[m\].
    pub fn arm_length_m(&self) -> f64 {
        self.spec.arm_length_m
    }
    /// Thrust coefficient k [N s²] (eq. 2).
    pub fn thrust_coefficient(&self) -> f64 {
        self.spec.thrust_coefficient
    }
    /// Drag-torque coefficient b [N m s²] (eq. 5).
    pub fn torque_coefficient(&self) -> f64 {
        self.spec.torque_coefficient
    }
    /// Linear drag k_d [kg/s] (eq. 4).
    pub fn linear_drag(&self) -> f64 {
        self.spec.linear_drag
    }
    /// Principal inertias (Ixx, Iyy, Izz) [kg m²] (eq. 12).
    pub fn inertia_kg_m2(&self) -> Vector3<f64> {
        Vector3::from(self.spec.inertia_kg_m2)
    }
    /// The motor layout.
    pub fn layout(&self) -> &MotorLayout {
        &self.spec.layout
    }

    /// The mixer: `[T, τx, τy, τz] = mixer · [ω₁², ω₂², ω₃², ω₄²]`, column i
    /// being `[k, yᵢ k, −xᵢ k, sᵢ b]` (r × F of a thrust k ωᵢ² along body +z at
    /// (xᵢ, yᵢ, 0), plus the reaction torque of sign sᵢ, see [`Spin`]).
    pub fn mixer(&self) -> &Matrix4<f64> {
        &self.mixer
    }

    /// Rotor speeds [rad/s] that produce `thrust_n` \[N\] and `torque_in_body`
    /// [N m]; `None` if that needs a negative ω² on some rotor.
    pub fn rotor_speeds_for(
        &self,
        thrust_n: f64,
        torque_in_body: &Vector3<f64>,
    ) -> Option<[f64; N_MOTORS]> {
        let w2 = self.mixer_inverse
            * Vector4::new(
                thrust_n,
                torque_in_body.x,
                torque_in_body.y,
                torque_in_body.z,
            );
        let mut out = [0.0; N_MOTORS];
        for (o, v) in out.iter_mut().zip(w2.iter()) {
            // Tiny negative values are rounding of an exact zero.
            if *v < -1e-9 * thrust_n.abs().max(1.0) || !v.is_finite() {
                return None;
            }
            *o = math::sqrt(v.max(0.0));
        }
        Some(out)
    }

    /// Rotor speeds [rad/s] at which the level vehicle hovers: total thrust
    /// m g and zero torque. For the symmetric presets all four equal
    /// [`VehicleParams::hover_rotor_speed_rad_s`].
    pub fn hover_rotor_speeds(&self) -> Option<[f64; N_MOTORS]> {
        self.rotor_speeds_for(
            self.spec.mass_kg * self.spec.gravity_m_s2,
            &Vector3::zeros(),
        )
    }

    /// Common hover rotor speed √(m g / (4 k)) [rad/s] (≈ 620.6 rad/s for the
    /// default set). Exact hover for layouts symmetric enough that equal
    /// speeds give zero torque (all presets).
    pub fn hover_rotor_speed_rad_s(&self) -> f64 {
        math::sqrt(
            self.spec.mass_kg * self.spec.gravity_m_s2 / (4.0 * self.spec.thrust_coefficient),
        )
    }
}

impl Default for VehicleParams {
    /// The default set ([`VehicleSpec::with_default_values`]) with the
    /// `paper-eq9` layout. A test proves it passes [`VehicleParams::new`].
    fn default() -> Self {
        let spec = VehicleSpec::with_default_values(LayoutPreset::PaperEq9);
        let mixer = mixer_from_layout(&spec);
        // The paper-eq9 mixer inverse in closed form (so no fallible call here):
        // thrust row k·1ᵀ, τx = L k (ω3² − ω1²), τy = L k (ω4² − ω2²), τz = b(−ω1² + ω2² − ω3² + ω4²).
        let k = spec.thrust_coefficient;
        let b = spec.torque_coefficient;
        let l = spec.arm_length_m;
        let (a, c, e) = (1.0 / (4.0 * k), 1.0 / (2.0 * l * k), 1.0 / (4.0 * b));
        #[rustfmt::skip]
        let mixer_inverse = Matrix4::new(
            a, -c, 0.0, -e,
            a, 0.0, -c, e,
            a, c, 0.0, -e,
            a, 0.0, c, e,
        );
        VehicleParams {
            spec,
            mixer,
            mixer_inverse,
        }
    }
}

fn mixer_from_layout(spec: &VehicleSpec) -> Matrix4<f64> {
    let k = spec.thrust_coefficient;
    let b = spec.torque_coefficient;
    let mut mixer = Matrix4::zeros();
    for (i, motor) in spec.layout.motors.iter().enumerate() {
        let r = Vector3::new(motor.position_m[0], motor.position_m[1], 0.0);
        let force_per_w2 = Vector3::new(0.0, 0.0, k);
        let torque =
            r.cross(&force_per_w2) + Vector3::new(0.0, 0.0, motor.spin.reaction_sign() * b);
        mixer[(0, i)] = k;
        mixer[(1, i)] = torque.x;
        mixer[(2, i)] = torque.y;
        mixer[(3, i)] = torque.z;
    }
    mixer
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_passes_validation_and_equals_new() {
        let d = VehicleParams::default();
        let n = VehicleParams::new(VehicleSpec::with_default_values(LayoutPreset::PaperEq9));
        assert_eq!(n.as_ref().map(|p| p.spec), Ok(d.spec));
        let Ok(n) = n else { return };
        // Closed-form inverse vs LU inverse: rounding only.
        let err = (n.mixer_inverse - d.mixer_inverse).norm() / n.mixer_inverse.norm();
        assert!(err < 1e-12, "err = {err}");
    }

    #[test]
    fn every_preset_is_valid() {
        for p in VehiclePreset::ALL {
            assert!(VehicleParams::new(p.spec()).is_ok(), "{}", p.name());
            assert_eq!(VehiclePreset::from_name(p.name()), Some(p));
        }
    }

    #[track_caller]
    fn check_rejects(edit: impl Fn(&mut VehicleSpec), expected: &str) {
        let mut s = VehicleSpec::with_default_values(LayoutPreset::PaperEq9);
        edit(&mut s);
        match VehicleParams::new(s) {
            Err(e) => assert_eq!(e.to_string(), expected),
            Ok(_) => panic!("accepted, expected {expected}"),
        }
    }

    #[test]
    fn rejects_bad_values_naming_the_field() {
        check_rejects(|s| s.mass_kg = -1.0, "mass: must be > 0, got -1");
        check_rejects(|s| s.mass_kg = 0.0, "mass: must be > 0, got 0");
        check_rejects(
            |s| s.gravity_m_s2 = f64::NAN,
            "gravity: must be finite, got NaN",
        );
        check_rejects(
            |s| s.arm_length_m = f64::INFINITY,
            "arm_length: must be finite, got inf",
        );
        check_rejects(
            |s| s.thrust_coefficient = 0.0,
            "thrust_coefficient: must be > 0, got 0",
        );
        check_rejects(
            |s| s.torque_coefficient = -1e-7,
            "torque_coefficient: must be > 0, got -0.0000001",
        );
        check_rejects(
            |s| s.linear_drag = -0.5,
            "linear_drag: must be > 0, got -0.5",
        );
        check_rejects(
            |s| s.inertia_kg_m2[2] = 0.0,
            "inertia[2]: must be > 0, got 0",
        );
        check_rejects(
            |s| s.inertia_kg_m2 = [1.0, 1.0, 3.0],
            "inertia: principal moments must satisfy the triangle inequality, got [1, 1, 3]",
        );
        check_rejects(
            |s| s.layout.motors[1].position_m = [0.0, 0.0],
            "motors[1].position: must be finite and away from the centre of mass",
        );
        check_rejects(
            |s| {
                for m in &mut s.layout.motors {
                    m.spin = Spin::Cw;
                }
            },
            "motors: layout cannot control thrust, roll, pitch and yaw independently (singular mixer)",
        );
    }

    #[test]
    fn default_hover_speed_is_620_6() {
        let p = VehicleParams::default();
        // √(0.468·9.81 / (4·2.98e-6)) = 620.61…; the issue quotes 620.6.
        assert!((p.hover_rotor_speed_rad_s() - 620.6).abs() < 0.05);
        for preset in VehiclePreset::ALL {
            let Ok(p) = VehicleParams::new(preset.spec()) else {
                panic!("invalid preset")
            };
            let Some(w) = p.hover_rotor_speeds() else {
                panic!("no hover for {}", preset.name())
            };
            for wi in w {
                // Symmetric layouts: LU solve vs closed form, rounding only.
                assert!(
                    (wi - p.hover_rotor_speed_rad_s()).abs() < 1e-9,
                    "{} {wi}",
                    preset.name()
                );
            }
        }
    }

    /// The paper's "almost 70 Newtons" per motor (§III.A) is not credible.
    #[test]
    fn paper_rig_70_newton_claim_is_implausible() {
        // Even at the no-load speed (an upper bound), k ω² is under a third of 70 N.
        let t_max = paper_rig_max_thrust_n();
        assert!(t_max < PAPER_RIG_CLAIMED_THRUST_N / 3.0, "t_max = {t_max}");
        assert!(t_max > 10.0, "t_max = {t_max}"); // and yet a real, useful thrust.
        // Momentum theory: 70 N from a 12 in disc needs > 1.3 kW ideal induced
        // power; a 68 g outrunner handles a few hundred watts.
        let p = ideal_hover_power_w(
            PAPER_RIG_CLAIMED_THRUST_N,
            PAPER_RIG_PROP_DIAMETER_M,
            AIR_DENSITY_KG_M3,
        );
        assert!(p > 1300.0, "p = {p}");
        // "Almost 700 gf" = 6.9 N is within the estimated envelope.
        assert!(0.7 * 9.81 < t_max);
    }
}
