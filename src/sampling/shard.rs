//! Shards: a sweep split into `N` contiguous slices of its combination index space, run as `N`
//! independent processes (a SLURM job array, say) and put back together by [`super::merge`].
//!
//! Shard `I` of `N` holds whole blocks of [`ALIGN`] rows, the blocks dealt out evenly, so the
//! same `I/N` always gives the same rows and every combination is in exactly one shard. A shard
//! writes `map.shard-I-of-N.npy` beside the `map.npy` that an unsharded sweep would write; its
//! sidecar records the shard ([`ShardRecord`]).

use std::ops::Range;
use std::path::{Path, PathBuf};

/// Rows per block: shard boundaries fall on multiples of it (a chunk boundary of any chunked
/// store whose chunk length divides it).
pub const ALIGN: u64 = 1024;

/// Shard `index` of `count`, 0-based.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

/// What `--shard` was given: `I/N`, or `slurm` (read from the job array's environment).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShardArg {
    Fixed(Shard),
    Slurm,
}

impl std::str::FromStr for ShardArg {
    type Err = String;
    fn from_str(s: &str) -> Result<ShardArg, String> {
        if s == "slurm" {
            return Ok(ShardArg::Slurm);
        }
        let bad = || {
            format!(
                "--shard {s}: expected I/N (shard I of N, 0-based, 0 ≤ I < N), e.g. 0/4, or \
                 `slurm` to take them from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT"
            )
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u64 = i.trim().parse().map_err(|_| bad())?;
        let count: u64 = n.trim().parse().map_err(|_| bad())?;
        Shard::new(index, count).map(ShardArg::Fixed)
    }
}

impl ShardArg {
    /// The shard itself; for `slurm`, from the job array's variables as `env` gives them.
    pub fn resolve(self, env: impl Fn(&str) -> Option<String>) -> Result<Shard, String> {
        match self {
            ShardArg::Fixed(s) => Ok(s),
            ShardArg::Slurm => {
                let var = |name: &str| -> Result<u64, String> {
                    let v = env(name).ok_or_else(|| {
                        format!(
                            "--shard slurm: {name} is not set; run it as a task of a job array \
                             (sbatch --array=…), or give --shard I/N"
                        )
                    })?;
                    v.trim().parse().map_err(|_| {
                        format!("--shard slurm: {name}={v} is not a non-negative integer")
                    })
                };
                let id = var("SLURM_ARRAY_TASK_ID")?;
                let count = var("SLURM_ARRAY_TASK_COUNT")?;
                let min = var("SLURM_ARRAY_TASK_MIN")?;
                // Unset for an array of evenly stepped ids written without `:step` in old SLURMs.
                let step = match env("SLURM_ARRAY_TASK_STEP") {
                    Some(_) => var("SLURM_ARRAY_TASK_STEP")?,
                    None => 1,
                };
                if step == 0 || id < min || (id - min) % step != 0 {
                    return Err(format!(
                        "--shard slurm: SLURM_ARRAY_TASK_ID={id} is not on the array's grid \
                         (SLURM_ARRAY_TASK_MIN={min}, SLURM_ARRAY_TASK_STEP={step}); the array \
                         must be one evenly stepped range, e.g. --array=0-{}",
                        count.saturating_sub(1)
                    ));
                }
                Shard::new((id - min) / step, count)
            }
        }
    }
}

impl Shard {
    pub fn new(index: u64, count: u64) -> Result<Shard, String> {
        if count == 0 || index >= count {
            return Err(format!(
                "--shard {index}/{count} is out of range: the shard index must be in 0..={} \
                 (0-based) and the count at least 1",
                count.saturating_sub(1)
            ));
        }
        Ok(Shard { index, count })
    }

    /// The combination indices of this shard in a sweep of `total`: blocks
    /// `⌊I·B/N⌋ .. ⌊(I+1)·B/N⌋` of the `B = ⌈total/ALIGN⌉` blocks (a shard may be empty when
    /// there are fewer blocks than shards).
    pub fn range(self, total: u64) -> Range<u64> {
        self.range_over(total.div_ceil(ALIGN), |b| {
            b.saturating_mul(ALIGN).min(total)
        })
    }

    /// This shard's slice when the index space is `blocks` blocks dealt out evenly, block `b`
    /// starting at combination `start_of(b)` (`start_of(blocks)`: the end); a Zarr store's
    /// chunks ([`crate::io::zarr::Grid`]) are such blocks.
    pub fn range_over(self, blocks: u64, start_of: impl Fn(u64) -> u64) -> Range<u64> {
        let at = |i: u64| start_of((i as u128 * blocks as u128 / self.count as u128) as u64);
        at(self.index)..at(self.index + 1)
    }

    /// The output of this shard for a sweep whose whole output is `out`:
    /// `map.npy` → `map.shard-0003-of-0016.npy` (numbers padded to the count's width).
    pub fn path(self, out: &Path) -> PathBuf {
        let w = (self.count - 1)
            .to_string()
            .len()
            .max(self.count.to_string().len());
        let stem = out
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        let ext = out
            .extension()
            .map(|e| format!(".{}", e.to_string_lossy()))
            .unwrap_or_default();
        out.with_file_name(format!(
            "{stem}.shard-{:0w$}-of-{:0w$}{ext}",
            self.index, self.count
        ))
    }

    /// The record of this shard of `spec_text` in a sweep of `total`.
    pub fn record(self, spec_text: &str, total: u64) -> ShardRecord {
        self.record_of(spec_text, total, self.range(total))
    }

    /// The record of this shard when it holds `r` (of a sweep of `total`).
    pub fn record_of(self, spec_text: &str, total: u64, r: Range<u64>) -> ShardRecord {
        ShardRecord {
            count: self.count,
            end: r.end,
            index: self.index,
            spec_hash: spec_hash(spec_text),
            start: r.start,
            total,
        }
    }
}

/// A shard as its sidecar records it: which slice of which sweep (fields in alphabetical order,
/// as the sidecar writes them).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ShardRecord {
    pub count: u64,
    /// One past the last combination index of the shard.
    pub end: u64,
    pub index: u64,
    /// FNV-1a (64 bit, hex) of the spec's text: shards of one sweep agree on it.
    pub spec_hash: String,
    /// The first combination index of the shard.
    pub start: u64,
    /// Combinations in the whole sweep.
    pub total: u64,
}

/// FNV-1a, 64 bit.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// [`ShardRecord::spec_hash`] of a spec's text.
pub fn spec_hash(spec_text: &str) -> String {
    format!("{:016x}", fnv1a(spec_text.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_tile_the_index_space_on_block_boundaries() {
        for total in [0, 1, 1023, 1024, 1025, 5000, 1 << 20, 10_000_019] {
            for count in [1, 2, 3, 4, 7, 16, 1000] {
                let mut next = 0;
                for i in 0..count {
                    let r = Shard::new(i, count).unwrap().range(total);
                    assert_eq!(r.start, next, "total {total}, {i}/{count}: contiguous");
                    assert!(r.start <= r.end);
                    assert!(r.start % ALIGN == 0, "aligned start");
                    assert!(r.end % ALIGN == 0 || r.end == total, "aligned end");
                    next = r.end;
                }
                assert_eq!(next, total, "total {total}, count {count}: covered");
            }
        }
    }

    #[test]
    fn shard_arguments_are_checked() {
        assert_eq!(
            "3/4".parse::<ShardArg>().unwrap(),
            ShardArg::Fixed(Shard { index: 3, count: 4 })
        );
        assert!("4/4".parse::<ShardArg>().unwrap_err().contains("0..=3"));
        assert!("1/0".parse::<ShardArg>().is_err());
        assert!("x".parse::<ShardArg>().unwrap_err().contains("I/N"));
        assert_eq!("slurm".parse::<ShardArg>().unwrap(), ShardArg::Slurm);
    }

    #[test]
    fn slurm_arrays_need_not_start_at_zero() {
        let env = |id: &'static str, step: Option<&'static str>| {
            move |k: &str| match k {
                "SLURM_ARRAY_TASK_ID" => Some(id.to_string()),
                "SLURM_ARRAY_TASK_COUNT" => Some("3".to_string()),
                "SLURM_ARRAY_TASK_MIN" => Some("10".to_string()),
                "SLURM_ARRAY_TASK_STEP" => step.map(str::to_string),
                _ => None,
            }
        };
        let s = |id, step| ShardArg::Slurm.resolve(env(id, step));
        assert_eq!(s("10", None).unwrap(), Shard { index: 0, count: 3 });
        assert_eq!(s("12", None).unwrap(), Shard { index: 2, count: 3 });
        assert_eq!(s("14", Some("2")).unwrap(), Shard { index: 2, count: 3 });
        assert!(s("13", Some("2"))
            .unwrap_err()
            .contains("not on the array's grid"));
        assert!(s("16", Some("2")).is_err(), "index 3 of 3");
        let none = ShardArg::Slurm.resolve(|_| None).unwrap_err();
        assert!(none.contains("SLURM_ARRAY_TASK_ID is not set"), "{none}");
    }

    #[test]
    fn shard_paths_sort_in_shard_order() {
        let p = |i, n| Shard::new(i, n).unwrap().path(Path::new("out/map.npy"));
        assert_eq!(p(3, 16), Path::new("out/map.shard-03-of-16.npy"));
        assert_eq!(p(0, 10), Path::new("out/map.shard-00-of-10.npy"));
        assert_eq!(p(0, 1), Path::new("out/map.shard-0-of-1.npy"));
    }
}
