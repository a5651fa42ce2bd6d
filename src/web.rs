//! Browser entry point: runs [`StudioApp`] on a `<canvas>` through eframe's web runner
//! (the glow renderer on WebGL2: the native app renders with wgpu, but in the browser wgpu's
//! shader translator and core would be a fifth of the wasm; see Cargo.toml).
//!
//! `web/index.html` loads the wasm-bindgen glue and calls [`start`] with the canvas id. All
//! models are compiled into the wasm (`core::design::model::SHIPPED_MODELS`), so the page needs no
//! network after it has loaded its own files.
//!
//! The page also gets a small probe object, `window.__aeroservo`, updated every frame:
//! `frames` (passes run so far), `paints` (frames painted so far: egui's frame count, a
//! frame being one or more passes) and `firstFrameMs` (`performance.now()` when the first frame
//! was laid out), `passMs` (the time spent in egui passes so far, `performance.now()` from the
//! pass's input to its output: the app's layout and drawing, not tessellation, the WebGL calls
//! or the rasteriser) and `renderer` (the WebGL renderer's name, when the page can read it).
//! With `?testhooks` in the page URL the probe also turns on egui's
//! AccessKit tree and publishes `widgets`: a JSON list of the labelled widgets with their role,
//! label, value and bounds in CSS pixels relative to the canvas — the browser test finds the
//! k22 slider with it (eframe's web backend does not expose AccessKit to the browser itself).
//! It also publishes `loci`: for each root locus (`rlocus_k22`, …) as last drawn, its data area
//! (`frame`) and its closed-loop pole markers (`markers`, ■), in the same CSS pixels — the test
//! drags a pole with it.

use std::cell::RefCell;

use wasm_bindgen::prelude::*;

use crate::app::views::rlocus;
use crate::app::StudioApp;

thread_local! {
    /// The running app; kept here so that it lives as long as the page.
    static RUNNER: RefCell<Option<eframe::WebRunner>> = const { RefCell::new(None) };
}

/// Name of the probe object on `window`.
const PROBE: &str = "__aeroservo";

/// Starts the studio on the canvas with id `canvas_id`. Resolves once the app is created;
/// rejects with a message if the canvas is missing or the graphics context cannot be made.
#[wasm_bindgen]
pub async fn start(canvas_id: String) -> Result<(), JsValue> {
    // A second call (e.g. a hot reload) would log "already initialised": harmless.
    let _ = eframe::WebLogger::init(log::LevelFilter::Info);

    let window = web_sys::window().ok_or("no window")?;
    let document = window.document().ok_or("no document")?;
    let canvas: web_sys::HtmlCanvasElement = document
        .get_element_by_id(&canvas_id)
        .ok_or_else(|| format!("no element with id {canvas_id:?}"))?
        .dyn_into()
        .map_err(|_| format!("element {canvas_id:?} is not a <canvas>"))?;
    let renderer = claim_webgl2_without_msaa(&canvas);
    let test_hooks = window
        .location()
        .search()
        .is_ok_and(|query| query.contains("testhooks"));

    let runner = eframe::WebRunner::new();
    runner
        .start(
            canvas,
            eframe::WebOptions::default(),
            Box::new(move |cc| {
                if test_hooks {
                    cc.egui_ctx.enable_accesskit();
                }
                cc.egui_ctx.add_plugin(Probe {
                    frames: 0,
                    widgets: test_hooks,
                    pass_started_ms: None,
                    pass_ms: 0.0,
                    renderer: renderer.clone(),
                });
                let app = StudioApp::new(cc);
                Ok(Box::new(match &renderer {
                    Some(name) => app.with_renderer_name(name),
                    None => app,
                }))
            }),
        )
        .await?;
    RUNNER.with(|r| *r.borrow_mut() = Some(runner));
    Ok(())
}

/// Creates the canvas's WebGL2 context without multisampling and without a depth buffer,
/// before eframe asks for it: a canvas keeps the attributes of its first `getContext` call, and
/// eframe asks with none, i.e. WebGL's default `antialias: true` — a multisampled drawing
/// buffer, resolved every frame, that egui does not need (it anti-aliases its own shapes by
/// feathering). On a software rasteriser (Chromium's SwiftShader) the multisampled buffer was
/// most of a frame: dragging k22 at 1400×860 went from ≈ 11 to ≈ 20 frames/s without it (issue
/// #13 point 6). Without WebGL2 nothing is created and eframe falls back as before.
///
/// Returns the renderer's name: `WEBGL_debug_renderer_info`'s unmasked renderer where the
/// browser offers it, else WebGL's own `RENDERER` string.
fn claim_webgl2_without_msaa(canvas: &web_sys::HtmlCanvasElement) -> Option<String> {
    let attributes = js_sys::Object::new();
    set(&attributes, "antialias", &JsValue::FALSE);
    set(&attributes, "depth", &JsValue::FALSE);
    set(&attributes, "stencil", &JsValue::FALSE);
    let gl: JsValue = canvas
        .get_context_with_context_options("webgl2", &attributes)
        .ok()??
        .into();
    let call = |method: &str, arg: &JsValue| -> Option<JsValue> {
        let f: js_sys::Function = js_sys::Reflect::get(&gl, &method.into())
            .ok()?
            .dyn_into()
            .ok()?;
        f.call1(&gl, arg).ok()
    };
    /// `UNMASKED_RENDERER_WEBGL` of `WEBGL_debug_renderer_info`; WebGL's `RENDERER`.
    const UNMASKED_RENDERER: f64 = 37446.0;
    const RENDERER: f64 = 7937.0;
    let debug = call("getExtension", &"WEBGL_debug_renderer_info".into())
        .is_some_and(|ext| ext.is_object());
    let param = if debug { UNMASKED_RENDERER } else { RENDERER };
    call("getParameter", &JsValue::from_f64(param))?.as_string()
}

/// The panic message if the app has panicked (the page shows it instead of a frozen canvas).
#[wasm_bindgen]
pub fn panic_message() -> Option<String> {
    RUNNER.with(|r| {
        r.borrow()
            .as_ref()
            .and_then(|runner| runner.panic_summary())
            .map(|summary| summary.message())
    })
}

/// Publishes frame counts (and, with test hooks, widget bounds) to `window.__aeroservo`.
struct Probe {
    /// Passes run so far.
    frames: u64,
    /// Whether to publish the AccessKit widgets.
    widgets: bool,
    /// `performance.now()` when the current pass began.
    pass_started_ms: Option<f64>,
    /// Time spent in passes so far (ms).
    pass_ms: f64,
    /// The WebGL renderer's name, if the page could read it (published as `renderer`).
    renderer: Option<String>,
}

/// `performance.now()` (ms), if the page has a clock.
fn now_ms() -> Option<f64> {
    web_sys::window()?.performance().map(|p| p.now())
}

impl egui::Plugin for Probe {
    fn debug_name(&self) -> &'static str {
        "aeroservo web probe"
    }

    fn input_hook(&mut self, _ctx: &egui::Context, _input: &mut egui::RawInput) {
        self.pass_started_ms = now_ms();
    }

    fn output_hook(&mut self, ctx: &egui::Context, output: &mut egui::FullOutput) {
        self.frames += 1;
        if let (Some(t0), Some(t1)) = (self.pass_started_ms.take(), now_ms()) {
            self.pass_ms += t1 - t0;
        }
        let Some(window) = web_sys::window() else {
            return;
        };
        let probe = probe_object(&window);
        set(&probe, "frames", &JsValue::from_f64(self.frames as f64));
        set(&probe, "passMs", &JsValue::from_f64(self.pass_ms));
        // Counted at the end of the frame, after this hook: this pass's frame included.
        let paints = ctx.cumulative_frame_nr() + 1;
        set(&probe, "paints", &JsValue::from_f64(paints as f64));
        if self.frames == 1 {
            if let Some(name) = &self.renderer {
                set(&probe, "renderer", &name.into());
            }
            if let Some(ms) = now_ms() {
                set(&probe, "firstFrameMs", &JsValue::from_f64(ms));
            }
        }
        if self.widgets {
            if let Some(update) = &output.platform_output.accesskit_update {
                let css_per_point = f64::from(ctx.pixels_per_point()) / window.device_pixel_ratio();
                set(
                    &probe,
                    "widgets",
                    &widgets_json(update, css_per_point).into(),
                );
            }
            let css_per_point = f64::from(ctx.pixels_per_point()) / window.device_pixel_ratio();
            set(&probe, "loci", &loci_json(ctx, css_per_point).into());
        }
    }
}

/// `window.__aeroservo`, created on first use.
fn probe_object(window: &web_sys::Window) -> js_sys::Object {
    match js_sys::Reflect::get(window, &PROBE.into()) {
        Ok(v) if v.is_object() => v.unchecked_into(),
        _ => {
            let obj = js_sys::Object::new();
            set(window, PROBE, &obj);
            obj
        }
    }
}

fn set(target: &JsValue, key: &str, value: &JsValue) {
    let _ = js_sys::Reflect::set(target, &key.into(), value);
}

/// A node's text: egui puts a text label's text in `value`, other widgets' in `label`.
fn node_text(node: &egui::accesskit::Node) -> Option<&str> {
    node.label().or_else(|| node.value())
}

/// The labelled nodes of an AccessKit update as a JSON list, bounds scaled to CSS pixels.
/// A node without its own text (a slider labelled by the text beside it) takes the text of
/// the nodes that label it.
fn widgets_json(update: &egui::accesskit::TreeUpdate, css_per_point: f64) -> String {
    let by_id: std::collections::HashMap<_, _> = update
        .nodes
        .iter()
        .filter_map(|(id, node)| Some((*id, node_text(node)?)))
        .collect();
    let list: Vec<serde_json::Value> = update
        .nodes
        .iter()
        .filter_map(|(_, node)| {
            let label = match node_text(node) {
                Some(label) => label.to_string(),
                None => {
                    let parts: Vec<&str> = node
                        .labelled_by()
                        .iter()
                        .filter_map(|id| by_id.get(id).copied())
                        .collect();
                    if parts.is_empty() {
                        return None;
                    }
                    parts.join(" ")
                }
            };
            let b = node.bounds()?;
            Some(serde_json::json!({
                "role": format!("{:?}", node.role()),
                "label": label,
                "value": node.numeric_value(),
                "x0": b.x0 * css_per_point,
                "y0": b.y0 * css_per_point,
                "x1": b.x1 * css_per_point,
                "y1": b.y1 * css_per_point,
            }))
        })
        .collect();
    serde_json::Value::Array(list).to_string()
}

/// The root loci as last drawn ([`rlocus::LOCUS_IDS`]), as a JSON object by plot id: the data
/// area (`frame`: `x0`, `y0`, `x1`, `y1`) and the closed-loop pole markers (`markers`: `x`,
/// `y`), in CSS pixels relative to the canvas. A locus not drawn yet (another view shown) has
/// no entry.
fn loci_json(ctx: &egui::Context, css_per_point: f64) -> String {
    let px = |v: f32| f64::from(v) * css_per_point;
    let loci: serde_json::Map<String, serde_json::Value> = rlocus::LOCUS_IDS
        .iter()
        .filter_map(|id| {
            let frame = rlocus::drawn_frame(ctx, id)?;
            let markers: Vec<serde_json::Value> = rlocus::drawn_markers(ctx, id)
                .iter()
                .map(|m| serde_json::json!({ "x": px(m.x), "y": px(m.y) }))
                .collect();
            let locus = serde_json::json!({
                "frame": {
                    "x0": px(frame.min.x),
                    "y0": px(frame.min.y),
                    "x1": px(frame.max.x),
                    "y1": px(frame.max.y),
                },
                "markers": markers,
            });
            Some(((*id).to_string(), locus))
        })
        .collect();
    serde_json::Value::Object(loci).to_string()
}
