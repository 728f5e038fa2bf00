"""What every command group of the CLI shares: the parser class, number types checked where
options are declared, limits, the dataset path, and the models' own sampling options."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from motiongen.errors import MotionGenError


def data_path(arg: str | None, hint: str | None = None) -> str:
    """--data, or MOTIONGEN_DATA: the folder holding the datasets (humanact12/, cmu_a2m/), from
    which `hint` (a checkpoint's training set) picks one, or a dataset folder itself."""
    if arg:
        return arg
    root = os.environ.get("MOTIONGEN_DATA")
    if not root:
        raise MotionGenError("no dataset given: pass --data PATH or set MOTIONGEN_DATA")
    from motiongen.data import detect_format

    try:
        detect_format(root)
        return root  # MOTIONGEN_DATA is itself a dataset
    except MotionGenError:
        pass
    subs = sorted(d.name for d in Path(root).iterdir() if d.is_dir()) if Path(root).is_dir() else []
    if hint and hint in subs:
        return str(Path(root) / hint)
    if len(subs) == 1:
        return str(Path(root) / subs[0])
    raise MotionGenError(f"MOTIONGEN_DATA={root} holds {', '.join(subs) or 'no datasets'}: pass --data {root}/NAME")


class ArgParser(argparse.ArgumentParser):
    """Every parser of the CLI: a usage mistake is one line (exit code 1, like every other
    mistake), not a usage block."""

    def error(self, message: str):
        raise MotionGenError(f"{message} (see {self.prog} --help)")


def ranged(kind: type, lo=None, hi=None):
    """An argparse type: a number of `kind` within [lo, hi], checked where the option is declared."""

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {'an integer' if kind is int else 'a number'}") from None
        if value != value or (lo is not None and value < lo) or (hi is not None and value > hi):
            span = f"{lo}..{hi}" if hi is not None else f"at least {lo}"
            raise argparse.ArgumentTypeError(f"{text} is outside {span}")
        return value

    parse.__name__ = kind.__name__
    return parse


SEED = ranged(int, 0, 2**32 - 1)


def fmt_value(value) -> str:
    """A sampling option's value for a row name: numbers as %g, anything else as written."""
    return f"{value:g}" if isinstance(value, (int, float)) else str(value)


def check_positive(name: str, value, minimum=1) -> None:
    if value is not None and not value >= minimum:
        raise MotionGenError(f"{name} must be at least {minimum}, not {value}")


MAX_FRAMES = 100_000  # frames per sampled motion (83 min at 20 fps)
MAX_STEPS = 1_000  # motions of one interpolation
MAX_BYTES = 4 * 2**30  # the sampled array's size


class OptionParser(argparse.ArgumentParser):
    def error(self, message: str):
        raise MotionGenError(message)


def model_options(gens: list, argv: list[str], command: str) -> dict:
    """`--NAME VALUE` sampling options the loaded models declare (`sample_options`), as a dict of
    those given; the CLI knows none of them itself."""
    declared = {}
    for g in gens:
        for o in g.model.sample_options:
            declared.setdefault(o.name, o)
    parser = OptionParser(prog=f"motiongen {command}", add_help=False)
    for o in declared.values():
        parser.add_argument(f"--{o.name.replace('_', '-')}", dest=o.name, type=o.type, help=o.help)
    ns, rest = parser.parse_known_args(argv)
    if rest:
        have = ", ".join(f"--{n.replace('_', '-')}" for n in declared) or "none"
        raise MotionGenError(f"unrecognized arguments: {' '.join(rest)} (the model's sampling options: {have})")
    return {k: v for k, v in vars(ns).items() if v is not None}


MODEL_OPTIONS_HELP = (
    "Any other --NAME VALUE is a sampling option of the model, declared by it "
    "(a2m: --temperature T, the scale of its latent noise; default: the model's own, from its config.json)."
)
