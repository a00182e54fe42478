//! `hoverlab vehicle`: print the vehicle as TOML that loads back unchanged.

use crate::common::VehicleArg;
use anyhow::Result;

/// Arguments of `hoverlab vehicle`.
#[derive(clap::Args)]
#[command(after_help = "Examples:
  hoverlab vehicle > my_vehicle.toml
  hoverlab vehicle --vehicle my_vehicle.toml   (checks the file, prints it normalized)")]
pub struct Args {
    #[command(flatten)]
    vehicle: VehicleArg,
}

/// Print the vehicle (validated) as TOML.
pub fn run(args: Args) -> Result<()> {
    let v = args.vehicle.load()?;
    out!("{}", v.to_toml());
    Ok(())
}
