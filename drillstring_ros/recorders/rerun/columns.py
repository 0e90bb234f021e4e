"""Columns of 1-D tensors (bar charts) for rerun's ``send_columns``.

rerun's Python SDK converts one tensor at a time (its tensor batches hold one tensor), so a bar
chart per lateral sample was one ``log`` call each, the recorder's largest cost per sample.
:func:`tensor_column` builds the arrow array of many equal-length 1-D float64 tensors at once,
in the layout rerun's own conversion gives (the tests compare them). The time columns are
simulation time as exact ns durations.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa


class ArrowBatch:
    """A ready arrow array as a rerun component batch (``as_arrow_array``)."""

    def __init__(self, array: pa.Array) -> None:
        self.array = array

    def as_arrow_array(self) -> pa.Array:
        return self.array


def tensor_type(rr) -> pa.DataType:
    """The arrow type of rerun's TensorData component."""
    one = rr.components.TensorDataBatch(rr.encodings.TensorData(array=np.zeros(1)))
    return one.as_arrow_array().type


def tensor_column(rr, rows: np.ndarray, kind: pa.DataType | None = None) -> pa.Array:
    """TensorData of each row of ``rows`` (n, m), float64, as one arrow array of n tensors."""
    kind = tensor_type(rr) if kind is None else kind
    rows = np.ascontiguousarray(rows, dtype=np.float64)
    n, m = rows.shape
    unit = np.arange(n + 1, dtype=np.int32)
    shape_type = kind.field('shape').type
    shape = pa.ListArray.from_arrays(unit, pa.array(np.full(n, m, dtype=np.uint64)), shape_type)
    names = pa.nulls(n, kind.field('names').type)
    union = kind.field('buffer').type
    children = [
        pa.ListArray.from_arrays(unit * m, pa.array(rows.ravel()), field.type)
        if field.name == 'F64'
        else pa.array([], field.type)
        for field in union
    ]
    code = union.type_codes[[field.name for field in union].index('F64')]
    buffers = [
        None,
        pa.py_buffer(np.full(n, code, dtype=np.int8)),
        pa.py_buffer(unit[:-1].copy()),
    ]
    buffer = pa.Array.from_buffers(union, n, buffers, children=children)
    return pa.StructArray.from_arrays([shape, names, buffer], fields=list(kind))


def duration_ns(times: np.ndarray) -> np.ndarray:
    """Simulation times (s) as exact ns durations, rounded as :func:`sim_duration`."""
    return np.rint(np.asarray(times) * 1e9).astype(np.int64).astype('timedelta64[ns]')


def sim_duration(t: float) -> np.timedelta64:
    """Simulation time (s) as an exact ns duration, rounded as the MCAP stamps are."""
    return np.timedelta64(round(float(t) * 1e9), 'ns')
