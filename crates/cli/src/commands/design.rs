//! `hoverlab design` (being written).

use anyhow::Result;

/// Arguments of `hoverlab design`.
#[derive(clap::Args)]
pub struct Args {}

/// Run `hoverlab design`.
pub fn run(_args: Args) -> Result<()> {
    anyhow::bail!("`hoverlab design` is not built yet")
}
