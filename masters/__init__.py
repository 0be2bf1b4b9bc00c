"""stackcad master shapes: parametric mechanisms placed on a Stack (installed as ``stackcad.masters``)."""
