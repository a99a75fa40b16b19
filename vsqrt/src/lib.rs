//! The f32 square root, correctly rounded (IEEE 754: the exact root rounded to
//! nearest, ties to even) on every target, so that every IEEE-754 target computes the
//! same bits:
//!
//! - Arm hard-float targets (`target_abi = "eabihf"`, e.g. `thumbv7em-none-eabihf`):
//!   the FPU's `vsqrt.f32`, one instruction (a routine of two, since stable Rust has
//!   no f32 square root in `core` and its inline assembly cannot name the VFP
//!   registers without an unstable target feature);
//! - everywhere else `libm::sqrtf` (SSE's `sqrtss` on x86_64, `fsqrt` on aarch64, an
//!   exact integer method on targets without an FPU).
//!
//! This is the only `unsafe` the controller's core depends on; the core itself
//! forbids it.
//!
//! ```
//! assert_eq!(comanip_vsqrt::sqrt(2.25), 1.5);
//! assert_eq!(comanip_vsqrt::sqrt(2.0), core::f32::consts::SQRT_2);
//! assert!(comanip_vsqrt::sqrt(-1.0).is_nan());
//! ```
#![no_std]

#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
mod vfp {
    // AAPCS-VFP: the argument and the result in s0. `vsqrt.f32` rounds by FPSCR,
    // to nearest after reset (nothing in this project changes it).
    core::arch::global_asm!(
        ".section .text.__comanip_vsqrtf,\"ax\",%progbits",
        ".syntax unified",
        ".thumb",
        ".global __comanip_vsqrtf",
        ".type __comanip_vsqrtf, %function",
        ".thumb_func",
        "__comanip_vsqrtf:",
        // `vsqrt.f32 s0, s0`, encoded: module-level assembly does not get the target's
        // FPU, and a `.fpu` directive would lower the object's FP build attribute.
        ".inst.w 0xeeb10ac0",
        "bx lr",
        ".size __comanip_vsqrtf, . - __comanip_vsqrtf",
    );

    extern "C" {
        fn __comanip_vsqrtf(x: f32) -> f32;
    }

    /// `vsqrt.f32`.
    #[inline]
    pub fn sqrt(x: f32) -> f32 {
        // SAFETY: the routine above reads s0, writes s0 and returns; it touches no
        // memory and follows the procedure call standard it is declared with.
        unsafe { __comanip_vsqrtf(x) }
    }
}

/// The square root of `x`, correctly rounded (NaN for `x < 0`, `−0` for `−0`, `+∞`
/// for `+∞`).
#[inline]
pub fn sqrt(x: f32) -> f32 {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    {
        vfp::sqrt(x)
    }
    #[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
    {
        libm::sqrtf(x)
    }
}

#[cfg(test)]
mod tests {
    use super::sqrt;

    /// Correct rounding: `y = sqrt(x)` is the f32 nearest the exact root, i.e. the
    /// exact `x` lies between the squares of the midpoints next to `y` (in f64, where
    /// these squares are exact enough: 2·24 + 2 bits < 53).
    fn correctly_rounded(x: f32, y: f32) -> bool {
        let (lo, hi) = (f64::from(y.next_down()), f64::from(y.next_up()));
        let (y, x) = (f64::from(y), f64::from(x));
        let (m_lo, m_hi) = ((lo + y) / 2.0, (y + hi) / 2.0);
        m_lo * m_lo <= x && x <= m_hi * m_hi
    }

    #[test]
    fn is_correctly_rounded_and_handles_the_special_values() {
        let mut n = 0;
        // every 97th f32 from the smallest subnormal to the largest finite
        for bits in (1u32..0x7f80_0000).step_by(97) {
            let x = f32::from_bits(bits);
            assert!(correctly_rounded(x, sqrt(x)), "sqrt({x:e}) = {:e}", sqrt(x));
            n += 1;
        }
        assert!(n > 20_000_000);
        assert_eq!(sqrt(0.0).to_bits(), 0.0f32.to_bits());
        assert_eq!(sqrt(-0.0).to_bits(), (-0.0f32).to_bits());
        assert_eq!(sqrt(f32::INFINITY), f32::INFINITY);
        assert!(sqrt(-f32::MIN_POSITIVE).is_nan() && sqrt(f32::NAN).is_nan());
    }
}
