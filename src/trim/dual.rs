//! Forward-mode dual numbers: a value and its gradient with respect to up to [`GRAD`] free
//! parameters, carried through the model's generic code (`model::evaluate::<Dual>`), so that one
//! evaluation gives every output and its exact derivative with respect to every parameter.
//!
//! Where the model branches (the sign of a section component, a speed below the rounding level,
//! `max` for a peak, the clamp of SD02 Table 1), the derivative is that of the branch taken:
//! exact away from the kinks, one-sided on them. Comparisons look at the value only.

use crate::core::real::{asin_atan2, Real};
use num_traits::{Float, FloatConst, Num, NumCast, One, ToPrimitive, Zero};
use std::cmp::Ordering;
use std::num::FpCategory;
use std::ops::{Add, Div, Mul, Neg, Rem, Sub};

/// The most free parameters a gradient holds (a trim refuses more).
pub const GRAD: usize = 8;

/// A value `v` and its derivatives `d[i]` = ∂v/∂x_i.
#[derive(Clone, Copy, Debug)]
pub struct Dual {
    pub v: f64,
    pub d: [f64; GRAD],
}

impl Default for Dual {
    fn default() -> Self {
        Dual::constant(0.0)
    }
}

impl Dual {
    /// A constant (zero gradient).
    #[inline(always)]
    pub fn constant(v: f64) -> Dual {
        Dual { v, d: [0.0; GRAD] }
    }
    /// The free variable number `i` at value `v` (∂v/∂x_i = 1).
    pub fn variable(v: f64, i: usize) -> Dual {
        let mut d = [0.0; GRAD];
        d[i] = 1.0;
        Dual { v, d }
    }
    /// f(v) with derivative f'(v) = `slope` (the chain rule).
    #[inline(always)]
    fn chain(self, v: f64, slope: f64) -> Dual {
        let mut d = self.d;
        for x in &mut d {
            *x *= slope;
        }
        Dual { v, d }
    }
    /// a·self + b·o, value `v`.
    #[inline(always)]
    fn combine(self, a: f64, o: Dual, b: f64, v: f64) -> Dual {
        let mut d = [0.0; GRAD];
        for (i, x) in d.iter_mut().enumerate() {
            *x = a * self.d[i] + b * o.d[i];
        }
        Dual { v, d }
    }
}

impl PartialEq for Dual {
    fn eq(&self, o: &Self) -> bool {
        self.v == o.v
    }
}
impl PartialOrd for Dual {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        self.v.partial_cmp(&o.v)
    }
}

impl Add for Dual {
    type Output = Dual;
    #[inline(always)]
    fn add(self, o: Dual) -> Dual {
        self.combine(1.0, o, 1.0, self.v + o.v)
    }
}
impl Sub for Dual {
    type Output = Dual;
    #[inline(always)]
    fn sub(self, o: Dual) -> Dual {
        self.combine(1.0, o, -1.0, self.v - o.v)
    }
}
impl Mul for Dual {
    type Output = Dual;
    #[inline(always)]
    fn mul(self, o: Dual) -> Dual {
        self.combine(o.v, o, self.v, self.v * o.v)
    }
}
impl Div for Dual {
    type Output = Dual;
    #[inline(always)]
    fn div(self, o: Dual) -> Dual {
        let q = self.v / o.v;
        self.combine(1.0 / o.v, o, -q / o.v, q)
    }
}
impl Rem for Dual {
    type Output = Dual;
    /// x − trunc(x / y)·y, the truncated quotient held constant.
    fn rem(self, o: Dual) -> Dual {
        let k = (self.v / o.v).trunc();
        self.combine(1.0, o, -k, self.v % o.v)
    }
}
impl Neg for Dual {
    type Output = Dual;
    #[inline(always)]
    fn neg(self) -> Dual {
        self.chain(-self.v, -1.0)
    }
}

impl Zero for Dual {
    fn zero() -> Dual {
        Dual::constant(0.0)
    }
    fn is_zero(&self) -> bool {
        self.v == 0.0
    }
}
impl One for Dual {
    fn one() -> Dual {
        Dual::constant(1.0)
    }
}
impl Num for Dual {
    type FromStrRadixErr = <f64 as Num>::FromStrRadixErr;
    fn from_str_radix(s: &str, radix: u32) -> Result<Dual, Self::FromStrRadixErr> {
        f64::from_str_radix(s, radix).map(Dual::constant)
    }
}
impl ToPrimitive for Dual {
    fn to_i64(&self) -> Option<i64> {
        self.v.to_i64()
    }
    fn to_u64(&self) -> Option<u64> {
        self.v.to_u64()
    }
    fn to_f64(&self) -> Option<f64> {
        Some(self.v)
    }
}
impl NumCast for Dual {
    fn from<N: ToPrimitive>(n: N) -> Option<Dual> {
        n.to_f64().map(Dual::constant)
    }
}

/// The constants of [`FloatConst`], as constant duals.
macro_rules! consts {
    ($($name:ident),*) => {
        impl FloatConst for Dual {
            $(fn $name() -> Dual { Dual::constant(f64::$name()) })*
        }
    };
}
consts!(
    E,
    FRAC_1_PI,
    FRAC_1_SQRT_2,
    FRAC_2_PI,
    FRAC_2_SQRT_PI,
    FRAC_PI_2,
    FRAC_PI_3,
    FRAC_PI_4,
    FRAC_PI_6,
    FRAC_PI_8,
    LN_10,
    LN_2,
    LOG10_E,
    LOG2_E,
    PI,
    SQRT_2
);

/// A value held constant by a step function (its derivative is 0 away from the steps).
macro_rules! step {
    ($($name:ident),*) => {$(
        fn $name(self) -> Dual { Dual::constant(self.v.$name()) }
    )*};
}

impl Float for Dual {
    fn nan() -> Dual {
        Dual::constant(f64::NAN)
    }
    fn infinity() -> Dual {
        Dual::constant(f64::INFINITY)
    }
    fn neg_infinity() -> Dual {
        Dual::constant(f64::NEG_INFINITY)
    }
    fn neg_zero() -> Dual {
        Dual::constant(-0.0)
    }
    fn min_value() -> Dual {
        Dual::constant(f64::MIN)
    }
    fn min_positive_value() -> Dual {
        Dual::constant(f64::MIN_POSITIVE)
    }
    /// f64's: the dual decides `resolved` as the f64 reference does.
    fn epsilon() -> Dual {
        Dual::constant(f64::EPSILON)
    }
    fn max_value() -> Dual {
        Dual::constant(f64::MAX)
    }
    fn is_nan(self) -> bool {
        self.v.is_nan() || self.d.iter().any(|x| x.is_nan())
    }
    fn is_infinite(self) -> bool {
        self.v.is_infinite()
    }
    /// The value and every derivative finite (a row with a non-finite derivative is invalid).
    fn is_finite(self) -> bool {
        self.v.is_finite() && self.d.iter().all(|x| x.is_finite())
    }
    fn is_normal(self) -> bool {
        self.v.is_normal()
    }
    fn classify(self) -> FpCategory {
        self.v.classify()
    }
    step!(floor, ceil, round, trunc);
    fn fract(self) -> Dual {
        self.chain(self.v.fract(), 1.0)
    }
    fn abs(self) -> Dual {
        if self.v < 0.0 {
            -self
        } else {
            self
        }
    }
    fn signum(self) -> Dual {
        Dual::constant(self.v.signum())
    }
    fn is_sign_positive(self) -> bool {
        self.v.is_sign_positive()
    }
    fn is_sign_negative(self) -> bool {
        self.v.is_sign_negative()
    }
    fn mul_add(self, a: Dual, b: Dual) -> Dual {
        self * a + b
    }
    fn recip(self) -> Dual {
        Dual::one() / self
    }
    fn powi(self, n: i32) -> Dual {
        self.chain(self.v.powi(n), n as f64 * self.v.powi(n - 1))
    }
    fn powf(self, n: Dual) -> Dual {
        (self.ln() * n).exp()
    }
    fn sqrt(self) -> Dual {
        let s = self.v.sqrt();
        self.chain(s, 0.5 / s)
    }
    fn exp(self) -> Dual {
        let e = self.v.exp();
        self.chain(e, e)
    }
    fn exp2(self) -> Dual {
        let e = self.v.exp2();
        self.chain(e, e * std::f64::consts::LN_2)
    }
    fn ln(self) -> Dual {
        self.chain(self.v.ln(), 1.0 / self.v)
    }
    fn log(self, base: Dual) -> Dual {
        self.ln() / base.ln()
    }
    fn log2(self) -> Dual {
        self.chain(self.v.log2(), 1.0 / (self.v * std::f64::consts::LN_2))
    }
    fn log10(self) -> Dual {
        self.chain(self.v.log10(), 1.0 / (self.v * std::f64::consts::LN_10))
    }
    fn max(self, o: Dual) -> Dual {
        if o.v > self.v || self.v.is_nan() {
            o
        } else {
            self
        }
    }
    fn min(self, o: Dual) -> Dual {
        if o.v < self.v || self.v.is_nan() {
            o
        } else {
            self
        }
    }
    fn abs_sub(self, o: Dual) -> Dual {
        if self.v > o.v {
            self - o
        } else {
            Dual::zero()
        }
    }
    fn cbrt(self) -> Dual {
        let c = self.v.cbrt();
        self.chain(c, 1.0 / (3.0 * c * c))
    }
    fn hypot(self, o: Dual) -> Dual {
        (self * self + o * o).sqrt()
    }
    fn sin(self) -> Dual {
        self.chain(self.v.sin(), self.v.cos())
    }
    fn cos(self) -> Dual {
        self.chain(self.v.cos(), -self.v.sin())
    }
    fn tan(self) -> Dual {
        let t = self.v.tan();
        self.chain(t, 1.0 + t * t)
    }
    fn asin(self) -> Dual {
        self.chain(self.v.asin(), 1.0 / (1.0 - self.v * self.v).sqrt())
    }
    fn acos(self) -> Dual {
        self.chain(self.v.acos(), -1.0 / (1.0 - self.v * self.v).sqrt())
    }
    fn atan(self) -> Dual {
        self.chain(self.v.atan(), 1.0 / (1.0 + self.v * self.v))
    }
    /// atan2(self, x): ∂/∂y = x/r², ∂/∂x = −y/r².
    fn atan2(self, x: Dual) -> Dual {
        let r2 = self.v * self.v + x.v * x.v;
        self.combine(x.v / r2, x, -self.v / r2, self.v.atan2(x.v))
    }
    fn sin_cos(self) -> (Dual, Dual) {
        (self.sin(), self.cos())
    }
    fn exp_m1(self) -> Dual {
        self.chain(self.v.exp_m1(), self.v.exp())
    }
    fn ln_1p(self) -> Dual {
        self.chain(self.v.ln_1p(), 1.0 / (1.0 + self.v))
    }
    fn sinh(self) -> Dual {
        self.chain(self.v.sinh(), self.v.cosh())
    }
    fn cosh(self) -> Dual {
        self.chain(self.v.cosh(), self.v.sinh())
    }
    fn tanh(self) -> Dual {
        let t = self.v.tanh();
        self.chain(t, 1.0 - t * t)
    }
    fn asinh(self) -> Dual {
        self.chain(self.v.asinh(), 1.0 / (self.v * self.v + 1.0).sqrt())
    }
    fn acosh(self) -> Dual {
        self.chain(self.v.acosh(), 1.0 / (self.v * self.v - 1.0).sqrt())
    }
    fn atanh(self) -> Dual {
        self.chain(self.v.atanh(), 1.0 / (1.0 - self.v * self.v))
    }
    fn integer_decode(self) -> (u64, i16, i8) {
        self.v.integer_decode()
    }
    fn copysign(self, sign: Dual) -> Dual {
        if self.v.is_sign_negative() == sign.v.is_sign_negative() {
            self
        } else {
            -self
        }
    }
}

/// The reference's functions (`Real for f64`), with their derivatives.
impl Real for Dual {
    #[inline(always)]
    fn k(x: f64) -> Dual {
        Dual::constant(x)
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self.v
    }
    fn sin_reduced(x: Dual) -> Dual {
        let w = std::f64::consts::TAU * x.v;
        x.chain(w.sin(), std::f64::consts::TAU * w.cos())
    }
    fn cos_reduced(x: Dual) -> Dual {
        let w = std::f64::consts::TAU * x.v;
        x.chain(w.cos(), -std::f64::consts::TAU * w.sin())
    }
    /// atan(lo / hi), 0 (and no derivative) at hi = 0 as f64's.
    fn atan_ratio(lo: Dual, hi: Dual) -> Dual {
        if hi.v > 0.0 {
            (lo / hi).atan()
        } else {
            Dual::zero()
        }
    }
    fn asin_of(u: Dual) -> Dual {
        asin_atan2(u)
    }
    fn tanh_of(u: Dual) -> Dual {
        u.tanh()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// d f(x)/dx of the dual against a central difference of the f64 function.
    fn check(f: impl Fn(Dual) -> Dual, g: impl Fn(f64) -> f64, x: f64) {
        let d = f(Dual::variable(x, 0));
        let h = 1e-6 * x.abs().max(1e-3);
        let fd = (g(x + h) - g(x - h)) / (2.0 * h);
        assert!(
            (d.v - g(x)).abs() <= 1e-14 * g(x).abs().max(1.0),
            "value at {x}"
        );
        assert!(
            (d.d[0] - fd).abs() <= 1e-7 * fd.abs().max(1.0),
            "at {x}: {} vs {fd}",
            d.d[0]
        );
    }

    #[test]
    fn the_real_functions_have_their_derivatives() {
        for x in [-0.43, -0.1, 0.07, 0.31, 0.49] {
            check(Dual::sin_reduced, f64::sin_reduced, x);
            check(Dual::cos_reduced, f64::cos_reduced, x);
            check(Dual::asin_of, f64::asin_of, x * 1.9);
            check(Dual::tanh_of, f64::tanh_of, 3.0 * x);
            check(
                |u| Dual::atan_ratio(u.abs(), Dual::k(0.6)),
                |u| f64::atan_ratio(u.abs(), 0.6),
                x,
            );
            check(|u| Dual::k(0.2).atan2(u), |u| 0.2f64.atan2(u), x);
            check(
                |u| (u * u + Dual::k(1.0)).sqrt() / (u - Dual::k(2.0)),
                |u| (u * u + 1.0).sqrt() / (u - 2.0),
                x,
            );
            check(|u| u.exp().ln_1p().powi(3), |u| u.exp().ln_1p().powi(3), x);
            check(
                crate::core::real::sin_cyc,
                crate::core::real::sin_cyc,
                x * 7.3,
            );
        }
        let y = Dual::variable(2.0, 1) * Dual::variable(3.0, 0);
        assert_eq!((y.v, y.d[0], y.d[1]), (6.0, 2.0, 3.0));
    }
}
