"""What the dataset generator tells a user before it spends any time."""

import json
import logging

import pytest

from nicol_drake.data.config import DatasetConfig
from nicol_drake.data.generate import _warn_empty_splits, generate_dataset
from nicol_drake.errors import ConfigError


def _made(tmp_path, config: dict) -> None:
    """A dataset folder that holds a finished shard of ``config``."""
    (tmp_path / "shards").mkdir()
    (tmp_path / "shards" / "shard_00000.zarr.zip").write_bytes(b"")
    (tmp_path / "manifest.json").write_text(json.dumps({"config": config, "shards": [{"shard": 0}]}))


def test_a_config_mismatch_names_only_the_fields_that_differ(tmp_path):
    _made(tmp_path, DatasetConfig(seed=1, scenes=20).to_dict())
    with pytest.raises(ConfigError) as err:
        generate_dataset(DatasetConfig(seed=2, scenes=20), tmp_path, workers=0, progress=False)
    message = str(err.value)
    assert "seed: 1 there, 2 asked" in message
    assert "scenes" not in message and "ik" not in message and "scene:" not in message


def test_an_unreadable_config_says_so(tmp_path):
    _made(tmp_path, {"scenes": "many"})
    with pytest.raises(ConfigError, match="cannot read"):
        generate_dataset(DatasetConfig(scenes=20), tmp_path, workers=0, progress=False)


def test_a_dataset_without_test_scenes_is_announced(caplog):
    with caplog.at_level(logging.WARNING, logger="nicol_drake.data.generate"):
        _warn_empty_splits(DatasetConfig(scenes=1, seed=0, test_fraction=0.01))
        assert "none in the test split" in caplog.text
        caplog.clear()
        _warn_empty_splits(DatasetConfig(scenes=400, seed=0))
        assert caplog.text == ""
