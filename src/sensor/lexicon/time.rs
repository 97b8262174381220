//! How long ago a clause says something happened, and what that age means for
//! a material that cures (concrete, screed, paint).
//!
//! Ages follow common site practice for concrete: too soft for foot traffic in
//! the first day, for light vehicles for about a week, near design strength at
//! 28 days (e.g. ACI 308R, "Guide to External Curing of Concrete").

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

const MINUTE: f64 = 1.0 / 1440.0;

fn unit_days(word: &str) -> Option<f64> {
    Some(match word {
        "second" | "seconds" | "sec" | "secs" | "s" => MINUTE / 60.0,
        "minute" | "minutes" | "min" | "mins" | "m" => MINUTE,
        "hour" | "hours" | "hr" | "hrs" | "h" => 1.0 / 24.0,
        "day" | "days" | "d" => 1.0,
        "week" | "weeks" | "wk" | "wks" => 7.0,
        "month" | "months" => 30.0,
        "year" | "years" | "yr" | "yrs" => 365.0,
        _ => return None,
    })
}

fn number_word(word: &str) -> Option<f64> {
    const SMALL: [&str; 20] = [
        "zero",
        "one",
        "two",
        "three",
        "four",
        "five",
        "six",
        "seven",
        "eight",
        "nine",
        "ten",
        "eleven",
        "twelve",
        "thirteen",
        "fourteen",
        "fifteen",
        "sixteen",
        "seventeen",
        "eighteen",
        "nineteen",
    ];
    const TENS: [&str; 8] = [
        "twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety",
    ];
    if let Some(n) = SMALL.iter().position(|w| *w == word) {
        return Some(n as f64);
    }
    if let Some(n) = TENS.iter().position(|w| *w == word) {
        return Some(20.0 + 10.0 * n as f64);
    }
    Some(match word {
        "a" | "an" | "single" => 1.0,
        "couple" => 2.0,
        "few" => 3.0,
        "several" => 4.0,
        "half" => 0.5,
        "hundred" => 100.0,
        _ => return None,
    })
}

/// A quantity ending just before `end` (exclusive): digits, number words
/// ("twenty five"), "a couple of", "a few", "half an".
fn quantity_before(tokens: &[Token], end: usize) -> Option<(f64, usize)> {
    let mut i = end;
    // "a couple of hours": skip the "of".
    if i > 0 && tokens[i - 1].word() == Some("of") {
        i -= 1;
    }
    let mut total = None::<f64>;
    let mut start = i;
    while start > 0 {
        let (n, article) = match &tokens[start - 1] {
            Token::Number(n) => (*n, false),
            Token::Word(w) => match number_word(w) {
                Some(n) => (n, matches!(w.as_str(), "a" | "an")),
                None => break,
            },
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

fn words(tokens: &[Token], from: usize, to: usize) -> String {
    tokens[from..to]
        .iter()
        .map(|t| match t {
            Token::Word(w) => w.clone(),
            Token::Number(n) => n.to_string(),
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The age a clause states, if any: "40 minutes ago", "three weeks old",
/// "curing for two days", "yesterday", "this morning", "just poured".
pub fn age(tokens: &[Token]) -> Option<Age> {
    let word = |i: usize| tokens.get(i).and_then(Token::word).unwrap_or("");
    for (i, t) in tokens.iter().enumerate() {
        // "<quantity> <unit> ago|old|back" and "for|over <quantity> <unit>".
        if let Some(unit) = t.word().and_then(unit_days) {
            let next = word(i + 1);
            let counted = quantity_before(tokens, i);
            let after = matches!(next, "ago" | "old" | "back" | "earlier" | "since");
            let during = counted
                .map(|(_, s)| s > 0 && matches!(word(s - 1), "for" | "over"))
                .unwrap_or(false);
            if after || during {
                let (n, start) = counted.unwrap_or((
                    // "weeks ago" with no number: a few of them.
                    if word(i).ends_with('s') { 3.0 } else { 1.0 },
                    i,
                ));
                let end = if after { i + 2 } else { i + 1 };
                return Some(Age {
                    days: n * unit,
                    phrase: words(tokens, start, end),
                    counted: true,
                });
            }
        }
    }
    let phrase = |days: f64, text: &str| {
        Some(Age {
            days,
            phrase: text.into(),
            counted: false,
        })
    };
    for (i, t) in tokens.iter().enumerate() {
        let (w, next) = (t.word().unwrap_or(""), word(i + 1));
        match (w, next) {
            ("just" | "freshly" | "newly" | "recently", _) => return phrase(0.02, w),
            ("moments" | "minutes", "ago") => return phrase(0.02, "moments ago"),
            ("this" | "earlier", "morning" | "afternoon" | "today") => {
                return phrase(0.2, &format!("{w} {next}"));
            }
            ("last", "night") | ("overnight", _) => return phrase(0.6, "last night"),
            ("yesterday", _) => return phrase(1.0, "yesterday"),
            ("last", "week") => return phrase(7.0, "last week"),
            ("last", "month") => return phrase(30.0, "last month"),
            ("long", "ago") => return phrase(60.0, "long ago"),
            ("today", _) => return phrase(0.2, "today"),
            _ => {}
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
    use super::super::text::clauses;
    use super::*;

    fn days(text: &str) -> Option<f64> {
        let c = &clauses(text)[0];
        age(&c.tokens).map(|a| a.days)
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
    fn curing_weight_falls_with_age() {
        let ages = [0.01, 0.03, 0.5, 1.0, 2.0, 5.0, 7.0, 14.0, 21.0, 28.0, 365.0];
        let w: Vec<f64> = ages.iter().map(|d| curing_weight(*d)).collect();
        assert!(w.windows(2).all(|p| p[0] >= p[1]), "{w:?}");
        assert!(curing_weight(40.0 / 1440.0) > 1.0);
        assert!(curing_weight(21.0) < -1.0);
    }
}
