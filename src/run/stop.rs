//! Graceful stop: SIGTERM (a scheduler's time limit), SIGINT (Ctrl-C) and SIGUSR1 ask a sweep to
//! stop at its next safe point; the rows done by then are kept for `--resume`. The handlers only
//! set a flag ([`install`]); the run loop polls it ([`requested`]).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

/// The signals that stop a sweep, with their names.
pub const SIGNALS: [(i32, &str); 3] = [
    (libc::SIGTERM, "SIGTERM"),
    (libc::SIGINT, "SIGINT"),
    (libc::SIGUSR1, "SIGUSR1"),
];

/// The exit status of a sweep stopped by one of [`SIGNALS`]: `EX_TEMPFAIL` of sysexits.h,
/// "try again later" (with `--resume`).
pub const EXIT_STOPPED: u8 = 75;

/// The last stop signal received (0: none).
fn flag() -> &'static Arc<AtomicUsize> {
    static FLAG: OnceLock<Arc<AtomicUsize>> = OnceLock::new();
    FLAG.get_or_init(|| Arc::new(AtomicUsize::new(0)))
}

/// Installs the handlers of [`SIGNALS`]: from now on they stop a sweep instead of the process.
pub fn install() -> Result<(), String> {
    for (sig, name) in SIGNALS {
        signal_hook::flag::register_usize(sig, Arc::clone(flag()), sig as usize)
            .map_err(|e| format!("cannot install the {name} handler: {e}"))?;
    }
    Ok(())
}

/// The name of the stop signal received, if one was.
pub fn requested() -> Option<&'static str> {
    let sig = flag().load(Ordering::Relaxed);
    SIGNALS
        .iter()
        .find(|(s, _)| sig != 0 && *s as usize == sig)
        .map(|(_, n)| *n)
}
