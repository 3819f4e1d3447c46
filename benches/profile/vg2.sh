#!/bin/bash
export MESA_SHADER_CACHE_DIR=/tmp/perf/mesa-cache-vg
run() { local name=$1; shift; local out=/tmp/perf/vg/$name
  valgrind --tool=callgrind --smc-check=all-non-file --callgrind-out-file=$out.cg ./pathlab render -q "$@" > $out.log 2>&1
  echo "$name $(grep -o 'refs: *[0-9,]*' $out.log | tr -d ', ' | cut -d: -f2)" >> /tmp/perf/vg/results.txt; }
mkdir -p /tmp/perf/vg
for a in "d8 8 --no-rr" "d8 24 --no-rr" "d1 8 --no-rr" "d1 24 --no-rr" "d8rr 24 " ; do set -- $a
  run cornell_$1_s$2 --width 32 --height 32 --spp $2 --max-depth ${1:1:1} $3 -o /tmp/perf/vg/x.png
done
echo DONE >> /tmp/perf/vg/results.txt
