"""The numba kernels the controller's C library replaced, kept only to measure the C against them
(``benchmarks/c_against_numba.py``; needs ``pip install numba``). Nothing in the product imports them."""
