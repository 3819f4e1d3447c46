//! Small EXR files in every compression the `exr` crate writes, scan lines and tiles (one
//! mip-mapped), f16/f32/u32 samples, RGB, luminance-only, pathlab's error layers, several
//! layers and attributes of several types: seeds that reach each decoder of the `exr` fuzz
//! target. Pixel values are a fixed pattern, so reruns write identical files.

use exr::prelude::*;
use std::path::{Path, PathBuf};

const COMPRESSIONS: [(&str, Compression); 8] = [
    ("raw", Compression::Uncompressed),
    ("rle", Compression::RLE),
    ("zip1", Compression::ZIP1),
    ("zip16", Compression::ZIP16),
    ("piz", Compression::PIZ),
    ("pxr24", Compression::PXR24),
    ("b44", Compression::B44),
    ("b44a", Compression::B44A),
];

fn value(i: usize, c: usize) -> f32 {
    // A ramp with a few outliers: flat runs for RLE/B44A and noise for PIZ/ZIP.
    let x = ((i * 7 + c * 13) % 29) as f32 / 8.0;
    if i % 11 == 3 {
        x * 100.0
    } else {
        x
    }
}

fn samples(kind: SampleType, n: usize, c: usize) -> FlatSamples {
    match kind {
        SampleType::F16 => FlatSamples::F16((0..n).map(|i| f16::from_f32(value(i, c))).collect()),
        SampleType::F32 => FlatSamples::F32((0..n).map(|i| value(i, c)).collect()),
        SampleType::U32 => FlatSamples::U32((0..n).map(|i| (value(i, c) * 4.0) as u32).collect()),
    }
}

fn channels(names: &[&str], kind: SampleType, n: usize) -> AnyChannels<FlatSamples> {
    let list = names
        .iter()
        .enumerate()
        .map(|(c, name)| AnyChannel::new(*name, samples(kind, n, c)))
        .collect();
    AnyChannels::sort(SmallVec::from_vec(list))
}

fn attributes(name: &str) -> LayerAttributes {
    let mut a = LayerAttributes::named(name);
    a.software_name = Some(Text::from("fuzz/tools/exr-seeds"));
    a.other
        .insert(Text::from("spp"), AttributeValue::Text(Text::from("4")));
    a.other.insert(Text::from("seed"), AttributeValue::I32(7));
    a.other
        .insert(Text::from("seconds"), AttributeValue::F32(0.25));
    a.other
        .insert(Text::from("ratio"), AttributeValue::F64(1.5));
    a
}

/// A single-layer image (as `Image::from_layer` makes it, but of the multi-layer type).
fn one(layer: Layer<AnyChannels<FlatSamples>>) -> Image<Layers<AnyChannels<FlatSamples>>> {
    let bounds = IntegerBounds::new(layer.attributes.layer_position, layer.size);
    Image::from_layers(ImageAttributes::new(bounds), vec![layer])
}

fn write(dir: &Path, name: &str, image: &Image<Layers<AnyChannels<FlatSamples>>>) {
    let path = dir.join(name);
    image
        .write()
        .to_file(&path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

fn main() {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "exr-seeds".into()),
    );
    std::fs::create_dir_all(&dir).unwrap();
    let rgb = ["R", "G", "B"];
    let pathlab = [
        "R",
        "G",
        "B",
        "variance.R",
        "variance.G",
        "variance.B",
        "stderr.R",
        "stderr.G",
        "stderr.B",
    ];

    for (label, compression) in COMPRESSIONS {
        for (kind_label, kind) in [("f16", SampleType::F16), ("f32", SampleType::F32)] {
            // 13×37: partial blocks for every scan-line block height (1, 16, 32) and tile size.
            let size = Vec2(13, 37);
            for (blocks_label, blocks) in [
                ("lines", Blocks::ScanLines),
                ("tiles", Blocks::Tiles(Vec2(8, 8))),
            ] {
                let layer = Layer::new(
                    size,
                    attributes("rgb"),
                    Encoding {
                        compression,
                        blocks,
                        line_order: LineOrder::Increasing,
                    },
                    channels(&rgb, kind, size.area()),
                );
                let image = one(layer);
                write(
                    &dir,
                    &format!("rgb-{kind_label}-{label}-{blocks_label}.exr"),
                    &image,
                );
            }
        }
        // pathlab's own layout: f32 mean and error layers, u32 spp, 8×5.
        let size = Vec2(8, 5);
        let mut list: Vec<AnyChannel<FlatSamples>> = pathlab
            .iter()
            .enumerate()
            .map(|(c, name)| AnyChannel::new(*name, samples(SampleType::F32, size.area(), c)))
            .collect();
        list.push(AnyChannel::new(
            "spp",
            samples(SampleType::U32, size.area(), 0),
        ));
        let layer = Layer::new(
            size,
            attributes("pathlab"),
            Encoding {
                compression,
                blocks: Blocks::ScanLines,
                line_order: LineOrder::Decreasing,
            },
            AnyChannels::sort(SmallVec::from_vec(list)),
        );
        write(&dir, &format!("pathlab-{label}.exr"), &one(layer));
    }

    // Luminance only, and RGB in u32 samples.
    let size = Vec2(6, 6);
    let layer = Layer::new(
        size,
        attributes("y"),
        Encoding::FAST_LOSSLESS,
        channels(&["Y"], SampleType::F16, 36),
    );
    write(&dir, "y-f16.exr", &one(layer));
    let layer = Layer::new(
        size,
        attributes("u32"),
        Encoding::SMALL_LOSSLESS,
        channels(&rgb, SampleType::U32, 36),
    );
    write(&dir, "rgb-u32.exr", &one(layer));

    // Two layers (multi-part file), the first without RGB.
    let size = Vec2(4, 3);
    let a = Layer::new(
        size,
        attributes("depth"),
        Encoding::UNCOMPRESSED,
        channels(&["Z"], SampleType::F32, 12),
    );
    let b = Layer::new(
        size,
        attributes("beauty"),
        Encoding::SMALL_LOSSLESS,
        channels(&rgb, SampleType::F16, 12),
    );
    let image = Image::from_layers(
        ImageAttributes::new(IntegerBounds::from_dimensions(size)),
        vec![a, b],
    );
    write(&dir, "two-layers.exr", &image);

    // Tiled with mip levels; the reader keeps the largest level.
    let full = Vec2(9, 6);
    let levels: Vec<_> = exr::meta::mip_map_levels(exr::math::RoundingMode::Up, full).collect();
    let list = rgb
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let level_data = levels
                .iter()
                .map(|(_, s)| samples(SampleType::F16, s.area(), c))
                .collect();
            AnyChannel::new(
                *name,
                Levels::Mip {
                    level_data,
                    rounding_mode: exr::math::RoundingMode::Up,
                },
            )
        })
        .collect();
    let layer = Layer::new(
        full,
        attributes("mip"),
        Encoding {
            compression: Compression::ZIP1,
            blocks: Blocks::Tiles(Vec2(4, 4)),
            line_order: LineOrder::Increasing,
        },
        AnyChannels::sort(SmallVec::from_vec(list)),
    );
    let image = Image::from_layer(layer);
    let path = dir.join("rgb-mip-tiles.exr");
    image
        .write()
        .to_file(&path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    println!("wrote {}", dir.display());
}
