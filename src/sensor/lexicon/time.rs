//! How long ago a clause says something happened, and what that age means for
//! a material that cures (concrete, screed, paint). Each language says it in
//! its own words ([`TimeWords`](super::table::TimeWords)): a quantity and a unit with a word after
//! (`40 minutes ago`, `zwei Wochen alt`) or before (`hace cuarenta minutos`,
//! `vor einer Stunde`, `seit drei Wochen`), or a word that dates the event by
//! itself (`just`, `yesterday`, `recién`, `frisch`).
//!
//! This module imports only the shape of a language's table
//! ([`super::table`]) and the tokens it reads ([`super::text`]); the
//! vocabulary keeps each language's [`FoldedTimeWords`].
//!
//! Ages follow common site practice for concrete: too soft for foot traffic in
//! the first day, for light vehicles for about a week, near design strength at
//! 28 days (e.g. ACI 308R, "Guide to External Curing of Concrete").

use std::borrow::Cow;

use super::table::LanguageTable;
use super::text::Token;

/// An age read from a clause, in days, with the words that said it.
#[derive(Debug, Clone, PartialEq)]
pub struct Age {
    /// Days since the event.
    pub days: f64,
    /// The phrase, for the reading's reason.
    pub phrase: String,
    /// Counted ("40 minutes ago", "three weeks old"), not a word such as
    /// "today" that may only date the remark.
    pub counted: bool,
}

/// A language's [`TimeWords`](super::table::TimeWords), folded as the
/// language folds words, once: what [`FoldedTimeWords::age`] compares a
/// clause's folded words with.
#[derive(Debug, Clone, Default)]
pub struct FoldedTimeWords {
    units: Vec<(String, f64, bool)>,
    numbers: Vec<(String, f64)>,
    articles: Vec<(String, f64)>,
    of: Vec<String>,
    joiner: Option<String>,
    after: Vec<String>,
    before: Vec<String>,
    during: Vec<String>,
    approximate: Vec<String>,
    phrases: Vec<(Vec<String>, f64)>,
}

impl FoldedTimeWords {
    /// The time words of `table`, folded.
    pub fn of(table: &LanguageTable) -> FoldedTimeWords {
        let t = &table.time;
        let fold = |w: &str| table.fold(w).into_owned();
        let list = |ws: &[&str]| ws.iter().map(|w| fold(w)).collect();
        let valued = |ws: &[(&str, f64)]| ws.iter().map(|(w, v)| (fold(w), *v)).collect();
        FoldedTimeWords {
            units: t.units.iter().map(|(w, d, p)| (fold(w), *d, *p)).collect(),
            numbers: valued(t.numbers),
            articles: valued(t.articles),
            of: list(t.of),
            joiner: t.number_joiner.map(fold),
            after: list(t.after),
            before: list(t.before),
            during: list(t.during),
            approximate: list(t.approximate),
            phrases: t
                .phrases
                .iter()
                .map(|(p, d)| (p.split(' ').map(fold).collect(), *d))
                .collect(),
        }
    }

    /// Every word these time words use, folded: each counts as a word of the
    /// language when detecting which language a prompt is in.
    pub fn words(&self) -> impl Iterator<Item = &str> {
        (self.units.iter().map(|u| u.0.as_str()))
            .chain(self.numbers.iter().map(|n| n.0.as_str()))
            .chain(self.articles.iter().map(|a| a.0.as_str()))
            .chain(
                [
                    &self.of,
                    &self.after,
                    &self.before,
                    &self.during,
                    &self.approximate,
                ]
                .into_iter()
                .flatten()
                .map(String::as_str),
            )
            .chain(
                self.phrases
                    .iter()
                    .flat_map(|(p, _)| p.iter().map(String::as_str)),
            )
    }

    /// The age a clause's `tokens` state, read with these time words and
    /// folded as `table` folds (the table these words were folded from), if
    /// any: "40 minutes ago", "three weeks old", "curing for two days",
    /// "yesterday", "this morning", "just poured"; `hace cuarenta minutos`,
    /// `vor einer Stunde`, `seit drei Wochen`, `recién vaciado`, `frisch
    /// gegossen`.
    pub fn age(&self, tokens: &[Token], table: &LanguageTable) -> Option<Age> {
        let words = FoldedClause {
            tokens,
            folded: tokens
                .iter()
                .map(|t| t.word().map_or(Cow::Borrowed(""), |w| table.fold(w)))
                .collect(),
            time: self,
        };
        counted_age(&words).or_else(|| dated(&words))
    }
}

/// Whether `list` holds `word`.
fn has(list: &[String], word: &str) -> bool {
    list.iter().any(|w| w == word)
}

/// A clause's tokens, their words folded, and the time words to read them
/// with.
struct FoldedClause<'a> {
    tokens: &'a [Token],
    /// One per token: its word folded, "" for a number.
    folded: Vec<Cow<'a, str>>,
    time: &'a FoldedTimeWords,
}

impl FoldedClause<'_> {
    /// The folded word at `i`, or "" past the end or at a number.
    fn at(&self, i: usize) -> &str {
        self.folded.get(i).map_or("", |w| w.as_ref())
    }

    /// Days per unit and whether the unit is a plural, if `i` is a unit.
    fn unit(&self, i: usize) -> Option<(f64, bool)> {
        let w = self.at(i);
        self.time
            .units
            .iter()
            .find(|(u, _, _)| u == w)
            .map(|(_, d, p)| (*d, *p))
    }

    /// The value of the number word at `i`, and whether it is an article.
    fn number(&self, i: usize) -> Option<(f64, bool)> {
        if let Token::Number(n) = self.tokens.get(i)? {
            return Some((*n, false));
        }
        number_word(self.at(i), self.time)
    }

    /// A quantity ending just before `end` (exclusive): digits, number words
    /// ("twenty five"), "a couple of", "a few", "half an": its value and
    /// where it starts.
    fn quantity_before(&self, end: usize) -> Option<(f64, usize)> {
        let mut i = end;
        // "a couple of hours": skip the "of".
        if i > 0 && has(&self.time.of, self.at(i - 1)) {
            i -= 1;
        }
        let mut total = None::<f64>;
        let mut start = i;
        while start > 0 {
            let Some((n, article)) = self.number(start - 1) else {
                break;
            };
            total = Some(match total {
                // "half an hour" is half of one; "a few", "a couple" are few, couple.
                Some(t) if n == 0.5 => t * 0.5,
                Some(t) if article => t,
                // "twenty five".
                Some(t) => t + n,
                None => n,
            });
            start -= 1;
        }
        total.map(|t| (t, start))
    }

    /// Where the word that makes the quantity at `start` an age stands
    /// (`hace`, `vor`), over any words of approximation between.
    fn marker_before(&self, start: usize) -> Option<usize> {
        let mut k = start;
        while k > 0 && has(&self.time.approximate, self.at(k - 1)) {
            k -= 1;
        }
        (k > 0 && has(&self.time.before, self.at(k - 1))).then(|| k - 1)
    }

    /// The words from `from` to `to`, as written.
    fn phrase(&self, from: usize, to: usize) -> String {
        self.tokens[from..to.min(self.tokens.len())]
            .iter()
            .map(|t| match t {
                Token::Word(w) => w.clone(),
                Token::Number(n) => n.to_string(),
            })
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// The value of a number word, and whether it is an article; German writes
/// `fünfundzwanzig` as one word.
fn number_word(word: &str, time: &FoldedTimeWords) -> Option<(f64, bool)> {
    let value = |w: &str| time.numbers.iter().find(|(x, _)| x == w).map(|(_, n)| *n);
    let article = |w: &str| time.articles.iter().find(|(x, _)| x == w).map(|(_, n)| *n);
    if let Some(n) = value(word) {
        return Some((n, false));
    }
    if let Some(n) = article(word) {
        return Some((n, true));
    }
    // "fünfundzwanzig", "einundzwanzig".
    let (a, b) = word.split_once(time.joiner.as_deref()?)?;
    Some((value(a).or_else(|| article(a))? + value(b)?, false))
}

/// "<quantity> <unit> ago|old", "for|over <quantity> <unit>", "hace|vor|seit
/// <quantity> <unit>".
fn counted_age(w: &FoldedClause<'_>) -> Option<Age> {
    for i in 0..w.tokens.len() {
        let Some((unit, plural)) = w.unit(i) else {
            continue;
        };
        let counted = w.quantity_before(i);
        let start = counted.map_or(i, |(_, s)| s);
        let after = has(&w.time.after, w.at(i + 1));
        let during = counted.is_some() && start > 0 && has(&w.time.during, w.at(start - 1));
        let marker = w.marker_before(start);
        if after || during || marker.is_some() {
            // "weeks ago" with no number: a few of them.
            let n = counted.map_or(if plural { 3.0 } else { 1.0 }, |(n, _)| n);
            let end = if after { i + 2 } else { i + 1 };
            return Some(Age {
                days: n * unit,
                phrase: w.phrase(marker.unwrap_or(start), end),
                counted: true,
            });
        }
    }
    None
}

/// A wording that dates the event by itself: "just", "yesterday", "recién".
fn dated(w: &FoldedClause<'_>) -> Option<Age> {
    for i in 0..w.tokens.len() {
        for (wording, days) in &w.time.phrases {
            if wording.iter().enumerate().all(|(k, x)| w.at(i + k) == x) {
                return Some(Age {
                    days: *days,
                    phrase: w.phrase(i, i + wording.len()),
                    counted: false,
                });
            }
        }
    }
    None
}

/// What an age says about a curing material, as a signed danger weight:
/// strongly dangerous in its first hours, safe past four weeks.
pub fn curing_weight(days: f64) -> f64 {
    // Piecewise linear in log(days) through common curing milestones.
    const POINTS: [(f64, f64); 6] = [
        (0.1, 1.6),
        (1.0, 1.2),
        (3.0, 0.4),
        (7.0, -0.5),
        (21.0, -1.3),
        (28.0, -1.6),
    ];
    let d = days.max(1e-6);
    if d <= POINTS[0].0 {
        return POINTS[0].1;
    }
    for w in POINTS.windows(2) {
        let ((d0, v0), (d1, v1)) = (w[0], w[1]);
        if d <= d1 {
            let t = (d.ln() - d0.ln()) / (d1.ln() - d0.ln());
            return v0 + t * (v1 - v0);
        }
    }
    POINTS[POINTS.len() - 1].1
}

#[cfg(test)]
mod tests {
    use super::super::languages::Language;
    use super::super::text::{Join, RawClause, raw_tokens};
    use super::*;

    fn days(text: &str) -> Option<f64> {
        days_in(Language::English, text)
    }

    /// The age `text`, one clause of `language`, states.
    fn days_in(language: Language, text: &str) -> Option<f64> {
        let table = language.table();
        let raw = raw_tokens(text);
        let clause = RawClause {
            join: Join::Start,
            raw,
        }
        .spelled(table);
        FoldedTimeWords::of(table)
            .age(&clause.tokens, table)
            .map(|a| a.days)
    }

    #[test]
    fn ages_in_many_wordings() {
        let close = |a: Option<f64>, b: f64| a.is_some_and(|a| (a - b).abs() < 1e-9);
        assert!(close(
            days("we poured cement 40 minutes ago"),
            40.0 / 1440.0
        ));
        assert!(close(days("poured forty minutes ago"), 40.0 / 1440.0));
        assert!(close(days("poured half an hour ago"), 0.5 / 24.0));
        assert!(close(days("poured a couple of hours ago"), 2.0 / 24.0));
        assert!(close(days("the slab was cast three weeks ago"), 21.0));
        assert!(close(days("the slab is 2 weeks old"), 14.0));
        assert!(close(days("it has been 3 days since we poured"), 3.0));
        assert!(close(days("curing for twenty five days"), 25.0));
        assert!(close(days("poured 1.5 hours ago"), 1.5 / 24.0));
        assert!(close(days("poured weeks ago"), 21.0));
        assert!(close(days("poured a few days ago"), 3.0));
        assert!(close(days("poured yesterday"), 1.0));
        assert!(close(days("just poured"), 0.02));
        assert_eq!(days("the slab is dry"), None);
        assert_eq!(days("go for it"), None);
    }

    #[test]
    fn ages_in_spanish_and_german() {
        let close = |a: Option<f64>, b: f64| a.is_some_and(|a| (a - b).abs() < 1e-9);
        let es = |t: &str| days_in(Language::Spanish, t);
        let de = |t: &str| days_in(Language::German, t);
        assert!(close(
            es("vaciamos el cemento hace cuarenta minutos"),
            40.0 / 1440.0
        ));
        assert!(close(es("hace 40 minutos"), 40.0 / 1440.0));
        assert!(close(es("se vació hace media hora"), 0.5 / 24.0));
        assert!(close(es("hace un par de horas"), 2.0 / 24.0));
        assert!(close(es("la losa lleva tres semanas fraguando"), 21.0));
        assert!(close(es("el mortero tiene dos días"), 2.0));
        assert!(close(es("hace unos veinte minutos"), 20.0 / 1440.0));
        assert!(close(es("hace semanas"), 21.0));
        assert!(close(es("recién vaciado"), 0.02));
        assert!(close(es("recien vaciado"), 0.02));
        assert!(close(es("lo vaciamos ayer"), 1.0));
        assert!(close(de("vor einer Stunde gegossen"), 1.0 / 24.0));
        assert!(close(de("vor einer halben Stunde"), 0.5 / 24.0));
        assert!(close(de("vor etwa zwei Stunden"), 2.0 / 24.0));
        assert!(close(de("seit drei Wochen"), 21.0));
        assert!(close(de("seit fünfundzwanzig Tagen"), 25.0));
        assert!(close(de("seit fuenfundzwanzig Tagen"), 25.0));
        assert!(close(de("der Estrich ist zwei Wochen alt"), 14.0));
        assert!(close(de("frisch gegossen"), 0.02));
        assert!(close(de("gestern betoniert"), 1.0));
        assert_eq!(es("la losa está seca"), None);
        assert_eq!(
            de("vor der Werkbank"),
            None,
            "`vor` without a unit is a place"
        );
    }

    #[test]
    fn curing_weight_falls_with_age() {
        let ages = [0.01, 0.03, 0.5, 1.0, 2.0, 5.0, 7.0, 14.0, 21.0, 28.0, 365.0];
        let w: Vec<f64> = ages.iter().map(|d| curing_weight(*d)).collect();
        assert!(w.windows(2).all(|p| p[0] >= p[1]), "{w:?}");
        assert!(curing_weight(40.0 / 1440.0) > 1.0);
        assert!(curing_weight(21.0) < -1.0);
    }
}
