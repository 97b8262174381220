//! Safety verdicts over HTTP on real sites built here: exposure against an
//! integral the test computes itself, the risk budget on a one-door corridor
//! and on a site with two routes, keep-out zones, retraction, and
//! `clears_at` on an injected clock.

mod common;

use std::sync::Arc;
use std::time::Duration;

use common::{COSTMAP, OBSERVATION, OBSERVATIONS, OBSTACLES, PLANS, SESSIONS, Server, code, route};
use reqwest::StatusCode;
use serde_json::{Value, json};
use twinpath::store::clock::ManualClock;

/// An axis-aligned rectangle obstacle: id, family, centre, size, prior Beta(1, beta).
fn rect(id: &str, family: &str, center: [f64; 2], size: [f64; 2], beta: f64) -> Value {
    json!({"id": id, "family": family, "prior": {"alpha": 1, "beta": beta},
        "footprint": {"type": "Rectangle", "center": center, "size": size}})
}

/// 10 × 6 m at 0.1 m, cut by a wall at x = 5 with one door (y 2.7 to 3.3),
/// and a welding station against the wall just south of the door: every
/// route passes within 0.45 m of it. Walls are believed safe (mean 0.01),
/// the station calm (0.05) until told otherwise.
fn corridor() -> Value {
    json!({"name": "corridor", "resolution": 0.1, "robot_radius": 0.15,
        "bounds": {"min": [0, 0], "max": [10, 6]},
        "obstacles": [
            rect("wall-s", "Basic Wall", [5.0, 1.35], [0.1, 2.7], 99.0),
            rect("wall-n", "Basic Wall", [5.0, 4.65], [0.1, 2.7], 99.0),
            rect("weld", "Welding-Station", [5.3, 2.35], [0.5, 0.5], 19.0)]})
}

/// 10 × 6 m at 0.1 m with a storage block in the middle: a short route
/// south of it, past a welding station, and a longer one north.
fn two_routes() -> Value {
    json!({"name": "two routes", "resolution": 0.1, "robot_radius": 0.15,
        "bounds": {"min": [0, 0], "max": [10, 6]},
        "obstacles": [
            rect("storage", "Storage", [5.0, 3.55], [2.0, 3.5], 99.0),
            rect("weld", "Welding-Station", [5.0, 0.8], [0.6, 0.6], 19.0)]})
}

const ENDS: (&str, [f64; 2], [f64; 2]) = ("west to east", [1.0, 3.0], [9.0, 3.0]);

/// A session on `site` with `settings`; its id.
async fn session(s: &Server, site: Value, settings: Value) -> String {
    let (status, body) = s
        .post(
            SESSIONS,
            SESSIONS,
            json!({"site": site, "settings": settings}),
        )
        .await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    body["id"].as_str().unwrap().to_string()
}

/// The welding station scored `score` with trust 100 (busy 1.0 → mean 0.84,
/// calm 0.0 → 0.008); the observation's id.
async fn weld(s: &Server, id: &str, score: f64) -> u64 {
    let body = json!({"scores": {"weld": score}, "trust": 100});
    let (status, o) = s
        .post(OBSERVATIONS, &route(id, "/observations"), body)
        .await;
    assert_eq!(status, StatusCode::CREATED, "{o}");
    o["id"].as_u64().unwrap()
}

async fn retract(s: &Server, id: &str, oid: u64) {
    let path = route(id, &format!("/observations/{oid}"));
    assert_eq!(s.delete(OBSERVATION, &path).await.0, StatusCode::NO_CONTENT);
}

/// A plan west to east with the fields of `extra`.
async fn plan(s: &Server, id: &str, extra: Value) -> (StatusCode, Value) {
    let mut body = json!({"start": ENDS.1, "goal": ENDS.2});
    body.as_object_mut()
        .unwrap()
        .extend(extra.as_object().unwrap().clone());
    s.post(PLANS, &route(id, "/plans"), body).await
}

/// A plan that must succeed.
async fn planned(s: &Server, id: &str, extra: Value) -> Value {
    let (status, body) = plan(s, id, extra).await;
    assert_eq!(status, StatusCode::OK, "{body}");
    body
}

fn ids(list: &Value) -> Vec<&str> {
    list.as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().or(v["id"].as_str()).unwrap())
        .collect()
}

fn exposure_of<'a>(plan: &'a Value, id: &str) -> Option<&'a Value> {
    plan["exposure"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["id"] == id)
}

fn points(path: &Value) -> Vec<[f64; 2]> {
    serde_json::from_value(path.clone()).unwrap()
}

/// Distance from `p` to the axis-aligned rectangle `centre`, `size`.
fn to_rect(p: [f64; 2], c: [f64; 2], size: [f64; 2]) -> f64 {
    let dx = ((p[0] - c[0]).abs() - size[0] / 2.0).max(0.0);
    let dy = ((p[1] - c[1]).abs() - size[1] / 2.0).max(0.0);
    dx.hypot(dy)
}

/// The footprint of obstacle `id` of a site built here.
fn footprint(site: &Value, id: &str) -> ([f64; 2], [f64; 2]) {
    let o = site["obstacles"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == id)
        .unwrap();
    let f = &o["footprint"];
    (
        serde_json::from_value(f["center"].clone()).unwrap(),
        serde_json::from_value(f["size"].clone()).unwrap(),
    )
}

/// Least distance from the polyline `path` to obstacle `id`, sampled every millimetre.
fn closest(site: &Value, id: &str, path: &[[f64; 2]]) -> f64 {
    let (c, size) = footprint(site, id);
    path.windows(2)
        .flat_map(|w| {
            let n = ((w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]) * 1000.0).ceil() as usize;
            (0..=n).map(move |k| {
                let t = k as f64 / n.max(1) as f64;
                [
                    w[0][0] + t * (w[1][0] - w[0][0]),
                    w[0][1] + t * (w[1][1] - w[0][1]),
                ]
            })
        })
        .map(|p| to_rect(p, c, size))
        .fold(f64::INFINITY, f64::min)
}

#[tokio::test]
async fn every_plan_reports_its_exposure_as_a_fine_integral_finds_it() {
    let s = Server::start().await;
    let site = corridor();
    let id = session(&s, site.clone(), json!({})).await;
    weld(&s, &id, 0.6).await;
    let answer = planned(&s, &id, json!({"baseline": true})).await;
    let (_, obstacles) = s.get(OBSTACLES, &route(&id, "/obstacles")).await;
    let mean = |oid: &str| {
        obstacles["obstacles"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["id"] == oid)
            .unwrap()["mean"]
            .as_f64()
            .unwrap()
    };
    let radius = 0.6f64;
    for plan in [&answer, &answer["baseline"]] {
        let path = points(&plan["path"]);
        let mut risk = 0.0;
        for oid in ["wall-s", "wall-n", "weld"] {
            let (c, size) = footprint(&site, oid);
            // A midpoint sum of 10^4 points per metre along every segment.
            let (mut within, mut integral) = (0.0, 0.0);
            for w in path.windows(2) {
                let len = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
                let n = (len * 1e4).ceil() as usize;
                for k in 0..n {
                    let t = (k as f64 + 0.5) / n as f64;
                    let p = [
                        w[0][0] + t * (w[1][0] - w[0][0]),
                        w[0][1] + t * (w[1][1] - w[0][1]),
                    ];
                    let d = to_rect(p, c, size);
                    if d < radius {
                        within += len / n as f64;
                        integral += len / n as f64 * ((-d).exp() - (-radius).exp());
                    }
                }
            }
            let e = exposure_of(plan, oid).unwrap_or_else(|| panic!("{oid} is passed: {plan}"));
            let exposure = e["exposure"].as_f64().unwrap();
            assert!(
                (exposure - mean(oid) * integral).abs() < 1e-6,
                "{oid}: {exposure} vs {}",
                mean(oid) * integral
            );
            assert!(
                (e["within"].as_f64().unwrap() - within).abs() < 1e-3,
                "{oid}: {e}"
            );
            assert!((e["closest"].as_f64().unwrap() - closest(&site, oid, &path)).abs() < 1e-3);
            assert_eq!(e["mean"].as_f64().unwrap(), mean(oid));
            risk += exposure;
        }
        assert!((plan["risk"].as_f64().unwrap() - risk).abs() < 1e-12);
        let listed: Vec<f64> = plan["exposure"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["exposure"].as_f64().unwrap())
            .collect();
        assert!(
            listed.windows(2).all(|w| w[0] >= w[1]),
            "most exposed first: {listed:?}"
        );
    }
    assert_eq!(
        (answer["detour"].as_bool(), ids(&answer["keepout"]).len()),
        (Some(false), 0)
    );
    // The GeoJSON answer carries the same figures on each feature.
    let (status, geo) = s
        .post(
            PLANS,
            &route(&id, "/plans?format=geojson"),
            json!({"start": ENDS.1, "goal": ENDS.2, "baseline": true}),
        )
        .await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(geo["features"][0]["properties"]["risk"], answer["risk"]);
    assert_eq!(
        geo["features"][1]["properties"]["exposure"],
        answer["baseline"]["exposure"]
    );
}

#[tokio::test]
async fn busy_welding_by_the_only_door_is_too_dangerous_and_calm_welding_passes() {
    let s = Server::start().await;
    let id = session(&s, corridor(), json!({})).await;
    // The budget: twice the risk of the route while the station is at its calm prior.
    let at_prior = planned(&s, &id, json!({})).await;
    let budget = 2.0 * at_prior["risk"].as_f64().unwrap();
    assert!(planned(&s, &id, json!({"max_risk": budget})).await["detour"] == false);

    let busy = weld(&s, &id, 1.0).await;
    let (status, problem) = plan(&s, &id, json!({"max_risk": budget})).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "route_too_dangerous"),
        "{problem}"
    );
    let risk = problem["risk"].as_f64().unwrap();
    assert!(
        risk > budget && problem["max_risk"].as_f64() == Some(budget),
        "{problem}"
    );
    assert_eq!(ids(&problem["obstacles"])[0], "weld", "{problem}");
    assert!(problem["obstacles"][0]["mean"].as_f64().unwrap() > 0.8);
    assert!(
        problem.get("clears_at").is_none(),
        "nothing ages: it never clears"
    );
    // The least risky path found goes through the door, and is that risky.
    let path = points(&problem["path"]);
    assert!(
        path.iter()
            .any(|p| (p[0] - 5.0).abs() < 0.06 && p[1] > 2.7 && p[1] < 3.3)
    );
    assert!(risk <= planned(&s, &id, json!({})).await["risk"].as_f64().unwrap() + 1e-12);
    // The same budget in the session's settings refuses alike.
    let strict = session(&s, corridor(), json!({"max_risk": budget})).await;
    let (_, session_view) = s.get(common::SESSION, &route(&strict, "")).await;
    assert_eq!(session_view["settings"]["max_risk"].as_f64(), Some(budget));
    weld(&s, &strict, 1.0).await;
    assert_eq!(
        code(&plan(&s, &strict, json!({})).await.1),
        "route_too_dangerous"
    );

    // Retracting the busy reading allows the route again; calm welding passes.
    retract(&s, &id, busy).await;
    assert_eq!(
        plan(&s, &id, json!({"max_risk": budget})).await.0,
        StatusCode::OK
    );
    weld(&s, &id, 0.0).await;
    let calm = planned(&s, &id, json!({"max_risk": budget})).await;
    assert_eq!(calm["detour"], false);
    assert!(calm["risk"].as_f64().unwrap() <= budget);
}

#[tokio::test]
async fn a_budget_the_short_route_breaks_takes_the_long_one_within_the_detour_limit() {
    let s = Server::start().await;
    let site = two_routes();
    let id = session(&s, site.clone(), json!({})).await;
    weld(&s, &id, 1.0).await;
    // The long route's risk, found with the short one closed by a keep-out.
    let north = planned(&s, &id, json!({"keepout": {"above": 0.8, "distance": 1.0}})).await;
    assert_eq!(ids(&north["keepout"]), ["weld"]);
    let budget = 1.2 * north["risk"].as_f64().unwrap();
    // Ignoring the field (γ = 0) the plan is the short route, past the station.
    let short = planned(&s, &id, json!({"gamma": 0, "baseline": true})).await;
    assert!(short["risk"].as_f64().unwrap() > budget, "{short}");
    let shortest = short["baseline"]["metrics"]["length"].as_f64().unwrap();

    let detour = planned(&s, &id, json!({"gamma": 0, "max_risk": budget})).await;
    assert_eq!(
        (detour["detour"].as_bool(), detour["algorithm"].as_str()),
        (Some(true), Some("astar"))
    );
    assert!(detour["risk"].as_f64().unwrap() <= budget, "{detour}");
    let length = detour["metrics"]["length"].as_f64().unwrap();
    assert!(length > shortest && length <= 3.0 * shortest);
    let path = points(&detour["path"]);
    assert!(
        path.iter().any(|p| p[1] > 5.3),
        "north of the storage block"
    );
    assert!(closest(&site, "weld", &path) > 2.0);

    // With detours held to 5% over the shortest path the long route is out of reach.
    let (status, problem) = plan(
        &s,
        &id,
        json!({"gamma": 0, "max_risk": budget, "max_detour": 1.05}),
    )
    .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "route_too_dangerous"),
        "{problem}"
    );
    let least = points(&problem["path"]);
    let least_length: f64 = least
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum();
    assert!(least_length <= 1.05 * shortest + 1e-9 && least.iter().all(|p| p[1] < 5.3));
    // Out of range is refused before any search.
    for bad in [
        json!({"max_risk": -1}),
        json!({"max_detour": 0.5}),
        json!({"keepout": {"above": 2, "distance": 1}}),
    ] {
        assert_eq!(code(&plan(&s, &id, bad).await.1), "invalid_value");
    }
}

#[tokio::test]
async fn keepout_closes_the_door_names_the_station_and_opens_when_retracted() {
    let s = Server::start().await;
    let keepout = json!({"above": 0.8, "distance": 1.0});
    let id = session(&s, corridor(), json!({"keepout": keepout})).await;
    let calm = planned(&s, &id, json!({})).await;
    assert!(ids(&calm["keepout"]).is_empty());
    let busy = weld(&s, &id, 1.0).await;
    let (status, problem) = plan(&s, &id, json!({})).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "no_path"),
        "{problem}"
    );
    assert_eq!(ids(&problem["blocked_by"]), ["weld"]);
    // A start or goal inside the zone: the robot may not be there at all.
    let inside = [6.1, 2.35];
    for (field, name) in [("start", "start_blocked"), ("goal", "goal_blocked")] {
        let (status, p) = plan(&s, &id, json!({field: inside})).await;
        assert_eq!(
            (status, code(&p)),
            (StatusCode::UNPROCESSABLE_ENTITY, name),
            "{p}"
        );
        assert_eq!(ids(&p["blocked_by"]), ["weld"]);
    }
    // A wall, not a keep-out, blocks this start: nothing to blame.
    let (_, wall) = plan(&s, &id, json!({"start": [5.0, 1.0]})).await;
    assert_eq!(code(&wall), "start_blocked");
    assert!(wall.get("blocked_by").is_none(), "{wall}");
    // The cost map draws the zone in its own colour.
    let magenta = |png: Vec<u8>| {
        let mut reader = png::Decoder::new(std::io::Cursor::new(png))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        buf[..info.buffer_size()]
            .chunks(3)
            .filter(|c| c == &twinpath::render::KEEPOUT)
            .count()
    };
    let map = route(&id, "/costmap.png?layer=combined");
    assert_eq!(s.get(COSTMAP, &map).await.0, StatusCode::OK);
    assert!(magenta(s.bytes(&map).await) > 100);
    retract(&s, &id, busy).await;
    assert_eq!(magenta(s.bytes(&map).await), 0);
    let open = planned(&s, &id, json!({})).await;
    assert!(ids(&open["keepout"]).is_empty());
}

#[tokio::test]
async fn a_keepout_holds_the_robot_its_distance_away() {
    let s = Server::start().await;
    let site = two_routes();
    let id = session(&s, site.clone(), json!({})).await;
    weld(&s, &id, 1.0).await;
    let kept = planned(
        &s,
        &id,
        json!({"keepout": {"above": 0.8, "distance": 1.0}, "baseline": true}),
    )
    .await;
    for plan in [&kept, &kept["baseline"]] {
        let path = points(&plan["path"]);
        assert!(closest(&site, "weld", &path) >= 1.0 + 0.15, "{plan}");
        assert!(
            exposure_of(plan, "weld").is_none(),
            "beyond the influence radius"
        );
    }
    // Below the threshold the station is passed as any obstacle.
    let loose = planned(
        &s,
        &id,
        json!({"keepout": {"above": 0.9, "distance": 1.0}, "gamma": 0}),
    )
    .await;
    assert!(ids(&loose["keepout"]).is_empty());
    assert!(exposure_of(&loose, "weld").is_some());
}

const T0: u64 = 1_800_000_000_000;

fn millis(rfc3339: &str) -> u64 {
    let t = humantime::parse_rfc3339(rfc3339).unwrap();
    t.duration_since(std::time::UNIX_EPOCH).unwrap().as_millis() as u64
}

#[tokio::test]
async fn busy_welding_that_fades_clears_at_the_minute_it_says() {
    let clock = Arc::new(ManualClock::at(T0));
    let s = Server::on_clock(clock.clone(), |_| {}).await;
    let id = session(&s, corridor(), json!({"half_life_s": 600})).await;
    let budget = 2.0 * planned(&s, &id, json!({})).await["risk"].as_f64().unwrap();
    weld(&s, &id, 1.0).await;
    let (status, problem) = plan(&s, &id, json!({"max_risk": budget})).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "route_too_dangerous"),
        "{problem}"
    );
    let clears = millis(problem["clears_at"].as_str().expect("the danger fades"));
    assert!(clears > T0 + 60_000, "{problem}");

    // A minute before it, the route is still too dangerous; at it, it plans.
    clock.advance(Duration::from_millis(clears - 60_000 - T0));
    let (status, before) = plan(&s, &id, json!({"max_risk": budget})).await;
    assert_eq!(
        (status, code(&before)),
        (StatusCode::UNPROCESSABLE_ENTITY, "route_too_dangerous"),
        "{before}"
    );
    let again = millis(before["clears_at"].as_str().unwrap());
    assert!(again.abs_diff(clears) <= 60_000, "{again} vs {clears}");
    clock.advance(Duration::from_millis(60_000));
    let at = planned(&s, &id, json!({"max_risk": budget})).await;
    assert!(at["risk"].as_f64().unwrap() <= budget);
}
