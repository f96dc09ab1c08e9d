//! The core functions a lesson's `code` key may name.

/// Builds the `CORE_FUNCTIONS` table from paths under `quadlab_core`, and
/// makes the compiler resolve each path, so that every listed name exists.
macro_rules! core_functions {
    ($( $first:ident $(:: $rest:ident)* ),* $(,)?) => {
        /// The core functions a lesson's `code` key may name, as paths under
        /// `quadlab_core` (e.g. `kinematics::rotation::world_from_body_eq1`). The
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
    kinematics::rotation::EulerTrig::new,
    kinematics::rotation::world_from_body_eq1,
    kinematics::rotation::world_from_body_eq1_printed,
    model::newton_euler::rotor_thrust_eq2,
    model::newton_euler::thrust_in_body_eq3,
    model::newton_euler::thrust_in_body_dh_text_printed,
    model::newton_euler::linear_drag_in_world_eq4,
    model::newton_euler::yaw_torque_eq5_printed,
    model::newton_euler::yaw_torque_eq6,
    model::newton_euler::pitch_torque_eq7,
    model::newton_euler::roll_torque_eq8_printed,
    model::newton_euler::torque_in_body_eq9_printed,
    model::newton_euler::torque_in_body,
    model::newton_euler::acceleration_in_world_eq10,
    model::newton_euler::body_rates_derivative_eq13,
    kinematics::euler_rates::body_rates_from_euler_rates_matrix_eq14_printed,
    kinematics::euler_rates::body_rates_from_euler_rates_matrix,
    kinematics::euler_rates::body_rates_from_euler_rates_eq14_printed,
    kinematics::euler_rates::body_rates_from_euler_rates,
    kinematics::euler_rates::euler_rates_eq24_printed,
    kinematics::euler_rates::euler_rates_from_body_rates,
    model::newton_euler::Wrench::from_rotor_speeds,
    model::newton_euler::Wrench::from_rotor_speeds_printed,
    model::newton_euler::NewtonEuler::new,
    model::params::VehicleParams::new,
    model::params::VehicleParams::thrust_coefficient,
    model::params::VehicleParams::linear_drag,
    model::params::VehicleParams::mixer,
    model::params::VehicleParams::rotor_speeds_for,
    model::params::VehicleParams::hover_rotor_speeds,
    model::params::VehicleParams::hover_rotor_speed_rad_s,
    model::params::VehicleSpec::with_default_values,
    model::params::MotorLayout::preset,
    kinematics::dh::DhTable::paper_table1,
    kinematics::dh::DhTable::forward_kinematics,
    kinematics::dh::link_transform,
    kinematics::dh::table1_rotation_eq15_printed,
    kinematics::dh::table1_rotation_eq15_as_products,
    kinematics::dh::table1_rotation_eq15,
    kinematics::dh::zyx_equivalent_of_table1,
    kinematics::dh::table1_joints_for_zyx,
    model::lagrange::mass_matrix_eq22_printed,
    model::lagrange::coriolis_matrix_eq23_printed,
    model::lagrange::mass_matrix,
    model::lagrange::mass_matrix_partials,
    model::lagrange::coriolis_matrix,
    model::lagrange::generalized_torque,
    model::lagrange::kinetic_energy,
    sim::Simulator::new,
    sim::Simulator::step,
    sim::hover_state,
    model::actuator::ThrustCurve::fit_csv,
    model::actuator::ThrustCurve::thrust_n,
    model::actuator::ThrustCurve::command_for_thrust,
    model::actuator::rotor_speed_for_thrust_eq2,
    model::actuator::Motors::set_commands,
    flight::mixer::Mixer::new,
    flight::mixer::Mixer::mix,
    flight::controller::pid::Pid::update,
    flight::controller::Controller::update,
    analysis::autotune::tune_axis,
    analysis::autotune::tune_axes,
    analysis::autotune::predicted_step,
    analysis::metrics::StepMetricsBuilder::push,
    sim::closed_loop::ClosedLoop::new,
    sim::closed_loop::ClosedLoop::step,
    sim::disturbance::Disturbances::add,
    sim::disturbance::Disturbances::at,
    flight::estimator::complementary::ComplementaryFilter::update,
    flight::estimator::complementary::ComplementaryFilter::tilt_from_accel,
    flight::estimator::complementary::time_constant_from_alpha,
    flight::estimator::complementary::alpha_from_time_constant,
    sim::sensors::imu::Imu::sample,
    flight::commander::SquareWave::sign,
    analysis::sysid::identify_first_order,
    analysis::sysid::identify_second_order,
    analysis::sysid::Identified::nrmse,
    model::rig::RigParams::gravity_stiffness_n_m,
    flight::supervisor::Supervisor::update,
    flight::stabilizer::Stabilizer::step,
);
