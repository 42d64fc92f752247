"""uavplan: plan safe, short and flyable UAV paths, fly them in JSBSim, export MAVLink missions.

The command line parses, dispatches to the package that does the work, and turns bad input
into one line on stderr and exit status 2. Exit 1 means the work ran but its answer is "no"
(an infeasible plan, a path the aircraft cannot fly).
"""

from __future__ import annotations

import argparse
import sys

from uavplan.planner.errors import UserError
from uavplan.planner.optimizers import ALGORITHMS

ALGORITHM_NAMES = tuple(ALGORITHMS)
MAX_FE = 10_000_000
ORIGIN_HELP = "LAT,LON,ALT of local (0, 0): degrees, degrees, metres above mean sea level"
EPILOG = (
    "Exit status: 0 success, 1 the answer is no (infeasible plan, not flyable), 2 bad input. "
    "SCENARIO is a scenario JSON file or a shipped name (paper-table3, valley)."
)


def _whole(text: str, minimum: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
    return value


def _positive_int(text: str) -> int:
    return _whole(text, 1)


def _seed(text: str) -> int:
    value = _whole(text, 0)
    if value >= 2**63:
        raise argparse.ArgumentTypeError(f"must be below 2**63, got {value}")
    return value


def _budget(text: str) -> int:
    value = _positive_int(text)
    if value > MAX_FE:
        raise argparse.ArgumentTypeError(f"{value} is absurd; at most {MAX_FE} evaluations")
    return value


def _port(text: str) -> int:
    value = _positive_int(text)
    if value > 65535:
        raise argparse.ArgumentTypeError(f"{value} is not a TCP port")
    return value


def _png(text: str) -> str:
    if not text.lower().endswith(".png"):
        raise argparse.ArgumentTypeError(f"{text!r}: the picture is written as PNG; name it .png")
    return text


def _algorithm_list(text: str) -> list[str]:
    return [name.strip() for name in text.split(",") if name.strip()]


class _Parser(argparse.ArgumentParser):
    """Bad arguments are one line on stderr and exit 2, like every other bad input."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _Help(argparse.HelpFormatter):
    """Name the default of every option that has one."""

    def _get_help_string(self, action):
        text = action.help or ""
        if action.default not in (None, False, argparse.SUPPRESS) and "%(default)" not in text:
            text += " (default: %(default)s)"
        return text


def _parser(sub, name: str, help: str) -> argparse.ArgumentParser:
    return sub.add_parser(
        name,
        help=help,
        description=help[0].upper() + help[1:] + ".",
        epilog=EPILOG,
        formatter_class=_Help,
    )


def _add_budget(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--max-fe", type=_budget, default=20000, help="function evaluations per run (the budget)"
    )


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="uavplan", description=__doc__.splitlines()[0], epilog=EPILOG)
    sub = parser.add_subparsers(
        dest="command", required=True, metavar="COMMAND", parser_class=_Parser
    )

    p = _parser(sub, "plan", "plan one path through the scenario's threats")
    p.add_argument("scenario", nargs="?", default="paper-table3", help="scenario file or name")
    p.add_argument("--algorithm", default="gbso-cr", choices=ALGORITHM_NAMES, help="optimizer")
    p.add_argument("--seed", type=_seed, default=1, help="random seed (same seed, same plan)")
    _add_budget(p)
    p.add_argument(
        "--init",
        default="routes",
        choices=("routes", "random"),
        help="initial population: seeded from the route stage's best corridor, or the paper's "
        "random one",
    )
    p.add_argument("--aircraft", help="take the turn and climb limits from this aircraft")
    p.add_argument("--out", help="write the plan document here (default: stdout)")
    p.add_argument("--plot", type=_png, help="write a PNG of the 2D map and 3D view here")

    _parser(sub, "schema", "print the scenario's JSON Schema")

    p = _parser(sub, "experiment", "run the paper's comparison: Table 5 and Figures 1-3")
    p.add_argument("scenario", nargs="?", default="paper-table3", help="scenario file or name")
    p.add_argument("--runs", type=_positive_int, default=25, help="seeded runs per algorithm")
    p.add_argument(
        "--algorithms",
        nargs="+",
        type=_algorithm_list,
        metavar="NAME",
        help="optimizers to compare, comma- or space-separated (default: all five: "
        f"{' '.join(ALGORITHM_NAMES)}); the reference is gbso-cr, or the first named",
    )
    _add_budget(p)
    p.add_argument(
        "--init",
        default="random",
        choices=("random", "routes"),
        help="initial population of every algorithm: the paper's random one, or seeded with "
        "the route stage's corridor (the same seed for all algorithms)",
    )
    p.add_argument("--workers", type=_positive_int, default=1, help="local worker processes")
    p.add_argument("--dask", metavar="ADDRESS", help="run on an existing Dask cluster instead")
    p.add_argument("--out", default="experiment", help="output folder")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an experiment in --out that ran with another scenario or budget",
    )

    p = _parser(sub, "validate", "fly a plan in JSBSim and judge whether it is flyable")
    p.add_argument("plan", metavar="PLAN.json")
    p.add_argument("--aircraft", default="c172x", help="aircraft profile")
    p.add_argument("--origin", help=f"{ORIGIN_HELP} (default: 47,8,0, mission.geo.DEFAULT_ORIGIN)")
    p.add_argument(
        "--wind",
        metavar="FROM_DEG/SPEED_MS",
        help="steady wind, e.g. 270/10 (from the west at 10 m/s; default: still air)",
    )
    p.add_argument(
        "--turbulence",
        default="none",
        metavar="none|light|moderate|severe",
        help="JSBSim's MIL-F-8785C turbulence",
    )
    p.add_argument(
        "--mission",
        metavar="FILE",
        help="fly this exported .waypoints or .plan file leg by leg, as an autopilot does, "
        "instead of the spline (needs the --origin it was exported at)",
    )
    p.add_argument("--out", help="write the report here (default: stdout)")

    p = _parser(sub, "aircraft", "probe an aircraft's limits in JSBSim")
    p.add_argument("name", help="aircraft profile (c172x, aerosonde)")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")

    p = _parser(sub, "export", "write a plan as a mission file for a ground station")
    p.add_argument("plan", metavar="PLAN.json")
    p.add_argument("--origin", required=True, help=ORIGIN_HELP)
    p.add_argument(
        "--format",
        default="wpl",
        choices=("wpl", "plan", "kml", "geojson"),
        help="QGC WPL 110, QGroundControl .plan, or KML / GeoJSON for Google Earth and QGIS",
    )
    p.add_argument(
        "--report",
        metavar="REPORT.json",
        help="the plan's flyability report (uavplan validate): refuse it when not flyable",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="export an infeasible or not flyable plan anyway (exit 1 refuses it otherwise)",
    )
    p.add_argument("--out", help="output file (default: stdout)")
    p.add_argument(
        "--tolerance", type=float, help="max deviation from the spline, m (default: radius / 2)"
    )
    p.add_argument(
        "--acceptance-radius",
        type=float,
        help="waypoint acceptance radius, m (default 50; written in whole metres, 1-255, as "
        "ArduPlane flies param2; smaller at waypoints where the turn would come too near a "
        "no-fly zone or terrain, as the notes say)",
    )
    p.add_argument("--max-items", type=_positive_int, default=700, help="mission size limit")
    p.add_argument("--end", default="loiter", choices=("loiter", "rtl", "land", "none"))
    p.add_argument(
        "--aircraft",
        help="profile whose cruise speed and turn the mission is fitted to (default: the "
        "acceptance radii allow for every profile; the .plan's cruise speed is the c172x's)",
    )

    p = _parser(sub, "upload", "send a mission (and its fence) to a vehicle over MAVLink")
    p.add_argument("file", metavar="FILE", help=".waypoints or .plan file")
    p.add_argument("--connect", required=True, help="pymavlink connection string")
    p.add_argument("--timeout", type=float, default=5.0, help="seconds per request")
    p.add_argument("--retries", type=_positive_int, default=5, help="re-sends per item")

    p = _parser(sub, "serve", "run the HTTP service and the mission view under uvicorn")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on")
    p.add_argument("--port", type=_port, default=8000, help="TCP port")
    return parser


def _plan(args):
    from uavplan.commands import plan_command

    return plan_command(args)


def _schema(args):
    from uavplan.commands import schema_command

    return schema_command(args)


def _experiment(args):
    from uavplan.commands import experiment_command

    return experiment_command(args)


def _validate(args):
    from uavplan.validator.commands import validate_command

    return validate_command(args)


def _aircraft(args):
    from uavplan.validator.commands import aircraft_command

    return aircraft_command(args)


def _export(args):
    from uavplan.mission.mavlink import export_command

    return export_command(args)


def _upload(args):
    from uavplan.mission.mavlink import upload_command

    return upload_command(args)


def _serve(args):
    from uavplan.service.commands import serve_command

    return serve_command(args)


# imported only when the subcommand runs, so `uavplan plan` starts without FastAPI or JSBSim
HANDLERS = {
    "plan": _plan,
    "schema": _schema,
    "experiment": _experiment,
    "validate": _validate,
    "aircraft": _aircraft,
    "export": _export,
    "upload": _upload,
    "serve": _serve,
}


def _join_negative_values(argv: list[str]) -> list[str]:
    """``--origin -33.9,151.2,10`` as written: argparse would take the value for an option."""
    joined: list[str] = []
    tokens = iter(argv)
    for token in tokens:
        if token in ("--origin", "--wind"):
            value = next(tokens, None)
            if value is not None and value.startswith("-") and value[1:2].isdigit():
                joined.append(f"{token}={value}")
                continue
            joined.append(token)
            if value is not None:
                joined.append(value)
            continue
        joined.append(token)
    return joined


def _refuse_empty_values(args) -> None:
    """``--origin=`` or ``--aircraft ''`` is a mistake, not a request for the default."""
    for name, value in vars(args).items():
        if value == "":
            raise UserError(f"{name}: empty; give a value (or leave the option out)")


def main(argv: list[str] | None = None) -> int:
    argv = _join_negative_values(sys.argv[1:] if argv is None else list(argv))
    args = build_parser().parse_args(argv)
    try:
        _refuse_empty_values(args)
        return int(HANDLERS[args.command](args) or 0)
    except UserError as err:
        print(f"uavplan {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"uavplan {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
