"""Monte Carlo sweeps: many seeded runs over parameter ranges and injected faults, each verified."""
