//! Graceful stop on the command line: SIGTERM (a scheduler's time limit), SIGINT (Ctrl-C) and
//! SIGUSR1 set the run's [`Cancel`] token, so the sweep stops at its next safe point with the
//! rows done by then kept for `--resume`. The handlers only store the signal's number.

use crate::run::Cancel;

/// The signals that stop a sweep, with their names.
pub const SIGNALS: [(i32, &str); 3] = [
    (libc::SIGTERM, "SIGTERM"),
    (libc::SIGINT, "SIGINT"),
    (libc::SIGUSR1, "SIGUSR1"),
];

/// The exit status of a sweep stopped by one of [`SIGNALS`]: `EX_TEMPFAIL` of sysexits.h,
/// "try again later" (with `--resume`).
pub const EXIT_STOPPED: u8 = 75;

/// A token that [`SIGNALS`] set: from now on they stop the run instead of the process.
pub fn stop_token() -> Result<Cancel, String> {
    let cancel = Cancel::new();
    for (sig, name) in SIGNALS {
        signal_hook::flag::register_usize(sig, cancel.flag(), sig as usize)
            .map_err(|e| format!("cannot install the {name} handler: {e}"))?;
    }
    Ok(cancel)
}

/// The name of the signal whose number is `reason`.
pub fn name(reason: usize) -> &'static str {
    SIGNALS
        .iter()
        .find(|(s, _)| *s as usize == reason)
        .map_or("a stop request", |(_, n)| *n)
}
