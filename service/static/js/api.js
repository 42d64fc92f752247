// The service: requests with the API key, jobs, which optional inputs it knows, and its
// errors shown next to the fields they name.

import { $ } from "./util.js";

const POLL_MS = { plan: 250, validate: 500 };
export const jobs = { plan: null, validate: null };

export class ApiError extends Error {
  constructor(status, detail, message) {
    super(message);
    this.status = status;
    this.detail = detail;
  }
}

/** A job the user cancelled: reported as a note, not as an error. */
export class Cancelled extends Error {}

function requestHeaders(hasBody) {
  const headers = {};
  if (hasBody) headers["Content-Type"] = "application/json";
  const key = $("api-key").value.trim();
  if (key) headers.Authorization = `Bearer ${key}`;
  return headers;
}

export async function api(method, path, body) {
  let response;
  try {
    response = await fetch(path, {
      method,
      headers: requestHeaders(body !== undefined),
      body: body === undefined ? undefined : JSON.stringify(body),
    });
  } catch (err) {
    throw new ApiError(0, null, `cannot reach the service (${err.message})`);
  }
  if (response.ok) return response;
  let detail = null;
  try {
    detail = (await response.json()).detail;
  } catch {
    // not JSON: the status line says it all
  }
  let text = typeof detail === "string" ? detail : `${response.status} ${response.statusText}`;
  const retry = response.headers.get("Retry-After");
  if (retry) text += ` (try again in ${retry} s)`;
  throw new ApiError(response.status, detail, text);
}

export const getJSON = async (path) => (await api("GET", path)).json();
export const postJSON = async (path, body) => (await api("POST", path, body)).json();
const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

/** Poll a job until it ends; returns its result, throws on failure or cancellation. */
export async function followJob(kind, id, onProgress) {
  jobs[kind] = id;
  try {
    for (;;) {
      const job = await getJSON(`/jobs/${id}`);
      if (job.state === "done") return job.result;
      if (job.state === "failed")
        throw new ApiError(0, null, `the ${kind} job failed: ${job.error}`);
      if (job.state === "cancelled") throw new Cancelled(`${kind} cancelled`);
      onProgress(job);
      await sleep(POLL_MS[kind]);
    }
  } finally {
    jobs[kind] = null;
  }
}

export async function cancelJob(kind) {
  const id = jobs[kind];
  if (id) await api("DELETE", `/jobs/${id}`).catch(() => {}); // the poll loop reports the outcome
}

/** The optional inputs this server knows, read from its OpenAPI document: the page offers a
 * control only when the service accepts it. */
export async function serverFeatures() {
  const none = {
    init: [],
    exportFormats: ["wpl", "plan"],
    force: false,
    geodetic: false,
    wind: false,
    mission: false,
  };
  try {
    const doc = await getJSON("/openapi.json");
    const schemas = doc.components?.schemas ?? {};
    const exp = schemas.ExportRequest?.properties ?? {};
    const val = schemas.ValidateRequest?.properties ?? {};
    const plan = schemas.PlanRequest?.properties ?? {};
    const formats = exp.format?.enum ?? exp.format?.anyOf?.flatMap((a) => a.enum ?? []);
    return {
      exportFormats: formats?.length ? formats : none.exportFormats,
      force: "force" in exp,
      geodetic: "/geodetic" in (doc.paths ?? {}),
      wind: "wind_from_deg" in val && "wind_speed_ms" in val,
      turbulence: "turbulence" in val,
      mission: "mission" in val,
      init: plan.init?.enum ?? [],
    };
  } catch {
    return none;
  }
}

// ---------------------------------------------------------------- errors next to their fields

const ORIGIN = {
  box: "origin-error",
  inputs: ["origin-lat", "origin-lon", "origin-alt"],
  sub: "origin",
};
const SCENARIO = { box: "scenario-error", inputs: ["scenario-select", "scenario-file"] };

// Top-level body field -> the box that shows its message and the inputs to mark.
export const FIELDS = {
  load: { "": SCENARIO },
  plan: {
    scenario: SCENARIO,
    algorithm: { box: "algorithm-error", inputs: ["algorithm"] },
    init: { box: "init-error", inputs: ["init"] },
    seed: { box: "seed-error", inputs: ["seed"] },
    max_fe: { box: "max-fe-error", inputs: ["max-fe"] },
    "": { box: "plan-error", inputs: [] },
  },
  export: {
    origin: ORIGIN,
    format: { box: "format-error", inputs: ["export-format"] },
    "": { box: "export-error", inputs: [] },
  },
  validate: {
    origin: ORIGIN,
    aircraft: { box: "aircraft-error", inputs: ["aircraft"] },
    wind_from_deg: { box: "wind-error", inputs: ["wind-from"] },
    wind_speed_ms: { box: "wind-error", inputs: ["wind-speed"] },
    turbulence: { box: "wind-error", inputs: ["turbulence"] },
    "": { box: "validate-error", inputs: [] },
  },
};

const ALL_FIELDS = () => [
  ...new Set(Object.values(FIELDS).flatMap((form) => Object.values(form))),
  { box: "api-key-error", inputs: ["api-key"] },
];

export function clearBox(field) {
  $(field.box).textContent = "";
  for (const id of field.inputs) $(id).classList.remove("invalid");
}

export function resetErrors(form) {
  for (const field of [
    ...Object.values(FIELDS[form]),
    { box: "api-key-error", inputs: ["api-key"] },
  ])
    clearBox(field);
}

/** Editing a field takes away the message about it: it no longer describes what is typed. */
export function clearErrorsOnEdit() {
  for (const field of ALL_FIELDS())
    for (const id of field.inputs)
      for (const kind of ["input", "change"]) $(id).addEventListener(kind, () => clearBox(field));
}

export function addError(box, text, inputs = []) {
  const node = $(box);
  node.textContent = node.textContent ? `${node.textContent}\n${text}` : text;
  for (const id of inputs) $(id).classList.add("invalid");
}

/** Show a failed request's message next to the field it names (422), else in the form's box;
 * every entry of a 422 is shown, each under its own field. */
export function showError(form, err) {
  const fields = FIELDS[form];
  if (!(err instanceof ApiError)) err = new ApiError(0, null, `unexpected: ${err.message}`);
  if (err.status === 401) {
    addError("api-key-error", err.message, ["api-key"]);
    addError(fields[""].box, "the service wants an API key (field at the top)");
    return;
  }
  if (err.status === 413 && fields.scenario) {
    addError(fields.scenario.box, err.message, fields.scenario.inputs); // the scenario is the bulk
    return;
  }
  if (err.status !== 422 || !Array.isArray(err.detail)) {
    addError(fields[""].box, err.message);
    return;
  }
  for (const e of err.detail) {
    const loc = e.loc[0] === "body" ? e.loc.slice(1) : e.loc;
    const field = fields[loc[0]] ?? fields[""];
    const where = loc.join(".");
    const inputs = field.sub && loc[1] ? [`${field.sub}-${loc[1]}`] : field.inputs;
    addError(
      field.box,
      where ? `${where}: ${e.msg}` : e.msg,
      inputs.filter((id) => $(id)),
    );
  }
}

/** What the user typed, as a number when it is one; otherwise as typed, for the service to name. */
export function numberOrRaw(id) {
  const text = $(id).value.trim();
  const value = Number(text);
  return text !== "" && Number.isFinite(value) ? value : text;
}
