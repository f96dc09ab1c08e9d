//! The core functions a lesson's `code` key may name.

/// Builds the `CORE_FUNCTIONS` table from paths under `quadlab_core`, and
/// makes the compiler resolve each path, so that every listed name exists.
macro_rules! core_functions {
    ($( $first:ident $(:: $rest:ident)* ),* $(,)?) => {
        /// The core functions a lesson's `code` key may name, as paths under
        /// `quadlab_core` (e.g. `newton_euler::world_from_body_eq1`). The
        /// compiler resolves every one, so a listed name provably exists.
        pub const CORE_FUNCTIONS: &[&str] = &[
            $( concat!(stringify!($first) $(, "::", stringify!($rest))*) ),*
        ];
        const _: () = {
            $( let _ = quadlab_core::$first $(:: $rest)*; )*
        };
    };
}

core_functions!(
    newton_euler::EulerTrig::new,
    newton_euler::world_from_body_eq1,
    newton_euler::world_from_body_eq1_printed,
    newton_euler::rotor_thrust_eq2,
    newton_euler::thrust_in_body_eq3,
    newton_euler::thrust_in_body_dh_text_printed,
    newton_euler::linear_drag_in_world_eq4,
    newton_euler::yaw_torque_eq5_printed,
    newton_euler::yaw_torque_eq6,
    newton_euler::pitch_torque_eq7,
    newton_euler::roll_torque_eq8_printed,
    newton_euler::torque_in_body_eq9_printed,
    newton_euler::torque_in_body,
    newton_euler::acceleration_in_world_eq10,
    newton_euler::body_rates_derivative_eq13,
    newton_euler::body_rates_from_euler_rates_matrix_eq14_printed,
    newton_euler::body_rates_from_euler_rates_matrix,
    newton_euler::body_rates_from_euler_rates_eq14_printed,
    newton_euler::body_rates_from_euler_rates,
    newton_euler::euler_rates_eq24_printed,
    newton_euler::euler_rates_from_body_rates,
    newton_euler::Wrench::from_rotor_speeds,
    newton_euler::Wrench::from_rotor_speeds_printed,
    newton_euler::NewtonEuler::new,
    params::VehicleParams::new,
    params::VehicleParams::thrust_coefficient,
    params::VehicleParams::linear_drag,
    params::VehicleParams::mixer,
    params::VehicleParams::rotor_speeds_for,
    params::VehicleParams::hover_rotor_speeds,
    params::VehicleParams::hover_rotor_speed_rad_s,
    params::VehicleSpec::with_default_values,
    params::MotorLayout::preset,
    dh::DhTable::paper_table1,
    dh::DhTable::forward_kinematics,
    dh::link_transform,
    dh::table1_rotation_eq15_printed,
    dh::table1_rotation_eq15_as_products,
    dh::table1_rotation_eq15,
    dh::zyx_equivalent_of_table1,
    dh::table1_joints_for_zyx,
    lagrange::mass_matrix_eq22_printed,
    lagrange::coriolis_matrix_eq23_printed,
    lagrange::mass_matrix,
    lagrange::mass_matrix_partials,
    lagrange::coriolis_matrix,
    lagrange::generalized_torque,
    lagrange::kinetic_energy,
    sim::Simulator::new,
    sim::Simulator::step,
    sim::hover_state,
    actuator::ThrustCurve::fit_csv,
    actuator::ThrustCurve::thrust_n,
    actuator::ThrustCurve::command_for_thrust,
    actuator::rotor_speed_for_thrust_eq2,
    actuator::Motors::set_commands,
    mixer::Mixer::new,
    mixer::Mixer::mix,
    controller::pid::Pid::update,
    controller::Controller::update,
    autotune::tune_axis,
    autotune::tune_axes,
    autotune::predicted_step,
    metrics::StepMetricsBuilder::push,
    closed_loop::ClosedLoop::new,
    closed_loop::ClosedLoop::step,
    disturbance::Disturbances::add,
    disturbance::Disturbances::at,
    estimator::complementary::ComplementaryFilter::update,
    estimator::complementary::ComplementaryFilter::tilt_from_accel,
    estimator::complementary::time_constant_from_alpha,
    estimator::complementary::alpha_from_time_constant,
    sensors::imu::Imu::sample,
    commander::SquareWave::sign,
    sysid::identify_first_order,
    sysid::identify_second_order,
    sysid::Identified::nrmse,
    rig::RigParams::gravity_stiffness_n_m,
    supervisor::Supervisor::update,
    stabilizer::Stabilizer::step,
);
