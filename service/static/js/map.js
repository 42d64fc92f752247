// The map view: its frame (equal scales, sized to the screen), caption, legend and colour scale,
// the shared cursor, zoom (wheel, buttons), pan (drag), and the position under the pointer.

import {
  drawCircles,
  drawEndpoint,
  drawOrigin,
  drawPlan,
  drawTerrain,
  drawTrack,
} from "./map-layers.js";
import { RAMP_CSS } from "./terrain.js";
import { $, COLOURS, drawAxes, el, fmt, legend, nearestSample, niceTicks } from "./util.js";

let frame = null; // the last drawn frame: scenario <-> pixel mapping, for the pointer handlers

/** What the map shows by default: the bounds, and whatever was flown or marked outside them. */
function defaultView(state) {
  const sc = state.scenario;
  let [x0, x1] = sc.bounds.x;
  let [y0, y1] = sc.bounds.y;
  const extra = [...(state.report?.track ?? []).map((s) => [s[1], s[2]])];
  for (const v of [...(state.plan?.violations ?? []), ...(state.report?.violations ?? [])])
    extra.push([v.x, v.y]);
  for (const [x, y] of extra) {
    [x0, x1, y0, y1] = [Math.min(x0, x), Math.max(x1, x), Math.min(y0, y), Math.max(y1, y)];
  }
  const pad = 0.02 * Math.max(x1 - x0, y1 - y0);
  return { x0: x0 - pad, x1: x1 + pad, y0: y0 - pad, y1: y1 + pad };
}

function mapFrame(svg, view) {
  const width = Math.max(260, Math.round(svg.clientWidth || 900));
  const m = { left: 52, right: 20, top: 10, bottom: 36 };
  const pw = width - m.left - m.right;
  const maxH = Math.max(200, window.innerHeight * (window.innerWidth >= 900 ? 0.66 : 0.7));
  const ph = Math.min(maxH, (pw * (view.y1 - view.y0)) / (view.x1 - view.x0));
  const scale = Math.min(pw / (view.x1 - view.x0), ph / (view.y1 - view.y0));
  const cx = (view.x0 + view.x1) / 2;
  const cy = (view.y0 + view.y1) / 2;
  const [x0, x1] = [cx - pw / scale / 2, cx + pw / scale / 2];
  const [y0, y1] = [cy - ph / scale / 2, cy + ph / scale / 2];
  return {
    ...{ x0, x1, y0, y1, m, pw, ph, scale, width, height: ph + m.top + m.bottom },
    X: (x) => m.left + (x - x0) * scale,
    Y: (y) => m.top + ph - (y - y0) * scale,
    toWorld: (px, py) => [x0 + (px - m.left) / scale, y0 + (m.top + ph - py) / scale],
  };
}

export function drawMap(state) {
  const svg = $("map");
  svg.replaceChildren();
  const sc = state.scenario;
  $("map-tools").hidden = !sc;
  if (!sc) {
    frame = null;
    svg.setAttribute("viewBox", "0 0 900 40");
    el("text", { x: 450, y: 24, "text-anchor": "middle" }, svg, "Pick a scenario to see its map.");
    $("map-caption").textContent = "";
    legend("map-legend", []);
    $("terrain-scale").hidden = true;
    return;
  }
  const f = mapFrame(svg, state.mapView ?? defaultView(state));
  frame = f;
  svg.setAttribute("viewBox", `0 0 ${f.width} ${f.height}`);
  const clip = el("clipPath", { id: "plot-clip" }, el("defs", {}, svg));
  el("rect", { x: f.m.left, y: f.m.top, width: f.pw, height: f.ph }, clip);
  el(
    "rect",
    { x: f.m.left, y: f.m.top, width: f.pw, height: f.ph, fill: "#e9edf1", id: "map-frame" },
    svg,
  );
  const plot = el("g", { "clip-path": "url(#plot-clip)", id: "map-plot" }, svg);
  const t = drawTerrain(svg, plot, f, sc);
  const threats = el("g", { id: "threats" }, plot);
  drawCircles(threats, sc.no_fly_zones, f, "no-fly", "N");
  drawCircles(threats, sc.radars, f, "radar", "R");
  drawCircles(threats, sc.artillery, f, "artillery", "A");
  if (state.plan) drawPlan(plot, f, state.plan);
  if (state.report) drawTrack(plot, f, state.report, sc.unit);
  drawOrigin(plot, f);
  drawEndpoint(plot, f, sc.start, "S", COLOURS.start);
  drawEndpoint(plot, f, sc.goal, "G", COLOURS.goal);
  el("g", { id: "map-cursor" }, plot);
  el(
    "rect",
    { x: f.m.left, y: f.m.top, width: f.pw, height: f.ph, fill: "none", stroke: "#8a96a3" },
    svg,
  );
  const unit = sc.unit;
  drawAxes(
    svg,
    f,
    niceTicks(f.x0, f.x1, f.pw / 90),
    niceTicks(f.y0, f.y1, f.ph / 60),
    f.X,
    f.Y,
    `x east (${unit})`,
    `y north (${unit})`,
  );
  caption(sc, t);
  mapLegend(state);
  mapCursor(state, state.cursor);
}

function caption(sc, t) {
  const { grid, levels } = t;
  const unit = sc.unit;
  const relief =
    grid.hi - grid.lo > 1e-9
      ? `terrain ${fmt(grid.lo)}–${fmt(grid.hi)} ${unit}` +
        (levels.length > 1 ? `, contours every ${fmt(levels[1] - levels[0])} ${unit}` : "")
      : `flat terrain at ${fmt(grid.lo)} ${unit}`;
  const [x0, x1] = sc.bounds.x;
  const [y0, y1] = sc.bounds.y;
  $("map-caption").textContent = `${sc.name}: ${fmt(x1 - x0)} × ${fmt(y1 - y0)} ${unit}, ${relief}`;
  const scale = $("terrain-scale");
  scale.hidden = !(grid.hi - grid.lo > 1e-9);
  scale.querySelector(".ramp").style.background = `linear-gradient(to right, ${RAMP_CSS})`;
  scale.querySelector(".lo").textContent = `${fmt(grid.lo)} ${unit}`;
  scale.querySelector(".hi").textContent = `${fmt(grid.hi)} ${unit}`;
}

function mapLegend(state) {
  const items = [
    ["start", COLOURS.start],
    ["goal", COLOURS.goal],
    ["radar", COLOURS.radar, "ring"],
    ["artillery", COLOURS.artillery, "ring"],
    ["no-fly zone", COLOURS.noFlyEdge, "zone"],
    ["origin", COLOURS.origin],
  ];
  const plan = state.plan;
  if (plan?.route_stage?.corridors?.length)
    items.push(["route corridors", COLOURS.corridor, "faint"]);
  if (plan)
    items.push(["planned path", COLOURS.path], ["control points", COLOURS.control, "dashed"]);
  if (plan?.violations?.length)
    items.push(["P#: constraint broken", COLOURS.planViolation, "thick"]);
  if (state.report)
    items.push(
      ["flown track (JSBSim)", COLOURS.track, "dashed"],
      ...(state.report.violations.length
        ? [["F#: flight violation", COLOURS.flightViolation, "thick"]]
        : []),
    );
  legend("map-legend", items);
}

/** The shared cursor: path sample ``k`` marked on the map (null: none). */
export function mapCursor(state, k) {
  const g = $("map-cursor");
  if (!g || !frame) return;
  g.replaceChildren();
  const p = k === null || k === undefined ? null : state.plan?.path[k];
  if (!p) return;
  el(
    "circle",
    {
      cx: frame.X(p[0]),
      cy: frame.Y(p[1]),
      r: 6,
      fill: COLOURS.cursor,
      stroke: "#fff",
      "stroke-width": 2,
      id: "map-cursor-dot",
    },
    g,
  );
}

// ---------------------------------------------------------------- zoom, pan, pointer

function pixel(svg, event) {
  const box = svg.getBoundingClientRect();
  return [
    ((event.clientX - box.left) * frame.width) / box.width,
    ((event.clientY - box.top) * frame.height) / box.height,
  ];
}

const inside = (px, py) =>
  px >= frame.m.left &&
  px <= frame.m.left + frame.pw &&
  py >= frame.m.top &&
  py <= frame.m.top + frame.ph;

/** Zoom by ``factor`` (< 1: in) about the scenario point (cx, cy), the view's centre by default. */
export function zoom(state, factor, cx, cy) {
  if (!frame) return;
  cx ??= (frame.x0 + frame.x1) / 2;
  cy ??= (frame.y0 + frame.y1) / 2;
  state.mapView = {
    x0: cx - (cx - frame.x0) * factor,
    x1: cx + (frame.x1 - cx) * factor,
    y0: cy - (cy - frame.y0) * factor,
    y1: cy + (frame.y1 - cy) * factor,
  };
  drawMap(state);
}

/** Wheel and buttons zoom, drag pans, the pointer's position goes to ``onPointer(x, y, k)``. */
export function initMap(state, onPointer) {
  const svg = $("map");
  let drag = null;
  let pending = false;
  const redrawSoon = () => {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => {
      pending = false;
      drawMap(state);
    });
  };
  svg.addEventListener(
    "wheel",
    (event) => {
      if (!frame) return;
      const [px, py] = pixel(svg, event);
      if (!inside(px, py)) return;
      event.preventDefault();
      zoom(state, Math.exp(Math.sign(event.deltaY) * 0.2), ...frame.toWorld(px, py));
    },
    { passive: false },
  );
  svg.addEventListener("pointerdown", (event) => {
    if (!frame || !inside(...pixel(svg, event))) return;
    drag = {
      at: pixel(svg, event),
      view: { x0: frame.x0, x1: frame.x1, y0: frame.y0, y1: frame.y1 },
      scale: frame.scale,
    };
    svg.setPointerCapture(event.pointerId);
  });
  svg.addEventListener("pointerup", () => (drag = null));
  svg.addEventListener("pointermove", (event) => {
    if (!frame) return;
    const [px, py] = pixel(svg, event);
    if (drag) {
      const dx = (px - drag.at[0]) / drag.scale;
      const dy = (py - drag.at[1]) / drag.scale;
      const v = drag.view;
      state.mapView = { x0: v.x0 - dx, x1: v.x1 - dx, y0: v.y0 + dy, y1: v.y1 + dy };
      redrawSoon();
      return;
    }
    if (!inside(px, py)) return onPointer(null);
    const [x, y] = frame.toWorld(px, py);
    const path = state.plan?.path;
    let k = null;
    if (path) {
      const near = nearestSample(path, x, y);
      if (Math.hypot(frame.X(path[near][0]) - px, frame.Y(path[near][1]) - py) < 20) k = near;
    }
    onPointer(x, y, k);
  });
  svg.addEventListener("pointerleave", () => onPointer(null));
  $("zoom-in").addEventListener("click", () => zoom(state, 1 / 1.5));
  $("zoom-out").addEventListener("click", () => zoom(state, 1.5));
  $("zoom-reset").addEventListener("click", () => {
    state.mapView = null;
    drawMap(state);
  });
}
