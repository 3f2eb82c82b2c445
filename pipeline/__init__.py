"""Image → spot → centroid → normal → α/γ (issue "Sensor effects and the image pipeline").

The pixel → normal → α/γ end of the chain already lives in :mod:`optics.forward` and
:mod:`optics.solvers`; the image stages join it here.
"""
