//! What a wording means to the lexicon: the kinds of thing it may point at
//! ([`Concept`]), the classes of cue it may give ([`CueClass`]), the parts a
//! meaning is made of ([`Meaning`]), and the meanings every language's table
//! shares ([`shared`]), so that a word weighs the same in each language.
//!
//! Weights are signed: positive reads as danger (activity, hazard, fresh
//! material), negative as safety (calm, completion, cured material). Base rates
//! of kinds follow the object-only posteriors of the source paper
//! (`docs/method.md`, "Object-only posteriors": welding station 0.61, walls
//! 0.41, chair 0.22, ...).
//!
//! This module imports nothing of the lexicon: the language tables and
//! everything that reads them build on it.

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
    /// Grinders and grinding.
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
    /// Doors and gates.
    Door,
    /// Windows.
    Window,
    /// Stairs, steps and stairwells.
    Stair,
    /// Ramps.
    Ramp,
    /// Railings, handrails, guardrails, balustrades.
    Railing,
    /// Columns, pillars, posts.
    Column,
    /// Beams, girders, joists.
    Beam,
    /// Slabs, floors and decks of concrete: cure.
    Slab,
    /// Roofs.
    Roof,
    /// Coverings: ceilings, floorings, claddings, tiles.
    Covering,
    /// Curtain walls, glazing, plates and panels.
    Glazing,
    /// Members: mullions, stringers, braces, struts.
    Member,
    /// Terminals and fixtures of building services, in general.
    Fixture,
    /// Sinks, toilets, basins, showers.
    Sanitary,
    /// Lights, lamps, luminaires.
    Lighting,
    /// Diffusers, grilles, vents.
    AirTerminal,
    /// Lifts, elevators, escalators.
    Lift,
    /// A room of any kind: what an IFC space is.
    Room,
    /// Kitchens.
    Kitchen,
    /// Bathrooms, toilets as rooms, washrooms.
    Bathroom,
    /// Corridors, hallways, passages.
    Corridor,
    /// Offices.
    Office,
    /// Bedrooms.
    Bedroom,
    /// Living rooms, lounges.
    LivingRoom,
    /// Dining rooms.
    Dining,
    /// Lobbies, foyers, entrance halls, receptions.
    Lobby,
    /// Plant, utility and mechanical rooms.
    PlantRoom,
    /// Meeting and conference rooms.
    MeetingRoom,
    /// Garages.
    Garage,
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
            Concept::Door | Concept::Window | Concept::Stair | Concept::Ramp => 0.3,
            Concept::Railing | Concept::Glazing | Concept::Member | Concept::Covering => 0.3,
            Concept::Column | Concept::Beam | Concept::Roof => 0.41,
            Concept::Slab => 0.42,
            Concept::Fixture | Concept::Sanitary | Concept::Lighting | Concept::AirTerminal => 0.3,
            Concept::Lift => 0.5,
            c if c.is_room() => 0.3,
            _ => 0.3,
        }
    }

    /// How much a remark about the whole site moves it: people being busy
    /// hardly changes a wall, and a slab's danger is mostly its cure.
    pub fn reach(self) -> f64 {
        match self {
            Concept::Wall
            | Concept::Door
            | Concept::Window
            | Concept::Stair
            | Concept::Ramp
            | Concept::Railing
            | Concept::Column
            | Concept::Beam
            | Concept::Roof
            | Concept::Covering
            | Concept::Glazing
            | Concept::Member => 0.3,
            Concept::Storage
            | Concept::Furniture
            | Concept::Cement
            | Concept::Slab
            | Concept::Paint
            | Concept::Fixture
            | Concept::Sanitary
            | Concept::Lighting
            | Concept::AirTerminal => 0.6,
            c if c.is_room() => 0.6,
            _ => 1.0,
        }
    }

    /// Whether an age reads as curing time.
    pub fn cures(self) -> bool {
        matches!(self, Concept::Cement | Concept::Slab | Concept::Paint)
    }

    /// Whether it is a part of a building's fabric (walls, openings, stairs,
    /// structure): in the name of a thing that is not ("Upper Cabinet-Double
    /// Door-Wall"), such a word says how it is mounted, not what it is.
    pub fn is_fabric(self) -> bool {
        matches!(
            self,
            Concept::Wall
                | Concept::Door
                | Concept::Window
                | Concept::Stair
                | Concept::Ramp
                | Concept::Railing
                | Concept::Column
                | Concept::Beam
                | Concept::Slab
                | Concept::Roof
                | Concept::Covering
                | Concept::Glazing
                | Concept::Member
        )
    }

    /// Whether it is a kind of room: what a prompt names when it says where
    /// (in the kitchen), which reaches the room's zone and what stands in it.
    pub fn is_room(self) -> bool {
        matches!(
            self,
            Concept::Room
                | Concept::Kitchen
                | Concept::Bathroom
                | Concept::Corridor
                | Concept::Office
                | Concept::Bedroom
                | Concept::LivingRoom
                | Concept::Dining
                | Concept::Lobby
                | Concept::PlantRoom
                | Concept::MeetingRoom
                | Concept::Garage
        )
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
            Concept::Door => "door",
            Concept::Window => "window",
            Concept::Stair => "stair",
            Concept::Ramp => "ramp",
            Concept::Railing => "railing",
            Concept::Column => "column",
            Concept::Beam => "beam",
            Concept::Slab => "slab",
            Concept::Roof => "roof",
            Concept::Covering => "covering",
            Concept::Glazing => "glazing",
            Concept::Member => "member",
            Concept::Fixture => "fixture",
            Concept::Sanitary => "sanitary fixture",
            Concept::Lighting => "light",
            Concept::AirTerminal => "air terminal",
            Concept::Lift => "lift",
            Concept::Room => "room",
            Concept::Kitchen => "kitchen",
            Concept::Bathroom => "bathroom",
            Concept::Corridor => "corridor",
            Concept::Office => "office",
            Concept::Bedroom => "bedroom",
            Concept::LivingRoom => "living room",
            Concept::Dining => "dining room",
            Concept::Lobby => "lobby",
            Concept::PlantRoom => "plant room",
            Concept::MeetingRoom => "meeting room",
            Concept::Garage => "garage",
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

/// One part of what a wording means. A wording's meaning is a list of them,
/// read in order (`forklift` points at vehicles and is a hazard of its own:
/// [`shared::FORKLIFT`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Meaning {
    /// A cue: a signed danger weight (positive danger, negative safety) of a
    /// class that decides how tense and age treat it.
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
    /// a cure); in a clause with a [`Meaning::Progressive`] auxiliary (`wird
    /// verlegt`), work going on, an activity cue of the same strength.
    Participle(f64, CueClass),
    /// A present passive auxiliary (`wird`, `werden`, `siendo`): the clause's
    /// [`Meaning::Participle`]s read as work going on.
    Progressive,
    /// A known word with nothing to say here.
    Neutral,
}

/// A cue of weight `w` and class `c`, for the tables.
pub const fn cue(w: f64, c: CueClass) -> Meaning {
    Meaning::Cue(w, c)
}

/// Meanings the tables of every language share, so that a word weighs the
/// same in each: a language's table lists its words for each.
pub mod shared {
    use super::Meaning::*;
    use super::{Concept, CueClass::*, Meaning, cue};

    /// Crowded, packed: people everywhere.
    pub const CROWDED: &[Meaning] = &[cue(1.3, Activity)];
    /// Work going on, in use, running.
    pub const ONGOING: &[Meaning] = &[cue(1.2, Activity)];
    /// A verb of work being done: installing, lifting, cutting.
    pub const WORKING: &[Meaning] = &[cue(1.0, Activity)];
    /// Work as a noun: an activity, a task.
    pub const WORK: &[Meaning] = &[cue(0.5, Activity)];
    /// Work that a word may say is done or going on (German `Arbeiten`, `Betrieb`).
    pub const WORK_DONE_OR_DOING: &[Meaning] = &[cue(0.8, Activity)];
    /// People: workers, a crew, someone.
    pub const PEOPLE: &[Meaning] = &[cue(0.6, Activity)];
    /// Everyone: people all over the site.
    pub const EVERYONE: &[Meaning] = &[Site, cue(0.6, Activity)];
    /// Sparks, fire, live wires.
    pub const FIRE: &[Meaning] = &[cue(1.6, Hazard)];
    /// A hazard: unstable, spilled, slippery.
    pub const HAZARD: &[Meaning] = &[cue(1.4, Hazard)];
    /// A warning: caution, keep away, no entry.
    pub const WARNING: &[Meaning] = &[cue(1.3, Hazard)];
    /// A forklift: a vehicle and a hazard of its own.
    pub const FORKLIFT: &[Meaning] = &[Target(Concept::Vehicle), cue(1.2, Hazard)];
    /// Another site vehicle.
    pub const VEHICLE: &[Meaning] = &[Target(Concept::Vehicle), cue(0.8, Hazard)];
    /// A curing material still fresh: wet, soft.
    pub const FRESH: &[Meaning] = &[cue(1.3, State)];
    /// The event that starts a cure: poured, cast, painted.
    pub const POURED: &[Meaning] = &[cue(1.1, Event)];
    /// A cure going on: curing, drying.
    pub const CURING: &[Meaning] = &[cue(1.0, Process)];
    /// A cure done: dry, hardened, walkable.
    pub const CURED: &[Meaning] = &[cue(-1.3, State)];
    /// Empty, idle, switched off.
    pub const EMPTY: &[Meaning] = &[cue(-1.4, Calm)];
    /// Finished, completed, done.
    pub const FINISHED: &[Meaning] = &[cue(-1.4, Calm)];
    /// Quiet, closed, gone home, safe.
    pub const QUIET: &[Meaning] = &[cue(-1.2, Calm)];
    /// Fine, normal, stable.
    pub const FINE: &[Meaning] = &[cue(-0.6, Calm)];
    /// Not, no, never, without: turns the cue it governs.
    pub const NOT: &[Meaning] = &[Negator];
    /// No one there.
    pub const NOBODY: &[Meaning] = &[Nobody];
    /// Very, a lot of.
    pub const VERY: &[Meaning] = &[Modifier(1.3)];
    /// Still, yet again: strengthens the next cue a little.
    pub const STILL: &[Meaning] = &[Modifier(1.15)];
    /// Fairly, mostly.
    pub const FAIRLY: &[Meaning] = &[Modifier(0.85)];
    /// Slightly, a few, only.
    pub const SLIGHTLY: &[Meaning] = &[Modifier(0.5)];
    /// Little, hardly.
    pub const LITTLE: &[Meaning] = &[Modifier(-0.5)];
    /// Maybe, might.
    pub const MAYBE: &[Meaning] = &[Hedge(0.6)];
    /// Probably, it seems.
    pub const PROBABLY: &[Meaning] = &[Hedge(0.85)];
    /// The past (was, earlier): present danger said of it counts less.
    pub const BEFORE: &[Meaning] = &[Past];
    /// The future (tomorrow, later): present danger said of it counts less.
    pub const LATER: &[Meaning] = &[Future];
    /// The whole site (work zone, everywhere): a remark about every obstacle.
    pub const SITE: &[Meaning] = &[Site];
    /// Walls and structure.
    pub const WALL: &[Meaning] = &[Target(Concept::Wall)];
    /// Workstations and benches.
    pub const WORKSTATION: &[Meaning] = &[Target(Concept::Workstation)];
    /// Welding, and a sign of it going on.
    pub const WELDING: &[Meaning] = &[Working(Concept::Welding)];
    /// Concrete, cement, screed, floors.
    pub const CEMENT: &[Meaning] = &[Target(Concept::Cement)];
    /// Storage, pallets, racks.
    pub const STORAGE: &[Meaning] = &[Target(Concept::Storage)];
    /// Electrical and mechanical services, and a sign of that work.
    pub const SERVICES: &[Meaning] = &[Working(Concept::Services)];
    /// Chairs and furniture.
    pub const FURNITURE: &[Meaning] = &[Target(Concept::Furniture)];
    /// Grinders, and grinding.
    pub const GRINDER: &[Meaning] = &[Working(Concept::Grinder)];
    /// Saws, and sawing.
    pub const SAW: &[Meaning] = &[Working(Concept::Saw)];
    /// Machines and tools, and their use.
    pub const MACHINERY: &[Meaning] = &[Working(Concept::Machinery)];
    /// Scaffolds and ladders.
    pub const SCAFFOLD: &[Meaning] = &[Target(Concept::Scaffold)];
    /// Trenches, pits, openings in the floor.
    pub const EXCAVATION: &[Meaning] = &[Target(Concept::Excavation)];
    /// Paint and coatings, and painting.
    pub const PAINT: &[Meaning] = &[Working(Concept::Paint)];
    /// Painting as work being done: paint, and a sign of that work.
    pub const PAINTING: &[Meaning] = &[Working(Concept::Paint), cue(1.0, Activity)];
    /// Doors and gates.
    pub const DOOR: &[Meaning] = &[Target(Concept::Door)];
    /// Windows.
    pub const WINDOW: &[Meaning] = &[Target(Concept::Window)];
    /// Stairs, steps, stairwells.
    pub const STAIR: &[Meaning] = &[Target(Concept::Stair)];
    /// Ramps.
    pub const RAMP: &[Meaning] = &[Target(Concept::Ramp)];
    /// Railings, handrails, guardrails.
    pub const RAILING: &[Meaning] = &[Target(Concept::Railing)];
    /// Columns, pillars.
    pub const COLUMN: &[Meaning] = &[Target(Concept::Column)];
    /// Beams, girders, joists.
    pub const BEAM: &[Meaning] = &[Target(Concept::Beam)];
    /// Slabs and decks: concrete that cures.
    pub const SLAB: &[Meaning] = &[Target(Concept::Slab), Target(Concept::Cement)];
    /// Roofs.
    pub const ROOF: &[Meaning] = &[Target(Concept::Roof)];
    /// Ceilings, floorings, claddings, tiles.
    pub const COVERING: &[Meaning] = &[Target(Concept::Covering)];
    /// Glazing, glass, plates.
    pub const GLAZING: &[Meaning] = &[Target(Concept::Glazing)];
    /// A curtain wall: glazing, and a wall.
    pub const CURTAIN_WALL: &[Meaning] = &[Target(Concept::Glazing), Target(Concept::Wall)];
    /// Mullions, stringers, braces.
    pub const MEMBER: &[Meaning] = &[Target(Concept::Member)];
    /// Fixtures and fittings of building services in general.
    pub const FIXTURE: &[Meaning] = &[Target(Concept::Fixture)];
    /// Sinks, toilets, basins.
    pub const SANITARY: &[Meaning] = &[Target(Concept::Sanitary)];
    /// A toilet: a sanitary fixture, and the room it is in.
    pub const TOILET: &[Meaning] = &[Target(Concept::Sanitary), Target(Concept::Bathroom)];
    /// Lights, lamps.
    pub const LIGHTING: &[Meaning] = &[Target(Concept::Lighting)];
    /// Diffusers, grilles, vents.
    pub const AIR_TERMINAL: &[Meaning] = &[Target(Concept::AirTerminal)];
    /// Lifts, elevators.
    pub const LIFT: &[Meaning] = &[Target(Concept::Lift)];
    /// Kitchens.
    pub const KITCHEN: &[Meaning] = &[Target(Concept::Kitchen)];
    /// Bathrooms, washrooms.
    pub const BATHROOM: &[Meaning] = &[Target(Concept::Bathroom)];
    /// Corridors, hallways.
    pub const CORRIDOR: &[Meaning] = &[Target(Concept::Corridor)];
    /// Offices.
    pub const OFFICE: &[Meaning] = &[Target(Concept::Office)];
    /// Bedrooms.
    pub const BEDROOM: &[Meaning] = &[Target(Concept::Bedroom)];
    /// Living rooms.
    pub const LIVING_ROOM: &[Meaning] = &[Target(Concept::LivingRoom)];
    /// Dining rooms.
    pub const DINING: &[Meaning] = &[Target(Concept::Dining)];
    /// Lobbies, foyers.
    pub const LOBBY: &[Meaning] = &[Target(Concept::Lobby)];
    /// Plant, utility, mechanical rooms.
    pub const PLANT_ROOM: &[Meaning] = &[Target(Concept::PlantRoom)];
    /// Meeting rooms.
    pub const MEETING_ROOM: &[Meaning] = &[Target(Concept::MeetingRoom)];
    /// Garages.
    pub const GARAGE: &[Meaning] = &[Target(Concept::Garage)];
    /// A wording whose words mean something else alone ("esta mañana" is
    /// this morning, "mañana" tomorrow): known, with nothing to say.
    pub const IDIOM: &[Meaning] = &[Neutral];
    /// A participle of work done, or being done after a present passive.
    pub const DONE: &[Meaning] = &[Participle(-1.2, Calm)];
    /// Laid (screed, cable): a pour, or laying going on after a present passive.
    pub const LAID: &[Meaning] = &[Participle(1.1, Event)];
    /// Welded: welding, done or (after a present passive) going on.
    pub const WELDED: &[Meaning] = &[Working(Concept::Welding), Participle(-1.0, Calm)];
    /// A present passive auxiliary.
    pub const PASSIVE: &[Meaning] = &[Progressive];
}
