"""What the commands share: the help formatter, option parsers (8 numbers, JSON objects), the
content command of a manifest, the planner spec of ``--planner``/``--checkpoint``/
``--planner-config``, and the dataset bookkeeping of the training commands."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from ..errors import ConfigError, FormatError
from ..io import atomic_write_json, parse_json_option, read_text
from ..perception import cameras_from_list
from ..planning import PlannerSpec, planner_names
from ..validate import seed as _seed


class DefaultsFormatter(argparse.HelpFormatter):
    """Appends "(default: X)" to an option's help when it has a default worth saying."""

    def _get_help_string(self, action):
        text = action.help or ""
        if ("%(default)" not in text and action.default not in (None, False, argparse.SUPPRESS)
                and action.option_strings):
            text += " (default: %(default)s)"
        return text


def add_command(subparsers, name: str, *, help: str) -> argparse.ArgumentParser:
    """A subcommand parser whose ``--help`` shows the defaults."""
    return subparsers.add_parser(name, help=help, formatter_class=DefaultsFormatter)


def field_names(cls) -> str:
    """The field names of dataclass ``cls``, comma-separated (for ``--config`` help)."""
    return ", ".join(f.name for f in dataclasses.fields(cls))


def field_default(cls, name: str):
    """The default of field ``name`` of dataclass ``cls``."""
    (field,) = [f for f in dataclasses.fields(cls) if f.name == name]
    return field.default_factory() if field.default is dataclasses.MISSING else field.default


class LazyText:
    """Help text computed when ``--help`` prints it (argparse formats ``%(name)s`` from the
    action's attributes with ``str``): for the fields of a dataclass in a module that loads torch,
    which a parser that is only built must not import."""

    def __init__(self, make):
        self._make = make

    def __str__(self) -> str:
        return self._make()


def floats(text: str, name: str, n: int = 8) -> np.ndarray:
    """``n`` numbers, comma- or space-separated; else a usage error naming the option."""
    try:
        values = [float(v) for v in text.replace(",", " ").split()]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{name}: expected {n} numbers, got {text!r}") from exc
    if len(values) != n:
        raise argparse.ArgumentTypeError(f"{name}: expected {n} numbers, got {len(values)} in {text!r}")
    return np.array(values)


def seed_type(text: str) -> int:
    """argparse ``type`` of a ``--seed``: an integer in ``[0, nicol_drake.validate.MAX_SEED]``
    (argparse names the option and exits 2)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer seed, got {text!r}") from None
    try:
        return _seed("seed", value)
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc).split(": ", 1)[1]) from None


def check_out_directory(path, option: str = "--out") -> None:
    """``option`` names a directory to write (existing or not), not a file: a ConfigError
    before any work otherwise."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        what = "a file" if p.is_file() else "not a directory"
        raise ConfigError(f"{option}: {path} is {what}, expected a directory to write (give a new or existing directory)")


def json_option(text: str | None, option: str) -> dict:
    """The JSON object of an option (``{}`` when not given); errors name the option."""
    return parse_json_option(text, option) if text else {}


def content_command(argv: list[str], drop: tuple[str, ...]) -> str:
    """The command line without options that do not change what is produced (recorded in
    manifests, which must not depend on, e.g., the number of workers)."""
    out, skip = [], False
    for i, tok in enumerate(argv):
        if skip:
            skip = False
            continue
        name = tok.split("=", 1)[0]
        if name in drop:
            skip = "=" not in tok and name != "--no-progress"
            continue
        out.append(tok)
    return "nicol-drake " + " ".join(out)


def command_line(args) -> str:
    """The command as typed (recorded in checkpoints)."""
    return "nicol-drake " + " ".join(args.argv)


# --- planners --------------------------------------------------------------------------------
#: The planner of ``plan`` and ``demo`` when ``--planner`` is not given: the spec's default.
DEFAULT_PLANNER = field_default(PlannerSpec, "name")


def learned_planners() -> list[str]:
    """The registered planners that take a checkpoint."""
    return [name for name in planner_names() if PlannerSpec(name=name).learned]


def check_planner_options(planner, checkpoint, option: str = "--planner") -> None:
    """``--planner`` a registered name, and ``--checkpoint`` only with a learned planner;
    ConfigError naming the options otherwise."""
    if not isinstance(planner, str) or planner.lower() not in planner_names():
        raise ConfigError(f"{option}: unknown planner {planner!r}; expected one of {planner_names()}")
    if checkpoint is not None and planner.lower() not in learned_planners():
        raise ConfigError(f"--checkpoint: {checkpoint!r} given with {option} {planner}, which plans without a "
                          f"checkpoint (only {', '.join(learned_planners())} take one); drop --checkpoint or "
                          f"choose a learned planner")


def planner_spec(args) -> PlannerSpec:
    """The :class:`~nicol_drake.planning.PlannerSpec` of ``--planner``, ``--checkpoint`` and
    ``--planner-config`` (a JSON object of the spec's other fields)."""
    check_planner_options(args.planner, args.checkpoint)
    extra = json_option(args.planner_config, "--planner-config")
    if not isinstance(extra, dict):
        raise ConfigError(f"--planner-config: expected a JSON object, got {type(extra).__name__}")
    for key in ("name", "checkpoint"):
        if key in extra:
            raise ConfigError(f"--planner-config: {key!r} is set with --{'planner' if key == 'name' else key}")
    return PlannerSpec.from_dict({"name": args.planner, "checkpoint": args.checkpoint, **extra},
                                 "--planner-config")


# --- datasets read by the training commands --------------------------------------------------
def dataset_names(ds):
    """The dataset directory, or the list of them."""
    return ds.data_dirs[0] if len(ds.data_dirs) == 1 else list(ds.data_dirs)


def shards_read(ds) -> dict:
    """Per dataset directory: the shards read, and how many the complete dataset has."""
    return {d: {"shards": shards, "of": m.get("num_shards"), "complete": bool(m.get("complete"))}
            for d, shards, m in zip(ds.data_dirs, ds.shards, ds.manifests)}


def write_manifest(directory: Path, ds) -> None:
    """The manifest(s) as read (for a partial dataset: the shards read) beside the run, so that a
    checkpoint of it ships with ``dataset_manifest.json`` whose hash its ``config.json`` records."""
    directory.mkdir(parents=True, exist_ok=True)
    atomic_write_json(directory / "dataset_manifest.json", ds.manifest)


def load_cameras(path, option: str = "--cameras") -> tuple:
    """The cameras of a YAML or JSON file: a list as a scenario's ``perception.cameras``
    (``{name: head}``, external ones with ``translation`` and ``rpy``); errors name the option,
    the file and the field."""
    import yaml

    text = read_text(Path(path), option)
    try:
        raw = yaml.safe_load(text)
    except RecursionError as exc:
        raise FormatError(f"{option}: {path}: nested too deeply to read") from exc
    except yaml.YAMLError as exc:
        raise FormatError(f"{option}: {path}: not valid YAML or JSON ({exc})") from exc
    return cameras_from_list(raw, f"{option} {path}")
