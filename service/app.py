"""The FastAPI application (docs/design.md section 7): ``create_app(settings)``."""

from __future__ import annotations

import asyncio
import logging
import re
from contextlib import asynccontextmanager

from fastapi import FastAPI
from uavplan.service.errors import install_error_handlers
from uavplan.service.jobs import JobStore
from uavplan.service.middleware import (
    ApiKeyMiddleware,
    BodyGuardMiddleware,
    MethodsMiddleware,
    ShutdownMiddleware,
)
from uavplan.service.parsing import ScenarioCache
from uavplan.service.pool import TaskPool
from uavplan.service.routes import export, geodetic, health, jobs, plan, scenarios, ui
from uavplan.service.schemas import (
    ExperimentRequest,
    ExportRequest,
    GeodeticRequest,
    PlanRequest,
    ValidateRequest,
)
from uavplan.service.settings import Settings

DESCRIPTION = """UAV path planning (GBSO-CR and baselines) over HTTP.

Synchronous `POST /plan` for quick plans; `POST /jobs/...` for work that outlasts a request.
Limits (FEs, sizes, time, pool) come from `UAVPLAN_*` settings."""


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or Settings()
    pool = TaskPool(settings)

    @asynccontextmanager
    async def lifespan(_: FastAPI):
        await pool.start()
        logging.getLogger("uvicorn.error").info(
            "uavplan: %s backend, %d workers + %d queued, max_fe %d, API key %s; timeouts: "
            "headers %g s, body %g s, request %g s, shutdown %g s",
            pool.backend_name,
            settings.workers,
            settings.queue_size,
            settings.max_fe,
            "required" if settings.api_key else "off",
            settings.header_timeout_s,
            settings.body_timeout_s,
            settings.request_timeout_s,
            settings.shutdown_timeout_s,
        )
        try:
            yield
        finally:
            await pool.close()

    app = FastAPI(
        title="uavplan",
        version="0.1.0",
        description=DESCRIPTION,
        lifespan=lifespan,
        separate_input_output_schemas=False,
    )
    app.state.settings = settings
    app.state.pool = pool
    app.state.jobs = JobStore(pool, settings)
    app.state.scenario_cache = ScenarioCache(settings.scenario_cache_bytes)
    app.state.parse_slots = asyncio.Semaphore(settings.parse_concurrency)
    install_error_handlers(app)
    for module in (health, scenarios, plan, jobs, export, geodetic, ui):
        app.include_router(module.router)
    app.add_middleware(
        BodyGuardMiddleware, limit=settings.max_body_bytes, timeout_s=settings.body_timeout_s
    )
    app.add_middleware(MethodsMiddleware, openapi=lambda: app.openapi())
    if settings.api_key:
        app.add_middleware(ApiKeyMiddleware, api_key=settings.api_key)
    app.add_middleware(ShutdownMiddleware)  # outermost: first
    _extend_openapi(
        app,
        [PlanRequest, ExportRequest, ValidateRequest, ExperimentRequest, GeodeticRequest],
        bearer=bool(settings.api_key),
    )
    return app


_RST = (
    (re.compile(r":(?:mod|class|func|data|meth|attr):`~?([^`]+)`"), r"`\1`"),
    (re.compile(r"``([^`]+)``"), r"`\1`"),
)


def _markdown(node) -> None:
    """Docstrings are reStructuredText; the OpenAPI document's descriptions are Markdown."""
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for key, value in list(items):
        if key == "description" and isinstance(value, str):
            for pattern, replacement in _RST:
                value = pattern.sub(replacement, value)
            node[key] = value
        elif isinstance(value, dict | list):
            _markdown(value)


def _extend_openapi(app: FastAPI, body_models: list, bearer: bool) -> None:
    """Add the models of bodies parsed by hand, and the API key scheme when there is one."""
    generate = app.openapi

    def openapi() -> dict:
        if app.openapi_schema:
            return app.openapi_schema
        schema = generate()
        components = schema.setdefault("components", {})
        models = components.setdefault("schemas", {})
        for model in body_models:
            js = model.model_json_schema(ref_template="#/components/schemas/{model}")
            for name, definition in js.pop("$defs", {}).items():
                models.setdefault(name, definition)
            models[model.__name__] = js
        _markdown(schema)
        if bearer:
            components["securitySchemes"] = {"bearer": {"type": "http", "scheme": "bearer"}}
            schema["security"] = [{"bearer": []}]
            schema["paths"]["/health"]["get"]["security"] = []
        return schema

    app.openapi = openapi
