#!/bin/bash
# The runs behind docs/inference.md: each writes NAME.json and NAME.txt here. About 20 minutes of
# CPU in all (nice'd); `python docs/inference/summarize.py` prints the tables.
set -e
cd "$(dirname "$0")/../.."
run() {  # NAME -- inhand experiment inference options
  name=$1; shift
  nice -n 19 .venv/bin/inhand experiment inference "$@" --output docs/inference/$name.json \
    > docs/inference/$name.txt
}
CHECKPOINTS="--recordings 0 --recordings 50 --recordings 100 --recordings 200 --recordings 300 \
  --recordings 500 --recordings 1000"
# The issue's target objects, 10 seeds: the ball and the median object by parent sets
# (mug_body, 90 of 30-342), against the number of recordings.
for object in ball mug_body; do
  run $object --object $object $CHECKPOINTS --seeds 10
done
# The other seven objects after 1000.
for object in key mug_handle pen phone ladle book bottle; do
  run $object --object $object --recordings 0 --recordings 1000 --seeds 5
done
# Populations further from Q*(p_true): every subject with their own habits, and shared habits
# far from it.
for object in ball mug_body; do
  run $object-own-habits --object $object $CHECKPOINTS --seeds 5 --subject-concentration 3
  run $object-far --object $object $CHECKPOINTS --seeds 5 --concentration 3
done
