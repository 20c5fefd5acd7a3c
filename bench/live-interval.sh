#!/bin/sh
# Sets per second of `obdkit live` with six PIDs a set (0C 0D 05 04 11 0F), --interval 0
# against --interval 10, measured in one run on the built-in simulated car (--sim) and on the
# virtual ELM327 dongle over TCP (`obdkit emulate --tcp`). The rate is taken from the CSV's
# own t_s column (first to last row), so process start and connect are not counted.
# Usage: bench/live-interval.sh [PATH-TO-OBDKIT] [SETS]
set -eu
BIN=${1:-target/release/obdkit}
SETS=${2:-200}
PORT=35791
TMP=$(mktemp -d)
trap 'kill "$EMU" 2>/dev/null || true; rm -rf "$TMP"' EXIT

rate() { # CSV file -> sets/s over its rows
    awk -F, 'NR==2{a=$1} NR>1{b=$1; n++} END{ if (n>1 && b>a) printf "%.1f", (n-1)/(b-a); else print "n/a" }' "$1"
}

"$BIN" emulate --tcp 127.0.0.1:$PORT --scenario healthy >"$TMP/emu.log" 2>&1 &
EMU=$!
sleep 1
for dev in "--sim" "--device elm327+tcp://127.0.0.1:$PORT"; do
    for iv in 0 10; do
        # shellcheck disable=SC2086
        "$BIN" live 0C 0D 05 04 11 0F $dev --csv --interval $iv --count "$SETS" >"$TMP/live.csv"
        echo "$dev --interval $iv: $(rate "$TMP/live.csv") sets/s"
    done
done
