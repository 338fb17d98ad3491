# shellcheck shell=bash
# Sourced by the load scripts in tests/bench (loadgen.sh, storage_load.sh): checks that
# pdr-server and pdr-loadgen are built, makes the work folder (removed at exit, with the server
# stopped first), and starts a fresh pdr-server on a free port.
#   source "$(dirname "${BASH_SOURCE[0]}")/bench_server.sh"
#   bench_init NAME BUILD_DIR WORK_PREFIX   # sets server_exe, loadgen_exe, work, server_pid
#                                           # ($SERVER_EXE / $LOADGEN_EXE when set)
#   start_server [FLAGS...]                 # sets server_pid and port
#   stop_server

# bench_init NAME BUILD_DIR WORK_PREFIX: NAME prefixes the error messages; the work folder is
# /tmp/WORK_PREFIX-XXXXXX.
bench_init() {
  bench_name=$1
  local build_dir=$2 work_prefix=$3
  server_exe=${SERVER_EXE:-$build_dir/server/pdr-server}  # SERVER_EXE: another build's
  loadgen_exe=${LOADGEN_EXE:-$build_dir/clients/loadgen/pdr-loadgen}  # LOADGEN_EXE: another build's
  for exe in "$server_exe" "$loadgen_exe"; do
    [[ -x $exe ]] || { echo "$bench_name: $exe not built (cmake --build $build_dir)" >&2; exit 2; }
  done
  ulimit -n "$(ulimit -Hn)"  # every connection is a file descriptor, on both sides
  work=$(mktemp -d "/tmp/$work_prefix-XXXXXX")
  server_pid=
  trap 'stop_server; rm -rf "$work"' EXIT
}

stop_server() {
  if [[ -n $server_pid ]] && kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid"
    wait "$server_pid" || true
  fi
  server_pid=
}

# start_server [FLAGS...]: a fresh server (empty data folder) on a free port, FLAGS given after
# --token; sets server_pid and port. Exits the script when the server does not come up in 60 s.
# shellcheck disable=SC2120  # FLAGS are optional: loadgen.sh passes none
start_server() {
  rm -rf "$work/data" && mkdir -p "$work/data"
  # shellcheck disable=SC2086  # SERVER_ARGS is a list of flags
  "$server_exe" --listen 127.0.0.1:0 --data-dir "$work/data" --token bench "$@" \
    --max-sessions 20000 ${SERVER_ARGS:-} >"$work/server.out" 2>"$work/server.err" &
  server_pid=$!
  for _ in $(seq 1 600); do
    port=$(sed -n 's/^listening on 127\.0\.0\.1:\([0-9]*\).*/\1/p' "$work/server.out")
    [[ -n $port ]] && return 0
    kill -0 "$server_pid" 2>/dev/null || break
    sleep 0.1
  done
  echo "$bench_name: pdr-server did not start:" >&2
  cat "$work/server.err" >&2
  exit 1
}

# value KEY FILE: the value of key=value in a loadgen report.
value() { grep -o "\b$1=[^ ]*" "$2" | head -1 | cut -d= -f2; }

median() { printf '%s\n' "$@" | sort -g | awk '{v[NR]=$1} END {print v[int((NR+1)/2)]}'; }
