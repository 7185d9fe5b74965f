"""Studies of many runs: batches (here or on a Dask cluster), compare, suites, tuning, sweeps."""
