//! `aeroservo bench`: times the interactive update (the python-control comparison workload of
//! [`crate::bench`]) and prints the median of each stage and of the whole update, or one JSON
//! line (`--json`) with `update_s_median`, `update_s_min`, `updates` and per-stage medians.
//!
//! Two measurements: the **full update** (everything recomputed, as the python script does:
//! `update_s_*`) and the **slider update** (one slider moved per update, only what it changes
//! recomputed, as the studio does: `slider_update_s_*`). Beside them, as a reference, the ρ
//! locus by the script's method (100 Riccati solves, `rho_locus_riccati_s_median`) and the full
//! update it would make (`update_with_riccati_rho_locus_s_median`).

use anyhow::Context;
use clap::Args;

use crate::bench::{
    median, run_rho_locus_riccati, run_slider_updates, run_updates, BenchTimes, Workload, STAGES,
};

/// Updates timed when `--updates` is not given.
pub const DEFAULT_UPDATES: usize = 200;

/// Most updates `--updates` accepts (each takes about a millisecond; the timings are kept in
/// memory, 12 numbers per update).
pub const MAX_UPDATES: usize = 100_000;

/// Arguments of `aeroservo bench`.
#[derive(Args, Debug, Default)]
pub struct BenchArgs {
    /// Number of timed updates (after one warm-up update), 1 to 100000; default 200.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub updates: Option<i128>,
    /// Print one JSON line instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `aeroservo bench`.
pub fn run(a: &BenchArgs) -> anyhow::Result<()> {
    let n = match a.updates {
        None => DEFAULT_UPDATES,
        Some(u) if (1..=MAX_UPDATES as i128).contains(&u) => u as usize,
        Some(u) => anyhow::bail!("--updates = {u} is out of range: give 1 to {MAX_UPDATES}"),
    };
    let w = Workload::paper();
    let t = run_updates(&w, n).context("benchmark update failed")?;
    let sl = run_slider_updates(&w, n).context("benchmark slider update failed")?;
    let riccati = median(
        &run_rho_locus_riccati(&w, n.min(100)).context("benchmark reference ρ locus failed")?,
    );
    let rho_stage = STAGES
        .iter()
        .position(|s| *s == "mf_rho_locus")
        .map_or(0.0, |k| median(&t.stages[k]));
    // A full update with the ρ locus by 100 Riccati solves instead (the script's method).
    let with_riccati = median(&t.total) - rho_stage + riccati;
    let min = |t: &BenchTimes| t.total.iter().copied().fold(f64::INFINITY, f64::min);
    let stages = |t: &BenchTimes| {
        let mut m = serde_json::Map::new();
        for (name, s) in STAGES.iter().zip(&t.stages) {
            m.insert((*name).to_string(), serde_json::json!(median(s)));
        }
        m
    };
    if a.json {
        let line = serde_json::json!({
            "tool": concat!("aeroservo ", env!("CARGO_PKG_VERSION")),
            "updates": n,
            "update_s_median": median(&t.total),
            "update_s_min": min(&t),
            "stage_s_median": stages(&t),
            "slider_update_s_median": median(&sl.total),
            "slider_update_s_min": min(&sl),
            "slider_stage_s_median": stages(&sl),
            "rho_locus_riccati_s_median": riccati,
            "update_with_riccati_rho_locus_s_median": with_riccati,
        });
        crate::outln!("{line}")?;
    } else {
        crate::outln!("aeroservo bench: {n} updates each (python-control workload, paper model)")?;
        crate::outln!("{:<16} {:>14} {:>14}", "stage", "full (µs)", "slider (µs)")?;
        for (k, name) in STAGES.iter().enumerate() {
            crate::outln!(
                "{:<16} {:>14.1} {:>14.1}",
                name,
                median(&t.stages[k]) * 1e6,
                median(&sl.stages[k]) * 1e6
            )?;
        }
        crate::outln!(
            "{:<16} {:>14.1} {:>14.1}",
            "update (median)",
            median(&t.total) * 1e6,
            median(&sl.total) * 1e6
        )?;
        crate::outln!(
            "{:<16} {:>14.1} {:>14.1}",
            "update (min)",
            min(&t) * 1e6,
            min(&sl) * 1e6
        )?;
        crate::outln!("(slider: one of k22, kcf, k11, p, ρ, q_ltr moved per update; only what it changes recomputed)")?;
        crate::outln!(
            "reference: the ρ locus by 100 warm-started Riccati solves (the script's method) {:.1} µs \
             instead of {:.1} µs; a full update with it {:.1} µs",
            riccati * 1e6,
            rho_stage * 1e6,
            with_riccati * 1e6
        )?;
    }
    Ok(())
}
