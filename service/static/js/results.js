// The plan's numbers: cost terms, exposure, constraints (with their units), where they break,
// the convergence chart, and the waypoint list of the mission that will be uploaded.

import { CONSTRAINT_UNITS, planTitle } from "./violations.js";
import { $, COLOURS, drawAxes, el, fillTable, fmt, niceTicks, pointsAttr, row } from "./util.js";

function barCell(value, max) {
  const span = document.createElement("span");
  span.className = "bar";
  span.style.width = `${max > 0 ? Math.round((60 * value) / max) : 0}px`;
  return span;
}

const TERM_NOTES = {
  radar: "Σ w·√(R²−d²) over samples",
  artillery: "Σ w·√(R²−d²) over samples",
  length: "3D length",
};

/** The constraints the plan's flown_check says its spline breaks between samples, with the
 * tolerances of planner.flown.breaches: 1 cm of no-fly or terrain, 1 % of curvature, 0.1° of
 * climb. */
function flownBreaks(plan) {
  const f = plan.flown_check;
  if (!f) return [];
  const tol = 0.01 / (plan.scenario.unit === "km" ? 1000 : 1);
  const out = [];
  if (f.no_fly > tol) out.push(`no_fly_zones[${f.no_fly_zone}]`);
  if (f.terrain > tol) out.push("the terrain clearance");
  if ((f.curvature ?? 0) > 0.01) out.push("the curvature limit");
  if ((f.climb ?? 0) > 0.1) out.push("the climb limit");
  return out;
}

export function showResult(plan) {
  const unit = plan.scenario.unit;
  const cost = $("cost");
  cost.textContent = fmt(plan.cost, 7);
  cost.dataset.value = String(plan.cost);
  $("cost-unit").textContent = unit;
  const badge = $("feasible");
  const breaks = flownBreaks(plan);
  badge.textContent = !plan.feasible
    ? `infeasible: λ = ${fmt(plan.violation)}`
    : breaks.length
      ? `feasible on its samples; the flown spline breaks ${breaks.join(", ")} between them`
      : "feasible";
  badge.className = `badge ${plan.feasible && !breaks.length ? "good" : "bad"}`;
  const stage = plan.route_stage;
  const start =
    plan.init === "routes" && stage
      ? `, seeded from route ${stage.chosen + 1} of ${stage.corridors.length} (${stage.evaluations} FEs)`
      : plan.init
        ? `, ${plan.init} start`
        : "";
  $("run-info").textContent =
    `${plan.algorithm}, seed ${plan.seed}, ${plan.evaluations} FEs, ${fmt(plan.runtime_s, 3)} s of optimisation${start}`;
  const terms = Object.entries(plan.terms);
  const most = Math.max(...terms.map(([, v]) => v));
  fillTable(
    "terms",
    [
      ...terms.map(([name, v]) =>
        row([name, fmt(v, 6), unit, barCell(v, most)], "", false, TERM_NOTES[name]),
      ),
      row(["total (cost)", fmt(plan.cost, 6), unit, ""]),
    ],
    ["term", "value", "unit", ""],
  );
  fillTable(
    "exposure",
    Object.entries(plan.exposure).map(([name, v]) => row([name, fmt(v, 5), unit])),
    ["inside", "length", "unit"],
  );
  const unitOf = (name) => (CONSTRAINT_UNITS[name] ?? (() => ""))(unit);
  fillTable(
    "constraints",
    [
      ...Object.entries(plan.constraints).map(([name, v]) =>
        row([name, fmt(v), unitOf(name), v > 0 ? "violated" : "ok"], v > 0 ? "violated" : ""),
      ),
      row(
        ["sum λ", fmt(plan.violation), "mixed", plan.violation > 0 ? "infeasible" : "feasible"],
        plan.violation > 0 ? "violated" : "",
      ),
    ],
    ["constraint", "excess", "unit", ""],
  );
  const located = plan.violations ?? [];
  $("plan-violations").hidden = !located.length;
  fillTable(
    "plan-violations",
    located.map((v, k) =>
      row([`P${k + 1}`, planTitle(v, k, plan).replace(/^P\d+ /, "")], "violated"),
    ),
    ["#", "where the plan breaks a constraint (marked on the map and the profile)"],
  );
}

/** Best cost against FEs, drawn at the chart's width on screen (call it once it is shown). */
export function drawConvergence(plan) {
  const { history, scenario } = plan;
  const unit = scenario.unit;
  const svg = $("convergence");
  svg.replaceChildren();
  const empty = !history || history.length < 2;
  $("convergence-figure").hidden = empty;
  if (empty) return;
  const width = Math.max(240, Math.round(svg.clientWidth || 320));
  const m = { left: 64, right: 18, top: 8, bottom: 34 };
  const f = { m, pw: width - m.left - m.right, ph: 90 };
  svg.setAttribute("viewBox", `0 0 ${width} ${f.ph + m.top + m.bottom}`);
  const fe = history.map((h) => h[0]);
  const cost = history.map((h) => h[1]);
  const pad = Math.max(...cost) - Math.min(...cost) > 0 ? 0 : 0.01 * Math.abs(cost[0]) || 1;
  const lo = Math.min(...cost) - pad; // a flat history (a seeded start that stayed best) mid-chart
  const hi = Math.max(...cost) + pad;
  const X = (v) => m.left + ((v - fe[0]) / (fe[fe.length - 1] - fe[0] || 1)) * f.pw;
  const Y = (v) => m.top + f.ph - ((v - lo) / (hi - lo || 1)) * f.ph;
  el(
    "rect",
    { x: m.left, y: m.top, width: f.pw, height: f.ph, fill: "none", stroke: "#d5dbe2" },
    svg,
  );
  el(
    "polyline",
    {
      points: pointsAttr(history.map((h) => [X(h[0]), Y(h[1])])),
      fill: "none",
      stroke: COLOURS.path,
      "stroke-width": 1.5,
    },
    svg,
  );
  for (const h of history)
    if (h[2] > 0)
      el("circle", { cx: X(h[0]), cy: Y(h[1]), r: 1.5, fill: COLOURS.planViolation }, svg);
  drawAxes(
    svg,
    f,
    niceTicks(fe[0], fe[fe.length - 1], 4),
    niceTicks(lo, hi, 3),
    X,
    Y,
    "function evaluations (orange: still infeasible)",
    `best cost (${unit})`,
  );
}

// ---------------------------------------------------------------- the waypoint list

const COMMANDS = {
  16: "WAYPOINT",
  17: "LOITER_UNLIM",
  18: "LOITER_TURNS",
  19: "LOITER_TIME",
  20: "RETURN_TO_LAUNCH",
  21: "LAND",
  22: "TAKEOFF",
  31: "LOITER_TO_ALT",
  178: "DO_CHANGE_SPEED",
  5003: "FENCE_CIRCLE_EXCLUSION",
};
const FRAMES = {
  0: "GLOBAL (AMSL)",
  3: "GLOBAL_RELATIVE_ALT (above home)",
  10: "GLOBAL_TERRAIN_ALT",
};

/** Rows of a QGroundControl .plan: home (seq 0, plannedHomePosition), then the items in order;
 * each [seq, command, lat, lon, alt, frame]. */
export function planRows(qgc) {
  const mission = qgc.mission;
  const [lat, lon, alt] = mission.plannedHomePosition;
  const rows = [[0, "home", lat, lon, alt, 0]];
  mission.items.forEach((item, k) => {
    const p = item.params;
    rows.push([k + 1, item.command, p[4], p[5], p[6], item.frame]);
  });
  return rows;
}

export function showWaypoints(qgc, note) {
  const rows = planRows(qgc).map(([seq, command, lat, lon, alt, frame]) => {
    const name = command === "home" ? "home" : `${COMMANDS[command] ?? "?"} (${command})`;
    const frameName = seq === 0 ? "home position (AMSL)" : (FRAMES[frame] ?? `frame ${frame}`);
    return row([String(seq), name, lat.toFixed(7), lon.toFixed(7), alt.toFixed(1), frameName]);
  });
  fillTable("waypoints", rows, ["seq", "command", "lat °", "lon °", "alt m", "frame"]);
  $("waypoints-note").textContent = note;
  $("waypoints-box").hidden = false;
}

export function clearWaypoints(note = "") {
  fillTable("waypoints", []);
  $("waypoints-note").textContent = note;
  $("waypoints-box").hidden = !note;
}
