"""``racekit evaluate``'s own options: ``gif=`` is a boolean or an error naming it (``gif=maybe`` used to mean no
GIF), and ``model=`` names a model in the run's ``models/``, never a path out of the run."""

from __future__ import annotations

from pathlib import Path

import pytest

from racekit.core.errors import ConfigError
from racekit.run.evaluate_args import model_path, parse_bool
from racekit.run.rundir import RunDir

SPELLINGS = [("true", True), ("Yes", True), ("1", True), ("on", True), ("false", False), ("NO", False), ("0", False)]


@pytest.mark.parametrize(("text", "expected"), [*SPELLINGS, (" off ", False)])
def test_boolean_spellings(text: str, expected: bool) -> None:
    assert parse_bool("gif", text) is expected


@pytest.mark.parametrize("text", ["maybe", "", "2", "truee", "y e s"])
def test_anything_else_names_the_option(text: str) -> None:
    with pytest.raises(ConfigError, match=rf"^gif={text}: not a boolean; give gif=true or gif=false$"):
        parse_bool("gif", text)


@pytest.fixture
def run(tmp_path: Path) -> RunDir:
    run = RunDir(tmp_path / "run")
    run.models.mkdir(parents=True)
    for name in ("best", "final", "stage_0"):
        run.model(name).write_bytes(b"PK")
    (tmp_path / "x.zip").write_bytes(b"PK")  # a file outside the run that ../../x would reach
    return run


@pytest.mark.parametrize("name", ["best", "final", "stage_0", "not_there"])
def test_a_name_is_the_zip_in_models(run: RunDir, name: str) -> None:
    assert model_path(run, name) == run.models / f"{name}.zip"


@pytest.mark.parametrize("name", ["../../x", "../final", "/etc/passwd", "sub/best", "..", ".", "", "..\\x"])
def test_a_path_is_refused_naming_the_option_and_the_models(run: RunDir, name: str) -> None:
    with pytest.raises(ConfigError) as caught:
        model_path(run, name)
    message = str(caught.value)
    assert message.startswith(f"model={name}: give the name of a model in {run.models}")
    assert "there: best, final, stage_0, or stages" in message


def test_a_link_out_of_the_run_is_refused(run: RunDir, tmp_path: Path) -> None:
    (run.models / "elsewhere.zip").symlink_to(tmp_path / "x.zip")
    with pytest.raises(ConfigError, match=r"^model=elsewhere: "):
        model_path(run, "elsewhere")
