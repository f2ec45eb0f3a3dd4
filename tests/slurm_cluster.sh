#!/usr/bin/env bash
# The README's Slurm recipe, run for real: submitted to the one-node cluster
# of tools/slurm_local.sh (which .ci/run wraps around this script):
#
#   tools/slurm_local.sh tests/slurm_cluster.sh [PATH/TO/post-opt]
#
# 1. The README's sweep job array (its ```bash blocks, unchanged but for the
#    array size and CPUs per task this host has) over a shuttle sweep, then
#    the merge job (afterok): merged lines equal one machine's, case by case,
#    wall times aside.
# 2. A fault: one array task cancelled while it runs, requeued; --resume
#    finishes its shard with no case lost or repeated.
# 3. The README's Monte Carlo array: merged lines and statistics equal one
#    machine's (the statistics bit for bit).
# 4. The same with first-stage thrust dispersed ±30 %: some samples end
#    early (each such task exits 5, which the README's script accepts), the
#    merge still runs, and its statistics count them as one machine does.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${1:-${CARGO_TARGET_DIR:-$root/target}/release/post-opt}"
[ -x "$bin" ] || { echo "slurm_cluster: no post-opt binary at $bin" >&2; exit 1; }
[ -n "${SLURM_CONF:-}" ] || { echo "slurm_cluster: run me under tools/slurm_local.sh" >&2; exit 1; }
cpus=$(nproc)
work=$(mktemp -d /tmp/slurm-test.XXXXXX)
trap 'rm -rf "$work"' EXIT
# `post-opt` on the PATH, as on a cluster where it is installed.
mkdir -p "$work/bin"
ln -s "$(readlink -f "$bin")" "$work/bin/post-opt"
export PATH="$work/bin:$PATH"

# The README's four ```bash blocks: sweep script, its submission, Monte
# Carlo script, its submission.
awk -v dir="$work" '
    /^```bash$/ { n++; out = dir "/block" n; next }
    /^```$/ { out = ""; next }
    out != "" { print > out }
' "$root/README.md"
for i in 1 2 3 4; do
    [ -s "$work/block$i" ] || { echo "slurm_cluster: README has no bash block $i" >&2; exit 1; }
done
grep -q -- '--job-name=ascent-sweep' "$work/block1"
grep -q -- '--job-name=ascent-mc' "$work/block3"

# What changes for this host: the array and CPUs per task (and samples).
fit() { # FILE TASKS
    sed -e "s/^#SBATCH --array=.*/#SBATCH --array=1-$2/" \
        -e "s/^#SBATCH --cpus-per-task=.*/#SBATCH --cpus-per-task=1/" \
        -e "s/--monte-carlo 100000/--monte-carlo 2000/" "$1"
}

# A folder laid out as the README's commands expect.
setup() { # DIR
    mkdir -p "$1/problems"
    cp "$root/problems/shuttle_ascent.toml" "$1/problems/"
    {
        echo "launch.azimuth_deg,optimize.constraint.altitude_m.target"
        for az in 84 86 88 90 92 94 96 98; do
            for h in 88000 90000 92000 94000 96000 98000 100000 102000; do
                echo "$az,$h"
            done
        done
    } >"$1/cases.csv"
    cat >"$1/dispersions.toml" <<'EOF'
[[dispersion]]
path = "vehicle.first_stage.engine[0].thrust_vac_n"
distribution = "normal"
sigma_relative = 0.01

[[dispersion]]
path = "vehicle.second_stage.engine[0].isp_vac_s"
distribution = "truncated_normal"
sigma = 1.0

[[dispersion]]
path = "atmosphere.density_scale"
distribution = "uniform"
half_width = 0.05
EOF
}

# Waits until no job of this (private) cluster is left, at most $1 s.
wait_idle() {
    for _ in $(seq $(($1 * 5))); do
        [ -z "$(squeue -h -o %i)" ] && return 0
        sleep 0.2
    done
    echo "slurm_cluster: jobs still queued after $1 s:" >&2
    squeue >&2
    return 1
}

state_of() { scontrol show job "$1" | grep -o 'JobState=[A-Z_]*' | sort -u | tr '\n' ' '; }

# The lines without their wall times, for comparing runs.
strip() { sed -e 's/"wall_time_s":[^,}]*//' "$1"; }

same_lines() { # A B WHAT
    if ! cmp -s <(strip "$1") <(strip "$2"); then
        echo "slurm_cluster: $3: the merged lines differ from one machine's" >&2
        diff <(strip "$1") <(strip "$2") | head -c 2000 >&2 || true
        exit 1
    fi
    echo "slurm_cluster: $3: $(wc -l <"$2") cases, each equal to one machine's"
}

# One machine's answers.
setup "$work/one"
(cd "$work/one" && post-opt batch problems/shuttle_ascent.toml --cases cases.csv \
    --jobs "$cpus" --quiet --out one.jsonl)
(cd "$work/one" && post-opt batch problems/shuttle_ascent.toml \
    --monte-carlo 2000 --dispersions dispersions.toml --seed 1 \
    --jobs "$cpus" --quiet --out mc_one.jsonl)
grep -q -- '--monte-carlo 2000 --dispersions dispersions.toml --seed 1' <(fit "$work/block3" 4)

# 1. The sweep array and its merge.
setup "$work/sweep"
cd "$work/sweep"
fit "$work/block1" 4 >sweep.sbatch
bash "$work/block2"
wait_idle 300
[ -s results/all.jsonl ] || { echo "slurm_cluster: the merge job wrote no results/all.jsonl" >&2; exit 1; }
[ -s results/all.csv ]
same_lines "$work/one/one.jsonl" results/all.jsonl "sweep over 4 array tasks"

# 2. A task cancelled while it runs, then requeued.
setup "$work/fault"
cd "$work/fault"
fit "$work/block1" 2 >sweep.sbatch
jid=$(sbatch --parsable sweep.sbatch)
shard=results/shard_1.jsonl
for _ in $(seq 1500); do
    [ -s "$shard" ] && [ "$(wc -l <"$shard")" -ge 2 ] && break
    sleep 0.02
done
scancel "${jid}_1"
for _ in $(seq 100); do
    case "$(state_of "${jid}_1")" in *CANCELLED*) break ;; esac
    sleep 0.1
done
state=$(state_of "${jid}_1")
cut=$(wc -l <"$shard")
case "$state" in
    *CANCELLED*) ;;
    *) echo "slurm_cluster: task 1 is $state after scancel (did it finish first?)" >&2; exit 1 ;;
esac
[ "$cut" -lt 32 ] || { echo "slurm_cluster: task 1 finished its 32 cases before the cancel" >&2; exit 1; }
echo "slurm_cluster: task ${jid}_1 cancelled with $cut of its 32 cases written"
scontrol requeue "${jid}_1"
# A requeued job waits two minutes before it is eligible again; now.
scontrol update JobId="${jid}_1" StartTime=now
wait_idle 300
case "$(state_of "${jid}_1")" in
    *COMPLETED*) ;;
    *) echo "slurm_cluster: the requeued task ended $(state_of "${jid}_1")" >&2; exit 1 ;;
esac
post-opt merge results/shard_*.jsonl --out results/all.jsonl
same_lines "$work/one/one.jsonl" results/all.jsonl "cancelled and requeued task"

# The README's Monte Carlo array in DIR (set up already) and its merge:
# lines and statistics equal those of ONE (one machine's folder).
mc_array() { # DIR ONE WHAT
    cd "$1"
    fit "$work/block3" 4 >montecarlo.sbatch
    bash "$work/block4"
    wait_idle 300
    [ -s results/mc.jsonl ] || { echo "slurm_cluster: $3: the merge job wrote no results/mc.jsonl" >&2; exit 1; }
    same_lines "$2/mc_one.jsonl" results/mc.jsonl "$3"
    cmp "$2/mc_one.summary.json" results/mc.summary.json \
        || { echo "slurm_cluster: $3: the merged statistics differ from one machine's" >&2; exit 1; }
}

# 3. The Monte Carlo array and its merge.
setup "$work/mc"
mc_array "$work/mc" "$work/one" "Monte Carlo over 4 array tasks"
echo "slurm_cluster: Monte Carlo statistics of the merged shards equal one machine's, bit for bit"

# 4. Samples that end early: the tasks exit 5, the merge runs all the same.
falling() { # DIR
    setup "$1"
    cat >"$1/dispersions.toml" <<'EOF'
[[dispersion]]
path = "vehicle.first_stage.engine[0].thrust_vac_n"
distribution = "uniform"
half_width_relative = 0.3
EOF
}
falling "$work/one_falling"
rc=0
(cd "$work/one_falling" && post-opt batch problems/shuttle_ascent.toml \
    --monte-carlo 2000 --dispersions dispersions.toml --seed 1 \
    --jobs "$cpus" --quiet --out mc_one.jsonl) || rc=$?
[ "$rc" -eq 5 ] || { echo "slurm_cluster: the falling Monte Carlo exited $rc, not 5" >&2; exit 1; }
failed=$(sed -n 's/^ *"failed": *\([0-9]*\),*$/\1/p' "$work/one_falling/mc_one.summary.json")
[ "${failed:-0}" -gt 0 ] || { echo "slurm_cluster: no sample fell" >&2; exit 1; }
falling "$work/mc_falling"
mc_array "$work/mc_falling" "$work/one_falling" "Monte Carlo with samples ending early"
echo "slurm_cluster: $failed of 2000 samples ending early: tasks exit 5, the merge ran, statistics equal one machine's"
echo "slurm_cluster: passed"
