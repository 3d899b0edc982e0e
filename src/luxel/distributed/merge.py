"""The client's merge: passes added to the film in pass order, early ones held back.

A cluster worker renders one canonical pass (or one tile of it) from zero and returns
its sums (:mod:`luxel.rendering.job`, "Canonical passes"). The film must receive the
passes
in pass order, because ``(S + p1) + p2`` and ``(S + p2) + p1`` round differently; so a
pass that arrives before an earlier one is held until the gap is filled, and a pass cut
into tiles is merged once all its tiles are in. Tiles are only placed side by side (no
arithmetic), so tiling never changes a bit.

Each merge makes new arrays (``film + pass``) and returns a new film tuple, so the
renderer replaces the film in one assignment and a checkpoint never holds a pass it
does not count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from luxel.rendering.job import Film, RenderJob

__all__ = ["PassResult", "PassMerger", "tile_rows"]


@dataclass(frozen=True)
class PassResult:
    """What a worker returns for pass ``k``, tile ``tile``.

    Attributes
    ----------
    sums : (rows, w, 3) float64
    weights : (rows, w) float64
    bad : (rows, w) int64 or None
        Invalid-sample counts; None when all are zero (most passes: less to send).
    worker : str
        The worker's address.
    seconds : float
        Time the worker spent in the kernel.
    """

    sums: np.ndarray
    weights: np.ndarray
    bad: np.ndarray | None
    worker: str
    seconds: float

    @property
    def nbytes(self) -> int:
        """Bytes of array data sent back to the client."""
        extra = 0 if self.bad is None else self.bad.nbytes
        return self.sums.nbytes + self.weights.nbytes + extra


def tile_rows(height: int, tiles: int) -> list[tuple[int, int]]:
    """``tiles`` bands of rows ``(r0, r1)`` covering ``0 .. height-1`` (at most
    ``height`` bands; sizes differ by at most one row)."""
    n = max(1, min(tiles, height))
    edges = [height * i // n for i in range(n + 1)]
    return [(edges[i], edges[i + 1]) for i in range(n)]


class PassMerger:
    """Merges the passes of ``job`` into a film, in pass order.

    Parameters
    ----------
    job : RenderJob
    rows : list of (r0, r1)
        The tiles of every pass (:func:`tile_rows`).
    first_pass : int
        The next pass the film needs (``film done // job.pass_spp``).
    """

    def __init__(self, job: RenderJob, rows: list[tuple[int, int]], first_pass: int):
        self.job = job
        self.rows = rows
        self.next = first_pass
        self._held: dict[int, dict[int, PassResult]] = {}

    def add(self, k: int, tile: int, result: PassResult) -> None:
        """Hold tile ``tile`` of pass ``k`` until :meth:`merge` can use it."""
        if k >= self.next:  # a re-run of a merged pass is dropped
            self._held.setdefault(k, {})[tile] = result

    @property
    def held_samples(self) -> int:
        """Samples per pixel finished but not merged (tiles count by their rows)."""
        height = self.rows[-1][1]
        total = 0.0
        for k, tiles in self._held.items():
            count = self.job.pass_range(k)[1]
            rows = sum(self.rows[t][1] - self.rows[t][0] for t in tiles)
            total += count * rows / height
        return int(total)

    def merge(self, film: Film) -> Film:
        """The film with every pass that can now be added, in order; ``film`` itself
        when the next pass is not complete."""
        sums, weights, bad, done = film
        while len(self._held.get(self.next, ())) == len(self.rows):
            tiles = self._held.pop(self.next)
            first, count = self.job.pass_range(self.next)
            assert first == done, (first, done)  # the film is at this pass's start
            parts = [tiles[t] for t in range(len(self.rows))]
            p_sums = _stack([p.sums for p in parts])
            p_weights = _stack([p.weights for p in parts])
            # The additions the single-process kernel makes at the end of a pass.
            sums = sums + p_sums
            weights = weights + p_weights
            if any(p.bad is not None for p in parts):
                zero = np.zeros(p_weights.shape, np.int64)
                p_bad = [
                    zero[r0:r1] if p.bad is None else p.bad
                    for p, (r0, r1) in zip(parts, self.rows, strict=True)
                ]
                bad = bad + _stack(p_bad)
            done = first + count
            self.next += 1
        if done == film[3]:
            return film
        return (sums, weights, bad, done)


def _stack(parts: list[np.ndarray]) -> np.ndarray:
    return parts[0] if len(parts) == 1 else np.concatenate(parts, axis=0)
