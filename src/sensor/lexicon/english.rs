//! English: the lexicon's first language. Its wordings, joins, inflections,
//! contractions and time words (see [`LanguageTable`] for what each table is).

use super::meaning::Meaning;
use super::meaning::shared::*;
use super::table::{
    Contractions, HOUR, LanguageTable, MINUTE, MONTH, Plurals, SECOND, TimeWords, WEEK, YEAR,
};

/// The table that teaches the lexicon English.
pub static TABLE: LanguageTable = LanguageTable {
    entries: ENTRIES,
    neutral: NEUTRAL,
    // `yet`, `so` and `since` are left out: "not yet", "so busy", "since noon".
    joins: &[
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
    ],
    exceptions: &["except", "apart from", "other than"],
    folds: &[],
    digraphs: &[],
    inflections: &[
        ("ing", &["ed", "", "e", "s"]),
        ("ed", &["ing", "", "e", "s"]),
        ("es", &["", "ed", "ing"]),
        ("s", &["", "ed", "ing"]),
        ("ly", &[""]),
    ],
    plurals: Plurals {
        max_kept: 3,
        keep: &["ss", "us", "is"],
        strip: &[
            ("ches", 2),
            ("shes", 2),
            ("sses", 2),
            ("xes", 2),
            ("zes", 2),
            ("s", 1),
        ],
    },
    contractions: Contractions {
        whole: &[
            ("can't", &["can", "not"]),
            ("cannot", &["can", "not"]),
            ("won't", &["will", "not"]),
            ("ain't", &["is", "not"]),
        ],
        negative: Some(("n't", "not")),
        clitics: &[
            ("re", "are"),
            ("ve", "have"),
            ("ll", "will"),
            ("d", "would"),
            ("m", "am"),
        ],
        // "it's" is "it is"; a possessive "'s" adds nothing.
        verb_clitic: Some(("s", "is", &["it", "that", "there", "here", "what", "who"])),
    },
    time: TimeWords {
        units: &[
            ("second", SECOND, false),
            ("seconds", SECOND, true),
            ("sec", SECOND, false),
            ("secs", SECOND, true),
            ("s", SECOND, true),
            ("minute", MINUTE, false),
            ("minutes", MINUTE, true),
            ("min", MINUTE, false),
            ("mins", MINUTE, true),
            ("m", MINUTE, false),
            ("hour", HOUR, false),
            ("hours", HOUR, true),
            ("hr", HOUR, false),
            ("hrs", HOUR, true),
            ("h", HOUR, false),
            ("day", 1.0, false),
            ("days", 1.0, true),
            ("d", 1.0, false),
            ("week", WEEK, false),
            ("weeks", WEEK, true),
            ("wk", WEEK, false),
            ("wks", WEEK, true),
            ("month", MONTH, false),
            ("months", MONTH, true),
            ("year", YEAR, false),
            ("years", YEAR, true),
            ("yr", YEAR, false),
            ("yrs", YEAR, true),
        ],
        numbers: &[
            ("zero", 0.0),
            ("one", 1.0),
            ("two", 2.0),
            ("three", 3.0),
            ("four", 4.0),
            ("five", 5.0),
            ("six", 6.0),
            ("seven", 7.0),
            ("eight", 8.0),
            ("nine", 9.0),
            ("ten", 10.0),
            ("eleven", 11.0),
            ("twelve", 12.0),
            ("thirteen", 13.0),
            ("fourteen", 14.0),
            ("fifteen", 15.0),
            ("sixteen", 16.0),
            ("seventeen", 17.0),
            ("eighteen", 18.0),
            ("nineteen", 19.0),
            ("twenty", 20.0),
            ("thirty", 30.0),
            ("forty", 40.0),
            ("fifty", 50.0),
            ("sixty", 60.0),
            ("seventy", 70.0),
            ("eighty", 80.0),
            ("ninety", 90.0),
            ("single", 1.0),
            ("couple", 2.0),
            ("few", 3.0),
            ("several", 4.0),
            ("half", 0.5),
            ("hundred", 100.0),
        ],
        articles: &[("a", 1.0), ("an", 1.0)],
        of: &["of"],
        number_joiner: None,
        after: &["ago", "old", "back", "earlier", "since"],
        before: &[],
        during: &["for", "over"],
        approximate: &[],
        phrases: &[
            ("just", 0.02),
            ("freshly", 0.02),
            ("newly", 0.02),
            ("recently", 0.02),
            ("moments ago", 0.02),
            ("minutes ago", 0.02),
            ("this morning", 0.2),
            ("this afternoon", 0.2),
            ("earlier morning", 0.2),
            ("earlier afternoon", 0.2),
            ("earlier today", 0.2),
            ("last night", 0.6),
            ("overnight", 0.6),
            ("yesterday", 1.0),
            ("last week", 7.0),
            ("last month", 30.0),
            ("long ago", 60.0),
            ("today", 0.2),
        ],
    },
    negation_after: false,
    compound_links: None,
};

/// Each entry: `|`-separated wordings (a wording may be several words) and
/// what they mean, in order.
static ENTRIES: &[(&str, &[Meaning])] = &[
    // Activity.
    (
        "busy|crowded|crowding|crowd|crowds|packed|bustling|hectic|congested|swarming|in full swing|full of people|full of workers|rush|rushed",
        CROWDED,
    ),
    (
        "ongoing|underway|under way|in progress|in use|in operation|going on|taking place|happening|active|operating|operational|running|working|occupied|undergoing|underwent|under construction|started|starting|begun|began|commenced|resumed|at work|on shift|staffed|manned|used|using|being renovated|being refurbished|being painted|being remodelled|being remodeled|renovating|renovation|refurbishing|refurbishment|remodelling|remodeling",
        ONGOING,
    ),
    (
        "being installed|being built|being poured|being moved|being welded|being done|being carried out|being used|being worked on|being assembled|being delivered|being loaded|being unloaded|being cut|being cleaned|being repaired|being replaced|being fixed|being serviced|being inspected|being tiled|being plastered|being removed|being dismantled|being glazed|being fitted",
        ONGOING,
    ),
    (
        "installing|building up|constructing|assembling|moving|lifting|loading|unloading|hauling|hammering|drilling|cutting|sawing|digging|excavating|demolishing|demolition|operate|operates|operated|delivering|delivery|deliveries|carrying|setting up|set up|sets up|work on|works on|working on|shift|traffic|cleaning|repairing|repair|repairs|replacing|fixing|servicing|maintenance|mopping|tiling|plastering|glazing work|fitting out",
        WORKING,
    ),
    (
        "activity|activities|work|job|jobs|task|tasks|installation|installations|construction|works|operation|operations|movement",
        WORK,
    ),
    (
        "people|person|persons|workers|worker|crew|crews|staff|team|teams|labourers|laborers|labourer|laborer|men|operatives|personnel|employees|contractors|subcontractors|tradesmen|trades|visitors|someone|somebody|anyone|anybody|operators|operator|foreman",
        PEOPLE,
    ),
    ("everyone|everybody", EVERYONE),
    // Hazard and warning.
    (
        "sparks|spark|sparking|hot work|fire|fires|flames|flame|burning|smoke|fumes|toxic|live wire|live wires|live cable|live cables|live wiring|energised|energized|exposed wire|exposed wires|exposed wiring|electrified|explosive|gas leak|arc flash",
        FIRE,
    ),
    (
        "dangerous|danger|hazard|hazards|hazardous|unsafe|risky|risk|unstable|collapsed|collapsing|falling|debris|slippery|slip|spill|spills|spilled|spilt|leak|leaks|leaking|leaked|flooded|flooding|puddle|puddles|oil|overhead work|suspended load|suspended loads|heavy lifting|heavy machinery|obstructed|cluttered|mess|messy|hot|full of|filled with|packed with|stacked with|piled with|crammed with|blocked|loose|wobbly|shaky",
        HAZARD,
    ),
    (
        "caution|careful|beware|warning|warned|avoid|keep away|stay away|keep clear|stay clear|keep out|stay out|do not enter|no entry|no access|restricted|cordoned|cordoned off|taped off|fenced off|roped off|closed off|blocked off|off limits|off-limits",
        WARNING,
    ),
    ("forklift|forklifts", FORKLIFT),
    (
        "crane|cranes|excavator|excavators|truck|trucks|loader|loaders|dumper|dumpers|vehicle|vehicles|scissor lift|boom lift",
        VEHICLE,
    ),
    // Curing: state, event, process.
    (
        "wet|fresh|uncured|soft|tacky|sticky|green concrete|not set",
        FRESH,
    ),
    (
        "poured|pour|pours|pouring|cast|casting|laid|screeded|plastered|sprayed|painted|coated|applied|placed|finished pouring",
        POURED,
    ),
    ("curing|drying|setting|hardening|still curing", CURING),
    (
        "dry|dried|cured|hardened|fully cured|set hard|solid|walkable|drivable|safe to drive|safe to walk on",
        CURED,
    ),
    // Calm and completion.
    (
        "empty|deserted|vacant|unoccupied|abandoned|idle|unused|inactive|out of service|out of use|out of order|removed from service|taken out of service|decommissioned|shut down|shut off|switched off|turned off|powered off|powered down|de-energised|de-energized|deenergised|deenergized|isolated|locked out|tagged out|unplugged|disconnected|dismantled|no work|no activity|no one around|nobody around",
        EMPTY,
    ),
    (
        "completed|complete|finished|done|ended|concluded|accomplished|wrapped up|all done|is over|are over|was over|were over|closed down",
        FINISHED,
    ),
    (
        "quiet|calm|peaceful|closed|stopped|paused|halted|suspended|on hold|on break|day off|holiday|installed|built|removed|cleared|cleaned|cleaned up|tidied|secured|packed up|went home|gone home|left|gone|departed|off duty|not in use|safe|all clear|harmless|clear|secure",
        QUIET,
    ),
    ("fine|ok|okay|normal|stable|tidy|clean|good", FINE),
    // Negation and people's absence.
    (
        "not|no|never|without|none|neither|nor|no longer|not yet|nowhere|lack|lacks",
        NOT,
    ),
    (
        "nobody|no one|noone|no people|no workers|no crew|nothing",
        NOBODY,
    ),
    // Degree and certainty.
    (
        "very|extremely|really|super|highly|heavily|completely|totally|fully|entirely|absolutely|incredibly|so|too|lots|lot|many|much|plenty|full",
        VERY,
    ),
    ("still", STILL),
    (
        "quite|pretty|fairly|rather|mostly|largely|mainly|reasonably",
        FAIRLY,
    ),
    (
        "slightly|somewhat|partly|partially|mildly|a bit|a little|a little bit|kind of|sort of|bit|some|few|a few|only",
        SLIGHTLY,
    ),
    ("little|hardly|barely|scarcely|rarely|seldom", LITTLE),
    (
        "might|may|maybe|possibly|perhaps|could|unsure|not sure|unclear|reportedly|apparently",
        MAYBE,
    ),
    ("probably|likely|i think|seems|appears", PROBABLY),
    (
        "was|were|had|earlier|previously|used to|before|formerly",
        BEFORE,
    ),
    (
        "will|going to|tomorrow|later|soon|tonight|upcoming|next week|next month|planned|expected|scheduled",
        LATER,
    ),
    // Scope: the whole site.
    (
        "work zone|work zones|workzone|workzones|works zone|work area|work areas|working area|workspace|workplace|site|sites|jobsite|job site|worksite|construction site|building site|building|area|areas|zone|zones|environment|everywhere|everything|whole|entire|all|place|premises|room|rooms|lab|laboratory|workshop|facility|elsewhere|overall|around here|in here|out here|floor plan|level|storey",
        SITE,
    ),
    // Things: families, names and their usual synonyms.
    (
        "wall|walls|partition|partitions|drywall|masonry|brick|bricks|brickwork|blockwork|facade|formwork|mason|masons|bricklayer|bricklayers",
        WALL,
    ),
    (
        "workstation|workstations|work station|work stations|workbench|workbenches|bench|benches|desk|desks|work table|worktable|worktables|table|tables|cubicle|cube|cubes",
        WORKSTATION,
    ),
    (
        "welding|weld|welds|welded|welder|welders|soldering|brazing|torch|torches",
        WELDING,
    ),
    (
        "concrete|cement|screed|mortar|grout|plaster|cement floor|concrete floor|floor|floors|floor slab|pour site|concreting",
        CEMENT,
    ),
    (
        "storage|store|stores|storeroom|pallet|pallets|rack|racks|racking|shelf|shelves|shelving|stock|stockpile|stockpiles|materials|material|crate|crates|box|boxes|container|containers|warehouse|supplies|inventory|laydown|lay down area",
        STORAGE,
    ),
    (
        "electrical|electric|electricity|conduit|conduits|cable|cables|cabling|wiring|wire|wires|electrician|electricians|switchboard|pipe|pipes|piping|plumbing|plumber|plumbers|duct|ducts|ductwork|hvac|mep|sprinkler|sprinklers|services|electrical panel|electrical panels|electric panel",
        SERVICES,
    ),
    (
        "chair|chairs|seat|seats|seating|furniture|furnishing|furnishings|sofa|sofas|stool|stools|couch|couches|armchair|armchairs|cabinet|cabinets|cupboard|cupboards|wardrobe|wardrobes|bed|beds|bookcase|bookcases|dresser|counter|counters|countertop|countertops|worktop|worktops",
        FURNITURE,
    ),
    ("grinder|grinders|grinding|angle grinder", GRINDER),
    (
        "saw|saws|chainsaw|chainsaws|chain saw|circular saw|sawing",
        SAW,
    ),
    (
        "machine|machines|machinery|equipment|tool|tools|drill|drills|compressor|compressors|generator|generators|jackhammer|jackhammers|mixer|mixers|plant",
        MACHINERY,
    ),
    (
        "scaffold|scaffolds|scaffolding|ladder|ladders|platform|platforms|hoist|hoists",
        SCAFFOLD,
    ),
    (
        "trench|trenches|pit|pits|hole|holes|excavation|excavations|opening|openings|shaft|shafts|manhole|manholes",
        EXCAVATION,
    ),
    (
        "paint|paints|epoxy|varnish|sealant|coating|coatings|lacquer|adhesive|glue|painter|painters",
        PAINT,
    ),
    ("painting|repainting", PAINTING),
    ("door|doors|doorway|doorways|gate|gates", DOOR),
    (
        "window|windows|windowsill|windowsills|window frame|window frames",
        WINDOW,
    ),
    (
        "stair|stairs|staircase|staircases|stairway|stairways|stairwell|stairwells|steps|flight of stairs|stair flight|landing|landings",
        STAIR,
    ),
    ("ramp|ramps", RAMP),
    (
        "railing|railings|handrail|handrails|hand rail|hand rails|guardrail|guardrails|guard rail|guard rails|balustrade|balustrades|banister|banisters|rail|rails",
        RAILING,
    ),
    (
        "column|columns|pillar|pillars|post|posts|pier|piers",
        COLUMN,
    ),
    (
        "beam|beams|girder|girders|joist|joists|lintel|lintels|purlin|purlins",
        BEAM,
    ),
    ("slab|slabs|deck|decks|decking", SLAB),
    ("roof|roofs|roofing", ROOF),
    (
        "ceiling|ceilings|suspended ceiling|covering|coverings|cladding|flooring|floor finish|tile|tiles|carpet|carpets|parquet",
        COVERING,
    ),
    (
        "glass|glazing|pane|panes|glass panel|glass panels|panel|panels|plate|plates",
        GLAZING,
    ),
    ("curtain wall|curtain walls", CURTAIN_WALL),
    (
        "mullion|mullions|transom|transoms|stringer|stringers|brace|braces|bracing|strut|struts|frame|frames|framing",
        MEMBER,
    ),
    (
        "fixture|fixtures|fitting|fittings|terminal|terminals|appliance|appliances|outlet|outlets|socket|sockets",
        FIXTURE,
    ),
    (
        "sink|sinks|basin|basins|washbasin|washbasins|wash basin|urinal|urinals|shower|showers|bathtub|bathtubs|bath tub|tub|tubs|bidet|bidets|tap|taps|faucet|faucets|sanitary|sanitary ware",
        SANITARY,
    ),
    ("toilet|toilets|wc|wcs|lavatory|lavatories", TOILET),
    (
        "light|lights|lamp|lamps|luminaire|luminaires|lighting|light fixture|light fixtures|light fitting|light fittings",
        LIGHTING,
    ),
    (
        "diffuser|diffusers|grille|grilles|vent|vents|air terminal|air terminals|air outlet|air outlets|air vent|air vents",
        AIR_TERMINAL,
    ),
    (
        "lift|lifts|elevator|elevators|escalator|escalators|lift shaft",
        LIFT,
    ),
    // Rooms, as IFC spaces are named.
    ("kitchen|kitchens|kitchenette|kitchenettes|pantry", KITCHEN),
    (
        "bathroom|bathrooms|washroom|washrooms|restroom|restrooms|shower room|shower rooms",
        BATHROOM,
    ),
    (
        "corridor|corridors|hallway|hallways|hall|halls|passage|passages|passageway|passageways|aisle|aisles",
        CORRIDOR,
    ),
    ("office|offices|open office|study", OFFICE),
    ("bedroom|bedrooms|guest room|nursery", BEDROOM),
    (
        "living room|living rooms|lounge|lounges|sitting room|family room|living area|living",
        LIVING_ROOM,
    ),
    (
        "dining room|dining rooms|dining|dining area|canteen|canteens|cafeteria",
        DINING,
    ),
    (
        "lobby|lobbies|foyer|foyers|entrance hall|reception|vestibule|vestibules",
        LOBBY,
    ),
    (
        "plant room|plant rooms|mechanical room|mechanical rooms|boiler room|utility room|utility|utilities|server room|electrical room|technical room|laundry",
        PLANT_ROOM,
    ),
    (
        "meeting room|meeting rooms|conference room|conference rooms|boardroom",
        MEETING_ROOM,
    ),
    ("garage|garages|car park|parking", GARAGE),
];

/// Words with no meaning here, known so that typo correction leaves them be.
static NEUTRAL: &str = "the a an is are am be been being has have having do does did doing to of in on at by \
    for with from into onto over under near next beside besides behind around between through \
    across along toward towards up down out off it its they them their theirs there here this \
    that these those we our ours us you your yours i my me he she his her him who whom whose \
    which what when where why how please go goes going proceed proceeding head heading drive \
    driving navigate continue continuing destination destinations goal goals robot robots path \
    route way today now currently right moment according schedule scheduled plan as per usual \
    also just yet already again even if then than else any each every other another more less \
    most least same such own can should would must shall get gets got make makes made let lets \
    one two three four five six seven eight nine ten hour hours minute minutes day days week \
    weeks month months year years ago morning afternoon evening night last since until while \
    about after above below inside outside within well will wall walk walking walked wait \
    waiting call called tell told say said see seen look looks note noted report reported \
    check checked know known think arrive arrived reach reached take taken bring brought keep \
    kept stay stayed come came leave leaving time times first second third new old big small \
    large long short high low side north south east west left-hand front back top bottom middle \
    center centre corner end edge part parts piece pieces kind type unit units thing things \
    item items object objects element elements basic generic default standard main general \
    shared common usual regular metre metres meter meters foot feet inch inches number \
    according schedules pretty dear hey hi hello thanks thank today's tonight's save saved \
    tried try trying also guess sure true false yes";
