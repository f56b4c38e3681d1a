#!/bin/sh
# The PEGASUS search's wall time and evaluations/s with 1 and 2 MPI ranks (1 thread each), on
# the full 20x20 setting of Table 1 (1000 scenarios, H = 40) unless arguments are given:
#   bench/peg/search_bench.sh build/runtime/fms/fms [EVALS] [GRID]
fms="${1:-build/runtime/fms/fms}"; evals="${2:-40}"; grid="${3:-20}"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl=self,vader \
       OMPI_MCA_oob_tcp_if_include=lo OMPI_MCA_btl_vader_single_copy_mechanism=none
out="${TMPDIR:-/tmp}/fms_search_bench_$$.json"; trap 'rm -f "$out"' EXIT
for np in 1 2; do
  json=$(mpirun -np $np --oversubscribe "$fms" peg search --grid "$grid" --samples 1000 --horizon 40 \
         --max-evals "$evals" --out "$out" --json 2>/dev/null) || { echo "search failed on $np rank(s)"; exit 1; }
  echo "$json" | python3 -c "import json,sys; d=json.load(sys.stdin); print('ranks %d: %d evals in %.1f s, %.2f evals/s, value %.4f' % (d['ranks'], d['evals'], d['seconds'], d['evals']/d['seconds'], d['value']))"
done
