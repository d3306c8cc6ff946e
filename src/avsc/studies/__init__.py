"""Many runs: batches over processes (:mod:`.batch`), controller comparisons, sweeps and stability maps."""
