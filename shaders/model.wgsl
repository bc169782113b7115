// flapsweep kernel, the quasi-steady blade-element model and the sweep entry point.
// Twin: src/core/model.rs, function for function, term for term, in the same order.

// The options of the element loop, compiled in when a sweep fixes them (pipeline-overridable
// constants set by gpu::Gpu::prepare, like the fast path's const generics), so that their
// branches fold away; DYNAMIC (generated): read per combination (the option is a swept axis).
override TRANSLATIONAL: u32 = DYNAMIC;
override ROTATIONAL: u32 = DYNAMIC;
override ROTATION_RATE: u32 = DYNAMIC;
// True in the pipeline that loads the poses of the pre-pass (`pose_main`, gpu::Options::
// share_poses); false: the load path folds away and every combination computes its poses.
override SHARE_POSES: bool = false;

// `fixed` if the pipeline fixes the option, else the combination's choice in slot `s`.
fn option(fixed: u32, s: u32) -> u32 {
    if fixed != DYNAMIC {
        return fixed;
    }
    return choice(s);
}

// Twin: model::force_coefficients — (C_L, C_D) at the folded angle of attack; the Dickinson
// form takes lift = (c0, c1), drag = (d0, d1) from Consts.
fn force_coefficients(coeff_set: u32, lift: vec2<f32>, drag: vec2<f32>, alpha: f32, sin_a: f32, cos_a: f32) -> vec2<f32> {
    switch coeff_set {
        case TRANS_WHITNEY_WOOD2010: {
            let cl = WHITNEY_WOOD2010_LIFT * (2.0 * sin_a * cos_a);
            let cd = WHITNEY_WOOD2010_DRAG_EDGE_ON * cos_a * cos_a + WHITNEY_WOOD2010_DRAG_BROADSIDE * sin_a * sin_a;
            return vec2(cl, cd);
        }
        case TRANS_WANG2004: {
            let cl = WANG2004_LIFT * (2.0 * sin_a * cos_a);
            let cd = WANG2004_DRAG_MEAN - (cos_a * cos_a - sin_a * sin_a);
            return vec2(cl, cd);
        }
        case TRANS_DICKINSON1999, TRANS_DICKINSON_FORM, default: {
            let alpha_cyc = alpha * (1.0 / TAU);
            let cl = lift.x + lift.y * sin_cyc(DICKINSON1999_LIFT_RATE * alpha_cyc - DICKINSON1999_LIFT_PHASE_DEG / 360.0);
            let cd = drag.x + drag.y * cos_cyc(DICKINSON1999_DRAG_RATE * alpha_cyc - DICKINSON1999_DRAG_PHASE_DEG / 360.0);
            return vec2(cl, cd);
        }
    }
}

// Twin: model::sd02_line — slope and intercept of SD02 Table 1 at ω̂ = rate_cbar / u_tip.
fn sd02_line(rate_cbar: f32, u_tip: f32) -> vec2<f32> {
    var slope = SD02_TABLE1[0].y;
    var intercept = SD02_TABLE1[0].z;
    for (var i = 1u; i < SD02_TABLE1_ROWS; i = i + 1u) {
        let lo = SD02_TABLE1[i - 1u];
        let hi = SD02_TABLE1[i];
        if rate_cbar >= lo.x * u_tip {
            let span = (hi.x - lo.x) * u_tip;
            var f = 1.0;
            if span > 0.0 {
                f = min((rate_cbar - lo.x * u_tip) / span, 1.0);
            }
            slope = lo.y + (hi.y - lo.y) * f;
            intercept = lo.z + (hi.z - lo.z) * f;
        }
    }
    return vec2(slope, intercept);
}

// Twin: model::rotational_coefficient.
fn rotational_coefficient(model: u32, c_const: f32, theory_scale: f32, x0: f32, rate_cbar: f32, u_tip: f32) -> f32 {
    switch model {
        case ROT_CONSTANT: { return c_const; }
        case ROT_MEASURED: {
            let line = sd02_line(rate_cbar, u_tip);
            return line.x * x0 + line.y;
        }
        case ROT_THEORY, default: { return theory_scale * (PI * (ROT_THEORY_NEUTRAL_AXIS - x0)); }
    }
}

// Twin: model::rotational_drag_chord — ∫ ξ|ξ| dξ over the chord, (|1 − x̂0|³ − |x̂0|³)/3.
fn rotational_drag_chord(x0: f32) -> f32 {
    let te = abs(1.0 - x0);
    let le = abs(x0);
    return (te * te * te - le * le * le) * (1.0 / 3.0);
}

// Twin: model::rotational_drag — ½ C_rd ρ |ω_s| ω_s.
fn rotational_drag(k: Consts, omega_span: f32) -> f32 {
    return 0.5 * k.rot_drag * k.rho * abs(omega_span) * omega_span;
}

// Twin: model::Consts.
struct Consts {
    rho: f32,
    length: f32,
    mean_chord: f32,
    translational: u32,
    rotational: u32,
    c_rot_const: f32,
    theory_scale: f32,
    rot_drag: f32,
    axis: f32,
    added_mass: f32,
    lift: vec2<f32>,
    drag: vec2<f32>,
    centre_of_pressure: bool,
    spanwise_rate: bool,
    body_velocity: vec3<f32>,
    body_rate: vec3<f32>,
    hinge: vec3<f32>,
    wings: u32,
    // Twin of `collapse: Option<SpanMoments>`: the flag and the moments.
    collapse: bool,
    moments: SpanMoments,
    // The rotational drag's span integrals [Σ c³ I(x̂0) dr, Σ r c³ I(x̂0) dr] where it is on
    // (`drag_span`; the fast path's Ctx::drag_span).
    drag_span: vec2<f32>,
}

// Twin: model::SpanMoments (computed in f64 on the host, stored after the elements).
struct SpanMoments {
    c_r2: f32,
    c_r3: f32,
    c2: f32,
    c2_r: f32,
    c2_r2: f32,
}

// Twin: model::collapses.
fn collapses(k: Consts) -> bool {
    return all(k.body_velocity == vec3(0.0)) && (all(k.body_rate == vec3(0.0)) || all(k.hinge == vec3(0.0)));
}

// Twin: model::collapse_for — the moments follow the elements (gpu::Gpu::prepare); an axis
// line (x̂0 varying along the span) never collapses.
fn collapse_for(k: Consts) -> bool {
    return sweep.axis_line == 0u && collapses(k);
}

fn span_moments() -> SpanMoments {
    let m0 = elements[sweep.n_elements];
    let m1 = elements[sweep.n_elements + 1u];
    return SpanMoments(m0.r_hat, m0.w_hat, m0.c_hat, m0.x0_hat, m1.r_hat);
}

// Twin: model::flight_velocity — V (cos(γ + β), 0, sin(γ + β)) in stroke-plane components.
fn flight_velocity() -> vec3<f32> {
    let v = p[S_FLIGHT_SPEED];
    let path = rad(p[S_CLIMB_ANGLE] + p[S_STROKE_PLANE_ANGLE]);
    return vec3(v * cos_rad(path), 0.0, v * sin_rad(path));
}

// Twin: model::turn_xz — a stroke-plane (F_x, F_z) in axes turned by `deg` about y_s.
fn turn_xz(fx: f32, fz: f32, deg: f32) -> vec2<f32> {
    let a = rad(deg);
    let s = sin_rad(a);
    let c = cos_rad(a);
    return vec2(fx * c + fz * s, -fx * s + fz * c);
}

// Twin: model::Consts::new.
fn consts() -> Consts {
    var k: Consts;
    k.rho = p[S_DENSITY];
    k.length = p[S_WING_LENGTH];
    k.mean_chord = p[S_MEAN_CHORD];
    k.translational = option(TRANSLATIONAL, S_TRANSLATIONAL);
    k.rotational = option(ROTATIONAL, S_ROTATIONAL);
    k.c_rot_const = p[S_ROTATIONAL_COEFFICIENT];
    k.theory_scale = p[S_ROTATIONAL_THEORY_SCALE];
    k.rot_drag = p[S_ROTATIONAL_DRAG_COEFFICIENT];
    k.axis = p[S_AXIS];
    k.added_mass = select(0.0, p[S_ADDED_MASS_SCALE], p[S_ADDED_MASS] != 0.0);
    let form = k.translational == TRANS_DICKINSON_FORM;
    k.lift = select(vec2(DICKINSON1999_LIFT_MEAN, DICKINSON1999_LIFT_AMPLITUDE), vec2(p[S_LIFT_COEFFICIENT0], p[S_LIFT_COEFFICIENT1]), form);
    k.drag = select(vec2(DICKINSON1999_DRAG_MEAN, -DICKINSON1999_DRAG_AMPLITUDE), vec2(p[S_DRAG_COEFFICIENT0], p[S_DRAG_COEFFICIENT1]), form);
    k.centre_of_pressure = choice(S_TORQUE) == TORQUE_CENTRE_OF_PRESSURE;
    k.spanwise_rate = option(ROTATION_RATE, S_ROTATION_RATE) == ROTATION_RATE_SPANWISE;
    k.body_velocity = vec3(p[S_BODY_VELOCITY_X], p[S_BODY_VELOCITY_Y], p[S_BODY_VELOCITY_Z]) + flight_velocity();
    k.body_rate = vec3(rad(p[S_BODY_ROLL_RATE]), rad(p[S_BODY_PITCH_RATE]), rad(p[S_BODY_YAW_RATE]));
    k.hinge = vec3(p[S_HINGE_X], p[S_HINGE_Y], p[S_HINGE_Z]);
    k.wings = select(1u, 2u, p[S_WINGS] >= 1.5);
    k.collapse = false;
    k.moments = SpanMoments(0.0, 0.0, 0.0, 0.0, 0.0);
    k.drag_span = vec2(0.0);
    return k;
}

// Twin: fastpath::Ctx::fill's drag_span — the rotational drag's span integrals
// [Σ c³ I(x̂0) dr, Σ r c³ I(x̂0) dr] (docs/MODEL.md eq. 7.4), once per combination.
fn drag_span(k: Consts) -> vec2<f32> {
    var out = vec2(0.0);
    for (var i = 0u; i < sweep.n_elements; i = i + 1u) {
        let e = elements[i];
        let c = e.c_hat * k.mean_chord;
        let x0 = select(k.axis, e.x0_hat, sweep.axis_line != 0u);
        let f = c * c * c * rotational_drag_chord(x0) * (e.w_hat * k.length);
        out = out + vec2(f, e.r_hat * k.length * f);
    }
    return out;
}

// Twin: model::Pose.
struct Pose {
    span: vec3<f32>,
    chord: vec3<f32>,
    normal: vec3<f32>,
    omega: vec3<f32>,
    omega_dot: vec3<f32>,
}

// Twin: model::pose — Q = Rz(−φ)·Rx(−θ)·Ry(ψ) and the wing's angular velocity.
fn pose(a: Angles) -> Pose {
    let sf = sin_rad(a.phi.x);
    let cf = cos_rad(a.phi.x);
    let st = sin_rad(a.theta.x);
    let ct = cos_rad(a.theta.x);
    let sp = sin_rad(a.psi.x);
    let cp = cos_rad(a.psi.x);
    let span = vec3(-sf * ct, -cf * ct, st);
    let chord = vec3(cf * sp + sf * st * cp, -sf * sp + cf * st * cp, ct * cp);
    let normal = vec3(-cf * cp + sf * st * sp, sf * cp + cf * st * sp, ct * sp);
    let z = vec3(0.0, 0.0, 1.0);
    let x1 = vec3(cf, -sf, 0.0);
    let omega = -(z * a.phi.y) - x1 * a.theta.y - span * a.psi.y;
    let dx1 = -(cross(z, x1) * a.phi.y);
    let omega_dot = -(z * a.phi.z) - x1 * a.theta.z - dx1 * a.theta.y - span * a.psi.z - cross(omega, span) * a.psi.y;
    return Pose(span, chord, normal, omega, omega_dot);
}

// Twin: model::Section.
struct Section {
    a0: f32,
    a1: f32,
    b0: f32,
    b1: f32,
    da0: f32,
    da1: f32,
    db0: f32,
    db1: f32,
    omega_span: f32,
    omega_span_dot: f32,
}

// Twin: model::section.
fn section(w: Pose, h: vec3<f32>, v: vec3<f32>, big_omega: vec3<f32>) -> Section {
    let u0 = v + cross(big_omega, h);
    let rot = big_omega + w.omega;
    let u1 = cross(rot, w.span);
    let span_dot = cross(w.omega, w.span);
    let du1 = cross(big_omega, span_dot) + cross(w.omega_dot, w.span) + cross(w.omega, span_dot);
    let normal_dot = cross(w.omega, w.normal);
    let chord_dot = cross(w.omega, w.chord);
    var s: Section;
    s.a0 = -dot(u0, w.normal);
    s.a1 = -dot(u1, w.normal);
    s.b0 = dot(u0, w.chord);
    s.b1 = dot(u1, w.chord);
    s.da0 = -dot(u0, normal_dot);
    s.da1 = -(dot(du1, w.normal) + dot(u1, normal_dot));
    s.db0 = dot(u0, chord_dot);
    s.db1 = dot(du1, w.chord) + dot(u1, chord_dot);
    s.omega_span = dot(rot, w.span);
    s.omega_span_dot = dot(w.omega_dot, w.span) + dot(big_omega, span_dot);
    return s;
}

// Twin: model::Sums (without the error-bound sums, which only the reference keeps).
struct Sums {
    trans_c: f32,
    trans_n: f32,
    rot_n: f32,
    added_n: f32,
    moment_c: f32,
    moment_n: f32,
    power: f32,
}

// Twin: model::Local.
struct Local {
    u: f32,
    trans_c: f32,
    trans_n: f32,
    rot: f32,
}

// Twin: model::resolved — U² above the rounding level ε·Σ terms² of its terms (docs/MODEL.md §5).
fn resolved(u2: f32, terms2: f32) -> bool {
    return u2 > F32_EPSILON * terms2;
}

// Twin: model::resolved_sgn — sign(x), 0 where x² ≤ SIGN_LEVEL²·Σ terms².
fn resolved_sgn(x: f32, terms2: f32) -> f32 {
    return select(0.0, sgn(x), x * x > SIGN_LEVEL * SIGN_LEVEL * terms2);
}

// Twin: model::u0_terms2.
fn u0_terms2(k: Consts) -> f32 {
    return dot(k.body_velocity, k.body_velocity) + dot(k.body_rate, k.body_rate) * dot(k.hinge, k.hinge);
}

// Twin: model::terms2.
fn terms2(u0_t2: f32, r: f32, a1: f32, b1: f32, omega_span: f32) -> f32 {
    return u0_t2 + r * r * (a1 * a1 + b1 * b1 + omega_span * omega_span);
}

// Twin: model::local_forces — section speed, translational brackets, C_rot α̇ U sign(B).
fn local_forces(k: Consts, s: Section, ab: vec2<f32>, t2: f32, dab: vec2<f32>, x0: f32, u_tip: f32) -> Local {
    let a = ab.x;
    let b = ab.y;
    let da = dab.x;
    let db = dab.y;
    let u2 = a * a + b * b;
    let is_moving = resolved(u2, t2);
    let u = select(0.0, sqrt(u2), is_moving);
    var sin_a = 0.0;
    var cos_a = 1.0;
    var alpha = 0.0;
    if is_moving {
        sin_a = abs(a) / u;
        cos_a = abs(b) / u;
        alpha = atan2_pos(abs(a), abs(b));
    }
    let coeff = force_coefficients(k.translational, k.lift, k.drag, alpha, sin_a, cos_a);
    let cl = coeff.x;
    let cd = coeff.y;
    var rate_u = 0.0;
    if k.spanwise_rate {
        rate_u = s.omega_span * u;
    } else if is_moving {
        rate_u = (da * b - a * db) / u;
    }
    var rate = s.omega_span;
    if is_moving {
        rate = rate_u / u;
    }
    let c_rot = rotational_coefficient(k.rotational, k.c_rot_const, k.theory_scale, x0, abs(rate) * k.mean_chord, u_tip);
    let sa = resolved_sgn(a, t2);
    let sb = resolved_sgn(b, t2);
    return Local(u, cl * abs(a) * sb - cd * b, cl * abs(b) * sa + cd * a, c_rot * rate_u * sb);
}

// Twin: model::blade_elements.
fn blade_elements(k: Consts, s: Section, u_tip: f32) -> Sums {
    let half_rho = 0.5 * k.rho;
    let quarter_pi_rho = (PI / 4.0) * k.rho * k.added_mass;
    let sixteenth_pi_rho_cbar = (PI / 16.0) * k.rho * k.mean_chord * k.added_mass;
    let u0_t2 = u0_terms2(k);
    var out = Sums(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (var i = 0u; i < sweep.n_elements; i = i + 1u) {
        let e = elements[i];
        let r = e.r_hat * k.length;
        let c = e.c_hat * k.mean_chord;
        let dr = e.w_hat * k.length;
        let x0 = select(k.axis, e.x0_hat, sweep.axis_line != 0u);

        let a = s.a0 + r * s.a1;
        let b = s.b0 + r * s.b1;
        let da = s.da0 + r * s.da1;
        let db = s.db0 + r * s.db1;
        let t2 = terms2(u0_t2, r, s.a1, s.b1, s.omega_span);
        let l = local_forces(k, s, vec2(a, b), t2, vec2(da, db), x0, u_tip);
        let u = l.u;
        let q = half_rho * c * u * dr;
        let trans_c = q * l.trans_c;
        let trans_n = q * l.trans_n;
        let rot_n = k.rho * c * c * l.rot * dr;

        let added_n = (quarter_pi_rho * da - sixteenth_pi_rho_cbar * s.omega_span_dot) * c * c * dr;

        let f_n = trans_n + rot_n + added_n;
        out.trans_c = out.trans_c + trans_c;
        out.trans_n = out.trans_n + trans_n;
        out.rot_n = out.rot_n + rot_n;
        out.added_n = out.added_n + added_n;
        out.moment_c = out.moment_c + r * trans_c;
        out.moment_n = out.moment_n + r * f_n;
        out.power = out.power + (f_n * a - trans_c * b);
    }
    return out;
}

// Twin: model::span_moment_sums — the element sums in closed form when u0 = 0.
fn span_moment_sums(k: Consts, s: Section, u_tip: f32, m: SpanMoments) -> Sums {
    let len = k.length;
    let cbar = k.mean_chord;
    let half_rho = 0.5 * k.rho;
    let quarter_pi_rho = (PI / 4.0) * k.rho * k.added_mass;
    let sixteenth_pi_rho_cbar = (PI / 16.0) * k.rho * k.mean_chord * k.added_mass;
    let a1 = s.a1;
    let b1 = s.b1;
    let l = local_forces(k, s, vec2(a1, b1), terms2(0.0, 1.0, a1, b1, s.omega_span), vec2(s.da1, s.db1), k.axis, u_tip);
    let u1 = l.u;
    let tq = half_rho * cbar * len * len * len * u1;
    let tc = tq * l.trans_c;
    let tn = tq * l.trans_n;
    let rn = k.rho * cbar * cbar * len * len * l.rot;
    let am1 = quarter_pi_rho * s.da1 * cbar * cbar * len * len;
    let am0 = sixteenth_pi_rho_cbar * s.omega_span_dot * cbar * cbar * len;

    var out: Sums;
    out.trans_c = tc * m.c_r2;
    out.trans_n = tn * m.c_r2;
    out.rot_n = rn * m.c2_r;
    out.added_n = am1 * m.c2_r - am0 * m.c2;
    let fn_moment = tn * m.c_r3 + rn * m.c2_r2 + am1 * m.c2_r2 - am0 * m.c2_r;
    out.moment_c = len * tc * m.c_r3;
    out.moment_n = len * fn_moment;
    out.power = len * (a1 * fn_moment - b1 * tc * m.c_r3);
    return out;
}

// Twin: model::WingInstant (the parts the sweep needs).
struct WingInstant {
    force: vec3<f32>,
    torque: vec3<f32>,
    power: f32,
    u_tip: f32,
    alpha_rate_tip: f32,
}

fn mirror(v: vec3<f32>) -> vec3<f32> {
    return vec3(v.x, -v.y, v.z);
}

// Twin: model::wing_instant.
fn wing_instant(k: Consts, w: Pose, is_left: bool) -> WingInstant {
    var v = k.body_velocity;
    var big_omega = k.body_rate;
    if is_left {
        v = mirror(k.body_velocity);
        big_omega = -mirror(k.body_rate);
    }
    let h = k.hinge;
    let s = section(w, h, v, big_omega);
    let a_tip = s.a0 + k.length * s.a1;
    let b_tip = s.b0 + k.length * s.b1;
    // Twin: model::tip.
    let u2_tip = a_tip * a_tip + b_tip * b_tip;
    let tip_moving = resolved(u2_tip, terms2(u0_terms2(k), k.length, s.a1, s.b1, s.omega_span));
    let u_tip = select(0.0, sqrt(u2_tip), tip_moving);
    var alpha_rate_tip = s.omega_span;
    if tip_moving {
        alpha_rate_tip = ((s.da0 + k.length * s.da1) * b_tip - a_tip * (s.db0 + k.length * s.db1)) / (u_tip * u_tip);
    }
    var sums: Sums;
    if k.collapse {
        sums = span_moment_sums(k, s, u_tip, k.moments);
    } else {
        sums = blade_elements(k, s, u_tip);
    }
    // Twin: fastpath::drag_sums — the rotational drag (eq. 7.4) in closed form over the span,
    // folded into the normal force, its span moment and the power, where it is on.
    if k.rot_drag != 0.0 {
        let g = rotational_drag(k, s.omega_span);
        let f = g * k.drag_span.x;
        let m = g * k.drag_span.y;
        sums.rot_n = sums.rot_n + f;
        sums.moment_n = sums.moment_n + m;
        sums.power = sums.power + (s.a0 * f + s.a1 * m);
    }

    let trans = w.chord * sums.trans_c + w.normal * sums.trans_n;
    let rot = w.normal * sums.rot_n;
    let added = w.normal * sums.added_n;
    let force = trans + rot + added;
    var torque: vec3<f32>;
    if k.centre_of_pressure {
        torque = cross(h + w.span * (CH10_CENTRE_OF_PRESSURE * k.length), force);
    } else {
        torque = cross(h, force) + w.normal * sums.moment_c - w.chord * sums.moment_n;
    }
    var out = WingInstant(force, torque, sums.power, u_tip, alpha_rate_tip);
    if is_left {
        out.force = mirror(out.force);
        out.torque = -mirror(out.torque);
    }
    return out;
}


// The run of combination `gid` of this dispatch: (run_offset + gid) / run_len without the sum
// (which may not fit in u32). Twin: gpu::Runs::run_of.
fn run_of(gid: u32) -> u32 {
    let head = sweep.run_len - sweep.run_offset;
    if gid < head {
        return 0u;
    }
    return (gid - head) / sweep.run_len + 1u;
}

// The first combination of run `r` in this dispatch. Twin: gpu::Runs::first_gid.
fn run_first(r: u32) -> u32 {
    if r == 0u {
        return 0u;
    }
    return r * sweep.run_len - sweep.run_offset;
}

fn store3(o: u32, v: vec3<f32>) {
    poses[o] = v.x;
    poses[o + 1u] = v.y;
    poses[o + 2u] = v.z;
}

fn load3(o: u32) -> vec3<f32> {
    return vec3(poses[o], poses[o + 1u], poses[o + 2u]);
}

// Stores pose `w` at entry `k` (= r·time_samples + i) of `poses`, in the field order of Pose.
fn store_pose(k: u32, w: Pose) {
    let o = k * POSE_FLOATS;
    store3(o, w.span);
    store3(o + 3u, w.chord);
    store3(o + 6u, w.normal);
    store3(o + 9u, w.omega);
    store3(o + 12u, w.omega_dot);
}

// The pose stored at entry `k` by `store_pose`.
fn load_pose(k: u32) -> Pose {
    let o = k * POSE_FLOATS;
    return Pose(load3(o), load3(o + 3u), load3(o + 6u), load3(o + 9u), load3(o + 12u));
}

// Twin: model::sample_time.
fn sample_time(period_s: f32, i: u32, n: u32) -> f32 {
    return period_s * (f32(i) + 0.5) / f32(n);
}

// Twin: model::evaluate — the stroke averages and peaks (model::Summary, at the Q_ indices).
// `run`: the combination's run in this dispatch (`run_of`), whose poses the pre-pass stored
// in the pipeline that shares them (SHARE_POSES).
fn evaluate(run: u32) -> array<f32, N_QUANTITIES> {
    var k = consts();
    if collapse_for(k) {
        k.collapse = true;
        k.moments = span_moments();
    }
    if k.rot_drag != 0.0 {
        k.drag_span = drag_span(k);
    }
    let period_s = period();
    var force = vec3(0.0);
    var torque = vec3(0.0);
    var power = 0.0;
    var peak = 0.0;
    var rate_peak = 0.0;
    var u_tip_sum = 0.0;
    for (var i = 0u; i < sweep.time_samples; i = i + 1u) {
        var w: Pose;
        if SHARE_POSES {
            // The pre-pass (`pose_main`) computed this run's poses.
            w = load_pose(run * sweep.time_samples + i);
        } else {
            let t = sample_time(period_s, i, sweep.time_samples);
            let a = angles(t);
            w = pose(a);
        }
        let right = wing_instant(k, w, false);
        var left = WingInstant(vec3(0.0), vec3(0.0), 0.0, 0.0, 0.0);
        if k.wings == 2u {
            left = wing_instant(k, w, true);
        }
        let f = right.force + left.force;
        force = force + f;
        torque = torque + right.torque + left.torque;
        power = power + right.power + left.power;
        peak = max(peak, length(f));
        rate_peak = max(rate_peak, abs(right.alpha_rate_tip));
        u_tip_sum = u_tip_sum + right.u_tip;
    }
    let inv_n = 1.0 / f32(sweep.time_samples);
    let mean = force * inv_n;
    let body = turn_xz(mean.x, mean.z, p[S_BODY_ANGLE]);
    let lab = turn_xz(mean.x, mean.z, p[S_STROKE_PLANE_ANGLE]);
    let u_tip_mean = u_tip_sum * inv_n;
    var omega_hat_peak = 0.0;
    if u_tip_mean > 0.0 {
        omega_hat_peak = k.mean_chord * rate_peak / u_tip_mean;
    }
    // Twin: Summary::from_stroke (the `value`s of src/core/outputs.rs), each quantity once.
    var q: array<f32, N_QUANTITIES>;
    q[Q_LIFT_MEAN] = mean.z;
    q[Q_THRUST_MEAN] = mean.x;
    q[Q_LATERAL_MEAN] = mean.y;
    q[Q_FORCE_XB_MEAN] = body.x;
    q[Q_FORCE_ZB_MEAN] = body.y;
    q[Q_VERTICAL_FORCE_MEAN] = lab.y;
    q[Q_HORIZONTAL_FORCE_MEAN] = lab.x;
    q[Q_FORCE_PEAK] = peak;
    q[Q_ROLL_TORQUE_MEAN] = torque.x * inv_n;
    q[Q_PITCH_TORQUE_MEAN] = torque.y * inv_n;
    q[Q_YAW_TORQUE_MEAN] = torque.z * inv_n;
    q[Q_POWER_MEAN] = power * inv_n;
    q[Q_OMEGA_HAT_PEAK] = omega_hat_peak;
    q[Q_REYNOLDS] = u_tip_mean * k.mean_chord / p[S_VISCOSITY];
    return q;
}

// floor(k·n / 2²⁴) for k < 2²⁴ without 64-bit integers (16-bit limbs). Twin: the f64 product
// in spec::Axis::sample, exact there for n < 2²⁹.
fn mul_shr24(k: u32, n: u32) -> u32 {
    let k0 = k & 0xffffu;
    let k1 = k >> 16u;
    let n0 = n & 0xffffu;
    let n1 = n >> 16u;
    let p00 = k0 * n0;
    let p01 = k0 * n1;
    let p10 = k1 * n0;
    let mid = (p00 >> 16u) + (p01 & 0xffffu) + (p10 & 0xffffu);
    let lo = (p00 & 0xffffu) | (mid << 16u);
    let hi = k1 * n1 + (p01 >> 16u) + (p10 >> 16u) + (mid >> 16u);
    return (hi << 8u) | (lo >> 24u);
}

// Decodes combination `gid` of this chunk into `p`. Twin: spec::Spec::params.
fn decode(gid: u32) {
    for (var s = 0u; s < N_SLOTS; s = s + 1u) {
        p[s] = base[s];
    }
    if sweep.sampling == SAMPLING_POINTS {
        decode_point(gid);
        return;
    }
    if sweep.sampling == SAMPLING_PARAMS {
        // Explicit parameter vectors (validation samples), N_SLOTS floats each.
        for (var s = 0u; s < N_SLOTS; s = s + 1u) {
            p[s] = axis_values[gid * N_SLOTS + s];
        }
        return;
    }
    let index_lo = sweep.index_lo + gid;
    let index_hi = sweep.index_hi + select(0u, 1u, index_lo < sweep.index_lo);
    if sweep.sampling == SAMPLING_GRID {
        // Mixed radix, last axis fastest: add gid to the chunk's first index digit by digit.
        var rest = gid;
        var carry = 0u;
        for (var j = i32(sweep.n_axes) - 1; j >= 0; j = j - 1) {
            let ax = axes[j];
            let d = sweep.start_digits[j / 4][j % 4] + rest % ax.n + carry;
            rest = rest / ax.n;
            carry = d / ax.n;
            p[ax.slot] = axis_values[ax.offset + d % ax.n];
        }
        return;
    }
    for (var j = 0u; j < sweep.n_axes; j = j + 1u) {
        let ax = axes[j];
        var u: f32;
        if sweep.sampling == SAMPLING_RANDOM {
            u = unit_hash(index_lo, index_hi, j);
        } else {
            u = sobol_point(index_lo, j, sweep.start_digits[j / 4u][j % 4u]);
        }
        // Twin: spec::Axis::sample.
        if (ax.flags & 2u) != 0u {
            if (ax.flags & 1u) != 0u {
                p[ax.slot] = exp(log(ax.lo) + (log(ax.hi) - log(ax.lo)) * u);
            } else {
                p[ax.slot] = ax.lo + (ax.hi - ax.lo) * u;
            }
        } else {
            // floor(u·n) exactly, in integers (u = k / 2²⁴ with k exact): f32(u)·f32(n) can
            // round up onto the next index (e.g. k = 13981013, n = 6), where the CPU's f64 does not.
            let i = min(mul_shr24(u32(u * 16777216.0), ax.n), ax.n - 1u);
            p[ax.slot] = axis_values[ax.offset + i];
        }
    }
}

// Sets the axes' slots of `p` (over the base) to row `gid`'s explicit point: `n_axes` values in
// `axis_values`, computed on the host in f64 and rounded once. Twin: spec::Spec::params_of_point.
fn decode_point(gid: u32) {
    for (var j = 0u; j < sweep.n_axes; j = j + 1u) {
        p[axes[j].slot] = axis_values[gid * sweep.n_axes + j];
    }
}

@compute @workgroup_size(64)
fn sweep_main(@builtin(global_invocation_id) id: vec3<u32>) {
    let gid = id.x;
    if gid >= sweep.count {
        return;
    }
    decode(gid);
    let q = evaluate(run_of(gid));
    let row = gid * sweep.row_width;
    var valid = true;
    for (var i = 0u; i < N_QUANTITIES; i = i + 1u) {
        valid = valid && !not_finite(q[i]);
    }
    for (var j = 0u; j < sweep.n_axes; j = j + 1u) {
        rows[row + j] = p[axes[j].slot];
    }
    for (var i = 0u; i < N_QUANTITIES; i = i + 1u) {
        rows[row + sweep.n_axes + i] = select(0.0, q[i], valid);
    }
    rows[row + sweep.n_axes + N_QUANTITIES] = select(0.0, 1.0, valid);
}

// The pose pre-pass: one invocation per (run, instant) of this dispatch computes the pose of
// the run's first combination (its kinematics are every combination's of the run) with the
// same functions on the same decoded values as `evaluate`, so the rows are bit for bit those
// without it. Twin of the host's run rule: gpu::pose_run_len, gpu::Runs.
@compute @workgroup_size(64)
fn pose_main(@builtin(global_invocation_id) id: vec3<u32>) {
    let nt = sweep.time_samples;
    let k = id.x;
    if k >= sweep.n_runs * nt {
        return;
    }
    decode(run_first(k / nt));
    let t = sample_time(period(), k % nt, nt);
    let a = angles(t);
    store_pose(k, pose(a));
}
