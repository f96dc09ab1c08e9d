//! The widget table: every widget a lesson may embed, with its parameters
//! and the `compute` (in the topic modules) behind it.

use super::control::{connection_check, disturbance_rejection, pid_step};
use super::dh::dh_chain;
use super::dynamics::{gyroscopic_coupling, integrator_accuracy, tilted_hover, yawing_hover};
use super::estimation::{complementary_filter, rig_release, square_wave_id};
use super::frames::{euler_rates, rotation_matrix};
use super::lagrange::{energy_trajectory, lagrange_drift, mass_coriolis};
use super::linear::linearisation;
use super::loops::{altitude_sonar, autotune_steps, bode, cascade_step, motor_lag};
use super::thrust::{
    hover_speed, linear_drag, mixer, motor_tilt, rotor_thrust, rotor_torques, throttle_fit,
};
use super::types::Widget;
use super::types::{choice, num};

const DEG: f64 = 180.0;
const VEHICLES: &[&str] = &["paper-eq9", "plus", "x", "paper-rig"];
const LAYOUTS: &[&str] = &["paper-eq9", "plus", "x"];

/// Every widget a lesson may use.
pub const WIDGETS: &[Widget] = &[
    Widget {
        name: "rotation-matrix",
        doc: "φ, θ, ψ sliders turning the body frame; the matrix of eq. (1) live, \
              printed against corrected, with RᵀR − I (kinematics::rotation::world_from_body_eq1)",
        params: &[
            num("phi", -DEG, DEG, "deg", 0.0, "roll φ"),
            num("theta", -90.0, 90.0, "deg", 0.0, "pitch θ"),
            num("psi", -DEG, DEG, "deg", 0.0, "yaw ψ"),
            choice(
                "show",
                &["corrected", "printed", "both"],
                "which version(s) of eq. (1) to show",
            ),
        ],
        compute: rotation_matrix,
    },
    Widget {
        name: "rotor-thrust",
        doc: "rotor speed ω → thrust T = k ω² of one rotor and of all four, against the \
              weight m g of the vehicle (model::newton_euler::rotor_thrust_eq2)",
        params: &[
            num("omega", 0.0, 2000.0, "rad/s", 620.0, "rotor speed ω"),
            choice(
                "vehicle",
                VEHICLES,
                "the vehicle preset whose k, m and g are used",
            ),
        ],
        compute: rotor_thrust,
    },
    Widget {
        name: "hover-speed",
        doc: "mass and thrust coefficient → the hover rotor speed √(m g / 4k) \
              (model::params::VehicleParams::hover_rotor_speed_rad_s)",
        params: &[
            num("mass", 0.05, 10.0, "kg", 0.468, "vehicle mass m"),
            num("k", 1e-7, 1e-3, "N s²", 2.98e-6, "thrust coefficient k"),
        ],
        compute: hover_speed,
    },
    Widget {
        name: "linear-drag",
        doc: "a velocity vector and k_d → the drag force −k_d v drawn against it \
              (model::newton_euler::linear_drag_in_world_eq4)",
        params: &[
            num("kd", 0.0, 5.0, "kg/s", 0.25, "linear drag coefficient k_d"),
            num("speed", 0.0, 20.0, "m/s", 4.0, "initial speed |v|"),
        ],
        compute: linear_drag,
    },
    Widget {
        name: "rotor-torques",
        doc: "motor layout and four rotor speeds → the body torque from Σ r × F drawn on the \
              frame, against eq. (9) as printed (model::newton_euler::torque_in_body)",
        params: &[
            choice("layout", LAYOUTS, "motor layout preset"),
            num("omega1", 0.0, 1000.0, "rad/s", 650.0, "speed of motor 1"),
            num("omega2", 0.0, 1000.0, "rad/s", 600.0, "speed of motor 2"),
            num("omega3", 0.0, 1000.0, "rad/s", 600.0, "speed of motor 3"),
            num("omega4", 0.0, 1000.0, "rad/s", 600.0, "speed of motor 4"),
        ],
        compute: rotor_torques,
    },
    Widget {
        name: "motor-tilt",
        doc: "one motor of the hovering vehicle speeds up: the torque it makes and, drawn in \
              3D, where the nose goes after a short flight (model::newton_euler::torque_in_body)",
        params: &[
            choice("layout", LAYOUTS, "motor layout preset"),
            choice("motor", &["2", "1", "3", "4"], "the motor that speeds up"),
            num(
                "extra",
                0.0,
                100.0,
                "rad/s",
                30.0,
                "extra speed of that motor",
            ),
            num("duration", 0.1, 1.0, "s", 0.3, "simulated time"),
        ],
        compute: motor_tilt,
    },
    Widget {
        name: "tilted-hover",
        doc: "the default vehicle at hover rotor speeds but tilted: thrust decomposed by R \
              (eq. 10) and the drift of a short simulation (model::newton_euler::acceleration_in_world_eq10)",
        params: &[
            num("phi", -45.0, 45.0, "deg", 0.0, "roll φ"),
            num("theta", -45.0, 45.0, "deg", 10.0, "pitch θ"),
            num("duration", 0.5, 5.0, "s", 2.0, "simulated time"),
        ],
        compute: tilted_hover,
    },
    Widget {
        name: "gyroscopic-coupling",
        doc: "spin about body z plus a constant torque about x → body rates p, q, r over time \
              from a Newton–Euler simulation (model::newton_euler::body_rates_derivative_eq13)",
        params: &[
            num("r", 0.0, 30.0, "rad/s", 10.0, "initial spin r about body z"),
            num(
                "torque_x",
                0.0,
                0.1,
                "N m",
                0.01,
                "constant torque τ_x about body x",
            ),
            num("duration", 0.5, 5.0, "s", 2.0, "simulated time"),
        ],
        compute: gyroscopic_coupling,
    },
    Widget {
        name: "euler-rates",
        doc: "body rates p, q, r at an attitude → the Euler-angle rates by eq. (24) corrected \
              (W⁻¹ ω) and as printed (W ω), with W of eq. (14) and the blow-up near θ = 90° \
              (kinematics::euler_rates::euler_rates_from_body_rates)",
        params: &[
            num("phi", -DEG, DEG, "deg", 0.0, "roll φ"),
            num("theta", -89.9, 89.9, "deg", 30.0, "pitch θ"),
            num("p", -360.0, 360.0, "deg/s", 0.0, "body rate p"),
            num("q", -360.0, 360.0, "deg/s", 0.0, "body rate q"),
            num("r", -360.0, 360.0, "deg/s", 30.0, "body rate r"),
        ],
        compute: euler_rates,
    },
    Widget {
        name: "dh-chain",
        doc: "Table 1 with editable joint angles and twists → every DH frame, the chain's \
              rotation against eq. (15) printed and corrected and against ZYX \
              (kinematics::dh::DhTable::forward_kinematics)",
        params: &[
            num("q1", -DEG, DEG, "deg", 30.0, "joint 1 angle q1"),
            num("q2", -DEG, DEG, "deg", 20.0, "joint 2 angle q2"),
            num("q3", -DEG, DEG, "deg", 10.0, "joint 3 angle q3"),
            num("alpha1", -DEG, DEG, "deg", -90.0, "twist α of link 1"),
            num("alpha2", -DEG, DEG, "deg", 90.0, "twist α of link 2"),
            num("alpha3", -DEG, DEG, "deg", 0.0, "twist α of link 3"),
        ],
        compute: dh_chain,
    },
    Widget {
        name: "energy-trajectory",
        doc: "the default vehicle thrown upwards, rotors off, spinning: translational and \
              rotational kinetic energy, potential energy and their sum along the trajectory of \
              the corrected Euler–Lagrange model, against the work of drag \
              (model::lagrange::kinetic_energy)",
        params: &[
            num("vz", 0.0, 10.0, "m/s", 4.0, "initial upward speed"),
            num(
                "roll_rate",
                0.0,
                720.0,
                "deg/s",
                180.0,
                "initial roll rate φ̇",
            ),
            num("duration", 0.5, 3.0, "s", 1.5, "simulated time"),
        ],
        compute: energy_trajectory,
    },
    Widget {
        name: "mass-coriolis",
        doc: "M(η) and C(η, η̇) derived (WᵀIW and Christoffel symbols) against eqs. (22)–(23) \
              as printed, with live symmetry, positive-definiteness and Ṁ − 2C skew checks \
              (model::lagrange::mass_matrix)",
        params: &[
            num("phi", -DEG, DEG, "deg", 20.0, "roll φ"),
            num("theta", -89.0, 89.0, "deg", 30.0, "pitch θ"),
            num("psi", -DEG, DEG, "deg", 40.0, "yaw ψ"),
            num("phi_rate", -360.0, 360.0, "deg/s", 30.0, "roll rate φ̇"),
            num("theta_rate", -360.0, 360.0, "deg/s", -20.0, "pitch rate θ̇"),
            num("psi_rate", -360.0, 360.0, "deg/s", 45.0, "yaw rate ψ̇"),
        ],
        compute: mass_coriolis,
    },
    Widget {
        name: "lagrange-drift",
        doc: "a torque-free tumble simulated with the derived and with the printed M and C: \
              roll angle and kinetic-energy drift over time (model::lagrange::coriolis_matrix_eq23_printed)",
        params: &[
            num(
                "phi_rate",
                -360.0,
                360.0,
                "deg/s",
                30.0,
                "initial roll rate φ̇",
            ),
            num(
                "theta_rate",
                -360.0,
                360.0,
                "deg/s",
                20.0,
                "initial pitch rate θ̇",
            ),
            num(
                "psi_rate",
                -360.0,
                360.0,
                "deg/s",
                60.0,
                "initial yaw rate ψ̇",
            ),
            num("duration", 1.0, 10.0, "s", 3.0, "simulated time"),
        ],
        compute: lagrange_drift,
    },
    Widget {
        name: "integrator-accuracy",
        doc: "a torque-free tumble of the model of eq. (24) with explicit Euler and RK4 at step \
              dt, against a reference at dt/10: attitude error over time and against dt \
              (sim::Simulator::step)",
        params: &[
            num("dt", 1.0, 50.0, "ms", 10.0, "integration step dt"),
            num(
                "rate",
                0.5,
                10.0,
                "rad/s",
                3.0,
                "spin rate |ω| of the tumble",
            ),
        ],
        compute: integrator_accuracy,
    },
    Widget {
        name: "yawing-hover",
        doc: "a level vehicle hovering while it yaws, simulated with eq. (24) corrected and as \
              printed (printed R, η̇ = W ω, torque of eq. 9): how far each drifts \
              (sim::Simulator::step)",
        params: &[
            num("yaw_rate", 0.0, 360.0, "deg/s", 57.3, "initial yaw rate r"),
            num("duration", 0.5, 5.0, "s", 2.0, "simulated time"),
        ],
        compute: yawing_hover,
    },
    Widget {
        name: "throttle-fit",
        doc: "six editable thrust-stand points and a polynomial degree → the Throttle2AV least \
              squares fit, its residuals and the hover command (model::actuator::ThrustCurve::fit_csv)",
        params: &[
            choice("degree", &["2", "1", "3", "4"], "polynomial degree of T(u)"),
            num("t0", 0.0, 0.5, "N", 0.008, "thrust measured at 0 %"),
            num("t20", 0.0, 1.0, "N", 0.239, "thrust measured at 20 %"),
            num("t40", 0.0, 2.0, "N", 0.735, "thrust measured at 40 %"),
            num("t60", 0.0, 3.0, "N", 1.534, "thrust measured at 60 %"),
            num("t80", 0.0, 4.0, "N", 2.628, "thrust measured at 80 %"),
            num("t100", 0.0, 6.0, "N", 4.018, "thrust measured at 100 %"),
        ],
        compute: throttle_fit,
    },
    Widget {
        name: "mixer",
        doc: "a layout and a requested thrust and torque → the allocation matrix and the four \
              motor commands 0–100 %, with saturation (flight::mixer::Mixer::mix)",
        params: &[
            choice("layout", LAYOUTS, "motor layout preset"),
            num("thrust", 0.0, 16.0, "N", 4.591, "requested total thrust T"),
            num("tau_x", -0.3, 0.3, "N m", 0.05, "requested roll torque τ_x"),
            num("tau_y", -0.3, 0.3, "N m", 0.0, "requested pitch torque τ_y"),
            num("tau_z", -0.02, 0.02, "N m", 0.0, "requested yaw torque τ_z"),
        ],
        compute: mixer,
    },
    Widget {
        name: "pid-step",
        doc: "roll PID gains → the closed-loop roll step of the default vehicle, against the \
              auto-tuned gains for a target crossover (analysis::autotune::tune_axis)",
        params: &[
            num("kp", 0.0, 0.5, "N m/rad", 0.1, "proportional gain Kp"),
            num("ki", 0.0, 0.5, "N m/(rad s)", 0.05, "integral gain Ki"),
            num("kd", 0.0, 0.1, "N m s/rad", 0.02, "derivative gain Kd"),
            num("step", 1.0, 30.0, "deg", 10.0, "roll step size"),
            num(
                "crossover",
                2.0,
                15.0,
                "rad/s",
                6.0,
                "the tuner's target crossover ωc",
            ),
        ],
        compute: pid_step,
    },
    Widget {
        name: "disturbance-rejection",
        doc: "a roll-torque disturbance (step or 0.1 s pulse at t = 1 s) on the hovering, \
              auto-tuned vehicle, with and without integral action \
              (sim::disturbance::Disturbances::add)",
        params: &[
            choice("kind", &["step", "impulse"], "disturbance profile"),
            num(
                "torque",
                0.0,
                0.05,
                "N m",
                0.005,
                "disturbance torque about body x",
            ),
        ],
        compute: disturbance_rejection,
    },
    Widget {
        name: "complementary-filter",
        doc: "the single-axis rig swinging under a motor square wave; its simulated noisy, biased \
              IMU fused by the complementary filter with α, against the truth, gyro only and \
              accelerometer only (flight::estimator::complementary::ComplementaryFilter::update)",
        params: &[
            num("alpha", 0.0, 0.999, "1", 0.98, "blend factor α"),
            num("bias", 0.0, 0.05, "rad/s", 0.002, "gyro bias"),
            num(
                "accel_noise",
                0.0,
                3.0,
                "m/s²",
                0.5,
                "accelerometer noise σ (motor vibration; a still board: 0.02)",
            ),
        ],
        compute: complementary_filter,
    },
    super::sampling::ALIASING,
    super::sampling::GYRO_CALIBRATION,
    super::figures::FIG8_FIG9,
    super::lagrange_steps::EULER_LAGRANGE_STEPS,
    Widget {
        name: "square-wave-id",
        doc: "the firmware's 1 s square wave on motors 3 and 1 of the single-axis rig → \
              identified model (least squares on the recorded run) against the rig's truth \
              (analysis::sysid::identify_second_order)",
        params: &[
            num(
                "amplitude",
                0.5,
                5.0,
                "%",
                1.0,
                "square-wave amplitude on each motor",
            ),
            num(
                "com_offset",
                0.02,
                0.3,
                "m",
                0.1,
                "centre of mass below the pivot d",
            ),
            num(
                "friction",
                0.0,
                0.02,
                "N m s",
                0.005,
                "viscous pivot friction c",
            ),
            choice(
                "order",
                &["2", "1"],
                "model order: 2 (roll angle) or 1 with delay (roll rate)",
            ),
        ],
        compute: square_wave_id,
    },
    Widget {
        name: "rig-release",
        doc: "the single-axis rig released with the motors off, its centre of mass below \
              (d > 0, a stable pendulum) or above (d < 0, unstable) the pivot \
              (analysis::rig_release::rig_release)",
        params: &[
            num(
                "com_offset",
                -0.1,
                0.3,
                "m",
                0.1,
                "centre of mass below the pivot d (< 0: above)",
            ),
            num(
                "friction",
                0.0,
                0.02,
                "N m s",
                0.005,
                "viscous pivot friction c",
            ),
            num("phi0", 1.0, 30.0, "deg", 5.0, "roll at release"),
            num("duration", 0.5, 5.0, "s", 3.0, "simulated time"),
        ],
        compute: rig_release,
    },
    Widget {
        name: "connection-check",
        doc: "the hovering vehicle loses its link: the supervisor's heartbeat timeout cuts the \
              motors, and the vehicle falls (flight::supervisor::Supervisor::update)",
        params: &[
            num("link_loss", 0.5, 4.0, "s", 2.0, "time the heartbeats stop"),
            num("timeout", 0.2, 2.0, "s", 0.5, "heartbeat timeout"),
        ],
        compute: connection_check,
    },
    Widget {
        name: "linearisation",
        doc: "the vehicle of this mass and inertia linearised about hover at 1 m: the trim, \
              A = ∂ẋ/∂x and B = ∂ẋ/∂u with a unit per entry, and the ranks of B, of \
              [B AB … A¹¹B] and of the trim family (analysis::linear::controllability_rank)",
        params: &[
            num("mass", 0.1, 1.2, "kg", 0.468, "vehicle mass m"),
            num("ixx", 1e-3, 0.05, "kg m²", 4.856e-3, "roll inertia Ixx"),
            num("iyy", 1e-3, 0.05, "kg m²", 4.856e-3, "pitch inertia Iyy"),
            num("izz", 1e-3, 0.05, "kg m²", 8.801e-3, "yaw inertia Izz"),
            choice("show", &["both", "B", "A"], "which matrices to show"),
        ],
        compute: linearisation,
    },
    Widget {
        name: "bode",
        doc: "the roll loop of the default vehicle with a PID, the hold's half-period delay \
              and an optional motor lag: a Bode plot of L(jω) with crossover, phase and gain \
              margins marked, and the PD loop's ζ and ωn (analysis::loops::loop_margins)",
        params: &[
            num("kp", 0.01, 0.5, "N m/rad", 0.1, "proportional gain Kp"),
            num("ki", 0.0, 0.5, "N m/(rad s)", 0.0, "integral gain Ki"),
            num("kd", 0.0, 0.1, "N m s/rad", 0.02, "derivative gain Kd"),
            num(
                "tf",
                0.0,
                50.0,
                "ms",
                20.0,
                "derivative filter Tf (the flight code's default: 20 ms)",
            ),
            num(
                "period",
                0.0,
                50.0,
                "ms",
                10.0,
                "control period T (0: no hold)",
            ),
            num(
                "lag",
                0.0,
                80.0,
                "ms",
                0.0,
                "motor time constant τ (0: no lag)",
            ),
        ],
        compute: bode,
    },
    Widget {
        name: "autotune-steps",
        doc: "the auto-tuner on the default vehicle's roll axis, step by step: the plant at \
              the target crossover, the controller it needs there, the gains, the margins \
              of the whole loop (Bode plot) and the reference shaping \
              (analysis::autotune::tune_axis)",
        params: &[
            num("crossover", 2.0, 12.0, "rad/s", 6.0, "target crossover ωc"),
            num(
                "phase_margin",
                30.0,
                75.0,
                "deg",
                60.0,
                "target phase margin",
            ),
        ],
        compute: autotune_steps,
    },
    Widget {
        name: "cascade-step",
        doc: "a roll step flown with one angle PID per axis against the cascade (angle P → \
              rate PID), each auto-tuned (flight::controller::Controller::update)",
        params: &[
            num("step", 1.0, 30.0, "deg", 10.0, "roll step size"),
            num(
                "crossover",
                2.0,
                10.0,
                "rad/s",
                6.0,
                "the roll axis's target crossover ωc",
            ),
        ],
        compute: cascade_step,
    },
    Widget {
        name: "altitude-sonar",
        doc: "an altitude step flown on the HC-SR04 and the IMU through the complementary \
              filter, against exact sensing (sim::sensors::sonar::Sonar::sample)",
        params: &[
            num("step", 0.1, 1.0, "m", 0.5, "altitude step"),
            num("noise", 0.0, 20.0, "mm", 3.0, "sonar noise σ"),
            num("cycle", 60.0, 200.0, "ms", 60.0, "sonar measurement cycle"),
        ],
        compute: altitude_sonar,
    },
    Widget {
        name: "motor-lag",
        doc: "the auto-tuned roll step flown with a first-order motor lag, against no lag and \
              against gains re-tuned with the lag in the model; the phase margin lost \
              (model::actuator::Motors::advance)",
        params: &[
            num(
                "lag",
                0.0,
                80.0,
                "ms",
                30.0,
                "motor time constant τ (0: no lag)",
            ),
            num("step", 1.0, 20.0, "deg", 10.0, "roll step size"),
        ],
        compute: motor_lag,
    },
];
