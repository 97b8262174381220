//! Drawing on an 8-bit RGB raster, rows from the top: thick polylines,
//! discs, squares, filled rectangles and text. What the cost map's
//! annotations (paths, markers, the legend) are made of.
//!
//! Shapes are decided per pixel by the distance from the pixel's centre, so
//! a line of width `w` covers every pixel whose centre lies within `w/2` of
//! it, whatever its direction. Text uses the public-domain 8 × 8 glyphs of
//! the `font8x8` crate (dhepper/font8x8), scaled by a whole factor.

/// An RGB colour.
pub type Rgb = [u8; 3];

/// A point in pixel coordinates: x to the right, y down, pixel `(i, j)`
/// spanning `[i, i+1) × [j, j+1)`.
pub type Px = (f64, f64);

/// Side of a glyph, pixels at factor 1.
pub const GLYPH: usize = 8;

/// An RGB raster.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

impl Canvas {
    /// A `width × height` raster filled with `fill`.
    pub fn new(width: usize, height: usize, fill: Rgb) -> Canvas {
        Canvas {
            width,
            height,
            rgb: fill.repeat(width * height),
        }
    }

    /// Pixels across.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Pixels down.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The colour of pixel `(x, y)`; panics outside the raster.
    pub fn get(&self, x: usize, y: usize) -> Rgb {
        let i = 3 * (y * self.width + x);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Paints pixel `(x, y)`; outside the raster, nothing.
    pub fn put(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = 3 * (y as usize * self.width + x as usize);
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    /// Row `y` from column `x` on, as RGB bytes, for writing a run at once.
    pub fn row_mut(&mut self, x: usize, y: usize) -> &mut [u8] {
        let start = 3 * (y * self.width + x);
        let end = 3 * (y + 1) * self.width;
        &mut self.rgb[start..end]
    }

    /// Fills the rectangle of `w × h` pixels whose top-left pixel is `(x, y)`.
    pub fn fill_rect(&mut self, x: i64, y: i64, w: usize, h: usize, c: Rgb) {
        for j in y..y + h as i64 {
            for i in x..x + w as i64 {
                self.put(i, j, c);
            }
        }
    }

    /// Paints every pixel whose centre is within `width / 2` of a segment
    /// of `points` (a disc for a single point).
    pub fn polyline(&mut self, points: &[Px], width: f64, c: Rgb) {
        let r = width / 2.0;
        match points {
            [] => {}
            [p] => self.disc(*p, r, c),
            _ => {
                for pair in points.windows(2) {
                    self.segment(pair[0], pair[1], r, c);
                }
            }
        }
    }

    /// Pixels whose centre is within `r` of segment `a`–`b`.
    fn segment(&mut self, a: Px, b: Px, r: f64, c: Rgb) {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        self.cover(a, b, r, c, |p| {
            let t = if len2 > 0.0 {
                (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (ex, ey) = (p.0 - (a.0 + t * dx), p.1 - (a.1 + t * dy));
            ex * ex + ey * ey <= r * r
        });
    }

    /// Pixels whose centre is within `r` of `centre`.
    pub fn disc(&mut self, centre: Px, r: f64, c: Rgb) {
        self.cover(centre, centre, r, c, |p| {
            let (ex, ey) = (p.0 - centre.0, p.1 - centre.1);
            ex * ex + ey * ey <= r * r
        });
    }

    /// Pixels whose centre is within `half` of `centre` along both axes.
    pub fn square(&mut self, centre: Px, half: f64, c: Rgb) {
        self.cover(centre, centre, half, c, |p| {
            (p.0 - centre.0).abs() <= half && (p.1 - centre.1).abs() <= half
        });
    }

    /// Paints the pixels of the box around `a` and `b`, grown by `r`, whose
    /// centres `inside` accepts.
    fn cover(&mut self, a: Px, b: Px, r: f64, c: Rgb, inside: impl Fn(Px) -> bool) {
        let x0 = (a.0.min(b.0) - r).floor().max(0.0) as i64;
        let y0 = (a.1.min(b.1) - r).floor().max(0.0) as i64;
        let x1 = ((a.0.max(b.0) + r).ceil() as i64).min(self.width as i64);
        let y1 = ((a.1.max(b.1) + r).ceil() as i64).min(self.height as i64);
        for y in y0..y1 {
            for x in x0..x1 {
                if inside((x as f64 + 0.5, y as f64 + 0.5)) {
                    self.put(x, y, c);
                }
            }
        }
    }

    /// Writes `text` with its top-left corner at `(x, y)`, each glyph pixel
    /// `factor × factor`; returns the width written. Characters the font
    /// lacks are blanks.
    pub fn text(&mut self, x: i64, y: i64, text: &str, factor: usize, c: Rgb) -> usize {
        for (k, ch) in text.chars().enumerate() {
            let left = x + (k * GLYPH * factor) as i64;
            for (row, bits) in glyph(ch).iter().enumerate() {
                for col in 0..GLYPH {
                    // The font's bit 0 is a row's leftmost pixel.
                    if bits >> col & 1 == 1 {
                        let (px, py) = (left + (col * factor) as i64, y + (row * factor) as i64);
                        self.fill_rect(px, py, factor, factor, c);
                    }
                }
            }
        }
        text_width(text, factor)
    }

    /// The RGB bytes, rows from the top.
    pub fn into_rgb(self) -> Vec<u8> {
        self.rgb
    }
}

/// Pixels across `text` at `factor`.
pub fn text_width(text: &str, factor: usize) -> usize {
    text.chars().count() * GLYPH * factor
}

/// The glyph of `c`: basic Latin, and Greek (for γ, λ).
fn glyph(c: char) -> [u8; 8] {
    use font8x8::legacy::{BASIC_LEGACY, GREEK_LEGACY, NOTHING_TO_DISPLAY};
    let code = c as usize;
    match code {
        0..=127 => BASIC_LEGACY[code],
        0x390..=0x3C9 => GREEK_LEGACY[code - 0x390],
        _ => NOTHING_TO_DISPLAY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const INK: Rgb = [255, 0, 0];

    fn painted(c: &Canvas) -> Vec<(usize, usize)> {
        (0..c.height())
            .flat_map(|y| (0..c.width()).map(move |x| (x, y)))
            .filter(|&(x, y)| c.get(x, y) == INK)
            .collect()
    }

    #[test]
    fn a_line_is_as_wide_as_asked_in_any_direction() {
        for width in [1.0, 3.0, 5.0] {
            // Across, a horizontal line through pixel centres covers
            // `width` rows.
            let mut c = Canvas::new(40, 40, [255; 3]);
            c.polyline(&[(5.0, 20.5), (35.0, 20.5)], width, INK);
            let rows: std::collections::BTreeSet<usize> = painted(&c).iter().map(|p| p.1).collect();
            assert_eq!(rows.len(), width as usize, "{width}");
            // A diagonal one through pixel centres: a row crosses it over
            // `width · √2` pixels, never fewer than `width`.
            let mut d = Canvas::new(41, 41, [255; 3]);
            d.polyline(&[(5.5, 5.5), (35.5, 35.5)], width, INK);
            let run = (0..41).filter(|&x| d.get(x, 20) == INK).count();
            assert!(run >= width as usize, "{width}: {run}");
        }
    }

    #[test]
    fn shapes_stay_inside_the_raster() {
        let mut c = Canvas::new(10, 10, [255; 3]);
        c.disc((0.0, 0.0), 4.0, INK);
        c.square((10.0, 10.0), 3.0, INK);
        c.polyline(&[(-5.0, 5.0), (15.0, 5.0)], 3.0, INK);
        assert!(painted(&c).contains(&(0, 0)) && painted(&c).contains(&(9, 9)));
    }

    #[test]
    fn text_draws_the_fonts_glyphs_at_a_factor() {
        let mut c = Canvas::new(32, 16, [255; 3]);
        let w = c.text(0, 0, "1γ", 2, INK);
        assert_eq!(w, 32);
        // Every inked pixel comes in 2 × 2 blocks, and both glyphs have ink.
        let ink = painted(&c);
        assert!(ink.iter().any(|p| p.0 < 16) && ink.iter().any(|p| p.0 >= 16));
        assert!(
            ink.iter()
                .all(|&(x, y)| c.get(x ^ 1, y) == INK && c.get(x, y ^ 1) == INK)
        );
        assert_eq!(text_width("abc", 1), 24);
    }
}
