"""Meshcat scene of a grasp: hand meshes, object, tactile heat maps, force arrows,
friction cones and the true and estimated centre of gravity.

Scene tree (all poses in the hand base frame, which is the scene's world)::

    /tactile_grasp/hand/...            Pinocchio MeshcatVisualizer (visual meshes)
    /tactile_grasp/object              the catalogue object's mesh
    /tactile_grasp/pads/<pad>/taxels/<r>_<c>   one bar per taxel: height ∝ normal force
    /tactile_grasp/forces/<pad>        contact force arrow (length ∝ |f|)
    /tactile_grasp/cones/<pad>         friction cone (half-angle atan μ) about the normal
    /tactile_grasp/cog/true, /tactile_grasp/cog/estimate

:meth:`GraspScene.update` draws one state on a live viewer or on one frame of a
``meshcat.animation.Animation`` (``anim.at_frame(viewer, i)``), so a whole closed-loop
run can be exported as a static HTML animation.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..sensor import get_pad

__all__ = ["GraspScene", "ROOT", "FORCE_SCALE", "TAXEL_SCALE"]

ROOT = "tactile_grasp"
FORCE_SCALE = 0.01  # [m] arrow length per N of contact force
TAXEL_SCALE = 0.004  # [m] bar height at a taxel's full-scale normal force
_OBJECT_COLOUR = 0xE8731A  # orange: the browser test looks for it
_BAR_H0 = 1e-3  # [m] unit bar height (scaled per frame)


def _rotation_y_to(v: np.ndarray) -> np.ndarray:
    """A rotation whose y axis is the unit vector ``v`` (meshcat cylinders lie on y)."""
    y = v / np.linalg.norm(v)
    a = np.array([1.0, 0.0, 0.0]) if abs(y[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(y, a)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    return np.column_stack([x, y, z])


def _tf(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def _heat(value: float) -> int:
    """Hex colour of a 0..1 value on a black-red-yellow-white ramp."""
    v = float(np.clip(value, 0.0, 1.0))
    r = min(1.0, 3 * v)
    g = min(1.0, max(0.0, 3 * v - 1))
    b = min(1.0, max(0.0, 3 * v - 2))
    return (int(255 * r) << 16) | (int(255 * g) << 8) | int(255 * b)


class GraspScene:
    """Builds the scene once; :meth:`update` moves it.

    Args:
        viewer: a ``meshcat.Visualizer`` (live, or on an
            :class:`~tactile_grasp.viz.offline.OfflineWindow`).
        hand: a :class:`tactile_grasp.hand.Hand`.
        obj: a catalogue object (or None).
        mu: friction coefficient for the drawn cones (default: the object's).
        taxels: draw the per-taxel heat-map bars.
    """

    def __init__(self, viewer, hand, obj=None, *, mu: float | None = None, taxels: bool = True):
        import meshcat.geometry as g
        import pinocchio as pin
        from pinocchio.visualize import MeshcatVisualizer

        self.viewer = viewer
        self.hand = hand
        self.obj = obj
        self.mu = float(mu if mu is not None else (obj.material.mu if obj is not None else 0.5))
        root = viewer[ROOT]
        visual = pin.buildGeomFromUrdf(
            hand.model,
            str(hand.urdf_path),
            pin.GeometryType.VISUAL,
            package_dirs=[str(p) for p in hand.package_dirs],
        )
        self._pin_viz = MeshcatVisualizer(hand.model, pin.GeometryModel(), visual)
        self._pin_viz.initViewer(viewer=viewer)
        self._pin_viz.loadViewerModel(rootNodeName=f"{ROOT}/hand")
        if obj is not None:
            from .meshes import shape_mesh

            v, f = shape_mesh(obj.shape)
            root["object"].set_object(
                g.TriangularMeshGeometry(v, f),
                g.MeshLambertMaterial(color=_OBJECT_COLOUR, reflectivity=0.3),
            )
        self._pads = {}
        self._shown: dict[tuple, bool] = {}  # live visibility of arrows and markers
        for mount in hand.pads:
            pad = get_pad(mount.preset)
            self._pads[mount.name] = pad
            if taxels:
                w = 0.85 * pad.pitch
                node = root["pads"][mount.name]["taxels"]
                xy = pad.taxel_centers() if hasattr(pad, "taxel_centers") else None
                for r in range(pad.rows):
                    for c in range(pad.cols):
                        if xy is not None:
                            px, py = xy[r, c]
                        else:
                            px = (c - (pad.cols - 1) / 2) * pad.pitch
                            py = (r - (pad.rows - 1) / 2) * pad.pitch
                        n = node[f"{r}_{c}"]
                        n.set_object(g.Box([w, w, _BAR_H0]), g.MeshLambertMaterial(color=0x202020))
                        n.set_transform(_tf(np.eye(3), np.array([px, py, 0.0])))
            root["forces"][mount.name].set_object(
                g.Cylinder(1.0, 0.0008), g.MeshLambertMaterial(color=0x1F77B4)
            )
            # hidden until a force is drawn: the unit cylinder is 1 m long at the origin
            root["forces"][mount.name].set_property("visible", False)
            self._shown[("forces", mount.name)] = False
            h = 0.012
            root["cones"][mount.name].set_object(
                g.Cylinder(h, radiusTop=self.mu * h, radiusBottom=0.0),
                g.MeshLambertMaterial(color=0x2CA02C, opacity=0.25, transparent=True),
            )
        root["cog"]["true"].set_object(g.Sphere(0.0025), g.MeshLambertMaterial(color=0x00AA00))
        root["cog"]["estimate"].set_object(g.Sphere(0.002), g.MeshLambertMaterial(color=0xCC00CC))
        for key in ("true", "estimate"):  # hidden until placed (not at the hand's origin)
            root["cog"][key].set_property("visible", False)
            self._shown[("cog", key)] = False
        self._camera()

    def _camera(self) -> None:
        self.viewer["/Grid"].set_property("visible", False)
        self._focused = False

    def focus(self, point, distance: float = 0.25) -> None:
        """Aim the default camera at ``point`` [m] from ``distance`` [m] away."""
        self.viewer["/Cameras/default"].set_transform(_tf(np.eye(3), np.asarray(point, float)))
        d = distance / np.sqrt(0.5**2 + 0.4**2 + 0.75**2)
        # three.js camera coordinates under "rotated": y is up
        self.viewer["/Cameras/default/rotated/<object>"].set_property(
            "position", [0.5 * d, 0.4 * d, 0.75 * d]
        )
        self._focused = True

    def paths(self) -> list[str]:
        """Paths of the scene nodes (offline windows only)."""
        win = getattr(self.viewer, "window", None)
        return win.paths() if hasattr(win, "paths") else []

    def update(
        self,
        q: np.ndarray,
        transform_object_to_hand: np.ndarray | None = None,
        frames: Mapping | None = None,
        contact_forces: Mapping | None = None,
        cog_true_in_hand: np.ndarray | None = None,
        cog_est_in_hand: np.ndarray | None = None,
        target=None,
        colours: bool = True,
    ) -> None:
        """Draw one state.

        Args:
            q: hand configuration.
            transform_object_to_hand: object pose in the hand base frame (4×4).
            frames: ``{pad: TactileFrame}``; bar heights ∝ normal force / full scale.
            contact_forces: ``{pad: (3,)}`` force the pad applies to the object [N],
                hand frame, drawn at the pad centre.
            cog_true_in_hand, cog_est_in_hand: centre-of-gravity markers [m].
            target: where to draw: None for the viewer itself, or an animation frame
                (``anim.at_frame(viewer, i)``) — then only transforms and scales change.
            colours: recolour the heat map (live viewer only).
        """
        tgt = self.viewer if target is None else target
        live = target is None
        root = tgt[ROOT]
        q = np.asarray(q, float)
        viz = self._pin_viz
        saved = viz.viewer
        viz.viewer = tgt
        try:
            viz.display(q)
        finally:
            viz.viewer = saved
        poses = self.hand.pad_poses(q)
        if not self._focused and live:
            self.focus(np.mean([p.position for p in poses.values()], axis=0))
        if transform_object_to_hand is not None:
            root["object"].set_transform(np.asarray(transform_object_to_hand, float))
        for name, pose in poses.items():
            node = root["pads"][name]
            node.set_transform(pose.transform)
            frame = None if frames is None else frames.get(name)
            pad = self._pads[name]
            if frame is not None:
                fn = np.nan_to_num(np.asarray(frame.forces)[..., 2], nan=0.0)
                rel = (
                    np.clip(fn / pad.normal_range, 0.0, 1.0)
                    if hasattr(pad, "normal_range")
                    else fn / max(fn.max(), 1e-9)
                )
                taxels = node["taxels"]
                for r in range(pad.rows):
                    for c in range(pad.cols):
                        s = max(rel[r, c] * TAXEL_SCALE / _BAR_H0, 1e-3)
                        t = taxels[f"{r}_{c}"]
                        if live:
                            xy = np.array(
                                [
                                    (c - (pad.cols - 1) / 2) * pad.pitch,
                                    (r - (pad.rows - 1) / 2) * pad.pitch,
                                ]
                            )
                            T = _tf(np.diag([1.0, 1.0, s]), np.array([*xy, 0.5 * s * _BAR_H0]))
                            t.set_transform(T)
                            if colours:
                                t.set_property("color", _rgba(_heat(rel[r, c])))
                        else:
                            t.set_property("scale", "vector3", [1.0, 1.0, s])
            f = None if contact_forces is None else contact_forces.get(name)
            shown = f is not None and bool(np.linalg.norm(f) > 1e-9)
            self._show(root["forces"][name], ("forces", name), shown, live)
            if shown:
                f = np.asarray(f, float)
                L = np.linalg.norm(f) * FORCE_SCALE
                R = _rotation_y_to(f)
                p = pose.position + R[:, 1] * 0.5 * L
                if live:
                    root["forces"][name].set_transform(_tf(R @ np.diag([1.0, L, 1.0]), p))
                else:
                    root["forces"][name].set_transform(_tf(R, p))
                    root["forces"][name].set_property("scale", "vector3", [1.0, L, 1.0])
            # cone: apex at the pad centre, opening along the pad's outward normal
            Rn = _rotation_y_to(pose.normal)
            root["cones"][name].set_transform(_tf(Rn, pose.position + Rn[:, 1] * 0.006))
        for key, p in (("true", cog_true_in_hand), ("estimate", cog_est_in_hand)):
            self._show(root["cog"][key], ("cog", key), p is not None, live)
            if p is not None:
                root["cog"][key].set_transform(_tf(np.eye(3), np.asarray(p, float)))

    def _show(self, node, key: tuple, visible: bool, live: bool) -> None:
        """Show or hide a scene node: on the viewer itself (sent when it changes), or on
        one animation frame (a boolean track), so that a pad without a contact force,
        or a state without a COG, draws no arrow or marker rather than the last one
        (or the unplaced one: a force cylinder 1 m long, a marker at the origin)."""
        if not live:
            node.set_property("visible", "boolean", visible)
        elif self._shown.get(key) is not visible:
            node.set_property("visible", visible)
            self._shown[key] = visible


def _rgba(colour: int) -> list[float]:
    return [((colour >> 16) & 255) / 255, ((colour >> 8) & 255) / 255, (colour & 255) / 255, 1.0]
