//! What the lexicon knows of one obstacle before reading a prompt: the kinds
//! of thing it is, its own words in each language, the kinds of room it
//! stands in, its id, its base rate and how far a site-wide remark reaches
//! it; and how a prompt's words are read against a site's obstacles (typos,
//! inflections, compounds of their words). A score starts from the base rate
//! and is moved by [`shift`].
//!
//! An obstacle's words come, in this order, from its IFC class
//! (`classes.rs`), its type and family, its name, its material (in any
//! language read), and the room it stands in. The class, when it says what
//! a thing is, decides its kind (base rate, reach, whether it cures); the
//! words of its names add the kinds they name (a counter top "w Sink Hole"
//! answers to sinks too) and point at it by themselves ("Wendeltreppe").

use std::borrow::Cow;
use std::cell::RefCell;
use std::collections::{BTreeSet, HashMap, HashSet};
use std::rc::Rc;

use super::classes;
use super::clauses::{clauses, clauses_in};
use super::languages::Language;
use super::meaning::{Concept, Meaning};
use super::text::{Clause, Token};
use super::vocabulary::{correct, vocabulary};
use super::{detect, forms};
use crate::sensor::ObstacleBrief;

/// Base rate of an obstacle whose family and name match no known kind.
const UNKNOWN_BASE_RATE: f64 = 0.4;

/// Which of an obstacle's fields a word that names it comes from: the
/// observation's reasons say it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    /// Its IFC class.
    Class,
    /// Its type or family.
    Family,
    /// Its name.
    Name,
    /// Its material.
    Material,
    /// The room it stands in.
    Room,
    /// Its id, written out.
    Id,
}

impl Field {
    /// The field, as reasons name it.
    pub fn name(self) -> &'static str {
        match self {
            Field::Class => "class",
            Field::Family => "type",
            Field::Name => "name",
            Field::Material => "material",
            Field::Room => "room",
            Field::Id => "id",
        }
    }
}

/// What the lexicon knows of one obstacle before reading the prompt.
#[derive(Debug, Clone)]
pub struct Profile {
    /// The kinds of thing it is, its kind first: what a prompt's words for
    /// a kind of thing reach.
    pub concepts: Vec<Concept>,
    /// The kinds of room it stands in, from its room's name: a prompt about
    /// the kitchen reaches what stands in it.
    pub rooms: Vec<Concept>,
    /// Per language (by [`Language::index`]), the singular words of its family,
    /// name and material that point at it, folded.
    pub words: [Vec<String>; Language::COUNT],
    /// The field each of `words` comes from, in the same order.
    word_fields: [Vec<Field>; Language::COUNT],
    /// The field that first gave each of `concepts`.
    sources: Vec<(Concept, Field)>,
    /// Its id as tokens, to find it named verbatim.
    pub id: Vec<Token>,
    /// Danger before anyone speaks.
    pub base: f64,
    /// How much a site-wide remark moves it.
    pub reach: f64,
    /// Whether an age reads as curing time.
    pub cures: bool,
}

/// Profiles kept per thread: a session's obstacles are read again with every
/// prompt, and a profile depends only on the obstacle's [`words_of`].
/// Above the default obstacle limit (10,000), so that a whole site fits: a
/// cache smaller than the site would be cleared in the middle of every read.
const PROFILE_CACHE: usize = 16_384;

/// The fields of an obstacle a profile is made from: id, family, name, IFC
/// class, material and room, absent ones empty.
type Words = [String; 6];

/// A cached profile and the obstacle words it was made from.
type CachedProfile = (Words, Rc<Profile>);

/// What a profile of `o` is made from.
fn words_of(o: &ObstacleBrief) -> [&str; 6] {
    fn or_empty(s: &Option<String>) -> &str {
        s.as_deref().unwrap_or("")
    }
    [
        &o.id,
        &o.family,
        &o.name,
        or_empty(&o.ifc_class),
        or_empty(&o.material),
        or_empty(&o.room),
    ]
}

thread_local! {
    static PROFILES: RefCell<HashMap<u64, CachedProfile>> = RefCell::new(HashMap::new());
}

/// What the words of an obstacle's family and name say, gathered.
#[derive(Default)]
struct Gathered {
    concepts: BTreeSet<Concept>,
    /// The field being read, and the field each concept came from first.
    field: Option<Field>,
    sources: Vec<(Concept, Field)>,
    /// Cue weights the family gives itself ("dry", "live").
    own: f64,
}

impl Profile {
    /// The profile of `o`, from this thread's cache when it was made before.
    pub fn cached(o: &ObstacleBrief) -> Rc<Profile> {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        let words = words_of(o);
        words.hash(&mut h);
        let key = h.finish();
        PROFILES.with(|cache| {
            let mut cache = cache.borrow_mut();
            if let Some((kept, p)) = cache.get(&key)
                && kept.iter().zip(words).all(|(k, w)| k == w)
            {
                return p.clone();
            }
            if cache.len() >= PROFILE_CACHE {
                cache.clear();
            }
            let p = Rc::new(Profile::of(o));
            cache.insert(key, (words.map(str::to_string), p.clone()));
            p
        })
    }

    fn of(o: &ObstacleBrief) -> Profile {
        let named = [
            (Field::Family, Some(&o.family)),
            (Field::Name, Some(&o.name)),
            (Field::Material, o.material.as_ref()),
        ];
        let mut gathered = Gathered::default();
        let read = Language::ALL.map(|l| {
            let mut words = Vec::new();
            for (field, text) in named {
                gathered.field = Some(field);
                for clause in clauses_in(text.map_or("", String::as_str), l) {
                    gathered.read(&clause, l, &mut words);
                }
            }
            words
        });
        let word_fields = read
            .each_ref()
            .map(|ws| ws.iter().map(|(_, f)| *f).collect());
        let words = read.map(|ws| ws.into_iter().map(|(w, _)| w).collect());
        let mut room = Gathered::default();
        for l in Language::ALL {
            for clause in clauses_in(o.room.as_deref().unwrap_or(""), l) {
                room.read(&clause, l, &mut Vec::new());
            }
        }
        let class = o.ifc_class.as_deref().map_or(&[][..], classes::concepts);
        let mut sources: Vec<(Concept, Field)> = class.iter().map(|c| (*c, Field::Class)).collect();
        sources.extend(gathered.sources.iter().filter(|(c, _)| !class.contains(c)));
        // Fabric words in the name of furniture or a fixture say how it is
        // mounted ("Double Door-Wall" cabinet), not what it is; a room may
        // be named by any ("Stair").
        let keeps = |c: &Concept| {
            class.is_empty() || class.iter().any(|k| k.is_fabric() || k.is_room()) || !c.is_fabric()
        };
        sources.retain(|(c, f)| *f == Field::Class || keeps(c));
        let mut concepts: Vec<Concept> = class.to_vec();
        concepts.extend(
            gathered
                .concepts
                .iter()
                .filter(|c| !class.contains(c) && keeps(c)),
        );
        // The class decides the kind; names decide it only without one.
        let kind: &[Concept] = if class.is_empty() { &concepts } else { class };
        let base = kind
            .iter()
            .map(|c| c.base_rate())
            .fold(None, |m: Option<f64>, b| Some(m.map_or(b, |m| m.max(b))))
            .unwrap_or(UNKNOWN_BASE_RATE);
        // A family that says "dry" or "live" of itself shifts its base rate a little.
        let base = shift(base, (0.3 * gathered.own).tanh());
        let reach = if kind.is_empty() {
            1.0
        } else {
            kind.iter().map(|c| c.reach()).fold(0.0, f64::max)
        };
        Profile {
            reach,
            cures: kind.iter().any(|c| c.cures()),
            rooms: room.concepts.into_iter().filter(|c| c.is_room()).collect(),
            sources,
            word_fields,
            id: clauses(&o.id).into_iter().flat_map(|c| c.tokens).collect(),
            concepts,
            words,
            base,
        }
    }
}

impl Profile {
    /// The field that gave concept `c` ([`Field::Room`] when only the room
    /// it stands in does).
    pub fn field_of(&self, c: Concept) -> Field {
        self.sources
            .iter()
            .find(|(k, _)| *k == c)
            .map_or(Field::Room, |(_, f)| *f)
    }

    /// The field own word `word` (singular, folded, in `language`) comes
    /// from, if it is one.
    pub fn field_of_word(&self, language: Language, word: &str) -> Option<Field> {
        let l = language.index();
        self.words[l]
            .iter()
            .position(|w| w == word)
            .map(|i| self.word_fields[l][i])
    }
}

/// A site's obstacles as the lexicon reads them: their profiles, in order,
/// and, per language, an index of the words that point at them.
pub struct Site {
    /// One profile per obstacle, in the site's order.
    pub profiles: Vec<Rc<Profile>>,
    /// The words of each obstacle's profile, to know the site again.
    keys: Vec<Words>,
    /// Per language: an obstacle's own word → the obstacles it points at.
    words: [HashMap<String, Vec<usize>>; Language::COUNT],
    /// The words of the obstacles' ids.
    ids: HashSet<String>,
    /// Which languages know each word seen in this site's prompts (`None`
    /// for the site's own words): looked up once, not once a prompt.
    known_by: RefCell<HashMap<String, Option<[bool; Language::COUNT]>>>,
}

/// Words whose languages a site remembers, at most: past it, it forgets.
const KNOWN_BY_KEPT: usize = 65_536;

thread_local! {
    /// The site read last on this thread: a session's prompts read one site
    /// again and again, and its index costs more than a prompt.
    static LAST_SITE: RefCell<Option<Rc<Site>>> = const { RefCell::new(None) };
}

impl Site {
    /// The site of `obstacles`, from this thread's last one when it is the same.
    pub fn of(obstacles: &[ObstacleBrief]) -> Rc<Site> {
        LAST_SITE.with(|last| {
            let mut last = last.borrow_mut();
            if let Some(site) = last.as_ref()
                && site.keys.len() == obstacles.len()
                && site
                    .keys
                    .iter()
                    .zip(obstacles)
                    .all(|(kept, o)| kept.iter().zip(words_of(o)).all(|(k, w)| k == w))
            {
                return site.clone();
            }
            let site = Rc::new(Site::index(obstacles));
            *last = Some(site.clone());
            site
        })
    }

    fn index(obstacles: &[ObstacleBrief]) -> Site {
        let profiles: Vec<Rc<Profile>> = obstacles.iter().map(Profile::cached).collect();
        let mut words: [HashMap<String, Vec<usize>>; Language::COUNT] = Default::default();
        let mut ids = HashSet::new();
        for (o, p) in profiles.iter().enumerate() {
            for l in Language::ALL {
                for w in &p.words[l.index()] {
                    let named = words[l.index()].entry(w.clone()).or_default();
                    if named.last() != Some(&o) {
                        named.push(o);
                    }
                }
            }
            ids.extend(p.id.iter().filter_map(Token::word).map(str::to_string));
        }
        Site {
            profiles,
            keys: obstacles
                .iter()
                .map(|o| words_of(o).map(str::to_string))
                .collect(),
            words,
            ids,
            known_by: RefCell::new(HashMap::new()),
        }
    }

    /// Which languages know `word` (lower case, as written), or `None` for
    /// a word of the site's own.
    pub fn known_by(&self, word: &str) -> Option<[bool; Language::COUNT]> {
        if let Some(k) = self.known_by.borrow().get(word) {
            return *k;
        }
        let own = Language::ALL
            .iter()
            .any(|l| self.owned(*l, &l.table().fold(word)));
        let k = (!own).then(|| detect::known_by(word));
        let mut known_by = self.known_by.borrow_mut();
        if known_by.len() >= KNOWN_BY_KEPT {
            known_by.clear();
        }
        known_by.insert(word.to_string(), k);
        k
    }

    /// The obstacles `word` (folded, in `language`) is an own word of.
    pub fn named(&self, language: Language, word: &str) -> &[usize] {
        let w = language.table().singular(word);
        self.words[language.index()]
            .get(w)
            .map_or(&[], |v| v.as_slice())
    }

    /// Whether `word` (folded, in `language`) is an obstacle's own word.
    pub fn owns(&self, language: Language, word: &str) -> bool {
        !self.named(language, word).is_empty()
    }

    /// Whether `word` (folded, in `language`) belongs to the site, not to a
    /// language: an obstacle's own word, or a word of an id.
    pub fn owned(&self, language: Language, word: &str) -> bool {
        self.owns(language, word) || self.ids.contains(word)
    }

    /// Every own word of the site in `language`.
    pub fn words(&self, language: Language) -> impl Iterator<Item = &str> {
        self.words[language.index()].keys().map(String::as_str)
    }
}

impl Gathered {
    /// Adds kind `c`, read in `field`, keeping the first field that gave it.
    fn kind(&mut self, c: Concept, field: Field) {
        if self.concepts.insert(c) {
            self.sources.push((c, field));
        }
    }

    /// Reads one clause of an obstacle's family, name, material or room in `language`,
    /// adding the words that point at it to `words`. A word's meaning counts
    /// in the first language of [`Language::ALL`] that lists it, so a family
    /// in English reads as it always has.
    fn read(&mut self, clause: &Clause, language: Language, words: &mut Vec<(String, Field)>) {
        let field = self.field.unwrap_or(Field::Name);
        let table = language.table();
        let english = vocabulary(Language::English);
        let raw: Vec<&str> = clause.tokens.iter().filter_map(Token::word).collect();
        let ws: Vec<Cow<'_, str>> = raw.iter().map(|w| table.fold(w)).collect();
        let ws: Vec<&str> = ws.iter().map(|w| w.as_ref()).collect();
        let mut i = 0;
        while i < ws.len() {
            let (n, meaning) = meaning_at(&ws[i..], language);
            let decides = language == Language::English || english.lookup(&raw[i..]).is_none();
            for m in meaning.iter().filter(|_| decides) {
                match m {
                    Meaning::Target(c) | Meaning::Working(c) => self.kind(*c, field),
                    Meaning::Cue(w, _) => self.own += w,
                    _ => {}
                }
            }
            let pointing = meaning.is_empty()
                || meaning
                    .iter()
                    .any(|m| matches!(m, Meaning::Target(_) | Meaning::Working(_)));
            for w in &ws[i..i + n] {
                if pointing && w.len() >= 3 {
                    words.push((table.singular(w).to_string(), field));
                }
            }
            i += n;
        }
    }
}

/// What the words at the start of `ws` (folded) mean in `language`: the
/// longest wording there, else an inflection of a listed word, else the
/// meanings of a compound's parts; how many words that took.
fn meaning_at(ws: &[&str], language: Language) -> (usize, Vec<Meaning>) {
    let table = language.table();
    let vocab = vocabulary(language);
    if let Some((n, meaning, _)) = vocab.lookup(ws) {
        return (n, meaning.to_vec());
    }
    if let Some(listed) = forms::inflected(ws[0], table, vocab)
        && let Some((_, meaning, _)) = vocab.lookup(&[listed.as_str()])
    {
        return (1, meaning.to_vec());
    }
    let parts = forms::compound(ws[0], table, vocab, &|_| false).unwrap_or_default();
    let meaning = parts
        .iter()
        .flat_map(|p| {
            let p = forms::inflected(p, table, vocab).unwrap_or_else(|| p.clone());
            vocab
                .lookup(&[p.as_str()])
                .map(|(_, m, _)| m.to_vec())
                .unwrap_or_default()
        })
        .filter(|m| !matches!(m, Meaning::Neutral))
        .collect();
    (1, meaning)
}

/// `word` as the lexicon should read it in `language`, folded: itself when
/// known (to the lexicon or as an obstacle's word), else a listed inflection
/// ("crowding" → "crowded"), else the one known word within a typo of it.
pub fn normalise<'a>(word: &'a str, site: &Site, language: Language) -> Cow<'a, str> {
    let table = language.table();
    let vocab = vocabulary(language);
    let word = table.fold(word);
    if vocab.words.contains(word.as_ref()) || site.owns(language, &word) {
        return word;
    }
    if let Some(listed) = forms::inflected(&word, table, vocab) {
        return Cow::Owned(listed);
    }
    let Some(initial) = word.chars().next() else {
        return word;
    };
    let known = vocab
        .by_initial
        .get(&initial)
        .map(|v| v.as_slice())
        .unwrap_or(&[]);
    let own = site.words(language).filter(|w| w.starts_with(initial));
    match correct(&word, known.iter().map(String::as_str).chain(own)) {
        Some(fixed) => Cow::Owned(fixed.to_string()),
        None => word,
    }
}

/// `tokens` with each unknown compound word of `language` split into its
/// known parts (`schweißplatz` → `schweiss`, `platz`); unchanged in a
/// language that writes compounds apart.
pub fn split_compounds<'t>(
    tokens: &'t [Token],
    site: &Site,
    language: Language,
) -> Cow<'t, [Token]> {
    let table = language.table();
    if table.compound_links.is_none() {
        return Cow::Borrowed(tokens);
    }
    let vocab = vocabulary(language);
    let own = |w: &str| site.owns(language, w);
    let mut out = Vec::with_capacity(tokens.len());
    for t in tokens {
        let parts = t.word().and_then(|w| {
            let f = table.fold(w);
            let known = vocab.words.contains(f.as_ref())
                || own(&f)
                || forms::inflected(&f, table, vocab).is_some();
            (!known)
                .then(|| forms::compound(&f, table, vocab, &own))
                .flatten()
        });
        match parts {
            Some(parts) => out.extend(parts.into_iter().map(Token::Word)),
            None => out.push(t.clone()),
        }
    }
    Cow::Owned(out)
}

/// `base` moved toward 1 by `v > 0` or toward 0 by `v < 0`, by the share
/// `|v|` (below 1) of the way there: how an obstacle's family words move its
/// base rate, and how a prompt's evidence moves its score.
pub fn shift(base: f64, v: f64) -> f64 {
    let s = if v >= 0.0 {
        base + v * (1.0 - base)
    } else {
        base * (1.0 + v)
    };
    s.clamp(0.0, 1.0)
}
