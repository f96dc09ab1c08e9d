//! The core's sines and cosines in wasm are libm's, bit for bit.
//!
//! In wasm, `EulerTrig::new` (every model's trigonometry) evaluates libm's
//! polynomial kernels inline, and for φ and θ side by side in one 128-bit
//! vector (`core/src/math.rs`); natively it calls `libm::sincos`. The
//! host's test proves the scalar kernels; this one runs the wasm code paths
//! in the browser, so that the browser's trajectories stay the CLI's byte
//! for byte.

#![cfg(target_arch = "wasm32")]
// Test code: a failed check should stop the test loudly.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use nalgebra::Vector3;
use quadlab_core::kinematics::rotation::EulerTrig;
use wasm_bindgen_test::{console_log, wasm_bindgen_test, wasm_bindgen_test_configure};

wasm_bindgen_test_configure!(run_in_browser);

/// A xorshift generator: uniform in [0, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// An angle [rad]: mostly within ±π/4 (the inline kernels), else
    /// log-uniform from 1e-12 to 1e4 of either sign (libm's own paths), or
    /// a special value.
    fn angle(&mut self) -> f64 {
        let pick = self.next();
        let sign = if self.next() < 0.5 { -1.0 } else { 1.0 };
        if pick < 0.7 {
            (self.next() * 2.0 - 1.0) * core::f64::consts::FRAC_PI_4
        } else if pick < 0.98 {
            sign * libm::pow(10.0, self.next() * 16.0 - 12.0)
        } else {
            let specials = [0.0, 1e-300, f64::NAN, f64::INFINITY, 1e300];
            sign * specials[(self.next() * specials.len() as f64) as usize % specials.len()]
        }
    }
}

#[wasm_bindgen_test]
fn euler_trig_in_wasm_is_libms_bit_for_bit() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let n = 100_000;
    for _ in 0..n {
        let euler = Vector3::new(rng.angle(), rng.angle(), rng.angle());
        let t = EulerTrig::new(&euler);
        let got = [
            (t.s_phi, t.c_phi),
            (t.s_theta, t.c_theta),
            (t.s_psi, t.c_psi),
        ];
        for (angle, (s, c)) in euler.iter().zip(got) {
            let (s_ref, c_ref) = libm::sincos(*angle);
            assert!(
                s.to_bits() == s_ref.to_bits() && c.to_bits() == c_ref.to_bits(),
                "angle {angle:e} of {euler:?}: ({s:e}, {c:e}) against libm's ({s_ref:e}, {c_ref:e})"
            );
        }
    }
    console_log!("trig_web: {n} angle triples, every sine and cosine libm's");
}
