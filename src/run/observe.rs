//! What a run tells whoever watches it: how far it is and what it had to say on the way. The
//! terminal's progress bar is one observer (the command line's); an embedding program passes
//! its own, or [`Silent`].

/// Watches a run.
pub trait Observer {
    /// The run starts: `total` rows in all, `done` of them already (a resumed run).
    fn start(&mut self, total: u64, done: u64) {
        let _ = (total, done);
    }
    /// `done` rows are finished.
    fn advance(&mut self, done: u64) {
        let _ = done;
    }
    /// A message the user should see mid-run (a device error that moved the run to the CPU).
    fn notice(&mut self, message: &str) {
        let _ = message;
    }
    /// The run ended: complete (`true`) or stopped or failed (`false`).
    fn end(&mut self, complete: bool) {
        let _ = complete;
    }
}

/// An observer that shows nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl Observer for Silent {}
