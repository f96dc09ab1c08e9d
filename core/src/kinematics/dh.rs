//! Denavit–Hartenberg kinematics (paper §II.B, Table 1, eq. 15).
//!
//! Standard convention: the transform from frame i−1 to frame i is
//! `Rz(θᵢ) · Tz(dᵢ) · Tx(aᵢ) · Rx(αᵢ)`. A revolute joint adds its variable to
//! θᵢ, a prismatic joint to dᵢ.
//!
//! **What Table 1 computes.** With d = a = 0 and α = (−90°, 90°, 0°) the chain
//! is `Rz(q1) Rx(−90°) Rz(q2) Rx(90°) Rz(q3) = Rz(q1) Ry(q2) Rz(q3)`: *ZYZ*
//! Euler angles, not the ZYX of eq. (1). Exactly,
//! `base_from_tool(q1, q2, q3) = R_zyx(φ = −q3, θ = q2 + 90°, ψ = q1) · Ry(−90°)`
//! (see [`zyx_equivalent_of_table1`]): q1 acts as yaw, q2 as pitch offset by
//! 90°, and q3 as roll reversed, about a tool frame turned by −90° about y.
//! The paper's labels "pitch, roll, yaw" do not hold, and the chain's home
//! position q = 0 is the ZYZ gimbal lock.

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Vector3};

use crate::math;

/// Most links a [`DhTable`] holds (fixed, so nothing allocates).
pub const MAX_DH_LINKS: usize = 8;

/// Kind of joint of a DH link.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// The joint variable adds to θ \[rad\].
    Revolute,
    /// The joint variable adds to d \[m\].
    Prismatic,
}

/// One row of a DH table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DhLink {
    /// Offset d along the previous z \[m\] (plus the joint variable if prismatic).
    pub d_m: f64,
    /// Length a along the new x \[m\].
    pub a_m: f64,
    /// Angle θ about the previous z \[rad\] (plus the joint variable if revolute).
    pub theta_rad: f64,
    /// Twist α about the new x \[rad\].
    pub alpha_rad: f64,
    /// Joint kind.
    pub joint: JointKind,
}

/// Why a DH table or query was rejected.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum DhError {
    /// More than [`MAX_DH_LINKS`] links, or none.
    #[error("a DH table needs 1 to {MAX_DH_LINKS} links, got {n_links}")]
    LinkCount {
        /// Links given.
        n_links: usize,
    },
    /// A table entry is NaN or infinite.
    #[error("links[{link_idx}]: every parameter must be finite")]
    NotFinite {
        /// Zero-based link index.
        link_idx: usize,
    },
    /// The number of joint values does not match the number of links.
    #[error("expected {expected} joint values, got {got}")]
    JointCount {
        /// Links in the table.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A joint value is NaN or infinite.
    #[error("q{}: must be finite", joint_idx + 1)]
    JointNotFinite {
        /// Zero-based joint index.
        joint_idx: usize,
    },
}

/// A validated DH table of 1 to [`MAX_DH_LINKS`] links.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DhTable {
    links: [DhLink; MAX_DH_LINKS],
    n_links: usize,
}

const ZERO_LINK: DhLink = DhLink {
    d_m: 0.0,
    a_m: 0.0,
    theta_rad: 0.0,
    alpha_rad: 0.0,
    joint: JointKind::Revolute,
};

impl DhTable {
    /// A table of `links`, validated.
    pub fn new(links: &[DhLink]) -> Result<DhTable, DhError> {
        if links.is_empty() || links.len() > MAX_DH_LINKS {
            return Err(DhError::LinkCount {
                n_links: links.len(),
            });
        }
        let mut table = DhTable {
            links: [ZERO_LINK; MAX_DH_LINKS],
            n_links: links.len(),
        };
        for (link_idx, (slot, link)) in table.links.iter_mut().zip(links).enumerate() {
            if ![link.d_m, link.a_m, link.theta_rad, link.alpha_rad]
                .iter()
                .all(|v| v.is_finite())
            {
                return Err(DhError::NotFinite { link_idx });
            }
            *slot = *link;
        }
        Ok(table)
    }

    /// The paper's Table 1: three revolute joints, d = a = θ₀ = 0,
    /// α = (−90°, 90°, 0°), labelled pitch (q1), roll (q2), yaw (q3).
    pub fn paper_table1() -> DhTable {
        let half_pi = core::f64::consts::FRAC_PI_2;
        let link = |alpha_rad| DhLink {
            alpha_rad,
            ..ZERO_LINK
        };
        let mut links = [ZERO_LINK; MAX_DH_LINKS];
        links[0] = link(-half_pi);
        links[1] = link(half_pi);
        links[2] = link(0.0);
        DhTable { links, n_links: 3 }
    }

    /// The links.
    pub fn links(&self) -> &[DhLink] {
        &self.links[..self.n_links]
    }

    /// Forward kinematics: `frames()[0]` is the base (identity), `frames()[i]`
    /// is `base_from_link_i` for joint values `q` (one per link; rad or m).
    pub fn forward_kinematics(&self, q: &[f64]) -> Result<DhFrames, DhError> {
        if q.len() != self.n_links {
            return Err(DhError::JointCount {
                expected: self.n_links,
                got: q.len(),
            });
        }
        let mut frames = DhFrames {
            frames: [IsometryMatrix3::identity(); MAX_DH_LINKS + 1],
            n_frames: self.n_links + 1,
        };
        for (joint_idx, (link, qi)) in self.links().iter().zip(q).enumerate() {
            if !qi.is_finite() {
                return Err(DhError::JointNotFinite { joint_idx });
            }
            frames.frames[joint_idx + 1] = frames.frames[joint_idx] * link_transform(link, *qi);
        }
        Ok(frames)
    }
}

/// Every link frame of a chain, from [`DhTable::forward_kinematics`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DhFrames {
    frames: [IsometryMatrix3<f64>; MAX_DH_LINKS + 1],
    n_frames: usize,
}

impl DhFrames {
    /// `base_from_link_i` for i = 0 (base) … n.
    pub fn frames(&self) -> &[IsometryMatrix3<f64>] {
        &self.frames[..self.n_frames]
    }

    /// `base_from_tool`, the last frame.
    pub fn base_from_tool(&self) -> IsometryMatrix3<f64> {
        self.frames[self.n_frames - 1]
    }
}

/// `link_{i-1}_from_link_i = Rz(θ) Tz(d) Tx(a) Rx(α)` for the joint value `q`.
pub fn link_transform(link: &DhLink, q: f64) -> IsometryMatrix3<f64> {
    let (theta, d) = match link.joint {
        JointKind::Revolute => (link.theta_rad + q, link.d_m),
        JointKind::Prismatic => (link.theta_rad, link.d_m + q),
    };
    let (st, ct) = math::sin_cos(theta);
    let (sa, ca) = math::sin_cos(link.alpha_rad);
    #[rustfmt::skip]
    let r = Matrix3::new(
        ct, -st * ca, st * sa,
        st, ct * ca,  -ct * sa,
        0.0, sa,      ca,
    );
    let rotation = Rotation3::from_matrix_unchecked(r);
    IsometryMatrix3::from_parts(Translation3::new(link.a_m * ct, link.a_m * st, d), rotation)
}

/// Eq. (15) **as printed**, read literally: products printed as sums
/// (`r11 = C(q1) + C(q2) + C(q3) − S(q1) + S(q3)` …), C = cos, S = sin
/// (the paper's footnote even swaps them). Not a rotation (see tests).
pub fn table1_rotation_eq15_printed(q: &Vector3<f64>) -> Matrix3<f64> {
    let (s1, c1) = math::sin_cos(q.x);
    let (s2, c2) = math::sin_cos(q.y);
    let (s3, c3) = math::sin_cos(q.z);
    #[rustfmt::skip]
    let r = Matrix3::new(
        c1 + c2 + c3 - s1 + s3,  s1 + c2 + c3 + c1 + s3,  -s2 + c3,
        -c1 + c2 + s3 - s1 - c3, -s1 + c2 + s3 + c1 + c3, s2 + s3,
        c1 + s2,                 s1 + s2,                 c2,
    );
    r
}

/// Eq. (15) with each "+" between factors read as a product: this is the
/// **transpose** of what Table 1 computes (`tool_from_base`), see tests.
pub fn table1_rotation_eq15_as_products(q: &Vector3<f64>) -> Matrix3<f64> {
    let (s1, c1) = math::sin_cos(q.x);
    let (s2, c2) = math::sin_cos(q.y);
    let (s3, c3) = math::sin_cos(q.z);
    #[rustfmt::skip]
    let r = Matrix3::new(
        c1 * c2 * c3 - s1 * s3,  s1 * c2 * c3 + c1 * s3,  -s2 * c3,
        -c1 * c2 * s3 - s1 * c3, -s1 * c2 * s3 + c1 * c3, s2 * s3,
        c1 * s2,                 s1 * s2,                 c2,
    );
    r
}

/// Eq. (15) corrected: `base_from_tool` of Table 1, `Rz(q1) Ry(q2) Rz(q3)` (ZYZ).
pub fn table1_rotation_eq15(q: &Vector3<f64>) -> Matrix3<f64> {
    let (s1, c1) = math::sin_cos(q.x);
    let (s2, c2) = math::sin_cos(q.y);
    let (s3, c3) = math::sin_cos(q.z);
    #[rustfmt::skip]
    let r = Matrix3::new(
        c1 * c2 * c3 - s1 * s3, -c1 * c2 * s3 - s1 * c3, c1 * s2,
        s1 * c2 * c3 + c1 * s3, -s1 * c2 * s3 + c1 * c3, s1 * s2,
        -s2 * c3,               s2 * s3,                 c2,
    );
    r
}

/// The ZYX angles (φ, θ, ψ) \[rad\] and the constant tool rotation that
/// reproduce Table 1: `table1_rotation_eq15(q) = R_zyx(φ, θ, ψ) · Ry(−90°)`
/// with φ = −q3, θ = q2 + 90°, ψ = q1. Returns (φ, θ, ψ).
pub fn zyx_equivalent_of_table1(q: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-q.z, q.y + core::f64::consts::FRAC_PI_2, q.x)
}

/// The ZYX angles (φ, θ, ψ) \[rad\] of `table1_rotation_eq15(q) · Ry(+90°)`
/// in the standard range (|θ| ≤ 90°), extracted from the matrix by
/// [`zyx_from_world_from_body`](crate::kinematics::rotation::zyx_from_world_from_body).
/// The same attitude as [`zyx_equivalent_of_table1`], whose θ = q2 + 90°
/// leaves the range for q2 > 0: then this returns the other angle set
/// (φ + 180°, 180° − θ, ψ + 180°), wrapped to (−180°, 180°].
pub fn zyx_of_table1_in_standard_range(q: &Vector3<f64>) -> Vector3<f64> {
    // Ry(+90°), exactly (cos = 0, sin = 1).
    #[rustfmt::skip]
    let ry_plus_90 = Matrix3::new(
        0.0,  0.0, 1.0,
        0.0,  1.0, 0.0,
        -1.0, 0.0, 0.0,
    );
    crate::kinematics::rotation::zyx_from_world_from_body(&(table1_rotation_eq15(q) * ry_plus_90))
}

/// Joint values that make Table 1 reproduce the ZYX attitude `euler` =
/// (φ, θ, ψ) \[rad\] of eq. (1): q = (ψ, θ − 90°, −φ), with
/// `table1_rotation_eq15(q) · Ry(+90°) = R_zyx(φ, θ, ψ)`. The inverse of
/// [`zyx_equivalent_of_table1`].
pub fn table1_joints_for_zyx(euler: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(euler.z, euler.y - core::f64::consts::FRAC_PI_2, -euler.x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::Rng;
    use nalgebra::Matrix4;

    /// The lesson's q = (30°, 20°, 10°): the usual extraction gives
    /// (170°, 70°, −150°), the other set of (−10°, 110°, 30°).
    #[test]
    fn standard_range_angles_of_table1() {
        let q = Vector3::new(30.0_f64, 20.0, 10.0).map(f64::to_radians);
        let e = zyx_of_table1_in_standard_range(&q).map(f64::to_degrees);
        assert!((e - Vector3::new(170.0, 70.0, -150.0)).amax() < 1e-9, "{e}");
        let mut rng = Rng::new(3);
        for _ in 0..100 {
            let q = random_q(&mut rng);
            let e = zyx_of_table1_in_standard_range(&q);
            assert!(e.y.abs() <= core::f64::consts::FRAC_PI_2 + 1e-12);
            let a = crate::kinematics::rotation::world_from_body_eq1(
                &crate::kinematics::rotation::EulerTrig::new(&e),
            );
            let b = crate::kinematics::rotation::world_from_body_eq1(
                &crate::kinematics::rotation::EulerTrig::new(&zyx_equivalent_of_table1(&q)),
            );
            assert!((a - b).amax() < 1e-9);
        }
    }

    fn random_q(rng: &mut Rng) -> Vector3<f64> {
        Vector3::new(
            rng.range(-3.1, 3.1),
            rng.range(-3.1, 3.1),
            rng.range(-3.1, 3.1),
        )
    }

    fn homogeneous_rz(t: f64) -> Matrix4<f64> {
        Rotation3::from_axis_angle(&Vector3::z_axis(), t).to_homogeneous()
    }
    fn homogeneous_rx(t: f64) -> Matrix4<f64> {
        Rotation3::from_axis_angle(&Vector3::x_axis(), t).to_homogeneous()
    }
    fn homogeneous_t(v: Vector3<f64>) -> Matrix4<f64> {
        Translation3::from(v).to_homogeneous()
    }

    #[test]
    fn link_transform_is_rz_tz_tx_rx() {
        let mut rng = Rng::new(10);
        for _ in 0..100 {
            let link = DhLink {
                d_m: rng.range(-1.0, 1.0),
                a_m: rng.range(-1.0, 1.0),
                theta_rad: rng.range(-3.0, 3.0),
                alpha_rad: rng.range(-3.0, 3.0),
                joint: if rng.next_f64() < 0.5 {
                    JointKind::Revolute
                } else {
                    JointKind::Prismatic
                },
            };
            let q = rng.range(-1.0, 1.0);
            let (theta, d) = match link.joint {
                JointKind::Revolute => (link.theta_rad + q, link.d_m),
                JointKind::Prismatic => (link.theta_rad, link.d_m + q),
            };
            let expected = homogeneous_rz(theta)
                * homogeneous_t(Vector3::new(0.0, 0.0, d))
                * homogeneous_t(Vector3::new(link.a_m, 0.0, 0.0))
                * homogeneous_rx(link.alpha_rad);
            // Entries O(1); a few products: a few ulp.
            let err = (link_transform(&link, q).to_homogeneous() - expected).norm();
            assert!(err < 1e-13, "err = {err}");
        }
    }

    #[test]
    fn forward_kinematics_returns_every_frame() {
        let links = [
            DhLink {
                d_m: 0.0,
                a_m: 1.0,
                theta_rad: 0.0,
                alpha_rad: 0.0,
                joint: JointKind::Revolute,
            },
            DhLink {
                d_m: 0.0,
                a_m: 1.0,
                theta_rad: 0.0,
                alpha_rad: 0.0,
                joint: JointKind::Revolute,
            },
        ];
        let Ok(table) = DhTable::new(&links) else {
            panic!("invalid")
        };
        let Ok(f) = table
            .forward_kinematics(&[core::f64::consts::FRAC_PI_2, -core::f64::consts::FRAC_PI_2])
        else {
            panic!("fk failed")
        };
        // A planar two-link arm: elbow at (0, 1), tip at (1, 1).
        assert_eq!(f.frames().len(), 3);
        assert!((f.frames()[1].translation.vector - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-15);
        assert!(
            (f.base_from_tool().translation.vector - Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-15
        );
        assert_eq!(
            table.forward_kinematics(&[0.0]).err(),
            Some(DhError::JointCount {
                expected: 2,
                got: 1
            })
        );
        assert_eq!(
            table.forward_kinematics(&[0.0, f64::NAN]).err(),
            Some(DhError::JointNotFinite { joint_idx: 1 })
        );
        assert_eq!(
            DhTable::new(&[]).err(),
            Some(DhError::LinkCount { n_links: 0 })
        );
    }

    #[test]
    fn table1_is_zyz_and_equals_corrected_eq15() {
        let mut rng = Rng::new(11);
        let table = DhTable::paper_table1();
        for _ in 0..200 {
            let q = random_q(&mut rng);
            let Ok(f) = table.forward_kinematics(q.as_slice()) else {
                panic!("fk failed")
            };
            let engine = f.base_from_tool().rotation.into_inner();
            let zyz = Rotation3::from_axis_angle(&Vector3::z_axis(), q.x)
                * Rotation3::from_axis_angle(&Vector3::y_axis(), q.y)
                * Rotation3::from_axis_angle(&Vector3::z_axis(), q.z);
            // Products of three rotations: a few ulp.
            assert!((engine - zyz.matrix()).norm() < 1e-13);
            assert!((table1_rotation_eq15(&q) - engine).norm() < 1e-13);
            // The printed entries, read as products, are the transpose.
            assert!((table1_rotation_eq15_as_products(&q) - engine.transpose()).norm() < 1e-13);
        }
    }

    #[test]
    fn table1_relation_to_zyx_on_random_angles() {
        let mut rng = Rng::new(12);
        let ry_minus_90 =
            Rotation3::from_axis_angle(&Vector3::y_axis(), -core::f64::consts::FRAC_PI_2);
        for _ in 0..200 {
            let q = random_q(&mut rng);
            let e = zyx_equivalent_of_table1(&q);
            let zyx = Rotation3::from_euler_angles(e.x, e.y, e.z) * ry_minus_90;
            assert!((table1_rotation_eq15(&q) - zyx.matrix()).norm() < 1e-13);
            // And back: Table 1 driven by q(φ, θ, ψ), times Ry(+90°), is eq. (1).
            let q_back = table1_joints_for_zyx(&e);
            assert!((q_back - q).norm() < 1e-15);
            let ry_plus_90 = ry_minus_90.inverse();
            assert!(
                (table1_rotation_eq15(&q_back) * ry_plus_90.matrix()
                    - Rotation3::from_euler_angles(e.x, e.y, e.z).matrix())
                .norm()
                    < 1e-13
            );
            // Reading the labels literally (q1 = pitch θ, q2 = roll φ, q3 = yaw ψ) is wrong.
            let literal = Rotation3::from_euler_angles(q.y, q.x, q.z);
            assert!((table1_rotation_eq15(&q) - literal.matrix()).norm() > 1e-3);
        }
    }

    #[test]
    fn eq15_as_printed_is_not_a_rotation() {
        let mut rng = Rng::new(13);
        let mut worst = 0.0_f64;
        for _ in 0..50 {
            let r = table1_rotation_eq15_printed(&random_q(&mut rng));
            worst = worst.max((r.transpose() * r - Matrix3::identity()).norm());
        }
        // Errors of order 1: the sums are not products.
        assert!(worst > 1.0, "worst = {worst}");
    }
}
