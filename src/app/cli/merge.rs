//! `flapsweep merge`: a sharded sweep's shards → the file one unsharded run writes.

use crate::app::progress::{Bar, BYTES};
use crate::run::merge;
use crate::run::sinks::reduce::merge_shards;
use clap::Args;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
#[command(after_help = "Example:\n  \
flapsweep sweep big.toml --shard 0/4 … --shard 3/4   # four processes, or a SLURM array\n  \
flapsweep merge --out big.npy big.shard-*-of-4.npy\n\n\
The result is byte for byte the NPY file and sidecar that `flapsweep sweep big.toml --out big.npy` \
writes on the same backend. Every shard must be there exactly once, complete, and of the same \
spec, backend and flapsweep version; anything else is refused, naming the shard and its \
combinations, and nothing is written. The rows are streamed: memory stays small for any size.\n\n\
Shards of a Zarr store (`sweep --out big.zarr --shard I/N`) write into the one store, so there is \
nothing to join: `flapsweep merge --out big.zarr` (no shard files) checks that every shard left \
its completion record, of one spec and backend, and its chunk files, names the missing ones, and \
removes the store's `incomplete` attribute once it is complete.\n\n\
Shards of a reduced sweep (`sweep big.toml --top 20 --by … --shard I/N --out big.reduced`) each \
write a folder big.shard-I-of-N.reduced with their kept rows and the reductions' saved state: \
`flapsweep merge --out big.reduced big.shard-*.reduced` writes exactly the folder that the \
unsharded reduced sweep writes (the top K and the Pareto front ties to the lower index, the \
summary from exact sums).")]
pub struct MergeArgs {
    /// The shards' NPY files (their .json sidecars beside them), or a reduced sweep's shard
    /// folders, in any order (none for a .zarr --out).
    pub shards: Vec<PathBuf>,
    /// The merged output (.npy, its sidecar beside it; or a reduced sweep's folder).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing output.
    #[arg(long)]
    pub force: bool,
    /// No progress line.
    #[arg(long, short)]
    pub quiet: bool,
}

pub fn run(a: MergeArgs) -> Result<(), String> {
    let t0 = Instant::now();
    if crate::io::zarr::is_store(&a.out) {
        if !a.shards.is_empty() {
            return Err(format!(
                "merge --out {}: the shards of a Zarr store write into it; give no shard files (merge only checks the store)",
                a.out.display()
            ));
        }
        // The store's lock: no unsharded run replaces it while it is checked and marked.
        let _lock = crate::io::OutputLock::acquire(&a.out)?;
        let v = crate::io::zarr::verify(&a.out)?;
        if crate::io::zarr::mark_complete(&a.out)? && !a.quiet {
            eprintln!(
                "removed the `{}` attribute of {}: every shard has finished",
                crate::io::zarr::INCOMPLETE,
                a.out.display()
            );
        }
        let how = match v.shards {
            0 => "written in one run".to_string(),
            n => format!("all {n} shards finished"),
        };
        println!(
            "{} is complete: {} combinations, {how}, spec hash {}",
            a.out.display(),
            v.rows,
            crate::sampling::shard::spec_hash(&v.side.spec)
        );
        return Ok(());
    }
    if a.shards.first().is_some_and(|p| p.is_dir()) {
        let m = merge_shards(&a.out, &a.shards, a.force)?;
        if !a.quiet {
            eprintln!(
                "merged {} shards of a reduced sweep of {} combinations into {} in {:.2} s",
                m.shards,
                m.rows,
                a.out.display(),
                t0.elapsed().as_secs_f64()
            );
            for f in &m.files {
                eprintln!("  wrote {}", f.display());
            }
        }
        return Ok(());
    }
    let r = merge::merge(&a.out, &a.shards, a.force, &mut Bar::new(BYTES, a.quiet))?;
    if !a.quiet {
        let secs = t0.elapsed().as_secs_f64();
        eprintln!(
            "merged {} shards into {}: {} rows, {:.1} MB in {secs:.2} s ({:.0} MB/s)",
            r.shards,
            a.out.display(),
            r.rows,
            r.bytes as f64 / 1e6,
            r.bytes as f64 / 1e6 / secs.max(1e-9)
        );
    }
    Ok(())
}
