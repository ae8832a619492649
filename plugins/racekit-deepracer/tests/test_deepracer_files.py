"""The files DeepRacer's tools read, written for every DeepRacer run: the model's model_metadata.json and
hyperparameters.json from what the run used, TrainingMetrics.json, and training logs apart from evaluation logs;
read back with the calls deepracer-utils' analysis notebooks make."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest
from drhelpers import DEEPRACER, ROUTES
from racekit_deepracer.metrics import TrainingMetricsFile
from racekit_deepracer.modelfiles import hyperparameters, log_header, model_metadata

from racekit.core.config import load_spec

EXE = Path(sys.executable).with_name("racekit")


def test_files_name_what_a_ppo_run_with_discrete_actions_used() -> None:
    spec = load_spec([
        *DEEPRACER, "track=reinvent2018", "reward=deepracer_centerline", "action=deepracer_discrete",
        "action.actions=[{steering_angle:-30,speed:0.6},{steering_angle:0,speed:1.2},{steering_angle:30,speed:0.6}]",
        "algo.batch_size=128", "algo.n_epochs=6", "algo.learning_rate=0.0005", "algo.gamma=0.95", "algo.ent_coef=0.02",
        "algo.n_steps=1184", "n_envs=2", "budget.steps=10000", "reward.episodes_per_iteration=4",
    ])  # fmt: skip
    meta, meta_src = model_metadata(spec)
    assert meta == {
        "action_space": [{"steering_angle": -30.0, "speed": 0.6, "index": 0},
                         {"steering_angle": 0.0, "speed": 1.2, "index": 1},
                         {"steering_angle": 30.0, "speed": 0.6, "index": 2}],
        "sensor": ["LIDAR"], "neural_network": "MULTILAYER_PERCEPTRON", "training_algorithm": "clipped_ppo",
        "action_space_type": "discrete", "version": "5",
    }  # fmt: skip
    assert "no counterpart" in meta_src["neural_network"]
    hyper, src = hyperparameters(spec)
    # DeepRacer's 14 keys, in its order; 10000 steps / (1184 steps x 2 cars) = 4.2 -> 5 iterations.
    assert hyper == {
        "batch_size": 128, "num_epochs": 6, "lr": 0.0005, "beta_entropy": 0.02, "sac_alpha": 0.2,
        "discount_factor": 0.95, "loss_type": "mean squared error", "num_episodes_between_training": 4,
        "exploration_type": "categorical", "e_greedy_value": 0.05, "epsilon_steps": 10000, "stack_size": 1,
        "term_cond_max_episodes": 5, "term_cond_avg_score": 100000,
    }  # fmt: skip
    assert list(src) != [] and set(src) == set(hyper)
    no_counterpart = sorted(k for k, why in src.items() if why.startswith("no counterpart"))
    assert no_counterpart == ["e_greedy_value", "epsilon_steps", "sac_alpha", "term_cond_avg_score"]
    assert "2368 steps, not every 4 episodes" in src["num_episodes_between_training"]
    # The training log's header parses as deepracer-utils parses a console log's.
    header = log_header(spec, meta, hyper).splitlines()
    start = header.index("Using the following hyper-parameters") + 1
    end = next(i for i in range(start, len(header)) if "}" in header[i])
    assert json.loads("\n".join(header[start : end + 1])) == hyper
    assert " * /WORLD_NAME: reinvent_base" in header  # track=reinvent2018 is DeepRacer's reinvent_base
    assert "Sensor list ['LIDAR'], network MULTILAYER_PERCEPTRON, simapp_version 5.0" in header


def test_files_of_a_sac_run_and_of_racekit_s_own_actions() -> None:
    spec = load_spec([
        *DEEPRACER, "track=reinvent2018", "reward=deepracer_ex1", "algo=sac", "algo.ent_coef=0.5",
        "algo.train_freq=532", "algo.batch_size=64", "budget.steps=2000",
    ])  # fmt: skip
    meta, _ = model_metadata(spec)
    assert meta["training_algorithm"] == "sac" and meta["action_space_type"] == "continuous"
    assert meta["action_space"] == {"steering_angle": {"low": -30.0, "high": 30.0}, "speed": {"low": 0.5, "high": 1.0}}
    hyper, src = hyperparameters(spec)
    assert (hyper["sac_alpha"], hyper["batch_size"], hyper["term_cond_max_episodes"]) == (0.5, 64, 4)  # 2000 / 532
    assert src["num_epochs"].startswith("no counterpart") and src["beta_entropy"].startswith("no counterpart")
    auto = hyperparameters(load_spec([*DEEPRACER, "track=reinvent2018", "reward=deepracer_ex1", "algo=sac"]))
    assert auto[0]["sac_alpha"] == 1.0 and "learns the temperature" in auto[1]["sac_alpha"]
    # racekit's pedal actions and TD3: no DeepRacer action space, no DeepRacer algorithm; said so.
    spec = load_spec([*DEEPRACER, "track=reinvent2018", "reward=racing", "action=direct", "algo=td3"])
    meta, meta_src = model_metadata(spec)
    assert meta["action_space"] is None and meta["training_algorithm"] == "td3"
    assert meta_src["action_space"].startswith("no counterpart") and meta_src["training_algorithm"].startswith("no")
    hyper, src = hyperparameters(spec)
    assert hyper["num_episodes_between_training"] == 20 and src["num_episodes_between_training"].startswith("no")


def _rows(steps: int, reward: float, progress: float, status: str, episode: int = 0) -> list[list[object]]:
    """Sim-trace rows of one episode: 15 Hz, ``reward`` each step after the prepare step."""
    return [
        [episode, k + 1, 0.0, 0.0, 0.0, 0.0, 0.0, "0", 0.0 if k == 0 else reward, k == steps - 1, True,
         progress * (k + 1) / steps, 0, 17.7, 10.0 + k / 15, "prepare" if k == 0 else status, 0.0, 0, 0.0]
        for k in range(steps)
    ]  # fmt: skip


def test_training_metrics_records_and_resume(tmp_path: Path) -> None:
    path = tmp_path / "metrics" / "TrainingMetrics.json"
    metrics = TrainingMetricsFile(path, per_iteration=2)
    metrics.training(_rows(31, 1.5, 42.7, "off_track", 0), 0)
    assert not path.exists()  # written when an iteration is done, not every episode
    metrics.evaluation(_rows(16, 0.25, 9.9, "immobilized"))
    metrics.training(_rows(151, 2.0, 100.0, "lap_complete", 1), 1)
    body = json.loads(path.read_text())
    assert (body["version"], body["best_model_metric"]) == (2.0, "progress")
    first, evaluation, lap = body["metrics"]
    # 30 rewarded steps of 1.5 = 45; 30 steps at 15 Hz = 2000 ms from the first step's sim time (10 s).
    assert first == {
        "reward_score": 45, "metric_time": 12000, "start_time": 10000, "elapsed_time_in_milliseconds": 2000,
        "episode": 1, "trial": 1, "phase": "training", "completion_percentage": 42, "episode_status": "Off track",
    }  # fmt: skip
    assert (evaluation["phase"], evaluation["episode"], evaluation["trial"]) == ("evaluation", 1, 1)
    assert (evaluation["reward_score"], evaluation["episode_status"]) == (4, "Immobilized")  # 15 x 0.25 = 3.75
    assert (lap["episode"], lap["trial"], lap["episode_status"], lap["completion_percentage"]) == (
        2, 2, "Lap complete", 100
    )  # fmt: skip
    # A resumed run reads the file back and numbers its next training episode after the last one.
    again = TrainingMetricsFile(path, per_iteration=2)
    assert again.training_episodes == 2 and len(again.records) == 3


def _train(tmp_path: Path, *overrides: str) -> Path:
    run = tmp_path / "run"
    result = subprocess.run(
        [str(EXE), "train", *overrides, "log.progress_bar=false", f"hydra.run.dir={run}"],
        cwd=tmp_path, capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr[-3000:]
    return run / "deepracer"


def _csv_rows(path: Path) -> list[dict[str, str]]:
    with open(path) as handle:
        return list(csv.DictReader(handle))


@pytest.mark.slow
def test_deepracer_utils_notebook_calls_on_a_racekit_run(tmp_path: Path) -> None:
    """A 200-step run (2 episodes per iteration, a selection lap every 100 steps and the final evaluation), then
    what the deepracer-utils notebooks do: load the training trace with the model's files, aggregate episodes, plot
    laps and the reward heat map, read the training log's SIM_TRACE_LOG lines, load the evaluation traces, and
    read TrainingMetrics.json with its reader."""
    import matplotlib

    matplotlib.use("Agg")  # the notebooks' plots, without a display
    import matplotlib.pyplot as plt
    from deepracer.logs import AnalysisUtils, DeepRacerLog, PlottingUtils, SimulationLogsIO, TrainingMetrics
    from deepracer.tracks import TrackIO

    model = _train(
        tmp_path, "experiment=deepracer_ex2", "budget.steps=200", "algo.n_steps=100", "algo.batch_size=50",
        "reward.episodes_per_iteration=2", "eval.select_every_steps=100",
    )  # fmt: skip
    # The model's files, as the run used them (ex2: 1.0-2.2 m/s, 6 epochs, discount 0.999).
    hyper = json.loads((model / "ip" / "hyperparameters.json").read_text())
    assert (hyper["batch_size"], hyper["num_epochs"], hyper["discount_factor"]) == (50, 6, 0.999)
    assert (hyper["num_episodes_between_training"], hyper["term_cond_max_episodes"]) == (2, 2)  # 200 / 100
    log = DeepRacerLog(model_folder=str(model))
    log.load_training_trace()
    assert log.hyperparameters() == hyper
    assert log.action_space() == {"steering_angle": {"low": -30.0, "high": 30.0}, "speed": {"low": 1.0, "high": 2.2}}
    assert log.agent_and_network() == {"sensor_list": ["LIDAR"], "network": "MULTILAYER_PERCEPTRON",
                                       "simapp_version": "5"}  # fmt: skip
    df = log.dataframe()
    training_csv = [r for p in sorted((model / "training-simtrace").glob("*.csv")) for r in _csv_rows(p)]
    assert 0 < len(df) == len(training_csv) <= 200

    aggregates = AnalysisUtils.simulation_agg(df)
    assert len(aggregates) == df["episode"].nunique()
    assert set(aggregates["iteration"]) == {e // 2 for e in df["episode"]}
    assert (aggregates["steps"] >= 2).all() and aggregates["progress"].between(0, 100).all()
    AnalysisUtils.analyze_training_progress(aggregates, title="Training progress")
    AnalysisUtils.scatter_aggregates(aggregates, "Stats for all laps")
    track = TrackIO(base_path=str(ROUTES)).load_track("reinvent_base_2020")
    longest = aggregates.nlargest(3, "steps")
    PlottingUtils.plot_selected_laps(longest, df, track)  # one figure per episode, its path on the track
    plt.close("all")
    PlottingUtils.plot_track(df, track)  # the reward heat map
    plt.close("all")

    # The training log holds the training steps only, the same rows as the CSVs.
    (training_log,) = (model / "logs" / "training").glob("training-*-racekit-robomaker.log")
    lines = SimulationLogsIO.load_data(str(training_log))
    from_log = SimulationLogsIO.convert_to_pandas(lines, episodes_per_iteration=2)
    assert len(from_log) == len(df) and sorted(from_log["episode"].unique()) == sorted(df["episode"].unique())
    assert abs(from_log["reward"].sum() - df["reward"].sum()) < 1e-3 * len(df)  # the log prints 4 decimals

    # The evaluation laps: one stream per evaluation env (selection laps, final evaluation), each with its log.
    evaluation = DeepRacerLog(model_folder=str(model))
    evaluation.load_evaluation_trace()
    edf = evaluation.dataframe()
    streams = sorted(edf["stream"].unique())
    assert len(streams) >= 2  # the selection laps' env and the final evaluation's
    for stream in streams:
        logged = SimulationLogsIO.load_data(
            str(model / "logs" / "evaluation" / f"evaluation-{stream}-racekit-robomaker.log")
        )
        assert len(logged) == (edf["stream"] == stream).sum()
    eval_aggregates = AnalysisUtils.simulation_agg(edf, "stream", is_eval=True)
    assert len(eval_aggregates) == edf.groupby(["stream", "episode"]).ngroups

    # TrainingMetrics.json, through its reader: one record per episode of either kind, rewards as the traces sum.
    tm = TrainingMetrics(None, fname=str(model / "metrics" / "TrainingMetrics.json"))
    training = tm.getTraining()
    assert len(training) == len(aggregates) and len(tm.getEvaluation()) == len(eval_aggregates)
    assert sorted(training["reward"]) == sorted(round(r) for r in aggregates["reward"])
    last_progress = df.groupby("episode")["progress"].last()  # DeepRacer's completion: the last step's progress
    assert sorted(training["completion"]) == sorted(int(p) for p in last_progress)
    summary = tm.getSummary(method="mean", summary_index=["r-i", "master_iteration"])
    assert summary["train_episodes"].sum() == len(training)
    tm.plotProgress()
    plt.close("all")
