"""FMI 2.0 adapters of frictionfmu and their builds (docs/fmu.md, docs/native.md).

The slave modules (``frictioncontact2d``, ``modaloscillator2dof``) only adapt the library to
FMI and are shipped inside the FMUs; ``builder``, ``ssp``, ``dist`` and ``native.build`` make the
FMUs, from a source checkout or from the installed package.
"""
