# The capacity tables, rendered from the bench results files (tests/bench/results/*.tsv, written
# by the bench scripts through tests/bench/results.sh). Run by tests/bench/capacity-tables.sh:
#   awk -F '\t' -v block=NAME -f capacity-tables.awk tests/bench/results/*.tsv
# prints the markdown of one block (summary, loadgen, memory, frame-cost, storage, store-alone,
# rest, core, session-cost, whole-machine, alloc). Every figure comes from a results file; the
# targets and the rule for "met" are here, one place.

FNR == 1 { file = FILENAME; sub(/.*\//, "", file); sub(/\.tsv$/, "", file) }
$1 == "meta" { M[file, $2] = $3 }
$1 == "row" {
  V[file, $2] = $3; U[file, $2] = $4; NOISE[file, $2] = $5; RUNS[file, $2] = $6; RATIO[file, $2] = $7
  K[file, ++count[file]] = $2
}

function has(f, k) { return (f, k) in V && V[f, k] != "nan" && V[f, k] != "" }
function commas(x,   s, neg, out) {
  s = sprintf("%.0f", x); neg = s ~ /^-/; sub(/^-/, "", s); out = ""
  while (length(s) > 3) { out = "," substr(s, length(s) - 2) out; s = substr(s, 1, length(s) - 3) }
  return (neg ? "-" : "") s out
}
function latency(ms) {  # loadgen's latencies: ms below 1 s, s above
  ms += 0
  if (ms >= 1000) return sprintf("%.2f s", ms / 1000)
  if (ms < 10) return sprintf("%.1f ms", ms)
  return sprintf("%.0f ms", ms)
}
function met(ok) { return ok ? "yes" : "**no**" }
function absent(f) { return "(no `tests/bench/results/" f ".tsv`)" }
# source(F): the line under a table: which script measured it, how, on what load.
function source(f,   text) {
  if (!((f, "script") in M)) return "Not measured: " absent(f) "."
  text = "Measured by `" M[f, "command"] "` (" M[f, "mode"] "), " M[f, "nproc"] " cores, load average " \
         M[f, "load_start"] " at the start, " M[f, "load_end"] " at the end"
  if (has(f, "baseline.loopback_message_us"))
    text = text "; load indicator: one loopback TCP message " V[f, "baseline.loopback_message_us"] " us (4.1 us on an idle VM)"
  return text "."
}
# short_source(F): the README's shorter line: the script, its mode, the machine's load.
function short_source(f,   start, end) {
  if (!((f, "script") in M)) return "not measured: " absent(f)
  split(M[f, "load_start"], start, " "); split(M[f, "load_end"], end, " ")
  return "`" M[f, "script"] "` (" M[f, "mode"] "), " M[f, "nproc"] " cores, load average " start[1] " to " end[1]
}
# part(KEY, I): the I-th dot-separated part of a results key.
function part(key, i,   p) { split(key, p, "."); return p[i] }
function suffix(key, s) { return substr(key, length(key) - length(s) + 1) == s }
function prefix(key, s) { return substr(key, 1, length(key) - length(s)) }

# --- the README's summary: target / measured / met -------------------------------------------
function largest_sustained(f, encodings,   i, k, n, best, runs) {
  best = 0
  for (i = 1; i <= count[f]; ++i) {
    k = K[f, i]
    if (!suffix(k, ".sustained_runs") || part(k, 1) !~ encodings) continue
    n = part(k, 2) + 0; runs = RUNS[f, k] + 0
    if (V[f, k] + 0 == runs && n > best) best = n
  }
  return best
}
# sessions_text(F, ENCODINGS): "N sustained in every run (R), M in s of R, not at L".
function sessions_text(f, encodings,   i, k, n, best, text, partial, failed) {
  best = largest_sustained(f, encodings); partial = ""; failed = ""
  for (i = 1; i <= count[f]; ++i) {
    k = K[f, i]
    if (!suffix(k, ".sustained_runs") || part(k, 1) !~ encodings) continue
    n = part(k, 2) + 0
    if (n <= best) continue
    if (V[f, k] + 0 > 0) partial = partial ", " commas(n) " in " V[f, k] " of " RUNS[f, k]
    else if (failed == "" || n < failed + 0) failed = n
  }
  text = commas(best) " sustained (every run)" partial
  if (failed != "") text = text ", not at " commas(failed)
  return text
}
function summary_row(what, target, measured, ok) {
  printf "| %s | %s | %s | %s |\n", what, target, measured, ok == "" ? "" : met(ok)
}
function summary(   f, i, k, best, best_n, v, h, text, n, files) {
  print "| what | target | measured | met |"
  print "|---|---|---|---|"
  f = "loadgen"
  if ((f, "script") in M) {
    best = largest_sustained(f, "^binary")
    summary_row("sessions streaming, binary frames", "5,000", sessions_text(f, "^binary"), best >= 5000)
    best = 0
    for (i = 1; i <= count[f]; ++i) {
      k = K[f, i]
      if (suffix(k, ".accepted_samples_per_s") && part(k, 1) ~ /^binary/ && V[f, k] + 0 > best) {
        best = V[f, k] + 0; best_n = part(k, 2)
      }
    }
    summary_row("accepted samples/s", "500,000", "at most " commas(best) " (" commas(best_n) " sessions offered)", best >= 500000)
    best = largest_sustained(f, "^json$")
    summary_row("sessions streaming, JSON frames", "2,000", sessions_text(f, "^json$"), best >= 2000)
    if (has(f, "binary-latency.2500.p99_ms")) {
      v = V[f, "binary-latency.2500.p99_ms"]; text = latency(v)
      if (has(f, "binary.1000.p99_ms")) text = text " (" latency(V[f, "binary.1000.p99_ms"]) " at 1,000 sessions)"
      summary_row("p99 sample-to-pose latency at 2,500 sessions", "<= 20 ms", text, v + 0 <= 20)
    }
  } else summary_row("streaming load", "", absent(f), "")
  f = "storage_load"
  if (has(f, "store_alone.5000.samples_per_s")) {
    v = V[f, "store_alone.5000.samples_per_s"]; h = V[f, "store_alone.5000.refused"] + 0
    # Met within 1 % of the offered rate with nothing refused: the "sustained" rule of loadgen.sh.
    summary_row("samples/s persisted by the store alone (5,000 sessions)", "500,000",
                commas(v) ", " (h == 0 ? "nothing refused" : commas(h) " batches refused"), v >= 495000 && h == 0)
  } else summary_row("samples/s persisted by the store alone", "500,000", absent(f), "")
  f = "core_bench"
  if (has(f, "BM_CoreEkfPerSample.ns")) {
    v = V[f, "BM_CoreEkfPerSample.ns"]
    summary_row("`ekf` cost per sample, one core", "<= 800 ns", sprintf("%.0f ns", v), v + 0 <= 800)
    v = V[f, "BM_CoreSeedPerSample.ns"]
    summary_row("`seed` cost per sample, one core", "<= 100 ns", sprintf("%.1f ns", v), v + 0 <= 100)
  } else summary_row("estimator cost per sample", "", absent(f), "")
  if (has(f, "BM_HandheldOverEkf.ratio")) {
    v = V[f, "BM_HandheldOverEkf.ratio"]
    summary_row("hand-held cost per sample, relative to `ekf`", "<= 1", sprintf("%.2f", v), v + 0 <= 1)
  }
  f = "session_cost"
  k = "target.25.binary.sqlite.1000"
  if (has(f, k ".pdr_us_per_session_s")) {
    v = V[f, k ".pdr_us_per_session_s"]; h = V[f, k ".ratio"]
    summary_row("server CPU per session-second, 25-sample frames, SQLite (ratio to a bare WebSocket server)",
                "<= 200 us (<= 1.5)", sprintf("%.0f us (%.2f)", v, h), v + 0 <= 200 && h + 0 <= 1.5)
  } else summary_row("server CPU per session-second", "<= 200 us", absent(f), "")
  f = "rest_bench"
  if (has(f, "BM_TrajectoryJson.wall_ms")) {
    v = V[f, "BM_TrajectoryJson.wall_ms"]; h = V[f, "BM_TrajectoryJsonMaxPoints1000.wall_ms"]
    summary_row("REST: trajectory of a 1-hour session, JSON / `max_points=1000`", "<= 50 / <= 10 ms",
                sprintf("%.1f / %.2f ms", v, h), v + 0 <= 50 && h + 0 <= 10)
  } else summary_row("REST: trajectory of a 1-hour session", "<= 50 / <= 10 ms", absent(f), "")
  f = "alloc_per_frame"
  if (has(f, "pdr_and_libraries")) {
    v = V[f, "pdr_and_libraries"]
    summary_row("heap allocations per frame, outside SQLite", "<= 5", sprintf("%.1f", v), v + 0 <= 5)
  } else summary_row("heap allocations per frame", "<= 5", absent(f), "")
  f = "loadgen"
  if (has(f, "memory-active.2000.bytes_per_session"))
    summary_row("memory per streaming session", "", sprintf("%.1f KiB", V[f, "memory-active.2000.bytes_per_session"] / 1024), "")
  f = "storage_load"
  for (i = 1; i <= count[f]; ++i) {
    k = K[f, i]
    if (suffix(k, ".mib_per_session_hour")) {
      summary_row("database size at 100 Hz", "", sprintf("%.1f MiB per session-hour", V[f, k]), "")
      break
    }
  }
  print ""
  print "Measured by (mode, machine, load average over the run):"
  print ""
  n = split("loadgen storage_load core_bench session_cost rest_bench alloc_per_frame", files, " ")
  for (i = 1; i <= n; ++i) print "- " short_source(files[i])
}

# --- docs/performance.md ---------------------------------------------------------------------
function loadgen_table(f,   i, k, p, n) {
  print "| scenario | sessions | sustained | sent samples/s | accepted samples/s (offered) | unacked | p50 / p99 sample-to-pose | p99 frame-to-ack |"
  print "|---|---|---|---|---|---|---|---|"
  for (i = 1; i <= count[f]; ++i) {
    k = K[f, i]
    if (!suffix(k, ".accepted_samples_per_s")) continue
    p = prefix(k, ".accepted_samples_per_s"); n = part(k, 2)
    printf "| %s | %s | %s/%s | %s | **%s** (%s) | %s | %s / %s | %s |\n", part(k, 1), commas(n),
           V[f, p ".sustained_runs"], RUNS[f, k], commas(V[f, p ".sent_samples_per_s"]), commas(V[f, k]),
           commas(n * 100), commas(V[f, p ".unacked_samples"]), latency(V[f, p ".p50_ms"]),
           latency(V[f, p ".p99_ms"]), latency(V[f, p ".ack_p99_ms"])
  }
  print ""
  print source(f)
}
function memory_table(f,   i, k) {
  print "| pdr-server resident set | sessions | growth per session | server before the sessions |"
  print "|---|---|---|---|"
  for (i = 1; i <= count[f]; ++i) {
    k = K[f, i]
    if (!suffix(k, ".bytes_per_session")) continue
    printf "| %s | %s | **%.1f KiB** (%s bytes) | %.1f MiB |\n",
           part(k, 1) == "memory-idle" ? "idle (hello only)" : "active (streaming binary)", commas(part(k, 2)),
           V[f, k] / 1024, commas(V[f, k]), V[f, part(k, 1) ".server_rss_kib_before"] / 1024
  }
  print ""
  print source(f)
}
function frame_cost_table(f,   i, k, p) {
  print "| sessions | store | pdr-server us/frame (kernel) | pdr-loadgen us/frame (kernel) | kernel of the pair | accepted samples/s (offered) |"
  print "|---|---|---|---|---|---|"
  for (i = 1; i <= count[f]; ++i) {
    k = K[f, i]
    if (!suffix(k, ".server_us_per_frame") || k ~ /baseline/) continue
    p = prefix(k, ".server_us_per_frame")
    printf "| %s | %s | %.1f (%.1f) | %.1f (%.1f) | **%.1f us** | %s (%s) |\n", commas(part(k, 2)),
           part(k, 1) == "sqlite" ? "SQLite" : part(k, 1), V[f, k], V[f, p ".server_kernel_us_per_frame"],
           V[f, p ".loadgen_us_per_frame"], V[f, p ".loadgen_kernel_us_per_frame"],
           V[f, p ".server_kernel_us_per_frame"] + V[f, p ".loadgen_kernel_us_per_frame"],
           commas(V[f, p ".accepted_samples_per_s"]), commas(part(k, 2) * 100)
  }
  print ""
  print source(f)
}
function storage_table(f,   i, k, n, m, s) {
  print "| sessions | accepted samples/s, memory | SQLite (x memory) | unacked, memory / SQLite | writer queue peak, SQLite | MiB per session-hour |"
  print "|---|---|---|---|---|---|"
  for (i = 1; i <= count[f]; ++i) {
    k = K[f, i]
    if (k !~ /^sqlite\.[0-9]+\.accepted_samples_per_s$/) continue
    n = part(k, 2); m = "memory." n; s = "sqlite." n
    printf "| %s | %s | **%s** (%s) | %s / %s | %s records | %s |\n", commas(n), commas(V[f, m ".accepted_samples_per_s"]),
           commas(V[f, k]), RATIO[f, k], commas(V[f, m ".unacked_samples"]), commas(V[f, s ".unacked_samples"]),
           commas(V[f, s ".queue_peak_records"]), V[f, s ".mib_per_session_hour"]
  }
  print ""
  print source(f)
}
function store_alone_table(f,   k) {
  k = "store_alone.5000"
  if (!has(f, k ".samples_per_s")) { print "Not measured: " absent(f) " has no store_alone rows."; return }
  print "| `BM_StorageIngestPaced/5000` | figure | target | met |"
  print "|---|---|---|---|"
  printf "| samples/s persisted (and a pose per 10 samples) | **%s** | 500,000 | %s |\n", commas(V[f, k ".samples_per_s"]),
         met(V[f, k ".samples_per_s"] + 0 >= 495000 && V[f, k ".refused"] + 0 == 0)
  printf "| batches refused | %s | 0 | %s |\n", commas(V[f, k ".refused"]), met(V[f, k ".refused"] + 0 == 0)
  printf "| CPU, appends and writer together | %s cores | | |\n", V[f, k ".cpu_cores"]
  printf "| ack (commit) p99 | %s | | |\n", latency(V[f, k ".ack_p99_ms"])
  print ""
  print source(f)
}
function rest_row(f, b, what, target_ms,   k) {
  k = b ".wall_ms"
  if (!has(f, k)) return
  printf "| %s | **%.3g ms** | %sx | %.3g ms | %s | %s |\n", what, V[f, k], RATIO[f, k], V[f, b ".server_cpu_ms"],
         target_ms == "" ? "" : "<= " target_ms " ms", target_ms == "" ? "" : met(V[f, k] + 0 <= target_ms + 0)
}
function rest_table(f) {
  print "| query (1-hour 100 Hz session) | median wall time | x /healthz | server CPU per query | target | met |"
  print "|---|---|---|---|---|---|"
  rest_row(f, "BM_TrajectoryJson", "trajectory, `format=json`", 50)
  rest_row(f, "BM_TrajectoryJsonMaxPoints1000", "same with `max_points=1000` (LTTB)", 10)
  rest_row(f, "BM_TrajectoryCsv", "same, `format=csv`", "")
  rest_row(f, "BM_TrajectoryWindow10Min", "a 10-minute `from`-`to` window (JSON)", "")
  rest_row(f, "BM_Healthz", "`/healthz` (the baseline: one HTTP round trip)", "")
  if (has(f, "session.upload_s"))
    printf "| upload and processing of the session (%s samples, %s poses), `POST /v1/recordings` | %.1f s | | | | |\n",
           commas(V[f, "session.samples"]), commas(V[f, "session.poses"]), V[f, "session.upload_s"]
  if (has(f, "session.database_mib"))
    printf "| database file after the upload (WAL not checkpointed) | %.1f MiB | | | | |\n", V[f, "session.database_mib"]
  print ""
  print source(f)
}
function core_label(b) {
  if (b == "BM_CoreBaselineRotation") return "baseline: one exponential-map attitude update"
  if (b == "BM_CoreEkfPerSample") return "`ekf` (21 states, ZUPT + ZARU at stance), per sample"
  if (b == "BM_CoreSeedPerSample") return "`seed` (the paper's pipeline), per sample"
  if (b == "BM_TrackRecordingFile") return "`pdr-track` on openshoe-loop-02 (parse + track + CSV out), per file"
  return b
}
function core_table(f,   i, k, b, v, target, ok) {
  print "| benchmark | per iteration | x baseline | target | met |"
  print "|---|---|---|---|---|"
  for (i = 1; i <= count[f]; ++i) {
    k = K[f, i]
    if (!suffix(k, ".ns") || k ~ /^BM_Handheld/) continue
    b = prefix(k, ".ns"); v = V[f, k] + 0; target = ""; ok = ""
    if (b == "BM_CoreEkfPerSample") { target = "<= 800 ns"; ok = v <= 800 }
    if (b == "BM_CoreSeedPerSample") { target = "<= 100 ns"; ok = v <= 100 }
    if (b == "BM_TrackRecordingFile") { target = "<= 1 s"; ok = v <= 1e9 }
    printf "| %s | **%s** | %s | %s | %s |\n", core_label(b),
           (v >= 1e6 ? sprintf("%.1f ms", v / 1e6) : sprintf("%.1f ns", v)), RATIO[f, k], target, (ok == "" ? "" : met(ok))
  }
  if (has(f, "BM_HandheldOverEkf.ratio"))
    printf "| hand-held on the simulated phone loop / foot `ekf` on the simulated walk, same iterations | %s / %s ns | **%s** (x ekf) | <= 1 | %s |\n",
           V[f, "BM_HandheldOverEkf.handheld_ns"], V[f, "BM_HandheldOverEkf.ekf_ns"], V[f, "BM_HandheldOverEkf.ratio"],
           met(V[f, "BM_HandheldOverEkf.ratio"] + 0 <= 1)
  print ""
  print source(f)
}
function session_cost_table(f,   i, k, p, label, acks, target, args) {
  args = M[f, "command"]; sub(/.*LOADGEN_ARGS="/, "", args); sub(/".*/, "", args)
  print "| frames | encoding | store | sessions | acks, poses | pdr us/session-s (kernel) | floor (kernel) | ratio | sustained, pdr / floor | target |"
  print "|---|---|---|---|---|---|---|---|---|---|"
  for (i = 1; i <= count[f]; ++i) {
    k = K[f, i]
    if (!suffix(k, ".pdr_us_per_session_s")) continue
    p = prefix(k, ".pdr_us_per_session_s"); label = part(k, 1); target = ""
    acks = args == "" ? "per frame, 10 Hz" : "`" args "`"
    if (label == "target") {
      acks = "every 250 ms, 4 Hz"
      target = "<= 200, ratio <= 1.5: " met(V[f, k] + 0 <= 200 && V[f, p ".ratio"] + 0 <= 1.5)
    }
    printf "| %s | %s | %s | %s | %s | **%s** (%s) | %s (%s) | **%s** | %s/%s / %s/%s | %s |\n", part(k, 2),
           part(k, 3) == "json" ? "JSON" : part(k, 3), part(k, 4) == "sqlite" ? "SQLite" : part(k, 4), commas(part(k, 5)),
           acks, V[f, k], V[f, p ".pdr_kernel_us"], V[f, p ".floor_us_per_session_s"], V[f, p ".floor_kernel_us"],
           V[f, p ".ratio"], V[f, p ".sustained_runs"], RUNS[f, k], V[f, p ".floor_sustained_runs"], RUNS[f, k], target
  }
  print ""
  if (has(f, "estimator.us_per_session_s"))
    print "Estimator (`BM_CoreEkfPerSample` x 100 Hz, the same script): " V[f, "estimator.us_per_session_s"] " us per session-second; ratio = (pdr - estimator) / floor.\n"
  print source(f)
}
function alloc_table(f) {
  if (!has(f, "allocations_per_frame")) { print "Not measured: " absent(f) "."; return }
  print "| pdr-server heap allocations per frame | count | target | met |"
  print "|---|---|---|---|"
  printf "| all | %s | | |\n", V[f, "allocations_per_frame"]
  printf "| under SQLite's own code (its page cache, statements) | %s | | |\n", V[f, "sqlite_internal"]
  printf "| outside SQLite | **%s** | <= 5 | %s |\n", V[f, "pdr_and_libraries"], met(V[f, "pdr_and_libraries"] + 0 <= 5)
  printf "| of which `StorageSessionStore::append_frame` | %s | | |\n", V[f, "append_frame"]
  print ""
  print source(f)
}

# table(F): false, after saying so, when results file F is absent.
function table(f) {
  if ((f, "script") in M) return 1
  print "Not measured: " absent(f) "."
  return 0
}

END {
  if (block == "summary") summary()
  else if (block == "loadgen") { if (table("loadgen")) loadgen_table("loadgen") }
  else if (block == "memory") { if (table("loadgen")) memory_table("loadgen") }
  else if (block == "whole-machine") { if (table("loadgen-batch25")) loadgen_table("loadgen-batch25") }
  else if (block == "frame-cost") { if (table("frame_cost")) frame_cost_table("frame_cost") }
  else if (block == "storage") { if (table("storage_load")) storage_table("storage_load") }
  else if (block == "store-alone") { if (table("storage_load")) store_alone_table("storage_load") }
  else if (block == "rest") { if (table("rest_bench")) rest_table("rest_bench") }
  else if (block == "core") { if (table("core_bench")) core_table("core_bench") }
  else if (block == "session-cost") { if (table("session_cost")) session_cost_table("session_cost") }
  else if (block == "alloc") { if (table("alloc_per_frame")) alloc_table("alloc_per_frame") }
  else { print "capacity-tables.awk: unknown block " block > "/dev/stderr"; exit 2 }
}
