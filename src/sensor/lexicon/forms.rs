//! Word forms a language's tables do not list: inflections (`crowding` →
//! `crowded`, `ocupadas` → `ocupado`, `leeren` → `leer`) and, in a language
//! that writes compounds as one word, the known words a compound is made of
//! (`Schweißplatz` → `schweiß` + `platz`, `Lagerregale` → `lager` + `regale`).

use super::meaning::Meaning;
use super::table::LanguageTable;
use super::vocabulary::Vocabulary;

/// Shortest part of a compound, in letters.
const MIN_PART: usize = 3;
/// A part this short must mean something (not `der`, `ein`): it is too
/// likely to be a chance run of letters.
const SHORT_PART: usize = 3;
/// Shortest word worth splitting.
const MIN_COMPOUND: usize = 6;

/// The listed word that `word` (folded) is an unlisted inflection of: the
/// first of the language's suffix replacements that makes a known word.
pub fn inflected(word: &str, table: &LanguageTable, vocab: &Vocabulary) -> Option<String> {
    for (suffix, replacements) in table.inflections {
        if let Some(stem) = word.strip_suffix(suffix).filter(|s| s.len() >= 3) {
            for r in *replacements {
                let candidate = format!("{stem}{r}");
                if vocab.knows(&candidate) {
                    return Some(candidate);
                }
            }
        }
    }
    None
}

/// `word` (folded) as the fewest known words it is made of, two or more, with
/// the language's linking letters allowed between them (`arbeit-s-platz`);
/// `None` when the language writes no compounds or no split is known.
/// `own` says whether a part is one of an obstacle's own words.
pub fn compound(
    word: &str,
    table: &LanguageTable,
    vocab: &Vocabulary,
    own: &dyn Fn(&str) -> bool,
) -> Option<Vec<String>> {
    let links = table.compound_links?;
    let ends: Vec<usize> = word
        .char_indices()
        .map(|(i, _)| i)
        .chain([word.len()])
        .collect();
    if ends.len() <= MIN_COMPOUND {
        return None;
    }
    // Only the last part inflects (`lager` + `regale`), so only it is tried
    // for inflections: a word of n letters has n²/2 candidate parts.
    let known = |part: &str, last: bool| {
        let letters = part.chars().count();
        letters >= MIN_PART
            && (own(part)
                || vocab
                    .lookup(&[part])
                    .filter(|(n, _, _)| *n == 1)
                    .is_some_and(|(_, m, _)| letters > SHORT_PART || !is_neutral(m))
                || (last && letters > SHORT_PART && inflected(part, table, vocab).is_some()))
    };
    let best = cover(word, &ends, links, known, |prefix| {
        vocab.stems.contains(prefix)
    });
    let mut parts = Vec::new();
    let mut k = ends.len() - 1;
    while k > 0 {
        let (_, from, to) = best[k]?;
        parts.push(word[ends[from]..ends[to]].to_string());
        k = from;
    }
    parts.reverse();
    (parts.len() >= 2).then_some(parts)
}

/// One way to cover a word's start: how many parts, and where the last part
/// starts and ends (before its linking letters), as indices into `ends`.
type Step = (usize, usize, usize);

/// For each char boundary `ends[k]`, the fewest known parts (each perhaps
/// followed by linking letters) that cover `word[..ends[k]]`. A part before
/// the last grows only while `stem` says a listed word starts so: most words
/// are no compound, and are given up after a letter or two.
fn cover(
    word: &str,
    ends: &[usize],
    links: &[&str],
    known: impl Fn(&str, bool) -> bool,
    stem: impl Fn(&str) -> bool,
) -> Vec<Option<Step>> {
    let last = ends.len() - 1;
    let mut best: Vec<Option<Step>> = vec![None; ends.len()];
    best[0] = Some((0, 0, 0));
    for from in 0..last {
        let Some((count, _, _)) = best[from] else {
            continue;
        };
        for to in from + 1..=last {
            let part = &word[ends[from]..ends[to]];
            if to < last && to - from >= MIN_PART && !stem(part) {
                // No listed word starts so; the rest can only be the last part.
                let better = best[last].is_none_or(|(c, _, _)| c > count + 1);
                if better && known(&word[ends[from]..], true) {
                    best[last] = Some((count + 1, from, last));
                }
                break;
            }
            if !known(part, to == last) {
                continue;
            }
            // The part ends here, or after a linking letter that a part follows.
            let linked = links.iter().filter_map(|link| {
                let after = ends[to] + link.len();
                let k = ends.binary_search(&after).ok()?;
                (k < last && word[ends[to]..].starts_with(link)).then_some(k)
            });
            for k in std::iter::once(to).chain(linked) {
                if best[k].is_none_or(|(c, _, _)| c > count + 1) {
                    best[k] = Some((count + 1, from, to));
                }
            }
        }
    }
    best
}

/// Whether a meaning says nothing: every part of it [`Meaning::Neutral`].
fn is_neutral(meaning: &[Meaning]) -> bool {
    meaning.iter().all(|m| matches!(m, Meaning::Neutral))
}

#[cfg(test)]
mod tests {
    use super::super::languages::Language;
    use super::super::vocabulary::vocabulary;
    use super::*;

    fn split(word: &str) -> Option<Vec<String>> {
        let de = Language::German;
        let folded = de.table().fold(word);
        compound(&folded, de.table(), vocabulary(de), &|_| false)
    }

    #[test]
    fn compounds_split_into_known_parts() {
        assert_eq!(
            split("schweißecke"),
            Some(vec!["schweiss".to_string(), "ecke".to_string()])
        );
        assert_eq!(
            split("betonwand"),
            Some(vec!["beton".to_string(), "wand".to_string()])
        );
        assert_eq!(
            split("lagerkisten"),
            Some(vec!["lager".to_string(), "kisten".to_string()]),
            "the last part inflects"
        );
        assert_eq!(split("lagerregale"), None, "a listed word, inflected");
        assert_eq!(
            split("arbeitsgerüst"),
            Some(vec!["arbeit".to_string(), "gerust".to_string()]),
            "a linking s between the parts"
        );
        assert_eq!(split("zzzzzzzzz"), None);
        assert_eq!(split("wand"), None, "too short to be two words");
        // English writes its compounds apart.
        let en = Language::English;
        assert_eq!(
            compound("workbench", en.table(), vocabulary(en), &|_| false),
            None
        );
    }

    #[test]
    fn inflections_reach_listed_words() {
        let es = Language::Spanish;
        let de = Language::German;
        assert_eq!(
            inflected("ocupadas", es.table(), vocabulary(es)).as_deref(),
            Some("ocupado")
        );
        assert_eq!(
            inflected("leeren", de.table(), vocabulary(de)).as_deref(),
            Some("leer")
        );
    }
}
