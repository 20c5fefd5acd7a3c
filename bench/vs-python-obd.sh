#!/bin/sh
# obdkit against python-OBD on the same ELM327-emulator pseudo-terminal, in one run, with the
# emulator's own ceiling measured in the same run. Not run by CI (needs PyPI).
#
# python-OBD (GPL) and ELM327-emulator (CC BY-NC-SA) are installed into a throw-away virtual
# environment under mktemp and only run as programs; the two small clients below are ours.
#
# Measured:
#   connect   whole process, open the port -> first decoded engine speed, median of RUNS:
#             obdkit with an empty protocol cache (cold) and with the protocol it found
#             the run before (warm); python-OBD (`obd.OBD(port)`, then one RPM query).
#   live      sets per second, six PIDs a set (0C 0D 05 04 11 0F), after the connect:
#             `obdkit live --interval 0` (rate from the CSV's own t_s column), python-OBD
#             (six `query` calls a set), and the raw ceiling: a minimal client that sends one
#             six-PID line per set (`010C0D0504110F`, headers on, echo/spaces off, as obdkit
#             does) and waits for the prompt, as fast as the emulator answers.
#
# Usage: bench/vs-python-obd.sh [PATH-TO-OBDKIT] [SETS] [RUNS]
set -eu
BIN=$(realpath "${1:-target/release/obdkit}")
SETS=${2:-300}
RUNS=${3:-5}
TMP=$(mktemp -d)
EMU=
cleanup() {
    [ -n "$EMU" ] && kill "$EMU" 2>/dev/null || true
    exec 3>&- 2>/dev/null || true
    rm -rf "$TMP"
}
trap cleanup EXIT INT TERM

echo "venv in $TMP (pip install obd ELM327-emulator)" >&2
python3 -m venv "$TMP/venv"
"$TMP/venv/bin/pip" install -q obd ELM327-emulator >&2
PY="$TMP/venv/bin/python"
VERSIONS=$("$TMP/venv/bin/pip" list 2>/dev/null | awk '$1=="obd"||$1=="ELM327-emulator"{printf "%s %s  ", $1, $2}')

# The emulator in batch mode: the first line of its output file names its pty; its stdin
# (batch commands) is a fifo held open until the end.
mkfifo "$TMP/in"
# It writes its log files (elm.log*) into its working directory: run it in $TMP.
(cd "$TMP" && exec "$PY" -m elm -s car -b "$TMP/elm.out" <"$TMP/in" >"$TMP/elm.stdout" 2>&1) &
EMU=$!
exec 3>"$TMP/in"
i=0
while [ ! -s "$TMP/elm.out" ] && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
PTY=$(head -n 1 "$TMP/elm.out")
case "$PTY" in /dev/*) ;; *) echo "no pty from the emulator: $PTY" >&2; exit 1 ;; esac
echo "emulator on $PTY ($VERSIONS)" >&2

cat >"$TMP/pyobd_client.py" <<'EOF'
# python-OBD as a client: "connect" = obd.OBD(port) and the first decoded RPM,
# "live" = sets of six queries. Prints one number.
import sys, time, logging
import obd
obd.logger.setLevel(logging.CRITICAL)
mode, port = sys.argv[1], sys.argv[2]
c = obd.OBD(port)
rpm = c.query(obd.commands.RPM)
if rpm.is_null():
    sys.exit("python-OBD: no engine speed")
if mode == "connect":
    print("ok")
    sys.exit(0)
cmds = [obd.commands[n] for n in ("RPM", "SPEED", "COOLANT_TEMP", "ENGINE_LOAD", "THROTTLE_POS", "INTAKE_TEMP")]
sets = int(sys.argv[3])
t = time.monotonic()
for _ in range(sets):
    for cmd in cmds:
        c.query(cmd)
print("%.1f" % (sets / (time.monotonic() - t)))
EOF

cat >"$TMP/raw_client.py" <<'EOF'
# The emulator's ceiling: one six-PID request line per set, the next sent when the prompt
# arrives. Prints sets per second.
import os, sys, time, tty
fd = os.open(sys.argv[1], os.O_RDWR | os.O_NOCTTY)
tty.setraw(fd)
def cmd(line):
    os.write(fd, line + b"\r")
    buf = b""
    while not buf.rstrip().endswith(b">"):
        buf += os.read(fd, 4096)
    return buf
for c in (b"ATWS", b"ATE0", b"ATL0", b"ATS0", b"ATH1", b"ATSP6", b"0100"):
    cmd(c)
if b"410C" not in cmd(b"010C0D0504110F"):
    sys.exit("raw: no six-PID answer")
sets = int(sys.argv[2])
t = time.monotonic()
for _ in range(sets):
    cmd(b"010C0D0504110F")
print("%.1f" % (sets / (time.monotonic() - t)))
EOF

now() { date +%s.%N; }
elapsed() { # start end -> seconds
    awk -v a="$1" -v b="$2" 'BEGIN{printf "%.3f", b - a}'
}
median() { # numbers on stdin -> median
    sort -g | awk '{v[NR]=$1} END{ if (NR%2) print v[(NR+1)/2]; else printf "%.3f\n", (v[NR/2]+v[NR/2+1])/2 }'
}
rate() { # CSV file -> sets/s over its rows
    awk -F, 'NR==2{a=$1} NR>1{b=$1; n++} END{ if (n>1 && b>a) printf "%.1f", (n-1)/(b-a); else print "0" }' "$1"
}

: >"$TMP/c_cold"; : >"$TMP/c_warm"; : >"$TMP/c_py"
WARM="$TMP/warm.tsv"
r=0
while [ $r -lt "$RUNS" ]; do
    r=$((r + 1))
    t0=$(now)
    OBDKIT_PROTOCOL_CACHE="$TMP/cold-$r.tsv" "$BIN" --device "elm327:$PTY" live 0C --count 1 --csv >"$TMP/o.csv" 2>"$TMP/o.err"
    t1=$(now)
    grep -q '^0' "$TMP/o.csv" || { echo "obdkit (cold) read nothing:" >&2; cat "$TMP/o.err" >&2; exit 1; }
    elapsed "$t0" "$t1" >>"$TMP/c_cold"; echo >>"$TMP/c_cold"
    # Warm: the cache holds the protocol from the previous connect.
    OBDKIT_PROTOCOL_CACHE="$WARM" "$BIN" --device "elm327:$PTY" live 0C --count 1 --csv >/dev/null 2>&1
    t0=$(now)
    OBDKIT_PROTOCOL_CACHE="$WARM" "$BIN" --device "elm327:$PTY" live 0C --count 1 --csv >"$TMP/o.csv" 2>"$TMP/o.err"
    t1=$(now)
    grep -q '^0' "$TMP/o.csv" || { echo "obdkit (warm) read nothing:" >&2; cat "$TMP/o.err" >&2; exit 1; }
    elapsed "$t0" "$t1" >>"$TMP/c_warm"; echo >>"$TMP/c_warm"
    t0=$(now)
    "$PY" "$TMP/pyobd_client.py" connect "$PTY" >/dev/null
    t1=$(now)
    elapsed "$t0" "$t1" >>"$TMP/c_py"; echo >>"$TMP/c_py"
done
C_COLD=$(grep . "$TMP/c_cold" | median)
C_WARM=$(grep . "$TMP/c_warm" | median)
C_PY=$(grep . "$TMP/c_py" | median)

# Live: RUNS rounds of obdkit, python-OBD and the raw client one after the other (so that
# the machine's load drifts over all three alike), medians.
: >"$TMP/l_obdkit"; : >"$TMP/l_py"; : >"$TMP/l_raw"
r=0
while [ $r -lt "$RUNS" ]; do
    r=$((r + 1))
    OBDKIT_PROTOCOL_CACHE="$WARM" "$BIN" --device "elm327:$PTY" live 0C 0D 05 04 11 0F --csv --interval 0 --count "$SETS" >"$TMP/live.csv" 2>"$TMP/o.err"
    echo "$(rate "$TMP/live.csv")" >>"$TMP/l_obdkit"
    "$PY" "$TMP/pyobd_client.py" live "$PTY" "$((SETS / 3))" >>"$TMP/l_py"
    "$PY" "$TMP/raw_client.py" "$PTY" "$SETS" >>"$TMP/l_raw"
done
L_OBDKIT=$(median <"$TMP/l_obdkit")
L_PY=$(median <"$TMP/l_py")
L_RAW=$(median <"$TMP/l_raw")
each() { tr '\n' ' ' <"$1"; }

ratio() { awk -v a="$1" -v b="$2" 'BEGIN{ if (b > 0) printf "%.2fx", a / b; else print "n/a" }'; }
echo
echo "same emulator ($VERSIONS) on $PTY, $RUNS runs each (medians), $SETS sets a live run; load: $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-34s %12s %12s %10s\n' "" "obdkit" "python-OBD" "ratio"
printf '%-34s %11ss %11ss %10s\n' "connect, protocol cache empty" "$C_COLD" "$C_PY" "$(ratio "$C_PY" "$C_COLD")"
printf '%-34s %11ss %11ss %10s\n' "connect, protocol remembered" "$C_WARM" "$C_PY" "$(ratio "$C_PY" "$C_WARM")"
printf '%-34s %12s %12s %10s\n' "live, sets/s (6 PIDs a set)" "$L_OBDKIT" "$L_PY" "$(ratio "$L_OBDKIT" "$L_PY")"
printf '%-34s %12s %12s %10s\n' "raw ceiling, sets/s" "$L_RAW" "" "obdkit $(ratio "$L_OBDKIT" "$L_RAW")"
echo "each run: obdkit live $(each "$TMP/l_obdkit")| python-OBD $(each "$TMP/l_py")| raw $(each "$TMP/l_raw")"
echo "each connect: obdkit cold $(each "$TMP/c_cold")| warm $(each "$TMP/c_warm")| python-OBD $(each "$TMP/c_py")"
