//! The commands behind `src/main.rs`, one module each: its clap arguments and its `run`.
//!
//! `plot`, `reproduce` and `bench` keep their arguments beside their code
//! ([`crate::app::plot`], [`crate::app::reproduce`], [`crate::app::bench`]).

pub mod adapters;
pub mod fit;
pub mod merge;
pub mod params;
pub mod sensitivity;
pub mod slurm;
pub mod slurm_jobs;
pub mod sweep;
pub mod table;
pub mod trace;
pub mod trim;
pub mod validate;
pub mod verify;
pub mod wing;

use crate::spec::Spec;
use std::path::Path;

/// A choice of the library (`ALL`, `name`, `help`) as a clap value, so that the names and their
/// help have one source.
macro_rules! value_enum {
    ($(#[$m:meta])* $wrapper:ident($ty:ty)) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub struct $wrapper(pub $ty);

        impl clap::ValueEnum for $wrapper {
            fn value_variants<'a>() -> &'a [Self] {
                static ALL: std::sync::LazyLock<Vec<$wrapper>> =
                    std::sync::LazyLock::new(|| <$ty>::ALL.iter().map(|k| $wrapper(*k)).collect());
                &ALL
            }

            fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
                let value = clap::builder::PossibleValue::new(self.0.name());
                Some(match self.0.help() {
                    "" => value,
                    help => value.help(help),
                })
            }
        }
    };
}

value_enum! {
    /// `--backend`.
    BackendArg(crate::backend::Kind)
}

value_enum! {
    /// `--on-device-error`.
    OnDeviceErrorArg(crate::run::OnDeviceError)
}

/// Loads the spec of `trace`, `sweep` and `validate`. A `kinematics.fourier` fitted to a CSV
/// prints the fit's residuals (angle and rate, per angle) to stderr, unless `quiet`, so that one
/// sees when `terms` is too small (docs/MODEL.md §4).
pub fn load_spec(path: &Path, quiet: bool) -> Result<Spec, String> {
    let spec = Spec::load(path)?;
    if let (Some((csv, report)), false) = (&spec.fourier_fit, quiet) {
        eprintln!("kinematics.fourier.csv = {}: {report}", csv.display());
    }
    Ok(spec)
}
