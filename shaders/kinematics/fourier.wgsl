// flapsweep kernel, kinematics family `fourier`.
// Twin: src/core/kinematics/fourier.rs, function for function.

// Twin: kinematics::fourier::fourier_series; `angle` 0 φ, 1 θ, 2 ψ.
fn fourier_series(angle: u32, terms: u32, n: f32, tau: f32) -> vec3<f32> {
    let o = angle * FOURIER_STRIDE;
    var j = vec3(fourier_coeff(o), 0.0, 0.0);
    for (var k = 0u; k < min(terms, MAX_FOURIER_TERMS); k = k + 1u) {
        let h = harmonic(f32(k + 1u), n, tau, 0.0);
        j = j + h.c * fourier_coeff(o + 1u + k) + h.s * fourier_coeff(o + 1u + MAX_FOURIER_TERMS + k);
    }
    return j;
}

// Twin: kinematics::fourier::family_fourier.
fn family_fourier(n: f32, tau: f32) -> Angles {
    let terms = sweep.fourier_terms;
    return Angles(fourier_series(0u, terms, n, tau), fourier_series(1u, terms, n, tau), fourier_series(2u, terms, n, tau));
}
