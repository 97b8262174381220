//! The command line as a user runs it: the real binary, its output and exit codes.

use std::process::Command;

fn twinpath(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_twinpath"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const SITE: &str = "fixtures/work-zone.site.json";

/// `plan` on the work zone from the scenario's start to its goal, then `extra`.
fn plan(extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "plan",
        "--site",
        SITE,
        "--start",
        "7.8,11.25",
        "--goal",
        "11.86,11.66",
    ];
    args.extend(extra);
    twinpath(&args)
}

#[test]
fn demo_prints_every_scenario_with_its_baseline() {
    let (code, out, _) = twinpath(&["demo"]);
    assert_eq!(code, 0);
    for name in ["work zone", "MEP", "cement"] {
        assert!(out.contains(&format!("{name}: start")), "{out}");
    }
    assert_eq!(out.matches("A* baseline").count(), 3);
    let (code, json, _) = twinpath(&["demo", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 3);
    assert!(
        v[2]["rows"][1]["metrics"]["length"].as_f64().unwrap()
            > v[2]["rows"][0]["metrics"]["length"].as_f64().unwrap()
    );
}

fn json(out: &str) -> serde_json::Value {
    serde_json::from_str(out).expect("plan --json prints JSON")
}

#[test]
fn plan_json_has_the_contracts_fields_and_fuses_scores() {
    let (code, calm, err) = plan(&["--json"]);
    assert_eq!(code, 0, "{err}");
    let calm = json(&calm);
    let keys = [
        "length",
        "min_clearance",
        "mean_clearance",
        "cost",
        "expansions",
        "millis",
        "suboptimality_bound",
    ];
    for key in keys {
        assert!(calm["metrics"][key].is_number(), "metrics.{key}");
        assert!(
            calm["baseline"]["metrics"][key].is_number(),
            "baseline.metrics.{key}"
        );
    }
    assert_eq!(calm["metrics"]["suboptimality_bound"], 2.0);
    let path = calm["path"].as_array().unwrap();
    assert!((path[0][0].as_f64().unwrap() - 7.8).abs() < 0.05);
    let (code, busy, err) = plan(&["--json", "--scores", "ws-1=1.0", "--trust", "10"]);
    assert_eq!(code, 0, "{err}");
    let busy = json(&busy);
    let ws = &busy["obstacles"][0];
    assert_eq!(
        (ws["id"].as_str(), ws["alpha"].as_f64(), ws["beta"].as_f64()),
        (Some("ws-1"), Some(11.0), Some(1.0))
    );
    assert!(busy["metrics"]["length"].as_f64() > calm["metrics"]["length"].as_f64());
}

#[test]
fn plan_reports_exposure_and_applies_keepout_and_the_risk_budget() {
    let busy = ["--json", "--scores", "ws-1=1.0", "--trust", "10"];
    let (code, out, err) = plan(&busy);
    assert_eq!(code, 0, "{err}");
    let open = json(&out);
    let risk = open["risk"].as_f64().unwrap();
    let listed: f64 = open["exposure"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["exposure"].as_f64().unwrap())
        .sum();
    assert!(
        risk > 0.0 && (risk - listed).abs() < 1e-12,
        "{risk} vs {listed}"
    );
    assert!(open["baseline"]["risk"].is_number() && open["keepout"].as_array().unwrap().is_empty());
    // A keep-out of 0.3 m around the busy workstation: the robot's centre
    // stays that far plus its radius (0.15 m) from it.
    let (code, out, err) = plan(&[&busy[..], &["--keepout", "0.8,0.3"]].concat());
    assert_eq!(code, 0, "{err}");
    let kept = json(&out);
    assert_eq!(kept["keepout"], serde_json::json!(["ws-1"]));
    let ws = kept["exposure"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["id"] == "ws-1")
        .unwrap();
    assert!(ws["closest"].as_f64().unwrap() >= 0.45, "{ws}");
    // No route on this site carries no risk: a budget of 0 is refused.
    let (code, _, err) = plan(&[&busy[..], &["--max-risk", "0"]].concat());
    assert_eq!(code, 2);
    assert!(
        err.contains("route too dangerous") && err.contains("over the budget of 0.000"),
        "{err}"
    );
    let (code, out, _) = plan(&["--scores", "ws-1=1.0", "--keepout", "0.5,0.3"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("risk") && out.contains("exposed to") && out.contains("keep-out: ws-1"),
        "{out}"
    );
    let (code, _, err) = plan(&["--keepout", "0.8"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn plan_table_names_both_paths_and_options_apply() {
    let (code, out, _) = plan(&["--algorithm", "dijkstra"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("planned") && out.contains("A* baseline") && out.contains("ws-1"),
        "{out}"
    );
    // Four-connected shortest paths are longer: no diagonal steps.
    let length = |extra: &[&str]| {
        let mut args = vec!["--json"];
        args.extend(extra);
        json(&plan(&args).1)["baseline"]["metrics"]["length"]
            .as_f64()
            .unwrap()
    };
    assert!(length(&["--connectivity", "4"]) > length(&[]) + 0.3);
}

#[test]
fn bad_input_is_a_clear_error_and_exit_2() {
    let cases: [(&[&str], &str); 7] = [
        (&["--scores", "nope=1"], "no obstacle has id `nope`"),
        (&["--scores", "ws-1=1.5"], "score must be"),
        (&["--scores", "ws-1=0.5,ws-1=0.2"], "scored twice"),
        (&["--trust", "0"], "trust must be"),
        (&["--w1", "0.5"], "`w1` must be"),
        (&["--gamma", "-1"], "gamma must be"),
        (&["--influence-radius", "0"], "influence_radius must be"),
    ];
    for (extra, message) in cases {
        let (code, _, err) = plan(extra);
        assert_eq!(code, 2, "{extra:?}");
        assert!(err.contains(message), "{extra:?}: {err}");
    }
    let run = |site: &str, start: &str| {
        twinpath(&[
            "plan",
            "--site",
            site,
            "--start",
            start,
            "--goal",
            "11.86,11.66",
        ])
    };
    let (code, _, err) = run(SITE, "9.8,11.23");
    assert_eq!(code, 2);
    assert!(
        err.contains("start (9.8, 11.23) is inside an obstacle"),
        "{err}"
    );
    let (code, _, err) = run(SITE, "x,1");
    assert_eq!(code, 2);
    assert!(err.contains("not a finite number"), "{err}");
    let (code, _, err) = run("missing.json", "1,1");
    assert_eq!(code, 2);
    assert!(err.contains("reading missing.json"), "{err}");
}

/// `serve` as a container runs it: JSON logs, a health check that says so,
/// and a clean exit on SIGTERM.
#[test]
fn serve_logs_json_answers_healthcheck_and_stops_on_sigterm() {
    use std::io::{BufRead, BufReader};
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let url = format!("http://127.0.0.1:{port}");
    let mut server = Command::new(env!("CARGO_BIN_EXE_twinpath"))
        .args([
            "serve",
            "--bind",
            &format!("127.0.0.1:{port}"),
            "--api-keys",
            "topsecret",
        ])
        .env("TWINPATH_LOG_FORMAT", "json")
        .env("RUST_LOG", "info")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(server.stderr.take().unwrap()).lines();
    let first = lines.next().unwrap().unwrap();
    let record: serde_json::Value = serde_json::from_str(&first).expect("a JSON log line");
    assert_eq!(record["level"], "INFO");
    let healthy = (0..100).any(|_| {
        std::thread::sleep(std::time::Duration::from_millis(30));
        twinpath(&["healthcheck", "--url", &url]).0 == 0
    });
    assert!(healthy, "healthcheck never passed");
    // SIGTERM: graceful shutdown, exit status 0.
    let status = Command::new("kill")
        .args(["-TERM", &server.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    assert!(server.wait().unwrap().success());
    assert!(rest.iter().any(|l| l.contains("shut down")), "{rest:?}");
    assert!(
        !rest.iter().chain([&first]).any(|l| l.contains("topsecret")),
        "keys never logged"
    );
    // Nothing listens any more: unhealthy, exit 1.
    let (code, _, err) = twinpath(&["healthcheck", "--url", &url]);
    assert_eq!(code, 1);
    assert!(err.contains("unhealthy"), "{err}");
}

/// Text logs into a pipe (a file, `docker logs`, CI) carry no ANSI colour
/// codes: they are for a terminal only.
#[test]
fn text_logs_into_a_pipe_have_no_colour_codes() {
    use std::io::{BufRead, BufReader};
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let mut server = Command::new(env!("CARGO_BIN_EXE_twinpath"))
        .args(["serve", "--bind", &format!("127.0.0.1:{port}")])
        .env("TWINPATH_LOG_FORMAT", "text")
        .env("RUST_LOG", "info")
        .env_remove("NO_COLOR")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(server.stderr.take().unwrap()).lines();
    // The start-up lines: the memory-only warning and the listening address.
    let first: Vec<String> = lines.by_ref().take(2).map_while(Result::ok).collect();
    server.kill().unwrap();
    server.wait().unwrap();
    assert_eq!(first.len(), 2, "{first:?}");
    assert!(
        first
            .iter()
            .any(|l| l.contains("INFO") || l.contains("WARN")),
        "{first:?}"
    );
    for line in &first {
        assert!(!line.contains('\u{1b}'), "an escape code in {line:?}");
    }
}

#[test]
fn plan_reads_a_prompt_with_the_embedded_sensor() {
    let length = |prompt: &str| {
        let (code, out, err) = plan(&["--json", "--prompt", prompt]);
        assert_eq!(code, 0, "{err}");
        let v = json(&out);
        let ws = v["obstacles"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["id"] == "ws-1")
            .unwrap()["mean"]
            .as_f64()
            .unwrap();
        (v["metrics"]["length"].as_f64().unwrap(), ws)
    };
    let (calm, calm_mean) = length("The work zone is empty today");
    let (busy, busy_mean) = length("The work zone is busy today");
    assert!(
        busy_mean > 0.5 && calm_mean < 0.5,
        "{busy_mean} vs {calm_mean}"
    );
    assert!(busy > calm, "{busy} vs {calm}");
}

#[test]
fn convert_writes_geojson_that_plans_alike_and_a_nav2_map() {
    let dir = std::env::temp_dir().join(format!("twinpath-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let geo = dir.join("work-zone.geojson");
    let (code, _, err) = to_geojson(&geo);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&geo).unwrap()).unwrap();
    assert_eq!(doc["type"], "FeatureCollection");
    // The GeoJSON plans like the native site.
    assert!((plan_on(geo.to_str().unwrap()) - plan_on(SITE)).abs() < 1e-9);

    let (code, _, err) = twinpath(&[
        "convert",
        SITE,
        "--to",
        "nav2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let yaml = std::fs::read_to_string(dir.join("map.yaml")).unwrap();
    assert!(yaml.contains("image: map.pgm"), "{yaml}");
    let pgm = std::fs::read(dir.join("map.pgm")).unwrap();
    assert!(pgm.starts_with(b"P5\n# twinpath\n251 159\n255\n"));
    let (code, _, err) = twinpath(&["convert", SITE, "--to", "nav2"]);
    assert_eq!(code, 2);
    assert!(err.contains("--out"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn convert_reads_ifc() {
    let ifc = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/ifc/AC20-FZK-Haus.ifc"
    );
    let (code, out, err) = twinpath(&["convert", ifc, "--to", "geojson"]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(doc["features"].as_array().unwrap().len() >= 18);
}

#[test]
fn convert_warns_of_a_broken_ifc_record_and_refuses_a_truncated_file() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/ifc/AC20-FZK-Haus.ifc"
    ))
    .unwrap();
    let dir = std::env::temp_dir().join(format!("twinpath-cli-ifc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let broken = dir.join("broken.ifc");
    let end = text.rfind("ENDSEC;").unwrap();
    std::fs::write(
        &broken,
        format!(
            "{}#9999991=IFCLABEL(#777777);\n{}",
            &text[..end],
            &text[end..]
        ),
    )
    .unwrap();
    let (code, out, err) = twinpath(&["convert", broken.to_str().unwrap(), "--to", "geojson"]);
    assert_eq!(code, 0, "{err}");
    assert!(serde_json::from_str::<serde_json::Value>(&out).is_ok());
    let line = text[..end].lines().count() + 1;
    assert!(
        err.contains(&format!("line {line}, entity #9999991")) && err.contains("#777777"),
        "{err}"
    );
    let cut = dir.join("cut.ifc");
    std::fs::write(&cut, &text[..text.len() / 2]).unwrap();
    let (code, _, err) = twinpath(&["convert", cut.to_str().unwrap(), "--to", "geojson"]);
    assert_eq!(code, 2);
    assert!(err.contains("line ") && err.contains("truncated"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn convert_and_plan_cut_an_ifc_where_told() {
    let ifc = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/ifc/AC20-FZK-Haus.ifc"
    );
    let features = |extra: &[&str]| {
        let mut args = vec!["convert", ifc, "--to", "geojson"];
        args.extend_from_slice(extra);
        let (code, out, err) = twinpath(&args);
        assert_eq!(code, 0, "{extra:?}: {err}");
        let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
        let ids: std::collections::BTreeSet<String> = doc["features"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f["properties"]["id"].as_str().unwrap().to_string())
            .collect();
        ids
    };
    let ground = features(&[]);
    let upper = features(&["--storey", "Dachgeschoss"]);
    assert!(
        !upper.is_empty() && upper.is_disjoint(&ground),
        "another storey's elements"
    );
    // A band below the window sills leaves the windows out.
    let low = features(&["--band", "0.05,0.3"]);
    assert!(!low.is_empty() && low.len() < ground.len() && low.is_subset(&ground));
    // Its six rooms are zones, unless left out.
    let bare = features(&["--spaces", "false"]);
    assert!(bare.len() + 6 == ground.len() && bare.is_subset(&ground));
    let (code, _, err) = twinpath(&["convert", ifc, "--to", "geojson", "--spaces", "no"]);
    assert_eq!(code, 2);
    assert!(err.contains("--spaces"), "{err}");
    let (code, _, err) = twinpath(&["convert", ifc, "--to", "geojson", "--band", "1.8,0.05"]);
    assert_eq!(code, 2);
    assert!(err.contains("band"), "{err}");
    let (code, _, err) = twinpath(&[
        "plan", "--site", ifc, "--storey", "Keller", "--start", "1,1", "--goal", "2,2",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("no storey `Keller`"), "{err}");
}

#[test]
fn convert_to_native_reads_back_as_the_same_site() {
    let dir = std::env::temp_dir().join(format!("twinpath-cli-native-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let geo = dir.join("work-zone.geojson");
    let (code, _, err) = to_geojson(&geo);
    assert_eq!(code, 0, "{err}");
    let native = dir.join("again.json");
    let (code, _, err) = twinpath(&[
        "convert",
        geo.to_str().unwrap(),
        "--to",
        "native",
        "--out",
        native.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let doc = json(&std::fs::read_to_string(&native).unwrap());
    assert!(
        doc["resolution"].is_number() && doc["bounds"]["min"].is_array(),
        "{doc}"
    );
    assert!((plan_on(native.to_str().unwrap()) - plan_on(SITE)).abs() < 1e-9);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `convert` of the work zone to GeoJSON at `out`.
fn to_geojson(out: &std::path::Path) -> (i32, String, String) {
    twinpath(&[
        "convert",
        SITE,
        "--to",
        "geojson",
        "--out",
        out.to_str().unwrap(),
    ])
}

/// The cost of the work zone's plan on `site`.
fn plan_on(site: &str) -> f64 {
    let (code, out, err) = twinpath(&[
        "plan",
        "--site",
        site,
        "--start",
        "7.8,11.25",
        "--goal",
        "11.86,11.66",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    json(&out)["metrics"]["cost"].as_f64().unwrap()
}

#[test]
fn a_geojson_file_named_json_is_read_by_its_content() {
    let dir = std::env::temp_dir().join(format!("twinpath-cli-json-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let named = dir.join("work-zone.json");
    let (code, _, err) = to_geojson(&named);
    assert_eq!(code, 0, "{err}");
    assert!((plan_on(named.to_str().unwrap()) - plan_on(SITE)).abs() < 1e-9);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `serve` refuses to start, saying why, when its settings cannot mean what
/// they say: keys that name no key, CORS for every origin without keys, a
/// data directory it cannot write (named in the message).
#[test]
fn serve_refuses_settings_it_cannot_keep_and_says_which() {
    let serve = |args: &[&str], envs: &[(&str, &str)]| {
        let out = Command::new(env!("CARGO_BIN_EXE_twinpath"))
            .args(["serve", "--bind", "127.0.0.1:0"])
            .args(args)
            .envs(envs.iter().copied())
            .output()
            .expect("the binary runs");
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (ok, err) = serve(&[], &[("TWINPATH_API_KEYS", ",")]);
    assert!(!ok && err.contains("names no key"), "{err}");
    let (ok, err) = serve(&["--cors-origins", "*"], &[]);
    assert!(!ok && err.contains("without --api-keys"), "{err}");
    // A file where the directory should be: the message names the path.
    let file = std::env::temp_dir().join(format!("twinpath-not-a-dir-{}", std::process::id()));
    std::fs::write(&file, b"").unwrap();
    let (ok, err) = serve(&["--data-dir", file.to_str().unwrap()], &[]);
    std::fs::remove_file(&file).unwrap();
    assert!(!ok && err.contains(file.to_str().unwrap()), "{err}");
}
