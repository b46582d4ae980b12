"""The mechanism model: geometry, inverse and direct kinematics, det B / det K and aspects.

docs/model.md, sections 1-5 and 10. Nothing here knows of grids or stores. Names load on
first use (:mod:`sgpgrid._lazy`); the errors of the model are in :mod:`sgpgrid.errors`.
"""

from sgpgrid._lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "Mechanism": "sgpgrid.model.mechanism",
        "MotionCertificate": "sgpgrid.model.certify",
        "MotionCertificates": "sgpgrid.model.certify",
        "certify_motion": "sgpgrid.model.certify",
        "certify_motions": "sgpgrid.model.certify",
        "margin": "sgpgrid.model.certify",
        "margin_bounds": "sgpgrid.model.certify",
        "Octahedral": "sgpgrid.model.octahedral",
    },
)
