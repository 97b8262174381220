//! What an IFC class says an element is: the kinds of thing ([`Concept`]s)
//! of each physical element class of IFC2X3, IFC4 and IFC4X3 (ISO 16739,
//! the `IfcBuiltElement`, `IfcFurnishingElement`, `IfcDistributionElement`,
//! `IfcTransportElement` and `IfcSpatialElement` branches).
//!
//! A class decides an obstacle's kind before any word of its names does:
//! an `IfcStair` is a stair whatever its type is called, and an `IfcWindow`
//! named "IFC Fenster - zwei Panele" is a window, so a window word never
//! lands on a stair. Classes that say nothing of what a thing is
//! (`IfcBuildingElementProxy`, `IfcElementAssembly`) give no concept: their
//! names alone speak for them.
//!
//! Imports only `meaning`.

use super::meaning::Concept::{self, *};

/// Each class, upper case and without its `StandardCase`, `ElementedCase`
/// or `Type` ending, with the concepts it gives, the kind first.
const CLASSES: &[(&str, &[Concept])] = &[
    ("IFCWALL", &[Wall]),
    ("IFCCURTAINWALL", &[Glazing, Wall]),
    ("IFCPLATE", &[Glazing]),
    ("IFCMEMBER", &[Member]),
    ("IFCCOLUMN", &[Column]),
    ("IFCBEAM", &[Beam]),
    ("IFCSLAB", &[Slab, Cement]),
    ("IFCFOOTING", &[Cement]),
    ("IFCPILE", &[Cement]),
    ("IFCROOF", &[Roof]),
    ("IFCCOVERING", &[Covering]),
    ("IFCCHIMNEY", &[Wall]),
    ("IFCSTAIR", &[Stair]),
    ("IFCSTAIRFLIGHT", &[Stair]),
    ("IFCRAMP", &[Ramp]),
    ("IFCRAMPFLIGHT", &[Ramp]),
    ("IFCRAILING", &[Railing]),
    ("IFCWINDOW", &[Window]),
    ("IFCDOOR", &[Door]),
    ("IFCSHADINGDEVICE", &[Window]),
    ("IFCFURNISHINGELEMENT", &[Furniture]),
    ("IFCFURNITURE", &[Furniture]),
    ("IFCSYSTEMFURNITUREELEMENT", &[Furniture]),
    ("IFCFLOWTERMINAL", &[Fixture]),
    ("IFCSANITARYTERMINAL", &[Sanitary, Fixture]),
    ("IFCWASTETERMINAL", &[Sanitary, Fixture]),
    ("IFCLIGHTFIXTURE", &[Lighting, Fixture]),
    ("IFCLAMP", &[Lighting, Fixture]),
    ("IFCAIRTERMINAL", &[AirTerminal, Fixture]),
    ("IFCFIRESUPPRESSIONTERMINAL", &[Fixture, Services]),
    ("IFCSTACKTERMINAL", &[Fixture, Services]),
    ("IFCOUTLET", &[Fixture, Services]),
    ("IFCELECTRICAPPLIANCE", &[Fixture, Machinery]),
    ("IFCAUDIOVISUALAPPLIANCE", &[Fixture]),
    ("IFCCOMMUNICATIONSAPPLIANCE", &[Fixture]),
    ("IFCSPACEHEATER", &[Fixture, Services]),
    ("IFCTRANSPORTELEMENT", &[Lift]),
    ("IFCSPACE", &[Room]),
    ("IFCDISTRIBUTIONELEMENT", &[Services]),
    ("IFCDISTRIBUTIONFLOWELEMENT", &[Services]),
    ("IFCDISTRIBUTIONCONTROLELEMENT", &[Services]),
    ("IFCFLOWSEGMENT", &[Services]),
    ("IFCPIPESEGMENT", &[Services]),
    ("IFCDUCTSEGMENT", &[Services]),
    ("IFCCABLESEGMENT", &[Services]),
    ("IFCCABLECARRIERSEGMENT", &[Services]),
    ("IFCFLOWFITTING", &[Services]),
    ("IFCPIPEFITTING", &[Services]),
    ("IFCDUCTFITTING", &[Services]),
    ("IFCCABLEFITTING", &[Services]),
    ("IFCCABLECARRIERFITTING", &[Services]),
    ("IFCJUNCTIONBOX", &[Services]),
    ("IFCFLOWCONTROLLER", &[Services]),
    ("IFCVALVE", &[Services]),
    ("IFCDAMPER", &[Services]),
    ("IFCSWITCHINGDEVICE", &[Services]),
    ("IFCPROTECTIVEDEVICE", &[Services]),
    ("IFCELECTRICDISTRIBUTIONBOARD", &[Services]),
    ("IFCFLOWMOVINGDEVICE", &[Services, Machinery]),
    ("IFCPUMP", &[Services, Machinery]),
    ("IFCFAN", &[Services, Machinery]),
    ("IFCCOMPRESSOR", &[Services, Machinery]),
    ("IFCFLOWSTORAGEDEVICE", &[Services]),
    ("IFCTANK", &[Services]),
    ("IFCFLOWTREATMENTDEVICE", &[Services]),
    ("IFCENERGYCONVERSIONDEVICE", &[Services, Machinery]),
    ("IFCBOILER", &[Services, Machinery]),
    ("IFCCHILLER", &[Services, Machinery]),
    ("IFCUNITARYEQUIPMENT", &[Services, Machinery]),
    ("IFCELECTRICGENERATOR", &[Services, Machinery]),
    ("IFCTRANSFORMER", &[Services]),
];

/// Endings a class name may carry that do not change what it is.
const ENDINGS: &[&str] = &["STANDARDCASE", "ELEMENTEDCASE", "TYPE"];

/// The concepts IFC class `class` (as the schema spells it, any case) gives,
/// the kind first; empty for a class that says nothing of what a thing is.
pub fn concepts(class: &str) -> &'static [Concept] {
    let upper = class.trim().to_ascii_uppercase();
    let mut name = upper.as_str();
    for ending in ENDINGS {
        if let Some(stem) = name.strip_suffix(ending)
            && stem.len() > 3
        {
            name = stem;
        }
    }
    CLASSES
        .iter()
        .find(|(c, _)| *c == name)
        .map_or(&[], |(_, concepts)| concepts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_read_with_or_without_their_endings_in_any_case() {
        assert_eq!(concepts("IfcWallStandardCase"), &[Wall]);
        assert_eq!(concepts("IFCWALL"), &[Wall]);
        assert_eq!(concepts("IfcStairFlight"), &[Stair]);
        assert_eq!(concepts("IfcWindowType"), &[Window]);
        assert_eq!(concepts("IfcSlabElementedCase"), &[Slab, Cement]);
        assert_eq!(concepts("IfcSanitaryTerminal")[0], Sanitary);
    }

    #[test]
    fn classes_that_say_nothing_give_nothing() {
        assert!(concepts("IfcBuildingElementProxy").is_empty());
        assert!(concepts("IfcElementAssembly").is_empty());
        assert!(concepts("").is_empty());
        assert!(concepts("Type").is_empty());
    }

    #[test]
    fn a_window_is_never_a_stair_nor_a_door() {
        for class in ["IfcWindow", "IfcDoor", "IfcStair", "IfcRailing"] {
            let others = ["IfcWindow", "IfcDoor", "IfcStair", "IfcRailing"]
                .iter()
                .filter(|c| **c != class);
            for other in others {
                assert!(
                    concepts(class).iter().all(|c| !concepts(other).contains(c)),
                    "{class} and {other} share a kind"
                );
            }
        }
    }
}
