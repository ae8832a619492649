"""A run directory's models and replay buffers are pickles: racekit unpickles only what it wrote for this user, or
what the user trusts (``trust=true``); an untrusted model loads its weights only (docs/trust.md)."""

from __future__ import annotations

import base64
import json
import pickle
import shutil
import zipfile
from collections.abc import Iterator
from pathlib import Path

import pytest

from racekit.components.algos import ALGOS
from racekit.core import trust
from racekit.core.config import load_spec
from racekit.core.errors import CheckpointError
from racekit.run.model_files import load_model, load_replay_buffer, pickled_entries
from racekit.tools.cli import main
from tests.conftest import TINY


class _Payload:
    """Unpickling it writes ``marker``: what a shared run's pickle could do instead."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[object, tuple[str]]:
        return (exec, (f"open({str(self.marker)!r}, 'w').close()",))


def _tamper_model(path: Path, marker: Path) -> None:
    """Replace the pickled observation_space of an SB3 zip with the payload (the weights stay)."""
    with zipfile.ZipFile(path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(members["data"])
    data["observation_space"][":serialized:"] = base64.b64encode(pickle.dumps(_Payload(marker))).decode()
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(path, "w") as archive:
        for name, content in members.items():
            archive.writestr(name, content)


@pytest.fixture(autouse=True)
def _fresh_permissions() -> Iterator[None]:
    trust.reset()
    yield
    trust.reset()


# One worker under pytest-xdist, so the module fixture (the trained run) is built once.
pytestmark = pytest.mark.xdist_group("trust_models")


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One tiny SAC run, trained through the command line (in this process)."""
    run = tmp_path_factory.mktemp("trust") / "run"
    assert main(["train", *TINY, "eval.select_every_steps=null", f"hydra.run.dir={run}"]) == 0
    trust.reset()
    return run


def test_own_run_evaluates_as_saved_and_a_tampered_copy_runs_no_pickle(
    trained: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # The run racekit trained here: every model and buffer is in its signed record; evaluated with no flag.
    record = json.loads((trained / "trust.json").read_text())["files"]
    assert {"final.zip", "stage_0.zip", "stage_1.zip", "stage_1_replay_buffer.pkl"} <= {e["name"] for e in record}
    capsys.readouterr()
    assert main(["evaluate", str(trained), "model=final"]) == 0
    assert "weights only" not in capsys.readouterr().out

    shared = tmp_path / "shared"
    shutil.copytree(trained, shared)
    marker = tmp_path / "payload_ran"
    _tamper_model(shared / "models" / "final.zip", marker)
    assert "observation_space" in pickled_entries(shared / "models" / "final.zip")
    assert main(["evaluate", str(shared), "model=final"]) == 0
    out = capsys.readouterr().out
    assert "loading its weights only" in out and "observation_space" in out
    assert not marker.exists()
    summary = json.loads((shared / "eval" / "model=final" / "summary.json").read_text())
    assert summary["model"] == "final" and 0.0 <= summary["completion"] <= 1.0
    # The control: trusting the run unpickles the file as SB3 saved it, and the payload runs.
    main(["evaluate", str(shared), "model=final", "trust=true"])
    assert marker.exists()


def test_a_tampered_replay_buffer_is_refused_unless_trusted(trained: Path, tmp_path: Path) -> None:
    spec = load_spec(TINY)
    entry = ALGOS.get(spec.algo.type).factory(spec.algo.params)
    model = load_model(entry, trained / "models" / "stage_1.zip", None, "cpu", trained)
    load_replay_buffer(model, trained / "models" / "stage_1_replay_buffer.pkl", trained)  # its own: loads
    assert model.replay_buffer.size() > 0  # type: ignore[attr-defined]

    shared = tmp_path / "shared"
    (shared / "models").mkdir(parents=True)
    shutil.copy(trained / "trust.json", shared / "trust.json")  # the record does not vouch for new content
    marker = tmp_path / "payload_ran"
    buffer = shared / "models" / "stage_1_replay_buffer.pkl"
    buffer.write_bytes(pickle.dumps(_Payload(marker)))
    with pytest.raises(CheckpointError, match=r"stage_1_replay_buffer\.pkl: this replay buffer was not written"):
        load_replay_buffer(model, buffer, shared)
    assert not marker.exists()
    # A model not in the record, where there is no config to rebuild its pickled parts from: refused, not run.
    tampered = shared / "models" / "stage_1.zip"
    shutil.copy(trained / "models" / "stage_1.zip", tampered)
    _tamper_model(tampered, marker)
    with pytest.raises(CheckpointError, match=r"stage_1\.zip: not written by racekit .*give trust=true"):
        load_model(entry, tampered, None, "cpu", shared)
    assert not marker.exists()
    trust.allow([], whole=True)
    with pytest.raises(CheckpointError):  # trusted: unpickled (the payload is no buffer, so loading fails after)
        load_replay_buffer(model, buffer, shared)
    assert marker.exists()
