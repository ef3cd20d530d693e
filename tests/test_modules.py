"""The package's module graph: every module imports on its own (no import cycles), and importing
the package stays light."""

import subprocess
import sys

CODE = r"""
import importlib, pkgutil, sys
import nicol_drake
names = sorted(m.name for m in pkgutil.walk_packages(nicol_drake.__path__, "nicol_drake."))
failed = []
for name in names:
    for key in [k for k in sys.modules if k == "nicol_drake" or k.startswith("nicol_drake.")]:
        del sys.modules[key]
    try:
        importlib.import_module(name)
    except Exception as exc:  # a cycle shows as an ImportError of a partly initialised module
        failed.append(f"{name}: {type(exc).__name__}: {exc}")
print(len(names))
print("\n".join(failed))
sys.exit(1 if failed else 0)
"""


def test_every_module_imports_on_its_own():
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    assert int(out.stdout.split()[0]) > 50


def test_importing_the_package_and_its_planning_layer_stays_light():
    code = ("import sys, nicol_drake, nicol_drake.planning, nicol_drake.evaluation, nicol_drake.data.generate; "
            "heavy = [m for m in ('torch', 'ompl', 'pydrake', 'matplotlib', 'ray') if m in sys.modules]; "
            "print(heavy); sys.exit(1 if heavy else 0)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
