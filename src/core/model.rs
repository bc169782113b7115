//! The revised quasi-steady blade-element model (SD02 eq. 2 without wake capture), per wing,
//! per instant, per blade element; and its stroke averages.
//!
//! This is the CPU reference. It is generic over [`Real`] so that the same code runs in f64 (the
//! reference) and in f32 (the mirror of `shaders/model.wgsl`, which has the same functions, in
//! the same order, with the same names).
//!
//! # Conventions
//! * Stroke-plane frame: x_s forward (roll axis), y_s left (pitch axis), z_s up (yaw axis),
//!   origin at the centre of mass. The right wing spans toward −y_s; the left wing is its mirror
//!   image through the x_s–z_s plane and is evaluated as a right wing in the mirrored world
//!   (body velocity mirrored as a vector, body angular velocity as a pseudovector).
//! * Wing orientation Q = Rz(−φ)·Rx(−θ)·Ry(ψ) applied to the rest frame span ê_s = −y,
//!   chord (toward the leading edge) ĉ = +z, normal n̂ = ê_s × ĉ = −x. This is CH10's ZYX
//!   Euler sequence (stroke, deviation, rotation) written in our axes; φ > 0 is behind
//!   mid-stroke, θ > 0 above the stroke plane.
//! * Element velocity u (inertial, in stroke-frame components) at the element's point on the
//!   rotation axis: u = v_b + Ω_b × (h + r ê_s) + ω_w × r ê_s.
//! * In the section normal to the span, A = −u·n̂ and B = u·ĉ, so U² = A² + B² and the signed
//!   angle of attack is atan2(A, B). The chord line is undirected for the translational force:
//!   α is folded into [0°, 90°] as |α| = atan2(|A|, |B|), and lift keeps the sign of
//!   sign(A)·sign(B) (the direction of travel), so the fitted coefficients, measured for
//!   0° ≤ α ≤ 90°, are used for the upside-down wing after reversal too.
//! * Rotational force (SD02 eq. 8–12, MFI eq. 3–4): dF_rot = C_rot ρ c² α̇ U dr along
//!   sign(B)·n̂, i.e. on the side of the translational normal force when |α| grows.
//!   α̇ is the spanwise component of the wing's angular velocity (default) or, with
//!   `rotation_rate = "alpha-dot"`, the rate of the angle of attack (docs/MODEL.md §7). x̂0 is
//!   measured from the anatomical leading edge in both cases.
//! * Added mass (SD02 eq. 3, as printed, per element): dF_a = [ρπ/4 c² d(U sin α)/dt
//!   − ρπ/16 c̄ c² α̈] dr along n̂, written as d(−u·n̂)/dt so that its stroke average is
//!   exactly zero; α̈ is the spanwise angular acceleration of the wing (equal to α̈ for the
//!   2-D case SD02 wrote).

use crate::core::kinematics::{self, Angles, Fourier};
use crate::core::params::{Params, Rotational, Slot, Translational};
use crate::core::real::{atan2_pos, cos_cyc, cos_rad, rad, sin_cyc, sin_rad, Real, Vec3};
use crate::core::wing::Element;

pub use crate::core::outputs::{
    Accumulation, ErrorScale, Quantity, Stroke, Summary, N_QUANTITIES, QUANTITIES,
};

/// The slot values of the translational sets ([`Translational`]), as the `usize` that the
/// const-generic fast path and the `match`es below take.
pub const TRANS_DICKINSON1999: usize = Translational::Dickinson1999 as usize;
pub const TRANS_WHITNEY_WOOD2010: usize = Translational::WhitneyWood2010 as usize;
pub const TRANS_WANG2004: usize = Translational::Wang2004 as usize;
pub const TRANS_DICKINSON_FORM: usize = Translational::DickinsonForm as usize;
/// The slot values of the rotational models ([`Rotational`]).
pub const ROT_THEORY: usize = Rotational::Theory as usize;
pub const ROT_CONSTANT: usize = Rotational::Constant as usize;
pub const ROT_MEASURED: usize = Rotational::Measured as usize;

/// Declares the model's scalar coefficients once, as `pub const NAME: f64`, and lists them in
/// [`COEFFICIENTS`], from which the kernel's constants are generated (`backend::gpu::wgsl`).
macro_rules! coefficients {
    ($($(#[$doc:meta])* $name:ident = $value:expr;)*) => {
        $($(#[$doc])* pub const $name: f64 = $value;)*
        /// Every scalar coefficient of the force model: (name, value).
        pub const COEFFICIENTS: &[(&str, f64)] = &[$((stringify!($name), $name)),*];
    };
}

coefficients! {
    /// Dickinson et al. 1999 (SD02 eq. 5): C_L = 0.225 + 1.58 sin(2.13 α − 7.2°), α in degrees.
    DICKINSON1999_LIFT_MEAN = 0.225;
    DICKINSON1999_LIFT_AMPLITUDE = 1.58;
    DICKINSON1999_LIFT_RATE = 2.13;
    DICKINSON1999_LIFT_PHASE_DEG = 7.2;
    /// Dickinson et al. 1999 (SD02 eq. 6): C_D = 1.92 − 1.55 cos(2.04 α − 9.82°).
    DICKINSON1999_DRAG_MEAN = 1.92;
    DICKINSON1999_DRAG_AMPLITUDE = 1.55;
    DICKINSON1999_DRAG_RATE = 2.04;
    DICKINSON1999_DRAG_PHASE_DEG = 9.82;
    /// Whitney & Wood 2010: C_L = 1.8 sin 2α, C_D = 0.4 cos²α + 3.4 sin²α.
    WHITNEY_WOOD2010_LIFT = 1.8;
    WHITNEY_WOOD2010_DRAG_EDGE_ON = 0.4;
    WHITNEY_WOOD2010_DRAG_BROADSIDE = 3.4;
    /// Wang 2004: C_L = 1.2 sin 2α, C_D = 1.4 − cos 2α.
    WANG2004_LIFT = 1.2;
    WANG2004_DRAG_MEAN = 1.4;
    /// SD02 eq. 9: the theoretical C_rot = π(0.75 − x̂0), zero for an axis at ¾ chord.
    ROT_THEORY_NEUTRAL_AXIS = 0.75;
    /// The centre of pressure CH10 used for its torques, as a fraction of the span.
    CH10_CENTRE_OF_PRESSURE = 0.7;
}

/// SD02 Table 1: ω̂, slope and C_rot-intercept of the C_rot,exp-against-x̂0 regressions.
pub const SD02_TABLE1: [[f64; 3]; 11] = [
    [0.166, -1.21, 0.69],
    [0.187, -1.35, 0.75],
    [0.208, -1.38, 0.90],
    [0.229, -1.84, 1.14],
    [0.249, -2.24, 1.39],
    [0.270, -2.49, 1.59],
    [0.291, -2.75, 1.75],
    [0.312, -2.85, 1.93],
    [0.333, -3.13, 2.13],
    [0.353, -3.26, 2.27],
    [0.374, -3.51, 2.43],
];

/// The options the force formulas branch on. Passed by value to the `#[inline(always)]`
/// functions below: the reference passes a combination's choices, the fast path its const
/// generic parameters, and then every `match` on them folds away.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Options {
    /// `TRANS_*` (unknown values: `dickinson1999`).
    pub translational: usize,
    /// `ROT_*` (unknown values: `theory`).
    pub rotational: usize,
    /// α̇ is the spanwise angular velocity instead of the rate of the angle of attack.
    pub spanwise_rate: bool,
}

/// Lift and drag coefficients at the folded angle of attack |α| ∈ [0, π/2], given also as its
/// sine and cosine (SD02 eq. 5–6 for `dickinson1999`; `dickinson-form` (docs/MODEL.md §6) is the
/// same arm with the spec's `lift = [c0, c1]`, `drag = [d0, d1]`, which [`Consts::new`] sets to
/// dickinson1999's for that set).
#[inline(always)]
pub fn force_coefficients<T: Real>(
    set: usize,
    lift: [T; 2],
    drag: [T; 2],
    alpha: T,
    sin_a: T,
    cos_a: T,
) -> (T, T) {
    match set {
        TRANS_WHITNEY_WOOD2010 => {
            let cl = T::k(WHITNEY_WOOD2010_LIFT) * (T::k(2.0) * sin_a * cos_a);
            let cd = T::k(WHITNEY_WOOD2010_DRAG_EDGE_ON) * cos_a * cos_a
                + T::k(WHITNEY_WOOD2010_DRAG_BROADSIDE) * sin_a * sin_a;
            (cl, cd)
        }
        TRANS_WANG2004 => {
            let cl = T::k(WANG2004_LIFT) * (T::k(2.0) * sin_a * cos_a);
            let cd = T::k(WANG2004_DRAG_MEAN) - (cos_a * cos_a - sin_a * sin_a);
            (cl, cd)
        }
        _ => {
            let (sl, cd_shape) = dickinson_shape(alpha);
            let cl = lift[0] + lift[1] * sl;
            let cd = drag[0] + drag[1] * cd_shape;
            (cl, cd)
        }
    }
}

/// The angle-dependent factors of the Dickinson form (SD02 eq. 5–6), sin(2.13α − 7.2°) and
/// cos(2.04α − 9.82°), α in degrees: C_L = c0 + c1 × the first, C_D = d0 + d1 × the second.
#[inline(always)]
pub fn dickinson_shape<T: Real>(alpha: T) -> (T, T) {
    // α in degrees inside: the arguments are written in cycles so that `sin_cyc` reduces them
    // to [−π, π].
    let alpha_cyc = alpha * T::k(1.0 / std::f64::consts::TAU);
    (
        sin_cyc(
            T::k(DICKINSON1999_LIFT_RATE) * alpha_cyc - T::k(DICKINSON1999_LIFT_PHASE_DEG / 360.0),
        ),
        cos_cyc(
            T::k(DICKINSON1999_DRAG_RATE) * alpha_cyc - T::k(DICKINSON1999_DRAG_PHASE_DEG / 360.0),
        ),
    )
}

/// The rotational coefficient at axis x̂0 and non-dimensional angular velocity ω̂ = ω c̄ / U_t
/// (SD02 eq. 1). `theory`: π(0.75 − x̂0) (SD02 eq. 9); `constant`: the given C_rot
/// (1.55 in SD02's revised model); `sd2002-measured`: the Table 1 line at ω̂, interpolated
/// linearly between rows and held at the first / last row outside 0.166 ≤ ω̂ ≤ 0.374.
///
/// ω̂ is passed as the pair (|α̇| c̄, U_tip) so that U_tip = 0 (ω̂ = ∞) needs no division.
#[inline(always)]
pub fn rotational_coefficient<T: Real>(
    model: usize,
    c_const: T,
    theory_scale: T,
    x0: T,
    rate_cbar: T,
    u_tip: T,
) -> T {
    match model {
        ROT_CONSTANT => c_const,
        ROT_MEASURED => {
            let (slope, intercept) = sd02_line(rate_cbar, u_tip);
            slope * x0 + intercept
        }
        _ => theory_scale * (T::PI() * (T::k(ROT_THEORY_NEUTRAL_AXIS) - x0)),
    }
}

/// The chordwise integral of the rotational drag (docs/MODEL.md eq. 7.4) in units of c³:
/// ∫ ξ|ξ| dξ over the chord, ξ = x/c the distance from the rotation axis toward the trailing
/// edge, from −x̂0 (leading edge) to 1 − x̂0 (trailing edge); ∫ ξ|ξ| dξ = |ξ|³/3, so
/// I(x̂0) = (|1 − x̂0|³ − |x̂0|³)/3: ⅓ for an axis at the leading edge, 0 at mid-chord (the two
/// halves cancel), odd about x̂0 = ½.
#[inline(always)]
pub fn rotational_drag_chord<T: Real>(x0: T) -> T {
    let (te, le) = ((T::one() - x0).abs(), x0.abs());
    (te * te * te - le * le * le) * T::k(1.0 / 3.0)
}

/// The factor of the rotational drag common to the whole wing at one instant,
/// ½ C_rd ρ |ω_s| ω_s (docs/MODEL.md eq. 7.4): per blade element the normal force along n̂ is
/// this × c³ I(x̂0) dr ([`rotational_drag_chord`]), ω_s the spanwise angular velocity.
#[inline(always)]
pub fn rotational_drag<T: Real>(k: &Consts<T>, omega_span: T) -> T {
    T::k(0.5) * k.rot_drag * k.rho * omega_span.abs() * omega_span
}

/// Slope and intercept of SD02 Table 1 at ω̂ = rate_cbar / u_tip (piecewise linear, clamped),
/// as a chain of selects (no branch: the fast path runs it in SIMD lanes).
#[inline(always)]
pub fn sd02_line<T: Real>(rate_cbar: T, u_tip: T) -> (T, T) {
    let first = SD02_TABLE1[0];
    let mut slope = T::k(first[1]);
    let mut intercept = T::k(first[2]);
    for i in 1..SD02_TABLE1.len() {
        let lo = SD02_TABLE1[i - 1];
        let hi = SD02_TABLE1[i];
        // ω̂ ≥ lo: move along the segment (fraction clamped to [0, 1]); written without dividing
        // by u_tip.
        let lo_x = T::k(lo[0]) * u_tip;
        let span = T::k(hi[0] - lo[0]) * u_tip;
        let f = ((rate_cbar - lo_x) / span).min(T::one());
        let f = if span > T::zero() { f } else { T::one() };
        let s = T::k(lo[1]) + (T::k(hi[1]) - T::k(lo[1])) * f;
        let c = T::k(lo[2]) + (T::k(hi[2]) - T::k(lo[2])) * f;
        let take = rate_cbar >= lo_x;
        slope = if take { s } else { slope };
        intercept = if take { c } else { intercept };
    }
    (slope, intercept)
}

/// The sign of x: +1, −1, or 0 at x = 0 (WGSL's `sign`; two selects). At α exactly 0° or 90°
/// the lift direction is undetermined and the fitted C_L (0.027 and 0.10 for `dickinson1999`)
/// is not 0, so the lift term takes sign 0 there: a wing edge-on or broadside makes no lift,
/// and pure flapping of a vertical wing gives exactly zero mean lift (MFI §III-C).
#[inline(always)]
pub fn sgn<T: Real>(x: T) -> T {
    let s = if x > T::zero() { T::one() } else { T::zero() };
    if x < T::zero() {
        -T::one()
    } else {
        s
    }
}

/// Per-combination constants, hoisted out of the time and element loops.
#[derive(Clone, Copy, Debug)]
pub struct Consts<T> {
    pub rho: T,
    pub length: T,
    pub mean_chord: T,
    pub translational: usize,
    pub rotational: usize,
    pub c_rot_const: T,
    /// `rotational_theory_scale`: the factor on π(¾ − x̂0) of `rotational = "theory"`.
    pub theory_scale: T,
    /// `rotational_drag_coefficient` C_rd (0: the rotational drag is off and adds nothing).
    pub rot_drag: T,
    pub axis: T,
    /// `added_mass_scale` where `added_mass` is on, else 0.
    pub added_mass: T,
    /// C_L's and C_D's (mean, amplitude) of the Dickinson form: the spec's for
    /// `dickinson-form`, dickinson1999's otherwise.
    pub lift: [T; 2],
    pub drag: [T; 2],
    pub centre_of_pressure: bool,
    pub spanwise_rate: bool,
    /// Body velocity and angular velocity (rad/s) in stroke-frame components.
    pub body_velocity: Vec3<T>,
    pub body_rate: Vec3<T>,
    /// The right wing's hinge from the centre of mass.
    pub hinge: Vec3<T>,
    pub wings: usize,
    /// The span moments when this combination takes the exact span-moment collapse
    /// ([`span_moment_sums`] instead of [`blade_elements`]); `None`: the element loop.
    /// [`Consts::new`] leaves it `None`; [`evaluate`] sets it (see [`collapses`]).
    pub collapse: Option<SpanMoments<T>>,
}

impl<T: Real> Consts<T> {
    pub fn new(p: &Params<T>) -> Self {
        let (lift, drag) = if p.choice(Slot::Translational) == TRANS_DICKINSON_FORM {
            (
                [p[Slot::LiftCoefficient0], p[Slot::LiftCoefficient1]],
                [p[Slot::DragCoefficient0], p[Slot::DragCoefficient1]],
            )
        } else {
            (
                [
                    T::k(DICKINSON1999_LIFT_MEAN),
                    T::k(DICKINSON1999_LIFT_AMPLITUDE),
                ],
                [
                    T::k(DICKINSON1999_DRAG_MEAN),
                    -T::k(DICKINSON1999_DRAG_AMPLITUDE),
                ],
            )
        };
        Consts {
            rho: p[Slot::Density],
            length: p[Slot::WingLength],
            mean_chord: p[Slot::MeanChord],
            translational: p.choice(Slot::Translational),
            rotational: p.choice(Slot::Rotational),
            c_rot_const: p[Slot::RotationalCoefficient],
            theory_scale: p[Slot::RotationalTheoryScale],
            rot_drag: p[Slot::RotationalDragCoefficient],
            axis: p[Slot::Axis],
            added_mass: if p.flag(Slot::AddedMass) {
                p[Slot::AddedMassScale]
            } else {
                T::zero()
            },
            lift,
            drag,
            centre_of_pressure: p.choice(Slot::Torque) == 1,
            spanwise_rate: p.choice(Slot::RotationRate) == 1,
            body_velocity: Vec3::new(
                p[Slot::BodyVelocityX],
                p[Slot::BodyVelocityY],
                p[Slot::BodyVelocityZ],
            ) + flight_velocity(p),
            body_rate: Vec3::new(
                rad(p[Slot::BodyRollRate]),
                rad(p[Slot::BodyPitchRate]),
                rad(p[Slot::BodyYawRate]),
            ),
            hinge: Vec3::new(p[Slot::HingeX], p[Slot::HingeY], p[Slot::HingeZ]),
            wings: if p[Slot::Wings] >= T::k(1.5) { 2 } else { 1 },
            collapse: None,
        }
    }

    /// The options the force formulas branch on.
    #[inline(always)]
    pub fn options(&self) -> Options {
        Options {
            translational: self.translational,
            rotational: self.rotational,
            spanwise_rate: self.spanwise_rate,
        }
    }
}

/// The flight velocity in stroke-plane components (docs/MODEL.md §2, §10): speed V along a path
/// γ above the horizontal, with the stroke plane tilted by β, is V (cos(γ + β), 0, sin(γ + β)).
/// Zero (exactly) at V = 0, so it adds nothing to `body.body_velocity_*` then.
#[inline(always)]
pub fn flight_velocity<T: Real>(p: &Params<T>) -> Vec3<T> {
    let v = p[Slot::FlightSpeed];
    let path = rad(p[Slot::ClimbAngle] + p[Slot::StrokePlaneAngle]);
    Vec3::new(v * cos_rad(path), T::zero(), v * sin_rad(path))
}

/// A stroke-plane force (x_s, z_s components) in axes turned by `deg` about y_s from x_s towards
/// z_s: (F_x cos + F_z sin, −F_x sin + F_z cos). By the body angle χ0 these are the body axes
/// (x_b, z_b); by the stroke-plane angle β the lab frame (docs/MODEL.md §2): (horizontal, in the
/// direction of flight; vertical, up).
#[inline(always)]
pub fn turn_xz<T: Real>(fx: T, fz: T, deg: T) -> (T, T) {
    let a = rad(deg);
    let (s, c) = (sin_rad(a), cos_rad(a));
    (fx * c + fz * s, -fx * s + fz * c)
}

/// The area moments of the span for the exact span-moment collapse, Σ ŵ ĉᵐ r̂ⁿ over the blade
/// elements, computed once in f64 (then cast). The kernel reads the same five numbers from
/// two extra entries after the elements (`gpu::Gpu::prepare`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SpanMoments<T> {
    /// Σ ŵ ĉ r̂² (translational force), Σ ŵ ĉ r̂³ (its span moment and power).
    pub c_r2: T,
    pub c_r3: T,
    /// Σ ŵ ĉ² (added mass, α̈ part), Σ ŵ ĉ² r̂ (rotational, added mass), Σ ŵ ĉ² r̂².
    pub c2: T,
    pub c2_r: T,
    pub c2_r2: T,
    /// Σ ŵ ĉ³ (rotational drag, eq. 7.4) and Σ ŵ ĉ³ r̂ (its span moment).
    pub c3: T,
    pub c3_r: T,
}

impl SpanMoments<f64> {
    pub fn cast<U: Real>(&self) -> SpanMoments<U> {
        SpanMoments {
            c_r2: U::k(self.c_r2),
            c_r3: U::k(self.c_r3),
            c2: U::k(self.c2),
            c2_r: U::k(self.c2_r),
            c2_r2: U::k(self.c2_r2),
            c3: U::k(self.c3),
            c3_r: U::k(self.c3_r),
        }
    }
}

/// The span moments of `elements`, or `None` when the rotation axis varies along the span
/// (an axis line gives each element its own x̂0, so the rotational coefficient is not common
/// to all elements and the sum does not factorise).
pub fn span_moments(elements: &[Element]) -> Option<SpanMoments<f64>> {
    if elements.iter().any(|e| !e.x0_hat.is_nan()) {
        return None;
    }
    let mut m = SpanMoments::default();
    for e in elements {
        let (w, c, r) = (e.w_hat, e.c_hat, e.r_hat);
        m.c_r2 += w * c * r * r;
        m.c_r3 += w * c * r * r * r;
        m.c2 += w * c * c;
        m.c2_r += w * c * c * r;
        m.c2_r2 += w * c * c * r * r;
        m.c3 += w * c * c * c;
        m.c3_r += w * c * c * c * r;
    }
    Some(m)
}

/// True when the integrand factorises over the span: the section velocity of every element is
/// u = r u1 with no span-independent part u0 = v_b + Ω_b × h (no body translation, and no body
/// rotation or no hinge offset — for both wings, since mirroring keeps zeros zero). Then
/// A = r a1 and B = r b1, so the folded α, the force coefficients, α̇ = (Ȧ B − A Ḃ)/U² and
/// ω̂ are the same for every element, and each force term is a constant times one of the
/// [`SpanMoments`] (the rotation axis must also be constant: see [`span_moments`]).
#[inline(always)]
pub fn collapses<T: Real>(k: &Consts<T>) -> bool {
    let zero = |v: Vec3<T>| v.x == T::zero() && v.y == T::zero() && v.z == T::zero();
    zero(k.body_velocity) && (zero(k.body_rate) || zero(k.hinge))
}

/// How a combination integrates over the span.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integration {
    /// The span-moment collapse where [`collapses`] holds and the axis is constant, else the
    /// element loop.
    Auto,
    /// Always the element loop (the collapse's test reference).
    Elements,
}

/// A wing's orientation and angular velocity at one instant (relative to the stroke frame).
#[derive(Clone, Copy, Debug)]
pub struct Pose<T> {
    /// Span ê_s, chord toward the leading edge ĉ, normal n̂ = ê_s × ĉ.
    pub span: Vec3<T>,
    pub chord: Vec3<T>,
    pub normal: Vec3<T>,
    /// ω_w and dω_w/dt of the wing relative to the stroke frame.
    pub omega: Vec3<T>,
    pub omega_dot: Vec3<T>,
}

/// The right wing's pose from its Euler angles: Q = Rz(−φ)·Rx(−θ)·Ry(ψ) applied to the rest
/// frame (span −y, chord toward the leading edge +z, normal −x). φ > 0 is behind the wing's
/// mid-stroke position, so CH10's φ = (Φ/2) cos 2πnt starts each wingbeat at the back with the
/// downstroke sweeping forward (the insect convention; with it CH10's figure-of-8 sets C, D
/// and the tilted set G have the orientation their Table 2 implies).
#[inline(always)]
pub fn pose<T: Real>(a: &Angles<T>) -> Pose<T> {
    let (sf, cf) = (sin_rad(a.phi), cos_rad(a.phi));
    let (st, ct) = (sin_rad(a.theta), cos_rad(a.theta));
    let (sp, cp) = (sin_rad(a.psi), cos_rad(a.psi));
    let span = Vec3::new(-sf * ct, -cf * ct, st);
    let chord = Vec3::new(cf * sp + sf * st * cp, -sf * sp + cf * st * cp, ct * cp);
    let normal = Vec3::new(-cf * cp + sf * st * sp, sf * cp + cf * st * sp, ct * sp);
    // ω_w = −φ̇ ẑ − θ̇ x̂' − ψ̇ ê_s, with x̂' = Rz(−φ) x̂ the deviation axis.
    let z = Vec3::new(T::zero(), T::zero(), T::one());
    let x1 = Vec3::new(cf, -sf, T::zero());
    let omega = -(z * a.dphi) - x1 * a.dtheta - span * a.dpsi;
    // dx̂'/dt = −φ̇ ẑ × x̂', dê_s/dt = ω_w × ê_s.
    let dx1 = -(z.cross(x1) * a.dphi);
    let omega_dot = -(z * a.ddphi)
        - x1 * a.ddtheta
        - dx1 * a.dtheta
        - span * a.ddpsi
        - omega.cross(span) * a.dpsi;
    Pose {
        span,
        chord,
        normal,
        omega,
        omega_dot,
    }
}

/// The section-plane velocity components of a wing at one instant, affine in the span r:
/// A(r) = a0 + r a1 (A = −u·n̂), B(r) = b0 + r b1 (B = u·ĉ), and their time derivatives;
/// plus the spanwise angular velocity and acceleration.
#[derive(Clone, Copy, Debug, Default)]
pub struct Section<T> {
    pub a0: T,
    pub a1: T,
    pub b0: T,
    pub b1: T,
    pub da0: T,
    pub da1: T,
    pub db0: T,
    pub db1: T,
    pub omega_span: T,
    pub omega_span_dot: T,
}

/// Section velocities of a (right) wing with pose `w`, hinge `h`, body velocity `v` and body
/// angular velocity `big_omega`.
#[inline(always)]
pub fn section<T: Real>(w: &Pose<T>, h: Vec3<T>, v: Vec3<T>, big_omega: Vec3<T>) -> Section<T> {
    // u(r) = u0 + r u1; du/dt|_s = r du1.
    let u0 = v + big_omega.cross(h);
    let rot = big_omega + w.omega;
    let u1 = rot.cross(w.span);
    let span_dot = w.omega.cross(w.span);
    let du1 = big_omega.cross(span_dot) + w.omega_dot.cross(w.span) + w.omega.cross(span_dot);
    // dn̂/dt and dĉ/dt relative to the stroke frame.
    let normal_dot = w.omega.cross(w.normal);
    let chord_dot = w.omega.cross(w.chord);
    Section {
        a0: -u0.dot(w.normal),
        a1: -u1.dot(w.normal),
        b0: u0.dot(w.chord),
        b1: u1.dot(w.chord),
        da0: -u0.dot(normal_dot),
        da1: -(du1.dot(w.normal) + u1.dot(normal_dot)),
        db0: u0.dot(chord_dot),
        db1: du1.dot(w.chord) + u1.dot(chord_dot),
        omega_span: rot.dot(w.span),
        omega_span_dot: w.omega_dot.dot(w.span) + big_omega.dot(span_dot),
    }
}

/// Element sums of one wing at one instant, in the wing's (ĉ, n̂) components: forces F and
/// their first span moments M = Σ r dF (for the torque), per term, and the aerodynamic power.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sums<T> {
    pub trans_c: T,
    pub trans_n: T,
    pub rot_n: T,
    pub added_n: T,
    /// The rotational drag (eq. 7.4), along n̂; exactly 0 where it is off.
    pub drag_n: T,
    pub moment_c: T,
    pub moment_n: T,
    pub power: T,
    /// Σ of |contributions| (forces, moments, power) for the f32 error bound.
    pub abs_force: T,
    pub abs_moment: T,
    pub abs_power: T,
}

/// Whether a section speed U (given as U²) is resolved above the rounding of the terms it is
/// computed from (`terms2`, their summed squares): U² > ε·Σ terms², ε the precision's epsilon.
/// Below it U is zero, identically in every path (docs/MODEL.md §5, "Rounding-level speeds").
#[inline(always)]
pub fn resolved<T: Real>(u2: T, terms2: T) -> bool {
    u2 > T::epsilon() * terms2
}

/// The rounding level of a section component A or B relative to the size of its terms: one
/// f32 epsilon, the rounding of the coarsest precision the engine runs — the same level in
/// every path and precision, so that they all decide alike (docs/MODEL.md §5).
pub const SIGN_LEVEL: f64 = f32::EPSILON as f64;

/// sign(x) of a section component A or B, 0 where |x| is within the rounding of its terms:
/// x² ≤ [`SIGN_LEVEL`]²·Σ terms² (docs/MODEL.md §5).
#[inline(always)]
pub fn resolved_sgn<T: Real>(x: T, terms2: T) -> T {
    let level = T::k(SIGN_LEVEL);
    if x * x > level * level * terms2 {
        sgn(x)
    } else {
        T::zero()
    }
}

/// Σ of the squared terms of u0 = v_b + Ω_b × h (§5): |v_b|² + |Ω_b|²|h|² (the same for the
/// mirrored wing).
#[inline(always)]
pub fn u0_terms2<T: Real>(k: &Consts<T>) -> T {
    k.body_velocity.dot(k.body_velocity) + k.body_rate.dot(k.body_rate) * k.hinge.dot(k.hinge)
}

/// Σ of the squared terms of A, B at span r (§5): those of u0 (`u0_terms2`) and of r u1, with
/// u1 = (Ω_b + ω_w) × ê_s, whose terms are the size of |Ω_b + ω_w|² = A1² + B1² + ω_s² (u1 ⟂ ê_s).
/// At a reversal u1 cancels to rounding while |Ω_b + ω_w| (the pitch rate) does not.
#[inline(always)]
pub fn terms2<T: Real>(u0_terms2: T, r: T, a1: T, b1: T, omega_span: T) -> T {
    u0_terms2 + r * r * (a1 * a1 + b1 * b1 + omega_span * omega_span)
}

/// The section-local factors of one blade element (or of the collapsed span, whose A, B, Ȧ, Ḃ
/// are all ∝ r), shared by [`blade_elements`] and [`span_moment_sums`]: the section speed U, the
/// translational brackets (dF_tr = ½ρ c U dr · (trans_c ĉ + trans_n n̂), SD02 eq. 4–6 at the
/// folded angle of attack) and the rotational factor C_rot α̇ U sign(B) (dF_rot = ρ c² dr × it,
/// SD02 eq. 8–12, MFI eq. 3–4).
#[derive(Clone, Copy, Debug)]
pub struct Local<T> {
    pub u: T,
    pub trans_c: T,
    pub trans_n: T,
    pub rot: T,
}

/// [`Local`] at section velocities (A, B), the squared size of their terms ([`terms2`]), their
/// rates (Ȧ, Ḃ), axis x̂0, spanwise angular velocity and tip speed, with options `o` (SD02
/// eq. 4–12). A section speed U, and an A or B, within the rounding level of its terms is zero
/// ([`resolved`], docs/MODEL.md §5): no 0/0 at a reversal, no sign of a null A or B.
/// Branch-free: the U = 0 cases are selects, so that the fast path runs it in SIMD lanes, one
/// instant per lane.
///
/// `RECIPROCAL_U`: the four quotients by U are products with 1/U (one division instead of
/// four; each quotient then carries one more rounding, which the validation bound's 30
/// roundings per contribution cover). The fast path sets it; the reference and the kernel
/// divide.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn local_forces<T: Real, const RECIPROCAL_U: bool>(
    o: Options,
    k: &Consts<T>,
    (a, b): (T, T),
    terms2: T,
    (da, db): (T, T),
    x0: T,
    omega_span: T,
    u_tip: T,
) -> Local<T> {
    let u2 = a * a + b * b;
    let moving = resolved(u2, terms2);
    let u = if moving { u2.sqrt() } else { T::zero() };
    let inv_u = if moving { T::one() / u } else { T::zero() };
    let over_u = |x: T| if RECIPROCAL_U { x * inv_u } else { x / u };
    let (aa, ab) = (a.abs(), b.abs());
    let sin_a = if moving { over_u(aa) } else { T::zero() };
    let cos_a = if moving { over_u(ab) } else { T::one() };
    // 0 at U = 0.
    let alpha = atan2_pos(aa, ab);
    let (cl, cd) = force_coefficients(o.translational, k.lift, k.drag, alpha, sin_a, cos_a);
    // α̇ U: the rate of the angle of attack (or the spanwise angular velocity) times U.
    let rate_u = if o.spanwise_rate {
        omega_span * u
    } else if moving {
        over_u(da * b - a * db)
    } else {
        T::zero()
    };
    let rate = if moving { over_u(rate_u) } else { omega_span };
    let c_rot = rotational_coefficient(
        o.rotational,
        k.c_rot_const,
        k.theory_scale,
        x0,
        rate.abs() * k.mean_chord,
        u_tip,
    );
    let (sa, sb) = (resolved_sgn(a, terms2), resolved_sgn(b, terms2));
    Local {
        u,
        trans_c: cl * aa * sb - cd * b,
        trans_n: cl * ab * sa + cd * a,
        rot: c_rot * rate_u * sb,
    }
}
/// The coefficients the model's force is linear in, in the order of [`LinearSums::parts`]
/// (what `flapsweep fit` frees).
pub const LINEAR: [Slot; 8] = [
    Slot::LiftCoefficient0,
    Slot::LiftCoefficient1,
    Slot::DragCoefficient0,
    Slot::DragCoefficient1,
    Slot::RotationalCoefficient,
    Slot::RotationalTheoryScale,
    Slot::AddedMassScale,
    Slot::RotationalDragCoefficient,
];

/// One wing's element sums at one instant split by coefficient, in the wing's (ĉ, n̂)
/// components: `parts[j]` is the force per unit of coefficient [`LINEAR`]`[j]` (zero where the
/// options do not use it), `rest` the force in no part (a fixed translational set's force,
/// `sd2002-measured`'s rotational force). Σ_j value_j · parts[j] + rest is
/// [`blade_elements`]' force to round-off, with value_j = [`Consts::linear_values`]`[j]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinearSums<T> {
    pub parts: [[T; 2]; 8],
    pub rest: [T; 2],
}

impl<T: Real> Consts<T> {
    /// The values of [`LINEAR`] as the force uses them (the added-mass scale 0 where
    /// `added_mass` is off).
    pub fn linear_values(&self) -> [T; 8] {
        [
            self.lift[0],
            self.lift[1],
            self.drag[0],
            self.drag[1],
            self.c_rot_const,
            self.theory_scale,
            self.added_mass,
            self.rot_drag,
        ]
    }
}

/// [`blade_elements`]' force split by coefficient ([`LinearSums`]), in one pass over the
/// elements: the per-term forces of every linear coefficient at once, for the design matrix of
/// a fit. `added_mass_on`: the spec's `model.added_mass` (without it the added-mass part is 0).
// Twin: model::blade_elements and model::local_forces, the same formulas with the coefficient
// factored out of each term; held to them by tests/fit.rs (`linear_sums_are_the_model`).
pub fn linear_sums<T: Real>(
    k: &Consts<T>,
    s: &Section<T>,
    u_tip: T,
    elements: &[Element],
    added_mass_on: bool,
) -> LinearSums<T> {
    let o = k.options();
    let form = o.translational == TRANS_DICKINSON_FORM;
    let half_rho = T::k(0.5) * k.rho;
    let am_on = if added_mass_on { T::one() } else { T::zero() };
    let quarter_pi_rho = T::k(std::f64::consts::FRAC_PI_4) * k.rho * am_on;
    let sixteenth_pi_rho_cbar = T::k(std::f64::consts::PI / 16.0) * k.rho * k.mean_chord * am_on;
    let drag1 = T::k(0.5) * k.rho * s.omega_span.abs() * s.omega_span;
    let u0t2 = u0_terms2(k);
    let mut out = LinearSums::<T>::default();
    let add = |v: &mut [T; 2], c: T, n: T| {
        v[0] = v[0] + c;
        v[1] = v[1] + n;
    };
    for e in elements {
        let r = T::k(e.r_hat) * k.length;
        let c = T::k(e.c_hat) * k.mean_chord;
        let dr = T::k(e.w_hat) * k.length;
        let x0 = if e.x0_hat.is_nan() {
            k.axis
        } else {
            T::k(e.x0_hat)
        };
        let (a, b) = (s.a0 + r * s.a1, s.b0 + r * s.b1);
        let (da, db) = (s.da0 + r * s.da1, s.db0 + r * s.db1);
        let t2 = terms2(u0t2, r, s.a1, s.b1, s.omega_span);
        // As local_forces.
        let u2 = a * a + b * b;
        let moving = resolved(u2, t2);
        let u = if moving { u2.sqrt() } else { T::zero() };
        let (aa, ab) = (a.abs(), b.abs());
        let sin_a = if moving { aa / u } else { T::zero() };
        let cos_a = if moving { ab / u } else { T::one() };
        let alpha = atan2_pos(aa, ab);
        let (sa, sb) = (resolved_sgn(a, t2), resolved_sgn(b, t2));
        let q = half_rho * c * u * dr;
        // Translational: q (C_L X + C_D Y), X = (|A| sgn B, |B| sgn A), Y = (−B, A).
        let (xc, xn, yc, yn) = (q * aa * sb, q * ab * sa, -(q * b), q * a);
        if form {
            let (sl, cd) = dickinson_shape(alpha);
            add(&mut out.parts[0], xc, xn);
            add(&mut out.parts[1], sl * xc, sl * xn);
            add(&mut out.parts[2], yc, yn);
            add(&mut out.parts[3], cd * yc, cd * yn);
        } else {
            let (cl, cd) = force_coefficients(o.translational, k.lift, k.drag, alpha, sin_a, cos_a);
            add(&mut out.rest, cl * xc + cd * yc, cl * xn + cd * yn);
        }
        // Rotational: ρ c² dr C_rot α̇U sgn B.
        let rate_u = if o.spanwise_rate {
            s.omega_span * u
        } else if moving {
            (da * b - a * db) / u
        } else {
            T::zero()
        };
        let rot1 = k.rho * c * c * dr * rate_u * sb;
        match o.rotational {
            ROT_CONSTANT => add(&mut out.parts[4], T::zero(), rot1),
            ROT_MEASURED => {
                let rate = if moving { rate_u / u } else { s.omega_span };
                let (slope, intercept) = sd02_line(rate.abs() * k.mean_chord, u_tip);
                add(&mut out.rest, T::zero(), (slope * x0 + intercept) * rot1);
            }
            _ => add(
                &mut out.parts[5],
                T::zero(),
                T::PI() * (T::k(ROT_THEORY_NEUTRAL_AXIS) - x0) * rot1,
            ),
        }
        // Added mass and rotational drag.
        let am = (quarter_pi_rho * da - sixteenth_pi_rho_cbar * s.omega_span_dot) * c * c * dr;
        add(&mut out.parts[6], T::zero(), am);
        let rd = drag1 * c * c * c * rotational_drag_chord(x0) * dr;
        add(&mut out.parts[7], T::zero(), rd);
    }
    out
}

/// Integrates one wing over its blade elements at one instant (SD02 eq. 2–12 per element).
#[inline(always)]
pub fn blade_elements<T: Real>(
    k: &Consts<T>,
    s: &Section<T>,
    u_tip: T,
    elements: &[Element],
) -> Sums<T> {
    let half_rho = T::k(0.5) * k.rho;
    let quarter_pi_rho = T::k(std::f64::consts::FRAC_PI_4) * k.rho * k.added_mass;
    let sixteenth_pi_rho_cbar =
        T::k(std::f64::consts::PI / 16.0) * k.rho * k.mean_chord * k.added_mass;
    let u0_terms2 = u0_terms2(k);
    let o = k.options();
    let drag_on = k.rot_drag != T::zero();
    let drag = rotational_drag(k, s.omega_span);
    let mut out = Sums::default();
    for e in elements {
        let r = T::k(e.r_hat) * k.length;
        let c = T::k(e.c_hat) * k.mean_chord;
        let dr = T::k(e.w_hat) * k.length;
        let x0 = if e.x0_hat.is_nan() {
            k.axis
        } else {
            T::k(e.x0_hat)
        };

        let a = s.a0 + r * s.a1;
        let b = s.b0 + r * s.b1;
        let da = s.da0 + r * s.da1;
        let db = s.db0 + r * s.db1;
        let t2 = terms2(u0_terms2, r, s.a1, s.b1, s.omega_span);
        let l = local_forces::<T, false>(o, k, (a, b), t2, (da, db), x0, s.omega_span, u_tip);
        let u = l.u;
        let q = half_rho * c * u * dr;
        let trans_c = q * l.trans_c;
        let trans_n = q * l.trans_n;
        let rot_n = k.rho * c * c * l.rot * dr;

        // Added mass (SD02 eq. 3 as printed): ρπ/4 c² d(−u·n̂)/dt − ρπ/16 c̄ c² α̈.
        let added_n = (quarter_pi_rho * da - sixteenth_pi_rho_cbar * s.omega_span_dot) * c * c * dr;
        // Rotational drag (eq. 7.4): ½ C_rd ρ |ω_s| ω_s c³ I(x̂0) dr; added only where it is on,
        // so that results without it are bit for bit those of the model without the term.
        let drag_n = if drag_on {
            drag * c * c * c * rotational_drag_chord(x0) * dr
        } else {
            T::zero()
        };

        let f_n = trans_n + rot_n + added_n;
        let f_n = if drag_on { f_n + drag_n } else { f_n };
        out.trans_c = out.trans_c + trans_c;
        out.trans_n = out.trans_n + trans_n;
        out.rot_n = out.rot_n + rot_n;
        out.added_n = out.added_n + added_n;
        out.drag_n = out.drag_n + drag_n;
        out.moment_c = out.moment_c + r * trans_c;
        out.moment_n = out.moment_n + r * f_n;
        // Power −F·u with F·u = f_c B − f_n A.
        out.power = out.power + (f_n * a - trans_c * b);

        let abs_f = trans_c.abs() + trans_n.abs() + rot_n.abs() + added_n.abs() + drag_n.abs();
        out.abs_force = out.abs_force + abs_f;
        out.abs_moment = out.abs_moment + r * abs_f;
        out.abs_power = out.abs_power + abs_f * u;
    }
    out
}

/// The element sums of [`blade_elements`] in closed form when u0 = 0 ([`collapses`]): with
/// A = r a1, B = r b1, Ȧ = r ȧ1, Ḃ = r ḃ1 and U = r U1 (r = r̂ R, c = ĉ c̄, dr = ŵ R) each term of
/// SD02 eq. 2–12 is a factor common to all elements times a span moment:
/// translational ∝ Σŵĉr̂², rotational ∝ Σŵĉ²r̂, added mass ∝ Σŵĉ²r̂ and Σŵĉ², and their
/// span moments (torque) and power one power of r̂ higher. Equal to [`blade_elements`] up to
/// round-off. The |contribution| sums bound |Ȧ-term − α̈-term| of the added mass by the sum
/// of the two, so they are ≥ the element loop's (the validation bound is then slightly looser).
#[inline(always)]
pub fn span_moment_sums<T: Real>(
    k: &Consts<T>,
    s: &Section<T>,
    u_tip: T,
    m: &SpanMoments<T>,
) -> Sums<T> {
    let len = k.length;
    let cbar = k.mean_chord;
    let half_rho = T::k(0.5) * k.rho;
    let quarter_pi_rho = T::k(std::f64::consts::FRAC_PI_4) * k.rho * k.added_mass;
    let sixteenth_pi_rho_cbar =
        T::k(std::f64::consts::PI / 16.0) * k.rho * k.mean_chord * k.added_mass;
    let (a1, b1) = (s.a1, s.b1);
    let l = local_forces::<T, false>(
        k.options(),
        k,
        (a1, b1),
        terms2(T::zero(), T::one(), a1, b1, s.omega_span),
        (s.da1, s.db1),
        k.axis,
        s.omega_span,
        u_tip,
    );
    let u1 = l.u;
    // Translational: ½ρ c̄ R³ U1 (…) × Σŵĉr̂².
    let tq = half_rho * cbar * len * len * len * u1;
    let tc = tq * l.trans_c;
    let tn = tq * l.trans_n;
    // Rotational: α̇ U = r·(α̇ U1), × ρ c̄² R² Σŵĉ²r̂.
    let rn = k.rho * cbar * cbar * len * len * l.rot;
    // Added mass: ¼πρ ȧ1 c̄² R² × Σŵĉ²r̂ − (π/16)ρ c̄ α̈ c̄² R × Σŵĉ².
    let am1 = quarter_pi_rho * s.da1 * cbar * cbar * len * len;
    let am0 = sixteenth_pi_rho_cbar * s.omega_span_dot * cbar * cbar * len;

    let trans_c = tc * m.c_r2;
    let trans_n = tn * m.c_r2;
    let rot_n = rn * m.c2_r;
    let added_n = am1 * m.c2_r - am0 * m.c2;
    // Σ r f_n and Σ r trans_c, one power of r̂ higher.
    let fn_moment = tn * m.c_r3 + rn * m.c2_r2 + am1 * m.c2_r2 - am0 * m.c2_r;
    let moment_c = len * tc * m.c_r3;
    let moment_n = len * fn_moment;
    // Σ (f_n A − f_c B) = R Σ r̂ (f_n a1 − f_c b1).
    let power = len * (a1 * fn_moment - b1 * tc * m.c_r3);
    let abs_f = (tc.abs() + tn.abs()) * m.c_r2 + (rn.abs() + am1.abs()) * m.c2_r + am0.abs() * m.c2;
    let abs_r =
        (tc.abs() + tn.abs()) * m.c_r3 + (rn.abs() + am1.abs()) * m.c2_r2 + am0.abs() * m.c2_r;
    let out = Sums {
        trans_c,
        trans_n,
        rot_n,
        added_n,
        drag_n: T::zero(),
        moment_c,
        moment_n,
        power,
        abs_force: abs_f,
        abs_moment: len * abs_r,
        abs_power: len * u1 * abs_r,
    };
    if k.rot_drag == T::zero() {
        return out;
    }
    // Rotational drag (eq. 7.4) with a constant axis: ½ C_rd ρ |ω_s| ω_s c̄³ R I(x̂0) Σŵĉ³,
    // its span moment one power of r̂ higher; power Σ f A = R Σ r̂ f a1 (u0 = 0).
    let dn =
        rotational_drag(k, s.omega_span) * cbar * cbar * cbar * len * rotational_drag_chord(k.axis);
    let d_moment = len * dn * m.c3_r;
    Sums {
        drag_n: dn * m.c3,
        moment_n: moment_n + d_moment,
        power: power + a1 * d_moment,
        abs_force: abs_f + dn.abs() * m.c3,
        abs_moment: len * abs_r + len * dn.abs() * m.c3_r,
        abs_power: len * u1 * abs_r + len * u1 * dn.abs() * m.c3_r,
        ..out
    }
}

/// One wing at one instant, in stroke-frame vectors.
#[derive(Clone, Copy, Debug, Default)]
pub struct WingInstant<T> {
    pub trans: Vec3<T>,
    pub rot: Vec3<T>,
    pub added: Vec3<T>,
    /// The rotational drag (eq. 7.4); zero where it is off.
    pub rot_drag: Vec3<T>,
    pub force: Vec3<T>,
    pub torque: Vec3<T>,
    pub power: T,
    /// Scalar normal forces along n̂ (rotational and added mass act only there).
    pub added_normal: T,
    /// Folded angle of attack (rad) and section speed at the second moment of area r̂ = r̂2
    /// are reported by the trace; here the tip speed and the tip's angle-of-attack rate.
    pub u_tip: T,
    pub alpha_rate_tip: T,
    /// The first-order rounding sensitivity of α̇_tip (see `wing_instant`), for the f32 bound.
    pub alpha_rate_tip_scale: T,
    pub sums: Sums<T>,
}

/// A vector mirrored through the x–z plane, (x, −y, z); a pseudovector mirrors to −(x, −y, z).
#[inline(always)]
pub fn mirrored<T: Real>(v: Vec3<T>) -> Vec3<T> {
    Vec3::new(v.x, -v.y, v.z)
}

/// The [`section`] of the right wing with pose `w`, or (`mirror`) of the left wing: the right
/// wing in the mirrored world, where the body velocity is mirrored as a vector and the body
/// angular velocity as a pseudovector.
#[inline(always)]
pub fn wing_section<T: Real>(k: &Consts<T>, w: &Pose<T>, mirror: bool) -> Section<T> {
    let (v, big_omega) = if mirror {
        (mirrored(k.body_velocity), -mirrored(k.body_rate))
    } else {
        (k.body_velocity, k.body_rate)
    };
    section(w, k.hinge, v, big_omega)
}

/// A wing's section at its tip r = R: A, B, Ȧ, Ḃ, the tip speed U_tip and α̇_tip
/// = (Ȧ B − A Ḃ)/U² (the spanwise angular velocity where U_tip = 0: a tip speed at the
/// rounding level of its terms is zero, [`resolved`]), for ω̂ (SD02 eq. 1).
#[derive(Clone, Copy, Debug, Default)]
pub struct Tip<T> {
    pub a: T,
    pub b: T,
    pub da: T,
    pub db: T,
    pub u: T,
    pub rate: T,
}

/// The [`Tip`] of section `s`.
#[inline(always)]
pub fn tip<T: Real>(k: &Consts<T>, s: &Section<T>) -> Tip<T> {
    let a = s.a0 + k.length * s.a1;
    let b = s.b0 + k.length * s.b1;
    let u2 = a * a + b * b;
    let moving = resolved(u2, terms2(u0_terms2(k), k.length, s.a1, s.b1, s.omega_span));
    let u = if moving { u2.sqrt() } else { T::zero() };
    let (da, db) = (s.da0 + k.length * s.da1, s.db0 + k.length * s.db1);
    let rate = if moving {
        (da * b - a * db) / (u * u)
    } else {
        s.omega_span
    };
    Tip {
        a,
        b,
        da,
        db,
        u,
        rate,
    }
}

/// Evaluates one wing. `mirror` = true evaluates the left wing (the right wing in the mirrored
/// world, mapped back).
#[inline(always)]
pub fn wing_instant<T: Real>(
    k: &Consts<T>,
    w: &Pose<T>,
    mirror: bool,
    elements: &[Element],
) -> WingInstant<T> {
    let m = mirrored;
    let h = k.hinge;
    let s = wing_section(k, w, mirror);
    let Tip {
        a: a_tip,
        b: b_tip,
        da: da_tip,
        db: db_tip,
        u: u_tip,
        rate: alpha_rate_tip,
    } = tip(k, &s);
    let alpha_rate_tip_scale = if u_tip > T::zero() {
        let u2 = u_tip * u_tip;
        let rate = alpha_rate_tip;
        // First-order error of α̇ = N/U² when A, B, Ȧ, Ḃ carry errors ∝ their sums of absolute
        // contributions (S_A = |a0| + R|a1|, …): δN/U² + |α̇| δ(U²)/U², per unit roundoff. It is
        // large where the tip speed nearly cancels (body motion against the stroke).
        let (sa, sb) = (
            s.a0.abs() + k.length * s.a1.abs(),
            s.b0.abs() + k.length * s.b1.abs(),
        );
        let (sda, sdb) = (
            s.da0.abs() + k.length * s.da1.abs(),
            s.db0.abs() + k.length * s.db1.abs(),
        );
        let dn = sda * b_tip.abs() + da_tip.abs() * sb + sa * db_tip.abs() + a_tip.abs() * sdb;
        let dd = T::k(2.0) * (a_tip.abs() * sa + b_tip.abs() * sb);
        (dn + rate.abs() * dd) / u2
    } else {
        s.omega_span.abs()
    };
    let sums = match &k.collapse {
        Some(m) => span_moment_sums(k, &s, u_tip, m),
        None => blade_elements(k, &s, u_tip, elements),
    };

    let trans = w.chord * sums.trans_c + w.normal * sums.trans_n;
    let rot = w.normal * sums.rot_n;
    let added = w.normal * sums.added_n;
    let rot_drag = w.normal * sums.drag_n;
    let force = trans + rot + added;
    let force = if k.rot_drag != T::zero() {
        force + rot_drag
    } else {
        force
    };
    // τ = Σ (h + r ê_s) × dF = h × F + M_c (ê_s × ĉ) + M_n (ê_s × n̂) = h × F + M_c n̂ − M_n ĉ.
    let torque = if k.centre_of_pressure {
        (h + w.span * (T::k(CH10_CENTRE_OF_PRESSURE) * k.length)).cross(force)
    } else {
        h.cross(force) + w.normal * sums.moment_c - w.chord * sums.moment_n
    };
    let mut out = WingInstant {
        trans,
        rot,
        added,
        rot_drag,
        force,
        torque,
        power: sums.power,
        added_normal: sums.added_n,
        u_tip,
        alpha_rate_tip,
        alpha_rate_tip_scale,
        sums,
    };
    if mirror {
        out.trans = m(out.trans);
        out.rot = m(out.rot);
        out.added = m(out.added);
        out.rot_drag = m(out.rot_drag);
        out.force = m(out.force);
        out.torque = -m(out.torque);
    }
    out
}

/// Both wings at time t.
pub fn instant<T: Real>(
    p: &Params<T>,
    k: &Consts<T>,
    fourier: &Fourier<T>,
    elements: &[Element],
    t: T,
) -> (Angles<T>, [WingInstant<T>; 2]) {
    let a = kinematics::angles(p, fourier, t);
    let w = pose(&a);
    let right = wing_instant(k, &w, false, elements);
    let left = if k.wings == 2 {
        wing_instant(k, &w, true, elements)
    } else {
        WingInstant::default()
    };
    (a, [right, left])
}

/// Sample times: the midpoints of `n` equal intervals of one period (spectrally accurate for
/// periodic kinematics).
#[inline(always)]
pub fn sample_time<T: Real>(period: T, i: usize, n: usize) -> T {
    period * (T::k(i as f64) + T::k(0.5)) / T::k(n as f64)
}

/// Sums of |contributions| that bound the f32 rounding error of each output (see `validate`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Scales {
    pub force: f64,
    pub torque: f64,
    pub power: f64,
    pub force_peak: f64,
    /// c̄ max_t(sensitivity of α̇_tip) ÷ Ū_tip: the scale of ω̂'s cancellation.
    pub omega_hat: f64,
}

/// Evaluates one combination over one wingbeat with `time_samples` samples (the span-moment
/// collapse where it is exact, see [`Integration::Auto`]).
pub fn evaluate<T: Real>(
    p: &Params<T>,
    fourier: &Fourier<T>,
    elements: &[Element],
    time_samples: usize,
) -> (Summary<T>, Scales) {
    evaluate_with(p, fourier, elements, time_samples, Integration::Auto)
}

/// The span-moment collapse's moments for this combination, if it takes it.
pub fn collapse_for<T: Real>(k: &Consts<T>, elements: &[Element]) -> Option<SpanMoments<T>> {
    if collapses(k) {
        span_moments(elements).map(|m| m.cast())
    } else {
        None
    }
}

/// [`evaluate`] with the span integration chosen by `how`.
pub fn evaluate_with<T: Real>(
    p: &Params<T>,
    fourier: &Fourier<T>,
    elements: &[Element],
    time_samples: usize,
    how: Integration,
) -> (Summary<T>, Scales) {
    let mut k = Consts::new(p);
    if how == Integration::Auto {
        k.collapse = collapse_for(&k, elements);
    }
    let period = kinematics::period(p);
    let mut force = Vec3::<T>::zero();
    let mut torque = Vec3::<T>::zero();
    let mut power = T::zero();
    let mut peak = T::zero();
    let mut rate_peak = T::zero();
    let mut u_tip_sum = T::zero();
    let mut scales = Scales::default();
    let mut rate_scale_peak = 0.0f64;
    for i in 0..time_samples {
        let t = sample_time(period, i, time_samples);
        let (_, wings) = instant(p, &k, fourier, elements, t);
        let f = wings[0].force + wings[1].force;
        force = force + f;
        torque = torque + wings[0].torque + wings[1].torque;
        power = power + wings[0].power + wings[1].power;
        peak = peak.max(f.length());
        rate_peak = rate_peak.max(wings[0].alpha_rate_tip.abs());
        u_tip_sum = u_tip_sum + wings[0].u_tip;
        let abs_f = (wings[0].sums.abs_force + wings[1].sums.abs_force).f64();
        scales.force += abs_f;
        scales.torque += (wings[0].sums.abs_moment + wings[1].sums.abs_moment).f64()
            + abs_f * k.hinge.length().f64();
        scales.power += (wings[0].sums.abs_power + wings[1].sums.abs_power).f64();
        scales.force_peak = scales.force_peak.max(abs_f);
        rate_scale_peak = rate_scale_peak.max(wings[0].alpha_rate_tip_scale.f64());
    }
    let inv_n = T::one() / T::k(time_samples as f64);
    let n = time_samples as f64;
    scales.force /= n;
    scales.torque /= n;
    scales.power /= n;
    let u_tip_mean = u_tip_sum * inv_n;
    if u_tip_mean > T::zero() {
        scales.omega_hat = k.mean_chord.f64() * rate_scale_peak / u_tip_mean.f64();
    }
    let summary = Summary::from_stroke(&Stroke {
        p,
        force: force * inv_n,
        torque: torque * inv_n,
        power: power * inv_n,
        force_peak: peak,
        rate_peak,
        u_tip_mean,
    });
    (summary, scales)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The branch-free formulas are the piecewise ones they replace: SD02 Table 1 read by a
    /// search for the segment (SD02 Table 1, linear between rows, held outside), and the sign.
    #[test]
    fn sd02_line_and_sgn_are_the_piecewise_functions() {
        let rows = &SD02_TABLE1;
        for i in 0..=2000 {
            let w = 0.1 + 0.35 * i as f64 / 2000.0;
            let (slope, intercept) = sd02_line(w, 1.0);
            let j = rows.iter().rposition(|r| w >= r[0]);
            let (s, c) = match j {
                None => (rows[0][1], rows[0][2]),
                Some(j) if j + 1 == rows.len() => (rows[j][1], rows[j][2]),
                Some(j) => {
                    let f = (w - rows[j][0]) / (rows[j + 1][0] - rows[j][0]);
                    (
                        rows[j][1] + (rows[j + 1][1] - rows[j][1]) * f,
                        rows[j][2] + (rows[j + 1][2] - rows[j][2]) * f,
                    )
                }
            };
            assert!(
                (slope - s).abs() < 1e-12 && (intercept - c).abs() < 1e-12,
                "ω̂ = {w}"
            );
        }
        // U_tip = 0 (ω̂ = ∞): the last row.
        let last = rows[rows.len() - 1];
        assert_eq!(sd02_line(1.0, 0.0), (last[1], last[2]));
        assert_eq!(
            (sgn(2.0), sgn(-0.5), sgn(0.0), sgn(-0.0)),
            (1.0, -1.0, 0.0, 0.0)
        );
    }
}
