//! GPU device acquisition: one headless wgpu adapter, device and queue, with no surface.
//!
//! The instance is built from the environment, so the usual wgpu variables apply:
//! `WGPU_BACKEND` (e.g. `vulkan`, `gl`), `WGPU_ADAPTER_NAME` (a substring of the adapter's
//! name) and `WGPU_POWER_PREF` (`low` / `high`). Without them the high-performance adapter of
//! the preferred backend is taken; on a machine without a GPU that is a software rasteriser
//! such as lavapipe (`Vulkan | llvmpipe (LLVM 15.0.6, 256 bits) | Cpu`).

/// Errors raised while acquiring or using the GPU.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter matched the request (no driver, or the backend named in `WGPU_BACKEND` is absent).
    #[error(
        "no GPU adapter found (install a Vulkan driver, e.g. Debian's mesa-vulkan-drivers for \
         software rendering, or set WGPU_BACKEND=gl): {0}"
    )]
    NoAdapter(String),

    /// The adapter refused to create a device with the requested features and limits.
    #[error("the GPU adapter refused to create a device: {0}")]
    RequestDevice(String),

    /// A wgpu validation or out-of-memory error was captured while doing GPU work.
    #[error("GPU operation failed: {0}")]
    Validation(String),

    /// Waiting for the GPU, or mapping a buffer to read results back, failed.
    #[error("reading results back from the GPU failed: {0}")]
    Readback(String),
}

/// A headless wgpu device and queue, plus a description of the adapter they came from.
pub struct GpuContext {
    /// The logical device; creates buffers, textures and pipelines.
    pub device: wgpu::Device,
    /// The device's submission queue.
    pub queue: wgpu::Queue,
    /// Name, backend and type of the adapter behind [`Self::device`].
    pub adapter_info: wgpu::AdapterInfo,
}

impl std::fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuContext")
            .field("adapter", &self.describe())
            .finish_non_exhaustive()
    }
}

impl GpuContext {
    /// Acquires an adapter and device, blocking the current thread until they are ready.
    ///
    /// Do not call this on the web, where the thread cannot block; await [`Self::new`] there.
    ///
    /// # Errors
    /// [`GpuError::NoAdapter`] when no adapter is available, [`GpuError::RequestDevice`] when
    /// the adapter cannot create a device.
    pub fn new_blocking() -> Result<Self, GpuError> {
        pollster::block_on(Self::new())
    }

    /// Acquires an adapter and device.
    ///
    /// The instance honours `WGPU_BACKEND` and friends (see the module docs). The device is
    /// requested with the adapter's own limits, so compute work can use storage buffers as
    /// large as the hardware allows, and with no optional features.
    ///
    /// # Errors
    /// [`GpuError::NoAdapter`] when no adapter is available, [`GpuError::RequestDevice`] when
    /// the adapter cannot create a device.
    pub async fn new() -> Result<Self, GpuError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());

        let adapter = match wgpu::util::initialize_adapter_from_env(&instance, None).await {
            Ok(adapter) => adapter,
            Err(_) => instance
                .request_adapter(&wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::from_env()
                        .unwrap_or(wgpu::PowerPreference::HighPerformance),
                    force_fallback_adapter: false,
                    compatible_surface: None,
                    ..Default::default()
                })
                .await
                .map_err(|err| GpuError::NoAdapter(err.to_string()))?,
        };

        let adapter_info = adapter.get_info();
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("aeroservo device"),
                required_features: wgpu::Features::empty(),
                required_limits: adapter.limits(),
                ..Default::default()
            })
            .await
            .map_err(|err| {
                GpuError::RequestDevice(format!("{err} (adapter: {})", summary(&adapter_info)))
            })?;

        Ok(Self {
            device,
            queue,
            adapter_info,
        })
    }

    /// One line describing the adapter, e.g. `"Vulkan | llvmpipe (LLVM 15.0.6, 256 bits) | Cpu"`.
    pub fn describe(&self) -> String {
        summary(&self.adapter_info)
    }

    /// Whether the adapter is a software rasteriser (lavapipe, llvmpipe, WARP, SwiftShader).
    pub fn is_software(&self) -> bool {
        self.adapter_info.device_type == wgpu::DeviceType::Cpu
    }
}

/// `backend | name | device type`, the format of [`GpuContext::describe`].
fn summary(info: &wgpu::AdapterInfo) -> String {
    format!(
        "{:?} | {} | {:?}",
        info.backend, info.name, info.device_type
    )
}

/// Pops a validation error scope (pushed with `push_error_scope(ErrorFilter::Validation)`):
/// the one place the crate turns wgpu's validation errors into [`GpuError::Validation`] (the
/// map kernels, the offscreen renderer).
///
/// # Errors
/// [`GpuError::Validation`] with wgpu's message when the scope caught an error.
pub fn pop_validation(scope: wgpu::ErrorScopeGuard) -> Result<(), GpuError> {
    match pollster::block_on(scope.pop()) {
        Some(err) => Err(GpuError::Validation(err.to_string())),
        None => Ok(()),
    }
}

/// Waits (at most `timeout`) for `submission`, maps the first `size` bytes of the mappable
/// `buffer` (all of it when `None`), hands them to `read` and unmaps: the one GPU read-back of
/// the crate (the map kernels' results, the offscreen renderer's pixels).
///
/// # Errors
/// [`GpuError::Readback`] when the wait times out or the map fails.
pub fn read_mapped<R>(
    device: &wgpu::Device,
    buffer: &wgpu::Buffer,
    size: Option<wgpu::BufferAddress>,
    submission: wgpu::SubmissionIndex,
    timeout: std::time::Duration,
    read: impl FnOnce(&[u8]) -> R,
) -> Result<R, GpuError> {
    let slice = match size {
        Some(n) => buffer.slice(..n),
        None => buffer.slice(..),
    };
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        // The receiver only disappears if we already returned with an error.
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::Wait {
            submission_index: Some(submission),
            timeout: Some(timeout),
        })
        .map_err(|e| GpuError::Readback(format!("waiting for the GPU: {e}")))?;
    rx.recv()
        .map_err(|_| GpuError::Readback("buffer map callback never ran".into()))?
        .map_err(|e| GpuError::Readback(format!("mapping the buffer: {e}")))?;
    let out = {
        let mapped = slice
            .get_mapped_range()
            .map_err(|e| GpuError::Readback(format!("reading the mapped buffer: {e}")))?;
        read(&mapped)
    };
    buffer.unmap();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_adapter_message_says_how_to_fix_it() {
        let msg = GpuError::NoAdapter("none".into()).to_string();
        assert!(msg.contains("mesa-vulkan-drivers"), "{msg}");
        assert!(msg.contains("WGPU_BACKEND=gl"), "{msg}");
    }

    #[test]
    fn acquires_a_device_and_describes_it() {
        // Needs an adapter: on a machine without a GPU install lavapipe (mesa-vulkan-drivers).
        let gpu = GpuContext::new_blocking().unwrap_or_else(|err| panic!("{err}"));
        let text = gpu.describe();
        assert_eq!(text.split(" | ").count(), 3, "{text}");
        assert!(gpu.device.limits().max_texture_dimension_2d >= 2048);
    }
}
