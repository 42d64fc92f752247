// The terrain: the planner's lookup (for the profile), and a smooth surface, shaded image,
// colour ramp and contour lines (for the map).

const clampIndex = (v, n) => Math.min(n - 1, Math.max(0, Math.floor(v)));

function peaksHeight(peaks, x, y) {
  let h = 0;
  for (const p of peaks) {
    const dx = (x - p.x) / p.sx;
    const dy = (y - p.y) / p.sy;
    h += p.height * Math.exp(-dx * dx - dy * dy);
  }
  return h;
}

/** The planner's terrain lookup (planner/terrain.py): a point takes its cell's height; peaks are
 * rasterised at the cell centres over the bounds; beyond the matrix, the nearest edge cell. */
export function terrainLookup(sc) {
  const t = sc.terrain;
  if (t.type === "grid") {
    const rows = t.heights;
    const ny = rows.length;
    const nx = rows[0].length;
    return (x, y) =>
      rows[clampIndex((y - t.origin[1]) / t.cell, ny)][clampIndex((x - t.origin[0]) / t.cell, nx)];
  }
  const [x0, x1] = sc.bounds.x;
  const [y0, y1] = sc.bounds.y;
  const nx = Math.max(1, Math.ceil((x1 - x0) / t.cell));
  const ny = Math.max(1, Math.ceil((y1 - y0) / t.cell));
  const peaks = t.peaks ?? [];
  return (x, y) =>
    peaksHeight(
      peaks,
      x0 + (clampIndex((x - x0) / t.cell, nx) + 0.5) * t.cell,
      y0 + (clampIndex((y - y0) / t.cell, ny) + 0.5) * t.cell,
    );
}

/** For shading and contours, a smooth surface (cell steps would alias on the coarse display
 * grid): the continuous hills, or the grid's cell centres interpolated bilinearly. */
function smoothTerrain(sc) {
  const t = sc.terrain;
  if (t.type === "peaks") return (x, y) => peaksHeight(t.peaks ?? [], x, y);
  const rows = t.heights;
  const ny = rows.length;
  const nx = rows[0].length;
  const split = (v, n) => {
    const i = Math.min(n - 1, Math.max(0, Math.floor(v)));
    return [i, Math.min(n - 1, i + 1), Math.min(1, Math.max(0, v - i))];
  };
  return (x, y) => {
    const [i0, i1, fx] = split((x - t.origin[0]) / t.cell - 0.5, nx);
    const [j0, j1, fy] = split((y - t.origin[1]) / t.cell - 0.5, ny);
    const south = rows[j0][i0] * (1 - fx) + rows[j0][i1] * fx;
    const north = rows[j1][i0] * (1 - fx) + rows[j1][i1] * fx;
    return south * (1 - fy) + north * fy;
  };
}

/** Heights at the corners of a coarse grid over the bounds; row 0 is the south edge. */
export function sampleTerrain(sc, columns = 220) {
  const lookup = smoothTerrain(sc);
  const [x0, x1] = sc.bounds.x;
  const [y0, y1] = sc.bounds.y;
  const nx = columns;
  const ny = Math.max(2, Math.round((columns * (y1 - y0)) / (x1 - x0)));
  const h = new Float64Array((nx + 1) * (ny + 1));
  let lo = Infinity;
  let hi = -Infinity;
  for (let j = 0; j <= ny; j++) {
    for (let i = 0; i <= nx; i++) {
      const v = lookup(x0 + ((x1 - x0) * i) / nx, y0 + ((y1 - y0) * j) / ny);
      h[j * (nx + 1) + i] = v;
      lo = Math.min(lo, v);
      hi = Math.max(hi, v);
    }
  }
  return { h, nx, ny, lo, hi, x0, y0, dx: (x1 - x0) / nx, dy: (y1 - y0) / ny };
}

const RAMP = [
  [0, [214, 232, 200]],
  [0.3, [190, 212, 158]],
  [0.55, [222, 205, 150]],
  [0.8, [181, 146, 104]],
  [1, [236, 230, 222]],
];

/** The ramp as CSS gradient stops, for the colour scale beside the map. */
export const RAMP_CSS = RAMP.map(([t, c]) => `rgb(${c.join(",")}) ${100 * t}%`).join(", ");

function rampColour(t) {
  for (let k = 1; k < RAMP.length; k++) {
    const [t1, c1] = RAMP[k];
    if (t <= t1) {
      const [t0, c0] = RAMP[k - 1];
      const f = (t - t0) / (t1 - t0 || 1);
      return c0.map((c, n) => c + f * (c1[n] - c));
    }
  }
  return RAMP[RAMP.length - 1][1];
}

/** Hypsometric colours with a hill shade lit from the north-west, as a PNG data URL. */
export function terrainImage(grid) {
  const { h, nx, ny, lo, hi, dx, dy } = grid;
  const relief = hi - lo || 1;
  const exaggerate = (0.15 * nx * dx) / relief; // slopes readable whatever the units
  const canvas = document.createElement("canvas");
  canvas.width = nx + 1;
  canvas.height = ny + 1;
  const ctx = canvas.getContext("2d");
  const image = ctx.createImageData(nx + 1, ny + 1);
  const at = (i, j) => h[Math.min(ny, Math.max(0, j)) * (nx + 1) + Math.min(nx, Math.max(0, i))];
  const light = [-0.5, 0.5, 0.707]; // unit vector from the north-west, 45 degrees up
  for (let j = 0; j <= ny; j++) {
    for (let i = 0; i <= nx; i++) {
      const sx = ((at(i + 1, j) - at(i - 1, j)) / (2 * dx)) * exaggerate;
      const sy = ((at(i, j + 1) - at(i, j - 1)) / (2 * dy)) * exaggerate;
      const shade = (-sx * light[0] - sy * light[1] + light[2]) / Math.hypot(sx, sy, 1);
      const c = rampColour((at(i, j) - lo) / relief);
      const k = 4 * ((ny - j) * (nx + 1) + i); // image rows run north to south
      const lit = Math.min(1.15, Math.max(0.7, 1 + 0.6 * (shade - light[2])));
      for (let n = 0; n < 3; n++) image.data[k + n] = Math.min(255, c[n] * lit);
      image.data[k + 3] = 255;
    }
  }
  ctx.putImageData(image, 0, 0);
  return canvas.toDataURL("image/png");
}

// Marching squares: for each corner code, the cell edges a contour joins (0 S, 1 E, 2 N, 3 W).
const CASES = [
  [],
  [[3, 0]],
  [[0, 1]],
  [[3, 1]],
  [[1, 2]],
  [
    [3, 0],
    [1, 2],
  ],
  [[0, 2]],
  [[3, 2]],
  [[2, 3]],
  [[2, 0]],
  [
    [0, 1],
    [2, 3],
  ],
  [[2, 1]],
  [[1, 3]],
  [[1, 0]],
  [[0, 3]],
  [],
];

/** Contour segments at ``level`` in scenario coordinates: a flat [xa, ya, xb, yb, ...] array. */
export function contourSegments(grid, level) {
  const { h, nx, ny, dx, dy, x0, y0 } = grid;
  const out = [];
  const at = (i, j) => h[j * (nx + 1) + i];
  for (let j = 0; j < ny; j++) {
    for (let i = 0; i < nx; i++) {
      const a = at(i, j);
      const b = at(i + 1, j);
      const c = at(i + 1, j + 1);
      const d = at(i, j + 1);
      const code = (a > level) | ((b > level) << 1) | ((c > level) << 2) | ((d > level) << 3);
      if (code === 0 || code === 15) continue;
      const f = (p, q) => (level - p) / (q - p);
      const edge = [
        () => [i + f(a, b), j],
        () => [i + 1, j + f(b, c)],
        () => [i + f(d, c), j + 1],
        () => [i, j + f(a, d)],
      ];
      for (const [e1, e2] of CASES[code]) {
        const [u1, v1] = edge[e1]();
        const [u2, v2] = edge[e2]();
        out.push(x0 + u1 * dx, y0 + v1 * dy, x0 + u2 * dx, y0 + v2 * dy);
      }
    }
  }
  return out;
}
