//! `flapsweep verify`: a sweep's output checked against its own records ([`crate::io::verify`]),
//! and the output check of `plot`.

use crate::io::checksum::Verified;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
#[command(
    after_help = "Examples:\n  flapsweep verify map.npy\n  flapsweep verify map.csv map.shard-*-of-4.npy big.zarr\n\n\
An NPY or CSV table is checked against its JSON sidecar: the header its element type, rows and \
columns make, its size, and the checksum of its rows (xxh3-128, recorded by the sweep). A Zarr \
store is checked for completeness (every shard finished) and every chunk is read back, which \
checks each chunk's zstd checksum. Exit 0 when every output given is intact, 1 otherwise; each \
damaged output is named."
)]
pub struct VerifyArgs {
    /// The outputs: .npy or .csv tables (each with its .json sidecar beside it), .zarr stores.
    #[arg(required = true)]
    pub outputs: Vec<PathBuf>,
}

pub fn run(a: VerifyArgs) -> Result<(), String> {
    let mut bad = 0;
    for p in &a.outputs {
        match crate::io::checksum::verify(p) {
            Ok(Verified::Table(c)) if c.checked => println!(
                "{}: intact, {} rows, {} bytes, checksum {} as its sidecar records",
                p.display(),
                c.rows,
                c.bytes,
                c.checksum
            ),
            Ok(Verified::Table(c)) => println!(
                "{}: {} rows as its sidecar describes ({} bytes); its sidecar records no checksum (written before there were), so the values are not checked",
                p.display(),
                c.rows,
                c.bytes
            ),
            Ok(Verified::Zarr { rows, shards }) => println!(
                "{}: intact, {rows} combinations, {}, every chunk read back",
                p.display(),
                match shards {
                    0 => "written in one run".to_string(),
                    n => format!("all {n} shards finished"),
                }
            ),
            Err(e) => {
                eprintln!("{}: DAMAGED: {e}", p.display());
                bad += 1;
            }
        }
    }
    match bad {
        0 => Ok(()),
        n => Err(format!(
            "{n} of {} outputs failed verification",
            a.outputs.len()
        )),
    }
}

/// `plot`'s arguments and `--force`: a figure never replaces an existing file unless asked, nor
/// any of the plot's inputs.
#[derive(clap::Args)]
pub struct PlotTarget {
    #[command(flatten)]
    pub args: crate::app::plot::PlotArgs,
    /// Replace an existing figure.
    #[arg(long)]
    pub force: bool,
}

impl PlotTarget {
    pub fn run(self) -> Result<(), String> {
        let inputs: Vec<&std::path::Path> = self.args.input.iter().map(|p| p.as_path()).collect();
        crate::io::check_output(&self.args.out, self.force, &inputs, false)?;
        crate::app::plot::run(self.args)
    }
}
