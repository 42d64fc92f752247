"""The service under a flood and under memory bursts, against a live server it starts.

    python benchmarks/service_resilience.py [--clients 32] [--grids 40] [--settle-s 10]

Prints: the status codes of a --clients flood of POST /plan (each client sends --per-client
plans back to back) with the median and p95 latency of the accepted (200) ones; then the
resident memory (RSS) of the server process and of each worker before, at the peak of and
--settle-s after a burst of --grids distinct grid scenarios (each a body of about 0.9 MB),
and of --big concurrent 4-million-cell peaks scenarios, beside the bound the README states:
server <= its idle RSS + UAVPLAN_SCENARIO_CACHE_BYTES + 64 MiB, each worker <= its idle RSS
+ UAVPLAN_TERRAIN_CACHE_BYTES + 64 MiB (the 64 MiB: allocator slack and a request or task
being parsed at the end).
"""

from __future__ import annotations

import argparse
import os
import socket
import statistics
import subprocess
import sys
import threading
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from pathlib import Path

import httpx
import psutil

ROOT = Path(__file__).resolve().parents[1]
MIB = 1 << 20
SLACK = 64 * MIB


@contextmanager
def local_server(**settings):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {**os.environ, **{f"UAVPLAN_{k.upper()}": str(v) for k, v in settings.items()}}
    cmd = [sys.executable, "-m", "uavplan", "serve", "--port", str(port)]
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 120
        while True:
            try:
                if httpx.get(url + "/health", timeout=1).json()["status"] == "ok":
                    break
            except (httpx.HTTPError, ValueError):
                pass
            if time.monotonic() > deadline or proc.poll() is not None:
                raise SystemExit("server did not start")
            time.sleep(0.2)
        yield url, proc
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def flood(url: str, scenario: dict, clients: int, per_client: int) -> None:
    body = {"scenario": scenario, "max_fe": 20000}
    latencies, codes = [], Counter()
    lock = threading.Lock()

    def client(seed: int) -> None:
        with httpx.Client(base_url=url, timeout=300) as c:
            for i in range(per_client):
                t0 = time.perf_counter()
                r = c.post("/plan", json={**body, "seed": seed * per_client + i})
                elapsed = time.perf_counter() - t0
                with lock:
                    codes[r.status_code] += 1
                    if r.status_code == 200:
                        latencies.append(elapsed)
                if r.status_code == 429:
                    time.sleep(float(r.headers.get("Retry-After", "1")))

    t0 = time.perf_counter()
    with ThreadPoolExecutor(clients) as ex:
        list(ex.map(client, range(clients)))
    wall = time.perf_counter() - t0
    fives = sum(n for code, n in codes.items() if code >= 500)
    q = statistics.quantiles(latencies, n=20) if len(latencies) > 1 else [float("nan")] * 19
    print(
        f"flood: {clients} clients x {per_client} POST /plan at 20000 FEs in {wall:.1f} s: "
        f"codes {dict(sorted(codes.items()))}, 5xx {fives}; accepted latency median "
        f"{statistics.median(latencies):.3f} s, p95 {q[18]:.3f} s, max {max(latencies):.3f} s"
    )


def rss(proc: subprocess.Popen) -> dict[str, int]:
    server = psutil.Process(proc.pid)
    out = {"server": server.memory_info().rss}
    workers = [p for p in server.children() if "spawn_main" in " ".join(p.cmdline())]
    for i, p in enumerate(sorted(workers, key=lambda p: p.pid)):
        out[f"worker{i}"] = p.memory_info().rss
    return out


def grid_scenario(base: dict, k: int, side: int = 300) -> dict:
    """A distinct grid terrain over the base scenario's bounds (about 0.9 MB of JSON)."""
    (x0, x1), (y0, y1) = base["bounds"]["x"], base["bounds"]["y"]
    cell = max(x1 - x0, y1 - y0) / side
    top = base["bounds"]["z"][1]
    heights = [
        [round(0.05 * top * (((i * 7 + j * 13 + k) % 97) / 97), 4) for i in range(side)]
        for j in range(side)
    ]
    terrain = {"type": "grid", "origin": [x0, y0], "cell": cell, "heights": heights}
    path = {**base["path"], "samples": 100}
    return {**base, "name": f"grid-{k}", "terrain": terrain, "path": path}


def big_peaks_scenario(base: dict, k: int) -> dict:
    """4 million cells of peaks terrain (2000 x 2000), distinct per k."""
    (x0, x1), (y0, y1) = base["bounds"]["x"], base["bounds"]["y"]
    cell = max(x1 - x0, y1 - y0) / 2000
    peaks = [{**p, "height": p["height"] * (1 + k / 1000)} for p in base["terrain"]["peaks"][:4]]
    terrain = {"type": "peaks", "cell": cell, "peaks": peaks}
    return {**base, "name": f"big-{k}", "terrain": terrain, "bounds": {**base["bounds"]}}


def burst(url, proc, label, bodies, concurrency, settle_s, idle, settings) -> None:
    peak = dict(idle)
    stop = threading.Event()

    def watch():
        while not stop.wait(0.1):
            for name, value in rss(proc).items():
                peak[name] = max(peak.get(name, 0), value)

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()

    refused = []

    def send(body):
        r = httpx.post(url + "/plan", json=body, timeout=300)
        if r.status_code != 200:
            refused.append(r.text[:300])
        return r.status_code

    with ThreadPoolExecutor(concurrency) as ex:
        codes = Counter(ex.map(send, bodies))
    stop.set()
    watcher.join()
    time.sleep(settle_s)
    after = rss(proc)
    print(f"{label}: codes {dict(codes)}" + (f"; first refusal: {refused[0]}" if refused else ""))
    for name in sorted(after):
        budget = settings["scenario_cache_bytes" if name == "server" else "terrain_cache_bytes"]
        bound = idle.get(name, 0) + budget + SLACK
        verdict = "within" if after[name] <= bound else "OVER"
        print(
            f"  {name}: idle {idle.get(name, 0) / MIB:.0f} MiB, peak {peak[name] / MIB:.0f} MiB, "
            f"{settle_s:g} s after {after[name] / MIB:.0f} MiB ({verdict} the bound "
            f"{bound / MIB:.0f} MiB)"
        )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--clients", type=int, default=32)
    p.add_argument("--per-client", type=int, default=3)
    p.add_argument("--grids", type=int, default=40)
    p.add_argument("--big", type=int, default=16)
    p.add_argument("--settle-s", type=float, default=10.0)
    args = p.parse_args()
    settings = {
        "workers": 2,
        "queue_size": 8,
        "scenario_cache_bytes": 64 * MIB,
        "terrain_cache_bytes": 96 * MIB,
    }
    print(f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f} at start")
    with local_server(**settings) as (url, proc):
        base = httpx.get(url + "/scenarios/paper-table3").json()
        flood(url, base, args.clients, args.per_client)
        idle = rss(proc)
        grids = [{"scenario": grid_scenario(base, k)} for k in range(args.grids)]
        burst(url, proc, f"{args.grids} grid scenarios", grids, 8, args.settle_s, idle, settings)
        bigs = [{"scenario": big_peaks_scenario(base, k)} for k in range(args.big)]
        burst(url, proc, f"{args.big} 4M-cell scenarios", bigs, 16, args.settle_s, idle, settings)


if __name__ == "__main__":
    main()
