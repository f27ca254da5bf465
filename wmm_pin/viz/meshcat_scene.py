"""The recorded Meshcat scene and the self-contained HTML page that replays it.

:class:`SceneRecorder` stands in for a meshcat window: it keeps the scene tree as the Meshcat
server does (and can forward every command to a live server); :func:`write_html` writes the
page: meshcat's viewer script and the scene as a gzip-compressed, base64-encoded stream of
records (msgpack commands, JSON commands pointing into a table of blobs that holds each large
value, such as a mesh file, once), which the page inflates with the browser's
``DecompressionStream``. The animation clip holds poses only (float32 arrays). meshcat's
"Animations" panel has play, pause, reset, a time slider and the playback speed.
"""

from __future__ import annotations

import base64
import gzip
import html
import json
import logging
import struct
from importlib import resources
from pathlib import Path

import numpy as np
import numpy.typing as npt
import umsgpack

from wmm_pin.errors import InvalidParameter

logger = logging.getLogger(__name__)

_FLOAT32 = 0x17  # msgpack extension code meshcat's viewer decodes as a Float32Array


def f32(values: npt.ArrayLike) -> umsgpack.Ext:
    """Values as a little-endian float32 array that meshcat's viewer decodes as a Float32Array."""
    return umsgpack.Ext(_FLOAT32, np.ascontiguousarray(values, dtype="<f4").tobytes())


# ---------------------------------------------------------------------------- scene recording
class SceneRecorder:
    """A meshcat window that keeps the scene tree (as the Meshcat server does) and can forward.

    Commands are lowered and packed with msgpack once; the tree keeps, per path, the last
    object, the last value of each property and the last transform, in the order the paths
    were first used.
    """

    def __init__(self, forward: object | None = None) -> None:
        """An empty scene; ``forward`` (a :class:`MeshcatServer`) also gets every command."""
        self.nodes: dict[str, dict] = {}
        self.animation: bytes | None = None
        self.forward = forward

    def _node(self, path: str) -> dict:
        node = self.nodes.get(path)
        if node is None:
            node = self.nodes[path] = {
                "object": None,
                "lowered": None,
                "properties": {},
                "transform": None,
            }
        return node

    def send(self, command: object) -> None:
        """Record (and forward) one command: a meshcat command object or its lowered dict."""
        data = command if isinstance(command, dict) else command.lower()  # type: ignore[attr-defined]
        kind, path = data["type"], data.get("path", "")
        packed = umsgpack.packb(data)
        if kind == "set_object":
            node = self._node(path)
            node["object"], node["lowered"], node["properties"] = packed, data, {}
        elif kind == "set_property":
            properties = self._node(path)["properties"]
            properties.pop(data.get("property"), None)  # the last value of each, in set order
            properties[data.get("property")] = packed
        elif kind == "set_transform":
            self._node(path)["transform"] = packed
        elif kind == "set_animation":
            self.animation = packed
        elif kind == "delete":
            prefix = path.rstrip("/") + "/"
            for key in [k for k in self.nodes if k == path or k.startswith(prefix)]:
                del self.nodes[key]
        if self.forward is not None:
            self.forward.send_lowered(kind, path, packed)  # type: ignore[attr-defined]

    def commands(self) -> list[bytes]:
        """Packed commands that rebuild the scene, the animation last."""
        return [packed for _, packed in self.records(dedupe=False)]

    def records(self, dedupe: bool = True) -> list[tuple[int, bytes]]:
        """The scene as records for the HTML page: (kind, payload), in replay order.

        With ``dedupe``, an object holding large data (a mesh file's text or bytes) becomes a
        JSON command whose large values point into a table of blobs, each blob stored once:
        two links or two robots with the same mesh carry it once.
        """
        records: list[tuple[int, bytes]] = []
        blobs: dict[tuple[int, bytes], int] = {}

        def blob(kind: int, payload: bytes) -> dict:
            key = (kind, payload)
            if key not in blobs:
                blobs[key] = len(blobs)
                records.append((kind, payload))
            return {"$blob": blobs[key]}

        def extract(value: object) -> object:
            if isinstance(value, umsgpack.Ext):
                return blob(_RECORD_BYTES, bytes([value.type]) + value.data)
            if isinstance(value, str) and len(value) >= _BLOB_MIN:
                return blob(_RECORD_TEXT, value.encode("utf-8"))
            if isinstance(value, dict):
                return {str(k): extract(v) for k, v in value.items()}
            if isinstance(value, list | tuple):
                return [extract(v) for v in value]
            if isinstance(value, np.generic):
                return value.item()
            return value

        for node in self.nodes.values():
            if node["object"] is not None:
                lowered = node["lowered"]
                packed = None
                if dedupe and lowered is not None and _has_large_value(lowered):
                    try:
                        packed = json.dumps(extract(lowered), allow_nan=False).encode("utf-8")
                    except (TypeError, ValueError):  # not JSON data: keep msgpack
                        packed = None
                if packed is None:
                    records.append((_RECORD_MSGPACK, node["object"]))
                else:
                    records.append((_RECORD_JSON, packed))
            records.extend((_RECORD_MSGPACK, p) for p in node["properties"].values())
            if node["transform"] is not None:
                records.append((_RECORD_MSGPACK, node["transform"]))
        if self.animation is not None:
            records.append((_RECORD_MSGPACK, self.animation))
        return records


# Record kinds of the HTML page's stream.
_RECORD_MSGPACK, _RECORD_JSON, _RECORD_TEXT, _RECORD_BYTES = 0, 1, 2, 3
#: Values at least this long [characters or bytes] are stored once, in the blob table.
_BLOB_MIN = 4096


def _has_large_value(value: object) -> bool:
    if isinstance(value, umsgpack.Ext):
        return len(value.data) >= _BLOB_MIN
    if isinstance(value, str):
        return len(value) >= _BLOB_MIN
    if isinstance(value, dict):
        return any(_has_large_value(v) for v in value.values())
    if isinstance(value, list | tuple):
        return any(_has_large_value(v) for v in value)
    return False


def set_transform_command(path: str, matrix: np.ndarray) -> dict:
    """A lowered ``set_transform`` of ``matrix`` (4 x 4, ``node_to_parent``) at ``path``."""
    return {"type": "set_transform", "path": path, "matrix": f32(matrix.T.reshape(-1))}


def set_property_command(path: str, key: str, value: object) -> dict:
    """A lowered ``set_property``."""
    return {"type": "set_property", "path": path, "property": key, "value": value}


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#wmm-status {{ position: absolute; left: 8px; bottom: 8px; font: 12px sans-serif; color: #333; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="wmm-status">loading...</div>
<script>
{viewer_js}
</script>
<script id="wmm-scene" type="application/octet-stream">
{scene}
</script>
<script>
// wmm-pin: the scene is a gzip-compressed stream of records: kind (uint8), length (uint32,
// little endian), payload. Kind 0 is a msgpack meshcat command, 1 a JSON command whose
// {{"$blob": i}} values point to blob i, 2 a text blob, 3 a binary blob (its first byte is the
// msgpack extension code of its typed array). "#t=SECONDS" opens the animation paused there;
// "#t=SECONDS&still" also hides meshcat's controls (for a picture).
(async function () {{
  const status = document.getElementById("wmm-status");
  const viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  window.viewer = viewer;
  const blobs = [];
  const utf8 = new TextDecoder();
  const arrays = {{0x12: Uint8Array, 0x15: Int32Array, 0x16: Uint32Array, 0x17: Float32Array}};
  const revive = (value) => {{
    if (Array.isArray(value)) return value.map(revive);
    if (value !== null && typeof value === "object") {{
      if ("$blob" in value) return blobs[value.$blob];
      for (const key of Object.keys(value)) value[key] = revive(value[key]);
    }}
    return value;
  }};
  try {{
    const text = atob(document.getElementById("wmm-scene").textContent.trim());
    const packed = new Uint8Array(text.length);
    for (let i = 0; i < text.length; i++) packed[i] = text.charCodeAt(i);
    const stream = new Blob([packed]).stream().pipeThrough(new DecompressionStream("gzip"));
    const bytes = new Uint8Array(await new Response(stream).arrayBuffer());
    const header = new DataView(bytes.buffer);
    let offset = 0, count = 0;
    while (offset < bytes.length) {{
      const kind = header.getUint8(offset);
      const n = header.getUint32(offset + 1, true);
      const payload = bytes.slice(offset + 5, offset + 5 + n);
      offset += 5 + n;
      if (kind === 0) {{
        viewer.handle_command_bytearray(payload);
        count++;
      }} else if (kind === 1) {{
        viewer.handle_command(revive(JSON.parse(utf8.decode(payload))));
        count++;
      }} else if (kind === 2) {{
        blobs.push(utf8.decode(payload));
      }} else {{
        const Type = arrays[payload[0]] || Uint8Array;
        blobs.push(new Type(payload.slice(1).buffer));
      }}
    }}
    const seek = /(?:^#|&)t=([0-9.]+)/.exec(window.location.hash);
    if (seek) {{
      viewer.animator.pause();
      viewer.animator.seek(parseFloat(seek[1]));
    }}
    if (/(?:^#|&)still(?:&|$)/.test(window.location.hash)) {{
      for (const gui of document.querySelectorAll(".dg.main")) gui.style.display = "none";
    }}
    status.textContent = "";
    document.body.dataset.wmmCommands = String(count);
    document.body.dataset.wmmReady = "1";
  }} catch (err) {{
    status.textContent = "could not load the scene: " + err;
  }}
}})();
</script>
</body>
</html>
"""


def _viewer_js() -> str:
    dist = resources.files("meshcat") / "viewer" / "dist" / "main.min.js"
    return dist.read_text(encoding="utf-8")


def write_html(path: Path, records: list[tuple[int, bytes]], title: str) -> Path:
    """Write the page replaying ``records`` (from :meth:`SceneRecorder.records`).

    Raises:
        InvalidParameter: ``path`` cannot be written.
    """
    stream = b"".join(struct.pack("<BI", kind, len(p)) + p for kind, p in records)
    scene = base64.b64encode(gzip.compress(stream, compresslevel=6, mtime=0)).decode("ascii")
    lines = "\n".join(scene[i : i + 100] for i in range(0, len(scene), 100))
    viewer_js = _viewer_js().replace("</script", "<\\/script")
    page = _PAGE.format(title=html.escape(title), viewer_js=viewer_js, scene=lines)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(page, encoding="utf-8")
    except OSError as exc:
        raise InvalidParameter("path", f"cannot write {path}: {exc.strerror or exc}") from None
    logger.debug("wrote %s: %d records, %d bytes", path, len(records), path.stat().st_size)
    return path
