//! Site uploads: invalid sites refused naming the fault, a new site replaying
//! the history, a timed-out upload that changes nothing, and an IFC house
//! with its rooms as zones or without them.

mod common;

use common::{
    OBSERVATION, OBSERVATIONS, OBSTACLES, PLANS, SESSION, SITE, Server, assert_detail,
    assert_problem, fixture, obstacle, route,
};
use reqwest::{Method, StatusCode};
use serde_json::{Value, json};

#[tokio::test]
async fn invalid_sites_are_refused_naming_the_fault() {
    let s = Server::with(|c| c.max_cells = 100_000).await;
    let id = s.create(json!({})).await;
    let put = |body: Value| {
        let (s, path) = (&s, route(&id, "/site"));
        async move { s.send(Method::PUT, SITE, &path, Some(body)).await }
    };
    let rect = |id: &str| json!({"id": id, "family": "F", "footprint": {"type": "Rectangle", "center": [1, 1], "size": [1, 1]}});
    let (status, _, problem) = put(json!({"obstacles": [rect("a"), rect("a")]})).await;
    assert_problem(status, &problem, 422, "invalid_site");
    assert_detail(&problem, "`a`");
    let (status, _, problem) = put(json!({"resolution": 0, "obstacles": [rect("a")]})).await;
    assert_problem(status, &problem, 422, "invalid_site");
    let (status, _, problem) = put(json!({"resolution": 0.001, "obstacles": [rect("a")]})).await;
    assert_problem(status, &problem, 422, "grid_too_large");
    let (status, _, problem) = put(json!({"obstacles": [{"id": "b", "family": "F", "footprint": {"type": "Polygon", "coordinates": [[[0,0],[1,1],[1,0],[0,1]]]}}]})).await;
    assert_problem(status, &problem, 422, "invalid_site");
    assert_detail(&problem, "crosses itself");
    let (status, _, problem) =
        put(json!({"obstacles": [{"id": "c", "family": "F", "footprint": {"type": "Hexagon"}}]}))
            .await;
    assert_problem(status, &problem, 400, "malformed_json");
    assert_eq!(problem["pointer"], "/obstacles/0/footprint/type");
    let (status, problem) = s
        .put_raw(SITE, &route(&id, "/site"), "model/ifc", "ISO-10303-21;")
        .await;
    assert_problem(status, &problem, 422, "invalid_ifc");
    // A nested site on create names its path under `site`.
    let (status, problem) = s
        .post(
            "/v1/sessions",
            "/v1/sessions",
            json!({"site": {"obstacles": [{"id": 3}]}}),
        )
        .await;
    assert_problem(status, &problem, 400, "malformed_json");
    assert!(
        problem["pointer"]
            .as_str()
            .unwrap()
            .starts_with("/site/obstacles/0"),
        "{problem}"
    );
    let (status, problem) = s
        .post(
            "/v1/sessions",
            "/v1/sessions",
            json!({"settings": {"w1": 0.2}}),
        )
        .await;
    assert_problem(status, &problem, 422, "invalid_value");
    // Nothing above touched the session.
    let (_, session) = s.get(SESSION, &route(&id, "")).await;
    assert!(session["site"].is_null());
    let (status, problem) = s.get(OBSTACLES, &route(&id, "/obstacles")).await;
    assert_problem(status, &problem, 409, "no_site");
}

#[tokio::test]
async fn a_new_site_keeps_the_history_by_obstacle_id() {
    let (s, id) = Server::with_session_on("work-zone.site.json").await;
    s.post(
        OBSERVATIONS,
        &route(&id, "/observations"),
        json!({"scores": {"ws-1": 1.0, "wall-2": 0.0}}),
    )
    .await;
    // The same layout without wall 2.
    let mut site = fixture("work-zone.site.json");
    site["obstacles"]
        .as_array_mut()
        .unwrap()
        .retain(|o| o["id"] != "wall-2");
    let (status, _, uploaded) = s
        .send(Method::PUT, SITE, &route(&id, "/site"), Some(site))
        .await;
    assert_eq!(
        (status, uploaded["replayed"].as_u64()),
        (StatusCode::OK, Some(1))
    );
    assert_eq!(obstacle(&s, &id, "ws-1").await["alpha"], 6.0);
    let (status, _) = s.delete(OBSERVATION, &route(&id, "/observations/1")).await;
    assert_eq!(status, StatusCode::NO_CONTENT);
    assert_eq!(obstacle(&s, &id, "ws-1").await["alpha"], 1.0);
}

#[tokio::test]
async fn a_site_upload_that_times_out_changes_nothing() {
    let s = Server::with(|c| c.request_timeout_secs = 1).await;
    let id = s
        .create(json!({"settings": {"influence_radius": 10}}))
        .await;
    // 6,000 obstacles, each touching a 20 m wide square of 0.05 m cells: seconds of work.
    let obstacles: Vec<Value> = (0..6000)
        .map(|i| {
            let (x, y) = (5.0 + (i % 90) as f64, 5.0 + (i / 90) as f64);
            json!({"id": format!("o{i}"), "family": "F", "footprint": {"type": "Rectangle", "center": [x, y], "size": [0.5, 0.5]}})
        })
        .collect();
    let site = json!({"resolution": 0.05, "bounds": {"min": [0, 0], "max": [100, 100]}, "obstacles": obstacles});
    let (status, _, problem) = s
        .send(Method::PUT, SITE, &route(&id, "/site"), Some(site))
        .await;
    assert_problem(status, &problem, 503, "timeout");
    // Long after the build would have finished, the session still has no site.
    tokio::time::sleep(std::time::Duration::from_secs(4)).await;
    let (_, session) = s.get(SESSION, &route(&id, "")).await;
    assert!(session["site"].is_null(), "a timed-out upload was applied");
    let metrics = s.text("/metrics").await;
    assert!(metrics.contains(r#"status="503""#), "timeouts are counted");
}

#[tokio::test]
async fn an_ifc_house_becomes_a_site_of_its_ground_floor() {
    let s = Server::start().await;
    let id = s.create(json!({})).await;
    let path = format!(
        "{}/../shared/ifc/AC20-FZK-Haus.ifc",
        env!("CARGO_MANIFEST_DIR")
    );
    let ifc = std::fs::read(path).unwrap();
    let put = |query: &str, media: &'static str, ifc: Vec<u8>| {
        let (s, path) = (&s, format!("{}{query}", route(&id, "/site")));
        async move { s.put_raw(SITE, &path, media, ifc).await }
    };
    let (status, uploaded) = put("", "model/ifc", ifc.clone()).await;
    assert_eq!(status, StatusCode::OK, "{uploaded}");
    assert_eq!(uploaded["ifc"]["storey"]["name"], "Erdgeschoss");
    assert!(uploaded["ifc"]["storeys"].as_array().unwrap().len() >= 2);
    assert!(uploaded["obstacles"].as_u64().unwrap() >= 18);
    let (_, obstacles) = s.get(OBSTACLES, &route(&id, "/obstacles")).await;
    let walls = obstacles["obstacles"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["ifc_class"].as_str().unwrap_or("").starts_with("IfcWall"))
        .count();
    assert_eq!(walls, 9);
    // Another storey by name; one that is not there is a 422.
    let (status, upper) = put("?storey=Dachgeschoss", "application/x-step", ifc.clone()).await;
    assert_eq!(status, StatusCode::OK, "{upper}");
    assert_eq!(upper["ifc"]["storey"]["name"], "Dachgeschoss");
    let (status, problem) = put("?storey=Keller", "model/ifc", ifc.clone()).await;
    assert_problem(status, &problem, 422, "invalid_ifc");
    // A band upside down is out of range, and the site stays as it was.
    let (status, problem) = put("?band_low=1.8&band_high=0.05", "model/ifc", ifc.clone()).await;
    assert_problem(status, &problem, 422, "invalid_value");
    let (_, session) = s.get(SESSION, &route(&id, "")).await;
    assert_eq!(session["site"]["obstacles"], upper["obstacles"]);
    // A truncated file is refused by line, and the site stays as it was.
    let (status, problem) = put("", "model/ifc", ifc[..ifc.len() / 2].to_vec()).await;
    assert_problem(status, &problem, 422, "invalid_ifc");
    assert_detail(&problem, "line ");
    let (_, session) = s.get(SESSION, &route(&id, "")).await;
    assert_eq!(session["site"]["obstacles"], upper["obstacles"]);
}

#[tokio::test]
async fn an_ifc_houses_rooms_are_zones_that_change_no_plan_unless_left_out() {
    let s = Server::start().await;
    let path = format!(
        "{}/../shared/ifc/AC20-FZK-Haus.ifc",
        env!("CARGO_MANIFEST_DIR")
    );
    let ifc = std::fs::read(path).unwrap();
    let (zoned, bare) = (s.create(json!({})).await, s.create(json!({})).await);
    let put = |id: &str, query: &str| {
        let (s, path, ifc) = (&s, format!("{}{query}", route(id, "/site")), ifc.clone());
        async move { s.put_raw(SITE, &path, "model/ifc", ifc).await }
    };
    let listed = |id: &str| {
        let (s, path) = (&s, route(id, "/obstacles"));
        async move {
            s.get(OBSTACLES, &path).await.1["obstacles"]
                .as_array()
                .unwrap()
                .clone()
        }
    };
    let (status, uploaded) = put(&zoned, "").await;
    assert_eq!(status, StatusCode::OK, "{uploaded}");
    assert_eq!(uploaded["obstacles"], 19 + 6);
    let obstacles = listed(&zoned).await;
    let rooms: Vec<&Value> = obstacles
        .iter()
        .filter(|o| o["ifc_class"] == "IfcSpace")
        .collect();
    assert_eq!(rooms.len(), 6);
    for r in &rooms {
        assert_eq!(
            (&r["kind"], &r["gain_rule"]),
            (&json!("zone"), &json!("above_prior"))
        );
        assert_eq!(
            (&r["mean"], &r["gain"], &r["room"]),
            (&json!(0.5), &json!(0.0), &Value::Null)
        );
    }
    assert!(rooms.iter().any(|r| r["name"] == "Küche 6"), "{rooms:?}");
    // The stair stands in the living room; its material, like the windows', is wood.
    let stair = obstacles
        .iter()
        .find(|o| o["ifc_class"] == "IfcStair")
        .unwrap();
    assert_eq!(
        (&stair["room"], &stair["material"]),
        (&json!("Wohnen 5"), &json!("Holz"))
    );
    assert_eq!(stair["gain_rule"], "mean");
    // Left out, the rooms are gone and still name where things stand.
    let (status, without) = put(&bare, "?spaces=false").await;
    assert_eq!(status, StatusCode::OK, "{without}");
    assert_eq!(without["obstacles"], 19);
    let elements = listed(&bare).await;
    assert!(elements.iter().all(|o| o["ifc_class"] != "IfcSpace"));
    let elsewhere: Vec<&Value> = obstacles
        .iter()
        .filter(|o| o["ifc_class"] != "IfcSpace")
        .collect();
    assert_eq!(elements.iter().collect::<Vec<_>>(), elsewhere);
    // From the kitchen to the bedroom: the same plan either way.
    let plan = json!({"start": [2.5, 2.0], "goal": [9.7, 7.0]});
    let (status, a) = s.post(PLANS, &route(&zoned, "/plans"), plan.clone()).await;
    assert_eq!(status, StatusCode::OK, "{a}");
    let (_, b) = s.post(PLANS, &route(&bare, "/plans"), plan).await;
    for field in ["path", "exposure", "risk"] {
        assert_eq!(a[field], b[field], "{field}");
    }
    for figure in [
        "length",
        "cost",
        "min_clearance",
        "mean_clearance",
        "expansions",
    ] {
        assert_eq!(a["metrics"][figure], b["metrics"][figure], "{figure}");
    }
    // A value that is not a boolean is refused.
    let (status, problem) = put(&bare, "?spaces=maybe").await;
    assert_problem(status, &problem, 400, "malformed_query");
}

#[tokio::test]
async fn ifc_files_are_read_leniently_and_refused_with_reasons() {
    let s = Server::start().await;
    let id = s.create(json!({})).await;
    let shared = |stem: &str| {
        let path = format!("{}/../shared/ifc/{stem}.ifc", env!("CARGO_MANIFEST_DIR"));
        std::fs::read_to_string(path).unwrap()
    };
    // A window style refers to a property set the file never defines: the
    // house is read, and the record is a warning naming its line.
    let duplex = shared("duplex_A_20110907").replacen("(#6412),(#6410", "(#9999990),(#6410", 1);
    let (status, uploaded) = s
        .put_raw(SITE, &route(&id, "/site"), "model/ifc", duplex.clone())
        .await;
    assert_eq!(status, StatusCode::OK, "{uploaded}");
    let warnings = uploaded["ifc"]["warnings"].as_array().unwrap();
    let style = warnings.iter().find(|w| w["entity"] == 6413).unwrap();
    assert_eq!(style["class"], "IfcWindowStyle");
    assert!(style["line"].as_u64().unwrap() > 1);
    assert!(style["reason"].as_str().unwrap().contains("#9999990"));
    // A file of faces alone: no building elements on any storey.
    let faces = "ISO-10303-21;\nHEADER;\nFILE_SCHEMA(('IFC4'));\nENDSEC;\nDATA;\n\
        #1=IFCCARTESIANPOINT((0.,0.,0.));\n#2=IFCCARTESIANPOINT((1.,0.,0.));\n\
        #3=IFCCARTESIANPOINT((0.,1.,0.));\n#4=IFCPOLYLOOP((#1,#2,#3));\n\
        #5=IFCFACEOUTERBOUND(#4,.T.);\n#6=IFCFACE((#5));\nENDSEC;\nEND-ISO-10303-21;\n";
    let (status, problem) = s
        .put_raw(SITE, &route(&id, "/site"), "model/ifc", faces)
        .await;
    assert_problem(status, &problem, 422, "invalid_ifc");
    assert_detail(&problem, "no building elements on any storey");
    // A storey asked of a file that has none.
    let (status, problem) = s
        .put_raw(
            SITE,
            &format!("{}?storey=Ground", route(&id, "/site")),
            "model/ifc",
            shared("bsi-wall-standard-case"),
        )
        .await;
    assert_problem(status, &problem, 422, "invalid_ifc");
    assert_detail(&problem, "the file has none");
    // Neither failure changed the site.
    let (_, session) = s.get(SESSION, &route(&id, "")).await;
    assert_eq!(session["site"]["obstacles"], uploaded["obstacles"]);
}
