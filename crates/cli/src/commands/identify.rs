//! `hoverlab identify` (being written).

use anyhow::Result;

/// Arguments of `hoverlab identify`.
#[derive(clap::Args)]
pub struct Args {}

/// Run `hoverlab identify`.
pub fn run(_args: Args) -> Result<()> {
    anyhow::bail!("`hoverlab identify` is not built yet")
}
