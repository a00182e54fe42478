//! `hoverlab paper` (being written).

use anyhow::Result;

/// Arguments of `hoverlab paper`.
#[derive(clap::Args)]
pub struct Args {}

/// Run `hoverlab paper`.
pub fn run(_args: Args) -> Result<()> {
    anyhow::bail!("`hoverlab paper` is not built yet")
}
