#!/usr/bin/env python3
"""Request and answer sizes of the `llm` sensor against site size, measured on
a real llama.cpp server.

For each site, this runs `twinpath serve` with the `llm` sensor pointed at a
small recording proxy in front of llama.cpp's server, posts one site-wide
prompt, and reports what the sensor sent and what came back:

* entries listed, request body bytes and `max_tokens`;
* request tokens: the two messages rendered by the server's own chat template
  (`POST /apply-template`) and counted by its tokenizer (`POST /tokenize`);
  the same for the site listed one obstacle a line, as it was before groups;
* answer tokens, from the completion's `usage`, and how twinpath read it.

Sites: native site JSON files named on the command line (the FZK-Haus ground
floor is `twinpath convert AC20-FZK-Haus.ifc --to native --out fzk.json`), and
two built here, the same storeys `tests/llm.rs` builds: `office`, 316 elements
of a Revit office storey (259 walls of one type, doors, windows, desks and
columns over 15 rooms), and `storey5000`, 5,000 elements over 12 rooms.

Standard library only. With llama.cpp's server on 127.0.0.1:8089 and a built
twinpath:

    python3 scripts/llm_sizes.py --twinpath target/release/twinpath \\
        --llama http://127.0.0.1:8089 --context 2048 fzk.json office storey5000

Each site is run twice, without `--llm-context-tokens` and with `--context`
(when given). It is not run by CI.
"""

import argparse
import json
import math
import socket
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

PROMPT = "The whole storey is busy today: electricians are pulling cables everywhere."
ALPHABET = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_$"
MASK = (1 << 64) - 1


def storey(walls, others, rooms, families):
    """The storey `storey()` of tests/llm.rs builds, element for element."""
    seed = 0x2545_F491_4F6C_DD1D

    def global_id():
        nonlocal seed
        out = []
        for _ in range(22):
            seed = (seed * 6_364_136_223_846_793_005 + 1_442_695_040_888_963_407) & MASK
            out.append(ALPHABET[seed >> 58])
        return "".join(out)

    n = walls + others
    side = math.ceil(math.sqrt(n))
    obstacles = []
    for i in range(n):
        if i < walls:
            cls, family, room = "IfcWallStandardCase", "Basic Wall:Generic - 200mm", i % rooms
        else:
            j, k = (i - walls) % 4, (i - walls) // 4
            if j == 0:
                size = ["0915 x 2134mm", "1830 x 2134mm"][k % 2]
                cls, family, room = "IfcDoor", f"Single-Flush:{size}", k % rooms
            elif j == 1:
                cls, family, room = "IfcWindow", "Fixed:0915 x 1830mm", k // 2 % rooms
            elif j == 2:
                cls, family = "IfcFurnishingElement", f"Desk:{k % families:02}"
                room = k // (2 * families) % rooms
            else:
                cls, family, room = "IfcColumn", "M_Concrete-Round-Column:450mm", k // 2 % rooms
        obstacles.append({
            "id": global_id(), "family": family, "name": f"{family}:{300_000 + i}",
            "ifc_class": cls, "room": f"Room {room + 1:02}",
            "footprint": {"type": "Rectangle", "center": [i % side + 0.5, i // side + 0.5],
                          "size": [0.4, 0.4]},
        })
    return {"name": f"storey of {n}", "resolution": 0.25, "robot_radius": 0.1,
            "obstacles": obstacles}


BUILT = {"office": lambda: storey(259, 57, 15, 8), "storey5000": lambda: storey(3000, 2000, 12, 40)}


def post(url, body, timeout=900):
    """(status, parsed JSON body) of a JSON POST."""
    req = urllib.request.Request(url, json.dumps(body).encode(), {"content-type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=timeout) as res:
            return res.status, json.loads(res.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"null")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Recorder:
    """A proxy that forwards chat completions to llama.cpp and keeps each
    exchange: (raw request bytes, status, parsed answer)."""

    def __init__(self, llama):
        self.exchanges = []
        recorder = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self):
                raw = self.rfile.read(int(self.headers["content-length"]))
                req = urllib.request.Request(llama + "/v1/chat/completions", raw,
                                             {"content-type": "application/json"})
                try:
                    with urllib.request.urlopen(req, timeout=900) as res:
                        status, body = res.status, res.read()
                except urllib.error.HTTPError as e:
                    status, body = e.code, e.read()
                recorder.exchanges.append((raw, status, json.loads(body or b"null")))
                self.send_response(status)
                self.send_header("content-type", "application/json")
                self.send_header("content-length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)

            def log_message(self, *_):
                pass

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        threading.Thread(target=self.server.serve_forever, daemon=True).start()
        self.base = f"http://127.0.0.1:{self.server.server_address[1]}/v1"


def tokens(llama, messages):
    """Tokens of `messages` as the server's chat template renders them."""
    _, rendered = post(llama + "/apply-template", {"messages": messages})
    _, counted = post(llama + "/tokenize", {"content": rendered["prompt"]})
    return len(counted["tokens"])


def brief(o):
    """An obstacle's line as the sensor writes it when it lists it alone."""
    line = {"id": o["id"], "family": o["family"], "name": o.get("name", ""),
            "kind": o.get("kind", "solid")}
    for field in ("description", "ifc_class", "material", "room"):
        if o.get(field) is not None:
            line[field] = o[field]
    return json.dumps(line, separators=(",", ":"), ensure_ascii=False)


def one_a_line(request, site):
    """`request`'s messages with every obstacle of `site` on a line of its own."""
    system, user = (m["content"] for m in request["messages"])
    listing = "\n".join(brief(o) for o in site["obstacles"])
    quoted = json.dumps(PROMPT, ensure_ascii=False)
    user = f"Obstacles, one JSON object per line:\n{listing}\n\nThe site prompt, as one JSON string:\n{quoted}"
    return [{"role": "system", "content": system}, {"role": "user", "content": user}]


def measure(args, name, site, context):
    port = free_port()
    command = [args.twinpath, "serve", "--bind", f"127.0.0.1:{port}", "--sensor", "llm",
               "--llm-base-url", args.recorder.base, "--llm-model", "smollm2",
               "--llm-timeout-secs", "900", "--llm-retries", "0"]
    if context:
        command += ["--llm-context-tokens", str(context)]
    server = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        base = f"http://127.0.0.1:{port}"
        for _ in range(100):
            try:
                urllib.request.urlopen(base + "/healthz", timeout=1)
                break
            except OSError:
                time.sleep(0.1)
        _, session = post(base + "/v1/sessions", {"site": site})
        status, obs = post(f"{base}/v1/sessions/{session['id']}/prompts", {"text": PROMPT})
    finally:
        server.terminate()
        server.wait()
    raw, llama_status, answer = args.recorder.exchanges[-1]
    request = json.loads(raw)
    user = request["messages"][1]["content"]
    entries = len(user.split("\n\n")[0].splitlines()) - 1
    usage = (answer or {}).get("usage", {})
    error = (answer or {}).get("error", {})
    read = f"{status}" if status == 201 else f"{status} {obs.get('code')}"
    if status == 201:
        read += f", {len(obs['scores'])} of {len(site['obstacles'])} scored"
    return {
        "site": name, "elements": len(site["obstacles"]), "context": context or "-",
        "entries": entries, "bytes": len(raw),
        "message_bytes": sum(len(m["content"].encode()) for m in request["messages"]),
        "max_tokens": request["max_tokens"],
        "request_tokens": tokens(args.llama, request["messages"]),
        "llama_prompt_tokens": usage.get("prompt_tokens", error.get("n_prompt_tokens")),
        "one_a_line_tokens": tokens(args.llama, one_a_line(request, site)),
        "answer_tokens": usage.get("completion_tokens"),
        "llama": llama_status if llama_status != 200 else answer["choices"][0]["finish_reason"],
        "twinpath": read,
        "answer": ((answer or {}).get("choices") or [{}])[0].get("message", {}).get("content"),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--twinpath", required=True)
    parser.add_argument("--llama", default="http://127.0.0.1:8089")
    parser.add_argument("--context", type=int)
    parser.add_argument("sites", nargs="+")
    args = parser.parse_args()
    args.recorder = Recorder(args.llama)
    for name in args.sites:
        if name in BUILT:
            site = BUILT[name]()
        else:
            with open(name) as f:
                site = json.load(f)
        for context in [None, args.context] if args.context else [None]:
            print(json.dumps(measure(args, name, site, context)), flush=True)


if __name__ == "__main__":
    sys.exit(main())
