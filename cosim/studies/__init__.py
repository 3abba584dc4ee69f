"""Many runs: sweeps (local or Dask), their executor and reports, tuning studies."""
