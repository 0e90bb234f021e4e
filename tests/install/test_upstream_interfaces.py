"""interfaces/: the upstream interface packages built into the venv are the releases' own.

- every definition file of interfaces/simulation_interfaces is the file of the 1.5.1 release,
  byte for byte: its git blob id is the one ``git ls-tree 1.5.1`` lists in
  ros-simulation/simulation_interfaces;
- the Python types the venv imports have the fields, types and constants that rosidl's own
  parser reads from those files;
- each built type hash is what rosidl's hash function computes from the type description the
  build installed, and the hashes are pinned: a ROS install builds the same files with the same
  generator, so it has the same hashes (no list of official hashes is published).
"""

from __future__ import annotations

import hashlib
import importlib
import json

import pytest
from conftest import REPO, VENV

rosidl_parser = pytest.importorskip('rosidl_adapter.parser')
type_description = pytest.importorskip('rosidl_generator_type_description')

PACKAGE = REPO / 'interfaces' / 'simulation_interfaces'
# git blob ids of the 1.5.1 release (ros-simulation/simulation_interfaces, tag 1.5.1).
RELEASE_BLOBS = {
    'action/SimulateSteps.action': '4ba9ab72acb0e52e09b04326e88f3d77aeebb808',
    'msg/Result.msg': '64f3879daecb0eaeeab3b363b8e8bb6c3cb987e3',
    'msg/SimulationState.msg': '24246f7aae53829e307652f4ce1fccb0c0ae8c42',
    'msg/SimulatorFeatures.msg': '1073dee5931dd85e353939187f80bcdb527886f2',
    'srv/GetSimulationState.srv': '9b4cd2cdbc52ac4bbd2e372ed838fa923b041830',
    'srv/GetSimulatorFeatures.srv': '785efa84e2762a9c612e17108b9b201743fa09c3',
    'srv/ResetSimulation.srv': 'a53afd53dc65c42566227e7d7f7ce3cce61c10d7',
    'srv/SetSimulationState.srv': 'e5a96044049b675d4e77972008883b95b98d7ba6',
    'srv/StepSimulation.srv': '6ec13766930f8accaee68db20391931379753d0f',
}
# RIHS01 type hashes of the venv's build (share/simulation_interfaces/*/*.json).
TYPE_HASHES = {
    'action/SimulateSteps': 'f0837c898e1219cd73bf4c041feab41e8c533e8e1057e982744dba7b093467eb',
    'msg/Result': 'cf43a306adff3337a0a47143d8f5689933bc70a30478f13b077dc1fe3bc5ad17',
    'msg/SimulationState': 'bb9f87ccdd98fba113052a512d9801e84ce732d0a2b3c2b0cb281828de36e415',
    'msg/SimulatorFeatures': '8b101c8529bc0ea3dcf056078254768f39832b9ef0adaf93bd5cea96c0de3305',
    'srv/GetSimulationState': '3362dcebee4b1afebbf9c4beee5c79c1455385aded62092a892d61fde8644f30',
    'srv/GetSimulatorFeatures': 'abb9439c8cf196722a469fb6c68b44b484f198c2a1356ac38849a29c2a20a794',
    'srv/ResetSimulation': '4ce285d7ff9b8ac70dcc95161f32bf54c05a6f4b13427990e41ab40c36c39646',
    'srv/SetSimulationState': 'a868b916dce49974f637ba252141258c4b07b0c06858b88af560e3eb6bfbcb30',
    'srv/StepSimulation': '913fe0653690ce6bf8f09f316e6a626747012e9fca31e26719910d417aa8565c',
}


def blob_id(data: bytes) -> str:
    """git's object id of a file's content."""
    return hashlib.sha1(b'blob %d\0' % len(data) + data).hexdigest()


def test_the_definitions_are_the_release_files_byte_for_byte() -> None:
    here = sorted(
        str(p.relative_to(PACKAGE))
        for p in PACKAGE.rglob('*')
        if p.suffix in ('.msg', '.srv', '.action')
    )
    assert here == sorted(RELEASE_BLOBS)
    for name, blob in RELEASE_BLOBS.items():
        assert blob_id((PACKAGE / name).read_bytes()) == blob, name


def adapter_type(t) -> str:
    """A rosidl_adapter field type written as rosidl_generator_py names it."""
    base = t.type if t.is_primitive_type() else f'{t.pkg_name}/{t.type}'
    if t.is_array and t.array_size is None:
        return f'sequence<{base}>'
    return f'{base}[{t.array_size}]' if t.is_array else base


def messages_of(name: str):
    """(parsed message, Python class) pairs of one definition file: a message, the request and
    response of a service, the goal, result and feedback of an action."""
    kind, stem = name.split('/')
    stem = stem.split('.')[0]
    text = (PACKAGE / name).read_text()
    module = importlib.import_module(f'simulation_interfaces.{kind}')
    cls = getattr(module, stem)
    if kind == 'msg':
        return [(rosidl_parser.parse_message_string('simulation_interfaces', stem, text), cls)]
    if kind == 'srv':
        srv = rosidl_parser.parse_service_string('simulation_interfaces', stem, text)
        return [(srv.request, cls.Request), (srv.response, cls.Response)]
    action = rosidl_parser.parse_action_string('simulation_interfaces', stem, text)
    return [(action.goal, cls.Goal), (action.result, cls.Result), (action.feedback, cls.Feedback)]


@pytest.mark.parametrize('name', sorted(RELEASE_BLOBS))
def test_the_python_types_have_the_fields_and_constants_of_the_definitions(name: str) -> None:
    for spec, cls in messages_of(name):
        fields = {f.name: adapter_type(f.type) for f in spec.fields}
        assert cls.get_fields_and_field_types() == fields, name
        for constant in spec.constants:
            assert getattr(cls, constant.name) == constant.value, (name, constant.name)
        defaults = {f.name: f.default_value for f in spec.fields if f.default_value is not None}
        for field, value in defaults.items():
            assert getattr(cls(), field) == value, (name, field)


@pytest.mark.parametrize('name', sorted(RELEASE_BLOBS))
def test_each_built_type_hash_is_rosidls_hash_of_its_description(name: str) -> None:
    stem = name.split('.')[0]
    installed = VENV / 'share' / 'simulation_interfaces' / f'{stem}.json'
    built = json.loads(installed.read_text())
    described = built['type_description_msg']
    expected = type_description.calculate_type_hash(described)
    top = built['type_hashes'][0]
    assert top['type_name'] == f'simulation_interfaces/{stem}'
    assert top['hash_string'] == expected
    assert expected == 'RIHS01_' + TYPE_HASHES[stem]
