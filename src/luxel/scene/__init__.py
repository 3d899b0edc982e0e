"""Scenes: the Python model (``model``), compilation to the kernel arrays (``compile``,
producing :class:`luxel.kernel.scene_data.SceneData`), the file formats (``formats``)
and loading by file extension (``loader``).

This package sits above the renderer: it builds what the kernels read and hands it down.
"""
