//! `flapsweep params`: every key a spec accepts.

use clap::Args;

#[derive(Args)]
#[command(
    after_help = "A key takes one value (`frequency_hz = 139`), a list to sweep \
(`[100, 139, 180]`) or a range (`{ from = 12, to = 84, step = 6 }`, `{ from, to, steps }`, \
optionally `spacing = \"log\"`); see examples/*.toml."
)]
pub struct ParamsArgs {}

pub fn run(_: ParamsArgs) -> Result<(), String> {
    print!(
        "{}\n{}{}",
        crate::spec::slot_reference(),
        crate::spec::key_reference(),
        crate::reduce::key_reference()
    );
    Ok(())
}
