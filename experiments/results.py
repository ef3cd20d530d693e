"""``make results``: regenerate the figures of ``docs/results.md`` from their commands.

Every result section below names the command(s) that make its figures (the benchmark scripts of
``experiments/`` and ``tools/`` with the arguments the figures were made with) and the data they
need. A run of a section:

1. makes its missing data with the ``nicol-drake generate-data`` command registered for it
   (resumable: a stopped generation goes on where it stopped), or, with ``--no-data``, skips the
   section with a message;
2. runs its commands from the repository root (the environment's ``bin`` first on ``PATH``), each
   command's standard output (or the Markdown file it writes) captured, its standard error kept in
   ``runs/results/<section>/stderr.log``;
3. writes ``docs/results/<section>.md``: a header line with when (UTC), where (CPU, cores, torch
   and Drake versions, GPU) and the machine's load, then each exact command and its output,
   written atomically (a temporary file renamed onto it): a failed or interrupted section leaves
   the previous fragment;

and after the sections ``docs/results.md`` is assembled from all the fragments there are (sections
never run say so). ``docs/results.md`` is always made here: never edit it by hand.

    python experiments/results.py                        # every section (make results)
    python experiments/results.py --sections collision,model   # (make results SECTIONS=collision,model)
    python experiments/results.py --no-data              # skip sections whose data is missing (NO_DATA=1)
    python experiments/results.py --missing              # only sections without a fragment yet
    python experiments/results.py --list                 # the registry: sections, data, time
    python experiments/results.py --assemble             # only rebuild docs/results.md
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
import importlib.metadata
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FRAGMENTS = ROOT / "docs" / "results"
RESULTS = ROOT / "docs" / "results.md"
WORK = ROOT / "runs" / "results"  # the sections' own outputs and logs (git ignores runs/)

FAMILIES = '"families": {"tabletop": 0.25, "clutter": 0.25, "shelf": 0.25, "bin": 0.25}'


@dataclasses.dataclass(frozen=True)
class Data:
    """A dataset (or other input) a section needs: complete when ``path``/manifest.json says so
    (a directory without a manifest is an input made outside the project: present or not)."""

    path: str
    make: str | None  # the command that makes it (resumable), None: cannot be made here
    time: str  # how long ``make`` takes, as stated where it was measured

    def present(self) -> bool:
        p = ROOT / self.path
        manifest = p / "manifest.json"
        if self.make is None or not self.make.startswith("nicol-drake generate-data"):
            return p.exists()
        try:
            return bool(json.loads(manifest.read_text()).get("complete"))
        except (OSError, ValueError):
            return False


@dataclasses.dataclass(frozen=True)
class Step:
    """A command of a section; ``capture``: ``"stdout"``, a Markdown file the command writes
    (relative to the root; ``{work}`` is the section's folder under ``runs/results``), or None
    (run only)."""

    command: str
    capture: str | None = "stdout"


@dataclasses.dataclass(frozen=True)
class Section:
    name: str
    title: str
    steps: tuple[Step, ...]
    data: tuple[str, ...] = ()  # keys of DATA
    time: str = "not stated"  # how long the section takes, as stated or measured
    note: str = ""  # where the figures were quoted, and anything to read them by


DATA = {
    "families_2400x3": Data(
        "data/families_2400x3",
        "nicol-drake generate-data --scenes 2400 --plans-per-scene 3 --seed 1 --out data/families_2400x3 --workers 2 "
        f"--config '{{\"scenes_per_shard\": 30, {FAMILIES}}}'",
        "57 min on 2 cores"),
    "tabletop_test_800x3": Data(
        "data/tabletop_test_800x3",
        "nicol-drake generate-data --scenes 800 --plans-per-scene 3 --seed 5 --out data/tabletop_test_800x3 --workers 1 "
        "--config '{\"scenes_per_shard\": 20, \"families\": {\"tabletop\": 1.0}, \"test_fraction\": 0.95, "
        "\"val_fraction\": 0.0}'",
        "27 min on one core"),
    "nicol_2000x10": Data(
        "data/nicol_2000x10",
        "nicol-drake generate-data --scenes 2000 --plans-per-scene 10 --out data/nicol_2000x10 --workers 2 --seed 0",
        "about 50 min on 2 cores"),
    # the figures were made on /tmp/evaldata; the same command makes the same content anywhere
    "evaldata_40x10": Data(
        "data/evaldata_40x10",
        "nicol-drake generate-data --scenes 40 --plans-per-scene 10 --out data/evaldata_40x10 --seed 7",
        "not stated (a few minutes)"),
    "meshes": Data("../shared/reference/open_manipulator_p/meshes", None,
                   "outside the project: the link meshes beside the checkout"),
}

# line_experiment.sh bench_full's planners, the shipped pairs named: `keypoints_families` (its student
# by "auto") and `keypoints_line` with its student
_FAM = '"checkpoint": "keypoints_families"'
_LINE = '"checkpoint": "keypoints_line", "diffusion": {"student": "keypoints_line_1step"}'
_BENCH_LINE = ("python experiments/bench_hybrid.py --data data/families_2400x3 --queries 211 "
               "--json {work}/bench_line_full.json "
               + " ".join(f"--spec '{label}={{\"name\": \"{name}\", {pair}}}'"
                          for label, name, pair in (("alone", "diffusion", _FAM), ("alone-line", "diffusion", _LINE),
                                                    ("hybrid", "hybrid", _FAM), ("hybrid-line", "hybrid", _LINE))))
_DATASET_REPORT = ("python -c 'import json, sys; from nicol_drake.data.report import format_report; "
                   "print(format_report(json.load(open(sys.argv[1]))))' data/nicol_2000x10/report.json")

#: The head camera and an external one behind NICOL's right side, 1 m up, looking forward.
REAR_RIGHT = '["head", {"name": "rear_right", "eye": [-0.25, -0.6, 1.0], "target": [0.6, -0.4, 0.95]}]'

SECTIONS = (
    # -- no dataset, a few minutes or less --------------------------------------------------
    Section("model", "The robot model: mesh coverage of the primitives, free configurations, FK",
            (Step("python tools/report_model.py"), Step("python experiments/fk_error.py")),
            data=("meshes",), time="about 10 s",
            note="FK also asserted by `tests/test_robot.py`."),
    Section("spheres", "The sphere model of the fast tier", (Step("python tools/report_spheres.py"),),
            time="about 20 s", note="`models/README.md`, the sphere-model table."),
    Section("collision", "Drake's collision-checking throughput (the `drake` tier, sampled paths)",
            (Step("python experiments/bench_collision.py"),), time="about 2 min",
            note="Read the ratios: the machine is shared and noisy."),
    Section("certified", "The two-tier, certified checker against Drake alone",
            (Step("python experiments/bench_certified.py --scenes 100 --configs 2000 --queries 30"),),
            time="about 5 min", note="quiet machine."),
    Section("scenes", "Scenes at scale, Drake's scene sync, the scene families",
            (Step("python experiments/bench_scenes.py"), Step("python experiments/bench_scenes.py --sync --scenes 20"),
             Step("python experiments/bench_scenes.py --families --scenes 20 --queries 10")),
            time="about 1 min (estimated)",
            note="`--families` was measured on one thread with the "
                 "other core busy."),
    Section("encoders", "Training-step cost of the scene encoders",
            (Step("python experiments/bench_encoders.py --repeats 3 --warmup 1"),),
            time="about 1 min (estimated: the end-to-end PointNet takes 6 s a step)", note="one thread, the other core busy with data generation."),
    Section("repair", "Test-time repair on blocked side-grasp queries (the planner alone, `keypoints`)",
            (Step("python experiments/bench_repair.py"),), time="about 1 min (estimated)", note=""),
    Section("latency", "Planning latency quiet and under load (two busy processes)",
            (Step("python experiments/bench_latency.py --queries 20 --busy 2 --rounds 2"),),
            time="about 3 min (estimated from a 1-query run), both cores busy", note="Spins two processes on the CPU while it runs."),
    Section("network", "Latency of the keypoint diffusion model on CPU (random weights)",
            (Step("python experiments/bench_model.py"),
             Step("python experiments/bench_model.py --down-dims 32,64,128 --batches 1 8 16 32 --samplers ddim10 "
                  "--point-cloud off --train-steps 0 --threads 1 --repeats 30")),
            time="several minutes (the full grid) on a quiet machine",
            note="Run it quiet: torch's 2 threads beside "
                 "another busy process run many times slower (a first try here beside a test run: 0.7 s a forward "
                 "pass at batch 1, stopped)."),
    Section("planners", "The numeric planners on random queries in random scenes (1 s budget)",
            (Step("python experiments/bench_planners.py --n 50"), Step("python experiments/bench_planners.py --n 20")),
            time="about 5 min",
            note=""),
    Section("data_generation", "Data-generation throughput (one core, no Ray)",
            (Step("python experiments/bench_data.py --scenes 4"), Step("python experiments/bench_data.py --scenes 4 --mix paper"),
             Step("python experiments/bench_data.py --scenes 3 --screen --family shelf"),
             Step("python experiments/bench_data.py --scenes 3 --screen --family clutter")),
            time="about 4 min", note="Projected to 2 cores."),
    Section("labels", "Labels from the hybrid against the numeric labels, per family",
            tuple(Step(f"python experiments/bench_data.py --scenes 4 --plans-per-scene 3 --label-planner "
                       f"'{{\"name\": \"hybrid\"}}' --family {f}") for f in ("tabletop", "clutter", "shelf", "bin"))
            + (Step("python experiments/bench_data.py --scenes 4 --plans-per-scene 3 --family bin --label-planner "
                    "'{\"name\": \"hybrid\"}' --label-clearance 0.008"),),
            time="about 10 min (estimated)", note=""),
    Section("points", "Point obstacles: cuboid scenes given as face points, against the cuboids",
            (Step("python experiments/bench_points.py --scenes 5 --queries 2 --configs 5000"),),
            time="about 2 min", note="Ratios in one run, side by side."),
    Section("replan", "Re-plans while the arm moves: the brake splice in closed loop, beside the same runs without",
            (Step("python experiments/bench_replan.py --runs 24"),),
            time="about 5 min", note="Every run simulated with and without its goal change, side by side."),
    Section("split", "Where each planner's time goes: the per-stage split, quiet and with two busy processes",
            (Step("python experiments/bench_split.py --per-family 5 --busy 2 --rounds 3"),),
            time="about 2 min, run it quiet", note="The same queries for every planner, interleaved, one thread."),
    Section("near_contact", "Queries with an end closer than the clearance floor, with and without near-contact planning",
            (Step("python experiments/bench_near_contact.py --per-family 25"),),
            time="about 5 min", note="Fresh seeded side-grasp queries; both settings side by side."),
    Section("safety", "The safety benchmark: 10,000 seeded queries over every family and clouds, every plan re-checked",
            (Step("python experiments/bench_safety.py --queries 10000 --out {work}/safety.jsonl --worker 0 --workers 2 "
                  "& python experiments/bench_safety.py --queries 10000 --out {work}/safety.jsonl --worker 1 "
                  "--workers 2; wait", None),
             Step("python experiments/bench_safety.py --queries 10000 --out {work}/safety.jsonl --summarize")),
            time="about 40 min with two processes (resumable)",
            note="Every plan and every timed trajectory re-checked against the true cuboids by Drake alone. "
                 "The rows of this run were written by two processes in 33 min (5,000 queries each, beside "
                 "other benchmarks); the fragment's own time is the summary's, the rows being there."),
    Section("time_budget", "The network planner alone with a time budget: what it costs, what it saves",
            (Step("python experiments/bench_time_budget.py --scenes 3 --queries 4 --budgets none,0.3,0.5,1.0"),),
            time="about 3 min, run it quiet (the budget is wall-clock)",
            note="Side grasps (trained) and random configurations (not: they fail), the budgets interleaved."),
    Section("perception", "Planning from cameras against the true cuboids, with the ground truth",
            (Step("python experiments/bench_perception.py --scenes 32 --queries 4 --modes cuboids,occupied,look,free "
                  "--out {work}/perception.jsonl"),
             Step("python experiments/bench_perception.py --scenes 32 --queries 4 --modes cuboids,occupied,look "
                  "--cameras '" + REAR_RIGHT.replace("{", "{{").replace("}", "}}") + "' --out {work}/perception_rear_right.jsonl"),
             Step("python experiments/bench_perception_ends.py --scenes 6")),
            time="about 40 min per planning step on one core (512 queries; resumable: a second process on the same "
                 "--out with --first-scene 16 halves a step), 2 min for the ends",
            note="Every returned plan re-checked against the true cuboids by Drake alone. The second step adds "
                 "an external camera behind NICOL's right side, low, looking forward under the shoulder; the "
                 "third says which query ends the perceived balls leave free, per camera set and ball size."),
    # -- need a dataset -------------------------------------------------------------------
    Section("shootout", "The default planners, all 300 test queries, one planner after another (OMPL seeded)",
            (Step("bash experiments/retreat_shootout.sh 13 {work}/shootout", None),
             Step("python experiments/shootout_table.py {work}/shootout/report.json")),
            data=("families_2400x3",), time="about 15 min (the script's header), run it quiet",
            note=""),
    Section("interleaved", "Both default planners, the line pair beside `keypoints_families`, interleaved per query",
            (Step(_BENCH_LINE), Step("python experiments/bench_rows.py {work}/bench_line_full.json --against hybrid")),
            data=("families_2400x3",), time="about 3 min (140 s of planning, the output's header)",
            note="`bash experiments/line_experiment.sh bench_full` with the shipped pair named in place of its run "
                 "directories (`runs/line/keypoints_line_full/final` and `..._1step`, shipped as `keypoints_line` "
                 "and `keypoints_line_1step`); RRTConnect unseeded."),
    Section("paper_loop", "The networks in the paper's loop on the family test split",
            (Step("nicol-drake evaluate --data data/families_2400x3 --out {work}/variants --variants "
                  "keypoints_line=keypoints_line keypoints_families=keypoints_families --shootout rrtconnect "
                  "--config '{\"shootout_queries\": 1}'", "{work}/variants/report.md"),),
            data=("families_2400x3",), time="not stated (one evaluation, 300 queries and the hard ones)",
            note="The shipped rows by name (the control model without line features is not shipped)."),
    Section("tabletop_hard", "The planner alone's settings in the paper's loop on the tabletop test set",
            (Step("bash experiments/line_experiment.sh tabletop_hard line {work}/tabletop_hard_line",
                  "{work}/tabletop_hard_line/report.md"),
             Step("bash experiments/line_experiment.sh tabletop_hard families {work}/tabletop_hard_families",
                  "{work}/tabletop_hard_families/report.md")),
            data=("tabletop_test_800x3",), time="not stated (two evaluations of 400 queries)", note=""),
    Section("sampling", "Success / latency of the diffusion planner alone by batch and DDIM steps",
            (Step("python experiments/bench_sampling.py --data data/nicol_2000x10 --queries 100"),),
            data=("nicol_2000x10",), note=""),
    Section("student", "Few-step sampling: the one-step student and teacher steps",
            (Step("python experiments/bench_sampling.py --data data/evaldata_40x10 --queries 20 --settings 32x10,32x2 "
                  "--student keypoints_1step"),),
            data=("evaldata_40x10",), note=""),
    Section("dataset", "The tabletop dataset's statistics and its reproducibility",
            (Step(_DATASET_REPORT),
             Step("python experiments/compare_manifests.py data/nicol_2000x10/manifest.json "
                  "models/checkpoints/keypoints/dataset_manifest.json")),
            data=("nicol_2000x10",), time="seconds", note=""),
)
BY_NAME = {s.name: s for s in SECTIONS}


# ---------------------------------------------------------------------------------------------
# where and when


def machine() -> str:
    """CPU model, cores, torch and Drake versions and GPU, in one line."""
    cpu = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass

    def version(name: str) -> str:
        try:
            return importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            return "not installed"

    gpu = "none"
    try:
        out = subprocess.run(["nvidia-smi", "--query-gpu=name", "--format=csv,noheader"], capture_output=True,
                             text=True, timeout=20, check=False)
        if out.returncode == 0 and out.stdout.strip():
            gpu = ", ".join(out.stdout.split("\n")).strip(", ")
    except (OSError, subprocess.TimeoutExpired):
        pass
    return f"{cpu}, {os.cpu_count()} cores, torch {version('torch')}, drake {version('drake')}, GPU {gpu}"


def load() -> str:
    try:
        return " / ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "unknown"


def atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


# ---------------------------------------------------------------------------------------------
# output into Markdown


def as_markdown(text: str) -> str:
    """A command's output in Markdown: Markdown table lines as they are, every other run of lines
    in a ``text`` block (their columns and line breaks kept)."""
    blocks, prose = [], []

    def flush():
        while prose and not prose[-1].strip():
            prose.pop()
        if prose:
            blocks.append("```text\n" + "\n".join(prose) + "\n```")
        prose.clear()

    lines = text.rstrip("\n").splitlines()
    k = 0
    while k < len(lines):
        if lines[k].lstrip().startswith("|"):
            flush()
            table = []
            while k < len(lines) and lines[k].lstrip().startswith("|"):
                table.append(lines[k].strip())
                k += 1
            blocks.append("\n".join(table))
            continue
        if prose or lines[k].strip():
            prose.append(lines[k])
        k += 1
    flush()
    return "\n\n".join(blocks) if blocks else "(no output)"


def demote(markdown: str, levels: int = 2) -> str:
    """A Markdown file's headings pushed down ``levels`` levels (a report inside a section)."""
    return re.sub(r"^(#{1,6}) ", lambda m: "#" * min(6, len(m.group(1)) + levels) + " ", markdown, flags=re.MULTILINE)


# ---------------------------------------------------------------------------------------------
# running


def _env() -> dict:
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env["PYTHONUNBUFFERED"] = "1"
    return env


def run_step(command: str, log) -> tuple[int, str]:
    """Run ``command`` with bash from the root; its standard output echoed and returned, its
    standard error appended to ``log``."""
    log.write(f"\n$ {command}\n")
    log.flush()
    proc = subprocess.Popen(["bash", "-c", command], cwd=ROOT, env=_env(), stdout=subprocess.PIPE, stderr=log,
                            text=True, stdin=subprocess.DEVNULL, start_new_session=True)
    out = []
    assert proc.stdout is not None
    try:
        for line in proc.stdout:
            sys.stdout.write("    " + line)
            sys.stdout.flush()
            out.append(line)
    except BaseException:  # interrupted (Ctrl-C, or SIGTERM below): stop the command and its children too
        try:
            os.killpg(proc.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
        proc.wait()
        raise
    return proc.wait(), "".join(out)


def ensure_data(section: Section, no_data: bool) -> str | None:
    """None when the section's data is there (made here when missing), else why it is skipped."""
    for key in section.data:
        data = DATA[key]
        if data.present():
            continue
        if data.make is None:
            return f"needs {data.path} ({data.time}), which is not here and is not made by the project"
        if no_data:
            return f"needs {data.path}, missing (make it with `{data.make}`: {data.time}; resumable)"
        print(f"[{section.name}] making {data.path} ({data.time}): {data.make}", flush=True)
        rc = subprocess.run(["bash", "-c", data.make], cwd=ROOT, env=_env(), check=False).returncode
        if rc != 0 or not data.present():
            return f"making {data.path} failed (exit {rc}); rerun to resume: `{data.make}`"
    return None


def run_section(section: Section, no_data: bool) -> str:
    """Run one section; write its fragment. Returns ``done``, ``skipped`` or ``failed``."""
    why = ensure_data(section, no_data)
    if why:
        print(f"[{section.name}] skipped: {why}", flush=True)
        return "skipped"
    work = WORK / section.name
    work.mkdir(parents=True, exist_ok=True)
    when = dt.datetime.now(dt.timezone.utc)
    where, busy = machine(), load()
    parts = []
    t0 = time.perf_counter()
    with open(work / "stderr.log", "w") as log:
        for step in section.steps:
            command = step.command.format(work=work.relative_to(ROOT))
            print(f"[{section.name}] $ {command}", flush=True)
            t = time.perf_counter()
            rc, out = run_step(command, log)
            seconds = time.perf_counter() - t
            if rc != 0:
                log.flush()
                tail = (work / "stderr.log").read_text().splitlines()[-15:]
                print(f"[{section.name}] failed: exit {rc} after {seconds:.0f} s; the fragment is left as it was; "
                      f"standard error in {work.relative_to(ROOT)}/stderr.log, last lines:\n  " + "\n  ".join(tail),
                      flush=True)
                return "failed"
            if step.capture == "stdout":
                body = as_markdown(out)
            elif step.capture:
                body = demote((ROOT / step.capture.format(work=work.relative_to(ROOT))).read_text().strip())
            else:
                body = None
            parts.append((command, seconds, body))
    wall = time.perf_counter() - t0
    meta = {"section": section.name, "date": when.strftime("%Y-%m-%d %H:%M UTC"), "wall_s": round(wall, 1),
            "machine": where}
    lines = [f"<!-- results: {json.dumps(meta)} -->",
             f"## {section.title} (`{section.name}`)", "",
             (f"Regenerated {meta['date']} on {where}; load average {busy} at the start; {wall:.0f} s. "
              f"Made by `make results SECTIONS={section.name}`; do not edit."), ""]
    if section.note:
        lines += [section.note, ""]
    for command, seconds, body in parts:
        lines += [f"`{command}` ({seconds:.0f} s)", ""]
        if body is not None:
            lines += [body, ""]
    atomic_write(FRAGMENTS / f"{section.name}.md", "\n".join(lines).rstrip() + "\n")
    print(f"[{section.name}] done in {wall:.0f} s: {FRAGMENTS / (section.name + '.md')}", flush=True)
    return "done"


# ---------------------------------------------------------------------------------------------
# assembling docs/results.md


def fragment_meta(name: str) -> tuple[dict, str] | None:
    path = FRAGMENTS / f"{name}.md"
    if not path.exists():
        return None
    text = path.read_text()
    m = re.match(r"<!-- results: (\{.*?\}) -->\n", text)
    return (json.loads(m.group(1)) if m else {}), (text[m.end():] if m else text)


def data_cell(section: Section) -> str:
    return ", ".join(f"`{DATA[k].path}`" for k in section.data) or "none"


def assemble() -> None:
    lines = ["# Results", "",
             "<!-- Written by experiments/results.py (`make results`) from docs/results/*.md: do not edit by hand. -->",
             "",
             ("Every figure here is regenerated by a command, never copied by hand. `make results` runs every "
             "section (it first makes a section's missing dataset with its `nicol-drake generate-data` "
             "command, resumable); `make results SECTIONS=collision,model` runs some; `NO_DATA=1` skips a section "
             "whose dataset is missing instead of generating it; `MISSING=1` runs only the sections not yet "
             "regenerated. Each section writes `docs/results/<section>.md` (when, where, the exact commands and "
             "their output) and this file is assembled from those fragments. The scripts: "
             "`experiments/README.md`."), "",
             "| section | what | data | regenerated | wall time (expected where not yet) |", "| --- | --- | --- | --- | ---: |"]
    bodies = []
    for s in SECTIONS:
        got = fragment_meta(s.name)
        if got is None:
            lines.append(f"| [`{s.name}`](#{s.name}) | {s.title} | {data_cell(s)} | not yet | {s.time} |")
            bodies.append(f'<a id="{s.name}"></a>\n\n## {s.title} (`{s.name}`)\n\n'
                          f"not yet regenerated: run `make results SECTIONS={s.name}` (data: {data_cell(s)}; "
                          f"time: {s.time}).\n\nCommands: " + "; ".join(f"`{st.command}`" for st in s.steps) + "\n")
        else:
            meta, body = got
            lines.append(f"| [`{s.name}`](#{s.name}) | {s.title} | {data_cell(s)} | {meta.get('date', '?')} "
                         f"| {meta.get('wall_s', float('nan')):.0f} s |")
            bodies.append(f'<a id="{s.name}"></a>\n\n' + body.strip() + "\n")
    text = "\n".join(lines) + "\n\n" + "\n".join(bodies)
    atomic_write(RESULTS, text)
    print(f"assembled {RESULTS.relative_to(ROOT)}", flush=True)


# ---------------------------------------------------------------------------------------------


def _terminated(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


def parse_sections(text: str | None) -> list[Section]:
    if not text:
        return list(SECTIONS)
    names = [n.strip() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in BY_NAME]
    if unknown:
        raise SystemExit(f"--sections: unknown {unknown}; sections: {', '.join(BY_NAME)}")
    return [BY_NAME[n] for n in names]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 epilog="sections: " + ", ".join(BY_NAME))
    ap.add_argument("--sections", help="comma-separated section names (default: all)")
    ap.add_argument("--no-data", action="store_true", help="skip a section whose data is missing instead of making it")
    ap.add_argument("--missing", action="store_true", help="only the sections that have no fragment yet")
    ap.add_argument("--list", action="store_true", help="print the registry and exit")
    ap.add_argument("--assemble", action="store_true", help="only assemble docs/results.md from the fragments")
    args = ap.parse_args(argv)
    signal.signal(signal.SIGTERM, _terminated)
    sections = parse_sections(args.sections)
    if args.list:
        for s in sections:
            state = "regenerated" if fragment_meta(s.name) else "not yet"
            print(f"{s.name}: {s.title} [{state}; data: {data_cell(s)}; time: {s.time}]")
            for st in s.steps:
                print(f"    {st.command}")
            for k in s.data:
                d = DATA[k]
                print(f"    data {d.path}: {'present' if d.present() else 'missing'}; make: {d.make or '-'} ({d.time})")
        return 0
    status = {}
    if not args.assemble:
        for s in sections:
            if args.missing and fragment_meta(s.name):
                continue
            try:
                status[s.name] = run_section(s, args.no_data)
            finally:
                assemble()  # after every section: an interrupted run keeps what it finished
    else:
        assemble()
    if status:
        print("; ".join(f"{k} {v}" for k, v in status.items()))
    return 1 if "failed" in status.values() else 0


if __name__ == "__main__":
    sys.exit(main())
