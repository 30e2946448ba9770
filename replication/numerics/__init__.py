"""Numerics behind every level: Newton's method, exact arithmetic, certificates and SDP plumbing.

* :mod:`.newton`: Newton's method on the coupled Riccati equations, continuation in gamma.
* :mod:`.exact`: exact rational matrices (python-flint) for checking certificates.
* :mod:`.certificates`: upper (Eq. (4)) and lower (Farkas) certificates, their SDPs and exact checks.
"""
