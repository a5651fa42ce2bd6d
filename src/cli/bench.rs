//! `aeroservo bench`: times the interactive update (the python-control comparison workload of
//! [`crate::bench`]) and prints the median of each stage and of the whole update, or one JSON
//! line (`--json`) with `update_s_median`, `update_s_min`, `updates` and per-stage medians.

use anyhow::Context;
use clap::Args;

use crate::bench::{median, run_updates, Workload, STAGES};

/// Updates timed when `--updates` is not given.
pub const DEFAULT_UPDATES: usize = 200;

/// Arguments of `aeroservo bench`.
#[derive(Args, Debug, Default)]
pub struct BenchArgs {
    /// Number of timed updates (after one warm-up update); default 200.
    #[arg(long, value_name = "N")]
    pub updates: Option<usize>,
    /// Print one JSON line instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `aeroservo bench`.
pub fn run(a: &BenchArgs) -> anyhow::Result<()> {
    let n = a.updates.unwrap_or(DEFAULT_UPDATES);
    if n == 0 {
        anyhow::bail!("--updates must be at least 1");
    }
    let w = Workload::paper();
    let t = run_updates(&w, n).context("benchmark update failed")?;
    let total_med = median(&t.total);
    let total_min = t.total.iter().copied().fold(f64::INFINITY, f64::min);
    if a.json {
        let mut stages = serde_json::Map::new();
        for (name, s) in STAGES.iter().zip(&t.stages) {
            stages.insert((*name).to_string(), serde_json::json!(median(s)));
        }
        let line = serde_json::json!({
            "tool": concat!("aeroservo ", env!("CARGO_PKG_VERSION")),
            "updates": n,
            "update_s_median": total_med,
            "update_s_min": total_min,
            "stage_s_median": stages,
        });
        println!("{line}");
    } else {
        println!("aeroservo bench: {n} updates (python-control workload, paper model)");
        println!("{:<16} {:>12}", "stage", "median (µs)");
        for (name, s) in STAGES.iter().zip(&t.stages) {
            println!("{:<16} {:>12.1}", name, median(s) * 1e6);
        }
        println!("{:<16} {:>12.1}", "update", total_med * 1e6);
        println!("{:<16} {:>12.1}", "update (min)", total_min * 1e6);
    }
    Ok(())
}
