"""The module options every kernel module of mps-warp is built with: `wp.set_module_options(MODULE_OPTIONS)` at
the top of each.

- enable_backward = False: no adjoint kernels (nothing here is differentiated), so a module compiles in less time.
- optimization_level = 3: the CPU build at -O3 as the CUDA build already is (Warp's CPU default is -O2). Without
  fast-math the compiler keeps IEEE arithmetic and the order of every floating-point operation, so the results are
  the same bit for bit as at -O2 (tests/test_golden.py holds the states); bench/NOTES.md gives what it buys.
"""

MODULE_OPTIONS = {"enable_backward": False, "optimization_level": 3}

