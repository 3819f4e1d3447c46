// ---------------------------------------------------------------------------------------------
// Tone mapping for display: linear RGB (already exposed) to display-linear RGB in [0, 1]. The
// Rust twin, with the curves' sources and why `neutral` is the default: src/output/tonemap.rs;
// `kind` is `Tonemap::index` (0 neutral, 1 agx, 2 aces, 3 clamp).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::output::tonemap

fn tonemap_aces(x: vec3<f32>) -> vec3<f32> {
    return (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14);
}

// Khronos PBR Neutral.
fn tonemap_neutral(c_in: vec3<f32>) -> vec3<f32> {
    let start_compression = 0.8 - 0.04;
    let desaturation = 0.15;
    let x = min(c_in.r, min(c_in.g, c_in.b));
    var offset = 0.04;
    if x < 0.08 {
        offset = x - 6.25 * x * x;
    }
    var c = c_in - offset;
    let peak = max(c.r, max(c.g, c.b));
    if peak < start_compression {
        return c;
    }
    let d = 1.0 - start_compression;
    let new_peak = 1.0 - d * d / (peak + d - start_compression);
    c = c * (new_peak / peak);
    let g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    return c * (1.0 - g) + new_peak * g;
}

fn agx_contrast(x: vec3<f32>) -> vec3<f32> {
    let x2 = x * x;
    let x4 = x2 * x2;
    return 15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232;
}

fn tonemap_agx(c: vec3<f32>) -> vec3<f32> {
    // Columns (WGSL matrices are column-major): the transposes of the Rust twin's rows.
    let inset = mat3x3<f32>(
        vec3<f32>(0.84247906, 0.042328242, 0.042375655),
        vec3<f32>(0.0784336, 0.87846864, 0.0784336),
        vec3<f32>(0.079223745, 0.07916613, 0.87914297),
    );
    let outset = mat3x3<f32>(
        vec3<f32>(1.196879, -0.05289685, -0.052971635),
        vec3<f32>(-0.09802088, 1.1519031, -0.09804345),
        vec3<f32>(-0.09902974, -0.09896118, 1.1510737),
    );
    let min_ev = -12.473931;
    let max_ev = 4.026069;
    let ev = clamp(log2(max(inset * c, vec3<f32>(1e-10))), vec3<f32>(min_ev), vec3<f32>(max_ev));
    let v = agx_contrast((ev - min_ev) / (max_ev - min_ev));
    return pow(max(outset * v, vec3<f32>(0.0)), vec3<f32>(2.2));
}

// Display-linear RGB in [0, 1] of linear `c`; negative components count as 0, those beyond
// 1e18 as 1e18 (the caller has replaced NaN).
fn tonemap(kind: u32, c_in: vec3<f32>) -> vec3<f32> {
    let c = clamp(c_in, vec3<f32>(0.0), vec3<f32>(1e18));
    var out = c;
    switch kind {
        case 0u: {
            out = tonemap_neutral(c);
        }
        case 1u: {
            out = tonemap_agx(c);
        }
        case 2u: {
            out = tonemap_aces(c);
        }
        default: {}
    }
    return clamp(out, vec3<f32>(0.0), vec3<f32>(1.0));
}
