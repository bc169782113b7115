//! Exact sums of f64 values ([`Sum`]), for the summary's statistics and the Sobol' sums: a sum's
//! value is the exact sum of what was added, correctly rounded, however the additions were
//! ordered, chunked, or split into parts and merged.

use super::state::floats;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The exact sum of f64 values, as a fixed-point integer: every finite f64 is a multiple of
/// 2⁻¹⁰⁷⁴, so a sum is one too, held in base-2³² digits. Adding a value adds its 53-bit
/// significand, shifted, into the three digits it spans (integer additions: exact, associative,
/// a few nanoseconds); merging adds digits. Only the digits the values reach are held: 4–6 of
/// the 66 that span f64 for a sweep's outputs, whose magnitudes span a few decades.
///
/// [`Sum::value`] rounds the exact sum correctly: the carried digits, each exact as a double,
/// are summed in Shewchuk's (1997) non-overlapping partials and rounded as Python's
/// `math.fsum`. A NaN or infinite value makes the sum that value (NaN once both infinities are
/// added); a sum beyond f64's range has the value ±∞. A sum is stored ([`Serialize`]) as its
/// canonical expansion ([`Sum::expansion`]), so equal sums are stored alike.
#[derive(Clone, Debug, Default)]
pub struct Sum {
    /// Digit i weighs 2^(32 (base + i) − 1074).
    digits: Vec<i64>,
    base: usize,
    /// Additions since the digits were last carried.
    adds: u32,
    /// 0, or the non-finite value the sum is (the digits are then empty).
    special: f64,
}

const DIGIT: i64 = (1 << 32) - 1;

/// Additions between carries: each adds less than 2³² to a digit, so a digit stays below 2⁶²
/// and two sums' digits add without overflow. (Often in the unit tests, to exercise it.)
const CARRY_EVERY: u32 = if cfg!(test) { 1 << 4 } else { 1 << 29 };

impl Sum {
    pub fn add(&mut self, x: f64) {
        if !x.is_finite() {
            self.special += x;
            self.digits.clear();
            return;
        }
        let bits = x.to_bits();
        let fraction = (bits & ((1 << 52) - 1)) as i64;
        // x = m · 2^(at − 1074), |m| < 2⁵³.
        let (m, at) = match (bits >> 52) & 0x7ff {
            0 => (fraction, 0),
            e => (fraction | (1 << 52), e as usize - 1),
        };
        if m == 0 || self.special != 0.0 {
            return;
        }
        let k = at / 32;
        if k < self.base || k + 3 > self.base + self.digits.len() {
            self.reach(k, k + 3);
        }
        let v = i128::from(if bits >> 63 == 0 { m } else { -m }) << (at % 32);
        let d = &mut self.digits[k - self.base..k - self.base + 3];
        d[0] += v as i64 & DIGIT;
        d[1] += (v >> 32) as i64 & DIGIT;
        d[2] += (v >> 64) as i64;
        self.adds += 1;
        if self.adds == CARRY_EVERY {
            self.carry();
        }
    }

    /// Adds the product a·b, exactly (split into hi + lo by an FMA) unless it underflows.
    pub fn add_product(&mut self, a: f64, b: f64) {
        let hi = a * b;
        self.add(hi);
        if hi.is_finite() {
            self.add(a.mul_add(b, -hi));
        }
    }

    /// Takes in another sum.
    pub fn merge(&mut self, o: &Sum) {
        if o.special != 0.0 {
            self.add(o.special);
        }
        if self.special != 0.0 || o.digits.is_empty() {
            return;
        }
        self.reach(o.base, o.base + o.digits.len());
        let at = o.base - self.base;
        for (a, b) in self.digits[at..].iter_mut().zip(&o.digits) {
            *a += b;
        }
        self.carry();
    }

    /// Widens the digits held to cover digits `lo..hi`.
    #[cold]
    fn reach(&mut self, lo: usize, hi: usize) {
        if self.digits.is_empty() {
            self.base = lo;
        }
        if lo < self.base {
            let more = self.base - lo;
            self.digits.splice(0..0, std::iter::repeat_n(0, more));
            self.base = lo;
        }
        if hi > self.base + self.digits.len() {
            self.digits.resize(hi - self.base, 0);
        }
    }

    /// Carries each digit's excess into the next: every digit but the top in [0, 2³²), the top
    /// in [−2³¹, 2³¹).
    fn carry(&mut self) {
        self.adds = 0;
        let mut i = 0;
        while i < self.digits.len() {
            let last = i + 1 == self.digits.len();
            if last && (-(1 << 31)..1 << 31).contains(&self.digits[i]) {
                break;
            }
            if last {
                self.digits.push(0);
            }
            let c = self.digits[i] >> 32;
            self.digits[i] &= DIGIT;
            self.digits[i + 1] += c;
            i += 1;
        }
    }

    /// The sum, correctly rounded (half-way cases to even).
    pub fn value(&self) -> f64 {
        if self.special != 0.0 {
            return self.special;
        }
        let mut c = self.clone();
        c.carry();
        let mut p = Partials::default();
        for (i, d) in c.digits.iter().enumerate() {
            // A carried digit times its weight: exact (or ±∞ beyond f64's range).
            p.add(scaled(*d as f64, 32 * (c.base + i) as i32 - 1074));
        }
        p.value()
    }

    /// The canonical expansion of the sum, largest first: s₁ = the sum rounded, s₂ = the rest
    /// rounded, … until nothing is left (one value for a non-finite sum); at most one number
    /// per 53 bits the exact sum spans.
    pub fn expansion(&self) -> Vec<f64> {
        let mut rest = self.clone();
        let mut out = Vec::new();
        loop {
            let v = rest.value();
            if v != 0.0 {
                out.push(v);
            }
            if v == 0.0 || !v.is_finite() {
                return out;
            }
            rest.add(-v);
        }
    }
}

/// x · 2^p, exact whenever the result is representable (two normal powers of two).
fn scaled(x: f64, p: i32) -> f64 {
    let pow2 = |p: i32| f64::from_bits(((p + 1023) as u64) << 52);
    let a = p.clamp(-1022, 1023);
    x * pow2(a) * pow2(p - a)
}

impl Serialize for Sum {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        floats::serialize(&self.expansion(), s)
    }
}

impl<'de> Deserialize<'de> for Sum {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Sum, D::Error> {
        let mut sum = Sum::default();
        for x in floats::deserialize(d)? {
            sum.add(x);
        }
        Ok(sum)
    }
}

/// Shewchuk's non-overlapping partials, as Python's `math.fsum`: exact sums of a few doubles,
/// correctly rounded.
#[derive(Default)]
struct Partials {
    /// Increasing in magnitude, non-overlapping and non-zero: their exact sum is the sum.
    partials: Vec<f64>,
    /// 0, or the non-finite value the sum is.
    special: f64,
}

impl Partials {
    fn add(&mut self, mut x: f64) {
        if !x.is_finite() || self.special != 0.0 {
            self.special += x;
            return;
        }
        let mut kept = 0;
        for j in 0..self.partials.len() {
            let mut y = self.partials[j];
            if x.abs() < y.abs() {
                std::mem::swap(&mut x, &mut y);
            }
            // Knuth's two-sum, exact for |x| ≥ |y|: x + y = hi + lo.
            let hi = x + y;
            let lo = y - (hi - x);
            if lo != 0.0 {
                self.partials[kept] = lo;
                kept += 1;
            }
            x = hi;
        }
        self.partials.truncate(kept);
        if !x.is_finite() {
            self.special = x;
        } else if x != 0.0 {
            self.partials.push(x);
        }
    }

    /// The sum, correctly rounded (half-way cases to even, across partials).
    fn value(&self) -> f64 {
        if self.special != 0.0 {
            return self.special;
        }
        let p = &self.partials;
        let Some(mut n) = p.len().checked_sub(1) else {
            return 0.0;
        };
        // From the largest partial down, while the running sum stays exact.
        let (mut hi, mut lo) = (p[n], 0.0);
        while n > 0 {
            n -= 1;
            let x = hi;
            hi = x + p[n];
            lo = p[n] - (hi - x);
            if lo != 0.0 {
                break;
            }
        }
        // hi + lo rounded to hi; if lo is half an ulp, the partials below break the tie.
        if n > 0 && ((lo < 0.0 && p[n - 1] < 0.0) || (lo > 0.0 && p[n - 1] > 0.0)) {
            let y = lo * 2.0;
            let x = hi + y;
            if y == x - hi {
                hi = x;
            }
        }
        hi
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The exact sum of values from [`scaled_integers`] (integers once scaled by 2³⁰), rounded
    /// once.
    fn exact(xs: &[f64]) -> f64 {
        let s: i128 = xs.iter().map(|x| (x * 2f64.powi(30)) as i128).sum();
        s as f64 / 2f64.powi(30)
    }

    /// Values m·2^e, |m| < 2⁵³, e in −30..38: integers at the scale 2³⁰ (whose sums fit an
    /// i128), and sums whose rounding is hard (mixed magnitudes, cancellation, ties).
    fn scaled_integers() -> impl Strategy<Value = Vec<f64>> {
        prop::collection::vec(
            (-(1i64 << 53) + 1..(1i64 << 53), -30i32..38)
                .prop_map(|(m, e)| m as f64 * 2f64.powi(e)),
            0..60,
        )
    }

    /// Any finite values, subnormal to huge.
    fn any_finite() -> impl Strategy<Value = Vec<f64>> {
        let finite = prop::num::f64::NORMAL | prop::num::f64::SUBNORMAL | prop::num::f64::ZERO;
        prop::collection::vec(finite, 0..40)
    }

    fn sum_of(xs: &[f64]) -> Sum {
        let mut s = Sum::default();
        for x in xs {
            s.add(*x);
        }
        s
    }

    /// `xs` shuffled by `seed`, cut at `cut` into two sums, merged: the same value and stored
    /// form as one pass, and the stored form reads back to the same sum.
    fn order_free(xs: &[f64], cut: usize, seed: u64) -> Result<(), TestCaseError> {
        let one = sum_of(xs);
        let mut shuffled = xs.to_vec();
        for i in (1..shuffled.len()).rev() {
            let j = crate::sampling::pcg::pcg((seed + i as u64) as u32) as usize % (i + 1);
            shuffled.swap(i, j);
        }
        let cut = cut.min(xs.len());
        let mut a = sum_of(&shuffled[..cut]);
        a.merge(&sum_of(&shuffled[cut..]));
        prop_assert_eq!(a.value().to_bits(), one.value().to_bits());
        let stored = serde_json::to_string(&a).unwrap();
        prop_assert_eq!(&stored, &serde_json::to_string(&one).unwrap());
        let back: Sum = serde_json::from_str(&stored).unwrap();
        prop_assert_eq!(back.expansion(), one.expansion());
        Ok(())
    }

    proptest! {
        #[test]
        fn sums_are_correctly_rounded(xs in scaled_integers(), cut in 0usize..60, seed in 0u64..1000) {
            prop_assert_eq!(sum_of(&xs).value(), exact(&xs));
            order_free(&xs, cut, seed)?;
        }

        #[test]
        fn sums_of_any_values_are_order_free(xs in any_finite(), cut in 0usize..40, seed in 0u64..1000) {
            order_free(&xs, cut, seed)?;
        }
    }

    #[test]
    fn ties_round_to_even_across_digits() {
        // 1 + 2⁻⁵³ is half-way: to even (1); a tiny positive rest rounds it up.
        assert_eq!(sum_of(&[1.0, 2f64.powi(-53)]).value(), 1.0);
        let up = sum_of(&[1.0, 2f64.powi(-53), 2f64.powi(-100)]).value();
        assert_eq!(up, 1.0 + f64::EPSILON);
        assert_eq!(sum_of(&[1e16, 1.0, -1e16, 1e-16]).value(), 1.0 + 1e-16);
        let mut s = sum_of(&[1e16]);
        for _ in 0..1000 {
            s.add(1.0);
        }
        s.add(-1e16);
        assert_eq!(s.value(), 1000.0);
        assert_eq!(s.expansion(), [1000.0]);
        let third = sum_of(&[1.0 / 3.0, 1e-30]);
        assert_eq!(third.expansion(), [1.0 / 3.0, 1e-30]);
    }

    #[test]
    fn the_range_of_f64_and_beyond() {
        let tiny = f64::from_bits(1);
        assert_eq!(sum_of(&[tiny, tiny, tiny]).value(), 3.0 * tiny);
        assert_eq!(sum_of(&[-tiny, 2.0, tiny]).value(), 2.0);
        // Past f64's range and back: exact in any order.
        for xs in [
            [f64::MAX, f64::MAX, -f64::MAX],
            [f64::MAX, -f64::MAX, f64::MAX],
        ] {
            assert_eq!(sum_of(&xs).value(), f64::MAX);
        }
        assert_eq!(sum_of(&[f64::MAX, f64::MAX]).value(), f64::INFINITY);
        assert_eq!(sum_of(&[-f64::MAX, -f64::MAX]).value(), f64::NEG_INFINITY);
        assert_eq!(
            sum_of(&[-f64::MAX, -1e300]).expansion(),
            [f64::NEG_INFINITY]
        );
    }

    #[test]
    fn non_finite_values() {
        assert_eq!(sum_of(&[1.0, f64::INFINITY, 2.0]).value(), f64::INFINITY);
        assert!(sum_of(&[f64::INFINITY, 1.0, f64::NEG_INFINITY])
            .value()
            .is_nan());
        assert!(sum_of(&[1.0, f64::NAN]).value().is_nan());
        let mut a = sum_of(&[1.0]);
        a.merge(&sum_of(&[f64::NEG_INFINITY]));
        assert_eq!(a.value(), f64::NEG_INFINITY);
        // Stored and read back, the infinities and NaN are kept.
        for s in [sum_of(&[f64::NEG_INFINITY]), sum_of(&[f64::NAN])] {
            let js = serde_json::to_string(&s).unwrap();
            let back: Sum = serde_json::from_str(&js).unwrap();
            assert_eq!(back.value().to_bits(), s.value().to_bits(), "{js}");
        }
    }

    /// Many additions of one sign, carried often, merged in parts.
    #[test]
    fn carries_keep_the_sum() {
        let xs: Vec<f64> = (0..5000).map(|i| 1.0 - (i as f64) * 1e-17).collect();
        let mut parts = [Sum::default(), Sum::default(), Sum::default()];
        for (i, x) in xs.iter().enumerate() {
            parts[i % 3].add(*x);
        }
        let [mut a, b, c] = parts;
        a.merge(&b);
        a.merge(&c);
        // Σ (1 − i·1e-17) = 5000 − 1e-17 · 5000·4999/2, to within the terms' own rounding.
        let want = 5000.0 - 1e-17 * 12_497_500.0;
        assert!((a.value() - want).abs() < 1e-12, "{}", a.value());
        assert_eq!(a.value(), sum_of(&xs).value());
        assert!(a.digits.len() <= 6, "{} digits", a.digits.len());
    }
}
