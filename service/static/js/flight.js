// The JSBSim flight: its inputs (aircraft, wind, turbulence, flying the exported mission) and
// the flyability report.

import { api, Cancelled, followJob, numberOrRaw, resetErrors, showError } from "./api.js";
import { origin } from "./downloads.js";
import { flightTitle } from "./violations.js";
import { $, duration, fmt, row } from "./util.js";

/** Show only the flight inputs this server accepts. */
export function offerFlightInputs(features) {
  $("wind-row").hidden = !features.wind;
  $("turbulence-field").hidden = !features.turbulence;
  $("mission-field").hidden = !features.mission;
}

function flightBody(state, features) {
  const body = { plan: state.plan, aircraft: $("aircraft").value, origin: origin() };
  if (features.wind) {
    body.wind_from_deg = numberOrRaw("wind-from");
    body.wind_speed_ms = numberOrRaw("wind-speed");
  }
  if (features.turbulence) body.turbulence = $("turbulence").value;
  if (features.mission) body.mission = $("fly-mission").checked;
  return body;
}

/** Fly the plan; ``onDone(report)`` when the report is in. */
export async function validate(state, features, ui) {
  resetErrors("validate");
  ui.busy(true);
  $("validate-status").textContent = "submitting…";
  $("report").replaceChildren();
  const plan = state.plan;
  try {
    const job = await (await api("POST", "/jobs/validate", flightBody(state, features))).json();
    const report = await followJob("validate", job.id, (j) => ui.progress(j, "s simulated"));
    if (state.plan !== plan) return; // a new plan came meanwhile: this flight is not of it
    ui.done(report);
    $("validate-status").textContent =
      `flown: ${report.track.length} track samples, ${report.violations.length} violation(s)`;
  } catch (err) {
    $("validate-status").textContent = err instanceof Cancelled ? "flight cancelled" : "";
    if (!(err instanceof Cancelled)) showError("validate", err);
  } finally {
    ui.busy(false);
  }
}

function table(box, caption, head, rows) {
  const t = document.createElement("table");
  t.createCaption().textContent = caption;
  if (head) t.createTHead().append(row(head, "", true));
  t.createTBody().append(...rows);
  box.append(t);
  return t;
}

export function showReport(report, unit) {
  const box = $("report");
  box.replaceChildren();
  const head = document.createElement("p");
  head.className = "headline";
  const badge = document.createElement("span");
  badge.className = `badge ${report.flyable ? "good" : "bad"}`;
  badge.textContent = report.flyable ? "flyable" : "not flyable";
  head.append(badge, ` ${report.aircraft}, ${duration(report.duration_s)} flown`);
  box.append(head);
  const c = report.conditions;
  if (c) {
    const p = document.createElement("p");
    p.className = "note";
    p.textContent = `wind from ${fmt(c.wind_from_deg)}° at ${fmt(c.wind_speed_ms)} m/s, turbulence ${c.turbulence}`;
    box.append(p);
  }
  const flown = [];
  if (report.end)
    flown.push(row(["ended", report.end === "goal" ? "at the goal" : report.end, ""]));
  if (report.mission) {
    const m = report.mission;
    const radius =
      m.acceptance_radius_m === undefined ? "" : `, acceptance ${fmt(m.acceptance_radius_m)} m`;
    flown.push(
      row(["flew", `the exported mission (${m.waypoints ?? "?"} waypoints${radius})`, ""]),
    );
  }
  for (const [k, v] of Object.entries(report.exposure ?? {}))
    flown.push(row([`inside ${k}`, fmt(v), unit]));
  if (report.clearance_min != null)
    flown.push(row(["least clearance", fmt(report.clearance_min), unit]));
  for (const [kind, u] of [
    ["fuel", "kg"],
    ["energy", "Wh"],
  ]) {
    const f = report[kind];
    if (f)
      flown.push(
        row([
          `${kind} used / left / reserve`,
          `${fmt(f[`used_${u.toLowerCase()}`])} / ${fmt(f[`remaining_${u.toLowerCase()}`])} / ${fmt(f[`reserve_${u.toLowerCase()}`])}`,
          u,
        ]),
      );
  }
  if (flown.length) table(box, "The flight", null, flown);
  const e = report.errors; // null when the flight never began (no trim at the start)
  if (e)
    table(
      box,
      "Tracking errors",
      ["", "max", "rms"],
      [
        row(["cross-track", `${fmt(e.cross_track_max_m)} m`, `${fmt(e.cross_track_rms_m)} m`]),
        row(["altitude", `${fmt(e.altitude_max_m)} m`, `${fmt(e.altitude_rms_m)} m`]),
      ],
    );
  const L = report.limits;
  const limits = [
    ["min_turn_radius_m", "min turn radius", "m"],
    ["max_climb_deg", "max climb", "°"],
    ["max_dive_deg", "max dive", "°"],
  ];
  table(
    box,
    "Limits",
    ["limit", "scenario allows", "path asks", "aircraft achieves"],
    limits.map(([k, name, u]) =>
      row([`${name} (${u})`, fmt(L.planned[k]), fmt(L.path[k]), fmt(L.aircraft[k])]),
    ),
  );
  const v = report.violations;
  table(
    box,
    `Flight violations (${v.length}), numbered as on the map and the profile`,
    v.length ? ["#", "what"] : null,
    v.length
      ? v.map((item, k) =>
          row(
            [
              `F${k + 1}`,
              flightTitle(item, k, unit).replace(/^F\d+ /, "") +
                (item.reason ? ` (${item.reason})` : ""),
            ],
            "violated",
          ),
        )
      : [row(["none"])],
  );
}
