"""The full numerics: the discretised energy of the whole rod, minimised.

- :mod:`.discretisation`: the grid, the kernels lambdified from the model, energy, exact gradient and
  the banded augmented Newton system;
- :mod:`.minimise`: the globalised Newton minimiser and the paper's CG / L-BFGS baselines;
- :mod:`.stability`: the smallest Hessian eigenvalue, the O(N) positive-definiteness certificate, the onset;
- :mod:`.scene`: domain length and grid from the expected decay length; starts and grid transfer;
- :mod:`.solve`: the pipeline of one solve, and the registration of "newton", "cg" and "lbfgs".
"""
