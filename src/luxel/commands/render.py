"""``luxel render``: render a scene to a PNG and/or EXR, locally or on a Dask cluster.

Options given here override what the scene file says. A render can write checkpoints
and be resumed from one. A checkpoint stores only what defines the image
(:data:`IMAGE_OPTIONS`: the scene, its parameters, sampling, the integrator and its
options, resolution, crop, seed, pass size, exposure); ``render --resume FILE`` takes
those of them the command line does not give from FILE, and everything else (outputs,
checkpoints, cluster addresses, threads) from the command line or the defaults, so a
checkpoint from someone else cannot choose where luxel writes or connects.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from luxel.commands.argtypes import (
    crop,
    define,
    finite_float,
    memory_size,
    option,
    pixel,
    positive_float,
    positive_int,
    resolution,
)
from luxel.commands.common import check_outputs, usage_error

__all__ = ["IMAGE_OPTIONS", "add_parser", "image_argv", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``render`` subcommand's parser."""
    from luxel.integrators import INTEGRATORS, options_help
    from luxel.lights import LIGHT_SAMPLERS
    from luxel.samplers import SAMPLERS

    r = subparsers.add_parser(
        "render",
        help="render a scene to an image",
        description="Render SCENE (a luxel .toml, pbrt-v4 .pbrt or Mitsuba 3 .xml "
        "file; none = the bundled Cornell box). Options given here override what the "
        "scene file says, the same way for every format.",
        # The options come from each integrator's one declaration (its OPTIONS).
        epilog=options_help(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    r.add_argument(
        "scene",
        nargs="?",
        default=None,
        help="scene file (.toml, .pbrt or .xml); omit for the default Cornell box",
    )
    r.add_argument(
        "-o",
        "--output",
        default=None,
        help="output image; the extension picks the format (.png sRGB 8-bit, "
        ".exr linear float32). A .png also gets an .exr beside it unless "
        "--no-exr. Default: the file the scene names (pbrt's Film filename), else "
        "SCENE_NAME.png in the current directory",
    )
    r.add_argument(
        "--spp",
        type=positive_int,
        default=None,
        help="samples per pixel; default: the scene's (with --time-limit: the most "
        "to take, default unlimited)",
    )
    r.add_argument(
        "--integrator",
        choices=sorted(INTEGRATORS),
        default=None,
        help="integrator; default: the scene's",
    )
    r.add_argument(
        "--max-depth",
        type=int,
        default=None,
        help="longest path in segments for path/randomwalk (1 = emitters "
        "only, 2 = direct light, -1 = unlimited)",
    )
    r.add_argument(
        "--sampler",
        choices=sorted(SAMPLERS),
        default=None,
        help="sample generator; default: the scene's",
    )
    r.add_argument(
        "--light-sampler",
        choices=sorted(LIGHT_SAMPLERS),
        default=None,
        help="how a light is chosen for next-event estimation: bvh (by what it may "
        "give the shading point) or power; default: the scene's (bvh)",
    )
    r.add_argument(
        "--resolution",
        type=resolution,
        default=None,
        metavar="WxH",
        help="image size, e.g. 512x512; default: the scene's",
    )
    r.add_argument(
        "--seed",
        type=int,
        default=None,
        help="random seed; the same seed gives the same image bit for bit, "
        "whatever the thread count",
    )
    r.add_argument(
        "--threads",
        type=positive_int,
        default=None,
        help="worker threads; default: all cores",
    )
    r.add_argument(
        "--crop",
        type=crop,
        default=None,
        metavar="x0,y0,x1,y1",
        help="render only this pixel window (x1, y1 exclusive)",
    )
    r.add_argument(
        "--pixel",
        type=pixel,
        default=None,
        metavar="x,y",
        help="render one pixel and print its value (for debugging)",
    )
    r.add_argument(
        "--time-limit",
        type=positive_float,
        default=None,
        metavar="SECONDS",
        help="render progressively until this many seconds are spent",
    )
    r.add_argument(
        "--checkpoint",
        default=None,
        metavar="FILE",
        help="write the film's sums to FILE (atomically) every --checkpoint-interval "
        "seconds, at the end and on Ctrl-C, so a killed render can be resumed",
    )
    r.add_argument(
        "--checkpoint-interval",
        type=positive_float,
        default=60.0,
        metavar="SECONDS",
        help="seconds between checkpoints (default 60)",
    )
    r.add_argument(
        "--resume",
        default=None,
        metavar="FILE",
        help="continue the render a checkpoint holds (and keep checkpointing to FILE "
        "unless --checkpoint says otherwise). What defines the image (scene, -D, "
        "--spp, --integrator, --option, --max-depth, --sampler, --resolution, --crop, "
        "--pixel, --seed, --time-limit, --pass-spp, --exposure) comes from FILE "
        "unless given here, and must match it; outputs, checkpoints and cluster "
        "options come from this command line only ('luxel render --resume FILE' "
        "alone writes the default output). The image is bitwise the uninterrupted one",
    )
    r.add_argument(
        "--overwrite",
        action="store_true",
        help="let --checkpoint replace an existing file: a checkpoint of another "
        "render, or of this one when not resumed (without it, that is an error so "
        "that no render's progress is lost)",
    )
    r.add_argument(
        "--confine",
        default=None,
        metavar="DIR",
        help="refuse to read any file outside DIR while loading the scene (the scene "
        "file, includes, meshes, textures): for scenes from people you do not trust",
    )
    r.add_argument(
        "--accel",
        choices=("auto", "embree", "bvh"),
        default=None,
        help="what traces the rays: embree (Embree 4 from the embreex wheel, called "
        "from inside the kernels; the fastest), bvh (luxel's own BVH), or auto, the "
        "default (Embree where it loads, with a one-line note where it does not). "
        "Hits are the same to floating-point tolerance; also set by LUXEL_ACCEL",
    )
    r.add_argument(
        "--max-memory",
        type=memory_size,
        default=None,
        metavar="SIZE",
        help="memory the load and render may use, e.g. 8G or 512M (default: what "
        "the machine has available); estimated before anything is built",
    )
    r.add_argument(
        "--pass-spp",
        type=positive_int,
        default=None,
        metavar="N",
        help="samples per pixel of one pass (default 8): each pass is summed from "
        "zero and the passes are added in order, on one machine and on a cluster "
        "alike, so it is part of what defines the image bit for bit (and of a "
        "checkpoint). Larger passes send less data per sample to a cluster's client",
    )
    r.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        metavar="N",
        help="render on a local Dask cluster of N worker processes, each using "
        "--threads threads (default: the cores / N); the image is bitwise the "
        "single-process one. Needs pip install 'luxel[distributed]'",
    )
    r.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="render on an existing Dask cluster, e.g. tcp://host:8786 (start it with "
        "'dask scheduler' and 'dask worker ADDRESS --nthreads 1' on each machine; "
        "see docs/distributed.md). Same image as on one machine",
    )
    r.add_argument(
        "--tiles",
        type=positive_int,
        default=1,
        metavar="N",
        help="with --workers/--scheduler: split every pass into N bands of rows, for "
        "more tasks than passes on large images (the image does not change)",
    )
    r.add_argument(
        "--preview",
        default=None,
        metavar="FILE.png",
        help="rewrite this PNG (atomically) with the image so far as passes are "
        "merged, at most once a second, and at the end",
    )
    r.add_argument(
        "--cache-file",
        default=None,
        metavar="FILE",
        help="for integrators with a pre-pass (irradiance_cache): reuse what it built "
        "from FILE when FILE matches the scene and settings, else build it and save "
        "it there",
    )
    r.add_argument(
        "--diagnostics",
        default=None,
        metavar="PNG",
        help="irradiance_cache: also write the image overlaid with the records' "
        "positions (white dots) and a blue-to-red heat map of their radii",
    )
    r.add_argument(
        "--exposure",
        type=finite_float,
        default=None,
        help="exposure in stops applied to PNG output; default: the scene's",
    )
    r.add_argument(
        "--option",
        type=option,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="integrator option, repeatable (e.g. --option sampling=uniform "
        "for ao); every integrator's options are listed below",
    )
    r.add_argument(
        "-D",
        "--define",
        type=define,
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set a Mitsuba scene parameter (<default name=...>), repeatable, "
        "e.g. -D spp=64 -D resx=256",
    )
    r.add_argument(
        "--no-exr",
        action="store_true",
        help="with a .png output, do not write the .exr beside it",
    )
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    return r


#: The options that define the image, by argparse destination: what a checkpoint
#: stores and ``--resume`` restores. The rest (outputs, checkpoints, cluster addresses,
#: threads, previews) is never taken from a checkpoint.
IMAGE_OPTIONS = (
    "scene", "define", "spp", "integrator", "max_depth", "option", "sampler",
    "resolution", "seed", "crop", "pixel", "time_limit", "pass_spp", "exposure",
)  # fmt: skip

_FLAGS = {"define": "-D", "option": "--option"}


def _text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def image_argv(args: argparse.Namespace) -> list[str]:
    """The image-defining options of ``args`` as a command line (after ``render``),
    to be parsed again: what a checkpoint stores."""
    out: list[str] = []
    for dest in IMAGE_OPTIONS:
        value = getattr(args, dest, None)
        if value is None or value == []:
            continue
        if dest == "scene":
            out.insert(0, str(Path(value).absolute()))  # resumable from any folder
        elif dest in _FLAGS:
            for k, v in value:
                out += [_FLAGS[dest], f"{k}={_text(v)}"]
        elif dest == "resolution":
            out += ["--resolution", f"{value[0]}x{value[1]}"]
        elif dest in ("crop", "pixel"):
            out += [f"--{dest}", ",".join(str(v) for v in value)]
        else:
            out += [f"--{dest.replace('_', '-')}", _text(value)]
    return out


class _StoredLineError(Exception):
    pass


class _StoredLineParser(argparse.ArgumentParser):
    """Parses a checkpoint's stored command line: problems raise instead of exiting
    (a stored ``--help`` included)."""

    def error(self, message: str) -> Any:  # type: ignore[override]
        raise _StoredLineError(message)

    def exit(self, status: int = 0, message: str | None = None) -> Any:  # type: ignore[override]
        raise _StoredLineError(message or "it asks for help or a version, not a render")


def _restore(args: argparse.Namespace) -> tuple[list[str], list[str]]:
    """Fill the image-defining options ``args`` leaves unset from the checkpoint
    ``args.resume``; returns the restored options as text and the names of stored
    options that are not restored."""
    from luxel.errors import LuxelError
    from luxel.rendering.checkpoint import load_checkpoint

    stored = load_checkpoint(args.resume).argv
    if (
        not stored
        or stored[:1] != ["render"]
        or not all(isinstance(a, str) for a in stored)
    ):
        raise LuxelError("checkpoint holds no command line to resume", file=args.resume)
    root = _StoredLineParser(prog="luxel")
    parser = add_parser(root.add_subparsers(dest="command"))
    try:
        old = root.parse_args(stored)
    except _StoredLineError as err:
        raise LuxelError(
            f"the command line stored in the checkpoint does not parse ({err})",
            file=args.resume,
        ) from None
    restored = argparse.Namespace()
    for dest in IMAGE_OPTIONS:
        value = getattr(old, dest)
        if getattr(args, dest) in (None, []) and value not in (None, []):
            setattr(args, dest, value)
            setattr(restored, dest, value)
    ignored = [
        f"--{dest.replace('_', '-')}"
        for dest, value in vars(old).items()
        if dest not in (*IMAGE_OPTIONS, "command") and value != parser.get_default(dest)
    ]
    return image_argv(restored), ignored


def _say_restored(
    args: argparse.Namespace, restored: list[str], ignored: list[str]
) -> None:
    what = " ".join(restored) if restored else "nothing (all given here)"
    note = f"; not taken from it: {', '.join(ignored)}" if ignored else ""
    sys.stderr.write(f"luxel: resuming {args.resume} with {what}{note}\n")


# Whether to say "compiling kernels". Numba has no public way to ask whether a
# function's compiled code is in its disk cache, and the names of its cache files are
# its own business; so the CLI keeps its own record: a marker file per integrator,
# written once a render with it has run (its kernels compiled and cached). It sits in
# luxel's kernel cache folder, which is named by the digest of luxel's source
# (luxel.util.jit), so an edit that makes Numba compile afresh also finds no marker.
# A marker can be missing while the kernels are cached (the viewer or the API compiled
# them), so without one the note waits a moment (_CompileNote) and is said only if the
# render has shown nothing by then: a warm start, or a bad option found before any
# compiling, stays quiet. Timing alone cannot tell a compile from a slow first pass,
# which would repeat the note on every large render; the marker makes it once.


def _marker(integrator: str) -> Path:
    from luxel.util.jit import cache_dir

    return Path(cache_dir()) / "luxel-cli" / f"{integrator}.compiled"


def _kernels_compiled(integrator: str) -> bool:
    """Whether a render with ``integrator`` has run since luxel's source last changed."""
    from luxel.integrators import INTEGRATORS

    if integrator not in INTEGRATORS:
        return True  # render() reports the unknown name
    return _marker(integrator).is_file()


class _CompileNote:
    """Prints the compiling note after ``grace`` seconds unless cancelled first."""

    def __init__(self, console: Any, grace: float = 2.0) -> None:
        import threading

        self._console = console
        self._lock = threading.Lock()
        self._cancelled = False
        self._timer = threading.Timer(grace, self._say)
        self._timer.daemon = True
        self._timer.start()

    def _say(self) -> None:
        with self._lock:  # not once the progress bar, an error or the end has come
            if not self._cancelled:
                self._console.print(
                    "[yellow]Compiling kernels (first run only; takes about a minute)"
                    "...[/]"
                )

    def cancel(self) -> None:
        with self._lock:
            self._cancelled = True
        self._timer.cancel()


def _mark_kernels_compiled(integrator: str) -> None:
    path = _marker(integrator)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.touch()
    except OSError:
        pass  # a read-only cache folder: the message shows again, nothing worse


def _say_accel(console: Any, args: argparse.Namespace) -> None:
    """One line where ``auto`` falls back to luxel's BVH because Embree cannot load."""
    from luxel.accel import embree

    asked = args.accel or os.environ.get("LUXEL_ACCEL", "auto").strip().lower()
    if embree.choose(args.accel) == "bvh" and asked == "auto" and not args.quiet:
        console.print(
            f"[yellow]note: tracing with luxel's own BVH, slower than Embree: "
            f"{embree.unavailable_reason()}[/]",
            highlight=False,
            soft_wrap=True,  # one line, whatever the terminal's width
        )


def run(args: argparse.Namespace) -> int:
    """Render what ``args`` asks for and write the image(s); returns the exit status.

    Errors in the input are raised as :class:`~luxel.errors.LuxelError` for
    :mod:`luxel.cli` to print on one line; Ctrl-C keeps the image so far (exit 130).
    """
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        Progress,
        TaskProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    import luxel
    from luxel.errors import LuxelError
    from luxel.rendering.session import RenderInterrupted
    from luxel.util.memory import limited

    console = Console(stderr=True)
    if args.resume is not None:
        restored, ignored = _restore(args)
        if not args.quiet:
            _say_restored(args, restored, ignored)
        if args.checkpoint is None:
            args.checkpoint = args.resume  # keep saving the progress where it was
    with limited(args.max_memory):
        scene = luxel.load(args.scene, defines=dict(args.define) or None,
                           confine=args.confine)  # fmt: skip
    if args.output:
        out = Path(args.output)
    elif scene.settings.output:
        # The file the scene asks for (pbrt's Film "filename"); an .exr keeps its name.
        out = Path(scene.settings.output)
    else:
        out = Path(Path(args.scene).stem + ".png" if args.scene else "cornell-box.png")
    if out.suffix.lower() not in (".png", ".exr"):
        raise LuxelError(
            f"unsupported output format {out.suffix!r} (use .png or .exr)", file=out
        )
    if not out.parent.exists():
        raise LuxelError("output directory does not exist", file=out.parent)
    integrator = args.integrator or scene.settings.integrator
    outputs = {"the output image": out}
    if out.suffix.lower() == ".png" and not args.no_exr and args.pixel is None:
        outputs["the .exr written beside it"] = out.with_suffix(".exr")
    for what, path in (("the checkpoint", args.checkpoint), ("the preview", args.preview),
                       ("the diagnostics image", args.diagnostics)):  # fmt: skip
        if path is not None:
            outputs[what] = Path(path)
    inputs = dict.fromkeys(scene.inputs, "a file the scene reads")
    if args.resume is not None and args.checkpoint != args.resume:
        inputs[args.resume] = "the checkpoint resumed"
    if args.cache_file is not None:
        inputs[args.cache_file] = "the cache file"
    check_outputs(outputs, inputs)
    diagnostics = _diagnostics_setup(args, scene)
    options = dict(args.option)
    show = not args.quiet and args.pixel is None
    progress = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TaskProgressColumn(),
        TextColumn("{task.fields[spp]}"),
        TextColumn("[cyan]{task.fields[rate]}"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=console,
        disable=not show,
    )
    # The bar starts with the first finished pass, so that an error found before any
    # rendering is the only thing printed.
    # ... and the task is created then too, so its clock leaves out kernel compilation.
    task = None
    started = False

    def report(p: Any) -> None:
        nonlocal started, task
        if not started:
            if note is not None:
                note.cancel()
            task = progress.add_task("rendering", total=None, rate="", spp="")
            progress.start()
            started = True
        rate = p.samples_done * p.pixels / max(p.elapsed, 1e-9)
        if args.time_limit is not None:
            # A time-limited render ends with the clock: the bar shows the time spent.
            done, total = min(p.elapsed, args.time_limit), args.time_limit
            spp = f"{p.samples_done} spp"
        else:
            # On a cluster: every finished sample, merged or waiting for an earlier
            # pass; the rate is the merged image's.
            done, total = max(p.samples_done, p.samples_finished), p.samples_total
            spp = f"{p.samples_done}/{p.samples_total} spp"
        progress.update(
            task,
            completed=done,
            total=total,
            rate=f"{rate / 1e6:.2f} M samples/s",
            spp=spp,
        )

    _say_accel(console, args)
    note = None if args.quiet or _kernels_compiled(integrator) else _CompileNote(console)
    try:
        image = luxel.render(
            scene,
            spp=args.spp,
            integrator=args.integrator,
            max_depth=args.max_depth,
            seed=args.seed,
            sampler=args.sampler,
            light_sampler=args.light_sampler,
            resolution=args.resolution,
            crop=args.crop,
            pixel=args.pixel,
            threads=args.threads,
            time_limit=args.time_limit,
            options=options,
            progress=report,
            cache_file=args.cache_file or diagnostics.cache_file,
            checkpoint=args.checkpoint,
            checkpoint_interval=args.checkpoint_interval,
            resume=args.resume,
            overwrite=args.overwrite,
            argv=["render", *image_argv(args)],
            accel=args.accel,
            max_memory=args.max_memory,
            workers=args.workers,
            scheduler=args.scheduler,
            tiles=args.tiles,
            preview=args.preview,
            **({} if args.pass_spp is None else {"pass_spp": args.pass_spp}),
        )
    except RenderInterrupted as stop:
        # Ctrl-C: the samples done so far (and the checkpoint, if any) are kept.
        if started:
            progress.stop()
            started = False
            _mark_kernels_compiled(integrator)  # a pass finished: they are compiled
        if stop.image.metadata["spp"] == 0:
            # Before any sample (Ctrl-C during the first compile): an image of no
            # samples must not replace what the outputs held.
            sys.stderr.write(
                "luxel: interrupted before the first sample: nothing written\n"
            )
            return 130
        stop.image.save(out, exposure=scene.settings.exposure if args.exposure is None
                        else args.exposure)  # fmt: skip
        kept = f"; checkpoint {args.checkpoint}" if args.checkpoint else ""
        sys.stderr.write(
            f"luxel: interrupted after {stop.image.metadata['spp']} spp: partial image "
            f"{out}{kept}\n"
        )
        return 130
    finally:
        if note is not None:
            note.cancel()
        if started:
            progress.stop()
    _mark_kernels_compiled(integrator)
    exposure = scene.settings.exposure if args.exposure is None else args.exposure
    if args.pixel is not None:
        r, g, b = (float(c) for c in image.pixels[0, 0])
        print(f"pixel {args.pixel[0]},{args.pixel[1]}: {r:.6g} {g:.6g} {b:.6g}")
        return 0
    image.save(out, exposure=exposure)
    written = [out]
    if out.suffix.lower() == ".png" and not args.no_exr:
        image.save(out.with_suffix(".exr"))
        written.append(out.with_suffix(".exr"))
    if args.diagnostics is not None:
        written.append(diagnostics.write(scene, image))
    m = image.metadata
    if not args.quiet:
        cluster = m.get("distributed")
        n = cluster["workers"] if cluster else 0
        on = f" on {n} worker{'s' if n > 1 else ''}" if cluster else ""
        console.print(
            f"{m['integrator']}, {m['spp']} spp, {image.width}x{image.height}{on} in "
            f"{m['time']:.2f} s ({m['samples_per_second'] / 1e6:.2f} M samples/s) -> "
            + ", ".join(str(w) for w in written)
        )
        if m["invalid_samples"]:
            console.print(
                f"[yellow]{m['invalid_samples']} samples were NaN or infinite "
                "and were dropped[/]"
            )
    return 0


class _Diagnostics:
    """``--diagnostics``: the cache the render builds goes to a file (the user's
    ``--cache-file`` or a temporary one) so that the overlay reads the same records
    instead of building them again."""

    def __init__(self, path: Path | None, cache_file: Path | None) -> None:
        self.path = path
        self.cache_file = cache_file
        self._tmp: Any = None

    def write(self, scene: Any, image: Any) -> Path:
        from luxel.integrators.irradiance_cache import diagnostic_image
        from luxel.io.images import write_image

        assert self.path is not None
        m = image.metadata
        options = dict(m["options"])
        from luxel.scene.compile import compile_scene

        sized = type(scene)(
            **{**scene.__dict__,
               "camera": scene.camera.with_resolution(tuple(m["resolution"]))}
        )  # fmt: skip
        overlay = diagnostic_image(image.pixels, compile_scene(sized), options=options,
                                   seed=m["seed"],
                                   cache_file=self.cache_file)  # fmt: skip
        write_image(self.path, overlay, srgb=False)
        if self._tmp is not None:
            self._tmp.cleanup()
        return self.path


def _diagnostics_setup(args: argparse.Namespace, scene: Any) -> _Diagnostics:
    if args.diagnostics is None:
        return _Diagnostics(None, None)
    if (args.integrator or scene.settings.integrator) != "irradiance_cache":
        raise usage_error(args, "--diagnostics needs --integrator irradiance_cache")
    path = Path(args.diagnostics)
    if path.suffix.lower() != ".png":
        raise usage_error(args, f"--diagnostics writes a PNG, not {path.name!r}")
    if args.cache_file is not None:
        return _Diagnostics(path, Path(args.cache_file))
    import tempfile

    tmp = tempfile.TemporaryDirectory(prefix="luxel-irc-")
    diag = _Diagnostics(path, Path(tmp.name) / "records.npz")
    diag._tmp = tmp
    return diag
