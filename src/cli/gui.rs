//! `aeroservo gui [--model FILE] [design flags] [requirement flags]`: the interactive studio in
//! a native window (eframe with the wgpu renderer).

use clap::Args;

use super::design_flags::{DesignFlags, RequirementFlags};
use crate::app::{AppOptions, StudioApp};
use crate::core::design::model::Model;

/// Arguments of `aeroservo gui`.
#[derive(Args, Debug, Default)]
pub struct GuiArgs {
    /// Model and design parameters (default: the last saved design, else the paper's).
    #[command(flatten)]
    pub design: DesignFlags,
    /// Requirements shaded on the loci and checked (given flags replace the saved design's
    /// requirements; the others keep their defaults).
    #[command(flatten)]
    pub requirements: RequirementFlags,
    /// Write one line per frame to FILE: the time at the end of the frame's pass, in ms since
    /// the Unix epoch (for measuring frames/s while dragging: bench/drag-fps-xvfb.sh).
    #[arg(long, value_name = "FILE")]
    pub frame_log: Option<std::path::PathBuf>,
}

impl GuiArgs {
    fn any_flag(&self) -> bool {
        let d = &self.design;
        d.model.is_some()
            || d.k22.is_some()
            || d.kcf.is_some()
            || d.k11.is_some()
            || d.p.is_some()
            || d.rho.is_some()
            || d.ltr_q.is_some()
    }
}

/// Runs `aeroservo gui`.
///
/// # Errors
/// A bad model file or flag, or no window/GPU.
pub fn run(a: &GuiArgs) -> anyhow::Result<()> {
    // Validate the flags before opening a window.
    let requirements = if a.requirements.is_empty() {
        None
    } else {
        Some(a.requirements.requirements()?)
    };
    let preset = if a.any_flag() {
        let (model, inputs) = a.design.load()?;
        let inputs = crate::app::state::with_studio_ranges(inputs);
        let name = a
            .design
            .model
            .as_ref()
            .and_then(|p| p.file_name())
            .map_or("elastic_transport.toml".to_string(), |n| {
                n.to_string_lossy().into_owned()
            });
        // The design file stores the model as self-contained TOML (a .mat/.npz model, or a
        // TOML pointing at one, is written out with its matrices).
        let text = match &a.design.model {
            Some(p)
                if crate::interchange::ModelFormat::of(&p.display().to_string())
                    == Some(crate::interchange::ModelFormat::Toml)
                    && !crate::interchange::points_at_matrices(&Model::read_text(p)?) =>
            {
                Some(Model::read_text(p)?)
            }
            Some(_) => Some(crate::interchange::model_to_toml(&model)),
            None => None,
        };
        Some((model, name, inputs, text))
    } else {
        None
    };
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Wgpu,
        viewport: egui::ViewportBuilder::default()
            .with_title("aeroservo — flight-control design studio")
            .with_inner_size([1400.0, 860.0]),
        ..Default::default()
    };
    let frame_log = match &a.frame_log {
        Some(path) => Some(FrameLog::create(path)?),
        None => None,
    };
    eframe::run_native(
        "aeroservo",
        options,
        Box::new(move |cc| {
            if let Some(log) = frame_log {
                cc.egui_ctx.add_plugin(log);
            }
            let app = match preset {
                Some((model, name, inputs, text)) => {
                    let mut app = StudioApp::with_design(
                        model.clone(),
                        name.clone(),
                        inputs,
                        AppOptions::default(),
                        Some(cc.egui_ctx.clone()),
                    );
                    if text.is_some() {
                        app.state_mut().set_model(model, name, text);
                    }
                    app
                }
                None => StudioApp::new(cc),
            };
            Ok(Box::new(match requirements {
                Some(r) => app.with_requirements(r),
                None => app,
            }))
        }),
    )
    .map_err(|e| anyhow::anyhow!("could not open the studio window: {e}"))
}

/// `--frame-log`: an egui plugin writing the time of each pass's end (ms since the Unix
/// epoch, so that a script driving the window can match it to its own clock).
struct FrameLog {
    file: std::io::BufWriter<std::fs::File>,
}

impl FrameLog {
    fn create(path: &std::path::Path) -> anyhow::Result<Self> {
        let file = std::fs::File::create(path).map_err(|e| {
            anyhow::anyhow!("could not create the frame log {}: {e}", path.display())
        })?;
        Ok(FrameLog {
            file: std::io::BufWriter::new(file),
        })
    }
}

impl egui::Plugin for FrameLog {
    fn debug_name(&self) -> &'static str {
        "aeroservo frame log"
    }

    fn output_hook(&mut self, _ctx: &egui::Context, _output: &mut egui::FullOutput) {
        use std::io::Write;
        let ms = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0.0, |d| d.as_secs_f64() * 1e3);
        // A failed write only loses a measurement; the window goes on.
        let _ = writeln!(self.file, "{ms:.2}").and_then(|()| self.file.flush());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `--frame-log` writes one line per pass, in ms since the Unix epoch, non-decreasing.
    #[test]
    fn the_frame_log_has_a_line_per_frame() {
        let dir = std::env::temp_dir().join(format!("aeroservo-frame-log-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("frames.txt");
        let before = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_secs_f64()
            * 1e3;
        let log = FrameLog::create(&path).unwrap();
        let mut h = egui_kittest::Harness::builder().build_ui(|ui| {
            ui.label("frame");
        });
        h.ctx.add_plugin(log);
        for _ in 0..5 {
            h.step();
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let t: Vec<f64> = text.lines().map(|l| l.parse().unwrap()).collect();
        assert_eq!(t.len(), 5, "{text}");
        assert!(t[0] >= before - 1.0, "{} before {before}", t[0]);
        assert!(t.windows(2).all(|w| w[0] <= w[1]), "{t:?}");
        let _ = std::fs::remove_dir_all(&dir);
        assert!(FrameLog::create(&dir.join("no/such/dir/f.txt")).is_err());
    }
}
