"""The mission view (GET /) in real headless Chromium, driven by selenium, against the live server.

Needs Debian's ``chromium`` and ``chromium-driver``; skipped where they are missing. Nothing
downloads a browser or a driver: both paths are given, and Selenium Manager is kept offline."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import httpx
import numpy as np
import pytest
from pymavlink import mavwp
from uavplan.mission.geo import GeoFrame, Origin
from uavplan.planner.plandoc import parse_plan
from uavplan.planner.scenario import parse_scenario

from tests.service.service_live import API_KEY, running_server

STATIC = Path(__file__).resolve().parents[2] / "service" / "static"
CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
WAIT_S = 90

needs_chromium = pytest.mark.skipif(
    not (CHROMIUM.exists() and CHROMEDRIVER.exists()),
    reason="needs Debian chromium and chromium-driver (/usr/bin/chromium, /usr/bin/chromedriver)",
)


@pytest.fixture(scope="module")
def downloads(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("downloads")


@pytest.fixture(scope="module")
def chrome(tmp_path_factory, downloads):
    pytest.importorskip("selenium")
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    with pytest.MonkeyPatch.context() as env:
        env.setenv("SE_OFFLINE", "true")  # Selenium Manager must never fetch anything
        env.setenv("SE_AVOID_BROWSER_DOWNLOAD", "true")
        options = Options()
        options.binary_location = str(CHROMIUM)
        for arg in (
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--disable-quic",
            "--window-size=1500,1300",
            f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}",
        ):
            options.add_argument(arg)
        options.add_experimental_option(
            "prefs",
            {"download.default_directory": str(downloads), "download.prompt_for_download": False},
        )
        options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    driver.set_page_load_timeout(30)
    try:
        yield driver
    finally:
        driver.quit()


@pytest.fixture
def page(chrome, server):
    """The mission view, freshly loaded, with the shipped scenario list in and one drawn."""
    chrome.set_window_size(1500, 1300)
    chrome.get(server.url + "/")
    chrome.get_log("browser")  # what an earlier test left in the log is not this test's
    js(chrome, "localStorage.clear(); sessionStorage.clear();")  # no origin kept from a test before
    chrome.get(server.url + "/")
    wait(chrome, lambda d: js(d, "return window.uavplan.scenario && window.uavplan.scenario.name"))
    yield chrome
    errors = [e for e in chrome.get_log("browser") if e["level"] == "SEVERE"]
    # a 422 the page shows is an answer, not a script error
    script_errors = [e for e in errors if "status of 422" not in e["message"]]
    assert not script_errors, script_errors


def js(driver, script, *args):
    return driver.execute_script(script, *args)


def settled(driver) -> None:
    """Wait until the views stop being redrawn: the waypoint list read back (it makes the views
    column taller, and a scroll bar narrows it), then the same size over two checks."""
    wait(driver, lambda d: "reading" not in by_id(d, "waypoints-note").text)
    script = (
        "return new Promise((done) => setTimeout(() => requestAnimationFrame(() =>"
        " requestAnimationFrame(() => done(document.getElementById('map').viewBox.baseVal.width"
        " + ' ' + document.getElementById('profile').viewBox.baseVal.width))), 100))"
    )
    size = None
    for _ in range(20):
        now = js(driver, script)
        if now == size:
            return
        size = now


def wait(driver, condition, timeout=WAIT_S):
    from selenium.webdriver.support.ui import WebDriverWait

    return WebDriverWait(driver, timeout, poll_frequency=0.1).until(condition)


def by_id(driver, element_id):
    from selenium.webdriver.common.by import By

    return driver.find_element(By.ID, element_id)


def type_into(driver, element_id, text) -> None:
    field = by_id(driver, element_id)
    field.clear()
    field.send_keys(text)


def choose(driver, element_id, value) -> None:
    from selenium.webdriver.support.select import Select

    Select(by_id(driver, element_id)).select_by_value(value)


def polyline_points(driver, element_id) -> list[tuple[float, float]]:
    text = js(
        driver, "return document.getElementById(arguments[0]).getAttribute('points')", element_id
    )
    return [tuple(map(float, p.split(","))) for p in text.split()]


def full_screenshot(driver, path: Path) -> Path:
    """The whole page, not just the window: the viewport is stretched to the height of the page
    and of its two columns (on wide screens they scroll on their own)."""
    script = (
        "const h = document.querySelector('header').offsetHeight + 20;"
        "return [window.innerWidth, Math.max(document.documentElement.scrollHeight,"
        " ...['controls', 'views'].map((id) => document.getElementById(id).scrollHeight + h))];"
    )
    width, height = js(driver, script)
    try:
        for _ in range(3):  # the map grows with the window: measure again until it all fits
            metrics = {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False}
            driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", metrics)
            js(
                driver,
                "return new Promise((done) => requestAnimationFrame(() => setTimeout(done, 50)))",
            )
            width, taller = js(driver, script)
            if taller <= height:
                break
            height = taller
        driver.save_screenshot(str(path))
    finally:
        driver.execute_cdp_cmd("Emulation.clearDeviceMetricsOverride", {})
        settled(driver)  # back to the window's size: the views are redrawn for it
    return path


def page_terrain(driver, xs, ys) -> list[float]:
    """The page's own terrain lookup (what its altitude profile draws) at the given points."""
    script = (
        "const f = window.uavplanPage.terrainLookup(window.uavplan.scenario);"
        "return arguments[0].map((x, k) => f(x, arguments[1][k]));"
    )
    return js(driver, script, list(map(float, xs)), list(map(float, ys)))


def planner_terrain(scenario: dict, xs, ys) -> list[float]:
    return parse_scenario(scenario).terrain_map.height(np.asarray(xs), np.asarray(ys)).tolist()


def plan_in_page(driver, scenario: str, max_fe: int, seed: int = 1) -> dict:
    if js(driver, "return window.uavplan.scenario.name") != scenario:
        choose(driver, "scenario-select", scenario)
        wait(driver, lambda d: js(d, "return window.uavplan.scenario.name") == scenario)
    type_into(driver, "seed", str(seed))
    type_into(driver, "max-fe", str(max_fe))
    by_id(driver, "plan-btn").click()  # "submitting…" at once, "done" when the new plan is in
    wait(
        driver,
        lambda d: by_id(d, "plan-status").text.startswith("done") or by_id(d, "plan-error").text,
    )
    assert by_id(driver, "plan-error").text == ""
    settled(driver)
    return js(driver, "return window.uavplan.plan")


# ------------------------------------------------------------------ no browser needed


def test_page_and_static_files_are_served(server):
    page = httpx.get(server.url + "/")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert '<script type="module" src="/static/app.js"' in page.text
    assert "/static/style.css" in page.text
    modules = sorted(p.relative_to(STATIC).as_posix() for p in STATIC.rglob("*.js"))
    assert "app.js" in modules and len(modules) >= 7, modules
    sources = page.text
    for name in modules:
        script = httpx.get(f"{server.url}/static/{name}")
        assert script.status_code == 200 and "javascript" in script.headers["content-type"], name
        assert len(script.text.splitlines()) <= 320, f"{name}: small enough to read at once"
        imports = re.findall(r'from "([^"]+)"', script.text)
        assert all(i.startswith("./") and i.endswith(".js") for i in imports), (name, imports)
        sources += script.text
        if name != "app.js":  # fetched with the page, not one import level after another
            assert f'<link rel="modulepreload" href="/static/{name}" />' in page.text, name
    assert "css" in httpx.get(server.url + "/static/style.css").headers["content-type"]
    sources += httpx.get(server.url + "/static/style.css").text
    sources = sources.replace("http://www.w3.org/2000/svg", "")  # a name, not a download
    assert not any(mark in sources for mark in ("http://", "https://", "//cdn", "@import")), (
        "the page must load nothing from outside the server"
    )
    for missing in ("/static/nope.js", "/static/%2e%2e/app.py", "/static/../routes/ui.py"):
        answer = httpx.get(server.url + missing)
        assert answer.status_code == 404 and "detail" in answer.json(), missing


# ------------------------------------------------------------------ in Chromium


@pytest.mark.browser
@needs_chromium
def test_plan_draws_map_profile_cost_and_exports(page, server, tmp_path, downloads):
    scenario = httpx.get(server.url + "/scenarios/paper-table3").json()
    threats = len(scenario["radars"]) + len(scenario["artillery"]) + len(scenario["no_fly_zones"])
    assert len(page.find_elements("css selector", "#map circle.threat")) == threats
    assert by_id(page, "terrain-image").get_attribute("href").startswith("data:image/png")
    assert by_id(page, "contours").find_elements("css selector", "path")

    plan = plan_in_page(page, "paper-table3", max_fe=2000, seed=3)

    # the same request answered by the service directly: the page shows the service's plan
    direct = httpx.post(
        server.url + "/plan",
        json={"scenario": scenario, "algorithm": "gbso-cr", "seed": 3, "max_fe": 2000},
        timeout=60,
    ).json()
    cost = by_id(page, "cost")
    assert float(cost.get_attribute("data-value")) == direct["cost"] == plan["cost"]
    assert float(cost.text) == pytest.approx(direct["cost"], rel=1e-6)
    assert by_id(page, "feasible").text.startswith(
        "feasible" if direct["feasible"] else "infeasible"
    )
    samples = scenario["path"]["samples"]
    path = polyline_points(page, "path-line")
    assert len(path) == samples
    start = by_id(page, "start-marker").find_element("css selector", "circle")
    assert path[0] == pytest.approx(
        (float(start.get_attribute("cx")), float(start.get_attribute("cy"))), abs=0.1
    )
    assert len(set(path)) > samples // 2, "the path is drawn as a curve, not a point"
    assert len(polyline_points(page, "profile-path")) == samples
    corridors = (plan.get("route_stage") or {}).get("corridors", [])
    assert len(page.find_elements("css selector", "#corridors .corridor")) == len(corridors)
    xs, ys = np.array(plan["path"])[:, :2].T
    assert page_terrain(page, xs, ys) == pytest.approx(planner_terrain(scenario, xs, ys), abs=1e-12)
    assert len(polyline_points(page, "profile-clearance")) > samples
    terms = by_id(page, "terms").text
    for name in ("radar", "artillery", "length", "total"):
        assert name in terms
    constraints = by_id(page, "constraints").text
    for name in ("terrain", "curvature", "climb", "no_fly"):
        assert name in constraints

    by_id(page, "export-btn").click()
    wait(page, lambda d: "saved" in by_id(d, "export-status").text or by_id(d, "export-error").text)
    assert by_id(page, "export-error").text == ""
    name = "paper-table3-gbso-cr-seed3"  # the algorithm and the seed in the name
    assert f"{name}.waypoints" in by_id(page, "export-status").text
    mission = downloads / f"{name}.waypoints"
    wait(page, lambda _: mission.exists() and mission.stat().st_size > 0, timeout=20)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(mission)) > 2  # home, takeoff, waypoints
    home = loader.wp(0)  # at the start, placed about the origin typed into the page
    metres = 1000.0 * scenario["start"]["x"], 1000.0 * scenario["start"]["y"]
    frame = GeoFrame.for_scenario(Origin(47.0, 8.0, 400.0), parse_scenario(scenario))
    expected = frame.to_geodetic(*metres)  # about the page's default origin
    assert (home.x, home.y) == pytest.approx(expected, abs=1e-5)

    by_id(page, "download-plan").click()
    plan_file = downloads / "paper-table3-gbso-cr-seed3.json"
    wait(page, lambda _: plan_file.exists() and plan_file.stat().st_size > 0, timeout=20)
    assert parse_plan(plan_file.read_text()).cost == direct["cost"]

    choose(page, "export-format", "plan")
    by_id(page, "export-btn").click()
    qgc = downloads / f"{name}.plan"
    wait(page, lambda _: qgc.exists() and qgc.stat().st_size > 0, timeout=20)
    qgc_plan = json.loads(qgc.read_text())
    assert qgc_plan["fileType"] == "Plan" and qgc_plan["mission"]["items"]
    zones = scenario["no_fly_zones"]
    assert len(qgc_plan["geoFence"]["circles"]) == len(zones)

    type_into(page, "origin-lat", "95")
    by_id(page, "export-btn").click()
    error = wait(page, lambda d: by_id(d, "origin-error").text)
    assert "origin.lat" in error and "89" in error
    assert "invalid" in by_id(page, "origin-lat").get_attribute("class")
    shot = full_screenshot(page, tmp_path / "mission-plan.png")
    assert shot.stat().st_size > 20_000


@pytest.mark.browser
@needs_chromium
def test_bad_input_shows_the_service_message_next_to_the_field(page, server, tmp_path):
    scenario = httpx.get(server.url + "/scenarios/paper-table3").json()
    bad = copy.deepcopy(scenario)
    bad["start"]["x"] = -5
    bad_file = tmp_path / "outside.json"
    bad_file.write_text(json.dumps(bad))
    by_id(page, "scenario-file").send_keys(str(bad_file))
    wait(page, lambda d: "outside.json" in by_id(d, "scenario-info").text)
    by_id(page, "plan-btn").click()
    message = wait(page, lambda d: by_id(d, "scenario-error").text)
    assert "scenario.start.x" in message and "outside bounds.x" in message
    assert by_id(page, "scenario-error").is_displayed()
    assert by_id(page, "plan-error").text == "" and by_id(page, "seed-error").text == ""
    full_screenshot(page, tmp_path / "invalid-scenario.png")

    not_json = tmp_path / "broken.json"
    not_json.write_text('{"name": "broken", ')
    by_id(page, "scenario-file").send_keys(str(not_json))
    message = wait(page, lambda d: "broken.json" in by_id(d, "scenario-error").text)
    assert "not JSON" in by_id(page, "scenario-error").text

    choose(page, "scenario-select", "paper-table3")
    wait(page, lambda d: by_id(d, "scenario-error").text == "")
    type_into(page, "seed", "-1")
    type_into(page, "max-fe", "0")
    by_id(page, "plan-btn").click()
    seed_error = wait(page, lambda d: by_id(d, "seed-error").text)
    assert "seed" in seed_error and "greater than or equal to 0" in seed_error
    budget_error = by_id(page, "max-fe-error").text
    assert "max_fe" in budget_error and "greater than or equal to 1" in budget_error
    assert by_id(page, "seed-error").is_displayed() and by_id(page, "max-fe-error").is_displayed()
    assert by_id(page, "cost").text == "", "no result is shown for a refused request"


def climbing_plan() -> dict:
    """A flat 3 km leg with a 300 m climb in its middle: steeper than the Aerosonde climbs."""
    from uavplan.validator.synthetic import flat_scenario, hand_plan

    size, z0, rise = 3000.0, 300.0, 300.0
    free = [[size * (i + 1) / 6, size / 2, z0 + (rise if i >= 2 else 0.0)] for i in range(5)]
    scenario = flat_scenario(size, [0, size / 2, z0], [size, size / 2, z0 + rise], 5)
    return hand_plan(scenario, free).model_dump(mode="json")


@pytest.mark.browser
@needs_chromium
def test_validation_overlays_the_flown_track_and_violations(page, tmp_path):
    plan_file = tmp_path / "climb-plan.json"
    plan_file.write_text(json.dumps(climbing_plan()))
    by_id(page, "scenario-file").send_keys(str(plan_file))  # a plan document, to look at again
    wait(page, lambda d: d.find_elements("id", "path-line"))
    choose(page, "aircraft", "aerosonde")
    by_id(page, "validate-btn").click()
    wait(page, lambda d: d.find_elements("id", "track-line") or by_id(d, "validate-error").text)
    assert by_id(page, "validate-error").text == ""
    report = js(page, "return window.uavplan.report")
    assert report["violations"], "this climb is beyond the Aerosonde"
    assert len(polyline_points(page, "track-line")) == len(report["track"]) > 50
    assert len(polyline_points(page, "profile-track")) == len(report["track"])
    markers = page.find_elements("css selector", "#map .violation-marker")
    assert len(markers) == len(report["violations"])
    assert len(page.find_elements("css selector", "#profile .violation-marker")) == len(markers)
    text = by_id(page, "report").text
    assert "not flyable" in text and "climb" in text
    full_screenshot(page, tmp_path / "validation.png")


@pytest.mark.browser
@needs_chromium
def test_a_plan_feasible_on_its_samples_whose_flown_spline_breaks_is_not_shown_good(page, tmp_path):
    """The arch of tests/planner/test_flown.py: every sampled leg keeps out of the zone, the
    top enters it by 2 km; the badge must not say plainly "feasible".  Under a 40 km turn
    limit the top bends 6.67 % tighter than every sample says, which the model reads (each
    span's highest curvature): that one is infeasible outright."""
    from tests.mission.test_waypoints import hand_laid_plan
    from tests.planner.test_flown import ARCH_FREE, arch, bezier_scenario

    plan = arch()
    assert plan.feasible and plan.flown_check.no_fly > 1
    load_file(page, tmp_path, "arch-plan.json", plan.model_dump(mode="json"))
    badge = wait(page, lambda d: "flown" in by_id(d, "feasible").text and by_id(d, "feasible"))
    assert badge.text == (
        "feasible on its samples; the flown spline breaks no_fly_zones[0] between them"
    )
    assert "bad" in badge.get_attribute("class").split()
    doc = bezier_scenario(zone=None)
    doc["uav"]["max_curvature"] = 0.025
    plan = hand_laid_plan(parse_scenario(doc), ARCH_FREE)
    assert not plan.feasible and plan.flown_check.curvature > 0.01
    load_file(page, tmp_path, "arch-turn.json", plan.model_dump(mode="json"))
    badge = wait(page, lambda d: "infeasible" in by_id(d, "feasible").text and by_id(d, "feasible"))
    assert badge.text.startswith("infeasible: λ = 0.00166")
    assert "bad" in badge.get_attribute("class").split()


@pytest.mark.browser
@needs_chromium
def test_progress_is_shown_and_cancel_stops_the_plan(page):
    type_into(page, "max-fe", "100000")  # a few seconds of work: time to watch and cancel it
    by_id(page, "plan-btn").click()
    wait(page, lambda d: "/ 100000 FEs" in by_id(d, "plan-status").text, timeout=30)
    assert by_id(page, "plan-progress").is_displayed()
    assert by_id(page, "plan-btn").get_attribute("disabled") is not None
    by_id(page, "plan-cancel").click()
    wait(page, lambda d: "cancelled" in by_id(d, "plan-status").text)
    assert by_id(page, "plan-error").text == "", "the user's own cancel is no error"
    assert by_id(page, "cost").text == "" and not by_id(page, "plan-progress").is_displayed()
    assert by_id(page, "plan-btn").get_attribute("disabled") is None


def grid_scenario() -> dict:
    """A hill given as a 60 x 40 matrix of 100 m cells."""
    x = np.arange(60) * 100 + 50
    y = np.arange(40) * 100 + 50
    hill = 400 * np.exp(-(((x[None, :] - 3000) / 1200) ** 2) - ((y[:, None] - 2000) / 800) ** 2)
    return {
        "name": "grid-hill",
        "unit": "m",
        "bounds": {"x": [0, 6000], "y": [0, 4000], "z": [0, 1000]},
        "start": {"x": 300, "y": 300, "z": 200},
        "goal": {"x": 5700, "y": 3700, "z": 200},
        "terrain": {"type": "grid", "origin": [0, 0], "cell": 100, "heights": hill.tolist()},
        "radars": [{"x": 2000, "y": 3000, "radius": 700}],
        "no_fly_zones": [{"x": 4500, "y": 1500, "radius": 500}],
        "uav": {"max_curvature": 0.005, "max_climb_deg": 10, "min_clearance": 50},
        "path": {"control_points": 6, "samples": 80},
    }


@pytest.mark.browser
@needs_chromium
def test_grid_terrain_is_drawn_and_looked_up_as_the_planner_does(page, tmp_path):
    scenario = grid_scenario()
    scenario_file = tmp_path / "grid.json"
    scenario_file.write_text(json.dumps(scenario))
    by_id(page, "scenario-file").send_keys(str(scenario_file))
    wait(page, lambda d: js(d, "return window.uavplan.scenario.name") == "grid-hill")
    assert "contours every" in by_id(page, "map-caption").text
    assert by_id(page, "contours").find_elements("css selector", "path")
    rng = np.random.default_rng(7)
    xs = rng.uniform(-500, 6500, 300)  # beyond the matrix too: the nearest edge cell
    ys = rng.uniform(-500, 4500, 300)
    assert page_terrain(page, xs, ys) == pytest.approx(planner_terrain(scenario, xs, ys), abs=1e-9)
    plan = plan_in_page(page, "grid-hill", max_fe=1000)
    assert len(polyline_points(page, "path-line")) == scenario["path"]["samples"]
    assert plan["scenario"]["terrain"]["type"] == "grid"


@pytest.mark.browser
@needs_chromium
def test_api_key_field_is_sent_as_bearer(chrome, tmp_path):
    """With UAVPLAN_API_KEY set: the page asks for the key, then works with it."""
    with running_server(tmp_path, api_key=API_KEY, workers=1, warm_up="false") as keyed:
        if httpx.get(keyed.url + "/").status_code == 401:
            pytest.skip("service/middleware.py does not exempt / and /static/ from the API key")
        chrome.get(keyed.url + "/")
        message = wait(chrome, lambda d: by_id(d, "api-key-error").text)
        assert "API key" in message and by_id(chrome, "api-key-error").is_displayed()
        type_into(chrome, "api-key", API_KEY)
        by_id(chrome, "seed").click()  # leaving the field commits it ("change")
        wait(chrome, lambda d: js(d, "return !!window.uavplan.scenario"))
        assert by_id(chrome, "api-key-error").text == ""
        plan = plan_in_page(chrome, "valley", max_fe=500)
        assert len(polyline_points(chrome, "path-line")) == len(plan["path"])


# ------------------------------------------------------------------ issue 15: the planner's tool


def shot(driver, tmp_path: Path, step: str) -> Path:
    """A screenshot of the whole page for this step, into the test's temporary folder."""
    path = full_screenshot(driver, tmp_path / f"{step}.png")
    assert path.stat().st_size > 10_000
    return path


def load_file(driver, tmp_path: Path, name: str, document: dict | str) -> None:
    path = tmp_path / name
    path.write_text(document if isinstance(document, str) else json.dumps(document))
    by_id(driver, "scenario-file").send_keys(str(path))


def fly_in_page(driver, aircraft: str = "aerosonde") -> dict:
    choose(driver, "aircraft", aircraft)
    by_id(driver, "validate-btn").click()
    wait(
        driver, lambda d: js(d, "return !!window.uavplan.report") or by_id(d, "validate-error").text
    )
    assert by_id(driver, "validate-error").text == ""
    settled(driver)
    return js(driver, "return window.uavplan.report")


def rect(driver, element_id) -> dict:
    return js(
        driver, "return arguments[0].getBoundingClientRect().toJSON()", by_id(driver, element_id)
    )


def svg_rect(driver, element_id) -> tuple[float, float, float, float]:
    """x0, y0, x1, y1 of an SVG <rect>, in its SVG's coordinates."""
    script = "const r = document.getElementById(arguments[0]).getBBox();"
    script += "return [r.x, r.y, r.width, r.height];"
    x, y, w, h = js(driver, script, element_id)
    return x, y, x + w, y + h


def marker_centres(driver, selector) -> list[tuple[float, float]]:
    script = (
        "return [...document.querySelectorAll(arguments[0])].map((g) => {"
        " const c = g.querySelector('circle, path'); const b = c.getBBox();"
        " return [b.x + b.width / 2, b.y + b.height / 2]; });"
    )
    return [tuple(p) for p in js(driver, script, selector)]


@pytest.mark.browser
@needs_chromium
def test_state_is_cleared_when_what_it_describes_changes(page, tmp_path):
    load_file(page, tmp_path, "climb-plan.json", climbing_plan())
    wait(page, lambda d: d.find_elements("id", "path-line"))
    fly_in_page(page)
    assert "flown:" in by_id(page, "validate-status").text and by_id(page, "report").text
    shot(page, tmp_path, "1-flown")

    choose(page, "scenario-select", "valley")  # another scenario: nothing of the flight stays
    wait(page, lambda d: js(d, "return window.uavplan.scenario.name") == "valley")
    for box in ("validate-status", "report", "export-status", "cost", "plan-status"):
        assert by_id(page, box).text == "", box
    assert (
        not by_id(page, "result").is_displayed() and not by_id(page, "waypoints-box").is_displayed()
    )
    assert not page.find_elements("id", "track-line") and not page.find_elements("id", "path-line")
    shot(page, tmp_path, "2-other-scenario")

    plan_in_page(page, "valley", max_fe=1000)
    by_id(page, "download-plan").click()
    assert "saved" in by_id(page, "export-status").text
    plan_in_page(page, "valley", max_fe=1000, seed=2)  # a new plan: the old file's note goes
    assert by_id(page, "export-status").text == ""

    type_into(page, "seed", "-1")
    by_id(page, "plan-btn").click()
    assert "seed" in wait(page, lambda d: by_id(d, "seed-error").text)
    assert "invalid" in by_id(page, "seed").get_attribute("class")
    shot(page, tmp_path, "3-seed-error")
    type_into(page, "seed", "4")  # fixed: the message about "-1" goes at once
    assert by_id(page, "seed-error").text == ""
    assert "invalid" not in by_id(page, "seed").get_attribute("class")

    load_file(page, tmp_path, "broken.json", '{"name": "broken", ')
    wait(page, lambda d: "not JSON" in by_id(d, "scenario-error").text)
    assert js(page, "return window.uavplan.scenario") is None
    assert by_id(page, "map-caption").text == "" and not page.find_elements("id", "terrain-image")
    assert not page.find_elements("id", "path-line") and not by_id(page, "result").is_displayed()
    shot(page, tmp_path, "4-not-json")
    by_id(page, "plan-btn").click()
    assert "pick a shipped scenario" in by_id(page, "scenario-error").text

    scenario = grid_scenario()
    del scenario["goal"]
    load_file(page, tmp_path, "no-goal.json", scenario)
    message = wait(page, lambda d: by_id(d, "scenario-error").text)
    assert '"goal"' in message and "undefined" not in message and "reading" not in message
    shot(page, tmp_path, "5-no-goal")


def forced_export(driver, downloads: Path, name: str) -> Path:
    by_id(driver, "export-force").click()
    wait(
        driver, lambda d: "saved" in by_id(d, "export-status").text or by_id(d, "export-error").text
    )
    assert by_id(driver, "export-error").text == ""
    path = downloads / name
    wait(driver, lambda _: path.exists() and path.stat().st_size > 0, timeout=20)
    return path


@pytest.mark.browser
@needs_chromium
def test_an_infeasible_or_unflyable_plan_is_not_exported_without_a_warning(
    page, tmp_path, downloads
):
    plan = climbing_plan()
    assert not plan["feasible"]
    plan["scenario"]["name"] = "climb-warning"
    load_file(page, tmp_path, "climb-plan.json", plan)
    wait(page, lambda d: d.find_elements("id", "path-line"))
    by_id(page, "export-btn").click()
    warning = wait(
        page, lambda d: by_id(d, "export-warning").is_displayed() and by_id(d, "export-warning")
    )
    assert "infeasible" in warning.text and "climb" in warning.text
    assert by_id(page, "export-status").text == ""
    name = f"climb-warning-{plan['algorithm']}-seed{plan['seed']}.waypoints"
    assert not (downloads / name).exists(), "nothing is saved before the user agrees"
    shot(page, tmp_path, "1-warning")
    by_id(page, "export-keep").click()
    assert not by_id(page, "export-warning").is_displayed() and not (downloads / name).exists()

    report = fly_in_page(page)
    assert not report["flyable"]
    by_id(page, "export-btn").click()
    warning = wait(
        page, lambda d: by_id(d, "export-warning").is_displayed() and by_id(d, "export-warning")
    )
    assert "not flyable" in warning.text and "aerosonde" in warning.text
    shot(page, tmp_path, "2-warning-after-flight")
    mission = forced_export(page, downloads, name)
    assert "despite the warning" in by_id(page, "export-status").text
    assert mavwp.MAVWPLoader().load(str(mission)) > 2
    shot(page, tmp_path, "3-forced")


@pytest.mark.browser
@needs_chromium
@pytest.mark.parametrize("size", [(600, 900), (1024, 700)])
def test_layout_on_narrow_and_medium_screens(page, tmp_path, size):
    page.set_window_size(*size)
    width = js(page, "return window.innerWidth")
    wait(
        page,
        lambda d: (
            abs(
                js(d, "return document.getElementById('map').viewBox.baseVal.width")
                - rect(d, "map")["width"]
            )
            < 2
        ),
    )
    plan_in_page(page, "paper-table3", max_fe=500)
    assert js(page, "return document.documentElement.scrollWidth") <= width, "no sideways scroll"
    map_box = rect(page, "map")
    # drawn at its size on screen: 11 px text stays 11 px
    assert js(page, "return document.getElementById('map').viewBox.baseVal.width") == pytest.approx(
        map_box["width"], abs=2
    )
    font = js(page, "return getComputedStyle(document.querySelector('#map .axis text')).fontSize")
    assert font == "11px"
    if width < 900:
        assert map_box["width"] >= 0.85 * width
        assert map_box["top"] < rect(page, "controls")["top"], "the map first, the controls below"
    else:
        controls, views = rect(page, "controls"), rect(page, "views")
        assert controls["right"] <= views["left"] and map_box["width"] >= 0.55 * width
        assert map_box["bottom"] <= js(page, "return window.innerHeight"), "the whole map in sight"
        js(page, "const c = document.getElementById('controls'); c.scrollTop = c.scrollHeight;")
        assert js(page, "return document.getElementById('controls').scrollTop") > 0
        assert rect(page, "map")["top"] == pytest.approx(map_box["top"], abs=1), (
            "reading the results does not scroll the map away"
        )
    page.save_screenshot(str(tmp_path / f"layout-{size[0]}x{size[1]}.png"))
    shot(page, tmp_path, f"layout-{size[0]}x{size[1]}-full")


@pytest.mark.browser
@needs_chromium
def test_waypoint_list_is_the_exported_mission(page, server, tmp_path, downloads):
    from uavplan.mission.mavlink import read_mission_file

    plan = plan_in_page(page, "valley", max_fe=1500, seed=5)
    type_into(page, "origin-alt", "612.5")
    by_id(page, "seed").click()  # leaving the field commits it: the list is read again
    wait(page, lambda d: "612.5 m" in by_id(d, "waypoints-note").text)
    rows = js(
        page,
        "return [...document.querySelectorAll('#waypoints tbody tr')]"
        ".map((tr) => [...tr.cells].map((td) => td.textContent));",
    )
    head = [th.text for th in page.find_elements("css selector", "#waypoints thead th")]
    assert head == ["seq", "command", "lat °", "lon °", "alt m", "frame"]
    shot(page, tmp_path, "1-waypoints")

    choose(page, "export-format", "plan")
    by_id(page, "export-btn").click()
    path = downloads / "valley-gbso-cr-seed5.plan"
    if plan["feasible"]:
        wait(page, lambda _: path.exists() and path.stat().st_size > 0, timeout=20)
    else:  # the warning first
        forced_export(page, downloads, path.name)
    items = read_mission_file(path)["mission"]  # home first, then the items, as uploaded
    assert len(rows) == len(items) > 3
    for k, (cells, item) in enumerate(zip(rows, items, strict=True)):
        seq, command, lat, lon, alt, frame = cells
        assert int(seq) == k
        assert float(lat) == pytest.approx(item.lat, abs=1e-7) and float(lon) == pytest.approx(
            item.lon, abs=1e-7
        )
        assert float(alt) == pytest.approx(item.alt, abs=0.05)
        if k:
            assert command.endswith(f"({item.command})") and f"frame {item.frame}" not in frame
    assert (
        rows[0][4] == "612.5" or float(rows[0][4]) > 612.5
    )  # home on the ground, above the origin
    assert rows[1][1].startswith("TAKEOFF") and rows[2][1].startswith("WAYPOINT")
    assert rows[2][5].startswith("GLOBAL_RELATIVE_ALT")

    for fmt, mark in (("kml", "<kml"), ("geojson", '"FeatureCollection"')):
        if fmt in js(page, "return window.uavplan.features.exportFormats"):
            choose(page, "export-format", fmt)
            by_id(page, "export-btn").click()
            if not plan["feasible"]:
                by_id(page, "export-force").click()
            path = downloads / f"valley-gbso-cr-seed5.{fmt}"
            wait(page, lambda _, p=path: p.exists() and p.stat().st_size > 0, timeout=20)
            assert mark in path.read_text()

    page.refresh()  # the origin typed is kept across a reload
    wait(page, lambda d: js(d, "return !!window.uavplan.scenario"))
    assert [by_id(page, f"origin-{k}").get_attribute("value") for k in ("lat", "lon", "alt")] == [
        "47.0",
        "8.0",
        "612.5",
    ]


@pytest.mark.browser
@needs_chromium
def test_flown_track_and_its_violations_stay_inside_the_frames(page, tmp_path):
    plan = climbing_plan()
    load_file(page, tmp_path, "climb-plan.json", plan)
    wait(page, lambda d: d.find_elements("id", "path-line"))
    report = fly_in_page(page)
    assert report["violations"]
    shot(page, tmp_path, "1-flown")
    x0, y0, x1, y1 = svg_rect(page, "profile-frame")
    track = polyline_points(page, "profile-track")
    assert len(track) == len(report["track"])
    assert all(x0 - 0.5 <= x <= x1 + 0.5 and y0 - 0.5 <= y <= y1 + 0.5 for x, y in track)
    # at the distance along the planned path where it was flown: this path runs straight east
    # from x = 0 (its length over ground is its x), so each sample sits at its own x
    length = plan["path"][-1][0] - plan["path"][0][0]
    expected = [x0 + (s[1] - plan["path"][0][0]) / length * (x1 - x0) for s in report["track"]]
    assert [x for x, _ in track] == pytest.approx(expected, abs=1.0)
    mx0, my0, mx1, my1 = svg_rect(page, "map-frame")
    on_map = polyline_points(page, "track-line")
    assert all(mx0 <= x <= mx1 and my0 <= y <= my1 for x, y in on_map)
    for view, (a, b, c, d) in (("map", (mx0, my0, mx1, my1)), ("profile", (x0, y0, x1, y1))):
        centres = marker_centres(page, f"#{view} .violation-marker")
        assert len(centres) == len(report["violations"])
        assert all(a <= x <= c and b <= y <= d for x, y in centres), view
    labels = [t.text for t in page.find_elements("css selector", "#map .violation-marker text")]
    assert labels == [f"F{k + 1}" for k in range(len(report["violations"]))]
    rows = page.find_elements("css selector", "#report tr.violated")
    assert [r.find_elements("tag name", "td")[0].text for r in rows] == labels
    if js(page, "return window.uavplan.features.mission"):  # the exported mission, flown
        by_id(page, "fly-mission").click()
        report = fly_in_page(page)
        assert "mission" in report and "the exported mission" in by_id(page, "report").text
        track = polyline_points(page, "profile-track")
        assert all(x0 - 0.5 <= x <= x1 + 0.5 and y0 - 0.5 <= y <= y1 + 0.5 for x, y in track)
        shot(page, tmp_path, "2-mission-flown")


@pytest.mark.browser
@needs_chromium
def test_units_and_headers_are_shown(page, tmp_path):
    plan = plan_in_page(page, "valley", max_fe=1000)
    unit = plan["scenario"]["unit"]
    assert by_id(page, "cost-unit").text == unit
    for table, head in (("terms", "term value unit"), ("constraints", "constraint excess unit")):
        assert by_id(page, table).find_element("tag name", "thead").text.startswith(head)
    units = {
        r.find_elements("tag name", "td")[0].text: r.find_elements("tag name", "td")[2].text
        for r in page.find_elements("css selector", "#constraints tbody tr")
    }
    assert units == {
        "terrain": unit,
        "curvature": f"1/{unit}",
        "climb": "rad",
        "no_fly": unit,
        "sum λ": "mixed",
    }
    axes = by_id(page, "convergence").text
    assert "function evaluations" in axes and f"best cost ({unit})" in axes
    assert len(page.find_elements("css selector", "#convergence .axis line")) >= 5
    load_file(page, tmp_path, "climb-plan.json", climbing_plan())
    wait(page, lambda d: d.find_elements("id", "path-line"))
    windy = js(page, "return window.uavplan.features.wind")
    if windy:  # the flight's inputs reach the service, and the report says what it flew in
        type_into(page, "wind-from", "270")
        type_into(page, "wind-speed", "6")
        choose(page, "turbulence", "light")
    report = fly_in_page(page)
    text = by_id(page, "report").text
    if windy:
        assert report["conditions"]["wind_from_deg"] == 270
        assert "wind from 270° at 6 m/s, turbulence light" in text
    head = [th.text for th in page.find_elements("css selector", "#report thead th")]
    assert ["limit", "scenario allows", "path asks", "aircraft achieves"] == head[3:7]
    assert "min turn radius (m)" in text and "max climb (°)" in text
    climb = next(v for v in report["violations"] if v["limit"] == "climb")
    assert (
        re.search(rf"asked {climb['asked']:.4g} °, achieved [-0-9.e]+ °", text)
        or "climb asked" in text
    )
    assert " m/s" in text or " °" in text
    if report["duration_s"] >= 60:
        assert " min " in text and f"{report['duration_s']:.0f} s" not in text
    shot(page, tmp_path, "units")


@pytest.mark.browser
@needs_chromium
def test_zoom_pan_and_a_cursor_shared_by_map_and_profile(page, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains

    plan = plan_in_page(page, "valley", max_fe=1000)
    before = polyline_points(page, "path-line")
    by_id(page, "zoom-in").click()
    after = polyline_points(page, "path-line")
    spread = lambda pts: max(p[0] for p in pts) - min(p[0] for p in pts)  # noqa: E731
    assert spread(after) == pytest.approx(1.5 * spread(before), rel=0.02)
    shot(page, tmp_path, "1-zoomed")
    mx0, my0, mx1, my1 = svg_rect(page, "map-frame")
    svg = by_id(page, "map")
    box = rect(page, "map")
    scale = box["width"] / js(page, "return arguments[0].viewBox.baseVal.width", svg)
    to_screen = lambda x, y: (x * scale - box["width"] / 2, y * scale - box["height"] / 2)  # noqa: E731
    ActionChains(page).move_to_element_with_offset(
        svg, *map(int, to_screen((mx0 + mx1) / 2, (my0 + my1) / 2))
    ).click_and_hold().move_by_offset(60, 0).release().perform()
    moved = polyline_points(page, "path-line")
    assert moved[0][0] - after[0][0] == pytest.approx(60 / scale, abs=3), "dragging pans the map"
    by_id(page, "zoom-reset").click()
    assert np.ravel(polyline_points(page, "path-line")) == pytest.approx(np.ravel(before), abs=0.2)

    k = len(plan["path"]) // 3
    x, y = polyline_points(page, "path-line")[k]
    ActionChains(page).move_to_element_with_offset(svg, *map(int, to_screen(x, y))).perform()
    wait(page, lambda d: d.find_elements("id", "profile-cursor-dot"))
    chosen = js(page, "return window.uavplan.cursor")
    assert abs(chosen - k) <= 2
    profile_x = float(by_id(page, "profile-cursor-dot").get_attribute("cx"))
    assert profile_x == pytest.approx(polyline_points(page, "profile-path")[chosen][0], abs=0.2)
    readout = by_id(page, "cursor-readout").text
    assert f"path sample {chosen}" in readout and "above the terrain" in readout
    if js(page, "return window.uavplan.features.geodetic"):  # lat, lon of the sample, as exported
        wait(page, lambda d: "°" in by_id(d, "cursor-latlon").text)
        profile = by_id(page, "profile")
        pbox = rect(page, "profile")
        pscale = pbox["width"] / js(page, "return arguments[0].viewBox.baseVal.width", profile)
        k2 = len(plan["path"]) // 2
        px, py = polyline_points(page, "profile-path")[k2]
        offset = (px * pscale - pbox["width"] / 2, py * pscale - pbox["height"] / 2)
        ActionChains(page).move_to_element_with_offset(profile, *map(int, offset)).perform()
        wait(page, lambda d: js(d, "return window.uavplan.cursor") not in (None, chosen))
        k2 = js(page, "return window.uavplan.cursor")
        scenario = parse_scenario(plan["scenario"])
        frame = GeoFrame.for_scenario(Origin(47.0, 8.0, 400.0), scenario)
        x, y = (scenario.metres_per_unit * c for c in plan["path"][k2][:2])
        lat, lon = frame.to_geodetic(x, y)
        expected = f"{float(lat):.6f}° {float(lon):.6f}°"
        wait(page, lambda d: by_id(d, "cursor-latlon").text == expected)
    assert page.find_elements("id", "origin-marker")
    shot(page, tmp_path, "2-cursor")


def located_plan() -> dict:
    """The climbing plan with the agreed ``violations`` (h10) filled in by hand from its path:
    the stretch of samples steeper than the scenario's climb limit, and ``route_stage``."""
    plan = climbing_plan()
    path = np.array(plan["path"])
    step = np.diff(path, axis=0)
    slope = np.degrees(np.arctan2(np.abs(step[:, 2]), np.hypot(step[:, 0], step[:, 1])))
    steep = np.flatnonzero(slope > plan["scenario"]["uav"]["max_climb_deg"])
    worst = int(steep[np.argmax(slope[steep])])
    x, y, z = path[worst]
    plan["violations"] = [
        {
            "constraint": "climb",
            "i_start": int(steep[0]),
            "i_end": int(steep[-1]) + 1,
            "x": x,
            "y": y,
            "z": z,
            "amount": float(np.radians(slope[worst] - 20)),
        },
    ]
    line = [[0.0, 1500.0], [1500.0, 1200.0], [3000.0, 1500.0]]
    other = [[0.0, 1500.0], [1500.0, 1900.0], [3000.0, 1500.0]]
    plan["route_stage"] = {
        "corridors": [line, other],
        "chosen": 0,
        "evaluations": 40,
        "runtime_s": 0.01,
    }
    return plan


@pytest.mark.browser
@needs_chromium
def test_where_the_plan_breaks_its_constraints_is_marked_on_map_and_profile(page, tmp_path):
    plan = located_plan()
    load_file(page, tmp_path, "located.json", plan)
    wait(page, lambda d: d.find_elements("id", "path-line"))
    v = plan["violations"][0]
    for view in ("map", "profile"):
        markers = page.find_elements("css selector", f"#{view} .plan-violation")
        assert [m.text for m in markers] == ["P1"]
    ((cx, cy),) = marker_centres(page, "#map .plan-violation")
    px, py = polyline_points(page, "path-line")[
        min(
            range(len(plan["path"])),
            key=lambda k: np.hypot(plan["path"][k][0] - v["x"], plan["path"][k][1] - v["y"]),
        )
    ]
    assert (cx, cy) == pytest.approx((px, py), abs=1.0)
    row = by_id(page, "plan-violations").find_element("css selector", "tbody tr").text
    assert row.startswith("P1") and "climb" in row and "rad" in row
    assert len(page.find_elements("css selector", "#corridors .corridor")) == 2
    shot(page, tmp_path, "located")


@pytest.mark.browser
@needs_chromium
def test_controls_follow_what_the_server_accepts(page, server):
    spec = httpx.get(server.url + "/openapi.json").json()["components"]["schemas"]
    formats = spec["ExportRequest"]["properties"]["format"]["enum"]
    offered = [
        o.get_attribute("value")
        for o in by_id(page, "export-format").find_elements("tag name", "option")
    ]
    assert offered == formats
    flight = spec["ValidateRequest"]["properties"]
    assert by_id(page, "wind-row").get_attribute("hidden") is None or "wind_from_deg" not in flight
    assert (by_id(page, "wind-row").get_attribute("hidden") is None) == ("wind_from_deg" in flight)
    assert (by_id(page, "mission-field").get_attribute("hidden") is None) == ("mission" in flight)
    assert (by_id(page, "turbulence-field").get_attribute("hidden") is None) == (
        "turbulence" in flight
    )


def distance_to_polyline(p, line) -> float:
    a, b = np.array(line[:-1]), np.array(line[1:])
    d = b - a
    t = np.clip(((np.array(p) - a) * d).sum(1) / np.maximum((d * d).sum(1), 1e-12), 0, 1)
    return float(np.hypot(*(a + t[:, None] * d - p).T).min())


@pytest.mark.browser
@needs_chromium
def test_a_planned_infeasible_path_shows_where_it_breaks(page, tmp_path):
    if not js(page, "return window.uavplan.features.init.includes('random')"):
        pytest.skip("the service has no init option: short runs start from the route stage")
    choose(page, "algorithm", "de")
    choose(page, "init", "random")  # DE for 300 FEs from a random start ends infeasible
    plan = plan_in_page(page, "paper-table3", max_fe=300)
    if "violations" not in plan:
        pytest.skip("the service's plan document has no violations yet (h10)")
    assert not plan["feasible"] and plan["violations"]
    n = len(plan["violations"])
    path = polyline_points(page, "path-line")
    for view in ("map", "profile"):
        labels = [m.text for m in page.find_elements("css selector", f"#{view} .plan-violation")]
        assert labels == [f"P{k + 1}" for k in range(n)], view
    for centre in marker_centres(page, "#map .plan-violation"):
        assert distance_to_polyline(centre, path) < 1.5, "each marker sits on the path"
    rows = page.find_elements("css selector", "#plan-violations tbody tr")
    assert [r.text.split()[:2] for r in rows] == [
        [f"P{k + 1}", f"{v['constraint']}:"] for k, v in enumerate(plan["violations"])
    ]
    by_id(page, "export-btn").click()
    warning = wait(
        page, lambda d: by_id(d, "export-warning").is_displayed() and by_id(d, "export-warning")
    )
    assert f"P1–P{n} on the map" in warning.text
    shot(page, tmp_path, "planned-infeasible")
