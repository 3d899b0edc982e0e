"""Rendering a compiled scene: the render job and its kernel (``job``), rendering it in
this process (``local``), the loop around it (``session``: progress, preview,
checkpoints, time limits, Ctrl-C), checkpoints (``checkpoint``) and the resulting
:class:`~luxel.rendering.image.Image` (``image``). :mod:`luxel.distributed` renders the
same job on a cluster, from above this package.
"""
