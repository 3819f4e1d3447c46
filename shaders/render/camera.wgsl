// ---------------------------------------------------------------------------------------------
// Pinhole camera: a ray through a uniformly jittered point of the pixel's area.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::render::camera

#import pathlab::render::common::params

fn camera_ray_dir(px: vec2<u32>, jitter: vec2<f32>) -> vec3<f32> {
    let ndc = (vec2<f32>(px) + jitter) / vec2<f32>(f32(params.width), f32(params.height)) * 2.0 - 1.0;
    let x = ndc.x * params.tan_half_fov * params.aspect;
    let y = -ndc.y * params.tan_half_fov;
    return normalize(params.cam_forward + x * params.cam_right + y * params.cam_up);
}
