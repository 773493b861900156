#!/usr/bin/env bash
# The GPU check of issue 3, as one script: backend, physics tests, f32/f64 agreement,
# throughput at 300^2, 2048^2 and 4096^2.  Run it on a machine with an NVIDIA GPU:
#
#     bash benchmarks/gpu_check.sh [ARCH] [OUTDIR]        # ARCH: cuda (default), vulkan, gpu
#
# It needs taichi_film importable (pip install -e ".[test]", or PYTHONPATH to the
# wheels where the machine has no network).  Everything it prints also goes to
# OUTDIR/gpu_check.log, and the benchmark's JSON to OUTDIR/throughput_<ARCH>.json.
# Nothing else in the package depends on a GPU; CI never runs this.
set -uo pipefail
cd "$(dirname "$0")/.."
arch=${1:-cuda}
out=${2:-benchmarks/results}
mkdir -p "$out"
export PYTHONUNBUFFERED=1 PYTHONPATH="$PWD${PYTHONPATH:+:$PYTHONPATH}"
{
  echo "== machine"; nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv 2>&1 || true
  python3 -c "import taichi_film as tf; print(tf.init(arch='$arch', precision='f64'))" || exit 2
  echo "== physics tests on $arch (forces vs finite differences, closed forms, energy never rises)"
  TAICHI_FILM_TEST_ARCH=$arch timeout 300 python3 -m pytest -q -p no:cacheprovider \
      tests/test_forces.py tests/test_elastic.py tests/test_integrators.py tests/test_dynamics.py \
      -k "not thread_count"
  echo "== f32 against f64 on a delamination run (tolerance 2 %)"
  timeout 120 python3 benchmarks/precision_check.py --arch "$arch" --steps 3000
  echo "== throughput"
  timeout 240 python3 benchmarks/throughput.py --arch "$arch" --sizes 300 2048 4096 --no-peers \
      --seconds 3 --json "$out/throughput_$arch.json"
} 2>&1 | tee "$out/gpu_check.log"
