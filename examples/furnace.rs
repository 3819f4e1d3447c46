use pathlab::bvh::Bvh;
use pathlab::gpu::GpuContext;
use pathlab::render::{RenderSettings, Renderer, Stop};
fn main() {
    let ctx = GpuContext::new(None).unwrap();
    for nolights in [false, true] {
        for depth in [1u32, 2, 3, 6] {
            let mut scene = pathlab::scene::builtin::furnace_sphere(0.5, 1.0, 2);
            if nolights {
                scene.area_lights.clear();
            }
            let bvh = Bvh::build(&scene.positions);
            let cam = scene.camera(None).unwrap();
            let s = RenderSettings { width: 32, height: 32, max_depth: depth, rr_depth: None, pass_spp: std::env::var("PASS").ok().map(|v| v.parse().unwrap()), ..Default::default() };
            let mut r = Renderer::new(&ctx, &scene, &bvh, &cam, &s).unwrap();
            r.render(Stop { spp: Some(64), time: None }, |_| {}).unwrap();
            let st = r.sums().unwrap().stats();
            let m: f64 = st.luminance_mean.iter().map(|&x| x as f64).sum::<f64>() / st.luminance_mean.len() as f64;
            println!("nolights {nolights} depth {depth}: mean {m:.4} expected {:.4}", pathlab::scene::builtin::furnace_expected(0.5, 1.0, depth));
        }
    }
}
