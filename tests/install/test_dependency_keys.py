"""package.xml on a real Jazzy system: every key resolves with rosdep on Ubuntu 24.04, and every
third-party module that drillstring_ros and launch/ import is declared there, in
requirements-jazzy.txt or in the README's Jazzy section.

The rosdep rules are a fixture (rosdep_keys.yaml) extracted from a rosdistro commit by
scripts/extract_rosdep_keys.py; the imports are read from the source with ast, not by importing.
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

import pytest
import yaml
from conftest import REPO

sys.path.insert(0, str(REPO / 'scripts'))
import extract_rosdep_keys  # noqa: E402

FIXTURE = yaml.safe_load((Path(__file__).parent / 'rosdep_keys.yaml').read_text())
KEYS: dict[str, dict | None] = FIXTURE['keys']
WORKSPACE_PACKAGES = {'drillstring_ros', 'drillstring_msgs'}
# Ubuntu 24.04 has no such apt package although a rosdep key maps to it (python3-numba exists
# for jammy and for releases after noble).
NOBLE_MISSING_APT = {'python3-numba'}
# Import name -> the rosdep key that provides it, where the two names differ.
IMPORT_KEYS = {
    'numpy': 'python3-numpy',
    'scipy': 'python3-scipy',
    'yaml': 'python3-yaml',
    'matplotlib': 'python3-matplotlib',
    'tqdm': 'python3-tqdm',
    'mcap': 'mcap-ros2-support',
    'mcap_ros2': 'mcap-ros2-support',
    # The chunk compressors of the MCAP writer: dependencies of mcap (Requires-Dist).
    'zstandard': 'mcap-ros2-support',
    'lz4': 'mcap-ros2-support',
}
# Import name -> its PyPI distribution in requirements-jazzy.txt (no rosdep key on noble).
PIP_ONLY = {'numba': 'numba', 'llvmlite': 'llvmlite'}  # llvmlite: numba's, pinned with it
# Import name -> what the README's Jazzy section installs: an apt package of noble that has no
# rosdep key, or an optional dependency imported lazily by one feature.
README_ONLY = {
    'threadpoolctl': 'python3-threadpoolctl',
    'rerun': 'rerun-sdk',
    'pyarrow': 'rerun-sdk',  # rerun-sdk depends on it; imported with the rerun recorder only
    'distributed': 'dask[distributed]',
    'gymnasium': 'gymnasium==1.4.0',  # the envs only (drillstring_ros.envs)
}


def declared_keys() -> set[str]:
    return {k for m in extract_rosdep_keys.MANIFESTS for k in manifest(m)}


def manifest(name: str) -> list[str]:
    return extract_rosdep_keys.manifest_keys(REPO / name)


def third_party_imports() -> dict[str, str]:
    """Top-level module -> one file of drillstring_ros or launch/ that imports it (stdlib left
    out)."""
    found: dict[str, str] = {}
    for path in sorted(
        [*(REPO / 'drillstring_ros').rglob('*.py'), *(REPO / 'launch').glob('*.py')]
    ):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split('.')[0]
                if top not in sys.stdlib_module_names and top not in WORKSPACE_PACKAGES:
                    found.setdefault(top, str(path.relative_to(REPO)))
    return found


def requirement_names(path: Path) -> dict[str, str]:
    """Distribution name (lower case) -> its pinned version, of a requirements file."""
    pins = {}
    for line in path.read_text().splitlines():
        line = line.split('#')[0].strip()
        if line:
            name, version = line.split('==')
            pins[name.strip().lower()] = version.strip()
    return pins


def jazzy_readme_section() -> str:
    text = (REPO / 'README.md').read_text()
    match = re.search(r'^## On a real ROS 2 Jazzy install.*?(?=^## )', text, re.M | re.S)
    assert match, 'README.md has no section "On a real ROS 2 Jazzy install"'
    return match.group(0)


@pytest.mark.parametrize('manifest_name', extract_rosdep_keys.MANIFESTS)
def test_every_key_of_the_manifest_resolves_on_ubuntu_noble(manifest_name: str) -> None:
    for key in manifest(manifest_name):
        if key in WORKSPACE_PACKAGES:
            continue
        assert key in KEYS, f'{key}: not in the fixture: run scripts/extract_rosdep_keys.py'
        rule = KEYS[key]
        assert rule is not None, f'{key}: rosdep has no such key'
        if 'jazzy' in rule:
            continue
        ubuntu = rule['ubuntu']
        assert ubuntu, f'{key}: no Ubuntu rule'
        if isinstance(ubuntu, dict) and 'pip' not in ubuntu:
            ubuntu = ubuntu.get('noble', ubuntu.get('*'))
        assert ubuntu, f'{key}: no rule for noble'
        if isinstance(ubuntu, list):
            assert not NOBLE_MISSING_APT & set(ubuntu), f'{key}: {ubuntu} is not in noble'


def test_the_fixture_names_its_rosdistro_commit() -> None:
    assert re.fullmatch(r'[0-9a-f]{40}', FIXTURE['source']['commit'])


def test_the_keys_left_out_are_those_that_do_not_resolve_on_noble() -> None:
    assert KEYS['python3-threadpoolctl'] is None
    assert KEYS['python3-numba'] == {'ubuntu': ['python3-numba']}
    assert not {'python3-numba', 'python3-threadpoolctl'} & declared_keys()


def test_every_third_party_import_is_declared() -> None:
    declared = declared_keys()
    pip_pins = requirement_names(REPO / 'requirements-jazzy.txt')
    section = jazzy_readme_section()
    for module, where in third_party_imports().items():
        if module in PIP_ONLY:
            assert PIP_ONLY[module] in pip_pins, f'{module} ({where}): not in requirements-jazzy'
        elif module in README_ONLY:
            assert README_ONLY[module] in section, f'{module} ({where}): not in the README'
        else:
            key = IMPORT_KEYS.get(module, module)
            assert key in declared, f'{module} ({where}): {key} is not in package.xml'


def test_the_pip_only_set_is_what_the_noble_environment_tests() -> None:
    jazzy = requirement_names(REPO / 'requirements-jazzy.txt')
    noble = requirement_names(REPO / 'requirements-noble.txt')
    assert jazzy and all(noble.get(name) == version for name, version in jazzy.items())
    assert noble['numpy'] == '1.26.4' and noble['scipy'] == '1.11.4'
    assert 'rerun-sdk' not in noble
