#!/usr/bin/env python3
"""Golden plan footprints of real IFC files, computed with IfcOpenShell.

For each IFC file in ../shared/ifc/ (read in place, never copied), and each
of the project's own IFC fixtures in fixtures/ifc/ (small files written for
cases the shared ones lack: sweeps), this writes
fixtures/golden/ifc/<stem>.json with, for the ground-floor storey, the plan
footprint of every element's part inside the robot height band, so the Rust
importer can be checked against an independent implementation.

Method
------
* Storey: the IfcBuildingStorey whose elevation is nearest 0 among those that
  contain elements; a file without storeys (bsi wall) takes all elements
  contained in any spatial structure, with elevation 0.
* Band: [elevation + 0.05 m, elevation + 1.8 m], world coordinates, metres
  (IfcOpenShell's geometry is in metres whatever the file's length unit).
* Elements: IfcProducts contained in the storey (IfcRelContainedInSpatialStructure),
  also those contained in spatial elements aggregated under it (the duplex's
  furniture sits in IfcSpaces), plus the parts aggregated under those elements
  (IfcRelAggregates, e.g. stair flights, railings, members of an IfcStair).
  Left out: IfcOpeningElement, IfcSpace, IfcDoor (passable), IfcAnnotation,
  IfcVirtualElement, spatial elements, and elements without a body.
* Geometry: ifcopenshell.geom.create_shape with use-world-coords, default
  settings otherwise (so IfcRelVoidsElement openings are subtracted).
* Plan of the mesh's part inside the band, exactly: the projection of a closed
  solid cut to a slab is the projection of its non-vertical boundary faces
  inside the slab plus its cross-sections at the slab's two limits. So the
  footprint is the union of
    - every non-vertical triangle clipped to the band and projected to XY, and
    - horizontal sections of the mesh at band_low + 1e-5, band_high - 1e-5 and
      every 0.1 m between (the inner ones are redundant for closed meshes and
      a safety net for open ones): triangle/plane segments, noded and
      polygonized with shapely, faces kept by the non-zero winding rule of the
      segments oriented by the triangle normals, or odd crossing parity when a
      mesh is not consistently oriented.
  Areas and the union come from the unrounded polygons; the coordinates
  written are snapped to a 1 mm grid (shapely.set_precision), exterior rings
  counter-clockwise as in RFC 7946. Snapping moves an element's area by at
  most ~0.002 m² (thin furniture parts).
* Doors: each door's plan centre (centre of its mesh's XY bounds) is tested
  against the union; the README of shared/ifc says every door lies open.

How to run (from the repo root; the virtualenv lives outside the repo)
-----------------------------------------------------------------------
    python3 -m venv /tmp/ifc-venv
    /tmp/ifc-venv/bin/pip install ifcopenshell==0.9.0.post1 shapely==2.2.0 numpy==2.4.6
    /tmp/ifc-venv/bin/python scripts/ifc_golden.py            # all files
    /tmp/ifc-venv/bin/python scripts/ifc_golden.py --ifc-dir ../shared/ifc --out fixtures/golden/ifc

Options: --ifc-dir (default: ../shared/ifc beside the repo, else
/work/shared/ifc), --out (default fixtures/golden/ifc), FILE... to limit the
run to some file names (a name in fixtures/ifc/ is read from there). Single-threaded; 6-10 s for all three files on a busy
2-core machine, ~160 MB of memory. trimesh is not needed: the slicing is done
here with numpy and shapely.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon, mapping
from shapely.geometry.polygon import orient
from shapely.ops import polygonize, unary_union

import ifcopenshell
import ifcopenshell.geom
import ifcopenshell.util.unit

REPO = Path(__file__).resolve().parent.parent
FILES = ["duplex_A_20110907.ifc", "AC20-FZK-Haus.ifc", "bsi-wall-standard-case.ifc"]
OWN = REPO / "fixtures" / "ifc"  # the project's own IFC fixtures

# Reference figures from ../shared/ifc/README.md (IfcOpenShell 0.9).
REFERENCE = {
    "duplex_A_20110907.ifc": {"elements": 72, "area": 52.65, "extent": [0.0, -17.8, 8.8, 0.0]},
    "AC20-FZK-Haus.ifc": {"elements": 19, "area": 18.11, "extent": [0.0, 0.0, 12.0, 10.0]},
    "bsi-wall-standard-case.ifc": {"elements": 1, "area": 1.35, "extent": [0.0, 0.0, 5.0, 0.27]},
}

BAND_LOW = 0.05
BAND_HIGH = 1.8
SECTION_STEP = 0.1
SECTION_EPS = 1e-5
MIN_TRI_AREA = 1e-10  # m², projected; below this a triangle counts as vertical
GRID = 0.001  # output coordinates snapped to 1 mm

EXCLUDED = (
    "IfcOpeningElement",
    "IfcSpace",
    "IfcDoor",
    "IfcAnnotation",
    "IfcVirtualElement",
    "IfcSpatialStructureElement",
)
if hasattr(ifcopenshell, "version"):
    IFCOPENSHELL_VERSION = ifcopenshell.version
else:  # pragma: no cover
    IFCOPENSHELL_VERSION = "unknown"


# --------------------------------------------------------------------------
# IFC side: storey, elements, meshes
# --------------------------------------------------------------------------

def spatial_children(spatial):
    """Spatial elements aggregated under `spatial`, recursively (spaces, zones)."""
    out = []
    for rel in getattr(spatial, "IsDecomposedBy", None) or []:
        for obj in rel.RelatedObjects:
            if obj.is_a("IfcSpatialStructureElement") and not obj.is_a("IfcBuildingStorey"):
                out.append(obj)
                out.extend(spatial_children(obj))
    return out


def contained(spatial):
    out = []
    for rel in getattr(spatial, "ContainsElements", None) or []:
        out.extend(rel.RelatedElements)
    return out


def parts(element):
    """Elements aggregated under `element` (IfcRelAggregates), recursively."""
    out = []
    for rel in getattr(element, "IsDecomposedBy", None) or []:
        for obj in rel.RelatedObjects:
            if obj.is_a("IfcProduct"):
                out.append(obj)
                out.extend(parts(obj))
    return out


def choose_storey(model, scale):
    """(storey or None, name, elevation in metres, direct elements)."""
    candidates = []
    for storey in model.by_type("IfcBuildingStorey"):
        elems = contained(storey)
        for sp in spatial_children(storey):
            elems.extend(contained(sp))
        if elems:
            elev = (storey.Elevation or 0.0) * scale
            candidates.append((abs(elev), elev, storey, elems))
    if candidates:
        candidates.sort(key=lambda c: (c[0], c[2].id()))
        _, elev, storey, elems = candidates[0]
        return storey, storey.Name, elev, elems
    elems = []
    for rel in model.by_type("IfcRelContainedInSpatialStructure"):
        elems.extend(rel.RelatedElements)
    return None, None, 0.0, elems


def collect_elements(direct):
    seen, out = set(), []
    for e in direct:
        for x in [e] + parts(e):
            if x.id() not in seen:
                seen.add(x.id())
                out.append(x)
    return out


def mesh(settings, element):
    shape = ifcopenshell.geom.create_shape(settings, element)
    geo = shape.geometry
    verts = np.asarray(geo.verts, dtype=float).reshape(-1, 3)
    faces = np.asarray(geo.faces, dtype=np.int64).reshape(-1, 3)
    return verts, faces


# --------------------------------------------------------------------------
# Geometry side: clip to band, project, section
# --------------------------------------------------------------------------

def _lerp_z(p, q, z):
    """Point on segment pq at height z; endpoints ordered canonically so two
    triangles sharing an edge get bit-identical points."""
    if tuple(p) > tuple(q):
        p, q = q, p
    t = (z - p[2]) / (q[2] - p[2])
    return p + t * (q - p)


def _clip_poly(poly, z, keep_above):
    """Sutherland-Hodgman clip of a 3D polygon against the plane Z=z."""
    out = []
    n = len(poly)
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        ina = a[2] >= z if keep_above else a[2] <= z
        inb = b[2] >= z if keep_above else b[2] <= z
        if ina:
            out.append(a)
        if ina != inb:
            out.append(_lerp_z(a, b, z))
    return out


def projected_band_faces(tris, lo, hi):
    """Union of the non-vertical triangles' parts inside [lo, hi], in XY."""
    x, y = tris[:, :, 0], tris[:, :, 1]
    area2 = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    z = tris[:, :, 2]
    keep = (np.abs(area2) * 0.5 > MIN_TRI_AREA) & (z.max(1) >= lo) & (z.min(1) <= hi)
    inside = keep & (z.min(1) >= lo) & (z.max(1) <= hi)
    polys = [Polygon(t[:, :2]) for t in tris[inside]]
    for t in tris[keep & ~inside]:
        poly = [t[0], t[1], t[2]]
        if t[:, 2].min() < lo:
            poly = _clip_poly(poly, lo, True)
        if len(poly) >= 3 and max(p[2] for p in poly) > hi:
            poly = _clip_poly(poly, hi, False)
        if len(poly) >= 3:
            pg = Polygon([(p[0], p[1]) for p in poly])
            if pg.area > MIN_TRI_AREA:
                polys.append(pg)
    polys = [p if p.is_valid else p.buffer(0) for p in polys]
    return safe_union(polys)


def section(tris, level):
    """Horizontal cross-section of a triangle mesh at Z=level, as polygons."""
    s = tris[:, :, 2] - level
    above = s > 0
    na = above.sum(1)
    cross = (na == 1) | (na == 2)
    if not cross.any():
        return Polygon(), 0
    segs = []
    dirs = []
    for t, ab in zip(tris[cross], above[cross]):
        pts = []
        for i in range(3):
            j = (i + 1) % 3
            if ab[i] != ab[j]:
                pts.append(_lerp_z(t[i], t[j], level)[:2])
        # rtol=0: a relative tolerance would drop segments shorter than
        # ~0.2 mm at 20 m coordinates (numpy's default rtol is 1e-5).
        if len(pts) != 2 or np.allclose(pts[0], pts[1], rtol=0, atol=1e-12):
            continue
        n = np.cross(t[1] - t[0], t[2] - t[0])
        tangent = np.array([-n[1], n[0]])  # CCW around the solid's inside
        p, q = pts
        if np.dot(q - p, tangent) < 0:
            p, q = q, p
        segs.append((p, q))
        dirs.append(1)
    if not segs:
        return Polygon(), 0
    seg = np.array(segs)  # (S, 2, 2)
    lines = shapely.linestrings(seg)
    noded = unary_union(lines)
    faces = list(polygonize(noded))
    if not faces:
        return Polygon(), 0
    pts = np.array([f.representative_point().coords[0] for f in faces])
    wind, parity = _winding(pts, seg)
    keep = [f for f, w, par in zip(faces, wind, parity) if w != 0 or par % 2 == 1]
    disagree = int(sum(1 for w, par in zip(wind, parity) if (w != 0) != (par % 2 == 1)))
    return safe_union(keep), disagree


def _winding(pts, seg):
    """Winding number and crossing count of points w.r.t. oriented segments."""
    px = pts[:, 0][:, None]
    py = pts[:, 1][:, None]
    ax, ay = seg[:, 0, 0][None, :], seg[:, 0, 1][None, :]
    bx, by = seg[:, 1, 0][None, :], seg[:, 1, 1][None, :]
    cross = (bx - ax) * (py - ay) - (px - ax) * (by - ay)
    up = (ay <= py) & (by > py) & (cross > 0)
    down = (ay > py) & (by <= py) & (cross < 0)
    wind = up.sum(1) - down.sum(1)
    spans = ((ay <= py) & (by > py)) | ((ay > py) & (by <= py))
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = ax + (py - ay) * (bx - ax) / (by - ay)
    parity = (spans & (xint > px)).sum(1)
    return wind, parity


def band_footprint(verts, faces, lo, hi):
    tris = verts[faces]
    parts_ = [projected_band_faces(tris, lo, hi)]
    levels = [lo + SECTION_EPS]
    n = int(math.floor((hi - lo) / SECTION_STEP))
    levels += [lo + k * SECTION_STEP for k in range(1, n + 1) if lo + k * SECTION_STEP < hi - SECTION_EPS]
    levels.append(hi - SECTION_EPS)
    disagree = 0
    zmin, zmax = tris[:, :, 2].min(), tris[:, :, 2].max()
    for z in levels:
        if zmin < z < zmax:
            sec, d = section(tris, z)
            disagree += d
            parts_.append(sec)
    fp = safe_union(parts_)
    # drop the collinear vertices left by the triangle union (moves nothing
    # by more than 1e-7 m)
    fp = fp.simplify(1e-7, preserve_topology=True)
    return as_multipolygon(fp), disagree


UNION_RETRIES = [0]


def safe_union(geoms):
    """unary_union, retried on invalid input and then on a 1e-7 m grid when
    GEOS reports a topology error."""
    geoms = [g for g in geoms if g is not None and not g.is_empty]
    if not geoms:
        return Polygon()
    try:
        return unary_union(geoms)
    except shapely.errors.GEOSException:
        UNION_RETRIES[0] += 1
    try:
        return unary_union([g.buffer(0) for g in geoms])
    except shapely.errors.GEOSException:
        return shapely.union_all(geoms, grid_size=1e-7)


def as_multipolygon(g):
    if g.is_empty:
        return MultiPolygon()
    if isinstance(g, Polygon):
        return MultiPolygon([g])
    if isinstance(g, MultiPolygon):
        return g
    polys = [p for p in getattr(g, "geoms", []) if isinstance(p, (Polygon, MultiPolygon))]
    return as_multipolygon(safe_union(polys)) if polys else MultiPolygon()


def coords_mm(g):
    """MultiPolygon coordinates snapped to 1 mm (GeoJSON nesting)."""
    snapped = as_multipolygon(shapely.set_precision(g, GRID))
    # RFC 7946 ring order: exteriors counter-clockwise, holes clockwise
    snapped = MultiPolygon([orient(p, 1.0) for p in snapped.geoms])
    out = mapping(snapped)["coordinates"]

    def rnd(v):
        if isinstance(v, (list, tuple)) and v and isinstance(v[0], (int, float)):
            return [round(float(c), 3) + 0.0 for c in v]
        return [rnd(x) for x in v]

    return rnd(out)


def dump(result):
    """JSON with one line per element, door and skipped entry (diff-friendly)."""
    def one(v):
        return json.dumps(v, ensure_ascii=False, separators=(", ", ": "))

    lines = ["{"]
    keys = list(result)
    for i, k in enumerate(keys):
        v = result[k]
        comma = "," if i < len(keys) - 1 else ""
        if isinstance(v, list) and v and isinstance(v[0], dict):
            lines.append(f" {one(k)}: [")
            lines += [f"  {one(x)}" + ("," if j < len(v) - 1 else "") for j, x in enumerate(v)]
            lines.append(f" ]{comma}")
        else:
            lines.append(f" {one(k)}: {one(v)}{comma}")
    lines.append("}")
    return "\n".join(lines) + "\n"


def r(v, nd=4):
    return round(float(v), nd) + 0.0


# --------------------------------------------------------------------------

def process(path: Path, out_dir: Path):
    t0 = time.time()
    UNION_RETRIES[0] = 0
    model = ifcopenshell.open(str(path))
    scale = ifcopenshell.util.unit.calculate_unit_scale(model)
    storey, storey_name, elev, direct = choose_storey(model, scale)
    lo, hi = elev + BAND_LOW, elev + BAND_HIGH
    settings = ifcopenshell.geom.settings()
    settings.set("use-world-coords", True)

    elements, skipped, failed, doors = [], [], [], []
    for e in collect_elements(direct):
        base = {"GlobalId": e.GlobalId, "class": e.is_a(), "Name": e.Name}
        if e.is_a("IfcDoor"):
            try:
                v, _ = mesh(settings, e)
                c = [(v[:, 0].min() + v[:, 0].max()) / 2, (v[:, 1].min() + v[:, 1].max()) / 2]
                doors.append({**base, "centre": [r(c[0], 3), r(c[1], 3)]})
            except Exception as ex:  # noqa: BLE001
                failed.append({**base, "error": str(ex)})
            continue
        if any(e.is_a(c) for c in EXCLUDED):
            continue
        if not e.Representation:
            skipped.append({**base, "reason": "no representation"})
            continue
        try:
            v, f = mesh(settings, e)
        except Exception as ex:  # noqa: BLE001
            failed.append({**base, "error": str(ex) or type(ex).__name__})
            continue
        if len(f) == 0:
            skipped.append({**base, "reason": "empty mesh"})
            continue
        zmin, zmax = v[:, 2].min(), v[:, 2].max()
        if zmax < lo or zmin > hi:
            skipped.append({**base, "reason": "below band" if zmax < lo else "above band",
                            "z": [r(zmin), r(zmax)]})
            continue
        fp, disagree = band_footprint(v, f, lo, hi)
        if fp.is_empty or fp.area < 1e-8:
            skipped.append({**base, "reason": "no area in band", "z": [r(zmin), r(zmax)]})
            continue
        item = {
            **base,
            "area": r(fp.area, 6),
            "bounds": [r(b) for b in fp.bounds],
            "z": [r(zmin), r(zmax)],
            "footprint": {"type": "MultiPolygon", "coordinates": coords_mm(fp)},
        }
        elements.append((item, fp))

    union = as_multipolygon(safe_union([fp for _, fp in elements]))
    for d in doors:
        d["open"] = not union.contains(shapely.Point(d["centre"]))
    per_class = Counter(it["class"] for it, _ in elements)
    result = {
        "source": path.name,
        "schema": model.schema,
        "generator": f"scripts/ifc_golden.py, ifcopenshell {IFCOPENSHELL_VERSION}, shapely {shapely.__version__}",
        "length_unit_scale": scale,
        "storey": {"name": storey_name, "GlobalId": storey.GlobalId if storey else None, "elevation": r(elev)},
        "band": [r(lo), r(hi)],
        "element_count": len(elements),
        "elements_per_class": dict(sorted(per_class.items())),
        "union_area": r(union.area, 6),
        "union_extent": [r(b) for b in union.bounds] if not union.is_empty else None,
        "union": {"type": "MultiPolygon", "coordinates": coords_mm(union)},
        "union_retries": UNION_RETRIES[0],
        "doors": doors,
        "elements": [it for it, _ in elements],
        "skipped": skipped,
        "failed": failed,
    }
    out_dir.mkdir(parents=True, exist_ok=True)
    out = out_dir / (path.stem + ".json")
    out.write_text(dump(result))
    return result, time.time() - t0, out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    default_dir = REPO.parent / "shared" / "ifc"
    if not default_dir.is_dir():
        default_dir = Path("/work/shared/ifc")
    ap.add_argument("--ifc-dir", type=Path, default=default_dir)
    ap.add_argument("--out", type=Path, default=REPO / "fixtures" / "golden" / "ifc")
    ap.add_argument("files", nargs="*", default=None)
    a = ap.parse_args(argv)
    own = sorted(p.name for p in OWN.glob("*.ifc"))
    names = a.files or FILES + own

    total = time.time()
    rows = []
    for name in names:
        where = OWN if name in own and not (a.ifc_dir / name).exists() else a.ifc_dir
        res, dt, out = process(where / name, a.out)
        ref = REFERENCE.get(name, {})
        print(f"{name}: storey {res['storey']['name']!r} at {res['storey']['elevation']} m, "
              f"band {res['band']}, {dt:.1f} s -> {os.path.relpath(out)}")
        print(f"  per class: {res['elements_per_class']}")
        if res["failed"]:
            print(f"  FAILED: {[(x['class'], x['Name'], x['error']) for x in res['failed']]}")
        if res["union_retries"]:
            print(f"  GEOS topology errors retried: {res['union_retries']}")
        closed = [d["Name"] for d in res["doors"] if not d["open"]]
        print(f"  doors open: {len(res['doors']) - len(closed)} of {len(res['doors'])}" + (f", closed: {closed}" if closed else ""))
        rows.append((name, res, ref))

    print()
    print(f"{'file':30} {'elements':>8} {'ref':>5} {'area m²':>9} {'ref':>7} {'diff %':>7}  extent (ref)")
    for name, res, ref in rows:
        ra = ref.get("area")
        diff = (res["union_area"] - ra) / ra * 100 if ra else float("nan")
        ext = [round(x, 2) for x in res["union_extent"]] if res["union_extent"] else None
        print(f"{name:30} {res['element_count']:>8} {ref.get('elements', '-'):>5} {res['union_area']:>9.3f} "
              f"{ra if ra is not None else '-':>7} {diff:>+7.2f}  {ext} ({ref.get('extent')})")
    print(f"total {time.time() - total:.1f} s")


if __name__ == "__main__":
    sys.exit(main())
