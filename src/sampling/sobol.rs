//! The Sobol' sequence (Bratley & Fox's gray-code-free form: x = ⊕ of the direction numbers of
//! the set bits of the index), with Joe & Kuo's primitive polynomials and initial direction
//! numbers (new-joe-kuo-6.21201, first 16 dimensions), and a random digital shift per seed.
//! The kernel receives the same direction numbers in a buffer and computes the same bits.

/// Dimensions available.
pub const MAX_DIMS: usize = 16;
/// Bits per coordinate.
pub const BITS: usize = 32;

/// (degree s, polynomial a, initial m_1..m_s) for dimensions 2..=16 (dimension 1 is van der Corput).
const JOE_KUO: [(u32, u32, &[u32]); MAX_DIMS - 1] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
    (5, 11, &[1, 1, 5, 1, 1]),
    (5, 13, &[1, 1, 1, 3, 11]),
    (5, 14, &[1, 3, 5, 5, 31]),
    (6, 1, &[1, 3, 3, 9, 7, 49]),
    (6, 13, &[1, 1, 1, 15, 21, 21]),
    (6, 16, &[1, 3, 1, 13, 27, 49]),
];

/// Direction numbers v[dim][bit] (as 32-bit fractions).
pub fn direction_numbers() -> Vec<[u32; BITS]> {
    let mut out = Vec::with_capacity(MAX_DIMS);
    let mut first = [0u32; BITS];
    for (i, v) in first.iter_mut().enumerate() {
        *v = 1u32 << (31 - i);
    }
    out.push(first);
    for &(s, a, m_init) in JOE_KUO.iter() {
        let s = s as usize;
        let mut v = [0u32; BITS];
        for i in 0..s.min(BITS) {
            v[i] = m_init[i] << (31 - i);
        }
        for i in s..BITS {
            let mut x = v[i - s] ^ (v[i - s] >> s);
            for k in 1..s {
                if (a >> (s - 1 - k)) & 1 == 1 {
                    x ^= v[i - k];
                }
            }
            v[i] = x;
        }
        out.push(v);
    }
    out
}

/// The digital shift of dimension `dim` for `seed` (0 for seed 0, so seed 0 is plain Sobol').
pub fn shift(seed: u64, dim: usize) -> u32 {
    if seed == 0 {
        0
    } else {
        super::pcg::pcg(
            super::pcg::pcg(seed as u32 ^ super::pcg::pcg((seed >> 32) as u32)) ^ dim as u32,
        )
    }
}

/// Coordinate `dim` of point `index` in [0, 1), rounded to 24 bits (exact in f32).
pub fn point(index: u64, dim: usize, seed: u64) -> f64 {
    thread_local! {
        static V: Vec<[u32; BITS]> = direction_numbers();
    }
    assert!(
        dim < MAX_DIMS,
        "Sobol' sampling supports at most {MAX_DIMS} axes"
    );
    let bits = V.with(|v| {
        let mut x = 0u32;
        let mut i = index as u32;
        let mut b = 0;
        while i != 0 {
            if i & 1 == 1 {
                x ^= v[dim][b];
            }
            i >>= 1;
            b += 1;
        }
        x
    }) ^ shift(seed, dim);
    (bits >> 8) as f64 / (1u32 << 24) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every dimension of the first 2^k points is a (0, k, 1)-net: one point in each interval
    /// [i/2^k, (i+1)/2^k). This holds only if the direction numbers are valid.
    #[test]
    fn each_dimension_is_stratified() {
        for dim in 0..MAX_DIMS {
            for k in [4u32, 8, 10] {
                let n = 1usize << k;
                let mut seen = vec![false; n];
                for i in 0..n {
                    let cell = (point(i as u64, dim, 0) * n as f64) as usize;
                    assert!(!seen[cell], "dim {dim}, 2^{k} points: cell {cell} twice");
                    seen[cell] = true;
                }
            }
        }
    }

    /// Pairs of dimensions: the first 2^(2m) points put the same number of points in each of
    /// the 2^m × 2^m squares only approximately, but never leave a square empty at m = 2.
    #[test]
    fn two_dimensional_projections_fill_coarse_squares() {
        for d1 in 0..MAX_DIMS {
            for d2 in (d1 + 1)..MAX_DIMS {
                let mut counts = [0usize; 16];
                for i in 0..256u64 {
                    let a = (point(i, d1, 0) * 4.0) as usize;
                    let b = (point(i, d2, 0) * 4.0) as usize;
                    counts[a * 4 + b] += 1;
                }
                assert!(counts.iter().all(|&c| c > 0), "dims {d1},{d2}: {counts:?}");
            }
        }
    }
}
