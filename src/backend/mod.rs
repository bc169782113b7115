//! The backends: the f64 reference ([`reference`]), the CPU fast path in f32 ([`fastpath`]) and
//! the WGSL kernel through wgpu ([`gpu`]), behind one [`Engine`]; [`validate`] holds the f32
//! paths against the reference. Every backend produces rows of the same layout ([`row_width`]).

pub mod fastpath;
pub mod gpu;
pub mod reference;
pub mod validate;

use crate::core::model::QUANTITIES;
use crate::io::{Dtype, TableWriter};
use gpu::{Api, Gpu};
use std::time::Duration;

pub use reference::{cpu_rows, row};

/// The `--backend` choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendKind {
    /// A hardware GPU if there is one, else a software GPU (lavapipe, llvmpipe), else the CPU path.
    Auto,
    Vulkan,
    Metal,
    Dx12,
    Gl,
    /// The model in f32 on all CPU cores (the kernel's mirror).
    Cpu,
    /// The f64 reference on all CPU cores.
    Reference,
}

/// An open backend.
pub enum Engine {
    Gpu(Box<Gpu>),
    Cpu,
    Reference,
}

impl Engine {
    /// Opens a backend. Returns it and a line saying what was chosen (and why, for `auto`).
    pub fn open(kind: BackendKind, adapter: Option<&str>) -> Result<(Engine, String), String> {
        let api = match kind {
            BackendKind::Cpu => return Ok((Engine::Cpu, "backend: cpu (f32, all cores)".into())),
            BackendKind::Reference => {
                return Ok((
                    Engine::Reference,
                    "backend: reference (f64, all cores)".into(),
                ))
            }
            BackendKind::Auto => Api::Any,
            BackendKind::Vulkan => Api::Vulkan,
            BackendKind::Metal => Api::Metal,
            BackendKind::Dx12 => Api::Dx12,
            BackendKind::Gl => Api::Gl,
        };
        match Gpu::open(api, adapter) {
            Ok(mut g) => {
                if let Some(n) = fail_chunk_from_env() {
                    g.fail_chunk = Some(n);
                }
                if let Some(ms) = poll_timeout_from_env() {
                    g.timeout = Duration::from_millis(ms);
                }
                let kind_word = if g.adapter.is_software() {
                    "software GPU"
                } else {
                    "GPU"
                };
                let line = format!(
                    "backend: {kind_word} {} ({})",
                    g.adapter.name, g.adapter.backend
                );
                Ok((Engine::Gpu(Box::new(g)), line))
            }
            Err(gpu::OpenError::NoAdapter(_)) if kind == BackendKind::Auto && adapter.is_none() => {
                Ok((
                    Engine::Cpu,
                    format!(
                        "backend: cpu (f32, all cores) — notice: no GPU adapter found, running on \
                         the CPU instead; for a GPU, {}",
                        gpu::install_hint(Api::Any)
                    ),
                ))
            }
            Err(e) => Err(e.to_string()),
        }
    }

    pub fn dtype(&self) -> Dtype {
        match self {
            Engine::Reference => Dtype::F64,
            _ => Dtype::F32,
        }
    }

    /// The backend as stored in the sidecar.
    pub fn describe(&self) -> serde_json::Value {
        match self {
            Engine::Gpu(g) => serde_json::json!({ "kind": "gpu", "adapter": g.adapter }),
            Engine::Cpu => serde_json::json!({ "kind": "cpu", "precision": "f32" }),
            Engine::Reference => serde_json::json!({ "kind": "reference", "precision": "f64" }),
        }
    }

    pub fn short_name(&self) -> String {
        match self {
            Engine::Gpu(g) => format!("gpu:{}", g.adapter.name),
            Engine::Cpu => "cpu".into(),
            Engine::Reference => "reference".into(),
        }
    }
}

/// `FLAPSWEEP_FAIL_CHUNK=N`: the test hook that makes the GPU fail its N-th chunk (0-based).
pub fn fail_chunk_from_env() -> Option<u64> {
    std::env::var("FLAPSWEEP_FAIL_CHUNK").ok()?.parse().ok()
}

/// `FLAPSWEEP_POLL_TIMEOUT_MS=T`: the test hook that sets the GPU's poll timeout (normally 600 s),
/// so that the timeout path can be exercised.
pub fn poll_timeout_from_env() -> Option<u64> {
    std::env::var("FLAPSWEEP_POLL_TIMEOUT_MS")
        .ok()?
        .parse()
        .ok()
}

/// A chunk of output rows.
pub enum Rows {
    F32(Vec<f32>),
    F64(Vec<f64>),
}

impl Rows {
    pub fn len(&self) -> usize {
        match self {
            Rows::F32(v) => v.len(),
            Rows::F64(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    pub fn get(&self, i: usize) -> f64 {
        match self {
            Rows::F32(v) => v[i] as f64,
            Rows::F64(v) => v[i],
        }
    }
    pub fn write(&self, w: &mut TableWriter) -> std::io::Result<()> {
        match self {
            Rows::F32(v) => w.write_f32(v),
            Rows::F64(v) => w.write_f64(v),
        }
    }
}

/// Columns of a sweep row: the axes, then [`QUANTITIES`], then `valid`.
pub fn row_width(n_axes: usize) -> usize {
    n_axes + QUANTITIES.len() + 1
}
