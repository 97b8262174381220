//! Cost-map images: one PNG pixel per cell (times an integer scale), north up,
//! with planned paths, their start and goal, and optionally a legend drawn
//! over them. This module is a view of a [`Twin`]: it picks each pixel's
//! colour ([`danger`] for the danger layer) and draws on it ([`draw`],
//! [`legend`]); [`crate::formats::png`] writes the PNG.
//!
//! Layers: `occupancy` (blocked black, free white, zones amber), `distance`
//! (clearance to the nearest footprint or base-map cell, viridis, capped at
//! the influence radius), `repulsive` (the potential F, yellow to red, 0 to its maximum),
//! `combined` (the per-metre cost factor 1 + γF, yellow to red, 1 to its
//! maximum) and `danger` (each obstacle's posterior mean, fading to nothing at
//! the influence radius, yellow to red on a fixed 0–1 scale); blocked cells are
//! grey on the graded layers (on `danger`, those no obstacle is near), and
//! the cells keep-out zones block are drawn over them in [`KEEPOUT`] magenta
//! (as an overlay by the caller). Paths
//! are lines at least 3 pixels wide through their cells' centres, each drawn
//! before the next one wider, so where they share cells both show; the start is
//! a green disc, the goal a purple square. The colour scale's ends travel in
//! the PNG's text chunks (`twinpath:layer`, `twinpath:scale_min`,
//! `twinpath:scale_max`); without a legend the image keeps the grid's exact
//! size (times the scale), with one it is wider by the panel
//! ([`legend::width`]) and at least [`legend::max_height`] high.

pub mod danger;
pub mod draw;
pub mod legend;

use serde::{Deserialize, Serialize};

use crate::grid::{Grid, RowSpan};
use crate::site::{ObstacleKind, Point};
use crate::stop::{Stop, Stopped};
use crate::twin::Twin;
use draw::{Canvas, Px, Rgb};
use legend::{Bar, Key, Legend, Swatch};

/// Which quantity to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Layer {
    /// Blocked, free and zone cells.
    Occupancy,
    /// Clearance to the nearest footprint.
    Distance,
    /// The potential F.
    Repulsive,
    /// The step-cost factor 1 + γF.
    #[default]
    Combined,
    /// Each obstacle's posterior mean near it, on a fixed 0–1 scale.
    Danger,
}

impl Layer {
    /// The name requests spell it by.
    pub fn as_str(self) -> &'static str {
        match self {
            Layer::Occupancy => "occupancy",
            Layer::Distance => "distance",
            Layer::Repulsive => "repulsive",
            Layer::Combined => "combined",
            Layer::Danger => "danger",
        }
    }
}

/// A path to draw: its cells, colour and the legend's name for it.
#[derive(Debug, Clone, Copy)]
pub struct Overlay<'a> {
    /// Flat cell indices, in order along the path.
    pub cells: &'a [usize],
    /// The line's colour, 8-bit RGB.
    pub colour: [u8; 3],
    /// What the legend calls it.
    pub label: &'a str,
}

/// Which end of a path a mark shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkerKind {
    /// A green disc.
    Start,
    /// A purple square.
    Goal,
}

/// A mark at a point of the site.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marker {
    /// Where, metres.
    pub at: Point,
    /// Which mark.
    pub kind: MarkerKind,
}

impl Marker {
    /// The start and goal marks of a route from `start` to `goal`.
    pub fn ends(start: Point, goal: Point) -> [Marker; 2] {
        [
            Marker {
                at: start,
                kind: MarkerKind::Start,
            },
            Marker {
                at: goal,
                kind: MarkerKind::Goal,
            },
        ]
    }
}

/// What is drawn over a layer.
#[derive(Debug, Clone, Copy, Default)]
pub struct Annotations<'a> {
    /// Paths, drawn in order (later on top, and narrower).
    pub paths: &'a [Overlay<'a>],
    /// Marks, drawn over the paths.
    pub markers: &'a [Marker],
    /// Whether to add the legend panel.
    pub legend: bool,
    /// Cells keep-out zones block, painted [`KEEPOUT`] over the layer and
    /// under the paths.
    pub keepout: &'a [usize],
}

/// Fill of the start mark.
pub const START: Rgb = [0, 170, 70];
/// Fill of the goal mark.
pub const GOAL: Rgb = [150, 40, 210];

/// The image would be larger than allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("a {width} x {height} pixel image exceeds the limit of {limit} pixels; lower `scale`")]
pub struct ImageTooLarge {
    /// Pixels across.
    pub width: u64,
    /// Pixels up.
    pub height: u64,
    /// The limit.
    pub limit: u64,
}

/// Largest image rendered, pixels.
pub const MAX_PIXELS: u64 = 64 * 1024 * 1024;

/// A rendered image and the values its colour scale spans.
#[derive(Debug, Clone)]
pub struct Image {
    /// PNG bytes.
    pub png: Vec<u8>,
    /// Value at the low end of the colour scale.
    pub scale_min: f64,
    /// Value at the high end.
    pub scale_max: f64,
}

/// The image size of `grid` at `scale` (with the legend panel when
/// `legend`; at most that, since the panel is as high as its tallest kind),
/// or why it is too large.
pub fn check_size(grid: &Grid, scale: u32, legend: bool) -> Result<(u64, u64), ImageTooLarge> {
    let scale = scale.max(1) as u64;
    let (mut w, mut h) = (grid.width() as u64 * scale, grid.height() as u64 * scale);
    if legend {
        let f = legend::factor(h as usize);
        w += legend::width(f) as u64;
        h = legend::max_height(h as usize) as u64;
    }
    if w.saturating_mul(h) > MAX_PIXELS || w > u32::MAX as u64 || h > u32::MAX as u64 {
        return Err(ImageTooLarge {
            width: w,
            height: h,
            limit: MAX_PIXELS,
        });
    }
    Ok((w, h))
}

/// Renders `layer` of `twin` at `scale` pixels per cell with `notes` drawn
/// on top.
pub fn render(
    twin: &Twin,
    layer: Layer,
    gamma: f64,
    scale: u32,
    notes: &Annotations<'_>,
) -> Result<Image, ImageTooLarge> {
    render_until(twin, layer, gamma, scale, notes, &Stop::never()).map_err(|e| match e {
        RenderError::TooLarge(e) => e,
        RenderError::Stopped(_) => unreachable!("never stopped"),
    })
}

/// Why [`render_until`] drew no image.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// The image would be too large.
    #[error(transparent)]
    TooLarge(#[from] ImageTooLarge),
    /// Nobody waits for it any more.
    #[error(transparent)]
    Stopped(#[from] Stopped),
}

/// [`render`], given up once `stop` is raised: looked at before each row
/// of cells is painted and every 64 rows of the image's compression.
pub fn render_until(
    twin: &Twin,
    layer: Layer,
    gamma: f64,
    scale: u32,
    notes: &Annotations<'_>,
    stop: &Stop,
) -> Result<Image, RenderError> {
    let grid = twin.grid();
    check_size(grid, scale, notes.legend)?;
    let scale = scale.max(1) as usize;
    let (cells, scale_min, scale_max) = colour_cells(twin, layer, gamma);
    let (map_w, map_h) = (grid.width() * scale, grid.height() * scale);
    let legend = notes
        .legend
        .then(|| legend_of(layer, scale_min, scale_max, notes, scale));
    let (w, h) = match legend {
        Some(_) => (
            map_w + legend::width(legend::factor(map_h)),
            legend::max_height(map_h),
        ),
        None => (map_w, map_h),
    };
    let mut canvas = Canvas::new(w, h, legend::PAPER);
    // On the danger layer blocked cells keep their colour under a hatching.
    let hatched = (layer == Layer::Danger).then(|| twin.occupancy().as_slice());
    paint_map(&mut canvas, grid, &cells, hatched, scale, stop)?;
    for &c in notes.keepout {
        let (x, y) = grid.coords(c);
        let (left, top) = (x * scale, (grid.height() - 1 - y) * scale);
        canvas.fill_rect(left as i64, top as i64, scale, scale, KEEPOUT);
    }
    let widths = path_widths(scale, notes.paths.len());
    for (o, width) in notes.paths.iter().zip(widths) {
        let points: Vec<Px> = o.cells.iter().map(|&c| cell_px(grid, c, scale)).collect();
        canvas.polyline(&points, width, o.colour);
    }
    let size = marker_size(scale);
    for m in notes.markers {
        mark(m.kind)(&mut canvas, world_px(grid, m.at, scale), size);
    }
    if let Some(legend) = &legend {
        legend.draw(&mut canvas, map_w, map_h);
    }
    let rgb = canvas.into_rgb();
    Ok(Image {
        png: encode(&rgb, w as u32, h as u32, layer, scale_min, scale_max, stop)?,
        scale_min,
        scale_max,
    })
}

/// Each cell as a `scale × scale` block, north up; the cells `hatched`
/// marks under [`legend::HATCH`] diagonals. Gives up between rows once
/// `stop` is raised.
fn paint_map(
    canvas: &mut Canvas,
    grid: &Grid,
    cells: &[Rgb],
    hatched: Option<&[bool]>,
    scale: usize,
    stop: &Stop,
) -> Result<(), Stopped> {
    let width = grid.width() * scale;
    for row in 0..grid.height() {
        stop.check()?;
        let top = (grid.height() - 1 - row) * scale;
        let line = &mut canvas.row_mut(0, top)[..3 * width];
        for (x, px) in line.chunks_exact_mut(3 * scale).enumerate() {
            let c = cells[grid.index(x, row)];
            for p in px.chunks_exact_mut(3) {
                p.copy_from_slice(&c);
            }
        }
        let line = line.to_vec();
        for k in 1..scale {
            canvas.row_mut(0, top + k)[..3 * width].copy_from_slice(&line);
        }
    }
    let Some(hatched) = hatched else {
        return Ok(());
    };
    for (i, _) in hatched.iter().enumerate().filter(|(_, h)| **h) {
        let (x, y) = grid.coords(i);
        let (left, top) = (x * scale, (grid.height() - 1 - y) * scale);
        for j in top..top + scale {
            for k in left..left + scale {
                if legend::hatched(k, j) {
                    canvas.put(k as i64, j as i64, legend::HATCH);
                }
            }
        }
    }
    Ok(())
}

/// Widths of `n` paths drawn in order: the last at least 3 pixels and a
/// cell wide, each earlier one a cell's half (at least a pixel) wider on
/// both sides, so a later path over the same cells leaves the earlier one
/// showing along its edges.
fn path_widths(scale: usize, n: usize) -> impl Iterator<Item = f64> {
    let base = scale.max(3) as f64;
    let edge = (scale as f64 / 2.0).max(1.0);
    (0..n).map(move |k| base + 2.0 * edge * (n - 1 - k) as f64)
}

/// Half the side of a mark: three path widths across.
fn marker_size(scale: usize) -> f64 {
    1.5 * scale.max(3) as f64
}

/// The pixel at the centre of cell `index`.
fn cell_px(grid: &Grid, index: usize, scale: usize) -> Px {
    let (x, y) = grid.coords(index);
    let s = scale as f64;
    (
        (x as f64 + 0.5) * s,
        (grid.height() - 1 - y) as f64 * s + 0.5 * s,
    )
}

/// The pixel at point `p` of the site.
fn world_px(grid: &Grid, p: Point, scale: usize) -> Px {
    let (o, r, s) = (grid.origin(), grid.resolution(), scale as f64);
    (
        (p.x - o.x) / r * s,
        (grid.height() as f64 - (p.y - o.y) / r) * s,
    )
}

/// How a mark is drawn: a fill inside a white ring inside a black one, so
/// it stands out on every layer.
fn mark(kind: MarkerKind) -> fn(&mut Canvas, Px, f64) {
    match kind {
        MarkerKind::Start => |c, at, half| {
            c.disc(at, half + 2.0, [0, 0, 0]);
            c.disc(at, half + 1.0, [255, 255, 255]);
            c.disc(at, half, START);
        },
        MarkerKind::Goal => |c, at, half| {
            let half = half * 0.85;
            c.square(at, half + 2.0, [0, 0, 0]);
            c.square(at, half + 1.0, [255, 255, 255]);
            c.square(at, half, GOAL);
        },
    }
}

/// The legend of `layer` with the scale `lo..hi` and what `notes` draw.
fn legend_of(layer: Layer, lo: f64, hi: f64, notes: &Annotations<'_>, scale: usize) -> Legend {
    let title = match layer {
        Layer::Occupancy => "occupancy",
        Layer::Distance => "clearance, m",
        Layer::Repulsive => "potential F",
        Layer::Combined => "cost factor",
        Layer::Danger => "danger (mean)",
    };
    let graded: Option<fn(f64) -> Rgb> = match layer {
        Layer::Occupancy => None,
        Layer::Distance => Some(|t| ramp(colorous::VIRIDIS, t)),
        Layer::Repulsive | Layer::Combined | Layer::Danger => Some(heat),
    };
    let fill = |label: &str, c: Rgb| Key {
        label: label.into(),
        swatch: Swatch::Fill(c),
    };
    let mut keys = match layer {
        Layer::Occupancy => vec![
            fill("blocked", [0, 0, 0]),
            fill("free", [255, 255, 255]),
            fill("zone", ZONE),
        ],
        Layer::Danger => vec![
            fill("no obstacle", [255, 255, 255]),
            Key {
                label: "blocked".into(),
                swatch: Swatch::Hatch(heat(0.5)),
            },
        ],
        _ => vec![fill("blocked", BLOCKED)],
    };
    if !notes.keepout.is_empty() {
        keys.push(fill("keep-out", KEEPOUT));
    }
    let widths = path_widths(scale, notes.paths.len());
    for (o, width) in notes.paths.iter().zip(widths) {
        keys.push(Key {
            label: o.label.into(),
            swatch: Swatch::Line(o.colour, width),
        });
    }
    for kind in [MarkerKind::Start, MarkerKind::Goal] {
        if notes.markers.iter().any(|m| m.kind == kind) {
            let label = if kind == MarkerKind::Start {
                "start"
            } else {
                "goal"
            };
            keys.push(Key {
                label: label.into(),
                swatch: Swatch::Mark(mark(kind)),
            });
        }
    }
    Legend {
        title: title.into(),
        bar: graded.map(|ramp| Bar {
            min: lo,
            max: hi,
            ramp,
        }),
        keys,
    }
}

/// The colour at `t` in [0, 1] along `g`.
fn ramp(g: colorous::Gradient, t: f64) -> Rgb {
    let c = g.eval_continuous(t.clamp(0.0, 1.0));
    [c.r, c.g, c.b]
}

/// The graded layers' yellow-to-red.
fn heat(t: f64) -> Rgb {
    ramp(colorous::YELLOW_ORANGE_RED, t)
}

const BLOCKED: [u8; 3] = [90, 90, 90];

/// Colour of the cells keep-out zones block (`src/safety/keepout.rs`): drawn
/// over every layer as an overlay, magenta, unlike any colour of the scales.
pub const KEEPOUT: [u8; 3] = [200, 0, 200];
const ZONE: [u8; 3] = [255, 191, 0];

fn colour_cells(twin: &Twin, layer: Layer, gamma: f64) -> (Vec<[u8; 3]>, f64, f64) {
    let (grid, blocked, field) = (twin.grid(), twin.occupancy().as_slice(), twin.field());
    let potential = field.potential();
    let max_f = potential.iter().copied().fold(0.0, f64::max);
    let shade = |value: &dyn Fn(usize) -> [u8; 3]| -> Vec<[u8; 3]> {
        (0..grid.len())
            .map(|i| if blocked[i] { BLOCKED } else { value(i) })
            .collect()
    };
    match layer {
        Layer::Occupancy => {
            let mut cells = shade(&|_| [255, 255, 255]);
            let mut buf = Vec::new();
            // A room at its prior is painted as nothing: it costs nothing.
            for (o, _) in twin
                .site()
                .obstacles()
                .iter()
                .zip(twin.beliefs())
                .filter(|(o, b)| o.kind == ObstacleKind::Zone && o.danger(b) > 0.0)
            {
                for span in grid.spans_near(&o.footprint, 0.0, 0..grid.height()) {
                    paint_inside(&span, &o.footprint, &mut buf, &mut cells, blocked);
                }
            }
            for (c, b) in cells.iter_mut().zip(blocked) {
                if *b {
                    *c = [0, 0, 0];
                }
            }
            (cells, 0.0, 1.0)
        }
        Layer::Distance => {
            let r = field.radius();
            let cells =
                shade(&|i| ramp(colorous::VIRIDIS, field.near_clearance(i).unwrap_or(r) / r));
            (cells, 0.0, r)
        }
        Layer::Repulsive => {
            let top = if max_f > 0.0 { max_f } else { 1.0 };
            (shade(&|i| heat(potential[i] / top)), 0.0, max_f)
        }
        Layer::Combined => {
            let top = 1.0 + gamma * max_f;
            let span = (top - 1.0).max(f64::MIN_POSITIVE);
            (shade(&|i| heat(gamma * potential[i] / span)), 1.0, top)
        }
        Layer::Danger => {
            // An obstacle's own cells show its danger, blocked or not; only
            // cells blocked with no obstacle near (a base map's) are grey.
            let danger = danger::danger(twin);
            let cells = danger
                .iter()
                .zip(blocked)
                .map(|(d, b)| match d {
                    Some(v) => heat(*v),
                    None if *b => BLOCKED,
                    None => [255, 255, 255],
                })
                .collect();
            (cells, 0.0, 1.0)
        }
    }
}

fn paint_inside(
    span: &RowSpan,
    footprint: &crate::site::Footprint,
    buf: &mut Vec<f64>,
    cells: &mut [[u8; 3]],
    blocked: &[bool],
) {
    let ds = span.distances(footprint, buf);
    for (k, d) in ds.iter().enumerate() {
        let i = span.start + k;
        if *d == 0.0 && !blocked[i] {
            cells[i] = ZONE;
        }
    }
}

fn encode(
    rgb: &[u8],
    w: u32,
    h: u32,
    layer: Layer,
    lo: f64,
    hi: f64,
    stop: &Stop,
) -> Result<Vec<u8>, Stopped> {
    let texts = [
        ("twinpath:layer", layer.as_str().to_string()),
        ("twinpath:scale_min", lo.to_string()),
        ("twinpath:scale_max", hi.to_string()),
    ];
    crate::formats::png::rgb_until(rgb, w, h, &texts, stop)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario;

    fn decode(png: &[u8]) -> (png::OutputInfo, Vec<u8>, Vec<(String, String)>) {
        let dec = png::Decoder::new(std::io::Cursor::new(png));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        let texts = reader
            .info()
            .uncompressed_latin1_text
            .iter()
            .map(|t| (t.keyword.clone(), t.text.clone()))
            .collect();
        (info, buf, texts)
    }

    /// The pixel at `(x, y)` of a decoded RGB image `width` wide.
    fn pixel(rgb: &[u8], width: usize, (x, y): (usize, usize)) -> Rgb {
        let i = 3 * (y * width + x);
        [rgb[i], rgb[i + 1], rgb[i + 2]]
    }

    /// Where `c` lies along the heat ramp, by the nearest of 1,001 samples.
    fn heat_of(c: Rgb) -> f64 {
        let d = |t: f64| {
            let h = heat(t);
            (0..3)
                .map(|k| (h[k] as f64 - c[k] as f64).powi(2))
                .sum::<f64>()
        };
        (0..=1000)
            .map(|k| k as f64 / 1000.0)
            .min_by(|a, b| d(*a).total_cmp(&d(*b)))
            .unwrap()
    }

    fn paths<'a>(overlays: &'a [Overlay<'a>]) -> Annotations<'a> {
        Annotations {
            paths: overlays,
            ..Annotations::default()
        }
    }

    #[test]
    fn image_has_the_grids_size_north_up_with_the_path() {
        let s = &scenario::scenarios()[2];
        let twin = scenario::twin(s, Default::default());
        let grid = twin.grid();
        // A path along the top row, drawn red, must land in the image's first row.
        let top: Vec<usize> = (0..grid.width())
            .map(|x| grid.index(x, grid.height() - 1))
            .collect();
        let overlay = [Overlay {
            cells: &top,
            colour: [255, 0, 0],
            label: "top",
        }];
        let img = render(&twin, Layer::Occupancy, 3.0, 2, &paths(&overlay)).unwrap();
        let (info, rgb, texts) = decode(&img.png);
        assert_eq!(
            (info.width as usize, info.height as usize),
            (grid.width() * 2, grid.height() * 2)
        );
        assert_eq!(&rgb[0..3], &[255, 0, 0]);
        let last_row = rgb.len() - info.line_size;
        assert_ne!(&rgb[last_row..last_row + 3], &[255, 0, 0]);
        assert!(texts.contains(&("twinpath:layer".into(), "occupancy".into())));
    }

    /// At scale 2 and up a path is at least 3 pixels across; the later path
    /// drawn over the same cells leaves the earlier one showing at its edges.
    #[test]
    fn paths_are_three_pixels_wide_and_both_show_where_they_meet() {
        let twin = scenario::twin(&scenario::scenarios()[0], Default::default());
        let grid = twin.grid();
        let row = grid.height() / 2;
        let across: Vec<usize> = (10..grid.width() - 10)
            .map(|x| grid.index(x, row))
            .collect();
        for scale in [1, 2, 3, 4, 8] {
            let overlays = [
                Overlay {
                    cells: &across,
                    colour: [0, 0, 0],
                    label: "A* baseline",
                },
                Overlay {
                    cells: &across,
                    colour: [0, 0, 255],
                    label: "planned",
                },
            ];
            let img = render(&twin, Layer::Combined, 3.0, scale, &paths(&overlays)).unwrap();
            let (info, rgb, _) = decode(&img.png);
            let width = info.width as usize;
            let column = grid.width() / 2 * scale as usize;
            let down: Vec<Rgb> = (0..info.height as usize)
                .map(|y| pixel(&rgb, width, (column, y)))
                .collect();
            let blue = down.iter().filter(|c| **c == [0, 0, 255]).count();
            let black = down.iter().filter(|c| **c == [0, 0, 0]).count();
            assert!(blue >= 3, "scale {scale}: {blue} px of the planned path");
            assert!(black >= 2, "scale {scale}: the baseline shows beside it");
        }
    }

    #[test]
    fn the_start_and_goal_are_marked_where_they_are() {
        let twin = scenario::twin(&scenario::scenarios()[0], Default::default());
        let (start, goal) = (Point::new(7.8, 11.25), Point::new(11.86, 11.66));
        let markers = Marker::ends(start, goal);
        let notes = Annotations {
            markers: &markers,
            ..Annotations::default()
        };
        let img = render(&twin, Layer::Combined, 3.0, 2, &notes).unwrap();
        let (info, rgb, _) = decode(&img.png);
        let at = |p: Point| {
            let (x, y) = world_px(twin.grid(), p, 2);
            pixel(&rgb, info.width as usize, (x as usize, y as usize))
        };
        assert_eq!(at(start), START);
        assert_eq!(at(goal), GOAL);
        let count = |c: Rgb| rgb.chunks_exact(3).filter(|p| *p == c).count();
        // Each mark is a few path widths across, not a dot.
        assert!(
            count(START) >= 25 && count(GOAL) >= 25,
            "{} {}",
            count(START),
            count(GOAL)
        );
    }

    /// The picture: a busy workstation (mean 0.80) beside walls at
    /// 0.59. On the danger layer each shows its own mean, so the workstation
    /// is the hotter, by a colour a person tells apart.
    #[test]
    fn on_the_danger_layer_a_busy_workstation_is_hotter_than_a_wall() {
        use crate::belief::{Score, Trust};
        let mut twin = scenario::twin(&scenario::scenarios()[0], Default::default());
        // With N = 5 on Beta(1, 1), a score s gives the mean (1 + 5s)/7.
        let score = |mean: f64| Score::new((7.0 * mean - 1.0) / 5.0).unwrap();
        let site = twin.site().clone();
        let readings: Vec<(usize, Score)> = site
            .obstacles()
            .iter()
            .enumerate()
            .map(|(i, o)| (i, score(if o.id == "ws-1" { 0.80 } else { 0.59 })))
            .collect();
        twin.fuse(&readings, Trust::new(5.0).unwrap());
        let img = render(&twin, Layer::Danger, 3.0, 2, &Annotations::default()).unwrap();
        assert_eq!((img.scale_min, img.scale_max), (0.0, 1.0));
        let (info, rgb, _) = decode(&img.png);
        let grid = twin.grid();
        // The colour under the hatching of the cell at the footprint's middle.
        let centre_px = |id: &str| {
            let o = &site.obstacles()[site.index_of(id).unwrap()];
            let b = o.footprint.bbox();
            let middle = Point::new((b.min.x + b.max.x) / 2.0, (b.min.y + b.max.y) / 2.0);
            let (x, y) = cell_px(grid, grid.cell_at(middle).unwrap(), 2);
            let block = [(x - 1.0, y - 1.0), (x, y - 1.0), (x - 1.0, y), (x, y)];
            block
                .iter()
                .map(|&(x, y)| pixel(&rgb, info.width as usize, (x as usize, y as usize)))
                .find(|c| *c != legend::HATCH)
                .unwrap()
        };
        let (ws, wall) = (centre_px("ws-1"), centre_px("wall-2"));
        assert!((heat_of(ws) - 0.80).abs() < 0.01, "{ws:?}");
        assert!((heat_of(wall) - 0.59).abs() < 0.01, "{wall:?}");
        let apart: f64 = (0..3)
            .map(|k| (ws[k] as f64 - wall[k] as f64).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(apart > 60.0, "{ws:?} against {wall:?}: {apart}");
    }

    #[test]
    fn a_legend_adds_its_panel_with_the_scale_and_a_key_for_each_path() {
        let twin = scenario::twin(&scenario::scenarios()[0], Default::default());
        let grid = twin.grid();
        let across: Vec<usize> = (10..40).map(|x| grid.index(x, 10)).collect();
        let overlays = [Overlay {
            cells: &across,
            colour: [20, 80, 255],
            label: "planned",
        }];
        let notes = Annotations {
            legend: true,
            ..paths(&overlays)
        };
        let img = render(&twin, Layer::Danger, 3.0, 2, &notes).unwrap();
        let (info, rgb, _) = decode(&img.png);
        let (map_w, map_h) = (grid.width() * 2, grid.height() * 2);
        let f = legend::factor(map_h);
        assert_eq!(info.width as usize, map_w + legend::width(f));
        assert_eq!(info.height as usize, legend::max_height(map_h));
        let panel: Vec<Rgb> = (0..info.height as usize)
            .flat_map(|y| (map_w..info.width as usize).map(move |x| (x, y)))
            .map(|p| pixel(&rgb, info.width as usize, p))
            .collect();
        // Both ends of the bar, the path's stroke and text ink are in it.
        for c in [heat(0.0), heat(1.0), [20, 80, 255], [25, 25, 25]] {
            assert!(panel.contains(&c), "{c:?} is not in the legend");
        }
        let (w, h) = check_size(grid, 2, true).unwrap();
        assert_eq!((w, h), (info.width as u64, info.height as u64));
    }

    #[test]
    fn every_layer_renders_and_reports_its_scale() {
        let twin = scenario::twin(&scenario::scenarios()[0], Default::default());
        let none = Annotations::default();
        for layer in [
            Layer::Occupancy,
            Layer::Distance,
            Layer::Repulsive,
            Layer::Combined,
            Layer::Danger,
        ] {
            let img = render(&twin, layer, 3.0, 1, &none).unwrap();
            assert!(img.scale_max > img.scale_min, "{layer:?}");
            let (info, _, texts) = decode(&img.png);
            assert_eq!(info.width as usize, twin.grid().width());
            assert!(texts.contains(&("twinpath:layer".into(), layer.as_str().into())));
            let legend = Annotations {
                legend: true,
                ..none
            };
            assert!(render(&twin, layer, 3.0, 1, &legend).is_ok(), "{layer:?}");
        }
        let max_f = twin.field().potential().iter().copied().fold(0.0, f64::max);
        let img = render(&twin, Layer::Combined, 3.0, 1, &none).unwrap();
        assert!((img.scale_max - (1.0 + 3.0 * max_f)).abs() < 1e-12);
        assert!(matches!(
            render(&twin, Layer::Combined, 3.0, 10_000, &none),
            Err(ImageTooLarge { .. })
        ));
    }
}
