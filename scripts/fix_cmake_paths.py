"""Rewrite the wheel build machine's Python and numpy include paths in the ROS wheels' cmake files.

The ``ros-*`` wheels ship ``share/*/cmake/*.cmake`` export files whose include directories name
the interpreter that built them (``/opt/python/cp311-cp311/include/python3.11`` and its numpy).
CMake refuses a target whose interface includes a non-existent path, so building any rosidl
package against the venv fails until they point at this interpreter's headers and numpy.

Usage: ``<venv>/bin/python scripts/fix_cmake_paths.py <venv>``; idempotent, prints a count.
"""

from __future__ import annotations

import re
import sys
import sysconfig
from pathlib import Path

import numpy

PYTHON_INCLUDE = re.compile(r'/opt/python/[^;"\s]*?/include/python3\.\d+t?')
NUMPY_INCLUDE = re.compile(r'/opt/python/[^;"\s]*?/site-packages/numpy/(?:_core|core)/include')


def fix_text(text: str, python_include: str, numpy_include: str) -> str:
    """The cmake text with the foreign include paths replaced by the given ones."""
    text = NUMPY_INCLUDE.sub(numpy_include, text)
    return PYTHON_INCLUDE.sub(python_include, text)


def fix_prefix(prefix: Path, python_include: str, numpy_include: str) -> int:
    """Rewrite every cmake file under ``prefix/share``; returns how many files changed."""
    changed = 0
    for path in sorted(prefix.glob('share/*/cmake/*.cmake')):
        text = path.read_text()
        fixed = fix_text(text, python_include, numpy_include)
        if fixed != text:
            path.write_text(fixed)
            changed += 1
    return changed


def main(argv: list[str]) -> int:
    """Fix the prefix given as the only argument (default: this interpreter's prefix)."""
    prefix = Path(argv[0] if argv else sys.prefix).resolve()
    python_include = sysconfig.get_paths()['include']
    if not (Path(python_include) / 'Python.h').is_file():
        print(
            f'error: Python.h not found in {python_include}: install the Python development '
            'headers (Debian/Ubuntu: apt-get install python3-dev)',
            file=sys.stderr,
        )
        return 1
    changed = fix_prefix(prefix, python_include, numpy.get_include())
    print(f'fix_cmake_paths: {changed} cmake file(s) rewritten under {prefix}/share')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
