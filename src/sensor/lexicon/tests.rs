use std::collections::BTreeMap;

use proptest::prelude::*;

use super::*;
use crate::sensor::ObstacleBrief;
use crate::site::ObstacleKind;

fn site() -> Vec<ObstacleBrief> {
    [
        ("wall-1", "Walls", "Basic Wall", ObstacleKind::Solid),
        (
            "ws-1",
            "Workstations",
            "Workstation cube",
            ObstacleKind::Solid,
        ),
        (
            "weld-1",
            "Welding-Station",
            "Welding station",
            ObstacleKind::Solid,
        ),
        ("cement-1", "Floor-Cement", "Cement bay", ObstacleKind::Zone),
        ("store-1", "Storage", "Storage unit", ObstacleKind::Solid),
    ]
    .iter()
    .map(|(id, family, name, kind)| ObstacleBrief {
        id: id.to_string(),
        family: family.to_string(),
        name: name.to_string(),
        kind: *kind,
        description: None,
        ifc_class: None,
        ..Default::default()
    })
    .collect()
}

/// Scores by short name: wall, ws, weld, cement, store.
fn scores(prompt: &str) -> BTreeMap<&'static str, f64> {
    let names = ["wall", "ws", "weld", "cement", "store"];
    Lexicon
        .assess(prompt, &site())
        .iter()
        .zip(names)
        .map(|(a, n)| (n, a.score))
        .collect()
}

fn base() -> BTreeMap<&'static str, f64> {
    scores("Go to the destination.")
}

#[test]
fn silence_gives_the_base_rates() {
    let b = base();
    assert!(b["weld"] > b["ws"] && b["ws"] > b["store"], "{b:?}");
    assert_eq!(scores("   "), b);
    assert_eq!(scores(""), b);
}

#[test]
fn negation_flips_the_cue_it_governs() {
    let busy = scores("The workstations are busy.");
    for calm in [
        "The workstations are not busy.",
        "The workstations aren't busy.",
        "Nobody is working at the workstations.",
        "No one is at the workstations.",
        "There are no workers at the workstations.",
        "The workstations are never busy at this hour.",
    ] {
        let s = scores(calm);
        assert!(s["ws"] < base()["ws"], "{calm}: {s:?}");
        assert!(s["ws"] < busy["ws"], "{calm}");
    }
    assert!(scores("The workstation is not empty.")["ws"] > base()["ws"]);
    assert!(scores("The welding station is not in use.")["weld"] < base()["weld"]);
    assert!(scores("The concrete isn't dry yet.")["cement"] > base()["cement"]);
    assert!(scores("The slab is not cured.")["cement"] > scores("The slab is cured.")["cement"]);
}

#[test]
fn time_decides_a_cure() {
    let ages = [
        "We poured the slab 20 minutes ago.",
        "We poured the slab two hours ago.",
        "We poured the slab yesterday.",
        "We poured the slab 3 days ago.",
        "We poured the slab a week ago.",
        "We poured the slab three weeks ago.",
        "We poured the slab two months ago.",
    ];
    let s: Vec<f64> = ages.iter().map(|p| scores(p)["cement"]).collect();
    assert!(s.windows(2).all(|w| w[0] >= w[1]), "{s:?}");
    assert!(s[0] > 0.6 && s[6] < 0.4, "{s:?}");
    assert!(scores("The slab has been curing for three weeks.")["cement"] < base()["cement"]);
    assert!(scores("The concrete was just poured.")["cement"] > 0.6);
    // An age says nothing to what does not cure.
    assert_eq!(
        scores("We poured the slab 20 minutes ago.")["store"],
        base()["store"]
    );
}

#[test]
fn a_remark_moves_only_what_it_is_about() {
    let s = scores("The welding station is busy.");
    let b = base();
    assert!(s["weld"] > b["weld"]);
    for other in ["wall", "ws", "cement", "store"] {
        assert_eq!(s[other], b[other], "{other}");
    }
    // By id, by name, by synonym.
    assert!(scores("ws-1 is crowded")["ws"] > 0.6);
    assert!(scores("The pallets are being moved by a forklift")["store"] > 0.6);
    assert!(scores("Sparks are flying from the welders")["weld"] > 0.8);
    // The whole site, then an exception.
    let s = scores("Everything is quiet except the welding station.");
    assert!(s["weld"] > b["weld"] && s["ws"] < b["ws"], "{s:?}");
    // Two statements about two things.
    let s = scores("No one is at the workstation, but the welding station is busy.");
    assert!(s["ws"] < b["ws"] && s["weld"] > b["weld"], "{s:?}");
    // A subject list whose verb comes later.
    let s = scores("The welders and the workstations are busy.");
    assert!(s["ws"] > b["ws"] && s["weld"] > b["weld"], "{s:?}");
}

#[test]
fn typos_read_as_the_word_meant() {
    assert_eq!(
        scores("The wrok zone is bussy today"),
        scores("The work zone is busy today")
    );
    assert_eq!(
        scores("The workstaton is emtpy"),
        scores("The workstation is empty")
    );
    assert_eq!(
        scores("the weldign station is idel"),
        scores("the welding station is idle")
    );
}

#[test]
fn tense_and_hedges_weaken() {
    let now = scores("The workstation is busy.")["ws"];
    let past = scores("The workstation was busy this morning.")["ws"];
    let maybe = scores("The workstation might be busy.")["ws"];
    let later = scores("The workstation will be busy tomorrow.")["ws"];
    let b = base()["ws"];
    for (name, s) in [("past", past), ("maybe", maybe), ("later", later)] {
        assert!(s > b && s < now, "{name}: {s} vs {now}");
    }
    assert!(scores("The workstation was busy yesterday but is empty now.")["ws"] < b);
}

#[test]
fn reasons_name_the_words_read() {
    let a = Lexicon.assess("We poured cement 40 minutes ago", &site());
    assert!(a[3].reason.contains("40 minutes ago"), "{}", a[3].reason);
    assert!(a[4].reason.starts_with("not mentioned"), "{}", a[4].reason);
}

#[test]
fn unknown_families_read_by_their_own_words() {
    let tank = vec![ObstacleBrief {
        id: "t1".into(),
        family: "Water-Tank".into(),
        name: "Tank".into(),
        kind: ObstacleKind::Solid,
        description: None,
        ifc_class: None,
        ..Default::default()
    }];
    let quiet = Lexicon.assess("Go.", &tank)[0].score;
    let busy = Lexicon.assess("The tanks are leaking", &tank)[0].score;
    assert!(busy > quiet, "{busy} vs {quiet}");
}

proptest! {
    #[test]
    fn any_text_reads_in_range(text in "\\PC{0,200}") {
        for a in Lexicon.assess(&text, &site()) {
            prop_assert!((0.0..=1.0).contains(&a.score), "{text:?}: {}", a.score);
        }
    }

    #[test]
    fn any_wordy_text_reads_in_range(words in prop::collection::vec(
        prop::sample::select(vec!["not", "busy", "empty", "the", "welding", "slab", "40", "minutes",
            "ago", "except", "nobody", ",", ".", "very", "and", "but", "was", "will", "no", "storage"]),
        0..40,
    )) {
        let text = words.join(" ");
        for a in Lexicon.assess(&text, &site()) {
            prop_assert!((0.0..=1.0).contains(&a.score), "{text:?}: {}", a.score);
        }
    }
}

/// What `prompt` reads as: the languages and the scores by short name, or
/// `None` when the lexicon reads it in none of its languages.
fn reading(
    prompt: &str,
    forced: Option<Language>,
) -> Option<(Vec<Language>, BTreeMap<&'static str, f64>)> {
    let names = ["wall", "ws", "weld", "cement", "store"];
    match Lexicon.understand(prompt, &site(), forced) {
        Understanding::Read {
            languages,
            assessments,
            ..
        } => Some((
            languages,
            assessments
                .iter()
                .zip(names)
                .map(|(a, n)| (n, a.score))
                .collect(),
        )),
        Understanding::Unreadable { .. } => None,
    }
}

fn read_in(language: Language, prompt: &str) -> BTreeMap<&'static str, f64> {
    let (languages, scores) =
        reading(prompt, None).unwrap_or_else(|| panic!("{prompt:?} not read"));
    assert_eq!(languages, [language], "{prompt:?}");
    scores
}

#[test]
fn each_language_negates_in_its_own_forms() {
    let b = base();
    for (language, busy, calm) in [
        (
            Language::Spanish,
            "Los soldadores están trabajando.",
            [
                "Los soldadores no están trabajando.",
                "Nadie está soldando.",
                "Los soldadores nunca trabajan a esta hora.",
                "No hay ningún soldador trabajando.",
            ],
        ),
        (
            Language::German,
            "Die Schweißer arbeiten.",
            [
                "Die Schweißer arbeiten nicht.",
                "Niemand schweißt.",
                "Die Schweißer arbeiten nie um diese Zeit.",
                "Kein Schweißer ist bei der Arbeit.",
            ],
        ),
    ] {
        let busy = read_in(language, busy)["weld"];
        assert!(busy > b["weld"], "{busy}");
        for p in calm {
            let s = read_in(language, p)["weld"];
            assert!(s < b["weld"] && s < busy, "{p}: {s}");
        }
    }
    assert!(read_in(Language::Spanish, "El piso no está seco.")["cement"] > base()["cement"]);
    assert!(read_in(Language::German, "Der Boden ist nicht trocken.")["cement"] > base()["cement"]);
}

#[test]
fn curing_ages_in_each_language() {
    for (language, ages) in [
        (
            Language::Spanish,
            [
                "Vaciamos la losa hace cuarenta minutos.",
                "Vaciamos la losa ayer.",
                "Vaciamos la losa hace una semana.",
                "La losa lleva tres semanas fraguando.",
            ],
        ),
        (
            Language::German,
            [
                "Der Estrich wurde vor einer Stunde gegossen.",
                "Der Estrich wurde gestern gegossen.",
                "Der Estrich wurde vor einer Woche gegossen.",
                "Der Estrich härtet seit drei Wochen aus.",
            ],
        ),
    ] {
        let s: Vec<f64> = ages
            .iter()
            .map(|p| read_in(language, p)["cement"])
            .collect();
        assert!(s.windows(2).all(|w| w[0] >= w[1]), "{language:?}: {s:?}");
        assert!(s[0] > 0.6 && s[3] < 0.4, "{language:?}: {s:?}");
    }
    assert!(read_in(Language::Spanish, "Concreto recién vaciado.")["cement"] > 0.6);
    assert!(read_in(Language::German, "Frisch gegossener Beton.")["cement"] > 0.6);
}

#[test]
fn accents_and_umlauts_are_optional() {
    for (with, without) in [
        (
            "La estación de soldadura está ocupada.",
            "La estacion de soldadura esta ocupada.",
        ),
        ("El almacén está vacío.", "El almacen esta vacio."),
        (
            "Der Schweißplatz ist belegt.",
            "Der Schweissplatz ist belegt.",
        ),
        ("Die Werkbänke sind leer.", "Die Werkbaenke sind leer."),
        ("Die Werkbänke sind leer.", "Die Werkbanke sind leer."),
    ] {
        assert_eq!(reading(with, None), reading(without, None), "{without}");
    }
}

#[test]
fn german_compounds_read_as_their_known_parts() {
    let b = base();
    assert!(
        read_in(
            Language::German,
            "Die Lagerkisten sind umgekippt, Öl läuft aus."
        )["store"]
            > b["store"]
    );
    assert!(read_in(Language::German, "Der Betonestrich ist nass.")["cement"] > b["cement"]);
    assert!(read_in(Language::German, "Die Schweißecke ist leer.")["weld"] < b["weld"]);
    // A site whose families are German compounds, read in English and German.
    let german: Vec<ObstacleBrief> = [
        ("s1", "Schweißplatz"),
        ("b1", "Betonboden"),
        ("l1", "Lagerregal"),
    ]
    .iter()
    .map(|(id, family)| ObstacleBrief {
        id: id.to_string(),
        family: family.to_string(),
        name: family.to_string(),
        kind: ObstacleKind::Solid,
        description: None,
        ifc_class: None,
        ..Default::default()
    })
    .collect();
    let scores =
        |p: &str| -> Vec<f64> { Lexicon.assess(p, &german).iter().map(|a| a.score).collect() };
    let quiet = scores("Go to the destination.");
    assert!(
        quiet[0] > quiet[2],
        "a welding place starts higher than storage: {quiet:?}"
    );
    for (p, k) in [
        ("The welding station is busy.", 0),
        ("Am Schweißplatz fliegen Funken.", 0),
        ("The concrete floor is wet.", 1),
        ("Der Betonboden ist frisch gegossen.", 1),
        ("The racks are being loaded by a forklift.", 2),
        ("Am Lagerregal wird gerade abgeladen.", 2),
    ] {
        let s = scores(p);
        assert!(s[k] > quiet[k], "{p}: {s:?}");
    }
}

#[test]
fn clauses_split_at_each_languages_conjunctions() {
    let b = base();
    for p in [
        "La estación de trabajo está vacía pero los soldadores están ocupados.",
        "La estación de trabajo está vacía aunque los soldadores están ocupados.",
        "La estación de trabajo está vacía mientras los soldadores están ocupados.",
        "Todo está tranquilo excepto la estación de soldadura.",
        "Der Arbeitsplatz ist leer, aber die Schweißer sind beschäftigt.",
        "Der Arbeitsplatz ist leer, während die Schweißer beschäftigt sind.",
        "Alles ist ruhig außer dem Schweißplatz.",
        "Nicht der Arbeitsplatz ist belegt, sondern der Schweißplatz ist belegt.",
    ] {
        let (_, s) = reading(p, None).unwrap();
        assert!(s["weld"] > b["weld"] && s["weld"] > s["ws"], "{p}: {s:?}");
    }
    // `außer Betrieb` is out of service, not an exception.
    assert!(read_in(Language::German, "Der Schweißplatz ist außer Betrieb.")["weld"] < b["weld"]);
}

#[test]
fn a_prompt_that_mixes_languages_reads_each_clause_in_its_own() {
    let b = base();
    for (p, in_order) in [
        (
            "The welding station is busy pero la mesa de trabajo está vacía",
            [Language::English, Language::Spanish],
        ),
        (
            "Der Schweißplatz ist belegt; the workstation is empty.",
            [Language::German, Language::English],
        ),
    ] {
        let (languages, s) = reading(p, None).unwrap();
        assert_eq!(languages, in_order, "{p}");
        assert!(s["weld"] > b["weld"] && s["ws"] < b["ws"], "{p}: {s:?}");
    }
}

#[test]
fn reasons_say_which_language_was_read() {
    for (p, language) in [
        ("The slab is wet.", "English"),
        ("La losa está mojada.", "Spanish"),
        ("Der Estrich ist nass.", "German"),
        (
            "The slab is wet, pero el almacén está vacío.",
            "English and Spanish",
        ),
    ] {
        for a in Lexicon.assess(p, &site()) {
            assert!(
                a.reason.ends_with(&format!("; read in {language}")),
                "{p}: {}",
                a.reason
            );
        }
    }
}

#[test]
fn a_prompt_in_no_language_it_reads_scores_nothing() {
    for p in [
        "Le poste de travail est très occupé aujourd'hui.",
        "La stazione di saldatura è occupata oggi, attenzione.",
        "Het lasstation is vandaag erg druk.",
        "Рабочая зона сегодня очень занята.",
        "工作区今天很忙，请注意安全。",
    ] {
        assert_eq!(reading(p, None), None, "{p}");
        assert!(Lexicon.assess(p, &site()).is_empty(), "{p}");
    }
    // Told the language, a prompt in another one reads as nothing too.
    assert_eq!(
        reading("The work zone is busy today.", Some(Language::German)),
        None
    );
    assert_eq!(
        reading("The work zone is busy today.", Some(Language::English)),
        reading("The work zone is busy today.", None)
    );
    // Told the language, every clause is read in it.
    let (languages, _) = reading(
        "The slab is wet, pero el almacén está vacío.",
        Some(Language::Spanish),
    )
    .unwrap();
    assert_eq!(languages, [Language::Spanish]);
}

#[test]
fn a_readable_prompt_skips_only_its_unreadable_clause() {
    let b = base();
    let (languages, s) = reading(
        "The welding station is busy. Le poste de travail est très occupé aujourd'hui.",
        None,
    )
    .unwrap();
    assert_eq!(languages, [Language::English]);
    assert!(s["weld"] > b["weld"]);
    assert_eq!(s["ws"], b["ws"], "the French clause moved nothing");
    let Understanding::Read { skipped, .. } = Lexicon.understand(
        "The welding station is busy. Le poste de travail est très occupé aujourd'hui.",
        &site(),
        None,
    ) else {
        panic!("read");
    };
    assert_eq!(skipped.len(), 1, "{skipped:?}");
}

/// Words of all three languages, for text that is partly readable.
const WORDS: [&str; 24] = [
    "busy",
    "not",
    "welding",
    "40",
    "minutes",
    "ago",
    "ocupado",
    "nadie",
    "hace",
    "vaciado",
    "pero",
    "excepto",
    "leer",
    "nicht",
    "vor",
    "einer",
    "Stunde",
    "Schweißplatz",
    "außer",
    "aber",
    "é",
    "ß",
    ",",
    ".",
];

proptest! {
    #[test]
    fn any_unicode_reads_in_range_or_not_at_all(text in any::<String>(), forced in prop::option::of(prop::sample::select(Language::ALL.to_vec()))) {
        match Lexicon.understand(&text, &site(), forced) {
            Understanding::Read { assessments, languages, .. } => {
                prop_assert_eq!(assessments.len(), site().len());
                prop_assert!(!languages.is_empty());
                for a in assessments {
                    prop_assert!((0.0..=1.0).contains(&a.score), "{:?}: {}", text, a.score);
                }
            }
            Understanding::Unreadable { forced: f } => prop_assert_eq!(f, forced),
        }
    }

    #[test]
    fn words_of_every_language_amid_any_unicode_read_in_range(
        parts in prop::collection::vec(prop_oneof![
            prop::sample::select(WORDS.to_vec()).prop_map(str::to_string),
            "\\PC{0,6}",
            any::<char>().prop_map(|c| c.to_string()),
        ], 0..30),
    ) {
        let text = parts.join(" ");
        for a in Lexicon.assess(&text, &site()) {
            prop_assert!((0.0..=1.0).contains(&a.score), "{:?}: {}", text, a.score);
        }
    }
}
