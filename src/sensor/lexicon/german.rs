//! German, as a site writes it. Compounds read as their known parts
//! (`Lagerregale` → `lager` + `regale`, linking `s`, `es`, `n`, `en`, `e`
//! allowed between); umlauts and `ß` are optional (`Schweissplatz`,
//! `Werkbaenke`); a negation may follow the verb it turns (`die Schweißer
//! arbeiten heute nicht`); and the present passive (`wird geschweißt`,
//! `werden verlegt`) is work going on, where the same participle alone
//! (`ist montiert`) is work done.

use super::meaning::Meaning;
use super::meaning::shared::*;
use super::table::{
    Contractions, HOUR, LanguageTable, MINUTE, MONTH, Plurals, SECOND, TimeWords, WEEK, YEAR,
};

/// The table that teaches the lexicon German.
pub static TABLE: LanguageTable = LanguageTable {
    entries: ENTRIES,
    neutral: NEUTRAL,
    joins: &[
        "und",
        "aber",
        "doch",
        "jedoch",
        "während",
        "wohingegen",
        "obwohl",
        "obgleich",
        "weil",
        "denn",
        "sondern",
        "allerdings",
        "trotzdem",
        "dennoch",
    ],
    exceptions: &[
        "außer",
        "bis auf",
        "abgesehen von",
        "ausgenommen",
        "mit ausnahme von",
        "mit ausnahme der",
        "mit ausnahme des",
    ],
    folds: &[("ß", "ss")],
    digraphs: &[("ae", "a"), ("oe", "o"), ("ue", "u")],
    inflections: &[
        ("en", &["", "e"]),
        ("em", &["", "e"]),
        ("er", &["", "e"]),
        ("es", &["", "e"]),
        ("e", &[""]),
        ("n", &[""]),
        ("s", &[""]),
        ("et", &["en", ""]),
        ("t", &["en", "n"]),
    ],
    plurals: Plurals {
        max_kept: 3,
        keep: &["ss"],
        strip: &[("en", 2), ("er", 2), ("e", 1), ("n", 1), ("s", 1)],
    },
    contractions: Contractions::NONE,
    time: TimeWords {
        units: &[
            ("sekunde", SECOND, false),
            ("sekunden", SECOND, true),
            ("sek", SECOND, false),
            ("minute", MINUTE, false),
            ("minuten", MINUTE, true),
            ("min", MINUTE, false),
            ("stunde", HOUR, false),
            ("stunden", HOUR, true),
            ("std", HOUR, false),
            ("h", HOUR, false),
            ("tag", 1.0, false),
            ("tage", 1.0, true),
            ("tagen", 1.0, true),
            ("woche", WEEK, false),
            ("wochen", WEEK, true),
            ("monat", MONTH, false),
            ("monate", MONTH, true),
            ("monaten", MONTH, true),
            ("jahr", YEAR, false),
            ("jahre", YEAR, true),
            ("jahren", YEAR, true),
        ],
        numbers: &[
            ("null", 0.0),
            ("eins", 1.0),
            ("zwei", 2.0),
            ("drei", 3.0),
            ("vier", 4.0),
            ("fünf", 5.0),
            ("sechs", 6.0),
            ("sieben", 7.0),
            ("acht", 8.0),
            ("neun", 9.0),
            ("zehn", 10.0),
            ("elf", 11.0),
            ("zwölf", 12.0),
            ("dreizehn", 13.0),
            ("vierzehn", 14.0),
            ("fünfzehn", 15.0),
            ("sechzehn", 16.0),
            ("siebzehn", 17.0),
            ("achtzehn", 18.0),
            ("neunzehn", 19.0),
            ("zwanzig", 20.0),
            ("dreißig", 30.0),
            ("vierzig", 40.0),
            ("fünfzig", 50.0),
            ("sechzig", 60.0),
            ("siebzig", 70.0),
            ("achtzig", 80.0),
            ("neunzig", 90.0),
            ("hundert", 100.0),
            ("paar", 3.0),
            ("einige", 3.0),
            ("einigen", 3.0),
            ("mehrere", 4.0),
            ("mehreren", 4.0),
            ("halb", 0.5),
            ("halbe", 0.5),
            ("halben", 0.5),
            ("halber", 0.5),
            ("anderthalb", 1.5),
            ("eineinhalb", 1.5),
        ],
        articles: &[
            ("ein", 1.0),
            ("eine", 1.0),
            ("einer", 1.0),
            ("einem", 1.0),
            ("einen", 1.0),
            ("eines", 1.0),
        ],
        of: &[],
        number_joiner: Some("und"),
        after: &["alt", "her"],
        before: &["vor", "seit"],
        during: &["für", "über"],
        approximate: &[
            "etwa",
            "ungefähr",
            "circa",
            "ca",
            "knapp",
            "fast",
            "gut",
            "rund",
            "über",
            "mehr",
            "als",
            "weniger",
            "nur",
            "erst",
            "schon",
            "bereits",
        ],
        phrases: &[
            ("frisch", 0.02),
            ("gerade eben", 0.02),
            ("soeben", 0.02),
            ("eben erst", 0.02),
            ("gerade", 0.02),
            ("neu", 0.02),
            ("kürzlich", 0.02),
            ("vor kurzem", 0.05),
            ("vorhin", 0.1),
            ("heute morgen", 0.2),
            ("heute früh", 0.2),
            ("heute vormittag", 0.2),
            ("heute nachmittag", 0.2),
            ("letzte nacht", 0.6),
            ("über nacht", 0.6),
            ("gestern", 1.0),
            ("vorgestern", 2.0),
            ("letzte woche", 7.0),
            ("letzten woche", 7.0),
            ("vorige woche", 7.0),
            ("letzten monat", 30.0),
            ("vor langer zeit", 60.0),
            ("längst", 60.0),
            ("heute", 0.2),
        ],
    },
    negation_after: true,
    compound_links: Some(&["s", "es", "n", "en", "e"]),
};

/// Each entry: `|`-separated wordings (a wording may be several words) and
/// what they mean, in order.
static ENTRIES: &[(&str, &[Meaning])] = &[
    // Activity.
    (
        "belebt|voll|voller|überfüllt|gedrängt|hochbetrieb|viel los|voller leute|voller menschen|voller arbeiter|voll besetzt|stark frequentiert|hektisch|trubel|andrang|rappelvoll|ausgelastet|viel betrieb|reger betrieb|betriebsam|beschäftigt|viele leute|viele arbeiter|viel verkehr|gewusel",
        CROWDED,
    ),
    (
        "belegt|besetzt|im gange|in gang|im einsatz|in betrieb|in benutzung|in gebrauch|läuft|laufen|laufend|aktiv|arbeitet|arbeitend|tätig|im bau|begonnen|angefangen|gestartet|wieder aufgenommen|im dienst|auf schicht|benutzt|genutzt|verwendet|eingeschaltet|angeschaltet|unterwegs|passiert|geschieht|findet statt|finden statt|in arbeit|in bearbeitung|zugange|am arbeiten|am werk",
        ONGOING,
    ),
    (
        "installieren|verlegen|montieren|bauen|baut|aufbauen|zusammenbauen|bewegen|bewegt|heben|hebt|laden|lädt|beladen|entladen|abladen|ausladen|verladen|transportieren|hämmern|bohren|bohrt|schneiden|schneidet|sägen|sägt|gräbt|ausheben|abreißen|abriss|rückbau|liefern|liefert|lieferung|anlieferung|tragen|trägt|einrichten|aufstellen|rangieren|rangiert|verkehr|schicht|stapeln|stapelt|reinigen|reinigt|putzen|putzt|reparieren|repariert gerade|austauschen|wartung|reparatur|reparaturen|reinigung|umräumen|räumt",
        WORKING,
    ),
    ("arbeiten|betrieb", WORK_DONE_OR_DOING),
    (
        "arbeit|aktivität|aufgabe|installation|montage|bau|bauarbeiten|tätigkeit|bewegung|einsatz|verlegung",
        WORK,
    ),
    (
        "leute|menschen|personen|person|arbeiter|arbeiterin|arbeiterinnen|arbeitskräfte|handwerker|team|mannschaft|kolonne|trupp|crew|personal|mitarbeiter|mitarbeiterin|belegschaft|monteur|monteure|bauarbeiter|jemand|besucher|polier|vorarbeiter|bediener|fahrer|kollegen",
        PEOPLE,
    ),
    ("jeder|jede|jedermann", EVERYONE),
    // Work done, or going on after `wird`.
    (
        "installiert|montiert|eingebaut|aufgebaut|gebaut|errichtet|abgeladen|aufgestellt|geliefert|gearbeitet|angeschlossen|gefliest|verfliest|gestrichen|tapeziert|verputzt|repariert|gereinigt|geputzt|umgestellt|gerückt|gebohrt|renoviert|saniert|umgebaut",
        DONE,
    ),
    ("verlegt", LAID),
    ("geschweißt|gelötet", WELDED),
    ("wird|werden", PASSIVE),
    // Hazard and warning.
    (
        "funken|funke|funkenflug|heißarbeiten|feuer|brand|flammen|flamme|brennt|brennend|rauch|qualm|dämpfe|rauchgase|giftig|spannungsführend|unter spannung|stromführend|offene leitung|blanke kabel|freiliegende kabel|blanke leitungen|explosiv|explosionsgefahr|gasleck|gasaustritt|lichtbogen",
        FIRE,
    ),
    (
        "gefährlich|gefahr|gefährdung|riskant|risiko|unsicher|instabil|wackelig|einsturzgefährdet|eingestürzt|einstürzen|einsturz|herabfallend|schutt|trümmer|rutschig|glatt|ausrutschen|verschüttet|ausgelaufen|auslaufen|leck|undicht|tropft|überflutet|überschwemmt|pfütze|öl|ölfleck|ölspur|schwebende last|schwebende lasten|schwere maschinen|versperrt|blockiert|unordentlich|chaos|heiß|locker|lose|gelockert|zugestellt|blockiert|versperrt",
        HAZARD,
    ),
    (
        "vorsicht|achtung|aufpassen|pass auf|passt auf|gefahrenbereich|warnung|gewarnt|meiden|meide|vermeiden|vermeide|ausweichen|fernhalten|fernbleiben|abstand halten|halte abstand|nicht betreten|betreten verboten|zutritt verboten|kein zutritt|nicht befahren|befahren verboten|durchfahrt verboten|gesperrt|abgesperrt|abgeriegelt|sperrzone|absperrung|eingeschränkt",
        WARNING,
    ),
    ("gabelstapler|stapler|hubwagen", FORKLIFT),
    (
        "kran|kräne|bagger|lkw|lastwagen|laster|radlader|dumper|muldenkipper|fahrzeug|hubsteiger|hebebühne|scherenbühne|teleskoplader",
        VEHICLE,
    ),
    // Curing: state, event, process.
    (
        "nass|feucht|frisch|weich|ungehärtet|nicht ausgehärtet|klebrig|noch weich|noch nass",
        FRESH,
    ),
    (
        "gegossen|gießen|gießt|betoniert|betonieren|betonierung|betonage|guss|eingebracht|gestrichen|streichen|lackiert|beschichtet|aufgetragen|gespritzt|verputzt|gespachtelt",
        POURED,
    ),
    (
        "härtet|härtet aus|aushärten|aushärtend|trocknet|trocknend|trocknen|bindet ab|abbinden|abbindend",
        CURING,
    ),
    (
        "trocken|getrocknet|ausgetrocknet|ausgehärtet|gehärtet|erhärtet|abgebunden|fest|hart|tragfähig|begehbar|befahrbar|vollständig ausgehärtet|durchgehärtet",
        CURED,
    ),
    // Calm and completion.
    (
        "leer|menschenleer|verlassen|unbesetzt|unbenutzt|ungenutzt|inaktiv|stillgelegt|außer betrieb|außer dienst|ausgeschaltet|abgeschaltet|abgestellt|ausgestellt|stromlos|spannungsfrei|vom strom getrennt|abgeklemmt|freigeschaltet|getrennt|ausgesteckt|abgebaut|demontiert|keine arbeit|keine aktivität|nichts los|passiert nichts|tut sich nichts|steht still|stehen still|stillstand|verwaist",
        EMPTY,
    ),
    (
        "fertig|abgeschlossen|beendet|erledigt|vollendet|vorbei|zu ende|fertiggestellt|fertig gestellt|feierabend|abgearbeitet",
        FINISHED,
    ),
    (
        "ruhig|still|friedlich|geschlossen|gestoppt|angehalten|unterbrochen|pausiert|pause|in der pause|ausgesetzt|ruht|ruhen|ruhetag|frei|freier tag|haben frei|urlaub|feiertag|entfernt|geräumt|aufgeräumt|gereinigt|sauber gemacht|aufgewischt|weggeräumt|gesichert|gegangen|weg|nach hause gegangen|heimgegangen|abwesend|nicht da|sicher|ungefährlich|harmlos|alles klar|freigegeben|ist aus|sind aus|außer gefahr",
        QUIET,
    ),
    (
        "gut|normal|stabil|ordentlich|sauber|in ordnung|okay|ok|alles gut",
        FINE,
    ),
    // Negation and people's absence.
    (
        "nicht|nie|niemals|ohne|kein|keine|keinen|keinem|keines|weder|nicht mehr|nicht länger|noch nicht|nirgends|nirgendwo|gar nicht|überhaupt nicht",
        NOT,
    ),
    (
        "niemand|keiner|nichts|kein mensch|keine menschen|keine leute|keine arbeiter|kein personal|keine person|keine personen|niemand mehr|keiner mehr|keine seele",
        NOBODY,
    ),
    // Degree and certainty.
    (
        "sehr|extrem|äußerst|wirklich|richtig|total|völlig|vollständig|komplett|ganz|absolut|unglaublich|so|viel|viele|vielen|stark|jede menge|massenhaft|haufenweise|enorm|besonders",
        VERY,
    ),
    ("noch|immer noch|weiterhin|nach wie vor", STILL),
    (
        "ziemlich|recht|eher|überwiegend|größtenteils|hauptsächlich|relativ|ganz schön",
        FAIRLY,
    ),
    (
        "etwas|leicht|teilweise|teils|ein bisschen|ein wenig|bisschen|wenige|nur|halb",
        SLIGHTLY,
    ),
    ("wenig|kaum|selten|spärlich", LITTLE),
    (
        "vielleicht|eventuell|möglicherweise|könnte|könnten|kann sein|womöglich|unklar|angeblich|anscheinend|unter umständen",
        MAYBE,
    ),
    (
        "wahrscheinlich|vermutlich|ich glaube|ich denke|scheint|scheinen|wohl|offenbar",
        PROBABLY,
    ),
    (
        "war|waren|warst|wurde|wurden|hatte|hatten|vorher|früher|zuvor|vorhin|ehemals|einst|bis eben",
        BEFORE,
    ),
    (
        "morgen|später|bald|nachher|demnächst|übermorgen|heute abend|heute nacht|nächste woche|nächsten woche|nächsten monat|geplant|vorgesehen|angesetzt|terminiert",
        LATER,
    ),
    // Scope: the whole site.
    (
        "arbeitsbereich|arbeitszone|bereich|zone|baustelle|baufeld|gelände|werksgelände|halle|werkhalle|werkstatt|raum|umgebung|arbeitsumgebung|überall|alles|alle|ganze|ganzen|ganzer|ganzes|gesamte|gesamten|gesamter|gebäude|etage|stockwerk|geschoss|hier|anlage|fläche|labor|werk|standort",
        SITE,
    ),
    // Things: families, names and their usual synonyms.
    (
        "wand|mauer|trennwand|zwischenwand|innenwand|außenwand|trockenbau|trockenbauwand|mauerwerk|ziegel|backstein|fassade|schalung|maurer|rigips",
        WALL,
    ),
    (
        "arbeitsplatz|arbeitsstation|werkbank|arbeitstisch|werktisch|tisch|schreibtisch|werkplatz|montageplatz",
        WORKSTATION,
    ),
    (
        "schweißen|schweißt|schweiß|schweißer|schweißerin|schweißarbeiten|schweißplatz|schweißstation|schweißstand|schweißgerät|schweißbrenner|schweißnaht|schweißerei|löten|lötet|lötkolben|brenner",
        WELDING,
    ),
    (
        "beton|zement|estrich|bodenplatte|betonboden|betondecke|betonplatte|mörtel|putz|gips|spachtelmasse|zementboden|boden|fußboden|fundament|sohle",
        CEMENT,
    ),
    (
        "lager|lagerraum|lagerhalle|lagerfläche|lagerbereich|lagerregal|regal|palette|kiste|karton|container|behälter|material|materialien|materiallager|vorrat|baustoffe|stapel|gitterbox|depot",
        STORAGE,
    ),
    (
        "elektro|elektrik|elektrisch|strom|kabel|leitung|elektroleitung|verkabelung|kabelkanal|leerrohr|installationsrohr|elektriker|schaltschrank|verteiler|rohr|rohrleitung|sanitär|installateur|klempner|lüftung|lüftungskanal|heizung|sprinkler|haustechnik",
        SERVICES,
    ),
    (
        "stuhl|sitz|sitzplatz|möbel|sofa|hocker|couch|sessel|schrank|schränke|oberschrank|unterschrank|bett|betten|bücherregal|kommode|arbeitsplatte|theke|tresen|einrichtung|mobiliar",
        FURNITURE,
    ),
    (
        "schleifer|schleifmaschine|flex|winkelschleifer|schleifen|schleift",
        GRINDER,
    ),
    ("säge|kreissäge|kettensäge|motorsäge", SAW),
    (
        "maschine|gerät|werkzeug|bohrer|bohrmaschine|kompressor|generator|stromaggregat|presslufthammer|mischer|betonmischer",
        MACHINERY,
    ),
    (
        "gerüst|baugerüst|leiter|plattform|podest|arbeitsbühne|bühne",
        SCAFFOLD,
    ),
    (
        "graben|grube|loch|baugrube|aushub|öffnung|schacht|deckenöffnung",
        EXCAVATION,
    ),
    (
        "farbe|anstrich|lack|lackierung|epoxid|epoxidharz|versiegelung|beschichtung|kleber|klebstoff|maler",
        PAINT,
    ),
    ("tür|türen|tor|tore|durchgang|eingang|ausgang|pforte", DOOR),
    (
        "streichen|streicht|lackieren|lackiert gerade|malern",
        PAINTING,
    ),
    ("fenster|fensterbank|fensterrahmen|fensterflügel", WINDOW),
    (
        "treppe|treppen|treppenhaus|treppenhäuser|stufe|stufen|treppenlauf|treppenstufe|treppenstufen|wendeltreppe|treppenabsatz",
        STAIR,
    ),
    ("rampe|rampen", RAMP),
    (
        "geländer|handlauf|handläufe|brüstung|brüstungen|absturzsicherung|reling|treppengeländer",
        RAILING,
    ),
    ("säule|säulen|stütze|stützen|pfeiler|pfosten", COLUMN),
    (
        "träger|balken|unterzug|unterzüge|sturz|stürze|pfette|pfetten",
        BEAM,
    ),
    (
        "decke|decken|geschossdecke|geschossdecken|deckenplatte|deckenplatten",
        SLAB,
    ),
    ("dach|dächer|dachfläche|flachdach", ROOF),
    (
        "bodenbelag|belag|beläge|fliese|fliesen|fliesenboden|verkleidung|abgehängte decke|teppich|teppichboden|parkett|laminat",
        COVERING,
    ),
    (
        "glas|verglasung|scheibe|scheiben|glasscheibe|glasscheiben|paneel|paneele|platte|platten",
        GLAZING,
    ),
    ("vorhangfassade|vorhangfassaden|glasfassade", CURTAIN_WALL),
    (
        "riegel|strebe|streben|wange|wangen|treppenwange|rahmen|sprosse|sprossen",
        MEMBER,
    ),
    (
        "armatur|armaturen|anschluss|anschlüsse|steckdose|steckdosen|endgerät",
        FIXTURE,
    ),
    (
        "waschbecken|waschtisch|spüle|spülbecken|becken|dusche|duschen|badewanne|wanne|urinal|urinale|wasserhahn|sanitärobjekt|sanitärobjekte",
        SANITARY,
    ),
    ("toilette|toiletten|wc|klo", TOILET),
    (
        "licht|lichter|lampe|lampen|leuchte|leuchten|beleuchtung|deckenleuchte|deckenleuchten",
        LIGHTING,
    ),
    (
        "luftauslass|luftauslässe|lüftungsgitter|gitter|diffusor|diffusoren|drallauslass|zuluft|abluft",
        AIR_TERMINAL,
    ),
    (
        "aufzug|aufzüge|fahrstuhl|fahrstühle|lift|rolltreppe|rolltreppen",
        LIFT,
    ),
    // Rooms, as IFC spaces are named.
    ("küche|küchen|teeküche|speisekammer", KITCHEN),
    (
        "bad|bäder|badezimmer|waschraum|duschraum|sanitärraum|umkleide",
        BATHROOM,
    ),
    (
        "flur|flure|korridor|korridore|diele|gang|verkehrsfläche|galerie",
        CORRIDOR,
    ),
    ("büro|büros|arbeitszimmer", OFFICE),
    ("schlafzimmer|kinderzimmer|gästezimmer", BEDROOM),
    (
        "wohnzimmer|wohnen|wohnbereich|wohnraum|wohnküche",
        LIVING_ROOM,
    ),
    ("esszimmer|essbereich|kantine|speisesaal", DINING),
    (
        "foyer|eingangshalle|empfang|eingangsbereich|windfang",
        LOBBY,
    ),
    (
        "technikraum|heizungsraum|heizraum|hausanschlussraum|maschinenraum|hauswirtschaftsraum|waschküche|serverraum|hausarbeitsraum",
        PLANT_ROOM,
    ),
    (
        "besprechungsraum|konferenzraum|sitzungszimmer|besprechungszimmer",
        MEETING_ROOM,
    ),
    ("garage|garagen|tiefgarage|parkhaus|carport", GARAGE),
    // Wordings whose words mean something else alone.
    (
        "nicht nur|heute morgen|heute früh|vor kurzem|nach hause|fahr los|fahre los|fahrt los|wie geplant",
        IDIOM,
    ),
];

/// Words with no meaning here, known so that typo correction leaves them be.
static NEUTRAL: &str = "der die das den dem des ein eine einen einem einer eines und oder in im ins \
    an am auf aus bei beim mit nach von vom zu zum zur für über unter neben hinter vor zwischen \
    durch gegen um bis seit ab entlang gegenüber innerhalb außerhalb nahe es er sie wir ihr ich \
    du man sich uns euch mich dich ihm ihn ihnen dein deine deinem deinen deiner mein meine \
    meinem meinen unser unsere euer ihre sein seine ist sind bin bist seid hat haben habe hast \
    habt kann können soll sollte muss müssen darf bitte fahr fahre fahren fahrt los geh gehe \
    gehen geht weiter weiterfahren ziel ziele zielort roboter route pfad strecke heute jetzt \
    gerade derzeit zurzeit momentan aktuell moment laut zeitplan plan planmäßig gemäß wie üblich \
    auch schon bereits wieder sogar wenn dann als also da dort dies diese dieser dieses diesem \
    diesen jene welche was wer wo wann warum null eins zwei drei vier fünf sechs sieben acht \
    neun zehn elf zwölf zwanzig dreißig vierzig fünfzig sechzig hundert paar einige mehrere \
    halbe halben anderthalb stunde stunden minute minuten sekunde sekunden tag tage tagen woche \
    wochen monat monate monaten jahr jahre jahren vormittag nachmittag abend nacht letzte \
    letzten nächste erst zuerst danach ende anfang teil teile stück ding dinge sache sachen \
    objekt element einheit art typ rest andere anderen seite norden süden osten westen links \
    rechts vorne hinten oben unten mitte ecke rand neu neue neuen alt groß klein hoch niedrig \
    lang kurz platz stelle ort station hause gemacht macht machen ja nein danke hallo etwa \
    ungefähr circa knapp fast rund mehr weniger her kurzem langer zeit gestern vorgestern \
    soeben eben kürzlich längst bauteil bauteile";
