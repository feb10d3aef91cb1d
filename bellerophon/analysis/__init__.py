"""Campaign metrics, pure functions of runs tables and arrays: :mod:`.dispersion` (covariance
ellipses, Gaussian coverage, empirical regions, which to read), :mod:`.sensitivity`,
:mod:`.failures` (worst runs, failure modes), :mod:`.bands` (percentile bands in time) and
:mod:`.footprints` (impact footprints, CEP). Nothing here draws or writes files."""
