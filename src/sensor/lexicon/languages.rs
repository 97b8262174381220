//! The languages the lexicon reads, and the one table that registers them:
//! [`Language`] names each, [`Language::table`] gives its
//! [`LanguageTable`]. Adding a language is a file of its own that fills a
//! [`LanguageTable`] (as `english.rs` does), its `mod` line in the lexicon's
//! `mod.rs`, and here a variant, an arm in each `match` and a larger
//! [`Language::COUNT`]; the reader has no branch on a language.
//!
//! This module imports every language's table; no language, and nothing the
//! languages import, imports it back.

use super::table::LanguageTable;
use super::{english, german, spanish};

/// A language the lexicon reads, by its ISO 639-1 code.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub enum Language {
    /// English (`en`).
    #[serde(rename = "en")]
    English,
    /// Spanish (`es`).
    #[serde(rename = "es")]
    Spanish,
    /// German (`de`).
    #[serde(rename = "de")]
    German,
}

impl Language {
    /// Every language read, in the order ties are broken (English first: the
    /// language the lexicon was first written in).
    pub const ALL: [Language; Language::COUNT] =
        [Language::English, Language::Spanish, Language::German];

    /// How many languages the lexicon reads: the length of every per-language
    /// array, indexed by [`Language::index`].
    pub const COUNT: usize = 3;

    /// The ISO 639-1 code.
    pub const fn code(self) -> &'static str {
        match self {
            Language::English => "en",
            Language::Spanish => "es",
            Language::German => "de",
        }
    }

    /// The ISO 639-3 code, as a general language identifier (whatlang)
    /// names the language.
    pub(super) const fn identifier_code(self) -> &'static str {
        match self {
            Language::English => "eng",
            Language::Spanish => "spa",
            Language::German => "deu",
        }
    }

    /// The English name, for reasons.
    pub const fn name(self) -> &'static str {
        match self {
            Language::English => "English",
            Language::Spanish => "Spanish",
            Language::German => "German",
        }
    }

    /// Its place in [`Language::ALL`], to index per-language arrays.
    pub(super) const fn index(self) -> usize {
        self as usize
    }

    /// The table that teaches the lexicon this language.
    pub(super) fn table(self) -> &'static LanguageTable {
        match self {
            Language::English => &english::TABLE,
            Language::Spanish => &spanish::TABLE,
            Language::German => &german::TABLE,
        }
    }
}

#[cfg(test)]
mod tests {
    use std::borrow::Cow;

    use super::*;

    #[test]
    fn folding_drops_accents_and_applies_the_languages_folds() {
        let es = Language::Spanish.table();
        let de = Language::German.table();
        assert_eq!(es.fold("estación"), "estacion");
        assert_eq!(es.fold("estacion"), "estacion");
        assert_eq!(es.fold("año"), "ano");
        assert_eq!(de.fold("schweißplatz"), de.fold("schweissplatz"));
        assert_eq!(de.fold("für"), de.fold("fuer"));
        assert_eq!(de.fold("werkbänke"), "werkbanke");
        assert_eq!(de.fold("boeden"), de.fold("böden"));
        assert_eq!(
            de.fold("feuer"),
            "feuer",
            "a vowel before `ue`: not an umlaut"
        );
        assert_eq!(de.fold("bauen"), "bauen");
        assert!(matches!(
            Language::English.table().fold("busy"),
            Cow::Borrowed(_)
        ));
    }

    #[test]
    fn contractions_spell_out() {
        let en = Language::English.table();
        let spelled = |w: &str| {
            let mut out = Vec::new();
            en.expand(w, &mut out);
            out
        };
        assert_eq!(spelled("isn't"), ["is", "not"]);
        assert_eq!(spelled("won't"), ["will", "not"]);
        assert_eq!(spelled("it's"), ["it", "is"]);
        assert_eq!(spelled("tom's"), ["tom"]);
        assert_eq!(spelled("they're"), ["they", "are"]);
        let mut out = Vec::new();
        Language::German.table().expand("geht's", &mut out);
        assert_eq!(out, ["geht"]);
    }

    #[test]
    fn singulars() {
        for (p, s) in [
            ("pallets", "pallet"),
            ("boxes", "box"),
            ("benches", "bench"),
            ("glass", "glass"),
            ("status", "status"),
            ("walls", "wall"),
            ("gas", "gas"),
        ] {
            assert_eq!(Language::English.table().singular(p), s, "{p}");
        }
    }

    #[test]
    fn codes_parse_through_serde() {
        for l in Language::ALL {
            let json = format!("\"{}\"", l.code());
            assert_eq!(serde_json::from_str::<Language>(&json).unwrap(), l);
            assert_eq!(Language::ALL[l.index()], l);
            let identified = whatlang::Lang::from_code(l.identifier_code());
            assert_eq!(identified.map(|w| w.code()), Some(l.identifier_code()));
        }
        assert!(serde_json::from_str::<Language>("\"fr\"").is_err());
    }
}
