use pathlab::integrator::Estimator;
use pathlab::render::kernel::{kernel, KernelFeatures};
use pathlab::sampler::SamplerKind;
#[test]
fn sizes() {
    let (mut old_src, mut old_out, mut new_out, mut n) = (0usize, 0usize, 0usize, 0);
    let (mut spv_old, mut spv_new) = (0usize, 0usize);
    let mut worst = (0.0f64, String::new());
    for &area_lights in &[false, true] {
        for &sampler in SamplerKind::ALL {
            for bf in [None, Some(32u32)] {
                for e in Estimator::all() {
                    let f = KernelFeatures { area_lights, sampler, brute_force: bf };
                    let name = format!("{}-{}", f.name(), e.name().replace('/', "-"));
                    let Ok(src) = std::fs::read_to_string(format!("/tmp/kernels-before/{name}.wgsl")) else { continue };
                    let m = naga::front::wgsl::parse_str(&src).unwrap();
                    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), Default::default()).validate(&m).unwrap();
                    let o = naga::back::wgsl::write_string(&m, &info, naga::back::wgsl::WriterFlags::empty()).unwrap();
                    let kk = kernel(&f, &e, &Default::default()).unwrap();
                    let k = kk.wgsl().unwrap();
                    let spv = |m: &naga::Module| {
                        let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), Default::default()).validate(m).unwrap();
                        let (m, info) = naga::back::pipeline_constants::process_overrides(m, &info, Some((naga::ShaderStage::Compute, "render")), &Default::default()).unwrap();
                        let (m, info) = (m.as_ref(), info.as_ref());
                        let opts = naga::back::spv::Options { flags: naga::back::spv::WriterFlags::empty(), ..Default::default() };
                        let pipe = naga::back::spv::PipelineOptions { shader_stage: naga::ShaderStage::Compute, entry_point: "render".into() };
                        naga::back::spv::write_vec(m, info, &opts, Some(&pipe)).unwrap().len() * 4
                    };
                    let (so, sn) = (spv(&m), spv(&kk.module));
                    spv_old += so; spv_new += sn;
                    if name.starts_with("path+area_lights+independent") || name.contains("brute_force(32)-path") { eprintln!("{name}: SPIR-V old {so} B new {sn} B"); }
                    old_src += src.len(); old_out += o.len(); new_out += k.len(); n += 1;
                    let r = k.len() as f64 / o.len() as f64;
                    if r > worst.0 { worst = (r, name.clone()); }
                    if name.starts_with("path+area_lights+independent") { eprintln!("{name}: old source {} B, old as naga writes it {} B, new {} B", src.len(), o.len(), k.len()); }
                }
            }
        }
    }
    eprintln!("SPIR-V (no debug names) over all variants: old {spv_old} B, new {spv_new} B");
    eprintln!("{n} variants: old sources {old_src} B, old written by naga {old_out} B, new composed written by naga {new_out} B; worst new/old {:.3} ({})", worst.0, worst.1);
}
