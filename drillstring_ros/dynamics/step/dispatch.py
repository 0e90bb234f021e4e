"""A compiled kernel's specialization for a run's records, called without per-call typing.

numba's dispatcher works out the type of every argument at every call: for the step's records
(named tuples, about a hundred arrays and numbers in all) that costs more than a step of the
paper's model (a zero-step ``run_steps`` call 26-66 us through the dispatcher, 6-21 us
specialized). A run's records keep their types for the run, so ``Specialized`` types them once
(numba's ``typeof`` of each argument, as the dispatcher does), takes the kernel's
specialization for those types (compiled or loaded from numba's cache, ``Dispatcher.compile``)
and calls its entry point directly, which only unboxes the arguments.
"""

from __future__ import annotations

import importlib

from numba import typeof
from numba.core.typing.typeof import Purpose


class Specialized:
    """``kernel`` called through its specialization for the types of the arguments of its
    first call (``retype`` when they may have changed: new records)."""

    def __init__(self, kernel) -> None:
        self.kernel = kernel
        self._entry = None

    def retype(self) -> None:
        """Take the specialization afresh at the next call."""
        self._entry = None

    def __deepcopy__(self, memo: dict) -> Specialized:
        """A copy of a simulator specializes afresh (its copied arrays are new objects)."""
        return Specialized(self.kernel)

    def __reduce__(self):
        """Pickled by the kernel's name (a worker process imports it, numba's cache compiles
        nothing): a copy of a simulator sent to another process."""
        fn = self.kernel.py_func
        return _by_name, (fn.__module__, fn.__qualname__)

    def __call__(self, *args):
        entry = self._entry
        if entry is None:
            types = tuple(typeof(a, Purpose.argument) for a in args)
            entry = self._entry = self.kernel.compile(types)
        return entry(*args)


def _by_name(module: str, name: str) -> Specialized:
    """The Specialized of kernel ``name`` of ``module`` (``Specialized.__reduce__``)."""
    return Specialized(getattr(importlib.import_module(module), name))
