//! The one way in: a site file's bytes, in any [`Format`], become a draft
//! of the site and a report of what the import did, under the caller's
//! [`ImportOptions`].

use serde_json::Value;

use super::error::ImportError;
use super::format::Format;
use super::ifc::{self, IfcError, IfcReport};
use super::nav2::{self, bundle::Bundle};
use super::options::ImportOptions;
use super::{geojson, json, native};
use crate::site::{Site, SiteDraft, SiteError, SiteLimits};

/// What an import reports beside the site.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Report {
    /// An IFC model's storeys, the one cut, the band, and what could not be
    /// read; `None` for other formats.
    pub ifc: Option<IfcReport>,
}

/// A site file read: its draft, the options' overrides applied, and the
/// report. [`Import::build`] checks the draft against the options' limits;
/// until then the report can be shown even for a site that fails them.
#[derive(Debug, Clone)]
pub struct Import {
    /// The site as the file describes it, before the site rules.
    pub draft: SiteDraft,
    /// What the import did beside it.
    pub report: Report,
    limits: SiteLimits,
}

impl Import {
    fn new(mut draft: SiteDraft, report: Report, options: &ImportOptions) -> Import {
        options.overrides.apply(&mut draft);
        Import {
            draft,
            report,
            limits: options.limits,
        }
    }

    /// The site, checked against the site rules and the limits of the
    /// options it was imported with, and the report.
    pub fn build(self) -> Result<(Site, Report), ImportError> {
        Ok((Site::build(self.draft, &self.limits)?, self.report))
    }
}

/// Reads `bytes` as `format`: native JSON, GeoJSON, an IFC model (text; a
/// byte that is not UTF-8 reads as U+FFFD, which STEP's own check then
/// names) or a zipped Nav2 bundle.
pub fn import(
    format: Format,
    bytes: &[u8],
    options: &ImportOptions,
) -> Result<Import, ImportError> {
    match format {
        Format::Native | Format::GeoJson => {
            let draft = document(format, json::parse(bytes)?)?;
            Ok(Import::new(draft, Report::default(), options))
        }
        Format::Ifc => {
            let text = String::from_utf8_lossy(bytes);
            let (draft, report) = ifc::read_until(&text, &options.ifc, &options.stop)
                .map_err(|e| match e {
                    IfcError::Stopped(s) => ImportError::Stopped(s),
                    e => ImportError::Ifc(e),
                })?
                .into_parts();
            let report = Report { ifc: Some(report) };
            Ok(Import::new(draft, report, options))
        }
        Format::Nav2 => import_bundle(
            Bundle::from_zip(bytes, options.max_inflated_bytes)?,
            options,
        ),
    }
}

/// Reads a Nav2 bundle already taken apart (the parts of a multipart
/// upload): the map as the base layer, under the site's obstacles if it
/// has a site.
pub fn import_bundle(bundle: Bundle, options: &ImportOptions) -> Result<Import, ImportError> {
    options.stop.check()?;
    let held = options
        .memory
        .hold(nav2::image::decoded_bytes(&bundle.image))?;
    let base = nav2::read(&bundle.map, &bundle.image, options.limits.max_cells)?;
    drop(held);
    options.stop.check()?;
    let mut draft = match bundle.site {
        Some(site) => document(Format::of_json(&site), site)?,
        None => SiteDraft::default(),
    };
    draft.base = Some(base);
    Ok(Import::new(draft, Report::default(), options))
}

/// The draft of a native or GeoJSON document.
fn document(format: Format, value: Value) -> Result<SiteDraft, SiteError> {
    if format == Format::GeoJson {
        geojson::draft(value)
    } else {
        native::draft(value)
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicU64, Ordering};

    use super::*;
    use crate::formats::MemoryGate;
    use crate::formats::nav2::MapYaml;
    use crate::stop::{Stop, Stopped};

    /// A 300 × 200 PGM map bundle.
    fn bundle() -> Bundle {
        let mut image = b"P5\n300 200\n255\n".to_vec();
        image.extend(std::iter::repeat_n(254u8, 300 * 200));
        let map = MapYaml::parse("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]").unwrap();
        Bundle {
            map,
            image,
            site: None,
        }
    }

    #[test]
    fn a_decode_holds_its_raster_in_the_budget_and_is_refused_without_room() {
        let asked = Arc::new(AtomicU64::new(0));
        let room = {
            let asked = asked.clone();
            MemoryGate::new(move |bytes| {
                asked.store(bytes, Ordering::Relaxed);
                Some(Box::new(()) as crate::formats::options::Held)
            })
        };
        let options = ImportOptions {
            memory: room,
            ..ImportOptions::default()
        };
        let import = import_bundle(bundle(), &options).unwrap();
        assert_eq!(asked.load(Ordering::Relaxed), 300 * 200);
        assert_eq!(import.draft.base.as_ref().unwrap().size(), (300, 200));
        let none = ImportOptions {
            memory: MemoryGate::new(|_| None),
            ..ImportOptions::default()
        };
        assert!(matches!(
            import_bundle(bundle(), &none),
            Err(ImportError::Busy { bytes: 60_000 })
        ));
    }

    #[test]
    fn a_stopped_import_gives_up_before_its_decode() {
        let stop = Stop::new();
        stop.raise();
        let options = ImportOptions {
            stop,
            memory: MemoryGate::new(|_| panic!("no decode once stopped")),
            ..ImportOptions::default()
        };
        assert!(matches!(
            import_bundle(bundle(), &options),
            Err(ImportError::Stopped(Stopped))
        ));
        let options = ImportOptions {
            stop: Stop::new(),
            ..ImportOptions::default()
        };
        assert!(import_bundle(bundle(), &options).is_ok());
    }
}
