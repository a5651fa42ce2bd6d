//! The design-map sweep on the GPU (WGSL compute, `f32`): the twin of
//! [`crate::core::design::map`]'s CPU path, for the classical and the model-following designs.
//!
//! The CPU precomputes, in `f64`, everything that depends on the plant only
//! ([`ClassicalMapData`]): the table of `G(jω_k)` and `det G(jω_k)` on the log grid and the
//! modal form `G(s) = D + Σ R_k/(s − λ_k)` with `det G = g_ψ·Π(s − z)/Π(s − λ)`. These are
//! uploaded as `f32`; `shaders/map_classical.wgsl` then runs two kinds of passes:
//!
//! 1. `main`, one invocation per grid point: the frequency sweep of
//!    `σ_min[I + L⁻¹] = |1 + tr L + det L| / σ_max[L + det(L)·I]` (scaled closed-form 2×2
//!    singular value, Smith's complex division), the grid minima of the τ bound and of σ, and
//!    their golden-section refinement in ln ω on the modal form (O(n) per evaluation);
//! 2. `aberth`, one invocation per grid point and closed-loop pole, one dispatch per Jacobi
//!    sweep (ping-pong root buffers): the Aberth–Ehrlich iteration on
//!    `det(sI − A)·det(I + K·G(s))` through the modal form, O(n) per root and sweep — the twin
//!    of [`crate::core::design::map::modal_aberth`]. As on the CPU, the grid's anchors start
//!    from the eigenvalues at the central anchor and every point from its nearest anchor
//!    ([`AnchorPlan`]); the host reads the roots back, polishes in `f64` the points whose
//!    `f32` roots are uncertain ([`f32_roots_uncertain`]: not converged, within 10⁻³ of the
//!    imaginary axis, or nearly real), and judges stability and the modes from them exactly as
//!    the CPU path does.
//!
//! No polynomial of degree n is formed, so the classical path takes plants of up to
//! [`MAX_CLASSICAL_STATES`] states with any feedthrough `D` (the `main` pass's refinement
//! evaluates the modal form ~210 times per point: 210·n back-edges within lavapipe's budget).
//!
//! The model-following map (ρ × q_ltr) uses [`MfMapData`]: the LQR gain `K_x` per ρ and the
//! Kalman gain `L_q` per q are solved on the CPU in `f64`, with the table of `G(jω_k)`, the
//! modal form of `G` and, per ρ, the modal form of the compensator's loop part
//! ([`crate::core::design::map::MfModal`]: `A − B·K_x = VΛV⁻¹`, the columns of
//! `[K_x; C_y]·V`); per batch of points the host forms `V⁻¹·L_q` (O(n²) per point) and
//! uploads it. Per point and frequency the shader evaluates the LTR compensator through the
//! matrix inversion lemma, `K = T·(I + P)⁻¹` with `[T; P] = [K_x; C_y]·(jωI − A + B·K_x)⁻¹L_q`
//! in modal form (O(n), no n×n solve; a direct solve with `jωI − A_k` cancels terms of order
//! `|L_q| ~ q` and lost ~1.5e-3 in τ_max at q = 10⁴ in `f32`), then forms `L = K·G` and σ as
//! the classical shader does. Stability (state-feedback ∪ observer poles) and the modes stay on
//! the CPU. Lavapipe (Mesa's gallivm) stops every loop of an invocation after 65 535 loop
//! back-edges in total (`LP_MAX_TGSI_LOOP_ITERATIONS`, one limiter shared by all loops), so
//! the work is split into three passes (entry points of `shaders/map_mf.wgsl`, one bind group,
//! one submission per batch of points):
//!
//! 1. `sweep`: one invocation per (point, chunk of 16 frequencies) writes σ at each grid
//!    frequency to a storage buffer (16·(n + 1) back-edges);
//! 2. `candidates`: one invocation per point forms the τ bound from σ and keeps the best three
//!    grid local minima of the τ bound and of σ (one back-edge per frequency, hence
//!    [`MAX_MF_FREQ`]);
//! 3. `refine`: one invocation per (point, objective, candidate) runs the golden-section
//!    refinement (35 evaluations, 35·(n + n_poles) back-edges);
//!
//! and the host takes the best refined candidate per objective. The shader header derives
//! these counts. Maps whose σ table would exceed 64 MiB run in batches of points. On lavapipe
//! the path agrees with the CPU path: τ_max within 1e-3 relative (measured ≤ 6e-7 over the
//! test grids, 7e-7 over the CLI's default 64×64 grid), identical stability flags. On
//! lavapipe it is slower than the CPU path (the README's Performance section has the
//! measurements), so the CLI runs it only with `--gpu`.
//!
//! Both pipelines share the loop-free helpers of `shaders/map_common.wgsl` (complex
//! arithmetic, the 2×2 singular value, asin, the τ bound, the candidate list), prepended to
//! each source ([`SHADERS`]).
#![cfg(not(target_arch = "wasm32"))]

use std::time::Duration;

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::device::{pop_validation, read_mapped, GpuContext, GpuError};
use crate::core::design::classical::hurwitz;
use crate::core::design::map::{
    f32_roots_uncertain, finish_point, AnchorPlan, ClassicalMapData, DesignMap, MapDesign,
    MapError, MapGain, MapPoint, MapProgress, MapSpec, MfMapData, ANCHOR_SWEEPS, POINT_SWEEPS,
};
use crate::core::design::model::Model;
use crate::core::design::plant::PlantAnalysis;
use crate::core::lti::linalg::{clean_conjugates, C64};

/// WGSL prelude shared by the map shaders (`shaders/map_common.wgsl`: complex arithmetic,
/// the 2×2 singular value, asin, the τ bound, the candidate list); prepended to the pipelines
/// that use it.
pub const MAP_COMMON_WGSL: &str = include_str!("../../shaders/map_common.wgsl");

/// WGSL source of the classical map pipeline (`map_common.wgsl` + `map_classical.wgsl`).
pub const MAP_CLASSICAL_WGSL: &str = concat!(
    include_str!("../../shaders/map_common.wgsl"),
    include_str!("../../shaders/map_classical.wgsl")
);

/// WGSL source of the model-following map pipelines (`map_common.wgsl` + `map_mf.wgsl`,
/// entry points `sweep`, `candidates`, `refine`).
pub const MAP_MF_WGSL: &str = concat!(
    include_str!("../../shaders/map_common.wgsl"),
    include_str!("../../shaders/map_mf.wgsl")
);

/// Every shader module the crate compiles, as `(name, complete source)`: each file under
/// `shaders/` is part of at least one of them (the naga validation test checks both).
pub const SHADERS: &[(&str, &str)] = &[
    ("map_classical.wgsl", MAP_CLASSICAL_WGSL),
    ("map_mf.wgsl", MAP_MF_WGSL),
];

/// Most plant states the classical shader handles: its `main` pass evaluates the modal form
/// (one loop over the poles) about 6·35 times per point besides the frequency sweep, within
/// lavapipe's budget of 65 535 loop back-edges per invocation (see below).
pub const MAX_CLASSICAL_STATES: usize = 256;

/// Most plant states the model-following shader handles (its `refine` pass takes
/// 35·(n + n_poles) loop back-edges per invocation, within lavapipe's budget).
pub const MAX_MF_STATES: usize = 256;

/// Most frequencies the model-following GPU path handles (its `candidates` pass loops once
/// per frequency within lavapipe's per-invocation loop budget, see the module docs).
pub const MAX_MF_FREQ: usize = 16_384;

/// Frequencies per `sweep` invocation (`CHUNK` in `map_mf.wgsl`).
const MF_CHUNK: usize = 16;

/// Candidate slots per grid point of the model-following passes (3 per objective).
const MF_SLOTS: usize = 6;

/// Largest σ table (bytes) of one model-following batch; bigger maps run in batches.
const MF_SIGMA_BYTES: u64 = 64 << 20;

/// Largest root buffer (bytes) of one batch of the classical `aberth` passes.
const ROOT_BYTES: u64 = 64 << 20;

const WORKGROUP: u32 = 64;
const GPU_TIMEOUT: Duration = Duration::from_secs(600);

/// Errors of the GPU map path.
#[derive(Debug, thiserror::Error)]
pub enum GpuMapError {
    /// The GPU could not be acquired or failed.
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// The map request or the CPU-side precomputation failed.
    #[error(transparent)]
    Map(#[from] MapError),
    /// The request is valid but this path cannot run it (use the CPU path).
    #[error("the GPU map path cannot run this request: {0}")]
    Unsupported(String),
}

/// Mirror of the shader's `Params` (uniform, 80 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Params {
    /// x axis count.
    pub nx: u32,
    /// y axis count.
    pub ny: u32,
    /// Frequencies.
    pub n_freq: u32,
    /// Plant poles (modal form).
    pub n_poles: u32,
    /// Gain on x (0 k22, 1 kcf, 2 k11).
    pub x_gain: u32,
    /// Gain on y.
    pub y_gain: u32,
    /// Zeros of ψ_G.
    pub n_zeros: u32,
    /// Points of this `aberth` dispatch.
    pub count: u32,
    /// Fixed k22.
    pub k22: f32,
    /// Fixed kcf.
    pub kcf: f32,
    /// Fixed k11.
    pub k11: f32,
    /// Gain of ψ_G.
    pub psi_gain: f32,
    /// Feedthrough D (row-major).
    pub d: [f32; 4],
    /// Invocations per dispatch row.
    pub stride: u32,
    /// 1e-8 × the largest |λ| (scale floor of the Aberth convergence test).
    pub tiny: f32,
    /// Padding to 16 bytes.
    pub pad: [u32; 2],
}

/// Mirror of `map_mf.wgsl`'s `Params` (uniform, 64 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct MfParams {
    /// x axis count.
    pub nx: u32,
    /// y axis count.
    pub ny: u32,
    /// Frequencies.
    pub n_freq: u32,
    /// Plant poles (modal form of G).
    pub n_poles: u32,
    /// Plant states.
    pub n: u32,
    /// 1 when ρ is the x axis.
    pub rho_is_x: u32,
    /// First grid point of this batch (row-major, x fastest).
    pub first: u32,
    /// Grid points in this batch.
    pub count: u32,
    /// Frequency chunks per point (`ceil(n_freq / CHUNK)`).
    pub n_chunks: u32,
    /// Padding to 16 bytes.
    pub pad: [u32; 3],
    /// Feedthrough D of G (row-major).
    pub d: [f32; 4],
}

/// Mirror of `map_mf.wgsl`'s `Mode` (40 bytes): λⱼ of `A − B·K_x` and column j of
/// `[K_x; C_y]·V`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct MfMode {
    /// λⱼ.
    pub lambda: [f32; 2],
    /// `(K_x V)₀ⱼ, (K_x V)₁ⱼ, (C_y V)₀ⱼ, (C_y V)₁ⱼ`.
    pub u: [[f32; 2]; 4],
}

/// Mirror of `map_mf.wgsl`'s `Candidate` (8 bytes): a grid local minimum.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct MfCandidate {
    /// Value (≥ 1e38: empty slot).
    pub v: f32,
    /// Frequency index.
    pub k: u32,
}

/// Mirror of one entry of `map_mf.wgsl`'s `refined` (8 bytes): a refined minimum.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct MfRefined {
    /// Its frequency (rad/s).
    pub omega: f32,
    /// The minimum (≥ 1e38: none).
    pub value: f32,
}

/// Mirror of `FreqSample` (48 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct FreqSample {
    /// G(jω), row-major, each (re, im).
    pub g: [[f32; 2]; 4],
    /// det G(jω).
    pub det_g: [f32; 2],
    /// (ω, ln ω).
    pub omega: [f32; 2],
}

/// Mirror of `Pole` (40 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Pole {
    /// λ.
    pub lambda: [f32; 2],
    /// Residue R (row-major).
    pub r: [[f32; 2]; 4],
}

/// Mirror of `PointOut` (16 bytes): the refined minima of one point.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct PointOut {
    /// Minimum of the τ bound (< 0: none; the host applies the stability).
    pub tau: f32,
    /// Its frequency.
    pub tau_w: f32,
    /// σ_min (≥ 1e38: ∞).
    pub sigma: f32,
    /// Its frequency.
    pub sigma_w: f32,
}

/// One root of one point in the `aberth` passes (16 bytes): `(re, im, |last correction|,
/// state)`, state 1 converged, −1 failed, 0 still iterating.
pub type RootState = [f32; 4];

fn c32(z: nalgebra::Complex<f64>) -> [f32; 2] {
    [z.re as f32, z.im as f32]
}

fn gain_id(g: MapGain) -> Result<u32, GpuMapError> {
    match g {
        MapGain::K22 => Ok(0),
        MapGain::Kcf => Ok(1),
        MapGain::K11 => Ok(2),
        _ => Err(GpuMapError::Unsupported(
            "only the classical gains run on the GPU".into(),
        )),
    }
}

/// The classical pipelines (entry points `main` and `aberth` of `MAP_CLASSICAL_WGSL`) on one
/// bind group layout: 0 params (uniform), 1..=5 freq, poles, zeros, axes, point_ids
/// (read-only storage), 6 roots_in (read-only), 7 out and 8 roots_out (read-write).
struct ClassicalPipelines {
    layout: wgpu::BindGroupLayout,
    sweep: wgpu::ComputePipeline,
    aberth: wgpu::ComputePipeline,
}

/// The three model-following pipelines (entry points of `MAP_MF_WGSL`) on one bind group
/// layout: 0 params (uniform), 1..=4 freq, poles, modes, pair_w (read-only storage),
/// 5..=7 sigma, cands, refined (read-write storage).
struct MfPipelines {
    layout: wgpu::BindGroupLayout,
    sweep: wgpu::ComputePipeline,
    candidates: wgpu::ComputePipeline,
    refine: wgpu::ComputePipeline,
}

/// The compiled map pipelines (classical and model following) on one device.
pub struct GpuMapper {
    classical: ClassicalPipelines,
    mf: MfPipelines,
}

impl std::fmt::Debug for GpuMapper {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuMapper").finish_non_exhaustive()
    }
}

fn storage(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// Bind group layout: 0 uniform, `1..=n_in` read-only storage, then `n_rw` read-write
/// storage buffers.
fn bind_layout(device: &wgpu::Device, label: &str, n_in: u32, n_rw: u32) -> wgpu::BindGroupLayout {
    let mut entries = vec![wgpu::BindGroupLayoutEntry {
        binding: 0,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }];
    for b in 1..=n_in {
        entries.push(storage(b, true));
    }
    for b in 0..n_rw {
        entries.push(storage(n_in + 1 + b, false));
    }
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &entries,
    })
}

fn compute_pipeline(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    module: &wgpu::ShaderModule,
    entry: &str,
) -> wgpu::ComputePipeline {
    let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(layout)],
        immediate_size: 0,
    });
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: Some(&pl),
        module,
        entry_point: Some(entry),
        compilation_options: Default::default(),
        cache: None,
    })
}

fn shader_module(device: &wgpu::Device, label: &str, source: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    })
}

fn init_buffer(device: &wgpu::Device, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("map input"),
        contents,
        usage,
    })
}

fn plain_buffer(
    device: &wgpu::Device,
    label: &str,
    size: wgpu::BufferAddress,
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage,
        mapped_at_creation: false,
    })
}

fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    buffers: &[&wgpu::Buffer],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .enumerate()
        .map(|(i, b)| wgpu::BindGroupEntry {
            binding: i as u32,
            resource: b.as_entire_binding(),
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("map bind group"),
        layout,
        entries: &entries,
    })
}

/// One compute pass dispatching `pipeline` over `invocations` invocations.
fn dispatch(
    gpu: &GpuContext,
    enc: &mut wgpu::CommandEncoder,
    pipeline: &wgpu::ComputePipeline,
    bind: &wgpu::BindGroup,
    invocations: usize,
) {
    let (gx, gy) = dispatch_dims(gpu, invocations);
    let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some("map pass"),
        timestamp_writes: None,
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, bind, &[]);
    pass.dispatch_workgroups(gx, gy, 1);
}

/// Waits for `submission` and reads the first `size` bytes of the mappable `b_read`.
fn read_back<T: Pod>(
    gpu: &GpuContext,
    b_read: &wgpu::Buffer,
    size: wgpu::BufferAddress,
    submission: wgpu::SubmissionIndex,
) -> Result<Vec<T>, GpuMapError> {
    Ok(read_mapped(
        &gpu.device,
        b_read,
        Some(size),
        submission,
        GPU_TIMEOUT,
        |bytes| bytemuck::pod_collect_to_vec(bytes),
    )?)
}

/// The inputs of a classical GPU run, uploaded once.
struct ClassicalInputs<'a> {
    params: Params,
    freq: &'a [FreqSample],
    poles: &'a [Pole],
    zeros: &'a [[f32; 2]],
    axes: &'a [f32],
}

/// The buffers of a classical GPU run: the uploaded inputs, the σ/τ output of the `main`
/// pass, and the point list and ping-pong root buffers of the `aberth` passes (`batch`
/// points each).
struct ClassicalBuffers {
    params: wgpu::Buffer,
    ids: wgpu::Buffer,
    roots: [wgpu::Buffer; 2],
    out: wgpu::Buffer,
    read: wgpu::Buffer,
    /// Bind groups reading roots[0] (writing roots[1]) and reading roots[1].
    bind: [wgpu::BindGroup; 2],
    batch: usize,
}

impl ClassicalPipelines {
    fn new(gpu: &GpuContext) -> Result<Self, GpuMapError> {
        let device = &gpu.device;
        let label = "map_classical.wgsl";
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = shader_module(device, label, MAP_CLASSICAL_WGSL);
        let layout = bind_layout(device, label, 6, 2);
        let [sweep, aberth] = ["main", "aberth"]
            .map(|entry| compute_pipeline(device, label, &layout, &module, entry));
        pop_validation(scope)?;
        Ok(ClassicalPipelines {
            layout,
            sweep,
            aberth,
        })
    }

    /// Uploads the inputs and allocates the buffers for `total` grid points of `n` roots, the
    /// root passes in batches of at most `max_root_bytes` of roots.
    fn buffers(
        &self,
        gpu: &GpuContext,
        inputs: &ClassicalInputs,
        total: usize,
        n: usize,
        max_root_bytes: u64,
    ) -> Result<ClassicalBuffers, GpuMapError> {
        let device = &gpu.device;
        let limits = device.limits();
        let cap = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let out_size = (total * std::mem::size_of::<PointOut>()) as u64;
        if out_size > cap {
            return Err(GpuMapError::Unsupported(format!(
                "{total} grid points need {out_size} bytes of GPU output, the adapter binds at \
                 most {cap} bytes"
            )));
        }
        let tables: [&[u8]; 4] = [
            bytemuck::cast_slice(inputs.freq),
            bytemuck::cast_slice(inputs.poles),
            bytemuck::cast_slice(inputs.zeros),
            bytemuck::cast_slice(inputs.axes),
        ];
        for bytes in tables {
            if bytes.len() as u64 > cap {
                return Err(GpuMapError::Unsupported(format!(
                    "an input table of {} bytes exceeds the adapter's {cap}-byte storage binding",
                    bytes.len()
                )));
            }
        }
        let per_point = (n * std::mem::size_of::<RootState>()) as u64;
        let batch = usize::try_from(cap.min(max_root_bytes) / per_point)
            .unwrap_or(usize::MAX)
            .clamp(1, total.max(1));
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let params = init_buffer(
            device,
            bytemuck::bytes_of(&inputs.params),
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let ins = tables.map(|b| init_buffer(device, b, wgpu::BufferUsages::STORAGE));
        let rw = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
        let ids = plain_buffer(device, "map ids", (batch * 4) as u64, rw);
        let root_size = batch as u64 * per_point;
        let roots = [0, 1].map(|_| {
            plain_buffer(
                device,
                "map roots",
                root_size,
                rw | wgpu::BufferUsages::COPY_SRC,
            )
        });
        let out = plain_buffer(
            device,
            "map out",
            out_size,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        );
        let read = plain_buffer(
            device,
            "map readback",
            out_size.max(root_size),
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        let bind = [0, 1].map(|k| {
            bind_group(
                device,
                &self.layout,
                &[
                    &params,
                    &ins[0],
                    &ins[1],
                    &ins[2],
                    &ins[3],
                    &ids,
                    &roots[k],
                    &out,
                    &roots[1 - k],
                ],
            )
        });
        pop_validation(scope)?;
        Ok(ClassicalBuffers {
            params,
            ids,
            roots,
            out,
            read,
            bind,
            batch,
        })
    }

    /// The `main` pass: the refined σ and τ-bound minima of all `total` points.
    fn minima(
        &self,
        gpu: &GpuContext,
        b: &ClassicalBuffers,
        total: usize,
    ) -> Result<Vec<PointOut>, GpuMapError> {
        let device = &gpu.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("map_classical minima"),
        });
        dispatch(gpu, &mut enc, &self.sweep, &b.bind[0], total);
        let size = (total * std::mem::size_of::<PointOut>()) as u64;
        enc.copy_buffer_to_buffer(&b.out, 0, &b.read, 0, size);
        let submission = gpu.queue.submit([enc.finish()]);
        pop_validation(scope)?;
        read_back(gpu, &b.read, size, submission)
    }

    /// The `aberth` passes: the roots of the grid points `ids` (`n` each) from
    /// `guess(p)` (the guess of `ids[p]`), `sweeps` Jacobi sweeps, in batches; `consume(first,
    /// states)` receives each batch's final root states (`n` per point, in `ids` order from
    /// `ids[first]`).
    #[allow(clippy::too_many_arguments)]
    fn roots<'g>(
        &self,
        gpu: &GpuContext,
        b: &ClassicalBuffers,
        params: Params,
        ids: &[u32],
        n: usize,
        guess: impl Fn(usize) -> &'g [C64],
        sweeps: usize,
        mut consume: impl FnMut(usize, &[RootState]) -> Result<(), GpuMapError>,
    ) -> Result<(), GpuMapError> {
        let device = &gpu.device;
        for first in (0..ids.len()).step_by(b.batch) {
            let count = b.batch.min(ids.len() - first);
            let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
            let p = Params {
                count: count as u32,
                ..params
            };
            gpu.queue.write_buffer(&b.params, 0, bytemuck::bytes_of(&p));
            gpu.queue
                .write_buffer(&b.ids, 0, bytemuck::cast_slice(&ids[first..first + count]));
            let init: Vec<RootState> = (first..first + count)
                .flat_map(|q| {
                    let g = guess(q);
                    (0..n).map(move |i| {
                        let z = g.get(i).copied().unwrap_or_default();
                        [z.re as f32, z.im as f32, f32::MAX, 0.0]
                    })
                })
                .collect();
            gpu.queue
                .write_buffer(&b.roots[0], 0, bytemuck::cast_slice(&init));
            let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("map_classical aberth"),
            });
            for k in 0..sweeps {
                dispatch(gpu, &mut enc, &self.aberth, &b.bind[k % 2], count * n);
            }
            let size = (count * n * std::mem::size_of::<RootState>()) as u64;
            enc.copy_buffer_to_buffer(&b.roots[sweeps % 2], 0, &b.read, 0, size);
            let submission = gpu.queue.submit([enc.finish()]);
            pop_validation(scope)?;
            let states: Vec<RootState> = read_back(gpu, &b.read, size, submission)?;
            consume(first, &states)?;
        }
        Ok(())
    }
}

impl MfPipelines {
    fn new(gpu: &GpuContext) -> Result<Self, GpuMapError> {
        let device = &gpu.device;
        let label = "map_mf.wgsl";
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = shader_module(device, label, MAP_MF_WGSL);
        let layout = bind_layout(device, label, 4, 3);
        let [sweep, candidates, refine] = ["sweep", "candidates", "refine"]
            .map(|entry| compute_pipeline(device, label, &layout, &module, entry));
        pop_validation(scope)?;
        Ok(MfPipelines {
            layout,
            sweep,
            candidates,
            refine,
        })
    }

    /// Runs the three passes over the `total` grid points of `params` (in batches whose σ
    /// table fits one storage buffer and `max_sigma_bytes`) and reads back the [`MF_SLOTS`]
    /// refined candidates of every point.
    #[allow(clippy::too_many_arguments)]
    fn run(
        &self,
        gpu: &GpuContext,
        params: MfParams,
        inputs: [&[u8]; 3],
        pair_w: impl Fn(usize, usize) -> Vec<[f32; 4]>,
        total: usize,
        max_sigma_bytes: u64,
        progress: Option<&MapProgress>,
    ) -> Result<Vec<MfRefined>, GpuMapError> {
        let device = &gpu.device;
        let n_freq = params.n_freq as usize;
        let n_chunks = n_freq.div_ceil(MF_CHUNK);
        let limits = device.limits();
        let cap = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size)
            .min(max_sigma_bytes);
        let slot_bytes = (MF_SLOTS * std::mem::size_of::<MfRefined>()) as u64;
        let pair_bytes = (params.n as usize * 16) as u64;
        let per_point = ((n_freq * 4) as u64).max(slot_bytes).max(pair_bytes);
        let batch = usize::try_from(cap / per_point)
            .unwrap_or(usize::MAX)
            .clamp(1, total.max(1));

        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let b_params = plain_buffer(
            device,
            "map_mf params",
            std::mem::size_of::<MfParams>() as wgpu::BufferAddress,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let ins = inputs.map(|b| init_buffer(device, b, wgpu::BufferUsages::STORAGE));
        let b_pair = plain_buffer(
            device,
            "map_mf pair_w",
            batch as u64 * pair_bytes,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        );
        let rw = wgpu::BufferUsages::STORAGE;
        let b_sigma = plain_buffer(device, "map_mf sigma", (batch * n_freq * 4) as u64, rw);
        let slots = (batch * MF_SLOTS) as u64;
        let cand_size = slots * std::mem::size_of::<MfCandidate>() as u64;
        let b_cands = plain_buffer(device, "map_mf cands", cand_size, rw);
        let refined_size = slots * std::mem::size_of::<MfRefined>() as u64;
        let b_refined = plain_buffer(
            device,
            "map_mf refined",
            refined_size,
            rw | wgpu::BufferUsages::COPY_SRC,
        );
        let b_read = plain_buffer(
            device,
            "map_mf readback",
            refined_size,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        let bind = bind_group(
            device,
            &self.layout,
            &[
                &b_params, &ins[0], &ins[1], &ins[2], &b_pair, &b_sigma, &b_cands, &b_refined,
            ],
        );
        pop_validation(scope)?;

        let mut out = Vec::with_capacity(total * MF_SLOTS);
        for first in (0..total).step_by(batch) {
            let count = batch.min(total - first);
            let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
            let p = MfParams {
                first: first as u32,
                count: count as u32,
                n_chunks: n_chunks as u32,
                ..params
            };
            gpu.queue.write_buffer(&b_params, 0, bytemuck::bytes_of(&p));
            gpu.queue
                .write_buffer(&b_pair, 0, bytemuck::cast_slice(&pair_w(first, count)));
            let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("map_mf encoder"),
            });
            dispatch(gpu, &mut enc, &self.sweep, &bind, count * n_chunks);
            dispatch(gpu, &mut enc, &self.candidates, &bind, count);
            dispatch(gpu, &mut enc, &self.refine, &bind, count * MF_SLOTS);
            let size = (count * MF_SLOTS * std::mem::size_of::<MfRefined>()) as u64;
            enc.copy_buffer_to_buffer(&b_refined, 0, &b_read, 0, size);
            let submission = gpu.queue.submit([enc.finish()]);
            pop_validation(scope)?;
            out.extend(read_back::<MfRefined>(gpu, &b_read, size, submission)?);
            if let Some(p) = progress {
                p.add(count);
            }
        }
        Ok(out)
    }
}

/// Workgroup counts `(gx, gy)` covering `total` invocations within the device limit.
fn dispatch_dims(gpu: &GpuContext, total: usize) -> (u32, u32) {
    let groups = (total as u32).div_ceil(WORKGROUP);
    let max_x = gpu
        .device
        .limits()
        .max_compute_workgroups_per_dimension
        .max(1);
    let gx = groups.min(max_x).max(1);
    (gx, groups.div_ceil(gx))
}

/// `G(jω_k)` rows and `(ω, ln ω)` in the shaders' `FreqSample` layout.
fn freq_samples(
    omega: &[f64],
    g: &[[nalgebra::Complex<f64>; 4]],
    det_g: Option<&[nalgebra::Complex<f64>]>,
) -> Vec<FreqSample> {
    omega
        .iter()
        .zip(g)
        .enumerate()
        .map(|(k, (&w, g))| FreqSample {
            g: [c32(g[0]), c32(g[1]), c32(g[2]), c32(g[3])],
            det_g: det_g.map_or([0.0; 2], |d| c32(d[k])),
            omega: [w as f32, w.ln() as f32],
        })
        .collect()
}

fn modal_poles(modal: &crate::core::design::map::ModalForm) -> Vec<Pole> {
    modal
        .poles
        .iter()
        .zip(&modal.residues)
        .map(|(&p, r)| Pole {
            lambda: c32(p),
            r: [c32(r[0]), c32(r[1]), c32(r[2]), c32(r[3])],
        })
        .collect()
}

fn no_modal() -> GpuMapError {
    GpuMapError::Unsupported(
        "the plant has repeated poles (no modal form); use the CPU path".into(),
    )
}

impl GpuMapper {
    /// Compiles the classical pipeline and the three model-following ones.
    ///
    /// # Errors
    /// [`GpuError::Validation`] when the device rejects a shader or a pipeline.
    pub fn new(gpu: &GpuContext) -> Result<Self, GpuMapError> {
        Ok(GpuMapper {
            classical: ClassicalPipelines::new(gpu)?,
            mf: MfPipelines::new(gpu)?,
        })
    }

    /// Runs a map on the GPU, the twin of
    /// [`crate::core::design::map::sweep_cpu_with_plant`] (`model` supplies the followed outputs of
    /// the model-following design).
    ///
    /// # Errors
    /// [`GpuMapError::Unsupported`] for plants of more than [`MAX_CLASSICAL_STATES`] (classical) or
    /// [`MAX_MF_STATES`] (model following) states or without a modal form (repeated poles),
    /// and for model-following maps of more than [`MAX_MF_FREQ`] frequencies;
    /// [`GpuMapError::Map`] for a bad spec or a failed CPU precomputation;
    /// [`GpuMapError::Gpu`] when the GPU fails.
    pub fn sweep(
        &self,
        gpu: &GpuContext,
        plant: &PlantAnalysis,
        model: &Model,
        spec: &MapSpec,
    ) -> Result<DesignMap, GpuMapError> {
        self.sweep_with_progress(gpu, plant, model, spec, None)
    }

    /// [`GpuMapper::sweep`], counting the points finished (batch by batch) in `progress`.
    ///
    /// # Errors
    /// As [`GpuMapper::sweep`].
    pub fn sweep_with_progress(
        &self,
        gpu: &GpuContext,
        plant: &PlantAnalysis,
        model: &Model,
        spec: &MapSpec,
        progress: Option<&MapProgress>,
    ) -> Result<DesignMap, GpuMapError> {
        spec.validate()?;
        match spec.design {
            MapDesign::Classical => self.sweep_classical(gpu, plant, spec, ROOT_BYTES, progress),
            MapDesign::ModelFollowing => {
                self.sweep_mf(gpu, plant, model, spec, MF_SIGMA_BYTES, progress)
            }
        }
    }

    /// The model-following map, in batches of points whose σ table takes at most
    /// `max_sigma_bytes` (at least one point per batch).
    fn sweep_mf(
        &self,
        gpu: &GpuContext,
        plant: &PlantAnalysis,
        model: &Model,
        spec: &MapSpec,
        max_sigma_bytes: u64,
        progress: Option<&MapProgress>,
    ) -> Result<DesignMap, GpuMapError> {
        if spec.n_freq > MAX_MF_FREQ {
            return Err(GpuMapError::Unsupported(format!(
                "the model-following GPU path handles at most {MAX_MF_FREQ} frequencies, \
                 the map asks for {}",
                spec.n_freq
            )));
        }
        let n = plant.sys.n_states();
        if n == 0 || n > MAX_MF_STATES {
            return Err(GpuMapError::Unsupported(format!(
                "the model-following shader handles 1 to {MAX_MF_STATES} states, the plant has {n}"
            )));
        }
        let data = MfMapData::new(plant, model, spec)?;
        if data.omega.len() > MAX_MF_FREQ {
            return Err(GpuMapError::Unsupported(format!(
                "the model-following GPU path handles at most {MAX_MF_FREQ} frequencies, \
                 this model's frequency set has {}",
                data.omega.len()
            )));
        }
        let modal = data.modal.as_ref().ok_or_else(no_modal)?;
        if !data.all_modal() {
            return Err(GpuMapError::Unsupported(
                "a compensator A − B·K_x of this map has no well-conditioned modal form; \
                 use the CPU path"
                    .into(),
            ));
        }
        let (nx, ny) = (spec.x.count, spec.y.count);
        let total = nx * ny;
        let freq = freq_samples(&data.omega, &data.g, None);
        let poles = modal_poles(modal);
        let modes: Vec<MfMode> = data
            .rho
            .iter()
            .flat_map(|r| {
                let m = r.modal.as_ref();
                m.into_iter().flat_map(|m| {
                    m.lambda.iter().zip(&m.u).map(|(&l, u)| MfMode {
                        lambda: c32(l),
                        u: [c32(u[0]), c32(u[1]), c32(u[2]), c32(u[3])],
                    })
                })
            })
            .collect();
        let params = MfParams {
            nx: nx as u32,
            ny: ny as u32,
            n_freq: freq.len() as u32,
            n_poles: poles.len() as u32,
            n: n as u32,
            rho_is_x: u32::from(data.rho_is_x),
            first: 0,
            count: 0,
            n_chunks: 0,
            pad: [0; 3],
            d: modal.d.map(|v| v as f32),
        };
        // V⁻¹·L_q of the points `first..first + count` (CPU, f64, then f32).
        let pair_w = |first: usize, count: usize| -> Vec<[f32; 4]> {
            use rayon::prelude::*;
            (first..first + count)
                .into_par_iter()
                .flat_map_iter(|idx| {
                    let (ir, iq) = data.indices(idx % nx, idx / nx);
                    let w = data.pair_w(ir, iq).unwrap_or_default();
                    w.into_iter().map(|r| {
                        let (a, b) = (c32(r[0]), c32(r[1]));
                        [a[0], a[1], b[0], b[1]]
                    })
                })
                .collect()
        };
        let refined = self.mf.run(
            gpu,
            params,
            [
                bytemuck::cast_slice(&freq),
                bytemuck::cast_slice(&poles),
                bytemuck::cast_slice(&modes),
            ],
            pair_w,
            total,
            max_sigma_bytes,
            progress,
        )?;
        // The best refined candidate `(ω, value)` of one objective ((NaN, ∞) when none),
        // keeping the first of equal values as the CPU's `refined_min` does.
        let best = |slots: &[MfRefined]| {
            slots.iter().fold((f64::NAN, f64::INFINITY), |acc, c| {
                let v = f64::from(c.value);
                if !c.value.is_nan() && c.value < 1e38 && v < acc.1 {
                    (f64::from(c.omega), v)
                } else {
                    acc
                }
            })
        };
        let points = refined
            .chunks_exact(MF_SLOTS)
            .enumerate()
            .map(|(idx, r)| {
                let (ir, iq) = data.indices(idx % nx, idx / nx);
                let p = finish_point(
                    best(&r[..3]),
                    best(&r[3..]),
                    &data.rho[ir].poles,
                    data.stable(ir, iq),
                );
                // Light closed-loop modes between the shared frequencies: f64 on the CPU.
                data.touch_up(ir, iq, p)
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(DesignMap {
            spec: *spec,
            x_values: spec.x.values(),
            y_values: spec.y.values(),
            points,
            // Not on this path: per point it would cost a CPU sweep of the compensator.
            has_delay_margin: false,
        })
    }

    fn sweep_classical(
        &self,
        gpu: &GpuContext,
        plant: &PlantAnalysis,
        spec: &MapSpec,
        max_root_bytes: u64,
        progress: Option<&MapProgress>,
    ) -> Result<DesignMap, GpuMapError> {
        let data = ClassicalMapData::new(plant, spec)?;
        let modal = data.modal.as_ref().ok_or_else(no_modal)?;
        let n = modal.poles.len();
        if n == 0 || n > MAX_CLASSICAL_STATES {
            return Err(GpuMapError::Unsupported(format!(
                "the classical shader handles 1 to {MAX_CLASSICAL_STATES} states, the plant has {n}"
            )));
        }
        let xs = spec.x.values();
        let ys = spec.y.values();
        let (nx, ny) = (xs.len(), ys.len());
        let total = nx * ny;
        let gains_at = |idx: usize| spec.classical_gains_at(xs[idx % nx], ys[idx / nx]);

        let freq = freq_samples(&data.omega, &data.g, Some(&data.det_g));
        let poles = modal_poles(modal);
        let mut zeros: Vec<[f32; 2]> = modal.psi_zeros.iter().map(|&z| c32(z)).collect();
        if zeros.is_empty() {
            zeros.push([0.0, 0.0]); // bindings must not be empty
        }
        let axes: Vec<f32> = xs.iter().chain(&ys).map(|&v| v as f32).collect();
        let fixed = spec.fixed_classical;
        let scale = modal.poles.iter().fold(1e-30f64, |m, l| m.max(l.norm()));
        let params = Params {
            nx: nx as u32,
            ny: ny as u32,
            n_freq: freq.len() as u32,
            n_poles: n as u32,
            x_gain: gain_id(spec.x.gain)?,
            y_gain: gain_id(spec.y.gain)?,
            n_zeros: modal.psi_zeros.len() as u32,
            count: 0,
            k22: fixed.k22 as f32,
            kcf: fixed.kcf as f32,
            k11: fixed.k11 as f32,
            psi_gain: modal.psi_gain as f32,
            d: modal.d.map(|v| v as f32),
            stride: 0,
            tiny: (1e-8 * scale) as f32,
            pad: [0; 2],
        };
        let inputs = ClassicalInputs {
            params: Params {
                stride: dispatch_dims(gpu, total).0 * WORKGROUP,
                ..params
            },
            freq: &freq,
            poles: &poles,
            zeros: &zeros,
            axes: &axes,
        };
        let bufs = self
            .classical
            .buffers(gpu, &inputs, total, n, max_root_bytes)?;
        let minima = self.classical.minima(gpu, &bufs, total)?;

        // Closed-loop poles: anchors from the eigenvalues at the central anchor, then every
        // point from its nearest anchor (the CPU path's plan, `poles.rs`); roots the f32
        // iteration leaves uncertain are polished in f64 on the CPU.
        let plan = AnchorPlan::new(nx, ny);
        let anchor_ids: Vec<u32> = plan.anchors().iter().map(|&a| a as u32).collect();
        let reference = data.closed_loop_poles(&gains_at(anchor_ids[plan.central()] as usize))?;
        let roots_params = |count: usize| Params {
            stride: dispatch_dims(gpu, count * n).0 * WORKGROUP,
            ..params
        };
        let finish = |idx: usize, states: &[RootState], sweeps: usize, start: &[C64]| {
            let roots: Vec<C64> = states
                .iter()
                .map(|r| C64::new(f64::from(r[0]), f64::from(r[1])))
                .collect();
            let converged: Vec<bool> = states.iter().map(|r| r[3] > 0.5).collect();
            let gains = gains_at(idx);
            if f32_roots_uncertain(&roots, &converged)
                || !data.power_sums_match(&gains, &roots, 1e-4)
            {
                let guess = if roots.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
                    &roots
                } else {
                    start
                };
                data.poles_from(&gains, guess, sweeps)
            } else {
                Ok(snap_f32_roots(roots))
            }
        };
        let mut anchors: Vec<Vec<C64>> = Vec::with_capacity(anchor_ids.len());
        self.classical.roots(
            gpu,
            &bufs,
            roots_params(bufs.batch.min(anchor_ids.len())),
            &anchor_ids,
            n,
            |_| &reference,
            ANCHOR_SWEEPS,
            |first, states| {
                for (q, st) in states.chunks_exact(n).enumerate() {
                    let idx = anchor_ids[first + q] as usize;
                    anchors.push(finish(idx, st, ANCHOR_SWEEPS, &reference)?);
                }
                Ok(())
            },
        )?;
        let all_ids: Vec<u32> = (0..total as u32).collect();
        let mut points = Vec::with_capacity(total);
        self.classical.roots(
            gpu,
            &bufs,
            roots_params(bufs.batch.min(total)),
            &all_ids,
            n,
            |idx| &anchors[plan.nearest(idx)],
            POINT_SWEEPS,
            |first, states| {
                use rayon::prelude::*;
                let batch: Vec<MapPoint> = states
                    .par_chunks_exact(n)
                    .enumerate()
                    .map(|(q, st)| {
                        let idx = first + q;
                        let poles = finish(idx, st, POINT_SWEEPS, &anchors[plan.nearest(idx)])?;
                        let stable = hurwitz(&poles);
                        let mp = point_from_gpu(&minima[idx], &poles, stable);
                        // Light closed-loop modes between the shared frequencies, and the
                        // delay margin when asked: f64 on the CPU.
                        Ok(data.touch_up(&gains_at(idx), mp, &poles))
                    })
                    .collect::<Result<_, GpuMapError>>()?;
                if let Some(p) = progress {
                    p.add(batch.len());
                }
                points.extend(batch);
                Ok(())
            },
        )?;
        Ok(DesignMap {
            spec: *spec,
            x_values: xs,
            y_values: ys,
            points,
            // Completed on the CPU in `touch_up` (f64, on the precomputed G(jω) table) when
            // the spec asks for it.
            has_delay_margin: spec.delay_margin,
        })
    }
}

/// Roots the `f32` iteration left certain ([`f32_roots_uncertain`] false): imaginary parts
/// below 10⁻⁵ relative (rounding of a real root) zeroed, pairs made exactly conjugate.
fn snap_f32_roots(mut roots: Vec<C64>) -> Vec<C64> {
    for z in &mut roots {
        if z.im.abs() <= 1e-5 * z.norm() {
            z.im = 0.0;
        }
    }
    clean_conjugates(&mut roots);
    roots
}

/// The map point from the shader's refined minima and the point's closed-loop poles.
fn point_from_gpu(o: &PointOut, poles: &[C64], stable: bool) -> MapPoint {
    let f = |v: f32| f64::from(v);
    let tau = if o.tau >= 0.0 {
        (f(o.tau_w), f(o.tau))
    } else {
        (f64::NAN, f64::INFINITY)
    };
    let sigma = if o.sigma >= 1e38 {
        (f64::NAN, f64::INFINITY)
    } else {
        (f(o.sigma_w), f(o.sigma))
    };
    finish_point(tau, sigma, poles, stable)
}

/// Acquires a GPU, compiles the pipeline and runs the map (convenience for one-off use);
/// returns the map and the adapter description.
///
/// # Errors
/// As [`GpuContext::new_blocking`], [`GpuMapper::new`] and [`GpuMapper::sweep`].
pub fn sweep_gpu(model: &Model, spec: &MapSpec) -> Result<(DesignMap, String), GpuMapError> {
    let plant = PlantAnalysis::new(model).map_err(MapError::from)?;
    let gpu = GpuContext::new_blocking()?;
    let mapper = GpuMapper::new(&gpu)?;
    let map = mapper.sweep(&gpu, &plant, model, spec)?;
    Ok((map, gpu.describe()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::design::map::MapAxis;

    #[test]
    fn mf_batches_give_the_same_map_as_one_pass() {
        let gpu = match GpuContext::new_blocking() {
            Ok(g) => g,
            Err(e) => {
                println!("SKIPPED: no GPU adapter ({e})");
                return;
            }
        };
        let model = Model::elastic_transport();
        let plant = PlantAnalysis::new(&model).unwrap();
        let mapper = GpuMapper::new(&gpu).unwrap();
        let mut spec = MapSpec::new(
            MapDesign::ModelFollowing,
            MapAxis::parse("rho:1:100:5").unwrap(),
            MapAxis::parse("ltr_q:10:1000:4").unwrap(),
        );
        spec.n_freq = 100;
        let one = mapper
            .sweep_mf(&gpu, &plant, &model, &spec, MF_SIGMA_BYTES, None)
            .unwrap();
        // 3 points per batch: 7 batches, the last one partial.
        let batched = mapper
            .sweep_mf(&gpu, &plant, &model, &spec, 3 * 100 * 4, None)
            .unwrap();
        assert_eq!(one.points.len(), 20);
        assert!(one.points.iter().any(|p| p.tau_max_s.is_some()));
        assert_eq!(one.to_csv(), batched.to_csv());
    }
}
