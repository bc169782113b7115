// flapsweep kernel, kinematics family `two-actuator`.
// Twin: src/core/kinematics/two_actuator.rs, function for function.

// Twin: kinematics::two_actuator::family_two_actuator.
fn family_two_actuator(n: f32, tau: f32) -> Angles {
    let half_v = p[S_VOLTAGE_P_P] * 0.5;
    let lag = p[S_ACTUATOR_PHASE] / 360.0;
    let v1 = harmonic(1.0, n, tau, 0.0).c * half_v;
    let v2 = harmonic(1.0, n, tau, -lag).c * half_v;
    let stroke = (v1 + v2) * (rad(p[S_STROKE_GAIN]) * 0.5);
    let psi = (v2 + v1 * -1.0) * rad(p[S_ROTATION_GAIN]);
    let theta = deviation(n, tau, stroke);
    return Angles(offset(stroke, rad(p[S_STROKE_OFFSET])), theta, psi);
}
