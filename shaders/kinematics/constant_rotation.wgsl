// flapsweep kernel, kinematics family `constant-rotation`.
// Twin: src/core/kinematics/constant_rotation.rs, function for function.

// Twin: kinematics::constant_rotation::family_constant_rotation.
fn family_constant_rotation(t: f32) -> Angles {
    let rate = p[S_TIP_SPEED] / p[S_WING_LENGTH];
    let omega = p[S_ANGULAR_VELOCITY];
    let phi = vec3(rad(p[S_STROKE_OFFSET]) - rate * t, -rate, 0.0);
    let psi = vec3(0.5 * PI - omega * t, -omega, 0.0);
    return Angles(phi, vec3(0.0), psi);
}
