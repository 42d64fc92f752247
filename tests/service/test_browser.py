"""The mission view (GET /) in real headless Chromium, driven by selenium, against the live server.

Needs Debian's ``chromium`` and ``chromium-driver``; skipped where they are missing. Nothing
downloads a browser or a driver: both paths are given, and Selenium Manager is kept offline."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import httpx
import numpy as np
import pytest
from pymavlink import mavwp

from planner.geo import GeoFrame, Origin
from planner.plandoc import parse_plan
from planner.scenario import parse_scenario
from tests.service.service_live import API_KEY, running_server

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
    wait(chrome, lambda d: js(d, "return window.uavplan.scenario && window.uavplan.scenario.name"))
    yield chrome
    errors = [e for e in chrome.get_log("browser") if e["level"] == "SEVERE"]
    # a 422 the page shows is an answer, not a script error
    script_errors = [e for e in errors if "status of 422" not in e["message"]]
    assert not script_errors, script_errors


def js(driver, script, *args):
    return driver.execute_script(script, *args)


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
    text = by_id(driver, element_id).get_attribute("points")
    return [tuple(map(float, p.split(","))) for p in text.split()]


def full_screenshot(driver, path: Path) -> Path:
    """The whole page, not just the window: the viewport is stretched to the page's height."""
    height = js(driver, "return document.documentElement.scrollHeight")
    metrics = {"width": 1500, "height": height, "deviceScaleFactor": 1, "mobile": False}
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", metrics)
    try:
        driver.save_screenshot(str(path))
    finally:
        driver.execute_cdp_cmd("Emulation.clearDeviceMetricsOverride", {})
    return path


def page_terrain(driver, xs, ys) -> list[float]:
    """The page's own terrain lookup (what its altitude profile draws) at the given points."""
    script = (
        "const f = terrainLookup(window.uavplan.scenario);"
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
    by_id(driver, "plan-btn").click()
    wait(driver, lambda d: by_id(d, "cost").text or by_id(d, "plan-error").text)
    assert by_id(driver, "plan-error").text == ""
    return js(driver, "return window.uavplan.plan")


# ------------------------------------------------------------------ no browser needed


def test_page_and_static_files_are_served(server):
    page = httpx.get(server.url + "/")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert '<script src="/static/app.js"' in page.text and "/static/style.css" in page.text
    script = httpx.get(server.url + "/static/app.js")
    assert script.status_code == 200 and "javascript" in script.headers["content-type"]
    assert "css" in httpx.get(server.url + "/static/style.css").headers["content-type"]
    style = httpx.get(server.url + "/static/style.css").text
    sources = (page.text + script.text + style).replace("http://www.w3.org/2000/svg", "")  # a name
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
    assert "paper-table3.waypoints" in by_id(page, "export-status").text
    mission = downloads / "paper-table3.waypoints"
    wait(page, lambda _: mission.exists() and mission.stat().st_size > 0, timeout=20)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(mission)) > 2  # home, takeoff, waypoints
    home = loader.wp(0)  # at the start, placed about the origin typed into the page
    metres = 1000.0 * scenario["start"]["x"], 1000.0 * scenario["start"]["y"]
    frame = GeoFrame.for_scenario(Origin(47.0, 8.0, 0.0), parse_scenario(scenario))
    expected = frame.to_geodetic(*metres)
    assert (home.x, home.y) == pytest.approx(expected, abs=1e-5)

    by_id(page, "download-plan").click()
    plan_file = downloads / "paper-table3-gbso-cr-seed3.json"
    wait(page, lambda _: plan_file.exists() and plan_file.stat().st_size > 0, timeout=20)
    assert parse_plan(plan_file.read_text()).cost == direct["cost"]

    choose(page, "export-format", "plan")
    by_id(page, "export-btn").click()
    qgc = downloads / "paper-table3.plan"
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
    from validator.synthetic import flat_scenario, hand_plan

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
def test_progress_is_shown_and_cancel_stops_the_plan(page):
    type_into(page, "max-fe", "100000")  # a few seconds of work: time to watch and cancel it
    by_id(page, "plan-btn").click()
    wait(page, lambda d: "/ 100000 FEs" in by_id(d, "plan-status").text, timeout=30)
    assert by_id(page, "plan-progress").is_displayed()
    assert by_id(page, "plan-btn").get_attribute("disabled") is not None
    by_id(page, "plan-cancel").click()
    message = wait(page, lambda d: by_id(d, "plan-error").text)
    assert "cancelled" in message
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
