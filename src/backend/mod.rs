//! The backends: the f64 reference ([`reference`]), the CPU fast path in f32 ([`fastpath`]) and
//! the WGSL kernel through wgpu ([`gpu`]), behind one [`Engine`]; [`validate`] holds the f32
//! paths against the reference. Every backend produces rows of the same layout ([`row_width`]).

pub mod error;
pub mod fastpath;
pub mod gpu;
pub mod reference;
pub mod validate;

use crate::core::row::RowLayout;
pub use crate::io::sidecar::{AdapterSummary, BackendInfo};
use crate::io::{Dtype, TableWriter};
use gpu::{Api, Gpu};
use std::path::PathBuf;

pub use error::{DeviceError, Error, Fault};
pub use reference::{cpu_rows, row};

/// The `--backend` choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendKind {
    /// A hardware GPU if there is one, else the CPU fast path. A software GPU (lavapipe,
    /// llvmpipe) runs on the same cores as the fast path, so it is taken only when asked for
    /// (`--backend vulkan`, `gl`, or `--adapter NAME`).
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
        if kind == BackendKind::Auto && adapter.is_none() {
            // Hardware adapters sort first: a software one first means there is no hardware one.
            if let Some(soft) = gpu::adapters(api).first().filter(|a| a.is_software()) {
                return Ok((
                    Engine::Cpu,
                    format!(
                        "backend: cpu (f32, all cores) — auto: the only GPU adapter is the software \
                         rasteriser {} ({}), which runs on these same cores; auto never takes a \
                         software GPU, `--backend {}` does",
                        soft.name, soft.backend, soft.backend
                    ),
                ));
            }
        }
        match Gpu::open(api, adapter) {
            Ok(g) => {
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
            Err(Error::NoAdapter(_)) if kind == BackendKind::Auto && adapter.is_none() => Ok((
                Engine::Cpu,
                format!(
                    "backend: cpu (f32, all cores) — notice: no GPU adapter found, running on \
                         the CPU instead; for a GPU, {}",
                    gpu::install_hint(Api::Any)
                ),
            )),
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
    pub fn describe(&self) -> BackendInfo {
        match self {
            Engine::Gpu(g) => BackendInfo::Gpu {
                adapter: g.adapter.clone(),
            },
            Engine::Cpu => BackendInfo::Cpu {
                precision: "f32".into(),
            },
            Engine::Reference => BackendInfo::Reference {
                precision: "f64".into(),
            },
        }
    }

    pub fn short_name(&self) -> String {
        self.describe().short_name()
    }
}

/// Explicit points evaluated on any engine: the values of a spec's axes, `spec.axes.len()` a
/// row (`Spec::params_of_point`), e.g. a Saltelli design. The GPU takes them in its points
/// mode ([`gpu::Gpu::run_points`]: rounded once to f32 on upload), the CPU fast path and the
/// reference as parameter vectors.
pub struct Points<'a> {
    engine: &'a Engine,
    spec: &'a crate::spec::Spec,
    elements: Vec<crate::core::wing::Element>,
    prep: Option<gpu::Prepared>,
}

impl<'a> Points<'a> {
    /// Prepares `engine` for points of `spec` (uploads the GPU's buffers once).
    pub fn new(engine: &'a Engine, spec: &'a crate::spec::Spec) -> Result<Points<'a>, String> {
        let prep = match engine {
            Engine::Gpu(g) => Some(g.prepare(spec).map_err(|e| e.to_string())?),
            _ => None,
        };
        Ok(Points {
            engine,
            spec,
            elements: spec.elements(),
            prep,
        })
    }

    /// The rows ([`row_width`] each, as f64) of `points` (f64, `spec.axes.len()` a row).
    pub fn rows(&self, points: &[f64]) -> Result<Vec<f64>, String> {
        let widen = |v: Vec<f32>| v.into_iter().map(f64::from).collect();
        match (self.engine, &self.prep) {
            (Engine::Gpu(g), Some(prep)) => {
                let v: Vec<f32> = points.iter().map(|x| *x as f32).collect();
                g.run_points(self.spec, prep, &v)
                    .map(widen)
                    .map_err(|e| e.to_string())
            }
            (Engine::Gpu(_), None) => unreachable!("Points::new prepares the GPU"),
            (Engine::Cpu, _) => Ok(widen(fastpath::point_rows(
                self.spec,
                &self.elements,
                points,
            ))),
            (Engine::Reference, _) => Ok(reference::point_rows::<f64>(
                self.spec,
                &self.elements,
                points,
            )),
        }
    }
}

/// Gives wgpu's drivers a private runtime folder when `XDG_RUNTIME_DIR` is not set (Mesa's
/// Vulkan drivers complain about a missing one on every instance): `$TMPDIR/flapsweep-xdg-<uid>`,
/// mode 0700. Runs once, before the first wgpu instance; an existing setting is left alone.
pub fn ensure_runtime_dir() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|v| !v.is_empty()) {
            return;
        }
        if let Some(dir) = private_runtime_dir() {
            // Before any wgpu or driver thread exists: nothing else reads the environment yet.
            std::env::set_var("XDG_RUNTIME_DIR", dir);
        }
    });
}

/// `$TMPDIR/flapsweep-xdg-<uid>`, created with mode 0700 if missing; `None` when it cannot be
/// made or is not a folder of this user's with that mode (then the variable stays unset).
#[cfg(unix)]
fn private_runtime_dir() -> Option<PathBuf> {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
    let uid = std::fs::metadata("/proc/self").map(|m| m.uid()).ok()?;
    let dir = std::env::temp_dir().join(format!("flapsweep-xdg-{uid}"));
    let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
    let m = std::fs::symlink_metadata(&dir).ok()?;
    (m.is_dir() && m.uid() == uid && m.permissions().mode() & 0o777 == 0o700).then_some(dir)
}

#[cfg(not(unix))]
fn private_runtime_dir() -> Option<PathBuf> {
    None
}

/// A chunk of output rows.
pub enum Rows {
    F32(Vec<f32>),
    F64(Vec<f64>),
}

impl Rows {
    pub fn write(&self, w: &mut TableWriter) -> std::io::Result<()> {
        match self {
            Rows::F32(v) => w.write_f32(v),
            Rows::F64(v) => w.write_f64(v),
        }
    }
}

/// Columns of a sweep row: the axes, then `QUANTITIES`, then `valid` ([`RowLayout`]).
pub fn row_width(n_axes: usize) -> usize {
    RowLayout::new(n_axes).width()
}
