"""A meshcat window that records the scene in memory and writes it as a self-contained HTML page.

:class:`RecordingWindow` stands in for meshcat's ``ViewerWindow`` (the object a
``meshcat.Visualizer`` sends its commands through): it keeps the scene tree the way meshcat's
server does (an object replaces the node's object and clears its properties, a transform
replaces the node's transform, ``delete`` drops a subtree), so a scene can be built without any
server process. :meth:`RecordingWindow.html` packs the recorded commands, in order, with the
meshcat viewer's JavaScript into one page that plays in any browser from a file.
"""

from __future__ import annotations

import base64
import html
import json
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from typing import Any

import umsgpack

from wbc.viz._meshcat import Visualizer

__all__ = ["RecordingWindow", "recording_visualizer", "script_json", "viewer_javascript"]


@dataclass
class _Node:
    object: bytes | None = None
    transform: bytes | None = None
    properties: dict[str, bytes] = field(default_factory=dict)
    children: dict[str, _Node] = field(default_factory=dict)


def script_json(value: Any) -> str:
    r"""``value`` as JSON that can stand inside an HTML ``<script>`` element.

    Every ``<`` is written ``\u003c`` (so no ``</script>`` or ``<!--`` can end or bend the
    element), and ``json.dumps`` writes every character outside ASCII (U+2028 and U+2029,
    line ends to JavaScript before ES2019) as an escape; the value read back is the same.
    """
    return json.dumps(value, ensure_ascii=True).replace("<", "\\u003c")


@lru_cache(maxsize=1)
def viewer_javascript() -> str:
    """The meshcat viewer's bundled JavaScript (``main.min.js`` of the meshcat package)."""
    dist = resources.files("meshcat") / "viewer" / "dist" / "main.min.js"
    return dist.read_text(encoding="utf-8")


class RecordingWindow:
    """Records meshcat commands as a scene tree plus animations (no server, no socket).

    Attributes:
        web_url: None (there is no server to visit).
    """

    web_url = None

    def __init__(self) -> None:
        self._root = _Node()
        self._animations: list[bytes] = []
        self._animation_json: dict[str, Any] | None = None

    # -- the ViewerWindow interface used by meshcat.Visualizer and Pinocchio -------------------
    def send(self, command: Any) -> None:
        """Record one meshcat command (``set_object``, ``set_transform``, ...)."""
        data = command.lower()
        kind = data["type"]
        packed = umsgpack.packb(data)
        if kind == "set_animation":
            self._animations = [packed]
            self._animation_json = None
            return
        path = [p for p in data["path"].split("/") if p]
        if kind == "delete":
            self._delete(path)
            return
        node = self._find(path)
        if kind == "set_object":
            node.object = packed
            node.properties = {}
        elif kind == "set_transform":
            node.transform = packed
        elif kind == "set_property":
            node.properties[data["property"]] = packed
        else:
            raise ValueError(f"meshcat command {kind!r} cannot be recorded")

    def set_animation_data(self, animations: list[dict[str, Any]], play: bool = True,
                           repetitions: int = 1) -> None:  # fmt: skip
        """Set the animation from already lowered data (embedded as JSON, fast for long runs).

        Args:
            animations: ``[{"path": ..., "clip": {"fps", "name", "tracks"}}]`` as meshcat lowers
                an ``Animation``.
            play: start playing when the page loads.
            repetitions: how many times it plays.
        """
        self._animations = []
        self._animation_json = {
            "type": "set_animation",
            "animations": animations,
            "options": {"play": bool(play), "repetitions": int(repetitions)},
        }

    def animation(self) -> dict[str, Any] | None:
        """The animation command as data (``set_animation``, meshcat's ``keys`` form), or None."""
        if self._animation_json is not None:
            cmd = dict(self._animation_json)
            cmd["animations"] = expand_tracks(cmd["animations"])
            return cmd
        if self._animations:
            return umsgpack.unpackb(self._animations[0])
        return None

    def get_image(self) -> None:
        """Not available: nothing renders a recording."""
        raise RuntimeError("a recorded scene has no browser to capture an image from")

    # -- the recorded scene ---------------------------------------------------------------------
    def _find(self, path: list[str]) -> _Node:
        node = self._root
        for name in path:
            node = node.children.setdefault(name, _Node())
        return node

    def _delete(self, path: list[str]) -> None:
        if not path:
            self._root = _Node()
            return
        parent = self._find(path[:-1])
        parent.children.pop(path[-1], None)

    def paths(self) -> list[str]:
        """Every path that holds an object, e.g. ``/meshcat/wbc/surface/slab``."""
        out: list[str] = []

        def walk(node: _Node, prefix: str) -> None:
            if node.object is not None:
                out.append(prefix or "/")
            for name, child in node.children.items():
                walk(child, f"{prefix}/{name}")

        walk(self._root, "")
        return out

    def commands(self) -> list[bytes]:
        """The msgpack-encoded commands that rebuild the scene, in a valid order."""
        out: list[bytes] = []

        def walk(node: _Node) -> None:
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties.values())
            if node.transform is not None:
                out.append(node.transform)
            for child in node.children.values():
                walk(child)

        walk(self._root)
        return out + self._animations

    def decoded(self) -> list[dict[str, Any]]:
        """The commands decoded (for inspection and tests)."""
        return [umsgpack.unpackb(c) for c in self.commands()]

    def html(self, title: str = "wbc replay", after_load_js: str = "") -> str:
        """A self-contained HTML page: the viewer's JavaScript and the recorded scene.

        Args:
            title: the page title (text, escaped here).
            after_load_js: JavaScript run once the scene is loaded (``viewer`` is defined).

        Returns:
            The page; once loaded, ``window.wbc_ready`` is true.
        """
        blobs = script_json([base64.b64encode(c).decode("ascii") for c in self.commands()])
        anim = script_json(self._animation_json)
        script_js = viewer_javascript().replace("</script", "<\\/script")
        return f"""<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{html.escape(title, quote=True)}</title>
<style>body {{margin: 0;}} #meshcat-pane {{width: 100vw; height: 100vh; overflow: hidden;}}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>{script_js}</script>
<script>{_EXPAND_JS}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  var blobs = {blobs};
  for (var i = 0; i < blobs.length; i++) {{
    var s = atob(blobs[i]);
    var bytes = new Uint8Array(s.length);
    for (var j = 0; j < s.length; j++) bytes[j] = s.charCodeAt(j);
    viewer.handle_command_bytearray(bytes);
  }}
  var animation = {anim};
  if (animation !== null) {{
    wbc_expand_tracks(animation.animations);
    viewer.handle_command(animation);
  }}
  {after_load_js}
  window.wbc_ready = true;
}})();
</script>
</body>
</html>
"""


def expand_tracks(animations: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Compact tracks (``times``, flat ``values``, ``stride``) to meshcat's ``keys`` form.

    A track's ``times`` may be ``{"times_of": [a, k]}``: the times of track ``k`` of animation
    ``a`` (an earlier one). The page does the same in JavaScript (:data:`_EXPAND_JS`) before
    loading the animation.
    """

    def times_of(tr: dict[str, Any]) -> list[float]:
        times = tr["times"]
        if isinstance(times, dict):
            a, k = times["times_of"]
            return animations[a]["clip"]["tracks"][k]["times"]
        return times

    out = []
    for anim in animations:
        tracks = []
        for tr in anim["clip"]["tracks"]:
            if "keys" in tr:
                tracks.append(tr)
                continue
            n, v, times = tr["stride"], tr["values"], times_of(tr)
            values = [v[i * n : (i + 1) * n] for i in range(len(times))] if n else v
            keys = [{"time": t, "value": x} for t, x in zip(times, values, strict=True)]
            tracks.append({"name": tr["name"], "type": tr["type"], "keys": keys})
        out.append({"path": anim["path"], "clip": {**anim["clip"], "tracks": tracks}})
    return out


_EXPAND_JS = """
function wbc_expand_tracks(animations) {
  const timesOf = (tr) => (tr.times !== undefined && tr.times.times_of !== undefined)
    ? animations[tr.times.times_of[0]].clip.tracks[tr.times.times_of[1]].times : tr.times;
  const resolved = animations.map((a) => a.clip.tracks.map(timesOf));
  animations.forEach((a, ai) => a.clip.tracks.forEach((tr, ti) => {
    if (tr.keys !== undefined) return;
    const keys = [], n = tr.stride, times = resolved[ai][ti];
    for (let i = 0; i < times.length; i++) {
      const value = n ? tr.values.slice(i * n, (i + 1) * n) : tr.values[i];
      keys.push({time: times[i], value: value});
    }
    tr.keys = keys;
    delete tr.times; delete tr.values; delete tr.stride;
  }));
}
"""


def recording_visualizer() -> tuple[Visualizer, RecordingWindow]:
    """A ``meshcat.Visualizer`` that records into a new :class:`RecordingWindow`."""
    window = RecordingWindow()
    return Visualizer(window=window), window
