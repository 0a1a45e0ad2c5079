"""The linear 3-DOF model's core: parameters, matrices (eq. 12, 18), the modal basis, outputs.

Imports nothing else of the package (checked by the import-linter contract in the tests).
"""
