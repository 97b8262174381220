use std::collections::BTreeMap;

use proptest::prelude::*;

use super::*;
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
