"""The limit cache's lock: two processes that need the same limit at the same moment solve it once."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

# A process that composes a small oval (about 226 m: a solve of a few seconds), says it is ready, waits for the go
# file, then solves the limit and prints what it got.
SOLVER = """
import json, sys, time
from pathlib import Path
from racekit.core.config import load_spec
from racekit.envs.core import build_track
from racekit.laptime.limit import solve_limit
spec = load_spec(["track=oval", "track.straight=50", "track.radius=20", "track.width=8", "vehicle=etk800"])
track = build_track(spec)
print("ready", flush=True)
go = Path(sys.argv[1])
while not go.exists():
    time.sleep(0.005)
entry = solve_limit(track, spec.vehicle, check_mesh=False)
print(json.dumps({"hit": entry["stats"]["cache_hit"], "t_ref_s": entry["t_ref_s"], "t_pm_s": entry["t_pm_s"]}))
"""


def test_two_processes_solving_the_same_limit_at_once_solve_it_once(tmp_path: Path) -> None:
    go = tmp_path / "go"
    env = {**os.environ, "RACEKIT_CACHE": str(tmp_path / "cache"), "OMP_NUM_THREADS": "1"}
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", SOLVER, str(go)], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        for _ in range(2)
    ]
    for proc in procs:  # both past their imports and at the start line
        assert proc.stdout is not None and proc.stdout.readline().strip() == "ready", proc.communicate()[1][-2000:]
    go.touch()  # both ask for the limit within milliseconds: without the lock, both would solve it
    results = []
    for proc in procs:
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err[-2000:]
        results.append(json.loads(out.strip().splitlines()[-1]))
    # One solved it; the other waited for it and read the same entry from the cache.
    assert sorted(r["hit"] for r in results) == [False, True]
    assert results[0]["t_ref_s"] is not None and results[0]["t_ref_s"] > 0
    assert results[0]["t_ref_s"] == results[1]["t_ref_s"] and results[0]["t_pm_s"] == results[1]["t_pm_s"]
    entries = list((tmp_path / "cache" / "limits").glob("*.json"))
    assert len(entries) == 1 and json.loads(entries[0].read_text())["t_ref_s"] == results[0]["t_ref_s"]
