"""The service's defaults that both the server runner (:mod:`loopkin.service.run`) and the HTTP protocol
(:mod:`loopkin.service.protocol`) read; light, so that the CLI imports it without uvicorn."""

#: Seconds a client has to send one whole request: request line, headers and body (slowloris) [s]; the default of
#: ``loopkin serve --request-timeout``, from its row of the parameter table (:mod:`loopkin.params.serve`).
from loopkin.params.serve import DEFAULT_REQUEST_TIMEOUT as DEFAULT_REQUEST_TIMEOUT
