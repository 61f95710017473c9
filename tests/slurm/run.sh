#!/usr/bin/env bash
# A sweep through a real Slurm: installs Debian's slurmctld, slurmd and munge (as root),
# configures a one-node cluster on this machine (proctrack/linuxproc and task/none: no cgroups),
# starts the daemons, submits tests/sweep/sim1_small.toml (3 seeds x 2 human specs, 2 shards
# each: 12 cells) as a job array, waits for it, collects, and compares the collected table with
# the same sweep run serially through `sweep run`, byte for byte. Then it fails one cell on
# purpose, checks that `collect` lists it with its command, and reruns it alone through Slurm.
#
#   sudo tests/slurm/run.sh            # builds the debug binary first if it is missing
#   INFLUENCE_SIM_BIN=target/release/influence-sim sudo -E tests/slurm/run.sh
#
# Exit status 0 only if every check passed. The daemons are stopped at the end.
set -euo pipefail

repo=$(cd "$(dirname "$0")/../.." && pwd)
bin=${INFLUENCE_SIM_BIN:-$repo/target/debug/influence-sim}
[ -x "$bin" ] || (cd "$repo" && cargo build --bin influence-sim)
bin=$(realpath "$bin")
sweep_file=$repo/tests/sweep/sim1_small.toml

if [ "$(id -u)" != 0 ]; then
    echo "tests/slurm/run.sh installs and starts daemons: run it as root" >&2
    exit 2
fi
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
        slurmctld slurmd slurm-client munge >/dev/null
fi

work=$(mktemp -d /tmp/slurm-sweep.XXXXXX)
chmod 755 "$work"
host=$(hostname -s)
cpus=$(nproc)
mem=$(awk '/MemTotal/ { print int($2 / 1024) - 512 }' /proc/meminfo)

cleanup() {
    for f in "$work"/slurmd.pid "$work"/slurmctld.pid; do
        [ -f "$f" ] && kill "$(cat "$f")" 2>/dev/null || true
    done
    [ -f "$work/munged.pid" ] && kill "$(cat "$work/munged.pid")" 2>/dev/null || true
}
trap cleanup EXIT

# munge: a fresh key, the daemon on its own socket.
mkdir -p "$work/munge"
dd if=/dev/urandom bs=1 count=1024 of="$work/munge/munge.key" status=none
chown -R munge:munge "$work/munge"
chmod 711 "$work/munge"
chmod 400 "$work/munge/munge.key"
socket=$work/munge/munge.socket
runuser -u munge -- /usr/sbin/munged --key-file="$work/munge/munge.key" \
    --socket="$socket" --pid-file="$work/munge/munged.pid" \
    --log-file="$work/munge/munged.log" --seed-file="$work/munge/munged.seed"
cp "$work/munge/munged.pid" "$work/munged.pid"

mkdir -p "$work/state" "$work/spool"
cat > "$work/slurm.conf" <<CONF
ClusterName=influence
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
SlurmctldPort=6917
SlurmdPort=6918
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$work/slurm.conf
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"

# Wait for the node to come up.
for _ in $(seq 60); do
    state=$(sinfo -h -N -o '%t' 2>/dev/null | head -1 || true)
    case "$state" in idle*|mix*|alloc*) break ;; esac
    sleep 1
done
sinfo -N
case "$state" in idle*|mix*|alloc*) ;; *)
    echo "the Slurm node did not come up (state '$state'); logs in $work" >&2
    tail -20 "$work/slurmctld.log" "$work/slurmd.log" >&2 || true
    exit 1 ;;
esac

# Waits for job $1 to leave the queue.
wait_job() {
    for _ in $(seq 1800); do
        [ -z "$(squeue -h -j "$1" 2>/dev/null)" ] && return 0
        sleep 1
    done
    echo "job $1 did not finish in 30 minutes" >&2
    return 1
}

# The serial reference: the same sweep, cell by cell, in one process after another.
"$bin" sweep plan "$sweep_file" --out "$work/serial" >/dev/null
"$bin" sweep run "$work/serial" --missing >/dev/null
"$bin" sweep collect "$work/serial" >/dev/null

# Through Slurm.
"$bin" sweep plan "$sweep_file" --out "$work/slurm" >/dev/null
"$bin" sweep slurm "$work/slurm" --partition local --cpus 1 --time 00:30:00 --max-parallel 4 \
    > "$work/array.sh"
cat "$work/array.sh"
job=$(sbatch --parsable "$work/array.sh")
echo "submitted job array $job"
wait_job "$job"
"$bin" sweep collect "$work/slurm"
cmp "$work/serial/sweep.csv" "$work/slurm/sweep.csv"
echo "PASS: the table collected through Slurm equals the serial run's, byte for byte"

# A failed cell: break cell 3's command, resubmit, and collect must list it with its command.
python3 - "$work/slurm/cells/0003/run.json" <<'PY'
import json, sys
p = sys.argv[1]
cell = json.load(open(p))
cell["argv"][cell["argv"].index("--human") + 1] = "/nonexistent/spec.toml"
json.dump(cell, open(p, "w"))
PY
sed -e 's/^#SBATCH --array=.*/#SBATCH --array=3/' "$work/array.sh" > "$work/cell3.sh"
job=$(sbatch --parsable "$work/cell3.sh")
wait_job "$job"
if "$bin" sweep collect "$work/slurm" 2> "$work/collect.err"; then
    echo "FAIL: collect accepted a sweep with a failed cell" >&2
    exit 1
fi
grep -q "cell 3: failed" "$work/collect.err"
grep -q "sweep run $work/slurm --cell 3" "$work/collect.err"
echo "PASS: collect lists the failed cell with its command:"
cat "$work/collect.err"

# Mend it and rerun only the missing cell through Slurm: the table is whole again.
python3 - "$work/slurm/cells/0003/run.json" "$work/serial/cells/0003/run.json" <<'PY'
import json, sys
broken, good = sys.argv[1], sys.argv[2]
cell = json.load(open(broken))
cell["argv"] = json.load(open(good))["argv"]
json.dump(cell, open(broken, "w"))
PY
"$bin" sweep slurm "$work/slurm" --partition local --missing > "$work/rerun.sh"
grep -q '^#SBATCH --array=0-0$' "$work/rerun.sh"
grep -q '^cells=(3)$' "$work/rerun.sh"
job=$(sbatch --parsable "$work/rerun.sh")
wait_job "$job"
"$bin" sweep collect "$work/slurm" >/dev/null
cmp "$work/serial/sweep.csv" "$work/slurm/sweep.csv"
echo "PASS: after rerunning only the failed cell, the table equals the serial run's again"
echo "all Slurm checks passed (work folder $work)"
