"""The model layer: the energy's symbols and terms, the medium, the validated parameters.

Nothing here knows of any method; everything above imports from here.
"""
from .energy import (BENDING, COUPLING, FOUNDATION, NONLINEARITY, PARAMETER_SYMBOLS, SHORTENING,
                     SHORTENING_GEOMETRIC, WORK_COEFFICIENT, eps, eta, model_terms, phi, shortening_density, u, u_x,
                     u_xx, us, v, x)
from .medium import (MEDIA, Medium, StrainLimitError, effective_eta, medium_parameters, parse, parse_medium,
                     remove_abs_near_zero)
from .params import MAX_GRID_POINTS, Params, check_grid, check_number, check_points_per_wavelength, check_tol
from .problem import Problem
from .scene import FAR_ENDS, Scene

__all__ = ["BENDING", "COUPLING", "FOUNDATION", "NONLINEARITY", "PARAMETER_SYMBOLS", "SHORTENING",
           "SHORTENING_GEOMETRIC", "WORK_COEFFICIENT", "eps", "eta", "model_terms", "phi", "shortening_density",
           "u", "u_x", "u_xx", "us", "v", "x", "MEDIA", "Medium", "StrainLimitError", "effective_eta",
           "medium_parameters", "parse", "parse_medium", "remove_abs_near_zero", "Params", "check_number", "check_grid",
           "check_points_per_wavelength",
           "MAX_GRID_POINTS",
           "check_tol", "Scene", "FAR_ENDS", "Problem"]
