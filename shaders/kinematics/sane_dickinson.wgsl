// flapsweep kernel, kinematics family `sane-dickinson`.
// Twin: src/core/kinematics/sane_dickinson.rs, function for function.

// Twin: kinematics::sane_dickinson::rotation_sane_dickinson.
fn rotation_sane_dickinson(psi_m: f32, dur: f32, rho: f32, n: f32, tau: f32) -> vec3<f32> {
    let q = 2.0 * (tau + rho);
    let k = round(q);
    let r = q - k;
    let parity = k - 2.0 * floor(k * 0.5);
    let sigma = 1.0 - 2.0 * parity;
    let x = clamp(r * 0.5 / dur + 0.5, 0.0, 1.0);
    let f = x - sin_cyc(x) / TAU;
    let f1 = 1.0 - cos_cyc(x);
    let f2 = TAU * sin_cyc(x);
    let xd = n / dur;
    let a = sigma * psi_m;
    return vec3(a * (2.0 * f - 1.0), a * 2.0 * f1 * xd, a * 2.0 * f2 * xd * xd);
}

// Twin: kinematics::sane_dickinson::family_sane_dickinson.
fn family_sane_dickinson(n: f32, tau: f32) -> Angles {
    let amp = rad(p[S_STROKE_AMPLITUDE]) * 0.5;
    let stroke = stroke_berman_wang(amp, p[S_STROKE_SHAPE_K], n, tau);
    let theta = deviation(n, tau, stroke);
    let psi = rotation_sane_dickinson(psi_from_alpha_mid(), p[S_ROTATION_DURATION], p[S_ROTATION_PHASE], n, tau);
    return Angles(offset(stroke, rad(p[S_STROKE_OFFSET])), theta, psi);
}
