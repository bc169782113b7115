//! Every scalar the model takes, as one flat vector of named slots.
//!
//! A sweep is a base vector plus axes over some slots; a combination index decodes to a full
//! vector (on the CPU in f64, on the GPU in f32 — the kernel's `const S_…` are generated from
//! [`Slot`]). Categorical options (coefficient sets, families, torque model) are [`Choice`]
//! enums held in slots as small integers, so they can be swept like any other parameter.

use crate::core::real::Real;
use std::fmt;
use std::ops::{Index, IndexMut};

/// What values a slot accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A real number in `[min, max]` (either end may be infinite), in the slot's unit.
    Real { min: f64, max: f64 },
    /// One of the listed names; the slot holds its index.
    Choice(&'static [&'static str]),
    /// `true` / `false`, held as 1 / 0.
    Bool,
}

/// A slot's name (the spec key), unit, default and allowed values.
#[derive(Clone, Copy, Debug)]
pub struct SlotInfo {
    pub name: &'static str,
    /// The TOML table the key lives in.
    pub section: &'static str,
    pub unit: &'static str,
    pub default: f64,
    pub kind: Kind,
    pub doc: &'static str,
}

/// A categorical option: an enum whose variants, in order, are the option's spec names and
/// slot values (0, 1, …). The WGSL kernel names variant `V` of an option with prefix `P` as
/// `const P_V: u32` (`V` in SCREAMING_SNAKE_CASE), generated from this trait.
pub trait Choice: Copy + Eq + std::fmt::Debug + 'static {
    /// Every variant, in slot-value order.
    const ALL: &'static [Self];
    /// The spec names, in the same order.
    const NAMES: &'static [&'static str];
    /// The prefix of the kernel's constants.
    const WGSL_PREFIX: &'static str;
    /// The value the slot holds.
    fn index(self) -> usize;
    /// The Rust variant name (`BermanWang`).
    fn variant(self) -> &'static str;
    /// The variant whose slot value is `i`.
    fn from_index(i: usize) -> Option<Self> {
        Self::ALL.get(i).copied()
    }
    /// The spec name (`"berman-wang"`).
    fn name(self) -> &'static str {
        Self::NAMES[self.index()]
    }
    /// The slot value as a number.
    fn value<T: Real>(self) -> T {
        T::k(self.index() as f64)
    }
}

macro_rules! choice {
    ($(#[$m:meta])* $ty:ident, $names:ident, $prefix:literal { $( $(#[$vm:meta])* $var:ident = $name:literal, )* }) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[repr(usize)]
        pub enum $ty { $( $(#[$vm])* $var, )* }

        impl Choice for $ty {
            const ALL: &'static [Self] = &[ $( $ty::$var, )* ];
            const NAMES: &'static [&'static str] = &[ $( $name, )* ];
            const WGSL_PREFIX: &'static str = $prefix;
            #[inline(always)]
            fn index(self) -> usize {
                self as usize
            }
            fn variant(self) -> &'static str {
                match self { $( $ty::$var => stringify!($var), )* }
            }
        }

        #[doc = concat!("The spec names of [`", stringify!($ty), "`], in slot-value order.")]
        pub const $names: &[&str] = <$ty as Choice>::NAMES;
    };
}

choice! {
    /// `kinematics.family`: how the wing angles move (docs/MODEL.md §4, [`crate::core::kinematics`]).
    Family, FAMILIES, "FAMILY" {
        Sinusoid = "sinusoid",
        BermanWang = "berman-wang",
        SaneDickinson = "sane-dickinson",
        ConstantRotation = "constant-rotation",
        Fourier = "fourier",
        TwoActuator = "two-actuator",
    }
}

choice! {
    /// `model.translational`: the translational force coefficients C_L(α), C_D(α).
    Translational, TRANSLATIONAL, "TRANS" {
        /// Dickinson et al. 1999 (SD02 eq. 4).
        Dickinson1999 = "dickinson1999",
        WhitneyWood2010 = "whitney-wood2010",
        Wang2004 = "wang2004",
        /// Dickinson's form with the spec's `lift_coefficients` and `drag_coefficients`.
        DickinsonForm = "dickinson-form",
    }
}

choice! {
    /// `model.rotational`: the rotational force coefficient C_rot (SD02 eq. 2).
    Rotational, ROTATIONAL, "ROT" {
        /// Fung's thin-airfoil value π(3/4 − x̂0).
        Theory = "theory",
        /// `model.rotational_coefficient`.
        Constant = "constant",
        /// SD02 Table 1, interpolated in ω̂.
        Measured = "sd2002-measured",
    }
}

choice! {
    /// `model.torque`: how the aerodynamic torque is taken.
    Torque, TORQUE, "TORQUE" {
        Integrated = "integrated",
        /// All force at 70 % span (CH10).
        CentreOfPressure = "centre-of-pressure",
    }
}

choice! {
    /// `model.rotation_rate`: the rate in the rotational force.
    RotationRate, ROTATION_RATE, "ROTATION_RATE" {
        AlphaDot = "alpha-dot",
        Spanwise = "spanwise",
    }
}

const ANY: Kind = Kind::Real {
    min: f64::NEG_INFINITY,
    max: f64::INFINITY,
};
const POSITIVE: Kind = Kind::Real {
    min: f64::MIN_POSITIVE,
    max: f64::INFINITY,
};
const NONNEG: Kind = Kind::Real {
    min: 0.0,
    max: f64::INFINITY,
};
const fn range(min: f64, max: f64) -> Kind {
    Kind::Real { min, max }
}

macro_rules! slots {
    ($( $id:ident = $idx:literal : $section:literal, $name:literal, $unit:literal, $default:expr, $kind:expr, $doc:literal; )*) => {
        /// Slot numbers. The WGSL kernel's `const S_<NAME>` are generated from them.
        #[allow(non_camel_case_types)]
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[repr(usize)]
        pub enum Slot { $( $id = $idx, )* }

        /// The table of all slots, indexed by `Slot as usize`.
        pub const SLOTS: &[SlotInfo] = &[ $( SlotInfo { name: $name, section: $section, unit: $unit, default: $default, kind: $kind, doc: $doc }, )* ];

        impl Slot {
            pub const ALL: &'static [Slot] = &[ $( Slot::$id, )* ];
        }
    };
}

slots! {
    Density = 0: "fluid", "density_kg_m3", "kg/m^3", 1.225, POSITIVE, "fluid density ρ";
    Viscosity = 1: "fluid", "kinematic_viscosity_m2_s", "m^2/s", 1.5e-5, POSITIVE, "kinematic viscosity ν (for Re only)";
    WingLength = 2: "wing", "length_m", "m", 0.25, POSITIVE, "wing length R, hinge to tip (scales the preset's planform)";
    MeanChord = 3: "wing", "mean_chord_m", "m", 0.067, POSITIVE, "mean chord c̄ = S/R (scales the preset's planform)";
    Family = 4: "kinematics", "family", "", Family::Sinusoid as usize as f64, Kind::Choice(FAMILIES), "kinematics family";
    Frequency = 5: "kinematics", "frequency_hz", "Hz", 0.168, POSITIVE, "wingbeat frequency n (constant-rotation: 1 / trial length)";
    StrokeAmplitude = 6: "kinematics", "stroke_amplitude_deg", "deg", 140.0, range(0.0, 360.0), "stroke amplitude Φ, peak to peak";
    StrokeOffset = 7: "kinematics", "stroke_offset_deg", "deg", 0.0, range(-180.0, 180.0), "mean stroke angle φ0";
    RotationAmplitude = 8: "kinematics", "rotation_amplitude_deg", "deg", 45.0, range(-180.0, 180.0), "rotation amplitude ψ_m (CH10: 45)";
    DeviationAmplitude = 9: "kinematics", "deviation_amplitude_deg", "deg", 0.0, range(-180.0, 180.0), "deviation amplitude Θ, peak to peak (CH10 Table 1)";
    DeviationPhase = 10: "kinematics", "deviation_phase_deg", "deg", 0.0, ANY, "deviation timing β (CH10 Table 1)";
    DeviationOffset = 11: "kinematics", "deviation_offset_deg", "deg", 0.0, range(-90.0, 90.0), "deviation offset Θ0";
    DeviationSlope = 12: "kinematics", "deviation_stroke_slope", "deg/deg", 0.0, range(-10.0, 10.0), "deviation proportional to stroke angle, θ += k φ (CH10 set G: 30/70)";
    AlphaMid = 13: "kinematics", "alpha_mid_deg", "deg", 45.0, range(0.0, 90.0), "angle of attack at mid-stroke (ψ_m = 90° − α_mid)";
    RotationPhase = 14: "kinematics", "rotation_phase", "cycle", 0.0, range(-0.5, 0.5), "rotation timing, fraction of a cycle, + = advanced";
    StrokeShapeK = 15: "kinematics", "stroke_shape_k", "", 0.01, range(0.0, 1.0), "Berman–Wang K: 0 sinusoid, 1 triangle";
    RotationShapeCEta = 16: "kinematics", "rotation_shape_c_eta", "", 2.0, range(0.0, 1.0e3), "Berman–Wang C_η: 0 sinusoid, ∞ square wave";
    RotationDuration = 17: "kinematics", "rotation_duration", "cycle", 0.2, range(1.0e-3, 0.5), "Sane–Dickinson flip duration, fraction of a cycle";
    TipSpeed = 18: "kinematics", "tip_speed_m_s", "m/s", 0.272, NONNEG, "constant-rotation tip speed U_t (SD02)";
    AngularVelocity = 19: "kinematics", "angular_velocity_rad_s", "rad/s", 1.016, ANY, "constant-rotation angular velocity ω (SD02)";
    VoltagePP = 20: "kinematics", "voltage_pp_v", "V", 84.0, range(0.0, 1.0e4), "two-actuator drive, peak-to-peak volts";
    ActuatorPhase = 21: "kinematics", "actuator_phase_deg", "deg", 0.0, range(-180.0, 180.0), "two-actuator phase, lagging behind leading actuator";
    StrokeGain = 22: "kinematics", "stroke_gain_deg_per_v", "deg/V", 1.4, ANY, "transmission: stroke φ per mean actuator volt (MFI: ≈1.4)";
    RotationGain = 23: "kinematics", "rotation_gain_deg_per_v", "deg/V", 2.5, ANY, "transmission: rotation ψ per differential volt (assumed)";
    BodyRollRate = 24: "body", "body_roll_rate_deg_s", "deg/s", 0.0, ANY, "body angular velocity about x_s";
    BodyPitchRate = 25: "body", "body_pitch_rate_deg_s", "deg/s", 0.0, ANY, "body angular velocity about y_s";
    BodyYawRate = 26: "body", "body_yaw_rate_deg_s", "deg/s", 0.0, ANY, "body angular velocity about z_s";
    BodyVelocityX = 27: "body", "body_velocity_x_m_s", "m/s", 0.0, ANY, "body velocity along x_s";
    BodyVelocityY = 28: "body", "body_velocity_y_m_s", "m/s", 0.0, ANY, "body velocity along y_s";
    BodyVelocityZ = 29: "body", "body_velocity_z_m_s", "m/s", 0.0, ANY, "body velocity along z_s";
    BodyAngle = 30: "body", "body_angle_deg", "deg", 45.0, range(-180.0, 180.0), "free body angle χ0, body x_b pitched up from x_s";
    HingeX = 31: "body", "hinge_x_m", "m", 0.0, ANY, "right-wing hinge, x_s from the centre of mass";
    HingeY = 32: "body", "hinge_y_m", "m", 0.0, ANY, "right-wing hinge, y_s from the centre of mass (right wing at −y)";
    HingeZ = 33: "body", "hinge_z_m", "m", 0.0, ANY, "right-wing hinge, z_s from the centre of mass";
    Translational = 34: "model", "translational", "", Translational::Dickinson1999 as usize as f64, Kind::Choice(TRANSLATIONAL), "translational coefficient set";
    Rotational = 35: "model", "rotational", "", Rotational::Constant as usize as f64, Kind::Choice(ROTATIONAL), "rotational coefficient model";
    RotationalCoefficient = 36: "model", "rotational_coefficient", "", 1.55, ANY, "C_rot for rotational = \"constant\" (SD02 revised model)";
    Axis = 37: "model", "axis", "chord", 0.25, range(-10.0, 10.0), "rotation axis x̂0: 0 leading edge, 1 trailing edge";
    AddedMass = 38: "model", "added_mass", "", 1.0, Kind::Bool, "include the added-mass force (SD02 eq. 3)";
    Torque = 39: "model", "torque", "", Torque::Integrated as usize as f64, Kind::Choice(TORQUE), "torque from the element forces, or all force at 70 % span (CH10)";
    RotationRate = 40: "model", "rotation_rate", "", RotationRate::Spanwise as usize as f64, Kind::Choice(ROTATION_RATE), "rate in the rotational force: the spanwise wing angular velocity, or α̇ (docs/MODEL.md §7)";
    Wings = 41: "model", "wings", "", 2.0, range(1.0, 2.0), "1: right wing only, 2: both wings (mirror images)";
    StrokePlaneAngle = 42: "body", "stroke_plane_angle_deg", "deg", 0.0, range(-90.0, 90.0), "stroke plane tilt β from the horizontal, + = z_s tilted forward (lab frame, docs/MODEL.md §2)";
    FlightSpeed = 43: "fluid", "flight_speed_m_s", "m/s", 0.0, NONNEG, "flight speed through still air (lab frame; adds to the body velocity, docs/MODEL.md §10)";
    ClimbAngle = 44: "fluid", "climb_angle_deg", "deg", 0.0, range(-90.0, 90.0), "flight path above the horizontal, + = climbing (with flight_speed_m_s)";
    // --- Fitted coefficients (`flapsweep fit` solves for them). The `[i]` slots are
    // the components of the vector keys `lift_coefficients = [c0, c1]` and `drag_coefficients =
    // [d0, d1]` (docs/MODEL.md §6); the defaults are dickinson1999's (model::DICKINSON1999_*).
    LiftCoefficient0 = 45: "model", "lift_coefficients[0]", "", crate::core::model::DICKINSON1999_LIFT_MEAN, ANY, "dickinson-form C_L = c0 + c1 sin(2.13α − 7.20°): c0";
    LiftCoefficient1 = 46: "model", "lift_coefficients[1]", "", crate::core::model::DICKINSON1999_LIFT_AMPLITUDE, ANY, "dickinson-form C_L: c1";
    DragCoefficient0 = 47: "model", "drag_coefficients[0]", "", crate::core::model::DICKINSON1999_DRAG_MEAN, ANY, "dickinson-form C_D = d0 + d1 cos(2.04α − 9.82°): d0";
    DragCoefficient1 = 48: "model", "drag_coefficients[1]", "", -crate::core::model::DICKINSON1999_DRAG_AMPLITUDE, ANY, "dickinson-form C_D: d1";
    AddedMassScale = 49: "model", "added_mass_scale", "", 1.0, ANY, "factor on the added-mass force (SD02 eq. 3) where added_mass = true";
    RotationalDragCoefficient = 50: "model", "rotational_drag_coefficient", "", 0.0, ANY, "C_rd of the rotational drag −½C_rd ρ|ω_s|ω_s∬x|x|dA (docs/MODEL.md eq. 7.4); 0: off";
    RotationalTheoryScale = 51: "model", "rotational_theory_scale", "", 1.0, ANY, "factor on C_rot = π(¾ − x̂0) where rotational = \"theory\" (docs/MODEL.md §7)";
    // --- End of the fitted coefficients.
}

/// The vector keys: (spec key, its component slots). `key = [x0, x1]` sets the components;
/// a component is swept by its own key, `"key[0]" = [a, b, c]`.
pub const VECTOR_KEYS: &[(&str, &[Slot])] = &[
    (
        "lift_coefficients",
        &[Slot::LiftCoefficient0, Slot::LiftCoefficient1],
    ),
    (
        "drag_coefficients",
        &[Slot::DragCoefficient0, Slot::DragCoefficient1],
    ),
];

/// Number of slots (the WGSL `N_SLOTS`).
pub const N_SLOTS: usize = SLOTS.len();
const _: () = {
    // `Slot as usize` indexes `SLOTS`: the discriminants are 0, 1, … in order.
    let mut i = 0;
    while i < N_SLOTS {
        assert!(Slot::ALL[i] as usize == i);
        i += 1;
    }
    assert!(Slot::ALL.len() == N_SLOTS);
};

/// A full parameter vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params<T>(pub [T; N_SLOTS]);

impl<T: Real> Params<T> {
    /// All defaults (the robofly-sized wing in air).
    pub fn defaults() -> Self {
        let mut p = [T::zero(); N_SLOTS];
        for (v, s) in p.iter_mut().zip(SLOTS) {
            *v = T::k(s.default);
        }
        Params(p)
    }
    pub fn cast<U: Real>(&self) -> Params<U> {
        let mut p = [U::zero(); N_SLOTS];
        for (o, v) in p.iter_mut().zip(self.0.iter()) {
            *o = U::k(v.f64());
        }
        Params(p)
    }
    /// The index held by a categorical slot.
    pub fn choice(&self, s: Slot) -> usize {
        self[s].f64().round().max(0.0) as usize
    }
    /// The option held by a categorical slot (`None` for an index out of range).
    pub fn option<C: Choice>(&self, s: Slot) -> Option<C> {
        C::from_index(self.choice(s))
    }
    pub fn flag(&self, s: Slot) -> bool {
        self[s].f64() != 0.0
    }
}

impl<T> Index<Slot> for Params<T> {
    type Output = T;
    #[inline(always)]
    fn index(&self, s: Slot) -> &T {
        &self.0[s as usize]
    }
}
impl<T> IndexMut<Slot> for Params<T> {
    #[inline(always)]
    fn index_mut(&mut self, s: Slot) -> &mut T {
        &mut self.0[s as usize]
    }
}

impl Slot {
    pub fn info(self) -> &'static SlotInfo {
        &SLOTS[self as usize]
    }
    /// Finds a slot by spec key, with or without its section (`"model.axis"` or `"axis"`).
    pub fn by_name(name: &str) -> Option<Slot> {
        let (sec, key) = match name.split_once('.') {
            Some((s, k)) => (Some(s), k),
            None => (None, name),
        };
        Slot::ALL
            .iter()
            .copied()
            .find(|s| s.info().name == key && sec.is_none_or(|sec| s.info().section == sec))
    }
}

/// A parameter value refused: out of its slot's range ([`check`]) or a vector a kinematics
/// family cannot run (`kinematics::validate`). `message` names the key and what it allows.
#[derive(Clone, Debug, PartialEq)]
pub struct Invalid {
    /// The slot at fault.
    pub slot: Slot,
    pub message: String,
}

impl fmt::Display for Invalid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Invalid {}

/// Checks one value against its slot's allowed range, with a message naming the key.
pub fn check(slot: Slot, v: f64) -> Result<(), Invalid> {
    let info = slot.info();
    let bad = |message: String| Err(Invalid { slot, message });
    match info.kind {
        Kind::Real { min, max } => {
            if !v.is_finite() {
                return bad(format!(
                    "{}.{} = {v} is not a finite number",
                    info.section, info.name
                ));
            }
            if v < min || v > max {
                if min == f64::MIN_POSITIVE && v > 0.0 {
                    // Subnormal: positive, but below the smallest normal f64.
                    return bad(format!(
                        "{}.{} = {v:e} is out of range: must be > 0 {} and a normal number (at least {min:e}; subnormal numbers are refused)",
                        info.section, info.name, info.unit
                    ));
                }
                let lo = if min == f64::MIN_POSITIVE {
                    "> 0".to_string()
                } else {
                    format!("≥ {min}")
                };
                let hi = if max.is_finite() {
                    format!(" and ≤ {max}")
                } else {
                    String::new()
                };
                return bad(format!(
                    "{}.{} = {v} is out of range: must be {lo}{hi} {}",
                    info.section, info.name, info.unit
                ));
            }
        }
        Kind::Choice(names) => {
            if v.fract() != 0.0 || v < 0.0 || v as usize >= names.len() {
                return bad(format!(
                    "{}.{} has no option number {v}",
                    info.section, info.name
                ));
            }
        }
        Kind::Bool => {
            if v != 0.0 && v != 1.0 {
                return bad(format!(
                    "{}.{} must be true or false",
                    info.section, info.name
                ));
            }
        }
    }
    Ok(())
}
