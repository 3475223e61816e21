"""The service's defaults that both the server runner (:mod:`loopkin.service.run`) and the HTTP protocol
(:mod:`loopkin.service.protocol`) read; light, so that the CLI imports it without uvicorn."""

#: Seconds a client has to send one whole request: request line, headers and body (slowloris) [s].
DEFAULT_REQUEST_TIMEOUT = 10.0
