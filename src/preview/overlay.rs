//! The statistics overlay: the title line's numbers as a few lines of text at the top left of the
//! displayed frame, rasterised on the host with the 5×7 bitmap font of [`super::font`] into a
//! small one-channel image that the display pass composites over a semi-transparent dark box.
//! Windowless, so it is unit-tested in every build.

use super::control::Status;
use super::font;

/// Margin around the text and gap between lines, in font pixels.
pub const PAD: u32 = 2;
pub const LINE_GAP: u32 = 2;
/// Texel value of the box around the text (the display pass darkens the frame there) ...
pub const BOX: u8 = 0;
/// ... and of a lit font pixel (drawn white).
pub const INK: u8 = 255;

/// The overlay's lines: samples per pixel, seconds, samples/s; the estimated relative standard
/// error; the estimator and sampler (as the title line, less the pass size and frame rate).
pub fn lines(s: &Status) -> Vec<String> {
    let err = if s.relative_error.is_finite() {
        format!(
            "{:.2}% rms, p95 {:.2}%",
            100.0 * s.relative_error,
            100.0 * s.p95_error
        )
    } else {
        "-".to_string()
    };
    vec![
        format!(
            "{} spp  {:.1} s  {:.3} M samples/s",
            s.spp,
            s.seconds,
            s.samples_per_second / 1e6
        ),
        format!("rel. error {err}{}", if s.paused { "  paused" } else { "" }),
        format!("{}  {}", s.estimator, s.sampler),
    ]
}

/// Font pixels are drawn as `scale`×`scale` squares: 1 below 640 pixels of width, one more per
/// 640 pixels, at most 4.
pub fn scale_for(view_width: u32) -> u32 {
    (view_width / 640 + 1).min(4)
}

/// The overlay as an image: `width`×`height` texels (rows top first), [`BOX`] or [`INK`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct OverlayImage {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<u8>,
}

impl OverlayImage {
    pub fn at(&self, x: u32, y: u32) -> u8 {
        self.texels[(y * self.width + x) as usize]
    }
}

/// Rasterises `lines` at `scale`: line `i`'s character `j` has its glyph's top-left font pixel at
/// font pixel (PAD + j·ADVANCE, PAD + i·(HEIGHT + LINE_GAP)); the box is the text's extent plus
/// PAD all round. No text (no lines, or all empty) gives an empty image: no box at all.
pub fn rasterize(lines: &[String], scale: u32) -> OverlayImage {
    let scale = scale.max(1);
    let chars: Vec<Vec<char>> = lines.iter().map(|l| l.chars().collect()).collect();
    let longest = chars.iter().map(Vec::len).max().unwrap_or(0) as u32;
    if longest == 0 {
        return OverlayImage::default();
    }
    let n = chars.len() as u32;
    // The last character's spacing column is not part of the text.
    let text_w = longest * font::ADVANCE - 1;
    let text_h = n * font::HEIGHT + (n - 1) * LINE_GAP;
    let (width, height) = ((text_w + 2 * PAD) * scale, (text_h + 2 * PAD) * scale);
    let mut texels = vec![BOX; (width * height) as usize];
    for (i, line) in chars.iter().enumerate() {
        let y0 = PAD + i as u32 * (font::HEIGHT + LINE_GAP);
        for (j, &c) in line.iter().enumerate() {
            let x0 = PAD + j as u32 * font::ADVANCE;
            for (row, bits) in font::glyph(c).iter().enumerate() {
                for col in 0..5u32 {
                    if bits >> (4 - col) & 1 == 0 {
                        continue;
                    }
                    let (fx, fy) = (x0 + col, y0 + row as u32);
                    for dy in 0..scale {
                        let y = fy * scale + dy;
                        let start = (y * width + fx * scale) as usize;
                        texels[start..start + scale as usize].fill(INK);
                    }
                }
            }
        }
    }
    OverlayImage {
        width,
        height,
        texels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The texels `rasterize` should light for `lines` at `scale`, straight from the glyph bits.
    fn expected_ink(lines: &[&str], scale: u32, x: u32, y: u32) -> bool {
        let (fx, fy) = (x / scale, y / scale);
        if fx < PAD || fy < PAD {
            return false;
        }
        let (cx, cy) = (fx - PAD, fy - PAD);
        let (line, row) = (
            cy / (font::HEIGHT + LINE_GAP),
            cy % (font::HEIGHT + LINE_GAP),
        );
        let (ch, col) = (cx / font::ADVANCE, cx % font::ADVANCE);
        if row >= font::HEIGHT || col >= 5 {
            return false;
        }
        let Some(c) = lines
            .get(line as usize)
            .and_then(|l| l.chars().nth(ch as usize))
        else {
            return false;
        };
        font::glyph(c)[row as usize] >> (4 - col) & 1 == 1
    }

    #[test]
    fn text_is_lit_exactly_where_the_glyph_bits_are() {
        for scale in [1, 2, 3] {
            let lines = ["64 spp 1.5 s", "rel. error 3.21%", "Ab-/x"];
            let owned: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            let img = rasterize(&owned, scale);
            // 16 characters, three lines, the margins.
            assert_eq!(img.width, (16 * 6 - 1 + 2 * PAD) * scale);
            assert_eq!(img.height, (3 * 7 + 2 * LINE_GAP + 2 * PAD) * scale);
            assert_eq!(img.texels.len(), (img.width * img.height) as usize);
            let mut lit = 0;
            for y in 0..img.height {
                for x in 0..img.width {
                    let want = expected_ink(&lines, scale, x, y);
                    let got = img.at(x, y);
                    assert_eq!(got, if want { INK } else { BOX }, "({x}, {y}) at ×{scale}");
                    lit += want as u32;
                }
            }
            // Squares of scale×scale per font pixel.
            assert_eq!(lit % (scale * scale), 0);
            assert!(lit > 0);
        }
    }

    #[test]
    fn a_known_glyph_lands_at_the_margin() {
        // '1' is 0x04 0x0C 0x04 0x04 0x04 0x04 0x0E: its top font pixel is column 2 of row 0.
        let img = rasterize(&["1".to_string()], 2);
        assert_eq!(
            (img.width, img.height),
            ((5 + 2 * PAD) * 2, (7 + 2 * PAD) * 2)
        );
        let (x0, y0) = (PAD * 2, PAD * 2);
        for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            assert_eq!(img.at(x0 + 4 + dx, y0 + dy), INK);
        }
        assert_eq!(img.at(x0 + 3, y0), BOX);
        assert_eq!(img.at(x0 + 6, y0), BOX);
        // The whole bottom row, 0x0E: columns 1..=3.
        let y = y0 + 6 * 2;
        let row: Vec<u8> = (0..10).map(|x| img.at(x0 + x, y)).collect();
        assert_eq!(row, [0, 0, 255, 255, 255, 255, 255, 255, 0, 0]);
        let ink = img.texels.iter().filter(|&&t| t == INK).count();
        let bits: u32 = font::glyph('1').iter().map(|b| b.count_ones()).sum();
        assert_eq!(ink as u32, bits * 4);
    }

    #[test]
    fn no_text_gives_no_overlay() {
        assert_eq!(rasterize(&[], 1), OverlayImage::default());
        assert_eq!(
            rasterize(&[String::new(), String::new()], 2),
            OverlayImage::default()
        );
        // Spaces are text: a box without ink.
        let img = rasterize(&["  ".to_string()], 1);
        assert_eq!((img.width, img.height), (11 + 2 * PAD, 7 + 2 * PAD));
        assert!(img.texels.iter().all(|&t| t == BOX));
    }

    #[test]
    fn the_lines_say_what_the_title_says() {
        let s = Status {
            scene: "box".into(),
            spp: 64,
            seconds: 12.34,
            samples_per_second: 17_000.0,
            relative_error: 0.0321,
            p95_error: 0.0789,
            estimator: "path/mis-power".into(),
            sampler: "independent".into(),
            pass_spp: 8,
            pass_rows: 4,
            fps: 30.0,
            paused: false,
        };
        assert_eq!(
            lines(&s),
            [
                "64 spp  12.3 s  0.017 M samples/s",
                "rel. error 3.21% rms, p95 7.89%",
                "path/mis-power  independent"
            ]
        );
        let s = Status {
            relative_error: f64::INFINITY,
            paused: true,
            ..s
        };
        assert_eq!(lines(&s)[1], "rel. error -  paused");
        // Every character the lines use has a glyph (no boxes for unknown characters).
        let unknown = font::glyph('\u{1}');
        for l in lines(&s) {
            for c in l.chars() {
                assert_ne!(font::glyph(c), unknown, "{c:?} in {l:?}");
            }
        }
        assert_eq!(scale_for(256), 1);
        assert_eq!(scale_for(1280), 3);
    }
}
