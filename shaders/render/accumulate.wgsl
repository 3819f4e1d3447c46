// ---------------------------------------------------------------------------------------------
// Progressive accumulator, GPU half: per pixel, the f32 sums of the samples and of their squares
// (rgb + luminance in w) since the host last folded them into its f64 totals. Each invocation
// workgroup first sums its dispatch's samples, so a buffer entry takes one addition per dispatch,
// and the host folds (and clears) the buffers every `FOLD_ADDITIONS` additions to an entry
// (src/render/mod.rs): f32 never holds more than 32 additions' worth, f64 holds the rest. (Compensated Kahan sums in f32 are
// not an option: lavapipe's LLVM reassociates the compensation away.)
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::render::accumulate

@group(1) @binding(1) var<storage, read_write> acc_sum: array<vec4<f32>>;
@group(1) @binding(2) var<storage, read_write> acc_sq: array<vec4<f32>>;
// [0]: rays cast (when counting), [1]: samples that were not finite and were dropped.
@group(1) @binding(3) var<storage, read_write> counters: array<atomic<u32>, 4>;

fn accumulate(pixel: u32, sum: vec4<f32>, sq: vec4<f32>) {
    acc_sum[pixel] += sum;
    acc_sq[pixel] += sq;
}
