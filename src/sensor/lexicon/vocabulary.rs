//! Each language's vocabulary, built once from its table
//! ([`LanguageTable`]): every wording folded and indexed by its first word
//! with what it means, the words typo correction may reach, the joins that
//! split a sentence, and the time words; and typo correction itself.

use std::collections::{HashMap, HashSet};
use std::sync::LazyLock;

use super::languages::Language;
use super::meaning::Meaning;
use super::table::LanguageTable;
use super::text::Join;
use super::time::FoldedTimeWords;

/// The words after the first (folded), what they mean, and the whole wording
/// as written.
pub type Wording = (Vec<String>, &'static [Meaning], &'static str);

/// One language's vocabulary: one meaning per wording, a wording being a
/// sequence of words, every word folded.
pub struct Vocabulary {
    /// First word → (the rest of the wording, meanings, the wording), longest
    /// first.
    pub phrases: HashMap<String, Vec<Wording>>,
    /// Every single word the lexicon knows, by first letter: the candidates of
    /// typo correction.
    pub by_initial: HashMap<char, Vec<String>>,
    /// Every word of every wording: left as written, never "corrected".
    pub words: HashSet<String>,
    /// Every word the language's tables hold, joins and time words too: what
    /// language detection counts as this language.
    pub known: HashSet<String>,
    /// Joins and exceptions as folded words, longest first.
    pub joins: Vec<(Vec<String>, Join)>,
    /// How the language says how long ago, folded.
    pub time: FoldedTimeWords,
    /// In a language that compounds, every start (three letters or more) of
    /// a listed single word: where a compound's part may still be growing.
    pub stems: HashSet<String>,
}

/// Every language's vocabulary, by [`Language::index`].
static VOCABULARIES: LazyLock<[Vocabulary; Language::COUNT]> =
    LazyLock::new(|| Language::ALL.map(|l| Vocabulary::of(l.table())));

/// The vocabulary of `language`, built on first use.
pub fn vocabulary(language: Language) -> &'static Vocabulary {
    &VOCABULARIES[language.index()]
}

impl Vocabulary {
    /// The vocabulary `table` teaches.
    fn of(table: &'static LanguageTable) -> Vocabulary {
        type Phrases = HashMap<String, Vec<Wording>>;
        let fold = |w: &str| table.fold(w).into_owned();
        let add = |phrases: &mut Phrases, wording: &'static str, meaning: &'static [Meaning]| {
            let mut words = wording.split(' ').map(fold);
            let first = words.next().expect("a wording has a word");
            phrases
                .entry(first)
                .or_default()
                .push((words.collect(), meaning, wording));
        };
        let mut phrases = Phrases::new();
        for (wordings, meaning) in table.entries {
            for wording in wordings.split('|') {
                add(&mut phrases, wording, meaning);
            }
        }
        for word in table.neutral.split_whitespace() {
            if !phrases
                .get(&fold(word))
                .is_some_and(|v| v.iter().any(|(r, _, _)| r.is_empty()))
            {
                add(&mut phrases, word, &[Meaning::Neutral]);
            }
        }
        for v in phrases.values_mut() {
            v.sort_by_key(|(rest, _, _)| std::cmp::Reverse(rest.len()));
        }
        let mut by_initial: HashMap<char, Vec<String>> = HashMap::new();
        for (first, v) in &phrases {
            let meaningful = v
                .iter()
                .any(|(rest, m, _)| rest.is_empty() && m.first() != Some(&Meaning::Neutral));
            if meaningful && let Some(c) = first.chars().next() {
                by_initial.entry(c).or_default().push(first.clone());
            }
        }
        // Candidates in a fixed order, so a tie is found the same way every run.
        for v in by_initial.values_mut() {
            v.sort();
        }
        let words: HashSet<String> = phrases
            .iter()
            .flat_map(|(first, v)| {
                std::iter::once(first.clone()).chain(v.iter().flat_map(|(r, _, _)| r.clone()))
            })
            .collect();
        let mut joins: Vec<(Vec<String>, Join)> =
            (table.joins.iter().map(|j| (j, Join::Statement)))
                .chain(table.exceptions.iter().map(|j| (j, Join::Exception)))
                .map(|(j, kind)| (j.split(' ').map(fold).collect(), kind))
                .collect();
        joins.sort_by_key(|(w, _)| std::cmp::Reverse(w.len()));
        let time = FoldedTimeWords::of(table);
        let stems = if table.compound_links.is_some() {
            stems(&phrases)
        } else {
            HashSet::new()
        };
        let known = (words.iter().cloned())
            .chain(joins.iter().flat_map(|(w, _)| w.clone()))
            .chain(time.words().map(str::to_string))
            .collect();
        Vocabulary {
            phrases,
            by_initial,
            words,
            known,
            joins,
            time,
            stems,
        }
    }

    /// The longest wording that starts at `words[0]`: its length in words,
    /// meanings, and the wording itself.
    pub fn lookup(&self, words: &[&str]) -> Option<(usize, &'static [Meaning], &'static str)> {
        let candidates = self.phrases.get(*words.first()?)?;
        candidates
            .iter()
            .find(|(rest, _, _)| {
                rest.len() < words.len() && rest.iter().zip(&words[1..]).all(|(a, b)| a == b)
            })
            .map(|(rest, m, w)| (rest.len() + 1, *m, *w))
    }

    /// Whether `word` is a known word on its own.
    pub fn knows(&self, word: &str) -> bool {
        self.phrases
            .get(word)
            .is_some_and(|v| v.iter().any(|(rest, _, _)| rest.is_empty()))
    }

    /// The join or exception that starts at `words[0]` (folded words), and its
    /// length, unless a longer wording starts there (German `außer Betrieb` is
    /// out of service, not an exception).
    pub fn join_at(&self, words: &[&str]) -> Option<(usize, Join)> {
        let (n, join) = self.joins.iter().find_map(|(j, kind)| {
            (j.len() <= words.len() && j.iter().zip(words).all(|(a, b)| a == b))
                .then_some((j.len(), *kind))
        })?;
        match self.lookup(words) {
            Some((m, _, _)) if m > n => None,
            _ => Some((n, join)),
        }
    }
}

/// Every start of three letters or more of each single-word wording.
fn stems(phrases: &HashMap<String, Vec<Wording>>) -> HashSet<String> {
    let mut stems = HashSet::new();
    for (first, v) in phrases {
        if v.iter().any(|(rest, _, _)| rest.is_empty()) {
            let ends = first.char_indices().map(|(i, _)| i).chain([first.len()]);
            stems.extend(ends.skip(3).map(|e| first[..e].to_string()));
        }
    }
    stems
}

/// The one known word within a typo of `word`: one edit for words of four to
/// seven letters, two from eight; same first letter; `None` when none or
/// several tie.
pub fn correct<'a>(word: &str, known: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let n = word.chars().count();
    if n < 4 || word.chars().any(|c| !c.is_alphabetic()) {
        return None;
    }
    let budget = if n >= 8 { 2 } else { 1 };
    let mut best: Option<(usize, &str)> = None;
    let mut tied = false;
    let initial = word.chars().next();
    for candidate in known {
        let m = candidate.chars().count();
        if m < 4 || m.abs_diff(n) > budget || candidate.chars().next() != initial {
            continue;
        }
        let d = strsim::osa_distance(word, candidate);
        if d == 0 || d > budget {
            continue;
        }
        match best {
            Some((b, _)) if d > b => {}
            Some((b, c)) if d == b && c != candidate => tied = true,
            Some((b, _)) if d == b => {}
            _ => {
                best = Some((d, candidate));
                tied = false;
            }
        }
    }
    best.filter(|_| !tied).map(|(_, w)| w)
}

#[cfg(test)]
mod tests {
    use super::super::meaning::CueClass::*;
    use super::Meaning::*;
    use super::*;

    #[test]
    fn longest_wording_wins() {
        let l = vocabulary(Language::English);
        assert_eq!(
            l.lookup(&["keep", "clear", "of"])
                .map(|(n, m, _)| (n, m[0])),
            Some((2, Cue(1.3, Hazard)))
        );
        assert_eq!(
            l.lookup(&["clear", "of"]).map(|(n, m, _)| (n, m[0])),
            Some((1, Cue(-1.2, Calm)))
        );
        assert_eq!(
            l.lookup(&["work", "zone", "is"]).map(|(n, _, w)| (n, w)),
            Some((2, "work zone"))
        );
        assert!(l.lookup(&["zzz"]).is_none());
    }

    #[test]
    fn typos_are_corrected_only_when_unambiguous() {
        let words = ["welding", "busy", "empty", "quiet", "quite", "wall"];
        let fix = |w: &str| correct(w, words.iter().copied());
        assert_eq!(fix("wleding"), Some("welding"));
        assert_eq!(fix("buzy"), Some("busy"));
        assert_eq!(fix("emtpy"), Some("empty"));
        assert_eq!(fix("qiuet"), Some("quiet"), "a swap is one edit");
        assert_eq!(fix("qwiat"), None, "two edits for a five-letter word");
        assert_eq!(fix("quitt"), None, "one edit from both quiet and quite");
        assert_eq!(fix("fusy"), None, "the first letter must match");
        assert_eq!(fix("dry"), None, "too short to guess");
    }
}
