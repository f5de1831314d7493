# A one-node Slurm cluster on 127.0.0.1 in a folder of its own, for the fleet tests (sourced).
#   slurm_start DIR   munged with its own key and socket, slurmctld and slurmd from DIR/slurm.conf
#   slurm_stop        every daemon stopped by its PID file (call it from a trap)
#   slurm_kill_node_and_steps   slurmd and its job steps killed with -9 (a lost node);
#                     slurm_restart_node starts slurmd again
# Needs root (SlurmUser=root) and Debian's slurmctld, slurmd, slurm-client and munge.
SLURM_DIR=""

slurm_start() {
  SLURM_DIR="$1"
  local d="$SLURM_DIR" host port
  host="$(hostname -s)"
  # Ports of our own, away from a site's 6817/6818 and from another run's.
  port=$((20000 + ($$ % 5000) * 2))
  mkdir -p "$d/munge" "$d/spool/ctld" "$d/spool/d" "$d/log"
  chmod 755 "$d/munge"
  mungekey --create --keyfile="$d/munge.key" >/dev/null
  chmod 400 "$d/munge.key"
  munged --socket="$d/munge/munge.socket" --key-file="$d/munge.key" --pid-file="$d/munge.pid" \
    --log-file="$d/log/munge.log" --seed-file="$d/munge.seed"
  cat > "$d/slurm.conf" <<CONF
ClusterName=strata-test
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$d/munge/munge.socket
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$d/log/jobcomp.txt
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
ReturnToService=2
SlurmdTimeout=10
MinJobAge=600
SlurmctldPort=$port
SlurmdPort=$((port + 1))
StateSaveLocation=$d/spool/ctld
SlurmdSpoolDir=$d/spool/d
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/log/slurmctld.log
SlurmdLogFile=$d/log/slurmd.log
MpiDefault=none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=8000 State=UNKNOWN
PartitionName=fleet Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF="$d/slurm.conf"
  slurmctld -i
  slurmd
  local i
  for i in $(seq 1 50); do
    if sinfo -h -o %T 2>/dev/null | grep -qx idle; then return 0; fi
    sleep 0.2
  done
  echo "slurm: the node did not come up; slurmctld log:" >&2
  tail -20 "$d/log/slurmctld.log" >&2
  return 1
}

slurm_pid_kill() {  # slurm_pid_kill SIGNAL PIDFILE
  local pid
  [ -f "$2" ] || return 0
  pid="$(cat "$2" 2>/dev/null || true)"
  [ -n "$pid" ] && kill "-$1" "$pid" 2>/dev/null || true
}

slurm_stop() {
  [ -n "$SLURM_DIR" ] || return 0
  local d="$SLURM_DIR" f
  for f in slurmd slurmctld munge; do slurm_pid_kill TERM "$d/$f.pid"; done
  sleep 0.5
  for f in slurmd slurmctld munge; do slurm_pid_kill KILL "$d/$f.pid"; done
  # Job steps of a killed slurmd run on.
  local pids
  pids="$(slurm_steps)"
  # shellcheck disable=SC2086
  [ -z "$pids" ] || kill -9 $pids 2>/dev/null || true
  SLURM_DIR=""
}

# The job steps of our cluster: the slurmstepd processes started with our SLURM_CONF.
slurm_steps() {
  local pid
  for pid in $(pgrep -x slurmstepd || true); do
    if tr '\0' '\n' < "/proc/$pid/environ" 2>/dev/null | grep -qx "SLURM_CONF=$SLURM_DIR/slurm.conf"; then
      echo "$pid"
    fi
  done
}
# A lost node: slurmd and its job steps killed with -9 at once, so nothing reports the tasks' end.
slurm_kill_node_and_steps() {
  local pids
  pids="$(slurm_steps) $(cat "$SLURM_DIR/slurmd.pid" 2>/dev/null || true)"
  # shellcheck disable=SC2086
  kill -9 $pids 2>/dev/null || true
}
slurm_restart_node() { slurmd; }
