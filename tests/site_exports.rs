//! A site out and back in: GeoJSON export and upload (and plans drawn as
//! GeoJSON), and Nav2 map bundles uploaded zipped or as multipart.

mod common;

use common::{OBSERVATIONS, OBSTACLES, PLANS, SITE, Server, code, fixture, route, work_zone_plan};
use reqwest::{Method, StatusCode};
use serde_json::{Value, json};

/// `GET .../site` is native site JSON that `PUT` reads back as the same
/// site: the same summary (grid, blocked cells) and obstacles.
#[tokio::test]
async fn the_native_site_out_and_in_is_the_same_site() {
    let s = Server::start().await;
    let a = s.session_with(fixture("cement.site.json")).await;
    let (status, site) = s.get(SITE, &route(&a, "/site")).await;
    assert_eq!(status, StatusCode::OK);
    let given = fixture("cement.site.json")["obstacles"]
        .as_array()
        .unwrap()
        .len();
    assert_eq!(site["obstacles"].as_array().unwrap().len(), given);
    let (_, created) = s.post("/v1/sessions", "/v1/sessions", json!({})).await;
    let b = created["id"].as_str().unwrap().to_string();
    let (status, uploaded) = s
        .put_raw(
            SITE,
            &route(&b, "/site"),
            "application/json",
            site.to_string(),
        )
        .await;
    assert_eq!(status, StatusCode::OK, "{uploaded}");
    let (_, first) = s.get("/v1/sessions/{id}", &route(&a, "")).await;
    let (_, second) = s.get("/v1/sessions/{id}", &route(&b, "")).await;
    assert_eq!(first["site"], second["site"]);
    assert_eq!(
        s.get(SITE, &route(&b, "/site")).await.1,
        site,
        "and out again alike"
    );
    // A session with no site yet has none to give.
    let (_, created) = s.post("/v1/sessions", "/v1/sessions", json!({})).await;
    let empty = created["id"].as_str().unwrap();
    let (status, problem) = s.get(SITE, &route(empty, "/site")).await;
    assert_eq!((status, code(&problem)), (StatusCode::CONFLICT, "no_site"));
}

#[tokio::test]
async fn geojson_out_and_in_is_the_same_site_and_plans_draw_as_linestrings() {
    let s = Server::start().await;
    let a = s.session_with(fixture("work-zone.site.json")).await;
    let (status, headers, doc) = s
        .send(
            Method::GET,
            "/v1/sessions/{id}/site.geojson",
            &route(&a, "/site.geojson"),
            None,
        )
        .await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(headers["content-type"], "application/geo+json");
    assert_eq!(doc["features"].as_array().unwrap().len(), 15);
    assert_eq!(doc["features"][0]["properties"]["mean"], 0.5);

    // Back in, once by media type, once by `format` under a media type
    // that says nothing, and once by its content under such a type.
    let mut ids = Vec::new();
    for (media, query) in [
        ("application/geo+json", ""),
        ("text/plain", "?format=geojson"),
        ("application/octet-stream", ""),
    ] {
        let (_, created) = s.post("/v1/sessions", "/v1/sessions", json!({})).await;
        let b = created["id"].as_str().unwrap().to_string();
        let path = format!("{}{query}", route(&b, "/site"));
        let (status, uploaded) = s.put_raw(SITE, &path, media, doc.to_string()).await;
        assert_eq!(status, StatusCode::OK, "{uploaded}");
        ids.push(b);
    }
    let view = |v: Value| -> Vec<Value> {
        v["obstacles"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| json!([o["id"], o["family"], o["name"], o["kind"], o["base_gain"]]))
            .collect()
    };
    let original = view(s.get(OBSTACLES, &route(&a, "/obstacles")).await.1);
    let reference = s.bytes(&route(&a, "/costmap.png?layer=occupancy")).await;
    for b in &ids {
        assert_eq!(
            view(s.get(OBSTACLES, &route(b, "/obstacles")).await.1),
            original
        );
        // Rectangles come back as polygons: the same cells are blocked.
        assert!(
            s.bytes(&route(b, "/costmap.png?layer=occupancy")).await == reference,
            "the same occupancy"
        );
        let (_, pa) = s.post(PLANS, &route(&a, "/plans"), work_zone_plan()).await;
        let (_, pb) = s.post(PLANS, &route(b, "/plans"), work_zone_plan()).await;
        // The field agrees to the last bits only, so equal-cost paths may
        // break ties differently; their cost is the same.
        let cost = |v: &Value| v["metrics"]["cost"].as_f64().unwrap();
        assert!((cost(&pa) - cost(&pb)).abs() < 1e-9, "the same plan cost");
    }

    // A plan as GeoJSON: the plan, then the baseline, with their metrics.
    let res = s
        .client
        .post(format!("{}{}?format=geojson", s.base, route(&a, "/plans")))
        .json(&work_zone_plan())
        .send()
        .await
        .unwrap();
    let (status, headers, lines) = s.judge(Method::POST, PLANS, res).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(headers["content-type"], "application/geo+json");
    let (_, plain) = s.post(PLANS, &route(&a, "/plans"), work_zone_plan()).await;
    assert_eq!(
        lines["features"][0]["geometry"]["coordinates"],
        plain["path"]
    );
    assert_eq!(lines["features"][1]["properties"]["role"], "baseline");
    assert_eq!(
        lines["features"][1]["geometry"]["coordinates"],
        plain["baseline"]["path"]
    );

    // Faults name the feature; an unknown media type is a 415.
    let mut bad = doc.clone();
    bad["features"][3]["geometry"] = json!({"type": "LineString", "coordinates": [[0, 0], [1, 1]]});
    let (status, problem) = s
        .put_raw(
            SITE,
            &route(&a, "/site"),
            "application/geo+json",
            bad.to_string(),
        )
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::BAD_REQUEST, "malformed_json")
    );
    assert_eq!(problem["pointer"], "/features/3/geometry");
    let (status, problem) = s
        .put_raw(SITE, &route(&a, "/site"), "text/csv", "x,y")
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNSUPPORTED_MEDIA_TYPE, "unsupported_media_type")
    );
}

/// A zip of `files` (name, bytes), deflated.
fn zipped(files: &[(&str, &[u8])]) -> Vec<u8> {
    use std::io::Write;
    let mut out = std::io::Cursor::new(Vec::new());
    {
        let mut zip = zip::ZipWriter::new(&mut out);
        for (name, bytes) in files {
            zip.start_file(*name, zip::write::SimpleFileOptions::default())
                .unwrap();
            zip.write_all(bytes).unwrap();
        }
        zip.finish().unwrap();
    }
    out.into_inner()
}

#[tokio::test]
async fn a_nav2_map_out_and_in_is_the_same_map_alone_or_under_obstacles() {
    let s = Server::start().await;
    let a = s.session_with(fixture("work-zone.site.json")).await;
    let yaml = s.bytes(&route(&a, "/nav2/map.yaml")).await;
    let pgm = s.bytes(&route(&a, "/nav2/map.pgm")).await;
    let put = |id: String, media: String, body: Vec<u8>| {
        let (s, path) = (&s, route(&id, "/site"));
        async move { s.put_raw(SITE, &path, &media, body).await }
    };
    let new_session = || async {
        let (_, created) = s.post("/v1/sessions", "/v1/sessions", json!({})).await;
        created["id"].as_str().unwrap().to_string()
    };

    // Alone, zipped: the same map comes back out, and the robot plans on it.
    let b = new_session().await;
    let body = zipped(&[("maps/map.yaml", &yaml), ("maps/map.pgm", &pgm)]);
    let (status, uploaded) = put(b.clone(), "application/zip".into(), body).await;
    assert_eq!(status, StatusCode::OK, "{uploaded}");
    assert_eq!(uploaded["obstacles"], 0);
    assert!(
        s.bytes(&route(&b, "/nav2/map.pgm")).await == pgm,
        "the same map"
    );
    let (status, plan) = s.post(PLANS, &route(&b, "/plans"), work_zone_plan()).await;
    assert_eq!(status, StatusCode::OK, "{plan}");
    let (status, problem) = s
        .post(
            PLANS,
            &route(&b, "/plans"),
            json!({"start": [9.8, 11.23], "goal": [11.86, 11.66]}),
        )
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "start_blocked"),
        "the map's pixels block: {problem}"
    );

    // The same map alone over the session that had the obstacles: it says
    // which it dropped, and in words why, and their beliefs are gone.
    assert!(
        uploaded["dropped"].as_array().unwrap().is_empty(),
        "{uploaded}"
    );
    assert!(uploaded.get("warnings").is_none(), "{uploaded}");
    let ids: Vec<Value> = fixture("work-zone.site.json")["obstacles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["id"].clone())
        .collect();
    let body = zipped(&[("map.yaml", &yaml), ("map.pgm", &pgm)]);
    let (status, replaced) = put(a.clone(), "application/zip".into(), body).await;
    assert_eq!(status, StatusCode::OK, "{replaced}");
    assert_eq!(replaced["dropped"], json!(ids));
    let warning = replaced["warnings"][0].as_str().unwrap();
    assert!(
        warning.contains("15 obstacle(s)") && warning.contains("ws-1"),
        "{warning}"
    );
    assert!(warning.contains("no obstacles"), "{warning}");
    let (_, left) = s.get(OBSTACLES, &route(&a, "/obstacles")).await;
    assert!(left["obstacles"].as_array().unwrap().is_empty());

    // Under semantic obstacles, as multipart: the workstation has a belief,
    // the walls come from the map.
    let c = new_session().await;
    let mut site = fixture("work-zone.site.json");
    site["obstacles"] = json!([site["obstacles"][0].clone()]);
    site.as_object_mut().unwrap().remove("bounds");
    let boundary = "twinpath-test-boundary";
    let mut body = Vec::new();
    for (name, media, bytes) in [
        ("map", "application/yaml", yaml.clone()),
        ("image", "image/x-portable-graymap", pgm.clone()),
        ("site", "application/json", site.to_string().into_bytes()),
    ] {
        body.extend(
            format!(
                "--{boundary}\r\nContent-Disposition: form-data; name=\"{name}\"; filename=\"{name}\"\r\nContent-Type: {media}\r\n\r\n"
            )
            .into_bytes(),
        );
        body.extend(bytes);
        body.extend(b"\r\n");
    }
    body.extend(format!("--{boundary}--\r\n").into_bytes());
    let (status, uploaded) = put(
        c.clone(),
        format!("multipart/form-data; boundary={boundary}"),
        body,
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{uploaded}");
    assert_eq!(uploaded["obstacles"], 1);
    assert!(
        s.bytes(&route(&c, "/nav2/map.pgm")).await == pgm,
        "the same map under the obstacles"
    );
    let (_, observed) = s
        .post(
            OBSERVATIONS,
            &route(&c, "/observations"),
            json!({"scores": {"ws-1": 1.0}}),
        )
        .await;
    assert_eq!(observed["updates"][0]["obstacle"], "ws-1");

    // Faults: no image, a rotated map, an image that is not one.
    let rotated = String::from_utf8(yaml.clone())
        .unwrap()
        .replace(", 0.0]", ", 0.5]");
    for (files, expected) in [
        (vec![("map.yaml", yaml.clone())], "no image"),
        (
            vec![("map.yaml", rotated.into_bytes()), ("map.pgm", pgm.clone())],
            "yaw",
        ),
        (
            vec![("map.yaml", yaml.clone()), ("map.pgm", b"GIF89a".to_vec())],
            "neither PGM",
        ),
    ] {
        let files: Vec<(&str, &[u8])> = files.iter().map(|(n, b)| (*n, b.as_slice())).collect();
        let (status, problem) = put(c.clone(), "application/zip".into(), zipped(&files)).await;
        assert_eq!(
            (status, code(&problem)),
            (StatusCode::UNPROCESSABLE_ENTITY, "invalid_map")
        );
        assert!(
            problem["detail"].as_str().unwrap().contains(expected),
            "{problem}"
        );
    }
    // A multipart body that is not one, and a part the upload does not know.
    let media = format!("multipart/form-data; boundary={boundary}");
    let (status, problem) = put(c.clone(), media.clone(), b"garbage".to_vec()).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::BAD_REQUEST, "malformed_multipart")
    );
    let odd = format!(
        "--{boundary}\r\nContent-Disposition: form-data; name=\"extra\"\r\n\r\nx\r\n--{boundary}--\r\n"
    );
    let (status, problem) = put(c.clone(), media, odd.into_bytes()).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "invalid_map")
    );
    assert!(problem["detail"].as_str().unwrap().contains("extra"));
    assert_eq!(
        s.bytes(&route(&c, "/nav2/map.pgm")).await,
        pgm,
        "a failed upload changed nothing"
    );
}
