// flapsweep kernel, kinematics family `sinusoid`.
// Twin: src/core/kinematics/sinusoid.rs, function for function.

// Twin: kinematics::sinusoid::stroke_sinusoid.
fn stroke_sinusoid(amp: f32, n: f32, tau: f32) -> vec3<f32> {
    return harmonic(1.0, n, tau, 0.0).c * amp;
}

// Twin: kinematics::sinusoid::rotation_sinusoid.
fn rotation_sinusoid(psi_m: f32, rho: f32, n: f32, tau: f32) -> vec3<f32> {
    return harmonic(1.0, n, tau, rho).s * psi_m;
}

// Twin: kinematics::sinusoid::family_sinusoid.
fn family_sinusoid(n: f32, tau: f32) -> Angles {
    let stroke = stroke_sinusoid(rad(p[S_STROKE_AMPLITUDE]) * 0.5, n, tau);
    let theta = deviation(n, tau, stroke);
    let psi = rotation_sinusoid(rad(p[S_ROTATION_AMPLITUDE]), p[S_ROTATION_PHASE], n, tau);
    return Angles(offset(stroke, rad(p[S_STROKE_OFFSET])), theta, psi);
}
