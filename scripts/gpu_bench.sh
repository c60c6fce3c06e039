#!/usr/bin/env bash
# The Atari throughput check on a GPU machine (issue 13): sets up, checks that CUDA is seen,
# runs the CUDA-vs-CPU test, then times dqn, div-dqn-dis, a2c and div-a2c-pro at fp32 and bf16
# on the GPU, one JSON object per row (SB3 is timed on the CPU only, so it is left out).
# Usage: bash scripts/gpu_bench.sh [extra divrepro bench atari flags]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/python.sh
"$PY" -c "import torch, sys; ok = torch.cuda.is_available(); print('cuda:', ok, torch.cuda.get_device_name() if ok else ''); sys.exit(0 if ok else 1)"
"$PY" -m pytest tests/core/test_device.py -p no:cacheprovider
"$(dirname "$PY")/divrepro" bench atari --device cuda --precision fp32 --precision bf16 \
  --no-sb3 --json "$@"
