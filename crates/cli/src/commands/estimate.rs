//! `hoverlab estimate` (being written).

use anyhow::Result;

/// Arguments of `hoverlab estimate`.
#[derive(clap::Args)]
pub struct Args {}

/// Run `hoverlab estimate`.
pub fn run(_args: Args) -> Result<()> {
    anyhow::bail!("`hoverlab estimate` is not built yet")
}
