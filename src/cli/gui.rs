//! `aeroservo gui` (not implemented yet).

use clap::Args;

/// Arguments of `aeroservo gui`.
#[derive(Args, Debug, Default)]
pub struct GuiArgs {}

/// Runs `aeroservo gui`.
pub fn run(_a: &GuiArgs) -> anyhow::Result<()> {
    anyhow::bail!("`aeroservo gui` is not implemented yet")
}
