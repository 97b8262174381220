//! The lexicon's vocabulary: what a word or phrase says about danger, which
//! obstacles it points at, and how it bends the words around it; one
//! vocabulary per language, built once from that language's tables
//! ([`Tongue`]).
//!
//! Weights are signed: positive reads as danger (activity, hazard, fresh
//! material), negative as safety (calm, completion, cured material). Base rates
//! of families follow the object-only posteriors of the source paper
//! (`docs/method.md`, "Object-only posteriors": welding station 0.61, walls 0.41, chair 0.22, ...).

use std::collections::{HashMap, HashSet};
use std::sync::LazyLock;

use super::language::{Language, Tongue};
use super::text::Join;
use super::time::Time;

/// What kind of thing a concept is, which decides how a site-wide remark and
/// an age apply to it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Concept {
    /// Walls, partitions, columns: structure.
    Wall,
    /// Workstations and benches.
    Workstation,
    /// Welding and hot work.
    Welding,
    /// Concrete, cement, screed: cures.
    Cement,
    /// Storage, pallets, racks.
    Storage,
    /// Electrical and mechanical services.
    Services,
    /// Chairs and furniture.
    Furniture,
    /// Grinders.
    Grinder,
    /// Saws and chainsaws.
    Saw,
    /// Tools and machines in general.
    Machinery,
    /// Forklifts, cranes, trucks.
    Vehicle,
    /// Scaffolds and ladders.
    Scaffold,
    /// Trenches, pits, openings.
    Excavation,
    /// Paint and coatings: cure.
    Paint,
    /// Doors, windows, stairs.
    Opening,
}

impl Concept {
    /// The danger a site gives this kind of obstacle when a prompt says nothing
    /// about it.
    pub fn base_rate(self) -> f64 {
        match self {
            Concept::Wall => 0.41,
            Concept::Workstation => 0.45,
            Concept::Welding => 0.61,
            Concept::Cement => 0.42,
            Concept::Storage => 0.41,
            Concept::Services => 0.5,
            Concept::Furniture => 0.22,
            Concept::Grinder => 0.69,
            Concept::Saw => 0.75,
            Concept::Machinery => 0.6,
            Concept::Vehicle => 0.7,
            Concept::Scaffold => 0.55,
            Concept::Excavation => 0.7,
            Concept::Paint => 0.4,
            Concept::Opening => 0.3,
        }
    }

    /// How much a remark about the whole site moves it: people being busy
    /// hardly changes a wall, and a slab's danger is mostly its cure.
    pub fn reach(self) -> f64 {
        match self {
            Concept::Wall | Concept::Opening => 0.3,
            Concept::Storage | Concept::Furniture | Concept::Cement | Concept::Paint => 0.6,
            _ => 1.0,
        }
    }

    /// Whether an age reads as curing time.
    pub fn cures(self) -> bool {
        matches!(self, Concept::Cement | Concept::Paint)
    }

    /// Lower-case name, for reasons.
    pub fn name(self) -> &'static str {
        match self {
            Concept::Wall => "wall",
            Concept::Workstation => "workstation",
            Concept::Welding => "welding",
            Concept::Cement => "cement",
            Concept::Storage => "storage",
            Concept::Services => "services",
            Concept::Furniture => "furniture",
            Concept::Grinder => "grinder",
            Concept::Saw => "saw",
            Concept::Machinery => "machinery",
            Concept::Vehicle => "vehicle",
            Concept::Scaffold => "scaffold",
            Concept::Excavation => "excavation",
            Concept::Paint => "paint",
            Concept::Opening => "opening",
        }
    }
}

/// What a cue word is about, which decides how time and targets treat it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CueClass {
    /// People and work going on (busy, ongoing, working).
    Activity,
    /// A hazard present (sparks, live wires, spills) or a warning.
    Hazard,
    /// Calm, idle, finished, switched off, safe.
    Calm,
    /// The state of a curing material: wet, fresh (danger) or dry, cured (safe).
    State,
    /// An event that starts a cure (poured, cast, painted): its danger is its age.
    Event,
    /// A cure going on (curing, drying, setting): its danger is its age too.
    Process,
}

/// The meaning of one lexicon entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Lex {
    /// A signed danger weight.
    Cue(f64, CueClass),
    /// Flips the next cue: not, no, never, without.
    Negator,
    /// "nobody", "no one": flips the next cue, or alone means no one is there.
    Nobody,
    /// Scales the next cue (very 1.3, slightly 0.5; little −0.5 turns it).
    Modifier(f64),
    /// Scales the whole clause: might, maybe, probably.
    Hedge(f64),
    /// The clause is about the past: present danger counts less.
    Past,
    /// The clause is about the future.
    Future,
    /// The whole site: work zone, site, everywhere.
    Site,
    /// Points at obstacles of this concept.
    Target(Concept),
    /// Points at obstacles of this concept, and is itself a sign of that work
    /// going on ("welding", "grinders") when nothing else is said.
    Working(Concept),
    /// A past participle of work: alone, a cue of this weight and class
    /// (`installiert`, work done, calm; `verlegt`, laid, an event that starts
    /// a cure); in a clause with a [`Lex::Progressive`] auxiliary (`wird
    /// verlegt`), work going on, an activity cue of the same strength.
    Participle(f64, CueClass),
    /// A present passive auxiliary (`wird`, `werden`, `siendo`): the clause's
    /// [`Lex::Participle`]s read as work going on.
    Progressive,
    /// A known word with nothing to say here.
    Neutral,
}

/// A cue of weight `w` and class `c`, for the tables.
pub const fn cue(w: f64, c: CueClass) -> Lex {
    Lex::Cue(w, c)
}

/// Meanings the tables of every language share, so that a word weighs the
/// same in each: a language's table lists its words for each.
pub mod meaning {
    use super::Lex::*;
    use super::{Concept, CueClass::*, Lex, cue};

    /// Crowded, packed: people everywhere.
    pub const CROWDED: &[Lex] = &[cue(1.3, Activity)];
    /// Work going on, in use, running.
    pub const ONGOING: &[Lex] = &[cue(1.2, Activity)];
    /// A verb of work being done: installing, lifting, cutting.
    pub const WORKING: &[Lex] = &[cue(1.0, Activity)];
    /// Work as a noun: an activity, a task.
    pub const WORK: &[Lex] = &[cue(0.5, Activity)];
    /// Work that a word may say is done or going on (German `Arbeiten`, `Betrieb`).
    pub const WORK_DONE_OR_DOING: &[Lex] = &[cue(0.8, Activity)];
    /// People: workers, a crew, someone.
    pub const PEOPLE: &[Lex] = &[cue(0.6, Activity)];
    /// Everyone: people all over the site.
    pub const EVERYONE: &[Lex] = &[Site, cue(0.6, Activity)];
    /// Sparks, fire, live wires.
    pub const FIRE: &[Lex] = &[cue(1.6, Hazard)];
    /// A hazard: unstable, spilled, slippery.
    pub const HAZARD: &[Lex] = &[cue(1.4, Hazard)];
    /// A warning: caution, keep away, no entry.
    pub const WARNING: &[Lex] = &[cue(1.3, Hazard)];
    /// A forklift: a vehicle and a hazard of its own.
    pub const FORKLIFT: &[Lex] = &[Target(Concept::Vehicle), cue(1.2, Hazard)];
    /// Another site vehicle.
    pub const VEHICLE: &[Lex] = &[Target(Concept::Vehicle), cue(0.8, Hazard)];
    /// A curing material still fresh: wet, soft.
    pub const FRESH: &[Lex] = &[cue(1.3, State)];
    /// The event that starts a cure: poured, cast, painted.
    pub const POURED: &[Lex] = &[cue(1.1, Event)];
    /// A cure going on: curing, drying.
    pub const CURING: &[Lex] = &[cue(1.0, Process)];
    /// A cure done: dry, hardened, walkable.
    pub const CURED: &[Lex] = &[cue(-1.3, State)];
    /// Empty, idle, switched off.
    pub const EMPTY: &[Lex] = &[cue(-1.4, Calm)];
    /// Finished, completed, done.
    pub const FINISHED: &[Lex] = &[cue(-1.4, Calm)];
    /// Quiet, closed, gone home, safe.
    pub const QUIET: &[Lex] = &[cue(-1.2, Calm)];
    /// Fine, normal, stable.
    pub const FINE: &[Lex] = &[cue(-0.6, Calm)];
    /// A negation.
    pub const NOT: &[Lex] = &[Negator];
    /// No one there.
    pub const NOBODY: &[Lex] = &[Nobody];
    /// Very, a lot of.
    pub const VERY: &[Lex] = &[Modifier(1.3)];
    /// Still.
    pub const STILL: &[Lex] = &[Modifier(1.15)];
    /// Fairly, mostly.
    pub const FAIRLY: &[Lex] = &[Modifier(0.85)];
    /// Slightly, a few, only.
    pub const SLIGHTLY: &[Lex] = &[Modifier(0.5)];
    /// Little, hardly.
    pub const LITTLE: &[Lex] = &[Modifier(-0.5)];
    /// Maybe, might.
    pub const MAYBE: &[Lex] = &[Hedge(0.6)];
    /// Probably, it seems.
    pub const PROBABLY: &[Lex] = &[Hedge(0.85)];
    /// The past.
    pub const BEFORE: &[Lex] = &[Past];
    /// The future.
    pub const LATER: &[Lex] = &[Future];
    /// The whole site.
    pub const SITE: &[Lex] = &[Site];
    /// Walls and structure.
    pub const WALL: &[Lex] = &[Target(Concept::Wall)];
    /// Workstations and benches.
    pub const WORKSTATION: &[Lex] = &[Target(Concept::Workstation)];
    /// Welding, and a sign of it going on.
    pub const WELDING: &[Lex] = &[Working(Concept::Welding)];
    /// Concrete, cement, screed, floors.
    pub const CEMENT: &[Lex] = &[Target(Concept::Cement)];
    /// Storage, pallets, racks.
    pub const STORAGE: &[Lex] = &[Target(Concept::Storage)];
    /// Electrical and mechanical services, and a sign of that work.
    pub const SERVICES: &[Lex] = &[Working(Concept::Services)];
    /// Chairs and furniture.
    pub const FURNITURE: &[Lex] = &[Target(Concept::Furniture)];
    /// Grinders, and grinding.
    pub const GRINDER: &[Lex] = &[Working(Concept::Grinder)];
    /// Saws, and sawing.
    pub const SAW: &[Lex] = &[Working(Concept::Saw)];
    /// Machines and tools, and their use.
    pub const MACHINERY: &[Lex] = &[Working(Concept::Machinery)];
    /// Scaffolds and ladders.
    pub const SCAFFOLD: &[Lex] = &[Target(Concept::Scaffold)];
    /// Trenches, pits, openings in the floor.
    pub const EXCAVATION: &[Lex] = &[Target(Concept::Excavation)];
    /// Paint and coatings, and painting.
    pub const PAINT: &[Lex] = &[Working(Concept::Paint)];
    /// Doors, windows, stairs.
    pub const OPENING: &[Lex] = &[Target(Concept::Opening)];
    /// A wording whose words mean something else alone ("esta mañana" is
    /// this morning, "mañana" tomorrow): known, with nothing to say.
    pub const IDIOM: &[Lex] = &[Neutral];
    /// A participle of work done, or being done after a present passive.
    pub const DONE: &[Lex] = &[Participle(-1.2, Calm)];
    /// Laid (screed, cable): a pour, or laying going on after a present passive.
    pub const LAID: &[Lex] = &[Participle(1.1, Event)];
    /// Welded: welding, done or (after a present passive) going on.
    pub const WELDED: &[Lex] = &[Working(Concept::Welding), Participle(-1.0, Calm)];
    /// A present passive auxiliary.
    pub const PASSIVE: &[Lex] = &[Progressive];
}

/// The words after the first (folded), what they mean, and the whole wording
/// as written.
pub type Wording = (Vec<String>, &'static [Lex], &'static str);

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
    pub time: Time,
    /// In a language that compounds, every start (three letters or more) of
    /// a listed single word: where a compound's part may still be growing.
    pub stems: HashSet<String>,
}

static VOCABULARIES: LazyLock<[Vocabulary; 3]> =
    LazyLock::new(|| Language::ALL.map(|l| Vocabulary::of(l.tongue())));

/// The vocabulary of `language`, built on first use.
pub fn vocabulary(language: Language) -> &'static Vocabulary {
    &VOCABULARIES[language.index()]
}

impl Vocabulary {
    fn of(tongue: &'static Tongue) -> Vocabulary {
        type Phrases = HashMap<String, Vec<Wording>>;
        let fold = |w: &str| tongue.fold(w).into_owned();
        let add = |phrases: &mut Phrases, wording: &'static str, meaning: &'static [Lex]| {
            let mut words = wording.split(' ').map(fold);
            let first = words.next().expect("a wording has a word");
            phrases
                .entry(first)
                .or_default()
                .push((words.collect(), meaning, wording));
        };
        let mut phrases = Phrases::new();
        for (wordings, meaning) in tongue.entries {
            for wording in wordings.split('|') {
                add(&mut phrases, wording, meaning);
            }
        }
        for word in tongue.neutral.split_whitespace() {
            if !phrases
                .get(&fold(word))
                .is_some_and(|v| v.iter().any(|(r, _, _)| r.is_empty()))
            {
                add(&mut phrases, word, &[Lex::Neutral]);
            }
        }
        for v in phrases.values_mut() {
            v.sort_by_key(|(rest, _, _)| std::cmp::Reverse(rest.len()));
        }
        let mut by_initial: HashMap<char, Vec<String>> = HashMap::new();
        for (first, v) in &phrases {
            let meaningful = v
                .iter()
                .any(|(rest, m, _)| rest.is_empty() && m.first() != Some(&Lex::Neutral));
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
            (tongue.joins.iter().map(|j| (j, Join::Statement)))
                .chain(tongue.exceptions.iter().map(|j| (j, Join::Exception)))
                .map(|(j, kind)| (j.split(' ').map(fold).collect(), kind))
                .collect();
        joins.sort_by_key(|(w, _)| std::cmp::Reverse(w.len()));
        let time = Time::of(tongue);
        let stems = if tongue.compound_links.is_some() {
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
    pub fn lookup(&self, words: &[&str]) -> Option<(usize, &'static [Lex], &'static str)> {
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
    use super::Lex::*;
    use super::*;
    use CueClass::*;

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
