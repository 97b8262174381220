//! What every clause said about one obstacle, summed into its score, and the
//! reason that tells it: the words read, their weights, the base rate, and the
//! languages the prompt was read in.

use std::borrow::Cow;

use super::languages::Language;
use super::profile::{Field, Profile, shift};

/// Share of a site-wide remark that still reaches an obstacle the prompt also
/// names on its own.
const SITE_SPILL: f64 = 0.5;

/// What the lexicon read about one obstacle: its score and the reason that
/// tells how it came to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Assessment {
    /// Danger in [0, 1]: the obstacle's base rate moved toward 1 or 0 by what
    /// the prompt said of it.
    pub score: f64,
    /// Why, in a few words: what was said of it and its weight, or its base
    /// rate when nothing was, ending with the languages read.
    pub reason: String,
    /// Whether the prompt concerns it at all: names it, or speaks of the
    /// whole site. When it does not, `score` is its base rate, moved at most
    /// by a weak remark about things the site does not have, and silence is
    /// not evidence: the service fuses it only when a session asks for
    /// every obstacle to be scored.
    pub concerned: bool,
}

/// One piece of evidence, as the reason will tell it.
#[derive(Debug, Clone)]
pub struct Said {
    /// The words read.
    pub words: Cow<'static, str>,
    /// Their weight, signed.
    pub weight: f64,
    /// Said of the whole site.
    pub site: bool,
    /// Read off the clause before an `except`, turned.
    pub turned: bool,
}

/// What every clause said about one obstacle.
#[derive(Debug, Clone, Default)]
pub struct Evidence {
    /// Summed weight of what was said of it by name.
    pub specific: f64,
    /// Summed weight of what was said of the whole site.
    pub site: f64,
    /// Whether any clause named it.
    pub named: bool,
    /// Whether any clause concerned it: named it, or spoke of the whole
    /// site. An obstacle no clause concerns has no evidence of its own.
    pub concerned: bool,
    /// The words that named it and the fields they matched, first first.
    pub named_by: Vec<(Cow<'static, str>, Field)>,
    /// Everything said, in order.
    pub said: Vec<Said>,
}

impl Evidence {
    /// The score of obstacle `p` on this evidence, and its reason; the prompt
    /// was read in `languages`.
    pub fn assess(&self, p: &Profile, languages: &[Language]) -> Assessment {
        let v = if self.named {
            self.specific + SITE_SPILL * self.site
        } else {
            p.reach * self.site
        };
        let score = shift(p.base, v.tanh());
        let kind = p.concepts.first().map_or("unknown kind", |c| c.name());
        let mut reason = String::with_capacity(24 * self.said.len() + 60);
        if self.said.is_empty() {
            reason.push_str("not mentioned: base rate of ");
            reason.push_str(kind);
            reason.push(' ');
            push_fixed(&mut reason, p.base, 100, false);
        }
        for (k, s) in self.said.iter().enumerate() {
            if k > 0 {
                reason.push_str(", ");
            }
            reason.push_str(if s.turned { "except \"" } else { "\"" });
            reason.push_str(&s.words);
            reason.push_str("\" ");
            push_fixed(&mut reason, s.weight, 10, true);
            if s.site {
                reason.push_str(" (site-wide)");
            }
        }
        if !self.said.is_empty() {
            reason.push_str(" (base ");
            push_fixed(&mut reason, p.base, 100, false);
            reason.push_str(", ");
            reason.push_str(kind);
            reason.push(')');
        }
        for (k, (word, field)) in self.named_by.iter().enumerate() {
            reason.push_str(if k == 0 { "; named by \"" } else { ", \"" });
            reason.push_str(word);
            reason.push_str("\" (");
            reason.push_str(field.name());
            reason.push(')');
        }
        push_languages(&mut reason, languages);
        Assessment {
            score,
            reason,
            concerned: self.concerned,
        }
    }
}

/// Appends "; read in Spanish and English".
pub fn push_languages(out: &mut String, languages: &[Language]) {
    out.push_str("; read in ");
    for (k, l) in languages.iter().enumerate() {
        if k > 0 {
            out.push_str(if k + 1 == languages.len() {
                " and "
            } else {
                ", "
            });
        }
        out.push_str(l.name());
    }
}

/// Appends `x` with `log10(scale)` decimals (and a sign if `signed`), without
/// the float formatter: reasons are written for every obstacle of every prompt.
fn push_fixed(out: &mut String, x: f64, scale: i64, signed: bool) {
    let n = (x * scale as f64).round() as i64;
    if n < 0 {
        out.push('-');
    } else if signed {
        out.push('+');
    }
    let (int, frac) = (n.abs() / scale, n.abs() % scale);
    out.push_str(&int.to_string());
    out.push('.');
    let digits = if scale == 10 { 1 } else { 2 };
    let f = frac.to_string();
    for _ in f.len()..digits {
        out.push('0');
    }
    out.push_str(&f);
}
