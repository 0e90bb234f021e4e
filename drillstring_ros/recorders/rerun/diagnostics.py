"""The /diagnostics values of a run as rerun entities: numbers as scalar series, texts as text
logs, a non-empty ``message`` on ``diagnostics/message`` (``level`` is not plotted)."""

from __future__ import annotations

import re
from collections.abc import Iterator

from drillstring_ros.stream import DiagnosticValues, diagnostic_number

_UNSAFE = re.compile(r'[^A-Za-z0-9_./-]')  # entity-path characters rerun takes unescaped


def diagnostic_entities(rr, values: DiagnosticValues) -> Iterator[tuple[str, object]]:
    """(entity path, archetype) of each of ``values`` (the flat diagnostics of the run)."""
    message = str(values.get('message', ''))
    if message:
        yield 'diagnostics/message', rr.TextLog(message)
    for key, value in values.items():
        if key in ('level', 'message'):
            continue
        number = diagnostic_number(value)
        entity = 'diagnostics/' + _UNSAFE.sub('_', key)
        yield entity, rr.TextLog(str(value)) if number is None else rr.Scalars(number)
