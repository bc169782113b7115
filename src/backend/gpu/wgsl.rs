//! The kernel source, assembled when it is first needed: a block of constants generated from the
//! Rust tables the kernel mirrors (slot numbers, option and family ids, table layouts, SD02
//! Table 1), then the hand-written `shaders/` files in the order [`super::shaders`] lists them.
//! The block declares only the constants the hand-written files name, so the module has no
//! unused constants; no `shaders/` file declares one of them itself.

pub use super::shaders::sources;
use crate::core::kinematics::MAX_FOURIER_TERMS;
use crate::core::model::{COEFFICIENTS, QUANTITIES, SD02_TABLE1};
use crate::core::params::{Choice, Family, RotationRate, Rotational, Slot, Torque, Translational};
use crate::core::params::{N_SLOTS, SLOTS};
use crate::core::real;
use crate::sampling::sobol;
use std::collections::BTreeSet;
use std::f64::consts::PI;

/// Fourier coefficients per angle in the `tables` binding: a0, a[MAX_FOURIER_TERMS],
/// b[MAX_FOURIER_TERMS] (the layout of [`super::fourier_flat`]).
pub const FOURIER_STRIDE: usize = 1 + 2 * MAX_FOURIER_TERMS;
/// Where the Sobol' direction numbers start in `tables`: after the three angles' series.
pub const SOBOL_OFFSET: usize = 3 * FOURIER_STRIDE;

/// One constant the kernel may take from Rust.
#[derive(Clone, Debug, PartialEq)]
pub struct Const {
    pub name: String,
    /// WGSL type (`u32`, `f32`, `array<vec3<f32>, N>`).
    pub ty: String,
    /// WGSL expression.
    pub value: String,
    /// Where it comes from.
    pub source: String,
}

fn uint(name: impl Into<String>, v: usize, source: impl Into<String>) -> Const {
    Const {
        name: name.into(),
        ty: "u32".into(),
        value: format!("{}u", u32::try_from(v).expect("fits in u32")),
        source: source.into(),
    }
}

/// An f32 literal that parses back to exactly `v as f32` (Rust's shortest round-trip form).
fn float_literal(v: f64) -> String {
    let s = format!("{:?}", v as f32);
    if s.contains(['.', 'e']) {
        s
    } else {
        format!("{s}.0")
    }
}

fn float(name: &str, v: f64, source: &str) -> Const {
    Const {
        name: name.into(),
        ty: "f32".into(),
        value: float_literal(v),
        source: source.into(),
    }
}

/// `VoltagePP` → `VOLTAGE_P_P`, `BermanWang` → `BERMAN_WANG`.
pub fn screaming_snake(name: &str) -> String {
    let mut out = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_ascii_uppercase() && i > 0 {
            out.push('_');
        }
        out.push(c.to_ascii_uppercase());
    }
    out
}

/// The kernel's name of a slot: `S_<NAME>`.
pub fn slot_const(s: Slot) -> String {
    format!("S_{}", screaming_snake(&format!("{s:?}")))
}

/// The kernel's name of a decoding mode: `SAMPLING_<MODE>`.
pub fn sampling_const(m: super::SamplingMode) -> String {
    format!("SAMPLING_{}", screaming_snake(&format!("{m:?}")))
}

/// The kernel's name of an option: `<PREFIX>_<VARIANT>`.
pub fn choice_const<C: Choice>(c: C) -> String {
    format!("{}_{}", C::WGSL_PREFIX, screaming_snake(c.variant()))
}

fn choices<C: Choice>(out: &mut Vec<Const>, slot: Slot) {
    for &c in C::ALL {
        let info = slot.info();
        out.push(uint(
            choice_const(c),
            c.index(),
            format!("{}.{} = \"{}\"", info.section, info.name, c.name()),
        ));
    }
}

/// Every constant the kernel may take from Rust, in the order they are declared.
pub fn constants() -> Vec<Const> {
    let mut out = vec![uint("N_SLOTS", N_SLOTS, "params::N_SLOTS")];
    for (&s, info) in Slot::ALL.iter().zip(SLOTS) {
        out.push(uint(
            slot_const(s),
            s as usize,
            format!("{}.{}", info.section, info.name),
        ));
    }
    out.push(float("PI", PI, "π"));
    out.push(float("TAU", 2.0 * PI, "2π"));
    out.push(float("DEG", PI / 180.0, "π / 180 (real::rad)"));
    out.push(float(
        "LOG2E",
        std::f64::consts::LOG2_E,
        "log₂ e (real::poly_exp)",
    ));
    out.push(float("LN2_HI", real::LN2_HI as f64, "real::LN2_HI"));
    out.push(float("LN2_LO", real::LN2_LO as f64, "real::LN2_LO"));
    out.push(float(
        "F32_EPSILON",
        f32::EPSILON as f64,
        "f32::EPSILON (Real::epsilon, model::resolved)",
    ));
    out.push(float(
        "SIGN_LEVEL",
        crate::core::model::SIGN_LEVEL,
        "model::SIGN_LEVEL",
    ));
    choices::<Family>(&mut out, Slot::Family);
    choices::<Translational>(&mut out, Slot::Translational);
    choices::<Rotational>(&mut out, Slot::Rotational);
    choices::<Torque>(&mut out, Slot::Torque);
    choices::<RotationRate>(&mut out, Slot::RotationRate);
    for &m in super::SamplingMode::ALL {
        out.push(uint(
            sampling_const(m),
            m as usize,
            format!("gpu::SamplingMode::{m:?}"),
        ));
    }
    out.push(uint(
        "DYNAMIC",
        super::Options::DYNAMIC as usize,
        "gpu::Options::DYNAMIC",
    ));
    out.push(uint(
        "MAX_AXES",
        super::MAX_AXES,
        "gpu::MAX_AXES (Sweep.start_digits)",
    ));
    out.push(uint(
        "POSE_FLOATS",
        super::POSE_FLOATS,
        "gpu::POSE_FLOATS (size of model::Pose<f32>)",
    ));
    out.push(uint(
        "MAX_FOURIER_TERMS",
        MAX_FOURIER_TERMS,
        "kinematics::MAX_FOURIER_TERMS",
    ));
    out.push(uint(
        "FOURIER_STRIDE",
        FOURIER_STRIDE,
        "gpu::wgsl::FOURIER_STRIDE",
    ));
    out.push(uint(
        "SOBOL_OFFSET",
        SOBOL_OFFSET,
        "gpu::wgsl::SOBOL_OFFSET",
    ));
    out.push(uint("SOBOL_BITS", sobol::BITS, "sobol::BITS"));
    out.push(uint(
        "N_QUANTITIES",
        QUANTITIES.len(),
        "model::QUANTITIES.len()",
    ));
    for (i, q) in QUANTITIES.iter().enumerate() {
        out.push(uint(
            q.wgsl_const(),
            i,
            format!("{} (outputs::QUANTITIES)", q.name),
        ));
    }
    // The force model's coefficients, as abstract constants so that the kernel's constant
    // expressions (e.g. a phase in degrees / 360) are evaluated exactly, as the literals were.
    for &(name, value) in COEFFICIENTS {
        out.push(Const {
            name: name.into(),
            ty: String::new(),
            value: format!("{value:?}"),
            source: format!("model::{name}"),
        });
    }
    out.push(uint(
        "SD02_TABLE1_ROWS",
        SD02_TABLE1.len(),
        "model::SD02_TABLE1.len()",
    ));
    let rows: Vec<String> = SD02_TABLE1
        .iter()
        .map(|r| format!("    vec3({}),\n", r.map(float_literal).join(", ")))
        .collect();
    out.push(Const {
        name: "SD02_TABLE1".into(),
        ty: format!("array<vec3<f32>, {}>", SD02_TABLE1.len()),
        value: format!("array(\n{})", rows.concat()),
        source: "model::SD02_TABLE1: ω̂, slope, C_rot intercept".into(),
    });
    out
}

/// The identifiers a WGSL source names outside its comments.
pub fn identifiers(src: &str) -> BTreeSet<&str> {
    let mut out = BTreeSet::new();
    for line in src.lines() {
        let code = line.split("//").next().unwrap_or("");
        out.extend(
            code.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .filter(|w| w.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')),
        );
    }
    out
}

/// The generated declarations: each of [`constants`] that `hand_written` names.
pub fn constants_block(hand_written: &str) -> String {
    let used = identifiers(hand_written);
    let mut out = String::from(
        "// Generated from Rust by gpu::wgsl::constants (the constants the kernel names).\n",
    );
    for c in constants() {
        if used.contains(c.name.as_str()) {
            let ty = if c.ty.is_empty() {
                String::new()
            } else {
                format!(": {}", c.ty)
            };
            out += &format!("const {}{ty} = {}; // {}\n", c.name, c.value, c.source);
        }
    }
    out
}

/// The whole kernel: the generated constants, then [`sources`].
pub fn assemble() -> String {
    let hand_written: String = sources().iter().map(|(_, s)| *s).collect();
    constants_block(&hand_written) + "\n" + &hand_written
}
