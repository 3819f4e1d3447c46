//! Every kernel variant the host can assemble is valid WGSL, checked by naga without a GPU.

use pathlab::render::kernel::{path_kernel_source, KernelFeatures};
use pathlab::sampler::SamplerKind;

fn validate(name: &str, src: &str) {
    if let Err(e) = pathlab::render::kernel::validate_wgsl(name, src) {
        panic!("{e}");
    }
}

#[test]
fn every_path_kernel_variant_validates() {
    for area_lights in [false, true] {
        for &sampler in SamplerKind::ALL {
            for brute_force in [None, Some(1), Some(32), Some(256)] {
                let f = KernelFeatures {
                    area_lights,
                    sampler,
                    brute_force,
                };
                validate(&f.name(), &path_kernel_source(&f));
            }
        }
    }
}

#[test]
fn light_sampling_code_is_left_out_without_area_lights() {
    let with = path_kernel_source(&KernelFeatures::ALL);
    let without = path_kernel_source(&KernelFeatures {
        area_lights: false,
        ..KernelFeatures::ALL
    });
    assert!(with.contains("var<storage, read> lights"));
    assert!(!without.contains("var<storage, read> lights"));
    assert!(!without.contains("alias"));
    assert!(without.len() < with.len());
}
