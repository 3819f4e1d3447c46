// ---------------------------------------------------------------------------------------------
// Stand-in for lights.wgsl in scenes without area lights: no light buffer is bound and no light
// sampling code is compiled. Paths still pick up emission they hit (there is none to hit).
// ---------------------------------------------------------------------------------------------

fn light_pdf(st: ShadeTri, dist: f32, cos_l: f32) -> f32 {
    return 0.0;
}

fn direct_light(x: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, u: vec4<f32>, rays: ptr<function, u32>) -> vec3<f32> {
    return vec3<f32>(0.0);
}
