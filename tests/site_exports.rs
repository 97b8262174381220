//! A site out and back in: native JSON export (beliefs included) and
//! upload, GeoJSON export and upload (and plans drawn as GeoJSON), and Nav2
//! map bundles uploaded zipped or as multipart.

mod common;

use common::{
    OBSERVATIONS, OBSTACLES, PLANS, SITE, Server, assert_detail, assert_problem, code, fixture,
    route, work_zone_plan, zipped,
};
use reqwest::{Method, StatusCode};
use serde_json::{Value, json};

/// `GET .../site` is native site JSON that `PUT` reads back as the same
/// site: the same summary (grid, blocked cells) and obstacles.
#[tokio::test]
async fn the_native_site_out_and_in_is_the_same_site() {
    let (s, a) = Server::with_session_on("cement.site.json").await;
    let (status, site) = s.get(SITE, &route(&a, "/site")).await;
    assert_eq!(status, StatusCode::OK);
    let given = fixture("cement.site.json")["obstacles"]
        .as_array()
        .unwrap()
        .len();
    assert_eq!(site["obstacles"].as_array().unwrap().len(), given);
    let (b, _) = s
        .create_uploading(json!({}), "application/json", site.to_string())
        .await;
    let (_, first) = s.get("/v1/sessions/{id}", &route(&a, "")).await;
    let (_, second) = s.get("/v1/sessions/{id}", &route(&b, "")).await;
    assert_eq!(first["site"], second["site"]);
    assert_eq!(
        s.get(SITE, &route(&b, "/site")).await.1,
        site,
        "and out again alike"
    );
    // A session with no site yet has none to give.
    let empty = s.create(json!({})).await;
    let (status, problem) = s.get(SITE, &route(&empty, "/site")).await;
    assert_problem(status, &problem, 409, "no_site");
}

#[tokio::test]
async fn geojson_out_and_in_is_the_same_site_and_plans_draw_as_linestrings() {
    let (s, a) = Server::with_session_on("work-zone.site.json").await;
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
        let b = s.create(json!({})).await;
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
    let geojson = format!("{}?format=geojson", route(&a, "/plans"));
    let (status, headers, lines) = s
        .send(Method::POST, PLANS, &geojson, Some(work_zone_plan()))
        .await;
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
    assert_problem(status, &problem, 400, "malformed_json");
    assert_eq!(problem["pointer"], "/features/3/geometry");
    let (status, problem) = s
        .put_raw(SITE, &route(&a, "/site"), "text/csv", "x,y")
        .await;
    assert_problem(status, &problem, 415, "unsupported_media_type");
}

#[tokio::test]
async fn a_nav2_map_out_and_in_is_the_same_map_alone_or_under_obstacles() {
    let (s, a) = Server::with_session_on("work-zone.site.json").await;
    let yaml = s.bytes(&route(&a, "/nav2/map.yaml")).await;
    let pgm = s.bytes(&route(&a, "/nav2/map.pgm")).await;
    let put = |id: String, media: String, body: Vec<u8>| {
        let (s, path) = (&s, route(&id, "/site"));
        async move { s.put_raw(SITE, &path, &media, body).await }
    };
    let new_session = || async { s.create(json!({})).await };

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
    // Native JSON has no base map: such a site is not exported as it.
    let (status, _, problem) = s.send(Method::GET, SITE, &route(&b, "/site"), None).await;
    assert_problem(status, &problem, 409, "not_exportable");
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
        assert_problem(status, &problem, 422, "invalid_map");
        assert!(
            problem["detail"].as_str().unwrap().contains(expected),
            "{problem}"
        );
    }
    // A multipart body that is not one, and a part the upload does not know.
    let media = format!("multipart/form-data; boundary={boundary}");
    let (status, problem) = put(c.clone(), media.clone(), b"garbage".to_vec()).await;
    assert_problem(status, &problem, 400, "malformed_multipart");
    let odd = format!(
        "--{boundary}\r\nContent-Disposition: form-data; name=\"extra\"\r\n\r\nx\r\n--{boundary}--\r\n"
    );
    let (status, problem) = put(c.clone(), media, odd.into_bytes()).await;
    assert_problem(status, &problem, 422, "invalid_map");
    assert_detail(&problem, "extra");
    assert_eq!(
        s.bytes(&route(&c, "/nav2/map.pgm")).await,
        pgm,
        "a failed upload changed nothing"
    );
}

#[tokio::test]
async fn a_site_exported_as_native_json_uploads_again_as_it_was() {
    let (s, a) = Server::with_session_on("work-zone.site.json").await;
    // Beliefs moved away from the prior, unevenly.
    let (status, _) = s
        .post(
            OBSERVATIONS,
            &route(&a, "/observations"),
            json!({"scores": {"ws-1": 1.0, "wall-4": 0.2}, "trust": 3}),
        )
        .await;
    assert_eq!(status, StatusCode::CREATED);
    let (status, headers, doc) = s.send(Method::GET, SITE, &route(&a, "/site"), None).await;
    assert_eq!(status, StatusCode::OK, "{doc}");
    assert_eq!(headers["content-type"], "application/json");
    // Uploaded to a session whose own prior differs: the document's priors win.
    let prior = json!({"settings": {"prior": {"alpha": 4, "beta": 1}}});
    let (b, _) = s
        .create_uploading(prior, "application/json", doc.to_string())
        .await;
    let (_, before) = s.get(OBSTACLES, &route(&a, "/obstacles")).await;
    let (_, after) = s.get(OBSTACLES, &route(&b, "/obstacles")).await;
    assert_eq!(after, before, "the same obstacles with the same beliefs");
    let moved = before["obstacles"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == "ws-1")
        .unwrap();
    assert!(moved["mean"].as_f64().unwrap() > 0.7, "{moved}");
    assert!(
        s.bytes(&route(&a, "/costmap.png?layer=combined")).await
            == s.bytes(&route(&b, "/costmap.png?layer=combined")).await,
        "the same cost field"
    );
    let plan = json!({"start": [7.8, 11.25], "goal": [11.86, 11.66], "baseline": true});
    let (_, pa) = s.post(PLANS, &route(&a, "/plans"), plan.clone()).await;
    let (_, pb) = s.post(PLANS, &route(&b, "/plans"), plan).await;
    assert_eq!(pa["path"], pb["path"]);
    assert_eq!(pa["metrics"]["cost"], pb["metrics"]["cost"]);
    // And out again, the same document.
    let (_, _, again) = s.send(Method::GET, SITE, &route(&b, "/site"), None).await;
    assert_eq!(again, doc);
}

#[tokio::test]
async fn a_georeferenced_ifc_exports_longitude_and_latitude() {
    let s = Server::start().await;
    let id = s.create(json!({})).await;
    let shared = |stem: &str| {
        let path = format!("{}/../shared/ifc/{stem}.ifc", env!("CARGO_MANIFEST_DIR"));
        std::fs::read_to_string(path).unwrap()
    };
    let get = |query: &'static str| {
        let (s, path) = (&s, route(&id, &format!("/site.geojson{query}")));
        async move {
            s.send(Method::GET, "/v1/sessions/{id}/site.geojson", &path, None)
                .await
        }
    };
    let positions = |doc: &Value| -> Vec<[f64; 2]> {
        fn walk(v: &Value, out: &mut Vec<[f64; 2]>) {
            match v.as_array() {
                Some(a) if a.first().is_some_and(Value::is_number) => {
                    out.push([a[0].as_f64().unwrap(), a[1].as_f64().unwrap()])
                }
                Some(a) => a.iter().for_each(|x| walk(x, out)),
                None => {}
            }
        }
        let mut out = Vec::new();
        for f in doc["features"].as_array().unwrap() {
            walk(&f["geometry"]["coordinates"], &mut out);
        }
        out
    };
    // FZK-Haus: its IfcSite stands at 49°6'1.566" N, 8°26'11.5404" E.
    let (status, uploaded) = s
        .put_raw(
            SITE,
            &route(&id, "/site"),
            "model/ifc",
            shared("AC20-FZK-Haus"),
        )
        .await;
    assert_eq!(status, StatusCode::OK, "{uploaded}");
    let (status, _, local) = get("").await;
    assert_eq!(status, StatusCode::OK);
    let (status, _, wgs84) = get("?crs=wgs84").await;
    assert_eq!(status, StatusCode::OK, "{wgs84}");
    let (lat0, lon0): (f64, f64) = (
        49.0 + 6.0 / 60.0 + 1.566 / 3600.0,
        8.0 + 26.0 / 60.0 + 11.5404 / 3600.0,
    );
    let (metres, degrees) = (positions(&local), positions(&wgs84));
    assert_eq!(metres.len(), degrees.len());
    // Each position, turned back into metres east and north of the origin
    // on a sphere of the mean radius, is where the local export puts it,
    // turned by the model's true north (to the sphere's approximation: 0.5%
    // of 12 m).
    let (_, _, native) = s.send(Method::GET, SITE, &route(&id, "/site"), None).await;
    let north = &native["georeference"]["true_north"];
    let (nx, ny) = (north[0].as_f64().unwrap(), north[1].as_f64().unwrap());
    let len = nx.hypot(ny);
    let (nx, ny) = (nx / len, ny / len);
    assert!(nx.abs() > 0.1, "FZK-Haus is not drawn north up");
    let r = 6_371_000.0_f64;
    for (m, d) in metres.iter().zip(&degrees) {
        let east = (d[0] - lon0).to_radians() * r * lat0.to_radians().cos();
        let north = (d[1] - lat0).to_radians() * r;
        let (want_east, want_north) = (m[0] * ny - m[1] * nx, m[0] * nx + m[1] * ny);
        assert!(
            (east - want_east).abs() < 0.06 && (north - want_north).abs() < 0.06,
            "{m:?} → {d:?}"
        );
    }
    let bbox = wgs84["bbox"].as_array().unwrap();
    assert!((bbox[0].as_f64().unwrap() - lon0).abs() < 1e-3, "{bbox:?}");
    assert!(wgs84.get("resolution").is_none());
    // The native export carries the georeference, so the site uploads again
    // georeferenced.
    assert_eq!(native["georeference"]["type"], "reference_point");
    // A map conversion (ETRS89 / UTM 32N) wins over the reference point.
    let fzk = shared("AC20-FZK-Haus");
    let end = fzk.rfind("ENDSEC;").unwrap();
    let utm = format!(
        "{}#9999990=IFCPROJECTEDCRS('EPSG:25832',$,$,$,$,$,$);\n\
         #9999991=IFCMAPCONVERSION(#100,#9999990,500000.,5540000.,0.,0.,1.,1.);\n{}",
        &fzk[..end],
        &fzk[end..]
    );
    let (status, _) = s
        .put_raw(SITE, &route(&id, "/site"), "model/ifc", utm)
        .await;
    assert_eq!(status, StatusCode::OK);
    let (_, _, wgs84) = get("?crs=wgs84").await;
    let degrees = positions(&wgs84);
    // The local x axis runs north on the map: site (x, y) is 9° E plus
    // −y metres east and 50° N plus x metres north, near enough.
    for (m, d) in metres.iter().zip(&degrees) {
        let east = (d[0] - 9.0).to_radians() * r * 50.0_f64.to_radians().cos();
        assert!((east + m[1]).abs() < 0.5, "{m:?} → {d:?}");
        assert!((d[1] - 50.0).abs() < 0.05, "{d:?}");
    }
    // A site that is not georeferenced has no WGS 84 export.
    let plain = s.session_with(fixture("work-zone.site.json")).await;
    let (status, _, problem) = s
        .send(
            Method::GET,
            "/v1/sessions/{id}/site.geojson",
            &route(&plain, "/site.geojson?crs=wgs84"),
            None,
        )
        .await;
    assert_problem(status, &problem, 409, "not_exportable");
}
