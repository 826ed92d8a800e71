#!/usr/bin/env bash
# Start the rig's node graph from one experiment YAML, run the experiment, stop everything.
#
#   ros2_ws/rig.sh CONFIG.yaml [OUT_DIR] [--hardware | --emulate] [--params FILE]...
#                  [--rt] [--job JOB] [-- JOB_ARGS...]
#
# Starts plant_sim (or, with --hardware, the lifecycle driver of ipmc_driver, configured and
# activated; --emulate is --hardware against ipmc_sim's device emulator on a pseudo-terminal),
# controller, recorder and experiment_runner (and ift_supervisor for tune, sweep), each with
# --params-file for every file of CONFIG's chain (the base files its `rig: base_files`
# names, then CONFIG; every node reads its own section), waits until all are in the
# graph, then runs the job JOB --config CONFIG.yaml --out OUT_DIR JOB_ARGS: run_experiment
# (default: result.json, experiment.png), tune (tuning.json, tuning.png), sweep
# (table_2_3.md, schedule.yaml, schedule.png), compare (report.md, plots) or run_stepper
# (the stepper sequencer instead of the controller and the runner: result.json,
# stepper.png; on hardware the config's `driver: channels` must be the motor's strips).
# The node logs
# and the bags (under OUT_DIR/bags) stay in OUT_DIR (default out/<config name>). On exit,
# error or Ctrl-C every node is stopped; none is left behind. --params FILE gives every node
# one more parameter file after CONFIG (e.g. a fitted schedule.yaml for the controller).
# --rt runs the sampling side (plant_sim or driver, and the controller) under SCHED_FIFO
# (chrt -f, priority IPMC_RT_PRIORITY, default 50), as a rig PC would, where the system
# permits it; where not, it says so and runs them normally. Each run gets its own
# ROS_DOMAIN_ID (unless set) and localhost discovery.
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(cd "$WS/.." && pwd)"
hardware=0
emulate=0
realtime=0
job=run_experiment
job_args=()
extra_params=()
extra_files=()
args=()
while [ $# -gt 0 ]; do
    case "$1" in
        --hardware) hardware=1 ;;
        --emulate) hardware=1; emulate=1 ;;
        --rt) realtime=1 ;;
        --job) job="${2:-}"; shift ;;
        --params)
            [ -f "${2:-}" ] || { echo "[rig] --params: no file '${2:-}'" >&2; exit 2; }
            extra_files+=("$(cd "$(dirname "$2")" && pwd)/$(basename "$2")")
            extra_params+=(--params-file "${extra_files[-1]}")
            shift ;;
        --) shift; job_args=("$@"); break ;;
        *) args+=("$1") ;;
    esac
    shift
done
usage="usage: $0 CONFIG.yaml [OUT_DIR] [--hardware | --emulate] [--params FILE]... [--rt] [--job JOB] [-- JOB_ARGS...]"
case "$job" in
    run_experiment|tune|sweep|compare|run_stepper) ;;
    *) echo "[rig] unknown job '$job'; $usage" >&2; exit 2 ;;
esac
if [ ${#args[@]} -lt 1 ]; then
    echo "$usage" >&2
    exit 2
fi
config="$(cd "$(dirname "${args[0]}")" && pwd)/$(basename "${args[0]}")"
out="${args[1]:-$REPO/out/$(basename "$config" .yaml)}"
if ! mkdir -p "$out/logs" 2>/dev/null || ! touch "$out/logs/.write_probe" 2>/dev/null; then
    echo "[rig] cannot use the output folder '$out': not a folder, or not writable" >&2
    exit 2
fi
rm -f "$out/logs/.write_probe"
out="$(cd "$out" && pwd)"

"$WS/setup.sh" >/dev/null
# Every section and key of the run's files (with --params over them), and the job's own
# arguments, are checked before any node starts: a typo or a bad value stops here (exit 2).
check_args=(--config "$config" --job "$job")
for file in "${extra_files[@]}"; do check_args+=(--params "$file"); done
(cd "$REPO" && "$WS/run.sh" ipmc_control check_config "${check_args[@]}") || exit 2
"$WS/run.sh" ipmc_control "$job" --config "$config" --out "$out" --check "${job_args[@]}" || exit 2
# The files the nodes get, lowest first: CONFIG's base files, then CONFIG.
chain=()
while IFS= read -r file; do chain+=("$file"); done \
    < <("$WS/run.sh" ipmc_common config_files "$config" || echo "FAILED")
if [ ${#chain[@]} -eq 0 ] || [ "${chain[-1]}" = FAILED ]; then exit 2; fi
params=()
for file in "${chain[@]}"; do params+=(--params-file "$file"); done
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
# A domain of its own: the first of 1..99 (from a random start) whose lock no other rig.sh
# run holds; the lock lives as long as this script (fd 9), so two runs never share one.
if [ -z "${ROS_DOMAIN_ID:-}" ]; then
    start_id=$(( RANDOM % 99 ))
    for i in $(seq 0 98); do
        id=$(( (start_id + i) % 99 + 1 ))
        exec 9>"${TMPDIR:-/tmp}/ipmc_rig_domain_$id.lock"
        if flock -n 9; then export ROS_DOMAIN_ID=$id; break; fi
        exec 9>&-
    done
    [ -n "${ROS_DOMAIN_ID:-}" ] || { echo "[rig] no free ROS domain in 1..99" >&2; exit 1; }
fi
cd "$REPO"   # relative paths in the config (parameters_file) are relative to the repo

# One graph per domain: a user who exported ROS_DOMAIN_ID may already run one there, and two
# graphs of the same names would take each other's samples and goals. Look first (discovery
# of a running graph takes well under a second on this machine).
if ! "$WS/run.sh" ipmc_control wait_for_graph --absent plant_sim driver controller recorder \
        experiment_runner ift_supervisor stepper_sequencer --timeout 1.0; then
    echo "[rig] ROS domain $ROS_DOMAIN_ID already has a rig graph: stop it, or run this one" \
         "on a domain of its own (unset ROS_DOMAIN_ID and rig.sh picks a free one)" >&2
    exit 2
fi
# The run's identifier: the actuator takes commands from this run's controller only.
run_id="$(date +%Y%m%dT%H%M%S)-$$-$RANDOM"

pids=()
cleanup() {
    trap - EXIT INT TERM
    for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
    for _ in $(seq 50); do
        alive=0
        for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
        [ $alive -eq 0 ] && break
        sleep 0.1
    done
    for pid in "${pids[@]}"; do kill -KILL "$pid" 2>/dev/null || true; done
    wait 2>/dev/null || true
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Real-time scheduling for the sampling side, where the system allows it.
rt_prefix=()
if [ $realtime -eq 1 ]; then
    priority="${IPMC_RT_PRIORITY:-50}"
    if chrt -f "$priority" true 2>/dev/null; then
        rt_prefix=(chrt -f "$priority")
        echo "[rig] --rt: plant/driver and controller under SCHED_FIFO priority $priority"
    else
        echo "[rig] --rt: SCHED_FIFO is not permitted here (needs CAP_SYS_NICE or an" \
             "rtprio limit); running with normal scheduling" >&2
    fi
fi

# Nodes run in their own sessions: Ctrl-C reaches run_experiment (which cancels the
# experiment: 0 V, bag closed) and this script, whose cleanup then stops the nodes (SIGTERM,
# which rclpy turns into a clean shutdown).
start() {   # start [--rt] <package> <executable> [extra ros args...]
    local prefix=()
    if [ "$1" = --rt ]; then prefix=("${rt_prefix[@]}"); shift; fi
    local pkg="$1" exe="$2"; shift 2
    setsid "${prefix[@]}" "$WS/run.sh" "$pkg" "$exe" --ros-args "${params[@]}" \
        "${extra_params[@]}" "$@" \
        >"$out/logs/$exe.log" 2>&1 &
    pids+=($!)
}
if [ $emulate -eq 1 ]; then
    setsid "$WS/run.sh" ipmc_sim device_emulator --config "$config" --link "$out/rig.pty" \
        >"$out/logs/device_emulator.log" 2>&1 &
    pids+=($!)
    for _ in $(seq 100); do [ -e "$out/rig.pty" ] && break; sleep 0.1; done
fi
if [ $hardware -eq 1 ]; then
    if [ $emulate -eq 1 ]; then start --rt ipmc_driver driver -p "port:=$out/rig.pty" \
        -p "run_id:=$run_id"
    else start --rt ipmc_driver driver -p "run_id:=$run_id"; fi
    nodes=(driver controller recorder experiment_runner)
    [ "$job" = run_stepper ] && nodes=(driver stepper_sequencer recorder)
else
    start --rt ipmc_sim plant_sim -p "run_id:=$run_id"
    nodes=(plant_sim controller recorder experiment_runner)
fi
start ipmc_control recorder
if [ "$job" = run_stepper ]; then
    # The stepper's open-loop program takes the controller's and the runner's places.
    start --rt ipmc_control stepper_sequencer -p "run_id:=$run_id"
    [ $hardware -eq 1 ] || nodes=(plant_sim stepper_sequencer recorder)
else
    start --rt ipmc_control controller -p "run_id:=$run_id"
    runner_args=(-p "bag_root:=$out/bags" -p "config_files:=[$(IFS=,; echo "${chain[*]}")]")
    # A real rig cannot be reset: the runner waits until the laser reading is still instead.
    [ $hardware -eq 1 ] && runner_args+=(-p "plant_reset_service:=''")
    start ipmc_control experiment_runner "${runner_args[@]}"
fi
if [ "$job" = tune ] || [ "$job" = sweep ]; then
    start ipmc_control ift_supervisor -p "state_dir:=$out/ift_state"
    nodes+=(ift_supervisor)
fi

echo "[rig] domain $ROS_DOMAIN_ID, run $run_id, logs in $out/logs; waiting for ${nodes[*]}"
all_alive() {   # stop at once when a node has exited (a bad parameter: exit code 2)
    for pid in "${pids[@]}"; do
        if ! kill -0 "$pid" 2>/dev/null; then
            [ -n "${waiter:-}" ] && kill "$waiter" 2>/dev/null || true
            echo "[rig] a node stopped at start-up:" >&2
            grep -h "configuration error" "$out"/logs/*.log >&2 || \
                for log in "$out"/logs/*.log; do echo "--- $log"; tail -5 "$log"; done >&2
            exit 2
        fi
    done
}
"$WS/run.sh" ipmc_control wait_for_graph "${nodes[@]}" --timeout 30 &
waiter=$!
while kill -0 "$waiter" 2>/dev/null; do
    all_alive
    sleep 0.2
done
if ! wait "$waiter"; then
    for log in "$out"/logs/*.log; do echo "--- $log"; tail -5 "$log"; done >&2
    exit 1
fi
# A node is in the graph a moment before it reads its parameters: look once more.
sleep 0.5
all_alive
if [ $hardware -eq 1 ]; then
    "$WS/run.sh" ipmc_driver driver_lifecycle configure activate
fi
# The job runs in the background so that this script hears a signal at once (bash runs no
# trap while a foreground command runs): INT or TERM to this script, from Ctrl-C, kill or
# timeout, is passed on to the job as TERM, which cancels its experiment (0 V, bag closed)
# and writes a result that says so; then the nodes are stopped. (Started in the background
# without job control, this script ignores SIGINT and bash cannot trap it: TERM still works.)
"$WS/run.sh" ipmc_control "$job" --config "$config" --out "$out" "${job_args[@]}" &
job_pid=$!
trap 'kill -TERM "$job_pid" 2>/dev/null || true' INT TERM
while :; do
    if wait "$job_pid"; then status=0; else status=$?; fi
    kill -0 "$job_pid" 2>/dev/null || break     # wait was cut short by a signal: again
done
exit "$status"
