"""The workflows layer: many solves — load continuation, resumable sweeps, side-by-side comparisons."""
