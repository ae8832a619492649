"""Whole runs: the article's experiments, a sweep and its report, importing a DeepRacer model's files, and the
sim-trace logs read the way deepracer-utils reads them (its own calls: test_deepracer_files.py)."""

from __future__ import annotations

import csv
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from drhelpers import DEEPRACER
from racekit_deepracer.cli import main as deepracer_main
from racekit_deepracer.importer import overrides_from_files
from racekit_deepracer.report import ARTICLE_BEST_LAP_S
from racekit_deepracer.simtrace import FIELDS

from racekit.core.config import load_spec
from racekit.core.errors import ConfigError

EXE = Path(sys.executable).with_name("racekit")


def _run(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(EXE), *args], cwd=cwd, capture_output=True, text=True, timeout=600, check=False)


@pytest.mark.parametrize(
    "name, speeds, epochs, gamma, n_steps",
    [("ex1", (0.5, 4.0), 10, 0.99, 2360), ("ex2", (1.0, 2.2), 6, 0.999, 2656), ("ex3", (0.5, 3.5), 10, 0.999, 2660),
     ("ex4", (1.1, 2.0), 4, 0.88, 3096)],
)  # fmt: skip
def test_experiments_are_the_articles_setups(
    tmp_path: Path, name: str, speeds: tuple, epochs: int, gamma: float, n_steps: int
) -> None:
    spec = load_spec([f"experiment=deepracer_{name}"])
    assert spec.name == f"deepracer_{name}" and spec.env.action_hz == 15.0
    assert spec.track.params.route == "reinvent_base_2020"  # the 71-waypoint track example 3 indexes
    a = spec.action.params
    assert (a.steering_low, a.steering_high, a.speed_low, a.speed_high) == (-30.0, 30.0, *speeds)
    assert spec.reward["deepracer"].params.sample == name
    # The article's episodes per iteration cut the sim trace (and are hyperparameters.json's).
    assert spec.reward["deepracer"].params.episodes_per_iteration == {"ex2": 16, "ex4": 18}.get(name, 20)
    p = spec.algo.params
    assert spec.algo.type == "ppo" and (p.n_epochs, p.gamma, p.n_steps, p.ent_coef) == (epochs, gamma, n_steps, 0.01)
    # The same numbers as importing the article's settings as DeepRacer files.
    hyper = {
        "ex1": {"batch_size": 128, "discount_factor": 0.99},
        "ex2": {"num_epochs": 6, "num_episodes_between_training": 16},
        "ex3": {},
        "ex4": {"num_epochs": 4, "discount_factor": 0.88, "num_episodes_between_training": 18},
    }[name]
    meta = {"action_space_type": "continuous", "action_space": {"steering_angle": {"low": -30, "high": 30},
            "speed": {"low": speeds[0], "high": speeds[1]}}}  # fmt: skip
    (tmp_path / "m.json").write_text(json.dumps(meta))
    (tmp_path / "h.json").write_text(json.dumps(hyper))
    track_length = 17.671677230923088  # reinvent_base_2020, the DeepRacer centre ring
    o = overrides_from_files(tmp_path / "m.json", tmp_path / "h.json", track_length).overrides
    assert {f"algo.n_epochs={epochs}", f"algo.gamma={gamma}", f"algo.n_steps={n_steps}",
            f"algo.batch_size={p.batch_size}", f"action.speed_low={float(speeds[0])}"} <= set(o)  # fmt: skip


def test_import_maps_metadata_and_hyperparameters_and_says_what_differs(tmp_path: Path) -> None:
    meta = tmp_path / "model_metadata.json"
    meta.write_text(json.dumps({
        "action_space": [{"steering_angle": -30, "speed": 0.6}, {"steering_angle": 0, "speed": 1.2},
                         {"steering_angle": 30, "speed": 0.6}],
        "sensor": ["FRONT_FACING_CAMERA"], "neural_network": "DEEP_CONVOLUTIONAL_NETWORK_SHALLOW",
        "training_algorithm": "clipped_ppo", "action_space_type": "discrete", "version": "5",
    }))  # fmt: skip
    hyper = tmp_path / "hyperparameters.json"
    hyper.write_text(json.dumps({"batch_size": 128, "num_epochs": 6, "lr": 0.0005, "discount_factor": 0.95,
                                 "loss_type": "huber", "num_episodes_between_training": 4,
                                 "exploration_type": "e-greedy"}))  # fmt: skip
    imported = overrides_from_files(meta, hyper, track_length_m=17.709)
    o = imported.overrides
    # One lap at the middle of 0.6-1.2 m/s at 15 Hz: ceil(17.709 / 0.9 * 15) = 296 steps; 4 episodes = 1184.
    assert {"algo=ppo", "algo.learning_rate=0.0005", "algo.gamma=0.95", "algo.n_epochs=6", "algo.batch_size=128",
            "algo.n_steps=1184", "action=deepracer_discrete"} <= set(o)  # fmt: skip
    notes = "\n".join(imported.notes)
    assert "observation=deepracer_camera" in o
    for expected in ("NatureCNN, the same three convolutions", "huber", "e-greedy", "n_steps = 4 episodes x 296 steps"):
        assert expected in notes
    spec = load_spec([*DEEPRACER, "track=reinvent2018", "reward=deepracer_ex2", *o])
    assert spec.action.type == "deepracer_discrete" and len(spec.action.params.actions) == 3
    hyper.write_text(json.dumps({"batch_size": 64, "lr_typo": 1}))
    with pytest.raises(ConfigError, match="lr_typo"):
        overrides_from_files(meta, hyper)


@pytest.mark.parametrize(
    ("hyper", "expected"),
    [
        ({"batch_size": "lots"}, "batch_size: expected a number, got 'lots'"),
        ({"num_epochs": [1]}, "num_epochs: expected a number, got [1]"),
        ({"num_epochs": 2.5}, "num_epochs: expected a whole number >= 1, got 2.5"),
        ({"lr": True}, "lr: expected a number, got True"),
        ({"discount_factor": "nan"}, "discount_factor: expected a finite number >= 0, got 'nan'"),
        ({"loss_type": 3}, "loss_type: expected a string, got 3"),
    ],
)
def test_hyperparameters_of_the_wrong_type_name_the_key(tmp_path: Path, hyper: dict, expected: str) -> None:
    path = tmp_path / "hyperparameters.json"
    path.write_text(json.dumps(hyper))
    with pytest.raises(ConfigError, match=re.escape(f"{path}: {expected}")):
        overrides_from_files(None, path)
    path.write_text(json.dumps({"batch_size": "32", "lr": "0.001"}))  # DeepRacer's exports write some as strings
    assert "algo.learning_rate=0.001" in overrides_from_files(None, path).overrides


def test_a_model_metadata_path_that_is_a_folder_is_named(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="is a folder; give the JSON file itself"):
        overrides_from_files(tmp_path, None)


@pytest.mark.slow
def test_sweep_over_the_four_experiments_and_its_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A tiny-budget sweep (128 steps each; a multirun composes its shared overrides before the experiment's groups,
    so only keys every member has can be set); the report sets the article's laps beside racekit's, and the members'
    training sim-traces parse as deepracer-utils parses them."""
    sweep = tmp_path / "sweep"
    result = _run(
        "train", "-m", "experiment=deepracer_ex1,deepracer_ex2,deepracer_ex3,deepracer_ex4", "algo=ppo",
        "budget.steps=128", "algo.n_steps=64", "log.progress_bar=false",
        f"hydra.sweep.dir={sweep}", cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr[-3000:]
    # The report in this process, through its console script's entry point (a process start added seconds).
    assert deepracer_main(["report", str(sweep)]) == 0, capsys.readouterr().err[-3000:]
    rows = json.loads((sweep / "deepracer_report.json").read_text())
    assert [r["experiment"] for r in rows] == [f"deepracer_ex{k}" for k in (1, 2, 3, 4)]
    assert (
        [r["article_best_lap_s"] for r in rows] == [16.666, 11.935, 13.260, 11.679] == list(ARTICLE_BEST_LAP_S.values())
    )
    assert all(r["track"] == "reinvent_base_2020" and r["steps"] == 128 for r in rows)
    table = (sweep / "deepracer_report.md").read_text()
    assert "| deepracer_ex3 | reinvent_base_2020 | 13.260 |" in table

    # The sim trace, read as deepracer-utils does: header names, the iteration from the file name.
    trace = sweep / "0" / "deepracer" / "training-simtrace"
    files = sorted(trace.glob("*-iteration.csv"))
    assert files
    steps_total = 0
    for path in files:
        iteration = int(re.search(r"(.*)/training-simtrace/(.*)-iteration.csv", path.as_posix()).groups()[1])
        with open(path) as handle:
            reader = csv.DictReader(handle)
            assert reader.fieldnames == FIELDS
            rows = list(reader)
        assert {int(r["episode"]) // 20 for r in rows} == {iteration}  # 20 episodes per iteration
        for r in rows:
            assert r["episode_status"] in {"prepare", "in_progress", "off_track", "immobilized", "reversed",
                                           "lap_complete", "crashed", "time_up"}  # fmt: skip
        first = [r for r in rows if r["steps"] == "1.0"]
        assert first and all(r["episode_status"] == "prepare" and float(r["reward"]) == 0.0 for r in first)
        ends = [r for r in rows if r["done"] == "True"]
        assert all(r["episode_status"] != "in_progress" for r in ends)
        steps_total += len(rows)
    assert steps_total <= 128
    (log,) = (sweep / "0" / "deepracer" / "logs" / "training").glob("*-robomaker.log")
    lines = [line for line in log.read_text().splitlines() if line.startswith("SIM_TRACE_LOG:")]
    assert len(lines) == steps_total and all(len(line.split(":", 1)[1].split(",")) == 19 for line in lines)
    assert list((sweep / "0" / "deepracer").glob("evaluation-*/evaluation-simtrace/0-iteration.csv"))


@pytest.mark.slow
def test_racekit_deepracer_train_imports_the_files_and_records_the_differences(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    meta, hyper = tmp_path / "model_metadata.json", tmp_path / "hyperparameters.json"
    meta.write_text(json.dumps({"action_space_type": "continuous", "training_algorithm": "clipped_ppo",
                                "action_space": {"steering_angle": {"low": -20, "high": 20},
                                                 "speed": {"low": 1.0, "high": 2.0}}}))  # fmt: skip
    hyper.write_text(json.dumps({"loss_type": "huber", "num_episodes_between_training": 1, "batch_size": 512}))
    # reinvent2018: ceil(17.709 m / 1.5 m/s x 15 Hz) = 178 steps a lap = n_steps; batch 512 shrinks to 128.
    run = tmp_path / "run"
    # In this process, through the console script's entry point (a process start added seconds and no check).
    code = deepracer_main([
        "train", "--model-metadata", str(meta), "--hyperparameters", str(hyper), "reward=deepracer_centerline",
        "budget.steps=150", "eval.select_every_steps=null", "log.progress_bar=false", f"hydra.run.dir={run}",
    ])  # fmt: skip
    out, err = capsys.readouterr()
    assert code == 0, err[-3000:]
    assert "no exact SB3 equivalent" in out and "huber" in out
    record = json.loads((run / "deepracer_import.json").read_text())
    assert any("shrunk to 128" in note for note in record["no_exact_equivalent"])  # 1 lap: 178 steps
    config = (run / ".hydra" / "config.yaml").read_text()
    assert "steering_low: -20.0" in config and "n_steps: 178" in config
    # The model's files say what was used: the shrunk minibatch, MSE for Huber, the file's one episode per iteration.
    used = json.loads((run / "deepracer" / "model" / "model_metadata.json").read_text())
    assert used["action_space"] == {"steering_angle": {"low": -20.0, "high": 20.0}, "speed": {"low": 1.0, "high": 2.0}}
    written = json.loads((run / "deepracer" / "ip" / "hyperparameters.json").read_text())
    assert (written["batch_size"], written["loss_type"], written["num_episodes_between_training"]) == (
        128, "mean squared error", 1
    )  # fmt: skip
    first = (run / "deepracer" / "training-simtrace" / "0-iteration.csv").read_text().splitlines()
    assert {r["episode"] for r in csv.DictReader(first)} == {"0"}  # an iteration is one episode


def test_import_of_a_sac_model(tmp_path: Path) -> None:
    meta = tmp_path / "model_metadata.json"
    meta.write_text(json.dumps({"action_space_type": "continuous", "training_algorithm": "sac",
                                "action_space": {"steering_angle": {"low": -30, "high": 30},
                                                 "speed": {"low": 0.5, "high": 1.5}}}))  # fmt: skip
    hyper = tmp_path / "hyperparameters.json"
    hyper.write_text(json.dumps({"sac_alpha": 0.5, "num_episodes_between_training": 2}))
    imported = overrides_from_files(meta, hyper, track_length_m=17.709)
    # 2 laps at 1.0 m/s and 15 Hz: 2 x ceil(265.6) = 532 steps between updates, one gradient step per step.
    assert {"algo=sac", "algo.ent_coef=0.5", "algo.train_freq=532", "algo.gradient_steps=-1"} <= set(imported.overrides)
    assert any("tau = 1" in note for note in imported.notes)
    spec = load_spec([*DEEPRACER, "track=reinvent2018", "reward=deepracer_ex1", *imported.overrides])
    assert spec.algo.type == "sac" and spec.algo.params.ent_coef == 0.5


def test_2019_model_metadata_imports_with_deepracer_s_clipping_and_defaults(tmp_path: Path) -> None:
    """A 2019 console file: speeds up to 8 m/s, no action_space_type, training_algorithm, version or sensor."""
    from racekit_deepracer.importer import DeepRacerImportWarning

    actions = [{"steering_angle": s, "speed": v, "index": i} for i, (s, v) in enumerate(
        [(-30, 2.67), (0, 5.33), (30, 8.0), (45, 0.05)])]  # fmt: skip
    (tmp_path / "model_metadata.json").write_text(json.dumps({"action_space": actions}))
    with pytest.warns(DeepRacerImportWarning) as caught:
        imported = overrides_from_files(tmp_path / "model_metadata.json", None, 17.709)
    said = [str(w.message) for w in caught]
    for expected in (
        "action_space[1].speed: 5.33 clipped to 4", "action_space[2].speed: 8 clipped to 4",
        "action_space[3].speed: 0.05 clipped to 0.1", "action_space[3].steering_angle: 45 clipped to 30",
        "action_space_type: missing; DeepRacer's default 'discrete'",
        "training_algorithm: missing; DeepRacer's default 'clipped_ppo'", "version: missing; DeepRacer's default '1'",
    ):  # fmt: skip
        assert any(s.startswith("model_metadata.json: ") and expected in s for s in said), (expected, said)
    assert (
        "action.actions=[{steering_angle:-30.0,speed:2.67},{steering_angle:0.0,speed:4.0},"
        "{steering_angle:30.0,speed:4.0},{steering_angle:30.0,speed:0.1}]" in imported.overrides
    )
    assert "algo=ppo" in imported.overrides
    spec = load_spec([*DEEPRACER, "track=reinvent2018", "reward=deepracer_centerline", *imported.overrides])
    assert [a.speed for a in spec.action.params.actions] == [2.67, 4.0, 4.0, 0.1]
    # A file that gives everything within DeepRacer's bounds imports without a warning.
    (tmp_path / "m.json").write_text(json.dumps({"action_space": actions[:1], "action_space_type": "discrete",
        "training_algorithm": "clipped_ppo", "version": "5", "sensor": ["FRONT_FACING_CAMERA"],
        "neural_network": "DEEP_CONVOLUTIONAL_NETWORK_SHALLOW"}))  # fmt: skip
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", DeepRacerImportWarning)
        overrides_from_files(tmp_path / "m.json", None, 17.709)


@pytest.mark.parametrize(
    ("sensor", "observation", "said"),
    [(["LIDAR"], [], "racekit's LiDAR"), (["FRONT_FACING_CAMERA", "LIDAR"], ["observation=deepracer_camera"],
      "the camera alone"), (["STEREO_CAMERAS"], ["observation=deepracer_camera"], "no stereo pair")],
)  # fmt: skip
def test_the_sensor_list_picks_the_observation(sensor: list[str], observation: list[str], said: str) -> None:
    from racekit_deepracer.importer import sensor_overrides

    overrides, notes = sensor_overrides({"sensor": sensor, "neural_network": "DEEP_CONVOLUTIONAL_NETWORK_SHALLOW"})
    assert overrides == observation
    assert any(said in note for note in notes), notes
