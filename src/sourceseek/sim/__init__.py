"""The simulator: the compiled closed loop, its runners, the Python entry, results and metrics."""
