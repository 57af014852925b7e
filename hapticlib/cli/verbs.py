"""The verbs of the command line, a table (:data:`VERBS`): each reads its input, calls the library
(which owns the checks: :mod:`hapticlib.verify.checked` verifies every design it returns) and
returns ``(json, text, held)``: the result's own ``to_dict()`` (the fields
:data:`hapticlib.io.json_fields.JSON_FIELDS` lists), its own ``summary()`` (the owner's text:
:mod:`hapticlib.verify.summaries`, :meth:`hapticlib.io.scenario.Trial.summary`,
:func:`hapticlib.report.regenerate.outcome_summary`, ...) and whether every check held.

Each verb imports what it uses when it runs (numba only for simulate and experiments), so that a
design starts as fast as numpy, and ``--help`` and ``--version`` import no numpy at all
(``tests/test_startup.py`` checks). The display's coupling network (its gains, whether it needs
a PD loop) is :func:`hapticlib.design.network.network`'s.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import HapticlibError
from .parser import UsageError

__all__ = ["VERBS"]


def _device_file(args):
    """The device file: the device and how it closes the loop (its ``[velocity]`` table and
    ``actuator_lag``), read once."""
    from ..io.devicefile import read_device_file

    if getattr(args, "_device_file", None) is None:
        args._device_file = read_device_file(args.device)
    return args._device_file


def _exact_device(args, needs: str):
    """The device, which must be a lumped-mass chain for the exact sampled loop (``needs``)."""
    device = _device_file(args).device
    if device.chain is None:
        kind = device.kind
        raise UsageError(f"{args.device}: {needs}; this device file gives a {kind} device")
    return device


def _loop(args) -> dict:
    """``velocity`` and ``actuator_lag``: the command line's, else the device file's."""
    read = _device_file(args)
    return {
        "velocity": read.velocity if args.velocity is None else args.velocity,
        "actuator_lag": read.actuator_lag if args.actuator_lag is None else args.actuator_lag,
    }


def _common(args) -> dict:
    from ..verify.loop import latency

    loop = _loop(args)
    delay = latency(args.delay, args.delay_at)
    return dict(model=args.model, delay=delay, wmin=args.wmin, n=args.n, **loop)


def _coupling(args):
    """The display's coupling network and PD loop (``None`` where it needs none) as given."""
    from ..design.couplings import PDController
    from ..design.network import network

    net = network(args.display)
    pd = PDController(args.kp, args.kd) if net.needs_controller else None
    return net(*(getattr(args, n.replace("_", "")) for n in net.gain_names)), pd


def _design(args):
    from ..design.couplings import PDController
    from ..design.network import network
    from ..verify import checked

    device = _device_file(args).device
    if network(args.display).needs_controller:
        pd = PDController(args.kp, args.kd)
        res = checked.admittance_design(device, pd, args.ratio, **_common(args))
    else:
        res = checked.impedance_design(device, args.bc, **_common(args))
    return {"device": device.name, **res.to_dict()}, res.summary(device), res.holds()


def _zwidth(args):
    from ..verify import checked

    device, (coupling, pd) = _device_file(args).device, _coupling(args)
    if pd is None:
        res = checked.impedance_check(device, coupling, **_common(args))
    else:
        res = checked.admittance_check(device, pd, coupling, **_common(args))
    return {"device": device.name, **res.to_dict()}, res.summary(device), res.holds()


def _verify(args):
    from ..design.zwidth import gain_fields
    from ..verify.checked import verify_with_margins
    from ..verify.loop import latency

    device = _exact_device(
        args,
        "verify needs a model of the device (a lumped-mass chain) to build the exact sampled loop",
    )
    (coupling, pd), delay = _coupling(args), latency(args.delay, args.delay_at)
    res = verify_with_margins(
        device, args.display, coupling, controller=pd, delay=delay, **_loop(args)
    )
    gains = gain_fields(coupling, pd)
    out = {"device": device.name, **res.to_dict(), **gains}
    return out, res.summary(device, gains), res.stable


def _writable(flag: str, path, what: str, *reads) -> None:
    """``path`` (given as ``flag``) may be written: not a file this run reads (``reads``:
    ``(path, what it is)``), and writable (:func:`~hapticlib.io.logs.check_writable`: not a
    folder, a FIFO, a device, in an unwritable folder), before the run."""
    from ..io.logs import check_writable

    for read, which in reads:
        if os.path.exists(path) and os.path.samefile(path, read):
            raise UsageError(
                f"{flag} {path!r} is {which}, which this run reads; choose another file"
            )
    try:
        check_writable(path, what)
    except HapticlibError as exc:
        raise UsageError(f"{flag} {path!r}: {exc}") from None


def _refuse_the_books_record(out) -> None:
    """``--out`` inside a book's ``data/`` folder (a folder with a ``MANIFEST.json`` above the
    file) is refused: that folder is the book's record, and only ``experiments regenerate``
    writes there."""
    try:
        target = Path(out).resolve()
    except (OSError, RuntimeError):
        return
    for folder in target.parents:
        if (folder / "MANIFEST.json").is_file():
            raise UsageError(
                f"--out {str(out)!r} is inside {folder}, the book's data folder (its MANIFEST.json "
                "lists the book's record): only python -m hapticlib experiments regenerate writes "
                "there; choose a file elsewhere"
            )


def _response(args):
    from ..io.responsefile import write_response

    out = args.out
    _refuse_the_books_record(out)
    device = _device_file(args).device
    _writable("--out", out, "response file", (args.device, "the device file"))
    res = write_response(
        device, out, model=args.model, wmin=args.wmin, n=args.n, source=args.device
    )
    return res.to_dict(), res.summary(), True


def _simulate(args):
    from ..io.scenario import load_scenario

    out = args.out
    _refuse_the_books_record(out)
    scenario = load_scenario(args.scenario)
    scenario = scenario.with_loop(velocity=args.velocity, actuator_lag=args.actuator_lag)
    reads = [(scenario.source, "the scenario file")]
    reads.append((scenario.device_file, "the scenario's device file"))
    _writable("--out", out, "log", *((r, w) for r, w in reads if r in scenario.files()))
    trial = scenario.trial(out, progress=None)
    return trial.to_dict(), trial.summary(), trial.stable


def _map(args):
    import time

    from ..design.couplings import PDController
    from ..design.network import network
    from ..io.logs import atomic_write
    from ..io.mapfile import map_csv_bytes
    from ..verify.loop import latency
    from ..verify.maps import maps_dict, maps_summary, stable_map

    out = args.out
    _refuse_the_books_record(out)
    if args.png is not None:
        _refuse_the_books_record(args.png)
        import hapticlib.report  # noqa: F401 -- the figure needs the book's extra: say so first
    device = _exact_device(
        args,
        "map verifies each coupling in the exact sampled loop, which needs a model of the device "
        "(a lumped-mass chain)",
    )
    for flag, path, what in (("--out", out, "map"), ("--png", args.png, "figure")):
        if path is not None:
            _writable(flag, path, what, (args.device, "the device file"))
    read = _device_file(args)
    lag = read.actuator_lag if args.actuator_lag is None else args.actuator_lag
    net = network(args.display)
    first = getattr(args, net.gain_names[0].replace("_", ""))
    pd, ratio = None, False
    if net.needs_controller:
        pd, ratio = PDController(args.kp, args.kd), args.bc is None
    second = args.ratio if ratio else args.bc
    start = time.perf_counter()
    maps = [
        stable_map(
            device.chain, args.display, first, second, ratio=ratio, controller=pd,
            delay=latency(d, args.delay_at), velocity=v, actuator_lag=lag, jobs=args.jobs,
        )
        for v in args.velocity or [read.velocity]
        for d in args.delay or [0.0]
    ]  # fmt: skip
    seconds = time.perf_counter() - start
    info = maps_dict(maps, device.name, out, args.png, seconds)
    txt = maps_summary(maps, device.name, out, args.png, seconds)
    atomic_write(out, map_csv_bytes(maps))
    if args.png is not None:
        from ..report.regions import region_figure

        region_figure(maps, device.name, args.png)
    return info, txt, True


def _data(args) -> Path:
    data = Path(args.data)
    if not (data / "experiments").is_dir():
        raise UsageError(
            f"--data {args.data!r}: no experiments folder there, expected the data/ folder of the "
            "book (run from the book's top folder, or give --data)"
        )
    return data


def _fidelity(args):
    from ..report.fidelity import rows, table_dict, table_text

    table = rows(_data(args))
    return table_dict(table), table_text(table), True


def _observe(args):
    from ..io.logs import read_log_table
    from ..sim.passivity import NEEDS, observe_table

    columns, rows = read_log_table(args.log, f"t_s: it is not a time series; observe needs {NEEDS}")
    obs = observe_table(columns, rows, port=args.port, eps=args.eps, delay=args.delay or 0.0)
    return {"file": str(args.log), **obs.to_dict()}, obs.summary(args.log), obs.passive


def _experiments(args):
    from ..report.regenerate import outcome, outcome_summary, regenerate

    data = Path(args.data)
    if not data.is_dir():
        raise UsageError(
            f"--data {args.data!r}: no such directory, expected the data/ folder of the book (run "
            "from the book's top folder, or give --data)"
        )
    out = outcome(regenerate(data, check=args.check, names=args.only, progress=None), args.check)
    return out, outcome_summary(out, data), not out.get("differ")


#: Each verb and its handler: ``args -> (json, text, held)``.
VERBS = {
    "design": _design,
    "zwidth": _zwidth,
    "verify": _verify,
    "map": _map,
    "response": _response,
    "simulate": _simulate,
    "fidelity": _fidelity,
    "observe": _observe,
    "experiments": _experiments,
}
