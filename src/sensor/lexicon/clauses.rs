//! A prompt's text into clauses: sentences end at `.`, `!`, `?`, `;`, `:` and
//! new lines; commas and the conjunctions of the clause's language that join
//! independent statements (`and`, `pero`, `aber`) or start an exception
//! (`except`, `excepto`, `außer`) split a sentence into statements.

use std::borrow::Cow;

use super::languages::Language;
use super::text::{Clause, Join, RawClause, RawToken, raw_tokens};
use super::vocabulary::vocabulary;

/// Splits `text` into English clauses: how an obstacle's family, name and id
/// are read.
pub fn clauses(text: &str) -> Vec<Clause> {
    clauses_in(text, Language::English)
}

/// Splits `text` into clauses of `language`, contractions spelled out.
pub fn clauses_in(text: &str, language: Language) -> Vec<Clause> {
    let table = language.table();
    split(&raw_tokens(text), Join::Start, language)
        .iter()
        .map(|c| c.spelled(table))
        .collect()
}

/// Splits `raw` at its punctuation and at the joins of `language`, words
/// kept as written; the first clause joins as `first`. A join that starts a
/// longer wording of the language is no join (German `außer Betrieb`).
pub fn split(raw: &[RawToken], first: Join, language: Language) -> Vec<RawClause> {
    let table = language.table();
    let vocab = vocabulary(language);
    let folded: Vec<Cow<'_, str>> = raw
        .iter()
        .map(|r| match r {
            RawToken::Word(w) => table.fold(w),
            _ => Cow::Borrowed(""),
        })
        .collect();
    let mut out = Vec::new();
    let mut current = RawClause {
        join: first,
        raw: Vec::new(),
    };
    let flush = |current: &mut RawClause, next: Join, out: &mut Vec<RawClause>| {
        let done = std::mem::replace(
            current,
            RawClause {
                join: next,
                raw: Vec::new(),
            },
        );
        if !done.raw.is_empty() {
            out.push(done);
        } else if done.join == Join::Exception {
            current.join = Join::Exception;
        }
    };
    let mut i = 0;
    while i < raw.len() {
        match &raw[i] {
            RawToken::SentenceEnd => flush(&mut current, Join::Start, &mut out),
            RawToken::Comma => flush(&mut current, Join::Statement, &mut out),
            RawToken::Word(w) => {
                let mut ahead = [""; 4];
                let n = (raw.len() - i).min(ahead.len());
                for (a, w) in ahead.iter_mut().zip(&folded[i..i + n]) {
                    *a = w.as_ref();
                }
                if let Some((n, join)) = vocab.join_at(&ahead[..n]) {
                    flush(&mut current, join, &mut out);
                    i += n;
                    continue;
                }
                current.raw.push(RawToken::Word(w.clone()));
            }
            RawToken::Number(n) => current.raw.push(RawToken::Number(*n)),
        }
        i += 1;
    }
    flush(&mut current, Join::Start, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::super::text::Token;
    use super::*;

    fn words(c: &Clause) -> Vec<String> {
        c.tokens
            .iter()
            .map(|t| match t {
                Token::Word(w) => w.clone(),
                Token::Number(n) => format!("#{n}"),
            })
            .collect()
    }

    #[test]
    fn contractions_numbers_and_breaks() {
        let cs = clauses("The slab isn't dry; we poured it 40min ago, but it’s fine.");
        let all: Vec<Vec<String>> = cs.iter().map(words).collect();
        assert_eq!(
            all,
            vec![
                vec!["the", "slab", "is", "not", "dry"],
                vec!["we", "poured", "it", "#40", "min", "ago"],
                vec!["it", "is", "fine"],
            ]
        );
        assert_eq!(cs[2].join, Join::Statement);
    }

    #[test]
    fn exceptions_are_marked() {
        let cs = clauses("Everything is quiet except the welding station");
        assert_eq!(cs.len(), 2);
        assert_eq!(cs[1].join, Join::Exception);
        assert_eq!(words(&cs[1]), vec!["the", "welding", "station"]);
        let cs = clauses("All calm apart from the slab");
        assert_eq!(cs[1].join, Join::Exception);
        assert_eq!(words(&cs[1]), vec!["the", "slab"]);
    }
}
