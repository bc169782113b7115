//! The papers reproduced: `flapsweep reproduce NAME` regenerates `results/NAME/` — its spec(s),
//! the sweep output, the CSV tables, the figures and a README that sets the paper's numbers
//! beside ours. [`PAPERS`] lists them, one module each.
//!
//! Every sweep runs through the library's sweep engine on the f64 reference backend, so a
//! result regenerates bit for bit on any machine, with or without a GPU; `tests/reproduce.rs`
//! regenerates each into a temporary folder and compares it with what is committed.

mod cheng2010_damping;
mod common;
mod design_space;
mod mfi_force_map;
mod sd2002_revised;
mod sd2002_rotational;
mod trim_hover;

use crate::backend::choice::Choice;
use crate::backend::Kind;
use crate::io::{self, Dtype, TableWriter};
use crate::plan::{Plan, SweepRequest};
use crate::spec::Spec;
use crate::table::ForceMap;
use std::path::{Path, PathBuf};

/// A reproduced result: its folder under `results/`, what it reproduces, and what writes it.
pub struct Paper {
    pub name: &'static str,
    /// The paper's figures, tables and equations, and what is computed.
    pub what: &'static str,
    write: fn(&mut Out) -> Result<(), String>,
}

/// The reproduced results, in the order `reproduce all` writes them.
pub const PAPERS: &[Paper] = &[
    Paper {
        name: "sd2002-rotational-coefficient",
        what: "SD02 Fig. 2B–C, Table 1, eq. 7, 9, 12: C_rot,exp from 171 constant-rotation trials",
        write: sd2002_rotational::run,
    },
    Paper {
        name: "sd2002-revised-model",
        what: "SD02 Fig. 3: force traces by component, advanced / symmetrical / delayed rotation",
        write: sd2002_revised::run,
    },
    Paper {
        name: "mfi-force-map",
        what: "MFI Figs. 3–5, 11: two-actuator lift and thrust maps over phase × voltage",
        write: mfi_force_map::run,
    },
    Paper {
        name: "cheng2010-damping",
        what: "CH10 Table 2, Fig. 7: damping coefficients for kinematics A–G, linearity",
        write: cheng2010_damping::run,
    },
    Paper {
        name: "design-space",
        what: "the worked design-space example: a Drosophila-sized wing in hover reduced in-stream to its lift–power Pareto front, top 20 by lift per power, summary, Sobol' indices",
        write: design_space::run,
    },
    Paper {
        name: "trim-hover",
        what: "the worked trim: the minimum-power hover of a Drosophila-sized wing at 1 mg, its trace, and the power curve over body mass 0.5–2 mg",
        write: trim_hover::run,
    },
];

/// The names of [`PAPERS`], in order.
pub fn names() -> impl Iterator<Item = &'static str> {
    PAPERS.iter().map(|p| p.name)
}

fn paper(name: &str) -> Option<&'static Paper> {
    PAPERS.iter().find(|p| p.name == name)
}

/// Regenerates result `name` into `dir` (created if missing). Returns the files written.
pub fn run(name: &str, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let Some(paper) = paper(name) else {
        return Err(format!(
            "reproduce: no result `{name}`; the results are: {}",
            names().collect::<Vec<_>>().join(", ")
        ));
    };
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut out = Out {
        dir: dir.to_path_buf(),
        files: vec![],
    };
    (paper.write)(&mut out)?;
    Ok(out.files)
}

/// The output folder and what has been written to it.
struct Out {
    dir: PathBuf,
    files: Vec<PathBuf>,
}

impl Out {
    fn path(&mut self, name: &str) -> PathBuf {
        let p = self.dir.join(name);
        self.files.push(p.clone());
        p
    }

    fn text(&mut self, name: &str, text: &str) -> Result<(), String> {
        let p = self.path(name);
        io::write_atomic(&p, text.as_bytes()).map_err(|e| format!("{}: {e}", p.display()))
    }

    /// Writes a spec, sweeps it on the f64 reference and loads the map.
    fn sweep(&mut self, stem: &str, spec_text: &str) -> Result<ForceMap, String> {
        self.text(&format!("{stem}.toml"), spec_text)?;
        let spec = Spec::parse(spec_text, &format!("{stem}.toml"), &self.dir)?;
        let npy = self.path(&format!("{stem}.npy"));
        self.files.push(io::sidecar_path(&npy));
        let reference = Choice::new(Kind::Reference, None);
        Plan::sweep(SweepRequest::new(spec, npy.clone(), reference))
            .map_err(crate::Error::from)
            .and_then(|p| p.open_and_run())?;
        Ok(ForceMap::load(&npy)?)
    }

    /// A CSV table: a header and rows of fields.
    fn csv(&mut self, name: &str, header: &[&str], rows: &[Vec<String>]) -> Result<(), String> {
        let mut w = csv::Writer::from_writer(vec![]);
        w.write_record(header).map_err(|e| e.to_string())?;
        for r in rows {
            w.write_record(r).map_err(|e| e.to_string())?;
        }
        let bytes = w.into_inner().map_err(|e| e.to_string())?;
        let p = self.path(name);
        io::write_atomic(&p, &bytes).map_err(|e| format!("{}: {e}", p.display()))
    }

    /// A trace CSV (`flapsweep trace`'s columns) of a single-combination spec.
    fn trace(&mut self, stem: &str, spec_text: &str) -> Result<PathBuf, String> {
        self.text(&format!("{stem}.toml"), spec_text)?;
        let spec = Spec::parse(spec_text, &format!("{stem}.toml"), &self.dir)?;
        let rows = crate::backend::reference::trace(&spec, 0);
        let names: Vec<String> = crate::core::trace::TRACE_COLUMNS
            .iter()
            .map(|c| c.0.to_string())
            .collect();
        let units: Vec<String> = crate::core::trace::TRACE_COLUMNS
            .iter()
            .map(|c| c.1.to_string())
            .collect();
        let p = self.path(&format!("{stem}.csv"));
        self.files.push(io::sidecar_path(&p));
        let mut w = TableWriter::create(&p, &names, &units, rows.len() as u64, Dtype::F64)?;
        let flat: Vec<f64> = rows.iter().flatten().copied().collect();
        w.write_f64(&flat).map_err(|e| e.to_string())?;
        w.finish(&serde_json::json!({"format": "flapsweep trace", "spec": spec_text}))
            .map_err(|e| e.to_string())?;
        Ok(p)
    }
}

// ---------------------------------------------------------------------------------------------
// The `flapsweep reproduce` command.

/// `reproduce NAME --help`: each result with what it reproduces.
fn name_help() -> String {
    let width = names().map(str::len).max().unwrap_or(0);
    let mut s = "The result to regenerate, or `all` for every one:".to_string();
    for p in PAPERS {
        s += &format!("\n  {:<width$}  {}", p.name, p.what);
    }
    s
}

#[derive(clap::Args)]
#[command(after_help = "Examples:\n  flapsweep reproduce mfi-force-map\n  \
flapsweep reproduce all --out-dir /tmp/results   # then compare with results/")]
pub struct ReproduceArgs {
    /// The result: one of the names below, or `all`.
    #[arg(long_help = name_help())]
    pub name: String,
    /// Write here instead of results/NAME (for `all`: results/ is replaced by this folder).
    #[arg(long)]
    pub out_dir: Option<PathBuf>,
}

pub fn cmd(a: ReproduceArgs) -> Result<(), String> {
    let names: Vec<&str> = if a.name == "all" {
        names().collect()
    } else if paper(&a.name).is_some() {
        vec![a.name.as_str()]
    } else {
        return Err(format!(
            "reproduce: no result `{}`; the results are: {}, or all",
            a.name,
            names().collect::<Vec<_>>().join(", ")
        ));
    };
    for n in names {
        let dir = match (&a.out_dir, a.name == "all") {
            (Some(d), true) => d.join(n),
            (Some(d), false) => d.clone(),
            (None, _) => Path::new("results").join(n),
        };
        let t = std::time::Instant::now();
        let files = run(n, &dir)?;
        println!(
            "{n}: wrote {} files to {} in {:.1} s",
            files.len(),
            dir.display(),
            t.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
