"""The mission view in headless Chromium: page load, drawing time per shipped scenario, and the
round trip of a plan job as the page sees it.

    python benchmarks/ui_page.py [--max-fe 2000] [--repeat 5]

Needs /usr/bin/chromium and /usr/bin/chromedriver (Debian's chromium, chromium-driver)."""

from __future__ import annotations

import argparse
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import httpx
from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support.select import Select
from selenium.webdriver.support.ui import WebDriverWait

ROOT = Path(__file__).resolve().parents[1]

ARGS = (
    "--headless --no-sandbox --disable-gpu --disable-dev-shm-usage --disable-background-networking"
    " --disable-component-update --disable-sync --no-first-run --disable-quic"
    " --window-size=1500,1300"
)


@contextmanager
def local_server():
    """`uavplan serve` on a free port, until /health answers; stopped afterwards."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    cmd = [sys.executable, "-m", "uavplan", "serve", "--port", str(port)]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    try:
        for _ in range(600):
            try:
                if httpx.get(url + "/health", timeout=1).status_code == 200:
                    break
            except httpx.HTTPError:
                time.sleep(0.1)
        yield url
    finally:
        proc.terminate()
        proc.wait(timeout=20)


def chrome(profile: str) -> webdriver.Chrome:
    os.environ["SE_OFFLINE"] = "true"
    options = Options()
    options.binary_location = "/usr/bin/chromium"
    for arg in [*ARGS.split(), f"--user-data-dir={profile}"]:
        options.add_argument(arg)
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)


def draw_ms(driver, repeat: int) -> list[float]:
    script = (
        "const t = performance.now(); window.uavplanPage.redraw(); return performance.now() - t;"
    )
    return [driver.execute_script(script) for _ in range(repeat)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-fe", type=int, default=2000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp, local_server() as url:
        driver = chrome(str(Path(tmp) / "profile"))
        wait = WebDriverWait(driver, 120, poll_frequency=0.02)
        try:
            for when in ("fresh server", "again"):  # the first pays the server's warm-up
                t0 = time.perf_counter()
                driver.get(url + "/")
                wait.until(lambda d: d.execute_script("return !!window.uavplan.scenario"))
                ms = 1000 * (time.perf_counter() - t0)
                print(f"page load to first scenario drawn ({when}): {ms:.0f} ms")
            names = [o.get_attribute("value") for o in driver.find_elements(By.TAG_NAME, "option")]
            for name in [n for n in names if n in ("paper-table3", "valley")]:
                Select(driver.find_element(By.ID, "scenario-select")).select_by_value(name)
                wait.until(
                    lambda d, n=name: d.execute_script("return window.uavplan.scenario.name") == n
                )
                fe = driver.find_element(By.ID, "max-fe")
                fe.clear()
                fe.send_keys(str(args.max_fe))
                t0 = time.perf_counter()
                driver.find_element(By.ID, "plan-btn").click()
                wait.until(lambda d: d.execute_script("return !!window.uavplan.plan"))
                trip = 1000 * (time.perf_counter() - t0)
                note = (By.ID, "waypoints-note")  # the mission read back: all drawn, then time
                wait.until(lambda d, n=note: "items, origin" in d.find_element(*n).text)
                ms = draw_ms(driver, args.repeat)
                print(
                    f"{name}: plan job round trip ({args.max_fe} FEs, poll 250 ms) {trip:.0f} ms; "
                    f"map + profile draw median {statistics.median(ms):.0f} ms "
                    f"(min {min(ms):.0f}, max {max(ms):.0f}, n={len(ms)})"
                )
        finally:
            driver.quit()


if __name__ == "__main__":
    main()
