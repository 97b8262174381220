//! Prompt text into clauses of tokens: lower case, contractions spelled out
//! (`isn't` → `is not`), numbers parsed, and clause breaks at punctuation and
//! at the conjunctions of the clause's language that join independent
//! statements (`and`, `pero`, `aber`) or start an exception (`except`,
//! `excepto`, `außer`).

use super::language::{Language, Tongue};
use super::words::{Vocabulary, vocabulary};

/// One token of a prompt.
#[derive(Debug, Clone, PartialEq)]
pub enum Token {
    /// A word, lower case, apostrophes removed.
    Word(String),
    /// A number written in digits.
    Number(f64),
}

impl Token {
    /// The word, if this is one.
    pub fn word(&self) -> Option<&str> {
        match self {
            Token::Word(w) => Some(w),
            Token::Number(_) => None,
        }
    }
}

/// How a clause is joined to the one before it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Join {
    /// The first clause of a sentence.
    Start,
    /// After `,`, `;`, `and`, `but`, `while`, ...: a new statement.
    Statement,
    /// After `except`, `apart from`, `other than`: the opposite of the one before.
    Exception,
}

/// A run of tokens that makes one statement.
#[derive(Debug, Clone, PartialEq)]
pub struct Clause {
    /// How it joins the previous clause.
    pub join: Join,
    /// Its tokens.
    pub tokens: Vec<Token>,
}

/// A clause as split, before its contractions are spelled out: words as
/// written (lower case) and numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct RawClause {
    /// How it joins the previous clause.
    pub join: Join,
    /// Its words and numbers.
    pub raw: Vec<Raw>,
}

impl RawClause {
    /// Its words, as written.
    pub fn words(&self) -> impl Iterator<Item = &str> {
        self.raw.iter().filter_map(|r| match r {
            Raw::Word(w) => Some(w.as_str()),
            _ => None,
        })
    }

    /// The clause with its words spelled out as `tongue` contracts them.
    pub fn spelled(&self, tongue: &Tongue) -> Clause {
        let mut tokens = Vec::with_capacity(self.raw.len() + 2);
        let mut words = Vec::new();
        for r in &self.raw {
            match r {
                Raw::Word(w) => {
                    tongue.expand(w, &mut words);
                    tokens.extend(words.drain(..).map(Token::Word));
                }
                Raw::Number(n) => tokens.push(Token::Number(*n)),
                Raw::Comma | Raw::SentenceEnd => {}
            }
        }
        Clause {
            join: self.join,
            tokens,
        }
    }

    /// Its text, for a reason.
    pub fn text(&self) -> String {
        self.raw
            .iter()
            .map(|r| match r {
                Raw::Word(w) => w.clone(),
                Raw::Number(n) => n.to_string(),
                Raw::Comma | Raw::SentenceEnd => String::new(),
            })
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// Splits `text` into English clauses: how an obstacle's family, name and id
/// are read.
pub fn clauses(text: &str) -> Vec<Clause> {
    clauses_in(text, Language::English)
}

/// Splits `text` into clauses of `language`. Sentences end at `.`, `!`, `?`,
/// `;`, `:` and new lines; commas and the language's joining words split a
/// sentence into statements.
pub fn clauses_in(text: &str, language: Language) -> Vec<Clause> {
    let tongue = language.tongue();
    split(&raw_tokens(text), Join::Start, tongue)
        .iter()
        .map(|c| c.spelled(tongue))
        .collect()
}

/// Splits `raw` at its punctuation and at the joins of `tongue`; the first
/// clause joins as `first`.
pub fn split(raw: &[Raw], first: Join, tongue: &Tongue) -> Vec<RawClause> {
    let vocab: &Vocabulary = vocabulary(tongue.language);
    let folded: Vec<std::borrow::Cow<'_, str>> = raw
        .iter()
        .map(|r| match r {
            Raw::Word(w) => tongue.fold(w),
            _ => std::borrow::Cow::Borrowed(""),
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
            Raw::SentenceEnd => flush(&mut current, Join::Start, &mut out),
            Raw::Comma => flush(&mut current, Join::Statement, &mut out),
            Raw::Word(w) => {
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
                current.raw.push(Raw::Word(w.clone()));
            }
            Raw::Number(n) => current.raw.push(Raw::Number(*n)),
        }
        i += 1;
    }
    flush(&mut current, Join::Start, &mut out);
    out
}

/// A prompt's text as words, numbers and punctuation.
#[derive(Debug, Clone, PartialEq)]
pub enum Raw {
    /// A word, lower case.
    Word(String),
    /// A number in digits.
    Number(f64),
    /// A break between statements: `,`, brackets, quotes, dashes.
    Comma,
    /// The end of a sentence.
    SentenceEnd,
}

/// `text` as raw tokens.
pub fn raw_tokens(text: &str) -> Vec<Raw> {
    let text = text
        .to_lowercase()
        .replace(['\u{2019}', '\u{2018}', '`'], "'");
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c.is_ascii_digit() {
            let start = i;
            while i < chars.len()
                && (chars[i].is_ascii_digit()
                    || (chars[i] == '.' && chars.get(i + 1).is_some_and(|d| d.is_ascii_digit())))
            {
                i += 1;
            }
            let s: String = chars[start..i].iter().collect();
            if let Ok(n) = s.parse() {
                out.push(Raw::Number(n));
            }
            // "40min": the unit glued to the number is a word of its own.
            continue;
        }
        if c.is_alphabetic() {
            let start = i;
            while i < chars.len()
                && (chars[i].is_alphabetic()
                    || is_mark(chars[i])
                    || (chars[i] == '\'' && chars.get(i + 1).is_some_and(|d| d.is_alphabetic())))
            {
                i += 1;
            }
            out.push(Raw::Word(chars[start..i].iter().collect()));
            continue;
        }
        match c {
            ',' | '(' | ')' | '"' | '–' | '—' => out.push(Raw::Comma),
            '.' | '!' | '?' | ';' | ':' | '\n' => out.push(Raw::SentenceEnd),
            _ => {}
        }
        i += 1;
    }
    out
}

/// A combining mark inside a word (an accent typed as a separate code point,
/// `e` + U+0301): part of the word, folded away later.
fn is_mark(c: char) -> bool {
    unicode_normalization::char::is_combining_mark(c)
}

#[cfg(test)]
mod tests {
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
            assert_eq!(Language::English.tongue().singular(p), s, "{p}");
        }
    }
}
