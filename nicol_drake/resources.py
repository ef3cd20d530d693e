"""Where the project's model files are, in a source checkout and in an installed wheel."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

PACKAGE_NAME = "nicol_description"
NICOL_URDF_URL = f"package://{PACKAGE_NAME}/nicol/nicol.urdf"


@lru_cache(maxsize=None)
def models_dir() -> Path:
    """The ``models/`` folder: the checkout's (editable install) or the wheel's copy."""
    checkout = Path(__file__).resolve().parents[1] / "models"
    if (checkout / "package.xml").is_file():
        return checkout
    installed = Path(__file__).resolve().parent / "_models"
    if (installed / "package.xml").is_file():
        return installed
    raise FileNotFoundError(f"nicol_drake model files not found in {checkout} or {installed}")


def systems_dir() -> Path:
    """The ``systems/`` folder of scenario YAML files (checkout or wheel)."""
    checkout = Path(__file__).resolve().parents[1] / "systems"
    if checkout.is_dir():
        return checkout
    return Path(__file__).resolve().parent / "_systems"


def configure_parser(parser) -> None:
    """Register ``models/package.xml`` so that ``package://nicol_description/...`` resolves."""
    package_map = parser.package_map()
    if not package_map.Contains(PACKAGE_NAME):
        package_map.AddPackageXml(str(models_dir() / "package.xml"))
