//! Background computation: the core [`Pipeline`] runs off the UI thread natively (one worker
//! thread that owns the pipeline, fed by a channel; rapid slider changes coalesce to the
//! newest request), and synchronously on the web (it takes milliseconds; a request waits for
//! the next frame, so the frame that asked, the very first one included, is painted before
//! the computation runs). The worker keeps one pipeline for the session, so a slider move
//! recomputes only the stages that slider feeds ([`Pipeline::update`]).

use std::sync::mpsc::{Receiver, Sender};
use std::sync::{Arc, Mutex};

use crate::core::design::model::Model;
use crate::core::design::pipeline::{DesignInputs, Pipeline, Studio};
use crate::report::Report;

/// Everything the views draw, computed once per change (no computation while drawing).
#[derive(Clone, Debug)]
pub struct Computed {
    /// The full pipeline result.
    pub studio: Studio,
    /// The text report (Tables 2–3, modes, ψ, τ_max, Eqs. 33/37/38/42 beside the paper).
    pub report_text: String,
    /// The design map drawn by [`crate::app::views::ViewKind::Map`] (not computed here: the
    /// Map tab computes its own, `snapshot --view map` one synchronously).
    pub map: Option<Arc<crate::app::map_view::MapFigure>>,
}

/// One computation request.
#[derive(Clone, Debug)]
pub struct Job {
    /// Increasing request number.
    pub id: u64,
    /// The model.
    pub model: Arc<Model>,
    /// The inputs.
    pub inputs: DesignInputs,
}

/// A finished computation.
#[derive(Debug)]
pub struct Done {
    /// The request number it answers.
    pub id: u64,
    /// The result, or the error message to show.
    pub result: Result<Arc<Computed>, String>,
    /// Wall time of the computation (ms).
    pub elapsed_ms: f64,
}

/// Runs a fresh pipeline and builds the report text (see [`compute_with`]).
pub fn compute(model: &Model, inputs: &DesignInputs) -> Result<Computed, String> {
    compute_with(&mut Pipeline::default(), model, inputs)
}

/// Updates `pipeline` and builds the report text, turning errors (and panics) into messages.
/// After a panic the pipeline starts afresh.
pub fn compute_with(
    pipeline: &mut Pipeline,
    model: &Model,
    inputs: &DesignInputs,
) -> Result<Computed, String> {
    let work = |pipeline: &mut Pipeline| -> Result<Computed, String> {
        let design = pipeline.update(model, inputs).map_err(|e| e.to_string())?;
        // The bundled fonts (`app::fonts`) have every glyph the report prints.
        let report_text = Report::new(design.clone()).to_text();
        let studio = Studio::new(design).map_err(|e| e.to_string())?;
        Ok(Computed {
            studio,
            report_text,
            map: None,
        })
    };
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(pipeline))) {
        Ok(r) => r,
        Err(_) => {
            *pipeline = Pipeline::default();
            Err("internal error while computing this design (kept the last good one)".into())
        }
    }
}

fn timed(pipeline: &mut Pipeline, job: &Job) -> Done {
    let t0 = web_time_now();
    let result = compute_with(pipeline, &job.model, &job.inputs).map(Arc::new);
    Done {
        id: job.id,
        result,
        elapsed_ms: elapsed_ms(t0),
    }
}

#[cfg(not(target_arch = "wasm32"))]
type Instant = std::time::Instant;
#[cfg(not(target_arch = "wasm32"))]
fn web_time_now() -> Instant {
    std::time::Instant::now()
}
#[cfg(not(target_arch = "wasm32"))]
fn elapsed_ms(t0: Instant) -> f64 {
    t0.elapsed().as_secs_f64() * 1e3
}
/// On the web: `performance.now()` in ms (NaN without it: the status line then shows "done").
#[cfg(target_arch = "wasm32")]
type Instant = f64;
#[cfg(target_arch = "wasm32")]
fn web_time_now() -> Instant {
    web_sys::window()
        .and_then(|w| w.performance())
        .map_or(f64::NAN, |p| p.now())
}
#[cfg(target_arch = "wasm32")]
fn elapsed_ms(t0: Instant) -> f64 {
    web_time_now() - t0
}

/// The computation service.
pub struct Worker {
    /// Where requests go (native background mode).
    tx: Option<Sender<Job>>,
    /// Where results come from.
    rx: Receiver<Done>,
    /// Results produced synchronously (web, or synchronous mode).
    sync_tx: Sender<Done>,
    /// The pipeline of synchronous computations (the thread owns its own).
    sync_pipeline: Mutex<Pipeline>,
    /// wasm32: the newest request and the egui pass it came in, computed by [`Self::poll`]
    /// in a later pass (with no context to count passes, at once).
    #[cfg(target_arch = "wasm32")]
    deferred: Mutex<Option<(Job, u64)>>,
    /// wasm32: the context whose passes are counted (and asked to repaint for a deferred job).
    #[cfg(target_arch = "wasm32")]
    repaint: Option<egui::Context>,
    /// How long the last synchronous computation took (ms; infinite before the first).
    last_sync_ms: Mutex<f64>,
}

/// wasm32: a request is computed in the pass that makes it when the previous computation
/// took less than this (ms); a slower one is deferred to the next pass, so that the pass
/// that moved the slider is painted first.
pub const INLINE_COMPUTE_MS: f64 = 40.0;

impl Worker {
    /// A worker. `background` runs a thread (ignored on wasm32, which computes in place);
    /// `repaint` is asked to repaint when a result is ready.
    pub fn new(background: bool, repaint: Option<egui::Context>) -> Self {
        let (done_tx, done_rx) = std::sync::mpsc::channel::<Done>();
        #[cfg(target_arch = "wasm32")]
        let repaint_web = repaint.clone();
        let tx = if background && cfg!(not(target_arch = "wasm32")) {
            let (job_tx, job_rx) = std::sync::mpsc::channel::<Job>();
            let out = done_tx.clone();
            let spawned = std::thread::Builder::new()
                .name("aeroservo-compute".into())
                .spawn(move || {
                    let mut pipeline = Pipeline::default();
                    while let Ok(mut job) = job_rx.recv() {
                        // Coalesce: only the newest request matters.
                        while let Ok(newer) = job_rx.try_recv() {
                            job = newer;
                        }
                        if out.send(timed(&mut pipeline, &job)).is_err() {
                            break;
                        }
                        if let Some(ctx) = &repaint {
                            ctx.request_repaint();
                        }
                    }
                });
            spawned.ok().map(|_| job_tx)
        } else {
            None
        };
        Worker {
            tx,
            rx: done_rx,
            sync_tx: done_tx,
            sync_pipeline: Mutex::new(Pipeline::default()),
            #[cfg(target_arch = "wasm32")]
            deferred: Mutex::new(None),
            #[cfg(target_arch = "wasm32")]
            repaint: repaint_web,
            last_sync_ms: Mutex::new(f64::INFINITY),
        }
    }

    /// Submits a request (computes it right away when there is no thread).
    pub fn submit(&self, job: Job) {
        let job = match &self.tx {
            Some(tx) => match tx.send(job) {
                Ok(()) => return,
                Err(e) => e.0,
            },
            None => job,
        };
        #[cfg(target_arch = "wasm32")]
        if let Some(ctx) = self
            .repaint
            .as_ref()
            .filter(|_| self.last_sync_ms() >= INLINE_COMPUTE_MS)
        {
            let pass = ctx.cumulative_pass_nr();
            *self
                .deferred
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner) = Some((job, pass));
            ctx.request_repaint();
            return;
        }
        self.compute_now(&job);
    }

    fn compute_now(&self, job: &Job) {
        let mut pipeline = self
            .sync_pipeline
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let done = timed(&mut pipeline, job);
        *self
            .last_sync_ms
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner) = done.elapsed_ms;
        let _ = self.sync_tx.send(done);
    }

    /// How long the last synchronous computation took (ms; infinite before the first, and
    /// where the browser has no clock).
    #[cfg(target_arch = "wasm32")]
    fn last_sync_ms(&self) -> f64 {
        let ms = *self
            .last_sync_ms
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if ms.is_nan() {
            f64::INFINITY
        } else {
            ms
        }
    }

    /// The newest finished result, if any arrived since the last call.
    pub fn poll(&self) -> Option<Done> {
        #[cfg(target_arch = "wasm32")]
        if let Some(ctx) = self
            .repaint
            .as_ref()
            .filter(|_| self.last_sync_ms() >= INLINE_COMPUTE_MS)
        {
            let pass = ctx.cumulative_pass_nr();
            let mut deferred = self
                .deferred
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            if deferred.as_ref().is_some_and(|(_, asked)| *asked < pass) {
                if let Some((job, _)) = deferred.take() {
                    drop(deferred);
                    self.compute_now(&job);
                }
            }
        }
        let mut last = None;
        while let Ok(d) = self.rx.try_recv() {
            last = Some(d);
        }
        last
    }
}
