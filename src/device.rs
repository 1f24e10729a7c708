//! The CPU devices v2g computes on (burn's ndarray backend).

use burn::tensor::Device;

/// Plain CPU device, for inference.
#[allow(deprecated)] // burn 0.22 prefers `flex`; the project's backend is burn-ndarray.
pub fn cpu() -> Device {
    Device::ndarray()
}

/// CPU device with autodiff, its random generator seeded.
#[allow(deprecated)] // as above
pub fn cpu_autodiff(seed: u64) -> Device {
    let device = Device::ndarray().autodiff();
    device.seed(seed);
    device
}
