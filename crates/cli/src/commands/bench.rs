//! `hoverlab bench` (being written).

use anyhow::Result;

/// Arguments of `hoverlab bench`.
#[derive(clap::Args)]
pub struct Args {}

/// Run `hoverlab bench`.
pub fn run(_args: Args) -> Result<()> {
    anyhow::bail!("`hoverlab bench` is not built yet")
}
