//! Prompt text into clauses of normalised tokens: lower case, contractions
//! expanded (`isn't` → `is not`), numbers parsed, and clause breaks at
//! punctuation and at the conjunctions that join independent statements.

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

/// Words that start a new statement within a sentence.
/// (`yet`, `so` and `since` are left out: "not yet", "so busy", "since noon".)
const STATEMENT_JOINS: &[&str] = &[
    "and",
    "but",
    "while",
    "whereas",
    "although",
    "though",
    "however",
    "because",
    "whilst",
    "meanwhile",
];

/// Splits `text` into clauses. Sentences end at `.`, `!`, `?`, `;`, `:` and new
/// lines; commas and the joining words split a sentence into statements.
pub fn clauses(text: &str) -> Vec<Clause> {
    let mut out = Vec::new();
    let mut current = Clause {
        join: Join::Start,
        tokens: Vec::new(),
    };
    let flush = |current: &mut Clause, next: Join, out: &mut Vec<Clause>| {
        let done = std::mem::replace(
            current,
            Clause {
                join: next,
                tokens: Vec::new(),
            },
        );
        if !done.tokens.is_empty() {
            out.push(done);
        } else if done.join == Join::Exception {
            current.join = Join::Exception;
        }
    };
    let raw = raw_tokens(text);
    let mut i = 0;
    while i < raw.len() {
        match &raw[i] {
            Raw::SentenceEnd => flush(&mut current, Join::Start, &mut out),
            Raw::Comma => flush(&mut current, Join::Statement, &mut out),
            Raw::Word(w) if is_exception(&raw, i) => {
                let skip = if w == "except" { 1 } else { 2 };
                flush(&mut current, Join::Exception, &mut out);
                i += skip;
                continue;
            }
            Raw::Word(w) if STATEMENT_JOINS.contains(&w.as_str()) => {
                flush(&mut current, Join::Statement, &mut out)
            }
            Raw::Word(w) => expand(w, &mut current.tokens),
            Raw::Number(n) => current.tokens.push(Token::Number(*n)),
        }
        i += 1;
    }
    flush(&mut current, Join::Start, &mut out);
    out
}

fn is_exception(raw: &[Raw], i: usize) -> bool {
    let word = |k: usize| match raw.get(k) {
        Some(Raw::Word(w)) => w.as_str(),
        _ => "",
    };
    match word(i) {
        "except" => true,
        "apart" | "other" => word(i + 1) == "from" || word(i + 1) == "than",
        _ => false,
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Raw {
    Word(String),
    Number(f64),
    Comma,
    SentenceEnd,
}

fn raw_tokens(text: &str) -> Vec<Raw> {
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

/// Pushes `word` with its contraction expanded.
fn expand(word: &str, out: &mut Vec<Token>) {
    let push = |w: &str, out: &mut Vec<Token>| out.push(Token::Word(w.to_string()));
    match word {
        "can't" | "cannot" => {
            push("can", out);
            push("not", out);
        }
        "won't" => {
            push("will", out);
            push("not", out);
        }
        "ain't" => {
            push("is", out);
            push("not", out);
        }
        _ => {
            if let Some(base) = word.strip_suffix("n't") {
                push(base, out);
                push("not", out);
            } else if let Some((base, tail)) = word.split_once('\'') {
                push(base, out);
                match tail {
                    "re" => push("are", out),
                    "ve" => push("have", out),
                    "ll" => push("will", out),
                    "d" => push("would", out),
                    "m" => push("am", out),
                    // "it's" is "it is"; a possessive "'s" adds nothing.
                    "s" if matches!(base, "it" | "that" | "there" | "here" | "what" | "who") => {
                        push("is", out)
                    }
                    _ => {}
                }
            } else {
                push(word, out);
            }
        }
    }
}

/// The singular of an English noun, near enough to match a word to a lexicon
/// entry (`pallets` → `pallet`, `shelves` → `shelf`, `boxes` → `box`).
pub fn singular(word: &str) -> &str {
    if word.len() <= 3 || word.ends_with("ss") || word.ends_with("us") || word.ends_with("is") {
        return word;
    }
    for suffix in ["ches", "shes", "sses", "xes", "zes"] {
        if word.ends_with(suffix) {
            return &word[..word.len() - 2];
        }
    }
    word.strip_suffix('s').unwrap_or(word)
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
            assert_eq!(singular(p), s, "{p}");
        }
    }
}
