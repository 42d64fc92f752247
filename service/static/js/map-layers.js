// The map's layers, each drawn through a frame ``f`` (scenario -> pixel: f.X, f.Y, f.scale):
// terrain, threats, the plan with where it breaks, the flown track, the origin, start and goal.

import { nearestOnPolyline } from "./along.js";
import { flightSpans, flightTitle, planTitle } from "./violations.js";
import { contourSegments, sampleTerrain, terrainImage } from "./terrain.js";
import { COLOURS, el, fmt, marker, niceTicks, pointsAttr } from "./util.js";

const cache = new WeakMap(); // scenario -> its shaded image and contour lines, drawn once

export function terrainOf(sc) {
  if (!cache.has(sc)) {
    const grid = sampleTerrain(sc);
    const levels = niceTicks(grid.lo, grid.hi, 8).filter((v) => v > grid.lo && v < grid.hi);
    const contours = levels.map((level) => contourSegments(grid, level));
    cache.set(sc, { grid, levels, contours, image: terrainImage(grid) });
  }
  return cache.get(sc);
}

export function drawCircles(g, circles, f, kind, prefix) {
  const style = {
    radar: { stroke: COLOURS.radar, fill: COLOURS.radar, "fill-opacity": 0.1 },
    artillery: { stroke: COLOURS.artillery, fill: COLOURS.artillery, "fill-opacity": 0.1 },
    "no-fly": { stroke: COLOURS.noFlyEdge, fill: COLOURS.noFlyFill, "fill-opacity": 0.55 },
  }[kind];
  (circles ?? []).forEach((c, k) => {
    const attrs = { cx: f.X(c.x), cy: f.Y(c.y), r: c.radius * f.scale, "stroke-width": 1.5 };
    const circle = el("circle", { ...attrs, ...style, class: `threat threat-${prefix}` }, g);
    el(
      "title",
      {},
      circle,
      `${kind} ${prefix}${k + 1}: (${fmt(c.x)}, ${fmt(c.y)}) r ${fmt(c.radius)}`,
    );
    const label = { x: f.X(c.x), y: f.Y(c.y) + 4, "text-anchor": "middle", class: "label" };
    el("text", { ...label, style: `fill: ${style.stroke}` }, g, `${prefix}${k + 1}`);
  });
}

export function drawEndpoint(svg, f, p, label, colour) {
  const g = el("g", { class: "endpoint", id: label === "S" ? "start-marker" : "goal-marker" }, svg);
  el(
    "circle",
    { cx: f.X(p.x), cy: f.Y(p.y), r: 8, fill: colour, stroke: "#fff", "stroke-width": 2 },
    g,
  );
  const text = {
    x: f.X(p.x),
    y: f.Y(p.y) + 4,
    "text-anchor": "middle",
    style: "fill: #fff; font-weight: bold",
  };
  el("text", text, g, label);
  el("title", {}, g, `${label === "S" ? "start" : "goal"} (${fmt(p.x)}, ${fmt(p.y)}, ${fmt(p.z)})`);
}

export function drawTerrain(svg, plot, f, sc) {
  const t = terrainOf(sc);
  const [bx0, bx1] = sc.bounds.x;
  const [by0, by1] = sc.bounds.y;
  const box = {
    x: f.X(bx0),
    y: f.Y(by1),
    width: (bx1 - bx0) * f.scale,
    height: (by1 - by0) * f.scale,
  };
  el("image", { href: t.image, ...box, preserveAspectRatio: "none", id: "terrain-image" }, plot);
  const contours = el(
    "g",
    {
      id: "contours",
      fill: "none",
      stroke: "#5d4a36",
      "stroke-opacity": 0.35,
      "stroke-width": 0.7,
    },
    plot,
  );
  for (const segs of t.contours) {
    let d = "";
    for (let k = 0; k < segs.length; k += 4)
      d += `M${f.X(segs[k]).toFixed(1)} ${f.Y(segs[k + 1]).toFixed(1)}L${f.X(segs[k + 2]).toFixed(1)} ${f.Y(segs[k + 3]).toFixed(1)}`;
    el("path", { d }, contours);
  }
  el(
    "rect",
    { ...box, fill: "none", stroke: "#5b6775", "stroke-dasharray": "4 2", id: "bounds-outline" },
    plot,
  );
  return t;
}

export function drawPlan(plot, f, plan) {
  const corridors = plan.route_stage?.corridors ?? [];
  const g = el(
    "g",
    { id: "corridors", fill: "none", stroke: COLOURS.corridor, "stroke-linejoin": "round" },
    plot,
  );
  corridors.forEach((line, k) => {
    const chosen = k === plan.route_stage.chosen;
    const attrs = { points: pointsAttr(line.map(([x, y]) => [f.X(x), f.Y(y)])), class: "corridor" };
    el(
      "polyline",
      { ...attrs, "stroke-width": chosen ? 6 : 4, "stroke-opacity": chosen ? 0.3 : 0.15 },
      g,
    );
  });
  const cps = plan.control_points.map(([x, y]) => [f.X(x), f.Y(y)]);
  const dashed = { fill: "none", stroke: COLOURS.control, "stroke-dasharray": "3 3" };
  el("polyline", { id: "control-line", points: pointsAttr(cps), ...dashed }, plot);
  for (const [x, y] of cps)
    el("circle", { cx: x, cy: y, r: 2.5, fill: "#fff", stroke: COLOURS.control }, plot);
  const pts = plan.path.map(([x, y]) => [f.X(x), f.Y(y)]);
  const line = { fill: "none", "stroke-linejoin": "round", points: pointsAttr(pts) };
  el("polyline", { ...line, stroke: "#fff", "stroke-width": 5, "stroke-opacity": 0.8 }, plot);
  el("polyline", { ...line, id: "path-line", stroke: COLOURS.path, "stroke-width": 2.5 }, plot);
  (plan.violations ?? []).forEach((v, k) => {
    const stretch = pts.slice(v.i_start, v.i_end + 1);
    const attrs = {
      fill: "none",
      stroke: COLOURS.planViolation,
      "stroke-width": 7,
      "stroke-opacity": 0.7,
    };
    el(
      "polyline",
      { ...attrs, points: pointsAttr(stretch.length > 1 ? stretch : [stretch[0], stretch[0]]) },
      plot,
    );
    // on the drawn stretch: a turn's peak lies on the curve, which can bow a pixel or two
    // off the chords between its samples
    const [mx, my] = nearestOnPolyline(stretch, f.X(v.x), f.Y(v.y));
    marker(
      plot,
      mx,
      my,
      `P${k + 1}`,
      COLOURS.planViolation,
      "diamond plan-violation",
      planTitle(v, k, plan),
    );
  });
}

/** The flown track over the map, its violations thickened and numbered F1, F2, ... */
export function drawTrack(plot, f, report, unit) {
  const pts = report.track.map((s) => [f.X(s[1]), f.Y(s[2])]);
  const line = {
    fill: "none",
    stroke: COLOURS.track,
    "stroke-width": 1.6,
    "stroke-dasharray": "5 3",
  };
  el("polyline", { id: "track-line", points: pointsAttr(pts), ...line }, plot);
  flightSpans(report).forEach(([i0, i1], k) => {
    const v = report.violations[k];
    const thick = {
      fill: "none",
      stroke: COLOURS.flightViolation,
      "stroke-width": 5,
      "stroke-opacity": 0.6,
    };
    el("polyline", { points: pointsAttr(pts.slice(i0, i1 + 1)), ...thick }, plot);
    marker(
      plot,
      f.X(v.x),
      f.Y(v.y),
      `F${k + 1}`,
      COLOURS.flightViolation,
      "ring violation-marker",
      flightTitle(v, k, unit),
    );
  });
}

export function drawOrigin(plot, f) {
  const g = el("g", { id: "origin-marker" }, plot);
  const [x, y] = [f.X(0), f.Y(0)];
  el("circle", { cx: x, cy: y, r: 5, fill: "none", stroke: COLOURS.origin, "stroke-width": 2 }, g);
  el(
    "path",
    { d: `M${x - 9} ${y}h18M${x} ${y - 9}v18`, stroke: COLOURS.origin, "stroke-width": 1.5 },
    g,
  );
  el("text", { x: x + 8, y: y - 8, class: "label", style: `fill: ${COLOURS.origin}` }, g, "origin");
  el("title", {}, g, "the geodetic origin (lat, lon under Downloads) is the scenario's (0, 0)");
}
