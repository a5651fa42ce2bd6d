//! `aeroservo map` (not implemented yet).

use clap::Args;

/// Arguments of `aeroservo map`.
#[derive(Args, Debug, Default)]
pub struct MapArgs {}

/// Runs `aeroservo map`.
pub fn run(_a: &MapArgs) -> anyhow::Result<()> {
    anyhow::bail!("`aeroservo map` is not implemented yet")
}
