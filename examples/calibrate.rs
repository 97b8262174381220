//! The sweep behind the defaults in `docs/method.md` ("Defaults and calibration"):
//! for each influence radius, γ and cost model, the share of synthetic rooms
//! (`twinpath::scenario::room`) where the paper's directions hold, their mean
//! detours, and whether the three fixtures hold them too.
//!
//! Each setting is swept under A* (the optimum of the cost) and under MHA* with
//! either informed heuristic, since MHA* may return any path within `w1·w2` of
//! it and which one depends on the heuristic.
//!
//! `cargo run --release --example calibrate -- [rooms]` (default 60).

use twinpath::field::InfluenceRadius;
use twinpath::planner::{Algorithm, CostModel, Gamma, Heuristic, SearchParams};
use twinpath::scenario;

fn main() {
    let rooms: Vec<_> = (0..std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(60u64))
        .filter_map(scenario::room)
        .collect();
    println!("search         model      R(m)  gamma  rooms held  calm +%  alarmed +%  fixtures");
    let searches = [
        ("astar", Algorithm::Astar, Heuristic::Guided),
        ("mha guided", Algorithm::Mha, Heuristic::Guided),
        ("mha potential", Algorithm::Mha, Heuristic::Potential),
    ];
    for (search, algorithm, heuristic) in searches {
        for cost_model in [CostModel::PerMetre, CostModel::PerCell] {
            for r in [0.6, 1.0, 2.0, 3.0] {
                for gamma in [1.0, 2.0, 3.0, 5.0] {
                    let params = SearchParams {
                        algorithm,
                        heuristic,
                        gamma: Gamma::new(gamma).expect("gamma"),
                        cost_model,
                        ..Default::default()
                    };
                    let radius = InfluenceRadius::new(r).expect("radius");
                    let ds: Vec<_> = rooms
                        .iter()
                        .filter_map(|room| scenario::directions(room, &params, radius))
                        .collect();
                    let held = ds.iter().filter(|d| d.hold()).count();
                    let mean = |f: &dyn Fn(&scenario::Directions) -> f64| {
                        100.0 * ds.iter().map(f).sum::<f64>() / ds.len() as f64
                    };
                    let calm = mean(&|d| d.calm_length / d.baseline_length - 1.0);
                    let alarmed = mean(&|d| d.alarmed_length / d.baseline_length - 1.0);
                    let fixtures = scenario::scenarios().iter().all(|s| {
                        scenario::run(s, &params, radius).is_ok_and(|rows| {
                            let (calm, alarmed, base) =
                                (&rows[0].metrics, &rows[1].metrics, &rows[2].metrics);
                            calm.length <= 1.05 * base.length
                                && alarmed.length >= 1.02 * calm.length
                        })
                    });
                    println!(
                        "{search:<14} {:<10} {r:>4}  {gamma:>5}  {held:>4}/{:<5} {calm:>7.1} {alarmed:>11.1}  {}",
                        format!("{cost_model:?}"),
                        ds.len(),
                        if fixtures { "hold" } else { "fail" }
                    );
                }
            }
        }
    }
}
