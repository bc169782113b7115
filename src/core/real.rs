//! The float type the model is written in: `f64` for the reference, `f32` to mirror the WGSL kernel.
//!
//! [`Vec3`] is the tiny vector the model needs; its operations have the names WGSL uses
//! (`dot`, `cross`, `length`) so that `src/core/model.rs` and `shaders/model.wgsl` read alike.

use num_traits::{Float, FloatConst};
use std::fmt::Debug;
use std::ops::{Add, Mul, Neg, Sub};

/// A floating-point type the model can run in.
pub trait Real: Float + FloatConst + Debug + Default + Send + Sync + 'static {
    /// Converts a constant written in f64.
    fn k(x: f64) -> Self;
    /// Widens to f64 (exact for f32 and f64).
    fn f64(self) -> f64;
    /// sin(2πx) for |x| ≤ 1/2 cycle (already reduced). f64: the library; f32: [`poly_sin_cos_cyc`],
    /// the polynomial the kernel evaluates, so the CPU f32 path mirrors the GPU's arithmetic.
    fn sin_reduced(x: Self) -> Self;
    /// cos(2πx) for |x| ≤ 1/2 cycle.
    fn cos_reduced(x: Self) -> Self;
    /// atan(lo / hi) for 0 ≤ lo ≤ hi (0 when hi = 0). f64: the library; f32: [`poly_atan_ratio`].
    fn atan_ratio(lo: Self, hi: Self) -> Self;
    /// asin(u) for |u| ≤ 1. f64: [`asin_atan2`] (the reference's formula); f32: [`poly_asin`].
    fn asin_of(u: Self) -> Self;
    /// tanh(u). f64: the library; f32: [`poly_tanh`].
    fn tanh_of(u: Self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn k(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sin_reduced(x: Self) -> Self {
        (std::f64::consts::TAU * x).sin()
    }
    #[inline(always)]
    fn cos_reduced(x: Self) -> Self {
        (std::f64::consts::TAU * x).cos()
    }
    #[inline(always)]
    fn atan_ratio(lo: Self, hi: Self) -> Self {
        if hi > 0.0 {
            (lo / hi).atan()
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn asin_of(u: Self) -> Self {
        asin_atan2(u)
    }
    #[inline(always)]
    fn tanh_of(u: Self) -> Self {
        u.tanh()
    }
}

impl Real for f32 {
    #[inline(always)]
    fn k(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn sin_reduced(x: Self) -> Self {
        poly_sin_cos_cyc(x).0
    }
    #[inline(always)]
    fn cos_reduced(x: Self) -> Self {
        poly_sin_cos_cyc(x).1
    }
    #[inline(always)]
    fn atan_ratio(lo: Self, hi: Self) -> Self {
        poly_atan_ratio(lo, hi)
    }
    #[inline(always)]
    fn asin_of(u: Self) -> Self {
        poly_asin(u)
    }
    #[inline(always)]
    fn tanh_of(u: Self) -> Self {
        poly_tanh(u)
    }
}

/// Degrees to radians.
#[inline(always)]
pub fn rad<T: Real>(deg: T) -> T {
    deg * T::k(std::f64::consts::PI / 180.0)
}

/// A 3-vector in the stroke-plane frame (x_s forward, y_s left, z_s up).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3<T> {
    pub x: T,
    pub y: T,
    pub z: T,
}

impl<T: Real> Vec3<T> {
    #[inline(always)]
    pub fn new(x: T, y: T, z: T) -> Self {
        Vec3 { x, y, z }
    }
    #[inline(always)]
    pub fn zero() -> Self {
        Vec3::new(T::zero(), T::zero(), T::zero())
    }
    #[inline(always)]
    pub fn dot(self, o: Self) -> T {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        Vec3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }
    #[inline(always)]
    pub fn length(self) -> T {
        self.dot(self).sqrt()
    }
    /// Converts each component (f64 → f32 or back).
    #[inline(always)]
    pub fn cast<U: Real>(self) -> Vec3<U> {
        Vec3::new(U::k(self.x.f64()), U::k(self.y.f64()), U::k(self.z.f64()))
    }
    #[inline(always)]
    pub fn to_array(self) -> [T; 3] {
        [self.x, self.y, self.z]
    }
}

impl<T: Real> Add for Vec3<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Vec3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}
impl<T: Real> Sub for Vec3<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Vec3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}
impl<T: Real> Neg for Vec3<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Vec3::new(-self.x, -self.y, -self.z)
    }
}
impl<T: Real> Mul<T> for Vec3<T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: T) -> Self {
        Vec3::new(self.x * s, self.y * s, self.z * s)
    }
}

/// sin(2πx) for x in cycles, reduced to half a cycle first (WGSL `sin` is only specified on
/// [−π, π]; the kernel's `sin_cyc` does the same).
#[inline(always)]
pub fn sin_cyc<T: Real>(x: T) -> T {
    T::sin_reduced(x - floor(x + T::k(0.5)))
}

/// cos(2πx) for x in cycles, reduced like [`sin_cyc`].
#[inline(always)]
pub fn cos_cyc<T: Real>(x: T) -> T {
    T::cos_reduced(x - floor(x + T::k(0.5)))
}

/// sin of an angle in radians, through [`sin_cyc`].
#[inline(always)]
pub fn sin_rad<T: Real>(x: T) -> T {
    sin_cyc(x * T::k(1.0 / std::f64::consts::TAU))
}

/// cos of an angle in radians, through [`cos_cyc`].
#[inline(always)]
pub fn cos_rad<T: Real>(x: T) -> T {
    cos_cyc(x * T::k(1.0 / std::f64::consts::TAU))
}

/// atan2(y, x) for y, x ≥ 0, in [0, π/2] (0 at the origin): atan(min/max), reflected when
/// y > x. One arctangent and selects, no branch (the fast path runs it in SIMD lanes); the
/// kernel's `atan2_pos` gives the same values.
#[inline(always)]
pub fn atan2_pos<T: Real>(y: T, x: T) -> T {
    let a = T::atan_ratio(y.min(x), y.max(x));
    if y <= x {
        a
    } else {
        T::k(std::f64::consts::FRAC_PI_2) - a
    }
}

/// floor(x), exact: the CPU's rounding instruction (`vroundps` in the fast path's AVX2 lanes,
/// `frintm` on aarch64; a library call only on x86-64 without SSE4.1, where the fast path's
/// baseline build also calls the library for `mul_add`). The kernel's built-in `floor` is exact
/// too.
#[inline(always)]
pub fn floor<T: Real>(x: T) -> T {
    x.floor()
}

/// asin(u) for |u| ≤ 1 ([`Real::asin_of`]); WGSL twin `asin_`.
#[inline(always)]
pub fn asin<T: Real>(u: T) -> T {
    T::asin_of(u)
}

/// tanh(u) ([`Real::tanh_of`]); WGSL twin `tanh_`.
#[inline(always)]
pub fn tanh<T: Real>(u: T) -> T {
    T::tanh_of(u)
}

/// asin(u) for |u| ≤ 1 through [`atan2_pos`] with √(1 − u²): the f64 reference's asin.
#[inline(always)]
pub fn asin_atan2<T: Real>(u: T) -> T {
    let a = atan2_pos(u.abs(), (T::one() - u * u).max(T::zero()).sqrt());
    if u < T::zero() {
        -a
    } else {
        a
    }
}

/// The kernel's asin for |u| ≤ 1: atan2(|u|, √((1 − |u|)(1 + |u|))) with the sign of u.
/// (1 − |u|)(1 + |u|) instead of 1 − u² keeps √ accurate near |u| = 1 (1 − |u| is exact
/// there). Branch-free. WGSL twin: `asin_`.
#[inline(always)]
pub fn poly_asin(u: f32) -> f32 {
    let a = u.abs();
    let w = ((1.0 - a) * (1.0 + a)).max(0.0).sqrt();
    atan2_pos(a, w).copysign(u)
}

/// c₀ + x(c₁ + x(c₂ + …)) by Horner's rule, each step one fused multiply-add: the kernel's
/// polynomials, half the instructions of a multiply and an add. (The kernel writes each step
/// a·b + c, which a GPU compiler may fuse; within the validation bound either way.)
#[inline(always)]
pub fn horner<const N: usize>(x: f32, c: [f32; N]) -> f32 {
    c.iter()
        .rev()
        .skip(1)
        .fold(c[N - 1], |p, &ci| p.mul_add(x, ci))
}

/// ln 2 in two parts for [`poly_exp`]'s reduction: 355/512 (k·LN2_HI is exact for |k| < 2¹⁵)
/// and the rest, ln 2 − 355/512 (`0.693_359_4` is 355/512 in f32, asserted below).
pub const LN2_HI: f32 = 0.693_359_4;
pub const LN2_LO: f32 = -2.121_944_4e-4;

/// The kernel's e^x for −87 ≤ x ≤ 88: x = k ln 2 + r with k = round(x / ln 2) and
/// |r| ≤ ln 2 / 2 (ln 2 in two parts, Cody & Waite, so r is exact to f32), e^r by its Taylor
/// polynomial of degree 7 (truncation < 10⁻⁸ relative), times 2^k made from its bits.
/// Branch-free. WGSL twin: `poly_exp` (2^k by `ldexp`).
#[inline(always)]
pub fn poly_exp(x: f32) -> f32 {
    let k = floor(x * std::f32::consts::LOG2_E + 0.5);
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let e = horner(
        r,
        [
            1.0,
            1.0,
            1.0 / 2.0,
            1.0 / 6.0,
            1.0 / 24.0,
            1.0 / 120.0,
            1.0 / 720.0,
            1.0 / 5040.0,
        ],
    );
    // 2^k from its bits: k + 127 is the biased exponent, 1 ≤ k + 127 ≤ 254, read from the low
    // bits of k + 127 + 2²³ (exact: no float-to-integer conversion, which would not vectorise).
    e * f32::from_bits((k + 8_388_735.0).to_bits() << 23)
}

/// The kernel's tanh: its Taylor polynomial to u¹⁵ below |u| = 1/2 (truncation < 10⁻⁸
/// relative), 1 − 2/(e^{2|u|} + 1) ([`poly_exp`]) above, |u| clamped to 10 (tanh 10 = 1 in
/// f32), the sign of u restored. Both halves are computed and one selected: no branch.
/// WGSL twin: `poly_tanh`.
#[inline(always)]
pub fn poly_tanh(u: f32) -> f32 {
    let a = u.abs();
    let a = if a > 10.0 { 10.0 } else { a };
    let a2 = a * a;
    let series = a * horner(
        a2,
        [
            1.0,
            -1.0 / 3.0,
            2.0 / 15.0,
            -17.0 / 315.0,
            62.0 / 2835.0,
            -1382.0 / 155_925.0,
            21_844.0 / 6_081_075.0,
            -929_569.0 / 638_512_875.0,
        ],
    );
    let far = 1.0 - 2.0 / (poly_exp(2.0 * a) + 1.0);
    let t = if a < 0.5 { series } else { far };
    t.copysign(u)
}

/// The kernel's sine and cosine: sin(2πx) and cos(2πx) for |x| ≤ 1/2, by one quadrant
/// reduction to |θ| ≤ π/4 and Taylor polynomials of degree 9 (sin) and 10 (cos), truncation
/// error < 2·10⁻⁹ (below f32's ulp). The sine and the cosine of one angle share the reduction and
/// the polynomials (the compiler merges the two calls). WGSL twin: `poly_sin_cos_cyc` in
/// shaders/common.wgsl, the same operations in the same order.
#[inline(always)]
pub fn poly_sin_cos_cyc(x: f32) -> (f32, f32) {
    let q = floor(4.0 * x + 0.5);
    let t = std::f32::consts::TAU * (x - 0.25 * q);
    let t2 = t * t;
    let s = t * horner(
        t2,
        [1.0, -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362880.0],
    );
    let c = horner(
        t2,
        [
            1.0,
            -0.5,
            1.0 / 24.0,
            -1.0 / 720.0,
            1.0 / 40320.0,
            -1.0 / 3628800.0,
        ],
    );
    // q ∈ {−2, −1, 0, 1, 2}: sin(θ + qπ/2) is ±c for odd q, ±s for even q, negative for
    // q ∈ {−2, −1, 2}; cos(θ + qπ/2) is ±s for odd q, ±c for even q, negative for
    // q ∈ {−2, 1, 2}. Chosen with float compares (selects, no branch, no integers).
    let odd = q.abs() == 1.0;
    let (sv, cv) = if odd { (c, s) } else { (s, c) };
    let sin = if !(-0.5..=1.5).contains(&q) { -sv } else { sv };
    let cos = if !(-1.5..=0.5).contains(&q) { -cv } else { cv };
    (sin, cos)
}

/// The kernel's arctangent of a ratio z = lo / hi in [0, 1] (0 when hi = 0): atan z =
/// π/4 + atan w with w = (lo − hi)/(lo + hi) = (z − 1)/(z + 1) above z = tan(π/8), else w = z, so
/// that one division makes w; then a Taylor polynomial to w¹⁵ on |w| ≤ tan(π/8), truncation
/// error < 2·10⁻⁸. Branch-free. WGSL twin: `poly_atan_ratio`.
#[inline(always)]
pub fn poly_atan_ratio(lo: f32, hi: f32) -> f32 {
    let big = lo > 0.414_213_57 * hi;
    let (num, den) = if big { (lo - hi, lo + hi) } else { (lo, hi) };
    let w = if den > 0.0 { num / den } else { 0.0 };
    let w2 = w * w;
    let p = w * horner(
        w2,
        [
            1.0,
            -1.0 / 3.0,
            1.0 / 5.0,
            -1.0 / 7.0,
            1.0 / 9.0,
            -1.0 / 11.0,
            1.0 / 13.0,
            -1.0 / 15.0,
        ],
    );
    if big {
        std::f32::consts::FRAC_PI_4 + p
    } else {
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// |got − exact| in units of the f32 spacing at `exact`.
    fn ulps(got: f32, exact: f64) -> f64 {
        let y = (exact as f32).abs();
        let spacing = (f32::from_bits(y.to_bits() + 1) - y) as f64;
        (got as f64 - exact).abs() / spacing
    }

    /// Every `stride`-th positive f32 in [lo, hi], and both ends.
    fn floats(lo: f32, hi: f32, stride: u32) -> impl Iterator<Item = f32> {
        (lo.to_bits()..=hi.to_bits())
            .step_by(stride as usize)
            .map(f32::from_bits)
            .chain([lo, hi])
    }

    /// The worst ulp error of `f` against `exact` on `xs`, and where.
    fn worst(
        xs: impl Iterator<Item = f32>,
        f: fn(f32) -> f32,
        exact: fn(f64) -> f64,
    ) -> (f64, f32) {
        let mut w = (0f64, 0f32);
        for x in xs {
            let e = ulps(f(x), exact(x as f64));
            if e > w.0 {
                w = (e, x);
            }
        }
        w
    }

    /// The new polynomials against f64 libm over their whole domains, in f32 ulps: tanh on
    /// every 256th f32 in [10⁻³⁰, 30] (and its oddness), e^x on [−87, 88], asin on [10⁻³⁰, 1].
    #[test]
    fn new_polynomials_are_within_a_few_ulps() {
        let (t, at) = worst(floats(1e-30, 30.0, 256), poly_tanh, f64::tanh);
        let (e, ae) = worst(
            floats(1e-30, 88.0, 256).chain(floats(1e-30, 87.0, 256).map(|x| -x)),
            poly_exp,
            f64::exp,
        );
        let (a, aa) = worst(floats(1e-30, 1.0, 256), poly_asin, f64::asin);
        println!("max ulps: tanh {t:.2} at {at}, exp {e:.2} at {ae}, asin {a:.2} at {aa}");
        assert!(t <= 3.0, "tanh: {t} ulps at {at}");
        assert!(e <= 2.0, "exp: {e} ulps at {ae}");
        assert!(a <= 4.0, "asin: {a} ulps at {aa}");
        for x in [0.3f32, 0.7, 2.5, 1e-20] {
            assert_eq!(poly_tanh(-x), -poly_tanh(x));
            assert_eq!(poly_asin(-x.min(1.0)), -poly_asin(x.min(1.0)));
        }
        assert_eq!(poly_tanh(1e3), 1.0);
        assert_eq!(LN2_HI, 355.0 / 512.0);
        assert!((LN2_HI as f64 + LN2_LO as f64 - std::f64::consts::LN_2).abs() < 1e-11);
        assert!(poly_tanh(f32::NAN).is_nan() && poly_exp(f32::NAN).is_nan());
    }

    /// The f32 polynomials are within a few f32 ulps of the f64 library functions everywhere.
    #[test]
    fn kernel_polynomials_are_accurate() {
        let mut worst_s = 0f64;
        let mut worst_a = 0f64;
        for i in -100_000..=100_000 {
            let x = i as f32 * 5e-6; // [−0.5, 0.5] cycles
            let e = (f32::sin_reduced(x) as f64 - (std::f64::consts::TAU * x as f64).sin()).abs();
            worst_s = worst_s.max(e);
            let ec = (f32::cos_reduced(x) as f64 - (std::f64::consts::TAU * x as f64).cos()).abs();
            worst_s = worst_s.max(ec);
            let z = (i + 100_000) as f32 / 200_000.0; // [0, 1]
            let ea = (poly_atan_ratio(z, 1.0) as f64 - (z as f64).atan()).abs();
            worst_a = worst_a.max(ea);
        }
        println!("max |error|: sin/cos {worst_s:.2e}, atan {worst_a:.2e}");
        assert!(
            worst_s < 4.0 * f32::EPSILON as f64,
            "sin/cos error {worst_s}"
        );
        assert!(worst_a < 4.0 * f32::EPSILON as f64, "atan error {worst_a}");
        for (y, x) in [
            (0.0f64, 1.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (0.3, 2.0),
            (5.0, 0.1),
        ] {
            assert!((atan2_pos(y, x) - y.atan2(x)).abs() < 1e-15);
            assert!((atan2_pos(y as f32, x as f32) as f64 - y.atan2(x)).abs() < 1e-6);
        }
        for u in [-1.0f64, -0.7, 0.0, 0.2, 0.999, 1.0] {
            assert!((asin(u) - u.asin()).abs() < 1e-12);
        }
    }
}
