//! Uploads whose bytes would cost far more than they weigh are refused
//! before the work: a zip's entries inflating past their total cap (the
//! entries a map does not use never inflated), a map image declaring more
//! pixels than the site may have cells (from its header, before decoding),
//! a map YAML nested too deep (before it is parsed), and site JSON nested
//! too deep.

mod common;

use common::{SITE, Server, assert_detail, code, route};
use reqwest::StatusCode;
use serde_json::{Value, json};

/// A zip of `files` (name, bytes), deflated.
fn zipped(files: &[(&str, &[u8])]) -> Vec<u8> {
    use std::io::Write;
    let mut out = std::io::Cursor::new(Vec::new());
    {
        let mut zip = zip::ZipWriter::new(&mut out);
        let deflated = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .large_file(true);
        for (name, bytes) in files {
            zip.start_file(*name, deflated).unwrap();
            zip.write_all(bytes).unwrap();
        }
        zip.finish().unwrap();
    }
    out.into_inner()
}

fn yaml(image: &str) -> Vec<u8> {
    format!("image: {image}\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\n").into_bytes()
}

/// A free `w` × `h` binary PGM.
fn pgm(w: usize, h: usize) -> Vec<u8> {
    let mut out = format!("P5\n{w} {h}\n255\n").into_bytes();
    out.extend(std::iter::repeat_n(254u8, w * h));
    out
}

/// A PNG of 8-bit grey declaring `w` × `h` pixels in its IHDR, and holding
/// one empty IDAT: a few dozen bytes.
fn declared_png(w: u32, h: u32) -> Vec<u8> {
    fn chunk(out: &mut Vec<u8>, kind: &[u8], data: &[u8]) {
        out.extend((data.len() as u32).to_be_bytes());
        let mut crc = crc32fast::Hasher::new();
        crc.update(kind);
        crc.update(data);
        out.extend(kind);
        out.extend(data);
        out.extend(crc.finalize().to_be_bytes());
    }
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend(w.to_be_bytes());
    ihdr.extend(h.to_be_bytes());
    ihdr.extend([8, 0, 0, 0, 0]);
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(
        &mut out,
        b"IDAT",
        &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01],
    );
    chunk(&mut out, b"IEND", &[]);
    out
}

async fn session(s: &Server) -> String {
    let (status, created) = s.post("/v1/sessions", "/v1/sessions", json!({})).await;
    assert_eq!(status, StatusCode::CREATED);
    created["id"].as_str().unwrap().to_string()
}

async fn put_zip(s: &Server, body: Vec<u8>) -> (StatusCode, Value) {
    let id = session(s).await;
    s.put_raw(SITE, &route(&id, "/site"), "application/zip", body)
        .await
}

#[tokio::test]
async fn a_zip_inflates_at_most_its_cap_in_all_and_unused_entries_not_at_all() {
    let (yaml, image) = (yaml("map.pgm"), pgm(40, 30));
    let used = (yaml.len() + image.len()) as u64;
    // Beside the map, an entry the map does not use: 64 MiB of zeros.
    let junk = vec![0u8; 64 << 20];
    let body = zipped(&[
        ("map.yaml", &yaml),
        ("map.pgm", &image),
        ("junk.bin", &junk),
    ]);

    let at = Server::with(|c| c.max_inflated_bytes = used).await;
    let (status, uploaded) = put_zip(&at, body.clone()).await;
    assert_eq!(status, StatusCode::OK, "at the cap: {uploaded}");

    let past = Server::with(|c| c.max_inflated_bytes = used - 1).await;
    let (status, problem) = put_zip(&past, body).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::PAYLOAD_TOO_LARGE, "payload_too_large"),
        "one byte past it: {problem}"
    );
    assert_detail(&problem, "in all");
}

#[tokio::test]
async fn map_images_are_held_to_the_site_cells_from_their_headers() {
    let s = Server::with(|c| c.max_cells = 1200).await;
    // At the limit: 40 × 30 = 1,200 pixels.
    let (status, uploaded) = put_zip(
        &s,
        zipped(&[("map.yaml", &yaml("map.pgm")), ("map.pgm", &pgm(40, 30))]),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{uploaded}");
    // One row past it.
    let (status, problem) = put_zip(
        &s,
        zipped(&[("map.yaml", &yaml("map.pgm")), ("map.pgm", &pgm(40, 31))]),
    )
    .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "grid_too_large"),
        "{problem}"
    );
    // Headers declaring 100000 × 100000 (10^10 pixels) in a few bytes: an
    // allocation of the raster would abort the process, so an answer at all
    // says it was refused from the header.
    for (name, image) in [
        ("map.pgm", b"P5\n100000 100000\n255\n\xfe\xfe".to_vec()),
        ("map.png", declared_png(100_000, 100_000)),
    ] {
        let (status, problem) =
            put_zip(&s, zipped(&[("map.yaml", &yaml(name)), (name, &image)])).await;
        assert_eq!(
            (status, code(&problem)),
            (StatusCode::UNPROCESSABLE_ENTITY, "grid_too_large"),
            "{name}: {problem}"
        );
        assert_detail(&problem, "100000 x 100000");
    }
}

#[tokio::test]
async fn a_map_yaml_nested_100000_deep_is_refused_before_parsing() {
    let s = Server::start().await;
    let n = 100_000;
    let deep = format!(
        "image: map.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nextra: {}{}\n",
        "[".repeat(n),
        "]".repeat(n)
    );
    let body = zipped(&[("map.yaml", deep.as_bytes()), ("map.pgm", &pgm(4, 4))]);
    assert!(body.len() < 2048, "a small zip: {} bytes", body.len());
    let (status, problem) = put_zip(&s, body).await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::UNPROCESSABLE_ENTITY, "invalid_map"),
        "{problem}"
    );
    assert_detail(&problem, "100000 levels deep");
    // At the limit of 16 levels a map YAML still reads; at 17 it does not.
    for (levels, expected) in [(16, StatusCode::OK), (17, StatusCode::UNPROCESSABLE_ENTITY)] {
        let nested = format!(
            "image: map.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nextra: {}{}\n",
            "[".repeat(levels),
            "]".repeat(levels)
        );
        let (status, answer) = put_zip(
            &s,
            zipped(&[("map.yaml", nested.as_bytes()), ("map.pgm", &pgm(4, 4))]),
        )
        .await;
        assert_eq!(status, expected, "{levels} levels: {answer}");
    }
}

#[tokio::test]
async fn site_json_nested_deep_is_refused_as_malformed() {
    let s = Server::start().await;
    let id = session(&s).await;
    let n = 1_000_000;
    let deep = format!("{{\"obstacles\": {}{}}}", "[".repeat(n), "]".repeat(n));
    let (status, problem) = s
        .put_raw(SITE, &route(&id, "/site"), "application/json", deep)
        .await;
    assert_eq!(
        (status, code(&problem)),
        (StatusCode::BAD_REQUEST, "malformed_json"),
        "{problem}"
    );
}
