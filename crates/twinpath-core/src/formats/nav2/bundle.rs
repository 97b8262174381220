//! A Nav2 map bundle: the map YAML (ROS map format, as `map_server` reads
//! it), the image it names, and optionally a site of semantic obstacles
//! over the map, native site JSON or GeoJSON.
//!
//! A bundle comes as a zip archive (PKWARE's APPNOTE, read by the `zip`
//! crate: the YAML is `map.yaml` or the only `.yaml`, the image the entry
//! whose name the YAML's `image` gives, the site a `.json` or `.geojson`
//! entry), or as named parts (`map`, `image`, `site`) that a caller
//! collects, such as the HTTP layer from `multipart/form-data`. This module
//! reads bytes only: no HTTP.

use std::io::Read;

use serde_json::Value;
use thiserror::Error;

use super::map::{MapError, MapYaml};

/// What a Nav2 bundle holds.
#[derive(Debug, Clone)]
pub struct Bundle {
    /// The map YAML, parsed.
    pub map: MapYaml,
    /// The image's bytes (PGM or PNG).
    pub image: Vec<u8>,
    /// Semantic obstacles over the map: a JSON document, native or GeoJSON.
    pub site: Option<Value>,
}

/// Most bytes the entries a bundle uses may inflate to, together, unless
/// the caller says otherwise ([`crate::formats::ImportOptions`]): a bound
/// on zip bombs.
pub const MAX_INFLATED_BYTES: u64 = 256 << 20;

/// Why a bundle cannot be read. The message names the part or entry.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BundleError {
    /// The `map` part is not UTF-8.
    #[error("the `map` part is not UTF-8 text")]
    MapPartNotText,
    /// A part of no known name.
    #[error("unknown part `{0}`: send map, image and site")]
    UnknownPart(String),
    /// No `map` part, or no `image` part.
    #[error("a Nav2 upload needs a `map` part (the YAML) and an `image` part")]
    MissingParts,
    /// The site part or entry is not JSON.
    #[error("`{name}` is not JSON: {message}")]
    SiteNotJson {
        /// The part or entry.
        name: String,
        /// What the JSON parser said.
        message: String,
    },
    /// The bytes are not a zip archive.
    #[error("not a zip archive: {0}")]
    NotZip(String),
    /// An entry of the archive that cannot be opened.
    #[error("zip entry {index}: {message}")]
    Entry {
        /// Its position in the archive.
        index: usize,
        /// What the zip reader said.
        message: String,
    },
    /// An entry that cannot be inflated.
    #[error("zip entry `{name}`: {message}")]
    Inflate {
        /// Its name.
        name: String,
        /// What the zip reader said.
        message: String,
    },
    /// The entries used inflate past the limit, together.
    #[error("the zip's entries inflate past {limit} bytes in all (at `{name}`)")]
    InflatesTooLarge {
        /// The entry that crossed the limit.
        name: String,
        /// The limit, bytes.
        limit: u64,
    },
    /// No `.yaml` entry.
    #[error("the zip holds no map YAML")]
    NoYaml,
    /// Several `.yaml` entries, none of them `map.yaml`.
    #[error("the zip holds several YAML files and none is map.yaml")]
    SeveralYaml,
    /// The YAML entry is not UTF-8.
    #[error("the map YAML is not UTF-8")]
    YamlNotText,
    /// No entry by the name the YAML's `image` gives.
    #[error("the zip holds no image `{0}`, which the YAML names")]
    NoImage(String),
    /// The YAML is not a valid map YAML.
    #[error(transparent)]
    Map(#[from] MapError),
}

/// The parts of a bundle, as a caller receives them one by one.
#[derive(Debug, Default)]
pub struct Parts {
    yaml: Option<String>,
    image: Vec<u8>,
    site: Option<Value>,
}

impl Parts {
    /// Takes part `name`: `map` (or `yaml`), `image` or `site`. A part
    /// given twice replaces the first.
    pub fn add(&mut self, name: &str, bytes: &[u8]) -> Result<(), BundleError> {
        match name {
            "map" | "yaml" => {
                let text =
                    String::from_utf8(bytes.to_vec()).map_err(|_| BundleError::MapPartNotText)?;
                self.yaml = Some(text);
            }
            "image" => self.image = bytes.to_vec(),
            "site" => self.site = Some(json(name, bytes)?),
            other => return Err(BundleError::UnknownPart(other.into())),
        }
        Ok(())
    }

    /// The bundle, once every part is in: a map and a non-empty image.
    pub fn finish(self) -> Result<Bundle, BundleError> {
        match self.yaml {
            Some(yaml) if !self.image.is_empty() => Ok(Bundle {
                map: MapYaml::parse(&yaml)?,
                image: self.image,
                site: self.site,
            }),
            _ => Err(BundleError::MissingParts),
        }
    }
}

fn json(name: &str, bytes: &[u8]) -> Result<Value, BundleError> {
    serde_json::from_slice(bytes).map_err(|e| BundleError::SiteNotJson {
        name: name.into(),
        message: e.to_string(),
    })
}

/// An entry's file name, lower case, without its folders.
fn base(name: &str) -> String {
    name.rsplit('/').next().unwrap_or(name).to_ascii_lowercase()
}

impl Bundle {
    /// Reads a zip archive, inflating only the entries the bundle uses (the
    /// YAML, the image it names, the site), at most `max_inflated` bytes of
    /// them in all: the other entries are never inflated, and an entry
    /// whose declared size is over what is left is refused unread.
    pub fn from_zip(bytes: &[u8], max_inflated: u64) -> Result<Bundle, BundleError> {
        let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes))
            .map_err(|e| BundleError::NotZip(e.to_string()))?;
        let names = file_names(&zip)?;
        let mut inflated = Inflated {
            zip: &mut zip,
            left: max_inflated,
            limit: max_inflated,
        };
        let yaml_name = yaml_entry(&names)?;
        let yaml =
            String::from_utf8(inflated.entry(yaml_name)?).map_err(|_| BundleError::YamlNotText)?;
        let map = MapYaml::parse(&yaml)?;
        let image_name = names
            .iter()
            .find(|n| base(n) == base(&map.image))
            .ok_or_else(|| BundleError::NoImage(map.image.clone()))?;
        let image = inflated.entry(image_name)?;
        let site = names
            .iter()
            .find(|n| {
                let b = base(n);
                b.ends_with(".geojson") || b.ends_with(".json")
            })
            .map(|n| inflated.entry(n).and_then(|data| json(n, &data)))
            .transpose()?;
        Ok(Bundle { map, image, site })
    }
}

type Zip<'a> = zip::ZipArchive<std::io::Cursor<&'a [u8]>>;

/// The names of the archive's files (folders left out), read from its
/// central directory without inflating anything.
fn file_names(zip: &Zip<'_>) -> Result<Vec<String>, BundleError> {
    let mut names = Vec::new();
    for index in 0..zip.len() {
        let name = zip
            .name_for_index(index)
            .ok_or_else(|| BundleError::Entry {
                index,
                message: "no such entry".into(),
            })?
            .map_err(|e| BundleError::Entry {
                index,
                message: e.to_string(),
            })?;
        if !name.ends_with('/') {
            names.push(name.into_owned());
        }
    }
    Ok(names)
}

/// Entries inflated from one archive under one budget of bytes.
struct Inflated<'z, 'a> {
    zip: &'z mut Zip<'a>,
    left: u64,
    limit: u64,
}

impl Inflated<'_, '_> {
    /// Entry `name`'s bytes, taken from what is left of the budget.
    fn entry(&mut self, name: &str) -> Result<Vec<u8>, BundleError> {
        let too_large = || BundleError::InflatesTooLarge {
            name: name.to_string(),
            limit: self.limit,
        };
        let mut f = self.zip.by_name(name).map_err(|e| BundleError::Inflate {
            name: name.to_string(),
            message: e.to_string(),
        })?;
        // The declared size may lie, so the read is bounded as well.
        if f.size() > self.left {
            return Err(too_large());
        }
        let mut data = Vec::with_capacity(usize::try_from(f.size()).unwrap_or(0));
        (&mut f)
            .take(self.left.saturating_add(1))
            .read_to_end(&mut data)
            .map_err(|e| BundleError::Inflate {
                name: name.to_string(),
                message: e.to_string(),
            })?;
        let used = data.len() as u64;
        if used > self.left {
            return Err(too_large());
        }
        self.left -= used;
        Ok(data)
    }
}

/// The map YAML among the file names: the only `.yaml` (or `.yml`), else
/// `map.yaml`.
fn yaml_entry(names: &[String]) -> Result<&str, BundleError> {
    let yamls: Vec<&String> = names
        .iter()
        .filter(|n| base(n).ends_with(".yaml") || base(n).ends_with(".yml"))
        .collect();
    match yamls.as_slice() {
        [] => Err(BundleError::NoYaml),
        [one] => Ok(one),
        many => many
            .iter()
            .find(|n| base(n) == "map.yaml")
            .map(|n| n.as_str())
            .ok_or(BundleError::SeveralYaml),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_limit_at_all_reads_every_byte() {
        let mut out = std::io::Cursor::new(Vec::new());
        let mut zip = zip::ZipWriter::new(&mut out);
        let yaml = b"image: m.pgm\nresolution: 0.5\norigin: [0, 0, 0]\n";
        for (name, bytes) in [
            ("map.yaml", yaml.as_slice()),
            ("m.pgm", b"P5\n1 1\n255\n\0"),
        ] {
            zip.start_file(name, zip::write::SimpleFileOptions::default())
                .unwrap();
            std::io::Write::write_all(&mut zip, bytes).unwrap();
        }
        zip.finish().unwrap();
        // The read is bounded one byte past the budget: at u64::MAX that
        // bound must not wrap to nothing.
        let bundle = Bundle::from_zip(out.get_ref(), u64::MAX).unwrap();
        assert_eq!((bundle.map.resolution, bundle.image.len()), (0.5, 12));
    }
}
