//! tanh for DEP's motor outputs, `y = tanh(Ĉ x + h)` (Der & Martius 2017, Eq. 2), in plain IEEE
//! operations: no call into the C library, so every CPU and every libm gives the same bits, and
//! a vector unit takes four outputs at a time.
//!
//! For a = |x|: tanh a = E / (E + 2) with E = e^{2a} − 1, and e^y − 1 = 2^k (e^r − 1) + (2^k − 1)
//! with y = k ln 2 + r, |r| ≤ ln 2 / 2 (Cody–Waite reduction with fdlibm's split of ln 2), e^r − 1
//! by its Taylor series to r¹³ (the first term left out, r¹⁴/14!, is below 2⁻⁵³ of the sum). The
//! sign comes back with `copysign`; beyond |x| = 20, tanh rounds to ±1 and the argument is held
//! there so that 2^k cannot overflow. A NaN stays NaN.

/// ln 2 split so that k · `LN2_HI` is exact for |k| < 2²⁰ (fdlibm's `ln2_hi`, `ln2_lo`, given
/// by their bits).
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
const INV_LN2: f64 = std::f64::consts::LOG2_E;
/// 1.5 · 2⁵²: adding it to an integer-valued k < 2⁵¹ leaves k in the low bits of the mantissa.
const SHIFTER: f64 = 6_755_399_441_055_744.0;
/// Beyond this |x| tanh is 1 to the last bit (1 − tanh 20 ≈ 8.5e-18 < 2⁻⁵³).
const SATURATED: f64 = 20.0;

/// 1/n! for n = 13 down to 2, the Taylor coefficients of e^r − 1 after r.
const INV_FACT: [f64; 12] = [
    1.0 / 6_227_020_800.0,
    1.0 / 479_001_600.0,
    1.0 / 39_916_800.0,
    1.0 / 3_628_800.0,
    1.0 / 362_880.0,
    1.0 / 40_320.0,
    1.0 / 5_040.0,
    1.0 / 720.0,
    1.0 / 120.0,
    1.0 / 24.0,
    1.0 / 6.0,
    1.0 / 2.0,
];

/// tanh x (see the module documentation).
#[inline(always)]
pub fn tanh(x: f64) -> f64 {
    let a = x.abs();
    // Written so that a NaN fails the comparison and stays.
    let a = if a > SATURATED { SATURATED } else { a };
    let y = 2.0 * a;
    let k = (y * INV_LN2 + 0.5).floor();
    let r = (y - k * LN2_HI) - k * LN2_LO;
    let mut p = INV_FACT[0];
    for c in &INV_FACT[1..] {
        p = p.mul_add(r, *c);
    }
    let p = p.mul_add(r, 1.0) * r;
    // 2^k from k's integer bits: k + SHIFTER holds k in its low mantissa bits.
    let k_bits = (k + SHIFTER).to_bits().wrapping_sub(SHIFTER.to_bits());
    let two_k = f64::from_bits(k_bits.wrapping_add(1023) << 52);
    let e = two_k.mul_add(p, two_k - 1.0);
    (e / (e + 2.0)).copysign(x)
}

/// `y_i ← tanh y_i` for every element.
pub fn tanh_in_place(y: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has AVX2 and FMA, checked just above.
        unsafe { tanh_in_place_fma(y) };
        return;
    }
    y.iter_mut().for_each(|v| *v = tanh(*v));
}

/// [`tanh_in_place`] built with AVX2 and FMA, four lanes at a time: the same operations, so the
/// same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn tanh_in_place_fma(y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = tanh(*v));
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Units in the last place between `a` and the exact `b`'s neighbourhood.
    fn ulps(a: f64, b: f64) -> f64 {
        let ulp = f64::from_bits(b.abs().to_bits() + 1) - b.abs();
        (a - b).abs() / ulp
    }

    /// Every rounding on the way adds at most half an ulp; about six of them lie on the
    /// critical path (the reduction, Horner's last steps, 2^k p + (2^k − 1), E + 2, the
    /// division) and tanh's condition number a (1 − tanh² a)/tanh a is at most 1, so the result
    /// is within 3 ulp of tanh, and within 4 of libm's (itself within 1).
    #[test]
    fn tanh_is_within_four_ulp_of_libm_everywhere() {
        let mut worst = 0.0f64;
        let mut check = |x: f64| {
            let (ours, libm) = (tanh(x), x.tanh());
            let u = ulps(ours, libm);
            assert!(u <= 4.0, "tanh({x:e}) = {ours:e}, libm {libm:e}: {u} ulp");
            worst = worst.max(u);
        };
        for i in -400_000..=400_000 {
            check(i as f64 * 6.25e-5);
        }
        // Tiny, subnormal, large and the reduction's boundaries k ln 2 / 2 ± a little.
        for e in -1074..=5 {
            let x = 2f64.powi(e);
            check(x);
            check(-x * 1.3);
        }
        for k in 1..60 {
            let b = k as f64 * std::f64::consts::LN_2 / 2.0;
            for d in [-1e-12, 0.0, 1e-12] {
                check(b + d);
            }
        }
        assert!(worst > 0.0, "it should differ from libm somewhere");
    }

    #[test]
    fn tanh_keeps_signs_limits_and_nan() {
        assert_eq!(tanh(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(tanh(-0.0).to_bits(), (-0.0f64).to_bits());
        for x in [20.0, 21.0, 700.0, 1e300, f64::INFINITY] {
            assert_eq!(tanh(x), 1.0, "{x}");
            assert_eq!(tanh(-x), -1.0, "{x}");
        }
        assert!(tanh(f64::NAN).is_nan());
        // The vector build computes the same bits as the one-at-a-time function.
        let mut v: Vec<f64> = (0..1003).map(|i| (i as f64 - 501.0) * 0.037).collect();
        let one: Vec<u64> = v.iter().map(|x| tanh(*x).to_bits()).collect();
        tanh_in_place(&mut v);
        assert_eq!(v.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), one);
    }
}
