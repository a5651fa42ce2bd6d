//! `aeroservo bench`: times the interactive update through [`Pipeline::update`] (the
//! python-control comparison workload of [`crate::bench`]) and prints the median of each stage
//! and of the whole update, or one JSON line (`--json`).
//!
//! Three measurements: the **full update** (a fresh pipeline, everything recomputed, as the
//! python script does: `update_s_*`), the **slider update** (one pipeline, one slider moved per
//! update, only the stages it feeds recomputed: `slider_update_s_*`, and per slider
//! `slider_update_s_median_by_slider`) and the **app's slider update** (the same with the app's
//! own grids and step responses: `app_slider_update_s_*`). Beside them, as a reference, the ρ
//! locus by the script's method (100 Riccati solves, `rho_locus_riccati_s_median`) and the full
//! update it would make (`update_with_riccati_rho_locus_s_median`).
//!
//! `--model FILE` runs the same three on another model (the script's gains and grids, and the
//! app's defaults), e.g. `tests/models/elastic_transport_96.toml`, to see how the interactive
//! cost grows with the number of states.
//!
//! [`Pipeline::update`]: crate::core::design::pipeline::Pipeline::update

use anyhow::Context;
use clap::Args;

use crate::bench::{
    median, run_rho_locus_riccati, run_slider_updates, run_updates, BenchTimes, Workload, SLIDERS,
};
use crate::core::design::pipeline::Stage;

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
    /// Model file (.toml, .mat, .npz) instead of the paper's Table 1 model.
    #[arg(long, value_name = "FILE")]
    pub model: Option<std::path::PathBuf>,
}

fn stage_medians(t: &BenchTimes) -> serde_json::Map<String, serde_json::Value> {
    let mut m = serde_json::Map::new();
    for (s, v) in Stage::ALL.iter().zip(&t.stages) {
        m.insert(s.name().to_string(), serde_json::json!(median(v)));
    }
    m
}

fn by_slider(t: &BenchTimes) -> serde_json::Map<String, serde_json::Value> {
    let mut m = serde_json::Map::new();
    for (k, name) in SLIDERS.iter().enumerate() {
        m.insert((*name).to_string(), serde_json::json!(t.slider_median(k)));
    }
    m
}

/// Runs `aeroservo bench`.
pub fn run(a: &BenchArgs) -> anyhow::Result<()> {
    let n = match a.updates {
        None => DEFAULT_UPDATES,
        Some(u) if (1..=MAX_UPDATES as i128).contains(&u) => u as usize,
        Some(u) => anyhow::bail!("--updates = {u} is out of range: give 1 to {MAX_UPDATES}"),
    };
    let (w, app_w, model_name) = match &a.model {
        None => (
            Workload::paper(),
            Workload::app(),
            "paper model".to_string(),
        ),
        Some(p) => {
            let m = crate::interchange::load_model(p)?;
            let name = format!("{}, {} states", p.display(), m.sys.n_states());
            let app = Workload {
                model: m.clone(),
                ..Workload::app()
            };
            (Workload::script(m), app, name)
        }
    };
    let t = run_updates(&w, n).context("benchmark update failed")?;
    let sl = run_slider_updates(&w, n).context("benchmark slider update failed")?;
    let app = run_slider_updates(&app_w, n).context("app slider update failed")?;
    let riccati = median(
        &run_rho_locus_riccati(&w, n.min(100)).context("benchmark reference ρ locus failed")?,
    );
    let rho_stages: f64 = [Stage::RhoSweep, Stage::RhoLocus]
        .iter()
        .map(|s| median(&t.stages[*s as usize]))
        .sum();
    // A full update with the ρ locus by 100 Riccati solves instead (the script's method).
    let with_riccati = median(&t.total) - rho_stages + riccati;
    if a.json {
        let line = serde_json::json!({
            "tool": concat!("aeroservo ", env!("CARGO_PKG_VERSION")),
            "updates": n,
            "model": model_name,
            "states": w.model.sys.n_states(),
            "update_s_median": median(&t.total),
            "update_s_min": t.min(),
            "stage_s_median": stage_medians(&t),
            "slider_update_s_median": median(&sl.total),
            "slider_update_s_min": sl.min(),
            "slider_update_s_median_by_slider": by_slider(&sl),
            "slider_stage_s_median": stage_medians(&sl),
            "app_slider_update_s_median": median(&app.total),
            "app_slider_update_s_median_by_slider": by_slider(&app),
            "app_slider_stage_s_median": stage_medians(&app),
            "rho_locus_riccati_s_median": riccati,
            "update_with_riccati_rho_locus_s_median": with_riccati,
        });
        crate::outln!("{line}")?;
        return Ok(());
    }
    crate::outln!(
        "aeroservo bench: {n} updates each through Pipeline::update (python-control workload, {model_name})"
    )?;
    crate::outln!(
        "{:<20} {:>14} {:>14} {:>16}",
        "stage",
        "full (µs)",
        "slider (µs)",
        "app slider (µs)"
    )?;
    for (k, s) in Stage::ALL.iter().enumerate() {
        crate::outln!(
            "{:<20} {:>14.1} {:>14.1} {:>16.1}",
            s.name(),
            median(&t.stages[k]) * 1e6,
            median(&sl.stages[k]) * 1e6,
            median(&app.stages[k]) * 1e6
        )?;
    }
    crate::outln!(
        "{:<20} {:>14.1} {:>14.1}",
        "update (median)",
        median(&t.total) * 1e6,
        median(&sl.total) * 1e6
    )?;
    crate::outln!(
        "{:<20} {:>14.1} {:>14.1}",
        "update (min)",
        t.min() * 1e6,
        sl.min() * 1e6
    )?;
    crate::outln!(
        "slider update by slider, median µs (script grids | the app's grids and steps):"
    )?;
    for (k, name) in SLIDERS.iter().enumerate() {
        crate::outln!(
            "  {:<8} {:>10.1} | {:>10.1}",
            name,
            sl.slider_median(k) * 1e6,
            app.slider_median(k) * 1e6
        )?;
    }
    crate::outln!(
        "reference: the ρ locus by 100 warm-started Riccati solves (the script's method) {:.1} µs \
         instead of {:.1} µs; a full update with it {:.1} µs",
        riccati * 1e6,
        rho_stages * 1e6,
        with_riccati * 1e6
    )?;
    Ok(())
}
