"""``tactile-grasp eval TARGET``: accuracy on fresh held-out data from a seed."""

from ._targets import add_target_arguments, run_target

NAME = "eval"
HELP = "evaluate a part on fresh held-out data generated from --seed"


def add_arguments(parser) -> None:
    add_target_arguments(parser, "eval")


run = run_target
