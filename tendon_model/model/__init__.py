"""The numerical engine: pure array functions of a gripper value, with no files, optimiser or plot.

Lowest first (a module imports only those above it in this list):

- ``checks``: argument checks of arrays and angles, applied once at the public boundary;
  ``contact``: the one rule of "in contact" / "touched"; ``printing``: numbers as printed;
- ``route``: pins and pulleys as data; ``friction``: Eqs. 9-11; ``kernels``: the numba kernels;
- ``geometry``: frames (Eqs. 1-3), tangents, centres, wrap angles (Eq. 8), contact, the taut path;
- ``gripper_schema``: a gripper's dict form read and checked; ``gripper``: the immutable value;
- ``limits``: physical limits of design values; ``plan``: a gripper compiled into flat arrays;
- ``evaluation``: :func:`evaluate` on the compiled kernel; ``mechanics``: length, moment arms,
  torques and loads on the compiled kernel (the one engine); ``path``: the drawn tendon path;
- ``stroke``: whole-stroke metrics; ``mechanics_stroke``: the mechanics over the stroke; ``cost``: Eq. 12.

Problems as data and uncertainty are :mod:`tendon_model.analysis`; design review is :mod:`tendon_model.review`.
"""
