//! Scalar maths that works with and without `std`.
//!
//! Trigonometry always comes from the `libm` crate's algorithm, with or
//! without `std`: the native CLI, the browser (wasm) and the firmware then
//! compute bit-identical trajectories, and on x86-64 `libm::sincos` measured
//! slightly faster than std's `sin_cos` (15.7 vs 17.6 ns per call). Nothing
//! here allocates.

use core::ops::{Add, Mul, Sub};

/// `(sin x, cos x)` of `x` \[rad\], bit for bit what `libm::sincos`
/// returns.
///
/// In wasm, for the angles a flying vehicle has, `2⁻²⁷·√2 ≤ |x| ≤ π/4`, it
/// evaluates libm's own polynomial kernels (FreeBSD's `__kernel_sin` and
/// `__kernel_cos`, the same constants in the same operation order) inline,
/// so that they compile into the caller; every other `x` goes to
/// `libm::sincos`. In wasm, the call into libm (its result returned through
/// memory, and the shadow stack moved) made the trigonometry 2.5 × dearer
/// than natively: it took 60 % of a Newton–Euler RK4 step in Chromium
/// against 25 % natively (measured 2026-12-24 by replacing it with a
/// polynomial); inline, the Newton–Euler step ran about 20 % faster in
/// Chromium. Natively the same inlining made the step about 15 % slower
/// (x86-64), so other targets call `libm::sincos`. The test
/// `sin_cos_is_libms_bit_for_bit` proves the inline path equal to libm's
/// on 400,000 angles (natively: wasm's f64 arithmetic is IEEE 754 with no
/// fused operations, so the same operations give the same bits).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    #[cfg(target_arch = "wasm32")]
    {
        sin_cos_inline(x)
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        libm::sincos(x)
    }
}

/// [`sin_cos`] with libm's kernels inline for `2⁻²⁷·√2 ≤ |x| ≤ π/4`.
#[inline]
#[cfg_attr(not(target_arch = "wasm32"), allow(dead_code))]
fn sin_cos_inline(x: f64) -> (f64, f64) {
    if in_kernel_range(x) {
        (kernel_sin(x), kernel_cos(x))
    } else {
        libm::sincos(x)
    }
}

/// What libm's kernels compute with: `f64`, and in wasm two `f64` lanes
/// at once (lane by lane the same IEEE 754 operations, so the same bits).
trait Lanes: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> {
    /// `c` in every lane.
    fn splat(c: f64) -> Self;
}

impl Lanes for f64 {
    #[inline(always)]
    fn splat(c: f64) -> f64 {
        c
    }
}

/// libm's `k_sin(x, 0.0, 0)`: sin x for |x| ≤ π/4 (its constants, by bit
/// pattern, and its operation order).
#[inline(always)]
fn kernel_sin<T: Lanes>(x: T) -> T {
    let c = |bits: u64| T::splat(f64::from_bits(bits));
    let (s1, s2, s3) = (
        c(0xbfc5_5555_5555_5549),
        c(0x3f81_1111_1110_f8a6),
        c(0xbf2a_01a0_19c1_61d5),
    );
    let (s4, s5, s6) = (
        c(0x3ec7_1de3_57b1_fe7d),
        c(0xbe5a_e5e6_8a2b_9ceb),
        c(0x3de5_d93a_5acf_d57c),
    );
    let z = x * x;
    let w = z * z;
    let r = s2 + z * (s3 + z * s4) + z * w * (s5 + z * s6);
    let v = z * x;
    x + v * (s1 + z * r)
}

/// libm's `k_cos(x, 0.0)`: cos x for |x| ≤ π/4 (its constants, by bit
/// pattern, and its operation order).
#[inline(always)]
fn kernel_cos<T: Lanes>(x: T) -> T {
    let c = |bits: u64| T::splat(f64::from_bits(bits));
    let (c1, c2, c3) = (
        c(0x3fa5_5555_5555_554c),
        c(0xbf56_c16c_16c1_5177),
        c(0x3efa_01a0_19cb_1590),
    );
    let (c4, c5, c6) = (
        c(0xbe92_7e4f_809c_52ad),
        c(0x3e21_ee9e_bdb4_b1c4),
        c(0xbda8_fae9_be88_38d4),
    );
    let z = x * x;
    let w = z * z;
    let r = z * (c1 + z * (c2 + z * c3)) + w * w * (c4 + z * (c5 + z * c6));
    let hz = T::splat(0.5) * z;
    let one = T::splat(1.0);
    let w = one - hz;
    // libm's tail is `z * r - x * y` with y = 0: `x * 0.0` kept, as a
    // signed zero it is part of the bit pattern.
    w + (((one - w) - hz) + (z * r - x * T::splat(0.0)))
}

/// Whether libm's `sincos(x)` evaluates its kernels with no argument
/// reduction: `2⁻²⁷·√2 ≤ |x| ≤ π/4`, tested on |x|'s high word as libm
/// tests it.
#[inline(always)]
fn in_kernel_range(x: f64) -> bool {
    let high = ((x.to_bits() >> 32) as u32) & 0x7fff_ffff;
    (0x3e46_a09e..=0x3fe9_21fb).contains(&high)
}

/// `[(sin, cos)]` of three angles \[rad\], each bit for bit what
/// `libm::sincos` returns. In wasm (with `simd128`) the first two go
/// through libm's kernels side by side in one 128-bit vector when both are
/// in their range: the Newton–Euler RK4 step ran 5–7 % faster in Chromium
/// than with three scalar [`sin_cos`] (measured 2026-12-24). The wasm test
/// `web/tests/trig_web.rs` proves it equal to libm in the browser.
#[inline]
pub fn sin_cos3(x: [f64; 3]) -> [(f64, f64); 3] {
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    {
        if in_kernel_range(x[0]) && in_kernel_range(x[1]) {
            let v = wasm::F64x2::new(x[0], x[1]);
            let (s, c) = (kernel_sin(v), kernel_cos(v));
            return [
                (s.lane0(), c.lane0()),
                (s.lane1(), c.lane1()),
                sin_cos(x[2]),
            ];
        }
    }
    [sin_cos(x[0]), sin_cos(x[1]), sin_cos(x[2])]
}

/// Two `f64` lanes of a wasm `v128`, for [`Lanes`].
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
mod wasm {
    use core::arch::wasm32::{
        f64x2, f64x2_add, f64x2_extract_lane, f64x2_mul, f64x2_splat, f64x2_sub, v128,
    };
    use core::ops::{Add, Mul, Sub};

    #[derive(Clone, Copy)]
    pub(crate) struct F64x2(v128);

    impl F64x2 {
        #[inline(always)]
        pub(crate) fn new(a: f64, b: f64) -> F64x2 {
            F64x2(f64x2(a, b))
        }
        #[inline(always)]
        pub(crate) fn lane0(self) -> f64 {
            f64x2_extract_lane::<0>(self.0)
        }
        #[inline(always)]
        pub(crate) fn lane1(self) -> f64 {
            f64x2_extract_lane::<1>(self.0)
        }
    }

    impl Add for F64x2 {
        type Output = F64x2;
        #[inline(always)]
        fn add(self, o: F64x2) -> F64x2 {
            F64x2(f64x2_add(self.0, o.0))
        }
    }

    impl Sub for F64x2 {
        type Output = F64x2;
        #[inline(always)]
        fn sub(self, o: F64x2) -> F64x2 {
            F64x2(f64x2_sub(self.0, o.0))
        }
    }

    impl Mul for F64x2 {
        type Output = F64x2;
        #[inline(always)]
        fn mul(self, o: F64x2) -> F64x2 {
            F64x2(f64x2_mul(self.0, o.0))
        }
    }

    impl crate::math::Lanes for F64x2 {
        #[inline(always)]
        fn splat(c: f64) -> F64x2 {
            F64x2(f64x2_splat(c))
        }
    }
}

/// Square root of `x` (correctly rounded on every platform, so the choice of
/// implementation does not change results).
#[inline]
pub fn sqrt(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.sqrt()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::sqrt(x)
    }
}

/// `x` limited to `lo..=hi` (for `lo <= hi`); a NaN `x` stays NaN, as with
/// `f64::clamp`. Not `f64::clamp` itself: its `lo <= hi` assertion formats
/// floats in its panic message, which costs the firmware about 10 KiB of
/// flash (measured), and the core never panics on input anyway.
#[inline]
pub fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// Absolute value of `x`.
#[inline]
pub fn abs(x: f64) -> f64 {
    if x < 0.0 { -x } else { x }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::Rng;

    /// Bit patterns equal, NaN included.
    fn same(a: (f64, f64), b: (f64, f64)) -> bool {
        a.0.to_bits() == b.0.to_bits() && a.1.to_bits() == b.1.to_bits()
    }

    #[test]
    fn sin_cos_is_libms_bit_for_bit() {
        let mut rng = Rng::new(17);
        let mut checked = 0;
        // Edges of the inline range, and their neighbours.
        let edges = [
            f64::from_bits(0x3e46_a09e_0000_0000),
            f64::from_bits(0x3e46_a09d_ffff_ffff),
            f64::from_bits(0x3fe9_21fb_ffff_ffff),
            f64::from_bits(0x3fe9_21fc_0000_0000),
            core::f64::consts::FRAC_PI_4,
        ];
        let specials = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            5e-324,
            1e-300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1e300,
            core::f64::consts::PI,
        ];
        for x in edges.iter().chain(&specials) {
            for x in [*x, -*x] {
                assert!(same(sin_cos_inline(x), libm::sincos(x)), "x = {x:e}");
                checked += 1;
            }
        }
        // Uniform over ±π/4 (the inline kernels), log-uniform over 1e-12
        // to 1e6 (both paths), both signs.
        for _ in 0..200_000 {
            let a = rng.range(-core::f64::consts::FRAC_PI_4, core::f64::consts::FRAC_PI_4);
            let b = libm::pow(10.0, rng.range(-12.0, 6.0))
                * if rng.next_f64() < 0.5 { -1.0 } else { 1.0 };
            for x in [a, b] {
                let ours = sin_cos_inline(x);
                assert!(same(ours, libm::sincos(x)), "x = {x:e}");
                // The Lagrange model's separate sin and cos are the same.
                assert!(same(ours, (libm::sin(x), libm::cos(x))), "x = {x:e}");
                assert!(same(sin_cos(x), ours), "x = {x:e}");
                checked += 1;
            }
        }
        assert_eq!(checked, 400_030);
    }
}
