//! `flapsweep validate`: the GPU or CPU f32 path checked against the f64 reference.

use super::BackendArg;
use crate::app::adapter_cache::{self, backend_choice};
use crate::backend::{validate, Kind};
use crate::spec::Spec;
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
#[command(
    after_help = "Examples:\n  flapsweep validate                   # the built-in hover map, every combination\n  \
flapsweep validate my.toml --sample 10000 --backend cpu\n\n\
Each checked combination is evaluated on the chosen path and on the f64 reference; the report \
gives the largest error of every quantity against the stated forward-error bound and the worst \
cases. The exit status is 1 if any value exceeds the bound."
)]
pub struct ValidateArgs {
    /// The spec (TOML). Without one, the built-in hover map.
    pub spec: Option<PathBuf>,
    /// Check this many combinations drawn at random (plus the edge cases); all if not given.
    #[arg(long)]
    pub sample: Option<u64>,
    /// Seed of the sample.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The path checked: a GPU through wgpu (auto, or one API) or the CPU in f32 (`reference`
    /// checks the reference against itself).
    #[arg(long, value_enum, default_value_t = BackendArg(Kind::Auto))]
    pub backend: BackendArg,
    /// Use the adapter whose name contains this text (see `flapsweep adapters`).
    #[arg(long)]
    pub adapter: Option<String>,
    /// How many of the worst cases to print.
    #[arg(long, default_value_t = 8)]
    pub worst: usize,
}

pub fn run(a: ValidateArgs) -> Result<(), String> {
    // Before the device is opened (and its line printed).
    if a.sample == Some(0) {
        return Err(validate::NO_SAMPLE.into());
    }
    let spec = match &a.spec {
        Some(p) => super::load_spec(p, false)?,
        None => Spec::hover_map(),
    };
    let opened = backend_choice(a.backend.0, a.adapter.as_deref()).open()?;
    adapter_cache::keep(&opened);
    eprintln!("{}", opened.line);
    let report = validate::run(&spec, &*opened.backend, a.sample, a.seed)?;
    print!("{}", report.render(a.worst));
    if report.passed() {
        Ok(())
    } else {
        Err(format!(
            "{} of {} checked values exceed the tolerance",
            report.failures, report.checked
        ))
    }
}
