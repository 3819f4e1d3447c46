//! Log-log line plots written by hand: SVG text, and a PNG rasterised here with the `image`
//! crate (lines, axes with tick marks, coloured curves and a legend, labels in the 5×7 font of
//! [`super::font`]). Both come from one layout, so the two files show the same figure.

use super::font;
use anyhow::Context;
use image::{Rgb, RgbImage};
use std::fmt::Write as _;
use std::path::Path;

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

/// The plot area spans LEFT..PLOT_RIGHT × TOP..(height − BOTTOM); the legend sits to its right,
/// as wide as its longest label, so that it never covers a curve.
const PLOT_RIGHT: f64 = 700.0;
const H: u32 = 480;
const LEFT: f64 = 80.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 56.0;
/// Legend rows: a 20-pixel line sample, then the label.
const LEGEND_ROW: f64 = 14.0;
const LEGEND_GAP: f64 = 16.0;

/// Curve colours (colour-blind-safe Okabe–Ito palette), reused in order; the second round of
/// curves is dashed so that no two curves look alike.
const COLOURS: [[u8; 3]; 7] = [
    [0, 114, 178],
    [213, 94, 0],
    [0, 158, 115],
    [204, 121, 167],
    [230, 159, 0],
    [86, 180, 233],
    [0, 0, 0],
];
const BACKGROUND: [u8; 3] = [255, 255, 255];
const AXIS: [u8; 3] = [40, 40, 40];
const GRID: [u8; 3] = [225, 225, 225];

// Layout shared by both writers

/// A log axis: the decimal logarithms of its ends and its tick values.
struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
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
        if hi - lo < 0.3 {
            let mid = 0.5 * (lo + hi);
            (lo, hi) = (mid - 0.15, mid + 0.15);
        }
        let pad = 0.04 * (hi - lo);
        let (lo, hi) = (lo - pad, hi + pad);
        // Ticks at 1, 2, 5 × 10^k, thinned to decades when the range is wide.
        let mantissas: &[f64] = if hi - lo > 3.0 {
            &[1.0]
        } else {
            &[1.0, 2.0, 5.0]
        };
        let mut ticks = Vec::new();
        for k in (lo.floor() as i32)..=(hi.ceil() as i32) {
            for m in mantissas {
                let v = m * 10f64.powi(k);
                if (lo..=hi).contains(&v.log10()) {
                    ticks.push(v);
                }
            }
        }
        Axis { lo, hi, ticks }
    }

    /// Position of `v` in [0, 1] along the axis.
    fn frac(&self, v: f64) -> f64 {
        (v.log10() - self.lo) / (self.hi - self.lo)
    }
}

/// A tick label: plain digits from 0.001 to 99999, else `1e-4` style.
fn tick_label(v: f64) -> String {
    if (1e-3..1e5).contains(&v) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:e}")
    }
}

struct Layout {
    x: Axis,
    y: Axis,
    /// The whole figure, legend included.
    width: u32,
    height: u32,
}

impl Layout {
    fn of(plot: &Plot) -> Layout {
        let pts = || plot.curves.iter().flat_map(|c| c.points.iter());
        let longest = plot
            .curves
            .iter()
            .map(|c| c.label.chars().count())
            .max()
            .unwrap_or(0);
        let legend = 26.0 + (longest as u32 * font::ADVANCE) as f64 + 12.0;
        let rows = TOP + 10.0 + LEGEND_ROW * plot.curves.len() as f64 + BOTTOM;
        Layout {
            x: Axis::new(pts().map(|p| p.0)),
            y: Axis::new(pts().map(|p| p.1)),
            width: (PLOT_RIGHT + LEGEND_GAP + legend).ceil() as u32,
            height: H.max(rows.ceil() as u32),
        }
    }
    fn px(&self, x: f64) -> f64 {
        LEFT + self.x.frac(x) * (PLOT_RIGHT - LEFT)
    }
    fn py(&self, y: f64) -> f64 {
        self.height as f64 - BOTTOM - self.y.frac(y) * (self.height as f64 - TOP - BOTTOM)
    }
    /// Top-left of legend row `i` (its text's top).
    fn legend(&self, i: usize) -> (f64, f64) {
        (PLOT_RIGHT + LEGEND_GAP, TOP + 10.0 + LEGEND_ROW * i as f64)
    }
}

/// Curve `i`'s colour and whether it is dashed.
fn style(i: usize) -> ([u8; 3], bool) {
    (COLOURS[i % COLOURS.len()], (i / COLOURS.len()) % 2 == 1)
}

fn usable(p: &(f64, f64)) -> bool {
    p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite()
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

// SVG

/// The plot as an SVG document.
pub fn svg(plot: &Plot) -> String {
    let l = Layout::of(plot);
    let (w, h) = (l.width, l.height);
    let (x0, x1) = (LEFT, PLOT_RIGHT);
    let (y0, y1) = (TOP, h as f64 - BOTTOM);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    for &t in &l.x.ticks {
        let x = l.px(t);
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{y0}" x2="{x:.1}" y2="{y1}" stroke="#e1e1e1"/><line x1="{x:.1}" y1="{y1}" x2="{x:.1}" y2="{:.1}" stroke="#282828"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
            y1 + 5.0,
            y1 + 18.0,
            tick_label(t)
        );
    }
    for &t in &l.y.ticks {
        let y = l.py(t);
        let _ = writeln!(
            s,
            r##"<line x1="{x0}" y1="{y:.1}" x2="{x1}" y2="{y:.1}" stroke="#e1e1e1"/><line x1="{:.1}" y1="{y:.1}" x2="{x0}" y2="{y:.1}" stroke="#282828"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            x0 - 5.0,
            x0 - 8.0,
            y + 4.0,
            tick_label(t)
        );
    }
    let _ = writeln!(
        s,
        r##"<rect x="{x0}" y="{y0}" width="{:.1}" height="{:.1}" fill="none" stroke="#282828"/>"##,
        x1 - x0,
        y1 - y0
    );
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="22" text-anchor="middle" font-size="15">{}</text>"#,
        0.5 * (x0 + x1),
        escape(&plot.title)
    );
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
        0.5 * (x0 + x1),
        h as f64 - 14.0,
        escape(&plot.x_label)
    );
    let _ = writeln!(
        s,
        r#"<text x="18" y="{:.1}" text-anchor="middle" transform="rotate(-90 18 {:.1})">{}</text>"#,
        0.5 * (y0 + y1),
        0.5 * (y0 + y1),
        escape(&plot.y_label)
    );
    for (i, c) in plot.curves.iter().enumerate() {
        let ([r, g, b], dashed) = style(i);
        let dash = if dashed {
            r#" stroke-dasharray="7 4""#
        } else {
            ""
        };
        let pts: Vec<String> = c
            .points
            .iter()
            .filter(|p| usable(p))
            .map(|p| format!("{:.1},{:.1}", l.px(p.0), l.py(p.1)))
            .collect();
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="rgb({r},{g},{b})" stroke-width="2"{dash}/>"#,
            pts.join(" ")
        );
        for p in c.points.iter().filter(|p| usable(p)) {
            let _ = writeln!(
                s,
                r#"<circle cx="{:.1}" cy="{:.1}" r="3" fill="rgb({r},{g},{b})"/>"#,
                l.px(p.0),
                l.py(p.1)
            );
        }
        let (lx, ly) = l.legend(i);
        let ly = ly + 8.0;
        let _ = writeln!(
            s,
            r#"<line x1="{lx:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="rgb({r},{g},{b})" stroke-width="3"{dash}/><text x="{:.1}" y="{ly:.1}" font-size="10">{}</text>"#,
            ly - 4.0,
            lx + 20.0,
            ly - 4.0,
            lx + 26.0,
            escape(&c.label)
        );
    }
    s.push_str("</svg>\n");
    s
}

// PNG

struct Canvas(RgbImage);

impl Canvas {
    fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as u32) < self.0.width() && (y as u32) < self.0.height() {
            self.0.put_pixel(x as u32, y as u32, Rgb(c));
        }
    }

    /// A line `width` pixels thick (a square brush stepped along the longer axis).
    fn line(&mut self, a: (f64, f64), b: (f64, f64), c: [u8; 3], width: i64) {
        self.stroke(a, b, c, width, false);
    }

    /// [`Canvas::line`], or dashed: 7 steps drawn, 4 left out.
    fn stroke(
        &mut self,
        (ax, ay): (f64, f64),
        (bx, by): (f64, f64),
        c: [u8; 3],
        width: i64,
        dashed: bool,
    ) {
        let steps = (bx - ax).abs().max((by - ay).abs()).ceil().max(1.0) as i64;
        let half = width / 2;
        for i in 0..=steps {
            if dashed && i % 11 >= 7 {
                continue;
            }
            let t = i as f64 / steps as f64;
            let x = (ax + t * (bx - ax)).round() as i64;
            let y = (ay + t * (by - ay)).round() as i64;
            for dx in -half..width - half {
                for dy in -half..width - half {
                    self.set(x + dx, y + dy, c);
                }
            }
        }
    }

    /// Text at `scale` font pixels per glyph pixel; `anchor` 0 = left, 0.5 = centre, 1 = right
    /// of `x`; `y` is the top of the glyphs.
    fn text(&mut self, s: &str, x: f64, y: f64, scale: u32, anchor: f64, c: [u8; 3]) {
        let width = (s.chars().count() as u32 * font::ADVANCE * scale) as f64;
        let mut cx = (x - anchor * width).round() as i64;
        let cy = y.round() as i64;
        for ch in s.chars() {
            let g = font::glyph(ch);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..5 {
                    if bits & (0x10 >> col) != 0 {
                        for sx in 0..scale as i64 {
                            for sy in 0..scale as i64 {
                                self.set(
                                    cx + col * scale as i64 + sx,
                                    cy + row as i64 * scale as i64 + sy,
                                    c,
                                );
                            }
                        }
                    }
                }
            }
            cx += (font::ADVANCE * scale) as i64;
        }
    }

    /// Text turned 90° counter-clockwise, centred on (x, y).
    fn text_vertical(&mut self, s: &str, x: f64, y: f64, scale: u32, c: [u8; 3]) {
        let len = (s.chars().count() as u32 * font::ADVANCE * scale) as i64;
        let mut flat = Canvas(RgbImage::from_pixel(
            len as u32,
            font::HEIGHT * scale,
            Rgb(BACKGROUND),
        ));
        flat.text(s, 0.0, 0.0, scale, 0.0, c);
        let (x0, y0) = (x.round() as i64, y.round() as i64 + len / 2);
        for (px, py, p) in flat.0.enumerate_pixels() {
            if p.0 != BACKGROUND {
                self.set(x0 + py as i64, y0 - px as i64, p.0);
            }
        }
    }
}

/// Draws `s` into `img` with the plots' bitmap font, `scale` image pixels per font pixel;
/// `anchor` 0 = left, 0.5 = centre, 1 = right of `x`; `y` is the top of the glyphs.
pub fn draw_text(img: &mut RgbImage, s: &str, x: f64, y: f64, scale: u32, anchor: f64, c: [u8; 3]) {
    let mut canvas = Canvas(std::mem::take(img));
    canvas.text(s, x, y, scale, anchor, c);
    *img = canvas.0;
}

/// The plot rasterised to an RGB image.
pub fn raster(plot: &Plot) -> RgbImage {
    let l = Layout::of(plot);
    let (x0, x1) = (LEFT, PLOT_RIGHT);
    let (y0, y1) = (TOP, l.height as f64 - BOTTOM);
    let mut c = Canvas(RgbImage::from_pixel(l.width, l.height, Rgb(BACKGROUND)));
    for &t in &l.x.ticks {
        let x = l.px(t).round();
        c.line((x, y0), (x, y1), GRID, 1);
        c.line((x, y1), (x, y1 + 5.0), AXIS, 1);
        c.text(&tick_label(t), x, y1 + 9.0, 1, 0.5, AXIS);
    }
    for &t in &l.y.ticks {
        let y = l.py(t).round();
        c.line((x0, y), (x1, y), GRID, 1);
        c.line((x0 - 5.0, y), (x0, y), AXIS, 1);
        c.text(&tick_label(t), x0 - 8.0, y - 3.0, 1, 1.0, AXIS);
    }
    for (a, b) in [
        ((x0, y0), (x1, y0)),
        ((x1, y0), (x1, y1)),
        ((x1, y1), (x0, y1)),
        ((x0, y1), (x0, y0)),
    ] {
        c.line(a, b, AXIS, 1);
    }
    c.text(&plot.title, 0.5 * (x0 + x1), 12.0, 2, 0.5, AXIS);
    c.text(
        &plot.x_label,
        0.5 * (x0 + x1),
        l.height as f64 - 22.0,
        1,
        0.5,
        AXIS,
    );
    c.text_vertical(&plot.y_label, 14.0, 0.5 * (y0 + y1), 1, AXIS);
    for (i, curve) in plot.curves.iter().enumerate() {
        let (colour, dashed) = style(i);
        let pts: Vec<(f64, f64)> = curve
            .points
            .iter()
            .filter(|p| usable(p))
            .map(|p| (l.px(p.0), l.py(p.1)))
            .collect();
        for w in pts.windows(2) {
            c.stroke(w[0], w[1], colour, 2, dashed);
        }
        for &p in &pts {
            c.line(p, p, colour, 5);
        }
        let (lx, ly) = l.legend(i);
        c.stroke((lx, ly + 3.0), (lx + 20.0, ly + 3.0), colour, 3, dashed);
        c.text(&curve.label, lx + 26.0, ly, 1, 0.0, AXIS);
    }
    c.0
}

/// Writes `stem.svg` and `stem.png`.
pub fn write(plot: &Plot, stem: &Path) -> anyhow::Result<()> {
    let svg_path = stem.with_extension("svg");
    std::fs::write(&svg_path, svg(plot))
        .with_context(|| format!("cannot write {}", svg_path.display()))?;
    let png_path = stem.with_extension("png");
    raster(plot)
        .save(&png_path)
        .with_context(|| format!("cannot write {}", png_path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curves(n: usize, label_len: usize) -> Plot {
        Plot {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            curves: (0..n)
                .map(|i| Curve {
                    label: format!("{i}{}", "x".repeat(label_len)),
                    points: vec![(1.0, 1.0 + i as f64), (100.0, 0.1 + 0.01 * i as f64)],
                })
                .collect(),
        }
    }

    #[test]
    fn the_legend_sits_beside_the_plot_and_fits_its_longest_label() {
        let p = curves(3, 60);
        let img = raster(&p);
        let label_px = 61 * font::ADVANCE;
        assert!(img.width() as f64 >= PLOT_RIGHT + LEGEND_GAP + 26.0 + label_px as f64);
        // Nothing but background and the frame between the plot area and the legend.
        for y in 0..img.height() {
            for x in (PLOT_RIGHT as u32 + 3)..(PLOT_RIGHT + LEGEND_GAP) as u32 - 1 {
                assert_eq!(img.get_pixel(x, y).0, BACKGROUND, "({x}, {y})");
            }
        }
        // Many curves make the figure taller rather than overflow.
        assert!(raster(&curves(40, 5)).height() > H);
        assert!(svg(&p).contains(&format!("width=\"{}\"", img.width())));
    }

    #[test]
    fn curves_beyond_the_palette_are_dashed() {
        assert_eq!(style(0), (COLOURS[0], false));
        assert_eq!(style(COLOURS.len()), (COLOURS[0], true));
        let p = curves(COLOURS.len() + 1, 3);
        let img = raster(&p);
        let l = Layout::of(&p);
        // The legend samples of curve 0 (solid) and curve 7 (dashed), same colour.
        let count = |i: usize| {
            let (lx, ly) = l.legend(i);
            (lx as u32..lx as u32 + 20)
                .filter(|&x| img.get_pixel(x, ly as u32 + 3).0 == COLOURS[0])
                .count()
        };
        assert_eq!(count(0), 20);
        assert!(count(COLOURS.len()) < 18, "{}", count(COLOURS.len()));
        assert!(svg(&p).contains("stroke-dasharray"));
    }
}
