//! `hoverlab tune` (being written).

use anyhow::Result;

/// Arguments of `hoverlab tune`.
#[derive(clap::Args)]
pub struct Args {}

/// Run `hoverlab tune`.
pub fn run(_args: Args) -> Result<()> {
    anyhow::bail!("`hoverlab tune` is not built yet")
}
