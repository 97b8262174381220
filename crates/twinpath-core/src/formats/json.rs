//! JSON documents (RFC 8259) as the site formats read them: a fault names
//! its JSON pointer (RFC 6901).

use serde::{Deserialize, Deserializer};
use serde_json::Value;

use crate::pointer::JsonPointer;
use crate::site::SiteError;

/// `T` from `de`; a fault is [`SiteError::Malformed`] pointing where it
/// was found (`/obstacles/2/footprint`).
pub fn typed<'de, T: Deserialize<'de>, D: Deserializer<'de>>(de: D) -> Result<T, SiteError> {
    serde_path_to_error::deserialize(de).map_err(|e| SiteError::Malformed {
        path: JsonPointer::at(e.path()),
        message: e.inner().to_string(),
    })
}

/// The JSON document in `bytes`. As the HTTP layer always has, the first
/// value is read and what follows it is not looked at.
pub fn parse(bytes: &[u8]) -> Result<Value, SiteError> {
    typed(&mut serde_json::Deserializer::from_slice(bytes))
}
