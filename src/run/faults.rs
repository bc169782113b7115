//! Injected faults, for the tests of the failure paths: a GPU chunk that fails as if the device
//! were lost, a GPU poll timeout, a pause after each durable chunk (so that a test can kill a
//! sweep mid-run on however fast a machine), a failure or a kill inside the commit of a table
//! (`io::CommitFault`). The driver reads them from its `Control`; only the
//! hidden `sweep --test-faults` flag sets any.

use std::str::FromStr;
use std::time::Duration;

/// The keys of a fault plan's text, with what each takes.
const KEYS: &str = "fail-chunk=N (0-based), poll-timeout-ms=T, chunk-delay-ms=T, commit-fault=STEP, commit-kill=STEP (1 to 3)";

/// Which faults a sweep injects.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FaultPlan {
    /// The GPU chunk (0-based, counted from row 0) that fails.
    pub fail_chunk: Option<u64>,
    /// The GPU's poll timeout instead of its own (normally 600 s; applied when the backend is
    /// opened, `backend::choice::GpuSettings::timeout`).
    pub poll_timeout: Option<Duration>,
    /// A pause after each durable chunk.
    pub chunk_delay: Option<Duration>,
    /// A full disk, or a SIGKILL, at a step of a table's commit.
    pub commit: Option<crate::io::CommitFault>,
}

impl FromStr for FaultPlan {
    type Err = String;

    /// `fail-chunk=2,poll-timeout-ms=0,chunk-delay-ms=2` (any subset, any order).
    fn from_str(text: &str) -> Result<FaultPlan, String> {
        let mut plan = FaultPlan::default();
        for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (key, value) = part
                .split_once('=')
                .ok_or_else(|| format!("{part}: write key=value; the keys: {KEYS}"))?;
            let n: u64 = value
                .trim()
                .parse()
                .map_err(|_| format!("{key}={value}: not a whole number ≥ 0; the keys: {KEYS}"))?;
            match key.trim() {
                "fail-chunk" => plan.fail_chunk = Some(n),
                "poll-timeout-ms" => plan.poll_timeout = Some(Duration::from_millis(n)),
                "chunk-delay-ms" => plan.chunk_delay = Some(Duration::from_millis(n)),
                "commit-fault" | "commit-kill" if (1..=3).contains(&n) => {
                    plan.commit = Some(crate::io::CommitFault {
                        step: n,
                        kill: key.trim() == "commit-kill",
                    })
                }
                "commit-fault" | "commit-kill" => {
                    return Err(format!("{key}={value}: a commit step is 1, 2 or 3"))
                }
                other => return Err(format!("{other}: not a fault; the keys: {KEYS}")),
            }
        }
        Ok(plan)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plan_parses_and_bad_keys_are_named() {
        let p: FaultPlan = "fail-chunk=2, poll-timeout-ms=0,chunk-delay-ms=5"
            .parse()
            .unwrap();
        assert_eq!(
            p,
            FaultPlan {
                fail_chunk: Some(2),
                poll_timeout: Some(Duration::ZERO),
                chunk_delay: Some(Duration::from_millis(5)),
                commit: None,
            }
        );
        let p: FaultPlan = "commit-kill=2".parse().unwrap();
        assert_eq!(
            p.commit,
            Some(crate::io::CommitFault {
                step: 2,
                kill: true
            })
        );
        assert!("commit-fault=4".parse::<FaultPlan>().is_err());
        assert_eq!("".parse::<FaultPlan>().unwrap(), FaultPlan::default());
        let e = "fail-chunk=-1".parse::<FaultPlan>().unwrap_err();
        assert!(
            e.contains("fail-chunk=-1") && e.contains("whole number"),
            "{e}"
        );
        let e = "lose-device=1".parse::<FaultPlan>().unwrap_err();
        assert!(
            e.contains("lose-device") && e.contains("fail-chunk=N"),
            "{e}"
        );
        assert!("fail-chunk".parse::<FaultPlan>().is_err());
    }
}
