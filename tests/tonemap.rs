//! The tone-mapping curves (src/output/tonemap.rs): the WGSL twin (shaders/output/tonemap.wgsl,
//! used by the preview window) computes what the Rust twin computes, on a grid of colours from
//! black to far beyond white, within 2e-6 plus 1e-4 relative (f32 transcendental functions
//! differ by a few ulps between the host and llvmpipe), and `render --tonemap` writes the curve.

mod common;

use pathlab::gpu::util::{
    compute_pipeline, read_pod, run_once, storage_buffer, storage_buffer_zeroed,
};
use pathlab::output::Tonemap;

const KERNEL: &str = r#"
#import pathlab::output::tonemap::tonemap
@group(0) @binding(0) var<storage, read> input: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= arrayLength(&input) {
        return;
    }
    let c = input[i];
    out[i] = vec4<f32>(tonemap(u32(c.w), c.xyz), 0.0);
}
"#;

#[test]
fn wgsl_curves_match_the_rust_twin() {
    let ctx = common::ctx();
    let mut inputs: Vec<[f32; 4]> = Vec::new();
    for t in Tonemap::ALL {
        for i in 0..24 {
            for j in 0..6 {
                let v = (i as f32 * 0.75 - 14.0).exp2();
                let c = [v, v * (0.2 + 0.15 * j as f32), v * (1.0 - 0.15 * j as f32)];
                inputs.push([c[0], c[1], c[2], t.index() as f32]);
            }
        }
        inputs.push([0.0, 0.0, 0.0, t.index() as f32]);
        inputs.push([-1.0, 0.5, 1e30, t.index() as f32]);
    }
    let kernel = pathlab::shader::Composition::inline("tonemap twin", KERNEL)
        .compose()
        .unwrap();
    let pipeline = compute_pipeline(ctx, "tonemap twin", &kernel, "main").unwrap();
    let usage = wgpu::BufferUsages::empty();
    let in_buf = storage_buffer(ctx, "colours", bytemuck::cast_slice(&inputs), usage).unwrap();
    let out_buf = storage_buffer_zeroed(
        ctx,
        "mapped",
        (inputs.len() * 16) as u64,
        wgpu::BufferUsages::COPY_SRC,
    )
    .unwrap();
    run_once(
        ctx,
        &pipeline,
        0,
        &[(0, &in_buf), (1, &out_buf)],
        [inputs.len().div_ceil(64) as u32, 1, 1],
    )
    .unwrap();
    let gpu: Vec<[f32; 4]> = read_pod(ctx, &out_buf, inputs.len()).unwrap();
    for (c, g) in inputs.iter().zip(&gpu) {
        let t = Tonemap::ALL[c[3] as usize];
        let want = t.apply([c[0], c[1], c[2]]);
        for k in 0..3 {
            assert!(
                (g[k] - want[k]).abs() <= 2e-6 + 1e-4 * want[k].abs(),
                "{t:?} of {c:?}: WGSL {g:?}, Rust {want:?}"
            );
            assert!((0.0..=1.0).contains(&g[k]));
        }
    }
}

#[test]
fn render_writes_the_chosen_curve() {
    // The built-in Cornell box's back wall at 16 spp: one render per curve, the PNG read back
    // against the curve applied to the EXR's linear mean (within one 8-bit level).
    let dir = common::temp_dir("tonemap");
    for t in Tonemap::ALL {
        let (png, exr) = (
            dir.join(format!("{}.png", t.name())),
            dir.join(format!("{}.exr", t.name())),
        );
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_pathlab"))
            .args([
                "render",
                "--width",
                "16",
                "--spp",
                "4",
                "-q",
                "--tonemap",
                t.name(),
                "-o",
            ])
            .arg(&png)
            .arg("-o")
            .arg(&exr)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let img = image::open(&png).unwrap().to_rgb8();
        let linear = pathlab::output::read_exr(&exr).unwrap();
        for (k, p) in img.pixels().enumerate() {
            let want = t.apply(linear.mean[k]).map(pathlab::output::encode_srgb8);
            for c in 0..3 {
                assert!(
                    p.0[c].abs_diff(want[c]) <= 1,
                    "{t:?} pixel {k}: PNG {:?}, curve of the EXR {want:?}",
                    p.0
                );
            }
        }
    }
}
