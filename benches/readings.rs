//! What a fused reading costs a session: resident bytes per score held by the
//! history, counted by a tracking global allocator, and the time to fuse a
//! reading that scores every obstacle, for sites of 100, 1,000 and 10,000
//! obstacles: its check (`check/N`: beliefs before and after worked out, the
//! compact form built), check and commit (`fuse/N`: the beliefs and the
//! field's gains updated), and those with the answer's JSON
//! (`fuse_and_answer/N`).
//!
//! `cargo bench --bench readings` (criterion for the times; `-- fuse/10000`
//! for one row). The byte counts are exact and printed before the timings.

use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion};
use serde_json::{Value, json};
use twinpath::belief::{Score, Trust};
use twinpath::site::SiteLimits;
use twinpath::store::{Reading, Session, Settings};

struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size(), Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LIVE.fetch_add(new_size, Ordering::Relaxed);
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// A square of `n` small crates (`n` a square), 0.8 m apart.
fn crates(n: usize) -> Value {
    let side = (n as f64).sqrt().round() as usize;
    let obstacles: Vec<Value> = (0..n)
        .map(|k| {
            let (x, y) = ((k % side) as f64, (k / side) as f64);
            json!({"id": format!("c{k}"), "family": "Crates", "kind": "solid",
                   "footprint": {"type": "Rectangle", "center": [1.0 + x * 0.8, 1.0 + y * 0.8], "size": [0.2, 0.2]}})
        })
        .collect();
    json!({"name": "crates", "resolution": 0.1, "robot_radius": 0.1, "obstacles": obstacles})
}

fn session(n: usize) -> Session {
    let site = twinpath::formats::native::from_value(crates(n), &SiteLimits::default())
        .expect("the crates site is valid");
    let mut s = Session::new(None, Settings::default());
    s.set_site(site, 0);
    s
}

/// A reading scoring all `n` obstacles, varied by `k`.
fn reading(n: usize, k: usize) -> Reading {
    let scores: BTreeMap<String, Score> = (0..n)
        .map(|j| {
            let s = ((j * 7 + k * 3) % 101) as f64 / 100.0;
            (format!("c{j}"), Score::new(s).unwrap())
        })
        .collect();
    Reading::direct(scores, Some(Trust::new(0.01).unwrap()), None)
}

/// Bytes the history holds per score after `count` readings of `n` scores:
/// what each fusion leaves allocated once the reading given (its map of ids,
/// the caller's) is consumed.
fn bytes_per_score(n: usize, count: usize) -> f64 {
    let mut s = session(n);
    // The first fusion also makes the field keep each obstacle's kernel:
    // the twin's, once, not the history's.
    s.observe(reading(n, count), 0).expect("fused");
    let mut held = 0isize;
    for k in 0..count {
        let before = LIVE.load(Ordering::Relaxed) as isize;
        let r = reading(n, k);
        s.observe(r, 1 + k as u64).expect("fused");
        held += LIVE.load(Ordering::Relaxed) as isize - before;
    }
    held as f64 / (count * n) as f64
}

/// Times `run` on a session of `n` crates, a fresh reading each time
/// (made untimed), retracting what it fused untimed so the history stays short.
fn timed(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    n: usize,
    run: impl Fn(&mut Session, Reading, u64) -> Option<u64>,
) {
    let mut s = session(n);
    // The first fusion makes the field keep each obstacle's kernel.
    s.observe(reading(n, 0), 0).expect("fused");
    let mut k = 0;
    g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
        b.iter_custom(|iters| {
            let mut spent = Duration::ZERO;
            for _ in 0..iters {
                let r = reading(n, k);
                k += 1;
                let t = Instant::now();
                let fused = run(&mut s, r, k as u64);
                spent += t.elapsed();
                if let Some(id) = fused {
                    s.retract(id, k as u64).expect("held");
                }
            }
            spent
        })
    });
}

fn fuse(c: &mut Criterion) {
    let configure = |g: &mut criterion::BenchmarkGroup<'_, _>| {
        g.sample_size(10)
            .warm_up_time(Duration::from_millis(500))
            .measurement_time(Duration::from_secs(3));
    };
    // The reading checked and its effect worked out (beliefs before and
    // after, the compact form), nothing changed.
    let mut g = c.benchmark_group("check");
    configure(&mut g);
    for n in [100, 1_000, 10_000] {
        timed(&mut g, n, |s, r, now| {
            std::hint::black_box(s.prepare(r, now).expect("checked"));
            None
        });
    }
    g.finish();
    // Checked and committed: the beliefs and the field's gains updated.
    let mut g = c.benchmark_group("fuse");
    configure(&mut g);
    for n in [100, 1_000, 10_000] {
        timed(&mut g, n, |s, r, now| {
            Some(s.observe(r, now).expect("fused").id)
        });
    }
    g.finish();
    // Fused and answered: the observation's JSON as the 201 sends it.
    let mut g = c.benchmark_group("fuse_and_answer");
    configure(&mut g);
    for n in [100, 1_000, 10_000] {
        timed(&mut g, n, |s, r, now| {
            let o = s.observe(r, now).expect("fused");
            std::hint::black_box(serde_json::to_string(&**o).expect("serialises"));
            Some(o.id)
        });
    }
    g.finish();
}

fn main() {
    println!("bytes held by the history per score (readings scoring every obstacle):");
    for (n, count) in [(100, 200), (1_000, 100), (10_000, 20)] {
        println!(
            "  {n:>6} obstacles, {count:>3} readings: {:>8.1} bytes/score",
            bytes_per_score(n, count)
        );
    }
    let mut c = Criterion::default().configure_from_args();
    fuse(&mut c);
    c.final_summary();
}
