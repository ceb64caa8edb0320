"""Identification: fitting design parameters to a measured frequency sweep.

The paper (§VIII) expects experiments to identify "model parameters which are
difficult to predict from simple measurements, such as the damping factor ν and the
radius of gyration k". :func:`fit` does that by nonlinear least squares
(``scipy.optimize.least_squares``), the model's response at each measured frequency
computed by the Rust core (:func:`vbf.frequency_response`).

A sweep holds a column ``frequency_hz`` (Hz, > 0) and any of

- ``theta_amplitude``: |θz|, the amplitude of the bowl's rotation about its axis, rad;
- ``z_amplitude``: |z|, the amplitude of its axial motion, m;
- ``track_amplitude``: the semi-major axis of the track ellipse at the track radius, m;
- ``phase_difference``: φ2 − φ1, the phase of z minus that of θz, rad;

each optionally with a standard deviation column ``<column>_std`` (same units).

Residuals: (model − data)/std where the std is given; otherwise log(model/data) for
amplitudes (the relative error, to first order) and the error in radians for the
phase (wrapped to (−π, π]), all with one common, unknown noise level estimated from
the residuals.
Positive parameters (those whose negative the design rejects) are fitted in log space.

Note: ``vbf.fit`` is this module's function; import the module's other names with
``from vbf.fit import ...``.
"""

from ._data import DATA_COLUMNS, Sweep, load_sweep, model_columns, save_sweep, synthesize_sweep
from ._fit import DEFAULT_PARAMETERS, fit
from ._result import FitResult

__all__ = ["DATA_COLUMNS", "FitResult", "Sweep", "fit", "load_sweep", "save_sweep", "synthesize_sweep"]
