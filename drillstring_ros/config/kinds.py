"""The field kinds of the configuration's dataclasses (numbers with a range, integers) and their
check, with the error every configuration problem raises (one line naming the key)."""

from __future__ import annotations

import math
import re
from dataclasses import field
from typing import Any

INF = math.inf


class ConfigError(ValueError):
    """A configuration value or key is not acceptable; the message names the key."""


def number(lo: float, hi: float = INF, *, lo_open: bool = False, hi_open: bool = False, unit=''):
    """A float field in [lo, hi] (ends open when told), in ``unit``."""
    return field(metadata={'range': (lo, hi, lo_open, hi_open), 'unit': unit})


def integer(lo: int, hi: int = 10**9):
    """An integer field in [lo, hi]."""
    return field(metadata={'range': (lo, hi, False, False), 'integer': True})


SHORT_NAME = re.compile(r'[A-Za-z0-9_.+-]{1,40}')


def shown(value: Any) -> str:
    """A value of a file as an error message may show it: numbers, booleans and short names as
    they are, anything else by its kind and size (an error never echoes a file's text)."""
    if value is None or isinstance(value, bool | int | float):
        return repr(value)
    if isinstance(value, str):
        return (
            repr(value) if SHORT_NAME.fullmatch(value) else f'a string of {len(value)} characters'
        )
    if isinstance(value, dict | list | tuple):
        return f'a {"mapping" if isinstance(value, dict) else "list"} of {len(value)} items'
    return f'a {type(value).__name__}'


def check_number(key: str, value: Any, meta: dict) -> float | int:
    """``value`` of key ``key`` as the number its field's metadata ``meta`` asks for;
    ConfigError (one line naming the key and the range) otherwise."""
    whole = meta.get('integer', False)
    if isinstance(value, str):
        try:
            value = float(value)  # YAML 1.1 reads 1e8 (no dot) as a string
        except ValueError:
            pass
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        kind = 'an integer' if whole else 'a number'
        raise ConfigError(f'{key}: expected {kind}, got {shown(value)}')
    if whole and not float(value).is_integer():
        raise ConfigError(f'{key}: expected an integer, got {shown(value)}')
    if not math.isfinite(value):
        raise ConfigError(f'{key}: must be finite, got {shown(value)}')
    lo, hi, lo_open, hi_open = meta['range']
    if (value < lo or (lo_open and value == lo)) or (value > hi or (hi_open and value == hi)):
        left = '(' if lo_open else '['
        right = ')' if hi_open else ']'
        unit = f' {meta["unit"]}' if meta.get('unit') else ''
        raise ConfigError(
            f'{key}: {shown(value)} is outside the allowed range {left}{lo}, {hi}{right}{unit}'
        )
    return int(value) if whole else float(value)
