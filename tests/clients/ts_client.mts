// The README's five requests through a TypeScript client: openapi-fetch typed
// by what openapi-typescript generates from openapi.yaml, against a live
// server.
//
//     openapi-typescript openapi.yaml -o tests/clients/generated/ts/schema.d.ts
//     tsc -p tests/clients
//     tsx --tsconfig tests/clients/tsconfig.json tests/clients/ts_client.mts --base http://127.0.0.1:8080
//
// A session, the work-zone site, the foreman's prompt, a plan with the A*
// baseline, and the danger cost map as PNG, each checked against the README's
// figures. Prints one line per request and closes with
// `ts-client: N passed, M failed`; exits non-zero when one failed. `tsc`
// checks the calls against the generated types, so a contract that makes an
// optional member required, or drops an answer, fails before anything runs.

import { readFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

// .ci/run installs openapi-fetch into .ci/node_modules, which Node does not
// search from here: its module, by path (its types are beside it).
import createClient from "../../.ci/node_modules/openapi-fetch/dist/index.mjs";

import type { components, paths } from "./generated/ts/schema";

type Schemas = components["schemas"];

const ROOT = join(dirname(fileURLToPath(import.meta.url)), "..", "..");
const FIXTURE = join(ROOT, "fixtures", "work-zone.site.json");
const PROMPT = "The work zone is busy today; proceed to your destination.";
const START = [7.8, 11.25];
const GOAL = [11.86, 11.66];
const PNG_MAGIC = [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a];

// What a client may leave out, it may leave out: these only compile while
// the contract has no default that makes openapi-typescript require a member.
const minimalPlan: Schemas["PlanRequest"] = { start: START, goal: GOAL };
const minimalSite: Schemas["Site"] = {
  obstacles: [
    {
      id: "crate",
      family: "crate",
      footprint: { type: "Rectangle", center: [1, 1], size: [0.5, 0.5] },
    },
  ],
};
void minimalPlan;
void minimalSite;

function argument(name: string): string {
  const i = process.argv.indexOf(name);
  if (i < 0 || i + 1 >= process.argv.length) {
    throw new Error(`usage: ts_client.mts --base http://127.0.0.1:PORT (no ${name})`);
  }
  return process.argv[i + 1];
}

function expect(condition: boolean, what: string): asserts condition {
  if (!condition) {
    throw new Error(what);
  }
}

function close(a: number | null | undefined, b: number, tol: number): boolean {
  return a != null && Math.abs(a - b) <= tol;
}

async function main(): Promise<void> {
  const client = createClient<paths>({ baseUrl: argument("--base") });
  let id = "";
  let passed = 0;
  let failed = 0;

  async function step(name: string, run: () => Promise<string>): Promise<void> {
    try {
      const detail = await run();
      passed += 1;
      console.log(`ok - ${name}: ${detail}`);
    } catch (e) {
      failed += 1;
      console.log(`FAILED - ${name}: ${e instanceof Error ? e.stack : String(e)}`);
    }
  }

  await step("1. a session (POST /v1/sessions)", async () => {
    const { data, error, response } = await client.POST("/v1/sessions", {
      body: { name: "lab" },
    });
    expect(response.status === 201 && data !== undefined, `status ${response.status}: ${JSON.stringify(error)}`);
    expect(data.name === "lab", `name ${data.name}`);
    id = data.id;
    return `201, id ${id}`;
  });

  await step("2. the site (PUT .../site, native JSON)", async () => {
    const site: Schemas["Site"] = JSON.parse(readFileSync(FIXTURE, "utf8"));
    const { data, error, response } = await client.PUT("/v1/sessions/{id}/site", {
      params: { path: { id } },
      body: site,
    });
    expect(response.status === 200 && data !== undefined, `status ${response.status}: ${JSON.stringify(error)}`);
    expect(data.obstacles === site.obstacles.length, `obstacles ${data.obstacles}`);
    return `200, ${data.obstacles} obstacles, grid ${data.grid.width}x${data.grid.height}`;
  });

  await step("3. the foreman's prompt (POST .../prompts)", async () => {
    const { data, error, response } = await client.POST("/v1/sessions/{id}/prompts", {
      params: { path: { id } },
      body: { text: PROMPT, source: "foreman" },
    });
    expect(response.status === 201 && data !== undefined, `status ${response.status}: ${JSON.stringify(error)}`);
    const score = data.scores["ws-1"];
    const reason = data.reasons?.["ws-1"] ?? "";
    expect(close(score, 0.9239477376223185, 1e-9), `ws-1 scored ${score}`);
    expect(reason.startsWith('"busy" +1.3 (site-wide) (base 0.45, workstation)'), `reason ${reason}`);
    return `201, ws-1 ${score}, ${JSON.stringify(reason)}`;
  });

  await step("4. a plan with the A* baseline (POST .../plans)", async () => {
    const body: Schemas["PlanRequest"] = { start: START, goal: GOAL, baseline: true };
    const { data, error, response } = await client.POST("/v1/sessions/{id}/plans", {
      params: { path: { id } },
      body,
    });
    expect(response.status === 200 && data !== undefined, `status ${response.status}: ${JSON.stringify(error)}`);
    // The answer is JSON unless `format=geojson` asked for a FeatureCollection.
    expect("metrics" in data && data.baseline !== undefined, `answer ${JSON.stringify(data).slice(0, 300)}`);
    const m = data.metrics;
    const b = data.baseline.metrics;
    expect(close(m.length, 4.59, 0.005), `plan length ${m.length}`);
    expect(close(m.min_clearance, 0.163, 0.0005), `plan min clearance ${m.min_clearance}`);
    expect(close(b.length, 4.34, 0.005), `baseline length ${b.length}`);
    expect(close(b.min_clearance, 0.137, 0.0005), `baseline min clearance ${b.min_clearance}`);
    return (
      `200, plan ${m.length.toFixed(2)} m (min clearance ${m.min_clearance?.toFixed(3)}), ` +
      `baseline ${b.length.toFixed(2)} m (${b.min_clearance?.toFixed(3)})`
    );
  });

  await step("5. the danger cost map (GET .../costmap.png)", async () => {
    const { data, error, response } = await client.GET("/v1/sessions/{id}/costmap.png", {
      params: {
        path: { id },
        query: {
          layer: "danger",
          scale: 2,
          start: START.join(","),
          goal: GOAL.join(","),
          legend: true,
        },
      },
      parseAs: "arrayBuffer",
    });
    expect(response.status === 200 && data !== undefined, `status ${response.status}: ${JSON.stringify(error)}`);
    expect(response.headers.get("content-type") === "image/png", `content-type ${response.headers.get("content-type")}`);
    const png = new Uint8Array(data);
    expect(
      PNG_MAGIC.every((byte, i) => png[i] === byte),
      `starts ${Array.from(png.slice(0, 8))}`,
    );
    return `200, ${png.length} bytes of PNG`;
  });

  console.log(`ts-client: ${passed} passed, ${failed} failed`);
  process.exitCode = failed ? 1 : 0;
}

await main();
