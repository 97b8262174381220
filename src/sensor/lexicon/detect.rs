//! Which language a prompt is written in, and each of its clauses: the one
//! whose tables know most of its words. A prompt whose words its best
//! language knows too few of (typos count half) is in no language the lexicon
//! reads unless a general language identifier (whatlang's trigram profiles of
//! some 70 languages) names that language for it: the tables know the words
//! of a construction site, not every word of English, and a sentence of
//! ordinary words is still English. A longer clause that neither knows is
//! skipped.
//!
//! The prompt is split at its own language's joins; a clause whose words
//! another language knows clearly better is read in that language and split
//! again at that language's joins, so a prompt may mix languages clause by
//! clause ("The welding station is busy, pero las mesas están vacías").
//! An obstacle's own words and ids belong to the site, not to a language, and
//! are not counted.

use super::clauses::split;
use super::forms;
use super::languages::Language;
use super::text::{Clause, Join, RawClause, RawToken, raw_tokens};
use super::vocabulary::{correct, vocabulary};

/// Share of the words its language must know for a prompt to be read.
const READABLE: f64 = 0.5;
/// Share of a clause's words its language must know, as listed, for the
/// clause to be read in a prompt that is in another language: a shared word
/// or two (`la zona` in Italian) is not Spanish.
const READABLE_AMID_OTHERS: f64 = 0.75;
/// What a typo of a known word counts for, of a known word.
const TYPO: f64 = 0.5;
/// How many more of a clause's words another language must know for the
/// clause to be read in it.
const SWITCH: f64 = 2.0;
/// Clauses this long or longer are skipped when unreadable; a shorter one is
/// read in the language around it.
const SKIPPABLE: usize = 3;

/// Which languages know a word as written (lower case), by
/// [`Language::index`], or `None` for a word of the site's own (a family or
/// name word, an id), which belongs to no language. [`known_by`] for a site
/// with no words of its own.
pub type KnownBy<'a> = dyn Fn(&str) -> Option<[bool; Language::COUNT]> + 'a;

/// A prompt's clauses with the languages they read in.
#[derive(Debug, Clone, PartialEq)]
pub struct Detected {
    /// The prompt's language (for a prompt with no words, English).
    pub language: Language,
    /// Each clause and the language it is read in, in order.
    pub clauses: Vec<(Clause, Language)>,
    /// Clauses in no language the lexicon reads, as written: skipped.
    pub skipped: Vec<String>,
}

/// A prompt the lexicon cannot read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unreadable {
    /// The language it was told to read it in, if any.
    pub forced: Option<Language>,
    /// The language that knew most of its words, and the share it knew.
    pub best: (Language, f64),
}

/// Counts words by the languages that know them.
struct WordCounter<'k, 'a> {
    known_by: &'k KnownBy<'a>,
}

impl WordCounter<'_, '_> {
    /// How many of `words` each language knows.
    fn count<'w>(&self, words: impl Iterator<Item = &'w str>) -> Counted<'w> {
        let mut counted = Counted {
            words: Vec::new(),
            known_by: Vec::new(),
            known: [0.0; Language::COUNT],
        };
        for w in words {
            let Some(k) = (self.known_by)(w) else {
                continue;
            };
            counted.words.push(w);
            counted.known_by.push(k);
            for l in Language::ALL {
                if k[l.index()] {
                    counted.known[l.index()] += 1.0;
                }
            }
        }
        counted
    }
}

/// Which languages know `word` (lower case, as written), by
/// [`Language::index`].
pub fn known_by(word: &str) -> [bool; Language::COUNT] {
    Language::ALL.map(|l| knows(l, word))
}

/// How many of some words (not the site's own) each language knows.
struct Counted<'w> {
    /// The words counted, in order.
    words: Vec<&'w str>,
    /// Which languages know each word.
    known_by: Vec<[bool; Language::COUNT]>,
    /// How many of the words each language knows, by [`Language::index`].
    known: [f64; Language::COUNT],
}

impl Counted<'_> {
    /// How many of the words `other` knows that `language` does not.
    fn only(&self, other: Language, language: Language) -> f64 {
        let (o, l) = (other.index(), language.index());
        self.known_by.iter().filter(|k| k[o] && !k[l]).count() as f64
    }

    /// The language that knows most of the words; ties go to the first in
    /// [`Language::ALL`].
    fn best(&self) -> Language {
        let mut best = Language::English;
        for l in Language::ALL {
            if self.known[l.index()] > self.known[best.index()] {
                best = l;
            }
        }
        best
    }

    /// The share of the words `language` knows as listed; 1 for no words.
    fn exact(&self, language: Language) -> f64 {
        match self.words.len() {
            0 => 1.0,
            n => self.known[language.index()] / n as f64,
        }
    }

    /// The share of the words `language` knows, typos counted half; 1 for no
    /// words.
    fn share(&self, language: Language) -> f64 {
        let n = self.words.len() as f64;
        let exact = self.known[language.index()];
        if n == 0.0 {
            return 1.0;
        }
        if exact >= READABLE * n {
            return exact / n;
        }
        // Typos only where they could decide: each costs a scan of the words.
        let typos = self
            .words
            .iter()
            .filter(|w| !knows(language, w) && is_typo(language, w))
            .count();
        (exact + TYPO * typos as f64) / n
    }
}

/// Whether `language` knows `word` (lower case, as written): listed, an
/// inflection of a listed word, a compound of listed words; every part of a
/// contraction.
fn knows(language: Language, word: &str) -> bool {
    let table = language.table();
    let vocab = vocabulary(language);
    let known = |p: &str| {
        let f = table.fold(p);
        vocab.known.contains(f.as_ref())
            || forms::inflected(&f, table, vocab).is_some()
            || forms::compound(&f, table, vocab, &|_| false).is_some()
    };
    if !word.contains('\'') {
        return known(word);
    }
    let mut parts = Vec::new();
    table.expand(word, &mut parts);
    parts.iter().all(|p| known(p))
}

/// What a general language identifier says of a text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Identified {
    /// One of the languages the lexicon reads.
    Read(Language),
    /// Another language, and the identifier is sure of it.
    Foreign,
    /// It cannot tell.
    Unsure,
}

/// What a general language identifier says `text` is written in.
fn identify(text: &str) -> Identified {
    let Some(info) = whatlang::detect(text) else {
        return Identified::Unsure;
    };
    let code = info.lang().code();
    let read = Language::ALL
        .into_iter()
        .find(|l| l.identifier_code() == code);
    match read {
        Some(l) => Identified::Read(l),
        None if info.is_reliable() => Identified::Foreign,
        None => Identified::Unsure,
    }
}

/// Whether words `c` of `text` cannot be read in `language`: too few of
/// them known, and the identifier names another language or, unsure, there
/// are enough words to tell (it is sure of Chinese, written without spaces,
/// however few the words). Typos are counted only where the identifier leaves
/// it open: each costs a scan of the language's words.
fn unreadable(text: &str, c: &Counted<'_>, language: Language) -> bool {
    if c.exact(language) >= READABLE {
        return false;
    }
    let enough = c.words.len() >= SKIPPABLE;
    match identify(text) {
        Identified::Read(l) if l == language => false,
        Identified::Foreign => true,
        Identified::Read(_) | Identified::Unsure => enough && c.share(language) < READABLE,
    }
}

/// Whether `word` is within a typo of a word `language` knows.
fn is_typo(language: Language, word: &str) -> bool {
    let f = language.table().fold(word);
    let Some(initial) = f.chars().next() else {
        return false;
    };
    let known = vocabulary(language).by_initial.get(&initial);
    let candidates = known.into_iter().flatten().map(String::as_str);
    correct(&f, candidates).is_some()
}

/// The clauses of `text` and their languages: in `forced` when given (every
/// clause), else as detected. A clause in no language the lexicon reads is
/// skipped when it is long enough to tell, or when the whole prompt reads
/// badly; `Err` when every clause with words is skipped.
pub fn clauses(
    text: &str,
    forced: Option<Language>,
    known_by: &KnownBy<'_>,
) -> Result<Detected, Unreadable> {
    let raw = raw_tokens(text);
    let counter = WordCounter { known_by };
    let whole = counter.count(words(&raw));
    let mut language = forced.unwrap_or_else(|| whole.best());
    if whole.exact(language) < READABLE
        && forced.is_none()
        && let Identified::Read(named) = identify(text)
    {
        // The tables know too little of it: the identifier knows its language.
        language = named;
    }
    let strict = unreadable(text, &whole, language);
    let mut reader = Reader {
        counter,
        fixed: forced.is_some(),
        strict,
        out: Detected {
            language,
            clauses: Vec::new(),
            skipped: Vec::new(),
        },
    };
    reader.read_in(&raw, Join::Start, language, 0);
    let out = reader.out;
    if out.clauses.is_empty() && !out.skipped.is_empty() {
        return Err(Unreadable {
            forced,
            best: (language, whole.exact(language)),
        });
    }
    Ok(out)
}

/// The words of `raw`, as written.
fn words(raw: &[RawToken]) -> impl Iterator<Item = &str> {
    raw.iter().filter_map(|r| match r {
        RawToken::Word(w) => Some(w.as_str()),
        _ => None,
    })
}

/// Gives each clause of a prompt its language.
struct Reader<'k, 'a> {
    counter: WordCounter<'k, 'a>,
    /// Every clause in the forced language.
    fixed: bool,
    /// The whole prompt reads badly: skip any unreadable clause, short too.
    strict: bool,
    /// The clauses given a language so far, and those skipped.
    out: Detected,
}

impl Reader<'_, '_> {
    /// Splits `raw` in `language` and gives each piece its language, splitting
    /// again a piece that reads in another, or that mixes in words another
    /// language knows and joins.
    fn read_in(&mut self, raw: &[RawToken], join: Join, language: Language, depth: usize) {
        for piece in split(raw, join, language) {
            let c = self.counter.count(piece.words());
            if let Some(other) = self.other(&c, &piece, language, depth) {
                self.read_in(&piece.raw, piece.join, other, depth + 1);
                continue;
            }
            let text = piece.text();
            // In a prompt that is not in the language, typos prove nothing.
            let skip = if self.strict {
                c.exact(language) < READABLE_AMID_OTHERS
            } else {
                c.share(language) < READABLE && unreadable(&text, &c, language)
            };
            if skip {
                self.out.skipped.push(text);
                continue;
            }
            self.out
                .clauses
                .push((piece.spelled(language.table()), language));
        }
    }

    /// The language to read `piece` in instead of `language`: one that knows
    /// clearly more of its words, or one that knows several words of it that
    /// `language` does not and splits it at a join of its own (a prompt
    /// half in each language, joined by `pero`).
    fn other(
        &self,
        c: &Counted<'_>,
        piece: &RawClause,
        language: Language,
        depth: usize,
    ) -> Option<Language> {
        if self.fixed || depth >= Language::ALL.len() {
            return None;
        }
        let best = c.best();
        let (here, there) = (c.known[language.index()], c.known[best.index()]);
        if best != language && (there >= here + SWITCH || (here == 0.0 && there > 0.0)) {
            return Some(best);
        }
        Language::ALL.into_iter().find(|l| {
            *l != language
                && c.only(*l, language) >= SWITCH
                && split(&piece.raw, piece.join, *l).len() > 1
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn languages(text: &str) -> Result<Vec<Language>, Unreadable> {
        clauses(text, None, &|w| Some(known_by(w)))
            .map(|d| d.clauses.iter().map(|(_, l)| *l).collect())
    }

    #[test]
    fn each_prompt_reads_in_its_language() {
        use Language::*;
        assert_eq!(languages("The work zone is busy today."), Ok(vec![English]));
        assert_eq!(
            languages("La zona de trabajo está ocupada hoy."),
            Ok(vec![Spanish])
        );
        assert_eq!(
            languages("Der Arbeitsbereich ist heute leer."),
            Ok(vec![German])
        );
        assert_eq!(
            languages("The welding station is busy pero las mesas están vacías"),
            Ok(vec![English, Spanish]),
            "split at the Spanish join, each side in its own language"
        );
        assert_eq!(
            languages("Der Schweißplatz ist belegt, all clear elsewhere."),
            Ok(vec![German, English])
        );
        assert_eq!(languages(""), Ok(vec![]));
    }

    #[test]
    fn other_languages_are_unreadable() {
        for text in [
            "Le poste de travail est très occupé aujourd'hui.",
            "La stazione di saldatura è occupata oggi.",
            "Het lasstation is vandaag erg druk.",
            "Рабочая зона сегодня занята.",
            "工作区今天很忙。",
        ] {
            assert!(languages(text).is_err(), "{text}");
        }
        // Forced into a language it is not in.
        let forced = clauses("The work zone is busy.", Some(Language::German), &|w| {
            Some(known_by(w))
        });
        assert_eq!(forced.map_err(|u| u.forced), Err(Some(Language::German)));
    }

    #[test]
    fn an_unreadable_clause_is_skipped() {
        let d = clauses(
            "The welding station is busy. Le poste de travail est très occupé.",
            None,
            &|w| Some(known_by(w)),
        )
        .unwrap();
        assert_eq!(d.clauses.len(), 1);
        assert_eq!(d.skipped.len(), 1, "{d:?}");
    }
}
