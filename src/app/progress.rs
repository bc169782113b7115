//! The terminal's progress bar: an [`Observer`] of a run (in rows) or of a merge (in bytes), on
//! stderr, hidden with `--quiet`.

use crate::run::Observer;

/// The progress line of a sweep, in combinations.
pub const ROWS: &str = "{bar:40} {pos}/{len} combinations  {per_sec}  ETA {eta}";
/// The progress line of a merge, in bytes.
pub const BYTES: &str = "{bar:40} {bytes}/{total_bytes}  {bytes_per_sec}  ETA {eta}";

/// A progress bar laid out by a template ([`ROWS`], [`BYTES`]).
pub struct Bar {
    bar: indicatif::ProgressBar,
    template: &'static str,
    quiet: bool,
}

impl Bar {
    /// A bar of `template`, shown unless `quiet`.
    pub fn new(template: &'static str, quiet: bool) -> Bar {
        Bar {
            bar: indicatif::ProgressBar::hidden(),
            template,
            quiet,
        }
    }
}

impl Observer for Bar {
    fn start(&mut self, total: u64, done: u64) {
        if self.quiet {
            return;
        }
        self.bar = indicatif::ProgressBar::with_draw_target(
            Some(total),
            indicatif::ProgressDrawTarget::stderr_with_hz(4),
        );
        self.bar
            .set_style(indicatif::ProgressStyle::with_template(self.template).unwrap());
        self.bar.set_position(done);
        self.bar.reset_eta();
    }

    fn advance(&mut self, done: u64) {
        self.bar.set_position(done);
    }

    fn notice(&mut self, message: &str) {
        self.bar.println(message);
    }

    fn end(&mut self, complete: bool) {
        if complete {
            self.bar.finish_and_clear();
        } else {
            self.bar.abandon();
        }
    }
}
