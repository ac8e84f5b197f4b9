"""The command line: refusals exit with 2 and write nothing; render and presets work."""

from __future__ import annotations

import os
from pathlib import Path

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


FAKE = """\
import os, sys
print("LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled fake)", flush=True)
if os.environ.get("FAKE_MODE") == "error":
    print("ERROR: Illegal pair_style command", flush=True)
    sys.exit(1)
print("   100   1000   1.0e-3   0.1", flush=True)   # a clean run that writes nothing
"""


@pytest.mark.parametrize("mode, message", [
    ("error", "run failed: ERROR: Illegal pair_style command"),
    ("nothing", "its output could not be measured"),
])
def test_failures_after_the_run_started_exit_1(in_tmp, capsys, monkeypatch, mode, message):
    """Exit codes mean one thing each: 2 a refusal before anything ran, 1 a failure after the
    run started: the engine's error, or output that cannot be measured (an engine that exits
    cleanly and writes nothing)."""
    import sys

    engine = in_tmp / "fake_liggghts"
    engine.write_text(f"#!{sys.executable}\n" + FAKE)
    engine.chmod(0o755)
    monkeypatch.setenv("WORKBENCH_LIGGGHTS", str(engine))
    monkeypatch.setenv("FAKE_MODE", mode)
    assert main(["run", "ci-tap", "--out", "job"]) == 1
    assert message in capsys.readouterr().err
    assert (in_tmp / "job" / "status.json").exists()


def test_refusals_of_options_exit_2(in_tmp, capsys):
    assert main(["run", "ci-shear", "--target", "mu=-1"]) == 2
    assert "the target must be > 0" in capsys.readouterr().err
    assert main(["run", "ci-tap", "--target", "mu=0.01"]) == 2
    assert "cannot be lengthened" in capsys.readouterr().err
    assert main(["run", "ci-shear", "--set", "numerics.engine=nope"]) == 2
    assert "numerics.engine" in capsys.readouterr().err
    assert list(in_tmp.iterdir()) == []


def test_the_command_line_starts_without_the_heavy_libraries():
    """``workbench --help`` and argument errors answer at once: building the parser imports
    none of numpy, pandas, scipy or the scene kinds (they load with the subcommand that needs
    them; measured 2.7 s of imports before, 0.2 s after)."""
    import subprocess
    import sys

    code = ("import sys; from workbench.cli.main import build_parser; build_parser(); "
            "print(sorted(n for n in ('numpy', 'pandas', 'scipy', 'workbench.kinds', "
            "'comparisons') if n in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]", out.stdout


def _sweep_on_scheduler(port: int, capsys) -> tuple[int, list[str], float]:
    """``workbench sweep ci --scheduler tcp://127.0.0.1:PORT``: exit code, stderr lines and
    the seconds it took."""
    import time

    from workbench.cli import main

    t = time.monotonic()
    rc = main(["sweep", "ci", "--runs", "r", "--scheduler", f"tcp://127.0.0.1:{port}"])
    elapsed = time.monotonic() - t
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and f"127.0.0.1:{port}" in err[0], err
    assert "no Dask scheduler answered" in err[0] and "Traceback" not in err[0], err
    assert list(Path("r").iterdir()) == []  # refused before the sweep is planned
    return rc, err, elapsed


def test_an_unreachable_scheduler_is_one_line_within_seconds(in_tmp, capsys):
    """``--scheduler`` with nothing listening: exit 2, one line naming the address, before the
    sweep is planned (nothing is written under --runs but the folder), at once (the refused
    connection is seen before Dask's client would retry until its timeout)."""
    import socket

    from workbench.pipeline.executors import CONNECT_TIMEOUT_S

    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    _, err, elapsed = _sweep_on_scheduler(port, capsys)
    assert "refused" in err[0], err
    assert CONNECT_TIMEOUT_S <= 10 and elapsed < 5.0, elapsed


def test_a_silent_scheduler_is_one_line_after_the_connect_timeout(in_tmp, capsys, monkeypatch):
    """A port that accepts the connection but never speaks (a listening socket nobody
    serves): one line after the connect timeout, exit 2, nothing planned. Dask's own client
    waits for ever there (its ``timeout`` notwithstanding); the executor's probe waits for the
    scheduler's greeting instead."""
    import socket

    from workbench.pipeline import executors

    monkeypatch.setattr(executors, "CONNECT_TIMEOUT_S", 1.0)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(8)  # the kernel completes the handshake; nobody answers Dask's hello
        _, err, elapsed = _sweep_on_scheduler(s.getsockname()[1], capsys)
    assert "within 1 s" in err[0], err
    assert elapsed < 1.0 + 8.0, elapsed


def test_the_readme_reference_is_the_parsers_help():
    """``workbench <sub> --help`` matches the README: its command-line reference section is
    the parser's help text (compared with whitespace collapsed: argparse wraps by terminal
    width). After changing an option, ``make cli-reference`` rewrites the section."""
    from workbench.cli import reference
    from workbench.cli.main import build_parser

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    section = reference.readme_section(readme)
    assert section is not None, "README.md has no generated command-line reference"
    assert reference.normalized(section) == reference.normalized(
        reference.reference_markdown()), "README's command-line reference: make cli-reference"
    for name in reference.subcommands(build_parser()):
        assert f"$ workbench {name} --help" in section


def test_every_subcommand_argument_has_a_help_string():
    """Each option and positional of each subcommand says what it is (argparse's ``help``),
    the ``-h`` that argparse adds aside."""
    import argparse

    from workbench.cli.main import build_parser

    parser = build_parser()
    (subs,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    missing = [f"{name} {'/'.join(a.option_strings) or a.dest}"
               for name, sub in subs.choices.items() for a in sub._actions
               if not isinstance(a, argparse._HelpAction) and not (a.help or "").strip()]
    missing += [f"workbench {'/'.join(a.option_strings)}" for a in parser._actions
                if not isinstance(a, (argparse._HelpAction, argparse._SubParsersAction))
                and not (a.help or "").strip()]
    assert len(subs.choices) >= 10
    assert missing == []


@pytest.mark.parametrize("args, needle", [
    (["--cluster", "nothere.toml"], "--cluster nothere.toml: no such cluster file"),
    (["--scheduler", "notaurl"], "--scheduler notaurl: not a scheduler address; allowed "
                                 "tcp://HOST:PORT"),
    (["--scheduler", "tcp://host:notaport"], "not a scheduler address"),
])
def test_a_bad_cluster_file_or_scheduler_address_is_one_line_exit_2(in_tmp, capsys, args,
                                                                    needle):
    """They exited 1 with a raw FileNotFoundError / ValueError (review of 2026-12-24)."""
    from workbench.cli import main

    assert main(["sweep", "ci", "--runs", "r", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and "Error" not in err[0], err
