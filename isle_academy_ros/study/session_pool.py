"""Where a study's independent sessions run: one after the other, on a local process pool
(``jobs`` at a time), or on a Dask distributed cluster given its scheduler's address. The
results come back in the order the sessions were given, whichever finished first, so a
study's table does not depend on where it ran (each session carries its own seed).

A Dask cluster runs what its clients send it (pickled functions): start its scheduler
on localhost or a private network only (``dask scheduler --host 127.0.0.1``), and its
workers from this project's venv with one thread each (``.venv/bin/dask worker ADDRESS
--nthreads 1``: a session is one busy Python thread).
"""
from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator

__all__ = ['SessionPoolError', 'run_all', 'CONNECT_TIMEOUT_S']

#: How long a client waits for the scheduler before it gives up.
CONNECT_TIMEOUT_S = 10.0


class SessionPoolError(RuntimeError):
    """The sessions cannot be sent where they were meant to run."""


def run_all(fn: Callable, *columns: Iterable, jobs: int = 1, scheduler: str | None = None,
            connect_timeout_s: float = CONNECT_TIMEOUT_S) -> Iterator:
    """``fn(a, b, ...)`` for each row of ``columns`` (as :func:`map`), yielded in order:
    on the Dask scheduler at ``scheduler`` (``tcp://host:port``) when given, else
    ``jobs`` at a time in local processes (1: here, one after the other). ``fn`` must be a
    module-level function (it is pickled to the workers). SessionPoolError when the
    scheduler does not answer within ``connect_timeout_s``."""
    if scheduler:
        yield from _on_dask(fn, columns, scheduler, connect_timeout_s)
    elif jobs == 1:
        yield from map(fn, *columns)
    else:
        from concurrent.futures import ProcessPoolExecutor
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            yield from pool.map(fn, *columns)


def _on_dask(fn: Callable, columns: tuple[Iterable, ...], scheduler: str,
             timeout_s: float) -> Iterator:
    from distributed import Client
    try:
        client = Client(scheduler, timeout=timeout_s, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as err:
        raise SessionPoolError(f'cannot reach the Dask scheduler at {scheduler}: '
                               f'{err}') from None
    try:
        # pure=False: two equal rows are two sessions, not one result shared
        futures = client.map(fn, *columns, pure=False)
        for future in futures:
            yield future.result()
    finally:
        client.close()
