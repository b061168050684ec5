#!/usr/bin/env bash
# One prepared GPU check (issue 13): the kernel tests on CUDA, then the sweep benchmark on CUDA,
# in one call. Run from the repository root on a machine with an NVIDIA GPU:
#
#     bash benchmarks/gpu_check.sh [OUT_DIR]
#
# Writes OUT_DIR/kernel_tests_cuda.txt, OUT_DIR/bench_sweep_cuda.md and OUT_DIR/nvidia-smi.txt.
# The kernel tests skip (never fall back to the CPU) where CUDA is missing (tests/conftest.py),
# so a run without a GPU says so instead of measuring the CPU. The target: 1000
# designs x 5k nodes x 5 Mc in at most 10 s on one H100 (the B = 1000 row, chunked to the
# memory budget given by --memory-mb; an H100 has ~78 GiB).
set -euo pipefail
out="${1:-${OUT:-gpu_check_out}}"
mkdir -p "$out"
py="${PYTHON:-.venv/bin/python}"
if [ ! -x "$py" ]; then
    python3.11 -m venv .venv && .venv/bin/pip install -q -e '.[test]'
    py=.venv/bin/python
fi
nvidia-smi > "$out/nvidia-smi.txt" 2>&1 || echo "nvidia-smi not found" > "$out/nvidia-smi.txt"
# the kernel tests, FE excepted (its sparse factorisation is SciPy's, on the CPU either way)
"$py" -m pytest -q -p no:cacheprovider --arch=cuda tests/kernels --ignore=tests/kernels/fe \
    2>&1 | tee "$out/kernel_tests_cuda.txt" | tail -5
"$py" benchmarks/bench_sweep.py --arch cuda --sizes 1,10,100,1000 --alone 10 \
    --memory-mb 60000 > "$out/bench_sweep_cuda.md"
cat "$out/bench_sweep_cuda.md"
