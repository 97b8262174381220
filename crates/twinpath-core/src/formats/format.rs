//! Which format a site file is written in: by the media type its sender
//! names (RFC 6838 types: `application/geo+json` of RFC 7946, `model/ifc`,
//! `application/zip`, ...), else by its file name, else by its content (the
//! magic of a zip archive, the `ISO-10303-21` keyword a STEP file opens with
//! (ISO 10303-21 §5), a GeoJSON `FeatureCollection`).

use serde::Deserialize;
use serde_json::Value;

use super::error::ImportError;
use super::json;

/// A site format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// Native site JSON (`application/json`).
    Native,
    /// A GeoJSON FeatureCollection (`application/geo+json`).
    GeoJson,
    /// An IFC STEP file (`model/ifc`, `application/x-step`).
    Ifc,
    /// A Nav2 map (YAML and image, optionally a site over it), zipped
    /// (`application/zip`) or as `multipart/form-data`.
    Nav2,
}

/// The first bytes of a zip archive's first local file header.
const ZIP_MAGIC: &[u8] = b"PK\x03\x04";
/// The keyword a STEP exchange file opens with.
const STEP_MAGIC: &[u8] = b"ISO-10303-21";

impl Format {
    /// The format a media type names: lower case, without parameters.
    pub fn of_media_type(media: &str) -> Option<Format> {
        match media {
            "application/json" => Some(Format::Native),
            "application/geo+json" => Some(Format::GeoJson),
            "model/ifc" | "application/x-step" | "application/ifc" | "application/p21" => {
                Some(Format::Ifc)
            }
            "application/zip" | "application/x-zip-compressed" | "multipart/form-data" => {
                Some(Format::Nav2)
            }
            _ => None,
        }
    }

    /// The format a file name's extension names, in any case; `.json`,
    /// which native JSON and GeoJSON share, names none.
    pub fn of_file_name(name: &str) -> Option<Format> {
        let (_, extension) = name.rsplit_once('.')?;
        match extension.to_ascii_lowercase().as_str() {
            "geojson" => Some(Format::GeoJson),
            "ifc" => Some(Format::Ifc),
            "zip" => Some(Format::Nav2),
            _ => None,
        }
    }

    /// The format a JSON document is in: GeoJSON when its top-level `type`
    /// is `FeatureCollection` (RFC 7946 §3.3), a member native site JSON
    /// never has; else native.
    pub fn of_json(document: &Value) -> Format {
        match document.get("type").and_then(Value::as_str) {
            Some("FeatureCollection") => Format::GeoJson,
            _ => Format::Native,
        }
    }

    /// The format `bytes` look like; native JSON when they look like none,
    /// so that its reader names what is wrong.
    pub fn of_content(bytes: &[u8]) -> Format {
        if bytes.starts_with(ZIP_MAGIC) {
            return Format::Nav2;
        }
        let text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        if text.trim_ascii_start().starts_with(STEP_MAGIC) {
            return Format::Ifc;
        }
        json::parse(bytes).map_or(Format::Native, |v| Format::of_json(&v))
    }
}

/// Media types that say nothing of the format: what clients send when they
/// do not know it (`curl --data-binary` sends a form's type by default).
const GENERIC_MEDIA_TYPES: &[&str] = &[
    "application/octet-stream",
    "text/plain",
    "application/x-www-form-urlencoded",
];

/// The format of a site file. A media type, when given, decides: its sender
/// named it, so one that names no format is refused rather than guessed at;
/// a generic one ([`GENERIC_MEDIA_TYPES`]) counts as none. Without one, the
/// file name's extension decides, and where that names no format (`.json`,
/// none), the content.
pub fn detect(
    media_type: Option<&str>,
    file_name: Option<&str>,
    bytes: &[u8],
) -> Result<Format, ImportError> {
    match media_type.filter(|m| !GENERIC_MEDIA_TYPES.contains(m)) {
        Some(media) => Format::of_media_type(media)
            .ok_or_else(|| ImportError::UnsupportedMediaType(media.into())),
        None => Ok(file_name
            .and_then(Format::of_file_name)
            .unwrap_or_else(|| Format::of_content(bytes))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_media_type_decides_then_the_name_then_the_content() {
        let geo = br#"{"type": "FeatureCollection", "features": []}"#;
        assert_eq!(
            detect(Some("application/json"), Some("a.geojson"), geo),
            Ok(Format::Native)
        );
        assert_eq!(
            detect(Some("text/csv"), None, b""),
            Err(ImportError::UnsupportedMediaType("text/csv".into()))
        );
        assert_eq!(detect(None, Some("A.GeoJSON"), b"{}"), Ok(Format::GeoJson));
        assert_eq!(detect(None, Some("site.json"), geo), Ok(Format::GeoJson));
        assert_eq!(detect(None, Some("site.json"), b"{}"), Ok(Format::Native));
        assert_eq!(detect(None, Some("house.ifc"), b""), Ok(Format::Ifc));
        assert_eq!(
            detect(None, None, b"\xEF\xBB\xBF\n ISO-10303-21;\nHEADER;"),
            Ok(Format::Ifc)
        );
        assert_eq!(
            detect(None, Some("map"), b"PK\x03\x04rest"),
            Ok(Format::Nav2)
        );
        assert_eq!(detect(None, None, b"not json"), Ok(Format::Native));
        assert_eq!(
            detect(Some("application/octet-stream"), None, geo),
            Ok(Format::GeoJson)
        );
    }
}
