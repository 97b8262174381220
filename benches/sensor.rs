//! Criterion benchmarks of the sensors outside any model call: the embedded
//! lexicon on a 20-obstacle site, in each language it reads (the same eight
//! prompts in English, Spanish and German) and on prompts in languages it does
//! not read, against English in the same run; and the service's work around a
//! prompt on the work-zone fixture (obstacle briefs, building a model's request,
//! reading its answer, the lexicon's cross-check, fusing it into the session
//! and updating the field).

use std::hint::black_box;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use twinpath::formats::native;
use twinpath::sensor::groups::{Groups, MAX_GROUPS};
use twinpath::sensor::llm::{Llm, LlmConfig};
use twinpath::sensor::{Lexicon, ObstacleBrief, SensorKind, SensorReading, answer, cross_check};
use twinpath::site::{ObstacleKind, SiteLimits};
use twinpath::store::{Reading, Session, Settings};

const PROMPTS: [&str; 8] = [
    "The work zone is busy today; proceed to your destination.",
    "The works zone is empty, but we poured cement 40 minutes ago, go to the destination",
    "Nobody is at the workstations, but the welders are busy near storage rack 3.",
    "Everything is quiet except the welding station, which is still sparking.",
    "The slab was poured three weeks ago and is fully cured; the storage is closed.",
    "Workzone is undergoing electrical conduits installation according to the schedule.",
    "The wrok zone is bussy today, be carefull near the pallets.",
    "Forklifts are unloading pallets at the storage area, keep clear of it.",
];

/// The English prompts in Spanish.
const SPANISH: [&str; 8] = [
    "La zona de trabajo está ocupada hoy; dirígete a tu destino.",
    "La zona de obras está vacía, pero vertimos cemento hace 40 minutos, ve al destino",
    "No hay nadie en las estaciones de trabajo, pero los soldadores están ocupados cerca del estante 3.",
    "Todo está tranquilo excepto la estación de soldadura, que sigue echando chispas.",
    "La losa se vació hace tres semanas y está totalmente curada; el almacén está cerrado.",
    "En la zona de trabajo se están instalando conductos eléctricos según el cronograma.",
    "La zona de trabajo esta muy ocupada hoy, cuidado cerca de las tarimas.",
    "Los montacargas están descargando tarimas en el almacén, mantente alejado.",
];

/// The English prompts in German.
const GERMAN: [&str; 8] = [
    "Im Arbeitsbereich ist heute viel los; fahre zu deinem Ziel.",
    "Der Arbeitsbereich ist leer, aber wir haben vor 40 Minuten Zement gegossen, fahre zum Ziel",
    "An den Arbeitsplätzen ist niemand, aber die Schweißer sind beim Regal 3 beschäftigt.",
    "Alles ist ruhig außer dem Schweißplatz, dort fliegen noch Funken.",
    "Der Estrich wurde vor drei Wochen gegossen und ist vollständig ausgehärtet; das Lager ist geschlossen.",
    "Im Arbeitsbereich werden laut Zeitplan Elektroleitungen verlegt.",
    "Im Arbeitsbereich ist heute sehr viel los, Vorsicht bei den Paletten.",
    "Gabelstapler laden Paletten im Lagerbereich ab, Abstand halten.",
];

/// Prompts in languages the lexicon does not read: each scores nothing.
const UNREAD: [&str; 8] = [
    "La zone de travail est très occupée aujourd'hui.",
    "La zona di lavoro è vuota, ma abbiamo gettato il cemento quaranta minuti fa.",
    "Het werkgebied is vandaag erg druk.",
    "Рабочая зона сегодня очень занята.",
    "Personne n'est aux postes de travail, mais les soudeurs sont occupés.",
    "Tutto è tranquillo tranne la stazione di saldatura.",
    "De vloer is drie weken geleden gestort.",
    "工作区今天很忙。",
];

fn twenty() -> Vec<ObstacleBrief> {
    let kinds = [
        ("Walls", "Basic Wall"),
        ("Workstations", "Workstation cube"),
        ("Welding-Station", "Welding station"),
        ("Floor-Cement", "Cement bay"),
        ("Storage", "Storage rack"),
    ];
    (0..20)
        .map(|i| {
            let (family, name) = kinds[i % kinds.len()];
            ObstacleBrief {
                id: format!("o-{i}"),
                family: family.into(),
                name: format!("{name} {}", i / kinds.len() + 1),
                kind: ObstacleKind::Solid,
                description: None,
                ifc_class: None,
                ..Default::default()
            }
        })
        .collect()
}

fn lexicon(c: &mut Criterion) {
    let site = twenty();
    let mut g = c.benchmark_group("sensor");
    g.throughput(Throughput::Elements(PROMPTS.len() as u64));
    for (name, prompts) in [
        ("lexicon_8_prompts_20_obstacles", &PROMPTS),
        ("lexicon_es_8_prompts_20_obstacles", &SPANISH),
        ("lexicon_de_8_prompts_20_obstacles", &GERMAN),
        ("lexicon_unread_8_prompts_20_obstacles", &UNREAD),
    ] {
        // Every prompt reads as the bench says it does, or the figure measures
        // something else.
        let read = prompts
            .iter()
            .filter(|p| !Lexicon.assess(p, &site).is_empty())
            .count();
        let expected = if prompts == &UNREAD { 0 } else { prompts.len() };
        assert_eq!(read, expected, "{name}");
        g.bench_function(name, |b| {
            b.iter(|| {
                for p in prompts {
                    black_box(Lexicon.assess(p, &site));
                }
            })
        });
    }
    g.finish();
}

fn session() -> Session {
    let text = include_str!("../fixtures/work-zone.site.json");
    let site = native::parse(text, &SiteLimits::default()).unwrap();
    let mut s = Session::new(None, Settings::default());
    s.set_site(site, 0);
    s
}

/// What a model answers about every obstacle of the work zone.
fn answer_text(s: &Session) -> String {
    let mut m = serde_json::Map::new();
    for o in s.twin().unwrap().site().obstacles() {
        m.insert(
            o.id.clone(),
            serde_json::json!({"danger": 0.8, "reason": "the work zone is busy"}),
        );
    }
    serde_json::Value::Object(m).to_string()
}

/// The handler's steps once the model has answered.
fn fuse_answer(s: &mut Session, text: &str) {
    let briefs = ObstacleBrief::all(s.twin().unwrap().site());
    let m = answer::read(text, &briefs, &Groups::of(&briefs, MAX_GROUPS)).unwrap();
    let read = SensorReading {
        scores: m.scores,
        reasons: m.reasons,
        ignored: m.ignored,
        ..Default::default()
    };
    let reading = Reading::prompt("busy".into(), SensorKind::Llm, read, &briefs, None, None);
    black_box(s.observe(reading, 0).unwrap());
}

fn overhead(c: &mut Criterion) {
    let base = session();
    let text = answer_text(&base);
    let mut g = c.benchmark_group("prompt_overhead");
    // A fresh, unshared twin per iteration: fusing into a twin that a plan
    // still holds would copy it first, which is measured apart below.
    let fresh = || {
        let mut s = Session::new(None, Settings::default());
        s.set_twin(base.twin().unwrap().as_ref().clone(), 0);
        s
    };
    g.bench_function("llm_answer_parse_fuse_field_work_zone", |b| {
        b.iter_batched_ref(fresh, |s| fuse_answer(s, &text), BatchSize::PerIteration)
    });
    g.bench_function("lexicon_read_fuse_field_work_zone", |b| {
        b.iter_batched_ref(
            fresh,
            |s| {
                let briefs = ObstacleBrief::all(s.twin().unwrap().site());
                let mut read = SensorReading::default();
                for (o, a) in briefs.iter().zip(Lexicon.assess(PROMPTS[0], &briefs)) {
                    read.scores.insert(o.id.clone(), a.score);
                }
                let reading = Reading::prompt(
                    "busy".into(),
                    SensorKind::Lexicon,
                    read,
                    &briefs,
                    None,
                    None,
                );
                black_box(s.observe(reading, 0).unwrap());
            },
            BatchSize::PerIteration,
        )
    });
    g.bench_function("llm_answer_into_a_shared_twin_work_zone", |b| {
        b.iter_batched_ref(
            || base.clone(),
            |s| fuse_answer(s, &text),
            BatchSize::PerIteration,
        )
    });
    let briefs = ObstacleBrief::all(base.twin().unwrap().site());
    let groups = Groups::of(&briefs, MAX_GROUPS);
    let scores = answer::read(&text, &briefs, &groups).unwrap().scores;
    g.bench_function("llm_cross_check_work_zone", |b| {
        b.iter(|| black_box(cross_check::cross_check(PROMPTS[0], &briefs, &scores, None)))
    });
    let llm = Llm::new(LlmConfig::new("http://127.0.0.1:9/v1", "bench")).unwrap();
    g.bench_function("llm_request_body_work_zone", |b| {
        b.iter(|| black_box(llm.request(PROMPTS[1], &briefs)))
    });
    g.finish();
}

criterion_group!(benches, lexicon, overhead);
criterion_main!(benches);
