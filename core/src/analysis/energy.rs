//! Energy bookkeeping along a run (lesson 8): the translational and
//! rotational kinetic energies, the potential energy, and the work done
//! against the linear drag of eq. (4), so that E(0) − E(t) can be checked
//! against ∫ k_d |v|² dt.

use nalgebra::Vector3;

use crate::kinematics::euler_rates::euler_rates_from_body_rates;
use crate::kinematics::rotation::EulerTrig;
use crate::model::lagrange::{kinetic_energy, mass_matrix};
use crate::model::params::VehicleParams;
use crate::model::state::State;
use crate::sim::{SimError, Simulator};

/// The energies of one state \[J\].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energies {
    /// ½ m |v|² \[J\].
    pub translational_j: f64,
    /// m g z \[J\] (zero at z = 0).
    pub potential_j: f64,
    /// ½ η̇ᵀ M(η) η̇ with the derived M = Wᵀ I W \[J\].
    pub rotational_j: f64,
}

impl Energies {
    /// E = translational + potential + rotational \[J\].
    pub fn total_j(&self) -> f64 {
        self.translational_j + self.potential_j + self.rotational_j
    }
}

/// The energies of `state` for `params`' vehicle; the rotational part is
/// ½ η̇ᵀ M η̇ with η̇ = W⁻¹ ω (eq. 24 corrected) and M of
/// [`mass_matrix`], or ½ ωᵀ I ω at the Euler-angle singularity (the same
/// number where both exist).
pub fn energies_of(params: &VehicleParams, state: &State) -> Energies {
    let inertia = params.inertia_kg_m2();
    let rotational_j =
        match euler_rates_from_body_rates(&EulerTrig::new(&state.euler), &state.body_rates) {
            Ok(eta_dot) => kinetic_energy(&mass_matrix(&inertia, &state.euler), &eta_dot),
            Err(_) => {
                0.5 * state
                    .body_rates
                    .dot(&inertia.component_mul(&state.body_rates))
            }
        };
    Energies {
        translational_j: 0.5 * params.mass_kg() * state.velocity.norm_squared(),
        potential_j: params.mass_kg() * params.gravity_m_s2() * state.position.z,
        rotational_j,
    }
}

/// Power taken by the linear drag of eq. (4), −F_D · v = k_d |v|² \[W\].
pub fn drag_power_w(linear_drag_kg_s: f64, velocity_m_s: &Vector3<f64>) -> f64 {
    linear_drag_kg_s * velocity_m_s.norm_squared()
}

/// What [`energy_audit`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergyAudit {
    /// At the start.
    pub initial: Energies,
    /// At the last step.
    pub last: Energies,
    /// The time of the last step \[s\].
    pub last_time_s: f64,
    /// Work done against drag, ∫ k_d |v|² dt by the trapezoid rule over the
    /// steps \[J\].
    pub drag_work_j: f64,
    /// Why the run stopped early, if it did.
    pub stopped: Option<SimError>,
}

/// Steps `sim` (a run of `params`' vehicle) for `duration_s`, accounting
/// the energies and the drag work; `on_sample(t, energies, drag_work)` is
/// called at t = 0 and after every `every`-th step (`every` ≥ 1).
pub fn energy_audit(
    sim: &mut Simulator,
    params: &VehicleParams,
    duration_s: f64,
    every: u64,
    mut on_sample: impl FnMut(f64, &Energies, f64),
) -> EnergyAudit {
    let kd = params.linear_drag();
    let initial = energies_of(params, &sim.state());
    let mut audit = EnergyAudit {
        initial,
        last: initial,
        last_time_s: sim.time_s(),
        drag_work_j: 0.0,
        stopped: None,
    };
    on_sample(sim.time_s(), &initial, 0.0);
    let n = libm::round(duration_s / sim.dt_s());
    let n = if n.is_finite() && n > 0.0 {
        n as u64
    } else {
        0
    };
    let every = every.max(1);
    let mut prev_power = drag_power_w(kd, &sim.state().velocity);
    for k in 1..=n {
        if let Err(e) = sim.step() {
            audit.stopped = Some(e);
            break;
        }
        let st = sim.state();
        let power = drag_power_w(kd, &st.velocity);
        audit.drag_work_j += 0.5 * (prev_power + power) * sim.dt_s();
        prev_power = power;
        audit.last = energies_of(params, &st);
        audit.last_time_s = sim.time_s();
        if k % every == 0 {
            on_sample(sim.time_s(), &audit.last, audit.drag_work_j);
        }
    }
    audit
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::ModelKind;
    use crate::sim::integrate::Integrator;

    /// A vehicle thrown up and spinning with the rotors off: the energy it
    /// loses is the work done against drag, and the rotational energy
    /// (no torque) stays.
    #[test]
    fn energy_lost_is_drag_work() {
        let p = VehicleParams::default();
        let mut s0 = State::at_rest(Vector3::zeros(), 0.0);
        s0.velocity = Vector3::new(0.0, 0.0, 4.0);
        s0.body_rates = Vector3::new(3.0, 0.0, 0.0);
        let Ok(mut sim) = Simulator::new(ModelKind::Lagrange.build(p), Integrator::Rk4, 1e-3, &s0)
        else {
            panic!()
        };
        let mut samples = 0;
        let a = energy_audit(&mut sim, &p, 1.5, 10, |_, _, _| samples += 1);
        assert_eq!(samples, 151);
        assert!(a.stopped.is_none());
        let lost = a.initial.total_j() - a.last.total_j();
        assert!(a.drag_work_j > 0.1, "{a:?}");
        assert!((lost - a.drag_work_j).abs() < 1e-4 * a.drag_work_j, "{a:?}");
        assert!(
            (a.last.rotational_j - a.initial.rotational_j).abs() < 1e-9,
            "{a:?}"
        );
        // ½ ωᵀ I ω at level attitude: ½ Ixx p².
        assert!((a.initial.rotational_j - 0.5 * 4.856e-3 * 9.0).abs() < 1e-12);
        assert_eq!(drag_power_w(0.25, &Vector3::new(0.0, 2.0, 0.0)), 1.0);
    }
}
