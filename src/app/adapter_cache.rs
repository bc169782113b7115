//! `--backend auto`'s list of GPU adapters, kept between runs. Listing the adapters loads every
//! driver (about 0.1 s of a 1–2 s sweep, most of it waiting), and the answer changes only when
//! the drivers or the devices do. So the list is kept in `$XDG_CACHE_HOME/flapsweep/adapters.json`
//! (or `~/.cache/…`) under a key made of what decides it: the Vulkan and EGL driver manifests
//! (names, sizes, times), the GPU device nodes, the environment variables the loaders and wgpu
//! read, and this flapsweep's version. Any change to those lists the adapters afresh;
//! `flapsweep adapters` always lists them. A cache that cannot be read or written is ignored.

use crate::backend::choice::{Choice, Kind, Opened};
use crate::backend::AdapterSummary;
use std::path::{Path, PathBuf};

/// Where driver manifests and GPU device nodes live.
const PLACES: [&str; 8] = [
    "/etc/vulkan/icd.d",
    "/usr/share/vulkan/icd.d",
    "/usr/local/share/vulkan/icd.d",
    "/etc/glvnd/egl_vendor.d",
    "/usr/share/glvnd/egl_vendor.d",
    "/usr/share/egl/egl_external_platform.d",
    "/dev/dri",
    "/dev",
];

/// Environment variables that change which adapters the loaders and wgpu find, by prefix.
const VARIABLES: [&str; 8] = [
    "VK_",
    "WGPU_",
    "MESA_",
    "LIBGL_",
    "GALLIUM_",
    "__EGL_",
    "DRI_PRIME",
    "XDG_DATA_DIRS",
];

/// The file of the cache (`None`: no home to keep it in).
fn file() -> Option<PathBuf> {
    let base = match std::env::var_os("XDG_CACHE_HOME").filter(|v| !v.is_empty()) {
        Some(dir) => PathBuf::from(dir),
        None => PathBuf::from(std::env::var_os("HOME")?).join(".cache"),
    };
    Some(base.join("flapsweep").join("adapters.json"))
}

/// The entries of `dir` that decide the adapters: driver manifests with their sizes and
/// modification times; in `/dev`, the GPU nodes by name only.
fn entries(dir: &Path) -> Vec<String> {
    let Ok(read) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let devices = dir.starts_with("/dev");
    let mut out: Vec<String> = read
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            if devices {
                let gpu = ["nvidia", "dxg", "kfd", "dri", "card", "render"];
                return gpu
                    .iter()
                    .any(|p| name.starts_with(p))
                    .then(|| format!("{}/{name}", dir.display()));
            }
            let m = e.metadata().ok()?;
            let modified = m
                .modified()
                .ok()
                .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
                .map_or(0, |d| d.as_nanos());
            Some(format!("{}/{name}:{}:{modified}", dir.display(), m.len()))
        })
        .collect();
    out.sort();
    out
}

/// What decides the adapter list, as one text.
fn key() -> String {
    let mut parts = vec![format!("flapsweep {}", env!("CARGO_PKG_VERSION"))];
    let mut vars: Vec<String> = std::env::vars()
        .filter(|(k, _)| VARIABLES.iter().any(|p| k.starts_with(p)))
        .map(|(k, v)| format!("{k}={v}"))
        .collect();
    vars.sort();
    parts.extend(vars);
    for place in PLACES {
        parts.extend(entries(Path::new(place)));
    }
    parts.join("\n")
}

#[derive(serde::Serialize, serde::Deserialize)]
struct Cached {
    key: String,
    adapters: Vec<AdapterSummary>,
}

/// The choice of `kind` (and `adapter`), with the adapters of an earlier run where they hold.
pub fn backend_choice(kind: Kind, adapter: Option<&str>) -> Choice {
    let mut c = Choice::new(kind, adapter);
    recall(&mut c);
    c
}

/// Hands `auto` the adapters of an earlier run, where they still hold.
pub fn recall(choice: &mut Choice) {
    if choice.kind() != Kind::Auto || choice.adapter.is_some() {
        return;
    }
    let Some(text) = file().and_then(|f| std::fs::read_to_string(f).ok()) else {
        return;
    };
    if let Ok(c) = serde_json::from_str::<Cached>(&text) {
        if c.key == key() {
            choice.adapters = Some(c.adapters);
        }
    }
}

/// Keeps the adapters `auto` listed for the next run.
pub fn keep(opened: &Opened) {
    let (Some(adapters), Some(f)) = (&opened.listed, file()) else {
        return;
    };
    let c = Cached {
        key: key(),
        adapters: adapters.clone(),
    };
    let json = serde_json::to_string_pretty(&c).expect("plain data");
    if f.parent()
        .is_some_and(|d| std::fs::create_dir_all(d).is_ok())
    {
        let _ = crate::io::write_atomic(&f, json.as_bytes());
    }
}
