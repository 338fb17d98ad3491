#!/usr/bin/env bash
# The README's five-minute tour, run exactly as written: every ```sh block of README.md whose
# first line is `# tour: NAME` is taken out of the README and run, in order, in a fresh temporary
# folder holding only tests/data/tour-walk.csv (as in a clone), with the build tree's programs
# on PATH. The block named `server` runs in the background (as in its own terminal); the others
# run one after another in one shell (so a variable set by one is seen by the next), and each must
# succeed and print what the README says it prints:
#   viewer  the web viewer's page answers 200
#   stream  pdr-replay streamed the recording: its totals (samples=, steps=, distance_m=)
#   rest    the session list names the device `tour`, and its trajectory CSV has rows
#   track   pdr-track wrote walk.csv and walk.svg
# The tour talks to 127.0.0.1:8080 as written. So that this port is free, and no other test or
# server on the machine is reached, the test runs in a private network namespace (unshare -rn:
# a loopback of its own). Where user namespaces are not allowed, it says so and rewrites the
# port to a free one instead (the only change made to the commands).
# Usage: tour_test.sh SOURCE_DIR BIN_DIR...
set -euo pipefail

source_dir=$1
shift
bin_path=$(IFS=:; echo "$*")
readme=$source_dir/README.md
port_note=""

# PDR_TOUR_NETNS: unset (choose), "inside" (re-run inside the namespace), "none" (a free port).
if [[ -z ${PDR_TOUR_NETNS:-} ]]; then
  if unshare -rn true 2>/dev/null && command -v ip >/dev/null; then
    PDR_TOUR_NETNS=inside exec unshare -rn bash "$0" "$source_dir" "$@"
  fi
  PDR_TOUR_NETNS=none
fi
if [[ $PDR_TOUR_NETNS == inside ]]; then
  ip link set lo up
fi

fail() { echo "tour_test: FAILED: $*" >&2; exit 1; }

# --- the tour's blocks, in README order ------------------------------------------------------
declare -a names=()
declare -A blocks=()
while IFS= read -r -d '' record; do
  name=${record%%$'\n'*}
  names+=("$name")
  blocks[$name]=${record#*$'\n'}
done < <(awk '
  /^```sh$/ { in_block = 1; first = 1; next }
  /^```/ && in_block { if (name != "") printf "%s\n%s%c", name, text, 0; in_block = 0; name = ""; text = ""; next }
  in_block && first { first = 0; if (match($0, /^# tour: [a-z]+$/)) { name = substr($0, 9); next } }
  in_block && name != "" { text = text $0 "\n" }' "$readme")

for required in path server viewer stream rest; do
  [[ -n ${blocks[$required]:-} ]] || fail "README.md has no \`# tour: $required\` block"
done

work=$(mktemp -d)
server_pgid=""
cleanup() {
  if [[ -n $server_pgid ]]; then kill -TERM -- "-$server_pgid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
mkdir -p "$work/clone/tests/data"
cp "$source_dir/tests/data/tour-walk.csv" "$work/clone/tests/data/"
cd "$work/clone"
export PATH="$bin_path:$PATH"

address=127.0.0.1:8080
if [[ $PDR_TOUR_NETNS == none ]]; then
  # No private namespace: let the kernel pick a free port, then use it in place of 8080.
  port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
  port_note=" (no user namespaces here: port 8080 rewritten to $port)"
  echo "tour_test: user namespaces unavailable; running the tour on 127.0.0.1:$port instead of :8080"
  for name in "${names[@]}"; do blocks[$name]=${blocks[$name]//127.0.0.1:8080/127.0.0.1:$port}; done
  address=127.0.0.1:$port
fi

# --- the server, in its own process group (stopped by the trap, or below) ---------------------
printf 'set -euo pipefail\n%s%s' "${blocks[path]}" "${blocks[server]}" > server.sh
setsid bash server.sh > server.log 2>&1 &
server_pgid=$!
started=$SECONDS
until grep -q "^listening on $address" server.log; do
  kill -0 "$server_pgid" 2>/dev/null || { cat server.log >&2; fail "the server block exited"; }
  ((SECONDS - started < 20)) || { cat server.log >&2; fail "no 'listening on $address' in 20 s"; }
  sleep 0.1
done

# --- the other blocks, in order, in one shell ---------------------------------------------------
{
  echo "set -euo pipefail"
  for name in "${names[@]}"; do
    [[ $name == server ]] && continue
    echo "echo '@@tour $name'"
    printf '%s' "${blocks[$name]}"
  done
} > tour.sh
if ! bash tour.sh > tour.out 2> tour.err; then
  cat tour.out tour.err >&2
  fail "a tour command failed (above)$port_note"
fi

output_of() {  # the stdout of one block
  awk -v want="@@tour $1" '/^@@tour / { on = ($0 == want); next } on' tour.out
}
viewer=$(output_of viewer)
[[ $viewer == 200 ]] || fail "viewer: expected 200, got '$viewer'"
stream=$(output_of stream)
[[ $stream =~ samples=[1-9][0-9]*\ steps=[1-9][0-9]*\ distance_m= ]] ||
  fail "stream: no totals in pdr-replay's output: '$stream'"
rest=$(output_of rest)
grep -q '"device_id":"tour"' <<< "$rest" || fail "rest: the session list has no device 'tour': $rest"
grep -q '^t,x,y,z' <<< "$rest" || fail "rest: no trajectory CSV header: $rest"
rows=$(grep -cE '^[0-9.e+-]+,' <<< "$rest" || true)
((rows >= 2)) || fail "rest: the trajectory has $rows rows"
[[ -s walk.csv && -s walk.svg ]] || fail "track: no walk.csv or walk.svg"

# --- Ctrl-C: the server closes its sessions and exits 0 ------------------------------------------
kill -INT -- "-$server_pgid"
if ! wait "$server_pgid"; then cat server.log >&2; fail "the server did not exit 0 on SIGINT"; fi
server_pgid=""

echo "tour_test: the README's tour ran as written$port_note: viewer 200; $stream; $rows trajectory rows"
