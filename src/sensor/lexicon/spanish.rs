//! Spanish, as crews in Spain and the Americas write it: site words of both
//! (`hormigón` and `concreto`, `montacargas` and `carretilla elevadora`,
//! `vaciar`, `colar` and `verter` for a pour). Accents are optional: every
//! word is compared without them. Adjectives and participles are listed in
//! the masculine singular; the other genders and numbers reach them through
//! the inflections.

use super::meaning::Meaning;
use super::meaning::shared::*;
use super::table::{
    Contractions, HOUR, LanguageTable, MINUTE, MONTH, Plurals, SECOND, TimeWords, WEEK, YEAR,
};

/// The table that teaches the lexicon Spanish.
pub static TABLE: LanguageTable = LanguageTable {
    entries: ENTRIES,
    neutral: NEUTRAL,
    joins: &[
        "y",
        "e",
        "pero",
        "aunque",
        "mientras",
        "mientras que",
        "sin embargo",
        "no obstante",
        "porque",
        "ya que",
        "pues",
        "sino",
        "sino que",
        "además",
    ],
    exceptions: &[
        "excepto",
        "salvo",
        "a excepción de",
        "con excepción de",
        "aparte de",
    ],
    folds: &[],
    digraphs: &[],
    inflections: &[
        ("as", &["o", "a", "os", ""]),
        ("os", &["o", ""]),
        ("a", &["o", "ar"]),
        ("es", &["", "e"]),
        ("s", &[""]),
        ("an", &["a", "ar", "ando"]),
        ("en", &["e", "er", "iendo"]),
        ("ando", &["ar", "ado"]),
        ("iendo", &["er", "ir", "ido"]),
        ("ada", &["ado"]),
        ("ida", &["ido"]),
        ("mente", &["", "o"]),
        ("lo", &[""]),
        ("la", &[""]),
        ("se", &[""]),
    ],
    plurals: Plurals {
        max_kept: 3,
        keep: &[],
        strip: &[("ones", 2), ("res", 2), ("des", 2), ("les", 2), ("s", 1)],
    },
    contractions: Contractions::NONE,
    time: TimeWords {
        units: &[
            ("segundo", SECOND, false),
            ("segundos", SECOND, true),
            ("seg", SECOND, false),
            ("minuto", MINUTE, false),
            ("minutos", MINUTE, true),
            ("min", MINUTE, false),
            ("mins", MINUTE, true),
            ("hora", HOUR, false),
            ("horas", HOUR, true),
            ("h", HOUR, false),
            ("hs", HOUR, true),
            ("día", 1.0, false),
            ("días", 1.0, true),
            ("semana", WEEK, false),
            ("semanas", WEEK, true),
            ("mes", MONTH, false),
            ("meses", MONTH, true),
            ("año", YEAR, false),
            ("años", YEAR, true),
        ],
        numbers: &[
            ("cero", 0.0),
            ("uno", 1.0),
            ("dos", 2.0),
            ("tres", 3.0),
            ("cuatro", 4.0),
            ("cinco", 5.0),
            ("seis", 6.0),
            ("siete", 7.0),
            ("ocho", 8.0),
            ("nueve", 9.0),
            ("diez", 10.0),
            ("once", 11.0),
            ("doce", 12.0),
            ("trece", 13.0),
            ("catorce", 14.0),
            ("quince", 15.0),
            ("dieciséis", 16.0),
            ("diecisiete", 17.0),
            ("dieciocho", 18.0),
            ("diecinueve", 19.0),
            ("veinte", 20.0),
            ("veinticinco", 25.0),
            ("treinta", 30.0),
            ("cuarenta", 40.0),
            ("cincuenta", 50.0),
            ("sesenta", 60.0),
            ("noventa", 90.0),
            ("cien", 100.0),
            ("par", 2.0),
            ("varios", 4.0),
            ("varias", 4.0),
            ("pocos", 3.0),
            ("pocas", 3.0),
            ("medio", 0.5),
            ("media", 0.5),
        ],
        articles: &[("un", 1.0), ("una", 1.0), ("unos", 3.0), ("unas", 3.0)],
        of: &["de"],
        number_joiner: None,
        after: &["atrás", "antes"],
        before: &[
            "hace", "lleva", "llevan", "llevamos", "tiene", "tienen", "desde",
        ],
        during: &["durante", "por"],
        approximate: &[
            "unos", "unas", "casi", "más", "de", "menos", "apenas", "solo", "sólo", "como",
        ],
        phrases: &[
            ("recién", 0.02),
            ("recientemente", 0.02),
            ("acabamos de", 0.02),
            ("acaban de", 0.02),
            ("acaba de", 0.02),
            ("acabo de", 0.02),
            ("hace un momento", 0.02),
            ("hace poco", 0.05),
            ("esta mañana", 0.2),
            ("esta tarde", 0.2),
            ("hoy temprano", 0.2),
            ("anoche", 0.6),
            ("ayer", 1.0),
            ("anteayer", 2.0),
            ("semana pasada", 7.0),
            ("mes pasado", 30.0),
            ("hace mucho", 60.0),
            ("hace tiempo", 60.0),
            ("hoy", 0.2),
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
        "ocupado|lleno|abarrotado|concurrido|atestado|saturado|ajetreado|bullicioso|congestionado|repleto|a tope|a reventar|lleno de gente|lleno de trabajadores|mucha gente|mucho personal|muchos trabajadores|mucho movimiento|en plena actividad|a pleno rendimiento|hasta arriba",
        CROWDED,
    ),
    (
        "en curso|en marcha|en progreso|en proceso|en funcionamiento|en operación|en uso|en servicio|en obra|en construcción|funcionando|operando|trabajando|trabajan|trabaja|activo|encendido|prendido|empezó|empezaron|comenzó|comenzaron|iniciado|arrancó|arrancaron|reanudado|de turno|en turno|usando|utilizando|usado|utilizado|siendo usado|siendo utilizado|pasando|sucediendo|ocurriendo|realizando|realizándose|llevando a cabo",
        ONGOING,
    ),
    (
        "instalando|instalan|construyendo|montando|montan|ensamblando|armando|moviendo|mueven|mueve|levantando|cargando|descargando|descargan|transportando|acarreando|martillando|taladrando|perforando|cortando|serrando|excavando|cavando|demoliendo|demolición|entregando|entrega|entregas|trasladando|maniobrando|maniobras|tráfico|manipulando|preparando|operan|opera|limpiando|limpian|reparando|reparan|arreglando|arreglan|cambiando|sustituyendo|reemplazando|revisando|alicatando|embaldosando|mantenimiento|reparación|reparaciones|limpieza|reformando|reforman|reforma|renovando|renuevan|rehabilitando",
        WORKING,
    ),
    (
        "actividad|trabajo|tarea|instalación|construcción|operación|movimiento|labor|faena|haciendo",
        WORK,
    ),
    (
        "gente|persona|personas|trabajador|obrero|operario|personal|equipo|cuadrilla|empleado|contratista|subcontratista|técnico|alguien|visitante|capataz|operador|peón|encargado",
        PEOPLE,
    ),
    ("todo el mundo", EVERYONE),
    // Hazard and warning.
    (
        "chispa|chispas|chispeando|saltan chispas|trabajo en caliente|fuego|incendio|llamas|llama|ardiendo|quemando|humo|humos|gases|tóxico|cable vivo|cables vivos|cable expuesto|cables expuestos|cable pelado|cables pelados|con tensión|bajo tensión|energizado|electrificado|explosivo|fuga de gas|arco eléctrico",
        FIRE,
    ),
    (
        "peligroso|peligro|riesgo|riesgoso|arriesgado|inseguro|inestable|derrumbado|derrumbarse|derrumbe|colapsado|colapsar|cayendo|caída|escombros|resbaladizo|resbaloso|derrame|derramado|fuga|gotea|goteando|inundado|inundación|charco|aceite|carga suspendida|cargas suspendidas|maquinaria pesada|obstruido|desordenado|caliente|suelto|suelta|sueltos|sueltas|flojo|floja|flojos|flojas|bloqueado|bloqueada",
        HAZARD,
    ),
    (
        "cuidado|precaución|atención|ojo|aviso|advertencia|evitar|evita|evítalo|evítala|evite|mantente alejado|mantenerse alejado|aléjate|no pases|no pasar|no pise|no pisar|no pises|no entrar|no entres|prohibido el paso|prohibido pasar|acceso restringido|restringido|acordonado|cercado|balizado|vallado|cerrado al paso|no pases por encima|manténgase alejado|manténganse alejados|manténgase lejos",
        WARNING,
    ),
    (
        "montacargas|carretilla elevadora|carretilla|autoelevador|toro",
        FORKLIFT,
    ),
    (
        "grúa|excavadora|retroexcavadora|camión|camiones|cargadora|volquete|dumper|vehículo|plataforma elevadora|elevador|minicargadora",
        VEHICLE,
    ),
    // Curing: state, event, process.
    (
        "húmedo|mojado|fresco|blando|tierno|sin curar|sin fraguar|pegajoso|no fraguado",
        FRESH,
    ),
    (
        "vaciado|vaciamos|vaciaron|se vació|vaciar|vaciando|colado|colamos|colaron|coló|colar|colando|vertido|vertimos|vertieron|vertió|verter|vertiendo|echado|echamos|echaron|echó|hormigonado|hormigonamos|hormigonaron|hormigonar|hormigonando|aplicado|aplicamos|pintado|pintamos|pintaron|recubierto|rociado|colocado|colocamos|extendido|colada",
        POURED,
    ),
    (
        "fraguando|curando|secando|secándose|endureciendo|endureciéndose|en fraguado|en curado|todavía fraguando|aún fraguando",
        CURING,
    ),
    (
        "seco|curado|endurecido|endureció|fraguado|fraguó|duro|sólido|firme|transitable|pisable|se puede pisar|completamente curado|totalmente curado",
        CURED,
    ),
    // Calm and completion.
    (
        "vacío|desierto|desocupado|deshabitado|abandonado|inactivo|sin uso|en desuso|parado|detenido|fuera de servicio|fuera de uso|fuera de funcionamiento|apagado|apagó|apagaron|desconectado|desconectaron|desenchufado|sin tensión|desenergizado|aislado|desmontado|desmantelado|sin actividad|sin trabajo|sin movimiento|sin nadie|no pasa nada|no hay actividad|no hay trabajo",
        EMPTY,
    ),
    (
        "terminado|terminó|terminaron|terminamos|completado|completó|completaron|acabado|acabó|acabaron|finalizado|finalizó|concluido|concluyó|listo|hecho|se acabó|ha terminado|han terminado",
        FINISHED,
    ),
    (
        "tranquilo|calmado|en calma|silencioso|cerrado|cerró|cerraron|pausado|fuera de peligro|en pausa|suspendido|en espera|en descanso|de descanso|día libre|el día libre|libre|feriado|festivo|vacaciones|retirado|despejado|limpiado|se limpió|limpiaron|recogido|recogieron|asegurado|se fue|se fueron|se han ido|se ha ido|se fue a casa|se fueron a casa|fueron a casa|se marcharon|se marchó|ausente|fuera de turno|seguro|todo despejado|inofensivo|libre de peligro|sin peligro|instalado|construido|montado",
        QUIET,
    ),
    (
        "bien|normal|estable|ordenado|limpio|en orden|bueno|correcto|sin problemas",
        FINE,
    ),
    // Negation and people's absence.
    (
        "no|nunca|jamás|sin|ni|tampoco|ya no|todavía no|aún no|ningún|ninguna|ninguno|ningunos|ningunas",
        NOT,
    ),
    (
        "nadie|nada|ninguna persona|ningún trabajador|ningún obrero|no hay gente|no hay trabajadores|no hay personal|sin gente|sin personal|sin trabajadores",
        NOBODY,
    ),
    // Degree and certainty.
    (
        "muy|mucho|mucha|muchos|muchas|demasiado|demasiada|súper|tan|tanto|tanta|completamente|totalmente|extremadamente|realmente|montones|un montón",
        VERY,
    ),
    (
        "todavía|aún|sigue|siguen|seguimos|continúa|continúan",
        STILL,
    ),
    (
        "bastante|algo de|más bien|mayormente|casi|relativamente",
        FAIRLY,
    ),
    (
        "un poco|algo|ligeramente|parcialmente|en parte|algunos|algunas|unos pocos|solo|sólo|solamente|únicamente|medio",
        SLIGHTLY,
    ),
    (
        "poco|poca|pocos|pocas|apenas|casi nada|rara vez|escaso|escasa",
        LITTLE,
    ),
    (
        "quizá|quizás|tal vez|a lo mejor|puede que|podría|podrían|posiblemente|no estoy seguro|no estoy segura|dudoso|al parecer|supuestamente",
        MAYBE,
    ),
    (
        "probablemente|seguramente|creo que|parece|parece que|parecen",
        PROBABLY,
    ),
    (
        "estaba|estaban|estuvo|estuvieron|era|eran|fue|fueron|había|habían|hubo|antes|anteriormente|previamente|solía|solían",
        BEFORE,
    ),
    (
        "mañana|luego|más tarde|pronto|esta noche|próxima semana|próximo mes|previsto|programado|planeado|planificado|va a|van a|vamos a|voy a|será|serán|estará|estarán|habrá|después",
        LATER,
    ),
    // Scope: the whole site.
    (
        "zona de trabajo|zona de obras|zona de obra|área de trabajo|espacio de trabajo|lugar de trabajo|área|zona|obra|obras|sitio|lugar|entorno|ambiente|edificio|nave|taller|planta|todo|todos|toda|todas|en todas partes|por todas partes|en general|aquí|por aquí|alrededores|recinto|predio|terreno|laboratorio|sala|cuarto",
        SITE,
    ),
    // Things: families, names and their usual synonyms.
    (
        "muro|pared|tabique|tabiquería|mampostería|ladrillo|bloque|fachada|encofrado|medianera|cerramiento|albañil|albañiles|albañilería",
        WALL,
    ),
    (
        "estación de trabajo|puesto de trabajo|banco de trabajo|mesa de trabajo|banco|mesa|escritorio|puesto|cubículo",
        WORKSTATION,
    ),
    (
        "soldadura|soldar|soldando|soldado|soldador|soldadores|soldadora|suelda|sueldan|se suelda|soplete|estación de soldadura|puesto de soldadura|equipo de soldadura|máquina de soldar",
        WELDING,
    ),
    (
        "hormigón|concreto|cemento|solera|mortero|lechada|yeso|enlucido|piso|suelo|piso de cemento|piso de concreto|suelo de hormigón|radier|contrapiso",
        CEMENT,
    ),
    (
        "almacén|almacenaje|almacenamiento|bodega|depósito|estantería|estante|anaquel|rack|racks|palé|palet|pallet|pallets|tarima|paleta|caja|contenedor|material|materiales|acopio|existencias|inventario|suministros|mercancía|cajón",
        STORAGE,
    ),
    (
        "eléctrico|electricidad|conducto|cable|cables|cableado|instalación eléctrica|electricista|electricistas|tablero|tablero eléctrico|cuadro eléctrico|tubería|tubo|fontanería|plomería|fontanero|plomero|ducto|climatización|rociador|canalización",
        SERVICES,
    ),
    (
        "silla|asiento|mobiliario|mueble|muebles|sofá|taburete|armario|armarios|gabinete|gabinetes|cama|camas|estante de libros|librero|encimera|encimeras|mostrador|mostradores|butaca|butacas|sillón",
        FURNITURE,
    ),
    (
        "amoladora|esmeril|esmeriladora|radial|pulidora|amolando|esmerilando",
        GRINDER,
    ),
    ("sierra|motosierra|sierra circular|serrucho", SAW),
    (
        "máquina|maquinaria|herramienta|herramientas|taladro|compresor|generador|martillo neumático|martillo percutor|hormigonera|mezcladora",
        MACHINERY,
    ),
    ("andamio|andamiaje|escalera de mano|plataforma", SCAFFOLD),
    (
        "zanja|pozo|hoyo|agujero|excavación|hueco|foso|arqueta|abertura",
        EXCAVATION,
    ),
    (
        "pintura|pintar|epoxi|epóxico|barniz|sellador|sellante|recubrimiento|laca|adhesivo|pegamento|pintor|pintores",
        PAINT,
    ),
    ("pintando|pintan|pintándose|repintando", PAINTING),
    ("puerta|puertas|portón|portones|portal", DOOR),
    (
        "ventana|ventanas|ventanal|ventanales|marco de ventana",
        WINDOW,
    ),
    (
        "escalera|escaleras|peldaño|peldaños|escalón|escalones|caja de escalera|tramo de escalera|rellano|descansillo",
        STAIR,
    ),
    ("rampa|rampas", RAMP),
    (
        "barandilla|barandillas|baranda|barandas|barandal|barandales|pasamanos|antepecho|quitamiedos",
        RAILING,
    ),
    ("columna|columnas|pilar|pilares", COLUMN),
    (
        "viga|vigas|jácena|jácenas|vigueta|viguetas|dintel|dinteles|correa|correas",
        BEAM,
    ),
    ("losa|losas|forjado|forjados", SLAB),
    ("tejado|tejados|cubierta|cubiertas|azotea", ROOF),
    (
        "techo|techos|falso techo|cielorraso|revestimiento|revestimientos|alicatado|baldosa|baldosas|azulejo|azulejos|pavimento|solado|moqueta|parqué",
        COVERING,
    ),
    (
        "vidrio|vidrios|cristal|cristales|acristalamiento|panel|paneles|placa|placas|luna|lunas",
        GLAZING,
    ),
    ("muro cortina|muros cortina", CURTAIN_WALL),
    (
        "montante|montantes|travesaño|travesaños|zanca|zancas|riostra|riostras|perfil|perfiles|marco|marcos",
        MEMBER,
    ),
    (
        "aparato|aparatos|terminal|terminales|enchufe|enchufes|toma de corriente",
        FIXTURE,
    ),
    (
        "lavabo|lavabos|fregadero|fregaderos|pila|pilas|bañera|bañeras|ducha|duchas|grifo|grifos|urinario|urinarios|bidé|sanitario|sanitarios",
        SANITARY,
    ),
    (
        "inodoro|inodoros|retrete|retretes|váter|wc|servicios",
        TOILET,
    ),
    (
        "luz|luces|lámpara|lámparas|luminaria|luminarias|foco|focos|iluminación|aplique|apliques",
        LIGHTING,
    ),
    (
        "difusor|difusores|rejilla|rejillas|rejilla de ventilación|salida de aire|ventilación",
        AIR_TERMINAL,
    ),
    (
        "ascensor|ascensores|elevador|elevadores|montacargas|escalera mecánica|escaleras mecánicas",
        LIFT,
    ),
    // Rooms, as IFC spaces are named.
    ("cocina|cocinas|office de cocina|despensa", KITCHEN),
    (
        "baño|baños|aseo|aseos|cuarto de baño|cuartos de baño|vestuario|vestuarios",
        BATHROOM,
    ),
    (
        "pasillo|pasillos|corredor|corredores|distribuidor|galería",
        CORRIDOR,
    ),
    ("oficina|oficinas|despacho|despachos|estudio", OFFICE),
    (
        "dormitorio|dormitorios|habitación|habitaciones|alcoba|alcobas",
        BEDROOM,
    ),
    ("salón|salones|sala de estar|estar|living", LIVING_ROOM),
    ("comedor|comedores|cantina", DINING),
    (
        "vestíbulo|vestíbulos|recibidor|recepción|hall|foyer|entrada",
        LOBBY,
    ),
    (
        "sala de máquinas|cuarto técnico|sala técnica|cuarto de instalaciones|cuarto de calderas|lavandería|cuarto de servicio",
        PLANT_ROOM,
    ),
    (
        "sala de reuniones|salas de reuniones|sala de juntas",
        MEETING_ROOM,
    ),
    (
        "garaje|garajes|aparcamiento|estacionamiento|cochera",
        GARAGE,
    ),
    // Wordings whose words mean something else alone.
    (
        "esta mañana|por la mañana|en la mañana|de la mañana|hace poco|menos de|al menos|por lo menos|acabamos de|acaban de|acaba de|acabo de|ahora mismo|en este momento|por favor|el resto|lo demás|de nuevo|a casa",
        IDIOM,
    ),
];

/// Words with no meaning here, known so that typo correction leaves them be.
static NEUTRAL: &str = "el la los las lo un una unos unas al del de a en con por para sobre bajo \
    entre hacia hasta desde junto cerca lejos dentro encima debajo detrás delante frente lado \
    o u que qué quien quién cual cuál como cómo cuando cuándo donde dónde es son está están \
    estás estoy estamos ser estar hay ha han he hemos has tiene tienen tengo tenemos tener hace \
    hacen hizo hicieron hacer ir ve vaya vete vayan dirígete diríjase diríjanse dirigirse \
    continúa continuar procede proceder avanza avanzar adelante sigue destino destinos meta \
    objetivo robot robots ruta camino trayecto hoy ahora actualmente momento según \
    cronograma programa plan horario calendario también ya otro otra otros otras mismo misma \
    este esta estos estas ese esa esos esas aquel aquella su sus mi mis tu tus nuestro nuestra \
    nos se me te le les él ella ellos ellas nosotros usted ustedes yo tú hora horas minuto \
    minutos segundo segundos día días semana semanas mes meses año años tarde noche ayer \
    anteayer anoche hace antes cada más menos vez veces favor gracias hola oye sí si casa \
    parte partes pieza piezas unidad elemento objeto cosa cosas tipo centro esquina borde final \
    principal general norte sur oeste nuevo nueva viejo grande pequeño alto largo corto resto \
    demás estación cero uno dos tres cuatro cinco seis siete ocho nueve diez once \
    doce trece catorce quince veinte treinta cuarenta cincuenta sesenta cien par varios varias \
    medio media atrás durante lleva llevan llevamos recién recientemente acabamos acaban \
    pasado pasada próxima próximo temprano vía pasillo paso cerca allí allá ahí dentro \
    afuera mismo favor llegar llega voy vamos puedes puede pueden debe deben";
