"""Loading scene files by extension, and the bundled default scene."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from luxel.errors import LuxelError
from luxel.io.access import admit, reading
from luxel.scene.formats.native import load_toml
from luxel.scene.model import Scene

__all__ = ["DEFAULT_SCENE", "load"]

#: The bundled default scene: Bitterli's Cornell box.
DEFAULT_SCENE = Path(__file__).parent / "default" / "cornell-box.toml"


def _load_pbrt(path: Path) -> Scene:
    from luxel.scene.formats.pbrt import load_pbrt

    return load_pbrt(path)


def _load_mitsuba(path: Path, defines: dict[str, str] | None = None) -> Scene:
    from luxel.scene.formats.mitsuba import load_mitsuba

    return load_mitsuba(path, defines=defines)


# Importers for other renderers' formats load lazily: their parsers are not needed to
# render a luxel scene.
_LOADERS = {".toml": load_toml, ".pbrt": _load_pbrt, ".xml": _load_mitsuba}


def load(
    path: str | Path | None = None,
    *,
    defines: dict[str, str] | None = None,
    confine: str | Path | None = None,
) -> Scene:
    """Load a scene file; ``None`` loads the bundled Cornell box.

    The format follows the extension: ``.toml`` (luxel's own), ``.pbrt`` (pbrt-v4),
    ``.xml`` (Mitsuba 3). ``defines`` sets Mitsuba ``<default>`` parameters
    (``-D spp=64`` on the command line); other formats reject it. ``confine`` names a
    folder outside which nothing may be read, the scene file included
    (:mod:`luxel.io.access`): for scene files from people you do not trust. The
    bundled default scene is luxel's own and is not confined.

    The scene's ``inputs`` lists the real paths of every file the load read.

    Raises
    ------
    LuxelError
        The file is missing, malformed or of a format luxel does not read, or, with
        ``confine``, it reads a file outside that folder.
    """
    if path is None:
        path, confine = DEFAULT_SCENE, None
    path = Path(path)
    with reading(confine) as reads:
        scene = _load(path, defines)
    scene.inputs = tuple(str(p) for p in reads.paths)
    return scene


def _load(path: Path, defines: dict[str, str] | None) -> Scene:
    loader = _LOADERS.get(path.suffix.lower())
    if loader is None:
        raise LuxelError(
            f"unsupported scene format {path.suffix!r} (luxel reads: "
            f"{', '.join(sorted(_LOADERS))})",
            file=path,
        )
    admit(path)
    if not path.exists():
        raise LuxelError("file not found", file=path)
    if defines:
        if loader is not _load_mitsuba:
            raise LuxelError("-D parameters apply only to Mitsuba .xml scenes", file=path)
        loader = functools.partial(_load_mitsuba, defines=defines)
    try:
        # Numbers in range can still multiply out of it (Mitsuba transforms, huge
        # meshes): an error naming the file, not a RuntimeWarning and a NaN scene. (The
        # pbrt reader does the same per directive, naming its line.)
        with np.errstate(over="raise", divide="raise", invalid="raise"):
            return loader(path)
    except FloatingPointError as err:
        raise LuxelError(
            f"numbers out of floating-point range ({err})", file=path
        ) from None
    except np.linalg.LinAlgError:
        raise LuxelError(
            "a singular transform (a zero scale?) where an inverse is needed", file=path
        ) from None
    except RecursionError:
        # The readers recurse over nested elements (TOML arrays and tables, Mitsuba
        # elements); a file nested thousands deep gets one line, not a traceback.
        raise LuxelError(
            "nested more deeply than luxel reads (thousands of levels of arrays, "
            "tables or elements)",
            file=path,
        ) from None
