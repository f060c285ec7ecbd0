"""``tactile-grasp train TARGET``: train a learned part."""

from ._targets import add_target_arguments, run_target

NAME = "train"
HELP = "train a learned part: the contact detector, or the hex/Torx verifier's line table"


def add_arguments(parser) -> None:
    add_target_arguments(parser, "train")


run = run_target
