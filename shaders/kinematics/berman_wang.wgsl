// flapsweep kernel, kinematics family `berman-wang`.
// Twin: src/core/kinematics/berman_wang.rs, function for function.

// Twin: kinematics::berman_wang::asinc — asin(u)/u with its series near 0.
fn asinc(u: f32) -> f32 {
    if abs(u) < 1e-4 {
        return 1.0 + u * u / 6.0;
    }
    return asin_(u) / u;
}

// Twin: kinematics::berman_wang::tanh_safe — tanh_ with its argument clamped to ±20.
fn tanh_safe(u: f32) -> f32 {
    return tanh_(clamp(u, -20.0, 20.0));
}

// Twin: kinematics::berman_wang::tanhc — tanh(u)/u with its series near 0.
fn tanhc(u: f32) -> f32 {
    if abs(u) < 1e-4 {
        return 1.0 - u * u / 3.0;
    }
    return tanh_safe(u) / u;
}

// Twin: kinematics::berman_wang::stroke_berman_wang.
fn stroke_berman_wang(amp: f32, k: f32, n: f32, tau: f32) -> vec3<f32> {
    let c = harmonic(1.0, n, tau, 0.0).c;
    let kc = k * c.x;
    let w = sqrt(1.0 - kc * kc);
    let g = 1.0 / asinc(k);
    let v = amp * c.x * asinc(kc) * g;
    let d = amp * g * c.y / w;
    let dd = amp * g * (c.z / w + k * k * c.x * c.y * c.y / (w * w * w));
    return vec3(v, d, dd);
}

// Twin: kinematics::berman_wang::rotation_berman_wang.
fn rotation_berman_wang(psi_m: f32, c_eta: f32, rho: f32, n: f32, tau: f32) -> vec3<f32> {
    let s = harmonic(1.0, n, tau, rho).s;
    let u = c_eta * s.x;
    let th = tanh_safe(u);
    let sech2 = 1.0 - th * th;
    let g = 1.0 / tanhc(c_eta);
    let v = psi_m * s.x * tanhc(u) * g;
    let d = psi_m * g * sech2 * s.y;
    let dd = psi_m * g * sech2 * (s.z - 2.0 * c_eta * th * s.y * s.y);
    return vec3(v, d, dd);
}

// Twin: kinematics::berman_wang::family_berman_wang.
fn family_berman_wang(n: f32, tau: f32) -> Angles {
    let amp = rad(p[S_STROKE_AMPLITUDE]) * 0.5;
    let stroke = stroke_berman_wang(amp, p[S_STROKE_SHAPE_K], n, tau);
    let theta = deviation(n, tau, stroke);
    let psi = rotation_berman_wang(psi_from_alpha_mid(), p[S_ROTATION_SHAPE_C_ETA], p[S_ROTATION_PHASE], n, tau);
    return Angles(offset(stroke, rad(p[S_STROKE_OFFSET])), theta, psi);
}
