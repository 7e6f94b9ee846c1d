"""The MLflow helpers: the default store, one experiment however often asked, flat params, run ids."""

import pytest
from mlflow.tracking import MlflowClient

from wakeml.errors import ParameterError
from wakeml.training.tracking import (
    EXPERIMENT_KIND_TAG,
    RUN_ID_FILE,
    LoggerConfig,
    experiment_id,
    flatten,
    read_run_id,
    write_run_id,
)


def test_the_default_store_is_beside_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert LoggerConfig().uri == f"sqlite:///{tmp_path.resolve() / 'mlflow.db'}"
    assert LoggerConfig(tracking_uri="sqlite:///x.db").uri == "sqlite:///x.db"
    with pytest.raises(ParameterError, match=r"unknown key\(s\) \['logger.uri'\]"):
        LoggerConfig.from_mapping({"uri": "x"})


def test_an_experiment_is_made_once(tmp_path):
    client = MlflowClient(tracking_uri=f"sqlite:///{tmp_path / 'mlflow.db'}")
    first = experiment_id(client, "wakeml")
    assert experiment_id(client, "wakeml") == first
    assert [e.name for e in client.search_experiments() if e.name == "wakeml"] == ["wakeml"]


def test_experiments_are_tagged_as_model_training_for_the_ui(tmp_path):
    client = MlflowClient(tracking_uri=f"sqlite:///{tmp_path / 'mlflow.db'}")
    made = experiment_id(client, "wakeml")
    assert client.get_experiment(made).tags[EXPERIMENT_KIND_TAG] == "custom_model_development"
    older = client.create_experiment("made_before")  # untagged, as wakeml's older stores are
    experiment_id(client, "made_before")
    assert client.get_experiment(older).tags[EXPERIMENT_KIND_TAG] == "custom_model_development"
    chosen = client.create_experiment("chosen", tags={EXPERIMENT_KIND_TAG: "genai_development"})
    experiment_id(client, "chosen")  # a kind someone chose is kept
    assert client.get_experiment(chosen).tags[EXPERIMENT_KIND_TAG] == "genai_development"


def test_params_are_flat_with_lists_as_json():
    nested = {"data": {"ships": ["hsc_ii"], "stream": {"seed": 0}}, "seed": 1, "name": None}
    assert flatten(nested) == {"data.ships": '["hsc_ii"]', "data.stream.seed": 0, "seed": 1, "name": None}


def test_a_run_id_is_kept_in_its_folder(tmp_path):
    assert read_run_id(tmp_path) is None
    write_run_id(tmp_path, "abc123")
    assert (tmp_path / RUN_ID_FILE).read_text() == "abc123" and read_run_id(tmp_path) == "abc123"
