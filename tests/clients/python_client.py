"""The README's five requests through a Python client generated from
openapi.yaml by openapi-python-client, against a live server:

    openapi-python-client generate --path openapi.yaml \
        --config tests/clients/openapi-python-client.yaml \
        --output-path tests/clients/generated/python/twinpath_client --meta none
    python tests/clients/python_client.py --client tests/clients/generated/python \
        --base http://127.0.0.1:8080

A session, the work-zone site, the foreman's prompt, a plan with the A*
baseline, and the danger cost map as PNG, each called through the generated
functions and models and checked against the README's figures. Prints one
line per request and closes with `python-client: N passed, M failed`; exits
non-zero when one failed.
"""

import argparse
import json
import math
import os
import sys
import traceback

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FIXTURE = os.path.join(ROOT, "fixtures", "work-zone.site.json")
PROMPT = "The work zone is busy today; proceed to your destination."
START, GOAL = [7.8, 11.25], [11.86, 11.66]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def close(a, b, tol):
    return a is not None and math.isclose(a, b, abs_tol=tol)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--client", required=True, help="the folder holding the generated twinpath_client package")
    parser.add_argument("--base", required=True, help="the server, e.g. http://127.0.0.1:8080")
    args = parser.parse_args()
    sys.path.insert(0, os.path.abspath(args.client))

    from twinpath_client import Client
    from twinpath_client.api.evidence import post_prompt
    from twinpath_client.api.planning import costmap, plan
    from twinpath_client.api.sessions import create_session, upload_site
    from twinpath_client.models import (
        CostmapLayer,
        Observation,
        PlanAnswer,
        PlanRequest,
        PromptRequest,
        Session,
        SessionCreate,
        Site,
        SiteUploaded,
    )
    from twinpath_client.types import File

    client = Client(base_url=args.base, raise_on_unexpected_status=True, timeout=30.0)
    state = {}
    passed = failed = 0

    def step(name, run):
        nonlocal passed, failed
        try:
            detail = run()
            passed += 1
            print(f"ok - {name}: {detail}", flush=True)
        except Exception:
            failed += 1
            print(f"FAILED - {name}", flush=True)
            traceback.print_exc()

    def expect(condition, what):
        if not condition:
            raise AssertionError(what)

    def one_session():
        r = create_session.sync_detailed(client=client, body=SessionCreate(name="lab"))
        expect(r.status_code == 201, f"status {r.status_code}")
        expect(isinstance(r.parsed, Session), f"parsed {r.parsed!r}")
        expect(r.parsed.name == "lab", f"name {r.parsed.name!r}")
        state["id"] = r.parsed.id
        return f"201, id {r.parsed.id}"

    def the_site():
        with open(FIXTURE) as f:
            site = Site.from_dict(json.load(f))
        r = upload_site.sync_detailed(state["id"], client=client, body=site)
        expect(r.status_code == 200, f"status {r.status_code}: {r.content[:300]!r}")
        expect(isinstance(r.parsed, SiteUploaded), f"parsed {r.parsed!r}")
        expect(r.parsed.obstacles == len(site.obstacles), f"obstacles {r.parsed.obstacles}")
        return f"200, {r.parsed.obstacles} obstacles, grid {r.parsed.grid.width}x{r.parsed.grid.height}"

    def the_prompt():
        body = PromptRequest(text=PROMPT, source="foreman")
        r = post_prompt.sync_detailed(state["id"], client=client, body=body)
        expect(r.status_code == 201, f"status {r.status_code}: {r.content[:300]!r}")
        expect(isinstance(r.parsed, Observation), f"parsed {r.parsed!r}")
        score = r.parsed.scores["ws-1"]
        reason = r.parsed.reasons["ws-1"]
        expect(close(score, 0.9239477376223185, 1e-9), f"ws-1 scored {score}")
        expect(reason.startswith('"busy" +1.3 (site-wide) (base 0.45, workstation)'), f"reason {reason!r}")
        return f"201, ws-1 {score}, {reason!r}"

    def a_plan():
        body = PlanRequest(start=START, goal=GOAL, baseline=True)
        r = plan.sync_detailed(state["id"], client=client, body=body)
        expect(r.status_code == 200, f"status {r.status_code}: {r.content[:300]!r}")
        expect(isinstance(r.parsed, PlanAnswer), f"parsed {r.parsed!r}")
        m, b = r.parsed.metrics, r.parsed.baseline.metrics
        expect(close(m.length, 4.59, 0.005), f"plan length {m.length}")
        expect(close(m.min_clearance, 0.163, 0.0005), f"plan min clearance {m.min_clearance}")
        expect(close(b.length, 4.34, 0.005), f"baseline length {b.length}")
        expect(close(b.min_clearance, 0.137, 0.0005), f"baseline min clearance {b.min_clearance}")
        return (
            f"200, plan {m.length:.2f} m (min clearance {m.min_clearance:.3f}), "
            f"baseline {b.length:.2f} m ({b.min_clearance:.3f})"
        )

    def the_costmap():
        r = costmap.sync_detailed(
            state["id"],
            client=client,
            layer=CostmapLayer.DANGER,
            scale=2,
            start=f"{START[0]},{START[1]}",
            goal=f"{GOAL[0]},{GOAL[1]}",
            legend=True,
        )
        expect(r.status_code == 200, f"status {r.status_code}: {r.content[:300]!r}")
        expect(r.headers.get("content-type") == "image/png", f"content-type {r.headers.get('content-type')}")
        expect(isinstance(r.parsed, File), f"parsed {r.parsed!r}")
        png = r.parsed.payload.read()
        expect(png.startswith(PNG_MAGIC), f"starts {png[:8]!r}")
        return f"200, {len(png)} bytes of PNG"

    step("1. a session (POST /v1/sessions)", one_session)
    step("2. the site (PUT .../site, native JSON)", the_site)
    step("3. the foreman's prompt (POST .../prompts)", the_prompt)
    step("4. a plan with the A* baseline (POST .../plans)", a_plan)
    step("5. the danger cost map (GET .../costmap.png)", the_costmap)
    print(f"python-client: {passed} passed, {failed} failed", flush=True)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
