// Shared helpers: number formatting with units, SVG building, tables, legends.

export const $ = (id) => document.getElementById(id);
const SVG_NS = "http://www.w3.org/2000/svg";

// Drawing style shared with the PNG plots: radars blue, artillery red, no-fly grey with a dark
// edge; nothing of ours (path, track, markers) is blue or red.
export const COLOURS = {
  path: "#212121",
  control: "#6f7a86",
  track: "#c2185b",
  flightViolation: "#8e24aa",
  planViolation: "#ef6c00",
  radar: "#1565c0",
  artillery: "#c62828",
  noFlyFill: "#9e9e9e",
  noFlyEdge: "#263238",
  corridor: "#00897b",
  terrain: "#8d6e4f",
  clearance: "#ef6c00",
  start: "#2e7d32",
  goal: "#111111",
  ceiling: "#6f7a86",
  cursor: "#00bcd4",
  origin: "#5e35b1",
};

export function fmt(v, digits = 4) {
  if (typeof v !== "number" || !Number.isFinite(v)) return String(v);
  const a = Math.abs(v);
  if (a < 1e-9) return "0"; // float dust, e.g. the foot of a Gaussian hill
  if (a >= 1e7 || a < 1e-3) return v.toExponential(2);
  if (a >= 10 ** digits) return v.toFixed(0);
  return String(parseFloat(v.toPrecision(digits)));
}

/** "5 h 22 min 48 s", "3 min 05 s", "42.5 s". */
export function duration(seconds) {
  if (!(seconds >= 60)) return `${fmt(seconds, 3)} s`;
  const s = Math.round(seconds);
  const h = Math.floor(s / 3600);
  const m = Math.floor((s % 3600) / 60);
  const rest = String(s % 60).padStart(2, "0");
  return h ? `${h} h ${String(m).padStart(2, "0")} min ${rest} s` : `${m} min ${rest} s`;
}

export function niceTicks(lo, hi, count = 6) {
  const span = hi - lo || 1;
  let step = 10 ** Math.floor(Math.log10(span / count));
  const ratio = span / count / step;
  step *= ratio >= 7.5 ? 10 : ratio >= 3.5 ? 5 : ratio >= 1.5 ? 2 : 1;
  const ticks = [];
  for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step)
    ticks.push(+t.toPrecision(12));
  return ticks;
}

export function el(tag, attrs = {}, parent = null, text = null) {
  const node = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (text !== null) node.textContent = text;
  if (parent) parent.append(node);
  return node;
}

export const pointsAttr = (pts) => pts.map(([x, y]) => `${x.toFixed(1)},${y.toFixed(1)}`).join(" ");

/** Table rows: strings, numbers (right-aligned) or nodes; ``head`` makes <th> cells. */
export function row(cells, className, head = false, title = "") {
  const tr = document.createElement("tr");
  if (className) tr.className = className;
  if (title) tr.title = title;
  for (const cell of cells) {
    const td = document.createElement(head ? "th" : "td");
    if (cell instanceof Node) td.append(cell);
    else td.textContent = cell;
    if (typeof cell === "string" && /^[-+0-9.e]+( \S+)?$/.test(cell)) td.className = "num";
    tr.append(td);
  }
  return tr;
}

export function fillTable(id, rows, head = null) {
  const table = $(id);
  if (head) (table.tHead ?? table.createTHead()).replaceChildren(row(head, "", true));
  table.tBodies[0].replaceChildren(...rows);
}

export function legend(id, items) {
  $(id).replaceChildren(
    ...items.map(([label, colour, style]) => {
      const span = document.createElement("span");
      span.textContent = label;
      span.style.setProperty("--swatch", colour);
      if (style) span.className = style;
      return span;
    }),
  );
}

/** Axes with ticks and a label each; ``f`` holds the margins ``m`` and the plot size pw x ph. */
export function drawAxes(svg, f, xTicks, yTicks, X, Y, xLabel, yLabel) {
  const g = el("g", { class: "axis" }, svg);
  const bottom = f.m.top + f.ph;
  for (const t of xTicks) {
    el("line", { x1: X(t), x2: X(t), y1: bottom, y2: bottom + 4 }, g);
    el("text", { x: X(t), y: bottom + 15, "text-anchor": "middle" }, g, fmt(t));
  }
  for (const t of yTicks) {
    el("line", { x1: f.m.left - 4, x2: f.m.left, y1: Y(t), y2: Y(t) }, g);
    el("text", { x: f.m.left - 6, y: Y(t) + 4, "text-anchor": "end" }, g, fmt(t));
  }
  el("text", { x: f.m.left + f.pw / 2, y: bottom + 29, "text-anchor": "middle" }, g, xLabel);
  const mid = f.m.top + f.ph / 2;
  el(
    "text",
    { x: 11, y: mid, transform: `rotate(-90 11 ${mid})`, "text-anchor": "middle" },
    g,
    yLabel,
  );
}

/** A numbered marker: a ring (flight) or a diamond (plan) with its number beside it. */
export function marker(parent, cx, cy, label, colour, shape, title) {
  const g = el("g", { class: `marker ${shape}` }, parent);
  if (shape.startsWith("diamond"))
    el(
      "path",
      {
        d: `M${cx} ${cy - 8}l8 8l-8 8l-8 -8z`,
        fill: "#fff",
        "fill-opacity": 0.6,
        stroke: colour,
        "stroke-width": 2.5,
      },
      g,
    );
  else el("circle", { cx, cy, r: 7, fill: "none", stroke: colour, "stroke-width": 2.5 }, g);
  // neighbours are numbered in order: odd numbers label above, even below, so close ones stay apart
  const below = Number(label.slice(1)) % 2 === 0;
  const width = (parent.ownerSVGElement ?? parent).viewBox.baseVal.width;
  const left = cx > width - 50; // near the right edge: the number on the left, not cut off
  const at = { x: left ? cx - 9 : cx + 9, y: below ? cy + 18 : cy - 9, class: "label" };
  if (left) at["text-anchor"] = "end";
  at.style = `fill: ${colour}`;
  el("text", at, g, label);
  el("title", {}, g, title);
  return g;
}

/** The index of the ``path`` sample nearest to (x, y), searched within [i0, i1]. */
export function nearestSample(path, x, y, i0 = 0, i1 = path.length - 1) {
  let best = i0;
  let bestD = Infinity;
  for (let k = Math.max(0, i0); k <= Math.min(path.length - 1, i1); k++) {
    const d = Math.hypot(path[k][0] - x, path[k][1] - y);
    if (d < bestD) [best, bestD] = [k, d];
  }
  return best;
}

export function cumulative(points) {
  const s = [0];
  for (let k = 1; k < points.length; k++)
    s.push(s[k - 1] + Math.hypot(points[k][0] - points[k - 1][0], points[k][1] - points[k - 1][1]));
  return s;
}
