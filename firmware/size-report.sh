#!/usr/bin/env bash
# Flash and RAM use of a firmware ELF against a budget.
# Usage: size-report.sh ELF FLASH_BUDGET_BYTES RAM_BUDGET_BYTES
# Flash = .vector_table + .text + .rodata + .data (load image); RAM = .data + .bss + .uninit.
# The stack is whatever RAM is left; the script demands at least 4 KiB of it.
set -euo pipefail
elf=$1; flash_budget=$2; ram_budget=$3
[ -f "$elf" ] || { echo "no such firmware image: $elf"; exit 1; }
size=$(find "$(rustc --print sysroot)" -name llvm-size -type f | head -n1)
[ -n "$size" ] || { echo "llvm-size not found: rustup component add llvm-tools"; exit 1; }
read -r flash ram < <("$size" -A "$elf" | awk '
  $1==".vector_table"||$1==".text"||$1==".rodata"{f+=$2}
  $1==".data"{f+=$2; r+=$2}
  $1==".bss"||$1==".uninit"{r+=$2}
  END{print f+0, r+0}')
stack=$(( ram_budget - ram ))
awk -v n="$(basename "$elf")" -v f="$flash" -v fb="$flash_budget" -v r="$ram" -v rb="$ram_budget" -v s="$stack" \
  'BEGIN{printf "%s: flash %d B of %d (%.1f %%), static RAM %d B of %d (%.1f %%), stack room %d B\n", n, f, fb, 100*f/fb, r, rb, 100*r/rb, s}'
[ "$flash" -le $(( flash_budget * 85 / 100 )) ] || { echo "over 85 % of the flash budget"; exit 1; }
[ "$stack" -ge 4096 ] || { echo "less than 4 KiB left for the stack"; exit 1; }
