"""The workflows layer: many solves — the warm-started loop, resumable sweeps, side-by-side comparisons, every
equilibrium of a point, branches through folds."""
