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
    eframe::run_native(
        "aeroservo",
        options,
        Box::new(move |cc| {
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
