//! The single-axis rig released from a small roll with the motors off
//! (lesson 16): with its centre of mass below the pivot (d > 0) it swings
//! about φ = 0; above it (d < 0) it falls away, the "highly unstable" case.

use crate::model::newton_euler::{Dynamics, ModelError, StateVector};
use crate::model::params::VehicleParams;
use crate::model::rig::{RigModel, RigParams};
use crate::sim::integrate::Integrator;

/// What [`rig_release`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigRelease {
    /// The last roll φ \[rad\].
    pub final_roll_rad: f64,
    /// The largest |φ| \[rad\].
    pub max_abs_roll_rad: f64,
    /// When |φ| first reached 90° \[s\] (the run stops there), if it did.
    pub fell_at_s: Option<f64>,
}

/// Releases `rig` (with `vehicle`'s motors off) at rest from `phi0_rad` and
/// steps it with RK4 at `dt_s` for `duration_s`; `on_step(t, φ)` is called
/// at t = 0 and after every step. The run stops early when |φ| reaches 90°.
pub fn rig_release(
    vehicle: &VehicleParams,
    rig: &RigParams,
    phi0_rad: f64,
    dt_s: f64,
    duration_s: f64,
    mut on_step: impl FnMut(f64, f64),
) -> Result<RigRelease, ModelError> {
    let model = RigModel {
        vehicle: *vehicle,
        rig: *rig,
    };
    let wrench = model.wrench(&[0.0; 4]);
    let mut x = StateVector::zeros();
    x[6] = phi0_rad;
    let mut out = RigRelease {
        final_roll_rad: phi0_rad,
        max_abs_roll_rad: libm::fabs(phi0_rad),
        fell_at_s: None,
    };
    on_step(0.0, phi0_rad);
    let n = libm::round(duration_s / dt_s);
    let n = if n.is_finite() && n > 0.0 {
        n as u64
    } else {
        0
    };
    for k in 1..=n {
        x = Integrator::Rk4.step(&model, &x, &wrench, dt_s)?;
        let t = k as f64 * dt_s;
        let phi = x[6];
        out.final_roll_rad = phi;
        out.max_abs_roll_rad = out.max_abs_roll_rad.max(libm::fabs(phi));
        on_step(t, phi);
        if libm::fabs(phi) >= core::f64::consts::FRAC_PI_2 {
            out.fell_at_s = Some(t);
            break;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hanging_rig_swings_and_inverted_rig_falls() {
        let v = VehicleParams::default();
        let base = RigParams {
            viscous_friction_n_m_s: 5e-3,
            ..RigParams::for_vehicle(&v)
        };
        let hanging = RigParams {
            com_offset_m: 0.1,
            ..base
        };
        let Ok(r) = rig_release(&v, &hanging, 0.1, 1e-3, 5.0, |_, _| {}) else {
            panic!()
        };
        assert!(
            r.fell_at_s.is_none() && r.max_abs_roll_rad <= 0.1 + 1e-12,
            "{r:?}"
        );
        let inverted = RigParams {
            com_offset_m: -0.1,
            ..base
        };
        let mut n = 0;
        let Ok(r) = rig_release(&v, &inverted, 0.1, 1e-3, 5.0, |_, _| n += 1) else {
            panic!()
        };
        // Growth rate about √(m g |d| / I) ≈ 6.9 rad/s: from 0.1 rad to
        // 1.57 rad in well under a second.
        let Some(t) = r.fell_at_s else {
            panic!("{r:?}")
        };
        assert!(t < 1.0, "{t}");
        assert_eq!(n as f64, (t / 1e-3).round() + 1.0);
    }
}
