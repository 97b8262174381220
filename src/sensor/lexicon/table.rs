//! The shape of the tables that teach the lexicon one language
//! ([`LanguageTable`]): its words and what they mean, how its clauses join,
//! how its words inflect, contract and compound, and how it says how long
//! ago; and how a table folds, singularises and spells out a word.
//!
//! Each language fills one in a file of its own (`english.rs`, `spanish.rs`,
//! `german.rs`) and `languages.rs` lists them; the reader has no branch on a
//! language. Words are compared folded: lower case, accents dropped (Unicode
//! NFD without its combining marks, so `estación` and `estacion` are one
//! word) and the language's own letter folds applied (German `ß` → `ss`,
//! `ä`/`ae` → `a`).
//!
//! This module imports only the meanings a table's words carry
//! ([`super::meaning`]); no language and nothing that reads one.

use std::borrow::Cow;

use unicode_normalization::UnicodeNormalization;
use unicode_normalization::char::is_combining_mark;

use super::meaning::Meaning;

/// A second, in days: the unit of [`TimeWords::units`].
pub const SECOND: f64 = MINUTE / 60.0;
/// A minute, in days.
pub const MINUTE: f64 = 1.0 / 1440.0;
/// An hour, in days.
pub const HOUR: f64 = 1.0 / 24.0;
/// A week, in days.
pub const WEEK: f64 = 7.0;
/// A month, in days, as a site counts one (30).
pub const MONTH: f64 = 30.0;
/// A year, in days (365).
pub const YEAR: f64 = 365.0;

/// Everything the lexicon knows of one language. Wordings are written as a
/// person would (accents and all) and folded when the vocabulary is built.
pub struct LanguageTable {
    /// `|`-separated wordings (a wording may be several words) and what they
    /// mean, in order.
    pub entries: &'static [(&'static str, &'static [Meaning])],
    /// Words with no meaning here, known so that typo correction leaves them
    /// be: articles, prepositions, navigation words, time words.
    pub neutral: &'static str,
    /// Wordings that start a new statement within a sentence (`and`, `pero`, `aber`).
    pub joins: &'static [&'static str],
    /// Wordings that start an exception: the opposite of the clause before
    /// (`except`, `excepto`, `außer`).
    pub exceptions: &'static [&'static str],
    /// Letter sequences folded after accents are dropped, in order.
    pub folds: &'static [(&'static str, &'static str)],
    /// Spellings of accented letters folded where they follow a consonant or
    /// start the word (German `fuer` for `für`, but not `Feuer` or `bauen`).
    pub digraphs: &'static [(&'static str, &'static str)],
    /// Unlisted inflections: a suffix and what may replace it to reach a listed
    /// word (`crowding` → `crowded`, `ocupadas` → `ocupado`), stems of three
    /// letters or more.
    pub inflections: &'static [(&'static str, &'static [&'static str])],
    /// How a plural is made singular to match an obstacle's own words.
    pub plurals: Plurals,
    /// Contracted forms spelled out (`isn't` → `is not`).
    pub contractions: Contractions,
    /// How the language says how long ago.
    pub time: TimeWords,
    /// Whether a negation may follow the verb it turns (German `arbeiten
    /// nicht`): one that governs nothing after it turns the cues before it.
    pub negation_after: bool,
    /// Linking letters allowed between the parts of a compound word (German
    /// `Arbeit-s-platz`); `None` for a language that writes its compounds
    /// apart.
    pub compound_links: Option<&'static [&'static str]>,
}

/// Plural to singular, near enough to match a word to an obstacle's words.
pub struct Plurals {
    /// Words this long or shorter are left alone.
    pub max_kept: usize,
    /// Endings that are not plurals (`glass`, `status`).
    pub keep: &'static [&'static str],
    /// Endings and how many letters of each to drop, first match wins.
    pub strip: &'static [(&'static str, usize)],
}

/// Contractions, spelled out.
#[derive(Clone, Copy)]
pub struct Contractions {
    /// Whole words and their spelled-out words.
    pub whole: &'static [(&'static str, &'static [&'static str])],
    /// A negative suffix and the word it stands for (`n't` → `not`).
    pub negative: Option<(&'static str, &'static str)>,
    /// What follows an apostrophe and the word it stands for (`'re` → `are`).
    pub clitics: &'static [(&'static str, &'static str)],
    /// A clitic that is a verb after these words only, else a possessive
    /// (`it's` is `it is`, `Tom's` is Tom's).
    pub verb_clitic: Option<(&'static str, &'static str, &'static [&'static str])>,
}

/// How a language says how long ago something happened.
pub struct TimeWords {
    /// Units: word, days, plural (a plural with no number counts a few).
    pub units: &'static [(&'static str, f64, bool)],
    /// Number words and their values.
    pub numbers: &'static [(&'static str, f64)],
    /// Articles that count one on their own but leave a following number be
    /// (`a few`, `a couple`, `einer halben`), with their value alone.
    pub articles: &'static [(&'static str, f64)],
    /// Words between a number and its unit that are skipped (`a couple of hours`).
    pub of: &'static [&'static str],
    /// The word that joins the parts of a number written as one word
    /// (German `fünfundzwanzig`).
    pub number_joiner: Option<&'static str>,
    /// Words after the unit that make it an age (`ago`, `old`, `alt`).
    pub after: &'static [&'static str],
    /// Words before the quantity that make it an age (`hace`, `vor`, `seit`).
    pub before: &'static [&'static str],
    /// Words before the quantity that make it a duration only with a number
    /// (`for two days`).
    pub during: &'static [&'static str],
    /// Words that may stand between a `before` word and the quantity
    /// (`vor etwa einer Stunde`, `hace unos minutos`).
    pub approximate: &'static [&'static str],
    /// Wordings that date an event without a number, and their age in days
    /// (`just`, `yesterday`, `recién`, `frisch`), tried in order at each word.
    pub phrases: &'static [(&'static str, f64)],
}

impl Contractions {
    /// A language that writes no contractions the lexicon needs spelled out
    /// (its apostrophes still end a word: `geht's` is `geht`).
    pub const NONE: Contractions = Contractions {
        whole: &[],
        negative: None,
        clitics: &[],
        verb_clitic: None,
    };
}

impl LanguageTable {
    /// `word` folded as this language compares words: lower case as given,
    /// accents dropped, the language's folds applied. Borrowed when nothing
    /// changes (every ASCII word of a language without folds).
    pub fn fold<'a>(&self, word: &'a str) -> Cow<'a, str> {
        let plain = if word.is_ascii() {
            Cow::Borrowed(word)
        } else {
            Cow::Owned(
                word.nfd()
                    .filter(|c| !is_combining_mark(*c))
                    .collect::<String>(),
            )
        };
        let mut out = plain;
        for (from, to) in self.folds {
            if out.contains(from) {
                out = Cow::Owned(out.replace(from, to));
            }
        }
        for (from, to) in self.digraphs {
            if out.contains(from) {
                out = Cow::Owned(fold_digraph(&out, from, to));
            }
        }
        out
    }

    /// The singular of a noun by this language's plurals.
    pub fn singular<'a>(&self, word: &'a str) -> &'a str {
        let p = &self.plurals;
        if word.len() <= p.max_kept || p.keep.iter().any(|k| word.ends_with(k)) {
            return word;
        }
        for (suffix, drop) in p.strip {
            if word.ends_with(suffix) {
                return &word[..word.len() - drop];
            }
        }
        word
    }

    /// Pushes `word` with its contraction spelled out.
    pub fn expand(&self, word: &str, out: &mut Vec<String>) {
        let c = &self.contractions;
        if !word.contains('\'') && c.whole.is_empty() && c.negative.is_none() {
            out.push(word.to_string());
            return;
        }
        if let Some((_, words)) = c.whole.iter().find(|(w, _)| *w == word) {
            out.extend(words.iter().map(|w| w.to_string()));
        } else if let Some((base, not)) = c
            .negative
            .and_then(|(suffix, not)| Some((word.strip_suffix(suffix)?, not)))
        {
            out.push(base.to_string());
            out.push(not.to_string());
        } else if let Some((base, tail)) = word.split_once('\'') {
            out.push(base.to_string());
            if let Some((_, w)) = c.clitics.iter().find(|(t, _)| *t == tail) {
                out.push(w.to_string());
            } else if let Some((_, w, _)) = c
                .verb_clitic
                .filter(|(t, _, bases)| *t == tail && bases.contains(&base))
            {
                out.push(w.to_string());
            }
        } else {
            out.push(word.to_string());
        }
    }
}

/// `word` with `from` replaced by `to` wherever it starts the word or follows
/// a consonant.
fn fold_digraph(word: &str, from: &str, to: &str) -> String {
    let mut out = String::with_capacity(word.len());
    let mut rest = word;
    while let Some(at) = rest.find(from) {
        let before = out.chars().chain(rest[..at].chars()).last();
        out.push_str(&rest[..at]);
        let after_vowel = before.is_some_and(|c| "aeiouy".contains(c));
        out.push_str(if after_vowel { from } else { to });
        rest = &rest[at + from.len()..];
    }
    out.push_str(rest);
    out
}
