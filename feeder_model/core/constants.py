"""Physical constants shared by every module (one source each)."""

#: Standard gravity g_n (m/s^2), CGPM 1901 / ISO 80000-3: the only value of g in the package.
STANDARD_GRAVITY = 9.80665
