"""Where runs compute: the local pool of worker processes, one worker, a Dask cluster, sweeps over settings."""
