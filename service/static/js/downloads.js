// Downloads: the plan document, the mission file (with a warning before an infeasible or
// not-flyable plan goes out), the geodetic origin (kept across reloads), and the waypoint list.

import { api, numberOrRaw, resetErrors, showError } from "./api.js";
import { clearWaypoints, showWaypoints } from "./results.js";
import { $ } from "./util.js";

const FORMATS = {
  wpl: ["QGC WPL 110 (.waypoints)", "waypoints"],
  plan: ["QGroundControl (.plan)", "plan"],
  kml: ["KML for Google Earth (.kml)", "kml"],
  geojson: ["GeoJSON for QGIS (.geojson)", "geojson"],
};
// A default origin on the ground: the Swiss plateau near 47° N 8° E lies about 400 m above sea level.
const DEFAULT_ORIGIN = { lat: "47.0", lon: "8.0", alt: "400" };
const ORIGIN_KEY = "uavplan-origin";

export function initOrigin(onChange) {
  let saved = {};
  try {
    saved = JSON.parse(localStorage.getItem(ORIGIN_KEY) ?? "{}") ?? {};
  } catch {
    // a damaged entry: the defaults
  }
  for (const k of ["lat", "lon", "alt"]) {
    const input = $(`origin-${k}`);
    input.value = saved[k] ?? DEFAULT_ORIGIN[k];
    input.addEventListener("change", () => {
      const values = Object.fromEntries(
        ["lat", "lon", "alt"].map((n) => [n, $(`origin-${n}`).value]),
      );
      localStorage.setItem(ORIGIN_KEY, JSON.stringify(values));
      onChange();
    });
  }
}

export const origin = () => ({
  lat: numberOrRaw("origin-lat"),
  lon: numberOrRaw("origin-lon"),
  alt: numberOrRaw("origin-alt"),
});

export function offerFormats(formats) {
  const select = $("export-format");
  const known = formats.filter((f) => f in FORMATS);
  select.replaceChildren(...known.map((f) => new Option(FORMATS[f][0], f)));
}

const baseName = (plan) => `${plan.scenario.name}-${plan.algorithm}-seed${plan.seed}`;

function saveFile(blob, name) {
  const url = URL.createObjectURL(blob);
  const a = document.createElement("a");
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 30000);
}

export function downloadPlan(plan) {
  const name = `${baseName(plan)}.json`;
  saveFile(new Blob([JSON.stringify(plan, null, 2)], { type: "application/json" }), name);
  $("export-status").textContent = `saved ${name}`;
}

/** Why the mission should not go to a vehicle as it is: the planner's and the flight's verdicts. */
export function exportRisks(state) {
  const risks = [];
  const plan = state.plan;
  if (!plan.feasible) {
    const broken = Object.entries(plan.constraints)
      .filter(([, v]) => v > 0)
      .map(([name]) => name);
    const located = plan.violations?.length ? ` (P1–P${plan.violations.length} on the map)` : "";
    risks.push(
      `the plan is infeasible: it breaks ${broken.join(", ") || "its constraints"}${located}`,
    );
  }
  const r = state.report;
  if (r && !r.flyable) {
    const limits = [...new Set(r.violations.map((v) => v.limit))];
    risks.push(
      `JSBSim: not flyable with ${r.aircraft}${limits.length ? ` (${limits.join(", ")})` : ""}`,
    );
  }
  return risks;
}

function showWarning(lines, canForce) {
  $("export-warning-text").textContent = lines.join("\n");
  $("export-force").hidden = !canForce;
  $("export-warning").hidden = false;
}

export const hideWarning = () => ($("export-warning").hidden = true);

/** The mission file; with risks, a warning first, and the download only with ``force``. */
export async function exportMission(state, features, force = false) {
  resetErrors("export");
  $("export-status").textContent = "";
  const risks = exportRisks(state);
  if (risks.length && !force) {
    showWarning([...risks, "Download it anyway only to inspect it, not to fly it."], true);
    return;
  }
  hideWarning();
  const format = $("export-format").value;
  const body = { plan: state.plan, origin: origin(), format };
  if (force && features.force) body.force = true;
  try {
    const response = await api("POST", "/export", body);
    const blob = await response.blob();
    const name = `${baseName(state.plan)}.${FORMATS[format]?.[1] ?? format}`;
    saveFile(blob, name);
    const notes = readNotes(response);
    const warned = risks.length ? " despite the warning" : "";
    $("export-status").textContent = [
      `saved ${name} (${(blob.size / 1024).toFixed(1)} KiB)${warned}`,
      ...notes,
    ].join("\n");
  } catch (err) {
    if (err.status === 409) showWarning([err.message], features.force);
    else showError("export", err);
  }
}

function readNotes(response) {
  try {
    const notes = JSON.parse(response.headers.get("X-Uavplan-Notes") ?? "[]");
    return Array.isArray(notes) ? notes.map(String) : [];
  } catch {
    return [];
  }
}

let listed = 0; // the latest waypoint-list request: older answers are dropped

/** The mission as it will be uploaded, read back from the .plan the service exports. */
export async function listWaypoints(state, features) {
  const ticket = ++listed;
  const plan = state.plan;
  if (!plan) return clearWaypoints();
  clearWaypoints("reading the mission…");
  const body = { plan, origin: origin(), format: "plan" };
  if (features.force) body.force = true; // a preview, not an upload: the warning is separate
  try {
    const qgc = await (await api("POST", "/export", body)).json();
    if (ticket !== listed || state.plan !== plan) return;
    const o = body.origin;
    const note =
      `${qgc.mission.items.length + 1} items, origin ${o.lat}°, ${o.lon}°, ${o.alt} m` +
      (plan.feasible ? "" : " — infeasible plan: do not fly");
    showWaypoints(qgc, note);
  } catch (err) {
    if (ticket === listed) clearWaypoints(`no waypoint list: ${err.message}`);
  }
}
