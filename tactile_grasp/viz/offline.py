"""A meshcat window that needs no server: it records the scene in-process.

``meshcat.Visualizer(window=OfflineWindow())`` accepts every meshcat command
(``set_object``, ``set_transform``, ``set_property``, ``set_animation``, ``delete``)
and keeps the scene tree exactly as meshcat's own zmq server does, so
:meth:`OfflineWindow.static_html` writes the same self-contained page that
``Visualizer.static_html()`` would — the viewer's JavaScript inlined and the scene as
base64 msgpack commands — without starting a server process or opening a port.
Headless runs and CI use this; ``--meshcat`` uses a live server instead.
"""

from __future__ import annotations

import base64
import os

__all__ = ["OfflineWindow", "offline_visualizer"]

_COMMANDS = ("set_transform", "set_object", "delete", "set_property", "set_animation")


def _viewer_js() -> str:
    import meshcat

    path = os.path.join(os.path.dirname(meshcat.__file__), "viewer", "dist", "main.min.js")
    with open(path, encoding="utf-8") as f:
        return f.read()


def _command_js(data: bytes) -> str:
    # decoded synchronously, in order (meshcat's own export uses async fetch() calls,
    # which a headless screenshot can outrun)
    b64 = base64.b64encode(data).decode("ascii")
    return f'_cmd("{b64}");\n'


class OfflineWindow:
    """Stands in for ``meshcat.visualizer.ViewerWindow``; no zmq, no server."""

    web_url = None
    server_proc = None

    def __init__(self) -> None:
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()
        self.n_commands = 0

    # --- the ViewerWindow interface used by meshcat.Visualizer -----------------
    def send(self, command) -> None:
        import umsgpack
        from meshcat.servers.tree import SceneTree, find_node

        data = command.lower()
        kind = data["type"]
        if kind not in _COMMANDS:  # capture_image etc. need a browser
            raise NotImplementedError(f"offline meshcat window cannot '{kind}'")
        path = [p for p in data["path"].split("/") if p]
        blob = umsgpack.packb(data)
        self.n_commands += 1
        if kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()
            return
        node = find_node(self.tree, path)
        if kind == "set_object":
            node.object = blob
            node.properties = []
        elif kind == "set_transform":
            node.transform = blob
        elif kind == "set_property":
            node.properties.append(blob)
        elif kind == "set_animation":
            node.animation = blob

    def get_scene(self) -> str:
        return self.static_html()

    def open(self):  # pragma: no cover - nothing to open
        return self

    def wait(self) -> str:
        return "ok"

    def close(self) -> None:
        pass

    # --- what we add ------------------------------------------------------------
    def paths(self) -> list[str]:
        """All scene paths that hold an object (e.g. ``/tactile_grasp/hand/...``)."""
        out: list[str] = []

        def rec(node, prefix):
            if node.object is not None:
                out.append(prefix or "/")
            for k, v in node.items():
                rec(v, f"{prefix}/{k}")

        rec(self.tree, "")
        return out

    def static_html(self, title: str = "tactile_grasp") -> str:
        """The whole scene (and its animation) as one self-contained HTML page."""
        from meshcat.servers.tree import walk

        cmds = []
        for node in walk(self.tree):
            if node.object is not None:
                cmds.append(_command_js(node.object))
            cmds.extend(_command_js(p) for p in node.properties)
            if node.transform is not None:
                cmds.append(_command_js(node.transform))
            if node.animation is not None:
                cmds.append(_command_js(node.animation))
        return (
            "<!DOCTYPE html>\n<html><head><meta charset=utf-8>"
            f"<title>{title}</title>"
            "<style>body{margin:0}#meshcat-pane{width:100vw;height:100vh;overflow:hidden}</style>"
            '</head><body><div id="meshcat-pane"></div>\n<script>\n'
            + _viewer_js()
            + "\n</script>\n<script>\n"
            'var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));\n'
            "function _cmd(b){var s=atob(b),a=new Uint8Array(s.length);"
            "for(var i=0;i<s.length;i++)a[i]=s.charCodeAt(i);"
            "viewer.handle_command_bytearray(a);}\n" + "".join(cmds) + "</script></body></html>\n"
        )


def offline_visualizer():
    """A ``meshcat.Visualizer`` bound to a fresh :class:`OfflineWindow`."""
    import meshcat

    return meshcat.Visualizer(window=OfflineWindow())
