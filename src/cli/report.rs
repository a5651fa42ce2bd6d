//! `aeroservo report`.

use clap::{Args, ValueEnum};

use super::design_flags::{DesignFlags, RequirementFlags};
use crate::report::{DesignChoice, Report};

/// Which design(s) to report.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum DesignArg {
    /// The classical design only.
    Classical,
    /// The model-following design only.
    ModelFollowing,
    /// Both designs.
    Both,
}

/// Arguments of `aeroservo report`.
#[derive(Args, Debug)]
pub struct ReportArgs {
    #[command(flatten)]
    /// Model and design flags.
    pub design: DesignFlags,
    /// Which design(s) to report.
    #[arg(long = "design", value_enum, default_value = "both")]
    pub design_choice: DesignArg,
    #[command(flatten)]
    /// Requirement flags (checked on each design; the report's last section).
    pub requirements: RequirementFlags,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs the report.
pub fn run(a: &ReportArgs) -> anyhow::Result<()> {
    let (model, inputs) = a.design.load()?;
    let requirements = a.requirements.requirements()?;
    let choice = match a.design_choice {
        DesignArg::Classical => DesignChoice::Classical,
        DesignArg::ModelFollowing => DesignChoice::ModelFollowing,
        DesignArg::Both => DesignChoice::Both,
    };
    let report = Report::compute(&model, &inputs, choice)
        .map_err(|e| a.design.explain(e))?
        .with_requirements(requirements);
    if a.json {
        crate::outln!("{}", report.to_json())?;
    } else {
        crate::cli::output::print(&report.to_text())?;
    }
    Ok(())
}
