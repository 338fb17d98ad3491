#!/usr/bin/env bash
# deploy/smoke-test.sh: builds the pdr-server image with podman and checks it really works.
#
# Installs podman & co. when missing, prepares a private containers.conf and a debootstrap base
# image (no registry needed), builds deploy/Dockerfile, runs it with a named volume, streams a
# shared recording through the published port with the host's pdr-replay and checks the
# trajectory against pdr-track, restarts the container (graceful SIGTERM) and checks the data
# survived, then brings the compose stack with the TLS proxy up and down. Exits non-zero on any
# failure; always removes its containers and volumes. Prints the time of every phase.
#
# Environment (all optional):
#   PDR_DATASETS_DIR     shared recordings (default ../shared/datasets beside the clone)
#   PDR_SMOKE_RECORDING  file in it to stream (default openshoe-loop-02.csv)
#   PDR_HOST_BUILD_DIR   build tree with pdr-replay and pdr-track (default build/dev; built if
#                        missing)
#   PDR_SMOKE_IMAGE      image tag to build (default localhost/pdr-server:smoke)
#   PDR_SMOKE_STATE      where containers.conf and the lock live (default /var/tmp/pdr-smoke-UID)
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD

datasets_dir=${PDR_DATASETS_DIR:-$repo/../shared/datasets}
recording_name=${PDR_SMOKE_RECORDING:-openshoe-loop-02.csv}
host_build=${PDR_HOST_BUILD_DIR:-$repo/build/dev}
image=${PDR_SMOKE_IMAGE:-localhost/pdr-server:smoke}
proxy_image=${image%:*}-proxy:${image##*:}
state_dir=${PDR_SMOKE_STATE:-/var/tmp/pdr-smoke-$(id -u)}
run_id=pdr-smoke-$$
container=$run_id
volume=$run_id-data
compose_project=${run_id//-/}c
work=$(mktemp -d "${TMPDIR:-/tmp}/pdr-smoke.XXXXXX")
pending=()
rest=0 # 1 once the image has the token command and the REST API
read_token=
session_id=
compose_started=0
tunnel_pid=

# ---------------------------------------------------------------------------------------------
# Reporting: one line per phase with its duration, a summary at the end.
phase_names=()
phase_seconds=()
phase_name=
phase_start=

now_s() { date +%s.%N; }
log() { printf 'smoke: %s\n' "$*" >&2; }
fail() {
  log "FAIL: $*"
  exit 1
}
# Runs phase function $2 under the name $1 and records how long it took.
run_phase() {
  local seconds
  phase_name=$1
  phase_start=$(now_s)
  log "== $phase_name"
  "$2"
  seconds=$(awk -v a="$phase_start" -v b="$(now_s)" 'BEGIN { printf "%.1f", b - a }')
  phase_names+=("$phase_name")
  phase_seconds+=("$seconds")
  log "   $phase_name: ${seconds} s"
  phase_name=
}
summary() {
  local i
  log "---- phase timings (s)"
  for i in "${!phase_names[@]}"; do
    printf 'smoke:   %-34s %8s\n' "${phase_names[$i]}" "${phase_seconds[$i]}" >&2
  done
  for i in "${pending[@]}"; do log "PENDING (not checked): $i"; done
}

cleanup() {
  local code=$?
  set +e
  [[ -n $phase_name && $code -ne 0 ]] && log "failed during phase '$phase_name'"
  if [[ $code -ne 0 ]] && podman container exists "$container" 2>/dev/null; then
    log "container log (last 30 lines):"
    podman logs --tail 30 "$container" >&2
  fi
  [[ -n $tunnel_pid ]] && kill "$tunnel_pid" 2>/dev/null
  if ((compose_started)); then
    compose down -v >>"$work/compose.log" 2>&1 || log "compose down failed (see above)"
  fi
  podman rm -f -t 2 "$container" >/dev/null 2>&1
  podman volume rm -f "$volume" >/dev/null 2>&1
  rm -rf "$work"
  summary
  if [[ $code -eq 0 ]]; then log "PASSED"; else log "FAILED (exit $code)"; fi
  exit "$code"
}
trap cleanup EXIT

# ---------------------------------------------------------------------------------------------
# Helpers.
as_root() { if [[ $(id -u) -eq 0 ]]; then "$@"; else sudo "$@"; fi; }

# A TCP port nothing listens on (bash's /dev/tcp connect fails).
free_port() {
  local port
  for port in $(shuf -i 20000-45000 -n 50); do
    if ! (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then
      echo "$port"
      return
    fi
  done
  fail "no free TCP port found"
}

# Polls URL until it answers 2xx, for at most $2 seconds; extra arguments go to curl.
wait_for_url() {
  local url=$1 seconds=$2
  shift 2
  local deadline=$((SECONDS + seconds))
  until curl -fsS -o /dev/null --max-time 2 "$@" "$url" 2>/dev/null; do
    ((SECONDS < deadline)) || fail "$url did not answer within ${seconds} s"
    sleep 0.3
  done
}

# Same header and rows as $1, every numeric field within $3 (row for row).
compare_rows() {
  awk -F, -v tol="$3" -v want_file="$1" -v got_file="$2" '
    function abs(v) { return v < 0 ? -v : v }
    NR == FNR { want[FNR] = $0; n_want = FNR; next }
    {
      n_got = FNR
      if (!(FNR in want)) next
      if (FNR == 1) { if ($0 != want[1]) { print "header differs: " $0; bad = 1; exit } ; next }
      split(want[FNR], w, ",")
      for (i = 1; i <= NF; i++) if (abs($i - w[i]) > tol) {
        print "row " FNR - 1 " column " i ": want " want[FNR] "\n  got  " $0; bad = 1; exit
      }
    }
    END {
      if (bad) exit 1
      if (n_got != n_want) { print "rows: want " n_want - 1 ", got " n_got - 1; exit 1 }
      printf "%d rows equal within %g\n", n_want - 1, tol
    }' "$1" "$2"
}

# Every row of $2 equals the row of $1 with the same t (a downsampled trajectory); >= $4 rows.
compare_by_time() {
  awk -F, -v tol="$3" -v min_rows="$4" '
    function abs(v) { return v < 0 ? -v : v }
    NR == FNR { if (FNR > 1) want[sprintf("%.6f", $1)] = $0; else header = $0; next }
    FNR == 1 { if ($0 != header) { print "header differs: " $0; bad = 1; exit } ; next }
    {
      key = sprintf("%.6f", $1)
      if (!(key in want)) { print "t=" $1 " is not in pdr-track output"; bad = 1; exit }
      split(want[key], w, ",")
      for (i = 1; i <= NF; i++) if (abs($i - w[i]) > tol) {
        print "t=" $1 " column " i ": want " want[key] "\n  got  " $0; bad = 1; exit
      }
      rows++
    }
    END {
      if (bad) exit 1
      if (rows < min_rows) { print "only " rows " rows, expected at least " min_rows; exit 1 }
      printf "%d rows equal to pdr-track within %g\n", rows, tol
    }' "$1" "$2"
}

# Streams the recording to server URL $1 (token $2, device $3) as fast as acks allow, poses to $4.
# The run must need no resume (a resume may lose poses in flight, and the comparison with pdr-track
# is exact). At most 16 frames in flight (the server's default max-queued-frames): acks wait for
# the database commit, so a window of 1 took 340 s for this recording.
replay_through() {
  "$replay_exe" --server "$1" --token "$2" --device "$3" --speed max --max-in-flight 16 \
    --output "$4" --quiet "$recording" >"$work/replay.out" 2>"$work/replay.err" ||
    { cat "$work/replay.err" >&2; fail "pdr-replay to $1"; }
  log "pdr-replay: $(cat "$work/replay.out")"
  log "$(tail -1 "$work/replay.err")"
  grep -q ' 0 resumes' "$work/replay.err" || { cat "$work/replay.err" >&2; fail "the stream to $1 was interrupted"; }
}

compose() {
  podman-compose -p "$compose_project" -f deploy/docker-compose.yml -f deploy/docker-compose.tls.yml "$@"
}

# ---------------------------------------------------------------------------------------------
install_packages() {
  packages=(podman buildah runc debootstrap podman-compose catatonit curl socat jq)
  [[ $(id -u) -eq 0 ]] || packages+=(uidmap slirp4netns fuse-overlayfs)
  missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]})); then
    log "installing ${missing[*]}"
    as_root apt-get update -o DPkg::Lock::Timeout=600 >"$work/apt.log" 2>&1 ||
      { cat "$work/apt.log" >&2; fail "apt-get update"; }
    as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -o DPkg::Lock::Timeout=600 \
      "${missing[@]}" >>"$work/apt.log" 2>&1 || { tail -30 "$work/apt.log" >&2; fail "apt-get install"; }
  fi
}

prepare_podman() {
  # crun cannot start containers on this kind of host (hybrid cgroups) and podman's default ulimits
  # exceed the hard limits here: a private containers.conf fixes both for podman, podman-compose
  # and buildah without touching /etc/containers.
  mkdir -p "$state_dir"
  nofile_hard=$(ulimit -Hn)
  [[ $nofile_hard == unlimited ]] && nofile_hard=1048576
  nofile=$((nofile_hard < 65536 ? nofile_hard : 65536))
  nproc_hard=$(ulimit -Hu)
  [[ $nproc_hard == unlimited ]] && nproc_hard=32768
  nproc_limit=$((nproc_hard < 32768 ? nproc_hard : 32768))
  cat >"$state_dir/containers.conf" <<EOF
[containers]
default_ulimits = ["nofile=$nofile:$nofile", "nproc=$nproc_limit:$nproc_limit"]
[engine]
runtime = "runc"
cgroup_manager = "cgroupfs"
EOF
  export CONTAINERS_CONF=$state_dir/containers.conf
  export BUILDAH_FORMAT=docker # keeps HEALTHCHECK in images podman-compose builds
  if ! podman info >"$work/podman-info.log" 2>&1; then
    cat "$work/podman-info.log" >&2
    log "############################################################"
    log "SKIPPED: podman cannot run on this machine (podman info failed)"
    log "############################################################"
    trap - EXIT
    rm -rf "$work"
    exit 0
  fi
}

make_base_images() {
  # FROM debian:bookworm / debian:bookworm-slim without a registry: a minbase debootstrap, and a
  # slim copy without docs, man pages and locales (what the official -slim image leaves out).
  exec 9>"$state_dir/base-image.lock"
  flock 9
  rootfs=
  if ! podman image exists localhost/debian:bookworm; then
    mirror=$(awk '/^URIs:/ { print $2; exit }' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
    mirror=${mirror:-http://deb.debian.org/debian}
    rootfs=$work/rootfs
    log "debootstrap bookworm from $mirror"
    as_root debootstrap --variant=minbase bookworm "$rootfs" "$mirror" >"$work/debootstrap.log" 2>&1 ||
      { tail -30 "$work/debootstrap.log" >&2; fail "debootstrap"; }
    if [[ -f /etc/apt/sources.list.d/debian.sources ]]; then # updates and security, as the host
      cp /etc/apt/sources.list.d/debian.sources "$rootfs/etc/apt/sources.list.d/"
      rm -f "$rootfs/etc/apt/sources.list"
    fi
    rm -rf "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/lib/apt/lists/*
    tar -C "$rootfs" -c . | podman import --change 'CMD ["/bin/bash"]' - localhost/debian:bookworm >"$work/import.log" 2>&1 ||
      { cat "$work/import.log" >&2; fail "podman import"; }
  fi
  if ! podman image exists localhost/debian:bookworm-slim; then
    if [[ -z $rootfs ]]; then # base made elsewhere: start from its file system
      rootfs=$work/rootfs
      mkdir -p "$rootfs"
      base_container=$(podman create localhost/debian:bookworm)
      podman export "$base_container" | tar -C "$rootfs" -x
      podman rm "$base_container" >/dev/null
    fi
    as_root find "$rootfs/usr/share/doc" -mindepth 1 ! -name copyright ! -type d -delete
    as_root rm -rf "$rootfs"/usr/share/man/* "$rootfs"/usr/share/info/* "$rootfs"/usr/share/locale/*
    cat >"$rootfs/etc/dpkg/dpkg.cfg.d/slim" <<'EOF'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/info/*
path-exclude /usr/share/locale/*
EOF
    tar -C "$rootfs" -c . | podman import --change 'CMD ["/bin/bash"]' - localhost/debian:bookworm-slim >>"$work/import.log" 2>&1 ||
      { cat "$work/import.log" >&2; fail "podman import"; }
  fi
  [[ -n $rootfs ]] && as_root rm -rf "$rootfs"
  podman tag localhost/debian:bookworm docker.io/library/debian:bookworm
  podman tag localhost/debian:bookworm-slim docker.io/library/debian:bookworm-slim
  flock -u 9
  if ! podman run --rm --pull=never localhost/debian:bookworm-slim true 2>"$work/run.log"; then
    cat "$work/run.log" >&2
    log "############################################################"
    log "SKIPPED: podman cannot start a container on this machine"
    log "############################################################"
    trap - EXIT
    rm -rf "$work"
    exit 0
  fi
}

build_image() {
  podman build --pull=never --format docker -t "$image" -f deploy/Dockerfile . >"$work/build.log" 2>&1 ||
    { tail -40 "$work/build.log" >&2; fail "podman build"; }
  user=$(podman image inspect --format '{{.Config.User}}' "$image")
  [[ $user != "" && $user != root && $user != 0* ]] || fail "image runs as root (User='$user')"
  podman image inspect --format '{{.Config.Healthcheck}}' "$image" | grep -q pdr-healthcheck ||
    fail "image has no HEALTHCHECK"
  log "image $image: $(podman image inspect --format '{{.Size}}' "$image" | awk '{ printf "%.0f MB", $1 / 1e6 }'), user $user"
}

host_tools() {
  replay_exe=$host_build/clients/replay/pdr-replay
  track_exe=$host_build/clients/track/pdr-track
  if [[ ! -x $replay_exe || ! -x $track_exe ]]; then
    log "building pdr-replay and pdr-track in $host_build"
    cmake --preset dev >/dev/null
    cmake --build --preset dev --target pdr-replay pdr-track
    host_build=$repo/build/dev
    replay_exe=$host_build/clients/replay/pdr-replay
    track_exe=$host_build/clients/track/pdr-track
  fi
  recording=$datasets_dir/$recording_name
  if [[ -f $recording ]]; then
    "$track_exe" "$recording" >"$work/track.csv" 2>"$work/track.err" ||
      { cat "$work/track.err" >&2; fail "pdr-track"; }
    log "pdr-track: $(($(wc -l <"$work/track.csv") - 1)) poses for $recording_name"
  else
    recording=
    log "############################################################"
    log "SKIPPING the recording checks: $datasets_dir/$recording_name is absent"
    log "(set PDR_DATASETS_DIR / PDR_SMOKE_RECORDING)"
    log "############################################################"
    pending+=("stream + trajectory checks: no shared recording at $datasets_dir/$recording_name")
  fi
}

run_container() {
  port=$(free_port)
  base_url=http://127.0.0.1:$port
  env_token=$(head -c 18 /dev/urandom | base64 | tr '+/' '-_')
  podman volume create "$volume" >/dev/null
  podman run -d --name "$container" -p "127.0.0.1:$port:8080" -v "$volume:/var/lib/pdr" \
    -e PDR_TOKEN="$env_token" "$image" >/dev/null 2>"$work/run.err" ||
    { cat "$work/run.err" >&2; fail "podman run"; }
  wait_for_url "http://127.0.0.1:$port/healthz" 30
  podman healthcheck run "$container" >/dev/null || fail "HEALTHCHECK reports unhealthy"
  uid=$(podman exec "$container" id -u)
  [[ $uid != 0 ]] || fail "pdr-server runs as root in the container"
  log "healthy on 127.0.0.1:$port, uid $uid"
  # docs/deployment.md ("Configuration") lists every variable the server has.
  undocumented=()
  for option in $(podman exec "$container" pdr-server --help | grep -oE '^ +--[a-z][a-z0-9-]*' | tr -d ' '); do
    # Commands, not settings: they have no variable.
    [[ $option == --help || $option == --print-options-markdown ]] && continue
    variable=PDR_$(printf '%s' "${option#--}" | tr 'a-z-' 'A-Z_')
    grep -q "\`$variable\`" docs/deployment.md || undocumented+=("$variable")
  done
  ((${#undocumented[@]} == 0)) || fail "docs/deployment.md does not document ${undocumented[*]}"
}

create_token() {
  # `pdr-server token create` writes hashed tokens to the database on the volume.
  rest=0
  if podman exec "$container" pdr-server token create --scope ingest --data-dir /var/lib/pdr \
    >"$work/token.out" 2>"$work/token.err"; then
    rest=1
    ingest_token=$(tail -1 "$work/token.out")
    read_token=$(podman exec "$container" pdr-server token create --scope read --data-dir /var/lib/pdr 2>/dev/null | tail -1)
    [[ -n $ingest_token && -n $read_token ]] || fail "token create printed no token"
    log "ingest and read tokens created inside the container"
    local code
    code=$(curl -s -o /dev/null -w '%{http_code}' -H "Authorization: Bearer not-a-token" "$base_url/v1/sessions")
    [[ $code == 401 ]] || fail "GET /v1/sessions with a bad token gave $code, expected 401"
    curl -fsS -o /dev/null "$base_url/readyz" || fail "/readyz: the database on the volume is not writable"
  elif grep -q 'unexpected argument "token"' "$work/token.err"; then
    ingest_token=$env_token
    pending+=("token create: pdr-server has no 'token' command; PDR_TOKEN used")
    log "pdr-server has no 'token' command yet: using PDR_TOKEN"
  else
    cat "$work/token.err" >&2
    fail "pdr-server token create failed"
  fi
}

stream_recording() {
  device=$run_id
  replay_through "ws://127.0.0.1:$port" "$ingest_token" "$device" "$work/received.csv"
  compare_rows "$work/track.csv" "$work/received.csv" 1e-9 >&2 ||
    fail "poses streamed back differ from pdr-track"
}

# GET $1 (path and query) with the read token into file $2.
rest_get() {
  curl -fsS --max-time 30 -H "Authorization: Bearer $read_token" -o "$2" "$base_url$1" ||
    fail "GET $1"
}

rest_trajectory() {
  if ((!rest)); then
    pending+=("REST trajectory vs pdr-track: GET /v1/sessions/{id}/trajectory not on main yet")
    log "PENDING: REST API not on main yet"
    return
  fi
  rest_get "/v1/sessions?device=$device" "$work/sessions.json"
  session_id=$(jq -r '.sessions[0].id // empty' "$work/sessions.json")
  [[ -n $session_id ]] || { cat "$work/sessions.json" >&2; fail "no session for device $device"; }
  rest_get "/v1/sessions/$session_id/trajectory?format=csv" "$work/rest-before.csv"
  compare_by_time "$work/track.csv" "$work/rest-before.csv" 1e-9 100 >&2 ||
    fail "the stored trajectory differs from pdr-track"
  log "session $session_id: $(($(wc -l <"$work/rest-before.csv") - 1)) poses over REST"
}

restart_container() {
  stop_start=$(now_s)
  podman stop -t 20 "$container" >/dev/null 2>"$work/stop.err" || { cat "$work/stop.err" >&2; fail "podman stop"; }
  stop_s=$(awk -v a="$stop_start" -v b="$(now_s)" 'BEGIN { printf "%.2f", b - a }')
  exit_code=$(podman inspect --format '{{.State.ExitCode}}' "$container")
  [[ $exit_code == 0 ]] || fail "pdr-server exited $exit_code on SIGTERM (not a graceful stop)"
  podman logs "$container" 2>&1 | grep -q 'pdr-server: stopped' || fail "no 'pdr-server: stopped' in the log"
  log "stopped gracefully in $stop_s s (exit 0)"
  podman start "$container" >/dev/null 2>"$work/start.err" || { cat "$work/start.err" >&2; fail "podman start"; }
  wait_for_url "http://127.0.0.1:$port/healthz" 30
  if ((rest)) && [[ -n $recording ]]; then
    rest_get "/v1/sessions/$session_id/trajectory?format=csv" "$work/rest-after.csv"
    cmp -s "$work/rest-before.csv" "$work/rest-after.csv" ||
      fail "the trajectory read after the restart differs from the one before"
    log "session $session_id and the read token survived the restart on volume $volume"
  else
    pending+=("data surviving the restart: needs the stored sessions of the REST API")
  fi
}

check_systemd_unit() {
  # No systemd runs here: check the unit with systemd-analyze, against the image's pdr-server.
  if command -v systemd-analyze >/dev/null; then
    mkdir -p "$work/bin"
    podman cp "$container:/usr/local/bin/pdr-server" "$work/bin/pdr-server"
    sed "s|^ExecStart=/usr/local/bin/pdr-server|ExecStart=$work/bin/pdr-server|" \
      deploy/systemd/pdr-server.service >"$work/pdr-server.service"
    systemd-analyze verify "$work/pdr-server.service" >"$work/verify.log" 2>&1 || true
    # Only complaints about this unit count (the host's own units may have some).
    if grep -q '^pdr-server.service' "$work/verify.log"; then
      cat "$work/verify.log" >&2
      fail "systemd-analyze verify found problems in deploy/systemd/pdr-server.service"
    fi
    "$work/bin/pdr-server" --help >/dev/null || fail "the image's pdr-server does not run on the host"
    log "systemd-analyze verify: no complaints"
  else
    pending+=("systemd unit: systemd-analyze not available")
  fi
}

compose_up() {
  compose_started=1
  http_port=$(free_port)
  https_port=$(free_port)
  export PDR_IMAGE=$image PDR_PROXY_IMAGE=$proxy_image PDR_HTTP_PORT=$http_port
  export PDR_HTTPS_PORT=$https_port PDR_TOKEN=$env_token
  compose up -d --build >"$work/compose.log" 2>&1 || { tail -40 "$work/compose.log" >&2; fail "compose up"; }
  wait_for_url "http://127.0.0.1:$http_port/healthz" 30
  wait_for_url "https://127.0.0.1:$https_port/healthz" 30 -k
}

check_tls_proxy() {
  subject=$(curl -ksv -o /dev/null "https://127.0.0.1:$https_port/healthz" 2>&1 | grep -m1 'subject:' || true)
  [[ $subject == *CN=localhost* ]] || fail "unexpected certificate: $subject"
  # wss://: the WebSocket upgrade passes nginx (101 from pdr-server, not nginx's 400).
  upgrade=$(curl -ks -i -N --max-time 3 -H 'Connection: Upgrade' -H 'Upgrade: websocket' \
    -H 'Sec-WebSocket-Version: 13' -H 'Sec-WebSocket-Key: c21va2UtdGVzdC1rZXk9PQ==' \
    "https://127.0.0.1:$https_port/v1/stream" | head -1 || true)
  [[ $upgrade == "HTTP/1.1 101"* ]] || fail "WebSocket upgrade through the proxy: '$upgrade'"
  log "certificate $subject; upgrade: $upgrade"
  if [[ -n $recording ]]; then
    # A full stream over TLS: pdr-replay speaks ws://, socat wraps it in TLS to the proxy.
    tunnel_port=$(free_port)
    socat "TCP-LISTEN:$tunnel_port,bind=127.0.0.1,reuseaddr,fork,nodelay" \
      "OPENSSL:127.0.0.1:$https_port,verify=0,nodelay" 2>"$work/socat.log" &
    tunnel_pid=$!
    deadline=$((SECONDS + 10))
    until (exec 3<>"/dev/tcp/127.0.0.1/$tunnel_port") 2>/dev/null; do
      ((SECONDS < deadline)) || fail "socat tunnel did not start"
      sleep 0.2
    done
    replay_through "ws://127.0.0.1:$tunnel_port" "$env_token" "$run_id-tls" "$work/received-tls.csv"
    compare_rows "$work/track.csv" "$work/received-tls.csv" 1e-9 >&2 ||
      fail "poses streamed over wss:// differ from pdr-track"
    kill "$tunnel_pid"
    tunnel_pid=
  fi
}

compose_down() {
  compose down -v >>"$work/compose.log" 2>&1 || { tail -20 "$work/compose.log" >&2; fail "compose down"; }
  compose_started=0
  left=$(podman ps -a --filter "label=io.podman.compose.project=$compose_project" --format '{{.Names}}')
  [[ -z $left ]] || fail "containers left after compose down: $left"
}

main() {
  run_phase "install packages" install_packages
  run_phase "prepare podman" prepare_podman
  run_phase "base images (debootstrap)" make_base_images
  run_phase "build image" build_image
  run_phase "host tools" host_tools
  run_phase "run container" run_container
  run_phase "token" create_token
  if [[ -n $recording ]]; then
    run_phase "stream recording (pdr-replay)" stream_recording
    run_phase "REST trajectory" rest_trajectory
  fi
  run_phase "restart (SIGTERM) and volume" restart_container
  run_phase "systemd unit" check_systemd_unit
  run_phase "compose up (server + TLS proxy)" compose_up
  run_phase "TLS proxy checks" check_tls_proxy
  run_phase "compose down" compose_down
}

# Everything runs from functions, parsed before the first phase starts.
main "$@"
