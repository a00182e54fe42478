//! `hoverlab evaluate` (being written).

use anyhow::Result;

/// Arguments of `hoverlab evaluate`.
#[derive(clap::Args)]
pub struct Args {}

/// Run `hoverlab evaluate`.
pub fn run(_args: Args) -> Result<()> {
    anyhow::bail!("`hoverlab evaluate` is not built yet")
}
