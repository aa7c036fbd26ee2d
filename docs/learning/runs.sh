#!/bin/bash
# The runs behind the tables of docs/learning.md: each writes NAME.json, NAME.png
# and NAME.txt here; `python docs/learning/summarize.py` prints the tables. About 1.5 h of CPU
# in all on this project's 2-core machine (ran as three nice'd streams beside other jobs).
# The expected-plan-change-ahead reruns at the end: 1-13 min each (random and it, at load 2-8).
set -e
cd "$(dirname "$0")/../.."
run() {  # NAME STRATEGIES... -- inhand experiment simulate options
  name=$1; shift
  strategies=()
  while [ "$1" != "--" ]; do strategies+=(--strategy "$1"); shift; done
  shift
  nice -n 19 .venv/bin/inhand experiment simulate "$@" "${strategies[@]}" \
    --output docs/learning/$name.json --png docs/learning/$name.png > docs/learning/$name.txt
}
ALL="random entropy margin expected-kl expected-kl-path expected-plan-change"
# The issue's target objects: the ball and the median object by parent sets (phone, 156 of
# 72-420), up to 2000 recordings; the other seven objects up to 1000.
run ball $ALL -- --object ball --budget 2000 --seeds 5 --checkpoint-every 50
run phone $ALL -- --object phone --budget 2000 --seeds 5 --checkpoint-every 50
for object in key mug_handle mug_body pen ladle book bottle; do
  run $object $ALL -- --object $object --budget 1000 --seeds 5 --checkpoint-every 50
done
# expected-plan-change again after its tie-break (ties to the path KL value) was added: the
# same populations, so random must come out number for number (summarize.py checks).
for object in key mug_handle mug_body pen; do
  run $object-plan-change random expected-plan-change -- --object $object --budget 1000 \
    --seeds 5 --checkpoint-every 50
done
for object in ball phone; do
  run $object-plan-change random expected-plan-change -- --object $object --budget 2000 \
    --seeds 5 --checkpoint-every 50
done
# expected-plan-change-ahead (issue 15's median-object target) on the same populations; the
# ball to 1000 only (CPU time), so it gets its own table instead of a column.
run phone-ahead random expected-plan-change-ahead -- --object phone --budget 2000 --seeds 5 \
  --checkpoint-every 50
run ball-ahead-1000 random expected-plan-change-ahead -- --object ball --budget 1000 --seeds 5 \
  --checkpoint-every 50
# Two other populations: subjects sharing one habit, and each with their own.
POPULATION="random entropy margin expected-kl-path expected-plan-change"
for object in ball phone; do
  run $object-shared-habit $POPULATION -- --object $object --budget 600 --seeds 5 \
    --checkpoint-every 50 --subject-concentration 10000
  run $object-own-habits $POPULATION -- --object $object --budget 600 --seeds 5 \
    --checkpoint-every 50 --subject-concentration 3
done
# Batches for several stations (10 on the ball, 20 on the phone): the top k of one-at-a-time
# values against k chosen jointly.
run batch-ball random expected-kl-path batch-expected-kl-path joint-expected-kl-path -- \
  --object ball --budget 600 --seeds 5 --checkpoint-every 50 --batch 10
run batch-phone random expected-kl-path batch-expected-kl-path joint-expected-kl-path -- \
  --object phone --budget 600 --seeds 5 --checkpoint-every 50 --batch 20
# The whole-lab campaign: the strategy also picks the object.
run campaign random entropy expected-kl-path expected-plan-change -- --object all \
  --budget 600 --seeds 3 --checkpoint-every 100
# expected-plan-change-ahead, the queue's default, on the other runs' populations too (so
# summarize.py merges it as a column): the other seven objects, then the two populations, the
# campaign and the ball to 2000 (which supersedes ball-ahead-1000).
for object in key mug_handle mug_body pen ladle book bottle; do
  run $object-ahead random expected-plan-change-ahead -- --object $object --budget 1000 \
    --seeds 5 --checkpoint-every 50
done
for object in ball phone; do
  run $object-shared-habit-ahead random expected-plan-change-ahead -- --object $object \
    --budget 600 --seeds 5 --checkpoint-every 50 --subject-concentration 10000
  run $object-own-habits-ahead random expected-plan-change-ahead -- --object $object \
    --budget 600 --seeds 5 --checkpoint-every 50 --subject-concentration 3
done
run campaign-ahead random expected-plan-change-ahead -- --object all --budget 600 --seeds 3 \
  --checkpoint-every 100
run ball-ahead random expected-plan-change-ahead -- --object ball --budget 2000 --seeds 5 \
  --checkpoint-every 50
