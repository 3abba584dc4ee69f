"""The SCARA plant in C and the tooling that packages it as an FMU."""
