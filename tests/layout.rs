//! Host and shader structs must not drift: every struct the host uploads is compared, field by
//! field, with its WGSL twin as naga lays it out.

use pathlab::render::kernel::{self, KernelFeatures, Params};
use pathlab::render::scene_data::{GpuLight, GpuMaterial, ShadeTri};
use std::mem::{offset_of, size_of};

/// (member name, offset) of the WGSL struct `name`, and its size.
fn wgsl_layout(module: &naga::Module, name: &str) -> (Vec<(String, u32)>, u32) {
    for (_, ty) in module.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, span } = &ty.inner {
                let m = members
                    .iter()
                    .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                    .collect();
                return (m, *span);
            }
        }
    }
    panic!("struct {name} not found in the kernel source");
}

fn check(module: &naga::Module, name: &str, size: usize, rust: &[(&str, usize)]) {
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
    let src = kernel::path_kernel_source(&KernelFeatures::ALL);
    let module = naga::front::wgsl::parse_str(&src).expect("kernel parses");
    check(
        &module,
        "Params",
        size_of::<Params>(),
        fields!(Params: cam_pos, tan_half_fov, cam_forward, aspect, cam_right, max_depth, cam_up,
            rr_depth, width, height, spp, sample_base, seed, light_count, scene_scale, total_spp,
            rect_corner, rect_area, rect_edge_u, rect_two_sided, rect_edge_v, _rect_pad0,
            rect_normal, _rect_pad1, rect_emission, _rect_pad2, row_offset,
            slices),
    );
    check(
        &module,
        "ShadeTri",
        size_of::<ShadeTri>(),
        fields!(ShadeTri: n0, material, n1, light_pmf, n2, area, ng, _pad),
    );
    check(
        &module,
        "Material",
        size_of::<GpuMaterial>(),
        fields!(GpuMaterial: base_color, emission),
    );
    check(
        &module,
        "Light",
        size_of::<GpuLight>(),
        fields!(GpuLight: p0, tri, e1, threshold, e2, alias_index),
    );
}

/// The BVH's WGSL structs pack fields into vectors (their names differ from the Rust fields), so
/// their sizes are compared here and the field offsets against the layout constants in
/// tests/bvh.rs.
#[test]
fn bvh_structs_match_their_wgsl_twins_in_size() {
    let module = naga::front::wgsl::parse_str(pathlab::render::kernel::BVH_TRAVERSE)
        .expect("traversal parses");
    let (_, node) = wgsl_layout(&module, "bvh_Node");
    let (_, tri) = wgsl_layout(&module, "bvh_Tri");
    assert_eq!(node as usize, size_of::<pathlab::bvh::GpuNode>());
    assert_eq!(tri as usize, size_of::<pathlab::bvh::GpuTriangle>());
}
