#!/usr/bin/env bash
# A real Slurm in the tests: a one-node cluster on localhost (munged, slurmctld,
# slurmd from a generated config in a temporary directory) runs the repository's array script
# (cli/slurm/handsynth-array.sbatch) with sbatch --wait, every task's exit code is checked with
# scontrol, the merge runs as a job depending on the array (--dependency=afterok), and the
# merged directory must equal a single-process run of the same poses byte for byte. The daemons
# it started are stopped by their pids, also when it fails.
#   tests/slurm_test.sh HANDSYNTH_BINARY SOURCE_DIR
# Without Slurm or munge it skips (exit 77) with a message, unless HANDSYNTH_REQUIRE_SLURM=1
# (set by .ci/run), which turns the skip into a failure.
set -uo pipefail
bin=$(realpath "$1")
src=$(realpath "$2")

skip() {
  echo "SKIP: $*"
  if [ "${HANDSYNTH_REQUIRE_SLURM:-0}" = 1 ]; then
    echo "HANDSYNTH_REQUIRE_SLURM=1: a skip is a failure"
    exit 1
  fi
  exit 77
}
for tool in munged slurmctld slurmd sbatch scontrol sinfo; do
  command -v "$tool" > /dev/null || skip "$tool not found (install slurm-wlm and munge)"
done
[ "$(id -u)" = 0 ] || skip "the one-node cluster runs its daemons as root (SlurmUser=root)"

tmp=$(mktemp -d /tmp/hs_slurm_XXXXXX)
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2> /dev/null; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2> /dev/null
  done
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for log in "$tmp"/*.log; do [ -f "$log" ] && { echo "--- $log"; tail -n 30 "$log"; }; done
  exit 1
}

# munge: its own key, socket and files.
mkdir -p "$tmp/munge" "$tmp/spool" "$tmp/state" "$tmp/jobs"
chmod 700 "$tmp/munge"
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
munged --foreground --force --key-file="$tmp/munge/munge.key" \
  --socket="$tmp/munge/munge.sock" --pid-file="$tmp/munge/munged.pid" \
  --log-file="$tmp/munged.log" --seed-file="$tmp/munge/seed" > "$tmp/munged.out.log" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [ -S "$tmp/munge/munge.sock" ] && break; sleep 0.1; done
[ -S "$tmp/munge/munge.sock" ] || fail "munged did not start"

port=$((20000 + RANDOM % 20000))
cpus=$(nproc)
mem=$(($(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2))
cat > "$tmp/slurm.conf" << EOF
ClusterName=hstest
SlurmctldHost=localhost
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$tmp/munge/munge.sock
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
MinJobAge=600
NodeName=localhost NodeHostname=localhost CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$tmp/slurm.conf"
slurmctld -D -i -f "$SLURM_CONF" > "$tmp/slurmctld.out.log" 2>&1 &
pids+=($!)
slurmd -D -N localhost -f "$SLURM_CONF" > "$tmp/slurmd.out.log" 2>&1 &
pids+=($!)
ready=0
for _ in $(seq 100); do
  if sinfo -h -N -o '%t' 2> /dev/null | grep -q idle; then ready=1; break; fi
  sleep 0.2
done
[ "$ready" = 1 ] || fail "the node did not come up idle: $(sinfo 2>&1)"

# The run: 60 poses, 3 shards, batched meshes, maps, previews.
head -n 61 "$src/data/poses.csv" > "$tmp/poses.csv"
args=(--poses "$tmp/poses.csv" --mesh npy --camera back,palm --size 96x96 --preview --chunk 8
  --backend tbb --quiet)
"$bin" generate "${args[@]}" --out "$tmp/single" || fail "the single run failed"

export HANDSYNTH="$bin"
cd "$tmp/jobs" || exit 1
jid=$(sbatch --parsable --wait --array=0-2 --cpus-per-task=1 \
  "$src/cli/slurm/handsynth-array.sbatch" "$tmp/out" "${args[@]}") ||
  fail "sbatch --wait of the array failed (exit $?): $(cat "$tmp"/jobs/*.log 2> /dev/null)"
jid=${jid%%;*}
# Every task's own exit code, from the controller (not only sbatch's summary).
codes=$(scontrol -o show job "$jid" | grep -o 'ExitCode=[0-9]*:[0-9]*' | sort | uniq -c)
tasks=$(scontrol -o show job "$jid" | grep -c 'ArrayTaskId=')
echo "array job $jid: $tasks tasks, exit codes: $codes"
[ "$tasks" = 3 ] || fail "expected 3 array tasks, scontrol shows $tasks"
if scontrol -o show job "$jid" | grep -o 'ExitCode=[0-9]*:[0-9]*' | grep -qv 'ExitCode=0:0'; then
  fail "a task failed: $codes"
fi
mid=$(sbatch --parsable --wait --dependency=afterok:"$jid" \
  "$src/cli/slurm/handsynth-merge.sbatch" "$tmp/out") || fail "the merge job failed"
mcode=$(scontrol -o show job "${mid%%;*}" | grep -o 'ExitCode=[0-9]*:[0-9]*')
[ "$mcode" = "ExitCode=0:0" ] || fail "merge job: $mcode"
diff -r "$tmp/single" "$tmp/out" > "$tmp/diff.log" 2>&1 || fail "merged != single run: $(head "$tmp/diff.log")"
echo "PASS: 3 array tasks exit 0, merge job exit 0, merged outputs byte-identical to the single run"
