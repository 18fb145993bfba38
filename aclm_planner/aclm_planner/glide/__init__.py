"""Engine-out glide performance.

Modules: ``aircraft`` (airframe parameter sets from YAML: polar, speeds, turn radius),
``base`` (what every glide model shares: ``Wind``, the wind triangle, errors, the common
interface ``GlideBase``), ``energy`` (the height a speed change spends or gives back:
kinetic energy, polar-corrected), ``model`` (``GlideModel``: glide angles from the polar and the
wind triangle), ``reference`` (``ReferenceGlideTables``: the authors' tables with their
interpolation), ``tables`` (per-course scalar tables of a glide model, for the kernels).
"""
