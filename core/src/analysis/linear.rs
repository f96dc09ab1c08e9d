//! Structure of the linear model about hover ([`Linearization`], from
//! [`crate::analysis::autotune::linearize`]): how many directions the four
//! inputs push directly, which states they can reach (controllability), and
//! how many states they can hold still (the trim family).
//!
//! State δx = [x, y, z \[m\], vx, vy, vz \[m/s\], φ, θ, ψ \[rad\], p, q, r
//! \[rad/s\]], input δu = [T \[N\], τx, τy, τz \[N m\]]. Ranks are counted by
//! Gaussian elimination with full pivoting: a pivot counts if it is larger
//! than [`RANK_RELATIVE_TOLERANCE`] times the largest entry.

use nalgebra::SMatrix;

use crate::analysis::autotune::Linearization;

/// Number of states of the linear model.
pub const N_STATES: usize = 12;
/// Number of inputs of the linear model.
pub const N_INPUTS: usize = 4;

/// Relative size below which a pivot counts as zero in [`rank`] (the
/// hover model's entries span about 1 to 2·10³, far above it).
pub const RANK_RELATIVE_TOLERANCE: f64 = 1e-9;

/// The rank of `m`: the number of pivots of Gaussian elimination with full
/// pivoting larger than [`RANK_RELATIVE_TOLERANCE`] times the largest |entry|
/// (0 for a zero or non-finite matrix).
pub fn rank<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> usize {
    let mut a = *m;
    let largest = a.amax();
    if !(largest.is_finite() && largest > 0.0) {
        return 0;
    }
    let tol = RANK_RELATIVE_TOLERANCE * largest;
    let mut rank = 0;
    while rank < R.min(C) {
        // Largest remaining entry.
        let (mut pr, mut pc, mut best) = (rank, rank, 0.0);
        for i in rank..R {
            for j in rank..C {
                if a[(i, j)].abs() > best {
                    (pr, pc, best) = (i, j, a[(i, j)].abs());
                }
            }
        }
        if best <= tol {
            break;
        }
        a.swap_rows(rank, pr);
        a.swap_columns(rank, pc);
        for i in rank + 1..R {
            let f = a[(i, rank)] / a[(rank, rank)];
            for j in rank..C {
                a[(i, j)] -= f * a[(rank, j)];
            }
        }
        rank += 1;
    }
    rank
}

/// The controllability matrix [B AB A²B … A¹¹B] (12 × 48) of `lin`.
pub fn controllability_matrix(lin: &Linearization) -> SMatrix<f64, N_STATES, 48> {
    let mut c = SMatrix::<f64, N_STATES, 48>::zeros();
    let mut block = lin.b;
    for k in 0..N_STATES {
        c.fixed_view_mut::<N_STATES, N_INPUTS>(0, N_INPUTS * k)
            .copy_from(&block);
        block = lin.a * block;
    }
    c
}

/// The rank of [`controllability_matrix`]: 12 when every state can be
/// steered anywhere by the four inputs (Kalman's rank test).
pub fn controllability_rank(lin: &Linearization) -> usize {
    rank(&controllability_matrix(lin))
}

/// The rank of B: how many independent directions of ẋ the inputs push
/// directly (4 for a quadcopter: vz, p, q, r; vx and vy only through a tilt).
pub fn input_rank(lin: &Linearization) -> usize {
    rank(&lin.b)
}

/// The dimension of the family of trims (δx, δu) with ẋ = A δx + B δu = 0,
/// that is 16 − rank [A B]: how many coordinates the vehicle can hold at
/// chosen constant values (4 at hover: x, y, z and ψ; never a roll or pitch
/// angle, which would accelerate it sideways).
pub fn trim_family_dimension(lin: &Linearization) -> usize {
    let mut ab = SMatrix::<f64, N_STATES, 16>::zeros();
    ab.fixed_view_mut::<N_STATES, N_STATES>(0, 0)
        .copy_from(&lin.a);
    ab.fixed_view_mut::<N_STATES, N_INPUTS>(0, N_STATES)
        .copy_from(&lin.b);
    N_STATES + N_INPUTS - rank(&ab)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::autotune::linearize;
    use crate::model::actuator::ThrustCurve;
    use crate::model::newton_euler::{Dynamics, NewtonEuler};
    use crate::model::params::{VehicleParams, VehiclePreset};
    use crate::sim::hover_state;
    use nalgebra::{Matrix3, Vector3};

    fn hover() -> (VehicleParams, Linearization) {
        let params = VehicleParams::new(VehiclePreset::PaperEq9.spec()).unwrap();
        let plant = NewtonEuler::new(params);
        let x0 = plant
            .vector_from_state(&hover_state(&params, Vector3::new(0.0, 0.0, 1.0)))
            .unwrap();
        let lin = linearize(&plant, &params, ThrustCurve::example(), &x0).unwrap();
        (params, lin)
    }

    #[test]
    fn rank_of_small_matrices() {
        assert_eq!(rank(&Matrix3::<f64>::identity()), 3);
        assert_eq!(rank(&Matrix3::<f64>::zeros()), 0);
        // Third row = first + second.
        let m = Matrix3::new(1.0, 2.0, 3.0, 0.0, 1.0, 4.0, 1.0, 3.0, 7.0);
        assert_eq!(rank(&m), 2);
        let tiny = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1e-12, 0.0, 0.0, 0.0, 0.0);
        assert_eq!(rank(&tiny), 1, "a pivot 1e-12 of the largest is zero");
    }

    #[test]
    fn the_hover_model_is_four_double_integrator_chains() {
        let (params, lin) = hover();
        // B: thrust → vz by 1/m, torques → rates by 1/I (1e-6 relative: the
        // central differences of the Jacobian).
        let inertia = params.inertia_kg_m2();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * b.abs().max(1.0);
        assert!(
            close(lin.b[(5, 0)], 1.0 / params.mass_kg()),
            "{}",
            lin.b[(5, 0)]
        );
        assert!(close(lin.b[(9, 1)], 1.0 / inertia.x));
        assert!(close(lin.b[(10, 2)], 1.0 / inertia.y));
        assert!(close(lin.b[(11, 3)], 1.0 / inertia.z));
        // A: tilt → sideways acceleration by ±g (z up, θ > 0 tips thrust forward).
        let g = params.gravity_m_s2();
        assert!(close(lin.a[(3, 7)], g), "{}", lin.a[(3, 7)]);
        assert!(close(lin.a[(4, 6)], -g), "{}", lin.a[(4, 6)]);
        assert_eq!(input_rank(&lin), 4);
        assert_eq!(controllability_rank(&lin), 12);
        assert_eq!(trim_family_dimension(&lin), 4);
    }

    #[test]
    fn without_roll_torque_the_roll_chain_is_lost() {
        let (_, mut lin) = hover();
        lin.b.set_column(1, &nalgebra::SVector::<f64, 12>::zeros());
        // φ, p, and through them vy and y: four states no input reaches.
        assert_eq!(input_rank(&lin), 3);
        assert_eq!(controllability_rank(&lin), 8);
    }
}
