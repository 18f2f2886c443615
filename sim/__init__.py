"""The simulated PR2 (PyBullet): objects built from their stored properties, the
carry/place/stack/insert primitives as real arm motions, and streams that the perception
pipeline of :mod:`learning.perception` turns into outcomes.

Nothing here knows HTTP or the database; nothing here reads an affordance label.
"""

from sim.quiet import quiet

with quiet():
    import pybullet  # noqa: F401  (prints its build time from C when first imported)
