"""The FMU side: the plant through FMI, units, pre-flight checks, isolation of untrusted FMUs."""
