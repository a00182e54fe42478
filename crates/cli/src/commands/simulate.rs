//! `hoverlab simulate` (being written).

use anyhow::Result;

/// Arguments of `hoverlab simulate`.
#[derive(clap::Args)]
pub struct Args {}

/// Run `hoverlab simulate`.
pub fn run(_args: Args) -> Result<()> {
    anyhow::bail!("`hoverlab simulate` is not built yet")
}
