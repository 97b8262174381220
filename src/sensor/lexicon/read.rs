//! Reading one clause: what it is about (obstacles named by id, by their own
//! words or by a kind of thing, or the whole site), the cues it gives with
//! negation, degree, hedges and tense applied, and the age it states; then
//! what that says about each obstacle.

use std::borrow::Cow;
use std::collections::BTreeSet;
use std::rc::Rc;

use super::evidence::{Evidence, Said};
use super::languages::Language;
use super::meaning::{Concept, CueClass, Meaning};
use super::profile::{self, Field, Profile, Site};
use super::text::{Clause, Token};
use super::time::{Age, curing_weight};
use super::vocabulary::vocabulary;

/// Weight left of present danger said of the past ("was busy") and of the
/// future ("welding tomorrow"): the robot drives now.
const PAST: f64 = 0.5;
const FUTURE: f64 = 0.4;
/// A negation reaches this many words ahead.
const NEGATION_REACH: usize = 4;
/// What a negation leaves of the cue it turns, with the sign turned.
const NEGATED: f64 = -0.8;

/// One cue read in a clause, with negation and degree applied.
#[derive(Debug, Clone, PartialEq)]
pub struct ClauseCue {
    /// Its weight, signed: positive danger, negative safety.
    weight: f64,
    /// What it is about, which decides how tense and age treat it.
    class: CueClass,
    /// The wording that gave it, for the reason.
    words: &'static str,
    /// Read off the clause before an `except`, turned.
    turned: bool,
    /// Turned by a negation already.
    negated: bool,
}

impl ClauseCue {
    /// The cue turned, as an `except` clause reads the clause before it.
    pub fn opposite(&self) -> ClauseCue {
        ClauseCue {
            weight: -self.weight,
            turned: true,
            ..self.clone()
        }
    }
}

/// What one clause says.
#[derive(Debug, Clone, Default)]
pub struct ClauseReading {
    /// The obstacles it names, by their place in the site.
    pub targets: BTreeSet<usize>,
    /// The rooms it names (their zones), and what stands in them: where
    /// the clause says it happens.
    rooms: BTreeSet<usize>,
    within: BTreeSet<usize>,
    /// The word that named each obstacle named, and the field it matched.
    by: Vec<(usize, Cow<'static, str>, Field)>,
    /// Whether it speaks of the whole site.
    pub site: bool,
    /// Names things the site does not have ("the electricians are busy" on a
    /// site with no services): read as a remark about the site, weakly.
    pub foreign: bool,
    /// The cues it gives, in order, negation and degree applied.
    pub cues: Vec<ClauseCue>,
    /// Activity implied by naming a kind of work ("welding today"), used only
    /// when the clause has no cue of its own: (obstacle, weight).
    pub fallback: Vec<(usize, f64)>,
    /// What its strongest hedge leaves of it (1 unhedged, `maybe` 0.6).
    hedge: f64,
    /// It speaks of the past ("was busy"): present danger counts less.
    past: bool,
    /// It speaks of the future ("welding tomorrow"): present danger counts less.
    future: bool,
    /// The age it states.
    pub age: Option<Age>,
    /// It has a present passive auxiliary (`wird verlegt`).
    progressive: bool,
    /// Which of `cues` are participles of work ([`Meaning::Participle`]).
    done: Vec<usize>,
}

/// A negation waiting for the cue it governs.
#[derive(Debug, Clone, Copy)]
struct Pending {
    /// Where the negation stands among the clause's tokens.
    at: usize,
    /// It was `nobody` (no one there), not a plain `not`.
    nobody: bool,
    /// A thing was named after it ("no welders"): if no cue follows, that
    /// thing is absent.
    named: bool,
    /// How many cues the clause had when it came: in a language whose
    /// negation may follow its verb, the ones it turns if none follows.
    after: usize,
}

impl ClauseReading {
    /// What `clause`, in `language`, says about the obstacles of `site`.
    pub fn of(clause: &Clause, language: Language, site: &Site) -> ClauseReading {
        let profiles = &site.profiles;
        let vocab = vocabulary(language);
        let tokens = profile::split_compounds(&clause.tokens, site, language);
        let tokens: &[Token] = &tokens;
        let mut read = ClauseReading {
            hedge: 1.0,
            age: vocab.time.age(tokens, language.table()),
            ..Default::default()
        };
        // Typos and unlisted inflections read as the word they stand for.
        // Numbers read as "#", which no wording holds, so none spans them.
        let words: Vec<Cow<'_, str>> = tokens
            .iter()
            .map(|t| {
                t.word().map_or(Cow::Borrowed("#"), |w| {
                    profile::normalise(w, site, language)
                })
            })
            .collect();
        let words: Vec<&str> = words.iter().map(|w| w.as_ref()).collect();
        let mut negation: Option<Pending> = None;
        let mut degree = 1.0;
        let mut i = 0;
        while i < tokens.len() {
            if let Some(expired) = negation.filter(|p| i > p.at + NEGATION_REACH) {
                read.absent(expired, language);
                negation = None;
            }
            if let Some(n) = read.named_by_id(tokens, i, profiles, language) {
                negation = negation.map(|p| Pending { named: true, ..p });
                i += n;
                continue;
            }
            let run = &words[i..];
            let word = run[0];
            if word == "#" {
                i += 1;
                continue;
            }
            let Some((n, meaning, wording)) = vocab.lookup(run) else {
                if read.named_by_word(word, site, language) {
                    negation = negation.map(|p| Pending { named: true, ..p });
                }
                i += 1;
                continue;
            };
            for m in meaning {
                match *m {
                    Meaning::Cue(w, class) => {
                        read.push_cue(w * degree, class, wording, negation.take().is_some());
                        degree = 1.0;
                    }
                    Meaning::Participle(w, class) => {
                        read.done.push(read.cues.len());
                        let negated = negation.take().is_some();
                        read.push_cue(w * degree, class, wording, negated);
                        degree = 1.0;
                    }
                    Meaning::Progressive => read.progressive = true,
                    Meaning::Negator | Meaning::Nobody => {
                        if let Some(p) = negation.take() {
                            read.absent(p, language);
                        }
                        negation = Some(Pending {
                            at: i,
                            nobody: matches!(m, Meaning::Nobody),
                            named: false,
                            after: read.cues.len(),
                        });
                    }
                    Meaning::Modifier(f) => degree *= f,
                    Meaning::Hedge(f) => read.hedge = read.hedge.min(f),
                    Meaning::Past => read.past = true,
                    Meaning::Future => read.future = true,
                    Meaning::Site => read.site = true,
                    Meaning::Target(c) | Meaning::Working(c) => {
                        let named =
                            read.named_by_concept(c, wording, &words[i..i + n], site, language);
                        if let (Meaning::Working(_), false) = (m, named.is_empty()) {
                            read.fallback.extend(named.iter().map(|o| (*o, 0.8)));
                        }
                        negation = negation.map(|p| Pending { named: true, ..p });
                    }
                    Meaning::Neutral => {}
                }
            }
            i += n;
        }
        if let Some(p) = negation {
            read.absent(p, language);
        }
        read.place();
        if read.progressive {
            // "wird verlegt": the participle is work going on, not work done.
            for &k in &read.done {
                let h = &mut read.cues[k];
                let sign = if h.negated { -1.0 } else { 1.0 };
                h.weight = sign * h.weight.abs();
                h.class = CueClass::Activity;
            }
        }
        read
    }

    fn push_cue(&mut self, weight: f64, class: CueClass, words: &'static str, negated: bool) {
        self.cues.push(ClauseCue {
            weight: if negated { weight * NEGATED } else { weight },
            class,
            words,
            turned: false,
            negated,
        });
    }

    /// A negation that governed no cue: "nobody" means no one is there, and
    /// "no welders" means no welders; in a language whose negation may follow
    /// its verb ("die Schweißer arbeiten nicht", "heute arbeitet niemand"), it
    /// turns the cues before it, or says the work named before it is absent;
    /// else a bare "not" says nothing.
    fn absent(&mut self, p: Pending, language: Language) {
        if language.table().negation_after && !p.named && self.turn_before(p.after) {
            return;
        }
        if p.nobody || p.named {
            self.push_cue(
                -1.3,
                CueClass::Calm,
                if p.nobody { "nobody" } else { "none" },
                false,
            );
        } else if language.table().negation_after && !self.fallback.is_empty() {
            self.push_cue(-1.3, CueClass::Calm, "none", false);
        }
    }

    /// Turns the cues before the first `n` not yet turned by a negation;
    /// whether there were any.
    fn turn_before(&mut self, n: usize) -> bool {
        let mut turned = false;
        for h in self.cues[..n].iter_mut().filter(|h| !h.negated) {
            h.weight *= NEGATED;
            h.negated = true;
            turned = true;
        }
        turned
    }

    fn named_by_id(
        &mut self,
        tokens: &[Token],
        i: usize,
        profiles: &[Rc<Profile>],
        language: Language,
    ) -> Option<usize> {
        let vocab = vocabulary(language);
        let mut longest = None;
        for (o, p) in profiles.iter().enumerate() {
            let n = p.id.len();
            // A one-word id that is also a word ("target") is not a name.
            let is_word = n == 1
                && p.id[0]
                    .word()
                    .is_some_and(|w| w.len() < 3 || vocab.knows(w));
            if n > 0 && !is_word && tokens.get(i..i + n) == Some(&p.id[..]) {
                self.targets.insert(o);
                self.by.push((o, Cow::Borrowed("its id"), Field::Id));
                longest = longest.max(Some(n));
            }
        }
        longest
    }

    fn named_by_word(&mut self, word: &str, site: &Site, language: Language) -> bool {
        let named = site.named(language, word);
        self.targets.extend(named.iter().copied());
        let singular = language.table().singular(word);
        for &o in named {
            let field = site.profiles[o]
                .field_of_word(language, singular)
                .unwrap_or(Field::Name);
            self.by.push((o, Cow::Owned(word.to_string()), field));
        }
        !named.is_empty()
    }

    /// Names the obstacles of kind `c`, which `wording` (the clause's
    /// `words`, in `language`) points at; of them, those whose own names
    /// hold the word itself when there are any ("sofas" are the sofas among
    /// the furniture, "furniture" all of it).
    fn named_by_concept(
        &mut self,
        c: Concept,
        wording: &'static str,
        words: &[&str],
        site: &Site,
        language: Language,
    ) -> Vec<usize> {
        let profiles = &site.profiles;
        let mut named: Vec<usize> = profiles
            .iter()
            .enumerate()
            .filter(|(_, p)| p.concepts.contains(&c))
            .map(|(o, _)| o)
            .collect();
        if let [word] = words {
            let own = site.named(language, word);
            let specific: Vec<usize> = named.iter().copied().filter(|o| own.contains(o)).collect();
            if !specific.is_empty() {
                named = specific;
            }
        }
        let within: Vec<usize> = if c.is_room() {
            profiles
                .iter()
                .enumerate()
                .filter(|(_, p)| p.rooms.contains(&c))
                .map(|(o, _)| o)
                .collect()
        } else {
            Vec::new()
        };
        if named.is_empty() && within.is_empty() {
            self.foreign = true;
        }
        for &o in &named {
            self.by
                .push((o, Cow::Borrowed(wording), profiles[o].field_of(c)));
        }
        for &o in &within {
            self.by.push((o, Cow::Borrowed(wording), Field::Room));
        }
        if c.is_room() {
            self.rooms.extend(named.iter().copied());
            self.within.extend(within.iter().copied());
        } else {
            self.targets.extend(named.iter().copied());
        }
        named
    }

    /// Where the clause says it happens narrows what it names: "the chairs
    /// in the kitchen" are the chairs standing in it. A room named alone
    /// ("the kitchen is busy") is its zone and what stands in it; a room
    /// and things none of which stand in it are both meant.
    fn place(&mut self) {
        if self.rooms.is_empty() && self.within.is_empty() {
            return;
        }
        let inside: BTreeSet<usize> = self.targets.intersection(&self.within).copied().collect();
        if inside.is_empty() {
            self.targets.append(&mut self.rooms);
            self.targets.append(&mut self.within);
        } else {
            self.targets = inside;
        }
    }

    /// Adds the clause's evidence about obstacle `o` to `e`: `site` when it
    /// reaches `o` as a remark about the whole site, weighted by `scope`.
    fn add_about(&self, o: usize, p: &Profile, e: &mut Evidence, site: Option<f64>) {
        let named = site.is_none();
        let scale = self.hedge * site.unwrap_or(1.0);
        let mut say = |words: Cow<'static, str>, w: f64, turned: bool| {
            let w = w * scale;
            if named {
                e.specific += w;
                e.named = true;
            } else {
                e.site += w;
            }
            e.said.push(Said {
                words,
                weight: w,
                site: !named,
                turned,
            });
        };
        let aged = self.age.as_ref().filter(|a| {
            p.cures
                && ((a.counted && named)
                    || self
                        .cues
                        .iter()
                        .any(|h| matches!(h.class, CueClass::Event | CueClass::Process)))
        });
        for h in &self.cues {
            let w = match h.class {
                CueClass::Event | CueClass::Process if aged.is_some() => continue,
                // A pour planned for tomorrow is not wet concrete today.
                CueClass::Event | CueClass::Process if h.weight > 0.0 && self.future => {
                    FUTURE * h.weight * if p.cures { 1.0 } else { 0.3 }
                }
                CueClass::Event | CueClass::Process if !p.cures => 0.3 * h.weight,
                CueClass::Activity | CueClass::Hazard if h.weight > 0.0 && self.past => {
                    PAST * h.weight
                }
                CueClass::Activity | CueClass::Hazard if h.weight > 0.0 && self.future => {
                    FUTURE * h.weight
                }
                _ => h.weight,
            };
            say(Cow::Borrowed(h.words), w, h.turned);
        }
        if let Some(a) = aged {
            say(Cow::Owned(a.phrase.clone()), curing_weight(a.days), false);
        }
        if self.cues.is_empty() {
            let tense = match (self.past, self.future) {
                (true, _) => PAST,
                (_, true) => FUTURE,
                _ => 1.0,
            };
            // Named twice ("welders welded") is still one sign of the work.
            let implied = self
                .fallback
                .iter()
                .filter(|(x, _)| *x == o)
                .map(|(_, w)| w * tense)
                .fold(0.0, f64::max);
            if implied > 0.0 {
                say(Cow::Borrowed("named as work going on"), implied, false);
            }
        }
    }

    /// Adds what the clause says to the evidence of each obstacle it reaches.
    /// A clause concerns what it names and, said of the whole site, every
    /// obstacle; one about things the site does not have concerns none,
    /// though the paper's reading lets it reach them all weakly.
    pub fn record(&self, profiles: &[Rc<Profile>], evidence: &mut [Evidence]) {
        let named = !self.targets.is_empty();
        let scope = if named || self.site { 1.0 } else { 0.5 };
        for (o, p) in profiles.iter().enumerate() {
            if self.targets.contains(&o) {
                self.add_about(o, p, &mut evidence[o], None);
                let e = &mut evidence[o];
                e.concerned = true;
                if let Some((_, word, field)) = self.by.iter().find(|(x, ..)| *x == o)
                    && !e.named_by.iter().any(|(w, f)| w == word && f == field)
                {
                    e.named_by.push((word.clone(), *field));
                }
            } else if !named || self.site {
                self.add_about(o, p, &mut evidence[o], Some(scope));
                evidence[o].concerned |= self.site;
            }
        }
    }
}
