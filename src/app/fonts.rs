//! The bundled fonts: subsets of DejaVu Sans and DejaVu Sans Mono (assets/fonts/, Bitstream
//! Vera licence with the DejaVu changes in the public domain, see
//! assets/fonts/LICENSE-DejaVu.txt; made by assets/fonts/subset.sh with fontTools'
//! `pyftsubset`). They carry the Greek and mathematical glyphs the views print (ρ ζ ω σ τ δ ψ,
//! ′, ⁻¹ and the other superscripts, →, ○, ×, −, ±, ≈, ≤, ∞, ᵀ) that egui's default fonts
//! lack, and they are put first in egui's proportional and monospace families through
//! [`egui::FontDefinitions`], natively, in the snapshots and in the browser alike. Natively
//! egui's own fonts stay as fallbacks (emoji, scripts beyond the subset); the browser build
//! leaves them out (egui's `default_fonts` feature is native-only in Cargo.toml: ≈1.4 MB, a
//! quarter of the gzipped wasm), so there a character outside the subset shows as a box.

use std::sync::Arc;

use egui::{FontData, FontDefinitions, FontFamily};

/// DejaVu Sans (subset).
pub const SANS_TTF: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans-subset.ttf");
/// DejaVu Sans Mono (subset).
pub const MONO_TTF: &[u8] = include_bytes!("../../assets/fonts/DejaVuSansMono-subset.ttf");

/// The font family holding DejaVu Sans alone (no fallback): what the glyph-coverage test asks.
pub const SANS_ONLY: &str = "DejaVu Sans only";

/// egui's default fonts (natively; none in the browser) with the bundled DejaVu fonts first.
pub fn definitions() -> FontDefinitions {
    let mut f = FontDefinitions::default();
    f.font_data.insert(
        "DejaVu Sans".into(),
        Arc::new(FontData::from_static(SANS_TTF)),
    );
    f.font_data.insert(
        "DejaVu Sans Mono".into(),
        Arc::new(FontData::from_static(MONO_TTF)),
    );
    let prop = f.families.entry(FontFamily::Proportional).or_default();
    prop.insert(0, "DejaVu Sans".into());
    let mono = f.families.entry(FontFamily::Monospace).or_default();
    mono.insert(0, "DejaVu Sans Mono".into());
    mono.push("DejaVu Sans".into());
    f.families.insert(
        FontFamily::Name(SANS_ONLY.into()),
        vec!["DejaVu Sans".into()],
    );
    f
}

/// Installs [`definitions`] in `ctx` once (later calls do nothing).
pub fn install(ctx: &egui::Context) {
    let id = egui::Id::unique("aeroservo-fonts-installed");
    if ctx.data(|d| d.get_temp::<bool>(id)).unwrap_or(false) {
        return;
    }
    ctx.set_fonts(definitions());
    ctx.data_mut(|d| d.insert_temp(id, true));
}
