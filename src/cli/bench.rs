//! `aeroservo bench` (not implemented yet).

use clap::Args;

/// Arguments of `aeroservo bench`.
#[derive(Args, Debug, Default)]
pub struct BenchArgs {}

/// Runs `aeroservo bench`.
pub fn run(_a: &BenchArgs) -> anyhow::Result<()> {
    anyhow::bail!("`aeroservo bench` is not implemented yet")
}
