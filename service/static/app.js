// uavplan mission view: plain ES modules and SVG, everything served by this server (no CDN, no
// build). This module holds the page's state and wires the views to it; whatever is derived from
// the scenario or the plan is cleared when they change, so nothing on screen contradicts them.

import {
  addError,
  cancelJob,
  Cancelled,
  clearErrorsOnEdit,
  followJob,
  getJSON,
  numberOrRaw,
  resetErrors,
  serverFeatures,
  showError,
  api,
} from "./js/api.js";
import {
  downloadPlan,
  exportMission,
  hideWarning,
  initOrigin,
  listWaypoints,
  offerFormats,
} from "./js/downloads.js";
import { offerFlightInputs, showReport, validate } from "./js/flight.js";
import { onMapPointer, onProfileSample } from "./js/cursor.js";
import { drawMap, initMap } from "./js/map.js";
import { drawProfile, initProfile } from "./js/profile.js";
import { clearWaypoints, drawConvergence, showResult } from "./js/results.js";
import { terrainLookup } from "./js/terrain.js";
import { $ } from "./js/util.js";

// Everything the page shows, kept in one place (the browser tests read it too).
const state = {
  scenario: null,
  plan: null,
  report: null,
  mapView: null,
  cursor: null,
  features: null,
};
window.uavplan = state;
window.uavplanPage = { redraw: () => redraw(), terrainLookup };

const PLAN_SECTIONS = ["result", "export", "validation"];

/** Why a scenario cannot be drawn (its fields are named), or "" when it can. */
function shapeProblem(sc) {
  const missing = ["unit", "bounds", "start", "goal", "terrain", "uav"].filter(
    (k) => !sc[k] || (typeof sc[k] !== "object" && k !== "unit"),
  );
  if (missing.length) return `no ${missing.map((k) => `"${k}"`).join(", ")}`;
  for (const axis of ["x", "y", "z"])
    if (
      !Array.isArray(sc.bounds[axis]) ||
      sc.bounds[axis].length !== 2 ||
      !(sc.bounds[axis][1] > sc.bounds[axis][0])
    )
      return `"bounds.${axis}" is not [low, high]`;
  for (const end of ["start", "goal"])
    for (const axis of ["x", "y", "z"])
      if (typeof sc[end][axis] !== "number") return `"${end}.${axis}" is not a number`;
  const t = sc.terrain;
  if (!(t.cell > 0)) return `"terrain.cell" is not a positive number`;
  if (
    t.type === "grid" &&
    !(Array.isArray(t.heights) && Array.isArray(t.heights[0]) && t.heights[0].length)
  )
    return `"terrain.heights" is not a matrix`;
  return "";
}

/** Redraw both views; a scenario that cannot be drawn is named, not thrown at the user. */
function redraw() {
  const problem = state.scenario ? shapeProblem(state.scenario) : "";
  const shown = problem ? { ...state, scenario: null, plan: null, report: null } : state;
  drawMap(shown);
  drawProfile(shown);
  if (shown.plan) drawConvergence(shown.plan);
  if (problem)
    addError(
      "scenario-error",
      `cannot draw this scenario: ${problem}; press Plan for the service's full list`,
    );
}

let resizePending = false;
new ResizeObserver(() => {
  if (resizePending) return;
  resizePending = true;
  requestAnimationFrame(() => {
    resizePending = false;
    redraw();
  });
}).observe($("views"));
// (the controls column changes width with the views: one observer sees both)

// ---------------------------------------------------------------- what follows from what

function clearFlight() {
  state.report = null;
  $("report").replaceChildren();
  $("validate-status").textContent = "";
  resetErrors("validate");
}

function clearPlan() {
  state.plan = null;
  state.cursor = null;
  clearFlight();
  hideWarning();
  clearWaypoints();
  $("export-status").textContent = "";
  resetErrors("export");
  for (const id of PLAN_SECTIONS) $(id).hidden = true;
  $("cost").textContent = "";
}

function setScenario(sc, info) {
  clearPlan();
  state.scenario = sc;
  state.mapView = null;
  $("scenario-info").textContent = info;
  $("plan-status").textContent = "";
  resetErrors("plan");
  redraw();
}

function setPlan(plan) {
  clearPlan();
  state.plan = plan;
  for (const id of PLAN_SECTIONS) $(id).hidden = false;
  showResult(plan);
  redraw();
  listWaypoints(state, state.features);
}

function setReport(report) {
  state.report = report;
  state.mapView = null; // the default view takes in the whole track
  hideWarning();
  showReport(report, state.scenario.unit);
  redraw();
}

// ---------------------------------------------------------------- scenario input

async function loadShippedList() {
  resetErrors("load");
  const select = $("scenario-select");
  try {
    const { scenarios } = await getJSON("/scenarios");
    select.replaceChildren(...scenarios.map((name) => new Option(name, name)));
    if (scenarios.length) await selectShipped(scenarios[0]);
  } catch (err) {
    showError("load", err);
  }
}

async function selectShipped(name) {
  resetErrors("load");
  if (!name) return;
  try {
    const sc = await getJSON(`/scenarios/${encodeURIComponent(name)}`);
    $("scenario-file").value = "";
    $("scenario-select").querySelector("option[value='']")?.remove();
    setScenario(sc, `shipped scenario ${name}`);
  } catch (err) {
    showError("load", err);
  }
}

function noScenario(message) {
  setScenario(null, "no scenario: pick a shipped one or load a file");
  addError("scenario-error", message, ["scenario-file"]);
}

/** A scenario file, or a plan document (it holds its scenario) to look at again. */
async function loadFile(file) {
  resetErrors("plan");
  if (!file) return;
  let data;
  try {
    data = JSON.parse(await file.text());
  } catch (err) {
    return noScenario(`${file.name} is not JSON: ${err.message}`);
  }
  if (data === null || typeof data !== "object" || Array.isArray(data))
    return noScenario(`${file.name}: a scenario is a JSON object`);
  const select = $("scenario-select");
  let option = select.querySelector("option[value='']");
  if (!option) select.prepend((option = new Option("", "")));
  option.textContent = `(file ${file.name})`;
  select.value = "";
  if (!(Array.isArray(data.path) && data.scenario)) {
    setScenario(data, `file ${file.name}: the service checks it when you press Plan`);
    return;
  }
  setScenario(data.scenario, `plan file ${file.name}`);
  const problem = shapeProblem(data.scenario);
  try {
    if (problem) throw new Error(problem);
    setPlan(data);
  } catch (err) {
    clearPlan();
    redraw();
    addError(
      "scenario-error",
      `${file.name}: not a plan document this page can show (${err.message})`,
      ["scenario-file"],
    );
  }
}

// ---------------------------------------------------------------- planning

function busy(kind, on) {
  $(`${kind}-btn`).disabled = on;
  $(`${kind}-cancel`).disabled = !on;
  $(`${kind}-progress`).hidden = !on;
}

function showProgress(kind, job, what) {
  const bar = $(`${kind}-progress`);
  const p = job.progress;
  if (p && p.total > 0) {
    bar.max = p.total;
    bar.value = p.done;
    $(`${kind}-status`).textContent = `${job.state}: ${p.done} / ${p.total} ${what}`;
  } else {
    bar.removeAttribute("value"); // indeterminate
    $(`${kind}-status`).textContent = `${job.state}…`;
  }
}

async function plan() {
  resetErrors("plan");
  if (!state.scenario) {
    addError("scenario-error", "pick a shipped scenario or load a scenario file first", [
      "scenario-select",
      "scenario-file",
    ]);
    return;
  }
  const body = {
    scenario: state.scenario,
    algorithm: $("algorithm").value,
    seed: numberOrRaw("seed"),
    max_fe: numberOrRaw("max-fe"),
  };
  if (state.features?.init.includes($("init").value)) body.init = $("init").value;
  busy("plan", true);
  $("plan-status").textContent = "submitting…";
  const started = performance.now();
  const scenario = state.scenario;
  try {
    const job = await (await api("POST", "/jobs/plan", body)).json();
    const result = await followJob("plan", job.id, (j) => showProgress("plan", j, "FEs"));
    if (state.scenario !== scenario) return; // the scenario changed meanwhile
    setPlan(result);
    $("plan-status").textContent =
      `done: ${result.evaluations} FEs, ${((performance.now() - started) / 1000).toFixed(1)} s round trip`;
  } catch (err) {
    $("plan-status").textContent =
      err instanceof Cancelled
        ? "planning cancelled: the last plan shown (if any) is unchanged"
        : "";
    if (!(err instanceof Cancelled)) showError("plan", err);
  } finally {
    busy("plan", false);
  }
}

// ---------------------------------------------------------------- start

async function loadFeatures() {
  state.features = await serverFeatures();
  offerFormats(state.features.exportFormats);
  offerFlightInputs(state.features);
  $("init-field").hidden = !state.features.init.length;
}

function init() {
  const key = $("api-key");
  key.value = sessionStorage.getItem("uavplan-api-key") ?? "";
  key.addEventListener("change", async () => {
    sessionStorage.setItem("uavplan-api-key", key.value.trim());
    await loadFeatures();
    if (!state.scenario) loadShippedList();
  });
  clearErrorsOnEdit();
  initOrigin(() => {
    $("export-status").textContent = "";
    if (state.plan) listWaypoints(state, state.features);
  });
  $("scenario-select").addEventListener("change", (e) => selectShipped(e.target.value));
  $("scenario-file").addEventListener("change", (e) => loadFile(e.target.files[0]));
  $("plan-btn").addEventListener("click", plan);
  $("plan-cancel").addEventListener("click", () => cancelJob("plan"));
  $("download-plan").addEventListener("click", () => downloadPlan(state.plan));
  $("export-btn").addEventListener("click", () => exportMission(state, state.features));
  $("export-force").addEventListener("click", () => exportMission(state, state.features, true));
  $("export-keep").addEventListener("click", hideWarning);
  $("export-format").addEventListener("change", hideWarning);
  const flightUi = {
    busy: (on) => (on && (clearFlight(), redraw()), busy("validate", on)), // a new flight: no old
    progress: (job, what) => showProgress("validate", job, what),
    done: setReport,
  };
  $("validate-btn").addEventListener("click", () => validate(state, state.features, flightUi));
  $("validate-cancel").addEventListener("click", () => cancelJob("validate"));
  initMap(state, (x, y, k) => onMapPointer(state, x, y, k));
  initProfile((k) => onProfileSample(state, k));
  redraw();
  loadFeatures(); // meanwhile the scenarios load: the controls it offers are needed only later
  loadShippedList();
}

init();
