#!/usr/bin/env bash
# Peak resident memory of the default `racekit train` (the main job), and how much of it is the replay buffer.
set -euo pipefail
cd "$(dirname "$0")/.."
run=$(mktemp -d)/run
/usr/bin/time -v .venv/bin/racekit train "hydra.run.dir=$run" "$@" 2> "$run.time" | tail -4
grep -E "Maximum resident set size|Elapsed \(wall clock\)" "$run.time"
.venv/bin/python - "$run" <<'PY'
import pickle, sys
from pathlib import Path
models = Path(sys.argv[1]) / "models"
buffers = sorted(models.glob("stage_*_replay_buffer.pkl"))
if buffers:
    buffer = pickle.loads(buffers[-1].read_bytes())
    arrays = [getattr(buffer, name) for name in ("observations", "next_observations", "actions", "rewards", "dones",
                                                  "timeouts") if getattr(buffer, name, None) is not None]
    print(f"replay buffer: {buffer.buffer_size} transitions, {sum(a.nbytes for a in arrays) / 2**20:.1f} MiB")
PY
