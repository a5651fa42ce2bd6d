//! `aeroservo snapshot` (not implemented yet).

use clap::Args;

/// Arguments of `aeroservo snapshot`.
#[derive(Args, Debug, Default)]
pub struct SnapshotArgs {}

/// Runs `aeroservo snapshot`.
pub fn run(_a: &SnapshotArgs) -> anyhow::Result<()> {
    anyhow::bail!("`aeroservo snapshot` is not implemented yet")
}
