#!/usr/bin/env python3
"""Turns the QEMU image's boot-time measurement line into instructions per tooth event and per
engine cycle (ratios against the calibration loop of a known instruction count, timed in the
same run), and the highest engine speed that leaves a 72 MHz Cortex-M3 at least 90 % idle.

Cycles per instruction on a real STM32F103 at 72 MHz (two flash wait states behind the
prefetch buffer, 64-bit divisions in software) are not modelled by QEMU; the report assumes
CPI = 1.5 and says so."""
import sys

fields = dict(kv.split("=") for kv in sys.argv[1].split()[1:])
f = {k: int(v) for k, v in fields.items()}
insn_per_tick = f["cal_insns"] / f["cal_ticks"]
per_event = f["handle_ticks"] * insn_per_tick / f["events"]
limit_per_cycle = f["limit_ticks"] * insn_per_tick / max(f["cycles"], 1)
events_per_cycle = f["events"] / f["table_cycles"]
per_cycle = per_event * events_per_cycle
cpi, hz, busy = 1.5, 72e6, 0.10
# 36-1 wheel on a 4-stroke engine: events_per_cycle edges per 720 degrees = per 2 revolutions.
cycles_per_s_max = busy * hz / (cpi * per_cycle)
rpm_max = cycles_per_s_max * 120
print(f"instructions per tooth event (Monitor::handle): {per_event:.0f}")
print(f"instructions per engine cycle (the monitor's counters): {per_cycle:.0f} "
      f"({events_per_cycle:.1f} edges x {per_event:.0f})")
print(f"instructions per limiting-distribution report (on the host's request): {limit_per_cycle:.0f}")
print(f"highest speed leaving a 72 MHz Cortex-M3 >= 90 % idle (CPI {cpi} assumed): {rpm_max:.0f} rpm")
worst = busy * hz / (cpi * (per_cycle + limit_per_cycle)) * 120
print(f"  with the host streaming OBKMS (one report per cycle): {worst:.0f} rpm")
