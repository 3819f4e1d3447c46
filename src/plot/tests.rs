use super::*;

fn plot(n: usize, label_len: usize) -> Plot {
    Plot {
        title: "Cornell box 16×16: relative RMSE against time".into(),
        x_label: "wall-clock time (s)".into(),
        y_label: "relative RMSE (luminance)".into(),
        curves: (0..n)
            .map(|i| Curve {
                label: format!("sampler {i} {}", "x".repeat(label_len)),
                points: (0..8)
                    .map(|k| {
                        let x = 0.01 * 2f64.powi(k);
                        (x, (0.5 + 0.1 * i as f64) / x.sqrt())
                    })
                    .collect(),
            })
            .collect(),
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pathlab-plot-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Pixels darker than any curve colour or grid: text, frame and ticks.
fn dark(p: &Rgb<u8>) -> bool {
    p.0.iter().all(|&c| c < 110)
}

#[test]
fn the_embedded_font_has_every_character_the_plots_use() {
    let f = font();
    for c in "0123456789×−()-.,:%/ abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ".chars()
    {
        assert_ne!(f.glyph_id(c).0, 0, "{c:?} has no glyph");
    }
}

#[test]
fn text_is_drawn_where_its_anchor_and_top_say() {
    let (x, y, size) = (20.0, 10.0, 20.0);
    let w = text_width("Hello", size);
    assert!(w > 2.0 * size && w < 4.0 * size, "{w}");
    assert!(text_width("Hello world", size) > w);
    let ink = |anchor: f64| {
        let mut img = RgbImage::from_pixel(200, 60, Rgb([255; 3]));
        draw_text(&mut img, "Hello", x + anchor * w, y, size, anchor, [0; 3]);
        let lit: Vec<(u32, u32)> = img
            .enumerate_pixels()
            .filter(|(_, _, p)| p.0[0] < 128)
            .map(|(x, y, _)| (x, y))
            .collect();
        let x0 = lit.iter().map(|p| p.0).min().unwrap() as f64;
        let x1 = lit.iter().map(|p| p.0).max().unwrap() as f64;
        let y0 = lit.iter().map(|p| p.1).min().unwrap() as f64;
        let y1 = lit.iter().map(|p| p.1).max().unwrap() as f64;
        (x0, x1, y0, y1)
    };
    for anchor in [0.0, 0.5, 1.0] {
        let (x0, x1, y0, y1) = ink(anchor);
        // Left end at x (plus the H's side bearing), right end at x + w; capitals from y to the
        // baseline (no descenders in "Hello").
        assert!((x..x + 3.0).contains(&x0), "anchor {anchor}: x0 {x0}");
        assert!(
            (x + w - 4.0..x + w + 1.0).contains(&x1),
            "anchor {anchor}: x1 {x1}"
        );
        assert!((y..y + 2.0).contains(&y0), "anchor {anchor}: y0 {y0}");
        let baseline = y + BASELINE * size;
        assert!(
            (baseline - 2.0..baseline).contains(&y1),
            "anchor {anchor}: y1 {y1}"
        );
    }
    // Turned: reads upwards from (x, y), its top facing left at x.
    let mut img = RgbImage::from_pixel(60, 200, Rgb([255; 3]));
    draw_text_upwards(&mut img, "Hello", 10.0, 150.0, size, 0.0, [0; 3]);
    let lit: Vec<(u32, u32)> = img
        .enumerate_pixels()
        .filter(|(_, _, p)| p.0[0] < 128)
        .map(|(x, y, _)| (x, y))
        .collect();
    assert!(lit.iter().all(|&(px, py)| {
        (10..10 + 16).contains(&px) && ((150.0 - w - 1.0) as u32..150).contains(&py)
    }));
    assert!(lit.len() > 100);
}

#[test]
fn axes_have_decade_ticks_and_short_ones_labels_at_1_2_5() {
    let a = Axis::new([1e-3, 0.5, 2e2].into_iter());
    let labels: Vec<String> = a
        .major
        .iter()
        .map(|(_, t)| format!("{}^{}", t.base, t.exponent))
        .collect();
    assert_eq!(labels, ["10^−3", "10^−2", "10^−1", "10^0", "10^1", "10^2"]);
    assert!(a.lo < -3.0 && a.hi > 2.0f64.log10() + 2.0);
    // Minor ticks at 2…9 × 10^k inside the range.
    assert!(a.minor.iter().any(|l| (l - 2e-3f64.log10()).abs() < 1e-12));
    assert!(a.minor.iter().all(|l| (a.lo..=a.hi).contains(l)));

    // Less than two decades: labels at 1, 2 and 5 × 10^k (at least two of them), as decimals.
    let a = Axis::new([2.0, 3.0].into_iter());
    assert!(a.major.len() >= 2, "{:?}", a.major);
    assert!(a.major.iter().all(|(_, t)| t.exponent.is_empty()));
    assert!(a.major.iter().any(|(_, t)| t.base == "2" || t.base == "5"));
    let a = Axis::new([0.02, 0.03].into_iter());
    assert!(
        a.major.iter().any(|(_, t)| t.base == "0.02"),
        "{:?}",
        a.major
    );
    let a = Axis::new([2e-7, 3e-7].into_iter());
    assert!(a
        .major
        .iter()
        .any(|(_, t)| t.base == "2×10" && t.exponent == "−7"));
    assert_eq!(TickLabel::decimal(5, -3).base, "0.005");
    assert_eq!(TickLabel::decimal(2, 3).base, "2000");
    // Nothing usable: a default decade.
    let a = Axis::new([0.0, -1.0, f64::NAN, f64::INFINITY].into_iter());
    assert!(a.lo < 0.0 && a.hi > 1.0 && a.major.len() == 2);
    // Very wide: at most MAX_DECADE_LABELS labels.
    let a = Axis::new([1e-30, 1e30].into_iter());
    assert!(a.major.len() <= MAX_DECADE_LABELS && a.major.len() >= 5);
}

#[test]
fn the_svg_holds_the_texts_and_is_the_same_every_time() {
    let p = plot(3, 2);
    let s = svg(&p).unwrap();
    let l = Layout::of(&p);
    assert!(s.starts_with("<svg"), "{}", &s[..80]);
    assert!(s.contains(&format!("width=\"{}\" height=\"{}\"", l.width, l.height)));
    for text in [&p.title, &p.x_label, &p.y_label] {
        assert!(s.contains(&format!(">\n{text}\n</text>")), "{text}");
    }
    for c in &p.curves {
        assert!(
            s.contains(&format!(">\n{}\n</text>", c.label)),
            "{}",
            c.label
        );
    }
    // Text is in the embedded font's family, not a system lookup by the writer.
    assert!(s.contains("font-family=\"Liberation Sans"));
    assert!(s.contains("font-size=\"12.5\"") && s.contains("font-size=\"16\""));
    // The y label reads upwards; decade labels are 10 with a raised exponent.
    assert!(s.contains("rotate(270"));
    assert!(s.contains(">\n10\n</text>") && s.contains(">\n−1\n</text>"));
    // One polyline per curve and one per legend sample, in the curve's colour.
    for (r, g, b) in [(0, 114, 178), (213, 94, 0), (0, 158, 115)] {
        let stroke = format!("stroke=\"#{r:02X}{g:02X}{b:02X}\"");
        let n = s
            .lines()
            .filter(|l| l.starts_with("<polyline") && l.contains(&stroke));
        assert_eq!(n.count(), 2, "{stroke}");
    }
    assert_eq!(svg(&p).unwrap(), s);
    // Markup in labels is escaped.
    let mut q = p.clone();
    q.title = "a < b & c".into();
    assert!(svg(&q).unwrap().contains("a &lt; b &amp; c"));
}

#[test]
fn the_png_has_the_layouts_size_ink_in_its_legend_and_is_the_same_every_time() {
    let p = plot(3, 20);
    let l = Layout::of(&p);
    let img = raster(&p).unwrap();
    assert_eq!(img.dimensions(), (l.width, l.height));
    assert!(
        l.width >= 700 && l.height >= 400,
        "{}×{}",
        l.width,
        l.height
    );
    let drawn = img.pixels().filter(|p| p.0 != BACKGROUND).count();
    assert!(drawn > 5000, "{drawn} drawn pixels");
    for c in &COLOURS[..3] {
        assert!(img.pixels().any(|p| p.0 == *c), "colour {c:?}");
    }
    // The legend lies beside the plot area, in its own box, with dark text in it.
    let lg = l.legend.unwrap();
    assert!(lg.x0 > l.plot.x1 + 1.0 && lg.x1 <= l.width as f64 && lg.y1 <= l.height as f64);
    let text_px = (lg.x0 as u32 + 1..lg.x1 as u32 - 1)
        .flat_map(|x| (lg.y0 as u32 + 1..lg.y1 as u32 - 1).map(move |y| (x, y)))
        .filter(|&(x, y)| dark(img.get_pixel(x, y)))
        .count();
    assert!(text_px > 300, "{text_px} dark pixels in the legend");
    // Nothing between the plot's frame and the legend's.
    for y in 0..l.height {
        for x in (l.plot.x1 as u32 + 2)..(lg.x0 as u32 - 2) {
            assert_eq!(img.get_pixel(x, y).0, BACKGROUND, "({x}, {y})");
        }
    }
    // Title above the plot area, x label below, y label left: dark pixels there.
    let band = |x0: u32, x1: u32, y0: u32, y1: u32| {
        (x0..x1)
            .flat_map(|x| (y0..y1).map(move |y| (x, y)))
            .filter(|&(x, y)| dark(img.get_pixel(x, y)))
            .count()
    };
    assert!(band(0, l.width, 0, l.plot.y0 as u32 - 2) > 200, "title");
    assert!(
        band(0, l.width, l.plot.y1 as u32 + 30, l.height) > 200,
        "x label"
    );
    assert!(band(0, 30, 0, l.height) > 200, "y label");
    assert_eq!(raster(&p).unwrap(), img);
}

#[test]
fn curves_beyond_the_palette_are_dashed() {
    assert_eq!(style(0), (COLOURS[0], false));
    assert_eq!(style(COLOURS.len()), (COLOURS[0], true));
    let p = plot(COLOURS.len() + 1, 3);
    let l = Layout::of(&p);
    let img = raster(&p).unwrap();
    let lg = l.legend.unwrap();
    // Pixels of the first colour along the legend samples of curve 0 (solid) and 7 (dashed).
    let count = |i: usize| {
        let y = l.legend_row(i).round() as u32;
        let x0 = (lg.x0 + LEGEND_PAD) as u32;
        (x0..x0 + LEGEND_SAMPLE as u32)
            .filter(|&x| img.get_pixel(x, y).0 == COLOURS[0])
            .count()
    };
    assert!(count(0) >= LEGEND_SAMPLE as usize - 2, "{}", count(0));
    assert!(
        count(COLOURS.len()) + 6 < count(0),
        "{}",
        count(COLOURS.len())
    );
    let s = svg(&p).unwrap();
    let blue = s
        .lines()
        .filter(|l| l.starts_with("<polyline") && l.contains("#0072B2"))
        .count();
    assert!(blue > 2 + 2, "dashes are separate polylines: {blue}");
}

#[test]
fn many_curves_and_long_labels_grow_the_figure() {
    let small = Layout::of(&plot(2, 2));
    let wide = Layout::of(&plot(2, 80));
    assert!(wide.width > small.width + 300);
    let tall = Layout::of(&plot(40, 2));
    assert!(tall.height > small.height + 300);
    assert_eq!(raster(&plot(40, 2)).unwrap().height(), tall.height);
}

#[test]
fn empty_and_unusable_curves_do_not_panic() {
    let mut p = plot(0, 0);
    let img = raster(&p).unwrap();
    assert!(Layout::of(&p).legend.is_none());
    assert!(img.pixels().any(dark));
    assert!(svg(&p).unwrap().contains(&p.title));
    p.curves = vec![
        Curve {
            label: "empty".into(),
            points: vec![],
        },
        Curve {
            label: "non-positive".into(),
            points: vec![(0.0, 1.0), (1.0, 0.0), (-1.0, -1.0), (f64::NAN, 1.0)],
        },
        Curve {
            label: "one point".into(),
            points: vec![(3.0, 0.2), (f64::INFINITY, 1.0)],
        },
    ];
    let img = raster(&p).unwrap();
    assert_eq!(
        img.dimensions(),
        (Layout::of(&p).width, Layout::of(&p).height)
    );
    let s = svg(&p).unwrap();
    for c in &p.curves {
        assert!(s.contains(&c.label));
    }
    // The one point's marker is drawn in the third colour.
    assert!(img.pixels().any(|px| px.0 == COLOURS[2]));
    // Empty title and labels too.
    let blank = Plot {
        title: String::new(),
        x_label: String::new(),
        y_label: String::new(),
        curves: vec![],
    };
    raster(&blank).unwrap();
    svg(&blank).unwrap();
}

#[test]
fn write_gives_both_files_identical_across_writes_and_no_temporaries() {
    let dir = temp_dir("write");
    let p = plot(3, 4);
    write(&p, &dir.join("a.b")).unwrap();
    let svg1 = std::fs::read(dir.join("a.b.svg")).unwrap();
    let png1 = std::fs::read(dir.join("a.b.png")).unwrap();
    write(&p, &dir.join("a.b")).unwrap();
    assert_eq!(std::fs::read(dir.join("a.b.svg")).unwrap(), svg1);
    assert_eq!(std::fs::read(dir.join("a.b.png")).unwrap(), png1);
    let png = image::load_from_memory(&png1).unwrap().to_rgb8();
    assert_eq!(png, raster(&p).unwrap());
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["a.b.png", "a.b.svg"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_write_into_a_missing_folder_fails_naming_the_file() {
    let dir = temp_dir("missing").join("not-there");
    let err = write(&plot(1, 1), &dir.join("error_vs_spp")).unwrap_err();
    let msg = format!("{err:#}");
    assert!(
        msg.contains(&dir.join("error_vs_spp.svg").display().to_string()),
        "{msg}"
    );
    assert!(!dir.exists());
}
