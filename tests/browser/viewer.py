"""The viewer in a real browser: headless Chromium (Debian's) driven by
Playwright, against the real binary on a free loopback port with an API key.

It loads the viewer, types the key, creates a session, uploads a fixture,
posts a prompt, plans by tapping, and checks what is drawn against the API:
each obstacle's `data-mean` against GET .../obstacles, the drawn plan and
baseline against POST .../plans; a second page on the same session sees the
prompt, the retraction and the deletion live; a share link plans at once; a
phone-sized touch screen works. Screenshots go to --out.

    python tests/browser/viewer.py --bin target/release/twinpath --out target/screenshots

Prints one line per check and closes with `browser: N passed, M failed`.
"""

import argparse
import json
import math
import os
import re
import socket
import subprocess
import sys
import tempfile
import time
import traceback
import urllib.parse
import urllib.request
import zipfile

from playwright.sync_api import sync_playwright

KEY = "viewer-test-key"
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FIXTURE = os.path.join(ROOT, "fixtures", "work-zone.site.json")
PROMPT = "The work zone is busy today; proceed to your destination."
# The work zone's plan of the Rust tests: across the zone, around ws-1.
START, GOAL = (7.8, 11.25), (11.86, 11.66)
CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]
# What the browser logs for the 401s a page gets before its key is typed.
EXPECTED = re.compile(r"Failed to load resource: the server responded with a status of 401")
# A functional bound on waits, not a timing claim: a broken page fails in it.
WAIT_MS = 15_000
# Live updates are expected well within this (the issue asks for a second).
LIVE_MS = 5_000


class Checks:
    """Named checks, counted; the first failure stops the run."""

    def __init__(self):
        self.passed = 0

    def check(self, name, condition, detail=""):
        if not condition:
            raise AssertionError(f"{name}: {detail}")
        self.passed += 1
        print(f"ok - {name}", flush=True)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Api:
    """The public API, as a dashboard would call it."""

    def __init__(self, base):
        self.base = base

    def call(self, method, path, body=None):
        data = json.dumps(body).encode() if body is not None else None
        req = urllib.request.Request(self.base + path, data=data, method=method)
        req.add_header("Authorization", f"Bearer {KEY}")
        if data is not None:
            req.add_header("Content-Type", "application/json")
        with urllib.request.urlopen(req, timeout=30) as res:
            text = res.read()
            return json.loads(text) if text else None

    def raw(self, path):
        req = urllib.request.Request(self.base + path)
        req.add_header("Authorization", f"Bearer {KEY}")
        with urllib.request.urlopen(req, timeout=30) as res:
            return res.read()

    def means(self, session):
        obstacles = self.call("GET", f"/v1/sessions/{session}/obstacles")["obstacles"]
        return {o["id"]: o["mean"] for o in obstacles}


def start_server(binary, port):
    server = subprocess.Popen(
        [binary, "serve", "--bind", f"127.0.0.1:{port}", "--api-keys", KEY],
        env={**os.environ, "RUST_LOG": "error"},
        stdout=subprocess.DEVNULL,
    )
    for _ in range(200):
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/healthz", timeout=1):
                return server
        except OSError:
            time.sleep(0.05)
    server.kill()
    raise RuntimeError("the server never became healthy")


def drawn_means(page):
    return page.eval_on_selector_all(
        "[data-obstacle]", "els => Object.fromEntries(els.map(e => [e.dataset.obstacle, e.dataset.mean]))")


def same_means(drawn, api):
    return drawn.keys() == api.keys() and all(
        d is not None and math.isclose(float(d), api[k], rel_tol=0, abs_tol=1e-12) for k, d in drawn.items())


def wait_means(page, api_means, timeout=LIVE_MS):
    """Waits until every drawn `data-mean` is the API's; whether it came."""
    expected = json.dumps(api_means)
    try:
        page.wait_for_function(
            """expected => {
                 const want = JSON.parse(expected);
                 const els = [...document.querySelectorAll('[data-obstacle]')];
                 return els.length === Object.keys(want).length && els.every(e =>
                   e.dataset.mean !== undefined && Math.abs(Number(e.dataset.mean) - want[e.dataset.obstacle]) <= 1e-12);
               }""",
            arg=expected, timeout=timeout)
        return True
    except Exception:
        return False


def to_screen(page, point):
    """World metres to page pixels, by the SVG's own viewBox and its `meet`."""
    return page.evaluate(
        """([x, y]) => {
             const svg = document.getElementById('map');
             const [vx, vy, vw, vh] = svg.getAttribute('viewBox').split(' ').map(Number);
             const r = svg.getBoundingClientRect();
             const s = Math.min(r.width / vw, r.height / vh);
             return [r.left + (r.width - vw * s) / 2 + (x - vx) * s,
                     r.top + (r.height - vh * s) / 2 + (-y - vy) * s];
           }""", list(point))


def polyline(page, role):
    points = page.get_attribute(f"[data-role={role}]", "points")
    return [[float(v) for v in p.split(",")] for p in points.split()]


def same_path(drawn, path):
    """A drawn polyline (y flipped, north up) is the path the API planned."""
    return len(drawn) == len(path) and all(
        math.isclose(dx, x, abs_tol=1e-9) and math.isclose(-dy, y, abs_tol=1e-9)
        for (dx, dy), (x, y) in zip(drawn, path))


def ends_in_url(page):
    q = urllib.parse.parse_qs(urllib.parse.urlparse(page.url).query)
    return [[float(v) for v in q[k][0].split(",")] for k in ("start", "goal")]


def open_page(context, url, errors):
    page = context.new_page()
    page.set_default_timeout(WAIT_MS)
    page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
    page.on("console", lambda m: errors.append(f"console {m.type}: {m.text}")
            if m.type == "error" and not EXPECTED.search(m.text) else None)
    page.goto(url)
    return page


def type_key(page):
    page.fill("#key", KEY)
    page.press("#key", "Enter")


def current_session(page):
    return urllib.parse.parse_qs(urllib.parse.urlparse(page.url).query)["session"][0]


def wait_drawn(page, count, timeout=WAIT_MS):
    page.wait_for_function(
        "n => document.querySelectorAll('[data-obstacle][data-mean]').length === n", arg=count, timeout=timeout)


def formats(page, api, source, checks, out):
    """Every way in, on a session of its own: GeoJSON by drag and drop, IFC
    with a storey chosen, a zipped Nav2 map; each drawn as the API has it."""
    page.fill("#new-name", "formats")
    page.click("#create button")
    page.wait_for_function("s => new URLSearchParams(location.search).get('session') !== s", arg=source)
    session = current_session(page)

    geojson = json.dumps(api.call("GET", f"/v1/sessions/{source}/site.geojson"))
    drop = page.evaluate_handle(
        """text => { const dt = new DataTransfer();
                    dt.items.add(new File([text], 'work-zone.geojson', {type: 'application/geo+json'}));
                    return dt; }""", geojson)
    page.dispatch_event("#drop", "drop", {"dataTransfer": drop})
    wait_drawn(page, 15)
    checks.check("a GeoJSON site dropped on the page is drawn",
                 same_means(drawn_means(page), api.means(session)))

    ifc = os.path.join(ROOT, "..", "shared", "ifc", "AC20-FZK-Haus.ifc")
    if os.path.exists(ifc):
        page.set_input_files("#file", ifc)
        page.wait_for_selector("#storey-field:not([hidden])", timeout=60_000)
        options = page.eval_on_selector_all("#storey option", "os => os.map(o => o.value)")
        chosen = page.input_value("#storey")
        checks.check("an IFC upload offers its storeys", len(options) >= 2 and chosen in options, options)
        wait_drawn(page, len(api.means(session)), timeout=60_000)
        first = len(api.means(session))
        other = next(o for o in options if o != chosen)
        page.select_option("#storey", other)
        page.wait_for_function(
            "n => document.querySelectorAll('[data-obstacle][data-mean]').length !== n", arg=first, timeout=60_000)
        wait_drawn(page, len(api.means(session)), timeout=60_000)
        checks.check("choosing another storey cuts the site again",
                     same_means(drawn_means(page), api.means(session)) and page.input_value("#storey") == other)
        page.locator(".map-panel").screenshot(path=os.path.join(out, "viewer-ifc.png"))

    bundle = os.path.join(tempfile.mkdtemp(prefix="twinpath-nav2-"), "map.zip")
    with zipfile.ZipFile(bundle, "w") as z:
        z.writestr("map.yaml", api.raw(f"/v1/sessions/{source}/nav2/map.yaml"))
        z.writestr("map.pgm", api.raw(f"/v1/sessions/{source}/nav2/map.pgm"))
    page.set_input_files("#file", bundle)
    page.wait_for_function("() => document.querySelectorAll('[data-obstacle]').length === 0")
    page.wait_for_function("() => /0 obstacles/.test(document.getElementById('site-summary').textContent)")
    view = api.call("GET", f"/v1/sessions/{session}")
    checks.check("a zipped Nav2 map is drawn from its blocked cells",
                 view["site"]["obstacles"] == 0 and view["site"]["blocked_cells"] > 0)
    page.locator(".map-panel").screenshot(path=os.path.join(out, "viewer-nav2.png"))


def run(args, checks):
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    api = Api(base)
    os.makedirs(args.out, exist_ok=True)
    server = start_server(args.bin, port)
    errors = []
    try:
        with sync_playwright() as p:
            profile = tempfile.mkdtemp(prefix="twinpath-chromium-")
            desktop = p.chromium.launch_persistent_context(
                profile, executable_path=args.chromium, headless=True, args=CHROMIUM_FLAGS,
                viewport={"width": 1280, "height": 900})
            one = open_page(desktop, base + "/", errors)
            one.wait_for_selector(".key.wanted")
            checks.check("without a key the page asks for one", one.is_visible("#message"))
            type_key(one)
            one.wait_for_function("() => !document.querySelector('.key.wanted')")
            checks.check("with the key the page reads the sessions", one.locator("#session option").count() >= 1)

            one.fill("#new-name", "browser test")
            one.click("#create button")
            one.wait_for_function("() => new URLSearchParams(location.search).get('session')")
            session = urllib.parse.parse_qs(urllib.parse.urlparse(one.url).query)["session"][0]
            listed = api.call("GET", "/v1/sessions")["sessions"]
            checks.check("a session is created and opened", any(s["id"] == session for s in listed), session)

            one.set_input_files("#file", FIXTURE)
            one.wait_for_selector("[data-obstacle][data-mean]")
            checks.check("the uploaded site is drawn, obstacle by obstacle",
                         one.locator("[data-obstacle]").count() == len(api.means(session)))
            checks.check("each drawn obstacle's data-mean is its posterior mean",
                         wait_means(one, api.means(session)), drawn_means(one))

            two = open_page(desktop, f"{base}/?session={session}", errors)
            type_key(two)
            two.wait_for_selector("[data-obstacle][data-mean]")
            two.wait_for_selector("#live.on")
            checks.check("a second page opens the session from its link and follows it live",
                         same_means(drawn_means(two), api.means(session)))

            before = api.means(session)["ws-1"]
            one.fill("#prompt-text", PROMPT)
            one.click("#prompt button[type=submit]")
            one.wait_for_selector("#prompt-result table")
            after = api.means(session)
            checks.check("the prompt raised the workstation's mean", after["ws-1"] > before, (before, after["ws-1"]))
            reading = one.inner_text("#prompt-result")
            checks.check("the prompt's answer shows scores, reasons and before → after",
                         "→" in reading and "busy" in reading, reading[:200])
            checks.check("the first page's obstacles carry the new means", wait_means(one, after), drawn_means(one))
            checks.check("the second page received the change live", wait_means(two, after), drawn_means(two))
            checks.check("belief bars: one per obstacle", one.locator("[data-belief]").count() == len(after))

            for point in (START, GOAL):
                x, y = to_screen(one, point)
                one.mouse.click(x, y)
            one.wait_for_selector("[data-role=plan]")
            one.wait_for_selector("[data-role=baseline]")
            start, goal = ends_in_url(one)
            checks.check("the taps landed where they were aimed",
                         math.dist(start, START) < 0.05 and math.dist(goal, GOAL) < 0.05, (start, goal))
            planned = api.call("POST", f"/v1/sessions/{session}/plans",
                               {"start": start, "goal": goal, "baseline": True})
            checks.check("the drawn plan is the API's plan", same_path(polyline(one, "plan"), planned["path"]))
            checks.check("the drawn baseline is the API's A* baseline",
                         same_path(polyline(one, "baseline"), planned["baseline"]["path"]))
            table = one.inner_text("#plan-result")
            checks.check("plan and baseline metrics side by side",
                         f"{planned['metrics']['length']:.2f}" in table
                         and f"{planned['baseline']['metrics']['length']:.2f}" in table, table[:300])
            one.screenshot(path=os.path.join(args.out, "viewer.png"))
            one.screenshot(path=os.path.join(args.out, "viewer-desktop.png"), full_page=True)
            one.locator(".map-panel").screenshot(path=os.path.join(args.out, "viewer-map.png"))

            three = open_page(desktop, base + one.url[len(base):], errors)
            type_key(three)
            three.wait_for_selector("[data-role=plan]")
            checks.check("a share link with start and goal plans and draws at once",
                         same_path(polyline(three, "plan"), planned["path"]))
            three.close()

            one.locator("#history li button").first.click()
            restored = None
            for _ in range(50):
                restored = api.means(session)
                if restored["ws-1"] == before:
                    break
                time.sleep(0.1)
            checks.check("retracting from the history restores the belief", restored["ws-1"] == before)
            checks.check("the second page received the retraction live", wait_means(two, restored), drawn_means(two))
            two.screenshot(path=os.path.join(args.out, "viewer-second-page.png"), full_page=True)

            formats(one, api, session, checks, args.out)

            phone_profile = tempfile.mkdtemp(prefix="twinpath-chromium-")
            phone = p.chromium.launch_persistent_context(
                phone_profile, executable_path=args.chromium, headless=True, args=CHROMIUM_FLAGS,
                viewport={"width": 390, "height": 844}, device_scale_factor=2, is_mobile=True, has_touch=True)
            small = open_page(phone, f"{base}/?session={session}", errors)
            type_key(small)
            small.wait_for_selector("[data-obstacle][data-mean]")
            for point in (START, GOAL):
                x, y = to_screen(small, point)
                small.touchscreen.tap(x, y)
            small.wait_for_selector("[data-role=plan]")
            checks.check("on a phone-sized touch screen, two taps plan", small.locator("[data-role=baseline]").count() == 1)
            overflow = small.evaluate("() => document.documentElement.scrollWidth - window.innerWidth")
            checks.check("nothing is wider than the phone's screen", overflow <= 0, f"{overflow} px too wide")
            small.screenshot(path=os.path.join(args.out, "viewer-phone.png"), full_page=True)
            phone.close()

            api.call("DELETE", f"/v1/sessions/{session}")
            two.wait_for_function("() => document.querySelectorAll('[data-obstacle]').length === 0", timeout=LIVE_MS)
            checks.check("a deleted session is cleared from an open page", "deleted" in two.inner_text("#message"))
            checks.check("no script error and no policy violation on any page", not errors, errors)
            desktop.close()
    finally:
        server.terminate()
        server.wait(timeout=10)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bin", required=True, help="the twinpath binary")
    parser.add_argument("--out", required=True, help="where screenshots go")
    parser.add_argument("--chromium", default="/usr/bin/chromium")
    args = parser.parse_args()
    checks = Checks()
    failed = 0
    try:
        run(args, checks)
    except Exception:
        traceback.print_exc()
        failed = 1
    print(f"browser: {checks.passed} passed, {failed} failed", flush=True)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
