// ---------------------------------------------------------------------------------------------
// The camera ray's first hit, for the integrators that estimate something there (direct,
// irradiance): the hit triangle's shading data, its frame seen from the camera, and the hit
// point moved off the surface toward the camera (where rays to the lights start).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::integrator::first_hit

#import pathlab::render::common::{params, F32_MAX, MISS, offset_ray}
#import pathlab::render::camera::camera_ray_dir
#import pathlab::render::scene::{ShadeTri, Frame, surface_frame}
#import pathlab::sampler::{Sampler, sampler_next_2d}
#import pathlab::trace::{trace_closest, hit_shade}

struct FirstHit {
    // False when the camera ray leaves the scene (then nothing else is set).
    found: bool,
    st: ShadeTri,
    frame: Frame,
    x: vec3<f32>,
}

// Takes the pixel-area jitter from the sampler; counts the camera ray in `rays`.
fn first_hit(px: vec2<u32>, s: ptr<function, Sampler>, rays: ptr<function, u32>) -> FirstHit {
    var out: FirstHit;
    out.found = false;
    let dir = camera_ray_dir(px, sampler_next_2d(s));
    *rays += 1u;
    let hit = trace_closest(params.cam_pos, dir, F32_MAX);
    if hit.tri == MISS {
        return out;
    }
    out.found = true;
    out.st = hit_shade(hit);
    out.frame = surface_frame(out.st, vec2<f32>(hit.u, hit.v), -dir);
    out.x = offset_ray(params.cam_pos + hit.t * dir, out.frame.ng);
    return out;
}
