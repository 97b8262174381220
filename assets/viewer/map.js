// The site drawn to scale, north up: obstacles as SVG paths coloured by
// posterior mean, the routes and their ends, and under them a canvas with the
// server's own raster layers (blocked cells, the potential field) placed on
// the grid's extent. World metres map to the screen by one transform, the
// one `preserveAspectRatio="xMidYMid meet"` gives the SVG.

const SVG = "http://www.w3.org/2000/svg";

/** Danger ramp, mean 0 → 1 (the legend's stops). */
const RAMP = [[44, 123, 182], [145, 191, 219], [254, 224, 144], [252, 141, 89], [215, 25, 28]];

/** The ramp's colour at `t` in [0, 1], as CSS. */
export function colour(t) {
  const x = Math.min(1, Math.max(0, t)) * (RAMP.length - 1);
  const i = Math.min(RAMP.length - 2, Math.floor(x));
  const f = x - i;
  const c = RAMP[i].map((v, k) => Math.round(v + (RAMP[i + 1][k] - v) * f));
  return `rgb(${c[0]}, ${c[1]}, ${c[2]})`;
}

function el(name, attrs, parent) {
  const e = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

/** A GeoJSON Polygon or MultiPolygon as SVG path data, y flipped (north up). */
function pathData(geometry) {
  const polygons = geometry.type === "MultiPolygon" ? geometry.coordinates : [geometry.coordinates];
  return polygons.map((rings) => rings.map((ring) =>
    "M" + ring.map(([x, y]) => `${x} ${-y}`).join("L") + "Z").join("")).join("");
}

/** Rounded to a millimetre, for attributes and links. */
export const mm = (v) => Math.round(v * 1000) / 1000;

export class SiteMap {
  constructor(stage, onTap) {
    this.stage = stage;
    this.svg = stage.querySelector("svg");
    this.canvas = stage.querySelector("canvas");
    this.layers = {
      obstacles: this.svg.querySelector("#obstacles"),
      routes: this.svg.querySelector("#routes"),
      marks: this.svg.querySelector("#marks"),
    };
    this.scaleBar = stage.querySelector(".scale");
    this.site = null;
    this.rasters = { cells: null, heat: null };
    this.visible = { cells: true, heat: true };
    this.svg.addEventListener("click", (e) => {
      if (!this.site) return;
      const [x, y] = this.toWorld(e.clientX, e.clientY);
      const b = this.site.bounds;
      if (x >= b.min[0] && x <= b.max[0] && y >= b.min[1] && y <= b.max[1]) onTap([mm(x), mm(y)]);
    });
    new ResizeObserver(() => this.layout()).observe(stage);
  }

  /** Draws `summary`'s site (the session's `site`) with `geojson`'s footprints. */
  setSite(summary, geojson) {
    this.site = summary;
    this.layers.obstacles.replaceChildren();
    this.stage.classList.toggle("empty", !summary);
    if (!summary) { this.clearRoutes(); this.layout(); return; }
    const [x0, y0] = summary.bounds.min;
    const [x1, y1] = summary.bounds.max;
    this.view = { x: x0, y: -y1, w: x1 - x0, h: y1 - y0 };
    this.svg.setAttribute("viewBox", `${x0} ${-y1} ${x1 - x0} ${y1 - y0}`);
    this.stage.style.aspectRatio = `${x1 - x0} / ${y1 - y0}`;
    for (const f of geojson.features) {
      const p = f.properties;
      el("path", {
        d: pathData(f.geometry),
        class: `obstacle ${p.kind}`,
        "fill-rule": "evenodd",
        "data-obstacle": p.id,
      }, this.layers.obstacles).appendChild(el("title")).textContent = p.name || p.id;
    }
    this.layout();
  }

  /** Colours every obstacle by its mean and keeps `data-mean` current. */
  setBeliefs(obstacles) {
    const byId = new Map(obstacles.map((o) => [o.id, o]));
    for (const path of this.layers.obstacles.querySelectorAll("[data-obstacle]")) {
      const o = byId.get(path.dataset.obstacle);
      if (!o) continue;
      path.dataset.mean = String(o.mean);
      path.setAttribute("fill", colour(o.mean));
      path.querySelector("title").textContent =
        `${o.name || o.id} (${o.family}): mean ${o.mean.toFixed(3)}, 90% [${o.credible_interval_90.map((v) => v.toFixed(2)).join(", ")}]`;
    }
  }

  /** Marks the obstacles whose keep-out a plan reports active. */
  setKeepout(ids) {
    const on = new Set(ids || []);
    this.svg.querySelectorAll(".keepout-hatch").forEach((h) => h.remove());
    for (const path of this.layers.obstacles.querySelectorAll("[data-obstacle]")) {
      const active = on.has(path.dataset.obstacle);
      path.classList.toggle("keepout", active);
      if (active) el("path", { d: path.getAttribute("d"), class: "keepout-hatch", "fill-rule": "evenodd" }, this.layers.obstacles);
    }
  }

  /** The start and goal marks (either may be null). */
  setEnds(start, goal) {
    this.layers.marks.replaceChildren();
    if (!this.site) return;
    const r = Math.max(this.view.w, this.view.h) / 90;
    for (const [p, role] of [[start, "start"], [goal, "goal"]]) {
      if (p) el("circle", { cx: p[0], cy: -p[1], r, class: `mark ${role}`, "data-role": role }, this.layers.marks);
    }
  }

  /** Draws the plan and the baseline (either may be null). */
  setRoutes(plan, baseline) {
    this.clearRoutes();
    // The baseline first, so the plan is drawn over it where they agree.
    for (const [answer, role] of [[baseline, "baseline"], [plan, "plan"]]) {
      if (!answer) continue;
      el("polyline", {
        points: answer.path.map(([x, y]) => `${x},${-y}`).join(" "),
        class: `route ${role}`,
        "data-role": role,
      }, this.layers.routes);
    }
  }

  clearRoutes() { this.layers.routes.replaceChildren(); }

  /**
   * A raster layer (`cells` or `heat`) from a cost-map PNG `blob`, or null.
   * Its light pixels are made clear, so the layer tints only where it says
   * something: the server's layers run from light (nothing) to dark.
   */
  async setLayer(name, blob) {
    this.setRaster(name, blob ? await clearLight(blob) : null);
  }

  setRaster(name, bitmap) {
    if (this.rasters[name]) this.rasters[name].close();
    this.rasters[name] = bitmap;
    this.paint();
  }

  show(name, on) { this.visible[name] = on; this.paint(); }

  /** The screen transform: CSS pixels per metre and the view's offset. */
  transform() {
    const { width, height } = this.stage.getBoundingClientRect();
    const s = Math.min(width / this.view.w, height / this.view.h);
    return { s, ox: (width - this.view.w * s) / 2, oy: (height - this.view.h * s) / 2, width, height };
  }

  toWorld(clientX, clientY) {
    const box = this.stage.getBoundingClientRect();
    const t = this.transform();
    return [this.view.x + (clientX - box.left - t.ox) / t.s, -(this.view.y + (clientY - box.top - t.oy) / t.s)];
  }

  layout() {
    this.paint();
    if (!this.site) return;
    const { s } = this.transform();
    // A round length near a fifth of the width.
    const target = this.view.w / 5;
    const p = 10 ** Math.floor(Math.log10(target));
    const len = [5, 2, 1].map((k) => k * p).find((v) => v <= target) || p;
    this.scaleBar.querySelector(".scale-bar").style.width = `${len * s}px`;
    this.scaleBar.querySelector(".scale-text").textContent = len >= 1 ? `${len} m` : `${Math.round(len * 100)} cm`;
  }

  /** Draws the raster layers onto the grid's extent: cell (0, 0) is the origin. */
  paint() {
    const ctx = this.canvas.getContext("2d");
    const ratio = window.devicePixelRatio || 1;
    const { width, height } = this.stage.getBoundingClientRect();
    this.canvas.width = Math.round(width * ratio);
    this.canvas.height = Math.round(height * ratio);
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    ctx.clearRect(0, 0, width, height);
    if (!this.site) return;
    const t = this.transform();
    const g = this.site.grid;
    const res = this.site.resolution;
    const [x0, y0] = this.site.bounds.min;
    const left = t.ox + (x0 - this.view.x) * t.s;
    const top = t.oy + (-(y0 + g.height * res) - this.view.y) * t.s;
    const w = g.width * res * t.s;
    const h = g.height * res * t.s;
    for (const [name, alpha, smooth] of [["cells", 0.22, false], ["heat", 0.85, true]]) {
      const bitmap = this.rasters[name];
      if (!bitmap || !this.visible[name]) continue;
      ctx.globalAlpha = alpha;
      ctx.imageSmoothingEnabled = smooth;
      ctx.drawImage(bitmap, left, top, w, h);
    }
    ctx.globalAlpha = 1;
  }
}

/**
 * The image in `blob` with its greys clear (white free cells; the grey that
 * scaled layers paint blocked cells, which the `cells` layer shows) and every
 * other pixel as opaque as it is dark.
 */
async function clearLight(blob) {
  const image = await createImageBitmap(blob);
  const canvas = document.createElement("canvas");
  canvas.width = image.width;
  canvas.height = image.height;
  const ctx = canvas.getContext("2d");
  ctx.drawImage(image, 0, 0);
  image.close();
  const pixels = ctx.getImageData(0, 0, canvas.width, canvas.height);
  const d = pixels.data;
  for (let i = 0; i < d.length; i += 4) {
    const [r, g, b] = [d[i], d[i + 1], d[i + 2]];
    if (r === 255 && g === 255 && b === 255) d[i + 3] = 0;
    else if (r === g && g === b && r > 0) d[i + 3] = 0;
    // Lifted at the light end, where a sequential ramp's steps are faint.
    else if (r + g + b > 0) d[i + 3] = Math.round(255 * Math.sqrt(Math.min(1, Math.max(0, (714 - r - g - b) / 450))));
  }
  return createImageBitmap(pixels);
}
