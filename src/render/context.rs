//! Headless GPU context: instance, adapter, device and queue, with errors reported instead of
//! panicking.
//!
//! How it works: the instance's backends come from `WGPU_BACKEND` (wgpu's `*_from_env` descriptor;
//! e.g. `WGPU_BACKEND=gl` or `WGPU_BACKEND=vulkan`). All adapters of
//! those backends are listed and the best kind is taken: discrete GPU, then integrated, virtual,
//! other, and the software (CPU) adapter last, so a machine without a GPU still renders. The choice is
//! logged with `log::info!`. The device asks for exactly the adapter's limits. wgpu's default
//! handlers for uncaptured (validation, out-of-memory) errors and device loss panic or stay silent;
//! here both are caught and kept, and [`GpuContext::check`] turns them into a [`GpuError`].

use std::sync::{Arc, Mutex};

/// Failure to get a GPU at all.
#[derive(Debug, thiserror::Error)]
pub enum ContextError {
    #[error(
        "no GPU adapter found for backends {backends} (WGPU_BACKEND={env}): install \
         mesa-vulkan-drivers (Mesa's software Vulkan) or run with WGPU_BACKEND=gl (Mesa's software \
         OpenGL, needs libegl1 and libgl1-mesa-dri)"
    )]
    NoAdapter { backends: String, env: String },
    #[error("the GPU adapter '{adapter}' refused to create a device: {source}")]
    RequestDevice {
        adapter: String,
        #[source]
        source: wgpu::RequestDeviceError,
    },
}

/// Failure while using the device.
#[derive(Clone, Debug, thiserror::Error)]
pub enum GpuError {
    #[error("GPU validation error (a bug in vrcsim's rendering): {0}")]
    Validation(String),
    #[error("the GPU ran out of memory: {0}; try a smaller --size")]
    OutOfMemory(String),
    #[error("the GPU device was lost ({0}); rerun, or try another backend with WGPU_BACKEND=gl|vulkan")]
    DeviceLost(String),
    #[error("reading back the rendered frame failed: {0}")]
    Readback(String),
}

/// A device and queue with the adapter they came from.
#[derive(Clone, Debug)]
pub struct GpuContext {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    /// First error the device reported since the last `check`.
    errors: Arc<Mutex<Option<GpuError>>>,
}

/// Rank of an adapter kind: lower is preferred.
fn preference(t: wgpu::DeviceType) -> u8 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

impl GpuContext {
    /// A headless context on the best adapter of the backends `WGPU_BACKEND` allows (all by default).
    pub fn new_headless() -> Result<Self, ContextError> {
        Self::headless_with(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
    }

    /// A headless context limited to `backends` (ignoring `WGPU_BACKEND`).
    pub fn new_headless_on(backends: wgpu::Backends) -> Result<Self, ContextError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = backends;
        Self::headless_with(desc)
    }

    fn headless_with(desc: wgpu::InstanceDescriptor) -> Result<Self, ContextError> {
        let backends = desc.backends;
        let instance = wgpu::Instance::new(desc);
        let mut adapters = pollster::block_on(instance.enumerate_adapters(backends));
        // Stable sort: among equals, keep wgpu's order.
        adapters.sort_by_key(|a| preference(a.get_info().device_type));
        let Some(adapter) = adapters.into_iter().next() else {
            return Err(ContextError::NoAdapter {
                backends: format!("{backends:?}"),
                env: std::env::var("WGPU_BACKEND").unwrap_or_else(|_| "<unset>".to_owned()),
            });
        };
        Self::from_adapter(instance, adapter)
    }

    /// A context on a given adapter of `instance`.
    pub fn from_adapter(instance: wgpu::Instance, adapter: wgpu::Adapter) -> Result<Self, ContextError> {
        let info = adapter.get_info();
        log::info!(
            "GPU adapter: {} ({:?}, {:?} backend, driver {} {})",
            info.name,
            info.device_type,
            info.backend,
            info.driver,
            info.driver_info
        );
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("vrcsim"),
            required_features: wgpu::Features::empty(),
            required_limits: adapter.limits(),
            ..wgpu::DeviceDescriptor::default()
        }))
        .map_err(|source| ContextError::RequestDevice {
            adapter: info.name.clone(),
            source,
        })?;

        let errors = Arc::new(Mutex::new(None));
        let sink = Arc::clone(&errors);
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let err = match e {
                wgpu::Error::OutOfMemory { .. } => GpuError::OutOfMemory(e.to_string()),
                _ => GpuError::Validation(e.to_string()),
            };
            log::error!("{err}");
            record(&sink, err);
        }));
        let sink = Arc::clone(&errors);
        device.set_device_lost_callback(move |reason, message| {
            // Dropping the device on purpose is not a failure.
            if reason != wgpu::DeviceLostReason::Destroyed {
                record(&sink, GpuError::DeviceLost(format!("{reason:?}: {message}")));
            }
        });
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
            errors,
        })
    }

    /// What the adapter is (name, backend, type).
    pub fn adapter_info(&self) -> wgpu::AdapterInfo {
        self.adapter.get_info()
    }

    /// The first device error since the last call, if any.
    pub fn check(&self) -> Result<(), GpuError> {
        match self.errors.lock() {
            Ok(mut slot) => slot.take().map_or(Ok(()), Err),
            Err(poisoned) => poisoned.into_inner().take().map_or(Ok(()), Err),
        }
    }
}

fn record(sink: &Mutex<Option<GpuError>>, err: GpuError) {
    let mut slot = sink.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    if slot.is_none() {
        *slot = Some(err);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_adapter_is_an_error_that_says_what_to_do() {
        // Metal does not exist on Linux, so this instance has no adapter at all.
        #[cfg(not(target_vendor = "apple"))]
        {
            let err =
                GpuContext::new_headless_on(wgpu::Backends::METAL).expect_err("no Metal adapter on this platform");
            let msg = err.to_string();
            assert!(msg.contains("no GPU adapter found"), "{msg}");
            assert!(msg.contains("mesa-vulkan-drivers"), "{msg}");
            assert!(msg.contains("WGPU_BACKEND=gl"), "{msg}");
        }
    }
}
