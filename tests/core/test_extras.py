"""A missing optional dependency ends with exit 2 and the ``pip install 'racekit[EXTRA]'`` that installs it.

Each case runs the real ``racekit`` command in a fresh process where the package is made missing by a
``sitecustomize.py`` on ``PYTHONPATH``: an import hook that answers ``ModuleNotFoundError`` for the blocked names,
as an environment without them would. The real libraries are installed here; only their absence is simulated.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

import pytest

from racekit.core.extras import LAUNCHERS
from tests.conftest import REPO, run_racekit

SITECUSTOMIZE = '''
import os
import sys
from importlib.abc import MetaPathFinder

BLOCKED = tuple(filter(None, os.environ.get("RACEKIT_TEST_BLOCK", "").split(",")))


class Blocker(MetaPathFinder):
    """Every blocked module (and its submodules) is missing, as in an environment that never installed it."""

    def find_spec(self, name, path=None, target=None):
        if any(name == b or name.startswith(b + ".") for b in BLOCKED):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None


sys.meta_path.insert(0, Blocker())
'''


def _without(tmp_path: Path, *blocked: str) -> dict[str, str]:
    shim = tmp_path / "shim"
    shim.mkdir(exist_ok=True)
    (shim / "sitecustomize.py").write_text(SITECUSTOMIZE)
    path = os.pathsep.join([str(shim), str(REPO), os.environ.get("PYTHONPATH", "")])
    return {"PYTHONPATH": path, "RACEKIT_TEST_BLOCK": ",".join(blocked)}


def _extras() -> dict[str, list[str]]:
    return tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["optional-dependencies"]


CASES = {
    "joblib_launcher": (
        ("hydra_plugins.hydra_joblib_launcher", "joblib"),
        ["train", "-m", "seed=1,2", "hydra/launcher=joblib"],
        "hydra/launcher=joblib needs 'hydra-joblib-launcher'",
        "launchers",
    ),
    "submitit": (
        ("submitit",),
        ["train", "-m", "seed=1", "hydra/launcher=submitit_local"],
        "hydra/launcher=submitit_local needs 'submitit'",
        "launchers",
    ),
    "ray": (
        ("ray", "hydra_plugins.hydra_ray_launcher"),
        ["train", "seed=1,2", "hydra/launcher=ray", "--multirun"],
        "hydra/launcher=ray needs 'hydra-ray-launcher'",
        "hydra-ray",
    ),
    "racekit_ray": (
        ("ray",),
        ["train", "-m", "seed=1,2", "hydra/launcher=racekit_ray"],
        "hydra/launcher=racekit_ray needs 'ray'",
        "ray",
    ),
    "optuna": (
        ("optuna",),
        ["tune", "tune.n_trials=1", "budget.steps=10"],
        "racekit tune needs 'optuna'",
        "tune",
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_missing_extra_names_its_pip_install(case: str, tmp_path: Path) -> None:
    blocked, args, expected, extra = CASES[case]
    where = f"tune.dir={tmp_path / 'tune'}" if args[0] == "tune" else f"hydra.sweep.dir={tmp_path / 'sweep'}"
    result = run_racekit(*args, where, cwd=tmp_path, env=_without(tmp_path, *blocked))
    err = result.stderr.strip()
    assert result.returncode == 2, result.stdout[-2000:] + err[-3000:]
    assert err == (
        f"racekit: error: {expected}, which is not installed: pip install 'racekit[{extra}]' "
        f"(in a clone of racekit: pip install -e '.[{extra}]')"
    )
    assert "Traceback" not in result.stdout + err and not (tmp_path / "sweep").exists()
    assert extra in _extras()  # the command names an extra that exists


def test_a_missing_pybullet_names_its_extra_when_a_pybullet_car_is_built(tmp_path: Path) -> None:
    run = tmp_path / "run"
    result = run_racekit("train", "backend=pybullet", "budget.steps=300", "log.progress_bar=false",
                         f"hydra.run.dir={run}", cwd=tmp_path, env=_without(tmp_path, "pybullet"))  # fmt: skip
    assert result.returncode == 2, result.stderr[-3000:]
    assert result.stderr.strip().endswith(
        "racekit: error: backend=pybullet needs 'pybullet', which is not installed: pip install 'racekit[pybullet]' "
        "(in a clone of racekit: pip install -e '.[pybullet]')"
    )
    assert "Traceback" not in result.stderr and "pybullet" in _extras()
    assert not (run / "models" / "final.zip").exists()


def test_the_shim_blocks_only_what_it_names(tmp_path: Path) -> None:
    # The same shim with nothing blocked: the joblib launcher is found and Hydra shows its config, so the failures
    # above come from the blocked import, not from the shim itself.
    result = run_racekit("train", "hydra/launcher=joblib", "--cfg", "hydra", "-p", "hydra.launcher", cwd=tmp_path,
                         env=_without(tmp_path))  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    assert "JoblibLauncher" in result.stdout


def test_every_launcher_racekit_names_points_at_an_extra_that_installs_it() -> None:
    extras = _extras()
    for launcher, (modules, extra) in LAUNCHERS.items():
        plugin = modules[0].split(".")[1]
        # racekit's own launcher plugins ship with racekit: the extra installs the library they drive.
        package = modules[1] if (REPO / "hydra_plugins" / plugin).is_dir() else plugin.replace("_", "-")
        assert any(dep.startswith(package) for dep in extras[extra]), (launcher, extra)


def test_an_install_without_the_search_path_plugin_still_finds_project_options(tmp_path: Path) -> None:
    # An editable install made before hydra_plugins/ existed cannot import it: racekit loads it from the checkout,
    # so the project's ./conf is still searched.
    (tmp_path / "conf" / "reward").mkdir(parents=True)
    (tmp_path / "conf" / "reward" / "mine.yaml").write_text("# mine\nprogress: {type: progress, per_metre: 3.0}\n")
    env = _without(tmp_path, "hydra_plugins.racekit_searchpath")
    result = run_racekit("train", "reward=mine", "--cfg", "job", "-p", "reward", cwd=tmp_path, env=env)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "per_metre: 3.0" in result.stdout
