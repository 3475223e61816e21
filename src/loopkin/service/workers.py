"""Several worker processes behind one listening socket, each new connection handed to the least busy worker.

uvicorn's own ``--workers`` lets the workers share the listening socket, and the worker that wakes first accepts
every waiting connection (asyncio accepts in bursts): under load one worker served nearly all requests. Giving each
worker its own ``SO_REUSEPORT`` socket lets the kernel spread connections by a hash of their addresses, which is
even only on average: measured over 200 trials each, 2 connections landed on the same worker 93 times, 4
connections 3 + 1 or 4 + 0 120 times, and a worker holding both of two clients' keep-alive connections answers
each at half speed while the other worker idles.

So here the supervisor process accepts and passes each connection (its file descriptor, over a Unix socket pair,
``SCM_RIGHTS``) to the worker that holds the fewest open connections; a worker writes one byte back on the same
pair when a connection closes. Workers run uvicorn's server on connections they are handed instead of on a
listening socket; restarts (a dead worker, SIGHUP) and SIGINT/SIGTERM are uvicorn's supervisor's, reused.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import selectors
import signal
import socket
import sys
import threading
from typing import Any

from uvicorn.config import STARTUP_FAILURE, Config
from uvicorn.server import Server
from uvicorn.supervisors.multiprocess import Multiprocess, Process

from loopkin.service import protocol

logger = logging.getLogger("uvicorn.error")
#: The byte a worker sends back when one of its connections has closed.
CLOSED = b"-"


class HandedServer(Server):
    """uvicorn's server on the connections the supervisor hands over the Unix socket ``sockets[0]``."""

    async def startup(self, sockets: list[socket.socket] | None = None) -> None:
        await self.lifespan.startup()
        if self.lifespan.should_exit:
            sys.exit(STARTUP_FAILURE)
        assert sockets is not None and len(sockets) == 1
        channel = sockets[0]
        channel.setblocking(False)
        config = self.config
        loop = asyncio.get_running_loop()

        def create_protocol(_loop: asyncio.AbstractEventLoop | None = None) -> asyncio.Protocol:
            return config.http_protocol_class(  # type: ignore[call-arg]
                config=config, server_state=self.server_state, app_state=self.lifespan.state, _loop=_loop
            )

        def closed() -> None:
            with contextlib.suppress(OSError):  # a full pair (supervisor stuck) or one closed at shutdown
                channel.send(CLOSED)

        pending: set[asyncio.Task[Any]] = set()  # the hand-overs under way (a task without a reference may vanish)

        def handed() -> None:
            while True:
                try:
                    message, fds, _, _ = socket.recv_fds(channel, 256, 64)
                except BlockingIOError:
                    return
                if not message:  # the supervisor is gone
                    loop.remove_reader(channel.fileno())
                    return
                for fd in fds:
                    sock = socket.socket(fileno=fd)
                    task = loop.create_task(loop.connect_accepted_socket(create_protocol, sock))
                    pending.add(task)
                    task.add_done_callback(pending.discard)

        protocol.connection_closed = closed
        loop.add_reader(channel.fileno(), handed)
        self._channel = channel
        self.servers = []
        self.started = True

    async def shutdown(self, sockets: list[socket.socket] | None = None) -> None:
        channel = getattr(self, "_channel", None)
        if channel is not None:
            asyncio.get_running_loop().remove_reader(channel.fileno())
            protocol.connection_closed = None
        await super().shutdown(sockets)


class HandedProcess(Process):
    """A uvicorn worker process that runs :class:`HandedServer`."""

    @property
    def server(self) -> Server:
        if self._server is None:
            self._server = HandedServer(config=self.config)
        return self._server


class Dispatcher(Multiprocess):
    """uvicorn's supervisor (signals, dead workers restarted, SIGHUP), with a thread that accepts on ``listener``
    and hands each connection to the worker with the fewest open connections."""

    def __init__(self, config: Config, listener: socket.socket) -> None:
        super().__init__(config, sockets=[])
        self.listener = listener
        listener.listen(config.backlog)
        self.pairs = [socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM) for _ in range(config.workers)]
        self.open = [0] * config.workers  # open connections per worker, as far as the supervisor knows
        self.stopped_by: int | None = None  # the signal that stopped the server, if one did

    def _process(self, idx: int) -> Process:
        process = HandedProcess(self.config, [self.pairs[idx][1]])
        process.start()
        return process

    def init_processes(self) -> None:
        self.processes = [self._process(idx) for idx in range(len(self.pairs))]
        threading.Thread(target=self._dispatch, name="loopkin-dispatch", daemon=True).start()

    def _dispatch(self) -> None:
        selector = selectors.DefaultSelector()
        self.listener.setblocking(False)
        selector.register(self.listener, selectors.EVENT_READ, None)
        for idx, (ours, _) in enumerate(self.pairs):
            selector.register(ours, selectors.EVENT_READ, idx)
        while not self.should_exit.is_set():
            for key, _ in selector.select(timeout=0.5):
                if key.data is not None:  # a worker's connections closed
                    with contextlib.suppress(BlockingIOError):
                        self.open[key.data] = max(0, self.open[key.data] - len(self.pairs[key.data][0].recv(4096)))
                    continue
                try:
                    conn, _ = self.listener.accept()
                except (BlockingIOError, InterruptedError):
                    continue
                except OSError:  # the listener was closed: stopping
                    return
                with conn:
                    idx = min(range(len(self.open)), key=self.open.__getitem__)
                    socket.send_fds(self.pairs[idx][0], [b"c"], [conn.fileno()])
                    self.open[idx] += 1

    def keep_subprocess_alive(self) -> None:
        for idx, process in enumerate(self.processes):
            if self.should_exit.is_set() or process.is_alive(timeout=self.config.timeout_worker_healthcheck):
                continue
            process.kill()
            process.join()
            if process.exitcode == STARTUP_FAILURE:
                logger.error(f"Child process [{process.pid}] failed to start, stopping the parent process.")
                self.should_exit.set()
                return
            logger.info(f"Child process [{process.pid}] died")
            self.open[idx] = 0
            self.processes[idx] = self._process(idx)

    def restart_all(self) -> None:
        """SIGHUP: replace each worker in turn (its connections end with it)."""
        for idx, old in enumerate(self.processes):
            if self.should_exit.is_set():
                return
            old.terminate()
            old.join()
            self.open[idx] = 0
            self.processes[idx] = self._process(idx)

    def handle_int(self) -> None:
        self.stopped_by = signal.SIGINT
        super().handle_int()

    def handle_term(self) -> None:
        self.stopped_by = signal.SIGTERM
        super().handle_term()

    def handle_ttin(self) -> None:
        logger.warning("SIGTTIN ignored: the number of workers is fixed when loopkin serve starts")

    def handle_ttou(self) -> None:
        logger.warning("SIGTTOU ignored: the number of workers is fixed when loopkin serve starts")

    def run(self) -> None:
        try:
            super().run()
        finally:
            for ours, theirs in self.pairs:
                ours.close()
                theirs.close()
