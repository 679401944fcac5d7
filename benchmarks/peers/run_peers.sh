#!/usr/bin/env bash
# Run the peer benchmarks, each in its own virtual environment (made on first use under
# ~/.cache/bellman-lab-peers), and print their figures as one JSON line on the last line.
# `run_peers.sh online` runs only MushroomRL's online SARSA (for benchmarks/online.py --peers).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cache="${BELLMAN_PEERS_DIR:-$HOME/.cache/bellman-lab-peers}"
mkdir -p "$cache"
venv() {  # venv NAME PACKAGE...
  local dir="$cache/$1"; shift
  if [ ! -x "$dir/bin/python" ]; then
    python3 -m venv "$dir" >&2
    "$dir/bin/pip" install -q "$@" >&2
  fi
  echo "$dir/bin/python"
}
mushroom=$(venv mushroom mushroom-rl==1.10.2)
if [ "${1:-}" = "online" ]; then  # only the online-learning peer (benchmarks/online.py --peers)
  PYTHONPATH="$here/../.." "$mushroom" "$here/mushroom_online.py" 2>/dev/null | tail -n 1
  exit 0
fi
drake=$(venv drake drake)
d=$("$drake" "$here/drake_vi.py" 2>/dev/null | tail -n 1)
m=$(PYTHONPATH="$here/../.." "$mushroom" "$here/mushroom_lspi.py" 2>/dev/null | tail -n 1)
python3 -c "import json,sys; print(json.dumps({**json.loads(sys.argv[1]), **json.loads(sys.argv[2])}))" "$d" "$m"
