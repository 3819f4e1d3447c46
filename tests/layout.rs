//! Host and shader structs must not drift: every struct the host uploads is compared, field by
//! field, with its WGSL twin as naga lays it out.

use pathlab::light::environment::GpuEnvTexel;
use pathlab::light::punctual::GpuPunctual;
use pathlab::render::kernel::{self, KernelFeatures, Params};
use pathlab::render::scene_data::{GpuLight, GpuMaterial, ShadeTri};
use pathlab::shader::Kernel;
use std::mem::{offset_of, size_of};

/// (member name, offset) of the WGSL struct `name` in the composed kernel, and its size.
fn wgsl_layout(kernel: &Kernel, name: &str) -> (Vec<(String, u32)>, u32) {
    kernel
        .struct_layout(name)
        .unwrap_or_else(|| panic!("struct {name} not found in the kernel"))
}

fn check(module: &Kernel, name: &str, size: usize, rust: &[(&str, usize)]) {
    let (members, span) = wgsl_layout(module, name);
    assert_eq!(
        span as usize, size,
        "{name}: WGSL size {span}, Rust size {size}"
    );
    let wgsl: Vec<(String, usize)> = members.into_iter().map(|(n, o)| (n, o as usize)).collect();
    let rust: Vec<(String, usize)> = rust.iter().map(|(n, o)| (n.to_string(), *o)).collect();
    assert_eq!(
        wgsl, rust,
        "{name}: members (name, offset) differ between WGSL and Rust"
    );
}

macro_rules! fields {
    ($t:ty: $($f:ident),*) => { &[$((stringify!($f), offset_of!($t, $f))),*] };
}

#[test]
fn render_structs_match_their_wgsl_twins() {
    let module = kernel::kernel(
        &KernelFeatures {
            env: kernel::EnvFeature::Map,
            punctual: true,
            ..KernelFeatures::ALL
        },
        &Default::default(),
        &Default::default(),
    )
    .expect("the general kernel composes");
    check(
        &module,
        "Params",
        size_of::<Params>(),
        fields!(Params: cam_pos, tan_half_fov, cam_forward, aspect, cam_right, max_depth, cam_up,
            rr_depth, width, height, spp, sample_base, seed, light_count, scene_scale, total_spp,
            rect_corner, rect_area, rect_edge_u, rect_two_sided, rect_edge_v, rect_pad_a,
            rect_normal, rect_pad_b, rect_emission, rect_pad_c, row_offset,
            slices, env_width, env_height, env_radiance, env_rotation, env_light_prob,
            env_background, punctual_count, punctual_prob, plan_full, plan_partial_first,
            plan_partial_count, plan_pad),
    );
    check(
        &module,
        "Punctual",
        size_of::<GpuPunctual>(),
        fields!(GpuPunctual: position, kind, direction, range, intensity, pmf, angle_scale,
            angle_offset, threshold, alias_index),
    );
    check(
        &module,
        "EnvTexel",
        size_of::<GpuEnvTexel>(),
        fields!(GpuEnvTexel: radiance, pmf, threshold, alias_index, pad_a, pad_b),
    );
    check(
        &module,
        "ShadeTri",
        size_of::<ShadeTri>(),
        fields!(ShadeTri: normal_a, material, normal_b, light_pmf, normal_c, area, ng, _pad),
    );
    check(
        &module,
        "Material",
        size_of::<GpuMaterial>(),
        fields!(GpuMaterial: base_color, emission, metallic, roughness, normal_scale, alpha_cutoff, textures),
    );
    check(
        &module,
        "Light",
        size_of::<GpuLight>(),
        fields!(GpuLight: corner, tri, edge_a, threshold, edge_b, alias_index),
    );
}

/// The BVH's WGSL structs pack fields into vectors (their names differ from the Rust fields), so
/// their sizes are compared here, in both of the traversal's layouts (32-bit loads, and 64-bit
/// ones with shader def BVH_INT64), and the field offsets against the layout constants in
/// tests/bvh.rs.
#[test]
fn bvh_structs_match_their_wgsl_twins_in_size() {
    for int64 in [false, true] {
        let module =
            pathlab::bvh::gpu::raycast_kernel(int64).expect("the ray-cast kernel composes");
        let (_, node) = wgsl_layout(&module, "bvh_Node");
        let (_, tri) = wgsl_layout(&module, "bvh_Tri");
        assert_eq!(
            node as usize,
            size_of::<pathlab::bvh::WideNode>(),
            "int64 {int64}"
        );
        assert_eq!(
            tri as usize,
            size_of::<pathlab::bvh::GpuTriangleVerts>(),
            "int64 {int64}"
        );
        let tails = module
            .module
            .global_variables
            .iter()
            .find(|(_, g)| g.name.as_deref() == Some("bvh_tri_tails"))
            .map(|(_, g)| g)
            .expect("bvh_tri_tails");
        assert_eq!(
            tails.binding.as_ref().map(|b| (b.group, b.binding)),
            Some((0, pathlab::bvh::BINDING_TRI_TAILS))
        );
        let naga::TypeInner::Array { stride, .. } = module.module.types[tails.ty].inner else {
            panic!("bvh_tri_tails is not an array");
        };
        assert_eq!(
            stride as usize,
            size_of::<pathlab::bvh::GpuTriangleTail>(),
            "int64 {int64}"
        );
    }
}
