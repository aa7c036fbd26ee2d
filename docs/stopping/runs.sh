#!/bin/bash
# The runs behind docs/stopping.md: the queue's default strategy (expected-plan-change-ahead)
# alone, 3 seeds, scored every 50 recordings; each writes NAME.json and NAME.txt here.
# `python docs/stopping/summarize.py` prints the table. Under an hour of CPU (nice'd).
set -e
cd "$(dirname "$0")/../.."
run() {  # NAME -- inhand experiment simulate options
  name=$1; shift
  nice -n 19 .venv/bin/inhand experiment simulate --strategy expected-plan-change-ahead --seeds 3 \
    --checkpoint-every 50 "$@" --output docs/stopping/$name.json > docs/stopping/$name.txt
}
for object in book ball key bottle mug_body mug_handle phone pen ladle; do
  run $object --object $object --budget 1000
done
# The other populations: one shared habit, each subject their own, and far from the prior
# (concentration 3, 10 % of parent sets with a move the expert calls impossible).
for object in ball mug_body; do
  run $object-shared-habit --object $object --budget 1000 --subject-concentration 10000
  run $object-own-habits --object $object --budget 1000 --subject-concentration 3
  run $object-far --object $object --budget 1000 --concentration 3 --novel-fraction 0.1
done
