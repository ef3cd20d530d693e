"""Property-based fuzzing of every ``nicol-drake`` subcommand: generated option lists (the
command's own options, with values drawn from numbers at and beyond their limits, text, JSON and
garbage files) never give a traceback or an "unexpected error", and exit 0, 1 or 2.

A generated command that is valid starts real work; after ``BUDGET_S`` seconds it is stopped
(a ``BaseException`` the CLI's error mapping does not catch) and counts as accepted. The default
suite runs a few examples per command; ``-m slow`` runs many."""

from __future__ import annotations

import argparse
import json
import os
import signal

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from nicol_drake.cli import COMMANDS, build_parser, main
from nicol_drake.robot import HOME

BUDGET_S = 4


class _Budget(BaseException):
    """Raised by the alarm: the command was doing valid work when its time was up."""


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


SUBPARSERS = _subparsers()
NAMES = sorted(SUBPARSERS)


def _options(name: str) -> list[tuple[str, bool]]:
    """(option string, takes a value) of a subcommand, without --help."""
    out = []
    for action in SUBPARSERS[name]._actions:
        for opt in action.option_strings:
            if opt in ("-h", "--help"):
                continue
            out.append((opt, action.nargs != 0))
    return out


NUMBERS = ["-1", "0", "1", "2", "0.5", "-0.0", "1e9", "1e308", "-1e308", "nan", "inf", "-inf", "9" * 30,
           "1.0e6", "true", "0x10"]
WORDS = ["", "hybrid", "rrtconnect", "diffusion", "keypoints", "keypoints_line", "head", "occupied", "free",
         "tabletop", "shelf", "paper", "blocked", "keypoints,fixed-step", "a=b", "x=keypoints", "cpu", "\x00",
         "é", "--", "-", "{}", "[]", '{"name": "hybrid"}', '{"unknown": 1}', '{"steps": -1}', "[1, 2]",
         ",".join(map(str, HOME)), ",".join(["nan"] * 8), "0.5 0.0 1.0", "1,2,3"]
FILE_KINDS = ["empty", "binary", "nested", "scene", "bad_scene", "number", "dir", "missing", "devnull",
              "queries", "yaml", "npy_text", "scenario"]


def _make_files(root) -> dict[str, str]:
    """Garbage (and a few valid) files under ``root``, by kind."""
    files = {}
    paths = {k: root / f"in_{k}" for k in FILE_KINDS}
    paths["empty"].write_bytes(b"")
    paths["binary"].write_bytes(bytes(range(256)) * 4)
    paths["nested"].write_text("[" * 5000 + "]" * 5000)
    paths["scene"].write_text(json.dumps({"version": 1, "cuboids": [
        {"name": "box", "size": [0.1, 0.1, 0.1], "translation": [0.5, -0.5, 0.85], "rpy": [0, 0, 0]}]}))
    paths["bad_scene"].write_text(json.dumps({"version": 1, "cuboids": [{"name": "box", "size": [-1, 1e300, "a"]}]}))
    paths["number"].write_text("1e999")
    paths["dir"].mkdir()
    paths["queries"].write_text(json.dumps([{"scene": {"version": 1, "cuboids": []}, "q_start": HOME.tolist(),
                                             "q_goal": [9.0] * 8}]))
    paths["yaml"].write_text("goal: [1, 2]\nduration: -1\nplanner: {name: nope}\n")
    paths["npy_text"].write_text("not an npy file")
    paths["scenario"].write_text("goal: [1.42, 0.25, -0.2, 0.1, 0.0, 0.1, 0.1, 0.0]\n"
                                 "planner: {name: rrtconnect, numeric: {time_budget: 0.5, seed: 0}}\nduration: 0.05\n")
    for k, p in paths.items():
        files[k] = str(p)
    files["devnull"] = os.devnull
    return files


def _value(files):
    return st.one_of(st.sampled_from(NUMBERS), st.sampled_from(WORDS), st.sampled_from(sorted(files.values())),
                     st.text(max_size=8))


HOME_TEXT = ",".join(map(str, HOME))
GOAL_TEXT = ",".join(map(str, HOME + [0.1, 0, 0, 0, 0, 0, 0, 0]))


def _base(name: str, files) -> list[str]:
    """A valid command line of ``name`` that the generated options then change (later options
    win), so the examples reach the commands' own validation, not only argparse's."""
    return {
        "scene": ["--out", "s.json"],
        "queries": ["--scene", files["scene"], "--n", "2", "--out", "q.json"],
        "demo": ["--out", "demo"],
        "show": ["--scene", files["scene"], "--out", "s.html"],
        "generate-data": ["--scenes", "2", "--plans-per-scene", "1", "--out", "d"],
        "pretrain-encoder": ["--out", "enc", "--scenes", "4", "--steps", "2", "--batch-size", "2"],
        "distill": ["--data", files["dir"], "--out", "student"],
        "train": ["--data", files["dir"], "--out", "run", "--steps", "2"],
        "plan": ["--scene", files["scene"], "--start", HOME_TEXT, "--goal", GOAL_TEXT, "--planner", "rrtconnect",
                 "--out", "r.json"],
        "evaluate": ["--data", files["dir"], "--out", "report"],
        "simulate": ["--scenario", files["scenario"], "--duration", "0.05"],
    }[name]


def _argv(name: str, files):
    opts = _options(name)
    base = _base(name, files)

    def build(picks):
        argv = [name, *base]
        for (opt, takes), value in picks:
            argv.append(opt)
            if takes:
                argv.append(value)
        if name == "generate-data":
            argv += ["--workers", "0"]  # no Ray cluster from a fuzz example
        return argv

    pick = st.tuples(st.sampled_from(opts), _value(files)) if opts else st.nothing()
    return st.lists(pick, max_size=4).map(build)


def _run(argv) -> tuple[object, str]:
    import io
    from contextlib import redirect_stderr, redirect_stdout

    err, out = io.StringIO(), io.StringIO()

    def stop(signum, frame):
        raise _Budget()

    old = signal.signal(signal.SIGALRM, stop)
    signal.alarm(BUDGET_S)
    try:
        with redirect_stderr(err), redirect_stdout(out):
            try:
                code = main(argv)
            except SystemExit as exc:  # argparse's usage errors
                code = exc.code
            except _Budget:
                code = "budget"
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    return code, err.getvalue()


@pytest.fixture(scope="module")
def warm():
    """What a command imports or compiles once, done before any alarm: a stop inside an import
    or a first compilation would leave the process half-initialised, not test the CLI."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401
    import torch  # noqa: F401
    import trimesh  # noqa: F401

    from nicol_drake.collision import CollisionChecker
    from nicol_drake.perception.cloud import warm_up
    from nicol_drake.planning import numeric  # noqa: F401
    from nicol_drake.timing import import_toppra

    CollisionChecker(threads=1)
    warm_up()
    import_toppra()
    for module in ("ompl.base", "ompl.geometric", "pydrake.all", "yaml", "safetensors.torch"):
        __import__(module)


def _check(name, tmp_path_factory, examples):
    root = tmp_path_factory.mktemp(f"fuzz_{name}")
    files = _make_files(root)
    cwd = os.getcwd()

    @settings(max_examples=examples, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
    @given(argv=_argv(name, files))
    def check(argv):
        os.chdir(root)  # relative --out paths land in the temporary folder
        try:
            code, err = _run(argv)
        finally:
            os.chdir(cwd)
        assert "Traceback" not in err and "unexpected error" not in err, (argv, err)
        assert code in (0, 1, 2, "budget"), (argv, code, err)

    check()


def test_every_command_is_fuzzed():
    assert {c.__name__.rsplit(".", 1)[-1].replace("_", "-") for c in COMMANDS} == set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_fuzz_command_few(name, tmp_path_factory, warm):
    _check(name, tmp_path_factory, examples=4)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_fuzz_command_many(name, tmp_path_factory, warm):
    _check(name, tmp_path_factory, examples=int(os.environ.get("FUZZ_EXAMPLES", "60")))
