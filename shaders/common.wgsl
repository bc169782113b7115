// flapsweep kernel, part 1: bindings and small helpers. gpu::wgsl assembles the module: the
// constants generated from Rust (slots S_*, option and family ids, table layouts, SD02 Table 1),
// then this file, shaders/kinematics/ (mod, then each family) and shaders/model.wgsl.
// Every function here has a twin of the same name in src/ (named beside it).

// Twin: gpu::SweepUniforms.
struct Sweep {
    n_axes: u32,
    time_samples: u32,
    n_elements: u32,
    row_width: u32,
    count: u32,
    sampling: u32,
    seed_lo: u32,
    seed_hi: u32,
    index_lo: u32,
    index_hi: u32,
    axis_line: u32,
    fourier_terms: u32,
    // The pose pre-pass's runs (gpu::Runs): consecutive combinations that share their
    // kinematics (gpu::pose_run_len; 0 or 1: none share, `poses` is not read), where the
    // dispatch's first combination is in its run (first mod run_len), and the runs it touches.
    run_len: u32,
    run_offset: u32,
    n_runs: u32,
    _pad: u32,
    start_digits: array<vec4<u32>, MAX_AXES / 4u>,
}

// Twin: gpu::AxisGpu.
struct Axis {
    slot: u32,
    n: u32,
    offset: u32,
    flags: u32,
    lo: f32,
    hi: f32,
    pad0: u32,
    pad1: u32,
}

// Twin: gpu::ElementGpu (wing::Element in f32).
struct Element {
    r_hat: f32,
    w_hat: f32,
    c_hat: f32,
    x0_hat: f32,
}

@group(0) @binding(0) var<uniform> sweep: Sweep;
@group(0) @binding(1) var<storage, read> base: array<f32>;
@group(0) @binding(2) var<storage, read> axes: array<Axis>;
@group(0) @binding(3) var<storage, read> axis_values: array<f32>;
@group(0) @binding(4) var<storage, read> elements: array<Element>;
// Fourier coefficients (f32 bits), then the Sobol' direction numbers.
@group(0) @binding(5) var<storage, read> tables: array<u32>;
@group(0) @binding(6) var<storage, read_write> rows: array<f32>;
// The pose pre-pass's poses: run r's at instant i are POSE_FLOATS floats from
// (r·time_samples + i)·POSE_FLOATS (`pose_main`, `load_pose`).
@group(0) @binding(7) var<storage, read_write> poses: array<f32>;

// This invocation's parameter vector (twin: params::Params<f32>).
var<private> p: array<f32, N_SLOTS>;

// Twin: params::Params::choice.
fn choice(s: u32) -> u32 {
    return u32(max(round(p[s]), 0.0));
}

// Twin: real::rad.
fn rad(deg: f32) -> f32 {
    return deg * DEG;
}

// Twin: real::poly_sin_cos_cyc — sin(2πx) and cos(2πx) for |x| ≤ 1/2 by one quadrant
// reduction and Taylor polynomials on |θ| ≤ π/4. The kernel uses no built-in sin/cos: WGSL
// specifies them only to 2⁻¹¹ absolute, and this way the CPU f32 mirror computes the same numbers.
// The Horner steps are written a·b + c, which WGSL lets the driver fuse as real::horner does:
// the `fma` built-in ran 10× slower on lavapipe (Vulkan).
fn poly_sin_cos_cyc(x: f32) -> vec2<f32> {
    let q = floor(4.0 * x + 0.5);
    let t = TAU * (x - 0.25 * q);
    let t2 = t * t;
    let s = t * (1.0 + t2 * (-1.0 / 6.0 + t2 * (1.0 / 120.0 + t2 * (-1.0 / 5040.0 + t2 * (1.0 / 362880.0)))));
    let c = 1.0 + t2 * (-0.5 + t2 * (1.0 / 24.0 + t2 * (-1.0 / 720.0 + t2 * (1.0 / 40320.0 + t2 * (-1.0 / 3628800.0)))));
    let odd = abs(q) == 1.0;
    let sv = select(s, c, odd);
    let cv = select(c, s, odd);
    return vec2(select(sv, -sv, q < -0.5 || q > 1.5), select(cv, -cv, q < -1.5 || q > 0.5));
}

// Twin: real::sin_cyc — sin(2πx), x in cycles, reduced to [−1/2, 1/2) first.
fn sin_cyc(x: f32) -> f32 {
    return poly_sin_cos_cyc(x - floor(x + 0.5)).x;
}

// Twin: real::cos_cyc (f32::cos_reduced).
fn cos_cyc(x: f32) -> f32 {
    return poly_sin_cos_cyc(x - floor(x + 0.5)).y;
}

// Twin: real::sin_rad.
fn sin_rad(x: f32) -> f32 {
    return sin_cyc(x * (1.0 / TAU));
}

// Twin: real::cos_rad.
fn cos_rad(x: f32) -> f32 {
    return cos_cyc(x * (1.0 / TAU));
}

// Twin: real::poly_atan_ratio — atan(lo / hi) for 0 ≤ lo ≤ hi (0 when hi = 0), one division.
fn poly_atan_ratio(lo: f32, hi: f32) -> f32 {
    let big = lo > 0.41421357 * hi;
    let num = select(lo, lo - hi, big);
    let den = select(hi, lo + hi, big);
    let w = select(0.0, num / den, den > 0.0);
    let w2 = w * w;
    let p = w * (1.0 + w2 * (-1.0 / 3.0 + w2 * (1.0 / 5.0 + w2 * (-1.0 / 7.0 + w2 * (1.0 / 9.0 + w2 * (-1.0 / 11.0 + w2 * (1.0 / 13.0 + w2 * (-1.0 / 15.0))))))));
    return select(p, PI / 4.0 + p, big);
}

// Twin: real::atan2_pos — atan2(y, x) for y, x ≥ 0 (0 at the origin).
fn atan2_pos(y: f32, x: f32) -> f32 {
    let a = poly_atan_ratio(min(y, x), max(y, x));
    return select(PI / 2.0 - a, a, y <= x);
}

// |t| with the sign of u (twin: f32::copysign for t ≥ 0).
fn copysign_(t: f32, u: f32) -> f32 {
    return bitcast<f32>(bitcast<u32>(t) | (bitcast<u32>(u) & 0x80000000u));
}

// Twin: real::poly_asin — atan2(|u|, √((1 − |u|)(1 + |u|))) with the sign of u. The kernel
// uses no built-in asin, tanh or exp.
fn asin_(u: f32) -> f32 {
    let a = abs(u);
    let w = sqrt(max((1.0 - a) * (1.0 + a), 0.0));
    return copysign_(atan2_pos(a, w), u);
}

// Twin: real::poly_exp — e^x for −87 ≤ x ≤ 88: x = k ln 2 + r (Cody–Waite), Taylor degree 7
// in r, times 2^k (ldexp is exact).
fn poly_exp(x: f32) -> f32 {
    let k = floor(x * LOG2E + 0.5);
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let e = 1.0 + r * (1.0 + r * (1.0 / 2.0 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0 + r * (1.0 / 5040.0)))))));
    return ldexp(e, i32(k));
}

// Twin: real::poly_tanh — Taylor to u¹⁵ below |u| = 1/2, 1 − 2/(e^{2|u|} + 1) above, |u|
// clamped to 10, the sign of u restored.
fn poly_tanh(u: f32) -> f32 {
    let a = select(abs(u), 10.0, abs(u) > 10.0);
    let a2 = a * a;
    let series = a * (1.0 + a2 * (-1.0 / 3.0 + a2 * (2.0 / 15.0 + a2 * (-17.0 / 315.0 + a2 * (62.0 / 2835.0 + a2 * (-1382.0 / 155925.0 + a2 * (21844.0 / 6081075.0 + a2 * (-929569.0 / 638512875.0))))))));
    let far = 1.0 - 2.0 / (poly_exp(2.0 * a) + 1.0);
    return copysign_(select(far, series, a < 0.5), u);
}

// Twin: real::tanh (f32: poly_tanh).
fn tanh_(u: f32) -> f32 {
    return poly_tanh(u);
}

// Twin: model::sgn — +1, −1, or 0 at 0.
fn sgn(x: f32) -> f32 {
    return sign(x);
}

// True for ±∞ and NaN, from the bits (WGSL may assume floats are finite, so no x != x).
fn not_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) == 0x7f800000u;
}

fn fourier_coeff(i: u32) -> f32 {
    return bitcast<f32>(tables[i]);
}

// Twin: spec::pcg (Jarzynski & Olano 2020).
fn pcg(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// Twin: spec::unit_hash — 24 random bits as a float in [0, 1).
fn unit_hash(index_lo: u32, index_hi: u32, axis: u32) -> f32 {
    var h = pcg(index_lo ^ pcg(index_hi ^ pcg(axis ^ pcg(sweep.seed_lo ^ pcg(sweep.seed_hi)))));
    h = pcg(h);
    return f32(h >> 8u) / 16777216.0;
}

// Twin: sobol::point — coordinate `dim` of point `index`, digitally shifted.
fn sobol_point(index: u32, dim: u32, shift: u32) -> f32 {
    var x = 0u;
    var i = index;
    var b = 0u;
    loop {
        if i == 0u { break; }
        if (i & 1u) == 1u {
            x = x ^ tables[SOBOL_OFFSET + dim * SOBOL_BITS + b];
        }
        i = i >> 1u;
        b = b + 1u;
    }
    return f32((x ^ shift) >> 8u) / 16777216.0;
}
