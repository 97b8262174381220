// The public HTTP API, as the viewer calls it: every request with the bearer
// key in a header (never in a URL), problems as thrown `Problem`s, and the
// event stream read with fetch so that the key travels the same way.

/** A problem+json answer (RFC 9457), or a network failure (status 0). */
export class Problem extends Error {
  constructor(status, body) {
    super((body && (body.detail || body.title)) || `HTTP ${status}`);
    this.status = status;
    this.code = (body && body.code) || (status ? "http_" + status : "network");
    this.body = body || {};
  }
}

const KEY = "twinpath.key";

/** The API key, kept for this tab only (sessionStorage). */
export const key = {
  get: () => sessionStorage.getItem(KEY) || "",
  set: (value) => value ? sessionStorage.setItem(KEY, value) : sessionStorage.removeItem(KEY),
};

function headers(extra) {
  const h = new Headers(extra || {});
  const k = key.get();
  if (k) h.set("Authorization", "Bearer " + k);
  return h;
}

/**
 * Sends a request; resolves with the parsed JSON (or null for 204, or a Blob
 * when `as: "blob"`), rejects with a Problem.
 */
export async function request(method, path, { json, body, type, as } = {}) {
  const init = { method, headers: headers(), cache: "no-store" };
  if (json !== undefined) {
    init.body = JSON.stringify(json);
    init.headers.set("Content-Type", "application/json");
  } else if (body !== undefined) {
    init.body = body;
    init.headers.set("Content-Type", type || "application/octet-stream");
  }
  let res;
  try {
    res = await fetch(path, init);
  } catch (e) {
    throw new Problem(0, { detail: "the server cannot be reached: " + e.message });
  }
  if (!res.ok) {
    let problem = null;
    try { problem = await res.json(); } catch (_) { /* a bare status */ }
    throw new Problem(res.status, problem);
  }
  if (res.status === 204) return null;
  if (as === "blob") return res.blob();
  return res.json();
}

/**
 * The items of a paginated list, following `next` up to `maxPages` pages;
 * `limit` is asked for, and left to the server when it allows fewer.
 */
export async function all(path, field, { limit, maxPages = 20 } = {}) {
  const items = [];
  let next = limit ? `${path}${path.includes("?") ? "&" : "?"}limit=${limit}` : path;
  for (let page = 0; next && page < maxPages; page++) {
    let answer;
    try {
      answer = await request("GET", next);
    } catch (e) {
      if (!(page === 0 && limit && e.code === "invalid_value")) throw e;
      next = path;
      answer = await request("GET", next);
    }
    items.push(...answer[field]);
    next = answer.next;
  }
  return { items, complete: !next };
}

/**
 * Reads session `id`'s event stream until `signal` aborts or the session is
 * gone, reconnecting with Last-Event-ID after a drop. `on(type, data, id)`
 * gets every event (`observation`, `retraction`, `site`, `deleted`,
 * `reset`); `state(s)` hears "on", "retry" (with the problem) and "off".
 */
export async function follow(id, on, state, signal) {
  let last = null;
  let delay = 2000;
  while (!signal.aborted) {
    try {
      const h = headers({ Accept: "text/event-stream" });
      if (last) h.set("Last-Event-ID", last);
      const res = await fetch(`/v1/sessions/${encodeURIComponent(id)}/events`,
        { headers: h, signal, cache: "no-store" });
      if (!res.ok) {
        let body = null;
        try { body = await res.json(); } catch (_) { /* bare */ }
        throw new Problem(res.status, body);
      }
      state("on");
      const ended = await read(res.body, (event) => {
        if (event.id) last = event.id;
        if (event.retry) delay = event.retry;
        if (event.type) on(event.type, event.data, event.id);
      });
      if (ended) break;
    } catch (e) {
      if (signal.aborted) break;
      if (e instanceof Problem && (e.status === 404 || e.status === 401)) {
        state("off", e);
        return;
      }
      state("retry", e);
    }
    await sleep(delay, signal);
  }
  state("off");
}

function sleep(ms, signal) {
  return new Promise((resolve) => {
    const t = setTimeout(resolve, ms);
    signal.addEventListener("abort", () => { clearTimeout(t); resolve(); }, { once: true });
  });
}

/**
 * Parses a text/event-stream body (WHATWG HTML §9.2.6) into events; resolves
 * true after a `deleted` event (the stream's last), false when the body ends.
 */
async function read(body, dispatch) {
  const reader = body.pipeThrough(new TextDecoderStream()).getReader();
  let buffer = "";
  let event = { data: [], type: "", id: "", retry: 0 };
  for (;;) {
    const { value, done } = await reader.read();
    if (done) return false;
    buffer += value;
    const lines = buffer.split(/\r\n|\r|\n/);
    buffer = lines.pop();
    for (const line of lines) {
      if (line === "") {
        if (event.data.length || event.type) {
          const type = event.type || "message";
          let data = event.data.join("\n");
          try { data = JSON.parse(data); } catch (_) { /* text */ }
          dispatch({ type, data, id: event.id, retry: event.retry });
          if (type === "deleted") { reader.cancel().catch(() => {}); return true; }
        } else if (event.id || event.retry) {
          dispatch({ type: "", id: event.id, retry: event.retry });
        }
        event = { data: [], type: "", id: "", retry: 0 };
        continue;
      }
      if (line.startsWith(":")) continue;
      const colon = line.indexOf(":");
      const field = colon < 0 ? line : line.slice(0, colon);
      let v = colon < 0 ? "" : line.slice(colon + 1);
      if (v.startsWith(" ")) v = v.slice(1);
      if (field === "data") event.data.push(v);
      else if (field === "event") event.type = v;
      else if (field === "id") event.id = v;
      else if (field === "retry" && /^\d+$/.test(v)) event.retry = Number(v);
    }
  }
}
