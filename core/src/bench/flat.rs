//! A flat reference RK4 of the Newton–Euler model, for the benchmark only:
//! the yardstick the core's [`crate::sim::Simulator`] is measured against
//! (`quadlab bench` prints `newton-euler-rk4-flat` and the core's ratio).
//!
//! This is **not a second model**: nothing but the bench calls it, and its
//! test proves it computes what [`crate::model::newton_euler::NewtonEuler`]
//! computes (to 1e-12 over a batch). It is what a hand-written f64 RK4 of
//! the 12-state model looks like with no abstraction at all: plain arrays,
//! one derivative function, no error values, no checks beyond the Euler
//! singularity, the equations of eqs. (1), (4), (10), (13) and (24) written
//! out inline (their named functions live in the model; these are copies of
//! the arithmetic, kept in the same operation order).

use crate::model::params::VehicleParams;
use crate::sim::hover_state;

use super::{BATCH_STEPS, SWITCH_EVERY};

/// The constants the flat derivative reads.
#[derive(Clone, Copy, Debug)]
struct Constants {
    mass_kg: f64,
    gravity_m_s2: f64,
    linear_drag: f64,
    inertia_kg_m2: [f64; 3],
    /// Row-major mixer: `[thrust, τx, τy, τz] = mixer · ω²`.
    mixer: [[f64; 4]; 4],
}

/// The flat counterpart of [`super::Workload`] for `newton-euler-rk4`: the
/// same vehicle, start, inputs and step.
#[derive(Clone, Copy, Debug)]
pub struct FlatWorkload {
    c: Constants,
    x0: [f64; 12],
    inputs: [[f64; 4]; 2],
    dt_s: f64,
}

/// Force along body z and body torque: `[f, τx, τy, τz]`.
#[inline(always)]
fn wrench(c: &Constants, w: &[f64; 4]) -> [f64; 4] {
    let w2 = [w[0] * w[0], w[1] * w[1], w[2] * w[2], w[3] * w[3]];
    let mut f = [0.0; 4];
    for (i, row) in c.mixer.iter().enumerate() {
        // Column by column, as nalgebra's matrix–vector product adds them.
        f[i] = row[0] * w2[0] + row[1] * w2[1] + row[2] * w2[2] + row[3] * w2[3];
    }
    f
}

#[inline(always)]
fn derivative(c: &Constants, x: &[f64; 12], f: &[f64; 4]) -> Option<[f64; 12]> {
    let (sf, cf) = libm::sincos(x[6]);
    let (st, ct) = libm::sincos(x[7]);
    let (ss, cs) = libm::sincos(x[8]);
    if (if ct < 0.0 { -ct } else { ct }) < 1e-6 {
        return None;
    }
    let (p, q, r) = (x[9], x[10], x[11]);
    // R's third column of eq. (1) times the thrust (along body z).
    let fw = [
        (cs * st * cf + ss * sf) * f[0],
        (ss * st * cf - cs * sf) * f[0],
        ct * cf * f[0],
    ];
    let kd = -c.linear_drag;
    let m = c.mass_kg;
    let sec = 1.0 / ct;
    let a = q * sf + r * cf;
    let [ix, iy, iz] = c.inertia_kg_m2;
    let (lx, ly, lz) = (ix * p, iy * q, iz * r);
    Some([
        x[3],
        x[4],
        x[5],
        (fw[0] + kd * x[3]) / m - 0.0,
        (fw[1] + kd * x[4]) / m - 0.0,
        (fw[2] + kd * x[5]) / m - c.gravity_m_s2,
        p + a * st * sec,
        q * cf - r * sf,
        a * sec,
        (f[1] - (q * lz - r * ly)) / ix,
        (f[2] - (r * lx - p * lz)) / iy,
        (f[3] - (p * ly - q * lx)) / iz,
    ])
}

#[inline(always)]
fn axpy(x: &[f64; 12], k: &[f64; 12], h: f64) -> [f64; 12] {
    let mut out = [0.0; 12];
    for i in 0..12 {
        out[i] = x[i] + k[i] * h;
    }
    out
}

/// One flat RK4 step of `h` \[s\]; `None` at the Euler singularity.
#[inline(always)]
fn rk4(c: &Constants, x: &[f64; 12], f: &[f64; 4], h: f64) -> Option<[f64; 12]> {
    let k1 = derivative(c, x, f)?;
    let k2 = derivative(c, &axpy(x, &k1, 0.5 * h), f)?;
    let k3 = derivative(c, &axpy(x, &k2, 0.5 * h), f)?;
    let k4 = derivative(c, &axpy(x, &k3, h), f)?;
    let mut out = [0.0; 12];
    let h6 = h / 6.0;
    for i in 0..12 {
        out[i] = x[i] + (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * h6;
    }
    Some(out)
}

impl FlatWorkload {
    /// The `newton-euler-rk4` workload's vehicle, start and inputs.
    pub fn new() -> FlatWorkload {
        let params = VehicleParams::default();
        let mut s0 = hover_state(&params, nalgebra::Vector3::zeros());
        s0.body_rates = nalgebra::Vector3::new(0.01, -0.02, 0.03);
        let hover = params.hover_rotor_speed_rad_s();
        let m = params.mixer();
        let i = params.inertia_kg_m2();
        let c = Constants {
            mass_kg: params.mass_kg(),
            gravity_m_s2: params.gravity_m_s2(),
            linear_drag: params.linear_drag(),
            inertia_kg_m2: [i.x, i.y, i.z],
            mixer: core::array::from_fn(|r| core::array::from_fn(|k| m[(r, k)])),
        };
        let (p, v, e, w) = (s0.position, s0.velocity, s0.euler, s0.body_rates);
        FlatWorkload {
            c,
            x0: [p.x, p.y, p.z, v.x, v.y, v.z, e.x, e.y, e.z, w.x, w.y, w.z],
            inputs: [
                [hover * 1.001, hover, hover * 0.999, hover],
                [hover * 0.999, hover, hover * 1.001, hover],
            ],
            dt_s: 1e-3,
        }
    }

    /// One batch of [`BATCH_STEPS`] steps; the final state, `None` if the
    /// run reached the Euler singularity (it does not).
    pub fn run_batch_state(&self) -> Option<[f64; 12]> {
        let mut x = self.x0;
        let mut f = [0.0; 4];
        for i in 0..BATCH_STEPS {
            if i % SWITCH_EVERY == 0 {
                f = wrench(&self.c, &self.inputs[(i / SWITCH_EVERY % 2) as usize]);
            }
            x = rk4(&self.c, &x, &f, self.dt_s)?;
        }
        Some(x)
    }

    /// One batch; the final roll \[rad\] (for a black box), like
    /// [`super::Workload::run_batch`].
    pub fn run_batch(&self) -> Option<f64> {
        self.run_batch_state().map(|x| x[6])
    }
}

impl Default for FlatWorkload {
    fn default() -> Self {
        FlatWorkload::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::Workload;
    use crate::sim::ModelKind;
    use crate::sim::integrate::Integrator;

    #[test]
    fn flat_rk4_agrees_with_the_core_model_to_1e_12() {
        let Some(Ok(core)) = Workload::named("newton-euler-rk4") else {
            panic!("workload")
        };
        let Some(flat) = FlatWorkload::new().run_batch_state() else {
            panic!("flat")
        };
        let mut sim = core.start;
        for i in 0..BATCH_STEPS {
            if i % SWITCH_EVERY == 0 {
                assert!(
                    sim.set_rotor_speeds(core.inputs[(i / SWITCH_EVERY % 2) as usize])
                        .is_ok()
                );
            }
            assert!(sim.step().is_ok());
        }
        let x = sim.state_vector();
        let worst = (0..12).map(|i| (x[i] - flat[i]).abs()).fold(0.0, f64::max);
        // The same arithmetic in the same order: any difference is rounding,
        // far below 1e-12 over 10 s.
        assert!(worst < 1e-12, "flat vs core: {worst:e}");
        // Not vacuous: the batch really rolled and moved.
        assert!(x[6].abs() > 1e-4 && x[9].abs() > 1e-4, "{x}");
        // And the workload is the one named, on the Newton–Euler model.
        assert_eq!(
            super::super::WORKLOADS[0],
            ("newton-euler-rk4", ModelKind::NewtonEuler, Integrator::Rk4)
        );
    }
}
