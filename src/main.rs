//! The `aeroservo` command line: `report` (and, as they land, `gui`, `snapshot`, `bench`,
//! `map`). Errors from user input exit with status 2 and one clear message; no panics.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};

use aeroservo::core::classical::ClassicalGains;
use aeroservo::core::model::Model;
use aeroservo::core::pipeline::DesignInputs;
use aeroservo::report::{DesignChoice, Report};

#[derive(Parser)]
#[command(name = "aeroservo", version, about = "Flight-control law design studio for flexible aircraft")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Reproduce the paper's tables and robustness numbers (text or JSON).
    Report(ReportArgs),
}

#[derive(Copy, Clone, PartialEq, Eq, ValueEnum)]
enum DesignArg {
    Classical,
    ModelFollowing,
    Both,
}

/// Model and design parameters shared by the subcommands.
#[derive(Args, Clone)]
struct DesignFlags {
    /// Model file (TOML; default: the paper's Table 1 model).
    #[arg(long)]
    model: Option<PathBuf>,
    /// q′ → δC gain k22 (rad/rad/s).
    #[arg(long, allow_hyphen_values = true)]
    k22: Option<f64>,
    /// Elevator-to-canard crossfeed kcf (rad/rad).
    #[arg(long, allow_hyphen_values = true)]
    kcf: Option<f64>,
    /// q → δE gain k11 (rad/rad/s).
    #[arg(long, allow_hyphen_values = true)]
    k11: Option<f64>,
    /// Prefilter gain p (rad/rad).
    #[arg(long, allow_hyphen_values = true)]
    p: Option<f64>,
    /// LQR control weight ρ (R = ρI).
    #[arg(long, allow_hyphen_values = true)]
    rho: Option<f64>,
    /// LTR recovery gain q.
    #[arg(long = "ltr-q", allow_hyphen_values = true)]
    ltr_q: Option<f64>,
}

impl DesignFlags {
    fn load(&self) -> Result<(Model, DesignInputs), String> {
        let model = match &self.model {
            Some(p) => Model::load(p).map_err(|e| e.to_string())?,
            None => Model::elastic_transport(),
        };
        let mut inputs = DesignInputs::default();
        let c = &mut inputs.classical;
        *c = ClassicalGains {
            k22: self.k22.unwrap_or(c.k22),
            kcf: self.kcf.unwrap_or(c.kcf),
            k11: self.k11.unwrap_or(c.k11),
            p: self.p.unwrap_or(c.p),
        };
        if let Some(r) = self.rho {
            if !(r.is_finite() && r > 0.0) {
                return Err(format!("invalid --rho {r}: the control weight ρ must be a positive finite number"));
            }
            inputs.mf.rho = r;
        }
        if let Some(q) = self.ltr_q {
            if !(q.is_finite() && q >= 0.0) {
                return Err(format!("invalid --ltr-q {q}: the recovery gain must be a non-negative finite number"));
            }
            inputs.mf.ltr_q = q;
        }
        for (name, v) in [("--k22", self.k22), ("--kcf", self.kcf), ("--k11", self.k11), ("--p", self.p)] {
            if let Some(v) = v {
                if !v.is_finite() {
                    return Err(format!("invalid {name} {v}: must be a finite number"));
                }
            }
        }
        Ok((model, inputs))
    }
}

#[derive(Args)]
struct ReportArgs {
    #[command(flatten)]
    design: DesignFlags,
    /// Which design(s) to report.
    #[arg(long = "design", value_enum, default_value = "both")]
    design_choice: DesignArg,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

fn run_report(a: &ReportArgs) -> Result<(), String> {
    let (model, inputs) = a.design.load()?;
    let choice = match a.design_choice {
        DesignArg::Classical => DesignChoice::Classical,
        DesignArg::ModelFollowing => DesignChoice::ModelFollowing,
        DesignArg::Both => DesignChoice::Both,
    };
    let report = Report::compute(&model, &inputs, choice).map_err(|e| e.to_string())?;
    if a.json {
        println!("{}", report.to_json());
    } else {
        print!("{}", report.to_text());
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Report(a)) => run_report(&a),
        None => Err("no command given (try `aeroservo report`)".to_string()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("aeroservo: error: {e}");
            ExitCode::from(2)
        }
    }
}
