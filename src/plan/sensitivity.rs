//! A Sobol' sensitivity run's plan: Saltelli's design over the spec's swept parameters, the
//! outputs whose indices it estimates, and where its evaluations go.

use super::{Error, Output, Plan, SobolRun};
use crate::backend::choice::Choice;
use crate::core::model::QUANTITIES;
use crate::io::{self, Format};
use crate::reduce::sensitivity::{Design, MAX_PARAMETERS};
use crate::run::{FaultPlan, OnDeviceError};
use crate::spec::Spec;
use std::path::PathBuf;

/// A sensitivity run as asked for.
#[derive(Clone, Debug)]
pub struct SensitivityRequest {
    pub spec: Spec,
    /// The outputs, by name (`QUANTITIES`).
    pub outputs: Vec<String>,
    /// Base points N.
    pub n: u64,
    pub second_order: bool,
    /// Batches of base points for the confidence intervals.
    pub batches: usize,
    /// Also write every evaluation here (.npy or .csv); `force` replaces it.
    pub evaluations: Option<PathBuf>,
    pub force: bool,
    pub backend: Choice,
}

impl Plan {
    /// Checks a sensitivity request and resolves it into a plan.
    pub fn sensitivity(r: SensitivityRequest) -> Result<Plan, Error> {
        let n = r.n;
        let outputs: Vec<usize> = r
            .outputs
            .iter()
            .map(|o| {
                QUANTITIES
                    .iter()
                    .position(|q| q.name == o.trim())
                    .ok_or_else(|| {
                        Error::Invalid(format!(
                            "--outputs: unknown output `{o}`; allowed are {}",
                            QUANTITIES
                                .iter()
                                .map(|q| q.name)
                                .collect::<Vec<_>>()
                                .join(", ")
                        ))
                    })
            })
            .collect::<Result<_, _>>()?;
        if r.batches < 2 || r.batches as u64 > n {
            return Err(Error::Invalid(format!(
                "--batches {}: must be from 2 to N = {n}",
                r.batches
            )));
        }
        let d = r.spec.axes.len();
        let design = Design {
            d,
            second_order: r.second_order,
        };
        let rows = n * design.per_base() as u64;
        let evaluations = match &r.evaluations {
            Some(p) => {
                if p.is_dir() {
                    return Err(Error::Invalid(format!(
                        "--evaluations {}: is a directory; give a file name (.npy or .csv)",
                        p.display()
                    )));
                }
                if p.exists() && !r.force && !io::is_special(p) {
                    return Err(Error::Refused(format!(
                        "--evaluations {}: exists; pass --force to replace it (it is left as it is)",
                        p.display()
                    )));
                }
                Format::from_path(p).map_err(|e| {
                    Error::Invalid(e.to_string().replacen("--out", "--evaluations", 1))
                })?;
                let sidecar = serde_json::json!({
                    "what": "the model evaluations of a Saltelli design, one row each, in SALib's order: for each base point A, AB_1..AB_D, [BA_1..BA_D,] B",
                    "spec": r.spec.source,
                    "parameters": r.spec.axes.iter().map(|a| a.name()).collect::<Vec<_>>(),
                    "outputs": outputs.iter().map(|&o| QUANTITIES[o].name).collect::<Vec<_>>(),
                    "n": n,
                    "second_order": r.second_order,
                    "rows": rows,
                });
                Some((p.clone(), sidecar))
            }
            None => None,
        };
        if d == 0 || d > MAX_PARAMETERS {
            return Err(Error::Invalid(format!(
                "{}: sensitivity needs 1 to {MAX_PARAMETERS} swept parameters (2D Sobol' dimensions), and the spec sweeps {d}",
                r.spec.source
            )));
        }
        Ok(Plan {
            range: 0..rows,
            shard: None,
            output: Output::Sobol(SobolRun {
                design,
                n,
                batches: r.batches,
                outputs,
                evaluations,
            }),
            backend: r.backend,
            force: r.force,
            resume: false,
            chunk_rows: None,
            on_device_error: OnDeviceError::Fail,
            faults: FaultPlan::default(),
            tolerance: None,
            spec: r.spec,
        })
    }
}
