"""Many calibrations against one solver model, their model calls run together a round at a time.

A coverage test fits the same model to many noise draws. Each fit alone asks the solver for a
few designs at a time (the designs at theta and at theta +- h), so its cost is the solver's
per-call overhead more than its arithmetic. Here every draw's ``hipwear.calibrate`` runs on a
thread of its own with a proxy of one shared ``KernelModel``: a proxy's call waits until every
live fit has asked (or ended), then the main thread runs the union of the requests as one
``KernelModel`` call (one ``run_designs``: full batches) and hands each fit its series. The
fits are unchanged: each asks for what it would ask alone, in the same order, and gets the
solver's series for it (``KernelModel`` caches by request; a batch's designs equal their lone
runs, tests/kernels/test_batch.py). ``test_calibration.py`` checks one draw against a plain
``hipwear.calibrate`` call.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from typing import Any

from hipwear.calibration import KernelModel, Series

Request = tuple[int, tuple[float, ...]]


class _Member:
    """The model one fit sees: ``__call__`` blocks until the round that serves it ran."""

    def __init__(self, lock: Lockstep, index: int) -> None:
        self.lock, self.index = lock, index

    def __call__(self, requests: Sequence[Request]) -> list[Series]:
        return self.lock.ask(self.index, list(requests))


class Lockstep:
    def __init__(self, model: KernelModel) -> None:
        self.model = model
        self.rounds = 0
        self._cond = threading.Condition()
        self._asked: dict[int, list[Request]] = {}
        self._served: dict[int, list[Series]] = {}
        self._live = 0

    def ask(self, index: int, requests: list[Request]) -> list[Series]:
        with self._cond:
            self._asked[index] = requests
            self._cond.notify_all()
            self._cond.wait_for(lambda: index in self._served)
            return self._served.pop(index)

    def run(self, fits: Sequence[Callable[[Any], Any]]) -> list[Any]:
        """``fit(model)`` for each fit, on threads; the solver runs on this thread only."""
        results: list[Any] = [None] * len(fits)
        errors: list[BaseException] = []

        def body(i: int) -> None:
            try:
                results[i] = fits[i](_Member(self, i))
            except BaseException as exc:  # re-raised below, on the calling thread
                errors.append(exc)
            finally:
                with self._cond:
                    self._live -= 1
                    self._cond.notify_all()

        self._live = len(fits)
        threads = [threading.Thread(target=body, args=(i,), daemon=True) for i in range(len(fits))]
        for t in threads:
            t.start()
        while True:
            with self._cond:
                self._cond.wait_for(lambda: self._live == len(self._asked))
                if self._live == 0:
                    break
                asked = dict(self._asked)
                self._asked.clear()
            union = [r for requests in asked.values() for r in requests]
            series = self.model(union)  # one call: the model dedups and batches
            by_request = dict(zip(union, series, strict=True))
            self.rounds += 1
            with self._cond:
                for i, requests in asked.items():
                    self._served[i] = [by_request[r] for r in requests]
                self._cond.notify_all()
        for t in threads:
            t.join()
        if errors:
            raise errors[0]
        return results
