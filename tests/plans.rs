//! Plans and the grids they are planned on: a site with no path, and the
//! grid and costmap exported as Nav2 maps.

mod common;

use common::{OBSERVATIONS, PLANS, Server, assert_problem, route};
use reqwest::{Method, StatusCode};
use serde_json::{Value, json};

#[tokio::test]
async fn a_site_cut_in_two_has_no_path() {
    let s = Server::start().await;
    let site = json!({"resolution": 0.1, "bounds": {"min": [0, 0], "max": [4, 3]},
        "obstacles": [{"id": "w", "family": "Walls", "footprint": {"type": "Rectangle", "center": [2, 1.5], "size": [0.1, 3.2]}}]});
    let id = s.session_with(site).await;
    let (status, problem) = s
        .post(
            PLANS,
            &route(&id, "/plans"),
            json!({"start": [0.5, 1.5], "goal": [3.5, 1.5]}),
        )
        .await;
    assert_problem(status, &problem, 422, "no_path");
}

#[tokio::test]
async fn nav2_maps_show_the_grid_top_row_first() {
    let (s, id) = Server::with_session_on("work-zone.site.json").await;
    let (status, headers, _) = s
        .send(
            Method::GET,
            "/v1/sessions/{id}/nav2/map.yaml",
            &route(&id, "/nav2/map.yaml"),
            None,
        )
        .await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(headers["content-type"], "application/yaml");
    let yaml: Value = serde_yaml::from_str(&s.text(&route(&id, "/nav2/map.yaml")).await).unwrap();
    assert_eq!(yaml["image"], "map.pgm");
    assert_eq!(yaml["mode"], "trinary");
    assert_eq!(yaml["resolution"], 0.05);
    let origin: Vec<f64> = serde_json::from_value(yaml["origin"].clone()).unwrap();
    let pgm = s.bytes(&route(&id, "/nav2/map.pgm")).await;
    let header = b"P5\n# twinpath\n251 159\n255\n";
    assert_eq!(&pgm[..header.len()], header);
    let pixels = &pgm[header.len()..];
    assert_eq!(pixels.len(), 251 * 159);
    // The pixel of a world point: column from the left, row from the top.
    let at = |img: &[u8], x: f64, y: f64| {
        let col = ((x - origin[0]) / 0.05).floor() as usize;
        let row = 158 - ((y - origin[1]) / 0.05).floor() as usize;
        img[row * 251 + col]
    };
    assert_eq!(at(pixels, 9.8, 11.23), 0, "the workstation is occupied");
    assert_eq!(at(pixels, 7.8, 11.25), 254, "the start is free");
    assert!(pixels.iter().all(|p| *p == 0 || *p == 254), "trinary");

    let calm = s.bytes(&route(&id, "/nav2/costmap.pgm")).await;
    s.post(
        OBSERVATIONS,
        &route(&id, "/observations"),
        json!({"scores": {"ws-1": 1.0}}),
    )
    .await;
    let busy = s.bytes(&route(&id, "/nav2/costmap.pgm")).await;
    let (calm, busy) = (&calm[header.len()..], &busy[header.len()..]);
    assert_eq!(at(busy, 9.8, 11.23), 254, "lethal inside");
    // The map shows the footprints; the costmap adds the robot radius.
    let count = |img: &[u8], v: u8| img.iter().filter(|p| **p == v).count();
    assert!(
        count(pixels, 0) < count(busy, 254),
        "{} vs {}",
        count(pixels, 0),
        count(busy, 254)
    );
    assert!(busy.iter().all(|p| *p <= 252 || *p == 254));
    // Beside the workstation the busy reading raises the cost.
    assert!(
        at(busy, 9.8, 10.6) > at(calm, 9.8, 10.6),
        "{} vs {}",
        at(busy, 9.8, 10.6),
        at(calm, 9.8, 10.6)
    );
}
