// flapsweep kernel, wing kinematics: the pieces every family shares and the dispatch (twin:
// src/core/kinematics/mod.rs, function for function). A jet is vec3(value, d/dt, d²/dt²) (twin:
// kinematics::Jet). Each family's functions follow in shaders/kinematics/<family>.wgsl.

// Twin: kinematics::Angles, as three jets.
struct Angles {
    phi: vec3<f32>,
    theta: vec3<f32>,
    psi: vec3<f32>,
}

// Twin: kinematics::Jet::offset.
fn offset(j: vec3<f32>, c: f32) -> vec3<f32> {
    return vec3(j.x + c, j.y, j.z);
}

struct Harmonic {
    c: vec3<f32>,
    s: vec3<f32>,
}

// Twin: kinematics::harmonic — cos and sin of 2π(mτ + phase) as jets in time.
fn harmonic(m: f32, n: f32, tau: f32, phase: f32) -> Harmonic {
    let x = m * tau + phase;
    let c = cos_cyc(x);
    let s = sin_cyc(x);
    let w = TAU * m * n;
    let w2 = w * w;
    return Harmonic(vec3(c, -w * s, -w2 * c), vec3(s, w * c, -w2 * s));
}

// Twin: kinematics::deviation.
fn deviation(n: f32, tau: f32, stroke: vec3<f32>) -> vec3<f32> {
    let amp = rad(p[S_DEVIATION_AMPLITUDE]) * 0.5;
    let beta = p[S_DEVIATION_PHASE] / 360.0;
    let c = harmonic(2.0, n, tau, beta).c;
    return c * amp + stroke * p[S_DEVIATION_SLOPE] + vec3(rad(p[S_DEVIATION_OFFSET]), 0.0, 0.0);
}

// Twin: kinematics::psi_from_alpha_mid.
fn psi_from_alpha_mid() -> f32 {
    return rad(90.0 - p[S_ALPHA_MID]);
}

// Twin: kinematics::angles.
fn angles(t: f32) -> Angles {
    let n = p[S_FREQUENCY];
    let tau = n * t;
    switch choice(S_FAMILY) {
        case FAMILY_BERMAN_WANG: { return family_berman_wang(n, tau); }
        case FAMILY_SANE_DICKINSON: { return family_sane_dickinson(n, tau); }
        case FAMILY_CONSTANT_ROTATION: { return family_constant_rotation(t); }
        case FAMILY_FOURIER: { return family_fourier(n, tau); }
        case FAMILY_TWO_ACTUATOR: { return family_two_actuator(n, tau); }
        case FAMILY_SINUSOID, default: { return family_sinusoid(n, tau); }
    }
}

// Twin: kinematics::period.
fn period() -> f32 {
    return 1.0 / p[S_FREQUENCY];
}
