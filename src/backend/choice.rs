//! Which backend runs: the `--backend` choices ([`Kind`]), opened into a [`Backend`] with a
//! line that says what was chosen and why ([`Choice::open`]).
//!
//! `auto` takes a hardware GPU if there is one, else the CPU fast path: a software GPU
//! (lavapipe, llvmpipe) runs on the same cores as the fast path, more slowly, so it is taken
//! only when asked for. Deciding needs the adapters, and listing them costs about 0.1 s (the
//! drivers load); the caller may hand in the list it already knows ([`Choice::adapters`], e.g.
//! cached from an earlier run) so that `auto` costs nothing.

use super::fastpath::FastPath;
use super::gpu::{self, Api, Gpu};
use super::reference::Reference;
use super::{AdapterSummary, Backend, Error};
use crate::io::Dtype;
use std::time::Duration;

/// Declares [`Kind`] from one table: each choice's variant, its name on the command line and
/// its help (empty: the name says it), in the order `--help` lists them.
macro_rules! kinds {
    ($($variant:ident = $name:literal, $help:literal;)*) => {
        /// A `--backend` choice.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Kind {
            $($variant,)*
        }

        impl Kind {
            /// Every choice, in the order `--help` lists them.
            pub const ALL: &'static [Kind] = &[$(Kind::$variant,)*];

            /// The name on the command line.
            pub fn name(self) -> &'static str {
                match self {
                    $(Kind::$variant => $name,)*
                }
            }

            /// What it means, for `--help` (empty: the name says it).
            pub fn help(self) -> &'static str {
                match self {
                    $(Kind::$variant => $help,)*
                }
            }
        }
    };
}

kinds! {
    Auto = "auto", "A hardware GPU if there is one, else the CPU fast path. A software GPU \
        (lavapipe, llvmpipe) runs on the same cores as the fast path, so it is taken only when \
        asked for (`--backend vulkan`, `gl`, or `--adapter NAME`)";
    Vulkan = "vulkan", "";
    Metal = "metal", "";
    Dx12 = "dx12", "";
    Gl = "gl", "";
    Cpu = "cpu", "The model in f32 on all CPU cores (the kernel's mirror)";
    Reference = "reference", "The f64 reference on all CPU cores";
}

impl Kind {
    /// What the choice runs on.
    fn target(self) -> Target {
        match self {
            Kind::Auto => Target::Gpu(Api::Any),
            Kind::Vulkan => Target::Gpu(Api::Vulkan),
            Kind::Metal => Target::Gpu(Api::Metal),
            Kind::Dx12 => Target::Gpu(Api::Dx12),
            Kind::Gl => Target::Gpu(Api::Gl),
            Kind::Cpu => Target::FastPath,
            Kind::Reference => Target::Reference,
        }
    }
}

/// What a [`Kind`] runs on: a CPU path, or a GPU through a wgpu API (`auto`: any, falling back
/// to the fast path).
enum Target {
    Reference,
    FastPath,
    Gpu(Api),
}

impl std::str::FromStr for Kind {
    type Err = String;
    fn from_str(s: &str) -> Result<Kind, String> {
        Kind::ALL
            .iter()
            .copied()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Kind::ALL.iter().map(|k| k.name()).collect();
                format!("unknown backend {s:?}; allowed are {}", names.join(", "))
            })
    }
}

/// A GPU's settings that a caller may change from the adapter's defaults.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GpuSettings {
    /// The pose pre-pass (`Gpu::share_poses`); `None`: the adapter's default.
    pub share_poses: Option<bool>,
    /// How long one chunk may take before it is declared hung; `None`: `Gpu`'s default.
    pub timeout: Option<Duration>,
}

/// A backend to open: the kind, an adapter's name (GPU kinds), the GPU's settings, and the
/// adapters already known (for `auto`).
#[derive(Clone, Debug, Default)]
pub struct Choice {
    pub kind: Option<Kind>,
    pub adapter: Option<String>,
    pub gpu: GpuSettings,
    /// The adapters of every API, hardware first, if the caller knows them (`auto` then does
    /// not list them itself).
    pub adapters: Option<Vec<AdapterSummary>>,
}

/// An opened backend, and the line that says which (and, for `auto`, why).
pub struct Opened {
    pub backend: Box<dyn Backend>,
    pub line: String,
    /// On a GPU: whether its pose pre-pass runs (where a grid's runs share kinematics).
    pub pose_pre_pass: Option<bool>,
    /// The adapters `auto` listed itself (to be kept for the next run); `None` when it needed
    /// no list or was handed one.
    pub listed: Option<Vec<AdapterSummary>>,
}

impl Choice {
    /// `kind` (with `adapter`), the adapter's defaults otherwise.
    pub fn new(kind: Kind, adapter: Option<&str>) -> Choice {
        Choice {
            kind: Some(kind),
            adapter: adapter.map(str::to_string),
            ..Choice::default()
        }
    }

    /// The kind (`auto` when none is set).
    pub fn kind(&self) -> Kind {
        self.kind.unwrap_or(Kind::Auto)
    }

    /// The precision its rows will have: f64 for the reference, f32 on every other path.
    pub fn dtype(&self) -> Dtype {
        match self.kind().target() {
            Target::Reference => Dtype::F64,
            Target::FastPath | Target::Gpu(_) => Dtype::F32,
        }
    }

    /// Opens the backend.
    pub fn open(&self) -> Result<Opened, Error> {
        let kind = self.kind();
        let mut listed = None;
        let cpu = |line: String, listed: Option<Vec<AdapterSummary>>| Opened {
            backend: Box::new(FastPath),
            line,
            pose_pre_pass: None,
            listed,
        };
        let api = match kind.target() {
            Target::Reference => {
                return Ok(Opened {
                    backend: Box::new(Reference),
                    line: "backend: reference (f64, all cores)".into(),
                    pose_pre_pass: None,
                    listed: None,
                })
            }
            Target::FastPath => return Ok(cpu("backend: cpu (f32, all cores)".into(), None)),
            Target::Gpu(api) => api,
        };
        let auto = kind == Kind::Auto && self.adapter.is_none();
        if auto {
            // Hardware adapters sort first: a software one first means there is no hardware one.
            let adapters = match &self.adapters {
                Some(a) => a.clone(),
                None => listed.insert(gpu::adapters(api)).clone(),
            };
            match adapters.first() {
                None => return Ok(cpu(no_adapter_line(), listed)),
                Some(soft) if soft.is_software() => return Ok(cpu(software_line(soft), listed)),
                Some(_) => {}
            }
        }
        match Gpu::open(api, self.adapter.as_deref()) {
            // A kept list that named a hardware adapter no longer there: the rule holds on
            // what was opened.
            Ok(g) if auto && g.adapter.is_software() => Ok(cpu(software_line(&g.adapter), listed)),
            Ok(mut g) => {
                if let Some(on) = self.gpu.share_poses {
                    g.share_poses = on;
                }
                if let Some(t) = self.gpu.timeout {
                    g.timeout = t;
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
                Ok(Opened {
                    pose_pre_pass: Some(g.share_poses),
                    backend: Box::new(g),
                    line,
                    listed,
                })
            }
            Err(Error::NoAdapter(_)) if auto => Ok(cpu(no_adapter_line(), listed)),
            Err(e) => Err(e),
        }
    }
}

/// What `auto` says when the only GPU adapter is `soft`, a software rasteriser.
fn software_line(soft: &AdapterSummary) -> String {
    format!(
        "backend: cpu (f32, all cores) — auto: the only GPU adapter is the software rasteriser \
         {} ({}), which runs on these same cores; auto never takes a software GPU, `--backend \
         {}` does",
        soft.name, soft.backend, soft.backend
    )
}

/// What `auto` says when there is no GPU adapter at all.
fn no_adapter_line() -> String {
    format!(
        "backend: cpu (f32, all cores) — notice: no GPU adapter found, running on the CPU \
         instead; for a GPU, {}",
        gpu::install_hint(Api::Any)
    )
}
