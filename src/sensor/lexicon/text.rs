//! Prompt text as the lexicon sees it before reading a word: lower-case
//! words, numbers and punctuation ([`RawToken`]), grouped into clauses
//! ([`RawClause`]) whose contractions a language's table spells out
//! (`isn't` → `is not`) into the tokens read ([`Token`], [`Clause`]).
//! Where a clause breaks is `clauses.rs`, which knows each language's joins.
//!
//! This module imports only the shape of a language's table
//! ([`super::table`]).

use super::table::LanguageTable;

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
    /// Its tokens, contractions spelled out, in the order written.
    pub tokens: Vec<Token>,
}

/// A clause as split, before its contractions are spelled out: words as
/// written (lower case) and numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct RawClause {
    /// How it joins the previous clause.
    pub join: Join,
    /// Its words and numbers.
    pub raw: Vec<RawToken>,
}

impl RawClause {
    /// Its words, as written.
    pub fn words(&self) -> impl Iterator<Item = &str> {
        self.raw.iter().filter_map(|r| match r {
            RawToken::Word(w) => Some(w.as_str()),
            _ => None,
        })
    }

    /// The clause with its words spelled out as `table` contracts them.
    pub fn spelled(&self, table: &LanguageTable) -> Clause {
        let mut tokens = Vec::with_capacity(self.raw.len() + 2);
        let mut words = Vec::new();
        for r in &self.raw {
            match r {
                RawToken::Word(w) => {
                    table.expand(w, &mut words);
                    tokens.extend(words.drain(..).map(Token::Word));
                }
                RawToken::Number(n) => tokens.push(Token::Number(*n)),
                RawToken::Comma | RawToken::SentenceEnd => {}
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
                RawToken::Word(w) => w.clone(),
                RawToken::Number(n) => n.to_string(),
                RawToken::Comma | RawToken::SentenceEnd => String::new(),
            })
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// One piece of a prompt's text as written: a word, a number, or the
/// punctuation that breaks a sentence or a statement.
#[derive(Debug, Clone, PartialEq)]
pub enum RawToken {
    /// A word, lower case.
    Word(String),
    /// A number in digits.
    Number(f64),
    /// A break between statements: `,`, brackets, quotes, dashes.
    Comma,
    /// The end of a sentence.
    SentenceEnd,
}

/// `text` lower-cased and cut into words, numbers and breaks; curly quotes
/// and backticks read as apostrophes, and other characters are dropped.
pub fn raw_tokens(text: &str) -> Vec<RawToken> {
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
                out.push(RawToken::Number(n));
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
            out.push(RawToken::Word(chars[start..i].iter().collect()));
            continue;
        }
        match c {
            ',' | '(' | ')' | '"' | '–' | '—' => out.push(RawToken::Comma),
            '.' | '!' | '?' | ';' | ':' | '\n' => out.push(RawToken::SentenceEnd),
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
