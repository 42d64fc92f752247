// Distances along the planned path: the terrain under it, and where flown points fall on it.

/** The terrain under the path, at steps fine enough to show its cells. */
export function terrainAlong(path, lookup, total) {
  const step = total / 800 || 1;
  const out = [];
  let s = 0;
  for (let k = 1; k < path.length; k++) {
    const [xa, ya] = path[k - 1];
    const [xb, yb] = path[k];
    const len = Math.hypot(xb - xa, yb - ya);
    const n = Math.max(1, Math.ceil(len / step));
    for (let i = 0; i < n; i++) {
      const u = i / n;
      out.push([s + u * len, lookup(xa + u * (xb - xa), ya + u * (yb - ya))]);
    }
    s += len;
  }
  const [xe, ye] = path[path.length - 1];
  out.push([s, lookup(xe, ye)]);
  return out;
}

/** The point of segment j of ``path`` nearest (x, y): [its distance, x, y, share t, length]. */
function nearestOnSegment(path, j, x, y) {
  const [xa, ya] = path[j];
  const [xb, yb] = path[j + 1];
  const sx = xb - xa;
  const sy = yb - ya;
  const len2 = sx * sx + sy * sy;
  const t = len2 > 0 ? Math.min(1, Math.max(0, ((x - xa) * sx + (y - ya) * sy) / len2)) : 0;
  const [px, py] = [xa + t * sx, ya + t * sy];
  return [Math.hypot(px - x, py - y), px, py, t, Math.sqrt(len2)];
}

function projectOnSegment(path, dist, j, x, y) {
  const [d, , , t, len] = nearestOnSegment(path, j, x, y);
  return [d, dist[j] + t * len];
}

/** The point of the polyline ``path`` nearest (x, y) (its first point if it has one only). */
export function nearestOnPolyline(path, x, y) {
  let best = [Infinity, ...path[0]];
  for (let j = 0; j + 1 < path.length; j++) {
    const hit = nearestOnSegment(path, j, x, y);
    if (hit[0] < best[0]) best = hit;
  }
  return [best[1], best[2]];
}

/** Each flown (x, y) as a distance along the planned path: the nearest point of the path,
 * searched a few segments around the previous match so that a path passing near itself does
 * not make the track jump; the whole path when the track strays from that window. */
export function alongPath(path, dist, points) {
  const out = [];
  let j0 = 0;
  for (const [x, y] of points) {
    let best = [Infinity, 0, j0];
    const lo = Math.max(0, j0 - 3);
    const hi = Math.min(path.length - 2, j0 + 12);
    for (let j = lo; j <= hi; j++) {
      const [d, s] = projectOnSegment(path, dist, j, x, y);
      if (d < best[0]) best = [d, s, j];
    }
    const local = best;
    for (let j = 0; j < path.length - 1 && local[0] > 0; j++) {
      const [d, s] = projectOnSegment(path, dist, j, x, y);
      if (d < best[0] / 3) best = [d, s, j];
    }
    j0 = best[2];
    out.push(best[1]);
  }
  return out;
}
