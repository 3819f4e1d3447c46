// ---------------------------------------------------------------------------------------------
// The preview's display pass: the running mean of the accumulator, tone mapped as the PNG
// writer does (scale by 2^exposure, the --tonemap curve, the sRGB transfer function), drawn
// over the whole target with one triangle. The mean is the host's folded sums plus the GPU's
// unfolded ones, over the samples per pixel; each target pixel shows the accumulator pixel under
// it (nearest), so a window of the accumulator's size shows it one to one. While a pass runs as
// tiles of rows, the rows it has reached have more samples than the others.
//
// Over the top-left corner of the target it composites the statistics overlay (see
// src/preview/overlay.rs): a one-channel image, 0 for the box (the frame darkened there) and 1
// for a lit font pixel (white), one texel per target pixel. Saved images never go through this.
// ---------------------------------------------------------------------------------------------

#import pathlab::output::tonemap::tonemap

struct Display {
    // Accumulator size in pixels.
    image: vec2<u32>,
    // Target (window) size in pixels.
    view: vec2<u32>,
    // 1 / samples per pixel; 0 before the first pass.
    inv_n: f32,
    // 2^exposure.
    scale: f32,
    // Rows above this one have the samples of the pass in progress already (tiles of rows) ...
    split_row: u32,
    // ... and 1 / their samples per pixel.
    inv_n_above: f32,
    // The unfolded sums are this many copies of the image (the render kernel's sample slices),
    // in units of the radiance scale emission was uploaded with.
    slices: u32,
    unfolded_scale: f32,
    // Overlay size in target pixels; 0×0 when it is hidden or empty.
    overlay: vec2<u32>,
    // The tone-mapping curve (`Tonemap::index`; shaders/output/tonemap.wgsl).
    curve: u32,
    curve_pad: u32,
}

@group(0) @binding(0) var<uniform> display: Display;
// The GPU's f32 sums since the last fold (rgb + luminance), as the render kernel leaves them.
@group(0) @binding(1) var<storage, read> unfolded: array<vec4<f32>>;
// The host's f64 totals of the folded samples, as f32.
@group(0) @binding(2) var<storage, read> folded: array<vec4<f32>>;
// The overlay image (R8Unorm), at least 1×1.
@group(1) @binding(0) var overlay: texture_2d<f32>;

// How much of the frame shows through the overlay's box.
const BOX_SHOW: f32 = 0.35;

@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

// Clamp to [0, 1], then IEC 61966-2-1, as `linear_to_srgb` in src/output/png.rs.
fn srgb(v: f32) -> f32 {
    let c = clamp(v, 0.0, 1.0);
    if c <= 0.0031308 {
        return 12.92 * c;
    }
    return 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

@fragment
fn fs(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let image = vec2<f32>(display.image);
    let px = min(vec2<u32>(pos.xy * image / vec2<f32>(display.view)), display.image - 1u);
    let i = px.y * display.image.x + px.x;
    let inv_n = select(display.inv_n, display.inv_n_above, px.y < display.split_row);
    var u = vec3<f32>(0.0);
    for (var z = 0u; z < display.slices; z++) {
        u += unfolded[i + z * display.image.x * display.image.y].rgb;
    }
    let mean = (u * display.unfolded_scale + folded[i].rgb) * inv_n * display.scale;
    let shown = tonemap(display.curve, mean);
    var rgb = vec3<f32>(srgb(shown.r), srgb(shown.g), srgb(shown.b));
    let t = vec2<u32>(pos.xy);
    if all(t < display.overlay) {
        let ink = textureLoad(overlay, t, 0).r;
        rgb = mix(rgb * BOX_SHOW, vec3<f32>(1.0), ink);
    }
    return vec4<f32>(rgb, 1.0);
}
