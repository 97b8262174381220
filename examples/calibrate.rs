//! Sweeps defaults over random rooms: a target obstacle between start and goal,
//! perimeter walls and interior partitions with doorways.
use serde_json::json;
use twinpath::belief::*;
use twinpath::field::InfluenceRadius;
use twinpath::planner::*;
use twinpath::site::{Point, SiteLimits, native};
use twinpath::twin::Twin;

struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn room(seed: u64, wall_gain: f64) -> (serde_json::Value, [f64; 2], [f64; 2]) {
    let mut r = Rng(seed * 2654435761 + 1);
    let w = 6.0 + r.f() * 6.0;
    let h = 4.0 + r.f() * 4.0;
    let rect = |c: [f64; 2], s: [f64; 2]| json!({"type":"Rectangle","center":c,"size":s});
    let mut obs = vec![];
    let mut wall = |id: String, c, s| {
        obs.push(json!({"id": id, "family":"Walls","gain":wall_gain,"footprint":rect(c,s)}))
    };
    wall("s".into(), [w / 2.0, 0.0], [w + 0.12, 0.12]);
    wall("n".into(), [w / 2.0, h], [w + 0.12, 0.12]);
    wall("w".into(), [0.0, h / 2.0], [0.12, h]);
    wall("e".into(), [w, h / 2.0], [0.12, h]);
    // partitions: vertical walls with a doorway, away from the middle third
    let k = (r.f() * 3.0) as usize;
    for i in 0..k {
        let x = if r.f() < 0.5 {
            w * (0.1 + r.f() * 0.2)
        } else {
            w * (0.7 + r.f() * 0.2)
        };
        let door = 0.3 * h + r.f() * 0.4 * h;
        let dw = 0.9;
        wall(
            format!("p{i}a"),
            [x, (door - dw / 2.0) / 2.0],
            [0.12, door - dw / 2.0],
        );
        wall(
            format!("p{i}b"),
            [x, (h + door + dw / 2.0) / 2.0],
            [0.12, h - door - dw / 2.0],
        );
    }
    let y = h * (0.3 + r.f() * 0.4);
    let start = [0.4 + r.f() * 0.3, y + (r.f() - 0.5) * 0.6];
    let goal = [w - 0.4 - r.f() * 0.3, y + (r.f() - 0.5) * 0.6];
    let size = [0.5 + r.f() * 0.8, 0.5 + r.f() * 0.8];
    let kind = if r.f() < 0.3 { "zone" } else { "solid" };
    obs.push(json!({"id":"target","family":"Target","kind":kind,"footprint":rect([w/2.0 + (r.f()-0.5)*0.8, (start[1]+goal[1])/2.0 + (r.f()-0.5)*0.4], size)}));
    for i in 0..(r.f() * 4.0) as usize {
        obs.push(json!({"id": format!("c{i}"), "family":"Clutter","footprint":rect([0.8 + r.f()*(w-1.6), 0.6 + r.f()*(h-1.2)], [0.3+r.f()*0.5, 0.3+r.f()*0.5])}));
    }
    (
        json!({"resolution":0.05,"robot_radius":0.1,"obstacles":obs}),
        start,
        goal,
    )
}

fn fixtures_pass(model: CostModel, r: f64, gamma: f64, wg: f64) -> (bool, String) {
    let mut out = String::new();
    let mut ok = true;
    for s in &twinpath::scenario::scenarios() {
        let text = twinpath::scenario::SITES
            .iter()
            .find(|(n, _)| *n == s.site)
            .unwrap()
            .1;
        let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
        for o in v["obstacles"].as_array_mut().unwrap() {
            if o["family"] == "Walls" {
                o["gain"] = wg.into();
            }
        }
        let site = native::from_value(v, &SiteLimits::default()).unwrap();
        let params = SearchParams {
            gamma: Gamma::new(gamma).unwrap(),
            cost_model: model,
            algorithm: Algorithm::Astar,
            ..Default::default()
        };
        let (st, go) = (
            Point::new(s.start[0], s.start[1]),
            Point::new(s.goal[0], s.goal[1]),
        );
        let mut scratch = Scratch::new();
        let mut lens = vec![];
        for var in &s.variants {
            let mut twin = Twin::new(site.clone(), InfluenceRadius::new(r).unwrap());
            let readings: Vec<_> = twin
                .site()
                .obstacles()
                .iter()
                .enumerate()
                .filter_map(|(i, o)| {
                    var.scores
                        .get(&o.family)
                        .map(|x| (i, Score::new(*x).unwrap()))
                })
                .collect();
            twin.fuse(&readings, Trust::default());
            lens.push(
                twin.plan(st, go, &params, &mut scratch)
                    .unwrap()
                    .metrics
                    .length,
            );
        }
        let b = Twin::new(site.clone(), InfluenceRadius::new(r).unwrap())
            .plan(st, go, &params.baseline(), &mut scratch)
            .unwrap()
            .metrics
            .length;
        ok &= lens[0] <= 1.05 * b && lens[1] >= 1.02 * lens[0];
        out += &format!(" {} {:.2}/{:.2}", &s.name[..3], lens[0] / b, lens[1] / b);
    }
    (ok, out)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(40);
    for model in [CostModel::PerMetre] {
        for r in [0.5, 0.6, 0.7] {
            for gamma in [2.0, 3.0, 4.0] {
                for wg in [0.5, 1.0] {
                    let (fok, fout) = fixtures_pass(model, r, gamma, wg);
                    let (mut ok, mut total, mut e_over, mut b_over, mut clr_gain) =
                        (0, 0, 0.0f64, 0.0f64, 0.0);
                    let (mut ca, mut cb, mut cc) = (0, 0, 0);
                    for seed in 0..n {
                        let (v, s, g) = room(seed, wg);
                        let Ok(site) = native::from_value(v, &SiteLimits::default()) else {
                            continue;
                        };
                        let ti = site.index_of("target").unwrap();
                        let params = SearchParams {
                            gamma: Gamma::new(gamma).unwrap(),
                            cost_model: model,
                            algorithm: Algorithm::Astar,
                            ..Default::default()
                        };
                        let (st, go) = (Point::new(s[0], s[1]), Point::new(g[0], g[1]));
                        let mut scratch = Scratch::new();
                        let mut res = vec![];
                        for score in [0.1, 1.0] {
                            let mut twin =
                                Twin::new(site.clone(), InfluenceRadius::new(r).unwrap());
                            let walls: Vec<_> = (0..site.obstacles().len())
                                .filter(|i| site.obstacles()[*i].family == "Walls")
                                .map(|i| (i, Score::new(0.2).unwrap()))
                                .collect();
                            twin.fuse(&walls, Trust::default());
                            twin.fuse(&[(ti, Score::new(score).unwrap())], Trust::default());
                            let Ok(p) = twin.plan(st, go, &params, &mut scratch) else {
                                break;
                            };
                            let tclr = p
                                .cells
                                .iter()
                                .map(|c| {
                                    site.obstacles()[ti]
                                        .footprint
                                        .distance(twin.grid().center(*c))
                                })
                                .fold(f64::INFINITY, f64::min);
                            res.push((p.metrics.length, tclr));
                        }
                        if res.len() < 2 {
                            continue;
                        }
                        let twin = Twin::new(site.clone(), InfluenceRadius::new(r).unwrap());
                        let b = twin
                            .plan(st, go, &params.baseline(), &mut scratch)
                            .unwrap()
                            .metrics
                            .length;
                        total += 1;
                        let pass = res[0].0 <= 1.05 * b
                            && res[1].0 > res[0].0 * 1.02
                            && res[1].1 > res[0].1;
                        if pass {
                            ok += 1
                        }
                        if res[0].0 <= 1.05 * b {
                            ca += 1
                        }
                        if res[1].0 > res[0].0 * 1.02 {
                            cb += 1
                        }
                        if res[1].1 > res[0].1 {
                            cc += 1
                        }
                        e_over += res[0].0 / b - 1.0;
                        b_over += res[1].0 / b - 1.0;
                        clr_gain += res[1].1 - res[0].1;
                    }
                    let t = total as f64;
                    println!(
                        "{model:?} R={r} g={gamma} wall={wg}: pass {ok}/{total} (close {ca} longer {cb} clearer {cc})  empty +{:.1}%  busy +{:.1}%  clr +{:.2} m fixtures {} {}",
                        100.0 * e_over / t,
                        100.0 * b_over / t,
                        clr_gain / t,
                        if fok { "PASS" } else { "fail" },
                        fout
                    );
                }
            }
        }
    }
}
