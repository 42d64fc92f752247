// The altitude profile along the planned path: terrain, clearance, ceiling, the path, where it
// breaks its constraints, and the flown altitude placed at the planned distance it was flown at.

import { flightSpans, flightTitle, planTitle } from "./violations.js";
import { alongPath, terrainAlong } from "./along.js";
import { terrainLookup } from "./terrain.js";
import {
  $,
  COLOURS,
  cumulative,
  drawAxes,
  el,
  fmt,
  legend,
  marker,
  nearestSample,
  niceTicks,
  pointsAttr,
} from "./util.js";

let frame = null;

export function drawProfile(state) {
  const svg = $("profile");
  svg.replaceChildren();
  const { scenario: sc, plan, report } = state;
  const width = Math.max(260, Math.round(svg.clientWidth || 900));
  if (!sc || !plan) {
    frame = null;
    svg.setAttribute("viewBox", `0 0 ${width} 44`);
    el(
      "text",
      { x: width / 2, y: 26, "text-anchor": "middle" },
      svg,
      "Plan a path to see its altitude profile.",
    );
    legend("profile-legend", []);
    return;
  }
  const lookup = terrainLookup(sc);
  const dist = cumulative(plan.path);
  const total = dist[dist.length - 1];
  const ground = terrainAlong(plan.path, lookup, total);
  const clearance = sc.uav.min_clearance;
  const flown = report
    ? alongPath(
        plan.path,
        dist,
        report.track.map((s) => [s[1], s[2]]),
      )
    : [];
  const zs = [
    ...plan.path.map((p) => p[2]),
    ...ground.map((g) => g[1] + clearance),
    sc.bounds.z[1],
  ];
  if (report) zs.push(...report.track.map((s) => s[3]));
  const lo = Math.min(0, ...ground.map((g) => g[1]), ...(report?.track ?? []).map((s) => s[3]));
  const hi = lo + (Math.max(...zs) - lo) * 1.05;
  const m = { left: 58, right: 20, top: 10, bottom: 36 };
  const f = {
    m,
    pw: width - m.left - m.right,
    ph: Math.round(Math.min(240, Math.max(150, width * 0.28))),
  };
  const X = (s) => m.left + (s / (total || 1)) * f.pw;
  const Y = (z) => m.top + f.ph - ((z - lo) / (hi - lo || 1)) * f.ph;
  frame = { ...f, X, dist, total };
  svg.setAttribute("viewBox", `0 0 ${width} ${f.ph + m.top + m.bottom}`);
  const bottom = m.top + f.ph;
  const groundPts = ground.map(([s, h]) => [X(s), Y(h)]);
  const terrain = { fill: COLOURS.terrain, "fill-opacity": 0.45, stroke: COLOURS.terrain };
  el(
    "polygon",
    {
      id: "profile-terrain",
      points: pointsAttr([[X(0), bottom], ...groundPts, [X(total), bottom]]),
      ...terrain,
    },
    svg,
  );
  const dashed = {
    fill: "none",
    stroke: COLOURS.clearance,
    "stroke-dasharray": "5 3",
    "stroke-width": 1.2,
  };
  el(
    "polyline",
    {
      id: "profile-clearance",
      points: pointsAttr(ground.map(([s, h]) => [X(s), Y(h + clearance)])),
      ...dashed,
    },
    svg,
  );
  const top = Y(sc.bounds.z[1]);
  el(
    "line",
    {
      x1: X(0),
      x2: X(total),
      y1: top,
      y2: top,
      stroke: COLOURS.ceiling,
      "stroke-dasharray": "2 3",
    },
    svg,
  );
  const pathPts = plan.path.map((p, k) => [X(dist[k]), Y(p[2])]);
  el(
    "polyline",
    {
      id: "profile-path",
      points: pointsAttr(pathPts),
      fill: "none",
      stroke: COLOURS.path,
      "stroke-width": 2.2,
    },
    svg,
  );
  (plan.violations ?? []).forEach((v, k) => {
    const stretch = pathPts.slice(v.i_start, v.i_end + 1);
    const thick = {
      fill: "none",
      stroke: COLOURS.planViolation,
      "stroke-width": 7,
      "stroke-opacity": 0.7,
    };
    el(
      "polyline",
      { ...thick, points: pointsAttr(stretch.length > 1 ? stretch : [stretch[0], stretch[0]]) },
      svg,
    );
    const at = nearestSample(plan.path, v.x, v.y, v.i_start, v.i_end);
    marker(
      svg,
      X(dist[at]),
      Y(v.z),
      `P${k + 1}`,
      COLOURS.planViolation,
      "diamond plan-violation",
      planTitle(v, k, plan),
    );
  });
  if (report) drawFlown(svg, report, flown, X, Y, plan, sc.unit);
  el(
    "rect",
    {
      x: m.left,
      y: m.top,
      width: f.pw,
      height: f.ph,
      fill: "none",
      stroke: "#8a96a3",
      id: "profile-frame",
    },
    svg,
  );
  drawAxes(
    svg,
    f,
    niceTicks(0, total, f.pw / 80),
    niceTicks(lo, hi, 5),
    X,
    Y,
    `distance along the planned path (${sc.unit})`,
    `altitude (${sc.unit})`,
  );
  el("g", { id: "profile-cursor" }, svg);
  frame.Y = Y;
  const items = [
    ["path altitude", COLOURS.path],
    ["terrain below", COLOURS.terrain],
    [`terrain + min clearance ${fmt(clearance)} ${sc.unit}`, COLOURS.clearance, "dashed"],
    [`bounds.z top ${fmt(sc.bounds.z[1])} ${sc.unit}`, COLOURS.ceiling, "dashed"],
  ];
  if (plan.violations?.length)
    items.push(["P#: constraint broken", COLOURS.planViolation, "thick"]);
  if (report)
    items.push(
      ["flown altitude (JSBSim)", COLOURS.track, "dashed"],
      ...(state.report.violations.length
        ? [["F#: flight violation", COLOURS.flightViolation, "thick"]]
        : []),
    );
  legend("profile-legend", items);
  profileCursor(state, state.cursor);
}

function drawFlown(svg, report, flown, X, Y, plan, unit) {
  const pts = report.track.map((s, k) => [X(flown[k]), Y(s[3])]);
  const line = {
    fill: "none",
    stroke: COLOURS.track,
    "stroke-width": 1.4,
    "stroke-dasharray": "5 3",
  };
  el("polyline", { id: "profile-track", points: pointsAttr(pts), ...line }, svg);
  const spans = flightSpans(report);
  report.violations.forEach((v, k) => {
    const [i0, i1] = spans[k];
    const thick = {
      fill: "none",
      stroke: COLOURS.flightViolation,
      "stroke-width": 5,
      "stroke-opacity": 0.6,
    };
    el("polyline", { points: pointsAttr(pts.slice(i0, i1 + 1)), ...thick }, svg);
    const [s] = alongPath(plan.path, frame.dist, [[v.x, v.y]]);
    marker(
      svg,
      X(s),
      Y(v.z),
      `F${k + 1}`,
      COLOURS.flightViolation,
      "ring violation-marker",
      flightTitle(v, k, unit),
    );
  });
}

/** The shared cursor: path sample ``k`` marked on the profile (null: none). */
export function profileCursor(state, k) {
  const g = $("profile-cursor");
  if (!g || !frame) return;
  g.replaceChildren();
  const p = k === null || k === undefined ? null : state.plan?.path[k];
  if (!p) return;
  const x = frame.X(frame.dist[k]);
  el(
    "line",
    {
      x1: x,
      x2: x,
      y1: frame.m.top,
      y2: frame.m.top + frame.ph,
      stroke: COLOURS.cursor,
      "stroke-width": 1,
    },
    g,
  );
  el(
    "circle",
    {
      cx: x,
      cy: frame.Y(p[2]),
      r: 5,
      fill: COLOURS.cursor,
      stroke: "#fff",
      "stroke-width": 2,
      id: "profile-cursor-dot",
    },
    g,
  );
}

/** The pointer over the profile picks the nearest path sample: ``onSample(k)`` (null: off). */
export function initProfile(onSample) {
  const svg = $("profile");
  svg.addEventListener("pointermove", (event) => {
    if (!frame) return;
    const box = svg.getBoundingClientRect();
    const px = ((event.clientX - box.left) * svg.viewBox.baseVal.width) / box.width;
    if (px < frame.m.left || px > frame.m.left + frame.pw) return onSample(null);
    const s = ((px - frame.m.left) / frame.pw) * frame.total;
    let k = 0;
    while (
      k + 1 < frame.dist.length &&
      Math.abs(frame.dist[k + 1] - s) <= Math.abs(frame.dist[k] - s)
    )
      k++;
    onSample(k);
  });
  svg.addEventListener("pointerleave", () => onSample(null));
}
