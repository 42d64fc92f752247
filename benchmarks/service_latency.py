"""Latency of one POST /plan and throughput with concurrent clients, against a live server.

    python benchmarks/service_latency.py   # starts its own `uavplan serve` (uavplan installed)
    python benchmarks/service_latency.py --url http://host:8000 [--api-key KEY]

Prints the median and spread of single-request latency at --max-fe FEs (one client, sequential
requests), then plans per second with --clients concurrent clients.
"""

from __future__ import annotations

import argparse
import os
import socket
import statistics
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[1]


@contextmanager
def local_server(workers: int, queue_size: int):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {**os.environ, "UAVPLAN_WORKERS": str(workers), "UAVPLAN_QUEUE_SIZE": str(queue_size)}
    cmd = [sys.executable, "-m", "uavplan", "serve", "--port", str(port)]
    proc = subprocess.Popen(
        cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                if httpx.get(url + "/health", timeout=1).status_code == 200:
                    break
            except httpx.HTTPError:
                if time.monotonic() > deadline or proc.poll() is not None:
                    raise SystemExit("server did not start") from None
                time.sleep(0.1)
        yield url
    finally:
        proc.terminate()
        proc.wait(timeout=20)


def plan_once(client: httpx.Client, body: dict) -> float:
    t0 = time.perf_counter()
    r = client.post("/plan", json=body)
    elapsed = time.perf_counter() - t0
    r.raise_for_status()
    return elapsed


def measure(url: str, args) -> None:
    headers = {"Authorization": f"Bearer {args.api_key}"} if args.api_key else {}
    with httpx.Client(base_url=url, headers=headers, timeout=300) as client:
        scenario = client.get(f"/scenarios/{args.scenario}").json()
        body = {"scenario": scenario, "max_fe": args.max_fe}
        for seed in range(2 * args.clients):  # warm every worker
            plan_once(client, {**body, "seed": seed, "max_fe": 2000})
        tiny = [plan_once(client, {**body, "seed": s, "max_fe": 100}) for s in range(args.repeats)]
        print(
            f"fixed cost, POST /plan at 100 FEs (planning ~2 ms): median "
            f"{statistics.median(tiny) * 1000:.1f} ms"
        )
        latencies = [plan_once(client, {**body, "seed": s}) for s in range(args.repeats)]
        q = statistics.quantiles(latencies, n=10)
        print(
            f"latency, 1 client, POST /plan at {args.max_fe} FEs, {args.repeats} requests: "
            f"median {statistics.median(latencies):.3f} s, p10 {q[0]:.3f} s, p90 {q[-1]:.3f} s"
        )

        n = args.clients * args.per_client
        with ThreadPoolExecutor(args.clients) as ex:
            t0 = time.perf_counter()
            times = list(ex.map(lambda s: plan_once(client, {**body, "seed": s}), range(n)))
            wall = time.perf_counter() - t0
        print(
            f"throughput, {args.clients} concurrent clients, {n} plans at {args.max_fe} FEs: "
            f"{n / wall:.2f} plans/s ({wall:.2f} s wall), per-request median "
            f"{statistics.median(times):.3f} s, max {max(times):.3f} s"
        )
        print(f"server: {client.get('/health').json()}")


def planner_alone(args) -> None:
    """The same plans in this process, no HTTP: what the service adds is the difference."""
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")  # as in the service's workers; before numpy loads
    from uavplan.planner.planning import make_plan
    from uavplan.planner.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    make_plan(scenario, max_fe=2000)
    times = []
    for seed in range(args.repeats):
        t0 = time.perf_counter()
        make_plan(scenario, seed=seed, max_fe=args.max_fe)
        times.append(time.perf_counter() - t0)
    print(f"planner alone, in process, {args.max_fe} FEs: median {statistics.median(times):.3f} s")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--url", help="an already running server (default: start one)")
    p.add_argument("--api-key")
    p.add_argument("--scenario", default="paper-table3")
    p.add_argument("--max-fe", type=int, default=20000)
    p.add_argument("--repeats", type=int, default=10)
    p.add_argument("--clients", type=int, default=8)
    p.add_argument("--per-client", type=int, default=3)
    p.add_argument("--workers", type=int, default=2, help="for the server started here")
    args = p.parse_args()
    print(f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f} at start")
    if not args.url:
        planner_alone(args)
    if args.url:
        measure(args.url, args)
    else:
        with local_server(args.workers, queue_size=args.clients) as url:
            measure(url, args)


if __name__ == "__main__":
    main()
