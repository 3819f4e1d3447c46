//! Figures that read like a paper's: log-log line plots (the `converge` study) written as SVG and
//! PNG with the `plotters` crate, and text drawn into RGB images (the `figures` strips), all set
//! in one embedded font, Liberation Sans Regular (`assets/fonts/`, SIL Open Font License 1.1).
//!
//! Nothing is looked up on the system (no fontconfig, no font files), so the output is the same on
//! every machine and headless.
//!
//! # One layout, two files
//! [`svg`] and [`raster`] draw the same [`Layout`]: a plot area with a frame, decade ticks
//! labelled 10ⁿ with unlabelled minor ticks at 2…9 × 10ⁿ (an axis spanning less than two decades
//! is labelled at 1, 2 and 5 × 10ⁿ, as decimals such as 0.05 where they are short), a light grid
//! at the labelled ticks, and the legend in a box beside the plot area, as wide as its longest
//! label, so that it never covers a curve. The shapes are drawn by plotters' SVG backend, and by
//! its bitmap backend at [`SUPERSAMPLE`]× the size, box-filtered down (anti-aliased curves and
//! markers).
//!
//! Text is placed by one rule in both: a text's top `y` has its baseline [`BASELINE`] em below
//! (the SVG backend's `dy="0.76em"` of a top-anchored text). In the SVG it is `<text>` in
//! `font-family` Liberation Sans (or the metric-compatible Arial and Helvetica), so viewers show
//! it as text and the title, labels and legend can be searched; in the PNG it is rasterised by
//! [`draw_text`] with `ab_glyph` from the embedded font. (Not by plotters' own `ab_glyph` text:
//! in 0.3.7 it drops each glyph's left side bearing, truncates the pen to whole pixels and puts
//! the baseline half a size below the anchor, so letters sit unevenly and not where the SVG
//! puts them.) Plotters' SVG backend writes a text's `font-size` as its size / 1.24, which
//! `plotters_size` undoes.
//!
//! Curves take the colour-blind-safe Okabe–Ito palette in order; curves beyond its 7 colours
//! are dashed. Non-positive and non-finite points are skipped; a curve without any is listed in
//! the legend and draws nothing.

use crate::output;
use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};
use anyhow::{anyhow, Result};
use image::{Rgb, RgbImage};
use plotters::backend::{BitMapBackend, DrawingBackend, SVGBackend};
use plotters::coord::Shift;
use plotters::drawing::{DrawingArea, IntoDrawingArea};
use plotters::element::{Circle, DashedPathElement, PathElement, Rectangle, Text};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, FontTransform, IntoFont, RGBColor};
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// One curve: its legend label and its (x, y) points (non-positive values are skipped).
#[derive(Clone, Debug)]
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// A log-log figure.
#[derive(Clone, Debug)]
pub struct Plot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub curves: Vec<Curve>,
}

// ---------------------------------------------------------------------------------------------
// The font
// ---------------------------------------------------------------------------------------------

/// Liberation Sans Regular 2.1.5 (Debian's fonts-liberation2), licence beside it.
static FONT_DATA: &[u8] = include_bytes!("../../assets/fonts/LiberationSans-Regular.ttf");

/// The SVG's `font-family`: the embedded font, then two with the same metrics.
const SVG_FONT_FAMILY: &str = "Liberation Sans, Arial, Helvetica, sans-serif";

/// A text's baseline lies this many em below its top `y`.
pub const BASELINE: f64 = 0.76;

fn font() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    FONT.get_or_init(|| {
        FontRef::try_from_slice(FONT_DATA).expect("the embedded Liberation Sans font parses")
    })
}

/// ab_glyph's scale (the font's ascent-to-descent height in pixels) for an em of `size` pixels,
/// CSS's `font-size`.
fn px_scale(size: f64) -> PxScale {
    let f = font();
    let units = f.units_per_em().unwrap_or(2048.0);
    PxScale::from(size as f32 * f.height_unscaled() / units)
}

/// Width in pixels of `text` set at `size` pixels per em (advances and kerning).
pub fn text_width(text: &str, size: f64) -> f64 {
    let f = font().as_scaled(px_scale(size));
    let mut width = 0.0f32;
    let mut prev = None;
    for c in text.chars() {
        let id = f.glyph_id(c);
        if let Some(p) = prev {
            width += f.kern(p, id);
        }
        width += f.h_advance(id);
        prev = Some(id);
    }
    width as f64
}

/// Calls `put(x, y, coverage)` for the pixels of `text` with its pen starting at `(x, baseline)`.
fn glyph_coverage(
    text: &str,
    size: f64,
    x: f64,
    baseline: f64,
    mut put: impl FnMut(i32, i32, f32),
) {
    let f = font();
    let scale = px_scale(size);
    let scaled = f.as_scaled(scale);
    let mut pen = x as f32;
    let mut prev = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            pen += scaled.kern(p, id);
        }
        let glyph = id.with_scale_and_position(scale, point(pen, baseline as f32));
        if let Some(outline) = f.outline_glyph(glyph) {
            let b = outline.px_bounds();
            let (x0, y0) = (b.min.x as i32, b.min.y as i32);
            outline.draw(|gx, gy, cov| put(x0 + gx as i32, y0 + gy as i32, cov));
        }
        pen += scaled.h_advance(id);
        prev = Some(id);
    }
}

fn blend(img: &mut RgbImage, x: i32, y: i32, colour: [u8; 3], coverage: f32) {
    if x < 0 || y < 0 || x as u32 >= img.width() || y as u32 >= img.height() {
        return;
    }
    let a = coverage.clamp(0.0, 1.0);
    let p = img.get_pixel_mut(x as u32, y as u32);
    for (dst, src) in p.0.iter_mut().zip(colour) {
        *dst = (*dst as f32 * (1.0 - a) + src as f32 * a).round() as u8;
    }
}

/// Draws `text` into `img` in the embedded font, `size` pixels per em, anti-aliased over what is
/// there. `anchor` 0 puts the text's left end at `x`, 0.5 its middle, 1 its right end; `y` is the
/// text's top (its baseline lies [`BASELINE`] em below; capitals reach about 0.04 em below `y`,
/// descenders 0.97 em). Pixels outside the image are dropped.
pub fn draw_text(
    img: &mut RgbImage,
    text: &str,
    x: f64,
    y: f64,
    size: f64,
    anchor: f64,
    colour: [u8; 3],
) {
    let x0 = x - anchor * text_width(text, size);
    glyph_coverage(text, size, x0, y + BASELINE * size, |px, py, c| {
        blend(img, px, py, colour, c)
    });
}

/// [`draw_text`] turned a quarter turn counter-clockwise (reading upwards), as SVG's
/// `rotate(270, x, y)` of the same text: `anchor` runs along the text upwards from `(x, y)`
/// (rounded to whole pixels), and the text's top faces left, at `x`.
pub fn draw_text_upwards(
    img: &mut RgbImage,
    text: &str,
    x: f64,
    y: f64,
    size: f64,
    anchor: f64,
    colour: [u8; 3],
) {
    let (ox, oy) = (x.round() as i32, y.round() as i32);
    let x0 = -anchor * text_width(text, size);
    // Pixel (u, v) of the unturned text, at the origin, lands on (ox + v, oy − u − 1).
    glyph_coverage(text, size, x0, BASELINE * size, |u, v, c| {
        blend(img, ox + v, oy - u - 1, colour, c)
    });
}

// ---------------------------------------------------------------------------------------------
// Style
// ---------------------------------------------------------------------------------------------

/// Curve colours (colour-blind-safe Okabe–Ito palette), reused in order; the second round of
/// curves is dashed so that no two curves look alike.
pub const COLOURS: [[u8; 3]; 7] = [
    [0, 114, 178],
    [213, 94, 0],
    [0, 158, 115],
    [204, 121, 167],
    [230, 159, 0],
    [86, 180, 233],
    [0, 0, 0],
];
const BACKGROUND: [u8; 3] = [255, 255, 255];
/// Text, frame and ticks.
pub const INK: [u8; 3] = [34, 34, 34];
const GRID: [u8; 3] = [232, 232, 232];
const LEGEND_FRAME: [u8; 3] = [200, 200, 200];

/// Curve `i`'s colour and whether it is dashed.
fn style(i: usize) -> ([u8; 3], bool) {
    (COLOURS[i % COLOURS.len()], (i / COLOURS.len()) % 2 == 1)
}

/// The bitmap is drawn this many times wider and taller, then box-filtered down.
pub const SUPERSAMPLE: u32 = 3;

// Sizes in pixels: text in pixels per em.
const TITLE_SIZE: f64 = 16.0;
const LABEL_SIZE: f64 = 14.0;
const TICK_SIZE: f64 = 12.5;
const LEGEND_SIZE: f64 = 12.5;
/// An exponent is set at this fraction of its tick label's size, its baseline raised by
/// [`EXPONENT_RAISE`] em of the label.
const EXPONENT_SCALE: f64 = 0.7;
const EXPONENT_RAISE: f64 = 0.42;
/// Below a text's top: the middle of its capitals and digits, and of its lower case.
const CAP_MIDDLE: f64 = 0.40;
const TEXT_MIDDLE: f64 = 0.45;
const PLOT_WIDTH: f64 = 560.0;
const PLOT_HEIGHT: f64 = 360.0;
const MARGIN: f64 = 12.0;
const MAJOR_TICK: f64 = 5.0;
const MINOR_TICK: f64 = 3.0;
const TICK_GAP: f64 = 4.0;
const LINE_WIDTH: f64 = 2.0;
const MARKER_RADIUS: f64 = 3.0;
const DASH: f64 = 7.0;
const DASH_GAP: f64 = 4.0;
const LEGEND_GAP: f64 = 20.0;
const LEGEND_PAD: f64 = 8.0;
const LEGEND_ROW: f64 = 20.0;
const LEGEND_SAMPLE: f64 = 30.0;
/// At most this many labelled decades per axis (more are thinned to every other, …).
const MAX_DECADE_LABELS: usize = 10;
/// Minor ticks are left out of axes spanning more decades than this.
const MAX_MINOR_DECADES: f64 = 8.0;

// ---------------------------------------------------------------------------------------------
// Layout
// ---------------------------------------------------------------------------------------------

/// A tick label m × 10^k: `base` ("10", "2×10") and the exponent set smaller and raised, or a
/// plain decimal (`base` "0.2", no exponent).
#[derive(Clone, Debug, PartialEq)]
struct TickLabel {
    base: String,
    exponent: String,
}

impl TickLabel {
    fn power(mantissa: u32, exponent: i32) -> TickLabel {
        TickLabel {
            base: match mantissa {
                1 => "10".to_string(),
                m => format!("{m}×10"),
            },
            exponent: exponent.to_string().replace('-', "\u{2212}"),
        }
    }
    /// m × 10^k as a decimal ("0.05", "2", "500") where that is short (|k| ≤ 3), else as
    /// [`TickLabel::power`].
    fn decimal(mantissa: u32, exponent: i32) -> TickLabel {
        match exponent {
            0..=3 => TickLabel {
                base: (mantissa * 10u32.pow(exponent as u32)).to_string(),
                exponent: String::new(),
            },
            -3..=-1 => TickLabel {
                base: format!("0.{}{mantissa}", "0".repeat((-exponent - 1) as usize)),
                exponent: String::new(),
            },
            _ => TickLabel::power(mantissa, exponent),
        }
    }
    fn width(&self) -> f64 {
        text_width(&self.base, TICK_SIZE) + text_width(&self.exponent, TICK_SIZE * EXPONENT_SCALE)
    }
}

/// A log axis: the decimal logarithms of its ends, of its labelled ticks and of its minor ticks.
#[derive(Clone, Debug)]
struct Axis {
    lo: f64,
    hi: f64,
    major: Vec<(f64, TickLabel)>,
    minor: Vec<f64>,
}

impl Axis {
    fn new(values: impl Iterator<Item = f64>) -> Axis {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values.filter(|v| *v > 0.0 && v.is_finite()) {
            lo = lo.min(v.log10());
            hi = hi.max(v.log10());
        }
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
        // At least a decade, so that at least two of 1, 2, 5 × 10^k fall inside.
        if hi - lo < 1.0 {
            let mid = 0.5 * (lo + hi);
            (lo, hi) = (mid - 0.5, mid + 0.5);
        }
        let pad = 0.05 * (hi - lo);
        let (lo, hi) = (lo - pad, hi + pad);
        let inside = |l: f64| (lo..=hi).contains(&l);
        let (k0, k1) = (lo.floor() as i32, hi.ceil() as i32);
        let decades = (k0..=k1).filter(|&k| inside(k as f64)).count();
        let (mut major, mut minor) = (Vec::new(), Vec::new());
        for k in k0..=k1 {
            for m in 1..=9u32 {
                let l = k as f64 + (m as f64).log10();
                if !inside(l) {
                    continue;
                }
                // Decades as 10^k; on a short axis 1, 2 and 5 × 10^k, as decimals.
                let label = if decades >= 2 {
                    let step = decades.div_ceil(MAX_DECADE_LABELS) as i32;
                    (m == 1 && k.rem_euclid(step) == 0).then(|| TickLabel::power(m, k))
                } else {
                    matches!(m, 1 | 2 | 5).then(|| TickLabel::decimal(m, k))
                };
                if let Some(label) = label {
                    major.push((l, label));
                } else if m == 1 || hi - lo <= MAX_MINOR_DECADES {
                    minor.push(l);
                }
            }
        }
        Axis {
            lo,
            hi,
            major,
            minor,
        }
    }

    /// Position of log10 value `l` in [0, 1] along the axis.
    fn frac(&self, l: f64) -> f64 {
        (l - self.lo) / (self.hi - self.lo)
    }
}

/// A rectangle [x0, x1) × [y0, y1) in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Area {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

/// One text of the figure: its top `y` and `anchor` as in [`draw_text`] (or, `upwards`, as in
/// [`draw_text_upwards`]).
#[derive(Clone, Debug)]
struct Label {
    text: String,
    x: f64,
    y: f64,
    size: f64,
    anchor: f64,
    upwards: bool,
}

/// Where everything goes, in pixels of the SVG (and of the PNG).
#[derive(Clone, Debug)]
pub struct Layout {
    x: Axis,
    y: Axis,
    /// The whole figure.
    pub width: u32,
    pub height: u32,
    /// The plot area, inside its frame.
    pub plot: Area,
    /// The legend's box (None without curves).
    pub legend: Option<Area>,
    labels: Vec<Label>,
}

fn usable(p: &(f64, f64)) -> bool {
    p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite()
}

impl Layout {
    pub fn of(plot: &Plot) -> Layout {
        let pts = || {
            plot.curves
                .iter()
                .flat_map(|c| c.points.iter())
                .filter(|p| usable(p))
        };
        let x = Axis::new(pts().map(|p| p.0));
        let y = Axis::new(pts().map(|p| p.1));

        // Left: the turned y label, then the y tick labels, right-aligned against the ticks.
        let y_ticks_width = y.major.iter().map(|(_, t)| t.width()).fold(0.0, f64::max);
        let y_label_x = MARGIN;
        let x0 = (y_label_x + LABEL_SIZE + 10.0 + y_ticks_width + TICK_GAP + MAJOR_TICK).ceil();
        let y0 = match plot.title.is_empty() {
            true => MARGIN + 6.0,
            false => MARGIN + TITLE_SIZE + 14.0,
        };
        let area = Area {
            x0,
            y0,
            x1: x0 + PLOT_WIDTH,
            y1: y0 + PLOT_HEIGHT,
        };
        // Below: ticks, their labels (exponents on top), the x label.
        let x_ticks_top = area.y1 + MAJOR_TICK + TICK_GAP;
        let x_label_top = x_ticks_top + 1.25 * TICK_SIZE + 8.0;
        let bottom = x_label_top + LABEL_SIZE + MARGIN;

        let legend = (!plot.curves.is_empty()).then(|| {
            let longest = plot
                .curves
                .iter()
                .map(|c| text_width(&c.label, LEGEND_SIZE))
                .fold(0.0, f64::max);
            let lx0 = area.x1 + LEGEND_GAP;
            Area {
                x0: lx0,
                y0: area.y0,
                x1: (lx0 + 2.0 * LEGEND_PAD + LEGEND_SAMPLE + 8.0 + longest).ceil(),
                y1: area.y0 + 2.0 * (LEGEND_PAD - 2.0) + LEGEND_ROW * plot.curves.len() as f64,
            }
        });
        let title_width = text_width(&plot.title, TITLE_SIZE);
        let right = legend.map_or(area.x1, |l| l.x1) + MARGIN;
        let width = right.max(title_width + 2.0 * MARGIN).ceil();
        let height = bottom.max(legend.map_or(0.0, |l| l.y1) + MARGIN).ceil();

        let mut l = Layout {
            x,
            y,
            width: width as u32,
            height: height as u32,
            plot: area,
            legend,
            labels: Vec::new(),
        };

        // The texts.
        let mut labels = Vec::new();
        let mut text = |text: &str, x: f64, y: f64, size: f64, anchor: f64, upwards: bool| {
            if !text.is_empty() {
                labels.push(Label {
                    text: text.to_string(),
                    x,
                    y,
                    size,
                    anchor,
                    upwards,
                });
            }
        };
        let mid = 0.5 * (area.x0 + area.x1);
        let half = 0.5 * title_width;
        let title_x = mid.min(width - MARGIN - half).max(MARGIN + half);
        text(&plot.title, title_x, MARGIN, TITLE_SIZE, 0.5, false);
        text(&plot.x_label, mid, x_label_top, LABEL_SIZE, 0.5, false);
        text(
            &plot.y_label,
            y_label_x,
            0.5 * (area.y0 + area.y1),
            LABEL_SIZE,
            0.5,
            true,
        );
        // Tick labels: "10" then the exponent, its baseline raised.
        let exp_size = TICK_SIZE * EXPONENT_SCALE;
        let exp_dy = BASELINE * TICK_SIZE - EXPONENT_RAISE * TICK_SIZE - BASELINE * exp_size;
        for (v, t) in &l.x.major {
            let cx = l.px(*v);
            let left = cx - 0.5 * t.width();
            let base_top = x_ticks_top - exp_dy;
            text(&t.base, left, base_top, TICK_SIZE, 0.0, false);
            let ex = left + text_width(&t.base, TICK_SIZE);
            text(&t.exponent, ex, x_ticks_top, exp_size, 0.0, false);
        }
        for (v, t) in &l.y.major {
            let right = area.x0 - MAJOR_TICK - TICK_GAP - 1.0;
            let base_top = l.py(*v) - CAP_MIDDLE * TICK_SIZE;
            let left = right - t.width();
            text(&t.base, left, base_top, TICK_SIZE, 0.0, false);
            let ex = left + text_width(&t.base, TICK_SIZE);
            text(&t.exponent, ex, base_top + exp_dy, exp_size, 0.0, false);
        }
        if let Some(lg) = legend {
            for (i, c) in plot.curves.iter().enumerate() {
                let cy = l.legend_row(i);
                let x = lg.x0 + LEGEND_PAD + LEGEND_SAMPLE + 8.0;
                text(
                    &c.label,
                    x,
                    cy - TEXT_MIDDLE * LEGEND_SIZE,
                    LEGEND_SIZE,
                    0.0,
                    false,
                );
            }
        }
        l.labels = labels;
        l
    }

    /// Pixel x of log10 value `v`.
    fn px(&self, v: f64) -> f64 {
        self.plot.x0 + self.x.frac(v) * (self.plot.x1 - self.plot.x0)
    }
    fn py(&self, v: f64) -> f64 {
        self.plot.y1 - self.y.frac(v) * (self.plot.y1 - self.plot.y0)
    }
    fn point(&self, p: &(f64, f64)) -> (f64, f64) {
        (self.px(p.0.log10()), self.py(p.1.log10()))
    }
    /// Middle height of legend row `i`.
    fn legend_row(&self, i: usize) -> f64 {
        let l = self.legend.expect("a legend");
        l.y0 + LEGEND_PAD - 2.0 + LEGEND_ROW * (i as f64 + 0.5)
    }
}

// ---------------------------------------------------------------------------------------------
// Drawing
// ---------------------------------------------------------------------------------------------

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

fn failed<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing the plot failed: {e:?}")
}

/// Draws the figure's shapes (everything but the text) onto `area`, `s` backend pixels per pixel.
fn draw_shapes<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    plot: &Plot,
    l: &Layout,
    s: f64,
) -> Result<()> {
    let c = |v: f64| (v * s).round() as i32;
    let pt = |(x, y): (f64, f64)| (c(x), c(y));
    // A filled rectangle [x0, x1) × [y0, y1): both backends fill exactly those pixels.
    let fill = |x0: f64, y0: f64, x1: f64, y1: f64, colour: [u8; 3]| {
        area.draw(&Rectangle::new(
            [pt((x0, y0)), pt((x1, y1))],
            rgb(colour).filled(),
        ))
        .map_err(failed)
    };
    // One-pixel lines through pixel centres at x (or y).
    let vline = |x: f64, y0: f64, y1: f64, colour| fill(x - 0.5, y0, x + 0.5, y1, colour);
    let hline = |y: f64, x0: f64, x1: f64, colour| fill(x0, y - 0.5, x1, y + 0.5, colour);
    let frame = |a: Area, colour| -> Result<()> {
        fill(a.x0 - 1.0, a.y0 - 1.0, a.x1 + 1.0, a.y0, colour)?;
        fill(a.x0 - 1.0, a.y1, a.x1 + 1.0, a.y1 + 1.0, colour)?;
        fill(a.x0 - 1.0, a.y0, a.x0, a.y1, colour)?;
        fill(a.x1, a.y0, a.x1 + 1.0, a.y1, colour)
    };
    let curve = |points: Vec<(f64, f64)>, colour: [u8; 3], dashed: bool| -> Result<()> {
        let stroke = rgb(colour).stroke_width((LINE_WIDTH * s).round() as u32);
        let points: Vec<(i32, i32)> = points.into_iter().map(pt).collect();
        if points.len() >= 2 {
            if dashed {
                area.draw(&DashedPathElement::new(
                    points.clone(),
                    (DASH * s).round() as i32,
                    (DASH_GAP * s).round() as i32,
                    stroke,
                ))
                .map_err(failed)?;
            } else {
                area.draw(&PathElement::new(points.clone(), stroke))
                    .map_err(failed)?;
            }
        }
        Ok(())
    };
    let marker = |p: (f64, f64), colour: [u8; 3]| {
        area.draw(&Circle::new(
            pt(p),
            (MARKER_RADIUS * s).round() as i32,
            rgb(colour).filled(),
        ))
        .map_err(failed)
    };

    let a = l.plot;
    area.fill(&rgb(BACKGROUND)).map_err(failed)?;
    // Grid at the labelled ticks, under everything.
    for (v, _) in &l.x.major {
        vline(l.px(*v).round() + 0.5, a.y0, a.y1, GRID)?;
    }
    for (v, _) in &l.y.major {
        hline(l.py(*v).round() + 0.5, a.x0, a.x1, GRID)?;
    }
    for (i, cv) in plot.curves.iter().enumerate() {
        let (colour, dashed) = style(i);
        let pts: Vec<(f64, f64)> = cv
            .points
            .iter()
            .filter(|p| usable(p))
            .map(|p| l.point(p))
            .collect();
        curve(pts.clone(), colour, dashed)?;
        for p in pts {
            marker(p, colour)?;
        }
    }
    frame(a, INK)?;
    // Ticks, outwards from the frame.
    for (v, len) in
        l.x.major
            .iter()
            .map(|(v, _)| (*v, MAJOR_TICK))
            .chain(l.x.minor.iter().map(|v| (*v, MINOR_TICK)))
    {
        let x = l.px(v).round() + 0.5;
        vline(x, a.y1 + 1.0, a.y1 + 1.0 + len, INK)?;
    }
    for (v, len) in
        l.y.major
            .iter()
            .map(|(v, _)| (*v, MAJOR_TICK))
            .chain(l.y.minor.iter().map(|v| (*v, MINOR_TICK)))
    {
        let y = l.py(v).round() + 0.5;
        hline(y, a.x0 - 1.0 - len, a.x0 - 1.0, INK)?;
    }
    if let Some(lg) = l.legend {
        frame(lg, LEGEND_FRAME)?;
        for i in 0..plot.curves.len() {
            let (colour, dashed) = style(i);
            let cy = l.legend_row(i).round() + 0.5;
            let x0 = lg.x0 + LEGEND_PAD;
            curve(vec![(x0, cy), (x0 + LEGEND_SAMPLE, cy)], colour, dashed)?;
            marker((x0 + 0.5 * LEGEND_SAMPLE, cy), colour)?;
        }
    }
    Ok(())
}

/// The size to give plotters for an SVG `font-size` of `size`: plotters writes `size / 1.24`,
/// so the one (within a few ulps of `size · 1.24`) that divides back to `size` exactly, where
/// there is one (there is for the sizes used here; not for 13 or 15, which come out as
/// 13.000000000000002).
fn plotters_size(size: f64) -> f64 {
    let guess = size * 1.24;
    (-4i64..=4)
        .map(|d| f64::from_bits((guess.to_bits() as i64 + d) as u64))
        .find(|s| s / 1.24 == size)
        .unwrap_or(guess)
}

/// The plot as an SVG document.
pub fn svg(plot: &Plot) -> Result<String> {
    let l = Layout::of(plot);
    let mut out = String::new();
    {
        let area = SVGBackend::with_string(&mut out, (l.width, l.height)).into_drawing_area();
        draw_shapes(&area, plot, &l, 1.0)?;
        let ink = rgb(INK);
        for t in &l.labels {
            let h = match t.anchor {
                a if a < 0.25 => HPos::Left,
                a if a > 0.75 => HPos::Right,
                _ => HPos::Center,
            };
            let mut style = (SVG_FONT_FAMILY, plotters_size(t.size))
                .into_font()
                .color(&ink)
                .pos(Pos::new(h, VPos::Top));
            if t.upwards {
                style = style.transform(FontTransform::Rotate270);
            }
            let at = (t.x.round() as i32, t.y.round() as i32);
            area.draw(&Text::new(t.text.as_str(), at, style))
                .map_err(failed)?;
        }
        area.present().map_err(failed)?;
    }
    Ok(out)
}

/// The plot rasterised: the same layout as [`svg`], `Layout::of(plot).width` × `height` pixels.
pub fn raster(plot: &Plot) -> Result<RgbImage> {
    let l = Layout::of(plot);
    let s = SUPERSAMPLE;
    let (w, h) = (l.width * s, l.height * s);
    let mut big = vec![0u8; (w * h * 3) as usize];
    {
        let area = BitMapBackend::with_buffer(&mut big, (w, h)).into_drawing_area();
        draw_shapes(&area, plot, &l, s as f64)?;
        area.present().map_err(failed)?;
    }
    // Box filter s × s blocks down to one pixel each.
    let mut img = RgbImage::from_fn(l.width, l.height, |x, y| {
        let mut sum = [0u32; 3];
        for dy in 0..s {
            let row = ((y * s + dy) * w + x * s) as usize * 3;
            for px in big[row..row + 3 * s as usize].chunks_exact(3) {
                for k in 0..3 {
                    sum[k] += px[k] as u32;
                }
            }
        }
        let n = s * s;
        Rgb(sum.map(|v| ((v + n / 2) / n) as u8))
    });
    for t in &l.labels {
        match t.upwards {
            true => draw_text_upwards(&mut img, &t.text, t.x, t.y, t.size, t.anchor, INK),
            false => draw_text(&mut img, &t.text, t.x, t.y, t.size, t.anchor, INK),
        }
    }
    Ok(img)
}

/// `stem` with `.ext` appended (a dot in the stem stays).
fn with_suffix(stem: &Path, ext: &str) -> PathBuf {
    let mut s = OsString::from(stem.as_os_str());
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Writes `stem.svg` and `stem.png`, each to a temporary name renamed once complete; an error
/// names the file.
pub fn write(plot: &Plot, stem: &Path) -> Result<()> {
    let svg_path = with_suffix(stem, "svg");
    let png_path = with_suffix(stem, "png");
    let text = svg(plot).map_err(|e| e.context(format!("cannot write {}", svg_path.display())))?;
    output::write_atomically(&svg_path, |w| {
        use std::io::Write;
        w.write_all(text.as_bytes())?;
        Ok(())
    })?;
    let img =
        raster(plot).map_err(|e| e.context(format!("cannot write {}", png_path.display())))?;
    output::write_rgb8_png(&png_path, img.width(), img.height(), img.as_raw())
}

#[cfg(test)]
mod tests;
