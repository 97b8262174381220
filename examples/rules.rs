//! Draws the pictures in `docs/method.md` of the two blocking rules (`twinpath::grid`)
//! with the service's own cost-map renderer (`twinpath::render`, the
//! `occupancy` layer: blocked cells black, the A* path blue), adding the
//! cell borders in grey and the obstacles as they were given in red.
//!
//! - `docs/img/rule-vector.png`: vector footprints (a 2.5 cm partition with
//!   a doorway, a rotated box) on 0.1 m cells at robot radius 0 (left) and
//!   0.1 m (right): a cell is blocked when its centre is within `radius +
//!   0.05` m of a footprint, so even at 0 the partition is a closed band.
//! - `docs/img/rule-raster.png`: one raster map at robot radius 0 (left)
//!   and 0.1 m (right): at 0 the occupied pixels are the blocked cells; at
//!   0.1 m a cell is blocked when its centre is within 0.1 m of an occupied
//!   cell's centre, so the one-pixel door closes and the three-pixel door
//!   keeps one cell open.
//!
//! `cargo run --release --example rules` (from the repository root).

use twinpath::field::InfluenceRadius;
use twinpath::formats::png;
use twinpath::planner::{Scratch, SearchParams};
use twinpath::render::{self, Annotations, Layer, Overlay};
use twinpath::site::basemap::BaseMap;
use twinpath::site::footprint::OrientedBox;
use twinpath::site::{Footprint, ObstacleDraft, Point, Site, SiteDraft, SiteLimits};
use twinpath::twin::Twin;

/// Image pixels per cell.
const SCALE: u32 = 20;
/// Cell side, metres.
const RESOLUTION: f64 = 0.1;
/// The site, cells across and up.
const SIZE: (usize, usize) = (24, 14);

const RED: [u8; 3] = [230, 30, 30];
const BLUE: [u8; 3] = [40, 100, 230];

/// An RGB image, rows from the top.
struct Picture {
    width: usize,
    height: usize,
    rgb: Vec<[u8; 3]>,
}

fn main() {
    std::fs::create_dir_all("docs/img").expect("docs/img");
    let (left, right) = (site(0.0, solids(), None), site(0.1, solids(), None));
    write(
        "docs/img/rule-vector.png",
        &beside(&draw(&left), &draw(&right)),
    );
    let (left, right) = (
        site(0.0, vec![], Some(raster())),
        site(0.1, vec![], Some(raster())),
    );
    write(
        "docs/img/rule-raster.png",
        &beside(&draw(&left), &draw(&right)),
    );
}

/// A partition 2.5 cm thick with a 0.5 m doorway, turned 8°, and a box.
fn solids() -> Vec<ObstacleDraft> {
    let rect = |id: &str, centre: [f64; 2], size: [f64; 2], angle: f64| ObstacleDraft {
        id: id.into(),
        family: "Walls".into(),
        name: None,
        description: None,
        ifc_class: None,
        material: None,
        room: None,
        gain_rule: Default::default(),
        kind: Default::default(),
        gain: None,
        prior: None,
        footprint: OrientedBox::new(Point::new(centre[0], centre[1]), size, angle)
            .map(Footprint::Rectangle),
    };
    vec![
        rect("partition-south", [1.17, 0.3], [0.025, 0.66], 8.0),
        rect("partition-north", [1.08, 1.29], [0.025, 0.42], 8.0),
        rect("box", [0.55, 0.55], [0.3, 0.25], 30.0),
    ]
}

/// Walls one pixel thick round the map and down its middle, a door of one
/// pixel and one of three in the middle wall, a block and a diagonal run.
fn raster() -> BaseMap {
    let (w, h) = SIZE;
    let occupied = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let border = x == 0 || y == 0 || x == w - 1 || y == h - 1;
            let middle = x == 11 && y != 10 && !(2..=4).contains(&y);
            let block = (4..6).contains(&x) && (6..8).contains(&y);
            let diagonal = (16..20).contains(&x) && y == x - 10;
            border || middle || block || diagonal
        })
        .collect();
    BaseMap::new(Point::new(0.0, 0.0), RESOLUTION, w, h, occupied).expect("a map")
}

fn site(robot_radius: f64, obstacles: Vec<ObstacleDraft>, base: Option<BaseMap>) -> Site {
    let extent = [SIZE.0 as f64 * RESOLUTION, SIZE.1 as f64 * RESOLUTION];
    let draft = SiteDraft {
        resolution: Some(RESOLUTION),
        robot_radius: Some(robot_radius),
        bounds: Some(([0.0, 0.0], extent)),
        obstacles,
        base,
        ..SiteDraft::default()
    };
    Site::build(draft, &SiteLimits::default()).expect("a valid site")
}

/// The occupancy layer of `site` with its A* path, cell borders and the
/// obstacles' outlines.
fn draw(site: &Site) -> Picture {
    let twin = Twin::new(site.clone(), InfluenceRadius::default());
    let params = SearchParams::default().baseline();
    let (start, goal) = (Point::new(0.25, 1.15), Point::new(2.15, 1.15));
    let path = twin
        .plan(start, goal, &params, &mut Scratch::new())
        .map(|p| p.cells)
        .unwrap_or_default();
    let overlay = [Overlay {
        cells: &path,
        colour: BLUE,
        label: "A* path",
    }];
    let notes = Annotations {
        paths: &overlay,
        ..Annotations::default()
    };
    let image = render::render(&twin, Layer::Occupancy, 0.0, SCALE, &notes).expect("small");
    let mut picture = decode(&image.png);
    let scale = SCALE as usize;
    let inside = |px: usize, py: usize| {
        let p = Point::new(
            (px as f64 + 0.5) / scale as f64 * RESOLUTION,
            (picture_rows(site) - py as f64 - 0.5) / scale as f64 * RESOLUTION,
        );
        let solid = site
            .obstacles()
            .iter()
            .any(|o| o.footprint.distance(p) == 0.0);
        let pixel = site.base().is_some_and(|b| {
            let (x, y) = ((p.x / RESOLUTION) as usize, (p.y / RESOLUTION) as usize);
            b.is_occupied(x, y)
        });
        solid || pixel
    };
    let (w, h) = (picture.width, picture.height);
    let mask: Vec<bool> = (0..w * h).map(|i| inside(i % w, i / w)).collect();
    for (i, c) in picture.rgb.iter_mut().enumerate() {
        let (x, y) = (i % w, i / w);
        if x % scale == 0 || y % scale == 0 {
            *c = if *c == [255, 255, 255] {
                [215, 215, 215]
            } else {
                c.map(|v| v.saturating_add(60))
            };
        }
        let edge = mask[i]
            && [
                (1, 0),
                (-1, 0),
                (0, 1),
                (0, -1),
                (2, 0),
                (-2, 0),
                (0, 2),
                (0, -2),
            ]
            .iter()
            .any(|&(dx, dy): &(isize, isize)| {
                let (nx, ny) = (x as isize + dx, y as isize + dy);
                nx < 0
                    || ny < 0
                    || nx >= w as isize
                    || ny >= h as isize
                    || !mask[ny as usize * w + nx as usize]
            });
        if edge {
            *c = RED;
        }
    }
    picture
}

/// Image rows of a site's picture.
fn picture_rows(site: &Site) -> f64 {
    (site.grid_size().1 * SCALE as usize) as f64
}

fn decode(bytes: &[u8]) -> Picture {
    let decoder = ::png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("our own PNG");
    let mut buf = vec![0; reader.output_buffer_size().expect("a size")];
    let info = reader.next_frame(&mut buf).expect("one frame");
    Picture {
        width: info.width as usize,
        height: info.height as usize,
        rgb: buf[..info.buffer_size()]
            .chunks(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
    }
}

/// Two pictures of one height side by side, a white gap between.
fn beside(a: &Picture, b: &Picture) -> Picture {
    const GAP: usize = 24;
    let width = a.width + GAP + b.width;
    let mut rgb = Vec::with_capacity(width * a.height);
    for y in 0..a.height {
        rgb.extend_from_slice(&a.rgb[y * a.width..(y + 1) * a.width]);
        rgb.extend(std::iter::repeat_n([255, 255, 255], GAP));
        rgb.extend_from_slice(&b.rgb[y * b.width..(y + 1) * b.width]);
    }
    Picture {
        width,
        height: a.height,
        rgb,
    }
}

fn write(path: &str, picture: &Picture) {
    let bytes: Vec<u8> = picture.rgb.iter().flatten().copied().collect();
    let png = png::rgb(&bytes, picture.width as u32, picture.height as u32, &[]);
    std::fs::write(path, png).expect("written");
    println!("{path}: {} × {} px", picture.width, picture.height);
}
