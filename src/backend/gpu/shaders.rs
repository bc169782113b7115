//! The one list of the kernel's hand-written sources: every `.wgsl` file under `shaders/`, included
//! here and nowhere else, in the order [`wgsl::assemble`](super::wgsl::assemble) joins them ([`sources`]):
//! the shared declarations, the kinematics dispatch, each family's file in [`Family::ALL`]
//! order, then the model.

use crate::core::params::{Choice, Family};

/// One hand-written source: its path in the repository and its text.
pub type Source = (&'static str, &'static str);

/// The [`Source`] of the file at `$path` (relative to the repository root).
macro_rules! shader {
    ($path:literal) => {
        (
            $path,
            include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/", $path)),
        )
    };
}

/// The bindings, structs and helpers every other file uses.
const COMMON: Source = shader!("shaders/common.wgsl");
/// The pieces the families share and the dispatch over them (`angles`).
const KINEMATICS: Source = shader!("shaders/kinematics/mod.wgsl");
/// The force model, the sweep and the pose pre-pass entry points.
const MODEL: Source = shader!("shaders/model.wgsl");

/// A kinematics family's file: its `family_<file>` and the functions only it uses (Rust
/// twin: its file in `core/kinematics/`). No wildcard arm: a new family needs its file here.
pub fn family_file(family: Family) -> Source {
    match family {
        Family::Sinusoid => shader!("shaders/kinematics/sinusoid.wgsl"),
        Family::BermanWang => shader!("shaders/kinematics/berman_wang.wgsl"),
        Family::SaneDickinson => shader!("shaders/kinematics/sane_dickinson.wgsl"),
        Family::ConstantRotation => shader!("shaders/kinematics/constant_rotation.wgsl"),
        Family::Fourier => shader!("shaders/kinematics/fourier.wgsl"),
        Family::TwoActuator => shader!("shaders/kinematics/two_actuator.wgsl"),
    }
}

/// Every hand-written source, in assembly order: (path, text).
pub fn sources() -> Vec<(String, &'static str)> {
    [COMMON, KINEMATICS]
        .into_iter()
        .chain(Family::ALL.iter().map(|&f| family_file(f)))
        .chain([MODEL])
        .map(|(path, text)| (path.to_string(), text))
        .collect()
}
