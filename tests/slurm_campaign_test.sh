#!/usr/bin/env bash
# A 40-episode campaign through a one-node Slurm cluster brought up here
# (scripts/slurm_test_cluster.sh), compared with the same campaign run
# locally: the same result lines, byte for byte.
#   tests/slurm_campaign_test.sh DANGERFIELD SOURCE_DIR
# Exit 77 (skipped) without root or without Slurm and munge (make deps).
set -euo pipefail
program=$1
src=$2
for b in munged mungekey slurmctld slurmd sbatch; do
  command -v "$b" >/dev/null || { echo "skipped: $b not found (make deps installs slurm-wlm and munge)"; exit 77; }
done
[ "$(id -u)" -eq 0 ] || { echo "skipped: a Slurm cluster needs root"; exit 77; }

tmp=$(mktemp -d)
trap '"$src/scripts/slurm_test_cluster.sh" --down "$tmp/cluster"; rm -rf "$tmp"' EXIT
"$src/scripts/slurm_test_cluster.sh" "$tmp/cluster"
export SLURM_CONF=$tmp/cluster/slurm.conf
export DANGERFIELD_DATA_DIR=$src

# Fewer episodes under the sanitizers (DANGERFIELD_TEST_SCALE < 1).
episodes=$(awk -v s="${DANGERFIELD_TEST_SCALE:-1}" 'BEGIN { n = int(40 * s); print (n < 8 ? 8 : (n > 40 ? 40 : n)) }')
cat > "$tmp/campaign.yaml" <<YAML
name: slurm_test
scenario: $src/tests/data/scenarios/machine_tending_short.yaml
controllers: [ssm, danger_field+ssm]
episodes: $episodes
seed: 5
duration_s: 15
people:
  count: {choice: [1, 2]}
  speed_mps: {uniform: [0.8, 1.6]}
  goal: {choice: [across, random]}
  goal_radius_m: {uniform: [0.6, 1.5]}
  stop_distance_m: {uniform: [0.3, 1.0]}
  stay_s: {uniform: [1, 4]}
tracker:
  latency_s: {uniform: [0.03, 0.2]}
YAML
"$program" campaign "$tmp/campaign.yaml" --out "$tmp/slurm" --slurm --array-size 4 --wait
"$program" campaign "$tmp/campaign.yaml" --out "$tmp/local" --jobs 2 --quiet
runs=$(wc -l < "$tmp/slurm/episodes.jsonl")
[ "$runs" -eq $((2 * episodes)) ] || { echo "FAIL: $runs runs collected, expected $((2 * episodes))"; exit 1; }
if ! cmp -s <(sort "$tmp/slurm/episodes.jsonl") <(sort "$tmp/local/episodes.jsonl"); then
  echo "FAIL: the Slurm run's lines differ from the local run's"
  diff <(sort "$tmp/slurm/episodes.jsonl") <(sort "$tmp/local/episodes.jsonl") | head -5
  exit 1
fi
for f in "$tmp/local/cases/"*.yaml; do
  [ -e "$f" ] || continue
  cmp -s "$f" "$tmp/slurm/cases/$(basename "$f")" || { echo "FAIL: case $(basename "$f") differs"; exit 1; }
done
echo "ok: $runs runs through Slurm (4 array tasks) equal the local run's, byte for byte"
