"""The C loops of the step (a plain shared library built with the package, no Python header):
the element loop of the forces (``element_kernel.c``) and the few-row matrix products
(``rows_product.c``). numba calls them by their symbols, so their callers stay in numba's
cache; the library's functions choose AVX2/FMA code or the baseline when it loads."""

from __future__ import annotations

from importlib.machinery import EXTENSION_SUFFIXES
from pathlib import Path

from llvmlite import binding
from numba import types

LIBRARY = '_native'


def library_path() -> Path:
    """The built library beside this module; ImportError naming the fix when it is missing."""
    here = Path(__file__).parent
    for suffix in EXTENSION_SUFFIXES:
        path = here / f'{LIBRARY}{suffix}'
        if path.is_file():
            return path
    raise ImportError(
        f'the compiled C loops ({LIBRARY}*.so) are not in {here}: build the package '
        '(make setup, pip install or colcon build; it needs a C compiler)'
    )


binding.load_library_permanently(str(library_path()))
_DOUBLES = types.CPointer(types.float64)
element_loop = types.ExternalFunction(
    'ds_element_forces',
    types.void(
        types.int64, types.int64, *[_DOUBLES] * 5, types.int64, types.int64, *[_DOUBLES] * 4
    ),
)
c_sincos = types.ExternalFunction(
    'ds_sincos', types.void(types.int64, _DOUBLES, _DOUBLES, _DOUBLES)
)
c_rows_product = types.ExternalFunction(
    'ds_rows_product', types.void(types.int64, types.int64, types.int64, *[_DOUBLES] * 3)
)
