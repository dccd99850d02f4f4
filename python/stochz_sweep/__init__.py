"""stochz sweep: what-if studies over the model's configuration on Dask (docs/SWEEPS.md)."""
