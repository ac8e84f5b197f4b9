"""``workbench schema --json``: the JSON Schema an editor checks scene files against.

Checked against the workbench's own validation (the reference): every bundled preset passes
both, and values the workbench refuses for a range, a choice, an unknown key or a key of the
other kind are refused by the schema too (validated with the independent ``jsonschema`` library).
"""

from __future__ import annotations

import copy
import json
import tomllib

import pytest

from workbench.cli.main import main
from workbench.scenes.load import list_presets, load_scene, preset_text
from workbench.scenes.validate import SceneError, validate

jsonschema = pytest.importorskip("jsonschema")


def _cli_schema(capsys) -> dict:
    assert main(["schema", "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_the_schema_is_valid_json_schema_and_every_preset_passes_it(capsys):
    schema = _cli_schema(capsys)
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    names = list_presets()
    assert len(names) >= 4
    for name in names:
        raw = tomllib.loads(preset_text(name))
        load_scene(name)  # the workbench's own validation passes it
        errors = [e.message for e in validator.iter_errors(raw)]
        assert errors == [], (name, errors)


@pytest.mark.parametrize("preset, key, value", [
    ("ci-shear", ("contact", "restitution"), 1.2),         # range (0, 1]
    ("ci-shear", ("contact", "restitution"), 0.0),
    ("ci-shear", ("particles", "count"), 5),               # minimum 10
    ("ci-shear", ("outputs", "dump_format"), "hdf5"),      # choices
    ("ci-shear", ("contact", "no_such_key"), 1.0),         # unknown key
    ("ci-shear", ("protocol", "taps"), 10),                # a tapping key in a shear scene
    ("ci-tap", ("protocol", "shear_rate"), 30.0),          # a shear key in a tapping scene
    ("ci-shear", ("scene", "name"), "../escape"),          # unsafe name
    ("ci-shear", ("particles", "count"), "many"),          # wrong type
    ("ci-shear", ("outputs", "observables"), ["vtk", "nope"]),  # no such observable
])
def test_what_the_workbench_refuses_the_schema_refuses(capsys, preset, key, value):
    validator = jsonschema.Draft202012Validator(_cli_schema(capsys))
    raw = copy.deepcopy(tomllib.loads(preset_text(preset)))
    raw.setdefault(key[0], {})[key[1]] = value
    with pytest.raises(SceneError):
        validate(raw)
    assert list(validator.iter_errors(raw)), f"schema accepts {key}={value!r}"
