"""Hostile render checkpoints: ``.npz`` files as ``save_checkpoint`` writes them, lying.

Input classes
    Entries (``sums``, ``weights``, ``bad``, ``done``, ``meta``) missing, extra or
    duplicated; of the wrong dtype (complex, strings, bool, float16, structured, pickled
    objects), the wrong shape (0-d, inconsistent, empty) or holding NaN and infinity;
    ``.npy`` headers that declare 10^10 elements over a few bytes or are malformed;
    ``meta`` that is not JSON, not an object, of another version, without a fingerprint,
    with a fingerprint or argv of the wrong type, nested 100,000 deep, or not a string
    array; ``done`` negative, NaN, infinite, beyond 64 bits or not a scalar; zip
    containers stored or deflated, with corrupt compressed data, bad CRCs, truncated,
    or not zips at all.
"""

from __future__ import annotations

import io
import json
import warnings
import zipfile

import numpy as np
from hypothesis import strategies as st

from luxel_fuzz.common import knobs, mutate
from luxel_fuzz.sandbox import Case

__all__ = ["checkpoint_cases"]


def _npy(arr: np.ndarray) -> bytes:
    out = io.BytesIO()
    np.lib.format.write_array(out, arr, allow_pickle=True)
    return out.getvalue()


def _lying_npy(draw) -> bytes:
    """A ``.npy`` whose header declares far more (or other) data than follows."""
    shape = draw(
        st.sampled_from(
            [
                "(100000, 100000, 3)",
                "(10000000000,)",
                "(-1, 3)",
                "(3, 3, 3)",
                "()",
                "(1, 2**40)",
            ]
        )
    )
    descr = draw(
        st.sampled_from(["'<f8'", "'<i8'", "'|O'", "'<c16'", "'>f8'", "'<U9'", "'xyz'"])
    )
    header = f"{{'descr': {descr}, 'fortran_order': False, 'shape': {shape}, }}"
    if draw(st.booleans()):
        header = draw(
            st.sampled_from(["{", "[]", "{'descr': '<f8'}", "__import__('os')"])
        )
    text = header.encode("latin1")
    text += b" " * (-(len(text) + 11) % 64) + b"\n"
    return (
        b"\x93NUMPY\x01\x00"
        + len(text).to_bytes(2, "little")
        + text
        + b"\0" * draw(st.integers(0, 64))
    )


def _meta(draw, k) -> np.ndarray | bytes:
    meta: object = {
        "version": 2,
        "fingerprint": {"scene": "ab", "spp": 4},
        "argv": ["luxel"],
    }
    if k.structure and draw(st.booleans()):
        meta = dict(meta)  # type: ignore[arg-type]
        key = draw(st.sampled_from(["version", "fingerprint", "argv"]))
        value = draw(
            st.sampled_from(
                [None, 1, "2", 2.0, [], {}, [1, 2], "x" * 10000, 10**400, float("nan")]
            )
        )
        if draw(st.booleans()):
            meta[key] = value
        else:
            del meta[key]
    text = json.dumps(meta)
    if k.structure and draw(st.integers(0, 2)) == 0:
        text = draw(
            st.sampled_from(
                [
                    "",
                    "not json",
                    "[]",
                    "3",
                    "null",
                    '"x"',
                    "[" * 100_000 + "]" * 100_000,
                    '{"version": 2, "fingerprint": ' + "[" * 5000 + "]" * 5000 + "}",
                ]
            )
        )
    arr = np.array(text)
    if k.numbers and draw(st.integers(0, 3)) == 0:
        arr = draw(
            st.sampled_from(
                [
                    np.array([text, text]),
                    np.array(3),
                    np.array(text.encode()),
                    np.array([]),
                    np.array([[text]]),
                    np.array(text, dtype=object),
                ]
            )
        )
    return arr


def _arrays(draw, k) -> dict[str, object]:
    h, w = draw(st.integers(1, 4)), draw(st.integers(1, 4))
    entries: dict[str, object] = {
        "sums": np.zeros((h, w, 3)),
        "weights": np.ones((h, w)),
        "bad": np.zeros((h, w), np.int64),
        "done": np.int64(draw(st.integers(0, 16))),
        "meta": _meta(draw, k),
    }
    for name in ("sums", "weights", "bad", "done"):
        if not k.numbers or draw(st.integers(0, 2)) > 0:
            continue
        a = np.asarray(entries[name])
        entries[name] = draw(
            st.sampled_from(
                [
                    a.astype(np.complex128),
                    a.astype("U3"),
                    a.astype(bool),
                    a.astype(np.float16),
                    np.full(a.shape, np.nan),
                    np.full(a.shape, np.inf),
                    np.full(a.shape, -1),
                    np.zeros(a.shape, [("x", "f8"), ("y", "i4")]),
                    np.zeros((0,)),
                    np.zeros(()),
                    np.zeros((h + 1, w, 3)),
                    np.zeros((w, h)),
                    np.array(2**64 - 1, np.uint64),
                    np.array(1e300),
                    np.array([1, 2]),
                    np.array(None, dtype=object),
                    b"lying",
                ]
            )
        )
    if k.structure and draw(st.booleans()):
        del entries[draw(st.sampled_from(sorted(entries)))]
    if k.structure and draw(st.integers(0, 3)) == 0:
        entries["extra"] = np.zeros(3)
    return entries


@st.composite
def checkpoint_cases(draw) -> Case:
    """Cases for ``load_checkpoint`` on a ``.npz`` file."""
    k = draw(knobs())
    entries = _arrays(draw, k)
    method = draw(st.sampled_from([zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED]))
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", method) as z:
        for name, value in entries.items():
            data = (
                _lying_npy(draw) if isinstance(value, bytes) else _npy(np.asarray(value))
            )
            z.writestr(name + ".npy", data)
        if k.structure and draw(st.integers(0, 3)) == 0:
            with warnings.catch_warnings():  # zipfile warns of the duplicate name
                warnings.simplefilter("ignore")
                z.writestr("sums.npy", _npy(np.zeros(2)))  # a second entry of one name
    data = out.getvalue()
    if k.structure and draw(st.integers(0, 2)) == 0:
        # Damage the stored or deflated data without touching the zip's directory.
        i = draw(st.integers(30, max(30, len(data) // 2)))
        data = (
            data[:i] + bytes([data[i] ^ 0x55]) + data[i + 1 :] if i < len(data) else data
        )
    if k.bytes:
        data = mutate(draw, data)
    if draw(st.integers(0, 15)) == 0:
        data = draw(
            st.sampled_from(
                [b"", b"PK\x03\x04", _npy(np.zeros(3)), draw(st.binary(max_size=64))]
            )
        )
    return Case("checkpoint", "c.npz", {"c.npz": data}, label="checkpoint")
