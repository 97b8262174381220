//! What a web browser may make this server do: the `Host` allow-list
//! against DNS rebinding, and the `Origin` of unsafe requests against
//! cross-site writes when no API keys are set.
//!
//! DNS rebinding: a page under a foreign name that resolves to this
//! server's address is, to the browser, of that foreign origin, so it may
//! read every answer; only its `Host` header gives it away (the attack the
//! WHATWG Fetch standard's "CORS and DNS rebinding" notes describe, and the
//! reason development servers such as Vite and webpack-dev-server check
//! `Host`). Cross-site writes: a form or a `fetch` without a preflight
//! (`POST` as `text/plain`) reaches a keyless server from any page; the
//! browser names the page's origin in `Origin` (RFC 6454 §7, sent on every
//! non-`GET` fetch), which is checked here, and JSON bodies need a JSON media
//! type ([`super::extract::JsonBody`]), which no preflight-free request can
//! carry.

use std::net::IpAddr;
use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{Method, header};
use axum::middleware::Next;
use axum::response::Response;

use super::AppState;
use super::error::{ApiError, Code};

/// The host names a server answers to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Hosts {
    /// `*` was given: any `Host`.
    any: bool,
    /// Whether any IP literal is one (bound to every interface).
    any_ip: bool,
    /// Names and IP literals allowed, lowercase, without port or brackets.
    names: Vec<String>,
}

impl Hosts {
    /// The hosts `configured` names (`--allowed-hosts`; `*` for any), or by
    /// default the address `bind` names plus `localhost`; bound to every
    /// interface (`0.0.0.0`, `::`), any IP literal and this machine's host
    /// name too, since the server is then reached by whichever address routes
    /// to it.
    pub fn new(configured: &[String], bind: IpAddr) -> Hosts {
        let names: Vec<String> = configured
            .iter()
            .map(|h| h.trim().to_ascii_lowercase())
            .filter(|h| !h.is_empty())
            .collect();
        if !names.is_empty() {
            let any = names.iter().any(|h| h == "*");
            let names = names.iter().map(|h| bare(h).to_string()).collect();
            return Hosts {
                any,
                any_ip: false,
                names,
            };
        }
        let mut names = vec!["localhost".to_string()];
        let any_ip = bind.is_unspecified();
        if any_ip {
            names.extend(machine_name());
        } else {
            names.push(bind.to_string());
        }
        if bind.is_loopback() || any_ip {
            names.extend(["127.0.0.1".to_string(), "::1".to_string()]);
        }
        names.sort();
        names.dedup();
        Hosts {
            any: false,
            any_ip,
            names,
        }
    }

    /// Whether `authority` (a `Host` header: a name or IP literal, with an
    /// optional port) is one this server answers to.
    pub fn allows(&self, authority: &str) -> bool {
        if self.any {
            return true;
        }
        let host = bare(authority).to_ascii_lowercase();
        // `localhost` and names under it always resolve to loopback
        // (RFC 6761 §6.3), so they cannot be rebound.
        self.names.contains(&host)
            || host.ends_with(".localhost") && self.names.iter().any(|n| n == "localhost")
            || self.any_ip && host.parse::<IpAddr>().is_ok()
    }

    /// The names, for the log line at start and error messages.
    pub fn describe(&self) -> String {
        match (self.any, self.any_ip) {
            (true, _) => "*".to_string(),
            (false, true) => format!("{} and any IP address", self.names.join(", ")),
            (false, false) => self.names.join(", "),
        }
    }
}

/// The host of an authority `host[:port]` or `[v6]:port`, without port and
/// brackets.
fn bare(authority: &str) -> &str {
    if let Some(rest) = authority.strip_prefix('[') {
        return rest.split(']').next().unwrap_or(rest);
    }
    match authority.rsplit_once(':') {
        // One colon: a port. More: an IPv6 literal without brackets.
        Some((host, _)) if !host.contains(':') => host,
        _ => authority,
    }
}

/// This machine's host name, lowercase, when it has one.
fn machine_name() -> Option<String> {
    let mut buf = [0u8; 256];
    // SAFETY: gethostname writes at most `buf.len()` bytes into the buffer we own.
    let ok = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) } == 0;
    let end = buf.iter().position(|&b| b == 0)?;
    let name = std::str::from_utf8(&buf[..end]).ok()?.to_ascii_lowercase();
    (ok && !name.is_empty()).then_some(name)
}

/// Paths any `Host` may read: a load balancer's health check and a
/// Prometheus scrape name the server by whatever address they were given,
/// and neither answer holds a session's data.
fn any_host(path: &str) -> bool {
    matches!(path, "/healthz" | "/metrics")
}

/// Whether a request with `origin` to a server reached as `host` comes
/// from a page this server serves (same origin) or from one `--cors-origins`
/// allows.
fn origin_allowed(origin: &str, host: Option<&str>, cors: &[String]) -> bool {
    let listed = cors
        .iter()
        .map(|o| o.trim())
        .any(|o| o == "*" || o.eq_ignore_ascii_case(origin));
    // An origin is `scheme://host[:port]`; the page is ours when its
    // authority is the one the request was sent to.
    let same = origin
        .split_once("://")
        .is_some_and(|(_, authority)| host.is_some_and(|h| h.eq_ignore_ascii_case(authority)));
    listed || same
}

/// Refuses, before anything else runs: a `Host` this server does not
/// answer to (403 `host_not_allowed`), and, when no API keys are set, an
/// unsafe method whose `Origin` is neither this server's nor one
/// `--cors-origins` allows (403 `origin_not_allowed`). A request without
/// `Origin` (`curl`, a service) is not a browser's and passes.
pub async fn guard(
    State(state): State<Arc<AppState>>,
    req: Request,
    next: Next,
) -> Result<Response, ApiError> {
    let host = req
        .headers()
        .get(header::HOST)
        .and_then(|h| h.to_str().ok())
        .or_else(|| req.uri().authority().map(|a| a.as_str()));
    if let Some(host) = host
        && !any_host(req.uri().path())
        && !state.hosts.allows(host)
    {
        return Err(ApiError::new(
            Code::HostNotAllowed,
            format!(
                "this server answers to {}, not `{host}`: start it with `--allowed-hosts {}` \
                 (TWINPATH_ALLOWED_HOSTS) to reach it by that name",
                state.hosts.describe(),
                bare(host)
            ),
        ));
    }
    let unsafe_method = !matches!(*req.method(), Method::GET | Method::HEAD | Method::OPTIONS);
    if unsafe_method && state.config.keys().is_empty() {
        let origin = req
            .headers()
            .get(header::ORIGIN)
            .map(|o| o.to_str().unwrap_or("?"));
        if let Some(origin) = origin
            && !origin_allowed(origin, host, &state.config.cors_origins)
        {
            return Err(ApiError::new(
                Code::OriginNotAllowed,
                format!(
                    "a page at `{origin}` may not change this server, which has no API keys: \
                     add it to `--cors-origins`, or set `--api-keys`"
                ),
            ));
        }
    }
    Ok(next.run(req).await)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hosts(configured: &[&str], bind: &str) -> Hosts {
        let configured: Vec<String> = configured.iter().map(|s| s.to_string()).collect();
        Hosts::new(&configured, bind.parse().unwrap())
    }

    #[test]
    fn a_loopback_server_answers_to_its_address_and_localhost_only() {
        let h = hosts(&[], "127.0.0.1");
        for ok in [
            "127.0.0.1:8080",
            "localhost:8080",
            "LOCALHOST",
            "[::1]:8080",
            "app.localhost:3000",
        ] {
            assert!(h.allows(ok), "{ok}");
        }
        for refused in [
            "evil.example",
            "evil.example:8080",
            "192.168.1.5:8080",
            "localhost.evil.example",
        ] {
            assert!(!h.allows(refused), "{refused}");
        }
    }

    #[test]
    fn a_server_on_every_interface_answers_to_any_address_but_no_foreign_name() {
        let h = hosts(&[], "0.0.0.0");
        for ok in ["10.0.0.7:8080", "[fe80::1]:8080", "localhost"] {
            assert!(h.allows(ok), "{ok}");
        }
        assert!(!h.allows("evil.example:8080"));
    }

    #[test]
    fn a_configured_list_replaces_the_default_and_star_allows_all() {
        let h = hosts(&["twinpath", "Twin.Site.Example:8080"], "0.0.0.0");
        assert!(h.allows("twinpath:8080") && h.allows("twin.site.example"));
        assert!(!h.allows("localhost") && !h.allows("10.0.0.7"));
        assert!(hosts(&["*"], "127.0.0.1").allows("anything.example"));
    }

    #[test]
    fn an_origin_is_allowed_when_it_is_this_server_or_listed() {
        let cors = vec!["https://dash.example".to_string()];
        assert!(origin_allowed(
            "http://127.0.0.1:8080",
            Some("127.0.0.1:8080"),
            &[]
        ));
        assert!(origin_allowed(
            "https://dash.example",
            Some("127.0.0.1:8080"),
            &cors
        ));
        assert!(!origin_allowed(
            "http://evil.example",
            Some("127.0.0.1:8080"),
            &cors
        ));
        assert!(!origin_allowed("null", Some("127.0.0.1:8080"), &cors));
        // Another port on the same host is another origin.
        assert!(!origin_allowed(
            "http://127.0.0.1:9999",
            Some("127.0.0.1:8080"),
            &[]
        ));
    }
}
