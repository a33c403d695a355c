"""``cv_bridge``: ``sensor_msgs/Image`` and ``CompressedImage`` to numpy/OpenCV images and back.

As ROS 1's ``cv_bridge.CvBridge``:

- ``imgmsg_to_cv2(msg, desired_encoding="passthrough")``: the image as a numpy array (rows
  padded by ``step`` cut, big-endian data swapped to this machine's order); with another
  ``desired_encoding`` converted to it;
- ``cv2_to_imgmsg(cvim, encoding="passthrough", header=None)``: an ``Image`` whose encoding is
  the array's OpenCV type (``8UC3``...) or ``encoding`` when the array's type fits it;
- ``compressed_imgmsg_to_cv2`` / ``cv2_to_compressed_imgmsg(cvim, dst_format="jpg")``: through
  OpenCV's ``imdecode``/``imencode`` (decoded images are ``bgr8``, or ``mono8`` for grey ones);
- the encodings of ``sensor_msgs/image_encodings.h`` (``rgb8``, ``bgr8``, ``rgba8``, ``bgra8``,
  ``mono8``, ``mono16``, ``rgb16``..., ``bayer_*``, ``yuv422``, and ``8UC1`` ... ``64FC4``).

Conversions between encodings: among ``rgb``/``bgr``/``rgba``/``bgra``/``mono`` (8 or 16 bits,
a bit-depth change scaling full range to full range as cv_bridge does, 8 <-> 16 bits by 257), and from
``bayer_*`` to colour or mono. Anything else raises :class:`CvBridgeError` (a ``TypeError``,
as the original's), naming the encodings.
"""

from __future__ import annotations

import re
import sys
from typing import Any

import cv2
import numpy as np

from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.msg import get_message_class

__all__ = ["CvBridge", "CvBridgeError", "getCvType"]

Image = get_message_class("sensor_msgs/Image")
CompressedImage = get_message_class("sensor_msgs/CompressedImage")


class CvBridgeError(HrcBridgeError, TypeError):
    """A conversion cv_bridge cannot make (also a ``TypeError``, as cv_bridge's own)."""


_DEPTH_DTYPES = {"8U": "uint8", "8S": "int8", "16U": "uint16", "16S": "int16", "32S": "int32",
                 "32F": "float32", "64F": "float64"}
_DTYPE_DEPTHS = {np.dtype(v).name: k for k, v in _DEPTH_DTYPES.items()}
_GENERIC = re.compile(r"^(8U|8S|16U|16S|32S|32F|64F)C([1-4])$")
#: named encodings -> (OpenCV depth, channels)
_NAMED = {
    "rgb8": ("8U", 3), "bgr8": ("8U", 3), "rgba8": ("8U", 4), "bgra8": ("8U", 4), "mono8": ("8U", 1),
    "rgb16": ("16U", 3), "bgr16": ("16U", 3), "rgba16": ("16U", 4), "bgra16": ("16U", 4),
    "mono16": ("16U", 1), "yuv422": ("8U", 2),
    **{f"bayer_{p}{b}": ("8U" if b == 8 else "16U", 1) for p in ("rggb", "bggr", "gbrg", "grbg")
       for b in (8, 16)},
}


def _depth_channels(encoding: str) -> tuple[str, int]:
    if encoding in _NAMED:
        return _NAMED[encoding]
    m = _GENERIC.match(encoding)
    if m:
        return m.group(1), int(m.group(2))
    raise CvBridgeError(f"Unrecognized image encoding [{encoding}]")


def getCvType(encoding: str) -> str:
    """The OpenCV type name of ``encoding`` (``bgr8`` -> ``8UC3``)."""
    depth, channels = _depth_channels(encoding)
    return f"{depth}C{channels}"




def _layout(encoding: str) -> str | None:
    m = re.match(r"^(rgba|bgra|rgb|bgr|mono)(8|16)$", encoding)
    return m.group(1) if m else None


def _convert_color(im: np.ndarray, src: str, dst: str) -> np.ndarray:
    src_layout, dst_layout = _layout(src), _layout(dst)
    if src.startswith("bayer_") and dst_layout is not None:
        bayer = {"rggb": "BG", "bggr": "RG", "gbrg": "GR", "grbg": "GB"}[src[6:10]]
        im = cv2.cvtColor(im, getattr(cv2, f"COLOR_Bayer{bayer}2BGR"))
        src_layout, src = "bgr", "bgr" + ("8" if im.dtype == np.uint8 else "16")
    if src_layout is None or dst_layout is None:
        raise CvBridgeError(
            f"[{src}] is not a color format. but [{dst}] is. The conversion does not make sense")
    if src_layout != dst_layout:
        code_name = f"COLOR_{src_layout.upper()}2{dst_layout.upper()}".replace("MONO", "GRAY")
        code = getattr(cv2, code_name, None)
        if code is None:
            raise CvBridgeError(f"Unsupported conversion from [{src}] to [{dst}]")
        im = cv2.cvtColor(im, code)
    src_bits, dst_bits = int(src[len(src_layout):]), int(dst[len(dst_layout):])
    if src_bits == 8 and dst_bits == 16:  # full range to full range, as cv_bridge scales (x 65535/255)
        im = im.astype(np.uint16) * 257
    elif src_bits == 16 and dst_bits == 8:
        im = np.clip(np.rint(im / 257.0), 0, 255).astype(np.uint8)
    return im


def _convert(im: np.ndarray, src: str, dst: str) -> np.ndarray:
    if src == dst:
        return im
    if _GENERIC.match(dst) or _GENERIC.match(src):
        if getCvType(src) == getCvType(dst):
            return im
        raise CvBridgeError(f"Unsupported conversion from [{src}] to [{dst}]")
    return _convert_color(im, src, dst)


class CvBridge:
    """Converts between ROS images and numpy/OpenCV arrays (see the module docstring)."""

    def encoding_to_cvtype2(self, encoding: str) -> str:
        return getCvType(encoding)

    def encoding_to_dtype_with_channels(self, encoding: str) -> tuple[np.dtype, int]:
        depth, channels = _depth_channels(encoding)
        return np.dtype(_DEPTH_DTYPES[depth]), channels

    def imgmsg_to_cv2(self, img_msg: Any, desired_encoding: str = "passthrough") -> np.ndarray:
        """The image of ``img_msg`` (``CvBridgeError`` for an unknown encoding or conversion)."""
        dtype, channels = self.encoding_to_dtype_with_channels(img_msg.encoding)
        dtype = dtype.newbyteorder(">" if img_msg.is_bigendian else "<")
        row = img_msg.step // dtype.itemsize if img_msg.step else img_msg.width * channels
        data = img_msg.data
        need = img_msg.height * row * dtype.itemsize
        if len(data) < need:
            raise CvBridgeError(f"image data holds {len(data)} bytes, {img_msg.height} rows of step "
                                f"{img_msg.step} need {need}")
        flat = np.frombuffer(data, dtype=dtype, count=img_msg.height * row).reshape(img_msg.height, row)
        im = flat[:, : img_msg.width * channels]
        im = im.reshape(img_msg.height, img_msg.width, channels) if channels > 1 else im
        im = np.ascontiguousarray(im.astype(dtype.newbyteorder("="), copy=False))
        if desired_encoding == "passthrough":
            return im
        return _convert(im, img_msg.encoding, desired_encoding)

    def cv2_to_imgmsg(self, cvim: Any, encoding: str = "passthrough", header: Any = None) -> Any:
        """An ``Image`` of ``cvim`` (``TypeError`` for a non-array, ``CvBridgeError`` for a mismatch)."""
        if not isinstance(cvim, (np.ndarray, np.generic)):
            raise TypeError("Your input type is not a numpy array")
        depth = _DTYPE_DEPTHS.get(cvim.dtype.name)
        if depth is None:
            raise CvBridgeError(f"numpy type {cvim.dtype.name} has no OpenCV equivalent")
        shape: tuple[int, ...] = cvim.shape
        channels = 1 if cvim.ndim == 2 else shape[2]
        cv_type = f"{depth}C{channels}"
        msg = Image()
        if header is not None:
            msg.header = header
        msg.height, msg.width = int(shape[0]), int(shape[1])
        if encoding == "passthrough":
            msg.encoding = cv_type
        else:
            msg.encoding = encoding
            if getCvType(encoding) != cv_type:
                raise CvBridgeError(
                    f"encoding specified as {encoding}, but image has incompatible type {cv_type}")
        order = cvim.dtype.byteorder
        msg.is_bigendian = int(order == ">" or (order == "=" and sys.byteorder == "big"))
        msg.data = np.ascontiguousarray(cvim).tobytes()
        msg.step = len(msg.data) // msg.height if msg.height else 0
        return msg

    def compressed_imgmsg_to_cv2(self, cmprs_img_msg: Any,
                                 desired_encoding: str = "passthrough") -> np.ndarray:
        """The decoded image of a ``CompressedImage`` (``bgr8``, converted to ``desired_encoding``)."""
        buf = np.frombuffer(bytes(cmprs_img_msg.data), dtype=np.uint8)
        im = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED) if buf.size else None
        if im is None:
            raise CvBridgeError(f"cannot decode the {len(buf)} bytes of a [{cmprs_img_msg.format}] image")
        if desired_encoding == "passthrough":
            return im
        src = "mono8" if im.ndim == 2 else "bgra8" if im.shape[2] == 4 else "bgr8"
        return _convert(im, src, desired_encoding)

    def cv2_to_compressed_imgmsg(self, cvim: Any, dst_format: str = "jpg") -> Any:
        """A ``CompressedImage`` of ``cvim`` encoded as ``dst_format`` (``jpg``, ``png``...)."""
        if not isinstance(cvim, (np.ndarray, np.generic)):
            raise TypeError("Your input type is not a numpy array")
        try:
            ok, buf = cv2.imencode("." + dst_format, cvim)  # type: ignore[arg-type]  # stubs: fewer dtypes
        except cv2.error as exc:
            raise CvBridgeError(f"cannot encode the image as {dst_format}: {exc}") from exc
        if not ok:
            raise CvBridgeError(f"cannot encode the image as {dst_format}")
        msg = CompressedImage()
        msg.format = dst_format
        msg.data = buf.tobytes()
        return msg
