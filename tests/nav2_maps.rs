//! Nav2 raster maps, pixel-exact. Grid benchmarks in the MovingAI `.map`
//! format (Sturtevant, "Benchmarks for Grid-Based Pathfinding", 2012):
//! mazes with one-cell corridors, rooms with one-cell doors and scattered
//! blocks, generated from fixed seeds, written as `.map` text, converted to
//! a Nav2 map (YAML and PGM, zipped) and uploaded; every query is checked
//! against an independent Dijkstra over the `.map` grid (the `pathfinding`
//! crate's, 8-connected, no diagonal past a blocked orthogonal neighbour, as
//! the planner moves). Also: raster inflation measured centre to centre, a
//! map resampled at another resolution, and the service's own Nav2 export
//! read back as the same site.

mod common;

use common::{PLANS, SITE, Server, code, fixture, route, work_zone_plan, zipped};
use ordered_float::OrderedFloat;
use reqwest::StatusCode;
use serde_json::{Value, json};
use twinpath::scenario::Xorshift;

/// A cell of a MovingAI map: column, row (row 0 the first line).
type Cell = (usize, usize);

/// A MovingAI map: `passable[row · width + x]`, row 0 the first line (north).
#[derive(Debug, Clone, PartialEq)]
struct MovingAi {
    width: usize,
    height: usize,
    passable: Vec<bool>,
}

impl MovingAi {
    /// Reads `.map` text: `type octile`, `height H`, `width W`, `map`, then
    /// H lines of W terrain characters; `.`, `G` and `S` are passable, the
    /// rest (`@`, `O`, `T`, `W`) not.
    fn parse(text: &str) -> MovingAi {
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("type octile"));
        let mut number = |name: &str| -> usize {
            let line = lines.next().expect("a header line");
            let (key, value) = line.split_once(' ').expect("`key value`");
            assert_eq!(key, name, "header `{line}`");
            value.trim().parse().expect("a number")
        };
        let (height, width) = (number("height"), number("width"));
        assert_eq!(lines.next(), Some("map"));
        let passable: Vec<bool> = lines
            .take(height)
            .flat_map(|l| {
                assert_eq!(l.len(), width, "a row of {width}");
                l.bytes().map(|b| matches!(b, b'.' | b'G' | b'S'))
            })
            .collect();
        assert_eq!(passable.len(), width * height);
        MovingAi {
            width,
            height,
            passable,
        }
    }

    fn free(&self, x: usize, row: usize) -> bool {
        self.passable[row * self.width + x]
    }

    /// The moves out of `(x, row)`: 8-connected, a diagonal only when both
    /// cells beside it are passable; unit steps, diagonals √2.
    fn successors(&self, (x, row): Cell) -> Vec<(Cell, OrderedFloat<f64>)> {
        let mut out = Vec::with_capacity(8);
        for (dx, dy) in [
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ] {
            let (nx, ny) = (x as isize + dx, row as isize + dy);
            if nx < 0 || ny < 0 || nx >= self.width as isize || ny >= self.height as isize {
                continue;
            }
            let (nx, ny) = (nx as usize, ny as usize);
            let beside = dx == 0 || dy == 0 || (self.free(nx, row) && self.free(x, ny));
            if self.free(nx, ny) && beside {
                let step = if dx != 0 && dy != 0 {
                    std::f64::consts::SQRT_2
                } else {
                    1.0
                };
                out.push(((nx, ny), OrderedFloat(step)));
            }
        }
        out
    }

    /// The oracle: the length, in cells, of a shortest path.
    fn shortest(&self, from: Cell, to: Cell) -> Option<f64> {
        pathfinding::directed::dijkstra::dijkstra(&from, |&c| self.successors(c), |&c| c == to)
            .map(|(_, cost)| cost.0)
    }

    /// The map as a binary PGM: occupied 0, free 254, first row the first line.
    fn pgm(&self) -> Vec<u8> {
        let mut out = format!("P5\n{} {}\n255\n", self.width, self.height).into_bytes();
        out.extend(self.passable.iter().map(|&p| if p { 254 } else { 0 }));
        out
    }

    /// Random passable cells.
    fn free_cells(&self, rng: &mut Xorshift, n: usize) -> Vec<Cell> {
        let mut out = Vec::new();
        while out.len() < n {
            let x = (rng.unit() * self.width as f64) as usize;
            let row = (rng.unit() * self.height as f64) as usize;
            if self.free(x, row) {
                out.push((x, row));
            }
        }
        out
    }
}

/// `.map` text of `passable` (row 0 the first line): `.` free, `@` or `T`
/// (chosen at random, both impassable) blocked.
fn map_text(width: usize, height: usize, passable: &[bool], rng: &mut Xorshift) -> String {
    let mut text = format!("type octile\nheight {height}\nwidth {width}\nmap\n");
    for row in passable.chunks(width) {
        text.extend(row.iter().map(|&p| match (p, rng.unit() < 0.5) {
            (true, _) => '.',
            (false, true) => '@',
            (false, false) => 'T',
        }));
        text.push('\n');
    }
    text
}

/// A maze of `n × n` cells of one-cell corridors (a depth-first carve), with
/// a tenth of the inner walls knocked through so routes can be chosen.
fn maze(seed: u64, n: usize) -> String {
    let mut rng = Xorshift::new(seed);
    let side = 2 * n + 1;
    let mut free = vec![false; side * side];
    let mut seen = vec![false; n * n];
    let mut stack = vec![(0usize, 0usize)];
    seen[0] = true;
    free[side + 1] = true;
    while let Some(&(cx, cy)) = stack.last() {
        let next: Vec<(usize, usize)> = [(1, 0), (-1, 0), (0, 1), (0, -1)]
            .iter()
            .map(|&(dx, dy)| (cx as isize + dx, cy as isize + dy))
            .filter(|&(x, y)| x >= 0 && y >= 0 && x < n as isize && y < n as isize)
            .map(|(x, y)| (x as usize, y as usize))
            .filter(|&(x, y)| !seen[y * n + x])
            .collect();
        if next.is_empty() {
            stack.pop();
            continue;
        }
        let (nx, ny) = next[(rng.unit() * next.len() as f64) as usize];
        seen[ny * n + nx] = true;
        free[(cy + ny + 1) * side + (cx + nx + 1)] = true; // the wall between
        free[(2 * ny + 1) * side + 2 * nx + 1] = true;
        stack.push((nx, ny));
    }
    for y in 1..side - 1 {
        for x in 1..side - 1 {
            let wall_between = (x % 2 == 0) != (y % 2 == 0);
            if wall_between && !free[y * side + x] && rng.unit() < 0.1 {
                free[y * side + x] = true;
            }
        }
    }
    map_text(side, side, &free, &mut rng)
}

/// `n × n` rooms of `room × room` cells behind one-cell walls, each wall
/// between two rooms with one door of one cell, and 3% of the cells away
/// from the walls cluttered.
fn rooms(seed: u64, n: usize, room: usize) -> String {
    let mut rng = Xorshift::new(seed);
    let side = n * (room + 1) + 1;
    let mut free = vec![false; side * side];
    for y in 0..side {
        for x in 0..side {
            let (ix, iy) = (x % (room + 1), y % (room + 1));
            let wall = ix == 0 || iy == 0;
            // Never beside a wall, so that no clutter shuts a door.
            let inner = ix > 1 && ix < room && iy > 1 && iy < room;
            let clutter = inner && rng.unit() < 0.03;
            free[y * side + x] = !(wall || clutter);
        }
    }
    let door = |rng: &mut Xorshift| 1 + (rng.unit() * room as f64) as usize;
    for i in 1..n {
        let line = i * (room + 1);
        for j in 0..n {
            let start = j * (room + 1);
            let (a, b) = (door(&mut rng), door(&mut rng));
            free[(start + a) * side + line] = true; // a door west–east
            free[line * side + start + b] = true; // a door south–north
        }
    }
    map_text(side, side, &free, &mut rng)
}

/// `width × height` cells, each blocked with probability `p`.
fn scatter(seed: u64, width: usize, height: usize, p: f64) -> String {
    let mut rng = Xorshift::new(seed);
    let free: Vec<bool> = (0..width * height).map(|_| rng.unit() >= p).collect();
    map_text(width, height, &free, &mut rng)
}

/// A Nav2 map of `map` at `resolution` with its lower-left corner at
/// `origin`, zipped with `extra` files (a site).
fn nav2_zip(map: &MovingAi, resolution: f64, origin: [f64; 2], extra: &[(&str, &[u8])]) -> Vec<u8> {
    let yaml = format!(
        "image: map.pgm\nresolution: {resolution}\norigin: [{}, {}, 0.0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.25\n",
        origin[0], origin[1]
    );
    let pgm = map.pgm();
    let mut files = vec![("map.yaml", yaml.as_bytes()), ("map.pgm", pgm.as_slice())];
    files.extend_from_slice(extra);
    zipped(&files)
}

/// A new session holding the zipped map `zip`, uploaded with `query`.
async fn uploaded(s: &Server, zip: Vec<u8>, query: &str) -> String {
    let id = s.create(json!({})).await;
    let path = format!("{}{query}", route(&id, "/site"));
    let (status, body) = s.put_raw(SITE, &path, "application/zip", zip).await;
    assert_eq!(status, StatusCode::OK, "{body}");
    id
}

/// A binary PGM's width, height and values, first row the top.
fn read_pgm(bytes: &[u8]) -> (usize, usize, Vec<u8>) {
    let mut fields = Vec::new();
    let mut at = 0;
    while fields.len() < 4 {
        let end = at + bytes[at..].iter().position(|b| *b == b'\n').unwrap();
        let line = std::str::from_utf8(&bytes[at..end]).unwrap();
        if !line.starts_with('#') {
            fields.extend(line.split_whitespace().map(str::to_string));
        }
        at = end + 1;
    }
    assert_eq!(fields[0], "P5");
    let (w, h): (usize, usize) = (fields[1].parse().unwrap(), fields[2].parse().unwrap());
    assert_eq!(bytes.len() - at, w * h);
    (w, h, bytes[at..].to_vec())
}

/// Which cells session `id` blocks, first row the top, from its costmap
/// (254 lethal).
async fn blocked(s: &Server, id: &str) -> (usize, usize, Vec<bool>) {
    let (w, h, values) = read_pgm(&s.bytes(&route(id, "/nav2/costmap.pgm")).await);
    (w, h, values.iter().map(|&v| v == 254).collect())
}

/// Plans every query of `map` (at `resolution` from `origin`) in session
/// `id` with A* and the baseline, and checks each against the oracle:
/// solved exactly when the oracle solves it, the same length to 1e-9, every
/// step a move the oracle allows. Returns how many were solved.
async fn check_queries(
    s: &Server,
    id: &str,
    map: &MovingAi,
    resolution: f64,
    origin: [f64; 2],
    queries: &[(Cell, Cell)],
) -> usize {
    let world = |(x, row): Cell| {
        [
            origin[0] + (x as f64 + 0.5) * resolution,
            origin[1] + ((map.height - 1 - row) as f64 + 0.5) * resolution,
        ]
    };
    let cell = |p: &Value| {
        let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
        let cx = ((x - origin[0]) / resolution).floor() as usize;
        let cy = ((y - origin[1]) / resolution).floor() as usize;
        (cx, map.height - 1 - cy)
    };
    let mut solved = 0;
    for &(from, to) in queries {
        let oracle = map.shortest(from, to);
        let body = json!({"start": world(from), "goal": world(to), "algorithm": "astar", "baseline": true});
        let (status, plan) = s.post(PLANS, &route(id, "/plans"), body).await;
        let Some(cells) = oracle else {
            assert_eq!(
                (status, code(&plan)),
                (StatusCode::UNPROCESSABLE_ENTITY, "no_path"),
                "{from:?} → {to:?}: the oracle finds no path"
            );
            continue;
        };
        assert_eq!(status, StatusCode::OK, "{from:?} → {to:?}: {plan}");
        for answer in [&plan, &plan["baseline"]] {
            let length = answer["metrics"]["length"].as_f64().unwrap();
            let optimal = cells * resolution;
            assert!(
                (length - optimal).abs() <= 1e-9,
                "{from:?} → {to:?}: {length} m, the oracle {optimal} m"
            );
            let path: Vec<Cell> = answer["path"]
                .as_array()
                .unwrap()
                .iter()
                .map(cell)
                .collect();
            assert_eq!((path[0], *path.last().unwrap()), (from, to));
            for step in path.windows(2) {
                assert!(
                    map.successors(step[0]).iter().any(|(c, _)| *c == step[1]),
                    "{from:?} → {to:?}: the step {step:?} is not a move"
                );
            }
        }
        solved += 1;
    }
    solved
}

#[tokio::test]
async fn grid_benchmarks_plan_optimally_at_radius_zero() {
    let s = Server::start().await;
    for (name, text, resolution, origin) in [
        ("maze", maze(0x6d61_7a65, 30), 0.05, [-1.5, 2.0]),
        ("rooms", rooms(0x726f_6f6d, 8, 8), 0.1, [0.0, 0.0]),
        (
            "scatter",
            scatter(0x7363_6174, 64, 48, 0.3),
            0.05,
            [10.25, -3.0],
        ),
    ] {
        let map = MovingAi::parse(&text);
        let id = uploaded(
            &s,
            nav2_zip(&map, resolution, origin, &[]),
            "?robot_radius=0",
        )
        .await;
        // Pixel-exact: the blocked cells are the occupied pixels, and the
        // map comes back out as it went in.
        let (w, h, lethal) = blocked(&s, &id).await;
        assert_eq!((w, h), (map.width, map.height), "{name}");
        let occupied: Vec<bool> = map.passable.iter().map(|p| !p).collect();
        assert!(
            lethal == occupied,
            "{name}: the blocked cells are the map's"
        );
        let (_, _, out) = read_pgm(&s.bytes(&route(&id, "/nav2/map.pgm")).await);
        assert_eq!(out, map.pgm()[map.pgm().len() - w * h..], "{name}");

        let mut rng = Xorshift::new(0x7175_6572 ^ w as u64);
        let ends = map.free_cells(&mut rng, 100);
        let queries: Vec<_> = ends.chunks(2).map(|p| (p[0], p[1])).collect();
        let solved = check_queries(&s, &id, &map, resolution, origin, &queries).await;
        let reachable = queries
            .iter()
            .filter(|(a, b)| map.shortest(*a, *b).is_some())
            .count();
        assert_eq!(solved, reachable, "{name}: every reachable query solved");
        if name != "scatter" {
            assert_eq!(solved, 50, "{name}: the map is connected");
        }
    }
}

#[tokio::test]
async fn raster_inflation_is_centre_to_centre() {
    let s = Server::start().await;
    let (resolution, origin) = (0.05, [0.0, 0.0]);
    let map = MovingAi::parse(&scatter(0x696e_666c, 48, 40, 0.04));
    let occupied: Vec<(f64, f64)> = (0..map.width * map.height)
        .filter(|&i| !map.passable[i])
        .map(|i| ((i % map.width) as f64, (i / map.width) as f64))
        .collect();
    // 2 cells exactly (a tie, which blocks), 2.6 cells, √27 ≈ 5.2 cells.
    for radius in [0.1, 0.13, 0.26] {
        let query = format!("?robot_radius={radius}");
        let id = uploaded(&s, nav2_zip(&map, resolution, origin, &[]), &query).await;
        let (w, _, lethal) = blocked(&s, &id).await;
        let mut inflated = map.clone();
        for (i, blocked) in lethal.iter().enumerate() {
            let (x, y) = ((i % w) as f64, (i / w) as f64);
            let nearest = occupied
                .iter()
                .map(|&(ox, oy)| (x - ox).hypot(y - oy) * resolution)
                .fold(f64::INFINITY, f64::min);
            assert_eq!(
                *blocked,
                nearest <= radius + 1e-9,
                "r = {radius}, cell {i}: nearest occupied centre {nearest} m away"
            );
            inflated.passable[i] = !blocked;
        }
        // And the planner plans on exactly that grid.
        let mut rng = Xorshift::new(0x7271 ^ radius.to_bits());
        let ends = inflated.free_cells(&mut rng, 40);
        let queries: Vec<_> = ends.chunks(2).map(|p| (p[0], p[1])).collect();
        check_queries(&s, &id, &inflated, resolution, origin, &queries).await;
    }
}

#[tokio::test]
async fn a_map_at_another_resolution_blocks_every_cell_a_pixel_overlaps() {
    let s = Server::start().await;
    let (pixel, origin) = (0.05, [1.0, -2.0]);
    let map = MovingAi::parse(&scatter(0x7265_7361, 64, 48, 0.05));
    let extent = [map.width as f64 * pixel, map.height as f64 * pixel];
    for cell in [0.1, 0.03, 0.07] {
        let query = format!("?robot_radius=0&resolution={cell}");
        let id = uploaded(&s, nav2_zip(&map, pixel, origin, &[]), &query).await;
        let (w, h, lethal) = blocked(&s, &id).await;
        let cells = |e: f64| (e / cell - 1e-9).ceil() as usize;
        assert_eq!((w, h), (cells(extent[0]), cells(extent[1])), "{cell} m");
        // Overlap of [a, a + da] and [b, b + db] with positive length.
        let overlaps = |a: f64, da: f64, b: f64, db: f64| (a + da).min(b + db) - a.max(b) > 1e-9;
        for (i, blocked) in lethal.iter().enumerate() {
            let (cx, cy) = ((i % w) as f64 * cell, (h - 1 - i / w) as f64 * cell);
            let any = (0..map.width * map.height).any(|p| {
                let (px, py) = (
                    (p % map.width) as f64,
                    (map.height - 1 - p / map.width) as f64,
                );
                !map.passable[p]
                    && overlaps(cx, cell, px * pixel, pixel)
                    && overlaps(cy, cell, py * pixel, pixel)
            });
            assert_eq!(*blocked, any, "{cell} m cells, cell {i}");
        }
    }
}

/// Exports session `id` as Nav2 (`map.yaml`, `map.pgm`) beside its
/// `site.geojson`, uploads the three zipped into a new session, and checks
/// that the new session blocks the same cells, has the same field and plans
/// each of `plans` alike; returns the new session.
///
/// GeoJSON writes rectangles as polygons, whose distances agree with the
/// rectangles' to the last bits only: the field is compared to a costmap
/// step, plans by cost to 1e-9 (equal-cost paths may break ties apart). The
/// baseline (γ = 0) sees only the blocked cells: it must be the same path.
async fn read_back(s: &Server, id: &str, plans: &[Value]) -> String {
    let yaml = s.bytes(&route(id, "/nav2/map.yaml")).await;
    let pgm = s.bytes(&route(id, "/nav2/map.pgm")).await;
    let geojson = s.bytes(&route(id, "/site.geojson")).await;
    let zip = zipped(&[
        ("map.yaml", &yaml),
        ("map.pgm", &pgm),
        ("site.geojson", &geojson),
    ]);
    let back = uploaded(s, zip, "").await;
    let (before, after) = (blocked(s, id).await, blocked(s, &back).await);
    let count = |b: &(usize, usize, Vec<bool>)| b.2.iter().filter(|c| **c).count();
    assert_eq!(count(&after), count(&before), "as many blocked cells");
    assert!(after == before, "the same blocked cells");
    let (_, _, field_before) = read_pgm(&s.bytes(&route(id, "/nav2/costmap.pgm")).await);
    let (_, _, field_after) = read_pgm(&s.bytes(&route(&back, "/nav2/costmap.pgm")).await);
    assert!(
        field_before
            .iter()
            .zip(&field_after)
            .all(|(a, b)| a.abs_diff(*b) <= 1),
        "the same field"
    );
    assert!(
        s.bytes(&route(&back, "/nav2/map.pgm")).await == pgm,
        "the same map out"
    );
    let metric = |v: &Value, name: &str| v["metrics"][name].as_f64().unwrap();
    for body in plans {
        let (_, a) = s.post(PLANS, &route(id, "/plans"), body.clone()).await;
        let (_, b) = s.post(PLANS, &route(&back, "/plans"), body.clone()).await;
        assert!(a["path"].is_array(), "{a}");
        let (ca, cb) = (metric(&a, "cost"), metric(&b, "cost"));
        assert!(
            (ca - cb).abs() <= 1e-9 * ca,
            "the same plan cost for {body}: {ca} vs {cb}"
        );
        if a.get("baseline").is_some() {
            assert_eq!(
                a["baseline"]["path"], b["baseline"]["path"],
                "the same baseline"
            );
            let (la, lb) = (
                metric(&a["baseline"], "length"),
                metric(&b["baseline"], "length"),
            );
            assert!((la - lb).abs() <= 1e-12, "{la} vs {lb}");
            let (ma, mb) = (
                metric(&a["baseline"], "min_clearance"),
                metric(&b["baseline"], "min_clearance"),
            );
            assert!((ma - mb).abs() <= 1e-6, "the same clearance: {ma} vs {mb}");
        }
    }
    back
}

#[tokio::test]
async fn the_nav2_export_reads_back_as_the_same_site() {
    let s = Server::start().await;
    // Vector footprints only: the map's pixels are the footprints' cells,
    // which the GeoJSON beside it gives again.
    let a = s.session_with(fixture("work-zone.site.json")).await;
    read_back(&s, &a, &[work_zone_plan()]).await;

    // A raster map under semantic obstacles, inflated: each export read
    // back is the same site again.
    let map = MovingAi::parse(&scatter(0x6d69_7865, 60, 50, 0.02));
    let site = json!({"robot_radius": 0.1, "obstacles": [
        {"id": "ws", "family": "Workstations", "footprint": {"type": "Rectangle", "center": [1.3, 1.4], "size": [0.5, 0.3], "angle_deg": 20}},
        {"id": "wet", "family": "Floor-Cement", "kind": "zone", "footprint": {"type": "Polygon", "coordinates": [[[2.0, 1.6], [2.6, 1.7], [2.3, 2.2], [2.0, 1.6]]]}}
    ]})
    .to_string();
    let zip = nav2_zip(&map, 0.05, [0.0, 0.0], &[("site.json", site.as_bytes())]);
    let c = uploaded(&s, zip, "").await;
    // Ends on free cells near opposite corners, the free cell nearest each.
    let (w, h, lethal) = blocked(&s, &c).await;
    let free_near = |x: f64, y: f64| {
        let i = (0..w * h)
            .filter(|&i| !lethal[i])
            .min_by_key(|&i| {
                let (cx, cy) = ((i % w) as f64 * 0.05, (h - 1 - i / w) as f64 * 0.05);
                OrderedFloat((cx - x).hypot(cy - y))
            })
            .unwrap();
        json!([
            (i % w) as f64 * 0.05 + 0.025,
            (h - 1 - i / w) as f64 * 0.05 + 0.025
        ])
    };
    let plans = [
        json!({"start": free_near(0.2, 0.2), "goal": free_near(2.8, 2.3), "baseline": true}),
        json!({"start": free_near(2.8, 0.2), "goal": free_near(0.2, 2.3), "algorithm": "astar"}),
    ];
    let d = read_back(&s, &c, &plans).await;
    read_back(&s, &d, &plans).await;
}
