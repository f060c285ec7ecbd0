"""Visualisation: meshcat scenes (live or exported as static HTML), the headless
browser check, and matplotlib figures. Every heavy import is late."""

__all__ = ["GraspScene", "Recorder", "make_recorder", "offline_visualizer"]


def __getattr__(name):
    if name == "GraspScene":
        from .scene import GraspScene

        return GraspScene
    if name in ("Recorder", "make_recorder"):
        from . import recorder

        return getattr(recorder, name)
    if name == "offline_visualizer":
        from .offline import offline_visualizer

        return offline_visualizer
    raise AttributeError(name)
