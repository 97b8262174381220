//! The legend panel to the right of a cost map (`legend=true`): the layer's
//! name, its colour bar with the values at five ticks (the same ends as
//! the `twinpath:scale_min`/`scale_max` text chunks), and a key for every
//! other colour and mark the image shows: blocked cells, zones, each path,
//! the start and the goal.
//!
//! Text is 8 × 8 glyphs at a whole factor that grows with the map's height,
//! so labels stay readable on large maps; the panel has a fixed width per
//! factor, so an image's size is known before it is drawn.

use super::draw::{Canvas, GLYPH, Rgb};

/// Characters a panel line holds.
const LINE_CHARS: usize = 15;
/// The text's colour.
const INK: Rgb = [25, 25, 25];
/// The panel's background.
pub const PAPER: Rgb = [255, 255, 255];
/// Ticks on the colour bar.
const TICKS: usize = 5;
/// Most key rows any legend has: three cell kinds, two paths, two marks.
const MAX_KEYS: usize = 7;

/// What one key row shows beside its label.
#[derive(Debug, Clone)]
pub enum Swatch {
    /// A square of a cell colour.
    Fill(Rgb),
    /// A stroke of a path, as wide as the path is drawn.
    Line(Rgb, f64),
    /// A map mark, drawn by the same function as on the map.
    Mark(fn(&mut Canvas, (f64, f64), f64)),
    /// A square of a cell colour under the hatching of blocked cells.
    Hatch(Rgb),
}

/// The colour of the hatching over blocked cells.
pub const HATCH: Rgb = [40, 40, 40];

/// Whether pixel `(x, y)` of a hatched area is a stroke: diagonals 4 pixels
/// apart, so the colour under them stays readable.
pub fn hatched(x: usize, y: usize) -> bool {
    (x + y).is_multiple_of(4)
}

/// Hatches the `w × h` rectangle at `(x, y)`.
fn hatch(canvas: &mut Canvas, x: i64, y: i64, w: usize, h: usize) {
    for j in 0..h {
        for i in 0..w {
            if hatched(i, j) {
                canvas.put(x + i as i64, y + j as i64, HATCH);
            }
        }
    }
}

/// One key row.
#[derive(Debug, Clone)]
pub struct Key {
    /// What it is.
    pub label: String,
    /// How it looks.
    pub swatch: Swatch,
}

/// A continuous colour scale.
#[derive(Debug, Clone, Copy)]
pub struct Bar {
    /// The value at the bottom.
    pub min: f64,
    /// The value at the top.
    pub max: f64,
    /// The colour at a fraction `t` in [0, 1] of the way up.
    pub ramp: fn(f64) -> Rgb,
}

/// A legend: a title, maybe a colour bar, and keys.
#[derive(Debug, Clone)]
pub struct Legend {
    /// The layer's name and unit.
    pub title: String,
    /// The colour scale of a graded layer.
    pub bar: Option<Bar>,
    /// Every other colour and mark.
    pub keys: Vec<Key>,
}

/// The text factor for a map `map_height` pixels high: 1 up to 400, then
/// one more per 400, at most 3.
pub fn factor(map_height: usize) -> usize {
    (map_height / 400).clamp(1, 3)
}

/// Pixels between the panel's edge and its contents, and between rows.
fn pad(f: usize) -> usize {
    6 * f
}

/// Height of a text row.
fn line(f: usize) -> usize {
    (GLYPH + 5) * f
}

/// The bar's least height.
fn min_bar(f: usize) -> usize {
    80 * f
}

/// The panel's width at factor `f`.
pub fn width(f: usize) -> usize {
    2 * pad(f) + LINE_CHARS * GLYPH * f
}

/// The most height any legend needs beside a map `map_height` high: the
/// size an image is checked and budgeted at before it is drawn.
pub fn max_height(map_height: usize) -> usize {
    let f = factor(map_height);
    map_height.max(2 * pad(f) + line(f) * (2 + MAX_KEYS) + min_bar(f) + pad(f))
}

/// Ticks written with enough decimals to tell them apart.
fn tick_label(value: f64, span: f64) -> String {
    let decimals = (2.0 - span.abs().max(1e-9).log10().floor()).clamp(0.0, 4.0) as usize;
    format!("{value:.decimals$}")
}

impl Legend {
    /// Draws the panel with its left edge at column `x0` of `canvas`, beside
    /// a map `map_height` pixels high (the bar stretches to use its height).
    pub fn draw(&self, canvas: &mut Canvas, x0: usize, map_height: usize) {
        let f = factor(map_height);
        let (pad, line) = (pad(f), line(f));
        let x = (x0 + pad) as i64;
        canvas.fill_rect(x0 as i64, 0, width(f), canvas.height(), PAPER);
        // A rule between map and panel.
        canvas.fill_rect(x0 as i64, 0, f, canvas.height(), [160, 160, 160]);
        let mut y = pad;
        canvas.text(x, y as i64, &self.title, f, INK);
        y += line;
        if let Some(bar) = &self.bar {
            let keys = line * self.keys.len() + pad;
            let room = canvas.height().saturating_sub(y + keys + 2 * pad + line);
            let height = room.clamp(min_bar(f), 4 * min_bar(f));
            y += line / 2;
            self.draw_bar(canvas, bar, x, y, height, f);
            y += height + line;
        }
        for key in &self.keys {
            draw_key(canvas, key, x, y, f);
            y += line;
        }
    }

    fn draw_bar(
        &self,
        canvas: &mut Canvas,
        bar: &Bar,
        x: i64,
        top: usize,
        height: usize,
        f: usize,
    ) {
        let w = 2 * GLYPH * f - 2 * f;
        for j in 0..height {
            let t = 1.0 - j as f64 / (height - 1).max(1) as f64;
            canvas.fill_rect(x, (top + j) as i64, w, 1, (bar.ramp)(t));
        }
        let span = bar.max - bar.min;
        for k in 0..TICKS {
            let t = k as f64 / (TICKS - 1) as f64;
            let ty = top + ((1.0 - t) * (height - 1) as f64).round() as usize;
            // The tick on the bar's far side: a dash just before the label
            // would read as a minus sign.
            canvas.fill_rect(x - (4 * f) as i64, ty as i64, 3 * f, f, INK);
            let label = tick_label(bar.min + t * span, span);
            let ly = ty as i64 - (GLYPH * f / 2) as i64;
            canvas.text(x + (w + 4 * f) as i64, ly, &label, f, INK);
        }
    }
}

/// One key row: its swatch in the first two characters' room, its label after.
fn draw_key(canvas: &mut Canvas, key: &Key, x: i64, y: usize, f: usize) {
    let (w, h) = (2 * GLYPH * f - 2 * f, GLYPH * f);
    let centre = (x as f64 + w as f64 / 2.0, y as f64 + h as f64 / 2.0);
    match key.swatch {
        Swatch::Fill(c) => {
            canvas.fill_rect(x, y as i64, w, h, [120, 120, 120]);
            canvas.fill_rect(x + f as i64, (y + f) as i64, w - 2 * f, h - 2 * f, c);
        }
        Swatch::Line(c, width) => {
            // As drawn on the map, but no taller than the row, and its round
            // ends inside the swatch's room.
            let width = width.min(h as f64);
            let r = width / 2.0;
            let (a, b) = (
                (x as f64 + r, centre.1),
                (x as f64 + w as f64 - r, centre.1),
            );
            canvas.polyline(&[a, b], width, c);
        }
        Swatch::Hatch(c) => {
            canvas.fill_rect(x, y as i64, w, h, c);
            hatch(canvas, x, y as i64, w, h);
        }
        Swatch::Mark(draw) => draw(canvas, centre, h as f64 / 2.0),
    }
    canvas.text(
        x + (2 * GLYPH * f + 3 * f) as i64,
        y as i64,
        &key.label,
        f,
        INK,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_have_decimals_enough_for_their_span() {
        assert_eq!(tick_label(0.25, 1.0), "0.25");
        assert_eq!(tick_label(12.5, 30.0), "12.5");
        assert_eq!(tick_label(0.15, 0.6), "0.150");
        assert_eq!(tick_label(1500.0, 3000.0), "1500");
    }

    #[test]
    fn the_panel_fits_in_the_size_reserved_for_it() {
        for map_height in [10, 159, 400, 1200, 4000] {
            let f = factor(map_height);
            let legend = Legend {
                title: "danger (mean)".into(),
                bar: Some(Bar {
                    min: 0.0,
                    max: 1.0,
                    ramp: |t| [(255.0 * t) as u8, 0, 0],
                }),
                keys: (0..MAX_KEYS)
                    .map(|k| Key {
                        label: format!("key {k}"),
                        swatch: Swatch::Fill([0, 0, 255]),
                    })
                    .collect(),
            };
            let height = max_height(map_height);
            let mut canvas = Canvas::new(width(f), height, [7, 7, 7]);
            legend.draw(&mut canvas, 0, map_height);
            // The last key's swatch is inside the panel, and nothing of the
            // background the panel was drawn on is left.
            let blue = (0..height).any(|y| (0..width(f)).any(|x| canvas.get(x, y) == [0, 0, 255]));
            assert!(blue, "{map_height}");
            let bare = (0..height).any(|y| (0..width(f)).any(|x| canvas.get(x, y) == [7, 7, 7]));
            assert!(!bare, "{map_height}");
            assert!(LINE_CHARS >= "danger (mean)".len());
        }
    }
}
