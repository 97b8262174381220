//! The registry of problem codes: every `code` an error answer can carry,
//! with its usual status and its title (RFC 9457 §3.1.3: a short summary of
//! the problem type, the same for every occurrence). `openapi.yaml` lists
//! the same codes in `Problem.code`; a test keeps the two equal.

use axum::http::StatusCode;

macro_rules! codes {
    ($($variant:ident = $name:literal, $status:ident, $title:literal;)*) => {
        /// A stable machine code of an error answer.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum Code {
            $(#[doc = $title] $variant,)*
        }

        impl Code {
            /// Every code, in the order the errors table of `docs/api.md` lists them.
            pub const ALL: &[Code] = &[$(Code::$variant),*];

            /// The code as answers spell it.
            pub fn as_str(self) -> &'static str {
                match self { $(Code::$variant => $name,)* }
            }

            /// The status it is usually answered with (a layer may give
            /// `bad_request` another 4xx).
            pub fn status(self) -> StatusCode {
                match self { $(Code::$variant => StatusCode::$status,)* }
            }

            /// Its title.
            pub fn title(self) -> &'static str {
                match self { $(Code::$variant => $title,)* }
            }
        }
    };
}

codes! {
    MalformedJson = "malformed_json", BAD_REQUEST, "The body is not the JSON this endpoint takes";
    MalformedQuery = "malformed_query", BAD_REQUEST, "A query parameter has the wrong form";
    BadRequest = "bad_request", BAD_REQUEST, "The request was not understood";
    MalformedMultipart = "malformed_multipart", BAD_REQUEST, "The multipart upload cannot be read";
    InvalidIdempotencyKey = "invalid_idempotency_key", BAD_REQUEST, "The Idempotency-Key is not valid";
    Unauthorized = "unauthorized", UNAUTHORIZED, "A valid API key is needed";
    HostNotAllowed = "host_not_allowed", FORBIDDEN, "The server does not answer to that Host";
    OriginNotAllowed = "origin_not_allowed", FORBIDDEN, "A page of another origin may not change this server";
    UnknownSession = "unknown_session", NOT_FOUND, "No such session";
    UnknownObservation = "unknown_observation", NOT_FOUND, "No such observation";
    NotFound = "not_found", NOT_FOUND, "No such route";
    MethodNotAllowed = "method_not_allowed", METHOD_NOT_ALLOWED, "The route does not take this method";
    NoSite = "no_site", CONFLICT, "The session has no site yet";
    NotExportable = "not_exportable", CONFLICT, "The site has no export in that form";
    NotCaughtUp = "not_caught_up", CONFLICT, "This replica has not applied the change asked for yet";
    PayloadTooLarge = "payload_too_large", PAYLOAD_TOO_LARGE, "The body is over the limit";
    PromptTooLong = "prompt_too_long", PAYLOAD_TOO_LARGE, "The prompt is over the limit";
    UnsupportedMediaType = "unsupported_media_type", UNSUPPORTED_MEDIA_TYPE, "The body's media type is not one this endpoint reads";
    InvalidIfc = "invalid_ifc", UNPROCESSABLE_ENTITY, "The IFC file cannot be read";
    InvalidMap = "invalid_map", UNPROCESSABLE_ENTITY, "The Nav2 map cannot be read";
    InvalidValue = "invalid_value", UNPROCESSABLE_ENTITY, "A value is out of range";
    InvalidSite = "invalid_site", UNPROCESSABLE_ENTITY, "The site breaks a rule";
    GridTooLarge = "grid_too_large", UNPROCESSABLE_ENTITY, "The site's grid is over the limit";
    TooManyObstacles = "too_many_obstacles", UNPROCESSABLE_ENTITY, "The site has too many obstacles";
    UnknownObstacle = "unknown_obstacle", UNPROCESSABLE_ENTITY, "No obstacle has that id";
    StartOutside = "start_outside", UNPROCESSABLE_ENTITY, "The start is outside the site";
    GoalOutside = "goal_outside", UNPROCESSABLE_ENTITY, "The goal is outside the site";
    StartBlocked = "start_blocked", UNPROCESSABLE_ENTITY, "The start is blocked";
    GoalBlocked = "goal_blocked", UNPROCESSABLE_ENTITY, "The goal is blocked";
    NoPath = "no_path", UNPROCESSABLE_ENTITY, "No path joins start and goal";
    RouteTooDangerous = "route_too_dangerous", UNPROCESSABLE_ENTITY, "Every route found exceeds the risk budget";
    EmptyPrompt = "empty_prompt", UNPROCESSABLE_ENTITY, "The prompt is empty";
    ImageTooLarge = "image_too_large", UNPROCESSABLE_ENTITY, "The image is over the limit";
    SensorNotConfigured = "sensor_not_configured", UNPROCESSABLE_ENTITY, "The sensor is not configured";
    IdempotencyKeyReused = "idempotency_key_reused", UNPROCESSABLE_ENTITY, "The Idempotency-Key names another request";
    HistoryFull = "history_full", UNPROCESSABLE_ENTITY, "The session holds its limit of observations";
    SessionLimit = "session_limit", TOO_MANY_REQUESTS, "The server holds its limit of sessions";
    SensorUnavailable = "sensor_unavailable", BAD_GATEWAY, "The model server failed";
    SensorBadAnswer = "sensor_bad_answer", BAD_GATEWAY, "The model answered without readable scores";
    Timeout = "timeout", SERVICE_UNAVAILABLE, "The request took longer than the server allows";
    Overloaded = "overloaded", SERVICE_UNAVAILABLE, "The server is busy: retry after the Retry-After seconds";
    TooManySubscribers = "too_many_subscribers", SERVICE_UNAVAILABLE, "The session has its limit of event streams open";
    StorageUnavailable = "storage_unavailable", SERVICE_UNAVAILABLE, "The change could not be stored";
    SensorTimeout = "sensor_timeout", GATEWAY_TIMEOUT, "The model server did not answer in time";
    Internal = "internal", INTERNAL_SERVER_ERROR, "Internal error";
}

impl Code {
    /// The code named `name`, as a domain error names its fault
    /// ([`crate::site::SiteError::code`], [`crate::planner::PlanError::code`]).
    pub fn named(name: &str) -> Option<Code> {
        Code::ALL.iter().copied().find(|c| c.as_str() == name)
    }
}

impl std::fmt::Display for Code {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl PartialEq<&str> for Code {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn openapi_lists_exactly_the_registry() {
        let doc: serde_yaml::Value = serde_yaml::from_str(crate::api::ops::OPENAPI).unwrap();
        let listed: Vec<&str> =
            doc["components"]["schemas"]["Problem"]["properties"]["code"]["enum"]
                .as_sequence()
                .expect("Problem.code is an enum")
                .iter()
                .map(|v| v.as_str().unwrap())
                .collect();
        let registry: Vec<&str> = Code::ALL.iter().map(|c| c.as_str()).collect();
        assert_eq!(listed, registry);
    }

    #[test]
    fn every_code_a_domain_error_names_is_registered() {
        use crate::planner::PlanError;
        use crate::site::SiteError;
        let plan = [
            PlanError::NoPath,
            PlanError::StartOutside { x: 0.0, y: 0.0 },
            PlanError::GoalOutside { x: 0.0, y: 0.0 },
            PlanError::StartBlocked { x: 0.0, y: 0.0 },
            PlanError::GoalBlocked { x: 0.0, y: 0.0 },
            PlanError::Cancelled { expansions: 0 },
        ];
        let site = [
            SiteError::TooManyCells {
                width: 2,
                height: 1,
                limit: 1,
            },
            SiteError::TooManyObstacles { count: 2, limit: 1 },
            SiteError::TooManyVertices(2),
            SiteError::NoBounds,
            SiteError::Resolution(0.0),
            SiteError::Malformed {
                path: crate::pointer::JsonPointer::root(),
                message: String::new(),
            },
        ];
        let names = plan
            .iter()
            .map(PlanError::code)
            .chain(site.iter().map(SiteError::code));
        for name in names {
            assert!(Code::named(name).is_some(), "`{name}` is not registered");
        }
    }

    #[test]
    fn the_api_doc_error_table_names_every_code() {
        let doc = include_str!("../../docs/api.md");
        let table = doc
            .split("## Errors")
            .nth(1)
            .and_then(|rest| rest.split("\n## ").next())
            .expect("docs/api.md has an Errors section");
        for c in Code::ALL {
            assert!(
                table.contains(&format!("`{c}`")),
                "`{c}` is not in the error table of docs/api.md"
            );
        }
    }

    #[test]
    fn names_are_unique_snake_case() {
        let mut seen = std::collections::HashSet::new();
        for c in Code::ALL {
            assert!(seen.insert(c.as_str()), "{c} twice");
            assert!(
                c.as_str()
                    .bytes()
                    .all(|b| b.is_ascii_lowercase() || b == b'_')
            );
        }
    }
}
