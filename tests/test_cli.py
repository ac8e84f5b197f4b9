"""The command line: refusals exit with 2 and write nothing; render and presets work."""

from __future__ import annotations

import os

import pytest

from workbench.cli import main


@pytest.fixture
def in_tmp(tmp_path):
    old = os.getcwd()
    os.chdir(tmp_path)
    yield tmp_path
    os.chdir(old)


@pytest.mark.parametrize("override", [
    "protocol.volume_fraction=0.8",
    "contact.restitution=0",
    "contact.friction=-0.2",
    "numerics.timestep_fraction=0.5",
    "protocol.no_such_key=1",
    "particles.count=many",
])
def test_refused_scene_exits_2_and_writes_nothing(in_tmp, capsys, override):
    code = main(["run", "ci-shear", "--set", override, "--out", "job"])
    assert code == 2
    err = capsys.readouterr().err
    assert override.split("=")[0] in err
    assert list(in_tmp.iterdir()) == []


def test_unknown_scene_exits_2(in_tmp, capsys):
    assert main(["run", "no-such-preset"]) == 2
    assert "presets:" in capsys.readouterr().err
    assert main(["run", "ci-shear", "--np", "0"]) == 2


def test_render_writes_the_deck(in_tmp, capsys):
    assert main(["render", "ci-tap", "--out", "deck"]) == 0
    names = sorted(p.name for p in (in_tmp / "deck").iterdir())
    assert names == ["base.stl", "column.data", "in.deck", "plan.json"]


def test_presets_listed(capsys):
    assert main(["presets"]) == 0
    out = capsys.readouterr().out
    assert "ci-shear" in out and "ci-tap" in out
