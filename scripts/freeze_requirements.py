"""Print the pinned requirements of a venv: every distribution pip installed from a wheel.

The ROS wheels also drop ``*.egg-info`` metadata of their inner Python packages (``rclpy``,
``std_msgs``, ...) that are not distributions on PyPI; ``pip freeze`` lists them and pinning them
breaks ``pip install -r``. Only ``*.dist-info`` entries with an ``INSTALLER`` file are kept.

Usage: ``<venv>/bin/python scripts/freeze_requirements.py > body-of-requirements.txt``
"""

from __future__ import annotations

import sys
from importlib import metadata

EXCLUDED = {'pip', 'drillstring-ros', 'drillstring_ros'}


def pinned() -> list[str]:
    """``name==version`` lines of the pip-installed distributions, sorted case-insensitively."""
    lines = set()
    for dist in metadata.distributions():
        path = getattr(dist, '_path', None)
        if path is None or path.suffix != '.dist-info' or not (path / 'INSTALLER').is_file():
            continue
        name = dist.metadata['Name']
        if name in EXCLUDED:
            continue
        lines.add(f'{name}=={dist.version}')
    return sorted(lines, key=str.lower)


if __name__ == '__main__':
    sys.stdout.write(''.join(f'{line}\n' for line in pinned()))
