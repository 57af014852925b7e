"""What the command line prints as text besides the checked results' own ``summary()``
(:mod:`hapticlib.verify.summaries`): a trial, the experiments' regeneration, the fidelity table,
the passivity observer's answer, a set of maps."""

from __future__ import annotations

from ..design.network import network
from ..units import number
from ..verify.summaries import loop_phrase

__all__ = ["trial", "regenerated", "fidelity", "observed", "stable_maps", "map_csv_bytes"]


def trial(scenario, v, samples: int, out: str, energy: dict) -> str:
    """``simulate``: a scenario's verdict and its energy at both ports."""
    s, net = scenario.setup, network(scenario.setup.display)
    gains = ", ".join(
        f"{n} = {number(g, 6)} {u}"
        for n, g, u in zip(net.gain_names, scenario.gains, net.gain_units, strict=True)
    )
    head = (
        f"{scenario.name}\n{s.display} display, {s.environment} environment, {gains}, "
        f"{loop_phrase(s.delay, s.velocity, s.actuator_lag)}: {samples} samples "
        f"({number(s.duration, 6)} s) written to {out}\n"
    )
    if v.verdict == "not excited":
        return head + v.describe()
    ports = "\n".join(
        f"energy at the {port} port: observed {number(e['observed_J'], 4)} J (lowest "
        f"{number(e['min_observed_J'], 3)} J), true {number(e['true_J'], 4)} J "
        f"(lowest {number(e['min_true_J'], 3)} J)"
        for port, e in energy.items()
    )
    line = v.describe()
    if not v.stable:  # the verdict that fails, in capitals
        line = v.verdict.upper() + line[len(v.verdict) :]
    return head + (
        f"{line} (after {number(scenario.verdict_after, 6)} s)\n"
        f"{'oscillation-free' if v.oscillation_free else 'NOT oscillation-free'} (the paper's "
        f"tuning criterion): {number(v.amplitude * 1e3, 4)} mm peak-to-peak over the last "
        f"{number(scenario.verdict_window, 6)} s, "
        f"threshold {number(v.threshold * 1e3, 4)} mm\n{ports}"
    )


def regenerated(files, check: bool, data) -> str:
    """``experiments regenerate``: what was written, or what a ``--check`` found (the JSON:
    ``hapticlib.cli.verbs._regenerated``)."""
    if not check:
        text = (
            f"wrote {len(files['written'])} files under {data} (all at once: an interruption "
            "keeps the old set)"
        )
        if files["removed"]:
            text += (
                f"; removed {len(files['removed'])} stale logs of an earlier version: "
                + ", ".join(files["removed"])
            )
        if files["kept"]:
            text += (
                f"; kept {len(files['kept'])} files that no experiment writes (not ours, not "
                "touched): " + ", ".join(files["kept"])
            )
        return text
    if files["differ"]:
        return "these files differ from a fresh computation: " + "; ".join(
            f"{f} ({o})" for f, o in files["differ"].items()
        )
    close = files["within_tolerance"]
    return (
        f"all {len(files['identical']) + len(close)} files match a fresh computation: "
        f"{len(files['identical'])} byte for byte"
        + (
            f", {len(close)} within the cross-platform tolerance of their logs (data/README.md): "
            + ", ".join(close)
            if close
            else ""
        )
    )


def fidelity(table, counts) -> str:
    """``fidelity``: the rows and the counts by kind and status."""
    lines = [
        f"{r.status:15s} [{r.kind}] {r.item}: paper {r.paper}; ours {r.ours} ({r.reason})"
        for r in table
    ]
    if all(isinstance(n, int) for n in counts.values()):
        tally = ", ".join(f"{n} {s}" for s, n in counts.items())
    else:
        tally = "; ".join(
            f"{kind}: " + ", ".join(f"{n} {s}" for s, n in by.items() if n)
            for kind, by in counts.items()
        )
    return "\n".join(lines) + "\n" + tally


def observed(obs, path) -> str:
    """``observe``: the passivity observer's answer for a log."""
    if obs.source == "E_obs":
        how = "the simulator's observer (its E_obs column, every sample summed)"
    else:
        how = (
            f"{obs.force} paired with the {obs.position} position, {obs.pairing}, from the log's "
            f"first sample (t = {number(obs.from_s, 6)} s)"
        )
    return (
        f"{path}: {obs.describe()}\n(energy into the {obs.port} port: {how}; threshold eps = "
        f"{number(obs.eps, 2)} J)"
    )


def map_csv_bytes(maps) -> bytes:
    """The map's CSV (:func:`~hapticlib.verify.maps.map_columns`, one row a coupling)."""
    from ..io.logs import csv_bytes
    from ..verify.maps import map_columns, map_rows

    return csv_bytes(map_columns(maps), map_rows(maps))


def stable_maps(maps, device, out, png, seconds: float) -> str:
    """``map``: what was written, and each map's summary
    (:meth:`~hapticlib.verify.maps.StableMap.summary`)."""
    first = maps[0]
    head = (
        f"{device.name}: {first.display} display, {first.radius.size} couplings a map, each "
        f"verified in the exact sampled loop ({len(maps)} map{'s' * (len(maps) != 1)}, "
        f"{seconds:.1f} s); written to {out}" + (f" and {png}" if png else "")
    )
    end = "a search of passive terminations at each coupling (hapticlib.verify.maps), not a proof"
    return "\n".join([head, *(m.summary() for m in maps), end])
