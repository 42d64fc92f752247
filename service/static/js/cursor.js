// The shared cursor: a path sample picked on the map or the profile is marked on both, and the
// readout gives its position, height above the terrain and (when the server offers
// POST /geodetic) its latitude and longitude.

import { postJSON } from "./api.js";
import { origin } from "./downloads.js";
import { mapCursor } from "./map.js";
import { profileCursor } from "./profile.js";
import { terrainLookup } from "./terrain.js";
import { $, fmt } from "./util.js";

let geoBusy = false;
let geoNext = null;

async function showLatLon(state, x, y) {
  geoNext = [x, y];
  if (geoBusy || !state.features?.geodetic) return;
  geoBusy = true;
  try {
    while (geoNext) {
      const point = geoNext;
      geoNext = null;
      const sc = state.scenario;
      const answer = await postJSON("/geodetic", {
        origin: origin(),
        unit: sc.unit,
        bounds: sc.bounds,
        points: [point],
      });
      const [lat, lon] = answer.points[0];
      $("cursor-latlon").textContent = `${lat.toFixed(6)}° ${lon.toFixed(6)}°`;
    }
  } catch {
    $("cursor-latlon").textContent = ""; // an origin being typed: no position until it is valid
  } finally {
    geoBusy = false;
  }
}

function setCursor(state, k) {
  state.cursor = k;
  mapCursor(state, k);
  profileCursor(state, k);
}

export function onMapPointer(state, x, y, k) {
  if (x === null) {
    $("cursor-readout").textContent = "";
    $("cursor-latlon").textContent = "";
    return setCursor(state, null);
  }
  const sc = state.scenario;
  const ground = terrainLookup(sc)(x, y);
  let text = `x ${fmt(x)}, y ${fmt(y)} ${sc.unit}, terrain ${fmt(ground)} ${sc.unit}`;
  if (k !== null) text += ` · ${sampleText(state, k)}`;
  $("cursor-readout").textContent = text;
  setCursor(state, k);
  showLatLon(state, x, y);
}

function sampleText(state, k) {
  const p = state.plan.path[k];
  const sc = state.scenario;
  const above = p[2] - terrainLookup(sc)(p[0], p[1]);
  return `path sample ${k}: z ${fmt(p[2])} ${sc.unit}, ${fmt(above)} ${sc.unit} above the terrain`;
}

export function onProfileSample(state, k) {
  setCursor(state, k);
  $("cursor-readout").textContent = k === null ? "" : sampleText(state, k);
  if (k !== null) showLatLon(state, state.plan.path[k][0], state.plan.path[k][1]);
}
