"""FMI 2.0 adapters of frictionfmu and their builds (docs/fmu.md, docs/native.md).

The slave modules (``frictioncontact2d``, ``frictioncontact3d``, ``modaloscillator2dof``,
``modaloscillator3d``, on the bases ``contact_slave``, ``modal_slave`` and ``fmi_common``) only
adapt the library to FMI and are shipped inside the FMUs; ``builder``, ``ssp``, ``dist`` and
``native.build`` make the FMUs, from a source checkout or from the installed package.
"""
