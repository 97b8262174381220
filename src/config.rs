//! Settings of `twinpath serve`, from flags and their `TWINPATH_*` environment
//! twins (flags win), with the defaults `docs/configuration.md` lists.

use std::net::SocketAddr;
use std::time::Duration;

use clap::{Args, ValueEnum};

use crate::site::SiteLimits;

pub use crate::sensor::SensorKind;

/// Log line format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LogFormat {
    /// Human-readable lines.
    Text,
    /// One JSON object per line.
    Json,
}

/// Everything `serve` is configured by.
#[derive(Debug, Clone, Args)]
pub struct ServeConfig {
    /// Address to listen on.
    #[arg(long, env = "TWINPATH_BIND", default_value = "127.0.0.1:8080")]
    pub bind: SocketAddr,
    /// Default danger sensor for prompts.
    #[arg(long, env = "TWINPATH_SENSOR", value_enum, default_value = "lexicon")]
    pub sensor: SensorKind,
    /// OpenAI-compatible base URL, the part before `/chat/completions`.
    #[arg(long, env = "TWINPATH_LLM_BASE_URL")]
    pub llm_base_url: Option<String>,
    /// Model name sent to the language model.
    #[arg(long, env = "TWINPATH_LLM_MODEL")]
    pub llm_model: Option<String>,
    /// API key of the language model (else `OPENAI_API_KEY`); never logged.
    #[arg(long, env = "TWINPATH_LLM_API_KEY", hide_env_values = true)]
    pub llm_api_key: Option<String>,
    /// Sampling temperature of the language model, 0 to 2. Low by default,
    /// for one read that is the model's most likely answer; 1.0 for the
    /// paper's repeated sampling.
    #[arg(long, env = "TWINPATH_LLM_TEMPERATURE", default_value_t = DEFAULT_TEMPERATURE, value_parser = temperature)]
    pub llm_temperature: f64,
    /// Time limit of one language-model call, seconds (fractions allowed).
    #[arg(long, env = "TWINPATH_LLM_TIMEOUT_SECS", default_value_t = 20.0, value_parser = positive_secs)]
    pub llm_timeout_secs: f64,
    /// Retries of a failed language-model call.
    #[arg(long, env = "TWINPATH_LLM_RETRIES", default_value_t = 2)]
    pub llm_retries: u32,
    /// `max_tokens` of every language-model request; default: sized to the
    /// entries sent, room for one answer per obstacle or group with its
    /// longest reason (at most 16,384).
    #[arg(long, env = "TWINPATH_LLM_MAX_TOKENS", value_parser = clap::value_parser!(u32).range(1..))]
    pub llm_max_tokens: Option<u32>,
    /// The language model's context, tokens: alike obstacles are folded
    /// into fewer entries until the request and its longest answer fit.
    /// Default: unknown, at most 200 entries whatever their length.
    #[arg(long, env = "TWINPATH_LLM_CONTEXT_TOKENS", value_parser = clap::value_parser!(u32).range(1..))]
    pub llm_context_tokens: Option<u32>,
    /// Most language-model calls in flight at once, over every prompt and
    /// sample.
    #[arg(long, env = "TWINPATH_LLM_CONCURRENCY", default_value_t = 2, value_parser = at_least_one)]
    pub llm_concurrency: usize,
    /// Bearer keys that may call `/v1/*`, comma-separated; none leaves the API open.
    #[arg(
        long,
        env = "TWINPATH_API_KEYS",
        value_delimiter = ',',
        hide_env_values = true
    )]
    pub api_keys: Vec<String>,
    /// Host names the server answers to, comma-separated (`*` for any). Default:
    /// the bound address and `localhost` (bound to `0.0.0.0` or `::`, any IP
    /// address and this machine's name too); any other `Host` is 403
    /// `host_not_allowed`, which stops DNS rebinding.
    #[arg(long, env = "TWINPATH_ALLOWED_HOSTS", value_delimiter = ',')]
    pub allowed_hosts: Vec<String>,
    /// Browser origins allowed by CORS, comma-separated (`*` for any); none sends no CORS headers.
    #[arg(long, env = "TWINPATH_CORS_ORIGINS", value_delimiter = ',')]
    pub cors_origins: Vec<String>,
    /// Largest request body, bytes.
    #[arg(long, env = "TWINPATH_MAX_BODY_BYTES", default_value_t = 16 * 1024 * 1024)]
    pub max_body_bytes: usize,
    /// Largest site grid, cells.
    #[arg(long, env = "TWINPATH_MAX_CELLS", default_value_t = SiteLimits::default().max_cells)]
    pub max_cells: usize,
    /// Most bytes a zipped Nav2 map's entries may inflate to, together
    /// (only the entries the map uses are inflated).
    #[arg(long, env = "TWINPATH_MAX_INFLATED_BYTES", default_value_t = crate::formats::nav2::bundle::MAX_INFLATED_BYTES)]
    pub max_inflated_bytes: u64,
    /// Most obstacles in one site.
    #[arg(long, env = "TWINPATH_MAX_OBSTACLES", default_value_t = SiteLimits::default().max_obstacles)]
    pub max_obstacles: usize,
    /// Most sessions held at once.
    #[arg(long, env = "TWINPATH_MAX_SESSIONS", default_value_t = 100)]
    pub max_sessions: usize,
    /// A session unused this long is dropped, seconds.
    #[arg(long, env = "TWINPATH_SESSION_IDLE_SECS", default_value_t = 3600)]
    pub session_idle_secs: u64,
    /// Longest prompt text, bytes.
    #[arg(long, env = "TWINPATH_MAX_PROMPT_BYTES", default_value_t = 4096)]
    pub max_prompt_bytes: usize,
    /// A request running longer is answered 503 `timeout`, seconds.
    #[arg(long, env = "TWINPATH_REQUEST_TIMEOUT_SECS", default_value_t = 30)]
    pub request_timeout_secs: u64,
    /// A connection must finish a request's headers this long after
    /// opening or after the request's first byte, else it is closed, seconds.
    #[arg(long, env = "TWINPATH_HEADER_TIMEOUT_SECS", default_value_t = 10.0, value_parser = positive_secs)]
    pub header_timeout_secs: f64,
    /// A request's body must arrive in full this long after its headers,
    /// else the connection is closed, seconds.
    #[arg(long, env = "TWINPATH_BODY_TIMEOUT_SECS", default_value_t = 30.0, value_parser = positive_secs)]
    pub body_timeout_secs: f64,
    /// Slowest a request's body may arrive, bytes a second on average after
    /// its first 2 s (0 for no minimum): a slower one is closed, so a trickle
    /// cannot hold its place for the whole body timeout.
    #[arg(long, env = "TWINPATH_MIN_UPLOAD_RATE", default_value_t = 1024.0, value_parser = rate)]
    pub min_upload_rate: f64,
    /// Most requests whose bodies are arriving at once; one more is 503
    /// `overloaded` before its body is read. Default: a quarter of the
    /// connection cap.
    #[arg(long, env = "TWINPATH_MAX_UPLOADS", value_parser = at_least_one)]
    pub max_uploads: Option<usize>,
    /// A kept-alive connection waiting this long for its next request is
    /// closed, seconds.
    #[arg(long, env = "TWINPATH_KEEP_ALIVE_SECS", default_value_t = 60.0, value_parser = positive_secs)]
    pub keep_alive_secs: f64,
    /// Most connections open at once; at the cap a new connection evicts the
    /// one idle the longest. Default: the open-file limit (raised to its
    /// hard limit at start) less 64, less two per session when a data
    /// directory is set, at most 65,536.
    #[arg(long, env = "TWINPATH_MAX_CONNECTIONS", value_parser = clap::value_parser!(u64).range(1..))]
    pub max_connections: Option<u64>,
    /// Keep sessions in this directory: every change is journaled before it
    /// is acknowledged, and a restart serves every session as it was.
    /// Without it sessions live in memory only.
    #[arg(long, env = "TWINPATH_DATA_DIR")]
    pub data_dir: Option<std::path::PathBuf>,
    /// Keep sessions in the replicated log on NATS JetStream at this URL
    /// (`nats://host:port`, several comma-separated for a cluster): every
    /// replica pointed at the same NATS serves every session. Not with
    /// `--data-dir`.
    #[arg(long, env = "TWINPATH_STORE", value_parser = nats_url, conflicts_with = "data_dir")]
    pub store: Option<String>,
    /// NATS credentials file (`.creds`: JWT and NKey seed).
    #[arg(long, env = "TWINPATH_NATS_CREDS")]
    pub nats_creds: Option<std::path::PathBuf>,
    /// NATS user (with `--nats-password`).
    #[arg(long, env = "TWINPATH_NATS_USER", requires = "nats_password")]
    pub nats_user: Option<String>,
    /// NATS password; never logged.
    #[arg(
        long,
        env = "TWINPATH_NATS_PASSWORD",
        hide_env_values = true,
        requires = "nats_user"
    )]
    pub nats_password: Option<String>,
    /// NATS token; never logged.
    #[arg(long, env = "TWINPATH_NATS_TOKEN", hide_env_values = true)]
    pub nats_token: Option<String>,
    /// Copies a NATS cluster keeps of the stream, the snapshot bucket and the
    /// object store when this replica creates them (1 to 5; 3 survives the
    /// loss of one server).
    #[arg(long, env = "TWINPATH_NATS_REPLICAS", default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=5))]
    pub nats_replicas: u8,
    /// Longest wait of a read with `?min_seq=` for this replica to apply
    /// that change, milliseconds; past it 409 `not_caught_up`.
    #[arg(long, env = "TWINPATH_MIN_SEQ_WAIT_MS", default_value_t = 2_000)]
    pub min_seq_wait_ms: u64,
    /// When journal writes reach the disk: before each answer (`always`), on
    /// a timer (`interval`), or when the OS decides (`never`).
    #[arg(long, env = "TWINPATH_FSYNC", value_enum, default_value = "always")]
    pub fsync: crate::store::disk::journal::FsyncPolicy,
    /// The `interval` policy's period, milliseconds.
    #[arg(long, env = "TWINPATH_FSYNC_INTERVAL_MS", default_value_t = 200)]
    pub fsync_interval_ms: u64,
    /// A session's journal is folded into a snapshot after this many records.
    #[arg(long, env = "TWINPATH_SNAPSHOT_EVERY", default_value_t = 10_000)]
    pub snapshot_every: u64,
    /// An `Idempotency-Key` is remembered this long, seconds.
    #[arg(long, env = "TWINPATH_IDEMPOTENCY_TTL_SECS", default_value_t = 86_400)]
    pub idempotency_ttl_secs: u64,
    /// Most `Idempotency-Key`s remembered per session (the oldest go first).
    #[arg(long, env = "TWINPATH_IDEMPOTENCY_MAX_KEYS", default_value_t = crate::store::idempotency::DEFAULT_MAX_KEYS)]
    pub idempotency_max_keys: usize,
    /// Worker threads for CPU-heavy work (site builds and imports, plans,
    /// cost maps, exports); default the core count.
    #[arg(long, env = "TWINPATH_WORKERS", value_parser = at_least_one)]
    pub workers: Option<usize>,
    /// Most jobs waiting for a worker; past it 503 `overloaded` with
    /// `Retry-After`. One session may fill half of it.
    #[arg(long, env = "TWINPATH_QUEUE_DEPTH", default_value_t = 128, value_parser = at_least_one)]
    pub queue_depth: usize,
    /// Most jobs of one session running at once; default every worker but
    /// one (at least one), so one session cannot take every worker.
    #[arg(long, env = "TWINPATH_SESSION_WORKERS", value_parser = at_least_one)]
    pub session_workers: Option<usize>,
    /// Memory budget of the renders in flight (cost maps, Nav2 images),
    /// bytes: each reserves its estimate before it starts, and waits up to
    /// half the request timeout for room (then 503 `overloaded`).
    #[arg(long, env = "TWINPATH_RENDER_MEMORY_BYTES", default_value_t = 256 * 1024 * 1024)]
    pub render_memory_bytes: u64,
    /// Most bytes of remembered keys per session: their keys, fingerprints
    /// and locations, not the observations they answer with (the oldest go
    /// first; the newest is kept even when it alone is larger).
    #[arg(long, env = "TWINPATH_IDEMPOTENCY_MAX_BYTES", default_value_t = crate::store::KeyPolicy::default().max_bytes)]
    pub idempotency_max_bytes: usize,
    /// Most observations one session's history holds; past it an observation
    /// is 422 `history_full` until a retraction frees room.
    #[arg(long, env = "TWINPATH_MAX_OBSERVATIONS", default_value_t = crate::store::DEFAULT_MAX_OBSERVATIONS)]
    pub max_observations: usize,
    /// Most bytes one session's history holds, resident (each observation's
    /// compact form, and those retracted that an idempotency key still
    /// answers with); past it an observation is 422 `history_full` until a
    /// retraction frees room.
    #[arg(long, env = "TWINPATH_MAX_HISTORY_BYTES", default_value_t = crate::store::DEFAULT_MAX_HISTORY_BYTES)]
    pub max_history_bytes: usize,
    /// Most bytes of JSON (about) one page of `GET .../observations` or
    /// `GET /v1/sessions` holds: a page stops early, with its `next`, once it
    /// reaches them (the first item always counts).
    #[arg(long, env = "TWINPATH_MAX_PAGE_BYTES", default_value_t = DEFAULT_MAX_PAGE_BYTES)]
    pub max_page_bytes: usize,
    /// Most observations one page of `GET .../observations` holds (`limit`).
    #[arg(long, env = "TWINPATH_MAX_PAGE_SIZE", default_value_t = 1_000)]
    pub max_page_size: usize,
    /// Events of a session kept for resuming its event stream
    /// (`Last-Event-ID`); a client further behind is sent `reset`.
    #[arg(long, env = "TWINPATH_EVENTS_REPLAY", default_value_t = crate::store::events::DEFAULT_REPLAY, value_parser = at_least_one)]
    pub events_replay: usize,
    /// Most event streams open on one session at once; past it 503
    /// `too_many_subscribers`.
    #[arg(long, env = "TWINPATH_EVENTS_MAX_SUBSCRIBERS", default_value_t = crate::store::events::DEFAULT_MAX_SUBSCRIBERS, value_parser = at_least_one)]
    pub events_max_subscribers: usize,
    /// Most event streams open at once over every session; one more is 503
    /// `overloaded`. Default: a quarter of the connection cap.
    #[arg(long, env = "TWINPATH_EVENTS_MAX_STREAMS", value_parser = at_least_one)]
    pub events_max_streams: Option<usize>,
    /// An event stream with nothing to say sends a heartbeat (a comment
    /// line) this often, seconds; at most half the keep-alive, so a quiet
    /// stream is never closed as idle.
    #[arg(long, env = "TWINPATH_EVENTS_HEARTBEAT_SECS", default_value_t = 15.0, value_parser = positive_secs)]
    pub events_heartbeat_secs: f64,
    /// Log format; the level comes from `RUST_LOG` (default `info`).
    #[arg(long, env = "TWINPATH_LOG_FORMAT", value_enum, default_value = "text")]
    pub log_format: LogFormat,
}

/// The default `--max-page-bytes`: 8 MiB of JSON, a default page of
/// readings of a few hundred obstacles each, five readings of a
/// 10,000-obstacle site.
pub const DEFAULT_MAX_PAGE_BYTES: usize = 8 * 1024 * 1024;

/// The default sampling temperature of the language model: near the
/// model's most likely answer, which one read should be, without the
/// repetition loops of greedy decoding (0) in small models.
pub const DEFAULT_TEMPERATURE: f64 = 0.2;

/// A sampling temperature: 0 to 2, the range OpenAI's API takes.
fn temperature(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(t) if (0.0..=2.0).contains(&t) => Ok(t),
        _ => Err(format!("`{s}` must be a number from 0 to 2")),
    }
}

/// A time limit in seconds: finite and positive, at most a day.
fn positive_secs(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("`{s}` is not a number of seconds"))?;
    if v.is_finite() && v > 0.0 && v <= 86_400.0 {
        Ok(v)
    } else {
        Err(format!(
            "`{s}` must be more than 0 and at most 86400 seconds"
        ))
    }
}

/// A NATS server list: `nats://` or `tls://` URLs, comma-separated, each
/// one the client can reach ([`crate::store::nats::servers`]).
fn nats_url(s: &str) -> Result<String, String> {
    let ok = !s.is_empty()
        && s.split(',').all(|u| {
            let rest = u
                .trim()
                .strip_prefix("nats://")
                .or_else(|| u.trim().strip_prefix("tls://"));
            rest.is_some_and(|r| !r.is_empty())
        });
    match ok {
        true => crate::store::nats::servers(s).map(|_| s.to_string()),
        false => Err(
            "the store must be `nats://host:port` (or `tls://`; several comma-separated)".into(),
        ),
    }
}

/// A rate in bytes a second: finite, zero or more.
fn rate(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!(
            "`{s}` must be a number of bytes a second, 0 or more"
        )),
    }
}

/// A count of at least 1.
fn at_least_one(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("`{s}` must be a whole number of at least 1")),
    }
}

impl ServeConfig {
    /// The site limits these settings impose.
    pub fn site_limits(&self) -> SiteLimits {
        SiteLimits {
            max_cells: self.max_cells,
            max_obstacles: self.max_obstacles,
        }
    }

    /// The request time limit.
    pub fn request_timeout(&self) -> Duration {
        Duration::from_secs(self.request_timeout_secs.max(1))
    }

    /// The work pool's sizes.
    pub fn pool_limits(&self) -> crate::work::PoolLimits {
        crate::work::PoolLimits::new(self.workers, self.queue_depth, self.session_workers)
    }

    /// How long a render waits for room in the memory budget.
    pub fn budget_wait(&self) -> Duration {
        self.request_timeout() / 2
    }

    /// The connection limits, the cap derived from `nofile` open files
    /// unless `--max-connections` sets it: a session's journal and a
    /// snapshot being written are two files each, kept free.
    pub fn connection_limits(&self, nofile: Option<u64>) -> crate::server::connections::Limits {
        let reserved = if self.data_dir.is_some() {
            2 * self.max_sessions as u64
        } else {
            0
        };
        use crate::server::connections::Limits;
        let derived = crate::server::nofile::connection_cap(nofile, reserved);
        let max_connections = self
            .max_connections
            .map_or(derived, |m| usize::try_from(m).unwrap_or(usize::MAX));
        Limits {
            timeouts: crate::server::connections::Timeouts {
                header: Duration::from_secs_f64(self.header_timeout_secs),
                body: Duration::from_secs_f64(self.body_timeout_secs),
                idle: Duration::from_secs_f64(self.keep_alive_secs),
                min_body_rate: self.min_upload_rate,
            },
            max_connections,
            max_uploads: self.max_uploads.unwrap_or(Limits::quarter(max_connections)),
        }
    }

    /// Most event streams open at once under a connection cap of
    /// `max_connections`.
    pub fn max_streams(&self, max_connections: usize) -> usize {
        self.events_max_streams
            .unwrap_or(crate::server::connections::Limits::quarter(max_connections))
    }

    /// The bounds of each session's events.
    pub fn event_limits(&self) -> crate::store::EventLimits {
        crate::store::EventLimits {
            replay: self.events_replay,
            max_subscribers: self.events_max_subscribers,
        }
    }

    /// How often a quiet event stream sends a heartbeat: the flag's period,
    /// at most half the keep-alive (a connection that writes nothing for the
    /// keep-alive is closed).
    pub fn heartbeat(&self) -> Duration {
        Duration::from_secs_f64(self.events_heartbeat_secs.min(self.keep_alive_secs / 2.0))
    }

    /// How to reach the replicated log, when `--store` names one.
    pub fn nats(&self) -> Option<crate::store::nats::NatsOptions> {
        Some(crate::store::nats::NatsOptions {
            url: self.store.clone()?,
            creds: self.nats_creds.clone(),
            user: self.nats_user.clone(),
            password: self.nats_password.clone(),
            token: self.nats_token.clone(),
            replicas: self.nats_replicas.into(),
        })
    }

    /// The store these settings describe: its limits, and where it keeps
    /// sessions (`--store`, else `--data-dir`, else memory; the two flags
    /// exclude each other).
    pub fn store_options(&self) -> crate::store::StoreOptions {
        use crate::store::BackendOptions;
        let backend = match (self.nats(), &self.data_dir) {
            (Some(options), _) => BackendOptions::Nats {
                options,
                snapshot_every: self.snapshot_every,
            },
            (None, Some(dir)) => BackendOptions::Disk {
                dir: dir.clone(),
                fsync: self.fsync,
                snapshot_every: self.snapshot_every,
            },
            (None, None) => BackendOptions::Memory,
        };
        crate::store::StoreOptions {
            max_sessions: self.max_sessions,
            key_policy: self.key_policy(),
            history: self.history_limits(),
            event_limits: self.event_limits(),
            backend,
        }
    }

    /// How long a read with `?min_seq=` waits.
    pub fn min_seq_wait(&self) -> Duration {
        Duration::from_millis(self.min_seq_wait_ms)
    }

    /// The idle time after which a session is dropped.
    pub fn session_idle(&self) -> Duration {
        Duration::from_secs(self.session_idle_secs.max(1))
    }

    /// How much history one session holds.
    pub fn history_limits(&self) -> crate::store::HistoryLimits {
        crate::store::HistoryLimits {
            max_observations: self.max_observations,
            max_bytes: self.max_history_bytes,
        }
    }

    /// How idempotency keys are kept.
    pub fn key_policy(&self) -> crate::store::KeyPolicy {
        crate::store::KeyPolicy {
            ttl: Duration::from_secs(self.idempotency_ttl_secs.max(1)),
            max: self.idempotency_max_keys.max(1),
            max_bytes: self.idempotency_max_bytes,
        }
    }

    /// The `llm` sensor's settings, or what is missing for it. The key is
    /// `--llm-api-key` (`TWINPATH_LLM_API_KEY`), else `OPENAI_API_KEY`, as
    /// OpenAI's own clients read it.
    pub fn llm(&self) -> Result<crate::sensor::llm::LlmConfig, String> {
        let (Some(base_url), Some(model)) = (&self.llm_base_url, &self.llm_model) else {
            return Err(
                "set TWINPATH_LLM_BASE_URL and TWINPATH_LLM_MODEL (or --llm-base-url and \
                        --llm-model) to an OpenAI-compatible server"
                    .into(),
            );
        };
        let api_key = self
            .llm_api_key
            .clone()
            .or_else(|| std::env::var("OPENAI_API_KEY").ok())
            .filter(|k| !k.is_empty());
        Ok(crate::sensor::llm::LlmConfig {
            base_url: base_url.clone(),
            model: model.clone(),
            api_key,
            temperature: self.llm_temperature,
            timeout: Duration::from_secs_f64(self.llm_timeout_secs),
            retries: self.llm_retries,
            max_tokens: self.llm_max_tokens,
            context_tokens: self.llm_context_tokens,
            concurrency: self.llm_concurrency,
        })
    }

    /// What these settings cannot mean, said before the server starts: keys
    /// given that are all empty (`TWINPATH_API_KEYS=","` would otherwise
    /// leave the API open to everyone), and CORS for every origin without
    /// keys (any web page in the world could then drive the server through
    /// its visitors' browsers).
    pub fn check(&self) -> Result<(), String> {
        // An empty value (`TWINPATH_API_KEYS=`, as compose writes an unset
        // variable) is no keys, deliberately; separators or blanks alone are
        // a mistake.
        let empty = matches!(self.api_keys.as_slice(), [] | [_])
            && self.api_keys.iter().all(String::is_empty);
        if !empty && self.keys().is_empty() {
            return Err(
                "--api-keys (TWINPATH_API_KEYS) is set but names no key: give at least one \
                 non-empty key, or unset it to run without keys"
                    .into(),
            );
        }
        let every_origin = self.cors_origins.iter().any(|o| o.trim() == "*");
        if every_origin && self.keys().is_empty() {
            return Err(
                "--cors-origins '*' without --api-keys lets any web page change this server \
                 from its visitors' browsers: name the origins (--cors-origins \
                 https://dashboard.example), or set --api-keys"
                    .into(),
            );
        }
        Ok(())
    }

    /// The API keys, empty entries dropped.
    pub fn keys(&self) -> Vec<String> {
        self.api_keys
            .iter()
            .map(|k| k.trim().to_string())
            .filter(|k| !k.is_empty())
            .collect()
    }

    /// The defaults, as if no flags were given (`TWINPATH_*` variables still
    /// apply), bound to port 0 on loopback: for tests and embedding.
    pub fn for_tests() -> ServeConfig {
        use clap::Parser;
        #[derive(Parser)]
        struct Wrap {
            #[command(flatten)]
            config: ServeConfig,
        }
        let mut config = Wrap::parse_from(["twinpath"]).config;
        config.bind = SocketAddr::from(([127, 0, 0, 1], 0));
        config
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Wrap {
        #[command(flatten)]
        config: ServeConfig,
    }

    fn parse(args: &[&str]) -> Result<ServeConfig, clap::Error> {
        Wrap::try_parse_from(std::iter::once("twinpath").chain(args.iter().copied()))
            .map(|w| w.config)
    }

    #[test]
    fn work_pool_flags_take_one_and_refuse_zero() {
        let at_limit = parse(&[
            "--workers",
            "1",
            "--queue-depth",
            "1",
            "--session-workers",
            "1",
        ])
        .unwrap()
        .pool_limits();
        assert_eq!(
            at_limit,
            crate::work::PoolLimits {
                workers: 1,
                queue_depth: 1,
                session_workers: 1
            }
        );
        for flag in ["--workers", "--queue-depth", "--session-workers"] {
            assert!(parse(&[flag, "0"]).is_err(), "{flag} 0 is refused");
        }
        // A share above the workers is cut to them; by default one is kept free.
        let wide = parse(&["--workers", "3", "--session-workers", "9"]).unwrap();
        assert_eq!(wide.pool_limits().session_workers, 3);
        let default = parse(&["--workers", "3"]).unwrap().pool_limits();
        assert_eq!((default.session_workers, default.queue_depth), (2, 128));
    }

    /// The `llm` settings of `args`, with a model server named.
    fn llm(args: &[&str]) -> Result<crate::sensor::llm::LlmConfig, clap::Error> {
        let named = [
            "--llm-base-url",
            "http://127.0.0.1:1/v1",
            "--llm-model",
            "m",
        ];
        parse(&[&named[..], args].concat()).map(|c| c.llm().unwrap())
    }

    #[test]
    fn llm_limits_take_their_ends_and_refuse_past_them() {
        let default = llm(&[]).unwrap();
        assert_eq!(default.temperature, DEFAULT_TEMPERATURE);
        assert_eq!((default.max_tokens, default.concurrency), (None, 2));
        assert_eq!(default.context_tokens, None);
        for t in ["0", "2", "1.0"] {
            assert_eq!(
                llm(&["--llm-temperature", t]).unwrap().temperature,
                t.parse::<f64>().unwrap()
            );
        }
        for t in ["-0.01", "2.01", "NaN", "warm"] {
            assert!(llm(&["--llm-temperature", t]).is_err(), "temperature {t}");
        }
        let at_limit = llm(&[
            "--llm-max-tokens",
            "1",
            "--llm-concurrency",
            "1",
            "--llm-context-tokens",
            "1",
        ])
        .unwrap();
        assert_eq!((at_limit.max_tokens, at_limit.concurrency), (Some(1), 1));
        assert_eq!(at_limit.context_tokens, Some(1));
        for flag in [
            "--llm-max-tokens",
            "--llm-concurrency",
            "--llm-context-tokens",
        ] {
            assert!(llm(&[flag, "0"]).is_err(), "{flag} 0 is refused");
        }
    }

    #[test]
    fn the_store_is_a_nats_url_and_never_beside_a_data_dir() {
        let c = parse(&["--store", "nats://a:4222,tls://b:4222"]).unwrap();
        assert_eq!(c.nats().unwrap().url, "nats://a:4222,tls://b:4222");
        assert!(parse(&[]).unwrap().nats().is_none());
        for bad in ["http://a:4222", "nats://", "a:4222", "", "nats://a:x"] {
            assert!(parse(&["--store", bad]).is_err(), "{bad}");
        }
        let both = parse(&["--store", "nats://a:4222", "--data-dir", "/tmp/x"]).unwrap_err();
        assert_eq!(both.kind(), clap::error::ErrorKind::ArgumentConflict);
        assert!(
            parse(&["--nats-user", "u"]).is_err(),
            "a user needs its password"
        );
        for n in ["1", "5"] {
            assert!(parse(&["--nats-replicas", n]).is_ok());
        }
        for n in ["0", "6"] {
            assert!(parse(&["--nats-replicas", n]).is_err());
        }
    }

    #[test]
    fn keys_that_name_no_key_and_cors_for_all_without_keys_refuse_to_start() {
        for bad in [
            &["--api-keys", ","][..],
            &["--api-keys", " , "],
            &["--cors-origins", "*"],
        ] {
            let c = parse(bad).unwrap();
            assert!(c.check().is_err(), "{bad:?} starts");
        }
        for good in [
            &[][..],
            &["--api-keys", ""],
            &["--api-keys", "k1,"],
            &["--cors-origins", "https://dash.example"],
            &["--cors-origins", "*", "--api-keys", "k1"],
        ] {
            let c = parse(good).unwrap();
            assert_eq!(c.check(), Ok(()), "{good:?}");
        }
    }

    #[test]
    fn uploads_and_event_streams_take_a_quarter_of_the_connections_unless_told() {
        let c = parse(&["--max-connections", "100"]).unwrap();
        let limits = c.connection_limits(None);
        assert_eq!((limits.max_uploads, c.max_streams(100)), (25, 25));
        let c = parse(&[
            "--max-connections",
            "100",
            "--max-uploads",
            "7",
            "--events-max-streams",
            "9",
        ])
        .unwrap();
        assert_eq!(
            (c.connection_limits(None).max_uploads, c.max_streams(100)),
            (7, 9)
        );
        assert_eq!(c.connection_limits(None).timeouts.min_body_rate, 1024.0);
        assert!(parse(&["--min-upload-rate", "-1"]).is_err());
        assert!(parse(&["--max-uploads", "0"]).is_err());
    }
}
