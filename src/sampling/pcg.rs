//! The PCG hash and the counter-based uniform numbers of `sampling.mode = "random"`.

/// A counter-based uniform number in [0, 1) from (seed, index, axis): PCG-style hashing of the
/// triple, 24 bits of result (exact in f32; the kernel computes the same bits).
pub fn unit_hash(seed: u64, index: u64, axis: u64) -> f64 {
    let lo = index as u32;
    let hi = (index >> 32) as u32;
    let mut h = pcg(lo ^ pcg(hi ^ pcg(axis as u32 ^ pcg(seed as u32 ^ pcg((seed >> 32) as u32)))));
    h = pcg(h);
    (h >> 8) as f64 / (1u32 << 24) as f64
}

/// The PCG hash of Jarzynski & Olano 2020 (the kernel's `pcg`).
pub fn pcg(v: u32) -> u32 {
    let state = v.wrapping_mul(747796405).wrapping_add(2891336453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277803737);
    (word >> 22) ^ word
}
