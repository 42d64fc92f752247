"""uvicorn's HTTP/1.1 protocol with a header timeout, which uvicorn itself lacks: a client
that connects and never finishes its request line and headers would hold its connection (and
a file descriptor) forever. The body's timeout is the application's (service.middleware)."""

from __future__ import annotations

import logging

from uvicorn.protocols.http.h11_impl import H11Protocol

log = logging.getLogger("uavplan.service")

REQUEST_TIMEOUT = (
    b"HTTP/1.1 408 Request Timeout\r\ncontent-type: text/plain\r\ncontent-length: 33\r\n"
    b"connection: close\r\n\r\nrequest headers not sent in time\n"
)


class HeaderTimeoutProtocol(H11Protocol):
    """Closes a connection whose request headers have not all arrived ``header_timeout_s``
    after it opened, or after its previous response (keep-alive idling is uvicorn's own,
    shorter, timeout)."""

    header_timeout_s = 10.0

    def connection_made(self, transport) -> None:
        super().connection_made(transport)
        self._header_timer = None
        self._arm_header_timer()

    def _arm_header_timer(self) -> None:
        self._disarm_header_timer()
        self._cycle_awaited = self.cycle
        self._header_timer = self.loop.call_later(self.header_timeout_s, self._headers_late)

    def _disarm_header_timer(self) -> None:
        if self._header_timer is not None:
            self._header_timer.cancel()
            self._header_timer = None

    def data_received(self, data: bytes) -> None:
        super().data_received(data)
        if self.cycle is not self._cycle_awaited:  # a new request's headers were parsed
            self._disarm_header_timer()

    def on_response_complete(self) -> None:
        super().on_response_complete()
        if not self.transport.is_closing():
            self._arm_header_timer()

    def connection_lost(self, exc) -> None:
        self._disarm_header_timer()
        super().connection_lost(exc)

    def _headers_late(self) -> None:
        self._header_timer = None
        if self.transport.is_closing() or self.cycle is not self._cycle_awaited:
            return
        log.info(
            "%s: request headers not complete within %g s; closing",
            self._peer(),
            self.header_timeout_s,
        )
        self.transport.write(REQUEST_TIMEOUT)
        self.transport.close()

    def _peer(self) -> str:
        return f"{self.client[0]}:{self.client[1]}" if self.client else "client"


def protocol_class(header_timeout_s: float) -> type[HeaderTimeoutProtocol]:
    attributes = {"header_timeout_s": header_timeout_s}
    return type("HeaderTimeoutProtocol", (HeaderTimeoutProtocol,), attributes)
