#!/usr/bin/env bash
# Checks the bare-metal Cortex-M4F objects of firmware/core, firmware/app and msgs/:
#  - prints text/data/bss per object and in total (arm-none-eabi-size);
#  - fails if any object references heap or stdio symbols;
#  - fails if any object defines mutable static storage (.data/.bss symbols: no mutable globals,
#    not even file-scope statics, docs/conventions.md "Blocks").
# Usage: tools/firmware_check.sh OBJ...
set -euo pipefail
[ $# -gt 0 ] || { echo "firmware-size: no firmware objects" >&2; exit 1; }
echo "Cortex-M4F (arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -Os):"
arm-none-eabi-size -t "$@"
forbidden='^(malloc|calloc|realloc|free|_malloc_r|_free_r|printf|fprintf|sprintf|snprintf|vprintf|vfprintf|vsnprintf|puts|fputs|putchar|fputc|fopen|fclose|fread|fwrite|fflush|fgets|scanf|sscanf|perror|_impure_ptr|stdin|stdout|stderr|abort|exit|time|clock)$'
bad=$(for o in "$@"; do arm-none-eabi-nm -u "$o" | awk '{print $2}' | grep -E "$forbidden" | sed "s|^|$o: |"; done || true)
if [ -n "$bad" ]; then echo "firmware-size: forbidden symbols referenced:"; echo "$bad"; exit 1; fi
mut=$(for o in "$@"; do arm-none-eabi-nm "$o" | awk '$2 ~ /^[BbDdCc]$/ {print $3}' | sed "s|^|$o: |"; done || true)
if [ -n "$mut" ]; then echo "firmware-size: mutable static storage found:"; echo "$mut"; exit 1; fi
echo "firmware-size: no heap, stdio or exit symbols referenced; no mutable static storage"
