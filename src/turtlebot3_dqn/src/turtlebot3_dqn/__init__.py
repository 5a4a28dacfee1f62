"""The Python 3 / PyTorch port of ROBOTIS turtlebot3_dqn (layers: tasks, envs, learning, runs, ros; docs/design.md).

Numerical reproducibility across machines: torch picks its CPU kernels by the CPU's instruction set (ATen: AVX-512,
AVX2 or the portable `default`), and so does MKL for matrix products; the two paths sum in other orders, so a
training on an AVX-512 machine and one on an AVX2 machine part in the fourth digit of max_q after ten episodes.
Both are pinned to their AVX2 paths here, before torch computes anything (both are read at the first kernel call,
not at import): ATEN_CPU_CAPABILITY=avx2 and MKL_CBWR=AVX2. With them a training is re-made byte for byte on any
x86-64 machine with AVX2 (every Intel CPU since 2013, every AMD one since 2015; docs/models.md). The portable
paths (`default`, `COMPATIBLE`) would cover older CPUs too, at 2-3x the cost of the fast path's update and 1.5x
the default one's (docs/design.md). A value the user set is kept; every entry point imports this package before its
first tensor operation.
"""
import os

os.environ.setdefault("ATEN_CPU_CAPABILITY", "avx2")
os.environ.setdefault("MKL_CBWR", "AVX2")
