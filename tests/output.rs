//! Image output: exact sRGB PNG encoding, exact EXR round trips of every layer and attribute,
//! no NaN/Inf in files, and no file at all when a write cannot succeed.

use pathlab::output::{
    encode_srgb8, read_exr, write_exr, write_outputs, write_png, ImageMeta, Tonemap, EXR_META_KEYS,
};
use pathlab::stats::PixelStats;
use std::fs;
use std::path::{Path, PathBuf};

/// A fresh, empty directory for one test under Cargo's per-target scratch directory.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("output-tests")
        .join(name);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// The names of the entries of `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into())
        .collect();
    names.sort();
    names
}

/// The sRGB OETF (IEC 61966-2-1) in f64 and its 8-bit code, written independently of the crate.
fn srgb8_reference(linear: f64) -> u8 {
    let v = linear.clamp(0.0, 1.0);
    let e = if v <= 0.0031308 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (e * 255.0).round() as u8
}

/// A 3×2 statistics image with distinct, awkward values in every channel and layer.
fn synthetic_stats(n: u64) -> PixelStats {
    let mean = vec![
        [0.0, 1.0, 0.5],
        [0.18, 1.0e30, -0.25],
        [1.0e-40, 3.0e-8, 123456.79],
        [0.1, 0.2, 0.3],
        [f32::MIN_POSITIVE, 7.0, 0.999],
        [2.5, 1.0 / 3.0, 65504.0],
    ];
    let variance: Vec<[f32; 3]> = mean
        .iter()
        .enumerate()
        .map(|(i, m)| m.map(|v| v.abs() * 0.5 + i as f32))
        .collect();
    let std_error: Vec<[f32; 3]> = variance
        .iter()
        .map(|v| v.map(|x| (x as f64 / n as f64).sqrt() as f32))
        .collect();
    PixelStats {
        width: 3,
        height: 2,
        n,
        counts: None,
        luminance_mean: mean.iter().map(|&m| pathlab::stats::luminance(m)).collect(),
        luminance_variance: variance.iter().map(|&v| v[1]).collect(),
        mean,
        variance,
        std_error,
    }
}

fn synthetic_meta() -> ImageMeta {
    ImageMeta {
        spp: 37,
        seconds: 12.345678901234567,
        seed: u64::MAX - 5,
        adapter: "llvmpipe (LLVM 15.0.7, 256 bits)".into(),
        scene: "scènes/cornell—box.gltf".into(),
        extra: vec![
            ("integrator".into(), "path".into()),
            ("camera".into(), "0".into()),
        ],
    }
}

// PNG

#[test]
fn png_is_exact_srgb_encoding_of_known_values() {
    let dir = scratch("png_exact");
    let path = dir.join("known.png");
    // Row-major, top row first; every channel of every pixel differs so orientation and channel
    // order are checked too. 0.0031308 and 0.001 exercise the linear toe of the curve.
    let rgb = [
        [0.0, 1.0, 0.5],
        [0.18, 0.001, 0.0031308],
        [2.0, -1.0, 0.75],
        [0.04, 0.9, 0.3],
        [1.0e-6, 0.6, 0.01],
        [0.214, 0.05, 0.999],
    ];
    write_png(&path, 3, 2, &rgb, 0.0).unwrap();
    let image = image::open(&path).unwrap().to_rgb8();
    assert_eq!(image.dimensions(), (3, 2));
    for (i, pixel) in rgb.iter().enumerate() {
        let got = image.get_pixel(i as u32 % 3, i as u32 / 3).0;
        let want = pixel.map(|v| srgb8_reference(v as f64));
        assert_eq!(got, want, "pixel {i} of {pixel:?}");
    }
    // Hand-checked codes: 0.5 → 0.7354 → 188, 0.18 → 0.4614 → 118, 0.001 → 0.01292 → 3,
    // 0.0031308 → 0.04045 → 10, 2.0 clamps to 255 and −1 to 0.
    assert_eq!(image.get_pixel(0, 0).0, [0, 255, 188]);
    assert_eq!(image.get_pixel(1, 0).0, [118, 3, 10]);
    assert_eq!(image.get_pixel(2, 0).0[..2], [255, 0]);
    assert_eq!(
        [
            encode_srgb8(0.5),
            encode_srgb8(0.18),
            encode_srgb8(f32::NAN)
        ],
        [188, 118, 0]
    );
}

#[test]
fn png_exposure_scales_by_powers_of_two() {
    let dir = scratch("png_exposure");
    let path = dir.join("exposed.png");
    write_png(&path, 2, 1, &[[0.25, 0.125, 1.0], [0.0625, 4.0, 0.5]], 1.0).unwrap();
    let image = image::open(&path).unwrap().to_rgb8();
    assert_eq!(image.get_pixel(0, 0).0, [188, srgb8_reference(0.25), 255]);
    assert_eq!(image.get_pixel(1, 0).0, [srgb8_reference(0.125), 255, 255]);
    write_png(&path, 2, 1, &[[1.0, 0.5, 2.0], [0.25, 0.0, 4.0]], -2.0).unwrap();
    let image = image::open(&path).unwrap().to_rgb8();
    assert_eq!(
        image.get_pixel(0, 0).0,
        [srgb8_reference(0.25), srgb8_reference(0.125), 188]
    );
    assert_eq!(image.get_pixel(1, 0).0, [srgb8_reference(0.0625), 0, 255]);
    // A finite value that overflows under a huge exposure saturates; it is not "non-finite".
    write_png(&path, 1, 1, &[[3.0e38, 0.0, 0.0]], 100.0).unwrap();
    assert_eq!(
        image::open(&path).unwrap().to_rgb8().get_pixel(0, 0).0,
        [255, 0, 0]
    );
    let err = write_png(&path, 1, 1, &[[0.5; 3]], f32::NAN).unwrap_err();
    assert!(format!("{err:#}").contains("exposure"), "{err:#}");
}

#[test]
fn png_non_finite_values_are_written_as_zero() {
    let dir = scratch("png_non_finite");
    let path = dir.join("nan.png");
    let rgb = [
        [f32::NAN, 0.5, f32::INFINITY],
        [f32::NEG_INFINITY, 1.0, -f32::NAN],
    ];
    write_png(&path, 2, 1, &rgb, 0.0).unwrap();
    let image = image::open(&path).unwrap().to_rgb8();
    assert_eq!(image.get_pixel(0, 0).0, [0, 188, 0]);
    assert_eq!(image.get_pixel(1, 0).0, [0, 255, 0]);
}

#[test]
fn png_wrong_pixel_count_is_an_error_naming_the_path() {
    let dir = scratch("png_shape");
    let path = dir.join("short.png");
    let err = write_png(&path, 3, 2, &[[0.0; 3]; 5], 0.0).unwrap_err();
    let message = format!("{err:#}");
    assert!(
        message.contains("short.png") && message.contains("3x2"),
        "{message}"
    );
    assert!(write_png(&path, 0, 2, &[], 0.0).is_err());
    assert!(listing(&dir).is_empty());
}

// EXR

#[test]
fn exr_round_trips_every_layer_and_attribute_exactly() {
    let dir = scratch("exr_round_trip");
    let path = dir.join("stats.exr");
    let stats = synthetic_stats(37);
    let meta = synthetic_meta();
    write_exr(&path, &stats, &meta).unwrap();

    let image = read_exr(&path).unwrap();
    assert_eq!((image.width, image.height), (3, 2));
    // Bit-exact: compare the bit patterns so that 1e-40 (subnormal) and −0.25 count too.
    let bits = |v: &[[f32; 3]]| v.iter().map(|p| p.map(f32::to_bits)).collect::<Vec<_>>();
    assert_eq!(bits(&image.mean), bits(&stats.mean));
    assert_eq!(
        bits(image.variance.as_ref().unwrap()),
        bits(&stats.variance)
    );
    assert_eq!(
        bits(image.std_error.as_ref().unwrap()),
        bits(&stats.std_error)
    );
    // The luminance's own variance (covariances included), not one made from R, G and B.
    let lum_bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        lum_bits(image.luminance_variance.as_ref().unwrap()),
        lum_bits(&stats.luminance_variance)
    );
    assert_eq!(image.spp, Some(vec![37; 6]));

    let mut expected = meta.clone();
    expected.extra.sort();
    assert_eq!(image.meta().unwrap(), expected);
    assert_eq!(image.attributes["seed"], "18446744073709551610");
    assert_eq!(image.attributes["scene"], "scènes/cornell—box.gltf");
    for key in EXR_META_KEYS {
        assert!(image.attributes.contains_key(key), "attribute {key}");
    }
}

#[test]
fn exr_layout_as_seen_by_the_exr_crate() {
    use exr::prelude::*;
    let dir = scratch("exr_layout");
    let path = dir.join("layout.exr");
    let stats = synthetic_stats(1u64 << 40);
    write_exr(&path, &stats, &synthetic_meta()).unwrap();

    let image = read_all_flat_layers_from_file(&path).unwrap();
    assert_eq!(image.layer_data.len(), 1, "a single-part file");
    let layer = &image.layer_data[0];
    assert_eq!(layer.size, Vec2(3, 2));
    let names: Vec<String> = layer
        .channel_data
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    assert_eq!(
        names,
        [
            "B",
            "G",
            "R",
            "spp",
            "stderr.B",
            "stderr.G",
            "stderr.R",
            "stderr.Y",
            "variance.B",
            "variance.G",
            "variance.R",
            "variance.Y"
        ]
    );
    for channel in &layer.channel_data.list {
        match &channel.sample_data {
            FlatSamples::F32(_) => assert_ne!(channel.name.to_string(), "spp"),
            // 2^40 spp saturates the u32 channel; the text attribute keeps the exact count.
            FlatSamples::U32(values) => {
                assert_eq!(channel.name.to_string(), "spp");
                assert_eq!(values, &vec![u32::MAX; 6]);
            }
            FlatSamples::F16(_) => panic!("channel {} is half float", channel.name),
        }
    }
    let g = layer
        .channel_data
        .list
        .iter()
        .find(|c| c.name.eq("variance.G"))
        .unwrap();
    let expected: Vec<f32> = stats.variance.iter().map(|v| v[1]).collect();
    assert_eq!(g.sample_data.values_as_f32().collect::<Vec<_>>(), expected);
    match layer.attributes.other.get(&Text::from("spp")) {
        Some(AttributeValue::Text(text)) => assert_eq!(text.to_string(), (1u64 << 40).to_string()),
        other => panic!("spp attribute is {other:?}"),
    }
    assert!(layer
        .attributes
        .software_name
        .as_ref()
        .unwrap()
        .to_string()
        .starts_with("pathlab"));

    // A generic RGBA reader (what a viewer does) sees the mean as the default RGB layer.
    let rgba = read_first_rgba_layer_from_file(
        &path,
        |resolution, _| vec![[0.0f32; 4]; resolution.area()],
        |pixels, position, (r, g, b, a): (f32, f32, f32, f32)| {
            pixels[position.y() * 3 + position.x()] = [r, g, b, a];
        },
    )
    .unwrap();
    for (i, pixel) in rgba.layer_data.channel_data.pixels.iter().enumerate() {
        assert_eq!(pixel[..3], stats.mean[i], "pixel {i}");
        assert_eq!(pixel[3], 1.0, "no alpha channel: opaque");
    }
}

#[test]
fn exr_non_finite_values_are_written_as_zero() {
    let dir = scratch("exr_non_finite");
    let path = dir.join("nan.exr");
    let mut stats = synthetic_stats(4);
    stats.mean[0] = [f32::NAN, f32::INFINITY, 1.0];
    stats.variance[1] = [f32::NEG_INFINITY, 2.0, f32::NAN];
    stats.std_error[2] = [3.0, f32::INFINITY, f32::NAN];
    write_exr(&path, &stats, &synthetic_meta()).unwrap();
    let image = read_exr(&path).unwrap();
    let all = image
        .mean
        .iter()
        .chain(image.variance.as_ref().unwrap())
        .chain(image.std_error.as_ref().unwrap());
    assert!(all.flatten().all(|v| v.is_finite()));
    assert_eq!(image.mean[0], [0.0, 0.0, 1.0]);
    assert_eq!(image.variance.as_ref().unwrap()[1], [0.0, 2.0, 0.0]);
    assert_eq!(image.std_error.as_ref().unwrap()[2], [3.0, 0.0, 0.0]);
}

#[test]
fn exr_without_error_estimate_omits_the_error_layers() {
    // n = 1: the in-memory standard error is +∞ ("unknown"); the file carries no made-up value.
    let dir = scratch("exr_one_sample");
    let path = dir.join("one.exr");
    let mut stats = synthetic_stats(1);
    stats.variance = vec![[0.0; 3]; 6];
    stats.std_error = vec![[f32::INFINITY; 3]; 6];
    write_exr(
        &path,
        &stats,
        &ImageMeta {
            spp: 1,
            ..synthetic_meta()
        },
    )
    .unwrap();
    let image = read_exr(&path).unwrap();
    assert_eq!(image.mean, stats.mean);
    assert_eq!(image.variance, None);
    assert_eq!(image.std_error, None);
    assert_eq!(image.spp, Some(vec![1; 6]));
}

#[test]
fn exr_bad_metadata_key_errors_before_touching_an_existing_file() {
    let dir = scratch("exr_bad_key");
    let path = dir.join("keep.exr");
    write_exr(&path, &synthetic_stats(4), &synthetic_meta()).unwrap();
    let before = fs::read(&path).unwrap();
    for key in ["channels", "spp", "", "owner"] {
        let meta = ImageMeta {
            extra: vec![(key.into(), "x".into())],
            ..synthetic_meta()
        };
        let err = write_exr(&path, &synthetic_stats(9), &meta).unwrap_err();
        let message = format!("{err:#}");
        assert!(
            message.contains("keep.exr") && message.contains(&format!("`{key}`")),
            "{message}"
        );
    }
    assert_eq!(
        fs::read(&path).unwrap(),
        before,
        "the old file is untouched"
    );
    assert_eq!(listing(&dir), ["keep.exr"], "no temporary file left behind");
}

#[test]
fn exr_from_another_writer_reads_as_rgb_mean_without_meta() {
    // A half-float RGBA reference such as other renderers write: RGB comes back as f32, there
    // are no pathlab layers, and asking for pathlab metadata is a clear error.
    let dir = scratch("exr_foreign");
    let path = dir.join("reference.exr");
    exr::prelude::write_rgba_file(&path, 2, 2, |x, y| {
        let v = exr::prelude::f16::from_f32((x + 2 * y) as f32 * 0.25);
        (
            v,
            v,
            exr::prelude::f16::from_f32(2.0),
            exr::prelude::f16::from_f32(1.0),
        )
    })
    .unwrap();
    let image = read_exr(&path).unwrap();
    assert_eq!(
        image.mean,
        [
            [0.0, 0.0, 2.0],
            [0.25, 0.25, 2.0],
            [0.5, 0.5, 2.0],
            [0.75, 0.75, 2.0]
        ]
    );
    assert_eq!(
        (image.variance, image.std_error, image.spp),
        (None, None, None)
    );
    let err = read_exr(&path).unwrap().meta().unwrap_err();
    assert!(err.to_string().contains("`spp`"), "{err}");
}

#[test]
fn read_exr_errors_name_the_file() {
    let dir = scratch("exr_read_errors");
    let missing = dir.join("missing.exr");
    let err = read_exr(&missing).unwrap_err();
    assert!(format!("{err:#}").contains("missing.exr"), "{err:#}");
    let not_exr = dir.join("picture.exr");
    fs::write(&not_exr, b"not an exr file").unwrap();
    let err = read_exr(&not_exr).unwrap_err();
    assert!(format!("{err:#}").contains("picture.exr"), "{err:#}");
}

// Dispatch and failure handling

#[test]
fn write_outputs_dispatches_by_extension() {
    let dir = scratch("dispatch");
    let stats = synthetic_stats(16);
    let paths = [dir.join("a.png"), dir.join("b.EXR")];
    write_outputs(&paths, &stats, &synthetic_meta(), 0.0, Tonemap::Clamp).unwrap();
    assert_eq!(listing(&dir), ["a.png", "b.EXR"]);
    let png = image::open(&paths[0]).unwrap().to_rgb8();
    for (i, mean) in stats.mean.iter().enumerate() {
        let want = mean.map(|v| srgb8_reference(v as f64));
        assert_eq!(
            png.get_pixel(i as u32 % 3, i as u32 / 3).0,
            want,
            "pixel {i}"
        );
    }
    assert_eq!(read_exr(&paths[1]).unwrap().mean, stats.mean);
}

#[test]
fn unknown_extension_errors_and_writes_nothing() {
    let dir = scratch("unknown_extension");
    let stats = synthetic_stats(16);
    for bad in ["image.tiff", "image", "image.png.bak"] {
        let paths = [dir.join("first.png"), dir.join("second.exr"), dir.join(bad)];
        let err =
            write_outputs(&paths, &stats, &synthetic_meta(), 0.0, Tonemap::Clamp).unwrap_err();
        assert!(format!("{err:#}").contains(bad), "{err:#}");
        assert!(
            listing(&dir).is_empty(),
            "nothing written for {bad}: {:?}",
            listing(&dir)
        );
    }
    // The single-format writers refuse the other format's extension.
    assert!(write_png(&dir.join("x.exr"), 1, 1, &[[0.0; 3]], 0.0).is_err());
    assert!(write_exr(&dir.join("x.png"), &stats, &synthetic_meta()).is_err());
    assert!(listing(&dir).is_empty());
}

#[test]
fn unwritable_paths_are_errors_naming_the_path() {
    let dir = scratch("unwritable");
    let stats = synthetic_stats(16);
    let meta = synthetic_meta();

    // Missing directory: named in the error, checked before any other file is written.
    let missing = dir.join("no_such_dir").join("out.exr");
    let paths = [dir.join("ok.png"), missing.clone()];
    let err = write_outputs(&paths, &stats, &meta, 0.0, Tonemap::Clamp).unwrap_err();
    let message = format!("{err:#}");
    assert!(
        message.contains("no_such_dir") && message.contains("out.exr"),
        "{message}"
    );
    assert!(
        listing(&dir).is_empty(),
        "ok.png must not be written either"
    );

    // A regular file where a directory should be (fails even for root).
    fs::write(dir.join("file"), b"x").unwrap();
    let under_file = dir.join("file").join("out.png");
    let err = write_png(&under_file, 3, 2, &stats.mean, 0.0).unwrap_err();
    assert!(format!("{err:#}").contains("out.png"), "{err:#}");

    // The target is an existing directory: the rename fails, the temporary file is removed.
    fs::create_dir(dir.join("taken.exr")).unwrap();
    let err = write_exr(&dir.join("taken.exr"), &stats, &meta).unwrap_err();
    assert!(format!("{err:#}").contains("taken.exr"), "{err:#}");
    assert_eq!(
        listing(&dir),
        ["file", "taken.exr"],
        "no temporary file left behind"
    );
}
