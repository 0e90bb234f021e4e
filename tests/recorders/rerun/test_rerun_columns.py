"""Bar-chart columns: the arrow array of rerun's own one-tensor conversion, row by row, and the
profiles read back from an .rrd."""

from __future__ import annotations

import numpy as np
import pytest

rr = pytest.importorskip('rerun')

import synthetic as syn  # noqa: E402

from drillstring_ros.recorders.rerun.columns import tensor_column  # noqa: E402
from drillstring_ros.recorders.rerun.sink import RerunSink  # noqa: E402
from drillstring_ros.stream import Published, play  # noqa: E402


def one_tensor(values: np.ndarray):
    return rr.components.TensorDataBatch(rr.encodings.TensorData(array=values)).as_arrow_array()


@pytest.mark.parametrize('shape', [(1, 1), (3, 57), (40, 5)])
def test_each_row_equals_reruns_own_conversion(shape):
    rows = np.random.default_rng(7).normal(size=shape)
    column = tensor_column(rr, rows)
    assert len(column) == shape[0]
    for k, row in enumerate(rows):
        assert column[k : k + 1].equals(one_tensor(row))


def test_profiles_read_back_one_row_per_lateral_sample(tmp_path):
    path = tmp_path / 'bars.rrd'
    info = syn.run_info()
    events = list(syn.stream(info, 3.0))
    sink = RerunSink('save', path)
    sink.start(info)
    play([sink], events)
    sink.close()
    lateral = [e.sample for e in events if isinstance(e, Published) and e.lateral]
    rows = {}
    for chunk in rr.chunk.RrdReader(path).stream():
        if chunk.entity_path != '/lateral/radial' or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        times = batch.column(names.index('sim_time')).cast('int64').to_pylist()
        for name, key in (('BarChart:values', 'values'), ('BarChart:abscissa', 'abscissa')):
            column = batch.column(next(n for n in names if n.endswith(name))).to_pylist()
            for t, cell in zip(times, column, strict=True):
                (tensor,) = cell
                rows.setdefault(t, {})[key] = (tensor['shape'], tensor['buffer'])
    assert sorted(rows) == [round(s.time * 1e9) for s in lateral]
    for sample in lateral:
        row = rows[round(sample.time * 1e9)]
        assert row['values'] == ([len(info.node_x)], sample.radial.tolist())
        assert row['abscissa'] == ([len(info.node_x)], info.node_x.tolist())
