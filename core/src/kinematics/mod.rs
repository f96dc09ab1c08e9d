//! Kinematics: how frames relate, with no masses or forces. The [`rotation`]
//! of eq. (1) (the one place attitude becomes a rotation), the Euler-angle
//! rate maps of eqs. (14) and (24) in [`euler_rates`], and the
//! Denavit–Hartenberg engine of Table 1 and eq. (15) in [`dh`].

pub mod dh;
pub mod euler_rates;
pub mod rotation;
