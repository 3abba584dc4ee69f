"""The results side: result files, metrics, reports, comparisons."""
