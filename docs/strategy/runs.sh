#!/bin/bash
# The runs behind docs/stopping.md's section on the default strategy: expected-plan-change-ahead
# on the ball and the median object (mug_body) on the populations of docs/learning's ball and
# mug_body runs (random_seed 0, 5 seeds: the same populations, so their random rows are the
# reference), scored every 50 recordings. About 20 minutes of CPU (nice'd).
set -e
cd "$(dirname "$0")/../.."
for object in ball mug_body; do
  nice -n 19 .venv/bin/inhand experiment simulate --object $object --strategy expected-plan-change-ahead \
    --budget 1000 --seeds 5 --checkpoint-every 50 --output docs/strategy/$object-ahead.json \
    > docs/strategy/$object-ahead.txt
done
