"""FMU export: FMI 3.0 model exchange (CasADi), FMI 2.0 co-simulation (own C wrapper), SSP."""
