"""The README's code runs as it is."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _snippet(name: str) -> str:
    text = README.read_text()
    match = re.search(rf"<!-- readme-snippet: {name} -->\s*```python\n(.*?)```", text, re.S)
    assert match, f"README: no snippet {name!r}"
    return match.group(1)


def test_the_diagram_snippet_runs_and_plans(capsys):
    namespace: dict = {}
    exec(compile(_snippet("diagram"), "README.md:diagram", "exec"), namespace)
    plan = namespace["plan"]
    assert plan.status == "success" and plan.certified
    assert "success certified: True" in capsys.readouterr().out
