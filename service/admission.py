"""Room for heavy requests: an async limit on the work a replica does at once, by weight.

A million-point sweep holds about a gigabyte while it is evaluated, answered and drawn; a
request waits on the event loop (holding no worker thread) until its weight fits, and is
answered 503 with Retry-After if it does not fit in time, so that memory and the thread pool
stay bounded however many arrive.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from service.problems import ProblemError


class WeightedLimiter:
    """At most ``capacity`` units of work at once, each request taking its ``weight``
    (at most ``capacity``), first come first served."""

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self.used = 0
        self._changed: asyncio.Condition | None = None
        self._loop: asyncio.AbstractEventLoop | None = None

    def _condition(self) -> asyncio.Condition:
        # Made in the running loop on first use, and again in a new loop (a server has one;
        # tests start one per test): asyncio's primitives belong to one loop.
        loop = asyncio.get_running_loop()
        if self._changed is None or self._loop is not loop:
            self._changed, self._loop = asyncio.Condition(), loop
        return self._changed

    @asynccontextmanager
    async def hold(self, weight: int, wait: float, what: str) -> AsyncIterator[None]:
        """Hold ``weight`` units for the block, waiting at most ``wait`` seconds for them;
        a 503 problem naming ``what`` if they do not come."""
        weight = min(weight, self.capacity)
        changed = self._condition()
        async with changed:
            try:
                await asyncio.wait_for(
                    changed.wait_for(lambda: self.used + weight <= self.capacity), wait
                )
            except TimeoutError:
                raise ProblemError(
                    503,
                    f"{what}: the service is busy with other sweeps ({self.used:,} of "
                    f"{self.capacity:,} cases in flight); try again shortly.",
                    headers={"Retry-After": "5"},
                ) from None
            self.used += weight
        try:
            yield
        finally:
            async with changed:
                self.used -= weight
                changed.notify_all()
