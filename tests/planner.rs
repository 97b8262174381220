//! Differential and property tests of the searches on random grids and fields:
//! Dijkstra is the oracle.

use proptest::prelude::*;
use twinpath::grid::{Connectivity, Grid};
use twinpath::planner::{
    Algorithm, CostModel, Gamma, Heuristic, PlanError, Scratch, SearchParams, SearchSpace, Weight,
    search,
};
use twinpath::site::Point;

#[derive(Debug, Clone)]
struct World {
    grid: Grid,
    blocked: Vec<bool>,
    potential: Vec<f64>,
    start: usize,
    goal: usize,
}

fn world() -> impl Strategy<Value = World> {
    (4usize..40, 4usize..40, 0.0..0.4f64, any::<u64>()).prop_map(|(w, h, density, seed)| {
        let mut rng = twinpath::scenario::Xorshift::new(seed);
        let mut next = move || rng.unit();
        let grid = Grid::new(Point::new(0.0, 0.0), 0.05, w, h);
        let mut blocked: Vec<bool> = (0..w * h).map(|_| next() < density).collect();
        // A few smooth bumps, like obstacles' repulsive terms.
        let bumps: Vec<(f64, f64, f64)> = (0..3)
            .map(|_| (next() * w as f64, next() * h as f64, next() * 2.0))
            .collect();
        let potential = (0..w * h)
            .map(|i| {
                let (cx, cy) = ((i % w) as f64, (i / w) as f64);
                bumps
                    .iter()
                    .map(|(bx, by, g)| g * (-((cx - bx).hypot(cy - by)) * 0.05 * 4.0).exp())
                    .sum()
            })
            .collect();
        let start = (next() * (w * h) as f64) as usize;
        let goal = (next() * (w * h) as f64) as usize;
        blocked[start] = false;
        blocked[goal] = false;
        World {
            grid,
            blocked,
            potential,
            start,
            goal,
        }
    })
}

fn params(
    algorithm: Algorithm,
    gamma: f64,
    w1: f64,
    w2: f64,
    cost_model: CostModel,
    connectivity: Connectivity,
) -> SearchParams {
    SearchParams {
        algorithm,
        gamma: Gamma::new(gamma).unwrap(),
        w1: Weight::new("w1", w1).unwrap(),
        w2: Weight::new("w2", w2).unwrap(),
        heuristic: Heuristic::default(),
        cost_model,
        connectivity,
    }
}

fn run(
    wd: &World,
    p: &SearchParams,
    scratch: &mut Scratch,
) -> Result<twinpath::planner::Route, PlanError> {
    let space = SearchSpace::new(&wd.grid, &wd.blocked, &wd.potential, p);
    search(&space, p, wd.start, wd.goal, scratch)
}

fn model() -> impl Strategy<Value = CostModel> {
    prop_oneof![Just(CostModel::PerCell), Just(CostModel::PerMetre)]
}

fn heuristic() -> impl Strategy<Value = Heuristic> {
    prop_oneof![Just(Heuristic::Guided), Just(Heuristic::Potential)]
}

fn connectivity() -> impl Strategy<Value = Connectivity> {
    prop_oneof![Just(Connectivity::Eight), Just(Connectivity::Four)]
}

/// The route is a chain of legal moves through free cells whose recomputed
/// cost is the cost reported.
fn assert_valid(wd: &World, p: &SearchParams, route: &twinpath::planner::Route) {
    let space = SearchSpace::new(&wd.grid, &wd.blocked, &wd.potential, p);
    assert_eq!(route.cells.first(), Some(&wd.start));
    assert_eq!(route.cells.last(), Some(&wd.goal));
    for pair in route.cells.windows(2) {
        let mut legal = false;
        space.for_each_successor(pair[0], |s| legal |= s.cell == pair[1]);
        assert!(legal, "illegal step {pair:?}");
    }
    let cost = space.path_cost(&route.cells);
    assert!(
        (cost - route.cost).abs() <= 1e-9 * cost.max(1.0),
        "{cost} vs {}",
        route.cost
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn astar_without_field_equals_dijkstra(wd in world(), m in model(), c in connectivity()) {
        let mut scratch = Scratch::new();
        let a = run(&wd, &params(Algorithm::Astar, 0.0, 1.0, 1.0, m, c), &mut scratch);
        let d = run(&wd, &params(Algorithm::Dijkstra, 0.0, 1.0, 1.0, m, c), &mut scratch);
        match (a, d) {
            (Ok(a), Ok(d)) => {
                prop_assert!((a.cost - d.cost).abs() <= 1e-9 * d.cost.max(1.0), "{} vs {}", a.cost, d.cost);
                prop_assert!(a.expansions <= d.expansions + 1);
                assert_valid(&wd, &params(Algorithm::Astar, 0.0, 1.0, 1.0, m, c), &a);
            }
            (Err(PlanError::NoPath), Err(PlanError::NoPath)) => {}
            (a, d) => prop_assert!(false, "disagree: {a:?} vs {d:?}"),
        }
    }

    #[test]
    fn astar_with_field_is_optimal(wd in world(), gamma in 0.0..10.0f64, m in model(), c in connectivity()) {
        let mut scratch = Scratch::new();
        let a = run(&wd, &params(Algorithm::Astar, gamma, 1.0, 1.0, m, c), &mut scratch);
        let d = run(&wd, &params(Algorithm::Dijkstra, gamma, 1.0, 1.0, m, c), &mut scratch);
        if let (Ok(a), Ok(d)) = (&a, &d) {
            prop_assert!((a.cost - d.cost).abs() <= 1e-9 * d.cost.max(1.0));
        } else {
            prop_assert_eq!(a.is_err(), d.is_err());
        }
    }

    #[test]
    fn mha_cost_within_w1_w2_of_optimum(
        wd in world(), gamma in 0.0..10.0f64, w1 in 1.0..3.0f64, w2 in 1.0..3.0f64,
        m in model(), c in connectivity(), h in heuristic(),
    ) {
        let mut scratch = Scratch::new();
        let p = SearchParams { heuristic: h, ..params(Algorithm::Mha, gamma, w1, w2, m, c) };
        let mha = run(&wd, &p, &mut scratch);
        let opt = run(&wd, &params(Algorithm::Dijkstra, gamma, 1.0, 1.0, m, c), &mut scratch);
        match (mha, opt) {
            (Ok(r), Ok(o)) => {
                prop_assert!(r.cost <= w1 * w2 * o.cost + 1e-9, "{} > {} x {}", r.cost, w1 * w2, o.cost);
                prop_assert!(r.cost >= o.cost - 1e-9);
                assert_valid(&wd, &p, &r);
                // Each cell is expanded at most once per queue kind.
                prop_assert!(r.expansions <= 2 * wd.grid.len() as u64);
            }
            (Err(PlanError::NoPath), Err(PlanError::NoPath)) => {}
            (a, b) => prop_assert!(false, "disagree: {a:?} vs {b:?}"),
        }
    }

    #[test]
    fn weighted_astar_within_w1(wd in world(), gamma in 0.0..5.0f64, w1 in 1.0..4.0f64) {
        let mut scratch = Scratch::new();
        let a = run(&wd, &params(Algorithm::Astar, gamma, w1, 1.0, CostModel::PerMetre, Connectivity::Eight), &mut scratch);
        let d = run(&wd, &params(Algorithm::Dijkstra, gamma, 1.0, 1.0, CostModel::PerMetre, Connectivity::Eight), &mut scratch);
        if let (Ok(a), Ok(d)) = (a, d) {
            prop_assert!(a.cost <= w1 * d.cost + 1e-9);
        }
    }

    #[test]
    fn scratch_reuse_changes_nothing(a in world(), b in world(), h in heuristic()) {
        // A search after another on a different grid gives what a fresh scratch gives.
        let p = SearchParams {
            heuristic: h,
            ..params(Algorithm::Mha, 3.0, 1.0, 2.0, CostModel::PerMetre, Connectivity::Eight)
        };
        let mut shared = Scratch::new();
        let _ = run(&b, &p, &mut shared);
        let _ = run(&a, &p, &mut shared);
        let reused = run(&a, &p, &mut shared);
        let fresh = run(&a, &p, &mut Scratch::new());
        prop_assert_eq!(reused, fresh);
    }
}

#[test]
fn no_corner_cutting() {
    // Two blocked cells touching at a corner: the diagonal between them is closed.
    let grid = Grid::new(Point::new(0.0, 0.0), 1.0, 2, 2);
    let blocked = vec![false, true, true, false];
    let potential = vec![0.0; 4];
    let p = SearchParams::default();
    let space = SearchSpace::new(&grid, &blocked, &potential, &p);
    assert_eq!(
        search(&space, &p, 0, 3, &mut Scratch::new()),
        Err(PlanError::NoPath)
    );
    let open = vec![false, false, true, false];
    let space = SearchSpace::new(&grid, &open, &potential, &p);
    let r = search(&space, &p, 0, 3, &mut Scratch::new()).unwrap();
    assert_eq!(r.cells, vec![0, 1, 3]);
}

#[test]
fn start_equal_to_goal_is_a_one_cell_path() {
    let grid = Grid::new(Point::new(0.0, 0.0), 1.0, 3, 3);
    let (blocked, potential) = (vec![false; 9], vec![0.5; 9]);
    for alg in [Algorithm::Mha, Algorithm::Astar, Algorithm::Dijkstra] {
        let p = SearchParams {
            algorithm: alg,
            ..Default::default()
        };
        let space = SearchSpace::new(&grid, &blocked, &potential, &p);
        let r = search(&space, &p, 4, 4, &mut Scratch::new()).unwrap();
        assert_eq!((r.cells, r.cost), (vec![4], 0.0));
    }
}

#[test]
fn endpoint_errors_are_typed() {
    let grid = Grid::new(Point::new(0.0, 0.0), 1.0, 3, 3);
    let mut blocked = vec![false; 9];
    blocked[4] = true;
    let potential = vec![0.0; 9];
    let p = SearchParams::default();
    let space = SearchSpace::new(&grid, &blocked, &potential, &p);
    let at = |x, y| Point::new(x, y);
    assert!(matches!(
        space.endpoints(at(-1.0, 1.0), at(2.5, 2.5)),
        Err(PlanError::StartOutside { .. })
    ));
    assert!(matches!(
        space.endpoints(at(0.5, 0.5), at(3.5, 2.5)),
        Err(PlanError::GoalOutside { .. })
    ));
    assert!(matches!(
        space.endpoints(at(1.5, 1.5), at(2.5, 2.5)),
        Err(PlanError::StartBlocked { .. })
    ));
    assert!(matches!(
        space.endpoints(at(0.5, 0.5), at(1.5, 1.5)),
        Err(PlanError::GoalBlocked { .. })
    ));
    assert!(matches!(
        space.endpoints(at(f64::NAN, 0.5), at(0.5, 0.5)),
        Err(PlanError::StartOutside { .. })
    ));
    assert_eq!(space.endpoints(at(0.5, 0.5), at(2.5, 2.5)), Ok((0, 8)));
    assert_eq!(PlanError::NoPath.code(), "no_path");
}

#[test]
fn parameters_parse_not_validate() {
    assert!(Weight::new("w1", 0.99).is_err());
    assert!(Weight::new("w2", f64::NAN).is_err());
    assert!(Gamma::new(-0.1).is_err());
    assert!(Gamma::new(f64::INFINITY).is_err());
    assert_eq!(SearchParams::default().suboptimality_bound(), 2.0);
    assert_eq!(
        SearchParams::default().baseline().suboptimality_bound(),
        1.0
    );
}

/// A raised stop ends every search with `Cancelled` after at most
/// `CHECK_EVERY` expansions; one not raised changes nothing.
#[test]
fn a_raised_stop_ends_every_search() {
    use twinpath::planner::{CHECK_EVERY, search_until};
    use twinpath::stop::Stop;
    let (w, h) = (200, 200);
    let grid = Grid::new(Point::new(0.0, 0.0), 0.05, w, h);
    let blocked = vec![false; w * h];
    let potential: Vec<f64> = (0..w * h).map(|i| ((i % 7) as f64) * 0.1).collect();
    let (start, goal) = (0, w * h - 1);
    for algorithm in [Algorithm::Mha, Algorithm::Astar, Algorithm::Dijkstra] {
        let p = SearchParams {
            // γ > 0, so MHA* runs as itself, not as A*; `potential` makes it
            // expand widely rather than run straight to the goal.
            gamma: Gamma::new(3.0).unwrap(),
            heuristic: Heuristic::Potential,
            algorithm,
            ..SearchParams::default()
        };
        let space = SearchSpace::new(&grid, &blocked, &potential, &p);
        let mut scratch = Scratch::new();
        let whole = search_until(&space, &p, start, goal, &mut scratch, &Stop::new())
            .expect("a stop not raised lets the search finish");
        assert!(
            whole.expansions > CHECK_EVERY,
            "{algorithm:?}: the grid is big enough"
        );
        assert_eq!(
            whole,
            search(&space, &p, start, goal, &mut scratch).unwrap()
        );
        let raised = Stop::new();
        raised.raise();
        match search_until(&space, &p, start, goal, &mut scratch, &raised) {
            Err(PlanError::Cancelled { expansions }) => assert_eq!(expansions, CHECK_EVERY),
            other => panic!("{algorithm:?}: a raised stop must cancel, got {other:?}"),
        }
        // The scratch a cancelled search leaves behind serves the next one.
        assert_eq!(
            whole,
            search(&space, &p, start, goal, &mut scratch).unwrap()
        );
    }
}
