#!/usr/bin/env bash
# A resumable queue of training runs, one at a time: `nohup nice -n 10 train/queue.sh QUEUE_FILE &`.
# QUEUE_FILE: one run a line, `RUN_DIR ARGS...` (ARGS: those of `python -m train`, without --out); `#` comments.
# A run whose RUN_DIR/run.json says "finished" is skipped; one with a config.yml but not finished is continued
# with --resume (from its newest checkpoint).  Logs: runs/queue/<run name>.log; the queue's own: runs/queue/queue.log.
# PYTHON (default /work/main/.venv/bin/python or python) runs the trainings from the current directory.
# Under autogroup scheduling nice ranks only within a session: to yield to other sessions, also write the
# niceness to /proc/<pid>/autogroup (docs/sweeps.md, "Running a search beside other work").
set -u
queue=${1:?usage: train/queue.sh QUEUE_FILE}
py=${PYTHON:-python}
mkdir -p runs/queue
log=runs/queue/queue.log
while read -r run args; do
  [[ -z "${run:-}" || "$run" == \#* ]] && continue
  if [[ -f "$run/run.json" ]] && grep -q '"status": "finished"' "$run/run.json"; then
    echo "$(date -u +%FT%TZ) skip $run (finished)" >> "$log"; continue
  fi
  resume=""
  [[ -f "$run/config.yml" ]] && resume="--resume"
  echo "$(date -u +%FT%TZ) start $run $resume" >> "$log"
  # shellcheck disable=SC2086
  PYTHONPATH=$PWD "$py" -m train $args --out "$run" --no-progress-bar $resume \
    > "runs/queue/$(basename "$run").log" 2>&1 < /dev/null
  echo "$(date -u +%FT%TZ) end $run rc=$?" >> "$log"
done < "$queue"
echo "$(date -u +%FT%TZ) queue done" >> "$log"
