"""``python -m nicol_drake.cli``: the ``nicol-drake`` command."""

from . import entry_point

if __name__ == "__main__":
    entry_point()
