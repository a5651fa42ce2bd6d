//! The design-map sweep on the GPU (WGSL compute, `f32`): the twin of
//! [`crate::core::map`]'s CPU path for the classical design.
//!
//! The CPU precomputes, in `f64`, everything that depends on the plant only
//! ([`ClassicalMapData`]): the table of `G(jω_k)` and `det G(jω_k)` on the log grid, the modal
//! form `G(s) = D + Σ R_k/(s − λ_k)` with `det G = g_ψ·Π(s − z)/Π(s − λ)`, and the coefficient
//! basis of the closed-loop characteristic polynomial
//! `d + k11·n11 + kcf·k11·n12 + k22·n22 + k11·k22·ψ_G`. These are uploaded as `f32`;
//! `shaders/map_classical.wgsl` then does, per grid point: the frequency sweep of
//! `σ_min[I + L⁻¹] = |1 + tr L + det L| / σ_max[L + det(L)·I]` (scaled closed-form 2×2
//! singular value, Smith's complex division), the grid minima of the τ bound and of σ, their
//! golden-section refinement in ln ω on the modal form, and the closed-loop poles by the
//! Durand–Kerner iteration (ζ, ωn of both modes, stability).
//!
//! The model-following map (ρ × q_ltr) uses [`MfMapData`]: the LQR gain `K_x` per ρ and the
//! Kalman gain `L_q` per q are solved on the CPU in `f64` (with `A − B·K_x`, `L_q·C_y`, the table
//! of `G(jω_k)` and the modal form of `G`) and uploaded as `f32`; `shaders/map_mf.wgsl` then
//! solves, per point and frequency, the n×n complex system `(jωI − A_k)·X = L_q` (Gaussian
//! elimination with power-of-two row equilibration and partial pivoting) for the LTR
//! compensator `K = K_x·X`, forms `L = K·G` and proceeds as the classical shader (σ, τ bound,
//! golden-section refinement). Stability (state-feedback ∪ observer poles) and the modes stay
//! on the CPU. **Status:** this path does not yet agree with the CPU on lavapipe. The shader
//! arithmetic is right (single `comp_at`/`sigma_of` calls match the CPU's `K(jω)` and σ to
//! ~1e-5), but Mesa 22.3's gallivm (lavapipe) caps the loop back-edges of one invocation at
//! 65 535 in total (`LP_MAX_TGSI_LOOP_ITERATIONS`, one limiter shared by all loops): the
//! per-point frequency loop stops after 300 of 512 frequencies and every later loop runs
//! once, so the solves in the refinement return the unsolved right-hand side. The fix needs
//! far fewer back-edges per invocation (e.g. one invocation per point and frequency chunk,
//! or loops the driver unrolls); until then [`GpuMapper::sweep`] refuses model-following
//! specs and the CLI keeps the CPU path for them.
#![cfg(not(target_arch = "wasm32"))]

use std::sync::mpsc;
use std::time::Duration;

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::device::{GpuContext, GpuError};
use crate::core::map::{
    finish_point, ClassicalMapData, DesignMap, MapDesign, MapError, MapGain, MapPoint, MapSpec,
    MfMapData,
};
use crate::core::model::Model;
use crate::core::plant::PlantAnalysis;

/// WGSL prelude shared by the map shaders (`shaders/map_common.wgsl`: complex arithmetic,
/// the 2×2 singular value, asin, the τ bound, the candidate list); prepended to the pipelines
/// that use it.
pub const MAP_COMMON_WGSL: &str = include_str!("../../shaders/map_common.wgsl");

/// WGSL source of the classical map pipeline (`map_common.wgsl` + `map_classical.wgsl`).
pub const MAP_CLASSICAL_WGSL: &str = concat!(
    include_str!("../../shaders/map_common.wgsl"),
    include_str!("../../shaders/map_classical.wgsl")
);

/// WGSL source of the model-following map pipeline.
pub const MAP_MF_WGSL: &str = include_str!("../../shaders/map_mf.wgsl");

/// Every shader module the crate compiles, as `(name, complete source)`: each file under
/// `shaders/` is part of at least one of them (the naga validation test checks both).
pub const SHADERS: &[(&str, &str)] = &[
    ("map_classical.wgsl", MAP_CLASSICAL_WGSL),
    ("map_mf.wgsl", MAP_MF_WGSL),
];

/// Highest closed-loop polynomial degree the shader handles (states of the plant).
pub const MAX_DEGREE: usize = 8;

/// Most plant states the model-following shader handles.
pub const MAX_MF_STATES: usize = 8;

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
    /// Degree of the characteristic polynomial.
    pub degree: u32,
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
    /// Padding to 16 bytes.
    pub pad: [u32; 3],
}

/// Mirror of `map_mf.wgsl`'s `Params` (uniform, 48 bytes).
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
    /// Invocations per dispatch row.
    pub stride: u32,
    /// Padding.
    pub pad: u32,
    /// Feedthrough D of G (row-major).
    pub d: [f32; 4],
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

/// Mirror of `PointOut` (40 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct PointOut {
    /// τ_max (< 0: none).
    pub tau: f32,
    /// Its frequency.
    pub tau_w: f32,
    /// σ_min (≥ 1e38: ∞).
    pub sigma: f32,
    /// Its frequency.
    pub sigma_w: f32,
    /// ζ short period.
    pub zeta_sp: f32,
    /// ωn short period (< 0: none).
    pub wn_sp: f32,
    /// ζ f1.
    pub zeta_f1: f32,
    /// ωn f1 (< 0: none).
    pub wn_f1: f32,
    /// 1 when stable.
    pub stable: u32,
    /// Complex pairs found.
    pub n_complex: u32,
}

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

/// One compiled compute pipeline: bindings 0 (uniform), 1..=n_in (read-only storage) and
/// n_in + 1 (the read-write output).
struct Pipeline {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

/// The compiled map pipelines (classical and model following) on one device.
pub struct GpuMapper {
    classical: Pipeline,
    mf: Pipeline,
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

impl Pipeline {
    fn new(gpu: &GpuContext, label: &str, source: &str, n_in: u32) -> Result<Self, GpuMapError> {
        let device = &gpu.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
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
        entries.push(storage(n_in + 1, false));
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(label),
            entries: &entries,
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(label),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(label),
            layout: Some(&pl),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Validation(err.to_string()).into());
        }
        Ok(Pipeline { pipeline, layout })
    }

    /// Uploads `params` and the `inputs`, dispatches `(gx, gy)` workgroups and reads back
    /// `total` outputs of type `T`.
    fn run<T: Pod>(
        &self,
        gpu: &GpuContext,
        params: &[u8],
        inputs: &[&[u8]],
        (gx, gy): (u32, u32),
        total: usize,
    ) -> Result<Vec<T>, GpuMapError> {
        let device = &gpu.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let init = |contents: &[u8], usage: wgpu::BufferUsages| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("map input"),
                contents,
                usage,
            })
        };
        let mut buffers = vec![init(params, wgpu::BufferUsages::UNIFORM)];
        for bytes in inputs {
            buffers.push(init(bytes, wgpu::BufferUsages::STORAGE));
        }
        let out_size = (total * std::mem::size_of::<T>()) as wgpu::BufferAddress;
        let b_out = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("map out"),
            size: out_size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let b_read = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("map readback"),
            size: out_size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let entries: Vec<wgpu::BindGroupEntry> = buffers
            .iter()
            .chain([&b_out])
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("map bind group"),
            layout: &self.layout,
            entries: &entries,
        });
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("map encoder"),
        });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("map pass"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(gx, gy, 1);
        }
        enc.copy_buffer_to_buffer(&b_out, 0, &b_read, 0, out_size);
        let submission = gpu.queue.submit([enc.finish()]);
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Validation(err.to_string()).into());
        }
        let slice = b_read.slice(..);
        let (tx, rx) = mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(submission),
                timeout: Some(GPU_TIMEOUT),
            })
            .map_err(|e| GpuError::Readback(format!("waiting for the map: {e}")))?;
        rx.recv()
            .map_err(|_| GpuError::Readback("buffer map callback never ran".into()))?
            .map_err(|e| GpuError::Readback(format!("mapping the buffer: {e}")))?;
        let raw: Vec<T> = {
            let mapped = slice
                .get_mapped_range()
                .map_err(|e| GpuError::Readback(format!("reading the mapped buffer: {e}")))?;
            bytemuck::pod_collect_to_vec(&mapped)
        };
        b_read.unmap();
        Ok(raw)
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
    let gx = groups.min(max_x);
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

fn modal_poles(modal: &crate::core::map::ModalForm) -> Vec<Pole> {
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
    /// Compiles both pipelines.
    ///
    /// # Errors
    /// [`GpuError::Validation`] when the device rejects a shader or a pipeline.
    pub fn new(gpu: &GpuContext) -> Result<Self, GpuMapError> {
        Ok(GpuMapper {
            classical: Pipeline::new(gpu, "map_classical.wgsl", MAP_CLASSICAL_WGSL, 5)?,
            mf: Pipeline::new(gpu, "map_mf.wgsl", MAP_MF_WGSL, 4)?,
        })
    }

    /// Runs a map on the GPU, the twin of
    /// [`crate::core::map::sweep_cpu_with_plant`].
    ///
    /// `_model` will supply the followed outputs of the model-following design once its
    /// shader is validated; model-following specs are refused for now.
    ///
    /// # Errors
    /// [`GpuMapError::Unsupported`] for model-following specs, plants of more than
    /// [`MAX_DEGREE`] states or without a modal form (repeated poles);
    /// [`GpuMapError::Map`] for a bad spec or a failed CPU precomputation;
    /// [`GpuMapError::Gpu`] when the GPU fails.
    pub fn sweep(
        &self,
        gpu: &GpuContext,
        plant: &PlantAnalysis,
        _model: &Model,
        spec: &MapSpec,
    ) -> Result<DesignMap, GpuMapError> {
        spec.validate()?;
        match spec.design {
            MapDesign::Classical => self.sweep_classical(gpu, plant, spec),
            MapDesign::ModelFollowing => Err(GpuMapError::Unsupported(
                "the model-following map runs on the CPU: its GPU twin (map_mf.wgsl) does not \
                 yet agree with the CPU path"
                    .into(),
            )),
        }
    }

    /// The model-following GPU path (`map_mf.wgsl`), **not yet validated**: on lavapipe its
    /// results disagree with the CPU path (the driver's per-invocation loop limit cuts the
    /// frequency sweep short, see the module docs); kept for the agreement test and
    /// debugging only.
    ///
    /// # Errors
    /// As [`GpuMapper::sweep`].
    pub fn sweep_mf_unchecked(
        &self,
        gpu: &GpuContext,
        plant: &PlantAnalysis,
        model: &Model,
        spec: &MapSpec,
    ) -> Result<DesignMap, GpuMapError> {
        let data = MfMapData::new(plant, model, spec)?;
        let modal = data.modal.as_ref().ok_or_else(no_modal)?;
        let n = plant.sys.n_states();
        if n == 0 || n > MAX_MF_STATES {
            return Err(GpuMapError::Unsupported(format!(
                "the shader handles 1 to {MAX_MF_STATES} states, the plant has {n}"
            )));
        }
        let (nx, ny) = (spec.x.count, spec.y.count);
        let total = nx * ny;
        let freq = freq_samples(&data.omega, &data.g, None);
        let poles = modal_poles(modal);
        let f32s = |a: &nalgebra::DMatrix<f64>, b: &nalgebra::DMatrix<f64>| {
            // row-major a, then row-major b
            let mut v = Vec::with_capacity(a.len() + b.len());
            for m in [a, b] {
                for i in 0..m.nrows() {
                    v.extend(m.row(i).iter().map(|&x| x as f32));
                }
            }
            v
        };
        let rho_data: Vec<f32> = data.rho.iter().flat_map(|r| f32s(&r.a_bk, &r.kx)).collect();
        let q_data: Vec<f32> = data.q.iter().flat_map(|q| f32s(&q.lc, &q.l)).collect();
        let dims = dispatch_dims(gpu, total);
        let params = MfParams {
            nx: nx as u32,
            ny: ny as u32,
            n_freq: freq.len() as u32,
            n_poles: poles.len() as u32,
            n: n as u32,
            rho_is_x: u32::from(data.rho_is_x),
            stride: dims.0 * WORKGROUP,
            pad: 0,
            d: modal.d.map(|v| v as f32),
        };
        let raw: Vec<[f32; 4]> = self.mf.run(
            gpu,
            bytemuck::bytes_of(&params),
            &[
                bytemuck::cast_slice(&freq),
                bytemuck::cast_slice(&poles),
                bytemuck::cast_slice(&rho_data),
                bytemuck::cast_slice(&q_data),
            ],
            dims,
            total,
        )?;
        let big = |v: f32| v.is_nan() || v >= 1e38;
        let points = raw
            .iter()
            .enumerate()
            .map(|(idx, o)| {
                let (ir, iq) = data.indices(idx % nx, idx / nx);
                let val = |v: f32, w: f32| {
                    if big(v) {
                        (f64::NAN, f64::INFINITY)
                    } else {
                        (f64::from(w), f64::from(v))
                    }
                };
                finish_point(
                    val(o[0], o[1]),
                    val(o[2], o[3]),
                    &data.rho[ir].poles,
                    data.stable(ir, iq),
                )
            })
            .collect();
        Ok(DesignMap {
            spec: *spec,
            x_values: spec.x.values(),
            y_values: spec.y.values(),
            points,
        })
    }

    fn sweep_classical(
        &self,
        gpu: &GpuContext,
        plant: &PlantAnalysis,
        spec: &MapSpec,
    ) -> Result<DesignMap, GpuMapError> {
        let data = ClassicalMapData::new(plant, spec)?;
        let modal = data.modal.as_ref().ok_or_else(no_modal)?;
        let degree = data.char_basis[0].len() - 1;
        if degree > MAX_DEGREE || degree == 0 {
            return Err(GpuMapError::Unsupported(format!(
                "the shader handles 1 to {MAX_DEGREE} states, the plant has {degree}"
            )));
        }
        let xs = spec.x.values();
        let ys = spec.y.values();
        let (nx, ny) = (xs.len(), ys.len());
        let total = nx * ny;

        let freq = freq_samples(&data.omega, &data.g, Some(&data.det_g));
        let poles = modal_poles(modal);
        let mut zeros: Vec<[f32; 2]> = modal.psi_zeros.iter().map(|&z| c32(z)).collect();
        if zeros.is_empty() {
            zeros.push([0.0, 0.0]); // bindings must not be empty
        }
        let basis: Vec<f32> = data
            .char_basis
            .iter()
            .flatten()
            .map(|&v| v as f32)
            .collect();
        let axes: Vec<f32> = xs.iter().chain(&ys).map(|&v| v as f32).collect();
        let dims = dispatch_dims(gpu, total);
        let fixed = spec.fixed_classical;
        let params = Params {
            nx: nx as u32,
            ny: ny as u32,
            n_freq: freq.len() as u32,
            n_poles: poles.len() as u32,
            x_gain: gain_id(spec.x.gain)?,
            y_gain: gain_id(spec.y.gain)?,
            n_zeros: modal.psi_zeros.len() as u32,
            degree: degree as u32,
            k22: fixed.k22 as f32,
            kcf: fixed.kcf as f32,
            k11: fixed.k11 as f32,
            psi_gain: modal.psi_gain as f32,
            d: modal.d.map(|v| v as f32),
            stride: dims.0 * WORKGROUP,
            pad: [0; 3],
        };
        let raw: Vec<PointOut> = self.classical.run(
            gpu,
            bytemuck::bytes_of(&params),
            &[
                bytemuck::cast_slice(&freq),
                bytemuck::cast_slice(&poles),
                bytemuck::cast_slice(&zeros),
                bytemuck::cast_slice(&basis),
                bytemuck::cast_slice(&axes),
            ],
            dims,
            total,
        )?;
        let points = raw.iter().map(point_from_gpu).collect();
        Ok(DesignMap {
            spec: *spec,
            x_values: xs,
            y_values: ys,
            points,
        })
    }
}

fn point_from_gpu(o: &PointOut) -> MapPoint {
    let f = |v: f32| f64::from(v);
    let nan_if = |cond: bool, v: f32| if cond { f(v) } else { f64::NAN };
    let tau = (o.tau >= 0.0).then(|| f(o.tau));
    let sig_inf = o.sigma >= 1e38;
    MapPoint {
        tau_max_s: tau,
        tau_freq_rad_s: if tau.is_some() { f(o.tau_w) } else { f64::NAN },
        sigma_min: if sig_inf { f64::INFINITY } else { f(o.sigma) },
        sigma_min_freq_rad_s: if sig_inf { f64::NAN } else { f(o.sigma_w) },
        stable: o.stable == 1,
        zeta_sp: nan_if(o.wn_sp >= 0.0, o.zeta_sp),
        wn_sp: nan_if(o.wn_sp >= 0.0, o.wn_sp),
        zeta_f1: nan_if(o.wn_f1 >= 0.0, o.zeta_f1),
        wn_f1: nan_if(o.wn_f1 >= 0.0, o.wn_f1),
    }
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
