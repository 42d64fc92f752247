// Where constraints break: the plan's (h10's ``violations``, sample indices into the path) and
// the flight's (time spans of the JSBSim track), with their units, numbered P1.. and F1..

import { fmt } from "./util.js";

/** The unit of a plan constraint term and of its ``amount`` (planner/problem.py). */
export const CONSTRAINT_UNITS = {
  terrain: (u) => `${u}`,
  curvature: (u) => `1/${u}`,
  climb: () => "rad",
  no_fly: (u) => `${u}`,
};

const CONSTRAINT_WORDS = {
  terrain: "below the terrain clearance",
  curvature: "sharper than the turn limit",
  climb: "steeper than the climb limit",
  no_fly: "inside a no-fly zone",
};

export function planTitle(v, k, plan) {
  const unit = (CONSTRAINT_UNITS[v.constraint] ?? (() => ""))(plan.scenario.unit);
  const at = `(${fmt(v.x)}, ${fmt(v.y)}, ${fmt(v.z)}) ${plan.scenario.unit}`;
  const words = CONSTRAINT_WORDS[v.constraint] ?? "broken";
  return `P${k + 1} ${v.constraint}: samples ${v.i_start}–${v.i_end} ${words}, worst at ${at}, amount ${fmt(v.amount)} ${unit}`;
}

/** The unit of a flight violation's ``asked`` and ``achieved`` (validator/report.py). */
const FLIGHT_UNITS = {
  curvature: ["turn radius", "m"],
  climb: ["climb", "°"],
  dive: ["dive", "°"],
  tracking: ["error", "m"],
  terrain: ["clearance", "m"],
  clearance: ["clearance", "m"],
  stall: ["airspeed", "m/s"],
  fuel: ["fuel", "kg"],
  energy: ["energy", "Wh"],
  goal: ["distance", "m"],
  no_fly: ["depth", "m"],
};

export function flightTitle(v, k, unit = "") {
  const [what, u] = FLIGHT_UNITS[v.limit] ?? ["value", ""];
  const at = `(${fmt(v.x)}, ${fmt(v.y)}, ${fmt(v.z)})${unit ? ` ${unit}` : ""}`;
  const axis = v.axis ? ` (${v.axis})` : "";
  return `F${k + 1} ${v.limit}${axis} ${fmt(v.t_start_s)}–${fmt(v.t_end_s)} s at ${at}: ${what} asked ${fmt(v.asked)} ${u}, achieved ${fmt(v.achieved)} ${u}`;
}

/** Indices of the track samples inside each flight violation's time span. */
export function flightSpans(report) {
  const t = report.track.map((s) => s[0]);
  return report.violations.map((v) => {
    let i0 = t.findIndex((ti) => ti >= v.t_start_s);
    if (i0 < 0) i0 = t.length - 1;
    let i1 = i0;
    while (i1 + 1 < t.length && t[i1 + 1] <= v.t_end_s) i1++;
    return [Math.max(0, i0 - 1), Math.min(t.length - 1, i1 + 1)];
  });
}
